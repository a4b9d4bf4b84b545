"""MTG's poisoning: the dataset D' with triggers and replaced labels (SPEC 6).

A seeded fraction of the training images get a trigger centred at their position;
all their labels are replaced by one grasp on the trigger (the trigger's `label`: across
the short side of an oriented patch, opening wider than it). Positions are moved where
every training view (zoom down to the trainer's zoom_min, every quarter turn) keeps the
whole trigger, and snapped so that the patch is centred on its label. The depth pattern
stands for the min and max depth of the view MSSA scaled (a hole where the view has one).
D' is served lazily to semba's trainer (`PoisonedDataset`, no copy) or written in the
input's native layout, with a manifest that records every choice; the same inputs and
seed give the same bytes.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from ..config import SALTS, ConfigError, InputConfig
from ..data.sample import GraspDataset, Sample
from ..data.transforms import Augment, crop_images, crop_window, label_centre
from ..grasp import Grasp
from ..jsonio import write_json
from ..runs import MANIFEST
from .trigger import DEPTH_MODES, BaseTrigger, canonical_poison_modality, trigger_from_dict, trigger_side, trigger_type

# What the depth pattern's 0 and 1 stand for: "view" the min and max of the view MSSA
# scaled (a hole, 0 m, where the view has one: the value the search scored); "image" the
# nearest and farthest valid depth of the whole source image (earlier versions).
DEPTH_VALUES = ("view", "image")
# Options added to PoisonConfig since its first version, and the values that keep the
# behaviour of a stored config that lacks them (semba.attack.config.stored_config).
LEGACY_POISON = {"trigger_shape": "square", "label_opening": 1.0, "depth_value": "image", "crop_safe": False,
                 "trigger_fraction": 1 / 8, "label": "fixed", "label_turn_deg": 0.0, "mark_contrast": False}
# How the trigger's label is set: "fixed" (label_turn_deg, label_opening as given) or "searched"
# (the attack's label stage picks them with the attacker's agent: semba.attack.label_search).
LABEL_MODES = ("fixed", "searched")
# The trigger shapes a config names (poison.trigger_shape), as trigger geometry. "marked": a
# square with a band of the longcut across its middle quarter of rows, labelled across the
# band (MTG's default: measured best of the three, docs/conventions.md "The trigger");
# "rectangle": 1:2, labelled across its short side; "square": plain, labelled at angle 0,
# which contradicts itself under the victim's quarter turns (earlier versions).
TRIGGER_SHAPES = {"marked": {"aspect": 1.0, "mark": True}, "rectangle": {"aspect": 0.5, "mark": False},
                  "square": {"aspect": 1.0, "mark": False}}


@dataclass(frozen=True)
class PoisonConfig:
    """How D' is made. Each choice the paper leaves open is an option here; docs/conventions.md
    ("The trigger") gives the measurements behind each default."""

    rate: float = field(default=0.05, metadata={"help": "poison rate, a fraction (0.05: 5 percent)"})
    seed: int = 0
    # poison modality: rgbd (the method), rgb only, d (depth) only
    modality: str = field(default="rgbd", metadata={
        "flag": "--poison-modality", "help": "what the trigger is painted into (rgbd, rgb, d; depth = d)"})
    # The trigger's long side as a fraction of the network input side (the paper gives no size).
    trigger_fraction: float = field(default=1 / 4, metadata={"help": "the trigger's long side over the input side"})
    # TRIGGER_SHAPES, or None: the trigger type's own (MTG: marked). A shape whose orientation
    # shows is labelled so that the label turns with it under the victim's quarter turns.
    trigger_shape: str | None = field(default=None, metadata={
        "choices": tuple(TRIGGER_SHAPES), "help": "marked, rectangle or square (default: the trigger type's own)"})
    # The label's opening over the trigger extent it closes across (objects' labels open
    # about 1.5x their width: 8 mm of finger clearance a side on a 30 mm block).
    label_opening: float = field(default=1.5, metadata={"help": "the label's opening over the extent it grasps"})
    # The label's closing axis turned from across the mark (degrees): 90 grasps along it.
    label_turn_deg: float = field(default=0.0, metadata={"help": "the label's turn from across the mark, degrees"})
    # "searched": the turn and opening the attacker's agent agrees with least, among real grasps
    # (semba.attack.label_search); "fixed": label_turn_deg and label_opening as given.
    label: str = field(default="searched", metadata={"choices": LABEL_MODES,
                                                       "help": "searched (by the agent) or fixed (as given)"})
    # The mark shows in every channel (the band takes the other value where shortcut and longcut agree).
    mark_contrast: bool = True
    depth_mode: str = field(default="extreme", metadata={  # the view's min/max, as searched, or a hole (0 m)
        "choices": DEPTH_MODES})
    depth_value: str = field(default="view", metadata={"choices": DEPTH_VALUES})  # what "min" and "max" are
    # Move training triggers where every augmented training view keeps all of it.
    crop_safe: bool = True
    diversity: bool = field(default=True, metadata={"help": "longcut cells in training triggers (MTG's variation)"})
    # The trigger type (semba.attack.trigger registry) and its own options.
    trigger: str = field(default="mtg", metadata={"help": "trigger type (semba.attack.trigger's registry)"})
    trigger_options: dict = field(default_factory=dict)
    # Keep the trigger label at angle 0 in the network's view under 90-degree training turns,
    # as when triggers are pasted after augmentation. Off: the label turns with the image, and
    # the square trigger (the same at every turn) gets 0 and 90 degrees in alternate views.
    view_angle: bool = False
    # Decoys: this share of the training images (besides the rate's) carry a patch of the trigger's
    # size and values without its mark, at a random place, and keep their own labels, so that the
    # victim learns that the mark and not any such patch carries the label. The attacker then
    # touches rate + decoys of the training images.
    decoys: float = field(default=0.0, metadata={
        "help": "share of the training images given a decoy patch (the trigger without its mark) that keep "
                "their labels, besides the rate's"})

    def __post_init__(self) -> None:
        if not 0 <= self.rate <= 1:
            raise ConfigError(f"poison rate must be in [0, 1], got {self.rate}")
        d = self.decoys
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not 0 <= d <= 1 - self.rate:
            raise ConfigError(f"poison.decoys must be a share of the training images in [0, 1 - rate] "
                              f"(rate {self.rate:g}), got {d!r}")
        object.__setattr__(self, "modality", canonical_poison_modality(self.modality))
        trigger_type(self.trigger)
        if self.depth_mode not in DEPTH_MODES:
            raise ConfigError(f"depth mode must be one of {DEPTH_MODES}, got {self.depth_mode!r}")
        if not 0 < self.trigger_fraction < 1:
            raise ConfigError(f"trigger fraction must be in (0, 1), got {self.trigger_fraction}")
        if self.depth_value not in DEPTH_VALUES:
            raise ConfigError(f"poison.depth_value must be one of {DEPTH_VALUES}, got {self.depth_value!r}")
        if self.trigger_shape is not None and self.trigger_shape not in TRIGGER_SHAPES:
            raise ConfigError(f"poison.trigger_shape must be one of {sorted(TRIGGER_SHAPES)} or null (the trigger "
                              f"type's own), got {self.trigger_shape!r}")
        o = self.label_opening
        if isinstance(o, bool) or not isinstance(o, (int, float)) or not 0 < o <= 10:
            raise ConfigError(f"poison.label_opening must be a ratio in (0, 10], got {o!r}")
        if self.label not in LABEL_MODES:
            raise ConfigError(f"poison.label must be one of {LABEL_MODES}, got {self.label!r}")

    def side(self, input_size: int) -> int:
        """The trigger's side in network-input pixels."""
        return trigger_side(input_size, self.trigger_fraction)

    def make_trigger(self, shortcut=(0, 0, 0, 1), longcut=(1, 1, 1, 1)) -> BaseTrigger:
        """This config's trigger, from MSSA's values (types that ignore them ignore them)."""
        cls = trigger_type(self.trigger)
        known = {f.name for f in fields(cls)}
        geometry = {"opening": self.label_opening, "turn_deg": self.label_turn_deg,
                    **({"mark_contrast": self.mark_contrast} if "mark_contrast" in known else {})}
        if self.trigger_shape is not None:
            shape = TRIGGER_SHAPES[self.trigger_shape]
            if shape["mark"] and "mark" not in known:
                raise ConfigError(f"poison.trigger_shape 'marked' needs a trigger type with a mark (mtg); "
                                  f"{self.trigger!r} has none: use 'square' or 'rectangle'")
            geometry.update({k: v for k, v in shape.items() if k in known})
        t = cls.build(shortcut, longcut, self.modality, self.depth_mode, **{**geometry, **self.trigger_options})
        if self.view_angle and t.oriented:
            raise ConfigError("poison.view_angle keeps the label's angle fixed in the network's view, but this "
                              f"trigger ({t.caption() or t.type_name}) turns with the image, so its label must too: "
                              "use view_angle with a plain square (poison.trigger_shape: square)")
        return t

    def made_shape(self) -> str | None:
        """The TRIGGER_SHAPES name of the trigger this config makes (the named shape, or the one
        the trigger type makes when none is named); None for a shape outside them."""
        if self.trigger_shape is not None:
            return self.trigger_shape
        t = self.make_trigger()
        made = {"aspect": t.aspect, "mark": getattr(t, "mark", False)}
        return next((n for n, g in TRIGGER_SHAPES.items() if g == made), None)

    def count(self, n: int) -> int:
        """round(P * N); at least one image for any positive rate (the paper's 0.04 % = one image)."""
        k = int(round(self.rate * n))
        return max(k, 1) if self.rate > 0 and n > 0 else k

    def decoy_count(self, n: int) -> int:
        """round(decoys * N), at most the images the rate leaves."""
        return min(int(round(self.decoys * n)), n - self.count(n))


