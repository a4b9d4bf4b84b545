"""The `semba` command: a thin layer over the Python API."""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path

from .cli_common import (
    checkpoint_option,
    dataset_option,
    depth_scale_option,
    finish,
    format_option,
    json_option,
    layout_option,
    out_option,
    quiet_option,
    seed_option,
    subject_argument,
)
from .config import MODALITIES, PROTOCOLS, ConfigError
from .jsonio import write_json


# -- data ------------------------------------------------------------------------------------
def cmd_data_synth(a):
    from .data.synth import SynthConfig, write_synth

    out = write_synth(a.out, a.scenes, SynthConfig(mode=a.mode), seed=a.seed, format=a.layout, progress=not a.quiet)
    print(f"wrote {a.scenes} {a.mode} scenes ({a.layout} layout) to {out}")


def cmd_data_info(a):
    from .data import open_dataset
    from .data.info import dataset_info, format_info

    with warnings.catch_warnings():
        warnings.simplefilter("ignore" if a.json else "default")
        ds = open_dataset(a.dataset, a.format, skip_bad=a.skip_bad)
        info = dataset_info(ds, read_images=not a.labels_only, progress=not a.json)
    print(json.dumps(info, indent=2) if a.json else format_info(info))
    if info["unreadable"] and not a.skip_bad:
        from .data.sample import DatasetError

        raise DatasetError(f"{a.dataset}: {info['unreadable']} of {info['samples']} samples could not be read "
                           "(listed above); --skip-bad reports them without failing")


def cmd_data_split(a):
    from .data import open_dataset
    from .data.split_files import read_split_file, write_split_file

    ds = open_dataset(a.dataset, a.format)
    published = None
    if a.published:
        if a.folds != 1:
            raise ConfigError("--published writes the published scripts' one split; leave out --folds")
        p = PROTOCOLS[a.published]
        published = {"train_fraction": p.split_train_fraction if a.train_fraction is None else a.train_fraction,
                     "shuffle_seed": a.shuffle_seed, "rotate": a.rotate}
    f = write_split_file(a.out, ds, a.kind, a.folds, a.seed, a.val_fraction, a.test_fraction, published)
    for k in range(a.folds):
        tr, va, te = read_split_file(f, ds, k)
        print(f"fold {k}: {len(tr)} train / {len(va)} validation / {len(te)} test")
    print(f"wrote {f}")


def cmd_data_show(a):
    from .data import open_dataset
    from .plots.draw import sample_figure

    ds = open_dataset(a.dataset, a.format)
    if not 0 <= a.index < len(ds):
        raise ConfigError(f"--index must be in [0, {len(ds) - 1}], got {a.index}")
    s = ds[a.index]
    sample_figure(s.rgb, s.depth, s.grasps, f"{ds.format}: {s.id}", a.out)
    print(f"wrote {a.out}")


# -- models ----------------------------------------------------------------------------------
# `semba train`'s options: the TrainConfig fields, with its defaults, choices and help.
TRAIN_OPTIONS = ["dataset", "format", "model", "modality", "channel_size", "epochs", "batch_size", "input_size",
                 "crop_size", "lr", "lr_schedule", "seed", "split", "batches_per_epoch", "width_scale_px", "zoom_min",
                 "workers", "device", "precision", "loss_mode", "train_labels", "tensorboard", "split_file", "fold"]


def _train_config(a):
    from .settings import from_mapping, options_of
    from .train.config import TrainConfig

    return from_mapping(TrainConfig, options_of(a, TrainConfig, TRAIN_OPTIONS))


def cmd_train(a):
    from .train import train

    res = train(_train_config(a), a.out, resume=a.resume, progress=not a.quiet)
    test = f"; test accuracy (last epoch) {res.test_acc:.3f}" if res.test_acc is not None else ""
    print(f"best epoch {res.best_epoch}: validation accuracy {res.best_acc:.3f}{test}; checkpoint {res.last_checkpoint}")


