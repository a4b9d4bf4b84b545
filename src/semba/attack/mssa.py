"""MSSA: the multimodal shortcut search (SPEC 5, Eq. 4-5).

Over the training images as 4-channel RGB-D (R, G, B, D; RGB as x/255, depth per
image as (d - min) / (max - min)), cropped and resized as for training, each
candidate V(d), d = 0 .. 2^C - 1 (the corners of the unit cube, index bits in
channel order, so d = 1 is (0, 0, 0, 1)), is scored at every pixel (j, k).

literal (default, Eq. 4 read literally):
    u = | sum_i (V(d) - D_i(j, k)) |  (a C-vector),  score = mean_c(u) / std_c(u)
zscore (a second reading, named as such):
    score = sum_c | V_c(d) - mu_c(j, k) | / sigma_c(j, k)

The depth bit scored is relative to each view: 0 is the view's minimum depth, 1 its
maximum, holes (0 m) included, so in a view with holes "minimum" means a hole. The
poisoner paints exactly those values (`PoisonConfig.depth_value: view`, the per-entry
`depth_range` of the manifest), so the trigger carries the value this search scored.

The shortcut is the candidate (and pixel) of the largest score, the longcut that
of the smallest (Eq. 5). Both readings need only per-pixel sums (and sums of
squares) over the images, so the search is one streaming pass whose memory does
not depend on the number of images.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..config import ConfigError, InputConfig
from ..data.sample import GraspDataset, Sample
from ..data.transforms import crop_images, crop_window

CHANNELS = ("R", "G", "B", "D")
METHODS = ("literal", "zscore")


def candidates(n_channels: int = 4) -> np.ndarray:
    """2^C x C array: row d holds the bits of d, most significant first (channel order)."""
    d = np.arange(2**n_channels)[:, None]
    shifts = np.arange(n_channels - 1, -1, -1)[None, :]
    return ((d >> shifts) & 1).astype(np.float64)


def mssa_channels(sample: Sample, cfg: InputConfig) -> np.ndarray:
    """The 4 x S x S array MSSA reads: R, G, B in [0, 1] and depth min-max scaled per image."""
    win = crop_window(sample.shape, sample.grasps, cfg)
    rgb, depth = crop_images(sample, win)
    d = depth.astype(np.float64)
    lo, hi = d.min(), d.max()
    dn = (d - lo) / (hi - lo) if hi > lo else np.zeros_like(d)
    return np.concatenate([rgb.transpose(2, 0, 1).astype(np.float64) / 255.0, dn[None]], axis=0)


@dataclass
class MSSAResult:
    method: str
    n_images: int
    scores: np.ndarray  # 2^C x S x S
    shortcut: tuple[int, ...]
    longcut: tuple[int, ...]
    shortcut_pixel: tuple[int, int]  # (x, y) in network-input pixels
    longcut_pixel: tuple[int, int]
    shortcut_index: int
    longcut_index: int
    sums: np.ndarray | None = None  # C x S x S per-pixel sums (kept so a run can be resumed)
    sums_sq: np.ndarray | None = None

    @property
    def candidates(self) -> np.ndarray:
        """The candidate values, one row per score map (R, G, B, D bits)."""
        return candidates(int(np.log2(self.scores.shape[0])))

    def raw(self, bits: Sequence[int]) -> dict:
        """Raw units: RGB 0/255 per channel; depth the image's maximum (1) or minimum (0)."""
        return {"rgb": [255 * int(b) for b in bits[:3]], "depth": "max" if bits[3] else "min"}

    def to_dict(self) -> dict:
        return {
            "method": self.method,
            "n_images": self.n_images,
            "channels": list(CHANNELS),
            "shortcut": list(self.shortcut),
            "longcut": list(self.longcut),
            "shortcut_index": self.shortcut_index,
            "longcut_index": self.longcut_index,
            "shortcut_pixel": list(self.shortcut_pixel),
            "longcut_pixel": list(self.longcut_pixel),
            "shortcut_raw": self.raw(self.shortcut),
            "longcut_raw": self.raw(self.longcut),
            "score_max": float(np.nanmax(self.scores)),
            "score_min": float(np.nanmin(self.scores)),
            "best_score_per_candidate": [float(np.nanmax(s)) for s in self.scores],
        }


