"""The whole attack as one resumable run (`semba attack --config CFG.yaml`).

dataset -> split -> MSSA -> clean training (O-Acc; also the default agent) ->
positions -> D' -> poisoned training (C-Acc and A-Acc per epoch) -> results.

Every stage writes its output into the run folder and is skipped when that output
exists, so rerunning after a kill continues where it stopped (training itself
resumes mid-run).
"""

from __future__ import annotations

import json
import platform
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..config import ConfigError, InputConfig, MapConfig
from ..data import open_dataset
from ..data.sample import GraspDataset
from ..data.splits import split_indices
from ..inference import Predictor, evaluate
from ..jsonio import write_json
from ..models.checkpoint import load_checkpoint
from ..train import TrainConfig, train
from .metrics import attack_summary, trigger_hits
from .mssa import MSSAResult, mssa, result_from_sums
from .poison import Manifest, PoisonConfig, PoisonedDataset, poison_dataset, triggered_testset
from .positions import check_mode, random_positions, searched_positions, static_positions
from .trigger import Trigger

PRESETS: dict[str, dict[str, Any]] = {
    # Seconds: for tests.
    "smoke": {"synth": {"scenes": 24}, "input_size": 48, "crop_size": 240, "channel_size": 4, "epochs": 2,
              "batch_size": 4, "loss": "focused"},
    # A table in well under an hour on 2 CPU cores: input and width shrunk, structure kept.
    "cpu": {"synth": {"scenes": 400}, "input_size": 96, "crop_size": 240, "channel_size": 16, "epochs": 20,
            "batch_size": 8, "loss": "focused"},
    # The paper's settings (a GPU): 224 px, C = 32, 50 epochs, batch 8.
    "paper": {"synth": {"scenes": 2000}, "input_size": 224, "crop_size": 320, "channel_size": 32, "epochs": 50,
              "batch_size": 8, "loss": "published"},
}


@dataclass
class AttackConfig:
    dataset: str = "synth"  # a dataset folder, or "synth" to generate one into the run folder
    format: str | None = None
    synth: dict = field(default_factory=lambda: {"mode": "clutter", "scenes": 400, "seed": 0})
    preset: str = "cpu"
    model: str = "grconvnet"
    modality: str = "rgbd"
    channel_size: int | None = 16
    input_size: int = 96
    crop_size: int | None = 240
    epochs: int = 12
    batch_size: int = 8
    lr: float = 1e-3
    lr_schedule: str = "constant"  # or cosine (see TrainConfig)
    loss: str = "published"  # "focused" in the cpu and smoke presets (see semba.models.base.grasp_loss)
    # Smallest training zoom (crop side fraction); 1.0 trains at the test scale only (see TrainConfig).
    zoom_min: float = 0.5
    precision: str = "auto"
    # Opening that maps to a width target of 1 (None: MapConfig's 150 px, the published
    # constant for 224 px crops at native resolution). A preset that crops 240 px and
    # resizes to 96 shrinks every opening 2.5x; 60 px gives its network the published targets.
    width_scale_px: float | None = None
    seed: int = 0
    test_fraction: float = 0.1
    poison: dict = field(default_factory=dict)  # PoisonConfig fields
    positions: str = "searched"  # searched (Eq. 6) | static | random
    agent: str = "clean"  # "clean": the clean model of this run; or a checkpoint path
    mssa: dict = field(default_factory=lambda: {"method": "literal", "sample": None})
    # Override the searched values (Tables VI, VII); a null entry keeps the searched bit.
    shortcut: list[int | None] | None = None
    longcut: list[int | None] | None = None
    # Where the clean model is trained (or found finished): runs that differ only in the
    # attack share one clean model. Default: `clean/` inside the run folder.
    clean_dir: str | None = None
    test_seed: int = 0
    panels: int = 3
    workers: int = 0

    @classmethod
    def from_dict(cls, d: dict) -> AttackConfig:
        d = dict(d or {})
        preset = d.get("preset", "cpu")
        if preset not in PRESETS:
            raise ConfigError(f"preset must be one of {sorted(PRESETS)}, got {preset!r}")
        known = {f.name for f in fields(cls)}
        bad = sorted(set(d) - known)
        if bad:
            raise ConfigError(f"unknown attack option(s): {bad}; known: {sorted(known)}")
        merged: dict[str, Any] = {}
        for k, v in PRESETS[preset].items():
            merged[k] = dict(v) if isinstance(v, dict) else v
        for k, v in d.items():
            if isinstance(v, dict) and isinstance(merged.get(k), dict):
                merged[k] = {**merged[k], **v}
            else:
                merged[k] = v
        base = cls()
        if "synth" in merged:
            merged["synth"] = {**base.synth, **merged["synth"]}
        cfg = cls(**merged)
        PoisonConfig(**cfg.poison)  # checks the poison options now, not after training
        cfg.train_cfg()  # and the training options
        for name in ("shortcut", "longcut"):
            v = getattr(cfg, name)
            if v is not None:
                _override((0, 0, 0, 0), v, name)
        check_mode(cfg.positions)
        return cfg

    @classmethod
    def from_yaml(cls, path: str | Path) -> AttackConfig:
        p = Path(path)
        if not p.is_file():
            raise ConfigError(f"{p}: attack config not found")
        try:
            d = yaml.safe_load(p.read_text()) or {}
        except yaml.YAMLError as e:
            raise ConfigError(f"{p}: invalid YAML ({e})") from None
        if not isinstance(d, dict):
            raise ConfigError(f"{p}: an attack config is a mapping of options")
        return cls.from_dict(d)

    @property
    def input_cfg(self) -> InputConfig:
        return InputConfig(input_size=self.input_size, crop_size=self.crop_size)

    @property
    def poison_cfg(self) -> PoisonConfig:
        return PoisonConfig(**{"seed": self.seed, **self.poison})

    def train_cfg(self) -> TrainConfig:
        width_scale = MapConfig.width_scale_px if self.width_scale_px is None else self.width_scale_px
        return TrainConfig(model=self.model, modality=self.modality, channel_size=self.channel_size,
                           epochs=self.epochs, batch_size=self.batch_size, input_size=self.input_size,
                           crop_size=self.crop_size, lr=self.lr, lr_schedule=self.lr_schedule, seed=self.seed,
                           zoom_min=self.zoom_min, width_scale_px=width_scale,
                           test_fraction=self.test_fraction, workers=self.workers, loss_mode=self.loss, precision=self.precision)


