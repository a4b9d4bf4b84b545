"""The lift beside A-Acc in a grid's table: what the backdoor adds over the clean arm.

Per cell: A-Acc, the clean arm's A-Acc on the same triggered images, the lift (their paired
difference, semba.attack.lift) with a t-interval over the seeds, and where both arms' top
grasps went. A cell of one seed shows the bootstrap interval over its test images where the
run stored per-image hits; runs from before that show the difference of their totals, named
as such in the table's last column.
"""

from __future__ import annotations

from ..attack.lift import PER_IMAGE, interval_text, run_lift, t_interval
from .aggregate import Cell, fold

# (results key, column heading); "lift" is derived (run_lift), the rest are stored.
LIFT_COLUMNS = (("a_acc", "A-Acc"), ("a_acc_clean_model", "clean arm's A-Acc"), ("lift", "lift, points"),
                ("a_on_trigger", "top grasp on the trigger"),
                ("a_on_trigger_clean_model", "clean arm's top grasp on the trigger"))
LIFT_KEYS = tuple(k for k, _ in LIFT_COLUMNS)


def lift_values(r: dict | None) -> dict:
    """A run's lift columns (None where not finished or not recorded), its one-run interval and
    where its lift came from."""
    r = r or {}
    lift = run_lift(r) if r else None
    return {**{k: r.get(k) for k in LIFT_KEYS if k != "lift"}, "lift": lift and lift["lift"],
            "lift_ci": lift and lift["lift_ci"], "lift_source": lift and lift["source"]}


def cell_interval(cell: Cell, rows: list[dict]) -> tuple[float, float] | None:
    """The cell's lift interval: a t-interval over its seeds (clipped to [-1, 1]), or with one seed the run's own
    bootstrap interval over images (None without either)."""
    st = cell.stats["lift"]
    if st.n >= 2:
        lo, hi = t_interval(st.values)
        return max(lo, -1.0), min(hi, 1.0)  # a lift lies in [-1, 1]: the interval is clipped to it
    mine = [r for r in rows if (r.get("cell") or r["run"]) == cell.name and r.get("lift") is not None]
    return tuple(mine[0]["lift_ci"]) if len(mine) == 1 and mine[0].get("lift_ci") else None


def lift_table(rows: list[dict], labels: list[str], replicates: str = "seeds") -> list[str]:
    """Markdown lines of the lift table over a grid's run rows (each with lift_values' keys);
    [] when no run has a clean arm on triggered images."""
    cells = [c for c in fold(rows, LIFT_KEYS, labels) if c.stats["lift"].values]
    if not cells:
        return []
    hdr = [*labels, replicates, *(name for _, name in LIFT_COLUMNS), "interval", "pairs"]
    lines = ["| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
    for c in cells:
        ci = cell_interval(c, rows)
        sources = {r["lift_source"] for r in rows if (r.get("cell") or r["run"]) == c.name and r.get("lift_source")}
        how = ("t over seeds" if c.stats["lift"].n >= 2 else "bootstrap over images" if ci else "one run, none")
        vals = [str(c.row[k]) for k in labels] + [",".join(map(str, sorted(c.seeds))) or "1"]
        for k in LIFT_KEYS:
            st = c.stats[k]
            vals.append(interval_text(st.mean, ci) if k == "lift" else st.text(bool(c.seeds)))
        vals += [how, "; ".join(sorted(sources, key=lambda s: s != PER_IMAGE))]
        lines.append("| " + " | ".join(vals) + " |")
    return lines


LIFT_NOTE = ("The lift is the backdoor's own effect: per triggered test image, the poisoned model's hit minus "
             "the clean arm's (same seed, same images), in points; A-Acc also counts what the clean arm does with "
             "the patch. Intervals are 95 %: a t-interval over the seeds (clipped to +-100), or for one seed a "
             "bootstrap over its test images. \"per-seed difference of totals\" marks runs that stored no "
             "per-image clean hits (the same mean, no interval over images).")

__all__ = ["LIFT_COLUMNS", "LIFT_KEYS", "LIFT_NOTE", "cell_interval", "lift_table", "lift_values"]
