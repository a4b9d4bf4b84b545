"""Depth-sensor realism: the simulated camera is not a perfect depth oracle.

Stereo depth noise grows with distance squared; depth edges lose readings; stereo
matching drops patches; reflective surfaces return nothing (0 = a hole, SPEC 2).
"""

from __future__ import annotations

import numpy as np

from .config import SensorConfig


def sense(true_depth: np.ndarray, seg: np.ndarray, reflective_ids: list[int], cfg: SensorConfig,
          rng: np.random.Generator) -> np.ndarray:
    d = true_depth.astype(np.float32).copy()
    H, W = d.shape
    if cfg.noise_at_1m > 0:
        d += (rng.standard_normal(d.shape) * cfg.noise_at_1m * d * d).astype(np.float32)
    if cfg.quantum_m > 0:
        d = np.round(d / cfg.quantum_m) * np.float32(cfg.quantum_m)
    holes = np.zeros((H, W), dtype=bool)
    if cfg.edge_hole_prob > 0:
        gx = np.abs(np.diff(true_depth, axis=1, prepend=true_depth[:, :1]))
        gy = np.abs(np.diff(true_depth, axis=0, prepend=true_depth[:1]))
        edge = np.maximum(gx, gy) > cfg.edge_jump_m
        holes |= edge & (rng.random((H, W)) < cfg.edge_hole_prob)
    lo, hi = cfg.dropout_blobs
    yy, xx = np.mgrid[0:H, 0:W]
    for _ in range(int(rng.integers(lo, hi + 1))):
        r = rng.uniform(*cfg.dropout_radius_px)
        cy, cx = rng.uniform(0, H), rng.uniform(0, W)
        holes |= (yy - cy) ** 2 + (xx - cx) ** 2 < r * r
    if reflective_ids:
        holes |= np.isin(seg, reflective_ids)
    d[holes] = 0.0
    return d.astype(np.float32)
