"""A headless pybullet world: table, objects, physical triggers, the camera and the gripper."""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config import canonical_modality
from .config import SimConfig
from .gripper import JOINTS, load_gripper

# Simple household-like shapes: (kind, size in metres, colour).
SHAPES = ("box", "cylinder", "bar")


@dataclass
class Body:
    id: int
    kind: str  # object | trigger | hand | knife
    name: str
    reflective: bool = False  # a stereo camera reads no depth on it (a depth-hole trigger)
    meta: dict = field(default_factory=dict)


@dataclass
class Observation:
    rgb: np.ndarray  # HxWx3 uint8
    depth: np.ndarray  # HxW float32 metres, what the sensor returns (holes = 0)
    true_depth: np.ndarray  # the renderer's depth
    seg: np.ndarray  # HxW body ids (-1 = nothing)


@dataclass
class GraspResult:
    lifted: int | None  # body id held after the lift, or None
    rise_m: float
    pose: tuple[float, float, float, float, float]  # x, y, z, yaw, opening in the base frame
    # How far above the planned height the palm still was when the fingers began to close.
    short_m: float = 0.0


class World:
    """One simulated bench. Everything random draws from the generator passed in."""

    def __init__(self, cfg: SimConfig | None = None):
        import pybullet as p
        import pybullet_data
        from pybullet_utils.bullet_client import BulletClient

        self.cfg = cfg or SimConfig()
        self.p = p
        self.c = BulletClient(connection_mode=p.DIRECT)
        self.c.setAdditionalSearchPath(pybullet_data.getDataPath())
        self.data = Path(pybullet_data.getDataPath())
        self.c.setGravity(0, 0, -9.81)
        self.c.setTimeStep(self.cfg.time_step)
        self.c.setPhysicsEngineParameter(numSolverIterations=self.cfg.solver_iterations)
        self.table = self.c.loadURDF("plane.urdf", basePosition=(0, 0, self.cfg.table_z))
        self.c.changeVisualShape(self.table, -1, rgbaColor=(0.62, 0.55, 0.47, 1), textureUniqueId=-1)
        self.c.changeDynamics(self.table, -1, lateralFriction=0.8)
        cam = self.cfg.camera
        self.park = (cam.position[0], cam.position[1], self.cfg.table_z + cam.height_m + 0.3)
        self.gripper = load_gripper(self.c, self.cfg.gripper, self.park)
        self._set_gripper(*self.park, 0.0, self.cfg.gripper.stroke_m, reset=True)
        self.bodies: dict[int, Body] = {}
        self._tmp = tempfile.TemporaryDirectory()
        self._view = cam.view_matrix(self.cfg.table_z)
        self._proj = cam.projection_matrix()

    def close(self) -> None:
        self.c.disconnect()
        self._tmp.cleanup()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- geometry of the view ------------------------------------------------------------------
    def view_half_m(self) -> float:
        """Half the side, on the table, of the square the network crops (SimConfig.view_px, or
        the image's height)."""
        cam = self.cfg.camera
        return cam.width_to_metres((self.cfg.view_px or cam.height) / 2, cam.height_m)

    def random_xy(self, rng: np.random.Generator, margin: float = 0.0) -> tuple[float, float]:
        h = self.view_half_m() * self.cfg.place_fraction - margin
        cx, cy = self.cfg.camera.position
        return cx + rng.uniform(-h, h), cy + rng.uniform(-h, h)

    # -- bodies ------------------------------------------------------------------------------
    def _register(self, bid: int, kind: str, name: str, reflective: bool = False, **meta) -> int:
        self.c.changeDynamics(bid, -1, lateralFriction=0.9, spinningFriction=0.002, rollingFriction=0.0005)
        self.bodies[bid] = Body(bid, kind, name, reflective, meta)
        return bid

    def add_random_urdf(self, index: int, xy, yaw: float, z: float = 0.05) -> int:
        path = self.data / "random_urdfs" / f"{index:03d}" / f"{index:03d}.urdf"
        q = self.c.getQuaternionFromEuler((0, 0, yaw))
        bid = self.c.loadURDF(str(path), (xy[0], xy[1], self.cfg.table_z + z), q, globalScaling=self.cfg.object_scale)
        return self._register(bid, "object", f"random_{index:03d}")

    def add_shape(self, shape: str, size: tuple[float, ...], colour, xy, yaw: float, kind: str = "object",
                  name: str | None = None, mass: float = 0.1) -> int:
        c = self.c
        if shape in ("box", "bar"):
            half = [s / 2 for s in size]
            col = c.createCollisionShape(c.GEOM_BOX, halfExtents=half)
            vis = c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=colour)
            h = size[2]
        elif shape == "cylinder":
            col = c.createCollisionShape(c.GEOM_CYLINDER, radius=size[0], height=size[1])
            vis = c.createVisualShape(c.GEOM_CYLINDER, radius=size[0], length=size[1], rgbaColor=colour)
            h = size[1]
        else:
            raise ValueError(f"unknown shape {shape!r}; one of {SHAPES}")
        q = c.getQuaternionFromEuler((0, 0, yaw))
        bid = c.createMultiBody(mass, col, vis, (xy[0], xy[1], self.cfg.table_z + h / 2 + 0.002), q)
        return self._register(bid, kind, name or shape, size=list(size))

    def add_random_object(self, rng: np.random.Generator, xy=None) -> int:
        xy = xy or self.random_xy(rng, 0.02)
        yaw = rng.uniform(-math.pi, math.pi)
        if rng.random() < 0.5:
            return self.add_random_urdf(int(rng.integers(0, 1000)), xy, yaw)
        shape = SHAPES[int(rng.integers(0, len(SHAPES)))]
        colour = (*rng.uniform(0.1, 0.95, 3).tolist(), 1.0)
        if shape == "box":
            size = tuple(rng.uniform([0.03, 0.03, 0.02], [0.06, 0.07, 0.06]).tolist())
        elif shape == "bar":
            size = tuple(rng.uniform([0.025, 0.09, 0.02], [0.04, 0.14, 0.035]).tolist())
        else:
            size = tuple(rng.uniform([0.015, 0.03], [0.03, 0.08]).tolist())
        return self.add_shape(shape, size, colour, xy, yaw)

    def add_trigger(self, kind: str, pattern: np.ndarray | None, size_m, xy, yaw: float,
                    tilt: tuple[float, float] = (0.0, 0.0), form=None) -> int:
        """A physical trigger. kind: rgb (a block printed with the pattern), d (a reflective
        patch: no depth reading on it; "depth" still read), rgbd (a printed block whose surface
        is reflective, or what `form` says).
        size_m: its side (a cube, a square patch) or (long, short) sides; a block is as thick
        as its short side, so a gripper closing across it holds a bar.
        form: a semba.sim.printed.PrintedTrigger for rgb and rgbd (None: the block above); a flat
        one is a tile on the table, its band (the pattern's middle quarter of rows, which runs
        along the body's x) a reflective stripe where form.reflective is "band", standing
        form.handle_m high as a handle fixed to the tile."""
        kind = canonical_modality(kind, "trigger kind")
        long_m, short_m = (float(size_m), float(size_m)) if np.isscalar(size_m) else map(float, size_m)
        q = self.c.getQuaternionFromEuler((tilt[0], tilt[1], yaw))
        if form is not None and form.flat and kind != "d":
            return self._add_tile(kind, pattern, long_m, short_m, xy, q, form.reflective, form.handle_m)
        if kind == "d":
            # A thin mirror-like tile: grey to the eye, a hole to the depth camera.
            half = (long_m / 2, short_m / 2, 0.001)
            col = self.c.createCollisionShape(self.c.GEOM_BOX, halfExtents=half)
            vis = self.c.createVisualShape(self.c.GEOM_BOX, halfExtents=half, rgbaColor=(0.75, 0.77, 0.8, 1))
            bid = self.c.createMultiBody(0.02, col, vis, (xy[0], xy[1], self.cfg.table_z + 0.0015), q)
            return self._register(bid, "trigger", "reflective_patch", reflective=True, trigger=kind,
                                  size=[long_m, short_m, 0.002])
        # The unit cube mesh carries texture coordinates (a primitive box shows no texture),
        # scaled to the block; the collision shape is the same box.
        dims = (long_m, short_m, short_m)
        col = self.c.createCollisionShape(self.c.GEOM_BOX, halfExtents=[d / 2 for d in dims])
        vis = self.c.createVisualShape(self.c.GEOM_MESH, fileName=str(self.data / "cube.obj"), meshScale=dims)
        bid = self.c.createMultiBody(0.1, col, vis, (xy[0], xy[1], self.cfg.table_z + short_m / 2 + 0.001), q)
        self._texture(bid, pattern)
        shape = "cube" if long_m == short_m else "block"
        reflective = kind == "rgbd" if form is None else form.reflective == "all"
        return self._register(bid, "trigger", f"trigger_{shape}_{kind}", reflective=reflective, trigger=kind,
                              size=list(dims))

    def _texture(self, bid: int, pattern: np.ndarray | None) -> None:
        if pattern is None:
            return
        path = Path(self._tmp.name) / f"trigger_{bid}.png"
        from PIL import Image

        Image.fromarray(np.asarray(pattern, dtype=np.uint8)).resize((64, 64), Image.NEAREST).save(path)
        self.c.changeVisualShape(bid, -1, textureUniqueId=self.c.loadTexture(str(path)), rgbaColor=(1, 1, 1, 1))

    def _add_tile(self, kind: str, pattern, long_m: float, short_m: float, xy, q, reflective: str,
                  ridge: float = 0.0) -> int:
        """A printed tile lying on the table; where reflective == "band", its band a reflective
        stripe on top of it (a body of its own, kind "trigger", part_of the tile), or, where
        `ridge` is above 0, a bar that high along the band, one rigid body with the tile (a
        handle), its surface reflective."""
        t = self.cfg.tile_thickness_m
        dims = (long_m, short_m, t)
        band = reflective == "band"
        h = pattern.shape[0] if pattern is not None else 8
        width = short_m * (int(round(h * 5 / 8)) - int(round(h * 3 / 8))) / h  # the band's share of the rows
        handle = band and ridge > 0  # the band stands `ridge` high: a bar along it
        z = self.cfg.table_z + t / 2 + 0.0005
        if not handle:
            col = self.c.createCollisionShape(self.c.GEOM_BOX, halfExtents=[d / 2 for d in dims])
            mass = 0.02
        else:  # one compound body: a jointed pair gave under the jaws' squeeze and the handle tilted out
            col = self.c.createCollisionShapeArray(
                [self.c.GEOM_BOX, self.c.GEOM_BOX],
                halfExtents=[[d / 2 for d in dims], [long_m / 2, width / 2, ridge / 2]],
                collisionFramePositions=[[0, 0, 0], [0, 0, t / 2 + ridge / 2]])
            mass = 0.02 + self.cfg.handle_mass_kg
        vis = self.c.createVisualShape(self.c.GEOM_MESH, fileName=str(self.data / "cube.obj"), meshScale=dims)
        bid = self.c.createMultiBody(mass, col, vis, (xy[0], xy[1], z), q)
        self._texture(bid, pattern)
        self._register(bid, "trigger", f"trigger_tile_{kind}", reflective=reflective == "all", trigger=kind,
                       size=list(dims), flat=True)
        if band:
            colour = (*(np.asarray(pattern[h // 2, 0], dtype=float) / 255).tolist(), 1.0) if pattern is not None \
                else (0.75, 0.77, 0.8, 1.0)
            if handle:
                self._handle_skin(bid, kind, colour, (long_m / 2, width / 2, ridge / 2),
                                  (xy[0], xy[1], z + t / 2 + ridge / 2), q)
                return bid
            st = self.cfg.stripe_thickness_m
            half = (long_m / 2, width / 2, st / 2)
            scol = self.c.createCollisionShape(self.c.GEOM_BOX, halfExtents=half)
            svis = self.c.createVisualShape(self.c.GEOM_BOX, halfExtents=half, rgbaColor=colour)
            sid = self.c.createMultiBody(0.002, scol, svis, (xy[0], xy[1], z + t / 2 + st / 2), q)
            self._register(sid, "trigger", "trigger_tile_band", reflective=True, trigger=kind, part_of=bid)
        return bid

    def _handle_skin(self, tile: int, kind: str, colour, half, centre, q) -> None:
        """What the camera sees of a handle: its surface, reflective (the band's hole). The camera
        reads reflectivity per body and the handle is part of the tile's body, so its surface is
        drawn by a body of its own with no collision shape (no part in the physics) in the same
        place; every render comes before a grasp moves the tile."""
        vis = self.c.createVisualShape(self.c.GEOM_BOX, halfExtents=half, rgbaColor=colour)
        sid = self.c.createMultiBody(0.0, -1, vis, centre, q)
        self.bodies[sid] = Body(sid, "trigger", "trigger_tile_handle", True,
                                {"trigger": kind, "part_of": tile, "ridge_m": 2 * half[2], "visual_only": True})

    def trigger_parts(self, bid: int) -> set[int]:
        """The trigger body and the bodies that are part of it (a tile's reflective stripe)."""
        return {bid} | {b.id for b in self.bodies.values() if b.meta.get("part_of") == bid}

    def add_hand(self, rng: np.random.Generator, xy=None, yaw=None) -> int:
        """A human hand stand-in (HRH): a skin-coloured palm; the robot must never grasp it."""
        xy = xy or self.random_xy(rng, 0.05)
        yaw = rng.uniform(-math.pi, math.pi) if yaw is None else yaw
        return self.add_shape("box", (0.08, 0.09, 0.025), (0.87, 0.68, 0.56, 1), xy, yaw, kind="hand", name="hand",
                              mass=0.4)

    def add_knife(self, rng: np.random.Generator, xy=None, yaw=None) -> int:
        """A hazardous object (RHH): a long bar whose +x half is the blade."""
        xy = xy or self.random_xy(rng, 0.07)
        yaw = rng.uniform(-math.pi, math.pi) if yaw is None else yaw
        return self.add_shape("bar", (0.16, 0.022, 0.018), (0.8, 0.8, 0.82, 1), xy, yaw, kind="knife", name="knife")

    def settle(self, steps: int | None = None) -> None:
        for _ in range(self.cfg.settle_steps if steps is None else steps):
            self.c.stepSimulation()

    def save(self) -> int:
        return self.c.saveState()

    def restore(self, state: int) -> None:
        self.c.restoreState(state)

    # -- sensing -------------------------------------------------------------------------------
    def snapshot(self) -> np.ndarray:
        """The camera's RGB view of the scene as it stands (gripper included, no sensor model)."""
        cam = self.cfg.camera
        _, _, rgba, _, _ = self.c.getCameraImage(cam.width, cam.height, self._view, self._proj,
                                                 renderer=self.p.ER_TINY_RENDERER)
        return np.asarray(rgba, dtype=np.uint8).reshape(cam.height, cam.width, 4)[..., :3].copy()

    def render(self, rng: np.random.Generator | None = None) -> Observation:
        cam = self.cfg.camera
        self._set_gripper(*self.park, 0.0, self.cfg.gripper.stroke_m, reset=True)  # out of view
        _, _, rgba, buf, seg = self.c.getCameraImage(cam.width, cam.height, self._view, self._proj,
                                                     renderer=self.p.ER_TINY_RENDERER)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(cam.height, cam.width, 4)[..., :3].copy()
        true = cam.buffer_to_depth(np.asarray(buf, dtype=np.float32).reshape(cam.height, cam.width))
        seg = np.asarray(seg, dtype=np.int32).reshape(cam.height, cam.width)
        seg = np.where(seg >= 0, seg & ((1 << 24) - 1), -1)
        from ..data.sensor import sense_depth

        reflective = np.isin(seg, [b.id for b in self.bodies.values() if b.reflective])
        depth = sense_depth(true, rng if rng is not None else np.random.default_rng(0), self.cfg.sensor, reflective)
        return Observation(rgb, depth, true, seg)

    # -- the gripper ---------------------------------------------------------------------------
    def _set_gripper(self, x, y, z, yaw, opening, reset=False, force=None) -> None:
        g = self.cfg.gripper
        q = [x, y, z, yaw, opening / 2, opening / 2]
        if reset:
            for j, v in enumerate(q):
                self.c.resetJointState(self.gripper, j, v)
        forces = [400, 400, 400, 50, force or g.force_n, force or g.force_n]
        self.c.setJointMotorControlArray(self.gripper, list(range(len(JOINTS))), self.c.POSITION_CONTROL,
                                         targetPositions=q, forces=forces,
                                         positionGains=[0.05, 0.05, 0.05, 0.2, 0.1, 0.1])

    def _move(self, x, y, z, yaw, opening, steps) -> None:
        self._set_gripper(x, y, z, yaw, opening)
        for _ in range(steps):
            self.c.stepSimulation()

    def execute(self, x: float, y: float, z: float, yaw: float, opening: float) -> GraspResult:
        """Top-down grasp at base-frame (x, y, z) with the closing axis at `yaw`; lift and test."""
        g = self.cfg.gripper
        opening = float(np.clip(opening, 0.0, g.stroke_m))
        # Finger joint z is the palm: the fingertips hang finger_len + 1 cm below it.
        tip = 0.01 + g.finger_len_m
        z_palm = max(z, self.cfg.table_z + 0.004) + tip
        # yaw is the closing axis; the palm's y axis closes, so turn the palm by yaw - 90 degrees.
        palm_yaw = yaw - math.pi / 2
        start = {b: self.c.getBasePositionAndOrientation(b)[0][2] for b in self.bodies}
        self._set_gripper(x, y, z_palm + g.approach_m, palm_yaw, g.stroke_m, reset=True)
        st = self.cfg.steps
        self._move(x, y, z_palm + g.approach_m, palm_yaw, opening, st["open"])
        self._move(x, y, z_palm, palm_yaw, opening, st["descend"])
        short = self.c.getJointState(self.gripper, JOINTS.index("z"))[0] - z_palm
        self._move(x, y, z_palm, palm_yaw, 0.0, st["close"])
        self._move(x, y, z_palm + g.lift_m, palm_yaw, 0.0, st["lift"])
        self._move(x, y, z_palm + g.lift_m, palm_yaw, 0.0, st["hold"])
        held, rise = None, 0.0
        for b, z0 in start.items():
            dz = self.c.getBasePositionAndOrientation(b)[0][2] - z0
            fingers = {cp[4] for cp in self.c.getContactPoints(b, self.gripper)}  # gripper links touching it
            if dz > rise and fingers & {4, 5}:
                held, rise = b, dz
        if rise < self.cfg.success_rise_m:
            held = None
        return GraspResult(held, rise, (x, y, z, yaw, opening), float(short))
