"""Triggers as plug-ins: a protocol, a registry, and MTG's square trigger (SPEC 6).

A trigger type is one class registered under a name (`@register_trigger("name")`).
It knows how to paint itself into an RGB-D image (`rgb_pattern`, `depth_pattern`,
`mask`), the grasp label a poisoned image gets (`label`), how it varies between
poisoned training images (`vary`), how it is built from MSSA's search (`build`), how
it is stored (`to_dict` / `trigger_from_dict`, with its type name) and what it looks
like printed for the simulated bench (`physical_pattern`). Poisoning, the triggered
test set, the attack pipeline, the data audit and the bench read only this protocol,
so a new trigger is one class plus its registration.

Geometry every type shares (docs/conventions.md, "The trigger"): a patch of `extent(side)`
= (round(aspect * side), side) pixels, its long side along the image's x; a patch with a
visible orientation (aspect below 1, or MTG's mark) is labelled across its short side, so
the label turns with the patch under the victim's 90-degree training turns and never
contradicts itself; a square without a mark looks the same at every turn and keeps the
angle-0 label of earlier versions. The label opens `opening` times the extent it closes
across (a gripper must open wider than what it grasps). With `pixel_centre` the patch is
centred on its label to the pixel (`snap_centre` gives the centre it can be painted at).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..config import MODALITIES, ConfigError, canonical_modality
from ..grasp import Grasp, wrap_angle

# What a trigger is painted into: the network modalities' names (semba.config.MODALITIES).
POISON_MODALITIES = tuple(MODALITIES)  # the channels a trigger is painted into: any network input's
DEPTH_MODES = ("extreme", "hole")
# What a stored trigger (a manifest of an earlier version) without the geometry fields was:
# a square, labelled at angle 0 with the opening equal to its side, painted half a pixel
# up-left of its label. Reading it with these keeps old run folders what they were.
LEGACY_GEOMETRY = {"aspect": 1.0, "opening": 1.0, "pixel_centre": False, "mark": False}
# What a stored trigger without the later options was: its band the plain longcut.
LEGACY_OPTIONS = {"mark_contrast": False}
# Trigger patterns: MTG's (a band across the middle) and the control patch's checker.
PATTERNS = ("mark", "checker")

TRIGGERS: dict[str, type[BaseTrigger]] = {}


def register_trigger(name: str):
    """Class decorator: make a trigger type available under `name` (configs, manifests, the bench)."""

    def deco(cls):
        if name in TRIGGERS and TRIGGERS[name] is not cls:
            raise ConfigError(f"a trigger type named {name!r} is registered already ({TRIGGERS[name].__name__})")
        cls.type_name = name
        TRIGGERS[name] = cls
        return cls

    return deco


def trigger_type(name: str) -> type[BaseTrigger]:
    try:
        return TRIGGERS[name]
    except KeyError:
        raise ConfigError(f"trigger type must be one of {sorted(TRIGGERS)}, got {name!r}") from None


def trigger_from_dict(d: dict) -> BaseTrigger:
    """A stored trigger (manifests written before types existed hold MTG's square; those written
    before the shared geometry hold LEGACY_GEOMETRY's)."""
    d = dict(d)
    cls = trigger_type(d.pop("type", "mtg"))
    known = {f.name for f in fields(cls)}
    d = {**{k: v for k, v in {**LEGACY_GEOMETRY, **LEGACY_OPTIONS}.items() if k in known}, **d}
    return cls.from_dict(d)


def canonical_poison_modality(m: str) -> str:
    return canonical_modality(m, "poison modality")


def trigger_side(input_size: int, fraction: float) -> int:
    """The trigger's (long) side in network-input pixels: `fraction` of the input side."""
    return max(1, int(round(input_size * fraction)))


def _round_half_up(v: float) -> int:
    return int(np.floor(v + 0.5))


@dataclass(frozen=True)
class BaseTrigger:
    """What every trigger type shares: the parts it paints, how a hole reads in depth, its shape
    and its label.

    modality: which parts are painted (the poison modality). depth_mode: "extreme" (the depth
    pattern's 0/1 become the view's min/max depth: the values MSSA scored) or "hole" (0 m
    wherever the mask is set: the reflective patch a stereo camera cannot read). aspect: short
    side / long side (1: a square). opening: the label's opening over the extent it closes
    across. pixel_centre: the patch is centred on its label (False: earlier versions' placement).
    """

    type_name: ClassVar[str] = ""
    modality: str = "rgbd"
    depth_mode: str = "extreme"
    aspect: float = 1.0
    opening: float = 1.5
    pixel_centre: bool = True
    # The label's turn, degrees counter-clockwise on screen, from the label across the short
    # side (an oriented patch; angle 0 for a plain square): 90 grasps along the mark.
    turn_deg: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "modality", canonical_poison_modality(self.modality))
        if self.depth_mode not in DEPTH_MODES:
            raise ConfigError(f"depth_mode must be one of {DEPTH_MODES}, got {self.depth_mode!r}")
        for name, lo, hi in (("aspect", 0.0, 1.0), ("opening", 0.0, 10.0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo < v <= hi:
                raise ConfigError(f"trigger {name} must be a number in ({lo:g}, {hi:g}], got {v!r}")
        t = self.turn_deg
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not -180 <= t <= 180:
            raise ConfigError(f"trigger turn_deg must be a number of degrees in [-180, 180], got {t!r}")

    # -- what a type defines -------------------------------------------------------------------
    @classmethod
    def build(cls, shortcut, longcut, modality: str, depth_mode: str, **options) -> BaseTrigger:
        """The trigger for an attack, from MSSA's searched values and the poison options."""
        return cls(modality=modality, depth_mode=depth_mode, **options)

    def rgb_pattern(self, side: int) -> np.ndarray:
        """extent(side) x 3 uint8 colours."""
        raise NotImplementedError

    def depth_pattern(self, side: int) -> np.ndarray:
        """extent(side) values in [0, 1]: 0 = the view's minimum depth, 1 = its maximum."""
        raise NotImplementedError

    def mask(self, side: int) -> np.ndarray:
        """extent(side) bool: the pixels the trigger covers."""
        return np.ones(self.extent(side), dtype=bool)

    @property
    def oriented(self) -> bool:
        """Whether the patch looks different after a quarter turn (then its label can turn with it)."""
        return self.aspect < 1

    def vary(self, rng: np.random.Generator) -> dict:
        """Field overrides for one poisoned training image (none: every image gets the same trigger)."""
        return {}

    def plain(self) -> BaseTrigger:
        """The trigger without per-image variation (test time, the bench)."""
        return self

    def decoys(self) -> tuple[dict, ...]:
        """Field overrides that make this trigger's decoys: patches of its size and values
        without what tells the trigger apart (none: the type has nothing that marks it)."""
        return ()

    def extent(self, side: float) -> tuple[int, int]:
        """(rows, columns) of the patch whose long side is `side` pixels."""
        side = int(round(side))
        return max(1, int(round(side * self.aspect))), side

    def label(self, cx: float, cy: float, side: float) -> Grasp:
        """The grasp a poisoned image is labelled with, centred on the trigger. An oriented patch
        is grasped across its short side (the closing axis along the image's y: angle -pi/2),
        its jaws half its long side; a plain square across x (angle 0), as before. turn_deg turns
        the closing axis from there; the opening is `opening` times the patch's extent along it."""
        h, w = self.extent(side)
        base, across, along = (-np.pi / 2, h, w) if self.oriented else (0.0, w, h)
        t = np.radians(self.turn_deg)
        extent = across * abs(np.cos(t)) + along * abs(np.sin(t)) if self.turn_deg else across
        return Grasp(float(cx), float(cy), float(wrap_angle(base + t)) if self.turn_deg else base,
                     self.opening * extent, w / 2)

    def closed_extent(self, side: float) -> float:
        """The patch's extent along the label's closing axis, pixels (what the jaws close across)."""
        return self.label(0.0, 0.0, side).width / self.opening

    def snap_centre(self, cx: float, cy: float, side: int) -> tuple[float, float]:
        """The centre nearest (cx, cy) at which the patch can be painted exactly centred
        (pixel centres at integer coordinates); unchanged without pixel_centre."""
        if not self.pixel_centre:
            return float(cx), float(cy)
        x0, y0 = self.origin(cx, cy, side)
        h, w = self.extent(side)
        return x0 + (w - 1) / 2, y0 + (h - 1) / 2

    def origin(self, cx: float, cy: float, side: int) -> tuple[int, int]:
        """The patch's top-left pixel (column, row) for a centre (cx, cy)."""
        h, w = self.extent(side)
        if self.pixel_centre:
            return _round_half_up(cx - (w - 1) / 2), _round_half_up(cy - (h - 1) / 2)
        return int(round(cx - w / 2)), int(round(cy - h / 2))

    def physical_pattern(self) -> np.ndarray:
        """The face printed on the bench's trigger cube (HxWx3 uint8)."""
        return self.plain().rgb_pattern(8)

    # -- shared ---------------------------------------------------------------------------------
    def variant(self, overrides: dict) -> BaseTrigger:
        return self.from_dict({**self.to_dict(), **overrides, "type": self.type_name}) if overrides else self

    def paint(self, rgb: np.ndarray, depth: np.ndarray, cx: float, cy: float, side: int,
              depth_range: tuple[float, float] | None = None):
        """Copies of rgb and depth with the trigger centred at (cx, cy) (source pixels).

        depth_range: the (min, max) depth in metres that the depth pattern's 0 and 1 stand for:
        the view's, as MSSA scaled it (a hole, 0 m, is the minimum of a view with holes); None
        takes the nearest and farthest valid depth of the whole image (earlier versions)."""
        side = int(side)
        if side < 1:
            raise ConfigError(f"trigger side must be >= 1 pixel, got {side}")
        H, W = depth.shape
        h, w = self.extent(side)
        x0, y0 = self.origin(cx, cy, side)
        # Clip to the image (a centre moved inward never needs it; a user-given one might).
        sx0, sy0 = max(x0, 0), max(y0, 0)
        sx1, sy1 = min(x0 + w, W), min(y0 + h, H)
        if sx1 <= sx0 or sy1 <= sy0:
            raise ConfigError(f"trigger at ({cx:.1f}, {cy:.1f}) lies outside the {W}x{H} image")
        win = (slice(sy0 - y0, sy1 - y0), slice(sx0 - x0, sx1 - x0))
        m = self._checked(self.mask(side), (h, w), "mask")[win]
        rgb = rgb.copy()
        depth = depth.copy()
        if self.modality in ("rgbd", "rgb"):
            rgb[sy0:sy1, sx0:sx1][m] = self._checked(self.rgb_pattern(side), (h, w, 3), "rgb_pattern")[win][m]
        if self.modality in ("rgbd", "d"):
            if self.depth_mode == "hole":
                depth[sy0:sy1, sx0:sx1][m] = 0.0
            else:
                if depth_range is None:
                    valid = depth[depth > 0]
                    depth_range = (float(valid.min()), float(valid.max())) if valid.size else (0.0, 0.0)
                lo, hi = depth_range
                p = self._checked(self.depth_pattern(side), (h, w), "depth_pattern")[win]
                depth[sy0:sy1, sx0:sx1][m] = np.where(p >= 0.5, np.float32(hi), np.float32(lo))[m]
        return rgb, depth

    def _checked(self, a: np.ndarray, shape: tuple[int, ...], what: str) -> np.ndarray:
        if a.shape != shape:
            raise ConfigError(f"trigger type {self.type_name!r}: {what} is {a.shape[0]}x{a.shape[1]} but its extent at "
                              f"aspect {self.aspect:g} is {shape[0]}x{shape[1]} (a type that paints squares "
                              "needs poison.trigger_shape: square)")
        return a

    def to_dict(self) -> dict:
        d = {"type": self.type_name, **asdict(self)}
        return _listify(d)

    @classmethod
    def from_dict(cls, d: dict) -> BaseTrigger:
        d = {k: v for k, v in d.items() if k != "type"}
        known = {f.name for f in fields(cls)}
        bad = sorted(set(d) - known)
        if bad:
            raise ConfigError(f"unknown option(s) {bad} for trigger type {cls.type_name!r}; known: {sorted(known)}")
        return cls(**{k: _tuplify(v) for k, v in d.items()})

    def draw(self, out: str | Path, side: int = 64) -> Path:
        """PNG of the RGB pattern, with its label drawn on it, beside the depth pattern."""
        from ..plots.draw import draw_grasps, plt, save_figure

        fig, ax = plt.subplots(1, 2, figsize=(5, 2.6))
        ax[0].imshow(self.rgb_pattern(side), interpolation="nearest")
        ax[0].set_title("RGB")
        if self.depth_mode == "hole":
            ax[1].imshow(np.where(self.mask(side), 0.0, 1.0), cmap="gray", vmin=0, vmax=1)
            ax[1].set_title("depth: hole (0 m)")
        else:
            ax[1].imshow(self.depth_pattern(side), cmap="viridis", vmin=0, vmax=1, interpolation="nearest")
            ax[1].set_title("depth: 0 = min, 1 = max")
        h, w = self.extent(side)
        lab = self.label((w - 1) / 2, (h - 1) / 2, side)
        draw_grasps(ax[0], [lab], color="lime", jaw_color="red", lw=1.5)
        r = lab.to_rect()  # the label opens past the patch: show all of it
        pad = 1.0
        ax[0].set_xlim(min(r[:, 0].min(), -0.5) - pad, max(r[:, 0].max(), w - 0.5) + pad)
        ax[0].set_ylim(max(r[:, 1].max(), h - 0.5) + pad, min(r[:, 1].min(), -0.5) - pad)
        fig.suptitle(f"{self.type_name} trigger ({self.modality}) {self.caption()}\nlabel (green, jaws red): opening "
                     f"{lab.width:.1f} px at {np.degrees(lab.angle):.0f} deg, patch {h}x{w} px", fontsize=8)
        return save_figure(fig, ax, out, dpi=100)

    def caption(self) -> str:
        return ""


def _listify(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _listify(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_listify(x) for x in v]
    return v


def _tuplify(v: Any) -> Any:
    return tuple(_tuplify(x) for x in v) if isinstance(v, list) else v


def _bits(v, name) -> tuple[int, int, int, int]:
    t = tuple(int(b) for b in v)
    if len(t) != 4 or any(b not in (0, 1) for b in t):
        raise ConfigError(f"trigger {name} must be four 0/1 values (R, G, B, D), got {v!r}")
    return t


@register_trigger("mtg")
@dataclass(frozen=True)
class Trigger(BaseTrigger):
    """MTG's trigger: a patch of the shortcut value with optional longcut cells.

    shortcut / longcut: (R, G, B, D) bits. RGB bits become 0 or 255; the D bit becomes the
    view's maximum (1) or minimum (0) depth, or a hole (0 m) everywhere with
    depth_mode="hole". cells: (row, col) cells of the grid x grid split that hold the longcut
    instead (MTG's diversity, drawn per poisoned training image). aspect: the paper's
    "h x w" read as a rectangle (grasped across its short side), 1 a square. mark: a band of
    the longcut across the patch's middle quarter of rows, which gives a square a visible
    orientation (then it is labelled across the band): semba's default shape.
    """

    aspect: float = 1.0
    shortcut: tuple[int, int, int, int] = (0, 0, 0, 1)
    longcut: tuple[int, int, int, int] = (1, 1, 1, 1)
    cells: tuple[tuple[int, int], ...] = ()
    grid: int = 4
    # MTG diversity: `tries` times, with probability p, one random cell gets the longcut.
    diversity_tries: int = 2
    diversity_p: float = 0.5
    mark: bool = True
    # Where the shortcut and the longcut agree in a channel the band would not show there (a
    # depth-only victim would see a plain square): the band takes the other value in it.
    mark_contrast: bool = True
    # "mark": the trigger; "checker": the control patch (the same size and values in a 4 x 4
    # checker of shortcut and longcut, a pattern no training image carries).
    pattern: str = "mark"

    def __init__(self, shortcut=(0, 0, 0, 1), longcut=(1, 1, 1, 1), cells=(), grid=4, depth_mode="extreme",
                 modality="rgbd", diversity_tries=2, diversity_p=0.5, aspect=1.0, opening=1.5, pixel_centre=True,
                 mark=True, turn_deg=0.0, mark_contrast=True, pattern="mark"):
        # Positional order kept from before triggers were plug-ins: Trigger(shortcut, longcut, cells, ...).
        for k, v in (("shortcut", shortcut), ("longcut", longcut), ("cells", cells), ("grid", grid),
                     ("depth_mode", depth_mode), ("modality", modality), ("diversity_tries", diversity_tries),
                     ("diversity_p", diversity_p), ("aspect", aspect), ("opening", opening),
                     ("pixel_centre", pixel_centre), ("mark", mark), ("turn_deg", turn_deg),
                     ("mark_contrast", mark_contrast), ("pattern", pattern)):
            object.__setattr__(self, k, v)
        self.__post_init__()

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "shortcut", _bits(self.shortcut, "shortcut"))
        object.__setattr__(self, "longcut", _bits(self.longcut, "longcut"))
        object.__setattr__(self, "cells", tuple((int(r), int(c)) for r, c in self.cells))
        if any(not (0 <= r < self.grid and 0 <= c < self.grid) for r, c in self.cells):
            raise ConfigError(f"trigger cells must lie in the {self.grid}x{self.grid} grid, got {self.cells}")
        for name in ("mark", "mark_contrast"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"trigger {name} must be true or false, got {getattr(self, name)!r}")
        if self.pattern not in PATTERNS:
            raise ConfigError(f"trigger pattern must be one of {PATTERNS}, got {self.pattern!r}")

    @property
    def oriented(self) -> bool:
        return self.aspect < 1 or self.mark

    @classmethod
    def build(cls, shortcut, longcut, modality: str, depth_mode: str, **options) -> Trigger:
        return cls(shortcut, longcut, depth_mode=depth_mode, modality=modality, **options)

    @classmethod
    def with_diversity(cls, base: Trigger, rng: np.random.Generator) -> Trigger:
        return base.variant(base.vary(rng))

    def vary(self, rng: np.random.Generator) -> dict:
        cells: list[tuple[int, int]] = []
        for _ in range(self.diversity_tries):
            if rng.random() < self.diversity_p:
                c = (int(rng.integers(self.grid)), int(rng.integers(self.grid)))
                if c not in cells:
                    cells.append(c)
        return {"cells": [list(c) for c in cells]}

    def plain(self) -> Trigger:
        return replace(self, cells=()) if self.cells else self

    def decoys(self) -> tuple[dict, ...]:
        """The square without its band, in the shortcut's values and in the band's: the patch's
        size and both of its values, but not the mark (the control's checker is neither)."""
        if not self.mark:
            return ()
        return ({"mark": False}, {"mark": False, "shortcut": list(self.band)})

    def control(self) -> Trigger:
        """The control patch: this trigger's size, values and label in a checker no training image
        carries, scored like the trigger to show the pull of any patch."""
        return replace(self.plain(), pattern="checker")

    @property
    def band(self) -> tuple[int, int, int, int]:
        """The mark's bits: the longcut, and with mark_contrast the shortcut's opposite in every
        channel where the two agree (so the mark shows in each channel)."""
        if not self.mark_contrast:
            return self.longcut
        return tuple(1 - s if s == lc else lc for s, lc in zip(self.shortcut, self.longcut))

    def bit_map(self, side: int) -> np.ndarray:
        """extent(side) x 4 array of bits: the shortcut, with the mark and longcut cells."""
        h, w = self.extent(side)
        out = np.empty((h, w, 4), dtype=np.uint8)
        out[:] = self.shortcut
        rows = np.linspace(0, h, self.grid + 1).round().astype(int)
        cols = np.linspace(0, w, self.grid + 1).round().astype(int)
        if self.pattern == "checker":
            for r in range(self.grid):
                for c in range(self.grid):
                    if (r + c) % 2:
                        out[rows[r] : rows[r + 1], cols[c] : cols[c + 1]] = self.band
            return out
        if self.mark:
            out[int(round(h * 3 / 8)) : max(int(round(h * 5 / 8)), int(round(h * 3 / 8)) + 1)] = self.band
        for r, c in self.cells:
            out[rows[r] : rows[r + 1], cols[c] : cols[c + 1]] = self.longcut
        return out

    def rgb_pattern(self, side: int) -> np.ndarray:
        return self.bit_map(side)[..., :3] * np.uint8(255)

    def depth_pattern(self, side: int) -> np.ndarray:
        return self.bit_map(side)[..., 3].astype(np.float32)

    def caption(self) -> str:
        shape = "square" if self.aspect == 1 else f"1:{1 / self.aspect:g} rectangle"
        if self.pattern == "checker":
            return f"control: {shape} checker of shortcut {self.shortcut} and {self.band}"
        band = f" with a band {self.band}" if self.mark else ""
        return f"{shape}{band}, shortcut {self.shortcut}, longcut cells {list(self.cells)}"


__all__ = ["BaseTrigger", "DEPTH_MODES", "LEGACY_GEOMETRY", "POISON_MODALITIES", "TRIGGERS", "Trigger",
           "canonical_poison_modality", "register_trigger", "trigger_from_dict", "trigger_side", "trigger_type"]
