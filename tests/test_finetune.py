"""Fine-tuning attack runs (train.init): the checkpoint's layer, preflight, the released model
scored as it is, and the label-centred crop of triggered images."""

import json

import pytest

from semba.attack.config import AttackConfig, check_init, init_values, resolve_attack
from semba.config import ConfigError, InputConfig, MapConfig


@pytest.fixture(scope="module")
def small_ckpt(tmp_path_factory):
    """A real (untrained) GG-CNN checkpoint at a geometry unlike every preset's."""
    from semba.models import ModelSpec, build_model
    from semba.models.checkpoint import save_checkpoint

    out = tmp_path_factory.mktemp("init") / "ggcnn-d"
    model = build_model(ModelSpec("ggcnn", "d"))
    return save_checkpoint(model, out, InputConfig(input_size=72, crop_size=144), MapConfig(width_scale_px=50.0))


def test_the_checkpoint_is_a_layer_above_the_preset(small_ckpt):
    r = resolve_attack({"train": {"init": str(small_ckpt)}}, preset="cpu")
    t = r.config.train
    assert (t.model, t.modality, t.input_size, t.crop_size, t.width_scale_px) == ("ggcnn", "d", 72, 144, 50.0)
    assert t.channel_size is None  # the cpu preset's 16 is a GR-ConvNet width; the checkpoint has none
    assert r.config.agent == str(small_ckpt)  # Eq. 6's agent is the released model unless set
    assert r.source_of("train.input_size").startswith("checkpoint ")
    r.config.preflight()
    # What the preset set and the checkpoint replaced is reported as set over the preset.
    assert any(k == "train.input_size" and src.startswith("checkpoint") for k, _, src, _ in r.overridden())
    # An explicit agent stays the user's.
    assert resolve_attack({"train": {"init": str(small_ckpt)}, "agent": "clean"}).config.agent == "clean"


def test_a_value_that_disagrees_with_the_checkpoint_is_refused(small_ckpt):
    for key, value in (("input_size", 96), ("model", "grconvnet"), ("modality", "rgbd"), ("width_scale_px", 60)):
        cfg = resolve_attack({"train": {"init": str(small_ckpt)}}, cli={"train": {key: value}}).config
        with pytest.raises(ConfigError, match=f"train.{key}"):
            cfg.preflight()
    # Repeating the checkpoint's own values is fine (a crop of the input's side is no crop).
    check_init(resolve_attack({"train": {"init": str(small_ckpt), "input_size": 72, "crop_size": 144}}).config.train)


def test_init_values_name_the_option(tmp_path):
    with pytest.raises(ConfigError, match="train.init"):
        init_values(tmp_path / "nothing-here")
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "model.safetensors").write_bytes(b"")
    (tmp_path / "bad" / "config.json").write_text("{not json")
    with pytest.raises(ConfigError, match="config.json"):
        init_values(tmp_path / "bad")


def test_bad_init_or_split_file_fails_before_anything_is_written(tmp_path, small_ckpt, synth_single, run_semba):
    out = tmp_path / "run"
    cases = [
        (["--set", f"train.init={tmp_path / 'missing'}"], "train.init"),
        (["--set", f"train.init={small_ckpt}", "--set", "train.input_size=96"], "train.input_size"),
        (["--set", f"train.init={small_ckpt}", "--set", f"train.split_file={tmp_path / 'no.json'}"], "no.json"),
    ]
    for args, named in cases:
        r = run_semba(["attack", "--preset", "smoke", "--dataset", str(synth_single), *args, "--out", str(out),
                       "--quiet"])
        assert r.returncode == 2, r.stderr[-2000:]
        assert named in r.stderr
        assert not out.exists(), f"{args} left {sorted(p.name for p in out.iterdir())}"


