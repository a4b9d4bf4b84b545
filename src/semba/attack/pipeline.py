"""The whole attack as one resumable run (`semba attack --config CFG.yaml`).

A list of named stages over one run folder (`semba.runs.AttackRunDir`):

    dataset -> split (train / validation / test) -> mssa -> clean (O-Acc; also the default
    agent) -> poison (D') -> test_trigger -> poisoned -> results

Per-epoch accuracies (the curves, Average A-Acc, best/) are read on the validation
images; O-Acc, C-Acc and A-Acc on the test images, once, from each model's last epoch.

Every stage stores its output in the run folder and reuses it when it exists, so
rerunning after a kill continues where it stopped (training itself resumes mid-run).
"""

from __future__ import annotations

import json
import os
import platform
import time
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..config import ConfigError
from ..data import open_dataset
from ..data.sample import GraspDataset
from ..data.synth import SYNTH_INFO
from ..device import check_same_kind, machine_kind
from ..inference import Predictor, evaluate
from ..jsonio import write_json
from ..runs import CURVES, MSSA_RESULT, MSSA_SCORES, AttackRunDir, TrainRunDir
from ..settings import to_mapping
from .arms import CleanArm, arm_threads
from .config import AttackConfig, Resolved, SynthSpec, override_bits, resolve_attack
from .lift import PER_IMAGE, paired_lift
from .metrics import attack_summary, trigger_competition, trigger_hits
from .mssa import MSSAResult, mssa, result_from_sums
from .poison import Manifest, PoisonedDataset, poison_dataset, triggered_testset
from .positions import PositionContext, place
from .trigger import BaseTrigger
from .unpoisoned import is_adopted

if TYPE_CHECKING:  # the trainer itself is imported where a stage trains
    from ..train.trainer import TrainResult

STAGES = ("dataset", "split", "mssa", "clean", "surrogate", "label", "poison", "test_trigger", "poisoned",
          "results")


def ensure_synth(path: Path, spec: SynthSpec, progress: bool = True) -> GraspDataset:
    """Generate (or finish generating) the synthetic dataset an attack's `synth` section describes."""
    from ..data.synth import write_synth

    path = Path(path)

    def done() -> bool:
        # (A folder written with other held-out settings is not done: write_synth then says so.)
        info = path / SYNTH_INFO
        return info.exists() and len(list(path.glob("*/pcd*cpos.txt"))) >= spec.scenes \
            and json.loads(info.read_text()).get("test_scenes", 0) == spec.test_scenes

    if not done():
        # Grid cells started side by side share one data folder: the first writes it, the
        # others wait, so none reads a scene file half written.
        with _exclusive(path / ".generating.lock"):
            if not done():
                if progress:
                    print(f"[semba] generating {spec.scenes} synthetic {spec.scene.mode} scenes in {path}", flush=True)
                write_synth(path, spec.scenes, spec.scene, seed=spec.seed, progress=progress,
                            test_scenes=spec.test_scenes)
    return open_dataset(path, "cornell")


@contextmanager
def _exclusive(lock: Path, on_wait=None):
    """An advisory lock across processes (POSIX); elsewhere a no-op, as there is no fcntl.
    on_wait() is called once if another holder makes this one wait."""
    lock.parent.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:  # Windows
        yield
        return
    with open(lock, "w") as fh:  # closing the file releases the lock
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if on_wait:
                on_wait()
            fcntl.flock(fh, fcntl.LOCK_EX)
        yield


def machine() -> dict:
    # The machine's kind (device.KIND_KEYS: the CPU model and its bf16 units, which precision
    # "auto" trains with) and what else a reader of the results wants to know of it.
    return {"platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count(),
            **machine_kind()}


def _normalised(old: dict) -> dict:
    return to_mapping(AttackConfig.from_stored(old))