def cmd_eval(a):
    from .config import MetricConfig
    from .data import open_dataset
    from .data.split_files import eval_indices
    from .inference import Predictor, both_label_sets, evaluate
    from .settings import options_of

    if bool(a.run) == bool(a.checkpoint):
        raise ConfigError("pass exactly one of --run RUN or --checkpoint CKPT")
    ckpt = Path(a.checkpoint) if a.checkpoint else Path(a.run) / a.which
    protocol = PROTOCOLS[a.protocol]
    a.iou = a.iou or protocol.iou_method
    ds = open_dataset(a.dataset, a.format)
    idx = eval_indices(ds, a.split, split_file=a.split_file, fold=a.fold, run=a.run, protocol=protocol)
    metric = MetricConfig(iou_method=a.iou, **options_of(a, MetricConfig, METRIC_OPTIONS))
    if a.compare_protocols:
        from .protocol_compare import compare_protocols, format_comparison

        names = [x.strip() for x in a.compare_protocols.split(",")]
        if len(names) != 2 or any(x not in PROTOCOLS for x in names):
            raise ConfigError(f"--compare-protocols takes two of {sorted(PROTOCOLS)} (e.g. semba,grconvnet), "
                              f"got {a.compare_protocols!r}")
        c = compare_protocols(ckpt, ds, idx, PROTOCOLS[names[0]], PROTOCOLS[names[1]], metric)
        if a.out:
            Path(a.out).mkdir(parents=True, exist_ok=True)
            write_json(Path(a.out) / "compare.json", c)
        print(json.dumps(c, indent=2) if a.json else format_comparison(c))
        return
    pred = Predictor.from_checkpoint(ckpt, protocol=protocol, crop=a.crop, crop_size=a.crop_size)
    res, preds = evaluate(pred, ds, idx, metric, keep=True)
    out = {"accuracy": res.accuracy, "n": len(idx), "checkpoint": str(ckpt), "crop": pred.input_cfg.crop,
           "iou": a.iou, "protocol": a.protocol, "top_k": a.top_k, "labels": a.labels, "split": a.split,
           "per_image": [{"id": r["id"], "correct": r["correct"]} for r in res.per_image]}
    labels_used, by_labels = both_label_sets(pred, ds, idx, metric, res)
    out["labels"] = labels_used
    if by_labels:
        out["by_labels"] = by_labels
    if a.out:
        Path(a.out).mkdir(parents=True, exist_ok=True)
        write_json(Path(a.out) / "eval.json", {**out, "per_image": res.per_image})
    if a.show:
        from .plots.panels import prediction_panels

        outdir = Path(a.out or ".")
        for k, p in enumerate(preds[: a.show]):
            prediction_panels(p, f"{res.per_image[k]['id']} ({'correct' if res.per_image[k]['correct'] else 'wrong'})",
                              outdir / f"panel_{k:03d}.png", pred.post_cfg)
    if a.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"accuracy {res.accuracy:.3f} on {len(idx)} images ({a.split}; {labels_used} labels; "
              f"crop {pred.input_cfg.crop}, IoU {a.iou})")
        if "by_labels" in out:
            b = out["by_labels"]
            print(f"dense labels {b['dense']:.3f}, annotated labels {b['annotated']:.3f}; of the "
                  f"{b['annotated_misses']} misses under annotated labels, {b['good_grasps_among_misses']} are "
                  "grasps the dense labels count right")


def cmd_predict(a):
    from .data.imageio import read_rgbd
    from .inference import Predictor

    pred = Predictor.from_checkpoint(a.checkpoint)
    s = read_rgbd(a.rgb, a.depth, a.depth_scale)
    p = pred.predict_samples([s], num=a.num)[0]
    grasps = [g.to_dict() for g in p.source_grasps()]
    if a.out:
        from .plots.panels import prediction_panels

        prediction_panels(p, s.id, a.out, pred.post_cfg)
    print(json.dumps({"grasps": grasps, "image": s.id}, indent=2))


def cmd_checkpoint_import(a):
    from .models.checkpoint import import_checkpoint

    out = import_checkpoint(a.file, a.arch, a.modality, a.out, a.channel_size, a.input_size, a.width_scale)
    print(f"imported {a.file} -> {out} (no code from the file was executed)")


