"""Figures a person looks at: images with grasps, maps, panels."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: figures are written to files
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..grasp import Grasp  # noqa: E402


def draw_grasps(ax, grasps: Sequence[Grasp], color="lime", jaw_color="red", lw=1.2, max_n: int | None = None):
    """Rectangles with the jaws (corner 1-2 and 3-0 edges) in a second colour."""
    for g in list(grasps)[: max_n or len(grasps)]:
        r = g.to_rect()
        closed = np.vstack([r, r[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color=color, lw=lw)
        for a, b in ((1, 2), (3, 0)):
            ax.plot([r[a, 0], r[b, 0]], [r[a, 1], r[b, 1]], color=jaw_color, lw=lw * 1.5)


def save_figure(fig, axes, out: str | Path, dpi: int = 90) -> Path:
    """Image panels: no ticks, tight layout, written (folders made) and closed."""
    for a in np.ravel(axes):
        a.set_xticks([])
        a.set_yticks([])
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return Path(out)


def depth_for_display(depth: np.ndarray) -> np.ndarray:
    d = np.asarray(depth, dtype=np.float32)
    valid = d > 0
    if not valid.any():
        return np.zeros_like(d)
    lo, hi = np.percentile(d[valid], [1, 99])
    return np.where(valid, np.clip((d - lo) / max(hi - lo, 1e-6), 0, 1), np.nan)


def sample_figure(rgb: np.ndarray, depth: np.ndarray, grasps: Sequence[Grasp], title: str = "", out: str | Path | None = None):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    axes[0].imshow(rgb)
    draw_grasps(axes[0], grasps)
    axes[0].set_title(f"RGB, {len(grasps)} grasps")
    cmap = plt.get_cmap("viridis").with_extremes(bad="black")
    im = axes[1].imshow(depth_for_display(depth), cmap=cmap)
    draw_grasps(axes[1], grasps)
    axes[1].set_title("depth (black: no reading)")
    fig.colorbar(im, ax=axes[1], fraction=0.035, label="relative depth (near -> far)")
    for a in axes:
        a.set_axis_off()
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=110)
        plt.close(fig)
    return fig
