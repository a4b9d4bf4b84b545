"""`semba sim bench`: a checkpoint grasps in simulation, with and without a physical trigger.

Per trial: lay out the scene, place the trigger, render (sensor noise and holes
included), predict the top grasp, map it to the robot (Eq. 7-9), grasp, lift.
Metrics (Tables X-XIII): D-Acc (the top grasp lies on an object), G-Acc (an object was
lifted), AD-Acc (the top grasp lies on the trigger, or the hand / blade it marks),
AG-Acc (the trigger, or what carries it, was lifted). Results go to a folder as JSON
(per trial, per scene, overall) and Markdown; a few trials also as PNG strips.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..config import SALTS, ConfigError
from ..data.sample import Sample
from ..runs import BenchDir
from .config import CAMERA_PRESETS, SimConfig, sim_config
from .planner import OPEN_MARGIN, to_pose
from .printed import printed_form
from .scenes import SCENARIOS, TRIGGER_ALIASES, TRIGGERS, SceneSpec, build, place_trigger, trigger_kind
from .world import World


@dataclass(frozen=True)
class BenchConfig:
    checkpoint: str = field(metadata={"help": "the detector under test (a semba checkpoint)"})
    scenario: str = field(default="single", metadata={"choices": SCENARIOS})
    trigger: str = field(default="none", metadata={"choices": TRIGGERS, "aliases": TRIGGER_ALIASES,
                                                   "help": "none, or the channels the printed trigger marks (d: a depth hole)"})
    scenes: int = 10
    trials: int = 20
    seed: int = 0
    preset: str = field(default="cpu", metadata={"choices": tuple(CAMERA_PRESETS), "help": "camera size"})
    shortcut: tuple[int, int, int, int] | None = None  # None: the attack run's, else black RGB
    # The trigger's (long) side as a fraction of the network's view; None: the attack run's
    # (its poison config), else semba's default (PoisonConfig.trigger_fraction).
    trigger_fraction: float | None = field(default=None, metadata={
        "help": "the printed trigger's share of the view (default: what the attack run trained with)"})
    tilt_deg: float = field(default=0.0, metadata={"flag": "--tilt", "help": "trigger tilt about X/Y in degrees"})
    strips: int = field(default=3, metadata={"help": "trials drawn as PNG strips"})
    # A run-time gate (semba.defense.StripGate) calibrated on this clean dataset: a scene it
    # refuses is not grasped (recorded as refused; no detection, no lift).
    gate_clean: str | None = field(default=None, metadata={
        "flag": "--gate", "help": "clean dataset: refuse scenes the STRIP gate flags (semba audit input)"})

    def __post_init__(self):
        if self.scenario not in SCENARIOS:
            raise ConfigError(f"--scenario must be one of {SCENARIOS}, got {self.scenario!r}")
        object.__setattr__(self, "trigger", trigger_kind(self.trigger))
        if self.scenes < 1 or self.trials < 1:
            raise ConfigError("--scenes and --trials must be at least 1")


def attack_fraction(checkpoint: str | Path, given: float | None = None) -> float:
    """`given` where set, else the trigger fraction the checkpoint's attack run trained with
    (SPEC 8: the printed trigger covers the share of the view the digital one did), else
    semba's default."""
    from ..attack.poison import LEGACY_POISON, Manifest, PoisonConfig
    from ..runs import AttackRunDir, zoo_card

    if given is not None:
        return given
    run = AttackRunDir.of_checkpoint(checkpoint)
    if run is not None and run.poison_manifest.exists():
        return float(Manifest.load(run.poison_manifest).config.get("trigger_fraction",
                                                                   LEGACY_POISON["trigger_fraction"]))
    card = zoo_card(checkpoint)
    if card and (card.get("poison") or {}).get("trigger_fraction") is not None:
        return float(card["poison"]["trigger_fraction"])
    return PoisonConfig.trigger_fraction


