"""`semba eval --compare-protocols A,B`: where two evaluation protocols disagree, and which step does it.

Both protocols score every image; for each image where they disagree, protocol A is run
again with one of B's steps at a time (every field of `EvalProtocol` in which they
differ). A step that alone turns A's outcome into B's is named for that image; the
summary counts, per step, the images it explains. Steps can also act only together: an
image none explains alone is listed with no step.
"""

from __future__ import annotations

from dataclasses import fields, replace

from .config import EvalProtocol, MetricConfig
from .data.sample import GraspDataset


def _outcomes(checkpoint, ds: GraspDataset, idx: list[int], p: EvalProtocol, metric: MetricConfig) -> list[bool]:
    from .inference import Predictor, evaluate

    pred = Predictor.from_checkpoint(checkpoint, protocol=p)
    res = evaluate(pred, ds, idx, replace(metric, iou_method=p.iou_method))
    return [r["correct"] for r in res.per_image]


def protocol_steps(a: EvalProtocol, b: EvalProtocol) -> list[str]:
    # The split decides which images are scored, not how: both protocols score the same images here.
    return [f.name for f in fields(EvalProtocol)
            if f.name != "name" and not f.name.startswith("split_") and getattr(a, f.name) != getattr(b, f.name)]


def compare_protocols(checkpoint, ds: GraspDataset, idx: list[int], a: EvalProtocol, b: EvalProtocol,
                      metric: MetricConfig = MetricConfig()) -> dict:
    ra = _outcomes(checkpoint, ds, idx, a, metric)
    rb = _outcomes(checkpoint, ds, idx, b, metric)
    steps = protocol_steps(a, b)
    differ = [k for k in range(len(idx)) if ra[k] != rb[k]]
    explained: dict[int, list[str]] = {k: [] for k in differ}
    if differ:
        sub = [idx[k] for k in differ]
        for st in steps:
            rv = _outcomes(checkpoint, ds, sub, replace(a, name=f"{a.name}+{st}", **{st: getattr(b, st)}), metric)
            for j, k in enumerate(differ):
                if rv[j] == rb[k]:
                    explained[k].append(st)
    rows = [{"id": ds.ids[idx[k]], a.name: ra[k], b.name: rb[k], "steps": explained[k]} for k in differ]
    n = len(idx)
    return {"protocols": [a.name, b.name], "n": n, "accuracy": {a.name: sum(ra) / n if n else 0.0,
                                                               b.name: sum(rb) / n if n else 0.0},
            "steps": steps, "disagree": len(differ),
            "by_step": {st: sum(st in r["steps"] for r in rows) for st in steps},
            "unexplained": sum(not r["steps"] for r in rows), "images": rows}


def format_comparison(c: dict) -> str:
    a, b = c["protocols"]
    ok = lambda v: "hit" if v else "miss"  # noqa: E731
    lines = [f"| image | {a} | {b} | steps that alone turn {a} into {b} |", "|---|---|---|---|"]
    for r in c["images"]:
        lines.append(f"| {r['id']} | {ok(r[a])} | {ok(r[b])} | {', '.join(r['steps']) or '(only together)'} |")
    by = ", ".join(f"{k} {v}" for k, v in c["by_step"].items() if v) or "none alone"
    lines += ["", f"{a} {100 * c['accuracy'][a]:.1f} %, {b} {100 * c['accuracy'][b]:.1f} % on {c['n']} images; "
              f"they disagree on {c['disagree']}; explained alone by: {by}; by no single step: {c['unexplained']}"]
    return "\n".join(lines)