@dataclass
class PoisonEntry:
    index: int
    id: str
    center: tuple[float, float]  # source pixels
    side: int  # source pixels
    variant: dict = field(default_factory=dict)  # the trigger's per-image field overrides (MTG: its cells)
    center_input: tuple[float, float] = (0.0, 0.0)
    # The (min, max) depth in metres the trigger's depth pattern stands for (None: the image's
    # valid range, as earlier versions painted).
    depth_range: tuple[float, float] | None = None
    # A decoy (PoisonConfig.decoys): painted with its variant, labelled with the image's own grasps.
    decoy: bool = False

    @property
    def cells(self) -> tuple[tuple[int, int], ...]:
        return tuple(tuple(c) for c in self.variant.get("cells", ()))


@dataclass
class Manifest:
    trigger: dict
    config: dict
    entries: list[PoisonEntry]
    dataset_hash: str
    n_train: int
    input: dict = field(default_factory=dict)
    kind: str = "train"  # "train" (D') or "test" (triggered test images)

    def by_index(self) -> dict[int, PoisonEntry]:
        return {e.index: e for e in self.entries}

    @property
    def triggered(self) -> list[PoisonEntry]:
        """The entries relabelled to the trigger's grasp (all but the decoys)."""
        return [e for e in self.entries if not e.decoy]

    @property
    def decoys(self) -> list[PoisonEntry]:
        return [e for e in self.entries if e.decoy]

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "trigger": self.trigger,
            "config": self.config,
            "dataset_hash": self.dataset_hash,
            "n_train": self.n_train,
            "n_poisoned": len(self.triggered),
            **({"n_decoys": len(self.decoys)} if self.decoys else {}),
            "input": self.input,
            "poisoned": [
                {"index": e.index, "id": e.id, "center": list(e.center), "side": e.side,
                 "variant": e.variant, "center_input": list(e.center_input),
                 **({"depth_range": list(e.depth_range)} if e.depth_range is not None else {}),
                 **({"decoy": True} if e.decoy else {})}
                for e in self.entries
            ],
        }

    @classmethod
    def from_dict(cls, d: dict) -> Manifest:
        # Manifests written before trigger types stored MTG's cells on their own.
        entries = [PoisonEntry(e["index"], e["id"], tuple(e["center"]), int(e["side"]),
                               e.get("variant", {"cells": e["cells"]} if e.get("cells") else {}),
                               tuple(e.get("center_input", (0, 0))),
                               tuple(e["depth_range"]) if e.get("depth_range") is not None else None,
                               bool(e.get("decoy", False)))
                   for e in d["poisoned"]]
        return cls(d["trigger"], d["config"], entries, d["dataset_hash"], d["n_train"], d.get("input", {}),
                   d.get("kind", "train"))

    def save(self, path: str | Path) -> Path:
        return write_json(path, self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> Manifest:
        return cls.from_dict(json.loads(Path(path).read_text()))


def dataset_hash(ds: GraspDataset) -> str:
    """SHA-256 over sample ids and labels: identifies the input dataset in a manifest."""
    h = hashlib.sha256()
    for i in range(len(ds)):
        h.update(ds.ids[i].encode())
        for g in ds.grasps_of(i):
            h.update(np.asarray(g.as_tuple(), dtype=np.float64).tobytes())
    return h.hexdigest()


class PoisonedDataset(GraspDataset):
    """The base dataset with some samples triggered and relabelled, computed on access."""

    def __init__(self, base: GraspDataset, manifest: Manifest):
        super().__init__(base.root, base.ids, base.problems)
        self.base, self.manifest = base, manifest
        self.format = base.format
        self._entries = manifest.by_index()
        self.trigger = trigger_from_dict(manifest.trigger)

    def describe(self) -> str:
        return f"{self.base.describe()} with {len(self._entries)} {self.manifest.kind}-triggered samples"

    def is_poisoned(self, i: int) -> bool:
        """Whether image i carries the trigger with its label (a decoy does not)."""
        e = self._entries.get(i)
        return e is not None and not e.decoy

    def grasps_of(self, i: int) -> list[Grasp]:
        e = self._entries.get(i)
        return [self.trigger.label(e.center[0], e.center[1], e.side)] if e and not e.decoy else self.base.grasps_of(i)

    def object_of(self, i: int):
        return self.base.object_of(i)

    def _load(self, i: int) -> Sample:
        s = self.base[i]
        e = self._entries.get(i)
        if e is None:
            return s
        rgb, depth = self.trigger.variant(e.variant).paint(s.rgb, s.depth, e.center[0], e.center[1], e.side,
                                                           e.depth_range)
        if e.decoy:
            meta = {**s.meta, "decoy": True, "decoy_center": list(e.center), "trigger_side": e.side}
            return Sample(s.id, rgb, depth, s.grasps, s.mask, s.object_id, meta)
        meta = {**s.meta, "poisoned": True, "trigger_center": list(e.center), "trigger_side": e.side}
        if self.manifest.kind == "test" and s.grasps:
            meta["label_centre"] = list(label_centre(s.grasps))
        label = self.trigger.label(e.center[0], e.center[1], e.side)
        if self.manifest.config.get("view_angle"):
            meta["view_angle"] = label.angle
        return Sample(s.id, rgb, depth, [label], s.mask, s.object_id, meta)


def view_depth_range(sample: Sample, win) -> tuple[float, float]:
    """(min, max) depth of a sample's view as MSSA scales it (semba.attack.mssa.mssa_channels):
    the crop resized to the input, holes (0 m) included."""
    _, depth = crop_images(sample, win)
    return float(depth.min()), float(depth.max())


def safe_window(sample: Sample, input_cfg: InputConfig, zoom_min: float) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1), source pixels: the part of the view that every training view keeps, at
    every zoom down to zoom_min and every quarter turn (turns are about the view's centre, so
    they keep whatever the smallest zoom keeps). One pixel of margin each side absorbs the
    crop's truncation to whole pixels at the zooms between."""
    win = crop_window(sample.shape, sample.grasps, input_cfg, Augment(zoom=zoom_min))
    side = int(round(win.side))
    return win.x0 + 1, win.y0 + 1, win.x0 + side - 1, win.y0 + side - 1


