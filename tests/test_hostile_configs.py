"""Wrong configs fail before any file is written, with the option's name; types are checked
(booleans are not numbers, strings are not numbers)."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from semba.attack.config import resolve_attack
from semba.attack.pipeline import run_attack
from semba.config import ConfigError
from semba.data import DatasetError
from semba.models.checkpoint import CheckpointError
from semba.settings import from_mapping
from semba.train.config import TrainConfig

CASES = {
    "unknown poison key": ({"poison": {"rate": 0.25, "bogus": 1}}, "poison.bogus"),
    "poison as a number": ({"poison": 0.25}, "poison must be a mapping"),
    "rate as a string": ({"poison": {"rate": "0.5"}}, "poison.rate must be float"),
    "rate as a boolean": ({"poison": {"rate": True}}, "poison.rate must be float"),
    "lr as a word": ({"lr": "fast"}, "train.lr must be float"),
    "workers as a word": ({"workers": "two"}, "train.workers must be int"),
    "seed as a word": ({"seed": "abc"}, "seed must be int"),
    "synth scenes as a word": ({"synth": {"scenes": "many"}}, "synth.scenes must be int"),
    "unknown synth key": ({"synth": {"bogus": 1}}, "bogus"),
    "agent missing": ({"agent": "/nope"}, "/nope: not a semba checkpoint"),
    "test seed as a word": ({"test_seed": "xyz"}, "test_seed must be int"),
    "negative channel size": ({"channel_size": -4}, "channel-size"),
    "zero channel size": ({"channel_size": 0}, "channel-size"),
    "unknown precision": ({"precision": "fp8"}, "precision"),
    "missing dataset": ({"dataset": "/nope/data"}, "/nope/data: dataset path not found"),
    "unknown format": ({"format": "bogus"}, "format must be one of"),
    "zero crop": ({"crop_size": 0}, "crop_size"),
    "test fraction over 1": ({"test_fraction": 1.5}, "test_fraction"),
    "misspelt mssa key": ({"mssa": {"smaple": 2}}, "mssa.smaple"),
    "batch size as a boolean": ({"batch_size": True}, "batch_size must be int"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_wrong_attack_configs_fail_before_any_file(tmp_path, name):
    case, words = CASES[name]
    out = tmp_path / "run"
    with pytest.raises((ConfigError, DatasetError, CheckpointError)) as e:
        run_attack({"preset": "smoke", **case}, out, progress=False)
    assert words in str(e.value), str(e.value)
    assert not out.exists() or not any(out.iterdir()), sorted(out.iterdir())


def test_a_corrected_rerun_into_the_same_folder_starts(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(DatasetError):
        run_attack({"preset": "smoke", "dataset": str(tmp_path / "nope")}, out, progress=False)
    # Nothing recorded, so the corrected config is not refused as "other settings".
    cfg = resolve_attack(file={"preset": "smoke"})
    assert cfg.config.dataset == "synth"
    assert not (out / "attack.json").exists()


# Values of every YAML scalar type: only the right ones may pass, and nothing but ConfigError
# may come out.
yaml_scalars = st.one_of(st.none(), st.booleans(), st.integers(-10 ** 12, 10 ** 12),
                         st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(field=st.sampled_from(["epochs", "batch_size", "input_size", "crop_size", "lr", "seed", "workers",
                              "channel_size", "zoom_min", "width_scale_px", "test_fraction", "val_fraction",
                              "cache", "precision", "loss_mode", "lr_schedule", "modality"]),
       value=yaml_scalars)
def test_train_config_schema_accepts_only_its_types(field, value):
    try:
        cfg = from_mapping(TrainConfig, {field: value}, "train")
    except ConfigError:
        return
    got = getattr(cfg, field)
    # Whatever passed has the field's type: never a bool for a number, never a string for one.
    if field in ("epochs", "batch_size", "input_size", "seed", "workers"):
        assert type(got) is int
    elif field in ("crop_size", "channel_size"):
        assert got is None or (type(got) is int and got >= 1)
    elif field in ("lr", "zoom_min", "width_scale_px", "test_fraction", "val_fraction"):
        assert type(got) in (int, float)
    elif field == "cache":
        assert type(got) is bool
    else:
        assert isinstance(got, str)


# The schema test above passes if every value is refused; each field must also take a right one.
GOOD = {"epochs": 3, "batch_size": 4, "input_size": 64, "crop_size": 128, "lr": 0.01, "seed": 5, "workers": 0,
        "channel_size": 8, "zoom_min": 0.5, "width_scale_px": 60.0, "test_fraction": 0.2, "val_fraction": 0.1,
        "cache": True, "precision": "fp32", "loss_mode": "labelled", "lr_schedule": "cosine", "modality": "rgb"}


@pytest.mark.parametrize("field", sorted(GOOD))
def test_train_config_schema_takes_a_right_value_of_every_field(field):
    assert getattr(from_mapping(TrainConfig, {field: GOOD[field]}, "train"), field) == GOOD[field]
    with pytest.raises(ConfigError):  # and a string where a number (or a number where a name) belongs
        from_mapping(TrainConfig, {field: 1.5 if isinstance(GOOD[field], str) else "x"}, "train")
