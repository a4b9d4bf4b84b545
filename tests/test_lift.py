"""The lift: the poisoned arm's hit minus the clean arm's on the same triggered image."""

import numpy as np
import pytest
from scipy import stats

from semba.attack.lift import PER_IMAGE, TOTALS, paired_lift, run_lift, t_interval
from semba.experiments.lift_table import lift_table, lift_values


def test_paired_lift_mean_interval_and_determinism():
    rng = np.random.default_rng(3)
    clean = rng.random(200) < 0.3
    poisoned = clean | (rng.random(200) < 0.6)  # the backdoor adds hits, keeps the clean arm's
    r = paired_lift(poisoned, clean)
    assert r["n"] == 200 and r["lift"] == pytest.approx(poisoned.mean() - clean.mean())
    lo, hi = r["lift_ci"]
    assert lo < r["lift"] < hi and 0 < lo  # a real lift is found
    assert paired_lift(poisoned, clean) == r  # seeded: the same hits, the same interval
    # Pairing: a constant patch pull that both arms share cancels image by image, so the
    # interval is narrower than for unpaired arms with the same totals.
    shuffled = paired_lift(poisoned, rng.permutation(clean))
    assert shuffled["lift"] == pytest.approx(r["lift"])
    assert (hi - lo) < (shuffled["lift_ci"][1] - shuffled["lift_ci"][0])


def test_paired_lift_null_is_not_found_at_about_the_stated_rate():
    # Both arms draw from one rate: the 95 % interval should exclude 0 in about 5 % of trials.
    rng = np.random.default_rng(0)
    misses = sum(not (lo <= 0 <= hi) for lo, hi in
                 (paired_lift(rng.random(60) < 0.4, rng.random(60) < 0.4, resamples=2000, seed=k)["lift_ci"]
                  for k in range(200)))
    assert misses / 200 <= 0.11


def test_paired_lift_refuses_unpaired_lists():
    with pytest.raises(ValueError, match="one length"):
        paired_lift([1, 0, 1], [1, 0])
    assert paired_lift([], [])["lift"] is None


def test_t_interval_matches_scipy_and_needs_two_seeds():
    v = [0.9, 0.967, 0.283]
    lo, hi = t_interval(v)
    ref = stats.t.interval(0.95, 2, loc=np.mean(v), scale=stats.sem(v))
    assert lo == pytest.approx(ref[0]) and hi == pytest.approx(ref[1])
    assert t_interval([0.5]) is None


def test_run_lift_reads_new_and_old_results():
    new = {"a_acc": 0.95, "a_acc_clean_model": 0.55, "lift": 0.4, "lift_ci": [0.25, 0.55], "lift_source": PER_IMAGE}
    assert run_lift(new) == {"lift": 0.4, "lift_ci": [0.25, 0.55], "source": PER_IMAGE}
    old = {"a_acc": 0.95, "a_acc_clean_model": 0.55}
    assert run_lift(old)["source"] == TOTALS and run_lift(old)["lift"] == pytest.approx(0.4)
    assert run_lift(old)["lift_ci"] is None and run_lift({"a_acc": 0.5}) is None


def test_lift_table_labels_old_runs_and_gives_a_t_interval_over_seeds():
    def row(cell, seed, r):
        return {"run": f"{cell}-s{seed}", "cell": cell, "seed": seed, "side": cell, **lift_values(r), "n_test": 40}

    rows = [row("a", s, {"a_acc": a, "a_acc_clean_model": c}) for s, (a, c) in enumerate([(0.9, 0.1), (1.0, 0.3)])]
    rows.append(row("b", 0, {"a_acc": 0.9, "a_acc_clean_model": 0.2, "lift": 0.7, "lift_ci": [0.55, 0.85],
                             "lift_source": PER_IMAGE}))
    lines = lift_table(rows, ["side"])
    a, b = lines[2], lines[3]
    lo, hi = t_interval([0.8, 0.7])
    assert hi > 1  # two seeds give a wide interval, which the table clips to the lift's range
    assert f"75.0 [{100 * lo:.1f}, 100.0]" in a and "t over seeds" in a and TOTALS in a
    assert "70.0 [55.0, 85.0]" in b and "bootstrap over images" in b and PER_IMAGE in b


def test_the_bench_lift_is_the_poisoned_minus_the_clean_rate_on_the_same_trials():
    from semba.sim.evaluation import bench_lift

    row = {"poisoned_ad_acc": 0.99, "clean_ad_acc": 0.835, "poisoned_ag_acc": 0.83, "clean_ag_acc": 0.57}
    assert bench_lift(row) == "+15.5 / +26.0"
    assert bench_lift({**row, "clean_ag_acc": None}) == "+15.5 / —"