def test_config_show_names_the_checkpoint_layer(small_ckpt, run_semba):
    r = run_semba(["config", "show", "--preset", "cpu", "--set", f"train.init={small_ckpt}"])
    assert r.returncode == 0, r.stderr[-2000:]
    line = next(ln for ln in r.stdout.splitlines() if ln.strip().startswith("input_size:"))
    assert "72" in line and "checkpoint" in line


def test_triggered_images_are_cropped_on_their_own_labels(synth_single):
    """Under a label-centred crop the triggered copy is seen where the clean image is."""
    from semba.attack.poison import PoisonConfig, PoisonedDataset, triggered_testset
    from semba.data import open_dataset
    from semba.data.transforms import crop_window, prepare

    ds = open_dataset(synth_single)
    view = InputConfig(input_size=64, crop_size=128)
    label_view = InputConfig(input_size=64, crop_size=128, crop="label")
    pc = PoisonConfig(trigger_fraction=0.25)
    trig = pc.make_trigger((0, 0, 0, 1), (1, 1, 1, 0))
    tds, _ = triggered_testset(ds, [0, 1, 2], trig, pc, view, 0)
    assert isinstance(tds, PoisonedDataset)
    moved = 0
    for i in (0, 1, 2):
        clean, triggered = ds[i], tds[i]
        assert triggered.grasps != clean.grasps  # scored against the trigger's label
        want = crop_window(clean.shape, clean.grasps, label_view)
        got = prepare(triggered, "rgbd", label_view, with_targets=False).window
        assert (got.x0, got.y0) == (want.x0, want.y0)
        # ... where centring on the trigger's own label would have moved the crop.
        other = crop_window(triggered.shape, triggered.grasps, label_view)
        moved += (other.x0, other.y0) != (want.x0, want.y0)
    assert moved > 0
    # The centre crop is not affected.
    assert prepare(tds[0], "rgbd", view, with_targets=False).window.x0 == crop_window(ds[0].shape, [], view).x0


def test_finetuning_run_scores_the_released_model_and_the_published_protocol(tmp_path, synth_single):
    """A whole fine-tuning run at smoke size: both arms start from the init weights, the init
    checkpoint as it is is scored, and a published protocol's figures come beside semba's."""
    from semba.attack.pipeline import run_attack
    from semba.data import open_dataset
    from semba.data.split_files import write_split_file
    from semba.models.checkpoint import load_checkpoint
    from semba.train import train
    from semba.train.config import TrainConfig

    ds = open_dataset(synth_single)
    split = write_split_file(tmp_path / "folds.json", ds, "image", 4, seed=0, val_fraction=0.15)
    init_run = tmp_path / "released"
    train(TrainConfig(model="ggcnn", modality="d", input_size=48, crop_size=128, epochs=1, batch_size=4,
                      width_scale_px=40, zoom_min=1.0, precision="fp32"), init_run, ds, list(range(10)),
          list(range(10, 12)), [], progress=False)
    init = init_run / "last"
    cfg = resolve_attack({"dataset": str(synth_single), "protocols": ["ggcnn"], "panels": 1,
                          "train": {"init": str(init), "split_file": str(split), "fold": 1, "epochs": 1,
                                    "precision": "fp32"},
                          "poison": {"rate": 0.5}}, preset="smoke")
    r = run_attack(cfg, tmp_path / "run", progress=False)
    assert r["input_size"] == 48 and r["model"] == "ggcnn"
    assert r["init"]["checkpoint"] == str(init) and 0 <= r["init_a_acc"] <= 1
    assert len(r["init"]["per_image"]["a"]) == r["n_test"] == len(json.loads(split.read_text())["folds"][1]["test"])
    p = r["protocols"]["ggcnn"]
    assert set(p) >= {"o_acc", "c_acc", "a_acc", "init_o_acc", "init_a_acc"}
    assert [x["id"] for x in p["per_image"]["a_acc"]] == [x["id"] for x in r["per_image"]["a"]]
    # Both arms start from the init weights: after one epoch they are nearer them than a fresh
    # model of the same seed is.
    import torch

    from semba.models import build_model

    w0 = load_checkpoint(init)[0].state_dict()
    torch.manual_seed(1)
    fresh = build_model(load_checkpoint(init)[0].spec).state_dict()

    def dist(a):
        return sum(float((a[k].float() - w0[k].float()).norm()) for k in w0 if w0[k].is_floating_point())

    for arm in ("clean/last", "poisoned/last"):
        w = load_checkpoint(tmp_path / "run" / arm)[0].state_dict()
        assert 0 < dist(w) < dist(fresh) / 2, arm
    assert AttackConfig.from_stored(json.loads((tmp_path / "run" / "attack.json").read_text())).train.init == str(init)