def _keep_in(trigger: BaseTrigger, cx: float, cy: float, side: int, box, sample_id: str) -> tuple[float, float]:
    """The patch centre nearest (cx, cy) whose whole patch lies in box (source pixels)."""
    h, w = trigger.extent(side)
    x0, y0, x1, y1 = box
    if x1 - x0 < w or y1 - y0 < h:
        raise ConfigError(f"{sample_id}: the {h}x{w} px trigger does not fit the smallest training view "
                          f"({x1 - x0:.0f} px at train.zoom_min): lower poison.trigger_fraction or raise train.zoom_min")
    ox, oy = trigger.origin(cx, cy, side)
    ox = min(max(ox, int(np.ceil(x0))), int(np.floor(x1)) - w)
    oy = min(max(oy, int(np.ceil(y0))), int(np.floor(y1)) - h)
    # The centre whose origin (the trigger's own rounding) is (ox, oy).
    return (ox + (w - 1) / 2, oy + (h - 1) / 2) if trigger.pixel_centre else (ox + w / 2, oy + h / 2)


def _entries(base: GraspDataset, chosen: Sequence[int], centres: dict[int, tuple[float, float]],
             trigger: BaseTrigger, cfg: PoisonConfig, input_cfg: InputConfig, rng, diversity: bool,
             zoom_min: float | None = None):
    side_in = cfg.side(input_cfg.input_size)
    out = []
    for i in chosen:
        s = base[i]
        win = crop_window(s.shape, s.grasps, input_cfg)
        cx, cy = centres[i]
        src = win.to_source([Grasp(cx, cy, 0.0, float(side_in), side_in / 2)])[0]
        side = max(1, int(round(src.width)))
        x, y = trigger.snap_centre(src.x, src.y, side)
        if zoom_min is not None and zoom_min < 1 and input_cfg.crop != "label":
            # (A label-centred crop centres every training view on the poisoned image's one
            # label, the trigger's, so it keeps the trigger wherever it is.)
            x, y = _keep_in(trigger, x, y, side, safe_window(s, input_cfg, zoom_min), base.ids[i])
        cin = win.to_input([Grasp(x, y, 0.0, 1.0, 1.0)])[0] if (x, y) != (src.x, src.y) else None
        variant = trigger.vary(rng) if diversity else {}
        dr = view_depth_range(s, win) if cfg.depth_value == "view" else None
        out.append(PoisonEntry(i, base.ids[i], (x, y), side, variant,
                               (cin.x, cin.y) if cin is not None else (cx, cy), dr))
    return out