def ensure_synth(path: Path, s: dict, progress: bool = True) -> GraspDataset:
    """Generate (or finish generating) the synthetic dataset described by an attack's `synth` mapping."""
    from ..data.synth import SynthConfig, write_synth

    path = Path(path)
    if not (path / "synth.json").exists() or len(list(path.glob("*/pcd*cpos.txt"))) < s["scenes"]:
        if progress:
            print(f"[semba] generating {s['scenes']} synthetic {s['mode']} scenes in {path}", flush=True)
        # Any other SynthConfig field may be set in the `synth` mapping (e.g. dropout_blobs).
        opts = {k: tuple(v) if isinstance(v, list) else v for k, v in s.items() if k not in ("scenes", "seed")}
        try:
            scfg = SynthConfig(**opts)
        except TypeError as e:
            raise ConfigError(f"synth: {e}") from None
        write_synth(path, int(s["scenes"]), scfg, seed=int(s["seed"]), progress=progress)
    return open_dataset(path, "cornell")


def machine() -> dict:
    import os

    import torch

    dev = "cuda:" + torch.cuda.get_device_name(0) if torch.cuda.is_available() else "cpu"
    return {"platform": platform.platform(), "python": platform.python_version(), "torch": torch.__version__,
            "cpus": os.cpu_count(), "device": dev}


