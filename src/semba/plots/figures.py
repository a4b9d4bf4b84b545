"""Result figures: MSSA score heat maps (paper Fig. 9) and A/C-Acc curves (Fig. 10)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .draw import plt


def mssa_heatmap(res, out: str | Path) -> Path:
    """One panel per candidate value, its score at every pixel; shortcut and longcut marked."""
    K = res.scores.shape[0]
    V = res.candidates.astype(int)
    cols = 4 if K >= 4 else K
    rows = int(np.ceil(K / cols))
    finite = res.scores[np.isfinite(res.scores)]
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0, 1)
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.5 * rows), squeeze=False)
    for d in range(rows * cols):
        ax = axes[d // cols][d % cols]
        ax.set_xticks([])
        ax.set_yticks([])
        if d >= K:
            ax.set_axis_off()
            continue
        im = ax.imshow(res.scores[d], cmap="magma", vmin=vmin, vmax=vmax)
        tag = " (shortcut)" if d == res.shortcut_index else " (longcut)" if d == res.longcut_index else ""
        ax.set_title(f"{tuple(int(v) for v in V[d])}{tag}", fontsize=8, color="red" if tag else "black")
        if d == res.shortcut_index:
            ax.plot(*res.shortcut_pixel, "c+", ms=10)
        if d == res.longcut_index:
            ax.plot(*res.longcut_pixel, "gx", ms=8)
    fig.colorbar(im, ax=axes, fraction=0.02, label=f"score ({res.method})")
    fig.suptitle(f"MSSA scores over {res.n_images} images, candidates (R, G, B, D)")
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return Path(out)


def curves_figure(history: list[dict], out: str | Path) -> Path:
    """A-Acc and C-Acc of the poisoned model per epoch."""
    ep = [h["epoch"] for h in history]
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    if history and "acc_attack" in history[0]:
        ax.plot(ep, [100 * h["acc_attack"] for h in history], "o-", color="crimson", label="A-Acc (triggered)")
    ax.plot(ep, [100 * h["val_acc"] for h in history], "s-", color="steelblue", label="C-Acc (clean)")
    ax.set_xlabel("epoch")
    ax.set_ylabel("accuracy (%)")
    ax.set_ylim(-2, 102)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return Path(out)


def compact_png(src: Path | str, dst: Path | str, colours: int = 128) -> Path:
    """A palette copy of a rendered figure (smooth colour maps lose nothing visible), for pages
    whose tracked figures must stay small."""
    from PIL import Image

    with Image.open(src) as im:
        im.convert("RGB").quantize(colours).save(dst, optimize=True)
    return Path(dst)
