"""Planar grasps and their rectangles (SPEC 2).

A grasp is (x, y, angle, width, height): centre in pixels (x = column, y = row),
the closing axis' angle as seen on screen (atan2(-dy, dx)) wrapped to
[-pi/2, pi/2), the opening along that axis and the jaw size across it. Its
rectangle lists four corners in Cornell order: corner 0 -> 1 runs along the
closing axis, corner 1 -> 2 along a jaw.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np


def wrap_angle(angle):
    """Wrap an angle (scalar or array, radians) to [-pi/2, pi/2): a grasp is symmetric under pi."""
    if isinstance(angle, np.ndarray):
        a = (angle.astype(np.float64) + math.pi / 2) % math.pi - math.pi / 2
        return np.where(a >= math.pi / 2, a - math.pi, a)
    a = (float(angle) + math.pi / 2) % math.pi - math.pi / 2
    # Float modulo can round a tiny negative up to pi; keep the interval half-open.
    return a - math.pi if a >= math.pi / 2 else a


def angle_difference(a: float, b: float) -> float:
    """Smallest absolute difference between two grasp angles, modulo pi."""
    return abs(wrap_angle(a - b))


@dataclass(frozen=True)
class Grasp:
    x: float
    y: float
    angle: float
    width: float
    height: float
    quality: float | None = None  # set on predictions, None on labels

    def __post_init__(self) -> None:
        vals = (self.x, self.y, self.angle, self.width, self.height)
        if not all(math.isfinite(float(v)) for v in vals):
            raise ValueError(f"grasp has a non-finite value: {vals}")
        object.__setattr__(self, "angle", wrap_angle(self.angle))
        if self.width < 0 or self.height < 0:
            raise ValueError(f"grasp width and height must be >= 0, got {self.width}, {self.height}")

    @property
    def center(self) -> tuple[float, float]:
        return (self.x, self.y)

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit vectors (x, y) of the closing axis and of the jaws, in image coordinates."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        return np.array([c, -s]), np.array([s, c])

    def to_rect(self) -> np.ndarray:
        """The four corners as a 4x2 float array of (x, y), Cornell order."""
        u, v = self.axes()
        c = np.array([self.x, self.y])
        hw, hh = self.width / 2, self.height / 2
        return np.stack([c - hw * u - hh * v, c + hw * u - hh * v, c + hw * u + hh * v, c - hw * u + hh * v])

    @classmethod
    def from_rect(cls, corners) -> Grasp:
        p = np.asarray(corners, dtype=np.float64)
        if p.shape != (4, 2):
            raise ValueError(f"a rectangle needs 4 (x, y) corners, got shape {p.shape}")
        if not np.isfinite(p).all():
            raise ValueError("rectangle has non-finite corners")
        dx, dy = p[1] - p[0]
        return cls(
            x=float(p[:, 0].mean()),
            y=float(p[:, 1].mean()),
            angle=math.atan2(-dy, dx),
            width=float(math.hypot(dx, dy)),
            height=float(np.hypot(*(p[2] - p[1]))),
        )

    def with_(self, **kw) -> Grasp:
        return replace(self, **kw)

    def as_tuple(self) -> tuple[float, float, float, float, float]:
        return (self.x, self.y, self.angle, self.width, self.height)

    def to_dict(self) -> dict:
        d = {"x": self.x, "y": self.y, "angle": self.angle, "width": self.width, "height": self.height}
        if self.quality is not None:
            d["quality"] = self.quality
        return d


def grasps_from_rects(rects: np.ndarray) -> list[Grasp | None]:
    """Grasp.from_rect for N rectangles (N x 4 x 2) at once, the same floats to the last bit;
    None for a rectangle with a non-finite corner."""
    p = np.asarray(rects, dtype=np.float64).reshape(-1, 4, 2)
    finite = np.isfinite(p).all(axis=(1, 2))
    with np.errstate(invalid="ignore"):
        cx = p[:, :, 0].mean(axis=1)
        cy = p[:, :, 1].mean(axis=1)
        far = p[:, 2] - p[:, 1]
        height = np.hypot(far[:, 0], far[:, 1])
    near = (p[:, 1] - p[:, 0]).tolist()
    out: list[Grasp | None] = []
    for k, (dx, dy) in enumerate(near):
        out.append(Grasp(x=float(cx[k]), y=float(cy[k]), angle=math.atan2(-dy, dx), width=float(math.hypot(dx, dy)),
                         height=float(height[k])) if finite[k] else None)
    return out


def grasps_to_array(grasps: Sequence[Grasp]) -> np.ndarray:
    """N x 5 array of (x, y, angle, width, height)."""
    if not grasps:
        return np.zeros((0, 5))
    return np.array([g.as_tuple() for g in grasps], dtype=np.float64)


def grasps_from_array(a: np.ndarray) -> list[Grasp]:
    return [Grasp(*map(float, row[:5])) for row in np.asarray(a, dtype=np.float64).reshape(-1, 5)]


def rotate_grasps(grasps: Iterable[Grasp], angle: float, center: tuple[float, float]) -> list[Grasp]:
    """Rotate grasps by `angle` (radians, counter-clockwise as seen on screen) about `center`."""
    c, s = math.cos(angle), math.sin(angle)
    cx, cy = center
    out = []
    for g in grasps:
        dx, dy = g.x - cx, g.y - cy
        # On screen (y down) a counter-clockwise turn maps (dx, dy) to (c dx + s dy, -s dx + c dy).
        out.append(replace(g, x=cx + c * dx + s * dy, y=cy - s * dx + c * dy, angle=g.angle + angle))
    return out


def translate_grasps(grasps: Iterable[Grasp], dx: float, dy: float) -> list[Grasp]:
    return [replace(g, x=g.x + dx, y=g.y + dy) for g in grasps]


def scale_grasps(grasps: Iterable[Grasp], factor: float, center: tuple[float, float] = (0.0, 0.0)) -> list[Grasp]:
    """Scale positions about `center` and sizes by `factor` (a zoom)."""
    if not factor > 0:
        raise ValueError(f"scale factor must be positive, got {factor}")
    cx, cy = center
    return [
        replace(g, x=cx + (g.x - cx) * factor, y=cy + (g.y - cy) * factor, width=g.width * factor,
                height=g.height * factor)
        for g in grasps
    ]
