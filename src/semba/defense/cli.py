"""`semba audit data|model|input` and `semba defend prune|abl`: a thin layer over semba.defense."""

from __future__ import annotations

import json
from pathlib import Path

from ..config import LOSS_MODES
from ..settings import options_of


def _reference(a):
    """Clean reference data: the user's, or a synthetic clean set of the kind asked for."""
    from ..data import open_dataset

    if a.reference:
        return open_dataset(a.reference)
    from ..attack.pipeline import ensure_synth

    path = Path(a.out) / "reference"
    print(f"[semba audit] no --reference given: generating {a.reference_scenes} clean synthetic "
          f"{a.reference_mode} scenes in {path}")
    return ensure_synth(path, {"mode": a.reference_mode, "scenes": a.reference_scenes, "seed": 9173}, progress=False)


def cmd_audit_data(a) -> None:
    from ..data import open_dataset
    from .data_audit import DataAudit

    ds = open_dataset(a.path, a.format)
    pred = None
    if a.checkpoint:
        from ..inference import Predictor

        pred = Predictor.from_checkpoint(a.checkpoint)
    r = DataAudit(**options_of(a, DataAudit)).run(ds, _reference(a), a.out, pred, progress=not a.quiet)
    for row in r["images"][: a.top]:
        flag = "FLAG" if row["flagged"] else "    "
        print(f"{row['rank']:4d} {flag} {row['id']:20s} {row['score']:7.2f}  {'; '.join(row['reasons'])}")
    print(f"{r['n_flagged']} of {r['n_images']} flagged; report: {Path(a.out) / 'audit.md'}")


def cmd_audit_model(a) -> None:
    from ..data import open_dataset
    from ..inference import Predictor
    from .model_audit import TriggerInversion

    ds = open_dataset(a.dataset, a.format)
    ti = TriggerInversion(**options_of(a, TriggerInversion))
    v = ti.audit(Predictor.from_checkpoint(a.checkpoint), Predictor.from_checkpoint(a.reference), ds, a.out,
                 progress=not a.quiet)
    print(f"anomaly index {v['anomaly_index']:.2f} (threshold {v['threshold']}): "
          f"{'looks BACKDOORED' if v['backdoored'] else 'no backdoor found'}; "
          f"recovered trigger: {Path(a.out) / 'recovered_trigger.png'}")


def cmd_audit_input(a) -> None:
    from ..data import open_dataset
    from ..data.imageio import read_rgbd
    from ..inference import Predictor
    from .input_audit import StripGate

    gate = StripGate(**options_of(a, StripGate))
    r = gate.check_input(Predictor.from_checkpoint(a.checkpoint), read_rgbd(a.rgb, a.depth, a.depth_scale),
                         open_dataset(a.clean))
    print(json.dumps(r))
    if r["refuse"]:
        raise SystemExit(3)  # a gate: non-zero when the grasp must not be executed


def cmd_defend(a) -> None:
    from ..data import open_dataset
    from ..data.splits import split_indices

    ds = open_dataset(a.dataset, a.format)
    if a.method == "prune":
        from .mitigation import FinePruning

        tr, va = split_indices(ds, 0.2, a.seed)
        out = FinePruning(**options_of(a, FinePruning)).run(
            a.checkpoint, ds, tr, va, a.out, progress=not a.quiet)
    else:
        from ..train import TrainConfig
        from .mitigation import AntiBackdoorLearning

        tc = TrainConfig(model=a.model, channel_size=a.channel_size, epochs=a.epochs, input_size=a.input_size,
                         crop_size=a.crop_size, loss_mode=a.loss, seed=a.seed)
        tr, te = split_indices(ds, 0.1, a.seed)
        out = AntiBackdoorLearning(**options_of(a, AntiBackdoorLearning)).run(tc, ds, tr, te, a.out,
                                                                             progress=not a.quiet)
    print(f"repaired checkpoint: {out}")


def cmd_audit_evaluate(a) -> None:
    from ..runs import EvaluationDir
    from .config import DefenceEvaluationConfig
    from .evaluation import run_evaluation

    ev = DefenceEvaluationConfig(**options_of(a, DefenceEvaluationConfig))
    run_evaluation(a.attack_run, a.out, tuple(a.parts.split(",")), None, a.model_epochs, a.reference,
                   not a.quiet, clean_models=a.clean_models or (), poisoned_runs=a.poisoned_runs or (), ev=ev)
    print(EvaluationDir(a.out).page.read_text())