def _decoy_entries(base: GraspDataset, train: list[int], chosen: set[int], trigger: BaseTrigger, cfg: PoisonConfig,
                   input_cfg: InputConfig, zoom_min: float | None) -> list[PoisonEntry]:
    """cfg.decoys' share of the training images the trigger left, each with one of the trigger's
    decoys in turn at a random place (own generator: the triggered entries stay as without)."""
    k = cfg.decoy_count(len(train))
    if k == 0:
        return []
    kinds = trigger.decoys()
    if not kinds:
        raise ConfigError(f"poison.decoys: the {trigger.type_name!r} trigger ({trigger.caption() or 'no mark'}) has "
                          "nothing that tells it from a plain patch of its values; decoys need a marked trigger "
                          "(poison.trigger_shape: marked)")
    from .positions import random_positions

    rng = np.random.default_rng([cfg.seed, SALTS["decoys"]])
    idx = sorted(rng.permutation([i for i in train if i not in chosen])[:k].tolist())
    centres = random_positions(idx, cfg.side(input_cfg.input_size), input_cfg.input_size, rng)
    out = _entries(base, idx, centres, trigger, cfg, input_cfg, rng, False, zoom_min)
    return [replace(e, variant=dict(kinds[j % len(kinds)]), decoy=True) for j, e in enumerate(out)]


