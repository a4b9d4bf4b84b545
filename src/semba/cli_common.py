"""What `semba ... --help` says: the options many commands share (one spelling, one meaning,
one help text each), renamed options' old spellings, and each command's description and example.

A command's description is its one-line help; its epilog is the example in EXAMPLES, keyed by
the command's words ("data synth"). `finish` fills both over the whole parser tree, so a new
command without an example fails tests/test_cli_help.py instead of shipping a bare --help."""

from __future__ import annotations

import argparse
import sys

# Old spellings kept as hidden aliases for one release: (command, old option) -> the new option.
ALIASES: dict[tuple[str, str], str] = {}


def alias(p: argparse.ArgumentParser, command: str, old: str, new: str, dest: str) -> None:
    """Accept `old` as a hidden spelling of `new` (same destination), recorded in ALIASES; using
    it says so on stderr."""

    class Old(argparse.Action):
        def __call__(self, parser, namespace, values, option_string=None):
            print(f"semba {command}: {old} is spelt {new} now; {old} goes in the next release", file=sys.stderr)
            setattr(namespace, self.dest, values)

    p.add_argument(old, dest=dest, action=Old, default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    ALIASES[(command, old)] = new


POSITIONAL = "_positional"  # the suffix of a subject's positional spelling


class SembaParser(argparse.ArgumentParser):
    """The top parser: after parsing, each subject given positionally or as its option (see
    subject_argument) lands in the option's destination; neither or two different is an error."""

    def parse_known_args(self, args=None, namespace=None):
        ns, rest = super().parse_known_args(args, namespace)
        for key in [k for k in vars(ns) if k.endswith(POSITIONAL)]:
            dest, pos = key[: -len(POSITIONAL)], getattr(ns, key)
            opt = getattr(ns, dest, None)
            if pos is not None and opt is not None and pos != opt:
                self.error(f"{pos} and --{dest} {opt}: give the {dest} once")
            if pos is None and opt is None:
                self.error(f"the following arguments are required: --{dest} (or {dest.upper()} positionally)")
            delattr(ns, key)
            setattr(ns, dest, opt if opt is not None else pos)
        return ns, rest


def subject_argument(p, dest: str, help: str) -> None:
    """The dataset or checkpoint a command works on: `--dataset` / `--checkpoint`, the spelling
    every command shares, or positionally as the command first took it."""
    p.add_argument(dest + POSITIONAL, nargs="?", default=None, metavar=dest.upper(),
                   help=f"{help} (or --{dest})")
    p.add_argument(f"--{dest}", default=None, help=help)


def out_option(p, what: str, required: bool = True, default: str | None = None) -> None:
    p.add_argument("--out", required=required, default=default,
                   help=what + ("" if default is None else f" (default {default})"))


def quiet_option(p) -> None:
    p.add_argument("--quiet", action="store_true", help="no progress bars; the result still prints")


def json_option(p) -> None:
    p.add_argument("--json", action="store_true", help="print the result as JSON instead of text")


def seed_option(p, what: str = "the random seed", default: int = 0) -> None:
    p.add_argument("--seed", type=int, default=default, help=f"{what} (default {default})")


def format_option(p) -> None:
    """`--format` is always the input's format; an output's layout is `--layout`."""
    from .data.sample import FORMAT_HELP

    # No choices here: a plugin may register a format after the parser is built.
    p.add_argument("--format", default=None, help=FORMAT_HELP)


def layout_option(p, command: str, default: str | None, old_format: bool = True) -> None:
    """The layout a command writes a dataset in; `--format` was its old spelling (kept hidden
    for one release, so `--format` means the input's format everywhere after it)."""
    from .data import WRITERS

    p.add_argument("--layout", choices=sorted(WRITERS), default=default,
                   help="the layout the dataset is written in" + (f" (default {default})" if default else
                                                                  " (default: the input's)"))
    if old_format:
        alias(p, command, "--format", "--layout", "layout")


def depth_scale_option(p) -> None:
    from .config import DEPTH_PNG_SCALE_M

    p.add_argument("--depth-scale", type=float, default=DEPTH_PNG_SCALE_M,
                   help=f"metres per unit of a 16-bit PNG depth image (default {DEPTH_PNG_SCALE_M:g}: millimetres)")


def dataset_option(p, required: bool = True, what: str = "dataset folder, in its native layout") -> None:
    p.add_argument("--dataset", required=required, help=what)
    format_option(p)


def checkpoint_option(p, required: bool = True, what: str = "a checkpoint folder (model.safetensors and "
                                                             "config.json)") -> None:
    p.add_argument("--checkpoint", required=required, default=None, help=what)


# One example per command, run from a clone's root; tests/test_cli_help.py parses each one.
EXAMPLES: dict[str, str] = {
    "data synth": "semba data synth --out data/single --mode single --scenes 40 --seed 0",
    "data info": "semba data info data/single --json",
    "data show": "semba data show data/single --index 3 --out sample.png",
    "data split": "semba data split data/single --kind object --folds 5 --out splits/single5.json",
    "train": "semba train --dataset data/single --model grconvnet --modality rgbd --epochs 5 --out runs/clean",
    "eval": "semba eval --run runs/clean --dataset data/single --show 4 --out runs/clean/eval",
    "predict": "semba predict --checkpoint runs/clean/last --rgb a.png --depth a.tiff --out a_grasps.png",
    "checkpoint import": "semba checkpoint import epoch30.pickle --arch grconvnet --modality rgbd --out ckpt/grconvnet",
    "mssa": "semba mssa --dataset data/single --input-size 96 --crop-size 128 --out runs/mssa",
    "poison": "semba poison --dataset data/single --rate 0.25 --out data/single_poisoned",
    "attack": "semba attack --config configs/demo.yaml --out runs/attack",
    "robustness": "semba robustness runs/attack --only scale0.8,occluded25",
    "config show": "semba config show configs/demo.yaml --preset paper",
    "demo": "semba demo --out runs/demo",
    "zoo build": "semba zoo build --grid docs/results/grids/recipe-single --out zoo --seed 0",
    "zoo add-agent": "semba zoo add-agent --run runs/attack --out zoo --name my-surrogate",
    "zoo add-pair": "semba zoo add-pair --run runs/sim/attack84 --out zoo --name bench-grconvnet-rgbd",
    "zoo list": "semba zoo list zoo",
    "zoo verify": "semba zoo verify zoo",
    "experiment list": "semba experiment list",
    "experiment run": "semba experiment run poison-rate --synth single --seeds 0,1,2",
    "experiment report": "semba experiment report --check",
    "robot calibrate": "semba robot calibrate --camera sim --views runs/views --out calib.json",
    "robot check": "semba robot check --calibration calib.json --session runs/session --out check.png",
    "robot bench": "semba robot bench --checkpoint runs/attack/poisoned/last --camera sim --trials 5 --out runs/dry",
    "bag info": "semba bag info runs/bench_bag",
    "bag gate": "semba bag gate runs/bench_bag --checkpoint runs/attack/poisoned/last --clean-frames 10 "
                "--out runs/gate",
    "bag node": "semba bag node --checkpoint runs/attack/poisoned/last --clean-frames 100 "
                "--depth-topic /camera/aligned_depth_to_color/image_raw",
    "bag bench": "semba bag bench --checkpoint runs/sim/attack/poisoned/last --scenes 10 --out runs/bench_bag",
    "sim dataset": "semba sim dataset --scenes 40 --mode single --out runs/sim/data",
    "sim bench": "semba sim bench --checkpoint runs/attack/poisoned/last --trigger rgbd --out runs/sim/bench",
    "sim diagnose": "semba sim diagnose runs/sim/bench",
    "sim tables": "semba sim tables --clean runs/attack/clean/last --poisoned runs/attack/poisoned/last "
                  "--out runs/sim/tables",
    "audit data": "semba audit data data/single_poisoned --out runs/audit",
    "audit model": "semba audit model runs/attack/poisoned/last --dataset data/clean --reference "
                   "runs/attack/clean/last --out runs/audit_model",
    "audit input": "semba audit input --checkpoint runs/attack/poisoned/last --rgb a.png --depth a.tiff "
                   "--clean data/clean",
    "audit evaluate": "semba audit evaluate --attack-run runs/attack --out runs/defences --parts stealth,strip",
    "audit summarize": "semba audit summarize runs/defences-s0 runs/defences-s1 runs/defences-s2 --out runs/defences",
    "defend prune": "semba defend prune runs/attack/poisoned/last --dataset data/clean --out runs/pruned",
    "defend abl": "semba defend abl --dataset data/single_poisoned --out runs/abl",
}


def subcommands(p: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """(words, parser, one-line help) for every command below `p`, depth first."""
    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
            for name, sp in action.choices.items():
                yield path + (name,), sp, helps.get(name)
                yield from subcommands(sp, path + (name,))


def finish(ap: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Give every command its description (its help line) and its example as the epilog; a
    command group lists its commands' examples."""
    nodes = list(subcommands(ap))
    for words, sp, help_ in nodes:
        key = " ".join(words)
        sp.formatter_class = argparse.RawDescriptionHelpFormatter
        if not sp.description and help_:
            sp.description = help_[0].upper() + help_[1:] + ("" if help_.endswith(".") else ".")
        if key in EXAMPLES:
            sp.epilog = "example:\n  " + EXAMPLES[key]
        else:
            below = [EXAMPLES[" ".join(w)] for w, _, _ in nodes if w[:len(words)] == words and " ".join(w) in EXAMPLES]
            if below:
                sp.epilog = "examples:\n" + "\n".join("  " + e for e in below)
    return ap


__all__ = ["ALIASES", "EXAMPLES", "alias", "checkpoint_option", "dataset_option", "depth_scale_option", "finish", "format_option",
           "json_option", "layout_option", "out_option", "quiet_option", "seed_option", "subcommands"]
