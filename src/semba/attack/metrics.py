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
