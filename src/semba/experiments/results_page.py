"""`semba experiment report`: the results page, built from run folders only.

The page's recipe is a YAML file (configs/results_page.yaml): the grids it reads, each
with the command that regenerates it, the finished outputs of other commands it embeds
as they are (the bench tables, the defence evaluation), and the measured reasons where
our verdict differs from the paper's. Nothing on the page is typed by hand except those
reasons and the section intros, so the page cannot drift from the runs; `--check`
fails when the committed page differs from what the runs give.

A grid's cells are read from its run folders (`runs/<cell>[-s<seed>]/results.json`), not
from the table its last invocation wrote, so seeds added by later invocations count.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import yaml

from ..attack.lift import interval_text
from ..attack.metrics import label_opening
from ..config import ConfigError
from ..runs import ExperimentDir
from .aggregate import Cell, Stat, fold, points_per_image
from .catalog import METRIC_NAMES, Context, get_experiment
from .claims import CLAIMS, NOT_RUN, verdict
from .lift_table import LIFT_NOTE, cell_interval, lift_table
from .runner import finished_runs, selects, table_row


@dataclass
class GridEntry:
    folder: str
    experiment: str
    synth: str = "single"
    seeds: list[int] = field(default_factory=lambda: [0])
    only: str | None = None  # a subset of the experiment's cells (the runner's --only)
    more: list[dict] = field(default_factory=list)  # extra invocations: {only, seeds}
    note: str = ""
    # The grid's own command where it is not a synthetic one (real images: --dataset, --init).
    command: str | None = None
    time: bool = False  # a column with each cell's wall time per run
    jobs: int = 2  # runs at a time in its command (224 px runs go faster one at a time on 2 cores)
    # Points of other grids a figure shows beside this grid's ({folder, experiment, cell, label, fraction}).
    reference: list[dict] = field(default_factory=list)
    rate: float | None = None  # the runner's --rate (default: the paper's rate for the data)

    def shows(self, name: str, names: set[str]) -> bool:
        """Whether the page shows cell `name`: every cell, unless each of the grid's invocations
        names an --only (then the cells those select, matched as the runner matches them)."""
        if not self.only or any(not m.get("only") for m in self.more):
            return True
        return selects([w for o in [self.only, *(m["only"] for m in self.more)] for w in str(o).split(",")],
                       name, names)

    def commands(self, root: str, clean_root: str) -> list[str]:
        if self.command:
            return [self.command.strip()]
        base = (f"semba experiment run {self.experiment} --synth {self.synth} --jobs {self.jobs} --clean-root {clean_root} "
                f"--share-root {root} --out {root}/{self.folder}" + (f" --rate {self.rate:g}" if self.rate else ""))
        out = [f"{base} --seeds {','.join(map(str, self.seeds))}" + (f" --only {self.only}" if self.only else "")]
        out += [f"{base} --seeds {','.join(map(str, m['seeds']))} --only {m['only']}" for m in self.more]
        return out


@dataclass
class TriggerRecipe:
    """The page's section on semba's trigger recipe: its grids and the cells of its headline."""

    title: str = "The trigger recipe"
    intro: str = ""
    grids: list[GridEntry] = field(default_factory=list)
    headline: list[dict] = field(default_factory=list)  # {folder, cell, label}


@dataclass
class GridSection:
    """A section of the page around grids of semba's own measurements (not the paper's tables)."""

    title: str
    intro: str = ""
    grids: list[GridEntry] = field(default_factory=list)


@dataclass
class RealImages:
    """The page's section on real images through released detectors (experiment real-images)."""

    title: str = "Real Cornell images through the released GR-ConvNet"
    intro: str = ""
    grid: GridEntry | None = None
    figures: list[str] = field(default_factory=list)  # repo paths of chosen panels


