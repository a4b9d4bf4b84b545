"""Splits as files: the exact train / validation / test images of a result, by id.

`semba data split DATASET --kind image|object --folds K --seed S --out F` writes one file
holding K folds; `train`, `eval` and `attack` take it as `--split-file F` (and `--fold k`),
so a number names the images it was measured on, and K = 5 is the five-fold
cross-validation the published grasp papers report. With K = 1 the split is
`split_three`'s (the paper's image-wise 90/10 with --val-fraction 0 --test-fraction 0.1).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np

from ..config import ConfigError
from ..jsonio import write_json
from .sample import GraspDataset
from .splits import SPLITS, draw_units, no_object_ids, split_three

FORMAT = "semba-split/1"


def make_folds(ds: GraspDataset, kind: str = "image", folds: int = 1, seed: int = 0, val_fraction: float = 0.1,
               test_fraction: float = 0.1) -> list[tuple[list[int], list[int], list[int]]]:
    """(train, val, test) index lists per fold. With folds > 1 the test sides partition the
    dataset (every image tested exactly once); validation is val_fraction of all images,
    drawn from the rest of each fold."""
    if kind not in SPLITS:
        raise ConfigError(f"--kind must be one of {SPLITS}, got {kind!r}")
    if isinstance(folds, bool) or not isinstance(folds, int) or folds < 1:
        raise ConfigError(f"--folds must be a positive integer, got {folds!r}")
    if folds == 1:
        return [split_three(ds, val_fraction, test_fraction, seed, kind)]
    n = len(ds)
    units = [ds.object_of(i) for i in range(n)] if kind == "object" else list(range(n))
    if kind == "object" and any(u is None for u in units):
        raise no_object_ids(ds)
    uniq = sorted(set(units), key=str)
    if len(uniq) < folds:
        raise ConfigError(f"--folds {folds}: the dataset has only {len(uniq)} {'objects' if kind == 'object' else 'images'}")
    rng = np.random.default_rng(seed)
    parts = np.array_split(rng.permutation(len(uniq)), folds)
    out = []
    for k, part in enumerate(parts):
        test_units = {uniq[j] for j in part}
        test = [i for i in range(n) if units[i] in test_units]
        rest = [i for i in range(n) if units[i] not in test_units]
        chosen = draw_units([units[i] for i in rest], int(round(n * val_fraction)),
                            np.random.default_rng([seed, k, 1]))
        val = [i for i in rest if units[i] in chosen]
        train = [i for i in rest if units[i] not in chosen]
        if not train:
            raise ConfigError(f"fold {k} left no training images")
        out.append((train, val, test))
    return out


def published_order(ds: GraspDataset) -> list[int]:
    """Sample indices in the published readers' order: their label files' paths, sorted."""
    files = [ds.label_file(i) for i in range(len(ds))]
    if any(f is None for f in files):
        raise ConfigError(f"a published split orders label files by path; the {ds.format} layout has none")
    return sorted(range(len(ds)), key=lambda i: str(files[i]))


def published_split(ds: GraspDataset, train_fraction: float = 0.9, shuffle_seed: int | None = None,
                    rotate: float = 0.0) -> tuple[list[int], list[int], list[int]]:
    """(train, [], test) as the published GR-ConvNet and GG-CNN scripts split: the files in
    sorted path order, the start moved by int(n * rotate), shuffled with NumPy's legacy
    generator where a seed is given (`np.random.seed(s); np.random.shuffle(...)`), the first
    floor(n * train_fraction) for training, the rest for testing; no validation side."""
    if not 0.0 <= train_fraction < 1.0:
        raise ConfigError(f"--train-fraction must be in [0, 1), got {train_fraction}")
    if not 0.0 <= rotate < 1.0:
        raise ConfigError(f"--rotate must be in [0, 1), got {rotate}")
    order = published_order(ds)
    n = len(order)
    k = int(n * rotate)
    order = order[k:] + order[:k]
    pos = list(range(n))
    if shuffle_seed is not None:
        np.random.RandomState(shuffle_seed).shuffle(pos)  # the legacy global generator's algorithm
    cut = int(np.floor(train_fraction * n))
    return [order[j] for j in pos[:cut]], [], [order[j] for j in pos[cut:]]


def write_split_file(path: str | Path, ds: GraspDataset, kind: str = "image", folds: int = 1, seed: int = 0,
                     val_fraction: float = 0.1, test_fraction: float = 0.1,
                     published: dict | None = None) -> Path:
    """published: {train_fraction, shuffle_seed, rotate} writes the published scripts' split
    (one fold) instead of a seeded one."""
    path = Path(path)
    if published is not None:
        fl = [published_split(ds, **published)]
        doc = {"kind": "published", **published}
    else:
        fl = make_folds(ds, kind, folds, seed, val_fraction, test_fraction)
        doc = {"kind": kind, "seed": seed, "val_fraction": val_fraction,
               "test_fraction": None if folds > 1 else test_fraction}
    doc = {"format": FORMAT, "dataset": str(ds.root), "dataset_format": ds.format, "samples": len(ds), **doc,
           "folds": [{name: [ds.ids[i] for i in idx] for name, idx in zip(("train", "val", "test"), f)} for f in fl]}
    return write_json(path, doc, indent=1)


def read_split_file(path: str | Path, ds: GraspDataset, fold: int = 0) -> tuple[list[int], list[int], list[int]]:
    """The (train, val, test) indices of `fold` in `ds`; every id must be in the dataset once."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: split file not found")
    try:
        doc = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ConfigError(f"{path}: not a split file ({e})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or not isinstance(doc.get("folds"), list):
        raise ConfigError(f"{path}: not a semba split file (format {FORMAT})")
    n_folds = len(doc["folds"])
    if isinstance(fold, bool) or not isinstance(fold, int) or not 0 <= fold < n_folds:
        raise ConfigError(f"--fold must be in [0, {n_folds - 1}] for {path}, got {fold!r}")
    f = doc["folds"][fold]
    where = {k: i for i, k in enumerate(ds.ids)}
    out, seen = [], set()
    for name in ("train", "val", "test"):
        ids = f.get(name, [])
        if not isinstance(ids, list) or not all(isinstance(x, str) for x in ids):
            raise ConfigError(f"{path}: fold {fold} {name} is not a list of ids")
        missing = [x for x in ids if x not in where]
        if missing:
            raise ConfigError(f"{path}: fold {fold} {name} lists {len(missing)} ids not in {ds.root} "
                              f"(first: {missing[0]}); is it this dataset's split?")
        twice = sorted((seen & set(ids)) | {x for x, c in Counter(ids).items() if c > 1})
        if twice:
            raise ConfigError(f"{path}: fold {fold}: {len(twice)} images listed twice (first: {twice[0]})")
        seen |= set(ids)
        out.append([where[x] for x in ids])
    if not out[0]:
        raise ConfigError(f"{path}: fold {fold} has no training images")
    return out[0], out[1], out[2]

def eval_indices(ds: GraspDataset, split: str, split_file: str | None = None, fold: int = 0,
                 run: str | Path | None = None, protocol=None) -> list[int]:
    """The images `semba eval --split` scores, first match wins: every image (`all`); a split
    file's side at `fold`; a training run's recorded split (its split.json, by image id); a
    published protocol's own file-order split; else semba's default 80/10/10 split."""
    if split == "all":
        return list(range(len(ds)))
    if split_file:
        return dict(zip(("train", "val", "test"), read_split_file(split_file, ds, fold), strict=True))[split]
    if run is not None:
        from ..runs import TrainRunDir

        f = TrainRunDir(run).split
        if f.is_file():
            recorded = json.loads(f.read_text())
            if split not in recorded:
                raise ConfigError(f"{f} has no {split!r} images")
            where = {k: i for i, k in enumerate(ds.ids)}
            missing = [k for k in recorded[split] if k not in where]
            if missing:
                raise ConfigError(f"the dataset at {ds.root} lacks {len(missing)} of the run's {split} images "
                                  f"(first: {missing[0]}); is it the run's dataset?")
            return [where[k] for k in recorded[split]]
    if protocol is not None and protocol.split_train_fraction is not None:
        # A published protocol's own split: its scripts' file order and cut (no validation side).
        tr, _, te = published_split(ds, protocol.split_train_fraction, protocol.split_shuffle_seed,
                                    protocol.split_rotate)
        if split == "val":
            raise ConfigError(f"protocol {protocol.name} splits into train and test only; pass --split test|train|all")
        return {"train": tr, "test": te}[split]
    tr, va, te = split_three(ds, 0.1, 0.1, 0)
    return {"train": tr, "val": va, "test": te}[split]
