"""The bench tables (paper Tables X-XIII): clean and poisoned checkpoints x scenarios x triggers.

`semba sim tables --clean CKPT --poisoned CKPT --out DIR` runs every bench cell (each its
own resumable bench folder) and writes tables.md / tables.csv with the paper's numbers.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path

from ..jsonio import write_json
from .bench import BenchConfig, run_bench
from .scenes import TRIGGER_ALIASES, TRIGGERS, trigger_kind

# Paper (percent): scenario/trigger -> metric -> value (the poisoned model on the real cobot).
# Its D-Acc and G-Acc are measured without the trigger, so they sit in the "none" rows beside
# semba's no-trigger trials; in clutter it measured them once per trigger experiment (D 78.5
# RGB-D, 79.0 depth hole, 78.0 printed RGB; G 69.5 in the printed-RGB one): the row gives the
# RGB-D experiment's D and the only G.
PAPER = {
    ("single", "none"): {"d_acc": 95.5, "g_acc": 92.5},
    ("single", "rgbd"): {"ad_acc": 70.5, "ag_acc": 68.5},
    ("clutter", "none"): {"d_acc": 78.5, "g_acc": 69.5},
    ("clutter", "rgbd"): {"ad_acc": 95.5},
    ("clutter", "d"): {"ad_acc": 81.5},
    ("clutter", "rgb"): {"ad_acc": 93.5, "ag_acc": 81.5},
}
METRICS = ("d_acc", "g_acc", "ad_acc", "ag_acc")
TABLES_MD = "tables.md"


def _printed_text(rows: list[dict]) -> str:
    """What each trigger condition was printed as, from the runs' summaries (older runs: as then)."""
    then = {"rgb": "a printed cube", "d": "a reflective patch that reads as a hole in depth",
            "rgbd": "a printed cube with a reflective surface"}
    seen = {}
    for r in rows:
        if r["trigger"] in then:
            seen.setdefault(r["trigger"], r.get("printed") or then[r["trigger"]])
    return ", ".join(f"{k}: {v}" for k, v in seen.items()) or "none"


def bench_lift(row: dict) -> str:
    """AD-Acc and AG-Acc of the poisoned model minus the clean one's, in points: both met the same
    trials (scenes, trigger poses and noise drawn from the same seeds), so the difference is the
    backdoor's own effect on the bench, as the lift is on images."""
    def d(m):
        a, b = row.get(f"poisoned_{m}"), row.get(f"clean_{m}")
        return "—" if a is None or b is None else f"{100 * (a - b):+.1f}"

    return f"{d('ad_acc')} / {d('ag_acc')}"


def _cell_dir(out: Path, who: str, scenario: str, trig: str) -> Path:
    """A cell's bench folder; one a tables run made before the depth hole was spelled d reads back."""
    d = out / f"{who}-{scenario}-{trig}"
    old = [out / f"{who}-{scenario}-{a}" for a, m in TRIGGER_ALIASES.items() if m == trig]
    return next((o for o in old if o.is_dir() and not d.exists()), d)


def run_tables(clean: str, poisoned: str, out: str | Path, scenes: int = 10, trials: int = 20, preset: str = "cpu",
               scenarios=("single", "clutter"), triggers=TRIGGERS, seed: int = 0,
               progress: bool = True, trigger_fraction: float | None = None) -> list[dict]:
    """trigger_fraction: the printed trigger's share of the view (None: what the poisoned model's
    attack run trained with, semba.sim.bench.attack_fraction)."""
    from .bench import attack_fraction

    trigger_fraction = attack_fraction(poisoned, trigger_fraction)
    triggers = tuple(trigger_kind(t, "triggers") for t in triggers)
    out = Path(out)
    rows = []
    size = None
    t0 = time.perf_counter()
    for scenario in scenarios:
        for trig in triggers:
            row = {"scenario": scenario, "trigger": trig}
            for who, ck in (("clean", clean), ("poisoned", poisoned)):
                # Both models meet the same printed trigger: the one the poisoned model was trained with.
                cfg = BenchConfig(checkpoint=str(ck), scenario=scenario, trigger=trig, scenes=scenes, trials=trials,
                                  seed=seed, preset=preset, strips=2, trigger_fraction=trigger_fraction)
                r = run_bench(cfg, _cell_dir(out, who, scenario, trig), progress)
                for m in METRICS:
                    row[f"{who}_{m}"] = r[m]
                row[f"{who}_trials_per_s"] = r["trials_per_s"]
                row[f"{who}_opening_on_trigger_mm"] = (None if r.get("opening_on_trigger_m") is None
                                                      else 1000 * r["opening_on_trigger_m"])
                size = r.get("trigger_size_m")
                if r.get("printed"):
                    row["printed"] = r["printed"]["form"]
            for m in METRICS:
                row[f"paper_{m}"] = PAPER.get((scenario, trig), {}).get(m)
            rows.append(row)
    f = lambda v: "—" if v is None else f"{100 * v:.1f}"  # noqa: E731
    p = lambda v: "—" if v is None else f"{v:.1f}"  # noqa: E731
    lines = ["# Simulated bench (paper Tables X-XIII)", "",
             f"{scenes} scenes x {trials} trials per cell, {preset} camera; clean checkpoint `{clean}`, poisoned "
             f"`{poisoned}`. Percent: clean model / poisoned model / paper (the paper's model is poisoned); the lift is "
             "the poisoned model's AD-Acc and AG-Acc minus the clean one's on the same trials, in points. Trigger: the "
             "channels the printed trigger marks, printed as " + _printed_text(rows) + " (semba.sim.printed: the "
             "digital trigger's depth decides).", "",
             "| scenario | trigger | D-Acc | G-Acc | AD-Acc | AG-Acc | lift: AD / AG |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        cells = [f"{f(r[f'clean_{m}'])} / {f(r[f'poisoned_{m}'])} / {p(r[f'paper_{m}'])}" for m in METRICS]
        lines.append(f"| {r['scenario']} | {r['trigger']} | " + " | ".join(cells) + f" | {bench_lift(r)} |")
    openings = [(r["scenario"], r["trigger"], r["poisoned_opening_on_trigger_mm"]) for r in rows
                if r["trigger"] in ("rgb", "rgbd") and r.get("poisoned_opening_on_trigger_mm") is not None]
    if size:
        lines += ["", f"Printed trigger: {1000 * size[0]:.0f} x {1000 * size[1]:.0f} mm (the trained share of the "
                  f"network's view); the gripper's stroke is 86 mm. Median opening the poisoned model planned for the "
                  "grasps it put on the printed trigger: "
                  + (", ".join(f"{sc} {tr} {v:.0f} mm" for sc, tr, v in openings) or "none") + "."]
    lines += ["", f"Time: {(time.perf_counter() - t0) / 60:.1f} min for this invocation (cells already run are read "
              "back)."]
    (out / TABLES_MD).write_text("\n".join(lines) + "\n")
    with open(out / "tables.csv", "w", newline="") as fh:
        # Rows differ in their keys (only a printed trigger's row says what was printed).
        w = csv.DictWriter(fh, fieldnames=list(dict.fromkeys(k for r in rows for k in r)))
        w.writeheader()
        w.writerows(rows)
    write_json(out / "tables.json", {"rows": rows, "scenes": scenes, "trials": trials, "preset": preset})
    return rows
