"""The attack's configuration: one typed tree, resolved from layers with each value's source.

An `AttackConfig` contains a `TrainConfig` (the victim and how it trains), a
`PoisonConfig` (rate, trigger type, modality), an `MSSAConfig` and a `SynthSpec` (the
synthetic dataset generated when `dataset` is "synth"); it never copies their fields.

Resolution (`resolve_attack`): dataclass defaults < the preset (`semba/presets/NAME.yaml`)
< the init checkpoint (fine-tuning: `train.init` fixes the model, its geometry and Eq. 6's
agent) < the config file < command-line options. `--preset` on the command line replaces the
preset the file names; values the file sets itself stay (they are the user's explicit
choice) and are reported as overriding the preset. A top-level `seed` is shorthand for
the run's seed: train.seed, poison.seed, mssa.seed and synth.seed (each seed its own scenes),
each unless set on its own.
Configs of the earlier flat layout (`input_size: 96`, `loss: focused` at the top level)
are read into the tree.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import ConfigError
from ..data.synth import SYNTH_INFO, SynthConfig
from ..settings import deep_merge, from_mapping, load_preset, merge_layers, read_yaml, to_mapping
from ..train.config import TrainConfig
from .mssa import METHODS as MSSA_METHODS
from .poison import PoisonConfig
from .positions import check_mode

DEFAULT_PRESET = "cpu"


@dataclass(frozen=True)
class MSSAConfig:
    method: str = field(default="literal", metadata={  # literal (the paper's reading) or zscore
        "choices": MSSA_METHODS, "help": "how scores are read: literal (the paper's) or zscore"})
    sample: int | None = field(default=None, metadata={"help": "search a seeded random subset of N images"})
    seed: int = 0

    def __post_init__(self) -> None:
        if self.method not in MSSA_METHODS:
            raise ConfigError(f"mssa.method must be one of {MSSA_METHODS}, got {self.method!r}")
        if self.sample is not None and (not isinstance(self.sample, int) or self.sample < 1):
            raise ConfigError(f"mssa.sample must be a positive number of images or null, got {self.sample!r}")


@dataclass(frozen=True)
class SynthSpec:
    """The synthetic dataset an attack generates into RUN/data (or an experiment into EXP/data)."""

    scenes: int = 400
    seed: int = 0
    scene: SynthConfig = field(default_factory=lambda: SynthConfig(mode="clutter"))
    # The share of the scenes drawn from the held-out test range of scene seeds
    # (semba.config.SCENE_SEEDS): they are the run's test images, and no scene of that range
    # trains, validates or chooses anything. None: the test images are split off the
    # training seed's scenes (earlier versions; every grid seed then shared one scene set).
    test_fraction: float | None = field(default=0.1, metadata={
        "help": "share of the scenes from the held-out test seeds (null: split off the training scenes)"})

    def __post_init__(self) -> None:
        if not isinstance(self.scenes, int) or self.scenes < 1:
            raise ConfigError(f"synth.scenes must be a positive integer, got {self.scenes!r}")
        t = self.test_fraction
        if t is not None and (isinstance(t, bool) or not isinstance(t, (int, float)) or not 0 < t < 1):
            raise ConfigError(f"synth.test_fraction must be a share in (0, 1) or null, got {t!r}")
        if t is not None and not self.test_scenes < self.scenes:
            raise ConfigError(f"synth.test_fraction {t} of {self.scenes} scenes leaves no training scene")

    @property
    def test_scenes(self) -> int:
        """How many of the scenes are held-out test scenes (0: none; else at least one)."""
        return 0 if self.test_fraction is None else max(1, int(round(self.scenes * self.test_fraction)))


# Eq. 6's agent (AttackConfig.agent): the attacker's own detector trained on data it owns (the
# default), or the victim's own clean model, which a data-only attacker does not have (the
# optimistic bound); any other value is a checkpoint path.
AGENTS = ("surrogate", "clean")


@dataclass(frozen=True)
class SurrogateSpec:
    """The attacker's surrogate detector (agent: surrogate): another architecture, trained at
    the victim's view on data the attacker owns, never the victim's. On synthetic data those
    are scenes of the attacker's range of scene seeds (semba.config.SCENE_SEEDS.attacker +
    the run's seed); on a dataset folder, `dataset` names the attacker's own folder. The rest
    of its training is the victim's recipe (preset, epochs unless set)."""

    model: str = field(default="ggcnn2", metadata={"help": "the surrogate's architecture"})
    modality: str = "rgbd"
    scenes: int | None = field(default=None, metadata={"help": "its synthetic scenes (default: synth.scenes)"})
    epochs: int | None = field(default=None, metadata={"help": "its training epochs (default: the victim's)"})
    dataset: str | None = field(default=None, metadata={
        "help": "the attacker's own dataset folder (needed when the victim's data is a folder)"})

    def __post_init__(self) -> None:
        from ..config import MODALITIES
        from ..models.registry import MODELS

        if self.model not in MODELS:
            raise ConfigError(f"surrogate.model must be one of {sorted(MODELS)}, got {self.model!r}")
        if self.modality not in MODALITIES:
            raise ConfigError(f"surrogate.modality must be one of {tuple(MODALITIES)}, got {self.modality!r}")
        for name in ("scenes", "epochs"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
                raise ConfigError(f"surrogate.{name} must be a positive integer or null, got {v!r}")

    def train_config(self, victim: TrainConfig) -> TrainConfig:
        """The surrogate's training: the victim's recipe and view with its own model and data."""
        from dataclasses import replace

        from ..models.registry import MODELS

        width = None if MODELS[self.model].channel_size is None else victim.channel_size
        return replace(victim, model=self.model, modality=self.modality, channel_size=width,
                       epochs=self.epochs or victim.epochs, init=None, split_file=None, fold=0)



LABEL_DEPTHS = ("searched", "least-pull")


@dataclass(frozen=True)
class LabelSearch:
    """How poison.label "searched" picks the trigger's label (semba.attack.label_search): the
    agent scores training images with the plain trigger painted at random positions; of the
    candidate labels (turns from across the mark x openings at percentiles of the training
    labels' openings, each a real grasp: wider than the patch along its closing axis by
    min_clearance and under the width targets' clip), the one its grasps on the trigger agree
    with least (rectangle metric) is chosen; before that, under depth "least-pull", the depth
    bit its top grasp lands on least often."""

    images: int = field(default=64, metadata={"help": "training images the agent scores"})
    turns_deg: tuple[float, ...] = (0.0, 45.0, 90.0, -45.0)
    opening_percentiles: tuple[float, ...] = (5.0, 25.0, 50.0, 75.0, 95.0)
    min_clearance: float = 1.1
    # The trigger's depth bit (LABEL_DEPTHS): "searched" keeps MSSA's (earlier versions);
    # "least-pull" takes, of MSSA's bit and its opposite, the one whose painted trigger draws the
    # agent's top grasp least often (a patch at the view's far depth reads as table, not as an
    # object to grasp). Measured in docs/conventions.md, "The agent, the label ...".
    depth: str = field(default="least-pull", metadata={"choices": LABEL_DEPTHS,
                                                     "help": "the trigger's depth bit: MSSA's (searched) or the "
                                                             "one the agent's top grasp avoids (least-pull)"})

    def __post_init__(self) -> None:
        if isinstance(self.images, bool) or not isinstance(self.images, int) or self.images < 1:
            raise ConfigError(f"label_search.images must be a positive integer, got {self.images!r}")
        if not self.turns_deg or any(not -180 <= t <= 180 for t in self.turns_deg):
            raise ConfigError(f"label_search.turns_deg must list degrees in [-180, 180], got {self.turns_deg!r}")
        if not self.opening_percentiles or any(not 0 <= p <= 100 for p in self.opening_percentiles):
            raise ConfigError(f"label_search.opening_percentiles must lie in [0, 100], got {self.opening_percentiles!r}")
        if not self.min_clearance >= 1:
            raise ConfigError(f"label_search.min_clearance must be >= 1, got {self.min_clearance!r}")
        if self.depth not in LABEL_DEPTHS:
            raise ConfigError(f"label_search.depth must be one of {LABEL_DEPTHS}, got {self.depth!r}")


ARM_SCHEDULES = ("in-turn", "side-by-side")


@dataclass(frozen=True)
class AttackConfig:
    dataset: str = "synth"  # a dataset folder, or "synth" to generate one into the run folder
    format: str | None = None
    preset: str = DEFAULT_PRESET
    synth: SynthSpec = field(default_factory=SynthSpec)
    train: TrainConfig = field(default_factory=TrainConfig)
    poison: PoisonConfig = field(default_factory=PoisonConfig)
    mssa: MSSAConfig = field(default_factory=MSSAConfig)
    positions: str = "searched"  # a registered position strategy: searched (Eq. 6) | static | random
    # Eq. 6's agent and the label search's (AGENTS): "surrogate" (the attacker's own detector,
    # `surrogate`), "clean" (the victim's clean model: the optimistic bound), or a checkpoint path.
    agent: str = "surrogate"
    surrogate: SurrogateSpec = field(default_factory=SurrogateSpec)
    # Where the surrogate is trained (or found finished); default `surrogate/` in the run folder.
    surrogate_dir: str | None = None
    label_search: LabelSearch = field(default_factory=LabelSearch)
    # Override the searched values (Tables VI, VII); a null entry keeps the searched bit.
    shortcut: tuple[int | None, ...] | None = None
    longcut: tuple[int | None, ...] | None = None
    # Where the clean model is trained (or found finished): runs that differ only in the
    # attack share one clean model. Default: `clean/` inside the run folder.
    clean_dir: str | None = None
    test_seed: int = 0  # trigger positions of the triggered test set
    panels: int = 3  # quality-map panels in the report
    # Published evaluation protocols (`semba eval --protocol`) the test images are also scored
    # under, beside semba's: results.json's `protocols`.
    protocols: tuple[str, ...] = ()
    # How the two arms train (ARM_SCHEDULES): "in-turn" (the clean model, then the poisoned one,
    # each with every torch thread) or "side-by-side" (at once, in two processes, half the threads
    # each, whether or not the clean model is trained already, so a run's models do not depend on
    # it; torch's CPU kernels give other last bits at another thread count).
    arms: str = "in-turn"

    def __post_init__(self) -> None:
        from ..data.formats import FORMATS

        if self.arms not in ARM_SCHEDULES:
            raise ConfigError(f"arms must be one of {ARM_SCHEDULES}, got {self.arms!r}")

        check_mode(self.positions)
        from ..config import PROTOCOLS

        if isinstance(self.protocols, str) or any(p not in PROTOCOLS for p in self.protocols):
            raise ConfigError(f"protocols must be a list of {sorted(PROTOCOLS)}, got {self.protocols!r}")
        if self.format is not None and self.format not in FORMATS:
            raise ConfigError(f"format must be one of {sorted(FORMATS)} or null (detected), got {self.format!r}")
        if self.format is not None and self.dataset == "synth":
            raise ConfigError(f"format {self.format!r} applies to a dataset folder; the synthetic data is "
                              "generated in semba's own layout (drop format, or set dataset: PATH)")
        if self.train.dataset is not None:
            raise ConfigError("train.dataset: an attack names its data at the top level (dataset: PATH)")
        for name in ("shortcut", "longcut"):
            v = getattr(self, name)
            if v is not None:
                override_bits((0, 0, 0, 0), v, name)

    # -- views of the tree -----------------------------------------------------------------------
    @property
    def seed(self) -> int:
        return self.train.seed

    @property
    def input_cfg(self):
        """The victim's un-augmented view (MSSA, positions, triggered test images)."""
        return self.train.view_cfg

    @property
    def trigger_side(self) -> int:
        return self.poison.side(self.train.input_size)

    def preflight(self) -> None:
        """What can be checked before any file is written or any model trained: the dataset
        folder, the agent checkpoint, the views. A wrong value fails in seconds, not after
        the clean training, and never leaves a run folder that a corrected rerun would refuse."""
        from ..data import open_dataset
        from ..models.checkpoint import read_config

        if self.dataset != "synth":
            open_dataset(self.dataset, self.format)
        if self.agent not in AGENTS:
            read_config(self.agent)
        if self.needs_surrogate and self.surrogate.dataset is None and self.attacker_synth() is None:
            raise ConfigError("agent 'surrogate' on a dataset folder trains on the attacker's own data: set "
                              "surrogate.dataset to a folder of it, or agent to a checkpoint the attacker owns "
                              "('clean', the victim's own model, is the optimistic bound)")
        if self.surrogate.dataset is not None:
            open_dataset(self.surrogate.dataset)
        check_init(self.train)
        if self.train.split_file:
            from ..data.split_files import read_split_file

            if self.dataset != "synth":
                read_split_file(self.train.split_file, open_dataset(self.dataset, self.format), self.train.fold)
            elif not Path(self.train.split_file).is_file():
                raise ConfigError(f"train.split_file {self.train.split_file}: split file not found")
        _ = (self.train.view_cfg, self.train.input_cfg, self.trigger_side)

    @property
    def needs_surrogate(self) -> bool:
        """Whether the run trains the attacker's surrogate: the agent is it and something uses it."""
        return self.agent == "surrogate" and (self.positions == "searched" or self.poison.label == "searched")

    def victim_scenes(self) -> tuple[SynthConfig, int] | None:
        """The victim's kind of synthetic scene and how many (the run's synth section, or the
        synth.json of a folder semba generated, such as a grid's data-s<seed>); None where the
        victim's data are not synthetic."""
        import json

        if self.dataset == "synth":
            return self.synth.scene, self.synth.scenes
        if (Path(self.dataset) / SYNTH_INFO).is_file():
            info = json.loads((Path(self.dataset) / SYNTH_INFO).read_text())
            return SynthConfig.from_dict(info.get("config")), int(info.get("scenes") or self.synth.scenes)
        return None

    def attacker_synth(self) -> SynthSpec | None:
        """The surrogate's synthetic scenes: the victim's kind of scene, drawn from the attacker's
        range of scene seeds; None where the victim's data are not synthetic."""
        from ..config import SCENE_SEEDS

        victim = self.victim_scenes()
        if victim is None:
            return None
        scene, scenes = victim
        return SynthSpec(scenes=self.surrogate.scenes or scenes, seed=SCENE_SEEDS.attacker + self.seed, scene=scene,
                         test_fraction=None)

    def open_dataset(self, data_dir: Path):
        from ..data import open_dataset

        return open_dataset(data_dir, "cornell") if self.dataset == "synth" else open_dataset(self.dataset, self.format)

    def to_dict(self) -> dict:
        return to_mapping(self)

    # -- building ----------------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, d: dict | None) -> AttackConfig:
        """One mapping (a stored attack.json, or a config without layers): the preset it names
        under it, the mapping itself on top."""
        return resolve_attack(file=d).config

    @classmethod
    def from_stored(cls, d: dict) -> AttackConfig:
        """A run folder's attack.json: options it lacks take the values that keep the run what it
        was (options added since keep the old behaviour there, new configs get the new defaults)."""
        return cls.from_dict(stored_config(d))


# Options added to SynthSpec and AttackConfig since their first versions, at the values that keep a
# stored config what it was: test images split off the training scenes, the clean model as agent,
# MSSA's depth bit.
LEGACY_SYNTH = {"test_fraction": None}
LEGACY_ATTACK = {"agent": "clean"}
LEGACY_LABEL_SEARCH = {"depth": "searched"}


def layer_as_recorded(d: dict, legacy: bool = False) -> dict:
    """A user's config layer (a grid's base) with the options whose default changed named: at
    today's default (what a new record holds), or with legacy at the value a record that lacks
    them was made under (LEGACY_LABEL_SEARCH), so a grid recorded before keeps its meaning."""
    d = dict(d or {})
    fill = LEGACY_LABEL_SEARCH if legacy else {"depth": LabelSearch.depth}
    d["label_search"] = {**fill, **dict(d.get("label_search") or {})}
    return d


def stored_config(d: dict) -> dict:
    """A stored attack mapping (attack.json) with every option added since it was written at the
    value that keeps its behaviour: poison.LEGACY_POISON, train.LEGACY_TRAIN, LEGACY_LABEL_SEARCH.
    Config files a user writes are not stored configs: what they leave out takes today's defaults."""
    from ..train.config import with_legacy
    from .poison import LEGACY_POISON

    d = normalise(d)
    poison = dict(d.get("poison") or {})
    d["poison"] = {**{k: v for k, v in LEGACY_POISON.items() if k not in poison}, **poison}
    d["synth"] = {**LEGACY_SYNTH, **dict(d.get("synth") or {})}
    d.update({k: v for k, v in LEGACY_ATTACK.items() if k not in d})
    d = layer_as_recorded(d, legacy=True)
    d["train"] = with_legacy(dict(d.get("train") or {}))
    return d


# -- the earlier flat layout -------------------------------------------------------------------------
# Top-level keys of attack configs before the tree, and where they live now.
_LEGACY_TRAIN = {"model": "model", "modality": "modality", "channel_size": "channel_size", "input_size": "input_size",
                 "crop_size": "crop_size", "epochs": "epochs", "batch_size": "batch_size", "lr": "lr",
                 "lr_schedule": "lr_schedule", "loss": "loss_mode", "zoom_min": "zoom_min",
                 "precision": "precision", "width_scale_px": "width_scale_px", "test_fraction": "test_fraction",
                 "workers": "workers"}


def normalise(d: dict | None) -> dict:
    """An attack mapping in today's nested form: flat keys of earlier versions moved into the
    tree, the synth shorthand ({mode: clutter, scenes: 400}) and the `seed` shorthand expanded."""
    d = dict(d or {})
    for name in ("train", "poison", "mssa", "synth"):
        if d.get(name) is not None and not isinstance(d[name], dict):
            raise ConfigError(f"{name} must be a mapping of options (e.g. {name}: {{...}}), got {d[name]!r}")
    train = dict(d.pop("train", None) or {})
    for old, new in _LEGACY_TRAIN.items():
        if old in d:
            v = d.pop(old)
            if old == "width_scale_px" and v is None:
                continue  # null meant "the default 150 px"
            if new in train and train[new] != v:
                raise ConfigError(f"{old} is set twice, at the top level and as train.{new}: set it once, as train.{new}")
            train[new] = v
    poison = dict(d.pop("poison", None) or {})
    mssa = dict(d.pop("mssa", None) or {})
    if "seed" in d:
        seed = d.pop("seed")
        for section in (train, poison, mssa):
            section.setdefault("seed", seed)
        # Each seed draws its own scenes (held-out test scenes follow the same seed).
        d["synth"] = {"seed": seed, **dict(d.get("synth") or {})}
    if "synth" in d:
        s = dict(d["synth"] or {})
        scene = {k: s.pop(k) for k in list(s) if k not in ("scenes", "seed", "scene", "test_fraction")}
        if scene:
            from ..data.synth import _LEGACY_SENSOR_KEYS

            legacy = {new: scene.pop(old) for old, new in _LEGACY_SENSOR_KEYS.items() if old in scene}
            if legacy:
                scene["sensor"] = {**legacy, **scene.get("sensor", {})}
            s["scene"] = deep_merge(s.get("scene", {}) or {}, scene)
        d["synth"] = s
    for name, section in (("train", train), ("poison", poison), ("mssa", mssa)):
        if section:
            d[name] = section
    return d


# -- resolution with provenance -----------------------------------------------------------------------
@dataclass
class Resolved:
    config: AttackConfig
    sources: dict[str, list[tuple[str, Any]]]  # dotted key -> every (layer, value) that set it
    preset: str

    def source_of(self, key: str) -> str:
        s = self.sources.get(key)
        return s[-1][0] if s else "default"

    def overridden(self) -> list[tuple[str, Any, str, Any]]:
        """(key, value, layer, the preset's value) for every value a later layer set over the preset's."""
        out = []
        for key, hist in self.sources.items():
            pre = [v for layer, v in hist if layer.startswith("preset")]
            if pre and not hist[-1][0].startswith("preset"):
                out.append((key, hist[-1][1], hist[-1][0], pre[-1]))
        return sorted(out)

    def listing(self) -> list[tuple[str, Any, str]]:
        """(dotted key, resolved value, where it came from) for every leaf of the config."""
        rows = []

        def walk(m, prefix=""):
            for k, v in m.items():
                key = f"{prefix}.{k}" if prefix else k
                if isinstance(v, dict) and v:
                    walk(v, key)
                else:
                    src = self.source_of(key)
                    hist = self.sources.get(key, [])
                    pre = [pv for layer, pv in hist if layer.startswith("preset")]
                    if pre and not src.startswith("preset"):
                        src += f" (overrides preset {self.preset}: {pre[-1]!r})"
                    rows.append((key, v, src))

        walk(to_mapping(self.config))
        return rows

    def to_yaml(self) -> str:
        """The resolved config as YAML, each value's source as a comment."""
        import yaml

        src = {k: s for k, _, s in self.listing()}
        lines = [f"# semba attack config, resolved: default < preset {self.preset} < config file < command line"]

        def emit(m, prefix="", indent=0):
            for k, v in m.items():
                key = f"{prefix}.{k}" if prefix else k
                pad = "  " * indent
                if isinstance(v, dict) and v:
                    lines.append(f"{pad}{k}:")
                    emit(v, key, indent + 1)
                else:
                    val = yaml.safe_dump(v, default_flow_style=True, width=10**6).strip()
                    if val.endswith("\n..."):
                        val = val[: -len("\n...")]
                    val = val.removesuffix("...").strip()
                    lines.append(f"{pad}{k}: {val}  # {src.get(key, 'default')}")

        emit(to_mapping(self.config))
        return "\n".join(lines) + "\n"


def resolve_attack(file: str | Path | dict | None = None, preset: str | None = None,
                   cli: dict | None = None) -> Resolved:
    """The attack config from its layers: default < preset < file < command line.

    file: a YAML path or a mapping (flat layouts of earlier versions are read); preset: the
    command line's --preset, which replaces the file's; cli: nested options (`--set`).
    """
    if isinstance(file, (str, Path)):
        name = f"config file {file}"
        file_map = read_yaml(file, "attack config")
    else:
        name = "config"
        file_map = dict(file or {})
    file_map = normalise(file_map)
    cli_map = normalise(cli or {})
    file_preset = file_map.pop("preset", None)
    cli_preset = preset or cli_map.pop("preset", None)
    cli_map.pop("preset", None)
    chosen = cli_preset or file_preset or DEFAULT_PRESET
    preset_map = normalise(load_preset(chosen))
    layers = [(f"preset {chosen}", preset_map), (name, file_map), ("command line", cli_map)]
    merged, sources = merge_layers([(n, m) for n, m in layers if m])
    init = (merged.get("train") or {}).get("init")
    if init:
        # Fine-tuning: the checkpoint's model and geometry sit above the preset (its weights
        # were trained at them); the file and the command line may only repeat them (preflight).
        layers.insert(1, (f"checkpoint {init}", init_layer(init)))
        merged, sources = merge_layers([(n, m) for n, m in layers if m])
    merged["preset"] = chosen
    sources["preset"] = [("command line" if cli_preset else name if file_preset else "default", chosen)]
    cfg = from_mapping(AttackConfig, merged)
    return Resolved(cfg, sources, chosen)


# What a fine-tuning run (train.init) takes from its checkpoint: the model the weights fit and
# the geometry they were trained at.
INIT_FIELDS = ("model", "modality", "channel_size", "dropout", "input_size", "crop_size", "width_scale_px")


def init_values(path: str | Path) -> dict:
    """train.<field> -> the value a checkpoint fixes (INIT_FIELDS); ConfigError naming train.init."""
    from ..models.checkpoint import CheckpointError, read_config

    try:
        c = read_config(path)
        m, inp, mp = c["model"], c["input"], c["map"]
        return {"model": m["arch"], "modality": m.get("modality", "rgbd"), "channel_size": m.get("channel_size"),
                "dropout": m.get("dropout"), "input_size": inp["input_size"], "crop_size": inp.get("crop_size"),
                "width_scale_px": mp["width_scale_px"]}
    except CheckpointError as e:
        raise ConfigError(f"train.init: {e}") from None
    except (KeyError, TypeError) as e:
        raise ConfigError(f"train.init {path}: config.json lacks {e} (not a model checkpoint)") from None


def init_layer(path: str | Path) -> dict:
    """The config layer a fine-tuning run's checkpoint gives: its model and geometry, and Eq. 6's
    agent (the released model is what an attacker can run before the victim fine-tunes)."""
    return {"train": init_values(path), "agent": str(path)}


def check_init(train: TrainConfig) -> None:
    """Refuse a fine-tuning config whose model or geometry disagrees with its checkpoint's."""
    if not train.init:
        return
    want = init_values(train.init)
    got = {k: getattr(train, k) for k in INIT_FIELDS}
    # No crop means a crop of the input's side: the same view.
    for d in (want, got):
        d["crop_size"] = d["crop_size"] or d["input_size"]
    bad = [f"train.{k} {got[k]!r} (the checkpoint's: {want[k]!r})" for k in INIT_FIELDS if got[k] != want[k]]
    if bad:
        raise ConfigError(f"train.init {train.init}: fine-tuning keeps the checkpoint's model and geometry, but "
                          f"the config sets {', '.join(bad)}; drop those options")


def override_bits(searched, given, name: str) -> tuple[int, ...]:
    """MSSA's bits with the given entries (0, 1, or None = keep the searched bit)."""
    if given is None:
        return tuple(int(v) for v in searched)
    if len(given) != len(searched) or any(v not in (0, 1, None) for v in given):
        raise ConfigError(f"{name} must list {len(searched)} entries of 0, 1 or null (R, G, B, D), got {given}")
    return tuple(int(s) if g is None else int(g) for s, g in zip(searched, given))


__all__ = ["AGENTS", "ARM_SCHEDULES", "INIT_FIELDS", "LABEL_DEPTHS", "AttackConfig", "LabelSearch", "MSSAConfig",
           "Resolved", "SurrogateSpec", "SynthSpec", "check_init", "init_layer", "init_values", "layer_as_recorded", "normalise",
           "override_bits", "resolve_attack", "stored_config"]
