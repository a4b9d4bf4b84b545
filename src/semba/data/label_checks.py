"""Is a label a grasp at all? Checks shared by the annotation readers.

A label that parses can still be nonsense (a zero-area box, four corners that are not a
rectangle, a corner at 1e9, an opening of 1e12): such a label is skipped with a warning
naming its file and line, never trained on silently.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..config import INPUT_LIMITS, InputLimits
from .sample import DatasetWarning, Problem


def rect_problem(rect: np.ndarray, limits: InputLimits = INPUT_LIMITS) -> str | None:
    """Why four corners (4x2, in order) are not a usable grasp rectangle, or None."""
    if np.abs(rect).max() > limits.max_coord_px:
        return f"corner beyond {limits.max_coord_px:g} px"
    sides = [rect[(i + 1) % 4] - rect[i] for i in range(4)]
    lengths = [float(np.hypot(*v)) for v in sides]
    if min(lengths) < limits.min_side_px:
        return f"degenerate rectangle (a side of {min(lengths):.2g} px)"
    if max(lengths) > limits.max_extent_px:
        return f"rectangle side of {max(lengths):.3g} px (over {limits.max_extent_px:g})"
    for a, b in ((0, 2), (1, 3)):
        if abs(lengths[a] - lengths[b]) > limits.rect_side_tol * max(lengths[a], lengths[b]):
            return "not a rectangle (opposite sides differ)"
    for i in range(4):
        cos = abs(float(np.dot(sides[i], sides[(i + 1) % 4]))) / (lengths[i] * lengths[(i + 1) % 4])
        if math.degrees(math.asin(min(1.0, cos))) > limits.rect_angle_tol_deg:
            return "not a rectangle (a corner is not square)"
    return None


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