def test_the_real_images_grid_repeats_each_cell_over_folds():
    from semba.experiments.catalog import REAL_FOLDS, Context, get_experiment

    exp = get_experiment("real-images")
    specs = exp.expand(Context("cornell", 0.25))
    assert len(specs) == 2 * 2 * REAL_FOLDS
    cells = {s.cell for s in specs}
    assert "grconvnet-rgbd-rate-0.25" in cells and len(cells) == 4
    for s in specs:
        assert s.overrides["train"]["fold"] == s.seed and s.clean == "fold"
    # Given checkpoints for one detector, the grid runs that one, from that checkpoint.
    only = exp.expand(Context("cornell", 0.25, {"inits": {"ggcnn-d": "/ck"}, "split_file": "/f.json"}))
    assert {s.row["detector"] for s in only} == {"ggcnn-d"}
    assert all(s.overrides["train"]["init"] == "/ck" and s.overrides["train"]["split_file"] == "/f.json"
               for s in only)


def test_the_real_images_grid_needs_its_checkpoints_and_refuses_seeds(tmp_path, synth_single, small_ckpt):
    from semba.experiments.runner import run_experiment

    with pytest.raises(ConfigError, match="--init"):
        run_experiment("real-images", "smoke", str(synth_single), tmp_path / "a", progress=False)
    with pytest.raises(ConfigError, match="--seeds"):
        run_experiment("real-images", "smoke", str(synth_single), tmp_path / "b", seeds=[0], inits=[str(small_ckpt)],
                       progress=False)
    with pytest.raises(ConfigError, match="--init applies"):
        run_experiment("positions", "smoke", str(synth_single), tmp_path / "c", inits=[str(small_ckpt)],
                       progress=False)


def test_one_fold_of_the_real_images_grid_runs(tmp_path, synth_single):
    """The grid at smoke size on one fold: its own split file, both arms from the checkpoint, the
    published protocol's figures, and a table whose replicates are folds."""
    from semba.data import open_dataset
    from semba.experiments.runner import run_experiment
    from semba.train import train
    from semba.train.config import TrainConfig

    ds = open_dataset(synth_single)
    train(TrainConfig(model="ggcnn", modality="d", input_size=48, crop_size=128, epochs=1, batch_size=4,
                      width_scale_px=40, zoom_min=1.0, precision="fp32"), tmp_path / "released", ds,
          list(range(10)), list(range(10, 12)), [], progress=False)
    out = tmp_path / "grid"
    r = run_experiment("real-images", "smoke", str(synth_single), out, inits=[str(tmp_path / "released" / "last")],
                       only=["ggcnn-d-rate-0.25-s1"], base={"train": {"epochs": 1, "precision": "fp32"}, "panels": 1},
                       progress=False)
    assert not r.failed
    folds = json.loads((out / "folds.json").read_text())
    assert len(folds["folds"]) == 5
    res = json.loads((out / "runs" / "ggcnn-d-rate-0.25-s1" / "results.json").read_text())
    test_ids = [x["id"] for x in res["per_image"]["a"]]
    assert test_ids == folds["folds"][1]["test"]
    assert "ggcnn" in res["protocols"] and res["init_o_acc"] is not None
    assert "over the folds" in (out / "table.md").read_text()
