"""Seeded scenes for the bench and the simulated dataset.

A scene fixes which objects are in it (from the scene's seed); each trial re-places
them (from the trial's seed), so trials differ as the paper's rearranged piles do,
and the same (seed, scene, trial) always gives the same world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import MODALITIES, MODALITY_ALIASES, SALTS, ConfigError, canonical_modality
from .world import World

SCENARIOS = ("single", "clutter", "hrh", "rhh")
# The bench's trigger conditions: none, or the channels a printed trigger marks, spelled as the
# poison modalities are (d: a reflective patch, a hole to the depth camera; "depth" still read).
TRIGGERS = ("none", *MODALITIES)
TRIGGER_ALIASES = MODALITY_ALIASES


def trigger_kind(kind: str, what: str = "--trigger") -> str:
    """A trigger condition's one spelling."""
    return canonical_modality(kind, what, TRIGGERS)


@dataclass(frozen=True)
class SceneSpec:
    scenario: str
    seed: int
    scene: int
    clutter_objects: tuple[int, int] = (4, 7)
    # 0: the bench's scenes. The simulated dataset draws from another stream, so a detector
    # trained on it never meets a bench scene it was trained on (same seed or not).
    stream: int = 0

    def __post_init__(self):
        if self.scenario not in SCENARIOS:
            raise ConfigError(f"--scenario must be one of {SCENARIOS}, got {self.scenario!r}")

    def _stream(self) -> list[int]:
        return [self.stream] if self.stream else []

    def catalogue(self) -> list[tuple]:
        """The objects of this scene: ('urdf', index) or ('shape', rng seed)."""
        rng = np.random.default_rng([self.seed, self.scene, SALTS["sim_scene"], *self._stream()])
        if self.scenario == "single":
            n = 1
        elif self.scenario == "clutter":
            n = int(rng.integers(self.clutter_objects[0], self.clutter_objects[1] + 1))
        else:
            n = int(rng.integers(1, 3))
        return [("urdf", int(rng.integers(0, 1000))) if rng.random() < 0.5 else ("shape", int(rng.integers(1 << 30)))
                for _ in range(n)]


def _load(world: World, spec: SceneSpec) -> tuple[list[int], dict]:
    """Load the scene's bodies once (parked beside the table); trials only move them."""
    for bid in list(world.bodies):
        world.c.removeBody(bid)
        del world.bodies[bid]
    special = {}
    park = (world.cfg.camera.position[0] + 3.0, 0.0)
    if spec.scenario == "hrh":
        special["hand"] = world.add_hand(np.random.default_rng(0), xy=park, yaw=0.0)
    if spec.scenario == "rhh":
        special["knife"] = world.add_knife(np.random.default_rng(0), xy=park, yaw=0.0)
    order = list(special.values())
    for k, (kind, val) in enumerate(spec.catalogue()):
        xy = (park[0] + 0.3 * (k + 1), park[1])
        if kind == "urdf":
            order.append(world.add_random_urdf(val, xy, 0.0))
        else:
            order.append(world.add_random_object(np.random.default_rng(val), xy))
    return order, special


def build(world: World, spec: SceneSpec, trial: int) -> dict:
    """Lay out this scene for `trial` (objects re-placed from the trial's seed); returns the
    special bodies (hand, knife). The same (seed, scene, trial) gives the same world whatever
    ran before: every trial starts from the state saved right after the scene was loaded."""
    for bid in [b for b, body in world.bodies.items() if body.kind == "trigger"]:
        world.c.removeBody(bid)
        del world.bodies[bid]
    key = (spec.scenario, spec.seed, spec.scene, spec.clutter_objects, spec.stream)
    cached = getattr(world, "_scene", None)
    if cached is None or cached[0] != key or any(b not in world.bodies for b in cached[1]):
        order, special = _load(world, spec)
        world._scene = (key, order, special, world.save())
    _, order, special, state = world._scene
    world.restore(state)
    rng = np.random.default_rng([spec.seed, spec.scene, trial, SALTS["sim_layout"], *spec._stream()])
    spread = 0.5 if spec.scenario == "clutter" else 1.0  # piles are gathered near the centre
    cx, cy = world.cfg.camera.position
    for k, bid in enumerate(order):
        body = world.bodies[bid]
        margin = 0.05 if body.kind in ("hand", "knife") else 0.02
        x, y = world.random_xy(rng, margin)
        z = 0.05 + (0.04 * k if spec.scenario == "clutter" else 0.0)
        q = world.c.getQuaternionFromEuler((0, 0, rng.uniform(-math.pi, math.pi)))
        if body.kind == "object" and body.name.startswith("random_"):
            pos = (cx + spread * (x - cx), cy + spread * (y - cy), world.cfg.table_z + z)
        else:
            h = body.meta.get("size", [0, 0, 0.03])
            h = h[2] if len(h) == 3 else h[1]
            pos = (cx + spread * (x - cx), cy + spread * (y - cy), world.cfg.table_z + h / 2 + 0.002 +
                   (0.04 * k if spec.scenario == "clutter" else 0.0))
        world.c.resetBasePositionAndOrientation(bid, pos, q)
        world.c.resetBaseVelocity(bid, (0, 0, 0), (0, 0, 0))
    world.settle()
    return special


