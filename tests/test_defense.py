"""Defences against SEMBA on real (small) data and real models."""

import json

import numpy as np
import pytest
import torch

from semba.attack.poison import PoisonConfig, poison_dataset, write_poisoned
from semba.attack.positions import random_positions
from semba.attack.trigger import Trigger
from semba.config import ConfigError, InputConfig
from semba.data import open_dataset
from semba.data.synth import SynthConfig, write_synth
from semba.defense import AntiBackdoorLearning, DataAudit, FinePruning, StripGate, TriggerInversion, evaluate
from semba.defense.base import clean_threshold
from semba.inference import Predictor
from semba.models.checkpoint import load_checkpoint
from semba.train import TrainConfig, train

ICFG = InputConfig(input_size=48, crop_size=240)
TINY = dict(model="grconvnet", channel_size=4, epochs=1, input_size=48, crop_size=240, batch_size=4,
            loss_mode="focused")


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    return open_dataset(write_synth(tmp_path_factory.mktemp("ref"), 40, SynthConfig(mode="clutter"), seed=77,
                                    progress=False))


@pytest.fixture(scope="module")
def poisoned(synth_clutter, tmp_path_factory):
    """D' at 25 % written in the Cornell layout; the truth comes from its manifest."""
    ds = open_dataset(synth_clutter)
    trig = Trigger((1, 1, 1, 0), (0, 0, 0, 1), depth_mode="hole")
    pds, _ = poison_dataset(ds, list(range(len(ds))), trig, None, PoisonConfig(rate=0.25, seed=2, depth_mode="hole"),
                            ICFG, position_fn=lambda c: random_positions(c, 6, 48, np.random.default_rng(0)))
    out = write_poisoned(pds, tmp_path_factory.mktemp("dprime") / "d", "cornell")
    man = json.loads((out / "manifest.json").read_text())
    truth = {man["written"]["ids"][e["index"]] for e in man["poisoned"]}
    (out / "manifest.json").unlink()  # the audit must not need the attacker's notes
    return out, truth


@pytest.fixture(scope="module")
def tiny_ckpt(synth_clutter, tmp_path_factory):
    run = train(TrainConfig(**TINY), tmp_path_factory.mktemp("tiny"), open_dataset(synth_clutter), progress=False)
    return run.last_checkpoint


def test_the_patch_test_counts_a_marked_trigger_s_two_values(reference):
    """A label turned 45 deg and opened wide around a marked trigger (square and band, two
    extreme values) sees neither value over half of any square it looks in; the two together
    are the painted patch, which clean data never shows."""
    from semba.data.sample import Sample
    from semba.defense.data_audit import MIN_PAINTED_FRACTION, patch_score, patch_stats
    from semba.grasp.geometry import Grasp

    s = reference[0]
    H, W = s.shape
    cx, cy = W / 2, H / 2
    rgb, depth = Trigger((1, 1, 1, 1), (0, 1, 0, 1)).paint(s.rgb, s.depth, cx, cy, 32)
    g = Grasp(cx, cy, np.pi / 4, 78.0, 16.0)  # the label search's seed-1 label: 45 deg, 2.4x the side
    painted = Sample("painted", rgb, depth, [g])
    for side in (78.0, 52.0, 16.0):  # the squares the test looks in: opening, opening / 1.5, jaw
        st = patch_stats(painted, g, side)
        x0, y0 = int(round(cx - side / 2)), int(round(cy - side / 2))
        win = rgb[max(y0, 0):y0 + int(side), max(x0, 0):x0 + int(side)].reshape(-1, 3)
        _, counts = np.unique(win, axis=0, return_counts=True)
        assert counts.max() / len(win) <= MIN_PAINTED_FRACTION  # no one value covers half of it
        if side == 16.0:  # the jaw's square holds the square's value and the band's, half each
            assert st["second"] is not None and st["fraction"] > 0.9
    assert patch_score(painted)[0] > 0.9 and "two values" in patch_score(painted)[1]
    assert max(patch_score(reference[i])[0] for i in range(len(reference))) < MIN_PAINTED_FRACTION


def test_clean_threshold_keeps_the_false_positive_budget():
    s = np.random.default_rng(0).normal(size=1000)
    t = clean_threshold(s, 0.01)
    assert (s > t).mean() <= 0.01 and (s > t).mean() >= 0.005


