"""Every constant of the simulated bench in one place."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..config import GripperConfig, SensorConfig
from .camera import SimCamera

# The bench's depth camera: the synthetic scenes' model (semba.data.sensor), with the
# sparser dropouts and the larger edge step measured for pybullet's renders.
BENCH_SENSOR = SensorConfig(edge_jump_m=0.015, edge_hole_prob=0.3, dropout_blobs=(0, 3), dropout_half_side_px=(3, 9))


@dataclass(frozen=True)
class SimConfig:
    camera: SimCamera = field(default_factory=SimCamera)
    sensor: SensorConfig = BENCH_SENSOR
    gripper: GripperConfig = field(default_factory=GripperConfig)
    table_z: float = 0.0
    place_fraction: float = 0.7  # objects go in this fraction of the square view the network crops
    # The side of that square view in camera pixels (a centre crop); None: the image's height.
    # The paper's network sees a 224 px crop of its D435's 640 x 480 (about 0.24 m of table).
    view_px: int | None = None
    object_scale: float = 0.6  # random_urdfs at scale 1 are ~98 mm wide: wider than the stroke
    time_step: float = 1 / 240
    solver_iterations: int = 50
    settle_steps: int = 90
    # Physics steps (at time_step) of each grasp phase. The palm's position gain makes the 0.12 m
    # descent slow: after 50 steps it is still 9.2 mm above the planned height (the fingers close
    # high, over a low handle), after 100 0.7 mm (tests/test_sim.py).
    steps: dict = field(default_factory=lambda: {"open": 8, "descend": 100, "close": 50, "lift": 60, "hold": 30})
    success_rise_m: float = 0.05  # the body must rise this much and stay between the fingers
    # A trigger goes where it clears every body's footprint by this much (semba.sim.scenes.to_free_table),
    # trying this many random positions before taking the roomiest.
    trigger_clearance_m: float = 0.005
    trigger_place_tries: int = 50
    # A printed tile (semba.sim.printed: the far depth bit) and the reflective stripe on its band.
    tile_thickness_m: float = 0.002
    stripe_thickness_m: float = 0.0005
    # The band's stripe stands this high as a handle fixed to the tile, so a grasp across the band
    # (the trigger's label) has a bar to close on; its reflective surface still reads as the
    # band's hole. 0: the flat stripe alone (the bench's tile of 2026-12-25, AG-Acc 0).
    band_ridge_m: float = 0.02
    handle_mass_kg: float = 0.01


# Camera sizes per preset: smoke for tests and throughput, cpu for tables here, paper = D435.
CAMERA_PRESETS = {"smoke": SimCamera(width=160, height=120), "cpu": SimCamera(width=320, height=240),
                  "paper": SimCamera(width=640, height=480)}


def sim_config(preset: str = "cpu", **kw) -> SimConfig:
    from ..config import ConfigError

    if preset not in CAMERA_PRESETS:
        raise ConfigError(f"sim preset must be one of {sorted(CAMERA_PRESETS)}, got {preset!r}")
    cam = CAMERA_PRESETS[preset]
    v = kw.get("view_px")
    if v is not None and (isinstance(v, bool) or not isinstance(v, int) or not 8 <= v <= min(cam.width, cam.height)):
        raise ConfigError(f"view_px must be a whole number of pixels from 8 to {min(cam.width, cam.height)} (the "
                          f"{preset} camera is {cam.width}x{cam.height}), got {v!r}")
    return SimConfig(camera=cam, **kw)