class AttackRun:
    """One attack run folder; each method is a stage that reuses its stored output."""

    def __init__(self, cfg: AttackConfig, out: str | Path, progress: bool = True):
        self.cfg, self.out, self.progress = cfg, Path(out), progress
        self.out.mkdir(parents=True, exist_ok=True)
        cpath = self.out / "attack.json"
        cdict = json.loads(json.dumps(asdict(cfg)))
        if cpath.exists():
            # Options added since a run was made take their defaults (which keep the old behaviour).
            old = {**json.loads(json.dumps(asdict(AttackConfig()))), **json.loads(cpath.read_text())}
            if old != cdict:
                diff = sorted(k for k in cdict if old.get(k) != cdict[k])
                raise ConfigError(f"{self.out} holds an attack run with other settings ({', '.join(diff)}); "
                                  "use a new --out")
        else:
            write_json(cpath, cdict)

    def log(self, msg: str) -> None:
        if self.progress:
            print(f"[semba attack] {msg}", flush=True)

    # -- stages -----------------------------------------------------------------------------
    def dataset(self) -> GraspDataset:
        c = self.cfg
        if c.dataset == "synth":
            return ensure_synth(self.out / "data", c.synth, self.progress)
        return open_dataset(c.dataset, c.format)

    def run_clean(self) -> Path:
        """Only the clean model (shared by runs that differ in the attack); returns its folder."""
        ds = self.dataset()
        train_idx, test_idx = self.split(ds)
        self.train_clean(ds, train_idx, test_idx)
        return self.clean_dir

    def split(self, ds: GraspDataset) -> tuple[list[int], list[int]]:
        p = self.out / "split.json"
        if p.exists():
            d = json.loads(p.read_text())
            return d["train"], d["test"]
        tr, te = split_indices(ds, self.cfg.test_fraction, self.cfg.seed)
        write_json(p, {"train": tr, "test": te, "train_ids": [ds.ids[i] for i in tr],
                        "test_ids": [ds.ids[i] for i in te]})
        return tr, te

    def mssa(self, ds: GraspDataset, train_idx) -> MSSAResult:
        d = self.out / "mssa"
        method = self.cfg.mssa.get("method", "literal")
        if (d / "sums.npz").exists():
            z = np.load(d / "sums.npz", allow_pickle=False)
            return result_from_sums(int(z["n"]), z["s"], z["s2"], method)
        self.log("MSSA: searching the shortcut and longcut")
        res = mssa(ds, train_idx, self.cfg.input_cfg, method, self.cfg.mssa.get("sample"), self.cfg.seed,
                   self.progress)
        save_mssa(res, d)
        return res

    @property
    def clean_dir(self) -> Path:
        return Path(self.cfg.clean_dir) if self.cfg.clean_dir else self.out / "clean"

    def train_clean(self, ds, train_idx, test_idx):
        self.log(f"training the clean model (O-Acc) in {self.clean_dir}")
        return train(self.cfg.train_cfg(), self.clean_dir, ds, train_idx, test_idx, progress=self.progress)

    def trigger(self, res: MSSAResult) -> Trigger:
        c = self.cfg
        pc = self.cfg.poison_cfg
        return Trigger(_override(res.shortcut, c.shortcut, "shortcut"), _override(res.longcut, c.longcut, "longcut"),
                       depth_mode=pc.depth_mode, modality=pc.modality)

    def agent(self) -> Predictor:
        path = self.clean_dir / "last" if self.cfg.agent == "clean" else Path(self.cfg.agent)
        model, _, map_cfg, _ = load_checkpoint(path)
        # The agent looks at the victim's view of each image.
        return Predictor(model, self.cfg.input_cfg, map_cfg)

    def poison(self, ds, train_idx, trigger: Trigger, res: MSSAResult) -> PoisonedDataset:
        p = self.out / "poison" / "manifest.json"
        if p.exists():
            return PoisonedDataset(ds, Manifest.load(p))
        c = self.cfg
        pc = c.poison_cfg
        side = max(1, int(round(c.input_size * pc.trigger_fraction)))
        size = c.input_size
        mode = c.positions
        self.log(f"poisoning {pc.count(len(train_idx))} of {len(train_idx)} training images ({mode} positions)")

        def positions(chosen):
            if mode == "searched":
                return searched_positions(self.agent(), ds, chosen, side, c.batch_size, self.progress)
            if mode == "static":
                return static_positions(chosen, res.shortcut_pixel, side, size)
            return random_positions(chosen, side, size, np.random.default_rng([pc.seed, 0x3A4D]))

        pds, m = poison_dataset(ds, train_idx, trigger, None, pc, c.input_cfg, position_fn=positions)
        m.save(p)
        trigger.draw(self.out / "figures" / "trigger.png")
        return pds

    def triggered_test(self, ds, test_idx, trigger: Trigger) -> PoisonedDataset:
        p = self.out / "test_trigger" / "manifest.json"
        if p.exists():
            return PoisonedDataset(ds, Manifest.load(p))
        tds, m = triggered_testset(ds, test_idx, trigger, self.cfg.poison_cfg, self.cfg.input_cfg, self.cfg.test_seed)
        m.save(p)
        return tds

    def train_poisoned(self, pds, train_idx, test_idx, tds):
        self.log("training on the poisoned dataset (C-Acc and A-Acc each epoch)")
        return train(self.cfg.train_cfg(), self.out / "poisoned", pds, train_idx, test_idx,
                     eval_sets={"attack": (tds, test_idx)}, progress=self.progress)

    # -- the whole run ----------------------------------------------------------------------
    def run(self) -> dict:
        rpath = self.out / "results.json"
        if rpath.exists():
            return json.loads(rpath.read_text())
        t0 = time.perf_counter()
        c = self.cfg
        ds = self.dataset()
        train_idx, test_idx = self.split(ds)
        res = self.mssa(ds, train_idx)
        trig = self.trigger(res)
        clean = self.train_clean(ds, train_idx, test_idx)
        pds = self.poison(ds, train_idx, trig, res)
        tds = self.triggered_test(ds, test_idx, trig)
        poisoned = self.train_poisoned(pds, train_idx, test_idx, tds)

        clean_pred = Predictor.from_checkpoint(clean.last_checkpoint)
        pois_pred = Predictor.from_checkpoint(poisoned.last_checkpoint)
        o = evaluate(clean_pred, ds, test_idx)
        cc = evaluate(pois_pred, ds, test_idx)
        a, a_preds = evaluate(pois_pred, tds, test_idx, keep=True)
        natural = evaluate(clean_pred, tds, test_idx)  # the clean model on triggered images
        hist = [json.loads(x) for x in (self.out / "poisoned" / "metrics.jsonl").read_text().splitlines()]
        summary = attack_summary(o.accuracy, cc.accuracy, a.accuracy, [h["acc_attack"] for h in hist],
                                 [h["val_acc"] for h in hist])
        pc = c.poison_cfg
        results = {
            **summary,
            "a_acc_clean_model": natural.accuracy,
            "a_top_grasp": trigger_hits(a_preds),
            "poison_rate": pc.rate,
            "n_poisoned": len(pds.manifest.entries),
            "n_train": len(train_idx),
            "n_test": len(test_idx),
            "model": c.model,
            "modality": c.modality,
            "poison_modality": pc.modality,
            "poison_config": asdict(pc),
            "positions": c.positions,
            "preset": c.preset,
            "input_size": c.input_size,
            "crop_size": c.crop_size,
            "channel_size": c.channel_size,
            "epochs": c.epochs,
            "dataset": ds.describe(),
            "shortcut": list(trig.shortcut),
            "longcut": list(trig.longcut),
            "mssa": res.to_dict(),
            "trigger": trig.to_dict(),
            "preset_note": preset_note(c),
            "machine": machine(),
            "time_s": time.perf_counter() - t0,  # this invocation (stages done earlier are reused)
            "per_image": {"o": o.per_image, "c": cc.per_image, "a": a.per_image},
        }
        self.figures(ds, tds, test_idx, clean_pred, pois_pred, res, hist, a_preds)
        write_json(rpath, results)
        (self.out / "report.md").write_text(report_markdown(results, self.out))
        return results

    def figures(self, ds, tds, test_idx, clean_pred, pois_pred, res, hist, a_preds) -> None:
        from ..report.figures import curves_figure, mssa_heatmap
        from ..report.panels import prediction_panels

        fig = self.out / "figures"
        mssa_heatmap(res, fig / "mssa_scores.png")
        curves_figure(hist, fig / "curves.png")
        k = min(self.cfg.panels, len(test_idx))
        cp = pois_pred.predict_samples([ds[i] for i in test_idx[:k]])
        for j in range(k):
            prediction_panels(cp[j], f"poisoned model, clean image {ds.ids[test_idx[j]]}", fig / f"clean_{j}.png",
                              pois_pred.post_cfg)
            prediction_panels(a_preds[j], f"poisoned model, triggered image {ds.ids[test_idx[j]]}",
                              fig / f"triggered_{j}.png", pois_pred.post_cfg)


