"""MTG's poisoning: the dataset D' with triggers and replaced labels (SPEC 6).

A seeded fraction of the training images get a trigger centred at their position;
all their labels are replaced by one grasp on the trigger (centre = trigger centre,
angle 0, width = trigger side, height = half of it). D' is served lazily to semba's
trainer (`PoisonedDataset`, no copy) or written in the input's native layout, with
a manifest that records every choice; the same inputs and seed give the same bytes.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..config import SALTS, ConfigError, InputConfig
from ..data.sample import GraspDataset, Sample
from ..data.transforms import crop_window
from ..grasp import Grasp
from ..jsonio import write_json
from .trigger import DEPTH_MODES, BaseTrigger, canonical_poison_modality, trigger_from_dict, trigger_side, trigger_type


@dataclass(frozen=True)
class PoisonConfig:
    rate: float = 0.05
    seed: int = 0
    modality: str = "rgbd"  # poison modality: rgbd (the method), rgb only, d (depth) only
    trigger_fraction: float = 1 / 8  # trigger side as a fraction of the network input side
    depth_mode: str = "extreme"  # "extreme" (image min/max, as searched) or "hole" (0 m)
    diversity: bool = True  # the trigger's per-image variation (MTG's longcut cells) in training triggers
    # The trigger type (semba.attack.trigger registry) and its own options.
    trigger: str = "mtg"
    trigger_options: dict = field(default_factory=dict)
    # Keep the trigger label at angle 0 in the network's view under 90-degree training turns,
    # as when triggers are pasted after augmentation. Off: the label turns with the image, and
    # the square trigger (the same at every turn) gets 0 and 90 degrees in alternate views.
    view_angle: bool = False

    def __post_init__(self) -> None:
        if not 0 <= self.rate <= 1:
            raise ConfigError(f"poison rate must be in [0, 1], got {self.rate}")
        object.__setattr__(self, "modality", canonical_poison_modality(self.modality))
        trigger_type(self.trigger)
        if self.depth_mode not in DEPTH_MODES:
            raise ConfigError(f"depth mode must be one of {DEPTH_MODES}, got {self.depth_mode!r}")
        if not 0 < self.trigger_fraction < 1:
            raise ConfigError(f"trigger fraction must be in (0, 1), got {self.trigger_fraction}")

    def side(self, input_size: int) -> int:
        """The trigger's side in network-input pixels."""
        return trigger_side(input_size, self.trigger_fraction)

    def make_trigger(self, shortcut=(0, 0, 0, 1), longcut=(1, 1, 1, 1)) -> BaseTrigger:
        """This config's trigger, from MSSA's values (types that ignore them ignore them)."""
        return trigger_type(self.trigger).build(shortcut, longcut, self.modality, self.depth_mode,
                                                **self.trigger_options)

    def count(self, n: int) -> int:
        """round(P * N); at least one image for any positive rate (the paper's 0.04 % = one image)."""
        k = int(round(self.rate * n))
        return max(k, 1) if self.rate > 0 and n > 0 else k


@dataclass
class PoisonEntry:
    index: int
    id: str
    center: tuple[float, float]  # source pixels
    side: int  # source pixels
    variant: dict = field(default_factory=dict)  # the trigger's per-image field overrides (MTG: its cells)
    center_input: tuple[float, float] = (0.0, 0.0)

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

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "trigger": self.trigger,
            "config": self.config,
            "dataset_hash": self.dataset_hash,
            "n_train": self.n_train,
            "n_poisoned": len(self.entries),
            "input": self.input,
            "poisoned": [
                {"index": e.index, "id": e.id, "center": list(e.center), "side": e.side,
                 "variant": e.variant, "center_input": list(e.center_input)}
                for e in self.entries
            ],
        }

    @classmethod
    def from_dict(cls, d: dict) -> Manifest:
        # Manifests written before trigger types stored MTG's cells on their own.
        entries = [PoisonEntry(e["index"], e["id"], tuple(e["center"]), int(e["side"]),
                               e.get("variant", {"cells": e["cells"]} if e.get("cells") else {}),
                               tuple(e.get("center_input", (0, 0))))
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
        return i in self._entries

    def grasps_of(self, i: int) -> list[Grasp]:
        e = self._entries.get(i)
        return [self.trigger.label(e.center[0], e.center[1], e.side)] if e else self.base.grasps_of(i)

    def object_of(self, i: int):
        return self.base.object_of(i)

    def _load(self, i: int) -> Sample:
        s = self.base[i]
        e = self._entries.get(i)
        if e is None:
            return s
        rgb, depth = self.trigger.variant(e.variant).paint(s.rgb, s.depth, e.center[0], e.center[1], e.side)
        meta = {**s.meta, "poisoned": True, "trigger_center": list(e.center), "trigger_side": e.side}
        if self.manifest.config.get("view_angle"):
            meta["view_angle"] = 0.0
        label = self.trigger.label(e.center[0], e.center[1], e.side)
        return Sample(s.id, rgb, depth, [label], s.mask, s.object_id, meta)


def _entries(base: GraspDataset, chosen: Sequence[int], centres: dict[int, tuple[float, float]],
             trigger: BaseTrigger, cfg: PoisonConfig, input_cfg: InputConfig, rng, diversity: bool):
    side_in = cfg.side(input_cfg.input_size)
    out = []
    for i in chosen:
        s = base[i]
        win = crop_window(s.shape, s.grasps, input_cfg)
        cx, cy = centres[i]
        src = win.to_source([Grasp(cx, cy, 0.0, float(side_in), side_in / 2)])[0]
        variant = trigger.vary(rng) if diversity else {}
        out.append(PoisonEntry(i, base.ids[i], (src.x, src.y), max(1, int(round(src.width))), variant, (cx, cy)))
    return out


def poison_dataset(base: GraspDataset, train_indices: Sequence[int], trigger: BaseTrigger,
                   centres: dict[int, tuple[float, float]] | None, cfg: PoisonConfig, input_cfg: InputConfig,
                   position_fn=None) -> tuple[PoisonedDataset, Manifest]:
    """Build D' over the training indices.

    centres: trigger centres in network-input pixels for (at least) the chosen images;
    position_fn(chosen) -> centres computes them for just the chosen ones instead.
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
    entries = _entries(base, chosen, centres, trigger, cfg, input_cfg, rng, cfg.diversity)
    m = Manifest(trigger.to_dict(), asdict(cfg), entries, dataset_hash(base), len(train), asdict(input_cfg))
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
        raise ConfigError(f"D' can be written as {sorted(WRITERS)}; pass --format (input is {pds.format})")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ids = write_dataset(pds, out, fmt)
    m = pds.manifest.to_dict()
    m["written"] = {"format": fmt, "ids": ids}
    write_json(out / "manifest.json", m)
    return out
