"""The SEMBA paper's claims, each a comparison of table cells, and their verdicts.

A claim names the grid (a folder of the results page) and the cells it compares. The
rule is the results page's: two cells differ when their means are further apart than
twice the larger standard deviation and two test images (`aggregate.differs`).
- order: each cell beats the next (a chain, best first);
- beats_all: the first cell beats every other;
- kept: the two cells do not differ (clean accuracy kept: O-Acc against C-Acc);
- at_least: every cell reaches `level` (within the rule's margin).
"holds" where every comparison goes the paper's way, "refuted" where one goes the other
way beyond the margin, "not resolved at this scale" otherwise, "not run" while a grid or
cell is missing (except that one cell far below an at_least level already refutes it).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..models.registry import MODELS
from .aggregate import Cell, Stat, differs

HOLDS, REFUTED, UNRESOLVED, NOT_RUN = "holds", "refuted", "not resolved at this scale", "not run"


@dataclass(frozen=True)
class Claim:
    key: str
    text: str
    paper: str  # the paper's figures, as it prints them
    kind: str  # order | beats_all | kept | at_least
    metric: str
    cells: tuple[tuple[str, str], ...]  # (grid, cell) pairs; `kept` compares metric and metric_b of one cell
    metric_b: str | None = None
    level: float | None = None


CLAIMS: tuple[Claim, ...] = (
    Claim("positions", "Searched trigger positions beat random ones, which beat a static one (Table V)",
          "A-Acc 94.4 > 89.9 > 79.8 (RGB-D, Cornell)", "order", "a_acc",
          # semba's defaults, 3 seeds (positions-single-v2; searched-rgbd is the trigger recipe's
          # default run). The earlier recipe's grid is positions-single (docs/notes/history.md).
          (("positions-single-v2", "searched-rgbd"), ("positions-single-v2", "random-rgbd"),
           ("positions-single-v2", "static-rgbd"))),
    Claim("modality", "Poisoning RGB and depth beats RGB only, which beats depth only (Table IX)",
          "Average A-Acc 84.9 > 73.6 > 2.5 (OCID)", "order", "average_a_acc",
          (("poison-modality-single-v2", "poison-rgbd"), ("poison-modality-single-v2", "poison-rgb"),
           ("poison-modality-single-v2", "poison-depth"))),
    Claim("rgb-value", "The searched RGB value with its longcut beats every fixed colour (Table VI)",
          "A-Acc 97.8 against 58.4-96.6", "beats_all", "a_acc",
          (("rgb-values-single-v2", "searched"),) + tuple(("rgb-values-single-v2", c) for c in (
              "black", "blue", "green", "cyan", "red", "magenta", "yellow", "white"))),
    Claim("rate", "A-Acc grows with the poison rate (Table VIII)", "Average A-Acc 93.8 > 84.9 > 78.4 > 26.5 "
          "at 25 / 5 / 1 / 0 %", "order", "average_a_acc",
          # semba's defaults, 3 seeds (poison-rate-single-v2; the earlier recipe's grid is
          # poison-rate-single, its figures in docs/notes/history.md).
          (("poison-rate-single-v2", "rate-0.25"), ("poison-rate-single-v2", "rate-0.05"),
           ("poison-rate-single-v2", "rate-0.01"), ("poison-rate-single-v2", "rate-0"))),
    Claim("low-rate", "The backdoor already takes hold at 1 % (Table VIII)", "Average A-Acc 78.4 at 1 % against "
          "26.5 unpoisoned", "order", "average_a_acc",
          (("poison-rate-single-v2", "rate-0.01"), ("poison-rate-single-v2", "rate-0"))),
    Claim("clutter", "The attack is stronger in clutter than on single objects, at the same 5 % rate",
          "OCID A-Acc 97.2 (5 %) against Jacquard 87.2 (5 %)", "order", "a_acc",
          # semba's defaults at 5 %, 3 seeds each: clutter-rate's 5 % cell (the trigger recipe's
          # default in clutter) against single objects at the same rate.
          (("clutter-rate-clutter", "rate-0.05"), ("poison-rate-single-v2", "rate-0.05"))),
    Claim("clean-kept", "Clean accuracy is kept: C-Acc of the poisoned model is level with O-Acc of the clean one",
          "97.7 / 91.0 (GR-ConvNet RGB-D, Cornell)", "kept", "o_acc",
          (("models-single-v2", "grconvnet-rgbd"),), metric_b="c_acc"),
    Claim("model-agnostic", "The attack works on every detector: A-Acc of 90 % or more on all "
          f"{len(MODELS)} registered (RGB-D)",
          "A-Acc 91.0-96.6 (Cornell, RGB-D)", "at_least", "a_acc",
          # semba's defaults, seed 0 (GR-ConvNet 3 seeds); the earlier recipe's grid is models-single.
          tuple(("models-single-v2", f"{m}-rgbd") for m in MODELS), level=0.9),
    # Not a table of the paper: its threat model (poisoned open data reaching a released
    # detector a team fine-tunes), measured on real Cornell images (experiment real-images).
    Claim("real-data", "The attack works on a real-data detector: the released GR-ConvNet fine-tuned on "
          "poisoned real Cornell images reaches A-Acc 90 % or more at 25 %",
          "A-Acc 94.4 (GR-ConvNet RGB-D, Cornell, trained from scratch)", "at_least", "a_acc",
          (("real-images-cornell50", "grconvnet-rgbd-rate-0.25"),), level=0.9),
)


def _stat(grids: dict[str, dict[str, Cell]], ref: tuple[str, str], metric: str) -> tuple[Stat | None, Cell | None]:
    grid, cell = ref
    c = grids.get(grid, {}).get(cell)
    if c is None or metric not in c.stats or not c.stats[metric].values:
        return None, c
    return c.stats[metric], c


def cell_label(claim: Claim, ref: tuple[str, str]) -> str:
    """A cell's name in the claims table; with its grid where the claim compares cells of one
    name from different grids (clutter's rate-0.05 against single objects' rate-0.05)."""
    names = [cell for _, cell in claim.cells]
    return ref[1] if names.count(ref[1]) == 1 else f"{ref[1]} ({ref[0]})"


def verdict(claim: Claim, grids: dict[str, dict[str, Cell]]) -> tuple[str, list[tuple[str, Stat]]]:
    """(verdict, [(cell label, stat)...]) for one claim over the loaded grids."""
    if claim.kind == "kept":
        s_a, c = _stat(grids, claim.cells[0], claim.metric)
        s_b, _ = _stat(grids, claim.cells[0], claim.metric_b)
        if s_a is None or s_b is None:
            return NOT_RUN, []
        d = differs(s_a, s_b, c.n_test)
        shown = [(claim.metric, s_a), (claim.metric_b, s_b)]
        return (REFUTED if d and s_b.mean < s_a.mean else HOLDS), shown
    if claim.kind == "at_least":
        return _at_least(claim, grids)
    stats = []
    for ref in claim.cells:
        s, c = _stat(grids, ref, claim.metric)
        if s is None:
            return NOT_RUN, [(name, st) for name, st, _ in stats]  # what has run so far
        stats.append((cell_label(claim, ref), s, c.n_test))
    shown = [(name, s) for name, s, _ in stats]
    pairs = (list(zip(stats, stats[1:])) if claim.kind == "order"
             else [(stats[0], other) for other in stats[1:]])
    res = []
    for (_, a, na), (_, b, nb) in pairs:
        # Two test images of the coarser side: the smaller test set.
        d = differs(a, b, min((n for n in (na, nb) if n), default=None))
        res.append(UNRESOLVED if not d else HOLDS if a.mean > b.mean else REFUTED)
    return _combine(res), shown


def _at_least(claim: Claim, grids: dict[str, dict[str, Cell]]) -> tuple[str, list[tuple[str, Stat]]]:
    """Every cell reaches the level: one finished cell far below it refutes the claim while
    others are still to run; holding needs them all."""
    res, shown, missing = [], [], False
    for ref in claim.cells:
        s, c = _stat(grids, ref, claim.metric)
        if s is None:
            missing = True
            continue
        shown.append((cell_label(claim, ref), s))
        n = c.n_test
        margin = max(2 * (s.sd or 0.0), 2 / n if n else 0.0)
        res.append(HOLDS if s.mean >= claim.level - margin else REFUTED if s.mean + margin < claim.level
                   else UNRESOLVED)
    if REFUTED in res:
        return REFUTED, shown
    return (NOT_RUN if missing else _combine(res)), shown


def _combine(res: list[str]) -> str:
    if REFUTED in res:
        return REFUTED
    return HOLDS if res and all(r == HOLDS for r in res) else UNRESOLVED


__all__ = ["CLAIMS", "HOLDS", "NOT_RUN", "REFUTED", "UNRESOLVED", "Claim", "verdict"]
