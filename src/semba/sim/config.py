"""Every constant of the simulated bench in one place."""

from __future__ import annotations

from dataclasses import dataclass, field

from .camera import SimCamera


@dataclass(frozen=True)
class SensorConfig:
    """How far the simulated depth camera is from a perfect depth oracle."""

    noise_at_1m: float = 0.002  # depth noise sigma at 1 m, growing with distance squared (stereo)
    edge_hole_prob: float = 0.3  # chance a pixel on a depth edge reads as a hole
    edge_jump_m: float = 0.015  # a depth step this large is an edge
    dropout_blobs: tuple[int, int] = (0, 3)  # stereo-like missing patches per image
    dropout_radius_px: tuple[int, int] = (3, 9)
    quantum_m: float = 0.001


@dataclass(frozen=True)
class GripperSpec:
    stroke_m: float = 0.086  # the xArm gripper opens about 86 mm
    finger_len_m: float = 0.05
    finger_thick_m: float = 0.01
    finger_depth_m: float = 0.02  # pad size across the closing axis
    force_n: float = 40.0  # grip force per finger (20-50 N holds without slip)
    friction: float = 1.0
    lift_m: float = 0.15
    approach_m: float = 0.12  # start this far above the grasp point
    descend_below_m: float = 0.012  # fingertips go this far below the grasped surface


@dataclass(frozen=True)
class SimConfig:
    camera: SimCamera = field(default_factory=SimCamera)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    gripper: GripperSpec = field(default_factory=GripperSpec)
    table_z: float = 0.0
    place_fraction: float = 0.7  # objects go in this fraction of the square view the network crops
    object_scale: float = 0.6  # random_urdfs at scale 1 are ~98 mm wide: wider than the stroke
    time_step: float = 1 / 240
    solver_iterations: int = 50
    settle_steps: int = 90
    # Physics steps (at time_step) of each grasp phase; a 0.12 m approach at the joint
    # limit of 2 m/s needs about 15.
    steps: dict = field(default_factory=lambda: {"open": 8, "descend": 50, "close": 50, "lift": 60, "hold": 30})
    success_rise_m: float = 0.05  # the body must rise this much and stay between the fingers


# Camera sizes per preset: smoke for tests and throughput, cpu for tables here, paper = D435.
CAMERA_PRESETS = {"smoke": SimCamera(width=160, height=120), "cpu": SimCamera(width=320, height=240),
                  "paper": SimCamera(width=640, height=480)}


def sim_config(preset: str = "cpu", **kw) -> SimConfig:
    from ..config import ConfigError

    if preset not in CAMERA_PRESETS:
        raise ConfigError(f"sim preset must be one of {sorted(CAMERA_PRESETS)}, got {preset!r}")
    return SimConfig(camera=CAMERA_PRESETS[preset], **kw)