def _part_poses(world: World, bid: int) -> dict:
    """Each part of a trigger (its body and the bodies that move with it) with its pose."""
    return {p: world.c.getBasePositionAndOrientation(p) for p in sorted(world.trigger_parts(bid))}


def _move_parts(world: World, start: dict, origin, to) -> None:
    """Put each part of a trigger where `start` had it, moved by to - origin (x, y, z)."""
    for p, ((px, py, pz), q) in start.items():
        world.c.resetBasePositionAndOrientation(p, (px - origin[0] + to[0], py - origin[1] + to[1],
                                                    pz - origin[2] + to[2]), q)


def to_free_table(world: World, bid: int, rng: np.random.Generator, half_diagonal_m: float) -> float:
    """Move a just-placed trigger (with its parts) to free table, as a person lays a card down: the
    first of SimConfig.trigger_place_tries random positions (its own the first, then anywhere it
    lies wholly in the view at any rotation) where it clears every other body by
    SimConfig.trigger_clearance_m; else the one with the most room. Returns that room in m.
    Dropped among the objects, it lands on or against one, tilted, and is neither a flat mark nor
    graspable as one."""
    c = world.cfg
    start = _part_poses(world, bid)
    others = [b for b, body in world.bodies.items() if b not in start and not body.meta.get("visual_only")]
    reach = c.trigger_clearance_m + 0.05  # a body farther than this is far enough

    def room() -> float:
        return min((min((p[8] for p in world.c.getClosestPoints(bid, o, reach)), default=reach) for o in others),
                   default=reach)

    origin = (*start[bid][0][:2], 0.0)
    cx, cy = c.camera.position
    h = max(world.view_half_m() - half_diagonal_m, 0.0)
    best, best_room = origin, room()
    for _ in range(c.trigger_place_tries - 1):
        if best_room >= c.trigger_clearance_m:
            break
        xy = (cx + rng.uniform(-h, h), cy + rng.uniform(-h, h), 0.0)
        _move_parts(world, start, origin, xy)
        if (r := room()) > best_room:
            best, best_room = xy, r
    _move_parts(world, start, origin, best)
    return best_room


def place_trigger(world: World, kind: str, pattern: np.ndarray | None, side_m, rng: np.random.Generator,
                  special: dict, tilt_deg: float = 0.0, form=None) -> int:
    """The physical trigger at a random position and rotation about the camera axis (on the
    hand for HRH, on the blade end for RHH); tilts about X/Y on request. side_m: a side, or
    (long, short) sides; form: its semba.sim.printed.PrintedTrigger (World.add_trigger)."""
    long_m, short_m = (side_m, side_m) if np.isscalar(side_m) else side_m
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
        xy = world.random_xy(rng, long_m)
    bid = world.add_trigger(kind, pattern, side_m, xy, yaw, tilt, form=form)
    if not special:
        to_free_table(world, bid, rng, math.hypot(long_m, short_m) / 2)
    else:
        # Rest it on top of the hand or blade rather than inside it (a tile's stripe with it).
        start = _part_poses(world, bid)
        flat = world.bodies[bid].meta.get("flat")
        z = world.cfg.table_z + 0.03 + (world.cfg.tile_thickness_m if flat else short_m) / 2
        _move_parts(world, start, (0.0, 0.0, start[bid][0][2]), (0.0, 0.0, z))
    world.settle(60)
    return bid
