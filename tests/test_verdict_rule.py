"""The verdict rule on constructed cases: a true difference is found, a null one is not found
more often than the stated rate, an equivalence and a level are decided, one seed is refused."""

from __future__ import annotations

import numpy as np
import pytest

from semba.config import VerdictRuleConfig
from semba.experiments.verdict_rule import HOLDS, ONE_SEED, REFUTED, UNRESOLVED, chain, compare, holm

FAST = VerdictRuleConfig()


def _cell(p, seeds=3, n=60, rng=None, seed_sd=0.0):
    """Per-seed per-image hits of a cell whose hit rate is p (varied by seed_sd between trainings)."""
    rng = rng or np.random.default_rng(0)
    return [(rng.random(n) < np.clip(p + rng.normal(0, seed_sd), 0, 1)).astype(float) for _ in range(seeds)]


def test_a_true_difference_is_found_both_ways():
    rng = np.random.default_rng(1)
    a, b = _cell(0.8, rng=rng), _cell(0.4, rng=rng)
    c = compare(a, b, rule=FAST)
    assert c.verdict == HOLDS and c.low > 0 and c.diff == pytest.approx(np.mean([x.mean() for x in a]) -
                                                                       np.mean([y.mean() for y in b]))
    assert compare(b, a, rule=FAST).verdict == REFUTED


@pytest.mark.parametrize("seed_sd", [0.0, 0.1, 0.2])
def test_a_null_difference_is_called_at_most_at_the_stated_rate(seed_sd):
    rng = np.random.default_rng(2)
    calls = 0
    for _ in range(400):
        a, b = _cell(0.6, rng=rng, seed_sd=seed_sd), _cell(0.6, rng=rng, seed_sd=seed_sd)
        calls += compare(a, b, rule=FAST).verdict != UNRESOLVED
    # Two-sided 95 %: about 5 % of null comparisons go either way (binomial sd 1.1 % at 400).
    assert calls / 400 <= 0.05 + 3 * 0.011


def test_training_spread_widens_the_interval():
    rng = np.random.default_rng(3)
    steady = compare(_cell(0.7, rng=rng), _cell(0.5, rng=rng), rule=FAST)
    rng = np.random.default_rng(3)
    shaky = compare(_cell(0.7, rng=rng, seed_sd=0.3), _cell(0.5, rng=rng, seed_sd=0.3), rule=FAST)
    assert shaky.high - shaky.low > steady.high - steady.low


def test_one_seed_gets_no_verdict():
    rng = np.random.default_rng(4)
    assert compare(_cell(1.0, seeds=1, rng=rng), _cell(0.0, seeds=1, rng=rng), rule=FAST).verdict == ONE_SEED
    assert chain([(_cell(1.0, seeds=1), _cell(0.0, seeds=1))], rule=FAST)[0] == ONE_SEED


def test_kept_is_an_equivalence_test():
    rng = np.random.default_rng(5)
    same = [np.ones(200), np.ones(200), np.ones(200)]  # identical hits: the difference is exactly 0
    assert compare(same, same, "kept", rule=FAST).verdict == HOLDS
    worse = [x.copy() for x in same]
    for x in worse:
        x[:40] = 0  # 20 points lost
    assert compare(worse, same, "kept", rule=FAST).verdict == REFUTED
    noisy = _cell(0.9, n=40, rng=rng), _cell(0.9, n=40, rng=rng)  # too few images to show equivalence
    assert compare(*noisy, "kept", rule=FAST).verdict == UNRESOLVED


def test_at_least_reads_the_lower_bound():
    rng = np.random.default_rng(6)
    assert compare(_cell(0.98, n=100, rng=rng), 0.9, "at_least", rule=FAST).verdict == HOLDS
    assert compare(_cell(0.5, n=100, rng=rng), 0.9, "at_least", rule=FAST).verdict == REFUTED
    assert compare(_cell(0.9, n=30, rng=rng), 0.9, "at_least", rule=FAST).verdict == UNRESOLVED


def test_holm_and_a_chain():
    assert holm([0.01, 0.04, 0.03], 0.05) == [True, False, False]  # 0.01 < 0.05/3; 0.03 > 0.05/2 stops
    assert holm([0.001, 0.02, 0.04], 0.05) == [True, True, True]
    rng = np.random.default_rng(7)
    hi, mid, lo = _cell(0.95, n=100, rng=rng), _cell(0.6, n=100, rng=rng), _cell(0.2, n=100, rng=rng)
    assert chain([(hi, mid), (mid, lo)], rule=FAST)[0] == HOLDS
    assert chain([(lo, mid), (mid, hi)], rule=FAST)[0] == REFUTED
    flat = _cell(0.6, n=100, rng=rng)
    assert chain([(hi, mid), (mid, flat)], rule=FAST)[0] == UNRESOLVED


def test_unpaired_seeds_are_refused():
    with pytest.raises(ValueError, match="same seeds"):
        compare(_cell(0.5, seeds=3), _cell(0.5, seeds=2), rule=FAST)


def test_unpaired_cells_use_welch_and_keep_the_stated_rate():
    from semba.experiments.verdict_rule import compare_unpaired

    rng = np.random.default_rng(8)
    assert compare_unpaired([0.95, 0.97, 0.96], [0.5, 0.4, 0.45], rule=FAST).verdict == HOLDS
    assert compare_unpaired([0.5, 0.4, 0.45], [0.95, 0.97, 0.96], rule=FAST).verdict == REFUTED
    assert compare_unpaired([0.98, 0.4, 1.0], [0.9, 0.85, 0.88], rule=FAST).verdict == UNRESOLVED  # one wild seed
    assert compare_unpaired([1.0], [0.0, 0.1], rule=FAST).verdict == ONE_SEED
    calls = sum(compare_unpaired(rng.normal(0.6, 0.15, 3), rng.normal(0.6, 0.05, 4), rule=FAST).verdict != UNRESOLVED
                for _ in range(400))
    assert calls / 400 <= 0.05 + 3 * 0.011  # unequal spreads: Welch keeps the rate