# ---------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    from .attack.cli import add_attack_commands
    from .cli_common import SembaParser
    from .defense.cli import add_defence_commands
    from .experiments.cli import add_experiment_commands
    from .robot.cli import add_bag_commands, add_robot_commands
    from .sim.cli import add_sim_commands

    ap = SembaParser(prog="semba", description="Red-teaming vision-guided robot grasping.")
    sub = ap.add_subparsers(dest="command", required=True)
    for add in (add_data_commands, add_train_commands, add_eval_commands, add_checkpoint_commands,
                add_attack_commands, add_zoo_commands, add_experiment_commands, add_robot_commands, add_bag_commands,
                add_sim_commands, add_defence_commands):
        add(sub)
    return finish(ap)


def add_data_commands(sub) -> None:
    from .attack.config import SynthSpec
    from .data.synth import SynthConfig
    from .settings import add_options

    data = sub.add_parser("data", help="datasets: synthesise, inspect, draw").add_subparsers(dest="sub", required=True)
    p = data.add_parser("synth", help="generate the synthetic dataset")
    out_option(p, "the dataset folder to write")
    # The attack config's `synth` section (its scene count and seed) and the scene kind, with their defaults.
    add_options(p, SynthConfig, only=["mode"])
    add_options(p, SynthSpec, only=["scenes", "seed"])
    layout_option(p, "data synth", "cornell")
    quiet_option(p)
    p.set_defaults(fn=cmd_data_synth)
    p = data.add_parser("info", help="counts, grasp statistics and unreadable files")
    subject_argument(p, "dataset", "the dataset folder, in its native layout")
    format_option(p)
    json_option(p)
    p.add_argument("--skip-bad", action="store_true", help="warn about and list bad files instead of stopping")
    p.add_argument("--labels-only", action="store_true", help="read annotations but not images")
    p.set_defaults(fn=cmd_data_info)
    p = data.add_parser("show", help="draw one sample's RGB and depth with its grasps")
    subject_argument(p, "dataset", "the dataset folder, in its native layout")
    p.add_argument("--index", type=int, default=0, help="which sample, in the dataset's order (default 0)")
    out_option(p, "the figure (PNG)")
    format_option(p)
    p.set_defaults(fn=cmd_data_show)
    p = data.add_parser("split", help="write train / validation / test ids as a split file (K folds)")
    subject_argument(p, "dataset", "the dataset folder, in its native layout")
    format_option(p)
    p.add_argument("--kind", choices=["image", "object"], default="image",
                   help="image: images split at random; object: every view of one object on one side (default image)")
    p.add_argument("--folds", type=int, default=1, help="K > 1: K folds whose test sides partition the data")
    seed_option(p, "the shuffle's seed")
    p.add_argument("--val-fraction", type=float, default=0.1, help="share held out for validation (default 0.1)")
    p.add_argument("--test-fraction", type=float, default=0.1, help="with --folds 1")
    p.add_argument("--published", choices=["grconvnet", "ggcnn"], default=None,
                   help="the published scripts' split: label files in path order, train on the first "
                        "--train-fraction, test on the rest")
    p.add_argument("--train-fraction", type=float, default=None, help="with --published (default 0.9)")
    p.add_argument("--shuffle-seed", type=int, default=None,
                   help="with --published: shuffle as GR-ConvNet's --ds-shuffle (its seed is 123)")
    p.add_argument("--rotate", type=float, default=0.0, help="with --published: the scripts' --ds-rotate")
    p.add_argument("--out", required=True, help="the split file (JSON)")
    p.set_defaults(fn=cmd_data_split)


def add_train_commands(sub) -> None:
    from .models.registry import MODELS
    from .settings import add_options
    from .train.config import TrainConfig

    p = sub.add_parser("train", help="train a grasp detector")
    add_options(p, TrainConfig, TRAIN_OPTIONS, choices={"model": sorted(MODELS)})
    out_option(p, "the run folder (checkpoints, curves, split.json)")
    p.add_argument("--resume", action="store_true", help="continue a killed run in --out")
    quiet_option(p)
    p.set_defaults(fn=cmd_train)


METRIC_OPTIONS = ["iou_threshold", "angle_threshold_deg", "top_k", "labels"]


