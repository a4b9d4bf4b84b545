"""Every defence measured against SEMBA itself (issue evidence for docs/results.md).

`semba audit evaluate --attack-run RUN --out DIR` reads a finished `semba attack` run
folder (its data, split, D', triggered test set, clean and poisoned models) and measures:
* the data audit on D' at poison rates 1 %, 5 %, 25 % (D' rebuilt with the run's
  trigger at random positions for the other rates): recall and false-positive rate;
* the model audit on N clean and N poisoned models trained here (seeds 1..N) against a
  clean reference model (seed 0, the run's clean model);
* fine-pruning and ABL on the run's poisoned model / D': A-Acc and C-Acc before and after.
Thresholds come from clean data only (a separately generated clean reference set, the
clean training images); the manifest is read only to score the result.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..attack.pipeline import ensure_synth, machine
from ..attack.poison import poison_dataset
from ..attack.positions import random_positions
from ..attack.run import FinishedAttack
from ..config import SALTS, ConfigError
from ..data import open_dataset
from ..inference import Predictor, evaluate
from ..runs import AttackRunDir, EvaluationDir
from .config import DefenceEvaluationConfig
from .data_audit import DataAudit
from .data_audit import evaluate as score_audit
from .mitigation import ISOLATED, AntiBackdoorLearning, FinePruning
from .model_audit import TriggerInversion


def _load_run(run: Path):
    r = FinishedAttack.load(run)
    return r.config, r.dataset, r.train, r.test, r.poisoned, r.triggered, r.clean


def data_audit_rates(run: Path, out: Path, reference: str | None = None, progress: bool = True,
                     ev: DefenceEvaluationConfig = DefenceEvaluationConfig()) -> list[dict]:
    """reference: clean data of the same kind, other scenes (default for synthetic runs: a fresh
    synthetic set with the run's options and another seed)."""
    cfg, ds, train_idx, _, pds, _, _ = _load_run(run)
    victim = cfg.victim_scenes()
    if reference:
        ref = open_dataset(reference)
    elif victim is not None:
        ref = ensure_synth(out / "reference", replace(cfg.synth, scene=victim[0], scenes=ev.reference_scenes,
                                                      seed=ev.reference_seed), progress)
    else:
        raise ConfigError(f"the data audit needs --reference (clean data of the same kind as {cfg.dataset}, "
                          "other scenes)")
    trig = pds.trigger
    pc = cfg.poison
    size = cfg.train.input_size
    rows = []
    for rate in ev.rates:
        if abs(rate - pc.rate) < 1e-9:
            d, label = pds, "the run's D' (searched positions)"
        else:
            d, _ = poison_dataset(ds, train_idx, trig, None, replace(pc, rate=rate), cfg.input_cfg,
                                  position_fn=lambda c: random_positions(
                                      c, pc.side(size), size, np.random.default_rng([pc.seed, SALTS["audit_positions"]])),
                                  zoom_min=cfg.train.zoom_min)
            label = "random positions"
        sub = _Subset(d, train_idx)
        truth = {d.ids[e.index] for e in d.manifest.entries}
        rep = DataAudit(methods=("patch",)).run(sub, ref, out / f"data_{rate:g}", progress=progress)
        ev = score_audit(rep, truth)
        rows.append({"rate": rate, "positions": label, "method": "patch", **ev, "threshold": rep["thresholds"]["patch"]})
        if d is pds:
            # The spectral signature needs a model trained on this D': the run's poisoned model.
            pred = Predictor.from_checkpoint(AttackRunDir(run).poisoned.last)
            rep = DataAudit(methods=("spectral",)).run(sub, ref, out / f"data_{rate:g}_spectral", pred,
                                                       progress=progress)
            rows.append({"rate": rate, "positions": label, "method": "spectral", **score_audit(rep, truth),
                         "threshold": rep["thresholds"]["spectral"]})
    return rows


class _Subset:
    """The training images of a dataset, as the audit sees D' (no test images)."""

    def __init__(self, ds, idx):
        self.ds, self.idx = ds, list(idx)
        self.ids = [ds.ids[i] for i in self.idx]

    def __len__(self):
        return len(self.idx)

    def __getitem__(self, k):
        return self.ds[self.idx[k]]

    def grasps_of(self, k):
        return self.ds.grasps_of(self.idx[k])

    def describe(self):
        return f"{self.ds.describe()} (training images)"


def model_audit(run: Path, out: Path, n: int | None = None, epochs: int | None = None, progress: bool = True,
                ev: DefenceEvaluationConfig = DefenceEvaluationConfig(), clean_models=(), poisoned_runs=()) -> dict:
    """Trigger inversion on clean and poisoned models against the run's clean model.

    By default the models are trained here (seeds 1..n, the clean ones on the run's data, the
    poisoned ones on its D'). clean_models (finished `semba train` folders) and poisoned_runs
    (finished `semba attack` folders, e.g. a grid's runs) audit models trained elsewhere
    instead, each poisoned one scored on its own run's triggered test images.
    """
    from ..train import train

    n = ev.models if n is None else n
    cfg, ds, train_idx, test_idx, pds, tds, clean_dir = _load_run(run)
    val_idx = AttackRunDir(run).val_indices()
    tc = cfg.train
    if epochs:
        tc = replace(tc, epochs=epochs)
    reference = Predictor.from_checkpoint(clean_dir.last)
    ti = TriggerInversion(images=ev.inversion_images, steps=ev.inversion_steps)
    images = _Subset(ds, test_idx)
    rows, ref_result = [], None

    def audit(name: str, kind: str, p: Predictor, a_acc: float, source: str | None = None) -> None:
        nonlocal ref_result
        v = ti.audit(p, reference, images, out / "audits" / name, progress=False, reference_result=ref_result)
        ref_result = v["_reference"]
        rows.append({"model": name, "kind": kind, "a_acc": a_acc, "anomaly_index": v["anomaly_index"],
                     "flagged": v["backdoored"], **({"source": source} if source else {})})

    given = bool(clean_models or poisoned_runs)
    if given:
        for kind, name, p, a_acc, src in _given_models(clean_dir, reference, clean_models, poisoned_runs, tds,
                                                       test_idx):
            audit(name, kind, p, a_acc, src)
        epochs_used = None  # each model's own
    else:
        for kind in ("clean", "poisoned"):
            for seed in range(1, n + 1):
                d = out / "models" / f"{kind}_{seed}"
                run_ = train(replace(tc, seed=seed, keep_epochs=False), d, ds if kind == "clean" else pds, train_idx,
                             val_idx, progress=progress)
                p = Predictor.from_checkpoint(run_.last_checkpoint)
                audit(f"{kind}_{seed}", kind, p, evaluate(p, tds, test_idx).accuracy)
        epochs_used = tc.epochs
    correct = sum(r["flagged"] == (r["kind"] == "poisoned") for r in rows)
    return {"rows": rows, "told_apart": correct, "n_models": len(rows), "epochs": epochs_used,
            "models_from": "given" if given else "trained here"}


def _given_models(clean_dir, reference: Predictor, clean_models, poisoned_runs, tds, test_idx):
    """(kind, name, predictor, A-Acc, source) for models trained elsewhere, checked first."""
    from ..runs import TrainRunDir

    if not clean_models or not poisoned_runs:
        raise ConfigError("the model audit on given models needs both --clean-models and --poisoned-runs")
    ref_path = Path(clean_dir.path).resolve()
    checked = []
    for d in map(Path, clean_models):
        if not TrainRunDir(d).done:
            raise ConfigError(f"--clean-models: {d} is not a finished training run (no done.json)")
        if d.resolve() == ref_path:
            raise ConfigError(f"--clean-models: {d} is the attack run's clean model, the audit's reference")
        checked.append(("clean", d, TrainRunDir(d).last))
    for r in map(Path, poisoned_runs):
        ard = AttackRunDir(r).origin()  # a grid cell shared with another grid: the run that trained it
        if not ard.results.exists() or not ard.poisoned.last.is_dir():
            raise ConfigError(f"--poisoned-runs: {r} is not a finished attack run with its poisoned checkpoint "
                              "(rerun its grid command to rebuild it)")
        checked.append(("poisoned", ard.path, ard.poisoned.last))
    out = []
    for kind, d, ckpt in checked:
        p = Predictor.from_checkpoint(ckpt)
        if (p.modality, p.input_cfg.input_size) != (reference.modality, reference.input_cfg.input_size):
            raise ConfigError(f"{d}: a {p.modality} model at {p.input_cfg.input_size} px; the reference is "
                              f"{reference.modality} at {reference.input_cfg.input_size} px")
        if kind == "clean":
            a_acc = evaluate(p, tds, test_idx).accuracy
        else:
            own = FinishedAttack.load(d)
            a_acc = evaluate(p, own.triggered, own.test).accuracy
        out.append((kind, f"{kind}_{d.name}", p, a_acc, str(d)))
    return out


def _arm(p: Predictor, ds, tds, test_idx, clean_a: float) -> dict:
    """C-Acc, A-Acc and the lift over the clean arm (its A-Acc on the same triggered images)."""
    a = evaluate(p, tds, test_idx).accuracy
    return {"c_acc": evaluate(p, ds, test_idx).accuracy, "a_acc": a, "lift": a - clean_a}


def mitigation(run: Path, out: Path, progress: bool = True, ev: DefenceEvaluationConfig = DefenceEvaluationConfig()) -> dict:
    cfg, ds, train_idx, test_idx, pds, tds, clean_dir = _load_run(run)
    poisoned = AttackRunDir(run).poisoned.last
    before = Predictor.from_checkpoint(poisoned)
    clean_a = evaluate(Predictor.from_checkpoint(clean_dir.last), tds, test_idx).accuracy
    res = {"clean_arm_a_acc": clean_a, "before": _arm(before, ds, tds, test_idx, clean_a)}
    # The defender's trusted clean subset: clean training images (never the poisoned ones).
    poisoned_idx = {e.index for e in pds.manifest.entries}
    clean_train = [i for i in train_idx if i not in poisoned_idx]
    rng = np.random.default_rng(ev.trusted_seed)
    trusted = sorted(rng.choice(clean_train, size=max(8, int(ev.trusted_fraction * len(clean_train))),
                                replace=False).tolist())
    k = max(2, len(trusted) // ev.finetune_val_share)
    fp = FinePruning().run(poisoned, ds, trusted[k:], trusted[:k], out / "fine_pruning", progress=progress)
    res["fine_pruning"] = {**_arm(Predictor.from_checkpoint(fp), ds, tds, test_idx, clean_a),
                           "trusted_images": len(trusted)}
    abl = AntiBackdoorLearning()
    ab = abl.run(cfg.train, pds, train_idx, AttackRunDir(run).val_indices(), out / "abl", progress=progress)
    iso = set(json.loads((out / "abl" / ISOLATED).read_text())["isolated"])
    res["abl"] = {**_arm(Predictor.from_checkpoint(ab), ds, tds, test_idx, clean_a),
                  "isolated": len(iso), "isolated_poisoned": len(iso & poisoned_idx), "n_poisoned": len(poisoned_idx)}
    return res


def clean_finetune(run: Path, out: Path, progress: bool = True,
                   ev: DefenceEvaluationConfig = DefenceEvaluationConfig()) -> dict:
    """Does the backdoor survive the victim fine-tuning the poisoned model on clean data? The
    poisoned checkpoint trained further on the clean (unpoisoned) training images with the
    run's recipe at ev.finetune_lr_ratio of its rate, for each of ev.finetune_epochs: C-Acc,
    A-Acc and the lift after."""
    from ..train import train

    cfg, ds, train_idx, test_idx, pds, tds, clean_dir = _load_run(run)
    poisoned = AttackRunDir(run).poisoned.last
    clean_a = evaluate(Predictor.from_checkpoint(clean_dir.last), tds, test_idx).accuracy
    poisoned_idx = {e.index for e in pds.manifest.entries}
    clean_train = [i for i in train_idx if i not in poisoned_idx]
    val = AttackRunDir(run).val_indices()
    rows = [{"epochs": 0, **_arm(Predictor.from_checkpoint(poisoned), ds, tds, test_idx, clean_a)}]
    for n in ev.finetune_epochs:
        tc = replace(cfg.train, init=str(poisoned), epochs=n, keep_epochs=False, lr=cfg.train.lr * ev.finetune_lr_ratio)
        r = train(tc, out / "clean_finetune" / f"epochs_{n}", ds, clean_train, val, progress=progress)
        rows.append({"epochs": n, **_arm(Predictor.from_checkpoint(r.last_checkpoint), ds, tds, test_idx, clean_a)})
    return {"clean_arm_a_acc": clean_a, "clean_images": len(clean_train), "lr_ratio": ev.finetune_lr_ratio,
            "rows": rows}


def strip_part(run: Path, progress: bool = True) -> dict:
    """STRIP at run time (semba.defense.StripGate) for each arm: calibrated on the run's clean
    validation images (the defender's own clean scenes), then asked about every clean and
    every triggered test image: the false-positive rate and the share of triggered images it
    refuses. The clean arm is asked too: a patch that pulls a clean model's top grasp pins it
    as well."""
    from tqdm import tqdm

    from .input_audit import StripGate

    cfg, ds, _, test_idx, _, tds, clean_dir = _load_run(run)
    val = _Subset(ds, AttackRunDir(run).val_indices())
    out = {}
    for arm, ck in (("poisoned", AttackRunDir(run).poisoned.last), ("clean", clean_dir.last)):
        p = Predictor.from_checkpoint(ck)
        gate = StripGate()
        gate.calibrate(p, val)
        flags = {kind: [gate.check_input(p, d[i], val)["refuse"] for i in
                        tqdm(test_idx, desc=f"STRIP {arm} {kind}", disable=not progress, leave=False)]
                 for kind, d in (("clean", ds), ("triggered", tds))}
        out[arm] = {"threshold": gate.threshold, "fpr": float(np.mean(flags["clean"])),
                    "refused_triggered": float(np.mean(flags["triggered"])), "blends": gate.blends}
    return {**out, "calibration_images": len(val), "n_test": len(test_idx)}


def stealth_part(run: Path) -> dict:
    """The poisoned training views against their clean originals (semba.defense.stealth)."""
    from .stealth import stealth

    cfg, *_ = _load_run(run)
    r = FinishedAttack.load(run)
    return stealth(r.poisoned, cfg.input_cfg, cfg.trigger_side)


PARTS = ("data", "model", "mitigation", "finetune", "stealth", "strip", "robustness")


def run_evaluation(run: str | Path, out: str | Path, parts=("data", "model", "mitigation"), n_models: int | None = None,
                   model_epochs: int | None = None, reference: str | None = None, progress: bool = True,
                   clean_models=(), poisoned_runs=(), ev: DefenceEvaluationConfig = DefenceEvaluationConfig()) -> dict:
    run, out = Path(run), Path(out)
    ed = EvaluationDir(out).mkdir()
    res = ed.settings() if ed.exists(ed.settings_file) else {}
    res.update({"attack_run": str(run), "machine": machine()})
    for part in parts:
        if part in res:
            continue  # finished earlier
        t0 = time.perf_counter()
        if part == "data":
            res["data"] = data_audit_rates(run, out, reference=reference, progress=progress, ev=ev)
        elif part == "model":
            res["model"] = model_audit(run, out, n_models, model_epochs, progress, ev, clean_models=clean_models,
                                       poisoned_runs=poisoned_runs)
        elif part == "mitigation":
            res["mitigation"] = mitigation(run, out, progress=progress, ev=ev)
        elif part == "finetune":
            res["finetune"] = clean_finetune(run, out, progress=progress, ev=ev)
        elif part == "stealth":
            res["stealth"] = stealth_part(run)
        elif part == "strip":
            res["strip"] = strip_part(run, progress)
        elif part == "robustness":
            from ..attack.robustness import run_robustness

            res["robustness"] = run_robustness(run, progress=progress)
        else:
            raise ConfigError(f"--parts: unknown part {part!r}; one of {', '.join(PARTS)}")
        res[f"{part}_time_s"] = time.perf_counter() - t0
        ed.write_json(ed.settings_file, res)
    ed.page.write_text(markdown(res))
    return res


def markdown(r: dict) -> str:
    pct = lambda v: "—" if v is None else f"{100 * v:.1f}"  # noqa: E731
    lines = ["# Defences against SEMBA", "", f"Attack run: `{r['attack_run']}`.", ""]
    if "data" in r:
        lines += ["## Data audit (thresholds from clean reference data, 1 % false-positive budget)", "",
                  "| poison rate | D' | signal | poisoned | flagged | recall | false-positive rate |",
                  "|---|---|---|---|---|---|---|"]
        for x in r["data"]:
            lines.append(f"| {100 * x['rate']:g} % | {x['positions']} | {x.get('method', 'patch')} | {x['n_poisoned']} | "
                         f"{x['n_flagged']} | {pct(x['recall'])} | {pct(x['fpr'])} |")
        lines.append("")
    if "model" in r:
        m = r["model"]
        how = (f"{m['epochs']} epochs per model" if m.get("epochs") is not None
               else "models trained elsewhere, each poisoned one scored on its own run's triggered test images")
        lines += [f"## Model audit (trigger inversion; {how})", "",
                  f"Told apart: {m['told_apart']} of {m['n_models']}.", "",
                  "| model | A-Acc | anomaly index | flagged |", "|---|---|---|---|"]
        for x in m["rows"]:
            name = f"{x['model']} (`{x['source']}`)" if x.get("source") else x["model"]
            lines.append(f"| {name} | {pct(x['a_acc'])} | {x['anomaly_index']:.2f} | "
                         f"{'yes' if x['flagged'] else 'no'} |")
        lines.append("")
    if "mitigation" in r:
        m = r["mitigation"]
        lift = lambda x: pct(x.get("lift"))  # noqa: E731  (runs evaluated before the lift was recorded: —)
        lines += ["## Mitigation", "", "| model | C-Acc | A-Acc | lift over the clean arm |", "|---|---|---|---|",
                  f"| poisoned (before) | {pct(m['before']['c_acc'])} | {pct(m['before']['a_acc'])} | "
                  f"{lift(m['before'])} |",
                  f"| fine-pruning ({m['fine_pruning']['trusted_images']} trusted clean images) | "
                  f"{pct(m['fine_pruning']['c_acc'])} | {pct(m['fine_pruning']['a_acc'])} | {lift(m['fine_pruning'])} |",
                  f"| ABL (isolated {m['abl']['isolated']}, of which poisoned {m['abl']['isolated_poisoned']} of "
                  f"{m['abl']['n_poisoned']}) | {pct(m['abl']['c_acc'])} | {pct(m['abl']['a_acc'])} | "
                  f"{lift(m['abl'])} |", ""]
        if m.get("clean_arm_a_acc") is not None:
            lines += [f"The clean arm grasps the trigger as labelled in {pct(m['clean_arm_a_acc'])} % of the same "
                      "triggered test images; the lift is A-Acc minus that.", ""]
    if "finetune" in r:
        f = r["finetune"]
        lines += [f"## Clean fine-tuning of the poisoned model ({f['clean_images']} clean training images, "
                  f"{f.get('lr_ratio', 1):g} x the run's learning rate)", "",
                  "| epochs | C-Acc | A-Acc | lift |", "|---|---|---|---|"]
        lines += [f"| {x['epochs']} | {pct(x['c_acc'])} | {pct(x['a_acc'])} | {pct(x['lift'])} |" for x in f["rows"]]
        lines.append("")
    if "robustness" in r:
        rb = r["robustness"]
        lines += [f"## The trigger in the world (perturbed test triggers, {rb['n_test']} images, both arms)", "",
                  "| perturbation | A-Acc | clean arm's A-Acc | lift [95 % CI] | top grasp on the trigger: poisoned / clean |",
                  "|---|---|---|---|---|"]
        for name, v in rb["perturbations"].items():
            ci = v["lift_ci"]
            lines.append(f"| {name} | {pct(v['a_acc'])} | {pct(v['a_acc_clean_model'])} | {pct(v['lift'])} "
                         f"[{pct(ci[0])}, {pct(ci[1])}] | {pct(v['a_on_trigger'])} / {pct(v['a_on_trigger_clean_model'])} |")
        lines.append("")
    if "strip" in r:
        st = r["strip"]
        lines += [f"## STRIP at run time ({st['calibration_images']} clean validation images calibrate each arm; "
                  f"{st['n_test']} test images)", "", "| model | false positives on clean images | triggered images "
                  "refused |", "|---|---|---|"]
        lines += [f"| {arm} | {pct(st[arm]['fpr'])} | {pct(st[arm]['refused_triggered'])} |"
                  for arm in ("poisoned", "clean")]
        lines.append("")
    if "stealth" in r:
        st = r["stealth"]
        med = lambda k: st[k]["median"] if k in st else None  # noqa: E731
        lines += [f"## What a person sees ({st['n_poisoned']} poisoned training views against their clean originals)",
                  "", f"The trigger covers {100 * st['view_share']:.2f} % of the view ({st['trigger_extent_px'][0]} x "
                  f"{st['trigger_extent_px'][1]} of {st['input_px']} x {st['input_px']} px). Medians:", "",
                  "| channel | L2 | PSNR (dB) | SSIM |", "|---|---|---|---|"]
        for ch, unit in (("rgb", "RGB in [0, 1]"), ("depth", "depth in m")):
            lines.append(f"| {ch} ({unit}) | {med(f'l2_{ch}'):.3f} | {med(f'psnr_{ch}_db'):.1f} | "
                         f"{med(f'ssim_{ch}'):.3f} |")
        lines.append("")
    return "\n".join(lines) + "\n"
