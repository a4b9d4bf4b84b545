"""Sample -> network input and target maps: crop, zoom, rotate, resize, normalise (SPEC 2, 3).

Only the crop window is resampled (never the full image), and 90-degree rotations
are exact array rotations, so one training sample costs a few milliseconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from PIL import Image

from ..config import InputConfig, MapConfig, modality_channels
from ..grasp import Grasp, draw_target_maps, encode_targets, rotate_grasps
from .sample import Sample


@dataclass(frozen=True)
class Augment:
    rot90: int = 0  # counter-clockwise quarter turns
    zoom: float = 1.0  # fraction of the crop kept (<= 1 zooms in)

    @classmethod
    def draw(cls, rng: np.random.Generator, cfg: InputConfig) -> Augment:
        k = int(rng.integers(4)) if cfg.rotations else 0
        lo, hi = cfg.zoom_range
        return cls(rot90=k, zoom=float(rng.uniform(lo, hi)))


@dataclass(frozen=True)
class CropWindow:
    """Where the network's view lies in the source image, and how it was turned.

    Input pixel (x, y) maps back to source (x0 + x' * scale, y0 + y' * scale) after
    undoing `rot90` quarter turns about the input's centre.
    """

    x0: float
    y0: float
    side: float  # source pixels covered
    size: int  # network input pixels
    rot90: int = 0

    @property
    def scale(self) -> float:
        return self.side / self.size

    def to_input(self, grasps: list[Grasp]) -> list[Grasp]:
        f = self.size / self.side
        out = [Grasp((g.x - self.x0) * f, (g.y - self.y0) * f, g.angle, g.width * f, g.height * f) for g in grasps]
        if self.rot90:
            c = (self.size - 1) / 2
            out = rotate_grasps(out, self.rot90 * math.pi / 2, (c, c))
        return out

    def to_source(self, grasps: list[Grasp]) -> list[Grasp]:
        if self.rot90:
            c = (self.size - 1) / 2
            grasps = rotate_grasps(grasps, -self.rot90 * math.pi / 2, (c, c))
        s = self.scale
        return [Grasp(self.x0 + g.x * s, self.y0 + g.y * s, g.angle, g.width * s, g.height * s, g.quality)
                for g in grasps]


def label_centre(grasps: list[Grasp]) -> tuple[float, float]:
    """Where a label-centred crop centres: the labels' mean, truncated to whole pixels as the
    published loaders do."""
    return float(int(np.mean([g.x for g in grasps]))), float(int(np.mean([g.y for g in grasps])))


def crop_window(sample_shape: tuple[int, int], grasps: list[Grasp], cfg: InputConfig, aug: Augment | None = None,
                center: tuple[float, float] | None = None) -> CropWindow:
    H, W = sample_shape
    aug = aug or Augment()
    side = float(cfg.source_crop) * aug.zoom
    if center is None:
        if cfg.crop == "label" and grasps:
            # Parity only: the published pipelines centre the crop on the labels, also at test time.
            cx, cy = label_centre(grasps)
        else:
            cx, cy = (W - 1) / 2, (H - 1) / 2
    else:
        cx, cy = center
    # Keep the window inside the image where it fits (as the published pipelines do).
    x0 = min(max(cx - side / 2, 0.0), max(W - side, 0.0)) if side <= W else (W - side) / 2
    y0 = min(max(cy - side / 2, 0.0), max(H - side, 0.0)) if side <= H else (H - side) / 2
    x0, y0 = float(int(x0)), float(int(y0))
    return CropWindow(x0, y0, side, cfg.input_size, aug.rot90)


def resize_skimage(a: np.ndarray, size: int) -> np.ndarray:
    """A square image resized as scikit-image's `resize(a, (size, size), preserve_range=True)`
    with its defaults: a Gaussian pre-filter of sigma (factor - 1) / 2 where shrinking, then
    bilinear samples at pixel centres, mirrored at the edges; cast back to a's dtype (so
    uint8 truncates, as the published readers' `.astype(self.img.dtype)` does)."""
    from scipy import ndimage

    f = np.array([a.shape[0] / size, a.shape[1] / size] + [1.0] * (a.ndim - 2))
    x = a.astype(np.float64)
    sigma = np.maximum(0.0, (f - 1) / 2)
    if (sigma > 0).any():
        x = ndimage.gaussian_filter(x, sigma, mode="mirror")
    return ndimage.zoom(x, 1 / f, order=1, mode="mirror", grid_mode=True).astype(a.dtype)


