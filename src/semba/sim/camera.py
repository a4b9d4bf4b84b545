"""The eye-to-hand camera: intrinsics, hand-eye transform, pixel <-> robot base (SPEC 8, Eq. 7-9).

Camera frame: x right, y down, z forward (optical axis), as OpenCV. The camera looks
straight down from `height_m` above the table; T_rc maps camera coordinates to the
robot base frame (z up, origin on the table under the robot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SimCamera:
    width: int = 640
    height: int = 480
    fov_v_deg: float = 42.5  # vertical field of view: f = 617 px at 640 x 480, close to a D435
    height_m: float = 0.65  # optical centre above the table surface
    near: float = 0.1
    far: float = 2.0
    # Where the camera hangs in the robot base frame (x forward of the robot, z up).
    position: tuple[float, float] = (0.45, 0.0)
    yaw_deg: float = 0.0  # rotation of the image about the optical axis

    @property
    def f(self) -> float:
        return (self.height / 2) / math.tan(math.radians(self.fov_v_deg) / 2)

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.f, 0, (self.width - 1) / 2], [0, self.f, (self.height - 1) / 2], [0, 0, 1]])

    def T_rc(self, table_z: float) -> np.ndarray:
        """4x4 hand-eye transform: camera coordinates -> robot base."""
        c, s = math.cos(math.radians(self.yaw_deg)), math.sin(math.radians(self.yaw_deg))
        # Looking down: camera z = -base z; camera x, y span the table plane (y down the image).
        R = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
        Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        T = np.eye(4)
        T[:3, :3] = Rz @ R
        T[:3, 3] = (self.position[0], self.position[1], table_z + self.height_m)
        return T

    def pixel_to_camera(self, u: float, v: float, depth: float) -> np.ndarray:
        """Eq. 8: (x_c, y_c, z_c) = d * K^-1 (u, v, 1)."""
        return depth * (np.linalg.inv(self.K) @ np.array([u, v, 1.0]))

    def pixel_to_base(self, u: float, v: float, depth: float, table_z: float) -> np.ndarray:
        """Eq. 8 then Eq. 9 (camera -> robot base through T_rc)."""
        p = np.append(self.pixel_to_camera(u, v, depth), 1.0)
        return (self.T_rc(table_z) @ p)[:3]

    def base_to_pixel(self, p: np.ndarray, table_z: float) -> tuple[float, float, float]:
        """The inverse: a base-frame point -> (u, v, depth along the optical axis)."""
        q = np.linalg.inv(self.T_rc(table_z)) @ np.append(np.asarray(p, dtype=float), 1.0)
        uvw = self.K @ q[:3]
        return uvw[0] / uvw[2], uvw[1] / uvw[2], q[2]

    def angle_to_base(self, angle: float) -> float:
        """Eq. 7: an image angle (counter-clockwise on screen, y down) -> gripper yaw in the base frame."""
        # The image x axis is base -y, image up is base +x: on-screen counter-clockwise from
        # image +x is the base rotation from -y towards +x, i.e. yaw = angle - pi/2 (+ camera yaw).
        return angle - math.pi / 2 + math.radians(self.yaw_deg)

    def width_to_metres(self, width_px: float, depth: float) -> float:
        """Eq. 7: an opening in pixels at depth d -> metres."""
        return width_px * depth / self.f

    def metres_to_pixels(self, metres: float, depth: float) -> float:
        return metres * self.f / depth

    # -- pybullet matrices -----------------------------------------------------------------------
    def view_matrix(self, table_z: float) -> list[float]:
        """OpenGL view matrix (column-major, as pybullet wants) from T_rc."""
        T = self.T_rc(table_z)
        # OpenGL camera: x right, y up, z backwards = OpenCV with y and z flipped.
        cv_to_gl = np.diag([1.0, -1.0, -1.0, 1.0])
        world_to_gl = cv_to_gl @ np.linalg.inv(T)
        return world_to_gl.T.reshape(-1).tolist()

    def projection_matrix(self) -> list[float]:
        aspect = self.width / self.height
        t = math.tan(math.radians(self.fov_v_deg) / 2)
        n, fa = self.near, self.far
        P = np.array([[1 / (aspect * t), 0, 0, 0], [0, 1 / t, 0, 0],
                      [0, 0, -(fa + n) / (fa - n), -2 * fa * n / (fa - n)], [0, 0, -1, 0]])
        return P.T.reshape(-1).tolist()

    def buffer_to_depth(self, buf: np.ndarray) -> np.ndarray:
        """Metric depth along the optical axis from the OpenGL depth buffer (REFERENCE)."""
        return (self.far * self.near / (self.far - (self.far - self.near) * buf)).astype(np.float32)