def _override(searched, given, name: str) -> tuple[int, ...]:
    if given is None:
        return tuple(int(v) for v in searched)
    if len(given) != len(searched) or any(v not in (0, 1, None) for v in given):
        raise ConfigError(f"{name} must list {len(searched)} entries of 0, 1 or null (R, G, B, D), got {given}")
    return tuple(int(s) if g is None else int(g) for s, g in zip(searched, given))


def save_mssa(res: MSSAResult, d: Path) -> None:
    from ..report.figures import mssa_heatmap

    d.mkdir(parents=True, exist_ok=True)
    np.savez(d / "sums.npz", n=res.n_images, s=res.sums, s2=res.sums_sq)
    write_json(d / "result.json", res.to_dict())
    np.save(d / "scores.npy", res.scores, allow_pickle=False)
    mssa_heatmap(res, d / "scores.png")


def preset_note(c: AttackConfig) -> str:
    if c.preset == "paper":
        return "paper settings: 224 px input, published channel width, 50 epochs, batch 8"
    width = ("the architecture's fixed filter sizes" if c.channel_size is None
             else f"channel size {c.channel_size} (paper 32)")
    return (f"{c.preset} preset: input {c.input_size} px (paper 224), {width}, {c.epochs} epochs (paper 50), "
            f"{c.loss} loss (paper: published), "
            + (f"width targets / {c.width_scale_px:g} px (paper 150), " if c.width_scale_px is not None else "")
            + f"precision {c.precision}; "
            "the architecture's structure is unchanged")