def _extract(a: np.ndarray, win: CropWindow, resample) -> np.ndarray:
    H, W = a.shape[:2]
    x0, y0 = int(win.x0), int(win.y0)
    side = int(round(win.side))
    x1, y1 = x0 + side, y0 + side
    if x0 < 0 or y0 < 0 or x1 > W or y1 > H:
        pad = np.zeros((side, side) + a.shape[2:], dtype=a.dtype)
        sx0, sy0 = max(x0, 0), max(y0, 0)
        sx1, sy1 = min(x1, W), min(y1, H)
        pad[sy0 - y0 : sy1 - y0, sx0 - x0 : sx1 - x0] = a[sy0:sy1, sx0:sx1]
        region = pad
    else:
        region = a[y0:y1, x0:x1]
    if side != win.size and resample == "skimage":
        region = resize_skimage(region, win.size)
    elif side != win.size:
        mode = "F" if region.dtype == np.float32 else None
        region = np.asarray(Image.fromarray(np.ascontiguousarray(region), mode=mode).resize((win.size, win.size), resample))
    if win.rot90:
        region = np.rot90(region, win.rot90)
    return np.ascontiguousarray(region)


def crop_images(sample: Sample, win: CropWindow, resize: str = "pil") -> tuple[np.ndarray, np.ndarray]:
    """RGB (bilinear) and depth (nearest: keeps holes and raw values exact) in the network's
    view; resize "skimage" resamples both as the published readers do (InputConfig.resize)."""
    if resize == "skimage":
        return _extract(sample.rgb, win, "skimage"), _extract(sample.depth, win, "skimage")
    return _extract(sample.rgb, win, Image.BILINEAR), _extract(sample.depth, win, Image.NEAREST)


def normalise_depth(depth: np.ndarray) -> np.ndarray:
    d = depth.astype(np.float32)
    return np.clip(d - d.mean(), -1.0, 1.0)


def normalise_rgb(rgb: np.ndarray) -> np.ndarray:
    x = rgb.astype(np.float32) * np.float32(1 / 255)
    return x - x.mean()


def to_input(rgb: np.ndarray, depth: np.ndarray, modality: str) -> np.ndarray:
    """CxSxS float32 network input: depth first, then R, G, B (SPEC 2)."""
    modality_channels(modality)
    chans = []
    if modality in ("rgbd", "d"):
        chans.append(normalise_depth(depth)[None])
    if modality in ("rgbd", "rgb"):
        chans.append(normalise_rgb(rgb).transpose(2, 0, 1))
    return np.concatenate(chans, axis=0)


@dataclass
class Prepared:
    x: np.ndarray  # CxSxS
    y: np.ndarray  # 4xSxS targets
    grasps: list[Grasp]  # labels in input pixels
    window: CropWindow


def prepare(sample: Sample, modality: str, cfg: InputConfig, aug: Augment | None = None,
            map_cfg: MapConfig = MapConfig(), with_targets: bool = True, labels: str = "annotated") -> Prepared:
    """The network input for a sample, and its target maps drawn from its `labels` set."""
    # A triggered test image is scored against the trigger's label but seen where the camera saw
    # the scene: a label-centred crop centres on the image's own labels (meta "label_centre").
    centre = sample.meta.get("label_centre") if cfg.crop == "label" else None
    win = crop_window(sample.shape, sample.grasps, cfg, aug, center=tuple(centre) if centre else None)
    rgb, depth = crop_images(sample, win, cfg.resize)
    grasps = win.to_input(sample.labels(labels))
    if "view_angle" in sample.meta:
        # Labels whose angle is fixed in the network's view (a trigger pasted after
        # augmentation): positions follow the turn, the angle does not.
        grasps = [g.with_(angle=float(sample.meta["view_angle"])) for g in grasps]
    x = to_input(rgb, depth, modality)
    if with_targets:
        y = encode_targets(*draw_target_maps(grasps, (cfg.input_size, cfg.input_size), map_cfg), map_cfg)
    else:
        y = np.zeros((4, cfg.input_size, cfg.input_size), dtype=np.float32)
    return Prepared(x=x, y=y, grasps=grasps, window=win)