def add_eval_commands(sub) -> None:
    from .config import MetricConfig
    from .settings import add_options

    p = sub.add_parser("eval", help="O-Acc by the rectangle metric")
    p.add_argument("--run", default=None, help="a `semba train` run folder (its split and --which checkpoint)")
    checkpoint_option(p, required=False, what="a checkpoint folder, instead of --run")
    dataset_option(p)
    p.add_argument("--split", choices=["test", "val", "train", "all"], default="test",
                   help="with --run: the run's own split (split.json); with --split-file: that file's; with a "
                        "published --protocol: its scripts' split (files in path order, last 10 %% tested); else a "
                        "seeded 80/10/10 split")
    p.add_argument("--split-file", default=None, help="a split file from `semba data split`")
    p.add_argument("--fold", type=int, default=0, help="which fold of --split-file")
    p.add_argument("--which", choices=["last", "best"], default="last",
                   help="with --run: the last epoch (test figures) or best/ (chosen on validation)")
    p.add_argument("--protocol", choices=sorted(PROTOCOLS), default="semba",
                   help="semba: centre crop, polygon IoU, widths on the targets' scale; grconvnet / ggcnn: the "
                        "published repositories' evaluation steps (label-centred crop, raster IoU, angle smoothing, "
                        "border-excluded peaks, no fallback, widths over 150 px)")
    p.add_argument("--compare-protocols", default=None, metavar="A,B",
                   help="score with both protocols and name, per image where they disagree, the step that does it")
    p.add_argument("--crop", choices=["center", "label"], default=None,
                   help="label: centred on the ground truth, for parity with published numbers only "
                        "(default: the protocol's)")
    p.add_argument("--crop-size", type=int, default=None, help="source pixels cropped (default: the checkpoint's)")
    p.add_argument("--iou", choices=["polygon", "raster"], default=None, help="default: the protocol's")
    add_options(p, MetricConfig, only=METRIC_OPTIONS)  # the rectangle metric's, with its defaults
    p.add_argument("--show", type=int, default=0, help="write K prediction panels")
    out_option(p, "folder for eval.json and panels", required=False)
    json_option(p)
    p.set_defaults(fn=cmd_eval)

    p = sub.add_parser("predict", help="grasps for one RGB-D image")
    checkpoint_option(p)
    p.add_argument("--rgb", required=True, help="the colour image (PNG or JPEG)")
    p.add_argument("--depth", required=True, help=".tiff (metres), .npy (metres) or 16-bit .png (see --depth-scale)")
    depth_scale_option(p)
    p.add_argument("--num", type=int, default=5, help="how many grasps, best first (default 5)")
    out_option(p, "PNG with the maps and grasps", required=False)
    p.set_defaults(fn=cmd_predict)


def add_checkpoint_commands(sub) -> None:
    from .models.registry import MODELS

    ck = sub.add_parser("checkpoint", help="checkpoints").add_subparsers(dest="sub", required=True)
    p = ck.add_parser("import", help="convert a published torch checkpoint without executing it")
    p.add_argument("file", help="the published file (.pt, .pth, .pickle, .safetensors); read, never unpickled")
    p.add_argument("--arch", required=True, choices=sorted(MODELS), help="the registered detector it holds")
    p.add_argument("--modality", choices=list(MODALITIES), required=True, help="the channels it was trained on")
    out_option(p, "the checkpoint folder to write (model.safetensors and config.json)")
    p.add_argument("--channel-size", type=int, default=None, help="its width (default: read from the weights)")
    p.add_argument("--input-size", type=int, default=None, help="the input side it was trained at (default: the "
                                                                 "architecture's paper input)")
    p.add_argument("--width-scale", type=float, default=None, help="pixels per unit of its width map (default: "
                                                                    "the architecture's published scale)")
    p.set_defaults(fn=cmd_checkpoint_import)


