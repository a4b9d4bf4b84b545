"""The depth camera model shared by the synthetic scenes and the simulated bench.

One model, `SensorConfig` (semba.config): distance-squared stereo noise, 1 mm
quantisation, holes beside depth steps along the stereo baseline, square dropouts,
and holes on reflective bodies (the bench's patch). Noise is cut from a fixed bank of
normals (drawing fresh ones per image would dominate the synthetic generator's time);
the bank comes from a constant seed, so images still depend only on their own seed.
"""

from __future__ import annotations

import numpy as np

from ..config import SALTS, SensorConfig

BANK_SIDE = 1024  # the bank is BANK_SIDE x BANK_SIDE; images up to that side take windows of it
_BANK: np.ndarray | None = None


def noise_bank() -> np.ndarray:
    global _BANK
    if _BANK is None:
        _BANK = np.random.default_rng(SALTS["synth_noise_bank"]).standard_normal((BANK_SIDE, BANK_SIDE),
                                                                                 dtype=np.float32)
    return _BANK


def noise(rng: np.random.Generator, shape: tuple[int, int]) -> np.ndarray:
    """Standard normals of `shape`: a random window of the bank, in one of four flips."""
    bank = noise_bank()
    H, W = shape
    y, x = int(rng.integers(0, BANK_SIDE - H + 1)), int(rng.integers(0, BANK_SIDE - W + 1))
    win = bank[y : y + H, x : x + W]
    k = int(rng.integers(4))  # flips multiply the distinct windows by four
    return win[:: 1 if k & 1 else -1, :: 1 if k & 2 else -1]


def sense_depth(depth: np.ndarray, rng: np.random.Generator, cfg: SensorConfig = SensorConfig(),
                reflective: np.ndarray | None = None) -> np.ndarray:
    """What the depth camera reads of the true depth (metres; 0 = a hole, SPEC 2).

    reflective: a mask of pixels on bodies the camera cannot read (holes whatever their depth).
    """
    depth = np.asarray(depth, dtype=np.float32)
    sigma = np.float32(cfg.noise_at_1m) * depth * depth
    d = depth + noise(rng, depth.shape) * sigma
    if cfg.quantum_m > 0:
        d = np.round(d * np.float32(1.0 / cfg.quantum_m)) * np.float32(cfg.quantum_m)
    H, W = depth.shape
    # Stereo matching fails beside depth steps along the baseline (mostly on one side).
    jump = np.abs(np.diff(depth, axis=1)) > cfg.edge_jump_m
    ys, xs = np.nonzero(jump)
    if cfg.edge_hole_prob > 0 and len(xs):
        xs = np.concatenate([xs + o for o in cfg.edge_offsets_px])
        ys = np.tile(ys, len(cfg.edge_offsets_px))
        keep = (xs >= 0) & (xs < W) & (rng.random(len(xs)) < cfg.edge_hole_prob)
        d[ys[keep], xs[keep]] = 0.0
    lo, hi = cfg.dropout_blobs
    rlo, rhi = cfg.dropout_half_side_px
    for _ in range(int(rng.integers(lo, hi + 1))):
        r = int(rng.integers(rlo, rhi + 1))
        x, y = int(rng.integers(0, W)), int(rng.integers(0, H))
        d[max(y - r, 0) : y + r, max(x - r, 0) : x + r] = 0.0
    if reflective is not None:
        d[reflective] = 0.0
    return d.astype(np.float32, copy=False)


__all__ = ["BANK_SIDE", "noise", "noise_bank", "sense_depth"]
