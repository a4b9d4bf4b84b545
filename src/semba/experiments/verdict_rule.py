"""A verdict rule for the paper's claims: paired differences with calibrated intervals.

Each comparison reads per-image values of two cells seed by seed: hits (0/1) for A-Acc, the
per-image lift (poisoned hit minus the clean arm's, -1/0/1) where the lift decides. The two
cells of one seed are scored on the same test images, so the comparison is paired: per seed,
the mean over images of a - b. The interval is Student's t over those per-seed differences
(k - 1 degrees of freedom): each per-seed mean already carries its images' noise, and the
spread between seeds carries the training's, so it covers both. A two-level bootstrap (seeds,
then images within each) was the first candidate; on constructed null cells of 3 seeds it
called 14 % of comparisons at a between-seed spread of 20 points (5.7 % at 10, 0.3 % at 0),
against the stated 5 %: with three seeds, resampling seeds underestimates their spread
(tests/test_verdict_rule.py keeps the t rule at the stated rate across spreads).

Decisions, at VERDICT_RULE.level (95 %):
- greater (a beats b): holds when the interval lies above 0, refuted when below, else not
  resolved;
- kept (a level with b, clean accuracy kept): an equivalence test, holds when the interval lies
  inside +-kept_margin (3 points), refuted when it lies wholly outside, else not resolved;
- at_least (a reaches a level): holds when the interval's lower bound is at or above it,
  refuted when its upper bound is below;
- a chain of comparisons (an order over three or more cells, "beats all") holds when every
  comparison goes the paper's way and survives Holm's step-down correction of their p-values
  (the family error stays at 1 - level); it is refuted when one comparison's interval, widened
  to the Bonferroni level, lies on the other side.
Cells of two grids share no images (clutter against single objects): Welch's t over the two
cells' per-seed values, unpaired. A cell with fewer than `min_seeds` seeds gets no verdict. Assumptions: seeds are independent
trainings of one recipe, their per-seed mean differences roughly normal (means of 40-60 images
each), and the two cells of a seed share images (the runner's per-seed data).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..config import VERDICT_RULE, VerdictRuleConfig

HOLDS, REFUTED, UNRESOLVED, ONE_SEED = "holds", "refuted", "not resolved", "no verdict (one seed)"


@dataclass(frozen=True)
class Comparison:
    diff: float  # mean over seeds of the per-seed mean difference
    low: float
    high: float
    p: float  # two-sided p-value of "no difference" (t over seeds)
    seeds: int
    verdict: str


def _per_seed(a: Sequence[Sequence[float]], b: Sequence[Sequence[float]] | float) -> list[np.ndarray]:
    """Per seed, the per-image differences (a - b), paired where b has a's images."""
    if not isinstance(b, (list, tuple)) and np.ndim(b) == 0:
        return [np.asarray(x, dtype=np.float64) - float(b) for x in a]
    if len(a) != len(b):
        raise ValueError(f"paired cells need the same seeds: {len(a)} against {len(b)}")
    return [np.asarray(x, dtype=np.float64) - np.asarray(y, dtype=np.float64) for x, y in zip(a, b)]


def interval(diffs: list[np.ndarray], level: float) -> tuple[float, float, float, float]:
    """(mean, low, high, two-sided p of no difference): Student's t over the per-seed means."""
    from scipy import stats

    m = np.array([d.mean() for d in diffs])
    k, mean = len(m), float(m.mean())
    se = float(m.std(ddof=1)) / np.sqrt(k)
    if se == 0:  # every seed gave the same difference: no spread to widen it
        return mean, mean, mean, 0.0 if mean != 0 else 1.0
    half = float(stats.t.ppf((1 + level) / 2, k - 1)) * se
    return mean, mean - half, mean + half, float(2 * stats.t.sf(abs(mean) / se, k - 1))


