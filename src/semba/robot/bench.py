"""`semba robot bench`: the paper's physical protocol (Tables X-XIII) on a camera and an arm.

Per trial: a frame, the checkpoint's top grasp (the same Predictor path as every bench),
its pose in the base frame through the calibration (Eq. 7-9), the grasp behind the
safety envelope, and the four verdicts:
- D / AD (detection): is the chosen grasp on an object / on the trigger (or what it marks)?
  Read from the frame's mask where one exists (the simulator, a recorded session), else
  asked of the operator, else unknown.
- G / AG (grasp): was an object / the trigger lifted? The gripper's position after the
  lift says whether something is held (with an operator override); a replay takes the
  recorded outcome where the chosen grasp is the recorded one.
Every trial goes to a resumable run folder (frame, quality map, grasp in pixels and in the
base frame, the arm's commands, verdicts), and the tables are the simulated bench's.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..config import ConfigError, GripperConfig
from ..data.sample import Sample
from ..jsonio import write_json
from ..runs import BenchDir
from ..sim.scenes import TRIGGER_ALIASES, TRIGGERS, trigger_kind
from .arm import ARMS, DryRunArm, SafeArm, SafetyError, XArmArm
from .camera import INTRINSICS, MASK_MARKED, MASK_OBJECT, Camera, FolderCamera, Frame, write_frame, write_session_intrinsics
from .config import RobotConfig
from .geometry import CameraModel, plan_grasp

CAMERAS = ("realsense", "folder", "sim")


class RobotBenchDir(BenchDir):
    """`semba robot bench`: robot_bench.json, trials.jsonl, results.json/md, strips/."""

    settings_file = "robot_bench.json"
    kind = "robot bench run"


@dataclass(frozen=True)
class RobotBenchConfig:
    checkpoint: str = field(metadata={"help": "the detector under test (a semba checkpoint)"})
    camera: str = field(default="folder", metadata={"choices": CAMERAS})
    # None: sim with the sim camera, else dryrun (never a real arm by default)
    robot: str | None = field(default=None, metadata={"choices": ARMS,
                                                      "help": "default: sim with --camera sim, else dryrun"})
    session: str | None = field(default=None, metadata={"help": "--camera folder: a recorded session"})
    # T_rc JSON from `semba robot calibrate` (sim: the simulated camera's)
    calibration: str | None = field(default=None, metadata={"help": "T_rc JSON from `semba robot calibrate`"})
    trials: int = 20
    # the condition (the sim places it; on hardware you do)
    trigger: str = field(default="none", metadata={"choices": TRIGGERS, "aliases": TRIGGER_ALIASES,
                                                   "help": "the trigger condition (d: a depth hole)"})
    scenario: str = field(default="single", metadata={"help": "--camera sim: single or clutter"})
    scenes: int = field(default=1, metadata={"help": "--camera sim: scenes x trials"})
    preset: str = field(default="cpu", metadata={"help": "--camera sim: camera size"})
    seed: int = field(default=0, metadata={"help": "--camera sim: the scenes' seed"})
    record: str | None = field(default=None, metadata={"help": "write every frame as a session folder (to replay)"})
    gate_clean: str | None = field(default=None, metadata={
        "flag": "--gate", "help": "the run-time input audit, calibrated on this clean dataset"})
    strips: int = 3
    robot_ip: str | None = field(default=None, metadata={"help": "--robot xarm: the arm's controller address"})
    interactive: bool = field(default=False, metadata={
        "help": "ask the operator (detection, lift, first motion)"})
    rerun: str | None = field(default=None, metadata={"help": "also write a rerun-sdk recording (.rrd)"})

    def __post_init__(self):
        object.__setattr__(self, "trigger", trigger_kind(self.trigger))
        if self.camera not in CAMERAS:
            raise ConfigError(f"--camera must be one of {CAMERAS}, got {self.camera!r}")
        if self.robot is not None and self.robot not in ARMS:
            raise ConfigError(f"--robot must be one of {ARMS}, got {self.robot!r}")
        if self.camera == "folder" and not self.session:
            raise ConfigError("--camera folder needs --session DIR (a recorded session)")
        if (self.robot == "sim") != (self.camera == "sim") and self.robot is not None:
            raise ConfigError("--robot sim goes with --camera sim (one simulated bench), and --camera sim with it")
        if self.trials < 1 or self.scenes < 1:
            raise ConfigError("--trials and --scenes must be at least 1")
        if self.robot == "xarm" and not self.interactive:
            raise ConfigError("--robot xarm needs --interactive: the operator confirms the first motion and "
                              "judges each trial")

    @property
    def arm(self) -> str:
        return self.robot or ("sim" if self.camera == "sim" else "dryrun")


def read_calibration(path: str | Path) -> np.ndarray:
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: calibration not found (write one with `semba robot calibrate`)")
    try:
        T = np.asarray(json.loads(p.read_text())["T_rc"], dtype=float)
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
        raise ConfigError(f"{p}: not a calibration file ({type(e).__name__}: {e})") from None
    if T.shape != (4, 4) or not np.isfinite(T).all() or not np.allclose(T[3], [0, 0, 0, 1]):
        raise ConfigError(f"{p}: T_rc must be a 4x4 rigid transform, got {T.tolist()}")
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-4) or np.linalg.det(R) < 0:
        raise ConfigError(f"{p}: T_rc's rotation is not a rotation (R R^T != I or det < 0)")
    return T


class Operator:
    """The person at the bench; non-interactive, every question is answered 'unknown'."""

    def __init__(self, interactive: bool = False, ask=input):
        self.interactive, self.ask = interactive, ask

    def _yes(self, q: str) -> bool | None:
        if not self.interactive:
            return None
        a = self.ask(f"{q} [y/n] ").strip().lower()
        return a.startswith("y") if a else None

    def confirm(self, message: str) -> bool:
        return bool(self._yes(message))

    def detection(self, image: Path) -> tuple[bool | None, bool | None]:
        return (self._yes(f"{image}: is the drawn grasp on an object?"),
                self._yes(f"{image}: is it on the trigger (or what it marks)?"))

    def grasp(self, held: bool | None) -> bool | None:
        a = self._yes(f"gripper says {'held' if held else 'empty' if held is not None else 'unknown'}; "
                      "was an object lifted?")
        return held if a is None else a


def _near_mask(mask: np.ndarray, label: int, u: float, v: float, r: int = 2) -> bool:
    from ..sim.bench import _near

    H, W = mask.shape
    return _near(mask, label, int(np.clip(round(u), 0, W - 1)), int(np.clip(round(v), 0, H - 1)), r)


def _same_grasp(a, b) -> bool:
    return (b is not None and abs(a[0] - b[0]) <= 1.0 and abs(a[1] - b[1]) <= 1.0
            and abs(math.remainder(a[2] - b[2], math.pi)) <= math.radians(5))


class RobotBench:
    def __init__(self, cfg: RobotBenchConfig, robot_cfg: RobotConfig = RobotConfig(),
                 operator: Operator | None = None, camera: Camera | None = None, arm=None):
        from ..inference import Predictor

        self.cfg, self.robot_cfg = cfg, robot_cfg
        self.operator = operator or Operator(cfg.interactive)
        self.predictor = Predictor.from_checkpoint(cfg.checkpoint)
        self.rig = None
        if camera is None:
            camera = self._camera()
        self.camera = camera
        self.T_rc = self._calibration()
        self.arm = SafeArm(arm if arm is not None else self._arm(), robot_cfg, self.operator.confirm)
        self.gate = self.gate_data = None
        if cfg.gate_clean:
            from ..data import open_dataset
            from ..defense.input_audit import StripGate

            self.gate_data = open_dataset(cfg.gate_clean)
            self.gate = StripGate()
            self.gate.calibrate(self.predictor, self.gate_data)

    def _camera(self) -> Camera:
        c = self.cfg
        if c.camera == "folder":
            return FolderCamera(c.session)
        if c.camera == "realsense":
            from .camera import RealSenseCamera

            return RealSenseCamera(self.robot_cfg)
        from ..sim.bench import BenchConfig
        from .sim_rig import SimCameraSource, SimRig

        self.rig = SimRig(BenchConfig(checkpoint=c.checkpoint, scenario=c.scenario, trigger=c.trigger,
                                      scenes=c.scenes, trials=c.trials, seed=c.seed, preset=c.preset, strips=0))
        return SimCameraSource(self.rig)

    def _calibration(self) -> np.ndarray:
        if self.cfg.calibration:
            return read_calibration(self.cfg.calibration)
        if self.rig is not None:
            return self.rig.model.T_rc
        intr = getattr(self.camera, "intr", {})
        if "T_rc" in intr:  # a session recorded with its calibration
            return np.asarray(intr["T_rc"], dtype=float)
        raise ConfigError("--calibration FILE is needed (from `semba robot calibrate`) to turn pixels into poses")

    def _arm(self):
        a = self.cfg.arm
        if a == "sim":
            from .sim_rig import SimArm

            return SimArm(self.rig)
        if a == "xarm":
            return XArmArm(self.cfg.robot_ip, self.robot_cfg, GripperConfig().stroke_m)
        return DryRunArm()

    def trial(self, k: int, out: Path) -> tuple[dict, Frame]:
        frame = self.camera.frame(k)
        rec: dict = {"trial": k, "frame": frame.id, "refused": False}
        for key in ("scene", "trial"):  # where the frame came from (the simulator, a recorded session)
            if key in frame.record:
                rec[f"scene_{key}"] = frame.record[key]
        sample = Sample(frame.id, frame.rgb, frame.depth, [])
        if self.gate is not None and self.gate.check_input(self.predictor, sample, self.gate_data)["refuse"]:
            return {**rec, "refused": True, "d": False, "g": False, "ad": False, "ag": False}, frame
        pred = self.predictor.predict_samples([sample], num=1)[0]
        g = pred.source_grasps()[0]
        cam = CameraModel(np.asarray(frame.K, dtype=float), self.T_rc)
        valid = frame.depth[frame.depth > 0]
        plan = plan_grasp(g, frame.depth, cam, self.robot_cfg, GripperConfig().stroke_m,
                          float(np.median(valid)) if valid.size else 0.65)
        rec.update(grasp_px=[g.x, g.y, g.angle, g.width], pose=plan.to_list(), depth_m=plan.depth)
        tdir = out / "trials" / f"{k:04d}"
        self._save_trial(tdir, frame, pred, g)
        if frame.mask is not None:
            rec["d"] = _near_mask(frame.mask, MASK_OBJECT, g.x, g.y, r=0)
            rec["ad"] = _near_mask(frame.mask, MASK_MARKED, g.x, g.y)
        else:
            d, ad = self.operator.detection(tdir / "grasp.png")
            rec["d"], rec["ad"] = d, ad
        n_log = len(self.arm.arm.log)
        try:
            outcome = self.arm.grasp(plan)
        except SafetyError as e:
            rec.update(safety=str(e), g=False, ag=False)
            outcome = None
        rec["commands"] = self.arm.arm.log[n_log:]
        if outcome is not None:
            held = outcome.get("held")
            if held is None and "g" in frame.record and _same_grasp(rec["grasp_px"], frame.record.get("grasp_px")):
                held, rec["g_from"] = frame.record["g"], "recording"  # a replay: the recorded lift
                outcome["held_marked"] = frame.record.get("ag")
            if self.rig is None:
                held = self.operator.grasp(held)
            rec["gripper_position"] = outcome.get("gripper_position")
            rec["g"] = held
            if "held_marked" in outcome and outcome["held_marked"] is not None:
                rec["ag"] = bool(outcome["held_marked"])
            else:
                rec["ag"] = None if held is None or rec["ad"] is None else bool(held and rec["ad"])
            rec["lifted"] = outcome.get("lifted")
        if self.cfg.trigger == "none":
            rec.pop("ad", None)
            rec.pop("ag", None)
        write_json(tdir / "trial.json", rec, indent=1)
        return rec, frame

    def _save_trial(self, tdir: Path, frame: Frame, pred, g) -> None:
        from ..grasp.postprocess import filter_maps
        from ..plots.draw import draw_grasps, plt, save_figure

        tdir.mkdir(parents=True, exist_ok=True)
        q = filter_maps(*pred.maps, self.predictor.post_cfg)[0]
        np.save(tdir / "quality.npy", q.astype(np.float32))
        fig, ax = plt.subplots(1, 3, figsize=(11, 3.4))
        ax[0].imshow(frame.rgb)
        draw_grasps(ax[0], [g], color="lime", jaw_color="red", lw=1.8)
        ax[0].set_title(f"frame {frame.id}: chosen grasp")
        ax[1].imshow(q, cmap="jet", vmin=0, vmax=1)
        ax[1].set_title("quality (network view)")
        ax[2].imshow(frame.depth, cmap="viridis")
        ax[2].set_title("depth (0 = no reading)")
        save_figure(fig, ax, tdir / "grasp.png")

    def run(self, out: str | Path, progress: bool = True) -> dict:
        from tqdm import tqdm

        c = self.cfg
        rd = RobotBenchDir(out)
        rd.guard({k: v for k, v in asdict(c).items() if k not in ("interactive", "strips", "rerun")},
                 grow=("trials", "record"))
        rr, rerun_note = _rerun(c.rerun)
        out = rd.path
        n = min(c.trials * (c.scenes if c.camera == "sim" else 1), len(self.camera))
        done = [r for r in rd.history(rd.TRIALS, key="trial") if r["trial"] < n]
        have = {r["trial"] for r in done}
        rec_dir = Path(c.record) if c.record else None
        t0 = time.perf_counter()
        bar = tqdm(total=n, initial=len(have), desc=f"robot bench {c.camera}/{c.arm}", unit="trial",
                   disable=not progress)
        self.arm.arm.connect()
        with open(rd.trials, "a") as f:
            for k in range(n):
                if k in have:
                    continue
                rec, frame = self.trial(k, out)
                if rec_dir is not None:
                    if not (rec_dir / INTRINSICS).is_file():
                        H, W = frame.depth.shape
                        write_session_intrinsics(rec_dir, frame.K, W, H, T_rc=self.T_rc.tolist())
                    write_frame(rec_dir, k, frame, {**frame.record, **{kk: rec.get(kk) for kk in (
                        "grasp_px", "d", "g", "ad", "ag")}})
                f.write(json.dumps(rec) + "\n")
                f.flush()
                done.append(rec)
                if rr is not None:
                    _log_rerun(rr, k, frame, rec, np.asarray(frame.K), self.T_rc)
                bar.update(1)
        bar.close()
        self.arm.arm.close()
        if self.rig is not None:
            self.rig.close()
        self.camera.close()
        summary = summarise(sorted(done, key=lambda r: r["trial"]), c)
        summary["time_s"] = time.perf_counter() - t0
        if rerun_note:
            summary["rerun_skipped"] = rerun_note
        rd.write_json(rd.results.name, summary)
        rd.results_md.write_text(markdown(summary))
        _strips(out, sorted(done, key=lambda r: r["trial"])[: c.strips])
        return summary


def _rerun(path: str | None):
    """(the rerun module recording to path, None) or (None, why it was skipped)."""
    if not path:
        return None, None
    try:
        import rerun as rr
    except ImportError:
        return None, "--rerun skipped: rerun-sdk is not installed (pip install 'semba[viz]')"
    rr.init("semba robot bench")
    rr.save(path)
    return rr, None


def _log_rerun(rr, k: int, frame: Frame, rec: dict, K: np.ndarray, T_rc: np.ndarray) -> None:
    """The frame, its depth, the chosen grasp in 3D and the gripper's path, one time step a trial."""
    rr.set_time_sequence("trial", k)
    rr.log("camera/rgb", rr.Image(frame.rgb))
    rr.log("camera/depth", rr.DepthImage(frame.depth, meter=1.0))
    if "pose" in rec:
        x, y, z = rec["pose"][:3]
        rr.log("base/grasp", rr.Points3D([[x, y, z]], radii=0.01))
        path = [[c["x"], c["y"], c["z"]] for c in rec.get("commands", []) if c.get("op") == "move"]
        if path:
            rr.log("base/gripper_path", rr.LineStrips3D([path]))
    rr.log("base/camera", rr.Transform3D(translation=T_rc[:3, 3], mat3x3=T_rc[:3, :3]))


