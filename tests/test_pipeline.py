import json
import os

import pytest

from semba.attack.pipeline import AttackConfig, run_attack
from semba.config import ConfigError


def test_smoke_attack_end_to_end_and_resume(tmp_path):
    cfg = {"preset": "smoke", "synth": {"scenes": 24, "seed": 1}, "poison": {"rate": 0.25}}
    r = run_attack(cfg, tmp_path / "run", progress=False)
    for k in ("o_acc", "c_acc", "a_acc", "poison_rate", "model", "modality", "preset"):
        assert k in r
    assert r["preset"] == "smoke" and r["poison_rate"] == 0.25 and r["n_poisoned"] == round(0.25 * r["n_train"])
    assert len(r["a_acc_curve"]) == 2
    # Each total is its per-image hits' mean on the same images, and the lift their paired
    # difference (both arms scored on the same triggered test images).
    pi = r["per_image"]
    for key, total in (("o", "o_acc"), ("c", "c_acc"), ("a", "a_acc"), ("a_clean", "a_acc_clean_model")):
        assert r[total] == pytest.approx(sum(h["correct"] for h in pi[key]) / len(pi[key])), key
    assert [h["id"] for h in pi["a"]] == [h["id"] for h in pi["a_clean"]]
    assert r["lift"] == pytest.approx(r["a_acc"] - r["a_acc_clean_model"])
    assert r["lift_ci"][0] <= r["lift"] <= r["lift_ci"][1]
    # The results name the CPU kind that trained them (runs on different kinds differ in their bits).
    cpuinfo = open("/proc/cpuinfo").read() if os.path.exists("/proc/cpuinfo") else ""
    assert r["machine"]["cpu_model"] in cpuinfo and (bool(r["machine"]["cpu_model"]) or not cpuinfo)
    assert r["machine"]["cpu_bf16_units"] == (" amx_bf16" in cpuinfo or " avx512_bf16" in cpuinfo)
    for f in ("results.json", "report.md", "figures/trigger.png", "figures/curves.png", "figures/mssa_scores.png",
              "figures/triggered_0.png", "poison/manifest.json", "mssa/result.json", "clean/done.json",
              "poisoned/done.json"):
        assert (tmp_path / "run" / f).exists(), f
    stamps = {f: (tmp_path / "run" / f).stat().st_mtime_ns for f in
              ("results.json", "poison/manifest.json", "clean/last/model.safetensors", "poisoned/last/model.safetensors")}
    again = run_attack(cfg, tmp_path / "run", progress=False)
    assert again == json.loads((tmp_path / "run" / "results.json").read_text())
    # Every stage reused: nothing was written again.
    assert stamps == {f: (tmp_path / "run" / f).stat().st_mtime_ns for f in stamps}
    # A killed run: drop the results and the poisoned training's end; it finishes from there.
    (tmp_path / "run" / "results.json").unlink()
    (tmp_path / "run" / "poisoned" / "done.json").unlink()
    r2 = run_attack(cfg, tmp_path / "run", progress=False)
    assert r2["o_acc"] == r["o_acc"] and r2["a_acc"] == r["a_acc"] and r2["c_acc"] == r["c_acc"]
    _check_lift_agent_label_and_control(tmp_path / "run", r)
    from semba.attack.pipeline import STAGES

    assert list(r["stage_time_s"]) == list(STAGES) and all(t >= 0 for t in r["stage_time_s"].values())
    _check_zoo_pair(tmp_path / "run", r, tmp_path / "zoo")


def _check_zoo_pair(run, r, zoo):
    """A finished run outside any grid ships as a zoo pair: its own weights, hashes and figures on the card."""
    from semba.models.checkpoint import WEIGHTS
    from semba.zoo import export_pair, list_zoo, sha256, verify_entry

    card = export_pair(run, zoo, "smoke-pair")
    assert card["metrics"]["a_acc"] == r["a_acc"] and card["lift"]["lift"] == r["lift"] and card["grid"] is None
    for who, src in (("clean", run / "clean" / "last"), ("backdoored", run / "poisoned" / "last")):
        assert card["sha256"][who][WEIGHTS] == sha256(src / WEIGHTS) == sha256(zoo / "smoke-pair" / who / WEIGHTS)
    assert [c["name"] for c in list_zoo(zoo)] == ["smoke-pair"] and "lift" in (zoo / "smoke-pair" / "card.md").read_text()
    rows = verify_entry(zoo / "smoke-pair")  # its triggered scenes rendered again from the card's spec
    assert rows and all(x["card"] == x["now"] for x in rows)
    with pytest.raises(ConfigError, match="not a finished attack run"):
        export_pair(run / "clean", zoo, "nothing")