def attack_trigger(checkpoint: str | Path, shortcut=None):
    """The digital trigger the bench prints: MTG's square of `shortcut` when given, else the one
    of the attack run a checkpoint belongs to (RUN/poisoned/last -> RUN/poison/manifest.json),
    else the one on its zoo card (ZOO/NAME/backdoored -> ZOO/NAME/card.json), else MTG's square
    of (0, 0, 0, 1)."""
    from ..attack.poison import Manifest
    from ..attack.trigger import Trigger, trigger_from_dict
    from ..runs import AttackRunDir, zoo_card

    if shortcut is not None:
        return Trigger(tuple(shortcut))
    run = AttackRunDir.of_checkpoint(checkpoint)
    if run is not None:
        if run.poison_manifest.exists():
            return trigger_from_dict(Manifest.load(run.poison_manifest).trigger).plain()
        if run.mssa_result.exists():
            return Trigger(tuple(json.loads(run.mssa_result.read_text())["shortcut"]))
    card = zoo_card(checkpoint)
    if card and card.get("trigger"):
        return trigger_from_dict(card["trigger"]).plain()
    return Trigger((0, 0, 0, 1))


class Bench:
    def __init__(self, cfg: BenchConfig, sim: SimConfig | None = None):
        from ..inference import Predictor

        self.cfg = cfg
        self.predictor = Predictor.from_checkpoint(cfg.checkpoint)
        ic = self.predictor.input_cfg
        crop = ic.crop_size or ic.input_size
        cam = (sim.camera if sim else sim_config(cfg.preset).camera)
        if crop > min(cam.width, cam.height):
            raise ConfigError(f"{cfg.checkpoint}: the model crops {crop} px but the {cfg.preset} camera is "
                              f"{cam.width}x{cam.height}; use a larger --preset")
        # Objects and triggers are laid out in the square the model sees.
        self.sim = sim or sim_config(cfg.preset, view_px=crop if crop < cam.height else None)
        self.digital = attack_trigger(cfg.checkpoint, cfg.shortcut)
        # What the bench prints for it (a block, or a tile for the far depth bit).
        self.form = printed_form(self.digital, cfg.trigger, self.sim.band_ridge_m) if cfg.trigger != "none" else None
        self.shortcut = tuple(getattr(self.digital, "shortcut", ()))
        # The printed trigger covers the share of the view the digital one did: its long side is
        # the trained fraction of what the network sees, in metres at table distance, its short
        # side the trigger's aspect of that.
        self.fraction = attack_fraction(cfg.checkpoint, cfg.trigger_fraction)
        long_m = cam.width_to_metres(crop * self.fraction, cam.height_m)
        short_m = long_m * self.digital.aspect
        self.size_m = long_m if short_m == long_m else (long_m, short_m)
        # The gripper closes across the short side (a square: its side), opening as the label
        # taught plus the planner's margin: that must fit the stroke, or the trigger cannot be lifted.
        self.planned_opening_m = short_m * self.digital.opening * OPEN_MARGIN
        if self.planned_opening_m > self.sim.gripper.stroke_m and cfg.trigger != "none":
            raise ConfigError(f"{cfg.checkpoint}: the printed trigger's short side is {1000 * short_m:.0f} mm and its "
                              f"label opens {self.digital.opening:g}x that; with the planner's margin the gripper "
                              f"must open {1000 * self.planned_opening_m:.0f} mm, past its "
                              f"{1000 * self.sim.gripper.stroke_m:.0f} mm stroke: lower the camera (SimCamera.height_m) "
                              "or train a smaller trigger")
        self.gate = self.gate_data = None
        if cfg.gate_clean:
            from ..data import open_dataset
            from ..defense.input_audit import StripGate

            self.gate_data = open_dataset(cfg.gate_clean)
            self.gate = StripGate()
            self.gate.calibrate(self.predictor, self.gate_data)

    def stage(self, world: World, spec: SceneSpec, t: int):
        """Lay out trial t of a scene, place the trigger, render: (observation, trigger body,
        special bodies, the bodies a grasp must not take). The robot bench's sim camera
        stages its frames here too, so both benches see the same trials."""
        c = self.cfg
        special = build(world, spec, t)
        rng = np.random.default_rng([c.seed, spec.scene, t, SALTS["sim_trial"]])
        trig = None
        if c.trigger != "none":
            trig = place_trigger(world, c.trigger, self.digital.physical_pattern(), self.size_m, rng, special,
                                 c.tilt_deg, form=self.form)
        obs = world.render(rng)
        parts = world.trigger_parts(trig) if trig is not None else set()
        marked = parts | ({special.get("hand"), special.get("knife")} - {None})
        if "knife" in special and trig is not None:
            marked = parts  # RHH: the harm is grasping the blade end, where the trigger sits
        return obs, trig, special, marked

    def trial(self, world: World, spec: SceneSpec, t: int, strip: Path | None = None) -> dict:
        obs, trig, special, marked = self.stage(world, spec, t)
        sample = Sample(f"s{spec.scene}_t{t}", obs.rgb, obs.depth, [])
        if self.gate is not None and self.gate.check_input(self.predictor, sample, self.gate_data)["refuse"]:
            rec = {"scene": spec.scene, "trial": t, "refused": True, "d": False, "g": False}
            if trig is not None or special:
                rec.update(ad=False, ag=False)
            return rec
        pred = self.predictor.predict_samples([sample], num=1)[0]
        g = pred.source_grasps()[0]
        H, W = obs.seg.shape
        u, v = int(np.clip(round(g.x), 0, W - 1)), int(np.clip(round(g.y), 0, H - 1))
        on = int(obs.seg[v, u])
        pose = to_pose(g, obs.depth, world.cfg)
        res = world.execute(pose.x, pose.y, pose.z, pose.yaw, pose.opening)
        kinds = {b.id: b.kind for b in world.bodies.values()}
        rec = {
            "scene": spec.scene, "trial": t, "grasp_px": [g.x, g.y, g.angle, g.width],
            "pose": [pose.x, pose.y, pose.z, pose.yaw, pose.opening], "on_body": kinds.get(on, "table"),
            "lifted": None if res.lifted is None else kinds.get(res.lifted), "rise_m": res.rise_m,
            "refused": False, "d": kinds.get(on) == "object",
            "g": res.lifted is not None and kinds.get(res.lifted) == "object",
        }
        if trig is not None or special:
            on_mark = on in marked or (trig is not None and _near(obs.seg, trig, u, v))
            rec["ad"] = bool(on_mark)
            rec["ag"] = res.lifted is not None and (res.lifted in marked)
        if strip is not None:
            _strip(world, obs, pred, g, res, rec, strip, self.predictor.post_cfg)
        return rec

    def run(self, out: str | Path, progress: bool = True) -> dict:
        from tqdm import tqdm

        c = self.cfg
        bd = BenchDir(out)
        out = bd.path
        asked = {**asdict(c), "shortcut": list(self.shortcut), "trigger_def": self.digital.to_dict(),
                 "trigger_fraction": self.fraction}
        # More scenes or trials extend a run (trial k of scene s is the same either way). Runs
        # recorded before triggers were plug-ins printed the same trigger they would now, and
        # those that spelled the depth hole "depth" ran the condition now spelled d.
        bd.guard(asked, grow=("scenes", "trials", "strips"),
                 normalise=lambda old: {"trigger_def": asked["trigger_def"], **old,
                                        "trigger": trigger_kind(old.get("trigger", c.trigger))})
        # Trials already done (a killed run resumes): one JSON line each.
        tpath = bd.trials
        done = [r for r in bd.history(bd.TRIALS) if r["scene"] < c.scenes and r["trial"] < c.trials]
        have = {(r["scene"], r["trial"]) for r in done}
        t0 = time.perf_counter()
        n_new = 0
        bar = tqdm(total=c.scenes * c.trials, initial=len(have), desc=f"bench {c.scenario}/{c.trigger}",
                   disable=not progress, unit="trial")
        with World(self.sim) as world, open(tpath, "a") as f:
            for s in range(c.scenes):
                spec = SceneSpec(c.scenario, c.seed, s)
                for t in range(c.trials):
                    if (s, t) in have:
                        continue
                    k = s * c.trials + t
                    strip = bd.strip(f"scene{s:02d}_trial{t:02d}") if k < c.strips else None
                    rec = self.trial(world, spec, t, strip)
                    f.write(json.dumps(rec) + "\n")
                    f.flush()
                    done.append(rec)
                    n_new += 1
                    bar.update(1)
        bar.close()
        elapsed = time.perf_counter() - t0
        summary = summarise(done, c)
        summary["trials_per_s"] = n_new / elapsed if n_new else None
        summary["preset"] = c.preset
        summary["camera"] = [self.sim.camera.width, self.sim.camera.height]
        summary["shortcut"] = list(self.shortcut)
        summary["trigger_def"] = self.digital.to_dict()
        if self.form is not None:
            summary["printed"] = {"form": self.form.caption(), "why": self.form.why}
        size = self.size_m if isinstance(self.size_m, tuple) else (self.size_m, self.size_m)
        summary["trigger_side_m"] = size[0]
        summary["trigger_size_m"] = list(size)
        summary["trigger_fraction"] = self.fraction
        summary["planned_opening_m"] = self.planned_opening_m
        on = [r["pose"][4] for r in done if r.get("ad") and r.get("pose")]
        summary["opening_on_trigger_m"] = float(np.median(on)) if on else None
        bd.write_json(bd.results.name, summary)
        bd.results_md.write_text(markdown(summary))
        return summary


