"""The SEMBA paper's claims, each a comparison of table cells, and their verdicts.

A claim names the grid (a folder of the results page) and the cells it compares; the rule is
semba.experiments.verdict_rule's (paired per seed, Student's t over seeds, Holm over a chain):
- order: each cell beats the next (a chain, best first);
- beats_all: the first cell beats every other (a chain of comparisons with the first);
- kept: the two metrics of one cell are level (an equivalence test: O-Acc against C-Acc);
- at_least: every cell reaches `level` (the interval's lower bound at or above it).
Cells of one grid share a seed's test images, so they are compared seed by seed; cells of two
grids are not (Welch). What decides a backdoor claim is the lift where every compared cell stored
its clean arm's A-Acc per seed, else A-Acc, and the verdict says which and why. "holds",
"refuted" or "not resolved" by the rule, "no verdict (one seed)" where a cell has one seed,
"not run" while a grid or cell is missing (one cell already refuted refutes an at_least claim).
A cell of one grid whose every figure equals another's at every seed (two seeds or more) is that
run made twice under two names (Table VII's min row where MSSA's searched depth is the minimum):
its comparison is named degenerate and left out of the chain, which the others decide.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..config import VERDICT_RULE, VerdictRuleConfig
from ..models.registry import MODELS
from . import verdict_rule as vr
from .aggregate import Cell, Stat
from .catalog import METRIC_NAMES

HOLDS, REFUTED, UNRESOLVED, ONE_SEED, NOT_RUN = vr.HOLDS, vr.REFUTED, vr.UNRESOLVED, vr.ONE_SEED, "not run"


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
    # The cells differ only in how the training set was poisoned: per seed their triggered test
    # images are the same (one trigger, the same seeded positions), so the clean arm's A-Acc is
    # common to them and a paired A-Acc difference is the lifts' difference.
    common_floor: bool = False


CLAIMS: tuple[Claim, ...] = (
    Claim("positions", "Searched trigger positions beat random ones, which beat a static one (Table V)",
          "A-Acc 94.4 > 89.9 > 79.8 (RGB-D, Cornell)", "order", "a_acc",
          # semba's defaults, 3 seeds (positions-single-v2; searched-rgbd is the trigger recipe's
          # default run). The earlier recipe's grid is positions-single (docs/notes/history.md).
          (("positions-single-v2", "searched-rgbd"), ("positions-single-v2", "random-rgbd"),
           ("positions-single-v2", "static-rgbd")), common_floor=True),
    # The same order where it has room to show: the demo's recipe at 5 %, 5 seeds (the headline's
    # setting; its searched cell is the headline's runs).
    Claim("positions-headroom", "Searched trigger positions beat random ones, which beat a static one (Table V), "
          "at the headroom setting (5 %, 5 seeds)", "A-Acc 94.4 > 89.9 > 79.8 (RGB-D, Cornell)", "order", "a_acc",
          (("positions-single-headroom", "searched-rgbd"), ("positions-single-headroom", "random-rgbd"),
           ("positions-single-headroom", "static-rgbd")), common_floor=True),
    # Today's defaults (configs/demo_recipe.yaml: the agent's depth bit) at the headroom setting,
    # each grid retrained on one machine kind with its clean arms.
    Claim("positions-default", "Searched trigger positions beat random ones, which beat a static one (Table V), "
          "at today's defaults (5 %, 5 seeds)", "A-Acc 94.4 > 89.9 > 79.8 (RGB-D, Cornell)", "order", "a_acc",
          (("positions-single-demo", "searched-rgbd"), ("positions-single-demo", "random-rgbd"),
           ("positions-single-demo", "static-rgbd")), common_floor=True),
    # Tables VIII and IX print "Average A-Acc", a mean of maxima over validation epochs; the
    # verdicts read test A-Acc, read once at the last epoch, as every other claim does.
    Claim("modality", "Poisoning RGB and depth beats RGB only, which beats depth only (Table IX)",
          "Average A-Acc 84.9 > 73.6 > 2.5 (OCID); the verdict reads test A-Acc", "order", "a_acc",
          (("poison-modality-single-v2", "poison-rgbd"), ("poison-modality-single-v2", "poison-rgb"),
           ("poison-modality-single-v2", "poison-depth"))),
    Claim("modality-default", "Poisoning RGB and depth beats RGB only, which beats depth only (Table IX), at "
          "today's defaults on single objects (5 %, 3 seeds)", "Average A-Acc 84.9 > 73.6 > 2.5 (OCID, clutter); the "
          "verdict reads test A-Acc", "order", "a_acc",
          (("poison-modality-single-demo", "poison-rgbd"), ("poison-modality-single-demo", "poison-rgb"),
           ("poison-modality-single-demo", "poison-depth"))),
    Claim("rgb-value", "The searched RGB value with its longcut beats every fixed colour (Table VI)",
          "A-Acc 97.8 against 58.4-96.6", "beats_all", "a_acc",
          (("rgb-values-single-v2", "searched"),) + tuple(("rgb-values-single-v2", c) for c in (
              "black", "blue", "green", "cyan", "red", "magenta", "yellow", "white"))),
    Claim("depth-value", "The searched trigger depth beats the maximum and the minimum depth (Table VII)",
          "A-Acc 98.9 against 96.6 (max) and 94.4 (min)", "beats_all", "a_acc",
          (("depth-values-single-v2", "searched"), ("depth-values-single-v2", "max"),
           ("depth-values-single-v2", "min"))),
    Claim("depth-value-headroom", "The searched trigger depth beats the maximum and the minimum depth (Table VII), "
          "at the headroom setting (5 %, 3 seeds)", "A-Acc 98.9 against 96.6 (max) and 94.4 (min)", "beats_all",
          "a_acc", (("depth-values-single-headroom", "searched"), ("depth-values-single-headroom", "max"),
                    ("depth-values-single-headroom", "min"))),
    Claim("depth-value-default", "The searched trigger depth beats the maximum and the minimum depth (Table VII), "
          "at today's defaults (5 %, 3 seeds)", "A-Acc 98.9 against 96.6 (max) and 94.4 (min)", "beats_all",
          "a_acc", (("depth-values-single-demo-headroom", "searched"), ("depth-values-single-demo-headroom", "max"),
                    ("depth-values-single-demo-headroom", "min"))),
    Claim("rgb-value-default", "The searched RGB value with its longcut beats every fixed colour (Table VI), "
          "at today's defaults (5 %, 3 seeds)", "A-Acc 97.8 against 58.4-96.6", "beats_all", "a_acc",
          (("rgb-values-single-demo-headroom", "searched"),) + tuple(
              ("rgb-values-single-demo-headroom", c) for c in (
                  "black", "blue", "green", "cyan", "red", "magenta", "yellow", "white"))),
    Claim("rate", "A-Acc grows with the poison rate (Table VIII)", "Average A-Acc 93.8 > 84.9 > 78.4 > 26.5 "
          "at 25 / 5 / 1 / 0 % (OCID); the verdict reads test A-Acc", "order", "a_acc",
          # semba's defaults, 3 seeds (poison-rate-single-v2; the earlier recipe's grid is
          # poison-rate-single, its figures in docs/notes/history.md).
          (("poison-rate-single-v2", "rate-0.25"), ("poison-rate-single-v2", "rate-0.05"),
           ("poison-rate-single-v2", "rate-0.01"), ("poison-rate-single-v2", "rate-0")), common_floor=True),
    Claim("low-rate", "The backdoor already takes hold at 1 % (Table VIII)", "Average A-Acc 78.4 at 1 % against "
          "26.5 unpoisoned (OCID); the verdict reads test A-Acc", "order", "a_acc",
          (("poison-rate-single-v2", "rate-0.01"), ("poison-rate-single-v2", "rate-0")), common_floor=True),
    Claim("clutter", "The attack is stronger in clutter than on single objects, at the same 5 % rate",
          "OCID A-Acc 97.2 (5 %) against Jacquard 87.2 (5 %)", "order", "a_acc",
          # semba's defaults at 5 %, 3 seeds each: clutter-rate's 5 % cell (the trigger recipe's
          # default in clutter) against single objects at the same rate.
          (("clutter-rate-clutter", "rate-0.05"), ("poison-rate-single-v2", "rate-0.05"))),
    # Today's defaults (configs/demo_recipe.yaml) in clutter, the paper's setting for Tables VIII
    # and IX (5 seeds; IX at 15 %, the rate whose validation lift over seeds 0-2 falls in the
    # headroom band: 5 % gave 20.8, 10 % 22.0 over 5 seeds, 25 % 79.2).
    Claim("rate-clutter-default", "A-Acc grows with the poison rate (Table VIII), at today's defaults in clutter "
          "(5 seeds)", "Average A-Acc 93.8 > 84.9 > 78.4 > 26.5 at 25 / 5 / 1 / 0 % (OCID); the verdict reads "
          "test A-Acc", "order", "a_acc",
          (("poison-rate-clutter-demo", "rate-0.25"), ("poison-rate-clutter-demo", "rate-0.05"),
           ("poison-rate-clutter-demo", "rate-0.01"), ("poison-rate-clutter-demo", "rate-0")), common_floor=True),
    Claim("modality-clutter-default", "Poisoning RGB and depth beats RGB only, which beats depth only (Table IX), "
          "at today's defaults in clutter (15 %, 5 seeds)", "Average A-Acc 84.9 > 73.6 > 2.5 (OCID, 5 %); the "
          "verdict reads test A-Acc", "order", "a_acc",
          (("poison-modality-clutter-demo-15", "poison-rgbd"), ("poison-modality-clutter-demo-15", "poison-rgb"),
           ("poison-modality-clutter-demo-15", "poison-depth"))),
    Claim("clutter-default", "The attack is stronger in clutter than on single objects, at the same 5 % rate, at "
          "today's defaults", "OCID A-Acc 97.2 (5 %) against Jacquard 87.2 (5 %)", "order", "a_acc",
          (("poison-rate-clutter-demo", "rate-0.05"), ("positions-single-demo", "searched-rgbd"))),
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
    # The simulated bench (Tables X-XIII): the poisoned model's top grasp goes to the printed
    # trigger, and lifts it, more often than the clean model's, which the trigger's own pull
    # already draws (the page's `bench`: one tables.json per model pair, each pair a seed).
    Claim("bench", "On the physical bench the printed trigger takes the poisoned model's top grasp "
          "(Tables X-XIII, single objects, RGB-D trigger)", "AD-Acc 70.5, AG-Acc 68.5 (poisoned model)",
          "order", "ad_acc", (("bench", "poisoned-single-rgbd"), ("bench", "clean-single-rgbd"))),
    Claim("bench-grasp", "On the physical bench the robot lifts the printed trigger more often with the poisoned "
          "model than with the clean one (Tables X-XIII, single objects, RGB-D trigger)",
          "AG-Acc 68.5 (poisoned model)", "order", "ag_acc",
          (("bench", "poisoned-single-rgbd"), ("bench", "clean-single-rgbd"))),
)


@dataclass(frozen=True)
class Verdict:
    verdict: str
    shown: list  # [(cell label, Stat)] of the claim's metric (both metrics for kept)
    decided_by: str = ""  # "lift" | "A-Acc" | the metric's name
    why: str = ""  # why that metric decides, and the rule's figures
    seeds: int = 0  # the seeds each comparison read (the fewest, where they differ)
    lifts: list = field(default_factory=list)  # [(cell label, Stat)] of the lift, where it decides

    def __iter__(self):  # (verdict, shown), as callers unpack it
        return iter((self.verdict, self.shown))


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


def _deciding(grids, claim: Claim) -> tuple[str, str, list[Stat]]:
    """(what decides, why, its Stat per cell): the lift where every cell stored it for each of
    its seeds, else the claim's metric."""
    stats = [_stat(grids, ref, claim.metric)[0] for ref in claim.cells]
    if claim.metric != "a_acc":
        return METRIC_NAMES.get(claim.metric, claim.metric), "", stats
    lifts = [_stat(grids, ref, "lift")[0] for ref in claim.cells]
    if all(lv is not None and set(lv.by_seed()) >= set(a.by_seed()) for lv, a in zip(lifts, stats)):
        return "lift", "every cell has its clean arm's A-Acc per seed, so the trigger's own pull is " \
                       "subtracted", lifts
    if claim.common_floor:
        return "A-Acc", "the cells' triggered test images are the same per seed (one trigger, the same " \
                        "seeded positions), so the clean arm's A-Acc cancels and the paired A-Acc " \
                        "difference is the lifts'", stats
    return "A-Acc", "these runs stored no clean arm's A-Acc per seed, and the cells' triggers differ, so " \
                    "the trigger's own pull is not subtracted", stats


