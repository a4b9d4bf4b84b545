"""Writing JSON so that a killed process never leaves half a file (run folders rely on it)."""

from __future__ import annotations

import json
from pathlib import Path


def write_json(path: str | Path, obj, sort_keys: bool = False) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2, sort_keys=sort_keys))
    tmp.replace(path)
    return path
