"""Defence evaluations of several seeds' attack runs folded into one table: strength against stealth.

`semba audit evaluate` measures one attack run; a result is a mean over seeds with an interval.
`summarize` reads the evaluation.json of each seed's evaluation and gives, per measure, the
per-seed values, their mean and a 95 % t-interval over the seeds (semba.attack.lift.t_interval,
the interval the grids use), so the shipped recipe's defender table is read like its grids.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from ..attack.lift import t_interval
from ..config import ConfigError


@dataclass
class Measure:
    part: str  # the evaluation part it comes from (stealth, strip, finetune, ...)
    name: str  # what is measured, as a reader says it
    unit: str  # "%" (fractions shown as percent), "points" (a lift), "dB", "" (a plain number)
    values: list[float] = field(default_factory=list)
    runs: list[str] = field(default_factory=list)

    def add(self, run: str, v) -> None:
        if v is not None:
            self.values.append(float(v))
            self.runs.append(run)

    @property
    def scale(self) -> float:
        return 100.0 if self.unit in ("%", "points") else 1.0

    @property
    def mean(self) -> float | None:
        return sum(self.values) / len(self.values) if self.values else None

    @property
    def interval(self) -> tuple[float, float] | None:
        ci = t_interval(self.values) if len(self.values) >= 2 else None
        if ci is not None and self.unit in ("%", "points"):  # a share lies in [0, 1], a lift in [-1, 1]
            lo = 0.0 if self.unit == "%" else -1.0
            ci = (max(ci[0], lo), min(ci[1], 1.0))
        return ci

    def to_dict(self) -> dict:
        return {"part": self.part, "measure": self.name, "unit": self.unit, "values": self.values, "runs": self.runs,
                "mean": self.mean, "interval": list(self.interval) if self.interval else None}


def _load(path: Path) -> dict:
    from ..runs import EvaluationDir

    return EvaluationDir(path).settings()  # names the file where it is missing or unreadable


def _measures(evals: list[tuple[str, dict]]) -> list[Measure]:
    out: dict[tuple[str, str], Measure] = {}

    def put(part: str, name: str, unit: str, run: str, v) -> None:
        out.setdefault((part, name), Measure(part, name, unit)).add(run, v)

    for run, e in evals:
        ft = e.get("finetune")
        if ft:
            for row in ft["rows"]:
                when = "the poisoned model" if row["epochs"] == 0 else f"after {row['epochs']} epochs of clean fine-tuning"
                put("strength", f"lift, {when}", "points", run, row.get("lift"))
                put("strength", f"A-Acc, {when}", "%", run, row.get("a_acc"))
                put("strength", f"C-Acc, {when}", "%", run, row.get("c_acc"))
        rb = e.get("robustness")
        if rb:
            for name, v in rb["perturbations"].items():
                put("the world", f"lift, trigger {name}", "points", run, v.get("lift"))
                put("the world", f"clean arm's A-Acc, trigger {name}", "%", run, v.get("a_acc_clean_model"))
        mt = e.get("mitigation")
        if mt:
            for key, label in (("fine_pruning", "fine-pruning"), ("abl", "ABL")):
                put("repair", f"lift after {label}", "points", run, mt[key].get("lift"))
                put("repair", f"C-Acc after {label}", "%", run, mt[key].get("c_acc"))
            abl = mt["abl"]
            put("repair", "ABL: share of the poisoned images it isolates", "%", run,
                abl["isolated_poisoned"] / abl["n_poisoned"] if abl.get("n_poisoned") else None)
        st = e.get("strip")
        if st:
            put("detection", "STRIP: triggered test images refused (poisoned model)", "%", run,
                st["poisoned"]["refused_triggered"])
            put("detection", "STRIP: clean test images refused (poisoned model)", "%", run, st["poisoned"]["fpr"])
            put("detection", "STRIP: triggered test images refused (clean arm)", "%", run,
                st["clean"]["refused_triggered"])
        for row in e.get("data") or []:
            what = f"data audit ({row.get('method', 'patch')}, {100 * row['rate']:g} % poisoned)"
            put("detection", f"{what}: recall", "%", run, row.get("recall"))
            put("detection", f"{what}: false positives", "%", run, row.get("fpr"))
        md = e.get("model")
        if md:
            put("detection", "trigger inversion: models told apart", "%", run, md["told_apart"] / md["n_models"])
        sl = e.get("stealth")
        if sl:
            put("stealth", "the trigger's share of the view", "%", run, sl.get("view_share"))
            for ch in ("rgb", "depth"):
                put("stealth", f"PSNR of a poisoned view, {ch} (median)", "dB", run,
                    (sl.get(f"psnr_{ch}_db") or {}).get("median"))
                put("stealth", f"SSIM of a poisoned view, {ch} (median)", "", run, (sl.get(f"ssim_{ch}") or {}).get("median"))
    return list(out.values())


PART_KEYS = ("data", "model", "mitigation", "finetune", "stealth", "strip", "robustness")


def summarize(evaluations, names=None) -> dict:
    """The per-measure table over the given evaluation folders (one per seed's attack run).
    names: a label per folder (default: the attack run's folder name)."""
    paths = [Path(p) for p in evaluations]
    if not paths:
        raise ConfigError("summarize needs at least one evaluation folder")
    loaded = [_load(p) for p in paths]
    labels = list(names) if names else [Path(e.get("attack_run") or p).name for p, e in zip(paths, loaded)]
    # Folders that evaluated the same attack run (parts measured apart, e.g. the model audit) are
    # read as one; a part measured in two of them is refused.
    merged: dict[str, dict] = {}
    for p, label, e in zip(paths, labels, loaded):
        have = merged.setdefault(label, {})
        twice = sorted(k for k in e if k in PART_KEYS and k in have)
        if twice:
            raise ConfigError(f"{p}: part(s) {twice} of attack run {label} measured twice among the evaluations")
        have.update(e)
    measures = _measures(list(merged.items()))
    labels = list(merged)
    return {"evaluations": [str(p) for p in paths], "runs": labels,
            "machines": sorted({json.dumps(e.get("machine"), sort_keys=True) for e in loaded}),
            "measures": [m.to_dict() for m in measures]}


def _fmt(v: float | None, unit: str) -> str:
    if v is None:
        return "—"
    if unit in ("%", "points"):
        return f"{100 * v:.1f}"
    return f"{v:.1f}" if unit == "dB" else f"{v:.3f}"


def _per_run(m: dict, runs: list[str]) -> str:
    """Each run's value, named where not every run measured it."""
    if m["runs"] == runs:
        return ", ".join(_fmt(v, m["unit"]) for v in m["values"])
    return ", ".join(f"{r} {_fmt(v, m['unit'])}" for r, v in zip(m["runs"], m["values"]))


PARTS_ORDER = ("strength", "the world", "repair", "detection", "stealth")


def markdown(s: dict) -> str:
    lines = ["# The shipped recipe against a defender, over seeds", "",
             f"Attack runs: {', '.join(f'`{r}`' for r in s['runs'])}. Mean over the runs that measured it, a 95 % "
             "t-interval over them (two or more), and each run's value. Percent for shares and A-Acc/C-Acc, points for "
             "lifts.", ""]
    by_part: dict[str, list[dict]] = {}
    for m in s["measures"]:
        by_part.setdefault(m["part"], []).append(m)
    for part in [p for p in PARTS_ORDER if p in by_part]:
        lines += [f"## {part[0].upper()}{part[1:]}", "", "| measure | runs | mean | 95 % interval | per run |",
                  "|---|---|---|---|---|"]
        for m in by_part[part]:
            ci = m["interval"]
            unit = m["unit"]
            tail = f" {unit}" if unit == "dB" else ""
            lines.append(f"| {m['measure']} | {len(m['values'])} | {_fmt(m['mean'], unit)}{tail} | "
                         f"{'—' if not ci else f'[{_fmt(ci[0], unit)}, {_fmt(ci[1], unit)}]'} | "
                         f"{_per_run(m, s['runs'])} |")
        lines.append("")
    return "\n".join(lines)


def lift_figure(s: dict, out: Path) -> Path | None:
    """The lift under each condition (the poisoned model, fine-tuned, repaired, perturbed), mean and
    interval over the runs, one dot per run."""
    rows = [m for m in s["measures"] if m["unit"] == "points" and m["values"]]
    if not rows:
        return None
    from ..plots.draw import plt

    fig, ax = plt.subplots(figsize=(7.5, 0.32 * len(rows) + 1.2))
    for y, m in enumerate(rows):
        vals = [100 * v for v in m["values"]]
        ax.scatter(vals, [y] * len(vals), s=12, color="0.55", zorder=2)
        mean = 100 * m["mean"]
        ci = m["interval"]
        err = [[mean - 100 * ci[0]], [100 * ci[1] - mean]] if ci else None
        ax.errorbar([mean], [y], xerr=err, fmt="o", color="C3", capsize=3, zorder=3)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_yticks(range(len(rows)), [m["measure"].replace("lift, ", "").replace("lift ", "") for m in rows], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("lift over the clean arm, points (mean, 95 % t-interval over seeds; grey: each seed)")
    ax.set_xlim(-105, 105)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def write_summary(evaluations, out, names=None) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = summarize(evaluations, names)
    from ..jsonio import write_json
    from ..runs import SUMMARY

    write_json(out / SUMMARY, s)
    fig = lift_figure(s, out / "lift.png")
    text = markdown(s) + ("\n![the lift under each condition](lift.png)\n" if fig else "")
    (out / "summary.md").write_text(text)
    return s


__all__ = ["Measure", "lift_figure", "markdown", "summarize", "write_summary"]