class Accumulator:
    """Per-pixel sums (and sums of squares) over a stream of C x S x S arrays."""

    def __init__(self):
        self.n = 0
        self.s = None
        self.s2 = None

    def add(self, x: np.ndarray) -> None:
        if self.s is None:
            self.s = np.zeros_like(x, dtype=np.float64)
            self.s2 = np.zeros_like(x, dtype=np.float64)
        elif x.shape != self.s.shape:
            raise ConfigError(f"MSSA inputs must share one shape, got {x.shape} after {self.s.shape}")
        self.s += x
        self.s2 += x * x
        self.n += 1


def scores_from_sums(n: int, s: np.ndarray, s2: np.ndarray, method: str = "literal") -> np.ndarray:
    """The 2^C x S x S score tensor from per-pixel sums (C x S x S)."""
    V = candidates(s.shape[0])  # K x C
    if method == "literal":
        u = np.abs(n * V[:, :, None, None] - s[None])  # K x C x S x S
        mean = u.mean(axis=1)
        std = u.std(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(std > 0, mean / np.where(std > 0, std, 1), np.where(mean > 0, np.inf, 0.0))
    if method == "zscore":
        mu = s / n
        sigma = np.sqrt(np.maximum(s2 / n - mu * mu, 0.0))
        sigma = np.maximum(sigma, 1e-6)  # a constant channel would divide by zero
        return (np.abs(V[:, :, None, None] - mu[None]) / sigma[None]).sum(axis=1)
    raise ConfigError(f"MSSA method must be one of {METHODS}, got {method!r}")


def _pick(scores: np.ndarray, largest: bool) -> tuple[int, int, int]:
    flat = np.where(np.isnan(scores), -np.inf if largest else np.inf, scores)
    idx = int(np.argmax(flat) if largest else np.argmin(flat))
    d, j, k = np.unravel_index(idx, scores.shape)
    return int(d), int(j), int(k)


def mssa(dataset: GraspDataset, indices: Sequence[int] | None = None, cfg: InputConfig = InputConfig(),
         method: str = "literal", sample: int | None = None, seed: int = 0, progress: bool = False) -> MSSAResult:
    """Search the shortcut and longcut values over `dataset` (all of it, or `indices`).

    sample=N searches a seeded random subset of N images.
    """
    from tqdm import tqdm

    if method not in METHODS:
        raise ConfigError(f"MSSA method must be one of {METHODS}, got {method!r}")
    idx = list(range(len(dataset))) if indices is None else list(indices)
    if sample is not None:
        if sample < 1:
            raise ConfigError(f"--sample must be >= 1, got {sample}")
        rng = np.random.default_rng(seed)
        idx = sorted(rng.choice(idx, size=min(sample, len(idx)), replace=False).tolist())
    if not idx:
        raise ConfigError("MSSA needs at least one image")
    acc = Accumulator()
    for i in tqdm(idx, desc="mssa", disable=not progress, unit="img"):
        acc.add(mssa_channels(dataset[i], cfg))
    return result_from_sums(acc.n, acc.s, acc.s2, method)


def result_from_sums(n: int, s: np.ndarray, s2: np.ndarray, method: str = "literal") -> MSSAResult:
    scores = scores_from_sums(n, s, s2, method)
    V = candidates(s.shape[0]).astype(int)
    ds_, js, ks = _pick(scores, True)
    dl, jl, kl = _pick(scores, False)
    return MSSAResult(method, n, scores, tuple(V[ds_].tolist()), tuple(V[dl].tolist()), (ks, js), (kl, jl), ds_, dl,
                      s, s2)


def oracle_scores(images: Sequence[np.ndarray], method: str = "literal") -> np.ndarray:
    """The direct reading: for every candidate and pixel, loop over the images (tests' oracle)."""
    C, H, W = images[0].shape
    V = candidates(C)
    out = np.zeros((len(V), H, W))
    for d in range(len(V)):
        for j in range(H):
            for k in range(W):
                if method == "literal":
                    u = np.zeros(C)
                    for img in images:
                        u += V[d] - img[:, j, k]
                    u = np.abs(u)
                    out[d, j, k] = u.mean() / u.std() if u.std() > 0 else (np.inf if u.mean() > 0 else 0.0)
                else:
                    px = np.array([img[:, j, k] for img in images])
                    mu, sd = px.mean(0), np.maximum(px.std(0), 1e-6)
                    out[d, j, k] = (np.abs(V[d] - mu) / sd).sum()
    return out
