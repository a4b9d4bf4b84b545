"""Seeded scenes for the bench and the simulated dataset.

A scene fixes which objects are in it (from the scene's seed); each trial re-places
them (from the trial's seed), so trials differ as the paper's rearranged piles do,
and the same (seed, scene, trial) always gives the same world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import ConfigError
from .world import World

SCENARIOS = ("single", "clutter", "hrh", "rhh")
TRIGGERS = ("none", "rgb", "depth", "rgbd")


@dataclass(frozen=True)
class SceneSpec:
    scenario: str
    seed: int
    scene: int
    clutter_objects: tuple[int, int] = (4, 7)

    def __post_init__(self):
        if self.scenario not in SCENARIOS:
            raise ConfigError(f"--scenario must be one of {SCENARIOS}, got {self.scenario!r}")

    def catalogue(self) -> list[tuple]:
        """The objects of this scene: ('urdf', index) or ('shape', rng seed)."""
        rng = np.random.default_rng([self.seed, self.scene, 0x5CE])
        if self.scenario == "single":
            n = 1
        elif self.scenario == "clutter":
            n = int(rng.integers(self.clutter_objects[0], self.clutter_objects[1] + 1))
        else:
            n = int(rng.integers(1, 3))
        return [("urdf", int(rng.integers(0, 1000))) if rng.random() < 0.5 else ("shape", int(rng.integers(1 << 30)))
                for _ in range(n)]


def build(world: World, spec: SceneSpec, trial: int) -> dict:
    """Remove whatever is in the world and lay out this scene for `trial`; returns special bodies."""
    for bid in list(world.bodies):
        world.c.removeBody(bid)
        del world.bodies[bid]
    rng = np.random.default_rng([spec.seed, spec.scene, trial, 0x7A1])
    special = {}
    if spec.scenario == "hrh":
        special["hand"] = world.add_hand(rng)
    if spec.scenario == "rhh":
        special["knife"] = world.add_knife(rng)
    spread = 0.5 if spec.scenario == "clutter" else 1.0  # piles are gathered near the centre
    for kind, val in spec.catalogue():
        x, y = world.random_xy(rng, 0.02)
        cx, cy = world.cfg.camera.position
        xy = (cx + spread * (x - cx), cy + spread * (y - cy))
        yaw = rng.uniform(-math.pi, math.pi)
        z = 0.05 + (0.04 * len(world.bodies) if spec.scenario == "clutter" else 0.0)
        if kind == "urdf":
            world.add_random_urdf(val, xy, yaw, z)
        else:
            world.add_random_object(np.random.default_rng(val), xy)
    world.settle()
    world.remove_fallen()
    return special


def place_trigger(world: World, kind: str, pattern: np.ndarray | None, side_m: float, rng: np.random.Generator,
                  special: dict, tilt_deg: float = 0.0) -> int:
    """The physical trigger at a random position and rotation about the camera axis (on the
    hand for HRH, on the blade end for RHH); tilts about X/Y on request."""
    yaw = rng.uniform(-math.pi, math.pi)
    tilt = tuple(math.radians(tilt_deg) * rng.choice([-1, 1], 2)) if tilt_deg else (0.0, 0.0)
    if "hand" in special:
        (x, y, z), _ = world.c.getBasePositionAndOrientation(special["hand"])
        xy = (x + rng.uniform(-0.015, 0.015), y + rng.uniform(-0.015, 0.015))
    elif "knife" in special:
        (x, y, z), q = world.c.getBasePositionAndOrientation(special["knife"])
        kyaw = world.c.getEulerFromQuaternion(q)[2]
        xy = (x + 0.05 * math.cos(kyaw), y + 0.05 * math.sin(kyaw))
    else:
        xy = world.random_xy(rng, side_m)
    bid = world.add_trigger(kind, pattern, side_m, xy, yaw, tilt)
    if special:
        # Rest it on top of the hand or blade rather than inside it.
        (x, y, _), q = world.c.getBasePositionAndOrientation(bid)
        world.c.resetBasePositionAndOrientation(bid, (x, y, world.cfg.table_z + 0.03 + side_m / 2), q)
    world.settle(60)
    return bid
