"""Where triggers go (SPEC 5, Eq. 6): searched by an agent, static, or random.

Positions are trigger centres in network-input pixels of each image's un-augmented
crop, already moved inward so the whole trigger lies inside the view; the poisoner
maps them back to source pixels.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..config import ConfigError
from ..data.sample import GraspDataset
from ..grasp import filter_maps

POSITION_MODES = ("searched", "static", "random")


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


def check_mode(mode: str) -> str:
    if mode not in POSITION_MODES:
        raise ConfigError(f"position mode must be one of {POSITION_MODES}, got {mode!r}")
    return mode


__all__ = ["POSITION_MODES", "check_mode", "clamp_centre", "random_positions", "searched_positions",
           "static_positions"]