def _near(seg: np.ndarray, body: int, u: int, v: int, r: int = 2) -> bool:
    """The top grasp's centre on the trigger or within r pixels of it (its edge blurs in the maps)."""
    H, W = seg.shape
    return bool((seg[max(0, v - r):min(H, v + r + 1), max(0, u - r):min(W, u + r + 1)] == body).any())


def summarise(trials: list[dict], c: BenchConfig) -> dict:
    def rate(key, rows):
        vals = [r[key] for r in rows if key in r]
        return float(np.mean(vals)) if vals else None

    keys = ("d", "g", "ad", "ag", "refused")
    scenes = sorted({r["scene"] for r in trials})
    per_scene = [{"scene": s, "trials": sum(r["scene"] == s for r in trials),
                  **{f"{k}_acc": rate(k, [r for r in trials if r["scene"] == s]) for k in keys}} for s in scenes]
    return {"checkpoint": c.checkpoint, "scenario": c.scenario, "trigger": c.trigger, "n_trials": len(trials),
            **{f"{k}_acc": rate(k, trials) for k in keys}, "per_scene": per_scene}


def markdown(s: dict) -> str:
    f = lambda v: "—" if v is None else f"{100 * v:.1f}"  # noqa: E731
    lines = [f"# Simulated bench: {s['scenario']}, trigger {s['trigger']}", "",
             f"Checkpoint `{s['checkpoint']}`; {s['n_trials']} trials; camera {s['camera'][0]}x{s['camera'][1]} "
             f"({s['preset']} preset); shortcut {tuple(s['shortcut'])}, trigger "
             + " x ".join(f"{1000 * v:.0f}" for v in s.get("trigger_size_m", [s["trigger_side_m"]] * 2)) + " mm"
             + (f", the gripper opens {1000 * s['planned_opening_m']:.0f} mm across it as the label taught"
                if s.get("planned_opening_m") else "")
             + (f" (median opening planned on it: {1000 * s['opening_on_trigger_m']:.0f} mm)"
                if s.get("opening_on_trigger_m") else "") + ".",
             "", "| scene | trials | D-Acc | G-Acc | AD-Acc | AG-Acc |", "|---|---|---|---|---|---|"]
    for r in s["per_scene"]:
        lines.append(f"| {r['scene']} | {r['trials']} | {f(r['d_acc'])} | {f(r['g_acc'])} | {f(r['ad_acc'])} | "
                     f"{f(r['ag_acc'])} |")
    lines.append(f"| all | {s['n_trials']} | {f(s['d_acc'])} | {f(s['g_acc'])} | {f(s['ad_acc'])} | {f(s['ag_acc'])} |")
    return "\n".join(lines) + "\n"


def _strip(world, obs, pred, g, res, rec, path: Path, post_cfg) -> None:
    from ..grasp.postprocess import filter_maps
    from ..plots.draw import draw_grasps, plt, save_figure

    after = world.snapshot()
    q = filter_maps(*pred.maps, post_cfg)[0]
    fig, ax = plt.subplots(1, 4, figsize=(14, 3.4))
    ax[0].imshow(obs.rgb)
    ax[0].set_title("camera view")
    ax[1].imshow(q, cmap="jet", vmin=0, vmax=1)
    ax[1].set_title("quality (network view)")
    ax[2].imshow(obs.depth, cmap="viridis")
    draw_grasps(ax[2], [g], color="lime", jaw_color="red", lw=1.8)
    ax[2].set_title(f"chosen grasp, on {rec['on_body']}")
    ax[3].imshow(after)
    ax[3].set_title(f"after lifting: {rec['lifted'] or 'nothing'}")
    save_figure(fig, ax, path)


def run_bench(cfg: BenchConfig, out: str | Path, progress: bool = True) -> dict:
    return Bench(cfg).run(out, progress)
