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
