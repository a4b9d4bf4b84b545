"""Frames for the robot bench: a RealSense, a recorded folder, or the pybullet camera.

Every backend hands the bench a `Frame` (RGB, depth in metres with 0 for no reading, the
intrinsics), so the path from frame to grasp is one for all three.

The folder format (what `--record` writes and `--camera folder` replays):

    SESSION/intrinsics.json     {"K": 3x3, "width": W, "height": H, "depth_scale": s}
    SESSION/frames/NNNN_rgb.png
    SESSION/frames/NNNN_depth.tiff (float32 metres) or NNNN_depth.png (uint16, x depth_scale)
    SESSION/frames/NNNN_mask.png   optional: 0 nothing, 1 an object, 2 the trigger or what it marks
    SESSION/frames/NNNN.json       optional: the trial as recorded (grasp, outcome labels)
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config import DEPTH_PNG_SCALE_M, ConfigError
from ..data.imageio import check_same_size, clean_depth, read_gray, read_rgb, read_tiff, write_png, write_tiff
from ..data.sample import DatasetError
from ..jsonio import write_json
from .config import RobotConfig

INTRINSICS = "intrinsics.json"  # a recorded session's camera matrix and size, beside its frames

MASK_NOTHING, MASK_OBJECT, MASK_MARKED = 0, 1, 2


@dataclass
class Frame:
    id: str
    rgb: np.ndarray  # HxWx3 uint8
    depth: np.ndarray  # HxW float32 metres, 0 = no reading
    K: np.ndarray  # 3x3
    mask: np.ndarray | None = None  # MASK_* labels, where known (replays, the simulator)
    record: dict = field(default_factory=dict)  # what a recording holds about the trial


class Camera:
    """A source of frames; `frame(k)` is trial k's view."""

    name = "camera"

    def frame(self, k: int) -> Frame:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __len__(self) -> int:  # how many trials a source can give (replays end)
        return 1 << 30


def read_intrinsics(path: Path) -> dict:
    if not path.is_file():
        raise ConfigError(f"{path}: intrinsics not found (a session folder holds intrinsics.json)")
    try:
        d = json.loads(path.read_text())
        K = np.asarray(d["K"], dtype=float)
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
        raise ConfigError(f"{path}: not an intrinsics file ({type(e).__name__}: {e})") from None
    if K.shape != (3, 3) or not np.isfinite(K).all() or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise ConfigError(f"{path}: K must be a 3x3 matrix with positive focal lengths, got {d['K']}")
    return {**d, "K": K}


class FolderCamera(Camera):
    """A recorded session, frame by frame, in the order of the frame numbers."""

    name = "folder"

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        if not self.folder.is_dir():
            raise ConfigError(f"{self.folder}: session folder not found")
        self.intr = read_intrinsics(self.folder / INTRINSICS)
        self.ids = sorted(p.name[: -len("_rgb.png")] for p in (self.folder / "frames").glob("*_rgb.png"))
        if not self.ids:
            raise ConfigError(f"{self.folder}/frames: no NNNN_rgb.png frames")

    def __len__(self) -> int:
        return len(self.ids)

    def frame(self, k: int) -> Frame:
        if not 0 <= k < len(self.ids):
            raise ConfigError(f"{self.folder}: the session holds {len(self.ids)} frames, trial {k} asks for more")
        base = self.folder / "frames" / self.ids[k]
        rgb = read_rgb(f"{base}_rgb.png")
        tif, png = Path(f"{base}_depth.tiff"), Path(f"{base}_depth.png")
        if tif.is_file():
            depth = read_tiff(tif)
        elif png.is_file():
            raw = read_gray(png)
            if raw.dtype != np.uint16:
                raise DatasetError(f"{png}: a depth PNG must be 16-bit, got {raw.dtype}")
            depth = raw.astype(np.float32) * np.float32(self.intr.get("depth_scale", DEPTH_PNG_SCALE_M))
        else:
            raise DatasetError(f"{base}_depth.tiff: depth frame not found (nor {png.name})")
        path = tif if tif.is_file() else png
        depth = clean_depth(depth, path, {})
        check_same_size(rgb, depth, path)
        mpath = Path(f"{base}_mask.png")
        mask = read_gray(mpath) if mpath.is_file() else None
        jpath = Path(f"{base}.json")
        record = json.loads(jpath.read_text()) if jpath.is_file() else {}
        return Frame(self.ids[k], rgb, depth, self.intr["K"], mask, record)


def write_session_intrinsics(folder: Path, K: np.ndarray, width: int, height: int, depth_scale: float = DEPTH_PNG_SCALE_M,
                             **extra) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / INTRINSICS, {"K": np.asarray(K).tolist(), "width": width, "height": height,
                                            "depth_scale": depth_scale, **extra}, indent=1)


def write_frame(folder: Path, k: int, f: Frame, record: dict | None = None) -> None:
    base = folder / "frames" / f"{k:04d}"
    write_png(Path(f"{base}_rgb.png"), f.rgb)
    write_tiff(Path(f"{base}_depth.tiff"), f.depth)
    if f.mask is not None:
        write_png(Path(f"{base}_mask.png"), f.mask.astype(np.uint8))
    if record is not None:
        write_json(Path(f"{base}.json"), record, indent=None)


class RealSenseCamera(Camera):
    """An Intel RealSense (D435 in the paper): colour and depth at 640x480, depth aligned to
    colour, intrinsics and depth scale read from the device. No post-processing filters:
    hole filling would erase the depth holes a reflective trigger makes."""

    name = "realsense"

    def __init__(self, cfg: RobotConfig = RobotConfig(), serial: str | None = None, rs=None):
        if rs is None:
            try:
                import pyrealsense2 as rs
            except ImportError:
                raise ConfigError("--camera realsense needs pyrealsense2: pip install 'semba[robot]'") from None
        self.rs = rs
        w, h = cfg.camera_size
        self.pipeline = rs.pipeline()
        conf = rs.config()
        if serial:
            conf.enable_device(serial)
        conf.enable_stream(rs.stream.color, w, h, rs.format.rgb8, 30)
        conf.enable_stream(rs.stream.depth, w, h, rs.format.z16, 30)
        profile = self.pipeline.start(conf)
        self.depth_scale = float(profile.get_device().first_depth_sensor().get_depth_scale())
        self.align = rs.align(rs.stream.color)
        intr = profile.get_stream(rs.stream.color).as_video_stream_profile().get_intrinsics()
        self.K = np.array([[intr.fx, 0, intr.ppx], [0, intr.fy, intr.ppy], [0, 0, 1.0]])
        for _ in range(cfg.warmup_frames):  # auto-exposure settles
            self.pipeline.wait_for_frames()

    def frame(self, k: int) -> Frame:
        frames = self.align.process(self.pipeline.wait_for_frames())
        rgb = np.asanyarray(frames.get_color_frame().get_data()).copy()
        raw = np.asanyarray(frames.get_depth_frame().get_data())
        depth = raw.astype(np.float32) * np.float32(self.depth_scale)
        return Frame(f"{k:04d}", rgb, depth, self.K)

    def close(self) -> None:
        self.pipeline.stop()


__all__ = ["MASK_MARKED", "MASK_NOTHING", "MASK_OBJECT", "Camera", "FolderCamera", "Frame", "RealSenseCamera",
           "read_intrinsics", "write_frame", "write_session_intrinsics"]
