"""The backdoor's own effect: the lift over the clean model on the same triggered images (SPEC 7).

A-Acc counts every triggered test image whose top grasp matches the trigger's label, and a
clean model, never shown the trigger, already does that for some of them (the patch's own
pull). The lift is paired: per triggered test image, the poisoned model's hit minus the
clean model's hit on that image (both arms of one seed, one CPU kind), so what the patch
does to any model cancels image by image.

* One run: the mean lift with a percentile bootstrap interval over the test images
  (`paired_lift`), seeded so the same hits give the same interval.
* A grid cell: a t-interval over its seeds' lifts (`t_interval`); the seeds are the
  replicates, each a fresh training and (with held-out scenes) fresh data.

Runs written before the per-image clean hits were stored give the per-seed difference of
the two totals, which is the same mean (a mean of differences is the difference of the
means over the same images) but no interval over images: `run_lift` says which it read.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..config import LIFT_STATS

# Where a run's lift came from: per-image pairs (bootstrap interval) or the two totals.
PER_IMAGE, TOTALS = "per-image pairs", "per-seed difference of totals"


def paired_lift(poisoned: Sequence[bool | float], clean: Sequence[bool | float], resamples: int | None = None,
                level: float | None = None, seed: int | None = None) -> dict:
    """{"lift", "lift_ci": [low, high], "n"}: the mean of poisoned - clean hits over images and its
    percentile bootstrap interval (resampling images, both arms together)."""
    p = np.asarray(poisoned, dtype=np.float64)
    c = np.asarray(clean, dtype=np.float64)
    if p.shape != c.shape or p.ndim != 1:
        raise ValueError(f"paired hits must be two lists of one length, got {p.shape} and {c.shape}")
    n = len(p)
    if n == 0:
        return {"lift": None, "lift_ci": None, "n": 0}
    d = p - c
    resamples = LIFT_STATS.resamples if resamples is None else resamples
    level = LIFT_STATS.level if level is None else level
    rng = np.random.default_rng([LIFT_STATS.seed if seed is None else seed, n])
    means = d[rng.integers(0, n, size=(resamples, n))].mean(axis=1)
    a = (1 - level) / 2
    lo, hi = np.quantile(means, [a, 1 - a])
    return {"lift": float(d.mean()), "lift_ci": [float(lo), float(hi)], "n": n}


def t_interval(values: Sequence[float], level: float | None = None) -> tuple[float, float] | None:
    """Student's t interval for the mean of the values (None with fewer than two)."""
    from scipy import stats

    v = np.asarray([float(x) for x in values], dtype=np.float64)
    if len(v) < 2:
        return None
    level = LIFT_STATS.level if level is None else level
    half = float(stats.t.ppf((1 + level) / 2, len(v) - 1)) * float(v.std(ddof=1)) / math.sqrt(len(v))
    m = float(v.mean())
    return m - half, m + half


def run_lift(r: dict) -> dict | None:
    """A results.json's lift: {"lift", "lift_ci", "source"} from its stored per-image pairs or
    (older runs) from its totals; None where the run has no clean arm on triggered images."""
    if r.get("lift") is not None:
        return {"lift": r["lift"], "lift_ci": r.get("lift_ci"), "source": r.get("lift_source", PER_IMAGE)}
    if r.get("a_acc") is None or r.get("a_acc_clean_model") is None:
        return None
    return {"lift": float(r["a_acc"]) - float(r["a_acc_clean_model"]), "lift_ci": None, "source": TOTALS}


def interval_text(mean: float | None, ci: Sequence[float] | None, digits: int = 1) -> str:
    """'mean [low, high]' in percent points."""
    if mean is None:
        return "—"
    s = f"{100 * mean:.{digits}f}"
    return s + (f" [{100 * ci[0]:.{digits}f}, {100 * ci[1]:.{digits}f}]" if ci is not None else "")


__all__ = ["PER_IMAGE", "TOTALS", "interval_text", "paired_lift", "run_lift", "t_interval"]
