import json
import os
import signal
import subprocess
import sys
import time

import pytest
import torch
from safetensors.torch import load_file

from semba.config import ConfigError
from semba.data.imageio import read_rgb
from semba.train import TrainConfig, train

SMALL = dict(model="grconvnet", channel_size=4, input_size=48, crop_size=320, batch_size=4, seed=3)


def test_train_writes_run_folder(synth_clutter, tmp_path):
    cfg = TrainConfig(dataset=str(synth_clutter), epochs=2, **SMALL)
    res = train(cfg, tmp_path / "run", progress=False)
    rows = [json.loads(x) for x in (tmp_path / "run" / "metrics.jsonl").read_text().splitlines()]
    assert [r["epoch"] for r in rows] == [1, 2]
    assert all({"train_loss", "val_loss", "val_acc", "samples_per_s"} <= set(r) for r in rows)
    assert rows[1]["train_loss"] < rows[0]["train_loss"]  # it learns something
    for d in ("best", "last", "epochs/epoch_001", "epochs/epoch_002"):
        assert (tmp_path / "run" / d / "model.safetensors").exists()
    split = json.loads((tmp_path / "run" / "split.json").read_text())
    assert len(split["test"]) == round(24 * 0.1) and len(split["val"]) == round(24 * 0.1)
    sides = [set(split[k]) for k in ("train", "val", "test")]
    assert sum(map(len, sides)) == 24 and len(set.union(*sides)) == 24  # disjoint, and all used
    assert res.best_epoch in (1, 2)
    # The test images are scored once, by the last epoch's model, and stored with the run.
    done = json.loads((tmp_path / "run" / "done.json").read_text())
    assert res.test_acc is not None and done["test_acc"] == res.test_acc and done["test_labels"] == "dense"
    # A finished run is skipped when asked again, and other settings are refused.
    again = train(cfg, tmp_path / "run", progress=False)
    assert again.best_epoch == res.best_epoch
    with pytest.raises(ConfigError, match="other settings"):
        train(TrainConfig(dataset=str(synth_clutter), epochs=3, **SMALL), tmp_path / "run", progress=False)


def test_cpu_training_is_deterministic(synth_clutter, tmp_path):
    cfg = TrainConfig(dataset=str(synth_clutter), epochs=1, batches_per_epoch=3, keep_epochs=False, **SMALL)
    train(cfg, tmp_path / "a", progress=False)
    train(cfg, tmp_path / "b", progress=False)
    a = load_file(str(tmp_path / "a" / "last" / "model.safetensors"))
    b = load_file(str(tmp_path / "b" / "last" / "model.safetensors"))
    assert all(torch.equal(a[k], b[k]) for k in a)


def _train_cmd(data, out, epochs):
    return [sys.executable, "-m", "semba.cli", "train", "--dataset", str(data), "--model", "grconvnet",
            "--channel-size", "4", "--input-size", "48", "--crop-size", "320", "--batch-size", "4",
            "--epochs", str(epochs), "--seed", "3", "--out", str(out), "--quiet", "--resume"]


def test_killed_run_resumes_to_the_same_result(synth_clutter, tmp_path):
    epochs = 3
    subprocess.run(_train_cmd(synth_clutter, tmp_path / "whole", epochs), check=True)
    proc = subprocess.Popen(_train_cmd(synth_clutter, tmp_path / "killed", epochs))
    metrics = tmp_path / "killed" / "metrics.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if metrics.exists() and metrics.read_text().count("\n") >= 1:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (tmp_path / "killed" / "done.json").exists()
    subprocess.run(_train_cmd(synth_clutter, tmp_path / "killed", epochs), check=True)
    a = load_file(str(tmp_path / "whole" / "last" / "model.safetensors"))
    b = load_file(str(tmp_path / "killed" / "last" / "model.safetensors"))
    assert all(torch.equal(a[k], b[k]) for k in a)
    ra = [json.loads(x)["train_loss"] for x in (tmp_path / "whole" / "metrics.jsonl").read_text().splitlines()]
    rb = [json.loads(x)["train_loss"] for x in metrics.read_text().splitlines()]
    assert ra == rb