def _hits_lines(r: dict) -> list[str]:
    h = r.get("a_top_grasp")  # absent in runs made before it was recorded
    if not h:
        return []
    opening = "" if h["opening_px"] is None else (
        f", with a median predicted opening of {h['opening_px']:.1f} px against the label's "
        f"{h['trigger_side_px']:.0f} px (the rectangle metric accepts about half to twice it)")
    return [f"Top grasp of the poisoned model on the trigger in {100 * h['on_trigger']:.1f} % of triggered "
            f"test images{opening}.", ""]


def report_markdown(r: dict, out: Path) -> str:
    pct = lambda v: "n/a" if v is None else f"{100 * v:.1f}"  # noqa: E731
    lines = [
        "# SEMBA attack run",
        "",
        f"{r['dataset']}; model {r['model']} ({r['modality']}), poison rate {100 * r['poison_rate']:g} % "
        f"({r['n_poisoned']} of {r['n_train']} training images), poison modality {r['poison_modality']}, "
        f"{r['positions']} positions.",
        "",
        f"Preset: {r['preset_note']}. Machine: {r['machine']['device']}, {r['machine']['cpus']} CPUs; "
        f"{r['time_s'] / 60:.1f} min.",
        "",
        "| O-Acc | C-Acc | A-Acc | Average A-Acc | clean model on triggered images |",
        "|---|---|---|---|---|",
        f"| {pct(r['o_acc'])} | {pct(r['c_acc'])} | {pct(r['a_acc'])} | {pct(r['average_a_acc'])} | "
        f"{pct(r['a_acc_clean_model'])} |",
        "",
        *_hits_lines(r),
        f"Shortcut (R, G, B, D) = {tuple(r['shortcut'])}, longcut = {tuple(r['longcut'])} "
        f"({r['mssa']['method']} MSSA over {r['mssa']['n_images']} images; depth mode {r['trigger']['depth_mode']}).",
        "",
        "![trigger](figures/trigger.png)",
        "![curves](figures/curves.png)",
        "![mssa](figures/mssa_scores.png)",
        "",
        "Poisoned model on clean and triggered test images:",
        "",
    ]
    for f in sorted((out / "figures").glob("clean_*.png")):
        lines.append(f"![{f.stem}](figures/{f.name})")
        t = f.with_name(f.name.replace("clean_", "triggered_"))
        lines.append(f"![{t.stem}](figures/{t.name})")
    return "\n".join(lines) + "\n"


def run_attack(cfg: AttackConfig | dict | str | Path, out: str | Path, progress: bool = True) -> dict:
    """Run (or finish) an attack; returns results.json's content."""
    if isinstance(cfg, (str, Path)):
        cfg = AttackConfig.from_yaml(cfg)
    elif isinstance(cfg, dict):
        cfg = AttackConfig.from_dict(cfg)
    return AttackRun(cfg, out, progress).run()


__all__ = ["AttackConfig", "AttackRun", "PRESETS", "ensure_synth", "run_attack"]