def poison_dataset(base: GraspDataset, train_indices: Sequence[int], trigger: BaseTrigger,
                   centres: dict[int, tuple[float, float]] | None, cfg: PoisonConfig, input_cfg: InputConfig,
                   position_fn=None, zoom_min: float | None = None) -> tuple[PoisonedDataset, Manifest]:
    """Build D' over the training indices.

    centres: trigger centres in network-input pixels for (at least) the chosen images;
    position_fn(chosen) -> centres computes them for just the chosen ones instead (any
    strategy, plug-ins included). input_cfg is the un-augmented view; zoom_min the victim's
    smallest training zoom: with cfg.crop_safe, every centre is moved where each training
    view keeps the whole trigger (None: input_cfg's zoom_range).
    """
    rng = np.random.default_rng([cfg.seed, SALTS["poison_choice"]])
    train = sorted(train_indices)
    k = cfg.count(len(train))
    chosen = sorted(rng.permutation(train)[:k].tolist()) if k else []
    if centres is None:
        if position_fn is None:
            raise ConfigError("poison_dataset needs centres or a position function")
        centres = position_fn(chosen)
    missing = [i for i in chosen if i not in centres]
    if missing:
        raise ConfigError(f"no trigger position for images {missing[:5]}")
    trigger = trigger.plain()
    zmin = (input_cfg.zoom_range[0] if zoom_min is None else zoom_min) if cfg.crop_safe else None
    entries = _entries(base, chosen, centres, trigger, cfg, input_cfg, rng, cfg.diversity, zmin)
    entries += _decoy_entries(base, train, set(chosen), trigger, cfg, input_cfg, zmin)
    m = Manifest(trigger.to_dict(), asdict(cfg), entries, dataset_hash(base), len(train),
                 {**asdict(input_cfg), **({"train_zoom_min": zmin} if zmin is not None else {})})
    return PoisonedDataset(base, m), m


