"""File names from untrusted ids, and paths that must stay inside a folder.

Sample ids come from file names and split files a stranger wrote: an object called `..`
or a split line with `../` must not make a writer leave its --out folder or a reader
leave the dataset root.
"""

from __future__ import annotations

import re
from pathlib import Path

from .sample import DatasetError

_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]")


def safe_name(s: str) -> str:
    """An id as one file-name component: no separators, never '.', '..' or hidden."""
    name = _UNSAFE.sub("_", str(s))
    if not name or name.startswith("."):
        name = "_" + name
    return name


def is_inside(root: str | Path, path: str | Path) -> bool:
    """Whether `path` lies under `root` once both are resolved (links followed)."""
    root_r, p = Path(root).resolve(), Path(path).resolve()
    return p == root_r or root_r in p.parents


def inside(root: str | Path, path: str | Path, what: str = "path") -> Path:
    """`path`, if it lies under `root`; else DatasetError."""
    if not is_inside(root, path):
        raise DatasetError(f"{path}: {what} lies outside {root}")
    return Path(path)
