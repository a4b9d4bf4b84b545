"""Four-corner rectangle text files (Cornell, OCID_grasp and the rectangles folder)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..grasp import Grasp
from ..grasp.geometry import grasps_from_rects
from .label_checks import rect_problems, skip_label
from .sample import DatasetError, Problem


def parse_rect_file(path: str | Path, problems: list[Problem] | None = None) -> list[Grasp]:
    """Grasps from a file of `x y` lines, four per rectangle.

    A rectangle with a NaN corner (Cornell has some) is skipped with a warning and
    listed in `problems`; the others are kept. A malformed line, a count of corner
    lines that is not a multiple of four, or a file with no usable rectangle raises
    DatasetError naming the file and line.
    """
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: annotation file not found")
    try:
        text = path.read_text(encoding="ascii", errors="strict")
    except (UnicodeDecodeError, OSError) as e:
        raise DatasetError(f"{path}: cannot read annotation file ({e})") from None
    points: list[tuple[float, float]] = []
    lines: list[int] = []
    for no, raw in enumerate(text.splitlines(), start=1):
        s = raw.strip()
        if not s:
            continue
        parts = s.split()
        if len(parts) != 2:
            raise DatasetError(f"{path}:{no}: expected 'x y', got {raw.strip()!r}")
        try:
            x, y = float(parts[0]), float(parts[1])
        except ValueError:
            raise DatasetError(f"{path}:{no}: expected two numbers, got {raw.strip()!r}") from None
        if math.isinf(x) or math.isinf(y):
            raise DatasetError(f"{path}:{no}: infinite coordinate {raw.strip()!r}")
        points.append((x, y))
        lines.append(no)
    if not points:
        raise DatasetError(f"{path}: empty annotation file (no rectangles)")
    if len(points) % 4:
        raise DatasetError(f"{path}:{lines[-1]}: {len(points)} corner lines, not a multiple of 4")
    grasps: list[Grasp] = []
    arr = np.array(points, dtype=np.float64).reshape(-1, 4, 2)
    reasons = rect_problems(arr)
    for k, g in enumerate(grasps_from_rects(arr)):  # None: a NaN corner (infinite ones were refused above)
        reason = "rectangle with NaN corners" if g is None else reasons[k]
        if reason:
            skip_label(problems, path, lines[4 * k], reason)
            continue
        grasps.append(g)
    if not grasps:
        raise DatasetError(f"{path}: no usable rectangle (every one is skipped: NaN corners or not a rectangle)")
    return grasps


def format_rect_lines(grasps: Sequence[Grasp], newline: str = "\r\n") -> str:
    """Corner lines as Cornell writes them; repr keeps every float exact for a round trip."""
    out = []
    for g in grasps:
        for x, y in g.to_rect():
            out.append(f"{float(x)!r} {float(y)!r}")
    return newline.join(out) + newline
