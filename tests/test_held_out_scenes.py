"""Held-out scenes: each seed its own scenes, test scenes from a range used for nothing else."""

import json

import numpy as np
import pytest

from semba.attack.config import AttackConfig, SynthSpec
from semba.config import SCENE_SEEDS, ConfigError
from semba.data import open_dataset
from semba.data.synth import SceneGenerator, SynthConfig, held_out_test, scene_key, write_synth
from semba.train.config import TrainConfig
from semba.train.trainer import config_split


def test_the_last_scenes_come_from_the_held_out_range(tmp_path):
    cfg = SynthConfig(mode="single")
    out = write_synth(tmp_path / "d", 10, cfg, seed=3, progress=False, test_scenes=2)
    ds = open_dataset(out, "cornell")
    gen = SceneGenerator(cfg)
    assert scene_key(7, 10, 3, 2) == (3, 7) and scene_key(8, 10, 3, 2) == (SCENE_SEEDS.test + 3, 0)
    # The files are the scenes those keys render: training scenes of seed 3, test scenes of the test range.
    assert np.array_equal(ds[1].rgb, gen.render(3, 1).rgb)
    assert np.array_equal(ds[9].rgb, gen.render(SCENE_SEEDS.test + 3, 1).rgb)
    assert held_out_test(out) == [ds.ids[8], ds.ids[9]]
    tr, va, te = config_split(TrainConfig(val_fraction=0.2), ds)
    assert te == [8, 9] and len(va) == 2 and sorted(tr + va) == list(range(8))
    assert json.loads((out / "synth.json").read_text())["test_scenes"] == 2
    # The same folder asked for with other held-out settings is refused, naming it.
    with pytest.raises(ConfigError, match="other settings"):
        write_synth(out, 10, cfg, seed=3, progress=False, test_scenes=3)
    assert SCENE_SEEDS.role(3) == "victim" and SCENE_SEEDS.role(SCENE_SEEDS.test + 3) == "test"
    assert SCENE_SEEDS.role(SCENE_SEEDS.attacker) == "attacker"


def test_data_without_held_out_scenes_split_as_before(synth_single):
    assert held_out_test(synth_single) is None
    ds = open_dataset(synth_single, "cornell")
    from semba.data.splits import split_three

    assert config_split(TrainConfig(), ds) == split_three(ds, 0.1, 0.1, 0, "image")


def test_each_seed_draws_its_own_scenes_and_old_configs_keep_one_set():
    new = AttackConfig.from_dict({"preset": "cpu", "seed": 2})
    assert new.synth.seed == 2 and new.synth.test_fraction == 0.1 and new.synth.test_scenes == 60
    old = AttackConfig.from_stored({"preset": "cpu", "synth": {"scenes": 600, "seed": 0}})
    assert old.synth.test_fraction is None and old.synth.test_scenes == 0 and old.agent == "clean"
    assert old.poison.label == "fixed" and old.poison.mark_contrast is False
    with pytest.raises(ConfigError, match="synth.test_fraction"):
        SynthSpec(scenes=1, test_fraction=0.05)  # no training scene
    with pytest.raises(ConfigError, match="synth.test_fraction"):
        SynthSpec(test_fraction=1.5)