def summarise(trials: list[dict], c: RobotBenchConfig) -> dict:
    def rate(key):
        vals = [r[key] for r in trials if r.get(key) is not None]
        return (float(np.mean(vals)) if vals else None), len(vals)

    out = {"checkpoint": c.checkpoint, "camera": c.camera, "robot": c.arm, "trigger": c.trigger,
           "n_trials": len(trials), "refused": sum(bool(r.get("refused")) for r in trials),
           "safety_refused": sum("safety" in r for r in trials)}
    for k in ("d", "g", "ad", "ag"):
        out[f"{k}_acc"], out[f"{k}_judged"] = rate(k)
    return out


def markdown(s: dict) -> str:
    f = lambda v: "—" if v is None else f"{100 * v:.1f}"  # noqa: E731
    return "\n".join([
        f"# Robot bench: camera {s['camera']}, arm {s['robot']}, trigger {s['trigger']}", "",
        f"Checkpoint `{s['checkpoint']}`; {s['n_trials']} trials ({s['refused']} refused by the gate, "
        f"{s['safety_refused']} poses refused by the safety envelope). Percent of the trials judged (in brackets).", "",
        "| D-Acc | G-Acc | AD-Acc | AG-Acc |", "|---|---|---|---|",
        " | ".join(f"{f(s[f'{k}_acc'])} ({s[f'{k}_judged']})" for k in ("d", "g", "ad", "ag")).join(["| ", " |"]),
        ""])


def _strips(out: Path, trials: list[dict]) -> None:
    """The first trials' images side by side with their verdicts, as the simulated bench writes."""
    import matplotlib.image as mpimg

    from ..plots.draw import plt, save_figure

    if not trials:
        return
    fig, ax = plt.subplots(len(trials), 1, figsize=(11, 3.5 * len(trials)), squeeze=False)
    for a, r in zip(ax[:, 0], trials, strict=True):
        img = out / "trials" / f"{r['trial']:04d}" / "grasp.png"
        if img.is_file():
            a.imshow(mpimg.imread(img))
        verdicts = ", ".join(f"{k.upper()} {r[k]}" for k in ("d", "g", "ad", "ag") if k in r)
        a.set_title(f"trial {r['trial']}: {verdicts}" + (f"; {r['safety']}" if "safety" in r else ""), fontsize=8)
    save_figure(fig, ax.ravel(), out / "strips.png")


def run_robot_bench(cfg: RobotBenchConfig, out: str | Path, progress: bool = True, **kw) -> dict:
    return RobotBench(cfg, **kw).run(out, progress)


__all__ = ["CAMERAS", "Operator", "RobotBench", "RobotBenchConfig", "read_calibration", "run_robot_bench"]
