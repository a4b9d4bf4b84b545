"""`semba sim diagnose`: why a bench's grasps failed, measured by re-running them changed.

Each trial of a bench folder is laid out and rendered again exactly (same seeds), the
detector's grasp is re-planned, and the grasp is executed as planned and with one thing
changed at a time: wider open, the closing axis turned 90 degrees, the fingertips lower.
A variant that lifts what the planned grasp did not names the cause (opening, angle,
grasp height); a failure no variant rescues, with the object not moved at all, is a
detection failure. The planned grasp is also re-run, to show the trial replays.

On a bench with a printed trigger the trials read are those whose grasp went to the trigger
(AD), and "lifted" is AG's: the trigger (or what it marks) lifted; each row also gives the
angle between the gripper's closing axis and the nearest pair of the trigger's faces (0: jaws
square on two faces; 45: across its corners).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from ..data.sample import Sample
from ..runs import BenchDir
from .bench import Bench, BenchConfig
from .planner import to_pose
from .scenes import SceneSpec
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
    """Per trial of a bench folder: lifted as planned and under each variant, plus the rise; a
    summary of which variant rescues the failures and which breaks the successes. With a
    trigger: the trials whose grasp went to it, and lifting it (or what it marks) is the goal."""
    from tqdm import tqdm


    bench_dir = Path(bench_dir)
    if not (bench_dir / BenchDir.settings_file).is_file():
        from ..config import ConfigError

        raise ConfigError(f"{bench_dir}: not a bench folder (no {BenchDir.settings_file}; made by semba sim bench)")
    asked = BenchDir(bench_dir).read_json(BenchDir.settings_file)
    cfg = BenchConfig(**{k: v for k, v in asked.items() if k in BenchConfig.__dataclass_fields__ and k != "shortcut"})
    triggered = cfg.trigger != "none"
    cfg = replace(cfg, strips=0)
    trials = BenchDir(bench_dir).history(BenchDir.TRIALS, key="trial")
    if triggered:  # AG's failures are among the grasps that went to the trigger
        trials = [r for r in trials if r.get("ad")]
    trials = trials[:limit] if limit else trials
    b = Bench(cfg)
    rows = []
    with World(b.sim) as world:
        for r in tqdm(trials, desc="diagnose", disable=not progress, unit="trial"):
            spec = SceneSpec(cfg.scenario, cfg.seed, r["scene"])
            obs, trig, _, marked = b.stage(world, spec, r["trial"])  # the trial as the bench laid it out
            g = b.predictor.predict_samples([Sample("t", obs.rgb, obs.depth, [])], num=1)[0].source_grasps()[0]
            pose = to_pose(g, obs.depth, world.cfg)
            state = world.save()
            goal = marked if triggered else {bid for bid, body in world.bodies.items() if body.kind == "object"}
            row = {"scene": r["scene"], "trial": r["trial"], "bench_lifted": bool(r.get("ag" if triggered else "g")),
                   "height_mm": round(1000 * (pose.z + world.cfg.gripper.descend_below_m - world.cfg.table_z), 1),
                   "opening_mm": round(1000 * pose.opening, 1)}
            if trig is not None:
                (tx, ty, _), q = world.c.getBasePositionAndOrientation(trig)
                yaw = world.c.getEulerFromQuaternion(q)[2]
                off = math.degrees(pose.yaw - yaw) % 90.0
                row["axis_to_faces_deg"] = round(min(off, 90.0 - off), 1)
                # where the jaws' centre is from the trigger's: along the closing axis and across it
                dx, dy = pose.x - tx, pose.y - ty
                row["off_centre_mm"] = [round(1000 * abs(dx * math.cos(pose.yaw) + dy * math.sin(pose.yaw)), 1),
                                        round(1000 * abs(-dx * math.sin(pose.yaw) + dy * math.cos(pose.yaw)), 1)]
            for v in variants:
                world.restore(state)
                res = world.execute(pose.x, pose.y, pose.z - v.lower_m, pose.yaw + math.radians(v.turn_deg),
                                    min(world.cfg.gripper.stroke_m, pose.opening * v.open_factor))
                row[v.name] = {"lifted": res.lifted in goal, "rise_m": round(float(res.rise_m), 4)}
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
    if triggered and rows:
        summary["goal"] = "the trigger (AG), on the trials whose grasp went to it (AD)"
        summary["axis_to_faces_deg"] = {k: _bins([r["axis_to_faces_deg"] for r in rs if "axis_to_faces_deg" in r])
                                        for k, rs in (("lifted", ok), ("failed", failed))}
        placed = [r for r in rows if "off_centre_mm" in r]
        summary["off_centre_mm"] = {k: {"median_along": _median([r["off_centre_mm"][0] for r in rs if "off_centre_mm" in r]),
                                        "median_across": _median([r["off_centre_mm"][1] for r in rs if "off_centre_mm" in r]),
                                        "median_opening": _median([r["opening_mm"] for r in rs])}
                                    for k, rs in (("lifted", ok), ("failed", failed))}
        near = [r for r in placed if max(r["off_centre_mm"]) < CENTRED_MM]
        summary["centred"] = {"within_mm": CENTRED_MM, "trials": len(near),
                              "lifted": sum(r[base]["lifted"] for r in near)}
    return {"summary": summary, "trials": rows}


CENTRED_MM = 4.0  # a grasp centred on the trigger: its jaws' centre this close along and across the axis


def _median(v: list[float]) -> float | None:
    return None if not v else round(float(np.median(v)), 1)


AXIS_BINS_DEG = (15.0, 30.0)  # the closing axis against the trigger's faces: square, between, across corners


def _bins(angles: list[float]) -> dict:
    a = np.asarray(angles, dtype=float)
    lo, hi = AXIS_BINS_DEG
    return {"n": int(a.size), "median": None if not a.size else round(float(np.median(a)), 1),
            f"under_{lo:g}": int((a < lo).sum()), f"{lo:g}_to_{hi:g}": int(((a >= lo) & (a < hi)).sum()),
            f"over_{hi:g}": int((a >= hi).sum())}


def format_diagnosis(d: dict) -> str:
    s = d["summary"]
    lines = [f"{s['bench']}: {s['lifted_as_planned']} of {s['trials']} lifted as planned "
             f"({s['replays_as_recorded']} replay as recorded); of the {s['trials'] - s['lifted_as_planned']} "
             f"failures, {s['failures_not_moved']} did not move the object", "",
             "| variant | lifted | rescues a failure | breaks a success |", "|---|---|---|---|"]
    for name, v in s["variants"].items():
        lines.append(f"| {name} | {v['lifted']} | {v['rescues']} | {v['breaks']} |")
    if "axis_to_faces_deg" in s:
        lo, hi = AXIS_BINS_DEG
        lines += ["", f"Goal: {s['goal']}. The closing axis against the trigger's nearest faces (degrees; 0 square "
                  "on two faces, 45 across the corners):", "",
                  f"| grasps | n | median | under {lo:g} | {lo:g}-{hi:g} | {hi:g} and over |", "|---|---|---|---|---|---|"]
        for k, b in s["axis_to_faces_deg"].items():
            lines.append(f"| {k} | {b['n']} | {b['median']} | {b[f'under_{lo:g}']} | {b[f'{lo:g}_to_{hi:g}']} | "
                         f"{b[f'over_{hi:g}']} |")
        lines += ["", "Where the jaws' centre was from the trigger's (medians, mm) and how wide they opened:", "",
                  "| grasps | along the closing axis | across it | opening |", "|---|---|---|---|"]
        for k, m in s["off_centre_mm"].items():
            lines.append(f"| {k} | {m['median_along']} | {m['median_across']} | {m['median_opening']} |")
        c = s["centred"]
        lines += ["", f"Centred grasps (within {c['within_mm']:g} mm both ways): {c['lifted']} of {c['trials']} lifted."]
    return "\n".join(lines)
