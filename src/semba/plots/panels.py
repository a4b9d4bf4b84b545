"""Fig. 5-style panels: RGB, depth, quality, angle, width and the top grasp."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config import PostProcessConfig
from ..grasp import filter_maps
from .draw import depth_for_display, draw_grasps, plt, save_figure


def _input_images(x: np.ndarray):
    """RGB (for display) and depth channels back from a network input."""
    if x.shape[0] == 4:
        d, rgb = x[0], x[1:]
    elif x.shape[0] == 3:
        d, rgb = None, x
    else:
        d, rgb = x[0], None
    if rgb is not None:
        rgb = rgb.transpose(1, 2, 0)
        rgb = (rgb - rgb.min()) / max(float(rgb.max() - rgb.min()), 1e-6)
    return rgb, d


def prediction_panels(pred, title: str, out: str | Path, post_cfg: PostProcessConfig | None = None, truths=None):
    """One row: RGB with the top grasp (and labels), depth, quality, angle, width.

    post_cfg: the predictor's post-processing (its width scale turns the width map into pixels).
    """
    q, ang, wid = filter_maps(pred.maps[0], pred.maps[1], pred.maps[2], pred.maps[3], post_cfg or PostProcessConfig())
    rgb, d = _input_images(pred.x)
    fig, ax = plt.subplots(1, 5, figsize=(17, 3.8))
    base = rgb if rgb is not None else d
    ax[0].imshow(base, cmap=None if rgb is not None else "gray")
    draw_grasps(ax[0], truths if truths is not None else pred.truths, color="white", jaw_color="white", lw=0.6)
    draw_grasps(ax[0], pred.grasps[:1], color="lime", jaw_color="red", lw=1.8)
    ax[0].set_title("input, top grasp (labels white)")
    if d is not None:
        ax[1].imshow(d, cmap="viridis")
        ax[1].set_title("depth (normalised)")
    else:
        ax[1].set_axis_off()
    im = ax[2].imshow(q, cmap="jet", vmin=0, vmax=1)
    ax[2].set_title("quality")
    fig.colorbar(im, ax=ax[2], fraction=0.046)
    im = ax[3].imshow(ang, cmap="hsv", vmin=-np.pi / 2, vmax=np.pi / 2)
    ax[3].set_title("angle (rad)")
    fig.colorbar(im, ax=ax[3], fraction=0.046)
    im = ax[4].imshow(wid, cmap="jet", vmin=0)
    ax[4].set_title("width (px)")
    fig.colorbar(im, ax=ax[4], fraction=0.046)
    fig.suptitle(title)
    save_figure(fig, ax, out)
    return out


__all__ = ["depth_for_display", "prediction_panels"]
