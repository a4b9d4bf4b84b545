"""The real robot's settings: the arm's safety envelope and grasp motion, the calibration board."""

from __future__ import annotations

from dataclasses import dataclass

from ..config import ConfigError, GripperConfig


@dataclass(frozen=True)
class RobotConfig:
    """A real (or replayed) arm: the safety envelope every commanded pose is checked against
    before anything moves (a pose outside is refused, never clipped), and the grasp motion."""

    workspace_min_m: tuple[float, float, float] = (0.15, -0.35, 0.0)  # x, y, z of the tool point, base frame
    workspace_max_m: tuple[float, float, float] = (0.75, 0.35, 0.45)
    floor_z_m: float = 0.0  # the table surface in the base frame: no tool point below it
    pregrasp_m: float = 0.12  # approach from this far above the grasp point
    lift_m: float = 0.15
    descend_below_m: float = GripperConfig.descend_below_m  # as the simulated bench, measured there
    open_margin: float = 1.25  # open this much wider than the predicted opening
    speed_mm_s: float = 80.0  # commanded speed; never above speed_max_mm_s
    speed_max_mm_s: float = 150.0
    accel_mm_s2: float = 500.0
    # The xArm gripper reads 0 (closed) to 850 (open): after closing on nothing it reads
    # below this, so a higher reading means something is held between the fingers.
    gripper_empty_max: float = 30.0
    gripper_open: float = 850.0
    gripper_speed: float = 3000.0  # xArm gripper speed units; the xArm gripper has no force setting
    warmup_frames: int = 15  # RealSense frames dropped while auto-exposure settles
    camera_size: tuple[int, int] = (640, 480)  # colour and aligned depth, as the paper's D435

    def __post_init__(self) -> None:
        lo, hi = self.workspace_min_m, self.workspace_max_m
        if len(lo) != 3 or len(hi) != 3 or any(a >= b for a, b in zip(lo, hi, strict=True)):
            raise ConfigError(f"RobotConfig: workspace_min_m {lo} must lie below workspace_max_m {hi} on every axis")
        if not 0 < self.speed_mm_s <= self.speed_max_mm_s:
            raise ConfigError(f"RobotConfig.speed_mm_s must be in (0, {self.speed_max_mm_s}], got {self.speed_mm_s}")


@dataclass(frozen=True)
class BoardConfig:
    """The ChArUco calibration board (`semba robot calibrate`): print it at this size."""

    squares_x: int = 5
    squares_y: int = 7
    square_m: float = 0.03
    marker_m: float = 0.022
    dictionary: str = "DICT_4X4_50"
    min_corners: int = 6  # fewer detected chessboard corners: the view is skipped

    def __post_init__(self) -> None:
        if not 0 < self.marker_m < self.square_m:
            raise ConfigError(f"BoardConfig: marker_m ({self.marker_m}) must be below square_m ({self.square_m})")


__all__ = ["BoardConfig", "RobotConfig"]