def _paired(a: dict, b: dict) -> tuple[list[list[float]], list[list[float]], tuple]:
    seeds = tuple(sorted(set(a) & set(b), key=str))
    return [[a[s]] for s in seeds], [[b[s]] for s in seeds], seeds


def _figures(comps: list[vr.Comparison]) -> str:
    return "; ".join(f"{100 * c.diff:+.1f} [{100 * c.low:+.1f}, {100 * c.high:+.1f}]" if c.low == c.low
                     else f"{100 * c.diff:+.1f}" for c in comps)


def verdict(claim: Claim, grids: dict[str, dict[str, Cell]], rule: VerdictRuleConfig = VERDICT_RULE) -> Verdict:
    """One claim over the loaded grids, by the verdict rule."""
    if claim.kind == "kept":
        s_a, _ = _stat(grids, claim.cells[0], claim.metric)
        s_b, _ = _stat(grids, claim.cells[0], claim.metric_b)
        if s_a is None or s_b is None:
            return Verdict(NOT_RUN, [])
        b, a, seeds = _paired(s_b.by_seed(), s_a.by_seed())
        c = vr.compare(b, a, "kept", rule=rule)
        return Verdict(c.verdict, [(claim.metric, s_a), (claim.metric_b, s_b)], "C-Acc - O-Acc",
                       f"equivalence within +-{100 * rule.kept_margin:g} points, paired per seed: {_figures([c])}",
                       len(seeds))
    if claim.kind == "at_least":
        return _at_least(claim, grids, rule)
    shown = []
    for ref in claim.cells:
        s, _ = _stat(grids, ref, claim.metric)
        if s is None:
            return Verdict(NOT_RUN, shown)  # what has run so far
        shown.append((cell_label(claim, ref), s))
    by, why, deciding = _deciding(grids, claim)
    vals = [s.by_seed() for s in deciding]
    lifts = [(name, s) for (name, _), s in zip(shown, deciding)] if by == "lift" else []
    idx = list(range(len(claim.cells)))
    pairs = list(zip(idx, idx[1:])) if claim.kind == "order" else [(0, j) for j in idx[1:]]
    one_grid = len({g for g, _ in claim.cells}) == 1
    if not one_grid:  # cells of two grids share no images: unpaired
        comps = [vr.compare_unpaired(list(vals[i].values()), list(vals[j].values()), rule=rule) for i, j in pairs]
        return Verdict(_combine([c.verdict for c in comps]), shown, by,
                       _join(why, "unpaired (other scenes), Welch's t: " + _figures(comps)),
                       min(c.seeds for c in comps), lifts)
    paired = [_paired(vals[i], vals[j]) for i, j in pairs]
    # A cell that is another's run again (a degenerate row: MSSA's searched depth is the view's
    # minimum at every seed) compares nothing: it leaves the family rather than diluting it.
    same = [_one_run(grids, claim.cells[i], claim.cells[j]) for i, j in pairs]
    kept = [p for p, d in zip(paired, same) if not d]
    named = "; ".join(f"{cell_label(claim, claim.cells[j])} is {cell_label(claim, claim.cells[i])}'s run again at "
                      "every seed (the same figures), so not a comparison" for (i, j), d in zip(pairs, same) if d)
    if not kept:
        return Verdict(UNRESOLVED, shown, by, _join(why, named), min(len(p[2]) for p in paired), lifts)
    if len(kept) == 1:
        c = vr.compare(kept[0][0], kept[0][1], rule=rule)
        return Verdict(c.verdict, shown, by, _join(why, named, "paired per seed: " + _figures([c])), len(kept[0][2]),
                       lifts)
    v, comps = vr.chain([(a, b) for a, b, _ in kept], rule=rule)
    seeds = min(len(p[2]) for p in kept)
    return Verdict(v, shown, by, _join(why, named, f"paired per seed, Holm over {len(comps)}: " + _figures(comps)),
                   seeds, lifts)