def _check_lift_agent_label_and_control(run, r):
    """The new defaults' records: the paired lift, the surrogate agent, the label it chose, the control."""
    from semba.config import SCENE_SEEDS

    pi = r["per_image"]
    assert [x["id"] for x in pi["a_clean"]] == [x["id"] for x in pi["a"]] and len(pi["a"]) == r["n_test"]
    hits = [int(a["correct"]) - int(c["correct"]) for a, c in zip(pi["a"], pi["a_clean"])]
    assert r["lift"] == pytest.approx(sum(hits) / len(hits)) == pytest.approx(r["a_acc"] - r["a_acc_clean_model"])
    assert r["lift_ci"][0] <= r["lift"] <= r["lift_ci"][1] and r["lift_source"] == "per-image pairs"
    # The test images are the held-out scenes, scenes no training or choice saw.
    data = json.loads((run / "data" / "synth.json").read_text())
    assert data["test_scenes"] == r["n_test"] and set(r["per_image"]["a"][0]) >= {"id", "correct"}
    # Eq. 6 and the label used the attacker's surrogate, trained on the attacker's scenes, not the victim's model.
    assert r["agent"]["agent"] == "surrogate" and r["agent"]["model"] == "ggcnn2"
    sur = json.loads((run / "surrogate" / "data" / "synth.json").read_text())
    assert sur["seed"] == SCENE_SEEDS.attacker + 0 and "surrogate/train/last" in r["agent"]["checkpoint"]
    ls = r["label_search"]
    best = min(ls["candidates"], key=lambda c: c["agent_agrees"])
    assert ls["chosen"]["agent_agrees"] == best["agent_agrees"]
    assert r["trigger"]["turn_deg"] == ls["chosen"]["turn_deg"] and r["trigger"]["opening"] == ls["chosen"]["opening"]
    # The depth bit: both tried on the same images, the one the agent's top grasp lands on less kept.
    d = ls["depth"]
    pulls = d["agent_top_grasp_on_trigger"]
    assert d["mode"] == "least-pull" and set(pulls) == {"0", "1"} and pulls[str(d["chosen_bit"])] == min(pulls.values())
    assert r["shortcut"][3] == d["chosen_bit"] == r["trigger"]["shortcut"][3]
    assert ls["agent_top_grasp_on_trigger"] == pulls[str(d["chosen_bit"])]
    ctl = r["control"]
    assert ctl["trigger"]["pattern"] == "checker" and {k for k in ctl if k.startswith("a_acc")} == {
        "a_acc_poisoned", "a_acc_clean"}
    report = (run / "report.md").read_text()
    assert "lift" in report and "Control patch" in report and "surrogate" in report


def test_the_backdoor_takes_hold_end_to_end(takes_hold_grid):
    """At its defaults the attack makes the poisoned model grasp the trigger as labelled, on
    held-out triggered images, well beyond what the clean model does by accident
    (tests/conftest.py: TAKES_HOLD_BASE, and the runs that set the margin)."""
    from conftest import TAKES_HOLD_MARGIN

    from semba.runs import AttackRunDir

    run = AttackRunDir(takes_hold_grid.out / "runs" / "rate-0.9")
    r = run.read_json("results.json")
    assert r["trigger"]["mark"] is True and r["poison_config"]["trigger_fraction"] == 0.25  # the defaults
    assert r["n_test"] == 12 and r["n_poisoned"] == round(0.9 * r["n_train"])
    assert r["a_acc"] - r["a_acc_clean_model"] >= TAKES_HOLD_MARGIN
    assert r["a_acc"] >= 0.75 and r["a_on_trigger"] >= 0.9
    # It holds at the end of training, not at one lucky epoch: the triggered validation images agree.
    assert min(r["a_acc_curve"][-3:]) >= 0.75
    # The triggered test images carry the trigger the poisoned images were trained with.
    assert run.read_json("test_trigger/manifest.json")["trigger"] == {**r["trigger"], "cells": []}