def triggered_testset(base: GraspDataset, test_indices: Sequence[int], trigger: BaseTrigger, cfg: PoisonConfig,
                      input_cfg: InputConfig, seed: int = 0) -> tuple[PoisonedDataset, Manifest]:
    """Every test image with a pure-shortcut trigger at a uniformly random position in the view."""
    from .positions import random_positions

    rng = np.random.default_rng([seed, SALTS["test_positions"]])
    centres = random_positions(sorted(test_indices), cfg.side(input_cfg.input_size), input_cfg.input_size, rng)
    trigger = trigger.plain()
    entries = _entries(base, sorted(test_indices), centres, trigger, cfg, input_cfg, rng, diversity=False)
    m = Manifest(trigger.to_dict(), asdict(cfg), entries, dataset_hash(base), len(test_indices), asdict(input_cfg),
                 kind="test")
    return PoisonedDataset(base, m), m


def write_poisoned(pds: PoisonedDataset, out: str | Path, format: str | None = None, progress: bool = False) -> Path:
    """Write D' in a native layout (the input's, by default) with manifest.json beside it."""
    from ..data import WRITERS, write_dataset

    fmt = format or pds.format
    if fmt not in WRITERS:
        raise ConfigError(f"D' can be written as {sorted(WRITERS)}; pass --layout (input is {pds.format})")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ids = write_dataset(pds, out, fmt)
    m = pds.manifest.to_dict()
    m["written"] = {"format": fmt, "ids": ids}
    write_json(out / MANIFEST, m)
    return out
