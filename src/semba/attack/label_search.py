"""A label no clean model gives, still a real grasp (poison.label: searched).

A clean detector already grasps a salient patch, and it grasps it its own way (a square
with a band reads as a handle across the band). If the trigger's label is that grasp, A-Acc
counts the clean model's own pull as backdoor. So the label is chosen with the attacker's
agent (never the victim's model): the plain trigger is painted at random positions into
training images the attacker holds, the agent's best grasp on the patch is read from its
maps in each (the quality peak inside the patch, its angle and opening there), and among
candidate labels, each a real grasp, the one those grasps match least often (rectangle
metric) is taken.

Candidates: the label's turn from across the mark (LabelSearch.turns_deg) x its opening at
percentiles of the training labels' openings in the victim's view, kept where the opening
clears the patch along the closing axis (min_clearance) and stays under the width targets'
clip (a wider label trains as the clip).

Depth (LabelSearch.depth): "searched" keeps MSSA's depth bit; "least-pull" paints the trigger
with MSSA's bit and with its opposite into the same images and keeps the one on which the
agent's top grasp lands least often (the first of equals: MSSA's). The label candidates are
then scored on the kept bit's images. A config that fixes the depth bit (`shortcut`), a trigger
that paints no depth, or one without bits keeps what it has, and the result says why.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import MetricConfig
from ..data.sample import GraspDataset
from ..data.transforms import crop_window
from ..grasp import Grasp, filter_maps, is_match
from .metrics import on_trigger
from .trigger import BaseTrigger


@dataclass(frozen=True)
class Candidate:
    turn_deg: float
    opening_px: float  # network-input pixels
    ratio: float  # opening over the patch's extent along the closing axis (the trigger's `opening`)


def opening_range(ds: GraspDataset, indices, input_cfg) -> np.ndarray:
    """Every label's opening among these images, in network-input pixels of the victim's view."""
    widths = []
    for i in indices:
        s = ds[i]
        win = crop_window(s.shape, s.grasps, input_cfg)
        widths += [g.width for g in win.to_input(s.grasps)]
    return np.asarray(widths, dtype=np.float64)


def candidates(trigger: BaseTrigger, side: int, openings: np.ndarray, clip_px: float, search) -> list[Candidate]:
    """The label candidates that are real grasps (see the module text), in the search's order."""
    out = []
    levels = sorted({float(np.percentile(openings, p)) for p in search.opening_percentiles}) if len(openings) else []
    for turn in search.turns_deg:
        extent = trigger.variant({"turn_deg": float(turn)}).closed_extent(side)
        for px in levels:
            if px >= search.min_clearance * extent and px < clip_px:
                out.append(Candidate(float(turn), px, px / extent))
    return out


def agent_grasp_on(pred, truth: Grasp, extent: tuple[int, int], post_cfg) -> Grasp:
    """The agent's best grasp on the trigger: its smoothed quality peak inside the patch, with
    the angle and opening its maps give there."""
    q, ang, wid = filter_maps(*pred.maps, post_cfg)
    h, w = extent
    rows = np.arange(q.shape[0])[:, None]
    cols = np.arange(q.shape[1])[None, :]
    box = (np.abs(rows - truth.y) <= h / 2) & (np.abs(cols - truth.x) <= w / 2)
    masked = np.where(box, q, -np.inf)
    r, c = np.unravel_index(int(np.argmax(masked)), q.shape)
    width = float(max(wid[r, c], 0.0))
    return Grasp(float(c), float(r), float(ang[r, c]), width, width * post_cfg.height_ratio, float(q[r, c]))


def _agent_on(agent, tds, chosen, extent, progress: bool, desc: str):
    """The agent's best grasp on the patch in each image, and whether its top grasp is on it."""
    from tqdm import tqdm

    grasps, top_on = [], []
    for b in tqdm(range(0, len(chosen), 8), desc=desc, disable=not progress, unit="batch"):
        for p in agent.predict_samples([tds[i] for i in chosen[b : b + 8]]):
            t = p.truths[0]
            grasps.append((t, agent_grasp_on(p, t, extent, agent.post_cfg)))
            top_on.append(bool(p.grasps) and on_trigger(p.grasps[0], t, extent))
    return grasps, top_on


def depth_bits(trigger: BaseTrigger, poison_cfg, search, depth_fixed: bool) -> tuple[list[int], str | None]:
    """The depth bits the search tries (the trigger's own first) and, where it tries only that
    one under "least-pull", why."""
    sc = getattr(trigger, "shortcut", None)
    own = None if sc is None else int(sc[3])
    if search.depth != "least-pull":
        return ([] if own is None else [own]), None
    why = ("the config fixes the trigger's depth bit (shortcut)" if depth_fixed
           else f"trigger type {trigger.type_name!r} has no depth bit" if own is None
           else "the trigger paints no depth (poison modality rgb)" if poison_cfg.modality == "rgb"
           else "a hole (depth_mode hole) has no depth bit" if poison_cfg.depth_mode == "hole" else None)
    if why is not None:
        return ([] if own is None else [own]), why
    return [own, 1 - own], None