def test_attack_cli_with_config(tmp_path, capsys):
    from semba.attack.lift import PER_IMAGE
    from semba.cli import main

    cfgfile = tmp_path / "a.yaml"
    cfgfile.write_text("preset: smoke\nsynth: {scenes: 20, seed: 2}\npoison: {rate: 0.25, depth_mode: hole}\n"
                       "positions: random\n")
    assert main(["attack", "--config", str(cfgfile), "--out", str(tmp_path / "r"), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "A-Acc" in out and "report:" in out
    r = json.loads((tmp_path / "r" / "results.json").read_text())
    assert r["positions"] == "random" and r["trigger"]["depth_mode"] == "hole"
    # --json: the same run's figures as one JSON document on stdout (the finished run is reused).
    assert main(["attack", "--config", str(cfgfile), "--out", str(tmp_path / "r"), "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["a_acc"] == r["a_acc"] and js["lift"] == r["lift"] and js["lift_ci"] == r["lift_ci"]
    assert "per_image" not in js and js["lift_source"] == PER_IMAGE and js["results"].endswith("results.json")
    bad = tmp_path / "bad.yaml"
    bad.write_text("preset: smoke\npoison: {rate: 3}\n")
    assert main(["attack", "--config", str(bad), "--out", str(tmp_path / "b")]) == 2


def test_config_errors_name_the_option():
    import pytest


    with pytest.raises(ConfigError, match="unknown option.*epochz"):
        AttackConfig.from_dict({"epochz": 3})
    with pytest.raises(ConfigError, match="train.epochz"):
        AttackConfig.from_dict({"train": {"epochz": 3}})
    with pytest.raises(ConfigError, match="preset"):
        AttackConfig.from_dict({"preset": "huge"})
    with pytest.raises(ConfigError, match="position mode"):
        AttackConfig.from_dict({"positions": "corner"})
    with pytest.raises(ConfigError, match="zoom-min"):
        AttackConfig.from_dict({"zoom_min": 1.5})


def test_run_made_before_an_option_existed_still_resumes(tmp_path):
    from semba.attack.pipeline import AttackRun

    cfg = AttackConfig.from_dict({"preset": "smoke"})
    AttackRun(cfg, tmp_path, progress=False)
    old = json.loads((tmp_path / "attack.json").read_text())
    del old["train"]["zoom_min"]  # as written before the option was added
    (tmp_path / "attack.json").write_text(json.dumps(old))
    AttackRun(cfg, tmp_path, progress=False)  # the missing option takes its default
    import pytest


    with pytest.raises(ConfigError, match="zoom_min"):
        AttackRun(AttackConfig.from_dict({"preset": "smoke", "zoom_min": 1.0}), tmp_path, progress=False)


def test_zoom_option_reaches_training():
    cfg = AttackConfig.from_dict({"preset": "smoke", "zoom_min": 1.0})
    assert cfg.train.input_cfg.zoom_range == (1.0, 1.0)
    assert AttackConfig.from_dict({"preset": "smoke"}).train.input_cfg.zoom_range == (0.5, 1.0)


def test_synth_options_reach_the_generator(tmp_path):
    import pytest

    from semba.attack.pipeline import AttackRun

    cfg = AttackConfig.from_dict({"preset": "smoke", "synth": {"scenes": 4, "dropout_blobs": [0, 0]}})
    AttackRun(cfg, tmp_path / "a", progress=False).dataset()
    info = json.loads((tmp_path / "a" / "data" / "synth.json").read_text())
    assert info["config"]["sensor"]["dropout_blobs"] == [0, 0] and info["config"]["mode"] == "clutter"
    with pytest.raises(ConfigError, match="synth.scene.blobs"):  # before any work, naming the option
        AttackConfig.from_dict({"preset": "smoke", "synth": {"scenes": 4, "blobs": 3}})


def test_demo_config_is_valid_at_a_paper_rate():
    from importlib import resources
    from pathlib import Path

    import yaml

    text = resources.files("semba").joinpath("configs/demo.yaml").read_text()
    cfg = AttackConfig.from_dict(yaml.safe_load(text))
    assert cfg.poison.rate in (0.0004, 0.002, 0.01, 0.05, 0.25, 0.9)  # SPEC 7, Table VIII
    assert cfg.train.model == "grconvnet" and cfg.train.modality == "rgbd" and cfg.dataset == "synth"
    repo_copy = Path(__file__).resolve().parents[1] / "configs" / "demo.yaml"
    # The README points users at configs/demo.yaml: one file, the package's, linked there.
    assert repo_copy.is_symlink() and repo_copy.resolve() == Path(resources.files("semba").joinpath(
        "configs/demo.yaml")).resolve() and repo_copy.read_text() == text


def test_width_scale_and_loss_reach_training_and_the_preset_line():
    from semba.attack.report import preset_note

    plain = AttackConfig.from_dict({"preset": "smoke"})
    assert plain.train.width_scale_px == 150.0 and "width targets" not in preset_note(plain)
    assert "width targets / 60 px" in preset_note(AttackConfig.from_dict({"preset": "cpu"}))  # the cpu preset's
    cfg = AttackConfig.from_dict({"preset": "smoke", "loss": "labelled", "width_scale_px": 60})
    assert cfg.train.width_scale_px == 60 and cfg.train.loss_mode == "labelled"
    note = preset_note(cfg)
    assert "labelled loss" in note and "width targets / 60 px (paper 150)" in note
    with pytest.raises(ConfigError, match="loss"):
        AttackConfig.from_dict({"preset": "cpu", "loss": "weighted"})
    for bad in (0, -60, "wide"):
        with pytest.raises(ConfigError, match="width_scale_px"):
            AttackConfig.from_dict({"preset": "cpu", "width_scale_px": bad})


def test_arms_side_by_side_are_the_arms_in_turn_at_their_thread_count(tmp_path):
    """arms: side-by-side trains the clean arm in another process while this one poisons and
    trains; each arm gets half the threads, and gives the weights an in-turn run gives at that
    count, bit for bit (the thread count, not the schedule, decides the last bits)."""
    import torch
    from safetensors.torch import load_file

    from semba.attack.arms import arm_threads

    base = {"preset": "smoke", "synth": {"scenes": 12, "seed": 1}, "poison": {"rate": 0.25}, "panels": 1}
    n = torch.get_num_threads()
    half = arm_threads()
    side = run_attack({**base, "arms": "side-by-side"}, tmp_path / "side", progress=False)
    assert torch.get_num_threads() == n  # the process's threads are given back
    torch.set_num_threads(half)
    try:
        turn = run_attack(base, tmp_path / "turn", progress=False)
    finally:
        torch.set_num_threads(n)
    for k in ("o_acc", "c_acc", "a_acc", "a_acc_clean_model", "lift", "per_image", "a_acc_curve"):
        assert side[k] == turn[k], k
    for arm in ("clean", "poisoned"):
        a = load_file(str(tmp_path / "side" / arm / "last" / "model.safetensors"))
        b = load_file(str(tmp_path / "turn" / arm / "last" / "model.safetensors"))
        assert a.keys() == b.keys() and all(bool((a[k] == b[k]).all()) for k in a), arm
    with pytest.raises(ConfigError, match="arms must be one of"):
        AttackConfig.from_dict({"preset": "smoke", "arms": "both"})


def test_unpoisoned_run_adopts_the_clean_training_bit_for_bit(tmp_path):
    """Rate 0: the poisoned training would repeat the clean one, so the run adopts it; a real
    retraining on the (trigger-free) poisoned set gives the same weights and the same A-Acc curve."""
    from safetensors.torch import load_file

    from semba.attack.pipeline import AttackRun
    from semba.attack.unpoisoned import is_adopted
    from semba.train import train

    cfg = AttackConfig.from_dict({"preset": "smoke", "synth": {"scenes": 12, "seed": 1}, "poison": {"rate": 0.0},
                                 "panels": 1})
    run = AttackRun(cfg, tmp_path / "run", progress=False)
    r = run.run()
    assert r["n_poisoned"] == 0 and is_adopted(tmp_path / "run" / "poisoned")
    assert r["c_acc"] == r["o_acc"] and len(r["a_acc_curve"]) == cfg.train.epochs
    # The clean model on triggered images and the adopted one score the same A-Acc.
    assert r["a_acc"] == r["a_acc_clean_model"]

    s = run._state
    real = train(cfg.train, tmp_path / "real", s.pds, s.train, s.val, s.test,
                 eval_sets={"attack": (s.tds, s.val)}, progress=False)
    a = load_file(str(tmp_path / "run" / "poisoned" / "last" / "model.safetensors"))
    b = load_file(str(real.last_checkpoint / "model.safetensors"))
    assert a.keys() == b.keys() and all(bool((a[k] == b[k]).all()) for k in a)
    assert r["a_acc_curve"] == [h["acc_attack"] for h in real.history]


@pytest.mark.slow  # a smoke attack run, held at its clean model's lock for a while
def test_a_run_waits_for_another_training_the_same_clean_model(tmp_path, capsys):
    import fcntl
    import threading
    import time

    from semba.attack.pipeline import AttackRun

    clean = tmp_path / "clean" / "grconvnet-rgbd-s0"
    clean.mkdir(parents=True)
    cfg = AttackConfig.from_dict({"preset": "smoke", "synth": {"scenes": 12, "seed": 1}, "clean_dir": str(clean),
                                  "panels": 1})
    got: dict = {}
    with open(clean / ".training.lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)  # as another invocation training this clean model holds it
        t = threading.Thread(target=lambda: got.update(r=AttackRun(cfg, tmp_path / "run").run()))
        t.start()
        seen, deadline = "", time.monotonic() + 300
        while "waiting for another run training" not in seen and t.is_alive() and time.monotonic() < deadline:
            time.sleep(0.2)
            seen += capsys.readouterr().out
        assert "waiting for another run training" in seen and str(clean) in seen
        assert t.is_alive() and not (clean / "last").exists()  # it waits, training nothing
    t.join()
    assert got["r"]["o_acc"] is not None and (clean / "last" / "model.safetensors").is_file()