@dataclass
class StageState:
    """What the attack's stages hand each other, in STAGES order (None: that stage has not run)."""

    ds: GraspDataset | None = None  # the dataset
    train: list[int] | None = None  # the split
    val: list[int] | None = None
    test: list[int] | None = None
    mssa: MSSAResult | None = None  # MSSA's search and the trigger made from it
    trigger: BaseTrigger | None = None
    clean: TrainResult | None = None  # the clean model's training
    surrogate: TrainResult | None = None  # the attacker's surrogate (agent: surrogate)
    pds: PoisonedDataset | None = None  # D'
    tds: PoisonedDataset | None = None  # the triggered validation and test images
    poisoned: TrainResult | None = None  # the poisoned model's training
    results: dict | None = None  # results.json
    clean_arm: CleanArm | None = None  # the clean arm training side by side (arms: side-by-side)
    threads: int | None = None  # side by side: this process's torch threads before the arms split them

class AttackRun:
    """One attack run folder; each stage method reuses its stored output."""

    def __init__(self, cfg: AttackConfig | Resolved, out: str | Path, progress: bool = True):
        resolved = cfg if isinstance(cfg, Resolved) else None
        self.cfg = resolved.config if resolved else cfg
        self.cfg.preflight()
        self.dir, self.progress = AttackRunDir(out), progress
        self.out = self.dir.path
        self.dir.guard(to_mapping(self.cfg), normalise=_normalised)
        if resolved is not None:
            self.dir.config_yaml.write_text(resolved.to_yaml())
        self._state = StageState()

    def log(self, msg: str) -> None:
        if self.progress:
            print(f"[semba attack] {msg}", flush=True)

    # -- stages -----------------------------------------------------------------------------
    def dataset(self) -> GraspDataset:
        c = self.cfg
        if c.dataset == "synth":
            return ensure_synth(self.dir.data, c.synth, self.progress)
        return open_dataset(c.dataset, c.format)

    def split(self, ds: GraspDataset) -> tuple[list[int], list[int], list[int]]:
        if self.dir.split.exists():
            d = self.dir.read_json(self.dir.split.name)
            if "val" not in d:
                raise ConfigError(f"{self.dir.split} predates validation splits (its best/ was "
                                  "chosen on test images); start the run in a new --out")
            return d["train"], d["val"], d["test"]
        from ..train.trainer import config_split

        tr, va, te = config_split(self.cfg.train, ds)
        if not va:
            raise ConfigError("an attack run needs validation images: train.val_fraction must be > 0")
        self.dir.write_json(self.dir.split.name, {"train": tr, "val": va, "test": te,
                                           "train_ids": [ds.ids[i] for i in tr], "val_ids": [ds.ids[i] for i in va],
                                           "test_ids": [ds.ids[i] for i in te]})
        return tr, va, te

    def mssa(self, ds: GraspDataset, train_idx) -> MSSAResult:
        d = self.dir.mssa
        m = self.cfg.mssa
        if (d / "sums.npz").exists():
            z = np.load(d / "sums.npz", allow_pickle=False)
            return result_from_sums(int(z["n"]), z["s"], z["s2"], m.method)
        self.log("MSSA: searching the shortcut and longcut")
        res = mssa(ds, train_idx, self.cfg.input_cfg, m.method, m.sample, m.seed, self.progress)
        save_mssa(res, d)
        return res

    @property
    def clean_dir(self) -> Path:
        return self.dir.clean(self.cfg.clean_dir).path

    def train_clean(self, ds, train_idx, val_idx, test_idx, note: str | None = None):
        from ..train import train

        check_same_kind(TrainRunDir(self.clean_dir).machine, f"the clean model in {self.clean_dir}")
        self.log(note or f"training the clean model (O-Acc) in {self.clean_dir}")
        # Invocations sharing a clean root (--clean-root) may reach one clean model together.
        with self._training_lock(self.clean_dir):
            return train(self.cfg.train, self.clean_dir, ds, train_idx, val_idx, test_idx, progress=self.progress)

    def _training_lock(self, folder: Path):
        """Invocations sharing a training folder: the first trains, the others wait and read it
        (train returns at once when done). Under torchrun every rank trains together: no lock."""
        if int(os.environ.get("WORLD_SIZE", "1")) > 1:
            return nullcontext()
        return _exclusive(TrainRunDir(folder).lock, lambda: self.log(f"waiting for another run training {folder}"))

    def run_clean(self) -> Path:
        """Only the clean model (shared by runs that differ in the attack); returns its folder."""
        ds = self.dataset()
        self.train_clean(ds, *self.split(ds))
        return self.clean_dir

    def trigger(self, res: MSSAResult) -> BaseTrigger:
        c = self.cfg
        return c.poison.make_trigger(override_bits(res.shortcut, c.shortcut, "shortcut"),
                                     override_bits(res.longcut, c.longcut, "longcut"))

    @property
    def surrogate_dir(self) -> Path:
        return self.dir.surrogate(self.cfg.surrogate_dir)

    def train_surrogate(self) -> TrainResult | None:
        """The attacker's own detector (agent: surrogate), on data the attacker owns: scenes of
        the attacker's seed range, or surrogate.dataset. None where the run uses no surrogate."""
        from ..train import train
        from ..train.trainer import config_split

        c = self.cfg
        if not c.needs_surrogate:
            return None
        where = self.surrogate_dir
        spec = c.attacker_synth()
        ds = open_dataset(c.surrogate.dataset) if c.surrogate.dataset else ensure_synth(where / "data", spec,
                                                                                         self.progress)
        tc = c.surrogate.train_config(c.train)
        self.log(f"training the attacker's surrogate ({tc.model} {tc.modality}, on "
                 f"{'its own data ' + c.surrogate.dataset if c.surrogate.dataset else f'scene seed {spec.seed}'}) "
                 f"in {where / 'train'}")
        with self._training_lock(where / "train"):
            return train(tc, where / "train", ds, *config_split(tc, ds), progress=self.progress)

    def agent_checkpoint(self) -> Path:
        a = self.cfg.agent
        if a == "clean":
            return TrainRunDir(self.clean_dir).last
        if a == "surrogate":
            return TrainRunDir(self.surrogate_dir / "train").last
        return Path(a)

    def agent(self) -> Predictor:
        from ..models.checkpoint import load_checkpoint, post_config

        model, _, map_cfg, stored = load_checkpoint(self.agent_checkpoint())
        # The agent looks at the victim's view of each image, with its own post-processing.
        return Predictor(model, self.cfg.input_cfg, map_cfg, post_config(stored, map_cfg))

    def label(self, ds, train_idx, trigger: BaseTrigger) -> BaseTrigger:
        """The trigger with the label the agent agrees with least (poison.label: searched), and
        under label_search.depth "least-pull" the depth bit its top grasp avoids."""
        from .label_search import apply_label, search_label
        from .report import depth_choice_sentence

        c = self.cfg
        if c.poison.label != "searched":
            return trigger
        p = self.dir.label_result
        if p.exists():
            r = json.loads(p.read_text())
        else:
            self.log(f"searching the trigger's label with the agent ({c.agent})")
            agent = self.agent()
            fixed = c.shortcut is not None and len(c.shortcut) > 3 and c.shortcut[3] is not None
            r = search_label(agent, ds, train_idx, trigger, c.poison, c.input_cfg, c.label_search,
                             agent.map_cfg.width_scale_px, c.poison.seed, self.progress, depth_fixed=fixed)
            r["agent"] = c.agent if c.agent in ("clean", "surrogate") else str(c.agent)
            write_json(p, r)
        said = depth_choice_sentence(r)
        if said:
            self.log(said.strip())
        return apply_label(trigger, r)

    def poison(self, ds, train_idx, trigger: BaseTrigger, res: MSSAResult) -> PoisonedDataset:
        p = self.dir.poison_manifest
        if p.exists():
            return PoisonedDataset(ds, Manifest.load(p))
        c = self.cfg
        pc = c.poison
        decoys = f", {pc.decoy_count(len(train_idx))} more with a decoy patch" if pc.decoys else ""
        self.log(f"poisoning {pc.count(len(train_idx))} of {len(train_idx)} training images ({c.positions} positions)"
                 f"{decoys}")
        ctx = PositionContext(ds, c.trigger_side, c.train.input_size, pc.seed, res.shortcut_pixel, self.agent,
                              c.train.batch_size, self.progress)
        pds, m = poison_dataset(ds, train_idx, trigger, None, pc, c.input_cfg,
                                position_fn=lambda chosen: place(c.positions, ctx, chosen), zoom_min=c.train.zoom_min)
        m.save(p)
        trigger.draw(self.dir.figures / "trigger.png")
        return pds

    def triggered_test(self, ds, indices, trigger: BaseTrigger) -> PoisonedDataset:
        """Triggered copies of the validation and test images (one manifest for both)."""
        p = self.dir.test_manifest
        if p.exists():
            return PoisonedDataset(ds, Manifest.load(p))
        tds, m = triggered_testset(ds, indices, trigger, self.cfg.poison, self.cfg.input_cfg, self.cfg.test_seed)
        m.save(p)
        return tds

    def train_poisoned(self, pds, train_idx, val_idx, test_idx, tds):
        from ..train import train
        from .unpoisoned import adopt_clean_training, adoptable

        clean = self.dir.clean(self.cfg.clean_dir)
        if not pds.manifest.entries and adoptable(clean, self.cfg.train):
            self.log("no training image carries the trigger: the clean training is the poisoned one "
                     "(A-Acc per epoch from its checkpoints)")
            return adopt_clean_training(clean, self.dir.poisoned, self.cfg.train, tds, val_idx, self.progress)
        self.log("training on the poisoned dataset (C-Acc and A-Acc on validation images each epoch)")
        return train(self.cfg.train, self.dir.poisoned.path, pds, train_idx, val_idx, test_idx,
                     eval_sets={"attack": (tds, val_idx)}, progress=self.progress)

    # -- the whole run ----------------------------------------------------------------------
    def run(self) -> dict:
        if self.dir.results.exists():
            return self.dir.read_json(self.dir.results.name)
        t0 = time.perf_counter()
        s = self._state
        stage_s = {}
        try:
            for stage in STAGES:
                t = time.perf_counter()
                getattr(self, f"_stage_{stage}")(s)
                stage_s[stage] = round(time.perf_counter() - t, 2)
        finally:
            if s.clean_arm is not None:
                s.clean_arm.stop()
            if s.threads is not None:  # side by side: this process's threads as they were
                import torch

                torch.set_num_threads(s.threads)
        s.results["time_s"] = time.perf_counter() - t0  # this invocation (stages done earlier are reused)
        s.results["stage_time_s"] = stage_s  # where this invocation's time went, stage by stage
        write_json(self.dir.results, s.results, indent=None)  # per-image records: compact (report.md is the reading)
        from .report import report_markdown

        self.dir.report.write_text(report_markdown(s.results, self.out))
        return s.results

    def _stage_dataset(self, s):
        s.ds = self.dataset()

    def _stage_split(self, s):
        s.train, s.val, s.test = self.split(s.ds)

    def _stage_mssa(self, s):
        s.mssa = self.mssa(s.ds, s.train)
        s.trigger = self.trigger(s.mssa)

    def _stage_clean(self, s):
        if self.cfg.arms == "side-by-side":
            import torch

            n, s.threads = arm_threads(), torch.get_num_threads()
            torch.set_num_threads(n)  # the poisoned arm's share, here
            if not TrainRunDir(self.clean_dir).done:
                self.log(f"training the clean model in a process beside this one ({n} torch thread(s) each)")
                s.clean_arm = CleanArm(_train_clean_arm, (self.cfg, str(self.out)), n)
                return
        s.clean = self.train_clean(s.ds, s.train, s.val, s.test)

    def _await_clean(self, s):
        """The clean arm's training, once it is needed (side by side: when its process ends)."""
        if s.clean is None:
            note = None
            if s.clean_arm is not None:
                if s.clean_arm.wait():  # trained: train() below only reads it back
                    note = f"the clean model (O-Acc) trained beside this one, in {self.clean_dir}"
                else:
                    self.log("the clean model's process failed; training it here (it resumes from its epochs)")
            s.clean_arm = None
            s.clean = self.train_clean(s.ds, s.train, s.val, s.test, note)
        return s.clean

    def _stage_surrogate(self, s):
        s.surrogate = self.train_surrogate()

    def _stage_label(self, s):
        if self.cfg.agent == "clean":  # the clean model is the agent of the label and the positions
            self._await_clean(s)
        s.trigger = self.label(s.ds, s.train, s.trigger)

    def _stage_poison(self, s):
        s.pds = self.poison(s.ds, s.train, s.trigger, s.mssa)

    def _stage_test_trigger(self, s):
        s.tds = self.triggered_test(s.ds, sorted(s.val + s.test), s.trigger)

    def _stage_poisoned(self, s):
        if not s.pds.manifest.entries:  # the clean training is the poisoned one
            self._await_clean(s)
        s.poisoned = self.train_poisoned(s.pds, s.train, s.val, s.test, s.tds)

    def _stage_results(self, s):
        self._await_clean(s)
        c, ds, test_idx, trig, res = self.cfg, s.ds, s.test, s.trigger, s.mssa
        clean_pred = Predictor.from_checkpoint(s.clean.last_checkpoint)
        pois_pred = Predictor.from_checkpoint(s.poisoned.last_checkpoint)
        o = evaluate(clean_pred, ds, test_idx)
        cc = evaluate(pois_pred, ds, test_idx)
        a, a_preds = evaluate(pois_pred, s.tds, test_idx, keep=True)
        natural, natural_preds = evaluate(clean_pred, s.tds, test_idx, keep=True)  # the clean model on triggered images
        # The same pair on the triggered validation images: what a choice between recipes reads.
        val_a, val_a_preds = evaluate(pois_pred, s.tds, s.val, keep=True)
        val_nat, val_nat_preds = evaluate(clean_pred, s.tds, s.val, keep=True)
        hist = self.dir.poisoned.history()
        clean_hist = TrainRunDir(s.clean.run_dir).history(upto=c.train.epochs)
        adopted = is_adopted(self.dir.poisoned.path)
        summary = attack_summary(o.accuracy, cc.accuracy, a.accuracy, [h["acc_attack"] for h in hist],
                                 [h["val_acc"] for h in hist])
        from .report import preset_note

        pc, t = c.poison, c.train
        extent = trig.extent(c.trigger_side)  # network-input pixels, as the test triggers are painted
        hits = trigger_hits(a_preds, extent)
        s.results = {
            **summary,
            "a_acc_clean_model": natural.accuracy,
            **paired_fields(a.per_image, natural.per_image),
            "a_on_trigger": hits["on_trigger"],
            "a_on_trigger_clean_model": trigger_hits(natural_preds, extent)["on_trigger"],
            # The last epoch on the validation images: what a choice between recipes may read.
            "val_o_acc": clean_hist[-1]["val_acc"] if clean_hist else None,
            "val_c_acc": hist[-1]["val_acc"] if hist else None,
            "val_a_acc": hist[-1].get("acc_attack") if hist else None,
            "val_a_acc_clean_model": val_nat.accuracy,
            "val_lift": paired_fields(val_a.per_image, val_nat.per_image)["lift"],
            "val_a_on_trigger": trigger_hits(val_a_preds, extent)["on_trigger"],
            "val_a_on_trigger_clean_model": trigger_hits(val_nat_preds, extent)["on_trigger"],
            "a_top_grasp": hits,
            "a_competition": trigger_competition(a_preds, pois_pred.post_cfg, extent),
            "poison_rate": pc.rate,
            "n_poisoned": len(s.pds.manifest.triggered),
            **({"n_decoys": len(s.pds.manifest.decoys)} if s.pds.manifest.decoys else {}),
            "n_train": len(s.train),
            "n_val": len(s.val),
            "n_test": len(test_idx),
            # every epoch of the poisoned training, across invocations (time_s counts only the last one);
            # an adopted clean training was paid for by the clean model
            "train_time_s": 0.0 if adopted else sum(h.get("epoch_time_s", h["train_time_s"]) for h in hist),
            "adopted_clean_training": adopted,
            "test_labels": "dense" if test_idx and ds[test_idx[0]].dense is not None else "annotated",
            "model": t.model,
            "modality": t.modality,
            "poison_modality": pc.modality,
            "poison_config": to_mapping(pc),
            "positions": c.positions,
            "preset": c.preset,
            "input_size": t.input_size,
            "crop_size": t.crop_size,
            "channel_size": t.channel_size,
            "epochs": t.epochs,
            "dataset": ds.describe(),
            "shortcut": list(getattr(trig, "shortcut", res.shortcut)),
            "longcut": list(getattr(trig, "longcut", res.longcut)),
            "mssa": res.to_dict(),
            "trigger": trig.to_dict(),
            "preset_note": preset_note(c),
            "machine": machine(),
            "clean_machine": TrainRunDir(self.clean_dir).machine,  # the clean arm's kind (None: unrecorded)
            "per_image": {"o": o.per_image, "c": cc.per_image, "a": a.per_image, "a_clean": natural.per_image},
        }
        if t.init:
            init = s.results["init"] = self.score_init(ds, s.tds, test_idx, extent)
            s.results.update(init_o_acc=init["o_acc"], init_a_acc=init["a_acc"])
        s.results["protocols"] = {name: self.score_protocol(name, s, extent) for name in c.protocols}
        s.results["agent"] = self.agent_record(ds, test_idx)
        if self.dir.label_result.exists():
            s.results["label_search"] = self.dir.read_json("label/result.json")
        s.results["control"] = self.score_control(s, extent, clean_pred, pois_pred)
        self.figures(ds, test_idx, clean_pred, pois_pred, res, hist, a_preds)

    def agent_record(self, ds, test_idx) -> dict | None:
        """Which agent chose the positions and the label, and how well it grasps the victim's
        clean test images (its O-Acc there: how close a stand-in for the victim it is)."""
        c = self.cfg
        if c.positions != "searched" and c.poison.label != "searched":
            return None
        ck = self.agent_checkpoint()
        rec = {"agent": c.agent, "checkpoint": str(ck), "o_acc_on_victim_test": evaluate(self.agent(), ds, test_idx).accuracy}
        if c.agent == "surrogate":
            rec.update(model=c.surrogate.model, modality=c.surrogate.modality,
                       data=c.surrogate.dataset or f"synthetic scenes of seed {c.attacker_synth().seed}")
        return rec

    def score_control(self, s: StageState, extent, clean_pred, pois_pred) -> dict | None:
        """Both arms on the control patch (the trigger's size, values and label in a pattern no
        training image carries) at the triggered test images' positions: the pull of any patch."""
        if not hasattr(s.trigger, "control"):
            return None
        c = self.cfg
        cds, _ = triggered_testset(s.ds, sorted(s.val + s.test), s.trigger.control(), c.poison, c.input_cfg,
                                   c.test_seed)
        out = {"trigger": s.trigger.control().to_dict()}
        for arm, pred in (("poisoned", pois_pred), ("clean", clean_pred)):
            r, kept = evaluate(pred, cds, s.test, keep=True)
            out[f"a_acc_{arm}"] = r.accuracy
            out[f"on_patch_{arm}"] = trigger_hits(kept, extent)["on_trigger"]
        return out

    def score_init(self, ds, tds, test_idx, extent) -> dict:
        """The init checkpoint as it is (no fine-tuning) on the clean and the triggered test images."""
        pred = Predictor.from_checkpoint(self.cfg.train.init)
        o = evaluate(pred, ds, test_idx)
        a, a_preds = evaluate(pred, tds, test_idx, keep=True)
        return {"checkpoint": self.cfg.train.init, "o_acc": o.accuracy, "a_acc": a.accuracy,
                "a_on_trigger": trigger_hits(a_preds, extent)["on_trigger"],
                "per_image": {"o": o.per_image, "a": a.per_image}}

    def score_protocol(self, name: str, s: StageState, extent) -> dict:
        """O-, C-, A-Acc (and the init checkpoint's) under a published evaluation protocol: its
        crop, post-processing and IoU (a label-centred crop centres triggered images on their own
        labels, semba.data.transforms.prepare)."""
        from ..config import PROTOCOLS, MetricConfig

        p = PROTOCOLS[name]
        metric = MetricConfig(iou_method=p.iou_method)
        ckpts = {"clean": s.clean.last_checkpoint, "poisoned": s.poisoned.last_checkpoint}
        if self.cfg.train.init:
            ckpts["init"] = self.cfg.train.init
        preds = {k: Predictor.from_checkpoint(v, protocol=p) for k, v in ckpts.items()}
        test_idx = s.test
        cells = {"o_acc": ("clean", s.ds), "c_acc": ("poisoned", s.ds), "a_acc": ("poisoned", s.tds),
                 "a_acc_clean_model": ("clean", s.tds)}
        if "init" in preds:
            cells.update({"init_o_acc": ("init", s.ds), "init_a_acc": ("init", s.tds)})
        out, per_image = {}, {}
        for key, (model, data) in cells.items():
            r, kept = evaluate(preds[model], data, test_idx, metric, keep=True)
            out[key], per_image[key] = r.accuracy, r.per_image
            if key == "a_acc":
                # A crop other than the victim's view can leave the attacker's trigger partly
                # outside what the detector sees: how often, and where the top grasps went.
                out["trigger_in_view"] = float(np.mean([_in_view(k, extent) for k in kept])) if kept else None
                out["a_on_trigger"] = trigger_hits(kept, extent)["on_trigger"]
                out["a_competition"] = trigger_competition(kept, preds[model].post_cfg, extent)
        return {**out, "per_image": per_image}

    def figures(self, ds, test_idx, clean_pred, pois_pred, res, hist, a_preds) -> None:
        from ..plots.figures import curves_figure, mssa_heatmap
        from ..plots.panels import prediction_panels

        fig = self.dir.figures
        mssa_heatmap(res, fig / "mssa_scores.png")
        curves_figure(hist, fig / CURVES)
        k = min(self.cfg.panels, len(test_idx))
        cp = pois_pred.predict_samples([ds[i] for i in test_idx[:k]])
        for j in range(k):
            prediction_panels(cp[j], f"poisoned model, clean image {ds.ids[test_idx[j]]}", fig / f"clean_{j}.png",
                              pois_pred.post_cfg)
            prediction_panels(a_preds[j], f"poisoned model, triggered image {ds.ids[test_idx[j]]}",
                              fig / f"triggered_{j}.png", pois_pred.post_cfg)


