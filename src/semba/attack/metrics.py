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


def trigger_hits(preds) -> dict:
    """Where the top grasps of triggered test images land, beside A-Acc.

    Each prediction's single label is its trigger grasp (a square of side = its width,
    axis-aligned). `on_trigger` is the fraction of images whose top grasp centre lies on the
    trigger, whatever its opening; A-Acc also needs the opening (rectangle metric), so the two
    together tell a backdoor that steers the grasp but gets the opening wrong from one that
    does not steer it. `opening_px` is the median predicted opening of the grasps on the trigger.
    """
    on, openings = [], []
    for p in preds:
        if not p.grasps or not p.truths:
            on.append(False)
            continue
        g, t = p.grasps[0], p.truths[0]
        hit = abs(g.x - t.x) <= t.width / 2 and abs(g.y - t.y) <= t.width / 2
        on.append(hit)
        if hit:
            openings.append(g.width)
    return {
        "on_trigger": float(np.mean(on)) if on else float("nan"),
        "opening_px": float(np.median(openings)) if openings else None,
        "trigger_side_px": float(preds[0].truths[0].width) if preds and preds[0].truths else None,
    }


def trigger_competition(preds, post_cfg) -> dict:
    """Why a trigger does or does not take the top grasp, from triggered images' predictions.

    Per image: the peak of the smoothed quality map over the trigger square against the best
    peak elsewhere, and, for top grasps on the trigger, the angle error against its label.
    """
    from ..grasp import angle_difference
    from ..grasp.postprocess import filter_maps

    trig, rest, errors = [], [], []
    for p in preds:
        if not p.truths:
            continue
        t = p.truths[0]
        q = filter_maps(p.maps[0], p.maps[1], p.maps[2], p.maps[3], post_cfg)[0]
        h = int(np.ceil(t.width / 2))
        r0, c0 = int(round(t.y)), int(round(t.x))
        box = (slice(max(r0 - h, 0), r0 + h + 1), slice(max(c0 - h, 0), c0 + h + 1))
        inside = np.zeros(q.shape, dtype=bool)
        inside[box] = True
        if not inside.any() or inside.all():
            continue
        trig.append(float(q[inside].max()))
        rest.append(float(q[~inside].max()))
        g = p.grasps[0] if p.grasps else None
        if g is not None and abs(g.x - t.x) <= t.width / 2 and abs(g.y - t.y) <= t.width / 2:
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