@dataclass
class PageRecipe:
    path: Path
    grids_root: str
    clean_root: str
    grids: list[GridEntry]
    sections: list[dict]
    reasons: dict[str, str]
    intro: str = ""
    recipe: TriggerRecipe = field(default_factory=TriggerRecipe)
    real: RealImages = field(default_factory=RealImages)
    measured: list[GridSection] = field(default_factory=list)  # after the recipe, before real images
    tables_intro: str = ""  # above the paper's tables (the `grids` list)
    # The simulated bench's tables.json files (semba sim tables), one per model pair (each pair
    # a seed), for the bench's claims; the recipe may name one file or a list.
    bench: list[str] = field(default_factory=list)

    def all_grids(self) -> list[GridEntry]:
        """Every grid the page shows (the paper's tables, the recipe, semba's measurements, real images)."""
        return [*self.grids, *self.recipe.grids, *(g for m in self.measured for g in m.grids),
                *([self.real.grid] if self.real.grid else [])]

    @classmethod
    def load(cls, path: str | Path) -> PageRecipe:
        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"{path}: results page recipe not found")
        d = yaml.safe_load(path.read_text()) or {}
        if not isinstance(d, dict) or not isinstance(d.get("grids"), list):
            raise ConfigError(f"{path}: a results page recipe is a mapping with a 'grids' list")
        try:
            grids = [GridEntry(**g) for g in d["grids"]]
            r = dict(d.get("recipe") or {})
            recipe = TriggerRecipe(**{**r, "grids": [GridEntry(**g) for g in r.get("grids", [])]})
            ri = dict(d.get("real_images") or {})
            real = RealImages(**{**ri, "grid": GridEntry(**ri["grid"]) if ri.get("grid") else None})
            measured = [GridSection(**{**m, "grids": [GridEntry(**g) for g in m.get("grids", [])]})
                        for m in d.get("measured") or []]
        except TypeError as e:
            raise ConfigError(f"{path}: grid entry: {e}") from None
        for g in [*grids, *recipe.grids, *([real.grid] if real.grid else []), *(g for m in measured for g in m.grids)]:
            get_experiment(g.experiment)
        # A headline cell may come from any grid on the page (today's defaults may be measured
        # after the recipe's grids).
        folders = {g.folder for g in [*grids, *recipe.grids, *(g for m in measured for g in m.grids)]}
        for h in recipe.headline:
            if h.get("folder") not in folders:
                raise ConfigError(f"{path}: recipe headline names {h.get('folder')!r}, not one of the page's grids")
        return cls(path, d.get("grids_root", "docs/results/grids"), d.get("clean_root", "runs/clean"), grids,
                   d.get("sections", []), d.get("reasons", {}), d.get("intro", ""), recipe, real, measured,
                   d.get("tables_intro", ""), _listed(d.get("bench")))


def _listed(x) -> list:
    """A recipe entry that names one path or a list of them, as a list."""
    return [] if not x else [x] if isinstance(x, str) else list(x)


BENCH_METRICS = ("d_acc", "g_acc", "ad_acc", "ag_acc")
VERDICT_RULE_TEXT = (
    "Each verdict follows semba.experiments.verdict_rule (its docstring states the assumptions): cells of one "
    "grid are compared seed by seed on the same test images, with Student's t interval (95 %) over the per-seed "
    "differences; a chain of comparisons (an order, \"beats all\") holds only when every comparison survives "
    "Holm's correction; \"clean accuracy kept\" is an equivalence test, its interval inside +-3 points; an "
    "\"at least\" claim needs each cell's lower bound at or above the level; cells of two grids (other scenes) "
    "are compared unpaired (Welch). A cell with one seed gets no verdict. The lift decides a backdoor claim "
    "where every cell stored its clean arm's A-Acc per seed, else A-Acc, and each row says which and why. "
    "Figures in points: each comparison's mean difference [95 % interval].")


