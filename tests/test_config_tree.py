"""The attack config tree: layers, precedence, provenance, old layouts, the paper preset."""

import json

import pytest
import yaml

from semba.attack.config import AttackConfig, resolve_attack
from semba.config import ConfigError
from semba.settings import load_preset, parse_assignments


def test_precedence_default_preset_file_command_line(tmp_path):
    f = tmp_path / "a.yaml"
    f.write_text("preset: cpu\ntrain: {epochs: 7}\npoison: {rate: 0.25}\n")
    r = resolve_attack(file=f)
    assert r.config.train.input_size == 96 and r.config.train.epochs == 7 and r.config.preset == "cpu"
    # --preset replaces the file's preset; what the file sets itself stays and is listed.
    r = resolve_attack(file=f, preset="paper")
    t = r.config.train
    assert (t.input_size, t.channel_size, t.crop_size, t.loss_mode) == (224, 32, 320, "published")
    assert t.epochs == 7 and r.config.poison.rate == 0.25 and r.config.preset == "paper"
    assert ("train.epochs", 7, f"config file {f}", 50) in r.overridden()
    assert r.source_of("train.input_size") == "preset paper" and r.source_of("preset") == "command line"
    assert r.source_of("train.lr") == "default"
    # The command line wins over both.
    r = resolve_attack(file=f, preset="paper", cli=parse_assignments(["train.epochs=3", "train.input_size=64"]))
    assert r.config.train.epochs == 3 and r.config.train.input_size == 64
    assert r.source_of("train.epochs") == "command line"


def test_presets_are_package_data_and_differ():
    sizes = {p: load_preset(p)["train"]["input_size"] for p in ("smoke", "cpu", "paper")}
    assert sizes == {"smoke": 48, "cpu": 96, "paper": 224}
    with pytest.raises(ConfigError, match="preset must be one of"):
        load_preset("huge")


def test_old_flat_configs_load_into_the_tree():
    flat = {"preset": "cpu", "model": "ggcnn", "channel_size": None, "input_size": 64, "loss": "labelled",
            "width_scale_px": None, "seed": 4, "synth": {"mode": "single", "scenes": 30, "dropout_blobs": [0, 0]},
            "poison": {"rate": 0.25, "modality": "depth"}, "mssa": {"method": "zscore", "sample": None}}
    c = AttackConfig.from_dict(flat)
    assert (c.train.model, c.train.channel_size, c.train.input_size, c.train.loss_mode) == ("ggcnn", None, 64,
                                                                                             "labelled")
    # An unset (null) width scale takes the preset's.
    assert c.train.width_scale_px == load_preset("cpu")["train"]["width_scale_px"]
    assert c.train.seed == c.poison.seed == c.mssa.seed == 4
    assert c.synth.scenes == 30 and c.synth.scene.mode == "single" and c.synth.scene.sensor.dropout_blobs == (0, 0)
    assert c.poison.modality == "d" and c.mssa.method == "zscore"
    # Its stored form reads back to the same config.
    assert AttackConfig.from_dict(json.loads(json.dumps(c.to_dict()))) == c
    with pytest.raises(ConfigError, match="set it once"):
        AttackConfig.from_dict({"epochs": 3, "train": {"epochs": 4}})


def test_bad_assignments_name_the_option():
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        parse_assignments(["train.epochs"])
    with pytest.raises(ConfigError, match="train.epocs"):
        resolve_attack(cli=parse_assignments(["train.epocs=3"]))
    with pytest.raises(ConfigError, match="epochs"):
        resolve_attack(cli=parse_assignments(["train.epochs=0"]))


def test_config_show_prints_the_resolved_values_and_sources(tmp_path, capsys):
    from semba.cli import main

    f = tmp_path / "a.yaml"
    f.write_text("preset: cpu\npoison: {rate: 0.05}\ntrain: {epochs: 9}\n")
    assert main(["config", "show", str(f), "--preset", "paper"]) == 0
    out = capsys.readouterr().out
    assert "input_size: 224  # preset paper" in out and "channel_size: 32  # preset paper" in out
    assert f"epochs: 9  # config file {f} (overrides preset paper: 50)" in out
    shown = yaml.safe_load(out)
    assert shown["train"]["input_size"] == 224 and shown["poison"]["rate"] == 0.05
    assert main(["config", "show", str(f), "--json", "--set", "poison.rate=0.25"]) == 0
    j = json.loads(capsys.readouterr().out)
    assert j["config"]["poison"]["rate"] == 0.25 and j["sources"]["poison.rate"] == "command line"


def test_attack_with_preset_paper_trains_at_the_paper_sizes(tmp_path, capsys):
    """`semba attack --config F --preset paper` with F setting neither size: 224 px input, channel size 32."""
    from semba.cli import main
    from semba.models.checkpoint import load_checkpoint

    f = tmp_path / "f.yaml"
    f.write_text("preset: smoke\nsynth: {scenes: 6, seed: 3}\npoison: {rate: 0.25}\npositions: static\n")
    # Kept small by options that are not the sizes under test: one batch of two, one epoch.
    args = ["attack", "--config", str(f), "--preset", "paper", "--out", str(tmp_path / "run"), "--quiet",
            "--set", "train.epochs=1", "--set", "train.batch_size=2", "--set", "train.batches_per_epoch=1",
            "--set", "synth.scenes=6"]
    assert main(args) == 0
    run = tmp_path / "run"
    model, input_cfg, _, _ = load_checkpoint(run / "poisoned" / "last")
    assert input_cfg.input_size == 224 and model.spec.channel_size == 32
    assert json.loads((run / "clean" / "run.json").read_text())["train"]["input_size"] == 224
    report = (run / "report.md").read_text()
    assert "paper preset: input 224 px" in report and "channel size 32" in report and "1 epochs" in report
    assert "# preset paper" in (run / "config.yaml").read_text()
    # The run folder refuses the same command with other settings, naming them.
    assert main([*args[:-8], "--set", "train.epochs=2", "--set", "train.batch_size=2", "--set",
                 "train.batches_per_epoch=1", "--set", "synth.scenes=6"]) == 2
    assert "train.epochs" in capsys.readouterr().err
