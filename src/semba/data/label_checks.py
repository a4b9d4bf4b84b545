"""Is a label a grasp at all? Checks shared by the annotation readers.

A label that parses can still be nonsense (a zero-area box, four corners that are not a
rectangle, a corner at 1e9, an opening of 1e12): such a label is skipped with a warning
naming its file and line, never trained on silently.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..config import INPUT_LIMITS, InputLimits
from .sample import DatasetWarning, Problem


def rect_problem(rect: np.ndarray, limits: InputLimits = INPUT_LIMITS) -> str | None:
    """Why four corners (4x2, in order) are not a usable grasp rectangle, or None."""
    return rect_problems(np.asarray(rect, dtype=np.float64)[None], limits)[0]


def rect_problems(rects: np.ndarray, limits: InputLimits = INPUT_LIMITS) -> list[str | None]:
    """rect_problem for N rectangles (N x 4 x 2) at once: a file holds hundreds, and checking
    them one by one in NumPy scalars took most of the time of reading a sample."""
    rects = np.asarray(rects, dtype=np.float64).reshape(-1, 4, 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        far = np.abs(rects).max(axis=(1, 2)) > limits.max_coord_px
        sides = np.roll(rects, -1, axis=1) - rects  # side i runs from corner i to corner i + 1
        lengths = np.hypot(sides[..., 0], sides[..., 1])
        shortest, longest = lengths.min(axis=1), lengths.max(axis=1)
        skewed = np.zeros(len(rects), dtype=bool)
        for a, b in ((0, 2), (1, 3)):
            skewed |= np.abs(lengths[:, a] - lengths[:, b]) > limits.rect_side_tol * np.maximum(lengths[:, a], lengths[:, b])
        nxt = np.roll(sides, -1, axis=1)
        cos = np.abs((sides * nxt).sum(axis=2)) / (lengths * np.roll(lengths, -1, axis=1))
        oblique = (np.degrees(np.arcsin(np.minimum(1.0, cos))) > limits.rect_angle_tol_deg).any(axis=1)
    out: list[str | None] = []
    for k in range(len(rects)):
        if far[k]:
            out.append(f"corner beyond {limits.max_coord_px:g} px")
        elif shortest[k] < limits.min_side_px:
            out.append(f"degenerate rectangle (a side of {shortest[k]:.2g} px)")
        elif longest[k] > limits.max_extent_px:
            out.append(f"rectangle side of {longest[k]:.3g} px (over {limits.max_extent_px:g})")
        elif skewed[k]:
            out.append("not a rectangle (opposite sides differ)")
        elif oblique[k]:
            out.append("not a rectangle (a corner is not square)")
        else:
            out.append(None)
    return out


def grasp_problem(x: float, y: float, opening: float, jaw: float, limits: InputLimits = INPUT_LIMITS) -> str | None:
    """Why a centre-form label (Jacquard's x;y;theta;opening;jaw) is not usable, or None."""
    if max(abs(x), abs(y)) > limits.max_coord_px:
        return f"centre beyond {limits.max_coord_px:g} px"
    if min(opening, jaw) < limits.min_side_px:
        return f"degenerate grasp (opening {opening:g} px, jaw {jaw:g} px)"
    if max(opening, jaw) > limits.max_extent_px:
        return f"opening or jaw over {limits.max_extent_px:g} px"
    return None


def skip_label(problems: list[Problem] | None, path, line: int, reason: str) -> None:
    """List a skipped label once and warn about it (labels are re-read for statistics)."""
    p = Problem(str(path), reason, line=line, skipped="rectangle")
    if problems is None or p not in problems:
        if problems is not None:
            problems.append(p)
        warnings.warn(str(p), DatasetWarning, stacklevel=3)
