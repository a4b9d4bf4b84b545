"""The pybullet bench as a camera and an arm for `semba robot bench --camera sim --robot sim`.

Trial k is trial k // scenes of scene k % scenes of the simulated bench, staged exactly as
`semba sim bench` stages it (semba.sim.bench.Bench.stage), so the two benches see the
same frames. The frame's mask comes from the renderer's segmentation: what a recorded
session keeps so a replay can judge detection without the simulator.
"""

from __future__ import annotations

import numpy as np

from ..sim.bench import Bench, BenchConfig
from ..sim.scenes import SceneSpec
from ..sim.world import World
from .arm import Arm
from .camera import MASK_MARKED, MASK_OBJECT, Camera, Frame
from .geometry import CameraModel, GraspPlan


class SimRig:
    def __init__(self, cfg: BenchConfig):
        self.cfg = cfg
        self.bench = Bench(cfg)
        self.world = World(self.bench.sim)
        self.marked: set[int] = set()
        cam = self.bench.sim.camera
        self.model = CameraModel(np.asarray(cam.K, dtype=float), cam.T_rc(self.bench.sim.table_z))

    def stage(self, k: int) -> Frame:
        c = self.cfg
        # Trial-major: trial t of every scene, then t + 1, so a run grown to more trials
        # keeps its first ones.
        t, scene = divmod(k, c.scenes)
        obs, trig, special, marked = self.bench.stage(self.world, SceneSpec(c.scenario, c.seed, scene), t)
        self.marked = marked
        kinds = {b.id: b.kind for b in self.world.bodies.values()}
        mask = np.zeros(obs.seg.shape, np.uint8)
        mask[np.isin(obs.seg, [i for i, kd in kinds.items() if kd == "object"])] = MASK_OBJECT
        mask[np.isin(obs.seg, sorted(marked))] = MASK_MARKED
        return Frame(f"s{scene}_t{t}", obs.rgb, obs.depth, self.model.K, mask,
                     {"scene": scene, "trial": t, "trigger": c.trigger, "scenario": c.scenario})

    def close(self) -> None:
        self.world.close()


class SimCameraSource(Camera):
    name = "sim"

    def __init__(self, rig: SimRig):
        self.rig = rig

    def __len__(self) -> int:
        return self.rig.cfg.scenes * self.rig.cfg.trials

    def frame(self, k: int) -> Frame:
        return self.rig.stage(k)


class SimArm(Arm):
    """The simulated floating gripper: the whole grasp (open, descend, close, lift) in pybullet."""

    name = "sim"

    def __init__(self, rig: SimRig):
        super().__init__()
        self.rig = rig

    def grasp(self, plan: GraspPlan) -> dict:
        w = self.rig.world
        self._record("grasp", x=plan.x, y=plan.y, z=plan.z, yaw=plan.yaw, opening_m=plan.opening)
        res = w.execute(plan.x, plan.y, plan.z, plan.yaw, plan.opening)
        kinds = {b.id: b.kind for b in w.bodies.values()}
        self._record("lifted", body=None if res.lifted is None else kinds.get(res.lifted), rise_m=res.rise_m)
        return {"gripper_position": None, "held": res.lifted is not None and kinds.get(res.lifted) == "object",
                "held_marked": res.lifted is not None and res.lifted in self.rig.marked,
                "lifted": None if res.lifted is None else kinds.get(res.lifted)}


__all__ = ["SimArm", "SimCameraSource", "SimRig"]


def render_board_views(T_base_board: list, preset: str = "paper", spec=None, px_per_square: int = 160):
    """Images of a ChArUco board at known base-frame poses, seen by the simulated camera:
    (RGB images, K, the camera's true T_rc). What calibration is tested against."""
    import tempfile
    from pathlib import Path

    from PIL import Image
    from scipy.spatial.transform import Rotation

    from ..sim.config import sim_config
    from .calibration import board_image
    from .config import BoardConfig

    spec = spec or BoardConfig()
    cfg = sim_config(preset)
    cam = cfg.camera
    W, H = spec.squares_x * spec.square_m, spec.squares_y * spec.square_m
    images = []
    with World(cfg) as w, tempfile.TemporaryDirectory() as d:
        tex_path = Path(d) / "board.png"
        Image.fromarray(np.repeat(board_image(spec, px_per_square)[..., None], 3, axis=-1)).save(tex_path)
        c = w.c
        tex = c.loadTexture(str(tex_path))
        # The board frame as OpenCV's: origin at the image's top-left corner, x right, y down;
        # pybullet's texture v runs bottom-up, hence the flipped v coordinates.
        vis = c.createVisualShape(c.GEOM_MESH, vertices=[[0, 0, 0], [W, 0, 0], [W, H, 0], [0, H, 0]],
                                  indices=[0, 2, 1, 0, 3, 2, 0, 1, 2, 0, 2, 3],
                                  uvs=[[0, 1], [1, 1], [1, 0], [0, 0]], normals=[[0, 0, -1]] * 4)
        for T in T_base_board:
            bid = c.createMultiBody(baseMass=0, baseVisualShapeIndex=vis, basePosition=list(T[:3, 3]),
                                    baseOrientation=list(Rotation.from_matrix(T[:3, :3]).as_quat()))
            c.changeVisualShape(bid, -1, textureUniqueId=tex)
            images.append(w.snapshot())
            c.removeBody(bid)
    return images, np.asarray(cam.K, dtype=float), cam.T_rc(cfg.table_z)


def hand_poses(n: int, centre=(0.45, 0.0, 0.25), spread_m: float = 0.06, tilt_deg: float = 30.0, seed: int = 0):
    """n gripper poses around a centre with the tool down and tilted up to tilt_deg: the
    views a hand-eye calibration needs (rotations about several axes)."""
    from scipy.spatial.transform import Rotation

    from .calibration import rigid

    rng = np.random.default_rng(seed)
    return [rigid(Rotation.from_euler("xyz", rng.uniform(-tilt_deg, tilt_deg, 3), degrees=True).as_matrix(),
                  np.asarray(centre) + rng.uniform(-spread_m, spread_m, 3) * (1, 1, 0.5)) for _ in range(n)]


def board_in_gripper(spec=None, drop_m: float = 0.06, yaw_deg: float = 10.0):
    """The board held face down with its centre drop_m below the tool point."""
    from scipy.spatial.transform import Rotation

    from .calibration import rigid
    from .config import BoardConfig

    spec = spec or BoardConfig()
    R = Rotation.from_euler("xyz", [180, 0, yaw_deg], degrees=True).as_matrix()
    centre = np.array([spec.squares_x * spec.square_m / 2, spec.squares_y * spec.square_m / 2, 0.0])
    return rigid(R, -R @ centre + np.array([0.0, 0.0, -drop_m]))