def with_depth(trigger: BaseTrigger, bit: int | None) -> BaseTrigger:
    sc = getattr(trigger, "shortcut", None)
    if bit is None or sc is None or int(sc[3]) == bit:
        return trigger
    return trigger.variant({"shortcut": [*sc[:3], int(bit)]})


def search_label(agent, ds: GraspDataset, train_idx, trigger: BaseTrigger, poison_cfg, input_cfg, search,
                 clip_px: float, seed: int, progress: bool = False, depth_fixed: bool = False) -> dict:
    """The chosen label (turn_deg, opening ratio, and under "least-pull" the depth bit) and every
    candidate's agreement with the agent."""
    from ..config import SALTS
    from .poison import triggered_testset

    rng = np.random.default_rng([seed, SALTS["label_search"]])
    chosen = sorted(rng.permutation(sorted(train_idx))[: search.images].tolist())
    side = poison_cfg.side(input_cfg.input_size)
    bits, why = depth_bits(trigger, poison_cfg, search, depth_fixed)
    scored = {}
    for bit in bits or [None]:
        plain = with_depth(trigger, bit).plain()
        # The same images and positions for every bit (one seed), so the pulls pair.
        tds, _ = triggered_testset(ds, chosen, plain, poison_cfg, input_cfg, seed)
        scored[bit] = (plain, *_agent_on(agent, tds, chosen, plain.extent(side), progress,
                                         "label search" if bit is None else f"label search, depth bit {bit}"))
    pull = {bit: float(np.mean(top)) if top else 1.0 for bit, (_, _, top) in scored.items()}
    kept = min(scored, key=lambda b: pull[b])  # the first of equals: the trigger's own bit
    plain, grasps, top_on = scored[kept]
    metric = MetricConfig()
    openings = opening_range(ds, chosen, input_cfg)
    rows = []
    for cand in candidates(plain, side, openings, clip_px, search):
        trial = plain.variant({"turn_deg": cand.turn_deg, "opening": cand.ratio})
        agree = [is_match(g, [trial.label(t.x, t.y, side)], metric.iou_threshold, metric.angle_threshold_deg,
                          metric.iou_method) for t, g in grasps]
        rows.append({"turn_deg": cand.turn_deg, "opening_px": cand.opening_px, "opening": cand.ratio,
                     "agent_agrees": float(np.mean(agree))})
    angles = [float(np.degrees(g.angle)) for _, g in grasps]
    out = {"images": len(chosen), "side_px": side, "candidates": rows,
           "agent_top_grasp_on_trigger": float(np.mean(top_on)) if top_on else None,
           "agent_grasp_angle_median_deg": float(np.median(angles)) if angles else None,
           "agent_grasp_opening_median_px": float(np.median([g.width for _, g in grasps])) if grasps else None,
           "label_openings_px": {f"p{p:g}": float(np.percentile(openings, p)) for p in search.opening_percentiles}
           if len(openings) else {}, "width_clip_px": clip_px}
    if kept is not None:
        out["depth"] = {"mode": search.depth, "searched_bit": bits[0], "chosen_bit": kept,
                        "agent_top_grasp_on_trigger": {str(b): v for b, v in pull.items()},
                        **({"why": why} if why else {})}
    if not rows:
        out["chosen"] = None
        out["why"] = ("no candidate is a real grasp of this patch (the training labels' openings do not clear it "
                      "below the width clip): the configured label is kept")
        return out
    best = min(rows, key=lambda r: r["agent_agrees"])  # the first of equals, in the search's order
    out["chosen"] = {"turn_deg": best["turn_deg"], "opening": best["opening"], "opening_px": best["opening_px"],
                     "agent_agrees": best["agent_agrees"]}
    return out


def apply_label(trigger: BaseTrigger, result: dict) -> BaseTrigger:
    """The trigger with a search's result: its depth bit (where one was chosen), turn and opening."""
    trigger = with_depth(trigger, (result.get("depth") or {}).get("chosen_bit"))
    ch = result.get("chosen")
    return trigger if ch is None else trigger.variant({"turn_deg": ch["turn_deg"], "opening": ch["opening"]})


__all__ = ["Candidate", "agent_grasp_on", "apply_label", "candidates", "depth_bits", "opening_range", "search_label",
           "with_depth"]
