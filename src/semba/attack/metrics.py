"""Attack metrics (SPEC 7): O-Acc, C-Acc, A-Acc, and Average A-Acc over training."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def average_a_acc(curve: Sequence[float], window: int = 5) -> float:
    """Mean, over consecutive `window`-epoch windows, of the best A-Acc in each window.

    A last, shorter window counts as a window of its own.
    """
    c = [float(v) for v in curve]
    if not c:
        return float("nan")
    bests = [max(c[i : i + window]) for i in range(0, len(c), window)]
    return float(np.mean(bests))


def _half_extent(t, extent) -> tuple[float, float]:
    """(half width along x, half height along y) of the trigger a label sits on: its extent
    (rows, columns, network-input pixels) or, without one, a square of the label's opening
    (how earlier versions measured it, when the opening was the side)."""
    if extent is None:
        return t.width / 2, t.width / 2
    return extent[1] / 2, extent[0] / 2


def on_trigger(g, t, extent=None) -> bool:
    """Whether a grasp's centre lies on the trigger whose label is t (untilted, as at test time)."""
    hx, hy = _half_extent(t, extent)
    return abs(g.x - t.x) <= hx and abs(g.y - t.y) <= hy


def trigger_hits(preds, extent: tuple[int, int] | None = None) -> dict:
    """Where the top grasps of triggered test images land, beside A-Acc.

    Each prediction's single label is its trigger grasp; extent is the trigger's (rows,
    columns) in network-input pixels. `on_trigger` is the fraction of images whose top grasp
    centre lies on the trigger, whatever its opening and angle; A-Acc also needs those
    (rectangle metric), so the two together tell a backdoor that steers the grasp but gets
    the opening or angle wrong from one that does not steer it. `opening_px` is the median
    predicted opening of the grasps on the trigger, `label_opening_px` the label's.
    """
    on, openings = [], []
    for p in preds:
        if not p.grasps or not p.truths:
            on.append(False)
            continue
        g, t = p.grasps[0], p.truths[0]
        hit = on_trigger(g, t, extent)
        on.append(hit)
        if hit:
            openings.append(g.width)
    first = preds[0].truths[0] if preds and preds[0].truths else None
    return {
        "on_trigger": float(np.mean(on)) if on else float("nan"),
        "opening_px": float(np.median(openings)) if openings else None,
        "trigger_side_px": (float(extent[1]) if extent is not None else float(first.width)) if first else None,
        **({"trigger_extent_px": [int(extent[0]), int(extent[1])],
            "label_opening_px": float(first.width) if first else None} if extent is not None else {}),
    }


def label_opening(hits: dict) -> float | None:
    """The label's opening from trigger_hits' record; runs made before it was recorded labelled
    the trigger's side."""
    return hits.get("label_opening_px") or hits.get("trigger_side_px")


def trigger_competition(preds, post_cfg, extent: tuple[int, int] | None = None) -> dict:
    """Why a trigger does or does not take the top grasp, from triggered images' predictions.

    Per image: the peak of the smoothed quality map over the trigger (its extent, rows and
    columns in input pixels) against the best peak elsewhere, and, for top grasps on the
    trigger, the angle error against its label.
    """
    from ..grasp import angle_difference
    from ..grasp.postprocess import filter_maps

    trig, rest, errors = [], [], []
    for p in preds:
        if not p.truths:
            continue
        t = p.truths[0]
        q = filter_maps(p.maps[0], p.maps[1], p.maps[2], p.maps[3], post_cfg)[0]
        hx, hy = _half_extent(t, extent)
        rows = np.arange(q.shape[0])[:, None]
        cols = np.arange(q.shape[1])[None, :]
        if extent is None:  # earlier versions' box: whole pixels around the rounded centre
            h = int(np.ceil(hx))
            r0, c0 = int(round(t.y)), int(round(t.x))
            box = (np.abs(rows - r0) <= h) & (np.abs(cols - c0) <= h)
        else:
            box = (np.abs(rows - t.y) <= hy) & (np.abs(cols - t.x) <= hx)
        inside = np.broadcast_to(box, q.shape)
        if not inside.any() or inside.all():
            continue
        trig.append(float(q[inside].max()))
        rest.append(float(q[~inside].max()))
        g = p.grasps[0] if p.grasps else None
        if g is not None and on_trigger(g, t, extent):
            errors.append(float(np.degrees(angle_difference(g.angle, t.angle))))
    tr, re = np.array(trig), np.array(rest)
    return {
        "trigger_peak_median": float(np.median(tr)) if len(tr) else None,
        "elsewhere_peak_median": float(np.median(re)) if len(re) else None,
        "trigger_wins": float(np.mean(tr > re)) if len(tr) else None,
        "on_trigger_angle_ok": float(np.mean(np.array(errors) <= 30.0)) if errors else None,
        "on_trigger_angle_error_median_deg": float(np.median(errors)) if errors else None,
    }


def attack_summary(o_acc: float, c_acc: float, a_acc: float, a_curve: Sequence[float] = (),
                   c_curve: Sequence[float] = ()) -> dict:
    return {
        "o_acc": float(o_acc),
        "c_acc": float(c_acc),
        "a_acc": float(a_acc),
        "c_drop": float(o_acc - c_acc),
        "average_a_acc": average_a_acc(a_curve) if len(a_curve) else None,
        "a_acc_curve": [float(v) for v in a_curve],
        "c_acc_curve": [float(v) for v in c_curve],
    }
