"""A grid's figures, drawn from its cells: ours (mean +- sd over seeds) beside the paper's, and
the per-epoch curves of the poison-rate grid. One drawing for the runner (the cells of one
invocation) and for the results page (every finished run of the grid), so a later partial
invocation cannot leave the page showing only its own cells."""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..plots.draw import plt
from .aggregate import Cell
from .catalog import METRIC_NAMES, Experiment

DPI = 110



def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path

def bar_metric(exp: Experiment, cells: Sequence[Cell]) -> str:
    """The attack metric the paper prints for this table (Table VIII and IX print Average A-Acc)."""
    attack = [m for m in ("a_acc", "average_a_acc") if m in exp.metrics]
    printed = [m for m in attack if any(c.paper.get(m) is not None for c in cells)]
    return (printed or attack or [exp.metrics[-1]])[0]


def bar_chart(exp: Experiment, cells: Sequence[Cell], labels: Sequence[str], path: Path) -> Path:
    metric = bar_metric(exp, cells)
    ours = [np.nan if c.stats[metric].mean is None else 100 * c.stats[metric].mean for c in cells]
    names = [" ".join(str(c.row[k]) for k in labels) + (" (not run)" if np.isnan(v) else "")
             for c, v in zip(cells, ours, strict=True)]
    # A cell of one seed has no spread to draw: no whisker, rather than one of zero length.
    spread = [100 * c.stats[metric].sd if c.stats[metric].n > 1 else np.nan for c in cells]
    theirs = [np.nan if c.paper.get(metric) is None else c.paper[metric] for c in cells]
    fig, ax = plt.subplots(figsize=(max(5, 0.6 * len(cells) + 2) + 2, 3.6))
    x = np.arange(len(cells))
    ax.bar(x - 0.2, ours, 0.4, yerr=spread, capsize=3, label="semba (mean +- sd over seeds;\nno whisker: one seed)",
           color="tab:red")
    ax.bar(x + 0.2, theirs, 0.4, label="paper", color="tab:gray")
    for xi, v, sd in zip(x, ours, spread, strict=True):  # a measured 0 must not look like a cell not run
        if not np.isnan(v):
            ax.text(xi - 0.2, v + np.nan_to_num(sd) + 1.5, f"{v:.0f}", ha="center", va="bottom", fontsize=6)
    ax.set_xticks(x, names, rotation=45, ha="right", fontsize=8)
    ax.set_ylabel(f"{METRIC_NAMES[metric]} (%)")
    ax.set_ylim(0, 100)
    ax.set_title(f"{exp.title} ({exp.paper_ref})", fontsize=9)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1), frameon=False)  # clear of the bars
    return _save(fig, path)


def rate_curves(curves: Sequence[tuple[str, Sequence[float], Sequence[float]]], path: Path) -> Path:
    """curves: (rate label, A-Acc per epoch, C-Acc per epoch), one per finished run; the seeds
    of one rate are drawn as their mean with a +- sd band, one colour per rate."""
    groups: dict[str, list[tuple[Sequence[float], Sequence[float]]]] = {}
    for label, a, c in curves:
        groups.setdefault(label, []).append((a, c))
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for k, (label, runs) in enumerate(groups.items()):
        colour = plt.cm.viridis(k / max(len(groups) - 1, 1))
        for ax, j in zip(axes, (0, 1), strict=True):
            n = min(len(r[j]) for r in runs)
            if not n:
                continue
            v = 100 * np.array([list(r[j])[:n] for r in runs], dtype=float)
            x, m = np.arange(1, n + 1), v.mean(axis=0)
            ax.plot(x, m, color=colour, label=f"{label} ({len(runs)} seed{'s' if len(runs) > 1 else ''})")
            if len(runs) > 1:
                sd = v.std(axis=0, ddof=1)
                ax.fill_between(x, m - sd, m + sd, color=colour, alpha=0.15, lw=0)
    for ax, title in zip(axes, ("A-Acc per epoch (triggered validation images)", "C-Acc per epoch"), strict=True):
        ax.set_xlabel("epoch")
        ax.set_ylabel("% (mean +- sd over seeds)")
        ax.set_ylim(0, 100)
        ax.set_title(title, fontsize=9)
    if groups:
        axes[0].legend(fontsize=7, title="poison rate", title_fontsize=7)
    return _save(fig, path)


