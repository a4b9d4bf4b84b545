"""The paper's Section IV experiments, each a grid of attack runs (SPEC 7).

An experiment expands into `RunSpec`s: overrides on one base attack config, the row
labels of its table, and the paper's numbers for that row. The runner (runner.py)
executes them; nothing here trains anything.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ..config import ConfigError
from ..models.registry import MODELS
from . import paper

MODALITIES = ("rgbd", "rgb", "d")
METRIC_NAMES = {"o_acc": "O-Acc", "c_acc": "C-Acc", "a_acc": "A-Acc", "average_a_acc": "Average A-Acc"}


@dataclass(frozen=True)
class Context:
    """What an experiment needs to know about where it runs."""

    dataset_kind: str  # single | clutter (synthetic), or cornell | jacquard | ocid | cbrgd | rectfolder
    poison_rate: float  # the paper's rate for this kind of data

    @property
    def paper_kind(self) -> str:
        return {"single": "cornell", "clutter": "ocid"}.get(self.dataset_kind, self.dataset_kind)


@dataclass(frozen=True)
class RunSpec:
    name: str  # folder name inside the experiment's runs/
    overrides: dict  # on top of the base attack config
    row: dict  # table row labels, e.g. {"model": "grconvnet", "modality": "rgbd"}
    paper: dict = field(default_factory=dict)  # metric -> the paper's value (percent)
    seed: int | None = None  # set by a seeded grid; the name then ends in -s<seed>

    @property
    def cell(self) -> str:
        """The table cell this run belongs to: its name without the seed."""
        return self.name if self.seed is None else self.name.rsplit("-s", 1)[0]


@dataclass(frozen=True)
class Experiment:
    name: str
    title: str
    paper_ref: str
    metrics: tuple[str, ...]
    expand: Callable[[Context], list[RunSpec]]
    figure: str = "bars"  # bars | rates (Fig. 10 curves too) | mssa (no attack runs) | clean (clean models only)
    paper_data: str | None = None  # the dataset the paper's table is for (None: the one matching ours)

    def paper_dataset(self, ctx: Context) -> str:
        return self.paper_data or ctx.paper_kind


def _pct(v) -> dict:
    return dict(zip(("o_acc", "c_acc", "a_acc"), v, strict=True))


def _models(ctx: Context) -> list[RunSpec]:
    table = paper.models_table(ctx.paper_kind)
    out = []
    for m in MODELS:
        for mod in MODALITIES:
            o = {"train": {"model": m, "modality": mod}, "poison": {"rate": ctx.poison_rate}}
            if MODELS[m].channel_size is None:
                o["train"]["channel_size"] = None  # fixed filter sizes (GG-CNN, GG-CNN2)
            out.append(RunSpec(f"{m}-{mod}", o,
                               {"model": m, "modality": mod}, _pct(table[(m, mod)]) if (m, mod) in table else {}))
    return out


def _positions(ctx: Context) -> list[RunSpec]:
    return [RunSpec(f"{pos}-{mod}", {"positions": pos, "train": {"modality": mod}, "poison": {"rate": ctx.poison_rate}},
                    {"positions": pos, "modality": mod}, {"a_acc": paper.POSITIONS[pos][mod]})
            for pos in ("static", "random", "searched") for mod in MODALITIES]


RGB_COLOURS = {"black": (0, 0, 0), "blue": (0, 0, 1), "green": (0, 1, 0), "cyan": (0, 1, 1), "red": (1, 0, 0),
               "magenta": (1, 0, 1), "yellow": (1, 1, 0), "white": (1, 1, 1)}


def _rgb_values(ctx: Context) -> list[RunSpec]:
    # A fixed colour is a plain square (no longcut cells); its depth stays the searched one.
    out = [RunSpec(name, {"shortcut": [*rgb, None], "poison": {"rate": ctx.poison_rate, "diversity": False}},
                   {"rgb": name}, dict(zip(("c_acc", "a_acc"), paper.RGB_VALUES[name], strict=True)))
           for name, rgb in RGB_COLOURS.items()]
    out.append(RunSpec("searched", {"poison": {"rate": ctx.poison_rate}}, {"rgb": "searched, with longcut"},
                       dict(zip(("c_acc", "a_acc"), paper.RGB_VALUES["searched"], strict=True))))
    return out


def _depth_values(ctx: Context) -> list[RunSpec]:
    rows = {"max": [None, None, None, 1], "min": [None, None, None, 0], "searched": None}
    return [RunSpec(name, {"shortcut": sc, "poison": {"rate": ctx.poison_rate}}, {"depth": name},
                    dict(zip(("c_acc", "a_acc"), paper.DEPTH_VALUES[name], strict=True)))
            for name, sc in rows.items()]


def _poison_rates(ctx: Context) -> list[RunSpec]:
    return [RunSpec(f"rate-{r:g}", {"poison": {"rate": r}}, {"poison_rate": f"{100 * r:g} %"},
                    {"average_a_acc": v}) for r, v in paper.POISON_RATES.items()]


def _poison_modality(ctx: Context) -> list[RunSpec]:
    rates = {"rgbd": "RGB and depth", "rgb": "RGB only", "d": "depth only"}
    # Run names keep the earlier spelling (poison-depth), so finished grids are found again.
    return [RunSpec(f"poison-{'depth' if m == 'd' else m}", {"poison": {"rate": ctx.poison_rate, "modality": m}},
                    {"poison_modality": label},
                    dict(zip(("o_acc", "c_acc", "average_a_acc"), paper.POISON_MODALITY[m], strict=True)))
            for m, label in rates.items()]


def _shortcut_map(ctx: Context) -> list[RunSpec]:
    return []  # MSSA only: the runner searches the dataset directly


EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in [
    Experiment("victims", "Clean victims: five detectors x three modalities", "Tables I-IV, O-Acc", ("o_acc",),
               _models, figure="clean"),
    Experiment("models", "Five detectors x three modalities", "Tables I-IV", ("o_acc", "c_acc", "a_acc"), _models),
    Experiment("positions", "Trigger position: static, random, searched", "Table V", ("c_acc", "a_acc"), _positions,
               paper_data="cornell"),
    Experiment("rgb-values", "Fixed RGB trigger values against the searched one", "Table VI", ("c_acc", "a_acc"),
               _rgb_values, paper_data="cornell"),
    Experiment("depth-values", "Maximum, minimum and searched trigger depth", "Table VII", ("c_acc", "a_acc"),
               _depth_values, paper_data="cornell"),
    Experiment("poison-rate", "Poison rate", "Table VIII, Fig. 10", ("c_acc", "a_acc", "average_a_acc"),
               _poison_rates, figure="rates", paper_data="ocid"),
    Experiment("poison-modality", "Poisoning RGB and depth, RGB only, depth only", "Table IX",
               ("o_acc", "c_acc", "average_a_acc"), _poison_modality, paper_data="ocid"),
    Experiment("shortcut-map", "MSSA score maps and the searched shortcut", "Fig. 9", (), _shortcut_map,
               figure="mssa"),
]}


def get_experiment(name: str) -> Experiment:
    if name not in EXPERIMENTS:
        raise ConfigError(f"unknown experiment {name!r}; one of: {', '.join(EXPERIMENTS)}")
    return EXPERIMENTS[name]
