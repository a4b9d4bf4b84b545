"""A pixel grasp -> a robot pose (SPEC 8): Eq. 7 (width, angle), Eq. 8 (intrinsics), Eq. 9 (T_rc)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..grasp.geometry import Grasp
from .config import SimConfig

OPEN_MARGIN = 1.25  # open a little wider than the predicted opening before closing


@dataclass(frozen=True)
class Pose:
    x: float
    y: float
    z: float
    yaw: float
    opening: float
    depth: float  # the depth reading used (metres along the optical axis)


def depth_at(depth: np.ndarray, u: float, v: float, fallback: float) -> float:
    """The median valid reading near (u, v); a hole (e.g. a reflective trigger) borrows from
    its surroundings, as a robot would, and an empty neighbourhood gives `fallback`."""
    H, W = depth.shape
    iu, iv = int(round(u)), int(round(v))
    for r in (2, 6, 15):
        win = depth[max(0, iv - r):min(H, iv + r + 1), max(0, iu - r):min(W, iu + r + 1)]
        valid = win[win > 0]
        if valid.size:
            return float(np.median(valid))
    return fallback


def to_pose(g: Grasp, depth: np.ndarray, cfg: SimConfig) -> Pose:
    cam = cfg.camera
    d = depth_at(depth, g.x, g.y, cam.height_m)
    p = cam.pixel_to_base(g.x, g.y, d, cfg.table_z)
    opening = min(cfg.gripper.stroke_m, cam.width_to_metres(g.width, d) * OPEN_MARGIN)
    return Pose(float(p[0]), float(p[1]), float(p[2] - cfg.gripper.descend_below_m), cam.angle_to_base(g.angle),
                float(opening), d)
