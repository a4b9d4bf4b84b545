"""A pixel grasp -> a pose in the robot base frame, for any camera (Eq. 7-9).

The simulated camera (semba.sim.camera) looks straight down; a real one is wherever the
calibration put it. Here the intrinsics are a 3x3 K and T_rc a 4x4 camera -> base
transform, and the gripper's yaw and opening are read off two points on the grasp's
closing axis mapped to the base frame, so a tilted or turned camera gives the right pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..grasp.geometry import Grasp
from ..sim.planner import depth_at
from .config import RobotConfig


@dataclass(frozen=True)
class CameraModel:
    K: np.ndarray  # 3x3 intrinsics, pixels
    T_rc: np.ndarray  # 4x4, camera coordinates (OpenCV: x right, y down, z forward) -> base

    def pixel_to_camera(self, u: float, v: float, depth: float) -> np.ndarray:
        """Eq. 8: d * K^-1 (u, v, 1)."""
        return depth * (np.linalg.inv(self.K) @ np.array([u, v, 1.0]))

    def pixel_to_base(self, u: float, v: float, depth: float) -> np.ndarray:
        """Eq. 8 then Eq. 9."""
        return (self.T_rc @ np.append(self.pixel_to_camera(u, v, depth), 1.0))[:3]

    def base_to_pixel(self, p) -> tuple[float, float, float]:
        q = np.linalg.inv(self.T_rc) @ np.append(np.asarray(p, dtype=float), 1.0)
        uvw = self.K @ q[:3]
        return float(uvw[0] / uvw[2]), float(uvw[1] / uvw[2]), float(q[2])


@dataclass(frozen=True)
class GraspPlan:
    """Where the tool point goes, in the base frame (metres, radians)."""

    x: float
    y: float
    z: float  # the grasp height of the tool point
    yaw: float  # the closing axis' direction about base z
    opening: float  # metres
    depth: float  # the depth reading used
    pregrasp_z: float
    lift_z: float

    def waypoints(self) -> list[tuple[str, tuple[float, float, float, float]]]:
        return [("pregrasp", (self.x, self.y, self.pregrasp_z, self.yaw)), ("grasp", (self.x, self.y, self.z, self.yaw)),
                ("lift", (self.x, self.y, self.lift_z, self.yaw))]

    def to_list(self) -> list[float]:
        return [self.x, self.y, self.z, self.yaw, self.opening]


def plan_grasp(g: Grasp, depth: np.ndarray, cam: CameraModel, cfg: RobotConfig, stroke_m: float,
               fallback_depth: float) -> GraspPlan:
    """Eq. 7-9 for a source-pixel grasp; the grasp height keeps 5 mm above the floor (a plan,
    not a safety clip: the safety envelope still checks every waypoint)."""
    d = depth_at(depth, g.x, g.y, fallback_depth)
    c = cam.pixel_to_base(g.x, g.y, d)
    # Two points half an opening either side along the closing axis (image y points down).
    dx, dy = 0.5 * g.width * math.cos(g.angle), -0.5 * g.width * math.sin(g.angle)
    a = cam.pixel_to_base(g.x - dx, g.y - dy, d)
    b = cam.pixel_to_base(g.x + dx, g.y + dy, d)
    yaw = math.atan2(b[1] - a[1], b[0] - a[0])
    opening = min(stroke_m, float(np.linalg.norm(b[:2] - a[:2])) * cfg.open_margin)
    z = max(float(c[2]) - cfg.descend_below_m, cfg.floor_z_m + 0.005)
    return GraspPlan(float(c[0]), float(c[1]), z, yaw, opening, d, z + cfg.pregrasp_m, z + cfg.lift_m)


__all__ = ["CameraModel", "GraspPlan", "plan_grasp"]