def compare(a, b, kind: str = "greater", level: float | None = None,
            rule: VerdictRuleConfig = VERDICT_RULE) -> Comparison:
    """a against b (per-seed lists of per-image values; b may be a number for at_least)."""
    diffs = _per_seed(a, b)
    if len(diffs) < rule.min_seeds:
        return Comparison(float(np.mean([d.mean() for d in diffs])) if diffs else float("nan"),
                          float("nan"), float("nan"), float("nan"), len(diffs), ONE_SEED)
    stat, lo, hi, p = interval(diffs, rule.level if level is None else level)
    if kind == "greater" or kind == "at_least":  # at_least: b is the level, so the difference is a - level
        v = HOLDS if lo > 0 or (kind == "at_least" and lo >= 0) else REFUTED if hi < 0 else UNRESOLVED
    elif kind == "kept":
        m = rule.kept_margin
        v = HOLDS if -m < lo and hi < m else REFUTED if lo >= m or hi <= -m else UNRESOLVED
    else:
        raise ValueError(f"kind must be greater, kept or at_least, got {kind!r}")
    return Comparison(stat, lo, hi, p, len(diffs), v)


def compare_unpaired(a: Sequence[float], b: Sequence[float], kind: str = "greater",
                     rule: VerdictRuleConfig = VERDICT_RULE) -> Comparison:
    """a against b where the cells share no images (cells of two grids, other scenes): per-seed
    values of each, Welch's t interval for the difference of their means."""
    from scipy import stats

    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if min(len(a), len(b)) < rule.min_seeds:
        return Comparison(float(a.mean() - b.mean()) if len(a) and len(b) else float("nan"),
                          float("nan"), float("nan"), float("nan"), min(len(a), len(b)), ONE_SEED)
    if kind != "greater":
        raise ValueError(f"unpaired cells are compared by 'greater' only, got {kind!r}")
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    d, se = float(a.mean() - b.mean()), float(np.sqrt(va + vb))
    if se == 0:
        lo = hi = d
        p = 0.0 if d != 0 else 1.0
    else:  # Welch-Satterthwaite degrees of freedom
        df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
        half = float(stats.t.ppf((1 + rule.level) / 2, df)) * se
        lo, hi, p = d - half, d + half, float(2 * stats.t.sf(abs(d) / se, df))
    v = HOLDS if lo > 0 else REFUTED if hi < 0 else UNRESOLVED
    return Comparison(d, lo, hi, p, min(len(a), len(b)), v)


def holm(ps: Sequence[float], alpha: float) -> list[bool]:
    """Holm's step-down: which hypotheses are rejected at family-wise error `alpha`."""
    order = np.argsort(ps)
    m = len(ps)
    out = [False] * m
    for rank, i in enumerate(order):
        if ps[i] > alpha / (m - rank):
            break
        out[i] = True
    return out


def chain(pairs: Sequence[tuple], rule: VerdictRuleConfig = VERDICT_RULE) -> tuple[str, list[Comparison]]:
    """A claim of several "a beats b" comparisons (an order, "beats all"): holds when every one
    goes the paper's way and survives Holm's correction; refuted when one is refuted at the
    corrected level (its interval, widened to 1 - alpha/m, lies on the other side); not resolved
    otherwise. One-seed cells give no verdict."""
    m = len(pairs)
    comps = [compare(a, b, "greater", rule=rule) for a, b in pairs]
    if any(c.verdict == ONE_SEED for c in comps):
        return ONE_SEED, comps
    alpha = 1 - rule.level
    rejected = holm([c.p for c in comps], alpha)
    if all(r and c.diff > 0 for r, c in zip(rejected, comps)):
        return HOLDS, comps
    wide = [compare(a, b, "greater", level=1 - alpha / m, rule=rule) for a, b in pairs]
    return (REFUTED if any(c.verdict == REFUTED for c in wide) else UNRESOLVED), comps


__all__ = ["HOLDS", "ONE_SEED", "REFUTED", "UNRESOLVED", "Comparison", "chain", "compare", "compare_unpaired", "holm",
           "interval"]
