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

    ds = open_dataset(a.dataset, a.format)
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
        from ..settings import from_mapping, load_preset
        from ..train import TrainConfig
        from .mitigation import AntiBackdoorLearning

        # The defender's model trains as the victim would (the preset's recipe); options given override it.
        given = {k: v for k, v in (("model", a.model), ("channel_size", a.channel_size), ("epochs", a.epochs),
                                   ("input_size", a.input_size), ("crop_size", a.crop_size),
                                   ("loss_mode", a.loss)) if v is not None}
        tc = from_mapping(TrainConfig, {**load_preset(a.preset).get("train", {}), **given, "seed": a.seed}, "train")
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


def cmd_audit_summarize(a) -> None:
    from .summary import markdown, write_summary

    print(markdown(write_summary(a.evaluations, a.out)))


def add_defence_commands(sub) -> None:
    from ..cli_common import dataset_option, depth_scale_option, format_option, out_option, quiet_option, subject_argument
    from ..settings import add_options
    from .config import DefenceEvaluationConfig
    from .data_audit import DataAudit
    from .input_audit import StripGate
    from .model_audit import TriggerInversion

    au = sub.add_parser("audit", help="audit data, a checkpoint, or one input for a backdoor").add_subparsers(
        dest="sub", required=True)
    p = au.add_parser("data", help="rank training images by how likely they are poisoned")
    subject_argument(p, "dataset", "the suspect dataset folder, in its native layout")
    format_option(p)
    out_option(p, "the audit folder (ranking, flags, thumbnails)")
    p.add_argument("--reference", default=None, help="clean data of the same kind (thresholds come from it)")
    p.add_argument("--reference-mode", choices=["single", "clutter"], default="clutter",
                   help="without --reference: the kind of synthetic clean scenes generated as the reference "
                        "(default clutter)")
    p.add_argument("--reference-scenes", type=int, default=300,
                   help="without --reference: how many such scenes (default 300)")
    p.add_argument("--checkpoint", default=None, help="a model trained on the data (enables the spectral audit)")
    add_options(p, DataAudit)  # the audit's declared parameters (--methods patch,spectral), with its defaults
    p.add_argument("--top", type=int, default=10, help="thumbnails of the N most suspect images (default 10)")
    quiet_option(p)
    p.set_defaults(fn=cmd_audit_data)
    p = au.add_parser("model", help="trigger inversion on the quality map against a clean reference model")
    subject_argument(p, "checkpoint", "the suspect checkpoint folder")
    dataset_option(p, what="clean images")
    p.add_argument("--reference", required=True, help="a checkpoint trained on clean data")
    out_option(p, "the audit folder (inverted triggers, scores)")
    add_options(p, TriggerInversion)  # the defence's declared parameters, with its defaults
    quiet_option(p)
    p.set_defaults(fn=cmd_audit_model)
    p = au.add_parser("input", help="run-time gate: refuse a scene whose top grasp stays pinned under blending")
    p.add_argument("--checkpoint", required=True, help="the detector whose input is gated")
    p.add_argument("--rgb", required=True, help="the scene's colour image")
    p.add_argument("--depth", required=True, help="the scene's depth (.tiff or .npy in metres, or a 16-bit .png)")
    p.add_argument("--clean", required=True, help="clean scenes to blend with and to set the threshold")
    depth_scale_option(p)
    add_options(p, StripGate)
    p.set_defaults(fn=cmd_audit_input)

    p = au.add_parser("evaluate", help="measure every defence against a finished `semba attack` run")
    p.add_argument("--attack-run", required=True, help="a finished `semba attack` run folder")
    out_option(p, "the evaluation folder (evaluation.json, evaluation.md; resumable)")
    p.add_argument("--parts", default="data,model,mitigation",
                   help="comma-separated: data, model, mitigation, finetune (clean fine-tuning of the poisoned "
                        "model), stealth (poisoned views against clean ones), strip (STRIP on both arms), robustness "
                        "(the lift on perturbed test triggers)")
    add_options(p, DefenceEvaluationConfig)  # how the defences are measured, with its defaults
    p.add_argument("--model-epochs", type=int, default=None, help="their epochs (default: the run's)")
    p.add_argument("--reference", default=None, help="clean data of the same kind for the data audit's thresholds")
    p.add_argument("--clean-models", nargs="+", default=None, metavar="TRAIN_RUN",
                   help="model audit on these finished clean training runs instead of training --models here")
    p.add_argument("--poisoned-runs", nargs="+", default=None, metavar="ATTACK_RUN",
                   help="... and on these finished attack runs' poisoned models (e.g. a grid's runs)")
    quiet_option(p)
    p.set_defaults(fn=cmd_audit_evaluate)
    p = au.add_parser("summarize", help="fold several seeds' `semba audit evaluate` folders into one table")
    p.add_argument("evaluations", nargs="+", metavar="EVALUATION", help="finished evaluation folders, one per seed")
    out_option(p, "the summary folder (summary.json, summary.md, lift.png)")
    p.set_defaults(fn=cmd_audit_summarize)

    add_defend_commands(sub)


def add_defend_commands(sub) -> None:
    from ..cli_common import dataset_option, out_option, quiet_option, subject_argument
    from ..settings import add_options, preset_names
    from .mitigation import AntiBackdoorLearning, FinePruning

    de = sub.add_parser("defend", help="repair a backdoored detector").add_subparsers(dest="method", required=True)
    p = de.add_parser("prune", help="fine-pruning: cut dormant channels, fine-tune on clean data")
    subject_argument(p, "checkpoint", "the backdoored checkpoint folder")
    dataset_option(p, what="clean data the defender trusts")
    add_options(p, FinePruning)
    q = de.add_parser("abl", help="anti-backdoor learning: isolate fast-learned images, unlearn them")
    add_options(q, AntiBackdoorLearning)
    for r in (p, q):
        out_option(r, "the folder the repaired checkpoint is written to")
        quiet_option(r)
        r.set_defaults(fn=cmd_defend)
    dataset_option(q, what="the suspect training data")
    # ABL trains its own model on the suspect data, as the victim would: the preset's recipe unless overridden.
    q.add_argument("--preset", choices=preset_names(), default="cpu",
                   help="the training recipe of the model ABL trains (default cpu, the victims' preset)")
    q.add_argument("--model", default=None, help="the detector (default: the preset's)")
    q.add_argument("--channel-size", type=int, default=None, help="its width (default: the preset's)")
    q.add_argument("--epochs", type=int, default=None, help="training epochs (default: the preset's)")
    q.add_argument("--input-size", type=int, default=None, help="input side, px (default: the preset's)")
    q.add_argument("--crop-size", type=int, default=None, help="source pixels cropped (default: the preset's)")
    q.add_argument("--loss", choices=list(LOSS_MODES), default=None, help="loss mode (default: the preset's)")