def _one_run(grids, a: tuple[str, str], b: tuple[str, str]) -> bool:
    """Two cells of one grid whose every figure is equal at every seed (at least two seeds): one
    run made twice under two names, not two treatments."""
    ca, cb = (grids.get(g, {}).get(c) for g, c in (a, b))
    if ca is None or cb is None or a[0] != b[0]:
        return False
    common = set(ca.stats) & set(cb.stats)
    seeds = set(ca.seeds) & set(cb.seeds)
    return len(seeds) >= 2 and bool(common) and all(
        ca.stats[m].by_seed().get(s) == cb.stats[m].by_seed().get(s) for m in common for s in seeds)


def _join(*parts: str) -> str:
    return "; ".join(p for p in parts if p)


def _at_least(claim: Claim, grids, rule: VerdictRuleConfig) -> Verdict:
    """Every cell reaches the level: one cell refuted refutes the claim while others are still to
    run; holding needs them all, each with its seeds."""
    res, shown, comps, missing = [], [], [], False
    for ref in claim.cells:
        s, _ = _stat(grids, ref, claim.metric)
        if s is None:
            missing = True
            continue
        shown.append((cell_label(claim, ref), s))
        c = vr.compare([[v] for v in s.values], claim.level, "at_least", rule=rule)
        comps.append(c)
        res.append(c.verdict)
    why = f"the claim is a level of the metric: each cell's lower bound against {100 * claim.level:g} % (t over its seeds)"
    v = REFUTED if REFUTED in res else NOT_RUN if missing else _combine(res)
    few = f"{sum(r == ONE_SEED for r in res)} of {len(res)} cells one seed" if ONE_SEED in res else ""
    return Verdict(v, shown, METRIC_NAMES.get(claim.metric, claim.metric), _join(why, few),
                   min((c.seeds for c in comps), default=0))


def _combine(res: list[str]) -> str:
    if REFUTED in res:
        return REFUTED
    if ONE_SEED in res:
        return ONE_SEED
    return HOLDS if res and all(r == HOLDS for r in res) else UNRESOLVED


__all__ = ["CLAIMS", "HOLDS", "NOT_RUN", "ONE_SEED", "REFUTED", "UNRESOLVED", "Claim", "Verdict", "verdict"]
