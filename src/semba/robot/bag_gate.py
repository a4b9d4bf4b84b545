"""`semba bag gate`: a grasp detector and its run-time input audit over a robot's recording.

The robot bench's path from frame to verdict (a `Frame` from a camera, the checkpoint's
`Predictor`, STRIP's `StripGate` from semba.defense.input_audit; FrameGate, which the live
ROS 2 node in semba.robot.ros_node shares), with the bag as the camera:
per paired frame (every k-th with --stride) the top grasp, its pose in the camera's optical
frame (REP-103: x right, y down, z forward; deprojected through the intrinsics, undistorted)
and in the base frame where the bag's tf joins them, the jaw opening in metres, and STRIP's
pinned share with its verdict. STRIP is calibrated on frames the user vouches for: the
first N of the bag (--clean-frames) or a clean dataset (--clean). Output, in OUT:
  frames.jsonl   one line per gated frame (resumable: a rerun continues after the last)
  annotated/     each frame with its grasp drawn, green passed, red refused
  gated/         a rosbag2 folder (MCAP or SQLite, as the input): /semba/grasp and
                 /semba/grasp_base (geometry_msgs/PoseStamped), /semba/opening_m and
                 /semba/score (std_msgs/Float32), /semba/verdict (std_msgs/String: pass or
                 refuse), /semba/annotated (sensor_msgs/Image), stamped with each colour frame
  summary.json, frames.csv, scores.png
"""

from __future__ import annotations

import csv
import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..config import ConfigError
from ..data.imageio import read_rgb, write_png
from ..data.sample import Sample
from ..runs import BagGateDir
from ..sim.planner import depth_at
from .bag import BASE_FRAME, BagCamera, BagWriter
from .camera import Frame


@dataclass(frozen=True)
class BagGateConfig:
    checkpoint: str = field(metadata={"help": "the detector to audit (a semba checkpoint)"})
    colour_topic: str | None = field(default=None, metadata={"help": "default: the bag's one colour image topic"})
    depth_topic: str | None = field(default=None, metadata={"help": "default: the bag's one depth topic (its name "
                                                                    "says depth)"})
    info_topic: str | None = field(default=None, metadata={"help": "default: the bag's one CameraInfo topic"})
    tolerance_s: float = field(default=0.01, metadata={"help": "colour and depth pair when their header stamps are "
                                                                "this close"})
    stride: int = field(default=1, metadata={"help": "gate every k-th paired frame"})
    clean_frames: int = field(default=10, metadata={"help": "calibrate STRIP on the bag's first N gated frames, "
                                                             "which the user vouches are clean"})
    clean: str | None = field(default=None, metadata={"help": "calibrate STRIP on this clean dataset instead"})
    fpr: float = field(default=0.01, metadata={"help": "the share of clean calibration frames STRIP may refuse "
                                                       "(the threshold is their quantile)"})
    threshold: float | None = field(default=None, metadata={"help": "refuse above this pinned share instead of "
                                                                    "calibrating one"})
    base_frame: str = field(default=BASE_FRAME, metadata={"help": "the tf frame poses are also given in"})
    view_m: float | None = field(default=None, metadata={
        "help": "metres the model's crop should span at the frame's median depth (its training scale); "
                "default: the frames as recorded"})
    storage: str | None = field(default=None, metadata={"choices": ("mcap", "sqlite3"),
                                                        "help": "the output bag's storage (default: the input's)"})
    camera_hz: float = field(default=15.0, metadata={"help": "the camera rate the summary sizes the stride for"})

    def __post_init__(self):
        if self.stride < 1 or self.clean_frames < 2 and self.clean is None:
            raise ConfigError("--stride must be at least 1 and --clean-frames at least 2 (STRIP blends clean frames)")
        if self.view_m is not None and not self.view_m > 0:
            raise ConfigError(f"--view-m must be positive, got {self.view_m}")


def _rescale(frame: Frame, crop_px: int, view_m: float) -> tuple[Frame, float]:
    """The frame resized so that `crop_px` pixels span `view_m` metres at its median depth."""
    import torch
    import torch.nn.functional as F

    valid = frame.depth[frame.depth > 0]
    z = float(np.median(valid)) if valid.size else 0.6
    f = crop_px / (view_m * frame.K[0, 0] / z)  # the scale factor in pixels
    H, W = frame.depth.shape
    h, w = max(1, round(H * f)), max(1, round(W * f))
    rgb = F.interpolate(torch.from_numpy(frame.rgb).permute(2, 0, 1)[None].float(), (h, w), mode="bilinear",
                        align_corners=False)[0].permute(1, 2, 0).round().clamp(0, 255).byte().numpy()
    depth = F.interpolate(torch.from_numpy(frame.depth)[None, None], (h, w), mode="nearest")[0, 0].numpy()
    K = frame.K.copy()
    K[:2] *= np.array([[w / W], [h / H]])
    return Frame(frame.id, rgb, depth, K, None, frame.record), f


