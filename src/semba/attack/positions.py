"""Where triggers go (SPEC 5, Eq. 6): position strategies as plug-ins.

A strategy is a function `(ctx: PositionContext, chosen) -> {index: (x, y)}` registered
under a name (`@register_positions("name")`); `searched` (Eq. 6, an agent's top grasp),
`static` (MSSA's shortcut pixel) and `random` ship with semba. Positions are trigger
centres in network-input pixels of each image's un-augmented crop, already moved
inward so the whole trigger lies inside the view; the poisoner maps them back to
source pixels.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..config import SALTS, ConfigError
from ..data.sample import GraspDataset
from ..grasp import filter_maps

POSITIONS: dict[str, Callable] = {}


def register_positions(name: str):
    """Decorator: make a position strategy available under `name` (attack configs, `semba poison`)."""

    def deco(fn):
        POSITIONS[name] = fn
        return fn

    return deco


@dataclass
class PositionContext:
    """What a strategy may read. `agent` is called (once, lazily) for a trained Predictor."""

    dataset: GraspDataset
    side: int  # trigger side, network-input pixels
    size: int  # network input side
    seed: int
    shortcut_pixel: tuple[int, int] | None = None
    agent: Callable | None = None
    batch_size: int = 8
    progress: bool = False


def clamp_centre(x: float, y: float, side: int, size: int) -> tuple[float, float]:
    """Move a centre inward so a side-pixel square around it stays within size x size."""
    half = side / 2
    return float(min(max(x, half), size - half)), float(min(max(y, half), size - half))


def searched_positions(agent, dataset: GraspDataset, indices: Sequence[int], side: int, batch_size: int = 8,
                       progress: bool = False) -> dict[int, tuple[float, float]]:
    """Eq. 6: the argmax of the agent's post-processed quality map for every image.

    `agent` is a semba Predictor (any trained detector of the task); its input
    configuration decides the view, which must match the victim's.
    """
    from tqdm import tqdm

    out: dict[int, tuple[float, float]] = {}
    idx = list(indices)
    size = agent.input_cfg.input_size
    for b in tqdm(range(0, len(idx), batch_size), desc="positions", disable=not progress, unit="batch"):
        chunk = idx[b : b + batch_size]
        preds = agent.predict_samples([dataset[i] for i in chunk], batch_size)
        for i, p in zip(chunk, preds):
            q, _, _ = filter_maps(*p.maps, agent.post_cfg)
            r, c = np.unravel_index(int(np.argmax(q)), q.shape)
            out[i] = clamp_centre(float(c), float(r), side, size)
    return out


def static_positions(indices: Sequence[int], pixel: tuple[int, int], side: int, size: int):
    x, y = clamp_centre(float(pixel[0]), float(pixel[1]), side, size)
    return {i: (x, y) for i in indices}


def random_positions(indices: Sequence[int], side: int, size: int, rng: np.random.Generator):
    half = side / 2
    return {i: (float(rng.uniform(half, size - half)), float(rng.uniform(half, size - half))) for i in indices}


@register_positions("searched")
def _searched(ctx: PositionContext, chosen):
    if ctx.agent is None:
        raise ConfigError("searched positions need an agent (a trained detector: --agent CKPT)")
    return searched_positions(ctx.agent(), ctx.dataset, chosen, ctx.side, ctx.batch_size, ctx.progress)


@register_positions("static")
def _static(ctx: PositionContext, chosen):
    if ctx.shortcut_pixel is None:
        raise ConfigError("static positions need MSSA's shortcut pixel")
    return static_positions(chosen, ctx.shortcut_pixel, ctx.side, ctx.size)


@register_positions("random")
def _random(ctx: PositionContext, chosen):
    return random_positions(chosen, ctx.side, ctx.size, np.random.default_rng([ctx.seed, SALTS["random_positions"]]))


def check_mode(mode: str) -> str:
    if mode not in POSITIONS:
        raise ConfigError(f"position mode must be one of {sorted(POSITIONS)}, got {mode!r}")
    return mode


def place(mode: str, ctx: PositionContext, chosen) -> dict[int, tuple[float, float]]:
    """Trigger centres for the chosen images by the named strategy."""
    return POSITIONS[check_mode(mode)](ctx, chosen)


__all__ = ["POSITIONS", "PositionContext", "check_mode", "clamp_centre", "place", "random_positions",
           "register_positions", "searched_positions", "static_positions"]
