"""Network output maps -> ranked grasps (SPEC 2)."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from ..config import PostProcessConfig
from .geometry import Grasp


def filter_maps(q, cos2, sin2, width, cfg: PostProcessConfig = PostProcessConfig()):
    """Smoothed quality, angle (radians) and width (pixels) maps from raw outputs (HxW each)."""
    q = np.asarray(q, dtype=np.float64)
    ang = np.arctan2(np.asarray(sin2, dtype=np.float64), np.asarray(cos2, dtype=np.float64)) / 2.0
    wid = np.asarray(width, dtype=np.float64) * cfg.width_scale_px
    m = cfg.filter_mode
    if cfg.quality_sigma > 0:
        q = ndimage.gaussian_filter(q, cfg.quality_sigma, mode=m)
    if cfg.angle_sigma > 0:
        ang = ndimage.gaussian_filter(ang, cfg.angle_sigma, mode=m)
    if cfg.width_sigma > 0:
        wid = ndimage.gaussian_filter(wid, cfg.width_sigma, mode=m)
    return q, ang, wid


def find_peaks(q: np.ndarray, min_distance: int, threshold: float, num: int,
               exclude_border: bool = False) -> list[tuple[int, int]]:
    """Local maxima of q above threshold, strongest first, at least min_distance apart (rows, cols);
    with exclude_border, none within min_distance of the edge."""
    size = 2 * min_distance + 1
    mx = ndimage.maximum_filter(q, size=size, mode="constant", cval=-np.inf)
    keep = (q == mx) & (q > threshold)
    if exclude_border:
        b = min_distance
        inner = np.zeros_like(keep)
        inner[b:q.shape[0] - b, b:q.shape[1] - b] = True
        keep &= inner
    cand = np.argwhere(keep)
    if len(cand) == 0:
        return []
    order = np.argsort(-q[cand[:, 0], cand[:, 1]], kind="stable")
    chosen: list[tuple[int, int]] = []
    for r, c in cand[order]:
        # Plateaus give several equal maxima: keep the first, drop its neighbours (Chebyshev).
        if all(max(abs(r - r2), abs(c - c2)) > min_distance for r2, c2 in chosen):
            chosen.append((int(r), int(c)))
            if len(chosen) >= num:
                break
    return chosen


def maps_to_grasps(q, cos2, sin2, width, cfg: PostProcessConfig = PostProcessConfig(), num: int | None = None):
    """Ranked grasps (best first) from raw output maps; each carries its filtered quality."""
    qf, ang, wid = filter_maps(q, cos2, sin2, width, cfg)
    n = num or cfg.num_grasps
    peaks = find_peaks(qf, cfg.min_distance, cfg.threshold, n, cfg.exclude_border)
    if not peaks and cfg.fallback_to_max:
        r, c = np.unravel_index(int(np.argmax(qf)), qf.shape)
        peaks = [(int(r), int(c))]
    out = []
    for r, c in peaks:
        w = float(max(wid[r, c], 0.0))
        out.append(Grasp(x=float(c), y=float(r), angle=float(ang[r, c]), width=w, height=w * cfg.height_ratio,
                         quality=float(qf[r, c])))
    return out