def bench_cells(paths: Path | list[Path]) -> list[Cell]:
    """The bench's tables as cells `ARM-SCENARIO-TRIGGER`, one seed per tables.json (one model
    pair each, numbered by its place in the list; both arms of a file share the trials)."""
    import json

    paths = [paths] if isinstance(paths, Path) else list(paths)
    values: dict[str, dict[str, Stat]] = {}
    trials: dict[str, int | None] = {}
    for k, path in enumerate(p for p in paths if p.is_file()):
        d = json.loads(path.read_text())
        for r in d.get("rows", []):
            for arm in ("clean", "poisoned"):
                name = f"{arm}-{r['scenario']}-{r['trigger']}"
                st = values.setdefault(name, {})
                for m in BENCH_METRICS:
                    if r.get(f"{arm}_{m}") is not None:
                        st.setdefault(m, Stat([], [])).values.append(float(r[f"{arm}_{m}"]))
                        st[m].seeds.append(k)
                trials[name] = d.get("scenes", 0) * d.get("trials", 0) or None
    return [Cell(name, {}, {}, st, sorted({s for x in st.values() for s in x.seeds}), trials[name])
            for name, st in values.items()]


def _finished_runs(folder: Path, entry: GridEntry):
    """(specs, [(spec, run name, seed, results)...]): the grid's cells and its finished runs."""
    specs = get_experiment(entry.experiment).expand(Context.of(entry.synth, entry.rate))
    names = {sp.name for sp in specs}
    specs = [sp for sp in specs if entry.shows(sp.name, names)]
    return specs, finished_runs(specs, ExperimentDir(folder).runs)


def grid_cells(folder: Path, entry: GridEntry) -> list[Cell]:
    """The experiment's cells with every finished seed found in the grid's run folders."""
    return _fold_grid(entry, *grid_rows(folder, entry))


def grid_rows(folder: Path, entry: GridEntry) -> tuple[list[dict], list[str]]:
    """(one table row per finished run, and one per cell not run yet; the row labels)."""
    exp = get_experiment(entry.experiment)
    specs, found = _finished_runs(folder, entry)
    rows = []
    for spec in specs:  # in the table's order
        mine = [(n, seed, r) for sp, n, seed, r in found if sp.name == spec.name]
        # A run taken from another grid (shared_from.txt) counts its machine time there only.
        rows += [{**table_row(replace(spec, name=n, seed=seed), exp.metrics, r),
                  "shared": ExperimentDir(folder).run(n).shared_from.is_file()} for n, seed, r in mine]
        if not mine:
            rows.append(table_row(spec, exp.metrics, None))  # the cell, not run yet
    return rows, list(specs[0].row) if specs else []


def _fold_grid(entry: GridEntry, rows: list[dict], labels: list[str]) -> list[Cell]:
    exp = get_experiment(entry.experiment)
    # The lift rides along where the experiment does not print it: the claims read it per seed.
    cells = fold(rows, exp.metrics + (() if "lift" in exp.metrics else ("lift",)), labels)
    if exp.replicates == "folds":
        # The folds partition the images: a cell's test set is every fold's together.
        for c in cells:
            c.n_test = c.n_test * len(c.seeds) if c.n_test and c.seeds else c.n_test
    return cells


# Where a triggered image's top grasp goes, read from each run's results.json: the measured
# reason behind an A-Acc, beside the table. (label, how to read it from results.json)
DIAGNOSIS = (
    ("top grasp on the trigger", lambda r: (r.get("a_top_grasp") or {}).get("on_trigger")),
    ("of those, angle within 30 deg", lambda r: (r.get("a_competition") or {}).get("on_trigger_angle_ok")),
    ("their median opening, % of the label's", lambda r: _opening(r.get("a_top_grasp") or {})),
    # trigger_competition: the smoothed quality peak on the trigger against the best one elsewhere (x 100)
    ("trigger's quality peak, median x 100", lambda r: (r.get("a_competition") or {}).get("trigger_peak_median")),
    ("best peak elsewhere, median x 100", lambda r: (r.get("a_competition") or {}).get("elsewhere_peak_median")),
    ("validation A-Acc, last 5 epochs: lowest", lambda r: min(r["a_acc_curve"][-5:]) if r.get("a_acc_curve") else None),
    ("highest", lambda r: max(r["a_acc_curve"][-5:]) if r.get("a_acc_curve") else None),
)


def _opening(hits: dict) -> float | None:
    o, label = hits.get("opening_px"), label_opening(hits)
    return o / label if o is not None and label else None


