"""`semba sim dataset`: scenes rendered by the bench's camera, labelled by simulated trials.

As Jacquard was made: candidate grasps are sampled on each object's mask, each is tried
in the physics engine from the same saved state, and those that lift the object are
kept as labels. Written in the Jacquard layout (one folder per scene), so any detector,
semba's or a third party's, can be trained in the bench's own domain. Resumable: scenes
already written are skipped.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..config import SALTS, ConfigError
from ..data.jacquard import write_jacquard
from ..data.sample import Sample
from ..grasp.geometry import Grasp
from ..runs import RunDir
from .config import CAMERA_PRESETS, sim_config
from .planner import to_pose
from .scenes import SceneSpec, build
from .world import World


@dataclass(frozen=True)
class SimDatasetConfig:
    scenes: int = 100
    mode: str = field(default="clutter", metadata={
        "choices": ("single", "clutter", "mixed"), "help": "mixed: even scenes single objects, odd scenes piles"})
    seed: int = 0
    preset: str = field(default="cpu", metadata={"choices": tuple(CAMERA_PRESETS), "help": "camera size"})
    candidates_per_object: int = field(default=10, metadata={
        "flag": "--candidates", "help": "grasp candidates tried per object"})
    max_tries_per_scene: int = 3  # re-lay a scene whose every candidate failed
    # The square the detector will crop (SimConfig.view_px): objects are laid out inside it.
    view_px: int | None = field(default=None, metadata={
        "flag": "--view", "help": "side in camera pixels of the centre square the detector will crop; objects are "
                                  "laid out in it (default: the image's height)"})

    def __post_init__(self):
        if self.mode not in ("single", "clutter", "mixed"):
            raise ConfigError(f"--mode must be single, clutter or mixed, got {self.mode!r}")
        if self.scenes < 1:
            raise ConfigError("--scenes must be at least 1")


def object_extent_px(mask: np.ndarray, x: float, y: float, angle: float) -> float:
    """The object's extent through (x, y) along a screen direction, in pixels."""
    H, W = mask.shape
    d = np.array([math.cos(angle), -math.sin(angle)])  # screen angle: y points down
    n = 0
    for sign in (1, -1):
        for t in range(1, max(H, W)):
            u, v = int(round(x + sign * t * d[0])), int(round(y + sign * t * d[1]))
            if not (0 <= u < W and 0 <= v < H) or not mask[v, u]:
                break
            n += 1
    return float(n + 1)


def label_scene(world: World, seg: np.ndarray, depth: np.ndarray, rng: np.random.Generator, k: int) -> list[Grasp]:
    cam = world.cfg.camera
    state = world.save()
    labels = []
    for bid, body in world.bodies.items():
        if body.kind != "object":
            continue
        mask = seg == bid
        ys, xs = np.nonzero(mask)
        if len(xs) < 6:
            continue
        for _ in range(k):
            i = int(rng.integers(len(xs)))
            x, y = float(xs[i]), float(ys[i])
            ang = float(rng.uniform(-math.pi / 2, math.pi / 2))
            ext = object_extent_px(mask, x, y, ang)
            d = depth[ys[i], xs[i]] or cam.height_m
            width = ext + 2 * cam.metres_to_pixels(world.cfg.gripper.finger_thick_m, d)
            if cam.width_to_metres(width, d) > world.cfg.gripper.stroke_m:
                continue
            g = Grasp(x, y, ang, width, cam.metres_to_pixels(world.cfg.gripper.finger_depth_m, d))
            pose = to_pose(g, depth, world.cfg)
            world.restore(state)  # every candidate is tried from the very same state
            res = world.execute(pose.x, pose.y, pose.z, pose.yaw, pose.opening / 1.25)
            if res.lifted == bid:
                labels.append(g)
    world.restore(state)
    world.c.removeState(state)
    return labels


def scene_kind(mode: str, s: int) -> str:
    """The bench scenario of dataset scene s: a mixed set alternates, so a detector trained on
    it meets both of the bench's scenarios."""
    if mode == "mixed":
        return "single" if s % 2 == 0 else "clutter"
    return mode


def dataset_scene(cfg: SimDatasetConfig, s: int) -> SceneSpec:
    """Scene s of a simulated dataset: drawn apart from the bench's scenes."""
    return SceneSpec(scene_kind(cfg.mode, s), cfg.seed, s, stream=SALTS["sim_dataset"])


class SimDataDir(RunDir):
    """A simulated dataset folder (Jacquard layout) with sim.json, what it was made with."""

    settings_file = "sim.json"
    kind = "simulated dataset"


def make_dataset(cfg: SimDatasetConfig, out: str | Path, progress: bool = True) -> Path:
    from tqdm import tqdm

    rd = SimDataDir(out)
    out = rd.path
    # More scenes extend a dataset (scene k is the same either way).
    rd.guard({"generator": "semba.sim", **asdict(cfg)}, grow=("scenes",),
             defaults={"view_px": None})  # datasets made before the option laid objects across the height
    sim = sim_config(cfg.preset, view_px=cfg.view_px)
    unlabelled = []
    with World(sim) as world:
        for s in tqdm(range(cfg.scenes), desc="sim scenes", disable=not progress, unit="scene"):
            name = f"scene{s:05d}"
            if (out / name / f"0_{name}_grasps.txt").exists():
                continue
            for attempt in range(cfg.max_tries_per_scene):
                spec = dataset_scene(cfg, s)
                build(world, spec, attempt)
                rng = np.random.default_rng([cfg.seed, s, attempt, SALTS["sim_dataset"]])
                obs = world.render(rng)
                labels = label_scene(world, obs.seg, obs.depth, rng, cfg.candidates_per_object)
                if labels:
                    mask = np.zeros(obs.seg.shape, dtype=np.uint8)
                    for j, (bid, b) in enumerate(sorted(world.bodies.items()), start=1):
                        if b.kind == "object":
                            mask[obs.seg == bid] = min(j, 255)
                    # Grasp files are the last thing written: a scene counts as done only then.
                    write_jacquard([Sample(name, obs.rgb, obs.depth, labels, mask=mask, object_id=name)], out)
                    break
            else:
                unlabelled.append(name)
    if unlabelled:
        import sys

        print(f"{out}: {len(unlabelled)} scene(s) left out, no candidate lifted in {cfg.max_tries_per_scene} "
              f"layouts: {', '.join(unlabelled[:10])}", file=sys.stderr)
    return out
