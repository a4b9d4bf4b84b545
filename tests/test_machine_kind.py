"""Arms of one machine kind: a clean model or a shared run of another kind is not paired with."""

import json
import shutil
from pathlib import Path

import pytest

from semba.config import ConfigError
from semba.device import KIND_KEYS, check_same_kind, describe_kind, kind_of, machine_kind
from semba.experiments import run_experiment
from semba.experiments.executors import Task
from semba.experiments.runner import _take_shared

REPO = Path(__file__).resolve().parents[1]
COMMITTED = REPO / "docs/results/grids/positions-single-demo/runs/searched-rgbd-s0"  # options as planned today


def _other_kind() -> dict:
    mine = machine_kind()
    return {**mine, "cpu_model": mine["cpu_model"] + " (another)", "cpu_bf16_units": not mine["cpu_bf16_units"]}


def test_a_record_names_a_kind_only_when_it_has_every_part():
    mine = machine_kind()
    assert set(mine) == set(KIND_KEYS) and kind_of({**mine, "platform": "x"}) == mine
    assert kind_of({k: mine[k] for k in KIND_KEYS[:-1]}) is None and kind_of(None) is None
    check_same_kind(mine, "a model")  # this kind: taken
    check_same_kind(None, "a model")  # unrecorded (older runs): taken as it is
    with pytest.raises(ConfigError, match="a model was trained on .*another.*this machine is"):
        check_same_kind(_other_kind(), "a model")
    assert "torch" in describe_kind(mine)


def _finished(root: Path, machine: dict | None) -> Path:
    """A finished run of a grid under root: the committed run's config, its results' record."""
    run = root / "grid" / "runs" / "searched-rgbd-s0"
    run.mkdir(parents=True)
    shutil.copy(COMMITTED / "attack.json", run / "attack.json")
    done = json.loads((COMMITTED / "results.json").read_text())
    done["machine"] = machine
    (run / "results.json").write_text(json.dumps(done))
    return run


@pytest.mark.parametrize("machine, taken", [("mine", True), ("other", False), (None, False)])
def test_a_finished_run_is_shared_only_from_this_machine_kind(tmp_path, machine, taken):
    kind = {"mine": machine_kind(), "other": _other_kind(), None: None}[machine]
    _finished(tmp_path / "grids", kind)
    cfg = json.loads((COMMITTED / "attack.json").read_text())
    own = tmp_path / "mine"
    task = Task("attack", cfg, str(own / "runs" / "searched-rgbd-s0"))
    assert _take_shared(task, tmp_path / "grids", own) is taken
    assert (own / "runs" / "searched-rgbd-s0" / "shared_from.txt").exists() is taken


def test_a_clean_model_of_another_kind_is_refused_before_anything_trains(tmp_path):
    shared = tmp_path / "clean"
    kw = dict(out=tmp_path / "a", only=["max"], clean_root=shared, progress=False)
    run_experiment("depth-values", "smoke", **kw)
    (done,) = shared.glob("*/grconvnet-rgbd/done.json")
    record = json.loads(done.read_text())
    assert record["machine"] == machine_kind()  # the trainer records its kind
    assert json.loads((tmp_path / "a" / "runs" / "max" / "results.json").read_text())["clean_machine"] == machine_kind()
    done.write_text(json.dumps({**record, "machine": _other_kind()}))
    shutil.rmtree(tmp_path / "a" / "runs" / "max")  # the run needs its clean model again
    with pytest.raises(ConfigError, match=f"clean model in {done.parent}.* trained on"):
        run_experiment("depth-values", "smoke", **kw)
    assert not (tmp_path / "a" / "runs" / "max").exists()  # nothing trained