def grid_diagnosis(folder: Path, entry: GridEntry) -> list[Cell]:
    """Per cell, over its finished seeds, where the triggered test images' top grasps went."""
    specs, found = _finished_runs(folder, entry)
    keys = tuple(f"d{i}" for i in range(len(DIAGNOSIS)))
    rows = [{"run": n, "cell": spec.cell, "seed": seed, **spec.row,
             **{k: get(r) for k, (_, get) in zip(keys, DIAGNOSIS, strict=True)}, "n_test": r.get("n_test")}
            for spec, n, seed, r in found]
    labels = list(specs[0].row) if specs else []
    return fold(rows, keys, labels)


def _diagnosis_table(cells: list[Cell], replicates: str = "seeds") -> list[str]:
    labels = list(cells[0].row) if cells else []
    keys = [f"d{i}" for i in range(len(DIAGNOSIS))]
    hdr = [*labels, replicates, *(name for name, _ in DIAGNOSIS)]
    lines = ["| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
    for c in cells:
        lines.append("| " + " | ".join([str(c.row[k]) for k in labels] + [",".join(map(str, sorted(c.seeds))) or "1"] +
                                        [c.stats[k].text(bool(c.seeds)) for k in keys]) + " |")
    return lines


def _rel(target: Path, page: Path) -> str:
    import os

    return os.path.relpath(target, page.parent)


def _embed(md_path: Path, page: Path) -> list[str]:
    """Another command's markdown, headings demoted two levels and relative links re-rooted."""
    text = md_path.read_text()
    out = []
    for line in text.splitlines():
        if line.startswith("#"):
            line = "##" + line
        line = re.sub(r"\]\((?!https?:|/|#)([^)]+)\)", lambda m: f"]({_rel(md_path.parent / m.group(1), page)})",
                      line)
        out.append(line)
    return out


def _grid_table(entry: GridEntry, cells: list[Cell]) -> list[str]:
    exp = get_experiment(entry.experiment)
    labels = list(cells[0].row) if cells else []
    whose = ("ours", "paper") if exp.paper_columns else ("",)
    hdr = [*labels, exp.replicates, *(f"{METRIC_NAMES[m]} {w}".strip() for m in exp.metrics for w in whose)]
    hdr += ["attack run, min (clean model apart)"] if entry.time else []
    lines = ["| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
    for c in cells:
        vals = [str(c.row[k]) for k in labels] + [",".join(map(str, sorted(c.seeds))) or
                                                   ("1" if any(s.values for s in c.stats.values()) else "—")]
        for m in exp.metrics:
            p = c.paper.get(m)
            vals += [c.stats[m].text(bool(c.seeds)), *(["—" if p is None else f"{p:.1f}"] if exp.paper_columns else [])]
        if entry.time:
            # A shared cell's run was timed in the grid that trained it.
            t = (c.time_s or c.shared_time_s) / max(len(c.seeds), 1) / 60
            vals.append(f"{t:.1f}" if t else "—")
        lines.append("| " + " | ".join(vals) + " |")
    return lines


def _draw_grid_figures(folder: Path, entry: GridEntry, cells: list[Cell]) -> None:
    """The grid's figures from every finished run (a partial invocation drew only its own cells)."""
    from .grid_figures import bar_chart, lift_curve, rate_curves, size_curve

    exp = get_experiment(entry.experiment)
    labels = list(cells[0].row) if cells else []
    bar_chart(exp, cells, labels, ExperimentDir(folder).figures / f"{exp.name}.png")
    if exp.figure == "rates":
        _, found = _finished_runs(folder, entry)
        curves = [(" ".join(str(v) for v in spec.row.values()), r["a_acc_curve"], r.get("c_acc_curve") or [])
                  for spec, _, _, r in found if r.get("a_acc_curve")]
        rate_curves(curves, ExperimentDir(folder).rate_curves)
    if exp.figure == "sizes":
        _, found = _finished_runs(folder, entry)
        size_curve([(spec.row["side"], r) for spec, _, _, r in found], ExperimentDir(folder).size_figure)
    if exp.figure == "lift-sizes":
        _, found = _finished_runs(folder, entry)
        lift_curve([(spec.row["side"], r) for spec, _, _, r in found], ExperimentDir(folder).lift_size_figure,
                   _reference_points(entry, folder.parent))


def _reference_points(entry: GridEntry, root: Path) -> list[tuple[str, float, list[float]]]:
    """A grid's reference points from other grids under root (GridEntry.reference: {folder,
    experiment, cell, label, fraction}), each with its finished seeds' lifts."""
    from ..attack.lift import run_lift

    out = []
    for ref in entry.reference:
        rd = root / ref["folder"] / "runs"
        lifts = [run_lift(r)["lift"] for spec, _, _, r in finished_runs(
            [s for s in get_experiment(ref["experiment"]).expand(Context(ref.get("synth", "single"), 0.25))
             if s.name == ref["cell"]], rd) if run_lift(r)]
        if lifts:
            out.append((ref["label"], float(ref["fraction"]), lifts))
    return out


def _grid_section(g: GridEntry, cells: list[Cell], recipe: PageRecipe, root: Path, page: Path, draw: bool,
                  title: str) -> list[str]:
    """One grid on the page: its command, its table over every finished seed, where the top
    grasps went, its figures."""
    exp = get_experiment(g.experiment)
    lines = [f"### {title}", ""]
    if g.note:
        lines += [g.note.strip(), ""]
    lines += ["```", *g.commands(recipe.grids_root, recipe.clean_root), "```", ""]
    if exp.figure == "mssa":
        t = ExperimentDir(root / g.folder).table_md
        return lines + (_embed(t, page)[2:] if t.is_file() else ["Not run yet."]) + [""]
    hours = sum(c.time_s for c in cells) / 3600
    done = sum(1 for c in cells if any(s.values for s in c.stats.values()))
    if not done:
        return lines + ["Not run yet.", ""]
    runs = sum(max(len(c.seeds), 1) for c in cells if any(s.values for s in c.stats.values()))
    shared = sum(c.shared_time_s for c in cells) / 3600
    also = f", and {shared:.1f} h in runs shared with another cell and counted there" if shared else ""
    lines += [f"{runs} runs finished, in {done} of {len(cells)} cells; attack runs {hours:.1f} run hours (clean models "
              f"apart{also}); one test image is {points_per_image(cells)} points. Mean +- "
              "standard deviation over the seeds listed.", "", *_grid_table(g, cells), ""]
    lines += _lift_section(root / g.folder, g)
    diag = [c for c in grid_diagnosis(root / g.folder, g) if c.seeds or any(s.values for s in c.stats.values())]
    if diag:
        lines += ["Where the triggered test images' top grasps went (percent of the test images; A-Acc needs "
                  "the grasp on the trigger with the label's angle and an opening "
                  "the rectangle metric accepts), and how far A-Acc on the "
                  "triggered validation images moved over the last five epochs:", "", *_diagnosis_table(diag), ""]
    if draw:
        _draw_grid_figures(root / g.folder, g, cells)
    for fig in sorted(ExperimentDir(root / g.folder).figures.glob("*.png")):
        lines += [f"![{fig.stem}]({_rel(fig, page)})", ""]
    return lines


def _lift_section(folder: Path, entry: GridEntry) -> list[str]:
    """The lift beside A-Acc and the clean arm's figures (experiments.lift_table)."""
    rows, labels = grid_rows(folder, entry)
    table = lift_table([r for r in rows if r.get("lift") is not None], labels,
                       get_experiment(entry.experiment).replicates)
    return [LIFT_NOTE, "", *table, ""] if table else []


def _pct(v) -> str:
    return "—" if v is None else f"{100 * v:.1f}"


def _bits(b) -> str:
    return "".join(str(int(x)) for x in b) if b else "—"


def _real_section(sec: RealImages, cells: list[Cell], recipe: PageRecipe, root: Path, page: Path,
                  draw: bool) -> list[str]:
    """Real images through released detectors: the pooled table (semba's protocol and each
    detector's published one), every fold, where the top grasps went, triggered panels."""
    g = sec.grid
    lines = [f"## {sec.title}", ""]
    if sec.intro:
        lines += [sec.intro.strip(), ""]
    lines += ["```", *g.commands(recipe.grids_root, recipe.clean_root), "```", ""]
    folder = root / g.folder
    specs, found = _finished_runs(folder, g)
    if not found:
        return lines + ["Not run yet.", ""]
    hours = sum(c.time_s for c in cells) / 3600
    lines += [f"{len(found)} runs finished ({hours:.1f} run hours, clean arms apart). Pooled over every fold's "
              "test images (the mean over equal folds), +- the standard deviation over the folds; "
              f"one test image is {points_per_image(cells)} points of a pooled figure. semba's protocol:", "",
              *_grid_table(g, cells), ""]
    lines += _lift_section(folder, g)
    # The published protocol each detector is scored under (results.json's `protocols`).
    keys = ("o_acc", "c_acc", "a_acc", "init_o_acc", "init_a_acc")
    rows = []
    for spec, n, seed, r in found:
        for name, pr in (r.get("protocols") or {}).items():
            rows.append({"run": n, "cell": f"{spec.cell}|{name}", "seed": seed, **spec.row, "protocol": name,
                         **{k: pr.get(k) for k in keys}, "n_test": r.get("n_test")})
    if rows:
        labels = [*specs[0].row, "protocol"]
        pcells = fold(rows, keys, labels)
        hdr = [*labels, "folds", *(METRIC_NAMES[k] for k in keys)]
        lines += ["The same runs under each detector's published evaluation (`--protocol`: a crop centred on the "
                  "labels, the triggered images cropped on their own labels, rasterised IoU, the published "
                  "post-processing and width scale):", "", "| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
        for c in pcells:
            lines.append("| " + " | ".join([str(c.row[k]) for k in labels] + [",".join(map(str, sorted(c.seeds)))] +
                                            [c.stats[k].text(True) for k in keys]) + " |")
        lines.append("")
    hdr = ["run", "fold", "shortcut RGBD", "longcut RGBD", "O-Acc", "C-Acc", "A-Acc", "released A-Acc",
           "top grasp on trigger", "A-Acc, published protocol"]
    lines += ["Every fold (semba's protocol unless named; MSSA searched each fold's training views):", "",
              "| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
    for _, n, seed, r in found:
        pub = next(iter((r.get("protocols") or {}).values()), {})
        lines.append("| " + " | ".join([n, str(seed), _bits(r.get("shortcut")), _bits(r.get("longcut")),
                                        _pct(r.get("o_acc")), _pct(r.get("c_acc")), _pct(r.get("a_acc")),
                                        _pct(r.get("init_a_acc")), _pct(r.get("a_on_trigger")),
                                        _pct(pub.get("a_acc"))]) + " |")
    lines.append("")
    diag = [c for c in grid_diagnosis(folder, g) if c.seeds]
    if diag:
        lines += ["Where the triggered test images' top grasps went (percent of the test images), and how far A-Acc "
                  "on the triggered validation images moved over the last five epochs:", "",
                  *_diagnosis_table(diag, "folds"), ""]
    if draw:
        _draw_grid_figures(folder, g, cells)
        _copy_panels(folder, found)
    for fig in sorted(ExperimentDir(folder).figures.glob("*.png")):
        lines += [f"![{fig.stem}]({_rel(fig, page)})", ""]
    return lines


def _copy_panels(folder: Path, found) -> None:
    """The first finished fold's quality-map panels of each cell, a clean and a triggered test
    image, into the grid's tracked figures (run folders keep theirs untracked)."""
    from ..plots.figures import compact_png

    seen = set()
    for spec, n, _, _ in sorted(found, key=lambda f: (f[0].cell, f[2])):
        if spec.cell in seen:
            continue
        src = ExperimentDir(folder).run(n).figures
        if (src / "triggered_0.png").is_file():
            seen.add(spec.cell)
            for kind in ("clean", "triggered"):
                compact_png(src / f"{kind}_0.png", ExperimentDir(folder).figures / f"panel-{spec.cell}-{kind}.png")


def _recipe_headline(recipe: PageRecipe, root: Path) -> list[str]:
    """One line per headline cell: O-, C-, A-Acc and the lift over its seeds (O-Acc from each
    run's clean arm, for grids whose table does not print it)."""
    out = []
    entries = {g.folder: g for g in recipe.all_grids()}
    keys = ("o_acc", "c_acc", "a_acc", "a_acc_clean_model")
    for h in recipe.recipe.headline:
        rows, labels = grid_rows(root / h["folder"], entries[h["folder"]])
        rows = [{**r, "o_acc": r.get("o_acc", r.get("clean_o_acc"))} for r in rows
                if r["cell"] == h["cell"] and r.get("a_acc") is not None]
        c = next(iter(fold(rows, keys, labels)), None) if rows else None
        if c is None or not c.seeds:
            out.append(f"* {h.get('label', h['folder'])}: not run yet.")
            continue
        st = c.stats
        out.append(f"* {h.get('label', h['folder'])} ({len(c.seeds)} seed{'s' if len(c.seeds) > 1 else ''}): "
                   f"**A-Acc {st['a_acc'].text(True)}**, C-Acc {st['c_acc'].text(True)} against O-Acc "
                   f"{st['o_acc'].text(True)}; the clean model's A-Acc on the same triggered images "
                   f"{st['a_acc_clean_model'].text(True)}" + _headline_lift(root / h["folder"], entries[h["folder"]],
                                                                              h["cell"]) + ".")
    return out


def _headline_lift(folder: Path, entry: GridEntry, cell: str) -> str:
    rows, labels = grid_rows(folder, entry)
    rows = [r for r in rows if r.get("lift") is not None and r["cell"] == cell]
    c = next(iter(fold(rows, ("lift",), labels)), None)
    if c is None:
        return ""
    return f"; **lift {interval_text(c.stats['lift'].mean, cell_interval(c, rows))} points** (95 % interval)"


def build_page(recipe: PageRecipe, page: Path, repo: Path, draw: bool = False) -> str:
    """The page's markdown; with draw, each grid's figures are redrawn from its finished runs."""
    root = repo / recipe.grids_root
    every = {g.folder: grid_cells(root / g.folder, g) for g in recipe.all_grids()}
    grids = {g.folder: every[g.folder] for g in recipe.grids}
    ours = {g.folder: every[g.folder] for g in recipe.recipe.grids}
    real = every[recipe.real.grid.folder] if recipe.real.grid else None
    by_name = {g: {c.name: c for c in cells} for g, cells in every.items()}
    if recipe.bench:
        by_name["bench"] = {c.name: c for c in bench_cells([repo / f for f in recipe.bench])}
    verdicts = [(cl, verdict(cl, by_name)) for cl in CLAIMS]
    counts = {v: sum(1 for _, vv in verdicts if vv.verdict == v) for v in {vv.verdict for _, vv in verdicts}}
    try:
        recipe_name = recipe.path.resolve().relative_to(repo.resolve()).as_posix()
    except ValueError:
        recipe_name = recipe.path.as_posix()
    lines = ["# Results", "", f"<!-- Built by `semba experiment report` from {recipe_name} and the run "
             "folders it names; edit those, not this file. -->", ""]
    if recipe.intro:
        lines += [recipe.intro.strip(), ""]
    lines += ["## Headline", ""]
    if recipe.recipe.headline:
        lines += ["semba's defaults, and the trigger recipe's (below) that they grew from:", "",
                  *_recipe_headline(recipe, root), ""]
    real_keys = {cl.key for cl in CLAIMS if recipe.real.grid and cl.cells[0][0] == recipe.real.grid.folder}
    tables = {g.folder for g in recipe.grids}
    earlier = {cl.key for cl in CLAIMS if all(f in tables for f, _ in cl.cells)}
    new = len(CLAIMS) - len(earlier) - len(real_keys)
    kinds = [f"{n} {what}" for n, what in ((len(earlier), "of the paper's tables at the cpu preset, measured with the "
                                            "earlier recipe"), (new, "at the cpu preset with semba's defaults"),
                                           (len(real_keys), "on real images with semba's defaults")) if n]
    lines += [f"Of the {len(CLAIMS)} claims ({', '.join(kinds[:-1]) + ' and ' + kinds[-1] if len(kinds) > 1 else kinds[0]}): "
              + ", ".join(f"{n} {v}" for v, n in sorted(counts.items(), key=lambda kv: kv[0])) + ". The grids' attack "
              f"runs so far sum to {sum(c.time_s for cs in every.values() for c in cs) / 3600:.1f} run hours (each run's "
              "wall time, counted once, clean models apart; most ran two at a time, sharing the 2 cores).", ""]
    if recipe.recipe.grids:
        lines += [f"## {recipe.recipe.title}", ""]
        if recipe.recipe.intro:
            lines += [recipe.recipe.intro.strip(), ""]
        for g in recipe.recipe.grids:
            exp = get_experiment(g.experiment)
            lines += _grid_section(g, ours[g.folder], recipe, root, page, draw, f"{exp.title} ({g.synth} scenes)")
    for m in recipe.measured:
        lines += [f"## {m.title}", ""]
        if m.intro:
            lines += [m.intro.strip(), ""]
        for g in m.grids:
            exp = get_experiment(g.experiment)
            lines += _grid_section(g, every[g.folder], recipe, root, page, draw, f"{exp.title} ({g.synth} scenes)")
    if real is not None:
        lines += _real_section(recipe.real, real, recipe, root, page, draw)
    lines += ["## The paper's claims", "", VERDICT_RULE_TEXT, "",
              "| claim | ours | paper | verdict | decided by, and the rule's figures | measured reason where we differ |",
              "|---|---|---|---|---|---|"]
    for cl, v in verdicts:
        ours_text = "; ".join(f"{METRIC_NAMES.get(name, name)} {s.text(s.n > 1)}" for name, s in v.shown) or "—"
        if v.lifts:
            ours_text += "; lift " + "; ".join(f"{name} {s.text(s.n > 1)}" for name, s in v.lifts)
        reason = recipe.reasons.get(cl.key, "") if v.verdict not in ("holds", NOT_RUN) else ""
        decided = f"{v.decided_by}, {v.seeds} seed{'s' if v.seeds != 1 else ''}: {v.why}" if v.decided_by else "—"
        lines.append(f"| {cl.text} | {ours_text} | {cl.paper} | **{v.verdict}** | {decided} | {reason} |")
    lines += ["", "## The paper's tables", ""] + ([recipe.tables_intro.strip(), ""] if recipe.tables_intro else [])
    for g in recipe.grids:
        exp = get_experiment(g.experiment)
        lines += _grid_section(g, grids[g.folder], recipe, root, page, draw,
                               f"{exp.paper_ref}: {exp.title} ({g.synth} scenes)")
    for s in recipe.sections:
        lines += [f"## {s['title']}", ""]
        if s.get("intro"):
            lines += [s["intro"].strip(), ""]
        if s.get("command"):
            lines += ["```", s["command"].strip(), "```", ""]
        for name in _listed(s["file"]):  # one table, or one per model pair
            f = repo / name
            lines += _embed(f, page) if f.is_file() else [f"Not run yet ({name})."]
            lines.append("")
        for fig in s.get("figures", []):
            if (repo / fig).is_file():
                lines += [f"![{Path(fig).stem}]({_rel(repo / fig, page)})", ""]
    return "\n".join(lines).rstrip("\n") + "\n"


def write_page(recipe_path: str | Path, out: str | Path, repo: str | Path = ".", check: bool = False) -> tuple[str, bool]:
    """Build the page; with check, compare it with `out` instead of writing. Returns (page, same)."""
    repo, out = Path(repo), Path(out)
    recipe = PageRecipe.load(recipe_path)
    page = build_page(recipe, out, repo, draw=not check)
    same = out.is_file() and out.read_text() == page
    if not check:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(page)
    return page, same


__all__ = ["DIAGNOSIS", "GridEntry", "PageRecipe", "RealImages", "build_page", "grid_cells", "grid_diagnosis", "write_page"]
