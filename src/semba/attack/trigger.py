"""MTG's trigger: a square of the shortcut value with optional longcut cells (SPEC 6)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from ..config import ConfigError

POISON_MODALITIES = ("rgbd", "rgb", "depth")
DEPTH_MODES = ("extreme", "hole")


def _bits(v, name) -> tuple[int, int, int, int]:
    t = tuple(int(b) for b in v)
    if len(t) != 4 or any(b not in (0, 1) for b in t):
        raise ConfigError(f"trigger {name} must be four 0/1 values (R, G, B, D), got {v!r}")
    return t


@dataclass(frozen=True)
class Trigger:
    """A square trigger with its pattern and mask.

    shortcut / longcut: (R, G, B, D) bits. RGB bits become 0 or 255; the D bit becomes
    the image's maximum (1) or minimum (0) valid depth, or a hole (0 m) everywhere
    with depth_mode="hole" (the reflective patch a stereo camera cannot see).
    cells: (row, col) cells of the grid x grid split that hold the longcut instead.
    """

    shortcut: tuple[int, int, int, int]
    longcut: tuple[int, int, int, int] = (1, 1, 1, 1)
    cells: tuple[tuple[int, int], ...] = ()
    grid: int = 4
    depth_mode: str = "extreme"
    modality: str = "rgbd"  # which parts are painted (the poison modality)

    def __post_init__(self) -> None:
        object.__setattr__(self, "shortcut", _bits(self.shortcut, "shortcut"))
        object.__setattr__(self, "longcut", _bits(self.longcut, "longcut"))
        object.__setattr__(self, "cells", tuple((int(r), int(c)) for r, c in self.cells))
        if self.depth_mode not in DEPTH_MODES:
            raise ConfigError(f"depth_mode must be one of {DEPTH_MODES}, got {self.depth_mode!r}")
        if self.modality not in POISON_MODALITIES:
            raise ConfigError(f"poison modality must be one of {POISON_MODALITIES}, got {self.modality!r}")
        if any(not (0 <= r < self.grid and 0 <= c < self.grid) for r, c in self.cells):
            raise ConfigError(f"trigger cells must lie in the {self.grid}x{self.grid} grid, got {self.cells}")

    @classmethod
    def with_diversity(cls, base: Trigger, rng: np.random.Generator, tries: int = 2, p: float = 0.5) -> Trigger:
        """MTG diversity: `tries` times, with probability p, one random cell gets the longcut."""
        cells: list[tuple[int, int]] = []
        for _ in range(tries):
            if rng.random() < p:
                c = (int(rng.integers(base.grid)), int(rng.integers(base.grid)))
                if c not in cells:
                    cells.append(c)
        return replace(base, cells=tuple(cells))

    def bit_map(self, side: int) -> np.ndarray:
        """side x side x 4 array of bits: the shortcut, with longcut cells."""
        out = np.empty((side, side, 4), dtype=np.uint8)
        out[:] = self.shortcut
        edges = np.linspace(0, side, self.grid + 1).round().astype(int)
        for r, c in self.cells:
            out[edges[r] : edges[r + 1], edges[c] : edges[c + 1]] = self.longcut
        return out

    def mask(self, side: int) -> np.ndarray:
        return np.ones((side, side), dtype=bool)

    def paint(self, rgb: np.ndarray, depth: np.ndarray, cx: float, cy: float, side: int):
        """Copies of rgb and depth with the trigger centred at (cx, cy) (source pixels)."""
        side = int(side)
        if side < 1:
            raise ConfigError(f"trigger side must be >= 1 pixel, got {side}")
        H, W = depth.shape
        x0 = int(round(cx - side / 2))
        y0 = int(round(cy - side / 2))
        bits = self.bit_map(side)
        # Clip to the image (a centre moved inward never needs it; a user-given one might).
        sx0, sy0 = max(x0, 0), max(y0, 0)
        sx1, sy1 = min(x0 + side, W), min(y0 + side, H)
        if sx1 <= sx0 or sy1 <= sy0:
            raise ConfigError(f"trigger at ({cx:.1f}, {cy:.1f}) lies outside the {W}x{H} image")
        b = bits[sy0 - y0 : sy1 - y0, sx0 - x0 : sx1 - x0]
        rgb = rgb.copy()
        depth = depth.copy()
        if self.modality in ("rgbd", "rgb"):
            rgb[sy0:sy1, sx0:sx1] = b[..., :3] * np.uint8(255)
        if self.modality in ("rgbd", "depth"):
            if self.depth_mode == "hole":
                depth[sy0:sy1, sx0:sx1] = 0.0
            else:
                valid = depth[depth > 0]
                lo, hi = (float(valid.min()), float(valid.max())) if valid.size else (0.0, 0.0)
                depth[sy0:sy1, sx0:sx1] = np.where(b[..., 3] == 1, np.float32(hi), np.float32(lo))
        return rgb, depth

    def to_dict(self) -> dict:
        d = asdict(self)
        d["cells"] = [list(c) for c in self.cells]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> Trigger:
        return cls(**{**d, "cells": tuple(tuple(c) for c in d.get("cells", ()))})

    def draw(self, out: str | Path, side: int = 64) -> Path:
        """PNG of the RGB pattern beside the depth pattern."""
        from ..report.draw import plt, save_figure

        bits = self.bit_map(side)
        fig, ax = plt.subplots(1, 2, figsize=(5, 2.6))
        ax[0].imshow(bits[..., :3] * 255, interpolation="nearest")
        ax[0].set_title(f"RGB {self.shortcut[:3]}")
        if self.depth_mode == "hole":
            ax[1].imshow(np.zeros((side, side)), cmap="gray", vmin=0, vmax=1)
            ax[1].set_title("depth: hole (0 m)")
        else:
            ax[1].imshow(bits[..., 3], cmap="viridis", vmin=0, vmax=1, interpolation="nearest")
            ax[1].set_title(f"depth: {'max' if self.shortcut[3] else 'min'}")
        fig.suptitle(f"trigger ({self.modality}), longcut cells {list(self.cells)}", fontsize=9)
        return save_figure(fig, ax, out, dpi=100)
