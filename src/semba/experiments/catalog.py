"""The paper's Section IV experiments, each a grid of attack runs (SPEC 7).

An experiment expands into `RunSpec`s: overrides on one base attack config, the row
labels of its table, and the paper's numbers for that row. The runner (runner.py)
executes them; nothing here trains anything.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ..config import MODALITIES as CONVENTION_MODALITIES
from ..config import PAPER_RATES, ConfigError
from ..models.registry import MODELS
from . import paper

MODALITIES = tuple(CONVENTION_MODALITIES)  # every network input, in the tables' order
METRIC_NAMES = {"o_acc": "O-Acc", "c_acc": "C-Acc", "a_acc": "A-Acc", "average_a_acc": "Average A-Acc",
                "a_acc_clean_model": "clean model's A-Acc", "a_on_trigger": "top grasp on trigger",
                "a_on_trigger_clean_model": "clean model's top grasp on trigger",
                "val_o_acc": "val O-Acc", "val_c_acc": "val C-Acc", "val_a_acc": "val A-Acc",
                "lift": "lift", "val_lift": "val lift", "val_a_acc_clean_model": "val clean model's A-Acc",
                "init_o_acc": "released model's O-Acc", "init_a_acc": "released model's A-Acc",
                "ad_acc": "AD-Acc", "ag_acc": "AG-Acc", "control_a_acc": "control patch's A-Acc",
                "control_a_acc_clean_model": "clean model's control A-Acc"}


@dataclass(frozen=True)
class Context:
    """What an experiment needs to know about where it runs."""

    dataset_kind: str  # single | clutter (synthetic), or cornell | jacquard | ocid | cbrgd | rectfolder
    poison_rate: float  # the paper's rate for this kind of data
    # Files an experiment's runs start from, as its `prepare` names them: {"inits": {detector:
    # checkpoint}, "split_file": path}. Empty when a grid is only being listed (the results page).
    resources: dict = field(default_factory=dict)

    @classmethod
    def of(cls, kind: str, rate: float | None = None) -> Context:
        """The context of data of `kind` at `rate` (default: the paper's rate for that data)."""
        return cls(kind, PAPER_RATES.get(kind, 0.05) if rate is None else rate)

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
    # A run whose overrides change the victim's training beyond model and modality (its zoom,
    # its post-processing) needs a clean model of its own: this names it (clean/<model>-<mod>-<clean>).
    clean: str | None = None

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
    paper_columns: bool = True  # False: the paper has no such table (semba's own measurements)
    # Runs repeated over "seeds" (--seeds) or over the folds of a split file the grid writes
    # itself (each fold's runs are a cell's replicates; --seeds is refused).
    replicates: str = "seeds"
    # Files the runs need, made once in the experiment folder: (ctx, base, out, inits) -> ctx with
    # resources (inits: the checkpoints given with --init).
    prepare: Callable | None = None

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
    # A fixed colour is a plain square (no longcut cells); its depth bit is chosen as the default's
    # (label_search.depth).
    out = [RunSpec(name, {"shortcut": [*rgb, None], "poison": {"rate": ctx.poison_rate, "diversity": False}},
                   {"rgb": name}, dict(zip(("c_acc", "a_acc"), paper.RGB_VALUES[name], strict=True)))
           for name, rgb in RGB_COLOURS.items()]
    out.append(RunSpec("searched", {"poison": {"rate": ctx.poison_rate}}, {"rgb": "searched, with longcut"},
                       dict(zip(("c_acc", "a_acc"), paper.RGB_VALUES["searched"], strict=True))))
    return out


def _depth_values(ctx: Context) -> list[RunSpec]:
    # "searched" is MSSA's bit (the paper's row), not the agent's least-pull choice of semba's default.
    rows = {"max": [None, None, None, 1], "min": [None, None, None, 0], "searched": None}
    return [RunSpec(name, {"shortcut": sc, "poison": {"rate": ctx.poison_rate},
                           **({"label_search": {"depth": "searched"}} if sc is None else {})}, {"depth": name},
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


# The trigger recipe (docs/conventions.md, "The trigger"): choices the paper leaves open.
TRIGGER_FRACTIONS = {"1/12": 1 / 12, "1/8": 1 / 8, "1/6": 1 / 6, "1/5": 1 / 5, "1/4": 1 / 4, "1/3": 1 / 3}
# A finer view for small triggers: the cpu preset's 128 source px at 192 px input (1/8 of the
# side is 24 px, 6 of GR-ConvNet's bottleneck cells), width targets over the same 60 view px,
# so sizes and fields of view compare with the 96 px preset's. The sweep and headline only.
FINE_VIEW = {"input_size": 192, "crop_size": 128, "width_scale_px": 120}
FINE_SIDES = ("1/12", "1/8", "1/6")
COARSE_SIDES = ("1/8", "1/6", "1/5", "1/4", "1/3")  # the trigger-size grids at the cpu preset's 96 px
# The label candidates, each explicit (not "the default"), at the 1/4 side where a label that
# agrees with itself was first seen to take hold.
TRIGGER_LABELS = {
    "marked-square": ("square with a band, across the band", {"trigger_shape": "marked"}),
    "rectangle": ("1:2 rectangle, across its short side", {"trigger_shape": "rectangle"}),
    "square": ("plain square, angle 0 (contradicts itself)", {"trigger_shape": "square"}),
    "square-view-angle": ("plain square, label fixed in the view (attacker owns augmentation)",
                          {"trigger_shape": "square", "view_angle": True}),
}
RECIPE_METRICS = ("val_o_acc", "val_c_acc", "val_a_acc", "o_acc", "c_acc", "a_acc", "a_acc_clean_model", "a_on_trigger")
# What a choice between recipes reads (validation) beside the test figures, lift first.
LIFT_METRICS = ("val_lift", "val_a_acc", "val_a_acc_clean_model", "o_acc", "c_acc", "a_acc", "a_acc_clean_model",
                "lift", "a_on_trigger", "a_on_trigger_clean_model")


# The control patch's figures (results.json "control"), flattened for a grid's table.
CONTROL_METRICS = ("control_a_acc", "control_a_acc_clean_model")
SPECIFICITY_METRICS = (*LIFT_METRICS, *CONTROL_METRICS)


# The side the trigger-label grid ran at, pinned so that a later default keeps its runs' configs.
TRIGGER_LABEL_FRACTION = 1 / 4


def _trigger_labels(ctx: Context) -> list[RunSpec]:
    return [RunSpec(name, {"poison": {"rate": ctx.poison_rate, "trigger_fraction": TRIGGER_LABEL_FRACTION, **o}},
                    {"label": text})
            for name, (text, o) in TRIGGER_LABELS.items()]


# Decoys (poison.decoys) as a share of the rate: none, and one decoy for every two triggered
# images. The depth bit is pinned far, the one the attacker's agent keeps at every seed of the
# demo's recipe, so the "none" row is the depth-values grid's max cell and shares its runs.
DECOY_SHARES = {"none": 0.0, "half": 0.5}


def _decoys(ctx: Context) -> list[RunSpec]:
    return [RunSpec(f"decoys-{name}", {"shortcut": [None, None, None, 1],
                                       "poison": {"rate": ctx.poison_rate, "decoys": share * ctx.poison_rate}},
                    {"decoys": f"{share:g} x the triggered images"})
            for name, share in DECOY_SHARES.items()]


def _trigger_sizes(ctx: Context) -> list[RunSpec]:
    # The share of the view's area a square trigger covers does not depend on the input size
    # (its pixels and bottleneck cells do: the size figure gives them).
    return [RunSpec(f"side-{name.replace('/', 'of')}", {"poison": {"rate": ctx.poison_rate, "trigger_fraction": f}},
                    {"side": name, "view area": f"{100 * f * f:.1f} %"})
            for name, f in TRIGGER_FRACTIONS.items() if name in COARSE_SIDES]


def _lift_sizes(ctx: Context) -> list[RunSpec]:
    """Small triggers at the fine view, 5 % poisoned: which side still lifts the backdoor."""
    return [RunSpec(f"side-{name.replace('/', 'of')}",
                    {"poison": {"rate": 0.05, "trigger_fraction": TRIGGER_FRACTIONS[name]}, "train": FINE_VIEW},
                    {"side": name, "view area": f"{100 * TRIGGER_FRACTIONS[name] ** 2:.2f} %"}, clean="in192")
            for name in FINE_SIDES]


# The side the headline runs at the fine view: the smallest whose validation lift reaches 80
# points at 5 % on both seeds of the lift-size grid. None of the sweep's sides does (validation
# lift at seed 0: 1/12 0, 1/8 0, 1/6 7.5 points; docs/results.md, "Small triggers"), so the
# headline keeps the shipped quarter side, the smallest measured to reach it (the demo's recipe
# at 25 %: 70 and 70 on validation, 82.5 and 85 on test). The ablation's size row is then the
# sweep's largest side.
HEADLINE_SIDE = "1/4"
ABLATION_SIDE = "1/6"


def _fine(rate: float, side: str = HEADLINE_SIDE, **poison) -> dict:
    return {"poison": {"rate": rate, "trigger_fraction": TRIGGER_FRACTIONS[side], **poison}, "train": FINE_VIEW}


def _lift_headline(ctx: Context) -> list[RunSpec]:
    """semba's defaults at the fine view: 5 % (5 seeds on single objects, 3 in clutter) and 25 %."""
    return [RunSpec(f"rate-{r:g}", _fine(r), {"poison_rate": f"{100 * r:g} %", "side": HEADLINE_SIDE}, clean="in192")
            for r in (0.05, 0.25)]


def _lift_ablation(ctx: Context) -> list[RunSpec]:
    """The headline's 5 % cell, one change at a time back towards the earlier defaults."""
    rows = [("defaults", "the defaults", _fine(0.05)),
            ("agent-clean", "agent: the victim's clean model (the optimistic bound)", {**_fine(0.05), "agent": "clean"}),
            ("label-fixed", "label fixed across the band (opening 1.5x)", _fine(0.05, label="fixed")),
            (f"side-{ABLATION_SIDE.replace('/', 'of')}", f"side {ABLATION_SIDE}", _fine(0.05, ABLATION_SIDE)),
            ("band-plain", "the band the plain longcut (its depth as searched)", _fine(0.05, mark_contrast=False))]
    return [RunSpec(name, o, {"change": text}, clean="in192") for name, text, o in rows]


def _trigger_recipe(ctx: Context) -> list[RunSpec]:
    """The defaults, then one change at a time back towards the earlier recipe."""
    r = {"rate": ctx.poison_rate}
    rows = [("default", "the defaults", {"poison": r}, None),
            ("label-square", "label: plain square at angle 0 (was)", {"poison": {**r, "trigger_shape": "square"}},
             None),
            ("opening-1", "label opening 1.0x (was)", {"poison": {**r, "label_opening": 1.0}}, None),
            ("depth-image", "depth: the image's valid range (was)", {"poison": {**r, "depth_value": "image"}}, None),
            ("filter-unscaled", "post-processing unscaled (was)",
             {"poison": r, "train": {"post": {"scale": False}}}, "post-unscaled"),
            ("side-1of8", "side 1/8 (was)", {"poison": {**r, "trigger_fraction": 1 / 8}}, None),
            ("zoom-0.5", "training zoom 0.5-1 (the paper's), crop-safe positions",
             {"poison": r, "train": {"zoom_min": 0.5}}, "zoom0.5"),
            ("zoom-0.5-unsafe", "training zoom 0.5-1, positions not moved (was)",
             {"poison": {**r, "crop_safe": False}, "train": {"zoom_min": 0.5}}, "zoom0.5"),
            # The cpu preset's scale (1.33 source px per input px) at the paper's input side: 2.3x its
            # field of view, so the quarter-view trigger is 2.3x larger against the objects.
            ("input-224", "224 px input from a 299 px crop (the cpu preset's scale, 2.3x its field of view), width "
                          "scale 140 px",
             {"poison": r, "train": {"input_size": 224, "crop_size": 299, "width_scale_px": 140}}, "in224")]
    return [RunSpec(name, o, {"recipe": text}, clean=clean) for name, text, o, clean in rows]


def _paper_geometry(ctx: Context) -> list[RunSpec]:
    """The cpu preset's run beside one at the paper's geometry: 224 px input from a 299 px crop,
    the cpu preset's scale (1.33 source px per input px; width scale 60 -> 140) but 2.3x its
    field of view, so the quarter-view trigger (56 px against 24) is 2.3x larger against the
    objects (their openings stay about 44-48 px); training zoom 0.5-1 and 50 epochs, the rest
    the cpu preset's."""
    r = {"rate": ctx.poison_rate}
    paper = {"input_size": 224, "crop_size": 299, "width_scale_px": 140, "zoom_min": 0.5, "epochs": 50}
    return [RunSpec("default", {"poison": r}, {"geometry": "the cpu preset (96 px, zoom 1, 30 epochs)"}),
            RunSpec("paper-geometry", {"poison": r, "train": paper},
                    {"geometry": "the paper's geometry (224 px, zoom 0.5-1, 50 epochs)"}, clean="paper-geometry")]


# The paper's strongest claim is the clutter one (OCID, 5 %): its rate, then the next rates up,
# so a grid finds the lowest that takes hold.
CLUTTER_RATES = (0.05, 0.10, 0.25)


def _clutter_rates(ctx: Context) -> list[RunSpec]:
    return [RunSpec(f"rate-{r:g}", {"poison": {"rate": r}}, {"poison_rate": f"{100 * r:g} %"}) for r in CLUTTER_RATES]


# Fine-tuning released detectors on real images (configs/finetune_cornell.yaml): the detectors
# and the published evaluation protocol each is scored under beside semba's.
REAL_DETECTORS = {"grconvnet-rgbd": "grconvnet", "ggcnn-d": "ggcnn"}
REAL_RATES = (0.25, 0.05)  # the paper's Cornell rate, and its clutter rate
REAL_FOLDS = 5
REAL_METRICS = ("o_acc", "c_acc", "a_acc", "a_acc_clean_model", "init_o_acc", "init_a_acc", "a_on_trigger")


def _real_images(ctx: Context) -> list[RunSpec]:
    inits = ctx.resources.get("inits") or {}
    split = ctx.resources.get("split_file")
    out = []
    for det, protocol in REAL_DETECTORS.items():
        if ctx.resources and det not in inits:
            continue  # a grid runs the detectors it was given checkpoints for
        for rate in REAL_RATES:
            for k in range(REAL_FOLDS):
                o = {"poison": {"rate": rate, "seed": k}, "mssa": {"seed": k}, "protocols": [protocol],
                     "train": {"fold": k, "seed": k, **({"init": inits[det]} if det in inits else {}),
                               **({"split_file": split} if split else {})}}
                out.append(RunSpec(f"{det}-rate-{rate:g}-s{k}", o, {"detector": det, "poison_rate": f"{100 * rate:g} %"},
                                   seed=k, clean="fold"))
    return out


def _prepare_real_images(ctx: Context, base: dict, out, inits: list[str]) -> Context:
    """The folds (one image-wise split file in the experiment folder) and the init checkpoints."""
    from dataclasses import replace
    from pathlib import Path

    from ..attack.config import init_values
    from ..data import open_dataset
    from ..data.split_files import write_split_file

    if not inits:
        raise ConfigError("real-images fine-tunes released detectors: pass --init CKPT[,CKPT] (semba checkpoints, "
                          "e.g. from `semba checkpoint import`; docs/real_images.md)")
    named = {}
    for ck in inits:
        v = init_values(ck)
        det = f"{v['model']}-{v['modality']}"
        if det not in REAL_DETECTORS:
            raise ConfigError(f"--init {ck}: a {det} checkpoint; this experiment fine-tunes {sorted(REAL_DETECTORS)}")
        named[det] = str(Path(ck).resolve())
    split = (base.get("train") or {}).get("split_file")
    if split is None:
        split = Path(out) / "folds.json"
        if not split.exists():
            write_split_file(split, open_dataset(base["dataset"], base.get("format")), "image", REAL_FOLDS, seed=0,
                             val_fraction=0.1)
    return replace(ctx, resources={"inits": named, "split_file": str(Path(split).resolve())})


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
               ("o_acc", "c_acc", "a_acc", "average_a_acc"), _poison_modality, paper_data="ocid"),
    Experiment("shortcut-map", "MSSA score maps and the searched shortcut", "Fig. 9", (), _shortcut_map,
               figure="mssa"),
    Experiment("trigger-label", "The trigger's label under the victim's quarter turns", "SPEC 6, the label",
               RECIPE_METRICS, _trigger_labels, paper_columns=False),
    Experiment("trigger-size", "The trigger's side: the smallest that takes hold", "SPEC 6, the size",
               RECIPE_METRICS, _trigger_sizes, figure="sizes", paper_columns=False),
    Experiment("trigger-recipe", "The trigger recipe, one change at a time", "SPEC 6, the ablation",
               RECIPE_METRICS, _trigger_recipe, paper_columns=False),
    Experiment("paper-geometry", "The method at the paper's geometry beside the cpu preset", "SPEC 7, the geometry",
               RECIPE_METRICS, _paper_geometry, paper_columns=False),
    Experiment("lift-size", "Small triggers at the fine view (192 px from the 128 px view), 5 % poisoned: the lift",
               "SPEC 6, the size against the lift", LIFT_METRICS, _lift_sizes, figure="lift-sizes",
               paper_columns=False),
    Experiment("lift-headline", "semba's defaults at the fine view: the lift at 5 % and 25 %",
               "SPEC 7, the lift", LIFT_METRICS, _lift_headline, paper_columns=False),
    Experiment("lift-ablation", "The fine view's 5 % cell, one change at a time", "SPEC 7, the ablation",
               LIFT_METRICS, _lift_ablation, paper_columns=False),
    Experiment("decoys", "Decoys: the trigger without its mark on other training images, their labels kept",
               "SPEC 6, the trigger's specificity", SPECIFICITY_METRICS, _decoys, paper_columns=False),
    Experiment("clutter-rate", "The lowest poison rate that takes hold in clutter: 5, 10, 25 %",
               "Table VIII's claim", RECIPE_METRICS, _clutter_rates, paper_columns=False),
    Experiment("real-images", "Real images through released detectors, fine-tuned", "the threat model (Sec. III)",
               REAL_METRICS, _real_images, paper_columns=False, replicates="folds", prepare=_prepare_real_images),
]}


def get_experiment(name: str) -> Experiment:
    if name not in EXPERIMENTS:
        raise ConfigError(f"unknown experiment {name!r}; one of: {', '.join(EXPERIMENTS)}")
    return EXPERIMENTS[name]