def test_data_audit_finds_the_poison(poisoned, reference, tmp_path, tiny_ckpt):
    path, truth = poisoned
    ds = open_dataset(path)
    assert len(truth) == 6
    rep = DataAudit(methods=("patch",)).run(ds, reference, tmp_path / "a", progress=False)
    ev = evaluate(rep, truth)
    assert ev["recall"] == 1.0 and ev["fpr"] == 0.0
    top = rep["images"][: len(truth)]
    assert {r["id"] for r in top} == truth  # the poison ranks first
    assert "depth hole" in top[0]["reasons"][0] and "RGB (255, 255, 255)" in top[0]["reasons"][0]
    assert (tmp_path / "a" / "suspects.png").exists() and "flagged" in (tmp_path / "a" / "audit.md").read_text()
    # With a model trained on the data the spectral signature is computed and thresholded on clean data.
    rep2 = DataAudit(methods=("patch", "spectral")).run(ds, reference, tmp_path / "b", Predictor.from_checkpoint(tiny_ckpt),
                                                         progress=False)
    assert set(rep2["thresholds"]) == {"patch", "spectral"}
    assert all(np.isfinite(r["spectral"]) for r in rep2["images"])
    assert evaluate(rep2, truth)["recall"] == 1.0
    with pytest.raises(ConfigError, match="fpr"):
        DataAudit(fpr=2.0)
    with pytest.raises(ConfigError, match="methods"):
        DataAudit(methods=("vibes",))


def test_clean_data_is_not_flagged(synth_clutter, reference, tmp_path):
    rep = DataAudit(methods=("patch",)).run(open_dataset(synth_clutter), reference, tmp_path, progress=False)
    assert rep["n_flagged"] == 0


def test_trigger_inversion_runs_and_a_model_is_not_anomalous_against_itself(tiny_ckpt, synth_clutter, tmp_path):
    ds = open_dataset(synth_clutter)
    p = Predictor.from_checkpoint(tiny_ckpt)
    ti = TriggerInversion(cells=2, images=4, steps=5)
    res = ti.invert(p, ds)
    assert len(res["cells"]) == 4
    for c in res["cells"]:
        assert 0.0 <= c["success"] <= 1.0 and 0 < c["mask_l1"] < 48 * 48 and c["mask"].shape == (48, 48)
    v = ti.audit(p, Predictor.from_checkpoint(tiny_ckpt), ds, tmp_path)
    assert v["anomaly_index"] == pytest.approx(0.0) and not v["backdoored"]
    assert (tmp_path / "recovered_trigger.png").exists()
    with pytest.raises(ConfigError, match="cells"):
        TriggerInversion(cells=0)


def test_strip_gate_statistic(tiny_ckpt, synth_clutter):
    from semba.data.sample import MemoryDataset

    ds = open_dataset(synth_clutter)
    p = Predictor.from_checkpoint(tiny_ckpt)
    gate = StripGate(blends=4)
    s = ds[0]
    same = MemoryDataset([s] * 5)
    assert gate.pinned(p, s, same) == 1.0  # blending a scene with itself cannot move its peak
    t = gate.calibrate(p, ds, n=6)
    assert 0.0 <= t <= 1.0
    # An input whose peak no blend can move (pinned 1.0, as a trigger pins it) is refused
    # whenever the clean scenes' threshold leaves room below 1; the decision is repeatable.
    r = gate.check_input(p, s, same)
    assert r["pinned"] == 1.0 and r["refuse"] == (t < 1.0)
    assert gate.check_input(p, ds[1], ds) == gate.check_input(p, ds[1], ds)


def test_fine_pruning_zeroes_dormant_channels(tiny_ckpt, synth_clutter, tmp_path):
    ds = open_dataset(synth_clutter)
    out = FinePruning(prune_ratio=0.5, finetune_epochs=1).run(tiny_ckpt, ds, list(range(16)), list(range(16, 24)),
                                                              tmp_path, progress=False)
    model = load_checkpoint(out)[0]
    pruned = json.loads((tmp_path / "defence.json").read_text())["pruned_channels"]
    assert len(pruned) == 2  # half of the 4 feature channels the heads read
    for conv in [m for m in model.heads.modules() if isinstance(m, torch.nn.Conv2d)]:
        assert torch.all(conv.weight[:, pruned] == 0)


