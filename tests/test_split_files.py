"""Split files: K folds whose test sides partition the data, read back by train, eval and attack."""

from __future__ import annotations

import json

import numpy as np
import pytest

from semba.config import ConfigError
from semba.data import MemoryDataset, Sample, open_dataset
from semba.data.split_files import make_folds, read_split_file, write_split_file
from semba.grasp import Grasp


def memory(n, objects=None):
    rgb = np.zeros((8, 8, 3), np.uint8)
    return MemoryDataset([Sample(f"s{i}", rgb, np.ones((8, 8), np.float32), [Grasp(4, 4, 0, 3, 2)],
                                 object_id=None if objects is None else objects[i]) for i in range(n)])


def test_five_folds_partition_the_images_and_are_disjoint():
    ds = memory(47)
    folds = make_folds(ds, "image", 5, seed=3)
    tests = sorted(i for _, _, te in folds for i in te)
    assert tests == list(range(47))  # every image tested exactly once
    for tr, va, te in folds:
        assert not (set(tr) & set(va) or set(tr) & set(te) or set(va) & set(te))
        assert sorted(tr + va + te) == list(range(47))
        assert abs(len(va) - 5) <= 1
    assert folds == make_folds(ds, "image", 5, seed=3)
    assert folds != make_folds(ds, "image", 5, seed=4)


def test_object_folds_keep_each_object_on_one_side():
    objs = [f"o{i // 3}" for i in range(30)]
    ds = memory(30, objs)
    for tr, va, te in make_folds(ds, "object", 5, seed=0):
        sides = [{objs[i] for i in side} for side in (tr, va, te)]
        assert not (sides[0] & sides[1] or sides[0] & sides[2] or sides[1] & sides[2])
    with pytest.raises(ConfigError, match="needs object ids"):
        make_folds(memory(10), "object", 2)


def test_split_file_round_trip_and_errors(tmp_path):
    ds = memory(20)
    f = write_split_file(tmp_path / "s.json", ds, "image", 4, seed=1)
    for k in range(4):
        assert read_split_file(f, ds, k) == make_folds(ds, "image", 4, seed=1)[k]
    with pytest.raises(ConfigError, match="--fold must be in"):
        read_split_file(f, ds, 4)
    with pytest.raises(ConfigError, match="ids not in"):
        read_split_file(f, memory(10), 0)
    doc = json.loads(f.read_text())
    doc["folds"][0]["val"].append(doc["folds"][0]["test"][0])
    f.write_text(json.dumps(doc))
    with pytest.raises(ConfigError, match="listed twice"):
        read_split_file(f, ds, 0)
    (tmp_path / "bad.json").write_text("[1, 2]")
    with pytest.raises(ConfigError, match="not a semba split file"):
        read_split_file(tmp_path / "bad.json", ds)


def test_training_uses_the_split_files_images(tmp_path, synth_single):
    from semba.train import TrainConfig, train

    ds = open_dataset(synth_single)
    f = write_split_file(tmp_path / "split.json", ds, "image", 4, seed=2)
    cfg = TrainConfig(model="ggcnn", epochs=1, input_size=32, crop_size=64, batch_size=4, split_file=str(f), fold=2)
    train(cfg, tmp_path / "run", ds, progress=False)
    stored = json.loads((tmp_path / "run" / "split.json").read_text())
    fold = json.loads(f.read_text())["folds"][2]
    assert stored == {k: fold[k] for k in ("train", "val", "test")}


def test_cornell_object_wise_split_needs_and_reads_the_object_file(tmp_path):
    from semba.data.cornell import write_cornell
    from semba.data.sample import DatasetError

    rgb = np.zeros((48, 64, 3), np.uint8)
    depth = np.ones((48, 64), np.float32)
    write_cornell([Sample(f"pcd{100 + k:04d}", rgb, depth, [Grasp(30.0, 20.0, 0.0, 12.0, 6.0)]) for k in range(12)],
                  tmp_path)
    with pytest.raises(ConfigError, match="z.txt"):
        make_folds(open_dataset(tmp_path, "cornell"), "object", folds=3)
    # Three views per object, as Cornell photographs each object several times.
    (tmp_path / "z.txt").write_text("".join(f"{100 + k} {k // 3} thing_{k // 3}\n" for k in range(12)))
    ds = open_dataset(tmp_path, "cornell")
    assert [ds.object_of(i) for i in range(4)] == ["0", "0", "0", "1"]
    for tr, _, te in make_folds(ds, "object", folds=4, val_fraction=0.0):
        assert len(te) == 3 and {ds.object_of(i) for i in te}.isdisjoint({ds.object_of(i) for i in tr})
    (tmp_path / "z.txt").write_text("100 0\nbad line\n")
    with pytest.raises(DatasetError, match=r"z.txt:2"):
        open_dataset(tmp_path, "cornell")
