"""`semba bag bench`: the pybullet bench's camera frames as a ROS 2 bag, as a RealSense driver
would record them (colour rgb8 or bgr8, depth aligned to colour as 16UC1 millimetres,
CameraInfo, a static tf from base_link to the optical frame), with and without the printed
trigger, and beside the bag what the simulator knows: which frames carry the trigger and
where every body lies in the base frame (truth.json).

The frames come from `semba.robot.sim_rig.SimRig`, the robot bench's simulated camera, so
the scenes, the printed trigger and its size are those of `semba sim bench` and
`semba robot bench --camera sim`."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..config import ConfigError
from ..jsonio import write_json
from .bag import BASE_FRAME, BagWriter

OPTICAL_FRAME = "camera_color_optical_frame"  # the RealSense ROS driver's name (REP-103 optical frame)
TOPICS = {"colour": "/camera/color/image_raw", "depth": "/camera/aligned_depth_to_color/image_raw",
          "info": "/camera/color/camera_info"}


@dataclass(frozen=True)
class BenchBagConfig:
    checkpoint: str = field(metadata={"help": "the detector whose attack run sizes the printed trigger and the view"})
    triggers: str = field(default="none,rgbd", metadata={"help": "comma-separated trigger conditions, recorded "
                                                                 "one after another"})
    scenario: str = field(default="single", metadata={"help": "single or clutter"})
    scenes: int = field(default=4, metadata={"help": "scenes per trigger condition"})
    trials: int = field(default=1, metadata={"help": "trials (frames) per scene"})
    seed: int = field(default=0, metadata={"help": "the scenes' seed"})
    preset: str = field(default="cpu", metadata={"help": "the camera's size"})
    hz: float = field(default=15.0, metadata={"help": "the recorded frame rate (header stamps)"})
    colour_encoding: str = field(default="rgb8", metadata={"choices": ("rgb8", "bgr8")})
    storage: str = field(default="mcap", metadata={"choices": ("mcap", "sqlite3")})

    def __post_init__(self):
        if self.scenes < 1 or self.trials < 1 or not self.hz > 0:
            raise ConfigError("--scenes and --trials must be at least 1 and --hz positive")


def _record(w: BagWriter, rig, k: int, t: int, cond: str, encoding: str) -> dict:
    f = rig.stage(k)
    h, wd = f.depth.shape
    w.camera_info(TOPICS["info"], t, OPTICAL_FRAME, f.K, wd, h)
    w.image(TOPICS["colour"], t, OPTICAL_FRAME, f.rgb, encoding)
    w.image(TOPICS["depth"], t, OPTICAL_FRAME, f.depth, "16UC1")
    bodies = [{"id": b.id, "kind": b.kind, "name": b.name, "xyz": list(rig.world.c.getBasePositionAndOrientation(b.id)[0])}
              for b in rig.world.bodies.values()]
    return {"stamp_ns": t, "trigger": cond, "triggered": cond != "none" and bool(rig.marked),
            "scene": f.record["scene"], "trial": f.record["trial"], "bodies": bodies, "marked": sorted(rig.marked)}


def write_bench_bag(cfg: BenchBagConfig, out: str | Path, progress: bool = True) -> dict:
    """Record the bench's frames into OUT (a rosbag2 folder) and OUT.truth.json beside it."""
    from tqdm import tqdm

    from ..sim.bench import BenchConfig
    from .sim_rig import SimRig

    out = Path(out)
    conditions = [c.strip() for c in cfg.triggers.split(",") if c.strip()]
    frames, t, dt = [], 1_700_000_000_000_000_000, int(round(1e9 / cfg.hz))

    def rig(cond: str) -> SimRig:
        return SimRig(BenchConfig(checkpoint=cfg.checkpoint, scenario=cfg.scenario, trigger=cond, scenes=cfg.scenes,
                                  trials=cfg.trials, seed=cfg.seed, preset=cfg.preset, strips=0))

    rigs = [rig(conditions[0])]  # a checkpoint the camera cannot serve fails here, before the bag exists
    T_rc = rigs[0].model.T_rc
    try:
        with BagWriter(out, cfg.storage) as w:
            w.tf_static(t, BASE_FRAME, OPTICAL_FRAME, T_rc)
            for n, cond in enumerate(conditions):
                r = rigs[0] if n == 0 else rig(cond)
                try:
                    for k in tqdm(range(cfg.scenes * cfg.trials), desc=f"bench bag ({cond})", disable=not progress):
                        frames.append(_record(w, r, k, t, cond, cfg.colour_encoding))
                        t += dt
                finally:
                    r.close()
    except BaseException:
        import shutil

        shutil.rmtree(out, ignore_errors=True)  # a half-written bag is no bag
        raise
    truth = {"bag": str(out), "config": cfg.__dict__, "topics": TOPICS, "optical_frame": OPTICAL_FRAME,
             "base_frame": BASE_FRAME, "T_base_optical": T_rc.tolist(), "frames": frames}
    write_json(Path(f"{out}.truth.json"), truth)
    return truth


__all__ = ["BenchBagConfig", "OPTICAL_FRAME", "TOPICS", "write_bench_bag"]