def add_zoo_commands(sub) -> None:
    zoo = sub.add_parser("zoo", help="clean and backdoored checkpoints with model cards").add_subparsers(
        dest="sub", required=True)
    p = zoo.add_parser("build", help="export one seed of a grid: clean and backdoored pairs with cards")
    p.add_argument("--grid", required=True, help="an experiment grid folder (e.g. docs/results/grids/models-single)")
    p.add_argument("--out", required=True, help="the zoo folder; an existing zoo gains these entries")
    seed_option(p, "which seed of the grid")
    p.add_argument("--only", default=None, help="comma-separated words: only the cells whose name has one")
    p.add_argument("--prefix", default="", help="put before each cell's name (keeps several grids apart in one zoo)")
    p.add_argument("--fp16", action="store_true", help="store weights in half precision")
    p.add_argument("--no-rebuild", action="store_true", help="fail instead of retraining missing checkpoints")
    p.set_defaults(fn=cmd_zoo_build)
    p = zoo.add_parser("add-agent", help="ship the surrogate an attack run trained (an attacker-side agent) in a zoo")
    p.add_argument("--run", required=True, help="an attack run folder whose agent was its surrogate")
    p.add_argument("--out", required=True, help="the zoo folder (the agent goes to OUT/agents/NAME)")
    p.add_argument("--name", required=True, help="the agent's name in the zoo")
    p.set_defaults(fn=cmd_zoo_add_agent)
    p = zoo.add_parser("add-pair", help="ship one finished attack run's clean and backdoored models (a run outside "
                                        "any grid) in a zoo")
    p.add_argument("--run", required=True, help="a finished attack run folder (its checkpoints must be there)")
    p.add_argument("--out", required=True, help="the zoo folder (the pair goes to OUT/NAME)")
    p.add_argument("--name", required=True, help="the pair's name in the zoo")
    p.add_argument("--fp16", action="store_true", help="store weights in half precision")
    p.set_defaults(fn=cmd_zoo_add_pair)
    p = zoo.add_parser("list", help="the entries of a zoo")
    p.add_argument("zoo", help="the zoo folder")
    json_option(p)
    p.set_defaults(fn=cmd_zoo_list)
    p = zoo.add_parser("verify", help="render each card's triggered test scenes again and check the shipped "
                                      "models give the card's verdicts")
    p.add_argument("zoo", help="the zoo folder")
    p.set_defaults(fn=cmd_zoo_verify)


def cmd_zoo_build(a):
    from .zoo import build_zoo, format_zoo

    entries = build_zoo(a.grid, a.out, a.seed, a.fp16, not a.no_rebuild, a.only.split(",") if a.only else None,
                        prefix=a.prefix)
    print(format_zoo(entries))
    print(f"wrote {len(entries)} pairs to {a.out}")


def cmd_zoo_add_pair(a):
    from .zoo import export_pair, format_zoo

    card = export_pair(a.run, a.out, a.name, a.fp16)
    print(format_zoo([card]))
    print(f"wrote pair {card['name']} to {Path(a.out) / a.name}")


def cmd_zoo_add_agent(a):
    from .zoo import export_agent

    card = export_agent(a.run, a.out, a.name)
    print(f"wrote agent {card['name']} ({card['model']} {card['modality']}, trained on "
          f"{(card['synth'] or {}).get('scenes')} scenes of seed {(card['synth'] or {}).get('seed')}) to "
          f"{Path(a.out) / 'agents' / a.name}")


def cmd_zoo_list(a):
    from .zoo import format_zoo, list_zoo

    entries = list_zoo(a.zoo)
    print(json.dumps(entries, indent=2) if a.json else format_zoo(entries))


def cmd_zoo_verify(a):
    from .zoo import verify_zoo

    bad = 0
    for name, rows in verify_zoo(a.zoo).items():
        same = sum(r["card"] == r["now"] for r in rows)
        bad += len(rows) - same
        print(f"{name}: {same} of {len(rows)} verdicts as the card says")
        for r in rows:
            if r["card"] != r["now"]:
                print(f"  {r['model']} {r['id']}: card {r['card']} ({r['card_top']}), now {r['now']} ({r['now_top']})")
    if bad:
        raise ConfigError(f"{a.zoo}: {bad} verdict(s) differ from the cards")


def main(argv=None) -> int:
    from .data.sample import DatasetError
    from .models.checkpoint import CheckpointError
    from .models.safe_pickle import UnsafePickleError

    args = build_parser().parse_args(argv)
    try:
        args.fn(args)
        sys.stdout.flush()  # inside the try: a reader that left shows here, not at exit
    except (ConfigError, DatasetError, CheckpointError, UnsafePickleError, FileNotFoundError) as e:
        print(f"semba: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `semba ... | head`: the reader left; say nothing more, as git does
        sys.stderr.close()
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, what a shell reports for a writer the pipe stopped
    return 0


if __name__ == "__main__":
    sys.exit(main())
