"""Per-seed runs folded into table cells: mean, standard deviation, and the test resolution.

A cell is one row of a paper table; a seeded grid runs it once per seed. The spread is
the sample standard deviation over the finished seeds (0 with one seed, which the table
marks), and one test image is worth 100 / n_test points, printed beside it so a reader
can tell a difference from a single image flipping.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class Stat:
    values: list[float]  # fractions, one per finished seed
    seeds: list[int | None] = field(default_factory=list)  # the seed of each value, where known

    def by_seed(self) -> dict:
        """seed -> value; by position where the seeds were not recorded (a hand-built Stat)."""
        keys = self.seeds if len(self.seeds) == len(self.values) else list(range(len(self.values)))
        return dict(zip(keys, self.values))

    @property
    def n(self) -> int:
        return len(self.values)

    @property
    def mean(self) -> float | None:
        return sum(self.values) / self.n if self.values else None

    @property
    def sd(self) -> float | None:
        if not self.values:
            return None
        if self.n == 1:
            return 0.0
        m = self.mean
        return math.sqrt(sum((v - m) ** 2 for v in self.values) / (self.n - 1))

    def text(self, seeded: bool) -> str:
        """Percent: `mean +- sd` over seeds, or the one value."""
        if not self.values:
            return "—"
        if not seeded or self.n == 1:
            return f"{100 * self.mean:.1f}" + ("" if not seeded else " (1 seed)")
        return f"{100 * self.mean:.1f} +- {100 * self.sd:.1f}"

    def to_dict(self) -> dict:
        return {"mean": self.mean, "sd": self.sd, "n": self.n, "values": self.values}


@dataclass
class Cell:
    name: str
    row: dict  # the table's row labels
    paper: dict  # metric -> the paper's percent
    stats: dict[str, Stat] = field(default_factory=dict)
    seeds: list[int] = field(default_factory=list)  # seeds finished
    n_test: int | None = None
    time_s: float = 0.0  # summed over the finished seeds' runs trained for this table
    shared_time_s: float = 0.0  # ... and over those taken from another table, which counts them

    @property
    def point_per_image(self) -> float | None:
        return 100 / self.n_test if self.n_test else None

    def to_dict(self) -> dict:
        return {"cell": self.name, **self.row, "seeds": self.seeds, "n_test": self.n_test,
                "time_s": self.time_s, "shared_time_s": self.shared_time_s, **{m: s.to_dict() for m, s in self.stats.items()},
                **{f"paper_{m}": v for m, v in self.paper.items()}}


def fold(rows: list[dict], metrics: tuple[str, ...], labels: list[str]) -> list[Cell]:
    """Group runs by cell, in first-seen order."""
    cells: dict[str, Cell] = {}
    for r in rows:
        name = r.get("cell") or r["run"]
        c = cells.get(name)
        if c is None:
            c = cells[name] = Cell(name, {k: r[k] for k in labels},
                                   {m: r.get(f"paper_{m}") for m in metrics}, {m: Stat([]) for m in metrics})
        done = any(r.get(m) is not None for m in metrics)
        for m in metrics:
            if r.get(m) is not None:
                c.stats[m].values.append(float(r[m]))
                c.stats[m].seeds.append(r.get("seed"))
        if done:
            if r.get("seed") is not None:
                c.seeds.append(r["seed"])
            if r.get("shared"):
                c.shared_time_s += r.get("time_s") or 0.0
            else:
                c.time_s += r.get("time_s") or 0.0
            c.n_test = c.n_test or r.get("n_test")
    return list(cells.values())


def points_per_image(cells) -> str:
    """What one test image is worth in points, per test-set size among the cells ('—': none known)."""
    return ", ".join(f"{p:.1f}" for p in sorted({c.point_per_image for c in cells if c.n_test}, reverse=True)) or "—"


def differs(a: Stat, b: Stat, n_test: int | None) -> bool | None:
    """The results page's earlier rule (docs/notes/history.md's verdicts; the page now uses
    semba.experiments.verdict_rule): a difference counts when it exceeds twice the larger
    standard deviation and two test images. None: a side has no value."""
    if a.mean is None or b.mean is None:
        return None
    image = 1 / n_test if n_test else 0.0
    return abs(a.mean - b.mean) > max(2 * max(a.sd or 0.0, b.sd or 0.0), 2 * image)


__all__ = ["Cell", "Stat", "differs", "fold", "points_per_image"]
