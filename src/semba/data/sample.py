"""The one sample type every reader yields, and the dataset protocol."""

from __future__ import annotations

import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..config import CACHE_MAX_BYTES
from ..grasp import Grasp

# What a `--format` option means wherever a command reads a dataset (an output's is `--layout`).
FORMAT_HELP = "the input dataset's format (detected from its files when omitted)"
LABEL_SETS = ("dense", "annotated")


class DatasetError(ValueError):
    """Bad dataset input; the message names the file (and line, where there is one)."""


class DatasetWarning(UserWarning):
    """Something in a dataset was skipped (a NaN rectangle, a bad file under --skip-bad)."""


@dataclass
class Problem:
    """A file semba could not use, and why (listed by `semba data info`)."""

    path: str
    reason: str
    line: int | None = None
    skipped: str = "file"  # "file", "sample" or "rectangle"

    def __str__(self) -> str:
        loc = f"{self.path}:{self.line}" if self.line is not None else self.path
        return f"{loc}: {self.reason} (skipped {self.skipped})"

    def to_dict(self) -> dict[str, Any]:
        return {"path": self.path, "line": self.line, "reason": self.reason, "skipped": self.skipped}


_LOCATED = re.compile(r"^(?P<path>.+?):(?P<line>\d+): (?P<reason>.*)$", re.S)
_FILED = re.compile(r"^(?P<path>[^:]+?): (?P<reason>.*)$", re.S)


def problem_from_error(e: DatasetError, skipped: str = "sample") -> Problem:
    """A DatasetError's message ("FILE:LINE: reason" or "FILE: reason") as a Problem."""
    msg = str(e)
    m = _LOCATED.match(msg)
    if m:
        return Problem(m["path"], m["reason"], line=int(m["line"]), skipped=skipped)
    m = _FILED.match(msg)
    if m:
        return Problem(m["path"], m["reason"], skipped=skipped)
    return Problem("", msg, skipped=skipped)


@dataclass
class Sample:
    id: str
    rgb: np.ndarray  # HxWx3 uint8
    depth: np.ndarray  # HxW float32 metres, 0 = no reading
    grasps: list[Grasp]
    mask: np.ndarray | None = None  # HxW integer labels (0 = background) or bool
    object_id: str | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    # Every grasp the scene's geometry allows (synthetic scenes, semba.data.dense_labels), for
    # scoring; None where only annotations exist. Training reads `grasps` unless told otherwise.
    dense: list[Grasp] | None = None

    def labels(self, which: str = "dense") -> list[Grasp]:
        """The labels a metric scores against: "dense" (where the sample has them) or "annotated"."""
        if which not in LABEL_SETS:
            raise ValueError(f"labels must be one of {LABEL_SETS}, got {which!r}")
        return self.dense if which == "dense" and self.dense is not None else self.grasps

    def __post_init__(self) -> None:
        if self.rgb.ndim != 3 or self.rgb.shape[2] != 3 or self.rgb.dtype != np.uint8:
            raise DatasetError(f"sample {self.id}: rgb must be HxWx3 uint8, got {self.rgb.shape} {self.rgb.dtype}")
        if self.depth.shape != self.rgb.shape[:2]:
            raise DatasetError(
                f"sample {self.id}: depth is {self.depth.shape[1]}x{self.depth.shape[0]} but rgb is "
                f"{self.rgb.shape[1]}x{self.rgb.shape[0]}"
            )
        if self.depth.dtype != np.float32:
            self.depth = self.depth.astype(np.float32)
        if self.mask is not None and self.mask.shape != self.depth.shape:
            raise DatasetError(f"sample {self.id}: mask shape {self.mask.shape} differs from image {self.depth.shape}")

    @property
    def shape(self) -> tuple[int, int]:
        return self.depth.shape  # (H, W)


class GraspDataset(Sequence):
    """A sequence of samples, loaded lazily from files (or held in memory).

    Subclasses implement `_load(i)` and `grasps_of(i)`; `ids`, `format`, `root` and
    `problems` (what was skipped, and why) are common to all.
    """

    format: str = "memory"

    def __init__(self, root: str | Path | None, ids: list[str], problems: list[Problem] | None = None):
        self.root = Path(root) if root is not None else None
        self.ids = list(ids)
        self.problems: list[Problem] = list(problems or [])

    def __len__(self) -> int:
        return len(self.ids)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"sample index {i} out of range for {n} samples")
        return self._load(i % n)

    def _load(self, i: int) -> Sample:
        raise NotImplementedError

    def grasps_of(self, i: int) -> list[Grasp]:
        """Labels of sample i without reading its images (used for statistics and poisoning)."""
        return self[i].grasps

    def object_of(self, i: int) -> str | None:
        return None

    def label_file(self, i: int) -> Path | None:
        """The file holding sample i's labels, where the layout has one (the published
        readers order a dataset by these paths)."""
        return None

    def describe(self) -> str:
        return f"{self.format} dataset at {self.root} ({len(self)} samples)"


class MemoryDataset(GraspDataset):
    """Samples held in memory (synthetic scenes before writing, tests)."""

    format = "memory"

    def __init__(self, samples: Sequence[Sample], root=None):
        super().__init__(root, [s.id for s in samples])
        self._samples = list(samples)

    def _load(self, i: int) -> Sample:
        return self._samples[i]

    def grasps_of(self, i: int) -> list[Grasp]:
        return self._samples[i].grasps

    def object_of(self, i: int) -> str | None:
        return self._samples[i].object_id


class CachedDataset(GraspDataset):
    """Keeps decoded samples in memory (up to max_bytes), so epochs after the first skip image decoding."""

    def __init__(self, base: GraspDataset, max_bytes: int = CACHE_MAX_BYTES):
        super().__init__(base.root, base.ids, base.problems)
        self.base, self.max_bytes = base, max_bytes
        self.format = base.format
        self._cache: dict[int, Sample] = {}
        self._labels: dict[int, list[Grasp]] = {}
        self._bytes = 0

    def describe(self) -> str:
        return self.base.describe()

    def _load(self, i: int) -> Sample:
        s = self._cache.get(i)
        if s is None:
            s = self.base[i]
            size = s.rgb.nbytes + s.depth.nbytes + (s.mask.nbytes if s.mask is not None else 0)
            if self._bytes + size <= self.max_bytes:
                self._cache[i] = s
                self._bytes += size
        return s

    def grasps_of(self, i: int) -> list[Grasp]:
        if i not in self._labels:  # evaluation reads every image's labels each epoch
            self._labels[i] = self.base.grasps_of(i)
        return list(self._labels[i])

    def object_of(self, i: int) -> str | None:
        return self.base.object_of(i)

    def label_file(self, i: int) -> Path | None:
        return self.base.label_file(i)


def report(problems: list[Problem], problem: Problem, skip_bad: bool) -> None:
    """Record a problem: raise unless skipping bad input, in which case warn and list it."""
    if not skip_bad:
        raise DatasetError(f"{problem.path}{':' + str(problem.line) if problem.line else ''}: {problem.reason}")
    problems.append(problem)
    warnings.warn(str(problem), DatasetWarning, stacklevel=3)