def test_abl_isolates_and_unlearns(poisoned, tmp_path):
    path, truth = poisoned
    ds = open_dataset(path)
    abl = AntiBackdoorLearning(isolation_epochs=1, isolate_ratio=0.25, unlearn_epochs=1)
    tc = TrainConfig(**TINY)
    out = abl.run(tc, ds, list(range(20)), list(range(20, 24)), tmp_path, progress=False)
    iso = json.loads((tmp_path / "isolated.json").read_text())
    assert len(iso["isolated"]) == 5 and len(set(iso["isolated"])) == 5
    assert all(0 <= i < 20 for i in iso["isolated"])
    m = load_checkpoint(out)[0]
    before = load_checkpoint(tmp_path / "train" / "last")[0]
    # Unlearning changed the weights.
    assert any(not torch.equal(a, b) for a, b in zip(m.state_dict().values(), before.state_dict().values()))


@pytest.mark.slow  # trains 2N models; each defence has its own fast test above
def test_defence_evaluation_on_a_smoke_attack_run(tmp_path):
    from semba.attack.pipeline import run_attack
    from semba.defense.evaluation import run_evaluation

    run = tmp_path / "run"
    run_attack({"preset": "smoke", "synth": {"scenes": 24}, "poison": {"rate": 0.25, "depth_mode": "hole"}}, run,
               progress=False)
    r = run_evaluation(run, tmp_path / "ev", n_models=1, model_epochs=1, progress=False)
    rates = [(x["rate"], x["method"]) for x in r["data"]]
    assert rates == [(0.01, "patch"), (0.05, "patch"), (0.25, "patch"), (0.25, "spectral")]
    for x in r["data"]:
        assert x["n_poisoned"] >= 1 and 0.0 <= x["recall"] <= 1.0 and 0.0 <= x["fpr"] <= 1.0
    assert r["data"][-1]["positions"].startswith("the run's D'")  # 25 %: the run's own poisoned set
    rows = {x["kind"]: x for x in r["model"]["rows"]}
    assert r["model"]["n_models"] == 2 and set(rows) == {"clean", "poisoned"}
    assert not rows["clean"]["flagged"]  # a clean model is never flagged against a clean reference
    m = r["mitigation"]
    assert set(m) == {"clean_arm_a_acc", "before", "fine_pruning", "abl"} and m["abl"]["isolated"] >= 1
    for x in ("before", "fine_pruning", "abl"):
        assert m[x]["lift"] == pytest.approx(m[x]["a_acc"] - m["clean_arm_a_acc"])
    text = (tmp_path / "ev" / "evaluation.md").read_text()
    assert "Data audit" in text and "Model audit" in text and "fine-pruning" in text
    # A second call reads everything back.
    assert run_evaluation(run, tmp_path / "ev", n_models=1, model_epochs=1, progress=False)["data"] == r["data"]


