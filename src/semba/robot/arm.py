"""Arms behind one safety envelope: the xArm, a dry run, and the simulated gripper.

Units here are metres and radians in the robot base frame; a backend converts to its
own (the xArm SDK takes millimetres and degrees). `SafeArm` checks every waypoint of a
grasp against the workspace box and the table floor before the first one is sent (a pose
outside is refused, never clipped), caps the speed, and asks the operator once before
the first motion of a real arm. A grasp ends with the gripper's position read after the
lift: a gripper that closed on nothing reads near zero.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from ..config import ConfigError
from .config import RobotConfig
from .geometry import GraspPlan


class SafetyError(RuntimeError):
    """A pose outside the safety envelope, or a motion the operator did not confirm."""


class RobotError(RuntimeError):
    """The arm reported an error; it has been stopped."""


class Arm:
    """A backend: primitive motions, each logged in `log` (what a trial records)."""

    name = "arm"
    real = False  # True: it moves hardware, so the operator confirms before the first motion

    def __init__(self):
        self.log: list[dict] = []

    def _record(self, op: str, **args) -> None:
        self.log.append({"op": op, **args, "t": round(time.time(), 3)})

    def connect(self) -> None:
        self._record("connect")

    def move(self, x: float, y: float, z: float, yaw: float, speed_mm_s: float, accel_mm_s2: float) -> None:
        self._record("move", x=x, y=y, z=z, yaw=yaw, speed_mm_s=speed_mm_s, accel_mm_s2=accel_mm_s2)

    def move_pose(self, T, speed_mm_s: float, accel_mm_s2: float) -> None:
        """A full tool pose (4x4, base frame): calibration views tilt the tool."""
        self._record("move_pose", T=[list(map(float, r)) for r in T], speed_mm_s=speed_mm_s)

    def tool_pose(self):
        """The tool's pose as the arm reports it (4x4); None: this backend cannot tell."""
        return None

    def open_gripper(self, opening_m: float) -> None:
        self._record("open", opening_m=opening_m)

    def close_gripper(self) -> None:
        self._record("close")

    def gripper_position(self) -> float | None:
        """The gripper's reading after closing (xArm units, 0 closed .. 850 open); None: no sensor."""
        return None

    def stop(self) -> None:
        self._record("stop")

    def close(self) -> None:
        self._record("disconnect")


class DryRunArm(Arm):
    """Logs every command and moves nothing; the default whenever a real camera has no --robot."""

    name = "dryrun"


class XArmArm(Arm):
    """A UFACTORY xArm with its parallel gripper, through xarm-python-sdk's XArmAPI.

    `api` is the SDK object (XArmAPI(ip)); a test passes a stand-in with the same methods.
    The tool points straight down (roll 180 degrees, pitch 0); yaw turns the closing axis.
    """

    name = "xarm"
    real = True

    def __init__(self, ip: str | None = None, cfg: RobotConfig = RobotConfig(), stroke_m: float = 0.086, api=None):
        super().__init__()
        if api is None:
            if not ip:
                raise ConfigError("--robot xarm needs --robot-ip")
            try:
                from xarm.wrapper import XArmAPI
            except ImportError:
                raise ConfigError("--robot xarm needs xarm-python-sdk: pip install 'semba[robot]'") from None
            api = XArmAPI(ip, is_radian=False)
        self.api, self.cfg, self.stroke_m = api, cfg, stroke_m

    def _check(self, code, what: str) -> None:
        code = code[0] if isinstance(code, (tuple, list)) else code
        if code != 0:
            self.stop()
            raise RobotError(f"xArm {what} returned code {code} (error {getattr(self.api, 'error_code', '?')}); "
                             "the arm was stopped")

    def connect(self) -> None:
        super().connect()
        self._check(self.api.motion_enable(enable=True), "motion_enable")
        self._check(self.api.set_mode(0), "set_mode")  # position control
        self._check(self.api.set_state(0), "set_state")  # ready
        self._check(self.api.set_gripper_enable(True), "set_gripper_enable")
        self._check(self.api.set_gripper_speed(self.cfg.gripper_speed), "set_gripper_speed")

    def move(self, x, y, z, yaw, speed_mm_s, accel_mm_s2) -> None:
        super().move(x, y, z, yaw, speed_mm_s, accel_mm_s2)
        self._check(self.api.set_position(x=1000 * x, y=1000 * y, z=1000 * z, roll=180.0, pitch=0.0,
                                          yaw=math.degrees(yaw), speed=speed_mm_s, mvacc=accel_mm_s2, wait=True),
                    "set_position")

    def move_pose(self, T, speed_mm_s, accel_mm_s2) -> None:
        from scipy.spatial.transform import Rotation

        super().move_pose(T, speed_mm_s, accel_mm_s2)
        roll, pitch, yaw = Rotation.from_matrix(T[:3, :3]).as_euler("xyz", degrees=True)  # xArm's RPY
        self._check(self.api.set_position(x=1000 * T[0, 3], y=1000 * T[1, 3], z=1000 * T[2, 3], roll=roll,
                                          pitch=pitch, yaw=yaw, speed=speed_mm_s, mvacc=accel_mm_s2, wait=True),
                    "set_position")

    def tool_pose(self):
        import numpy as np
        from scipy.spatial.transform import Rotation

        code, pose = self.api.get_position(is_radian=False)
        self._check(code, "get_position")
        T = np.eye(4)
        T[:3, :3] = Rotation.from_euler("xyz", pose[3:6], degrees=True).as_matrix()
        T[:3, 3] = np.asarray(pose[:3], dtype=float) / 1000
        return T

    def open_gripper(self, opening_m: float) -> None:
        super().open_gripper(opening_m)
        pos = self.cfg.gripper_open * min(1.0, opening_m / self.stroke_m)
        self._check(self.api.set_gripper_position(pos, wait=True), "set_gripper_position")

    def close_gripper(self) -> None:
        super().close_gripper()
        self._check(self.api.set_gripper_position(0, wait=True), "set_gripper_position")

    def gripper_position(self) -> float | None:
        code, pos = self.api.get_gripper_position()
        self._check(code, "get_gripper_position")
        self._record("read_gripper", position=pos)
        return float(pos)

    def stop(self) -> None:
        super().stop()
        self.api.emergency_stop()

    def close(self) -> None:
        super().close()
        self.api.disconnect()