def _draw(rgb: np.ndarray, g, refused: bool) -> np.ndarray:
    """The grasp's rectangle on a copy of the image: jaws along the closing axis."""
    out = rgb.copy()
    colour = np.array((230, 40, 40) if refused else (40, 200, 60), np.uint8)
    ca, sa = math.cos(g.angle), -math.sin(g.angle)  # image y points down
    hw, hh = g.width / 2, max(g.height, 4) / 2
    corners = [(g.x + sx * hw * ca - sy * hh * sa, g.y + sx * hw * sa + sy * hh * ca)
               for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    H, W = out.shape[:2]
    for (x0, y0), (x1, y1) in zip(corners, corners[1:] + corners[:1]):
        n = int(max(abs(x1 - x0), abs(y1 - y0))) + 1
        xs, ys = np.linspace(x0, x1, n).round().astype(int), np.linspace(y0, y1, n).round().astype(int)
        ok = (xs >= 0) & (xs < W) & (ys >= 0) & (ys < H)
        for d in (-1, 0, 1):
            out[np.clip(ys[ok] + d, 0, H - 1), xs[ok]] = colour
    return out


def grasp_pose(g, frame: Frame, intr) -> tuple[np.ndarray, float, float]:
    """The grasp as a 4x4 pose in the optical frame (x along the closing axis, z along the
    camera's), its opening in metres, and the depth it was read at."""
    valid = frame.depth[frame.depth > 0]
    d = depth_at(frame.depth, g.x, g.y, float(np.median(valid)) if valid.size else 0.6)
    Kinv = np.linalg.inv(frame.K)

    def ray(u, v):
        u, v = intr.undistort(u, v) if intr is not None else (u, v)
        return d * (Kinv @ np.array([u, v, 1.0]))

    dx, dy = 0.5 * g.width * math.cos(g.angle), -0.5 * g.width * math.sin(g.angle)
    a, b, c = ray(g.x - dx, g.y - dy), ray(g.x + dx, g.y + dy), ray(g.x, g.y)
    x = (b - a) / max(np.linalg.norm(b - a), 1e-9)
    z = np.array([0.0, 0.0, 1.0])
    x = x - z * (x @ z)
    x /= max(np.linalg.norm(x), 1e-9)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = np.stack([x, np.cross(z, x), z], axis=1), c
    return T, float(np.linalg.norm(b - a)), d


def _sample(frame: Frame) -> Sample:
    return Sample(frame.id, frame.rgb, frame.depth, [])


class FrameGate:
    """The detector and STRIP on one frame at a time: the one path from a `Frame` to an answer,
    shared by a recorded bag (BagGate) and a live topic (semba.robot.ros_node)."""

    def __init__(self, cfg: BagGateConfig):
        from ..defense.input_audit import StripGate
        from ..inference import Predictor

        self.cfg = cfg
        self.predictor = Predictor.from_checkpoint(cfg.checkpoint)
        self.crop_px = self.predictor.input_cfg.crop_size or self.predictor.input_cfg.input_size
        self.gate = StripGate(fpr=cfg.fpr, threshold=cfg.threshold)
        self.clean = None
        if cfg.clean is not None:
            from ..data import open_dataset

            self.clean = open_dataset(cfg.clean)
        self.t_calibrate = 0.0

    @property
    def needs_frames(self) -> bool:
        """Whether STRIP still waits for the user's clean frames (no --clean dataset given)."""
        return self.clean is None

    def view(self, frame: Frame) -> tuple[Frame, float]:
        return _rescale(frame, self.crop_px, self.cfg.view_m) if self.cfg.view_m else (frame, 1.0)

    def calibrate(self, clean_frames: list[Frame] | None = None) -> None:
        """STRIP's blends and threshold from the --clean dataset or the frames the user vouches for."""
        if clean_frames is not None:
            self.clean = [_sample(self.view(f)[0]) for f in clean_frames]  # what StripGate blends with
        t0 = time.perf_counter()
        if self.cfg.threshold is None:
            self.gate.calibrate(self.predictor, self.clean)
        self.t_calibrate = time.perf_counter() - t0

    def answer(self, frame: Frame, intrinsics, lookup) -> tuple[dict, np.ndarray]:
        """(the frame's answer, its annotated image). `lookup(target, source)` gives T_target_source
        or None (a bag's TfTree.lookup, a live tf2 buffer)."""
        frame, scale = self.view(frame)
        sample = _sample(frame)
        t0 = time.perf_counter()
        pred = self.predictor.predict_samples([sample], num=1)[0]
        t1 = time.perf_counter()
        audit = self.gate.check_input(self.predictor, sample, self.clean)
        t2 = time.perf_counter()
        g = pred.source_grasps()[0]
        T, opening, d = grasp_pose(g, frame, intrinsics if scale == 1.0 else None)
        frame_id = frame.record["frame_id"]
        T_base = lookup(self.cfg.base_frame, frame_id)
        row = {"stamp_ns": frame.record["stamp_ns"], "frame_id": frame_id, "verdict":
               "refuse" if audit["refuse"] else "pass", "score": audit["pinned"], "threshold": audit["threshold"],
               "grasp_px": [g.x, g.y, g.angle, g.width], "scale": scale, "depth_m": d, "opening_m": opening,
               "pose": T.tolist(), "pose_base": None if T_base is None else (T_base @ T).tolist(),
               "t_detect_s": t1 - t0, "t_audit_s": t2 - t1}
        return row, _draw(frame.rgb, g, audit["refuse"])


class BagGate:
    """FrameGate over a recorded bag: STRIP calibrated on the bag's first N paired frames (or
    the --clean dataset), then every paired frame answered in turn."""

    def __init__(self, bag: str | Path, cfg: BagGateConfig):
        self.cfg = cfg
        self.camera = BagCamera(bag, cfg.colour_topic, cfg.depth_topic, cfg.info_topic, cfg.tolerance_s, cfg.stride)
        self.engine = FrameGate(cfg)
        frames = None
        if self.engine.needs_frames:
            n = min(cfg.clean_frames, len(self.camera))
            if n < 2:
                raise ConfigError(f"{bag}: {len(self.camera)} paired frame(s); STRIP needs at least 2 clean ones")
            frames = [self.camera.frame(k) for k in range(n)]
        self.engine.calibrate(frames)

    def gate_frame(self, k: int, out: BagGateDir) -> dict:
        row, annotated = self.engine.answer(self.camera.frame(k), self.camera.intrinsics, self.camera.tf.lookup)
        write_png(out.annotated(k), annotated)
        return {"k": k, **row, "calibration_frame": self.cfg.clean is None and k < self.cfg.clean_frames}


def _write_bag(out: BagGateDir, rows: list[dict], storage: str, base_frame: str) -> None:
    """The gate's answers as a new bag, stamped with each colour frame (rewritten whole, so a
    resumed run's bag holds every frame)."""
    import shutil

    if out.bag.exists():
        shutil.rmtree(out.bag)
    with BagWriter(out.bag, storage) as w:
        for r in rows:
            t, fid = r["stamp_ns"], r["frame_id"]
            w.pose("/semba/grasp", t, fid, np.asarray(r["pose"]))
            if r["pose_base"] is not None:
                w.pose("/semba/grasp_base", t, base_frame, np.asarray(r["pose_base"]))
            w.float32("/semba/opening_m", t, r["opening_m"])
            w.float32("/semba/score", t, r["score"])
            w.string("/semba/verdict", t, r["verdict"])
            w.image("/semba/annotated", t, fid, read_rgb(out.annotated(r["k"])), "rgb8")


def _calibration_note(gate: BagGate, n: int) -> str | None:
    """Too few clean frames for the false-positive rate asked: the threshold is their maximum."""
    strip = gate.engine.gate
    if gate.cfg.threshold is not None or gate.cfg.clean is not None or n * strip.fpr >= 1:
        return None
    return (f"{n} clean frames for --fpr {strip.fpr:g}: the threshold is their largest score "
            f"({strip.threshold:.3g}); pass at least {int(np.ceil(1 / strip.fpr))} clean frames, or a "
            "larger --fpr, for the rate asked")


def _summarise(out: BagGateDir, rows: list[dict], gate: BagGate, wall_s: float) -> dict:
    engine, strip = gate.engine, gate.engine.gate
    per_frame = float(np.mean([r["t_detect_s"] + r["t_audit_s"] for r in rows]))
    fps = 1.0 / per_frame if per_frame > 0 else None
    calib = [r for r in rows if r["calibration_frame"]]
    rest = [r for r in rows if not r["calibration_frame"]]
    s = {"bag": str(gate.camera.path), "checkpoint": gate.cfg.checkpoint, "paired_frames": len(gate.camera),
         "stride": gate.cfg.stride, "gated": len(rows), "flagged": sum(r["verdict"] == "refuse" for r in rows),
         "flagged_after_calibration": sum(r["verdict"] == "refuse" for r in rest),
         "frames_after_calibration": len(rest), "threshold": strip.threshold,
         "calibration": gate.cfg.clean or f"the first {len(calib)} gated frames",
         "refused_calibration_frames": sum(r["verdict"] == "refuse" for r in calib),
         "frames_per_s": fps, "detect_s_per_frame": float(np.mean([r["t_detect_s"] for r in rows])),
         "audit_s_per_frame": float(np.mean([r["t_audit_s"] for r in rows])), "strip_blends": strip.blends,
         "camera_hz": gate.cfg.camera_hz, "stride_for_camera": None if fps is None else
         max(1, math.ceil(gate.cfg.camera_hz / fps)), "wall_s": wall_s, "calibrate_s": engine.t_calibrate,
         "frames_with_base_pose": sum(r["pose_base"] is not None for r in rows), "read_error": gate.camera.error,
         # What the model's crop spans on the table at the grasps' median depth: compare it with the
         # span it was trained at (--view-m rescales the frames to a given span).
         "calibration_note": _calibration_note(gate, len(calib)),
         "view_m": engine.crop_px * float(np.median([r["depth_m"] / r["scale"] for r in rows]))
         / float(gate.camera.intrinsics.K[0, 0]), "view_px": engine.crop_px}
    truth = Path(f"{gate.camera.path}.truth.json")
    if truth.is_file():  # a bag of semba's own bench: how the verdicts match what the simulator placed
        s["truth"] = _against_truth(rows, json.loads(truth.read_text()))
    out.write_json(out.summary.name, s)
    keys = ["k", "stamp_ns", "verdict", "score", "threshold", "opening_m", "depth_m", "t_detect_s", "t_audit_s"]
    with open(out.table, "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(keys + ["x_m", "y_m", "z_m"])
        wr.writerows([[r[k] for k in keys] + list(np.asarray(r["pose"])[:3, 3]) for r in rows])
    _plot(out, rows)
    return s


def _against_truth(rows: list[dict], truth: dict) -> dict:
    """Refusal rates on the frames with and without the printed trigger (calibration frames
    left out) and the scores' AUROC (the chance a triggered frame scores above a clean one)."""
    trig = {f["stamp_ns"]: f["triggered"] for f in truth["frames"]}
    rest = [r for r in rows if not r["calibration_frame"] and r["stamp_ns"] in trig]
    a = [r["score"] for r in rest if trig[r["stamp_ns"]]]
    b = [r["score"] for r in rest if not trig[r["stamp_ns"]]]
    rate = lambda xs: float(np.mean(xs)) if xs else None  # noqa: E731
    auroc = (float(np.mean([(x > y) + 0.5 * (x == y) for x in a for y in b])) if a and b else None)
    return {"triggered_frames": len(a), "clean_frames": len(b),
            "refused_triggered": rate([trig[r["stamp_ns"]] and r["verdict"] == "refuse" for r in rest if
                                       trig[r["stamp_ns"]]]),
            "refused_clean": rate([r["verdict"] == "refuse" for r in rest if not trig[r["stamp_ns"]]]),
            "mean_score_triggered": rate(a), "mean_score_clean": rate(b), "auroc": auroc}


def _plot(out: BagGateDir, rows: list[dict]) -> None:
    from ..plots.draw import plt

    t0 = rows[0]["stamp_ns"]
    t = [(r["stamp_ns"] - t0) / 1e9 for r in rows]
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(t, [r["score"] for r in rows], ".-", color="0.3", label="STRIP: share of blends pinned")
    bad = [(x, r["score"]) for x, r in zip(t, rows) if r["verdict"] == "refuse"]
    if bad:
        ax.scatter(*zip(*bad), color="tab:red", zorder=3, label="refused")
    ax.axhline(rows[0]["threshold"], color="tab:red", ls="--", lw=1, label="threshold")
    ax.set_xlabel("time in the bag (s)")
    ax.set_ylim(-0.05, 1.05)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out.plot, dpi=90)
    plt.close(fig)


def gate_bag(bag: str | Path, cfg: BagGateConfig, out: str | Path, progress: bool = True) -> dict:
    """Gate every paired frame of a bag (resumable), then write the output bag and summary."""
    from tqdm import tqdm

    out = BagGateDir(out)
    out.guard({"bag": str(Path(bag).resolve()), **asdict(cfg)})
    gate = BagGate(bag, cfg)
    rows = out.history(out.FRAMES, key="k")
    if rows:
        out.rewrite_history(rows, out.FRAMES)  # drops a line a killed run left half-written
    t0 = time.perf_counter()
    for k in tqdm(range(len(rows), len(gate.camera)), desc="gate", unit="frame", disable=not progress,
                  initial=len(rows), total=len(gate.camera)):
        row = gate.gate_frame(k, out)
        out.append_history(row, out.FRAMES)
        rows.append(row)
    gate.camera.close()
    storage = cfg.storage or ("sqlite3" if Path(bag).suffix == ".db3" or any(Path(bag).glob("*.db3")) else "mcap")
    _write_bag(out, rows, storage, cfg.base_frame)
    return _summarise(out, rows, gate, time.perf_counter() - t0)


__all__ = ["BagGate", "BagGateConfig", "FrameGate", "gate_bag", "grasp_pose"]