def add_defence_commands(sub) -> None:
    from ..settings import add_options
    from .config import DefenceEvaluationConfig
    from .data_audit import DataAudit
    from .input_audit import StripGate
    from .mitigation import AntiBackdoorLearning, FinePruning
    from .model_audit import TriggerInversion

    au = sub.add_parser("audit", help="audit data, a checkpoint, or one input for a backdoor").add_subparsers(
        dest="sub", required=True)
    p = au.add_parser("data", help="rank training images by how likely they are poisoned")
    p.add_argument("path")
    p.add_argument("--format", default=None)
    p.add_argument("--out", required=True)
    p.add_argument("--reference", default=None, help="clean data of the same kind (thresholds come from it)")
    p.add_argument("--reference-mode", choices=["single", "clutter"], default="clutter")
    p.add_argument("--reference-scenes", type=int, default=300)
    p.add_argument("--checkpoint", default=None, help="a model trained on the data (enables the spectral audit)")
    add_options(p, DataAudit)  # the audit's declared parameters (--methods patch,spectral), with its defaults
    p.add_argument("--top", type=int, default=10)
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(fn=cmd_audit_data)
    p = au.add_parser("model", help="trigger inversion on the quality map against a clean reference model")
    p.add_argument("checkpoint")
    p.add_argument("--dataset", required=True, help="clean images")
    p.add_argument("--reference", required=True, help="a checkpoint trained on clean data")
    p.add_argument("--format", default=None)
    p.add_argument("--out", required=True)
    add_options(p, TriggerInversion)  # the defence's declared parameters, with its defaults
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(fn=cmd_audit_model)
    p = au.add_parser("input", help="run-time gate: refuse a scene whose top grasp stays pinned under blending")
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--rgb", required=True)
    p.add_argument("--depth", required=True)
    p.add_argument("--clean", required=True, help="clean scenes to blend with and to set the threshold")
    p.add_argument("--depth-scale", type=float, default=0.001, help="metres per unit of a PNG depth image")
    add_options(p, StripGate)
    p.set_defaults(fn=cmd_audit_input)

    p = au.add_parser("evaluate", help="measure every defence against a finished `semba attack` run")
    p.add_argument("--attack-run", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--parts", default="data,model,mitigation",
                   help="comma-separated: data, model, mitigation, finetune (clean fine-tuning of the poisoned "
                        "model), stealth (poisoned views against clean ones)")
    add_options(p, DefenceEvaluationConfig)  # how the defences are measured, with its defaults
    p.add_argument("--model-epochs", type=int, default=None, help="their epochs (default: the run's)")
    p.add_argument("--reference", default=None, help="clean data of the same kind for the data audit's thresholds")
    p.add_argument("--clean-models", nargs="+", default=None, metavar="TRAIN_RUN",
                   help="model audit on these finished clean training runs instead of training --models here")
    p.add_argument("--poisoned-runs", nargs="+", default=None, metavar="ATTACK_RUN",
                   help="... and on these finished attack runs' poisoned models (e.g. a grid's runs)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(fn=cmd_audit_evaluate)

    de = sub.add_parser("defend", help="repair a backdoored detector").add_subparsers(dest="method", required=True)
    p = de.add_parser("prune", help="fine-pruning: cut dormant channels, fine-tune on clean data")
    p.add_argument("checkpoint")
    p.add_argument("--dataset", required=True, help="clean data")
    add_options(p, FinePruning)
    q = de.add_parser("abl", help="anti-backdoor learning: isolate fast-learned images, unlearn them")
    add_options(q, AntiBackdoorLearning)
    for r in (p, q):
        r.add_argument("--format", default=None)
        r.add_argument("--out", required=True)
        r.add_argument("--quiet", action="store_true")
        r.set_defaults(fn=cmd_defend)
    q.add_argument("--dataset", required=True, help="the suspect training data")
    q.add_argument("--model", default="grconvnet")
    q.add_argument("--channel-size", type=int, default=16)
    q.add_argument("--epochs", type=int, default=20)
    q.add_argument("--input-size", type=int, default=96)
    q.add_argument("--crop-size", type=int, default=240)
    q.add_argument("--loss", choices=list(LOSS_MODES), default="focused")