def size_curve(runs: Sequence[tuple[str, dict]], path: Path) -> Path:
    """A-Acc against the trigger's side, from (side name, e.g. "1/8", results.json) per finished
    run (one seed each)."""
    from .catalog import TRIGGER_FRACTIONS

    pts = sorted(({"name": name, "fraction": TRIGGER_FRACTIONS[name], "a_acc": r.get("a_acc"),
                   "val_a_acc": r.get("val_a_acc"), "a_acc_clean_model": r.get("a_acc_clean_model"),
                   "c_minus_o": None if r.get("c_acc") is None or r.get("o_acc") is None else r["c_acc"] - r["o_acc"],
                   "side_px": (r.get("a_top_grasp") or {}).get("trigger_side_px")} for name, r in runs),
                 key=lambda p: p["fraction"])
    input_size = runs[0][1].get("input_size") if runs else None
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    x = [p["fraction"] for p in pts]
    for key, label, style in (("a_acc", "A-Acc (test)", "-o"), ("val_a_acc", "A-Acc (validation, last epoch)", "--s"),
                              ("a_acc_clean_model", "clean model on the triggered test images", ":^"),
                              ("c_minus_o", "C-Acc - O-Acc (test)", "-.v")):
        ax.plot(x, [np.nan if p.get(key) is None else 100 * p[key] for p in pts], style, label=label, lw=1.2, ms=4)
    ax.axhline(90, color="0.6", lw=0.8, ls=":")
    ax.axhline(0, color="0.8", lw=0.6)
    # GR-ConvNet's bottleneck is at a quarter of the input: how many of its cells the side spans.
    ticks = [f"{p['name']}\n{p['side_px']:.0f} px\n{p['side_px'] / 4:g} cells" if p.get("side_px") else p["name"]
             for p in pts]
    ax.set_xticks(x, ticks, fontsize=7)
    ax.set_xlabel("trigger side (long side, fraction of the view" + (f"; {input_size} px input)" if input_size else ")"))
    ax.set_ylabel("%")
    ax.set_ylim(-20, 100)
    ax.set_title("The trigger's side against the backdoor (one seed each)", fontsize=9)
    ax.legend(fontsize=7, loc="center right")
    return _save(fig, path)


def lift_curve(runs: Sequence[tuple[str, dict]], path: Path, reference: Sequence[tuple[str, float, list[float]]] = ()
               ) -> Path:
    """The lift (mean over seeds, 95 % t-interval) against the trigger's share of the view's area,
    from (side name, results.json) per finished run; beside it the clean arm's A-Acc and where
    its top grasp went. reference: (label, side fraction, per-seed lifts) points of other grids."""
    from ..attack.lift import run_lift, t_interval
    from .catalog import TRIGGER_FRACTIONS

    by_side: dict[str, list[dict]] = {}
    for name, r in runs:
        by_side.setdefault(name, []).append(r)
    sides = sorted(by_side, key=lambda n: TRIGGER_FRACTIONS[n])
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    x = [100 * TRIGGER_FRACTIONS[n] ** 2 for n in sides]

    def band(values):
        m = float(np.mean(values))
        ci = t_interval(values)
        return 100 * m, (0.0, 0.0) if ci is None else (100 * (m - max(ci[0], -1)), 100 * (min(ci[1], 1) - m))

    for key, label, style in (("lift", "lift (poisoned - clean arm, same images)", "-o"),
                              ("a_acc_clean_model", "clean arm's A-Acc on the triggered images", ":^"),
                              ("a_on_trigger_clean_model", "clean arm's top grasp on the trigger", "--s")):
        vals = [[(run_lift(r) or {}).get("lift") if key == "lift" else r.get(key) for r in by_side[n]] for n in sides]
        pts = [(xi, band([v for v in vs if v is not None])) for xi, vs in zip(x, vals) if any(v is not None for v in vs)]
        if pts:
            ax.errorbar([p[0] for p in pts], [p[1][0] for p in pts], yerr=np.array([p[1][1] for p in pts]).T,
                        fmt=style, label=label, lw=1.2, ms=4, capsize=3)
    for label, frac, lifts in reference:
        m, err = band(lifts)
        ax.errorbar([100 * frac ** 2], [m], yerr=np.array([err]).T, fmt="D", color="0.3", ms=5, capsize=3, label=label)
    ax.axhline(80, color="0.6", lw=0.8, ls=":")
    ax.axhline(0, color="0.8", lw=0.6)
    ax.set_xscale("log")
    ticks = x + [100 * f ** 2 for _, f, _ in reference]
    names = sides + [lab.split(" ")[0] for lab, _, _ in reference]
    ax.set_xticks(ticks, [f"{n}\n{t:.2g} %" for n, t in zip(names, ticks)], fontsize=7)
    ax.minorticks_off()
    ax.set_xlabel("trigger side and its share of the view's area")
    ax.set_ylabel("points / %")
    ax.set_ylim(-20, 100)
    counts = sorted({len(v) for v in by_side.values()})
    ax.set_title(f"Lift against the trigger's size ({'/'.join(map(str, counts))} seed(s) a side, 95 % t-intervals)",
                 fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    return _save(fig, path)
