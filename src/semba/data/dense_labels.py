"""Dense grasp labels from a scene's geometry, as Jacquard's come from simulated trials.

Annotators leave real datasets sparse (Cornell: 4.7 rectangles per image), and a
top-1 grasp that is good but unlabelled is scored as a miss. A synthetic scene knows
its geometry, so its test labels can be complete: every grasp on a grid of centres x
`angles` closing directions x `margins_m` openings that

- closes across one visible object, with the centre at the middle of the chord
  (the pads meet the object's two sides at once),
- is antipodal: at both contacts the outline's normal lies within the friction cone
  of the closing axis,
- has the pads' whole width on the object (a pad half off an edge does not hold),
- fits the stroke, leaves both fingers room to reach the grasp height untouched (the
  same clearance check as the sparse labels), and nothing stands between a finger and
  the object it closes on.

Only the visible label map, the height map and each object's top and height are read:
the labeller does not care which shape made a pixel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..config import ConfigError
from ..grasp import Grasp

# Finger sample points: both sides, half and full pad depth, three points across the jaw.
_SIDE = np.array([-1.0, 1.0])[None, :, None, None]
_DEPTH = np.array([0.5, 1.0])[None, None, :, None]
_ACROSS = np.array([-0.4, 0.0, 0.4])[None, None, None, :]


def _points_clear(height, px, py, angle, d, jaw, grip_z, blocking=None) -> np.ndarray:
    """For each candidate: are all points at distances d along the closing axis (and three across the
    jaw) inside the image and no higher than grip_z (only pixels of `blocking` count, when given)?"""
    H, W = height.shape
    e = (slice(None), None, None, None)  # candidates along the first axis
    ux, uy = np.cos(angle)[e], -np.sin(angle)[e]
    x = np.rint(px[e] + d * ux + _ACROSS * jaw * (-uy)).astype(np.int64)
    y = np.rint(py[e] + d * uy + _ACROSS * jaw * ux).astype(np.int64)
    inside = (x >= 0) & (x < W) & (y >= 0) & (y < H)
    yc, xc = np.clip(y, 0, H - 1), np.clip(x, 0, W - 1)
    hit = height[yc, xc] > grip_z
    if blocking is not None:
        hit &= blocking[yc, xc]
    return (inside & ~hit).reshape(len(px), -1).all(axis=1)


def fingers_clear(height, px, py, angle, opening, jaw, grip_z, finger_px) -> np.ndarray:
    """For each candidate: do both finger pads, just outside the opening, reach grip_z untouched?"""
    e = (slice(None), None, None, None)
    return _points_clear(height, px, py, angle, _SIDE * (opening[e] / 2 + _DEPTH * finger_px), jaw, grip_z)


@dataclass(frozen=True)
class DenseLabelConfig:
    stride_px: int = 4  # grid of candidate centres over each object, source pixels
    angles: int = 12  # closing directions over 180 degrees
    margins_m: tuple[float, ...] = (0.012, 0.024)  # openings: the chord plus twice each margin
    friction_cone_deg: float = 20.0  # antipodal: contact normals within this of the closing axis
    centre_tolerance: float = 0.15  # |chord halves' difference| <= this x chord (centre near its middle)
    pad_fraction: float = 0.4  # pad points at +-this x jaw across the axis must lie on the object
    max_per_object: int = 300  # evenly thinned beyond this (keeps scoring fast)

    def __post_init__(self) -> None:
        if self.angles < 12:
            raise ConfigError(f"dense labels need at least 12 angles, got {self.angles}")
        if self.stride_px < 1:
            raise ConfigError(f"dense label stride_px must be >= 1, got {self.stride_px}")
        if not self.margins_m or min(self.margins_m) < 0:
            raise ConfigError(f"dense label margins_m must be non-negative, got {self.margins_m}")


@dataclass(frozen=True)
class ObjectGeometry:
    """What the labeller needs to know of one visible object (label value k in the label map)."""

    k: int
    top_m: float  # its top above the table
    height_m: float  # its own height (the fingers reach min(height / 2, 2 cm) below the top)
    ppm: float  # pixels per metre at its top


def _chord(mask: np.ndarray, cx, cy, ux, uy, reach: int, sign: float):
    """Steps along +-axis from each centre that stay on the object, and whether the walk stayed in the image."""
    H, W = mask.shape
    steps = np.arange(1, reach + 1, dtype=np.float64)
    px = np.rint(cx[..., None] + sign * steps * ux[..., None]).astype(np.int64)
    py = np.rint(cy[..., None] + sign * steps * uy[..., None]).astype(np.int64)
    inside = (px >= 0) & (px < W) & (py >= 0) & (py < H)
    off = ~(inside & mask[np.clip(py, 0, H - 1), np.clip(px, 0, W - 1)])
    first = np.where(off.any(-1), off.argmax(-1), reach)
    return first.astype(np.float64), inside.all(-1)


def _sweep_clear(height, other, px, py, angle, span, opening, jaw, grip_z, n: int = 6) -> np.ndarray:
    """Nothing else (`other`: pixels of other bodies) above grip_z between each contact and its open
    finger: the jaws can close onto the object."""
    e = (slice(None), None, None, None)
    frac = np.linspace(0.0, 1.0, n)[None, None, :, None]
    d = _SIDE * ((span[e] / 2 + 1.0) + frac * np.maximum(opening[e] / 2 - span[e] / 2 - 1.0, 0.0))
    return _points_clear(height, px, py, angle, d, jaw, grip_z, blocking=other)


def _on(mask: np.ndarray, x, y) -> np.ndarray:
    H, W = mask.shape
    qx, qy = np.rint(x).astype(np.int64), np.rint(y).astype(np.int64)
    inb = (qx >= 0) & (qx < W) & (qy >= 0) & (qy < H)
    return inb & mask[np.clip(qy, 0, H - 1), np.clip(qx, 0, W - 1)]


def object_grasps(o: ObjectGeometry, label: np.ndarray, height: np.ndarray, gripper,
                  cfg: DenseLabelConfig = DenseLabelConfig(), jaw_ratio: float | None = None) -> list[Grasp]:
    """The dense labels of one object (see the module's docstring)."""
    H, W = label.shape
    mask = label == o.k
    if mask.sum() < 4:
        return []
    ys, xs = np.nonzero(mask)
    y0, y1, x0, x1 = ys.min(), ys.max() + 1, xs.min(), xs.max() + 1
    fit_px = (gripper.stroke_m - 2 * gripper.finger_clearance_m) * o.ppm
    reach = int(math.ceil(fit_px)) + 2
    # Outward normals of the outline: minus the gradient of the smoothed mask, near the object.
    pad = reach + 2
    sl = (slice(max(y0 - pad, 0), min(y1 + pad, H)), slice(max(x0 - pad, 0), min(x1 + pad, W)))
    sm = ndimage.gaussian_filter(mask[sl].astype(np.float32), 1.5)
    gy, gx = np.gradient(sm)
    gc = np.stack(np.meshgrid(np.arange(y0, y1, cfg.stride_px), np.arange(x0, x1, cfg.stride_px),
                              indexing="ij"), -1).reshape(-1, 2)
    gc = gc[mask[gc[:, 0], gc[:, 1]]]
    if len(gc) == 0:
        return []
    cy = gc[:, 0].astype(np.float64)[:, None]
    cx = gc[:, 1].astype(np.float64)[:, None]
    angles = np.arange(cfg.angles) * (math.pi / cfg.angles) - math.pi / 2
    ux, uy = np.cos(angles)[None, :], -np.sin(angles)[None, :]  # closing axis on screen
    tp, inp = _chord(mask, cx, cy, ux, uy, reach, 1.0)
    tn, inn = _chord(mask, cx, cy, ux, uy, reach, -1.0)
    span = tp + tn + 1.0  # pixels across the object through the centre
    ok = inp & inn & (tp < reach) & (tn < reach) & (span <= fit_px)
    ok &= np.abs(tp - tn) <= cfg.centre_tolerance * span + 1.0
    mid = (tp - tn) / 2  # the grasp centre is the chord's middle
    gxc, gyc = cx + mid * ux, cy + mid * uy
    # Antipodal: the outline's normal just outside each contact, against the closing axis.
    cos_lim = math.cos(math.radians(cfg.friction_cone_deg))
    for sign, t in ((1.0, tp), (-1.0, tn)):
        qx = np.clip(np.rint(cx + sign * (t + 0.5) * ux).astype(np.int64) - sl[1].start, 0, sm.shape[1] - 1)
        qy = np.clip(np.rint(cy + sign * (t + 0.5) * uy).astype(np.int64) - sl[0].start, 0, sm.shape[0] - 1)
        nx, ny = -gx[qy, qx], -gy[qy, qx]
        ok &= (nx * sign * ux + ny * sign * uy) / (np.hypot(nx, ny) + 1e-12) >= cos_lim
    # Both pads lie on the object across their width.
    jaw_px = gripper.jaw_m * o.ppm
    for f in (-cfg.pad_fraction, cfg.pad_fraction):
        ok &= _on(mask, gxc + f * jaw_px * (-uy), gyc + f * jaw_px * ux)
    ci, ai = np.nonzero(ok)
    if len(ci) == 0:
        return []
    px, py, ang, sp = gxc[ci, ai], gyc[ci, ai], angles[ai], span[ci, ai]
    grip_z = o.top_m - min(o.height_m / 2, 0.02)
    found: list[Grasp] = []
    for margin in cfg.margins_m:
        opening = np.minimum(sp + 2 * margin * o.ppm, gripper.stroke_m * o.ppm)
        clear = fingers_clear(height, px, py, ang, opening, jaw_px, grip_z, gripper.finger_clearance_m * o.ppm)
        clear &= _sweep_clear(height, ~mask, px, py, ang, sp, opening, jaw_px, grip_z)
        for i in np.flatnonzero(clear):
            jaw = jaw_ratio * opening[i] if jaw_ratio else jaw_px
            found.append(Grasp(float(px[i]), float(py[i]), float(ang[i]), float(opening[i]), float(jaw)))
    if len(found) > cfg.max_per_object:
        keep = np.linspace(0, len(found) - 1, cfg.max_per_object).round().astype(np.int64)
        found = [found[i] for i in keep]
    return found


def dense_grasps(label: np.ndarray, height: np.ndarray, objects: list[ObjectGeometry], gripper,
                 cfg: DenseLabelConfig = DenseLabelConfig(), jaw_ratio: float | None = None) -> list[Grasp]:
    """Every grasp of the scene that passes the checks above, in image pixels.

    The label rectangle's jaw is jaw_ratio x its opening (Cornell-like) when given, else
    the gripper's pad size.
    """
    return [g for o in objects for g in object_grasps(o, label, height, gripper, cfg, jaw_ratio)]


__all__ = ["DenseLabelConfig", "ObjectGeometry", "dense_grasps", "fingers_clear", "object_grasps"]
