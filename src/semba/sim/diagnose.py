"""`semba sim diagnose`: why a bench's grasps failed, measured by re-running them changed.

Each trial of a bench folder is laid out and rendered again exactly (same seeds), the
detector's grasp is re-planned, and the grasp is executed as planned and with one thing
changed at a time: wider open, the closing axis turned 90 degrees, the fingertips lower.
A variant that lifts what the planned grasp did not names the cause (opening, angle,
grasp height); a failure no variant rescues, with the object not moved at all, is a
detection failure. The planned grasp is also re-run, to show the trial replays.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from ..config import SALTS
from ..data.sample import Sample
from ..runs import BenchDir
from .bench import Bench, BenchConfig
from .planner import to_pose
from .scenes import SceneSpec, build
from .world import World


@dataclass(frozen=True)
class Variant:
    name: str
    open_factor: float = 1.0  # times the planned opening (capped at the stroke)
    turn_deg: float = 0.0  # added to the closing axis
    lower_m: float = 0.0  # fingertips this much lower than planned


VARIANTS = (Variant("as planned"), Variant("open 1.5x", open_factor=1.5), Variant("axis +90 deg", turn_deg=90.0),
            Variant("1 cm lower", lower_m=0.01), Variant("2 cm lower", lower_m=0.02))


def diagnose(bench_dir: str | Path, variants=VARIANTS, limit: int | None = None, progress: bool = True) -> dict:
    """Per trial of a bench folder (scenario without trigger): lifted as planned and under
    each variant, plus the object's rise; a summary of which variant rescues the failures
    and which breaks the successes."""
    from tqdm import tqdm


    bench_dir = Path(bench_dir)
    if not (bench_dir / BenchDir.settings_file).is_file():
        from ..config import ConfigError

        raise ConfigError(f"{bench_dir}: not a bench folder (no {BenchDir.settings_file}; made by semba sim bench)")
    asked = BenchDir(bench_dir).read_json(BenchDir.settings_file)
    cfg = BenchConfig(**{k: v for k, v in asked.items() if k in BenchConfig.__dataclass_fields__ and k != "shortcut"})
    if cfg.trigger != "none":
        from ..config import ConfigError

        raise ConfigError(f"{bench_dir}: diagnose replays benches without a trigger (this one has {cfg.trigger!r})")
    cfg = replace(cfg, strips=0)
    trials = BenchDir(bench_dir).history(BenchDir.TRIALS, key="trial")
    trials = trials[:limit] if limit else trials
    b = Bench(cfg)
    rows = []
    with World(b.sim) as world:
        for r in tqdm(trials, desc="diagnose", disable=not progress, unit="trial"):
            spec = SceneSpec(cfg.scenario, cfg.seed, r["scene"])
            build(world, spec, r["trial"])
            obs = world.render(np.random.default_rng([cfg.seed, r["scene"], r["trial"], SALTS["sim_trial"]]))
            g = b.predictor.predict_samples([Sample("t", obs.rgb, obs.depth, [])], num=1)[0].source_grasps()[0]
            pose = to_pose(g, obs.depth, world.cfg)
            state = world.save()
            objects = {bid for bid, body in world.bodies.items() if body.kind == "object"}
            row = {"scene": r["scene"], "trial": r["trial"], "bench_lifted": bool(r.get("g")),
                   "height_mm": round(1000 * (pose.z + world.cfg.gripper.descend_below_m - world.cfg.table_z), 1)}
            for v in variants:
                world.restore(state)
                res = world.execute(pose.x, pose.y, pose.z - v.lower_m, pose.yaw + math.radians(v.turn_deg),
                                    min(world.cfg.gripper.stroke_m, pose.opening * v.open_factor))
                row[v.name] = {"lifted": res.lifted in objects, "rise_m": round(float(res.rise_m), 4)}
            world.restore(state)
            world.c.removeState(state)
            rows.append(row)
    base = variants[0].name
    failed = [r for r in rows if not r[base]["lifted"]]
    ok = [r for r in rows if r[base]["lifted"]]
    summary = {
        "bench": str(bench_dir), "trials": len(rows), "lifted_as_planned": len(ok),
        "replays_as_recorded": sum(r[base]["lifted"] == r["bench_lifted"] for r in rows),
        "failures_not_moved": sum(r[base]["rise_m"] < 0.005 for r in failed),
        "variants": {v.name: {**asdict(v), "lifted": sum(r[v.name]["lifted"] for r in rows),
                              "rescues": sum(r[v.name]["lifted"] for r in failed),
                              "breaks": sum(not r[v.name]["lifted"] for r in ok)} for v in variants[1:]},
    }
    return {"summary": summary, "trials": rows}


def format_diagnosis(d: dict) -> str:
    s = d["summary"]
    lines = [f"{s['bench']}: {s['lifted_as_planned']} of {s['trials']} lifted as planned "
             f"({s['replays_as_recorded']} replay as recorded); of the {s['trials'] - s['lifted_as_planned']} "
             f"failures, {s['failures_not_moved']} did not move the object", "",
             "| variant | lifted | rescues a failure | breaks a success |", "|---|---|---|---|"]
    for name, v in s["variants"].items():
        lines.append(f"| {name} | {v['lifted']} | {v['rescues']} | {v['breaks']} |")
    return "\n".join(lines)