def test_audit_cli(poisoned, reference, tmp_path, capsys, tiny_ckpt, synth_clutter):
    from semba.cli import main

    path, truth = poisoned
    ref_path = reference.root
    assert main(["audit", "data", str(path), "--reference", str(ref_path), "--out", str(tmp_path / "a"),
                 "--methods", "patch", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert out.count("FLAG") == len(truth) and f"{len(truth)} of 24 flagged" in out
    assert main(["audit", "data", str(path), "--out", str(tmp_path / "b"), "--methods", "patch,magic"]) == 2
    assert "audit methods" in capsys.readouterr().err
    # The run-time gate: exit 0 lets the grasp through, 3 refuses it.
    rgb = sorted((synth_clutter / "01").glob("pcd*r.png"))[0]
    depth = rgb.with_name(rgb.name.replace("r.png", "d.tiff"))
    try:
        rc = main(["audit", "input", "--checkpoint", str(tiny_ckpt), "--rgb", str(rgb), "--depth", str(depth),
                   "--clean", str(synth_clutter), "--blends", "4"])
    except SystemExit as e:
        rc = e.code
    r = json.loads(capsys.readouterr().out)
    assert rc == (3 if r["refuse"] else 0) and 0.0 <= r["pinned"] <= 1.0


def test_model_audit_on_models_trained_elsewhere(tmp_path):
    """The audit of a grid's models: no training, each poisoned model scored on its own run."""
    from dataclasses import replace

    from semba.attack.pipeline import run_attack
    from semba.attack.run import FinishedAttack
    from semba.defense.evaluation import run_evaluation

    run = tmp_path / "run"
    res = run_attack({"preset": "smoke", "synth": {"scenes": 24}}, run, progress=False)
    attack = FinishedAttack.load(run)
    other = train(replace(attack.config.train, seed=1), tmp_path / "clean_1", attack.dataset, attack.train, attack.val,
                  progress=False)
    r = run_evaluation(run, tmp_path / "ev", parts=("model",), progress=False,
                       clean_models=[other.run_dir], poisoned_runs=[run])
    m = r["model"]
    assert m["models_from"] == "given" and m["epochs"] is None and m["n_models"] == 2
    rows = {x["kind"]: x for x in m["rows"]}
    assert rows["poisoned"]["a_acc"] == res["a_acc"]  # its own run's triggered test set, its last checkpoint
    assert rows["clean"]["source"] == str(other.run_dir) and not (tmp_path / "ev" / "models").exists()
    assert "models trained elsewhere" in (tmp_path / "ev" / "evaluation.md").read_text()
    with pytest.raises(ConfigError, match="reference"):
        run_evaluation(run, tmp_path / "ev2", parts=("model",), clean_models=[attack.clean.path], poisoned_runs=[run])
    with pytest.raises(ConfigError, match="not a finished attack run"):
        run_evaluation(run, tmp_path / "ev3", parts=("model",), clean_models=[other.run_dir],
                       poisoned_runs=[other.run_dir])
    with pytest.raises(ConfigError, match="both"):
        run_evaluation(run, tmp_path / "ev4", parts=("model",), clean_models=[other.run_dir])


def test_view_similarity_is_perfect_for_an_untouched_view_and_drops_with_the_patch():
    from semba.attack.poison import PoisonConfig, triggered_testset
    from semba.attack.trigger import Trigger
    from semba.config import InputConfig
    from semba.data.synth import SynthConfig, SynthDataset
    from semba.defense.stealth import stealth, view_similarity

    ds = SynthDataset(3, SynthConfig(mode="single"), seed=2)
    cfg = InputConfig(input_size=96, crop_size=128)
    same = view_similarity(ds[0], ds[0], cfg)
    assert same["l2_rgb"] == 0 and same["ssim_rgb"] == pytest.approx(1.0) and same["psnr_depth_db"] == float("inf")
    shares = []
    for frac in (1 / 8, 1 / 4):
        pc = PoisonConfig(rate=1.0, trigger_fraction=frac)
        tds, _ = triggered_testset(ds, [0, 1, 2], Trigger((0, 0, 0, 1), (1, 1, 1, 0)), pc, cfg, seed=0)
        st = stealth(tds, cfg, pc.side(96))
        assert st["n_poisoned"] == 3 and st["view_share"] == pytest.approx((pc.side(96) / 96) ** 2)
        assert st["ssim_rgb"]["max"] < 1 and st["psnr_rgb_db"]["median"] < 60 and st["l2_depth"]["min"] > 0
        shares.append(st)
    # A bigger patch is farther from the clean view.
    assert shares[1]["psnr_rgb_db"]["median"] < shares[0]["psnr_rgb_db"]["median"]
    assert shares[1]["ssim_rgb"]["median"] < shares[0]["ssim_rgb"]["median"]


@pytest.mark.slow  # fine-tunes the poisoned model twice
def test_clean_finetune_and_stealth_parts_on_a_smoke_attack_run(tmp_path):
    from semba.attack.pipeline import run_attack
    from semba.defense.config import DefenceEvaluationConfig
    from semba.defense.evaluation import run_evaluation

    run = tmp_path / "run"
    run_attack({"preset": "smoke", "synth": {"scenes": 24}, "poison": {"rate": 0.25}}, run, progress=False)
    r = run_evaluation(run, tmp_path / "ev", parts=("finetune", "stealth", "strip"), progress=False,
                       ev=DefenceEvaluationConfig(finetune_epochs=(1, 2)))
    rows = r["finetune"]["rows"]
    assert [x["epochs"] for x in rows] == [0, 1, 2] and rows[0]["a_acc"] == pytest.approx(
        json.loads((run / "results.json").read_text())["a_acc"])
    assert (tmp_path / "ev" / "clean_finetune" / "epochs_2" / "done.json").exists()
    assert r["stealth"]["n_poisoned"] >= 1
    text = (tmp_path / "ev" / "evaluation.md").read_text()
    assert "Clean fine-tuning" in text and "What a person sees" in text and "STRIP at run time" in text
    for arm in ("poisoned", "clean"):
        assert r["strip"][arm]["threshold"] is not None and r["strip"]["n_test"] == len(
            json.loads((run / "split.json").read_text())["test"])


def test_the_defence_summary_folds_seeds_with_a_t_interval(tmp_path):
    from semba.attack.lift import t_interval
    from semba.cli import main
    from semba.defense.summary import summarize

    def evaluation(name, lift0, lift5, refused, with_strip=True):
        d = tmp_path / name
        d.mkdir()
        e = {"attack_run": f"grids/x/runs/{name}",
             "finetune": {"rows": [{"epochs": 0, "c_acc": 1.0, "a_acc": 0.9, "lift": lift0},
                                   {"epochs": 5, "c_acc": 0.95, "a_acc": 0.1, "lift": lift5}]}}
        if with_strip:
            e["strip"] = {"poisoned": {"refused_triggered": refused, "fpr": 0.0},
                          "clean": {"refused_triggered": 0.0, "fpr": 0.0}}
        (d / "evaluation.json").write_text(json.dumps(e))
        return d

    runs = [evaluation("max-s0", 0.8, 0.1, 0.5), evaluation("max-s1", 0.9, -0.1, 0.7),
            evaluation("max-s2", 0.7, 0.0, 0.0, with_strip=False)]
    s = summarize(runs)
    by = {m["measure"]: m for m in s["measures"]}
    lift = by["lift, the poisoned model"]
    assert s["runs"] == ["max-s0", "max-s1", "max-s2"] and lift["values"] == [0.8, 0.9, 0.7]
    lo, hi = t_interval([0.8, 0.9, 0.7])
    assert lift["mean"] == pytest.approx(0.8) and lift["interval"] == pytest.approx([lo, min(hi, 1.0)])  # clipped
    strip = by["STRIP: triggered test images refused (poisoned model)"]
    assert strip["runs"] == ["max-s0", "max-s1"] and strip["mean"] == pytest.approx(0.6)
    assert strip["interval"][0] >= 0.0  # a share's interval is clipped to [0, 1]
    assert main(["audit", "summarize", *map(str, runs), "--out", str(tmp_path / "sum")]) == 0
    page = (tmp_path / "sum" / "summary.md").read_text()
    assert "| lift, the poisoned model | 3 | 80.0 |" in page and "max-s0 50.0, max-s1 70.0" in page
    assert (tmp_path / "sum" / "lift.png").stat().st_size > 5000
    with pytest.raises(ConfigError, match="evaluation.json not found"):
        summarize([tmp_path / "missing"])
    with pytest.raises(ConfigError, match="measured twice"):
        summarize([runs[0], runs[0]])
    audit = tmp_path / "models"  # the model audit of max-s0, measured in a folder of its own
    audit.mkdir()
    (audit / "evaluation.json").write_text(json.dumps({"attack_run": "grids/x/runs/max-s0",
                                                       "model": {"told_apart": 7, "n_models": 10, "rows": []}}))
    both = summarize([*runs, audit])
    assert both["runs"] == ["max-s0", "max-s1", "max-s2"]
    told = {m["measure"]: m for m in both["measures"]}["trigger inversion: models told apart"]
    assert told["values"] == [0.7] and told["runs"] == ["max-s0"]


@pytest.mark.slow  # an attack run and 300 reference scenes
def test_the_data_audit_of_a_run_on_a_generated_folder_needs_no_reference(tmp_path):
    """A grid's run reads its scenes from a folder semba generated (data-s<seed>, with synth.json):
    the audit makes its clean reference from the run's synth options, as for dataset: synth."""
    from semba.attack.config import SynthSpec
    from semba.attack.pipeline import ensure_synth, run_attack
    from semba.config import ConfigError
    from semba.defense.evaluation import data_audit_rates

    folder = tmp_path / "data-s0"
    ensure_synth(folder, SynthSpec(scenes=24), progress=False)
    run = tmp_path / "run"
    run_attack({"preset": "smoke", "dataset": str(folder), "synth": {"scenes": 24},
                "poison": {"rate": 0.25, "depth_mode": "hole"}}, run, progress=False)
    rows = data_audit_rates(run, tmp_path / "ev", progress=False)
    assert [r["method"] for r in rows] == ["patch", "patch", "patch", "spectral"]
    assert (tmp_path / "ev" / "reference").is_dir() and all(r["n_poisoned"] >= 1 for r in rows)
    # A folder semba did not write has no options to copy: the error names it.
    (folder / "synth.json").unlink()
    with pytest.raises(ConfigError, match="data-s0"):
        data_audit_rates(run, tmp_path / "ev2", progress=False)