def test_torchrun_two_cpu_processes(synth_clutter, tmp_path):
    out = tmp_path / "ddp"
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node=2", "--master_port=29533",
           "-m", "semba.cli", "train", "--dataset", str(synth_clutter), "--model", "grconvnet",
           "--channel-size", "4", "--input-size", "48", "--crop-size", "320", "--batch-size", "4",
           "--epochs", "2", "--seed", "3", "--out", str(out), "--quiet", "--device", "cpu"]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = [json.loads(x) for x in (out / "metrics.jsonl").read_text().splitlines()]
    assert [x["epoch"] for x in rows] == [1, 2]  # one writer (rank 0)
    n_train = json.loads((out / "run.json").read_text())["n_train"]
    # Each rank took half of every epoch; together they covered the training set.
    assert rows[0]["train_samples"] == 2 * (n_train // 2)
    assert (out / "done.json").exists()
    from semba.models.checkpoint import load_checkpoint

    model, *_ = load_checkpoint(out / "best")
    assert model.spec.channel_size == 4


def test_eval_and_predict_cli(synth_clutter, tmp_path, capsys):
    from semba.cli import main

    cfg = TrainConfig(dataset=str(synth_clutter), epochs=1, **SMALL)
    train(cfg, tmp_path / "run", progress=False)
    assert main(["eval", "--checkpoint", str(tmp_path / "run" / "best"), "--dataset", str(synth_clutter),
                 "--split", "all", "--crop", "center", "--iou", "polygon", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"accuracy", "per_image"} and len(out["per_image"]) == 24
    assert set(out["per_image"][0]) == {"id", "correct"}
    assert main(["eval", "--run", str(tmp_path / "run"), "--dataset", str(synth_clutter), "--show", "2",
                 "--out", str(tmp_path / "ev")]) == 0
    assert (tmp_path / "ev" / "panel_001.png").exists() and (tmp_path / "ev" / "eval.json").exists()
    capsys.readouterr()
    rgb = next(synth_clutter.glob("01/pcd0100r.png"))
    depth = next(synth_clutter.glob("01/pcd0100d.tiff"))
    assert main(["predict", "--checkpoint", str(tmp_path / "run" / "best"), "--rgb", str(rgb), "--depth", str(depth),
                 "--out", str(tmp_path / "p.png")]) == 0
    pred = json.loads(capsys.readouterr().out)
    assert (tmp_path / "p.png").stat().st_size > 0 and 1 <= len(pred["grasps"]) <= 5  # --num's default
    h, w = read_rgb(rgb).shape[:2]
    for g in pred["grasps"]:  # in the source image's pixels, best first
        assert 0 <= g["x"] < w and 0 <= g["y"] < h and g["width"] > 0
    qs = [g["quality"] for g in pred["grasps"]]
    assert qs == sorted(qs, reverse=True)
    assert main(["eval", "--dataset", str(synth_clutter)]) == 2  # neither --run nor --checkpoint


def test_train_config_checks():
    with pytest.raises(ConfigError, match="epochs"):
        TrainConfig(epochs=0)
    with pytest.raises(ConfigError, match="unknown model"):
        TrainConfig(model="yolo")
    with pytest.raises(ConfigError, match="--zoom-min"):
        TrainConfig(zoom_min=0)
    with pytest.raises(ConfigError, match="--loss"):
        TrainConfig(loss_mode="huber")


def test_train_cli_names_a_bad_zoom(synth_clutter, tmp_path, capsys):
    from semba.cli import main

    assert main(["train", "--dataset", str(synth_clutter), "--zoom-min", "1.5", "--out", str(tmp_path / "r")]) == 2
    assert "--zoom-min" in capsys.readouterr().err


def test_tensorboard_log_beside_metrics(tmp_path):
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from semba.data.synth import SynthConfig, SynthDataset

    ds = SynthDataset(6, SynthConfig(mode="single"), seed=4)
    cfg = TrainConfig(model="grconvnet", channel_size=4, epochs=2, input_size=32, crop_size=240, batch_size=3,
                      tensorboard=True, loss_mode="focused")
    train(cfg, tmp_path / "run", ds, [0, 1, 2, 3], [4, 5], progress=False)
    ea = EventAccumulator(str(tmp_path / "run" / "tensorboard"))
    ea.Reload()
    rows = [json.loads(x) for x in (tmp_path / "run" / "metrics.jsonl").read_text().splitlines()]
    logged = [e.value for e in ea.Scalars("val_acc")]
    assert logged == pytest.approx([r["val_acc"] for r in rows]) and len(logged) == 2
    assert [e.step for e in ea.Scalars("train_loss")] == [1, 2]
    img = ea.Images("quality")[0]  # the two validation images side by side
    assert (img.height, img.width) == (32, 64) and len(ea.Images("quality")) == 2


def test_two_processes_writing_one_json_file_do_not_collide(tmp_path):
    """Two invocations of one grid record the same experiment.json at once: each stages its own copy."""
    import multiprocessing as mp

    target = tmp_path / "experiment.json"
    ctx = mp.get_context("spawn")
    procs = [ctx.Process(target=_write_many, args=(str(target), k)) for k in range(2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
    assert [p.exitcode for p in procs] == [0, 0]
    assert json.loads(target.read_text())["n"] in (0, 1) and not list(tmp_path.glob("*.tmp"))


def _write_many(path: str, n: int) -> None:
    from semba.jsonio import write_json

    for _ in range(300):
        write_json(path, {"n": n, "pad": "x" * 20000})
