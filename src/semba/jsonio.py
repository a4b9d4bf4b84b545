"""Writing JSON so that a killed process never leaves half a file (run folders rely on it)."""

from __future__ import annotations

import json
import os
from pathlib import Path


def write_json(path: str | Path, obj, sort_keys: bool = False, indent: int | None = 2) -> Path:
    """indent None writes compact JSON (run results a program reads, kept small in git)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # One staging file per process: two processes writing the same file (two invocations of
    # one grid starting together) must not rename each other's half-written copy.
    tmp = path.with_suffix(f"{path.suffix}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(obj, indent=indent, sort_keys=sort_keys,
                              separators=None if indent is not None else (",", ":")))
    tmp.replace(path)
    return path
