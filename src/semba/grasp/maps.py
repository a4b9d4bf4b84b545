"""Target maps from grasp rectangles (SPEC 2: the centre-third convention)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..config import MapConfig
from .geometry import Grasp
from .metric import raster_mask


def draw_target_maps(
    grasps: Sequence[Grasp], shape: tuple[int, int], cfg: MapConfig = MapConfig()
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quality, angle and width maps (HxW float32 each) for the given grasps.

    Each rectangle is drawn shortened to `cfg.shorten` of its opening along the closing
    axis; inside it quality = 1, angle = the grasp's angle and width = its opening in
    pixels (the unshortened one). Later rectangles overwrite earlier ones.
    """
    h, w = shape
    pos = np.zeros(shape, dtype=np.float32)
    ang = np.zeros(shape, dtype=np.float32)
    wid = np.zeros(shape, dtype=np.float32)
    for g in grasps:
        small = replace(g, width=g.width * cfg.shorten)
        m, x0, y0 = raster_mask(small.to_rect(), shape=(h, w))
        if m.size == 0:
            continue
        sl = (slice(y0, y0 + m.shape[0]), slice(x0, x0 + m.shape[1]))
        pos[sl][m] = 1.0
        ang[sl][m] = g.angle
        wid[sl][m] = g.width
    return pos, ang, wid


def encode_targets(pos: np.ndarray, ang: np.ndarray, wid: np.ndarray, cfg: MapConfig = MapConfig()) -> np.ndarray:
    """Stack the four network targets: quality, cos 2a, sin 2a, width / width_scale (4xHxW)."""
    cos, sin = np.cos(2 * ang), np.sin(2 * ang)
    if cfg.masked_angles:
        cos, sin = cos * pos, sin * pos
    return np.stack([pos, cos, sin, np.clip(wid, 0, cfg.width_scale_px) / cfg.width_scale_px]).astype(np.float32)
