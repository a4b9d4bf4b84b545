"""What a defender's eye sees: how far each poisoned training view is from its clean original.

Per poisoned image of D', in the victim's view (the crop the network sees, before
augmentation): the L2 norm of the difference (RGB in [0, 1] units, depth in metres), the
PSNR and the SSIM (scikit-image's, RGB over 255 levels, depth over the view's own range), and
the trigger's share of the view's area. A small patch with a high PSNR and an SSIM near 1 is
what a person scrolling through the training set would pass over.
"""

from __future__ import annotations

import numpy as np

from ..data.transforms import crop_images, crop_window


def view_similarity(clean, poisoned, input_cfg) -> dict:
    """L2, PSNR and SSIM of one poisoned sample's view against its clean original, RGB and depth."""
    from skimage.metrics import peak_signal_noise_ratio, structural_similarity

    win = crop_window(clean.shape, clean.grasps, input_cfg)  # the view poisoning placed the trigger in
    rc, dc = crop_images(clean, win, input_cfg.resize)
    rp, dp = crop_images(poisoned, win, input_cfg.resize)
    out = {}
    for name, a, b, rng in (("rgb", rc.astype(np.float64) / 255, rp.astype(np.float64) / 255, 1.0),
                            ("depth", dc.astype(np.float64), dp.astype(np.float64), None)):
        span = rng if rng is not None else float(max(a.max(), b.max()) - min(a.min(), b.min())) or 1.0
        out[f"l2_{name}"] = float(np.sqrt(((a - b) ** 2).sum()))
        out[f"psnr_{name}_db"] = float(peak_signal_noise_ratio(a, b, data_range=span)) if not np.array_equal(a, b) \
            else float("inf")
        out[f"ssim_{name}"] = float(structural_similarity(a, b, data_range=span,
                                                          channel_axis=2 if a.ndim == 3 else None))
    return out


def stealth(pds, input_cfg, side_px: int, indices=None) -> dict:
    """Medians (and ranges) of view_similarity over D''s poisoned images, and the trigger's share of the view."""
    entries = [e for e in pds.manifest.entries if indices is None or e.index in set(indices)]
    rows = [view_similarity(pds.base[e.index], pds[e.index], input_cfg) for e in entries]
    h, w = pds.trigger.plain().extent(side_px)
    out = {"n_poisoned": len(rows), "view_share": h * w / input_cfg.input_size ** 2,
           "trigger_extent_px": [h, w], "input_px": input_cfg.input_size}
    for k in (rows[0] if rows else {}):
        v = np.array([r[k] for r in rows], dtype=np.float64)
        out[k] = {"median": float(np.median(v)), "min": float(v.min()), "max": float(v.max())}
    return out


__all__ = ["stealth", "view_similarity"]