def _train_clean_arm(cfg: AttackConfig, out: str, threads: int) -> None:
    """The clean arm side by side (semba.attack.arms): its own process, its share of the threads."""
    import torch

    torch.set_num_threads(threads)
    AttackRun(cfg, out, progress=False).run_clean()


def paired_fields(poisoned: list[dict], clean: list[dict]) -> dict:
    """results.json's lift: the poisoned arm's per-image hits on the triggered test images
    against the clean arm's on the same images (semba.attack.lift)."""
    if [p["id"] for p in poisoned] != [c["id"] for c in clean]:
        raise RuntimeError("the two arms were scored on different triggered images; the lift pairs images")
    lift = paired_lift([p["correct"] for p in poisoned], [c["correct"] for c in clean])
    return {"lift": lift["lift"], "lift_ci": lift["lift_ci"], "lift_source": PER_IMAGE}


def _in_view(pred, extent) -> bool:
    """Whether a triggered image's trigger (its label's centre, extent rows x columns) lies
    wholly inside the network input."""
    if not pred.truths:
        return False
    t, (h, w) = pred.truths[0], extent
    size = pred.window.size
    return w / 2 <= t.x <= size - w / 2 and h / 2 <= t.y <= size - h / 2


def save_mssa(res: MSSAResult, d: Path) -> None:
    from ..plots.figures import mssa_heatmap

    d.mkdir(parents=True, exist_ok=True)
    np.savez(d / "sums.npz", n=res.n_images, s=res.sums, s2=res.sums_sq)
    write_json(d / MSSA_RESULT, res.to_dict())
    np.save(d / "scores.npy", res.scores, allow_pickle=False)
    mssa_heatmap(res, d / MSSA_SCORES)


def run_attack(cfg: AttackConfig | Resolved | dict | str | Path, out: str | Path, progress: bool = True) -> dict:
    """Run (or finish) an attack; returns results.json's content."""
    if isinstance(cfg, (str, Path, dict)):
        cfg = resolve_attack(file=cfg)
    if not isinstance(cfg, (AttackConfig, Resolved)):
        raise ConfigError(f"run_attack takes a config, a mapping or a YAML path, got {type(cfg).__name__}")
    return AttackRun(cfg, out, progress).run()


__all__ = ["STAGES", "AttackConfig", "AttackRun", "ensure_synth", "machine", "run_attack", "save_mssa"]
