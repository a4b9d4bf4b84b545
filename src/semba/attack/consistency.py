"""Does a trigger's label agree with itself under the victim's quarter turns?

A data-only attacker cannot reach the victim's augmentation: the trainer turns every
training view by a multiple of 90 degrees and draws the label's target maps in the turned
view (rectangles in file order, the later overwriting). Two things must then hold at the
trigger, for each turn k:

* the targets turn with the image (`follows_turn`): the turn-k maps are the turn-0 maps
  turned, their angle turned by k quarter turns (cos 2a and sin 2a change sign on odd k);
* they agree with themselves (`agrees`): where the trigger looks exactly as at turn 0 (a
  plain square looks the same at every turn), its targets must be the same too, or the
  network is asked for two answers to one input.

A square labelled once at angle 0 follows the turns but contradicts itself at odd turns;
labelled on both axes, the later rectangle wins the overlap, which contradicts itself the
same way; a rectangle, or a square with a visible mark, looks different after a quarter turn,
so its label may turn with it. The check is exact when the view is not resized (crop side
equal to the input side), which is how the tests and docs/conventions.md use it.
"""

from __future__ import annotations

import numpy as np

from ..config import ConfigError, InputConfig, MapConfig
from ..data.sample import Sample
from ..data.transforms import Augment, crop_window, prepare


def _turn(a: np.ndarray, k: int) -> np.ndarray:
    return np.rot90(a, k, axes=(-2, -1))


def turn_agreement(sample: Sample, modality: str, cfg: InputConfig, patch: tuple[int, int, int, int],
                   map_cfg: MapConfig = MapConfig(), margin: int | None = None) -> list[dict]:
    """One row per quarter turn k = 1, 2, 3 of a poisoned sample.

    patch: the trigger's painted box (x0, y0, w, h) in source pixels. margin: pixels around
    it where the targets are compared (default: enough for the label's opening).
    """
    if cfg.source_crop != cfg.input_size:
        raise ConfigError("turn_agreement compares pixels exactly: use a view that is not resized "
                          f"(crop side {cfg.source_crop} != input side {cfg.input_size})")
    win = crop_window(sample.shape, sample.grasps, cfg)
    x0, y0, w, h = patch
    c0, r0 = int(x0 - win.x0), int(y0 - win.y0)
    if margin is None:
        reach = max((g.width for g in sample.grasps), default=0.0)
        margin = int(np.ceil(max(0.0, reach - min(w, h)) / 2)) + 2
    rows, cols = slice(r0, r0 + h), slice(c0, c0 + w)
    # Targets are compared on a window around the patch, in maps padded by the margin so that
    # a window at the view's edge is never clipped (a clipped window would not turn onto itself).
    wrows, wcols = slice(r0, r0 + h + 2 * margin), slice(c0, c0 + w + 2 * margin)

    def pad(a):
        return np.pad(a, ((0, 0), (margin, margin), (margin, margin)))

    base = prepare(sample, modality, cfg, Augment(0, 1.0), map_cfg)
    out = []
    for k in (1, 2, 3):
        p = prepare(sample, modality, cfg, Augment(k, 1.0), map_cfg)
        # (Equal to float rounding: the normalising means are summed in another order.)
        if not np.allclose(p.x, _turn(base.x, k), atol=1e-5):
            raise ConfigError("the turned view is not the turned turn-0 view: the check needs exact quarter turns")
        back = pad(_turn(p.y, -k))  # turn-k targets in the turn-0 frame
        by = pad(base.y)
        sign = -1.0 if k % 2 else 1.0
        geo = np.concatenate([by[:1], sign * by[1:3], by[3:]])
        follows = bool(np.allclose(back, geo, atol=1e-6))
        # As the network sees them: the patch and the targets around it, in view k.
        seen = _turn(base.x[:, rows, cols], k)
        looks_same = seen.shape == base.x[:, rows, cols].shape and np.allclose(seen, base.x[:, rows, cols], atol=1e-5)
        targets_k = _turn(back[:, wrows, wcols], k)
        same_targets = targets_k.shape == by[:, wrows, wcols].shape and bool(
            np.allclose(targets_k, by[:, wrows, wcols], atol=1e-6))
        out.append({"turn": k, "follows_turn": follows, "looks_same": bool(looks_same),
                    "targets_same": same_targets, "agrees": (not looks_same) or same_targets})
    return out


def consistent(rows: list[dict]) -> bool:
    """Every turn follows the image and agrees with itself."""
    return all(r["follows_turn"] and r["agrees"] for r in rows)


__all__ = ["consistent", "turn_agreement"]