class SafeArm:
    """An arm behind the envelope of RobotConfig; `grasp` runs the protocol's motion."""

    def __init__(self, arm: Arm, cfg: RobotConfig = RobotConfig(), confirm: Callable[[str], bool] | None = None):
        self.arm, self.cfg, self.confirm = arm, cfg, confirm
        self.confirmed = not arm.real

    def check(self, name: str, x: float, y: float, z: float) -> None:
        lo, hi = self.cfg.workspace_min_m, self.cfg.workspace_max_m
        for axis, v, a, b in zip("xyz", (x, y, z), lo, hi, strict=True):
            if not (math.isfinite(v) and a <= v <= b):
                raise SafetyError(f"{name} pose {axis} = {v:.3f} m lies outside the workspace [{a}, {b}] m; refused")
        if z < self.cfg.floor_z_m:
            raise SafetyError(f"{name} pose z = {z:.3f} m is below the table floor {self.cfg.floor_z_m} m; refused")

    def _first_motion(self, what: str) -> None:
        if not self.confirmed:
            if self.confirm is None or not self.confirm(f"first motion of the {self.arm.name}: {what}. Move?"):
                raise SafetyError("the operator did not confirm the first motion; nothing moved")
            self.confirmed = True

    def move_pose(self, T) -> None:
        self.check("calibration", float(T[0, 3]), float(T[1, 3]), float(T[2, 3]))
        self._first_motion(f"tool to ({T[0, 3]:.3f}, {T[1, 3]:.3f}, {T[2, 3]:.3f}) m")
        self.arm.move_pose(T, min(self.cfg.speed_mm_s, self.cfg.speed_max_mm_s), self.cfg.accel_mm_s2)

    def grasp(self, plan: GraspPlan) -> dict:
        """Pre-grasp, descend, close, lift, read the gripper: every waypoint checked first."""
        for name, (x, y, z, _) in plan.waypoints():
            self.check(name, x, y, z)
        self._first_motion(f"pre-grasp at ({plan.x:.3f}, {plan.y:.3f}, {plan.pregrasp_z:.3f}) m, "
                           f"speed {self.cfg.speed_mm_s} mm/s")
        if hasattr(self.arm, "grasp"):  # the simulator runs the whole motion itself
            return self.arm.grasp(plan)
        c = self.cfg
        sp, acc = min(c.speed_mm_s, c.speed_max_mm_s), c.accel_mm_s2
        try:
            self.arm.open_gripper(plan.opening)
            for _, (x, y, z, yaw) in plan.waypoints()[:2]:
                self.arm.move(x, y, z, yaw, sp, acc)
            self.arm.close_gripper()
            x, y, z, yaw = plan.waypoints()[2][1]
            self.arm.move(x, y, z, yaw, sp, acc)
            pos = self.arm.gripper_position()
        except (RobotError, SafetyError):
            raise
        except Exception as e:  # anything unexpected from a driver: stop first, then report
            self.arm.stop()
            raise RobotError(f"{self.arm.name}: {type(e).__name__}: {e}; the arm was stopped") from e
        held = None if pos is None else pos > c.gripper_empty_max
        return {"gripper_position": pos, "held": held}


ARMS = ("xarm", "dryrun", "sim")

__all__ = ["ARMS", "Arm", "DryRunArm", "RobotError", "SafeArm", "SafetyError", "XArmArm"]
