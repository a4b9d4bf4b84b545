"""Train/test splits (SPEC 3): image-wise (the paper's) and object-wise."""

from __future__ import annotations

from collections import Counter

import numpy as np

from ..config import ConfigError
from .sample import GraspDataset

SPLITS = ("image", "object")


def draw_units(units: list, target: float, rng: np.random.Generator) -> set:
    """Units (image indices or object ids, one entry per image) taken in a seeded order until
    they cover at least `target` images: the draw behind every split side here."""
    uniq = sorted(set(units))
    counts = Counter(units)
    chosen: set = set()
    count = 0
    for k in rng.permutation(len(uniq)):
        if count >= target:
            break
        chosen.add(uniq[k])
        count += counts[uniq[k]]
    return chosen


def split_indices(ds: GraspDataset, test_fraction: float = 0.1, seed: int = 0, by: str = "image"):
    """(train, test) index lists: a seeded shuffle, test_fraction of the images in test.

    by="object" keeps all images of an object (Jacquard object, OCID sequence,
    synthetic scene) on one side.
    """
    if not 0 < test_fraction < 1:
        raise ConfigError(f"test_fraction must be in (0, 1), got {test_fraction}")
    n = len(ds)
    if n < 2:
        raise ConfigError(f"a split needs at least 2 samples, the dataset has {n}")
    rng = np.random.default_rng(seed)
    if by == "image":
        perm = rng.permutation(n)
        n_test = max(1, int(round(n * test_fraction)))
        return sorted(perm[n_test:].tolist()), sorted(perm[:n_test].tolist())
    if by == "object":
        objs = [ds.object_of(i) for i in range(n)]
        if any(o is None for o in objs):
            raise no_object_ids(ds)
        test_objs = draw_units(objs, n * test_fraction, rng)
        test = [i for i in range(n) if objs[i] in test_objs]
        train = [i for i in range(n) if objs[i] not in test_objs]
        if not train:
            raise ConfigError("object-wise split left no training images (too few objects)")
        return train, test
    raise ConfigError(f"split must be one of {SPLITS}, got {by!r}")


def split_three(ds: GraspDataset, val_fraction: float = 0.1, test_fraction: float = 0.1, seed: int = 0,
                by: str = "image") -> tuple[list[int], list[int], list[int]]:
    """(train, validation, test) index lists.

    The test side is exactly split_indices' (so a test set does not move when validation is
    added); validation is a seeded share of the rest, val_fraction of all images, of the
    same kind (image- or object-wise). With val_fraction 0 the validation list is empty.
    """
    rest, test = split_indices(ds, test_fraction, seed, by)
    if val_fraction <= 0:
        return rest, [], test
    if not val_fraction + test_fraction < 1:
        raise ConfigError(f"val_fraction + test_fraction must be < 1, got {val_fraction} + {test_fraction}")
    return (*_validation(ds, rest, val_fraction, seed, by), test)


def held_out_split(ds: GraspDataset, test_ids: list[str], val_fraction: float = 0.1, seed: int = 0,
                   by: str = "image") -> tuple[list[int], list[int], list[int]]:
    """(train, validation, test) of a dataset whose test images are fixed (held-out scenes):
    the test side is exactly test_ids; validation is drawn from the rest as split_three draws it."""
    wanted = set(test_ids)
    test = [i for i, name in enumerate(ds.ids) if name in wanted]
    if len(test) != len(wanted):
        raise ConfigError(f"{ds.root}: {len(wanted) - len(test)} of its {len(wanted)} held-out test scenes are missing")
    rest = [i for i in range(len(ds)) if ds.ids[i] not in wanted]
    if val_fraction <= 0:
        return rest, [], test
    return (*_validation(ds, rest, val_fraction, seed, by), test)


def _validation(ds: GraspDataset, rest: list[int], val_fraction: float, seed: int, by: str):
    """(train, validation) from the non-test indices: a seeded share val_fraction of all images."""
    rng = np.random.default_rng([seed, 1])  # its own stream: the test side is unchanged
    n_val = max(1, int(round(len(ds) * val_fraction)))
    if by == "image":
        val = sorted(draw_units(rest, n_val, rng))
    else:
        objs = {i: ds.object_of(i) for i in rest}
        chosen = draw_units(list(objs.values()), n_val, rng)
        val = [i for i in rest if objs[i] in chosen]
    vs = set(val)
    train = [i for i in rest if i not in vs]
    if not train:
        raise ConfigError("the split left no training images (too few for validation and test)")
    return train, val


def no_object_ids(ds: GraspDataset) -> ConfigError:
    hint = (" (Cornell: its image-to-object file z.txt in the dataset root, one '<image number> <object id>' a line)"
            if ds.format == "cornell" else "")
    return ConfigError(f"an object-wise split needs object ids; the {ds.format} dataset at {ds.root} has none{hint}")
