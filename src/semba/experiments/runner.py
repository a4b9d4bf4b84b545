"""Run one of the paper's experiments: expand, execute (resumable), tabulate, plot.

Folder layout (EXP = --out):
    EXP/experiment.json      what was asked (a rerun with other settings is refused)
    EXP/data/                the synthetic dataset, generated once for all runs
    EXP/clean/<model>-<mod>/ clean models, shared by runs that differ only in the attack
    EXP/runs/<run>/          one `semba attack` run folder each
    EXP/table.md, table.csv, results.json, figures/
"""

from __future__ import annotations

import csv
import json
import re
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..attack.config import AttackConfig, layer_as_recorded, normalise
from ..attack.pipeline import ensure_synth, machine
from ..attack.report import preset_note
from ..config import ConfigError
from ..data import detect_format, open_dataset
from ..data.sample import FORMAT_HELP
from ..data.synth import SYNTH_INFO
from ..device import check_same_kind, kind_of, machine_kind
from ..jsonio import write_json
from ..runs import MSSA_RESULT, MSSA_SCORES, AttackRunDir, ExperimentDir, TrainRunDir
from ..settings import deep_merge, preset_names, to_mapping
from .aggregate import fold, points_per_image
from .catalog import EXPERIMENTS, METRIC_NAMES, Context, Experiment, RunSpec, get_experiment
from .executors import EXECUTORS, Outcome, Task, execute
from .lift_table import LIFT_KEYS, LIFT_NOTE, lift_table, lift_values


@dataclass
class ExperimentResult:
    name: str
    out: Path
    rows: list[dict]
    failed: list[str]
    time_s: float

    @property
    def table_path(self) -> Path:
        return ExperimentDir(self.out).table_md


def default_out(name: str, preset: str, kind: str) -> Path:
    return Path("runs") / "experiments" / f"{name}-{kind}-{preset}"


def _dataset(base: dict, dataset: str | None, fmt: str | None, synth_mode: str, out: Path,
             progress: bool, seeds: list[int] | None = None) -> tuple[dict, str]:
    """Fix the dataset all runs use; returns the base config's dataset entries and the data kind.
    Synthetic data with held-out test scenes is made per seed (`seed_datasets`); a grid whose
    one shared data folder predates them keeps it (its runs stay what they were)."""
    if dataset is None:
        spec = AttackConfig.from_dict(base).synth
        spec = replace(spec, scene=replace(spec.scene, mode=synth_mode))
        shared = ExperimentDir(out).data
        if spec.test_fraction is not None and (shared / SYNTH_INFO).is_file() and \
                "test_scenes" not in json.loads((shared / SYNTH_INFO).read_text()):
            spec = replace(spec, test_fraction=None)  # an earlier grid: every seed shares its scenes
        elif spec.test_fraction is not None and seeds:
            # Each seed's own scenes (seed_datasets); the first stands for the grid in its head.
            mine = seed_datasets({**base, "synth": to_mapping(spec)}, out, seeds[:1], progress)
            return mine[seeds[0]], synth_mode
        ensure_synth(shared, spec, progress)
        return {"dataset": str(shared.resolve()), "format": "cornell", "synth": to_mapping(spec)}, synth_mode
    fmt = fmt or detect_format(dataset)
    open_dataset(dataset, fmt)  # fails now, naming the file, rather than in every run
    return {"dataset": str(Path(dataset).resolve()), "format": fmt}, fmt


def seed_datasets(base: dict, out: Path, seeds: list[int] | None, progress: bool) -> dict[int, dict]:
    """seed -> the dataset entries of that seed's runs: with held-out test scenes each seed
    draws its own scenes (EXP/data-s<seed>: training scenes of seed SCENE_SEEDS.victim + seed,
    test scenes of the held-out range), so one seed's test images are no other seed's training
    images. Without them (a dataset folder, or an earlier grid) every seed reads base's."""
    from ..config import SCENE_SEEDS

    spec = AttackConfig.from_dict(base).synth if base.get("synth") else None
    if not seeds or spec is None or spec.test_fraction is None:
        return {}
    out_map = {}
    for seed in seeds:
        sp = replace(spec, seed=SCENE_SEEDS.victim + seed)
        path = ExperimentDir(out).path / f"data-s{seed}"
        ensure_synth(path, sp, progress)
        out_map[seed] = {"dataset": str(path.resolve()), "format": "cornell", "synth": to_mapping(sp)}
    return out_map


def seeded(specs: list[RunSpec], seeds: list[int] | None) -> list[RunSpec]:
    """Each cell once per seed (`<cell>-s<seed>`), the seed driving training, poisoning and
    the search; the data stay the experiment's one dataset. No seeds: the cells as they are."""
    if not seeds:
        return specs
    return [replace(s, name=f"{s.name}-s{seed}", seed=seed,
                    overrides=deep_merge(s.overrides, {k: {"seed": seed} for k in ("train", "poison", "mssa")}))
            for s in specs for seed in seeds]


def selects(words: list[str] | None, name: str, names: set[str]) -> bool:
    """Whether --only's words pick cell `name` of a grid whose cells are `names`: a word naming a
    cell exactly picks that cell; any other word picks the cells containing it; no words, all."""
    return not words or any(w == name or (w not in names and w in name) for w in words)


def plan(exp: Experiment, base: dict, ctx: Context, clean_root: Path,
         only: list[str] | None = None, seeds: list[int] | None = None,
         datasets: dict[int, dict] | None = None) -> list[tuple[RunSpec, dict]]:
    """Each run's full attack config (checked now, before anything trains); `only` keeps the
    cells named by one of its words, or containing a word that names no cell. clean_root
    holds one folder per dataset (named by its hash); datasets: seed -> that seed's dataset
    entries (seed_datasets), else every run reads base's."""
    from ..attack.poison import dataset_hash

    planned = []
    specs = exp.expand(ctx)
    names = {s.name for s in specs}
    specs = [s for s in specs if selects(only, s.name, names)]
    keys: dict[str, str] = {}
    for spec in seeded(specs, seeds):
        data = (datasets or {}).get(spec.seed, {})
        cfg = deep_merge({**base, **data}, spec.overrides)
        checked = AttackConfig.from_dict(cfg).train
        # Clean models are keyed by the data's labels as well, so a shared root never hands a
        # model trained on one dataset to runs on another.
        where = cfg.get("dataset", "synth")
        if where not in keys:  # (a config that generates its own data has no folder to hash yet)
            keys[where] = "synth" if where == "synth" else dataset_hash(open_dataset(where, cfg.get("format")))[:12]
        # Clean models differ by seed too; unseeded grids keep their earlier folder names.
        tag = ("" if spec.clean is None else f"-{spec.clean}") + ("" if spec.seed is None else f"-s{spec.seed}")
        cfg["clean_dir"] = str((clean_root / keys[where] / f"{checked.model}-{checked.modality}{tag}").resolve())
        # The attacker's surrogate depends on the seed and the victim's view, not on the cell:
        # one per seed (and view), shared by the grid's cells beside their clean models.
        sur = AttackConfig.from_dict(cfg).surrogate
        cfg["surrogate_dir"] = str((clean_root / keys[where] / f"surrogate-{sur.model}-{sur.modality}{tag}").resolve())
        AttackConfig.from_dict(cfg)
        planned.append((spec, cfg))
    return planned


@dataclass(frozen=True)
class GridRequest:
    """What `semba experiment run` asks for, typed (`run_experiment` takes the same fields).

    only: run just the grid cells whose run name contains one of these words (the table
    lists those). clean_root: where clean models live (default EXP/clean);
    experiments on the same data and options can share it. seeds: run every cell once per
    seed; the table gives mean +- standard deviation. Seeds may be added to a finished grid.
    share_root: a folder of other grids (with the same clean root); a run whose attack config
    equals a finished run there (the searched rows of Tables V, VI and VII are one run), or
    equals a finished run of this grid but for a rate that poisons the same images, takes
    that run's results instead of training again, and says so in shared_from.txt; two such
    runs of one invocation train once (the second waits for the first). inits: the checkpoints
    an experiment that fine-tunes starts from (real-images).
    """

    # The fields' metadata makes `semba experiment run`'s options (settings.add_options).
    name: str
    preset: str = field(default="cpu", metadata={"choices": tuple(preset_names()), "help": "the training preset"})
    dataset: str | None = field(default=None, metadata={"help": "a dataset folder (default: synthetic data "
                                                                "generated once)"})
    out: str | None = field(default=None, metadata={"help": "the grid folder (default docs/results/grids/NAME-SYNTH)"})
    executor: str = field(default="local", metadata={"choices": tuple(EXECUTORS)})
    jobs: int = field(default=1, metadata={"help": "runs at a time"})
    synth_mode: str = field(default="clutter", metadata={"flag": "--synth", "choices": ("single", "clutter"),
                                                         "help": "synthetic scene kind"})
    fmt: str | None = field(default=None, metadata={"flag": "--format", "help": FORMAT_HELP})
    base: dict | None = None  # attack options applied to every run (the command's --config file)
    progress: bool = True
    ray_address: str | None = field(default=None, metadata={"help": "an existing Ray cluster (default: start a "
                                                                    "local one)"})
    only: list[str] | None = field(default=None, metadata={
        "help": "comma-separated words: run only the cells whose name has one"})
    clean_root: str | None = field(default=None, metadata={"help": "a folder of clean models shared between "
                                                                   "experiments"})
    seeds: list[int] | None = field(default=None, metadata={
        "help": "comma-separated seeds: every cell once per seed, the table gives mean +- sd"})
    share_root: str | None = field(default=None, metadata={
        "help": "a folder of other grids: a run identical to a finished one there takes its results"})
    inits: list[str] | None = field(default=None, metadata={
        "flag": "--init", "help": "comma-separated semba checkpoints an experiment fine-tunes (real-images)"})
    rate: float | None = field(default=None, metadata={
        "help": "the poison rate of the cells that take the data's rate (default: the paper's for the data, "
                "25 % single objects, 5 % clutter); a grid at another rate goes in its own --out"})

    def check(self, exp: Experiment) -> None:
        """Options that cannot work, refused before anything is written."""
        if self.synth_mode not in ("single", "clutter"):
            raise ConfigError(f"--synth must be single or clutter, got {self.synth_mode!r}")
        if self.seeds is not None and exp.replicates == "folds":
            raise ConfigError(f"{self.name} repeats each cell over the folds of its split file; --seeds does not apply")
        if self.inits and exp.prepare is None:
            raise ConfigError(f"{self.name} trains from scratch; --init applies to real-images")
        if self.rate is not None and not 0 < self.rate < 1:
            raise ConfigError(f"--rate must lie in (0, 1), got {self.rate}")

    def check_seeds(self) -> None:
        s = self.seeds
        if s is not None and (not s or len(set(s)) != len(s) or any(not isinstance(x, int) or x < 0 for x in s)):
            raise ConfigError(f"--seeds must be distinct non-negative integers, got {s}")


@dataclass
class _Grid:
    """A planned grid: every run's checked config, and the clean and attack tasks they make."""

    exp: Experiment
    ctx: Context
    base: dict
    edir: ExperimentDir
    planned: list[tuple[RunSpec, dict]]
    clean_tasks: list[Task]
    attack_tasks: list[Task]


def run_experiment(*args, **kwargs) -> ExperimentResult:
    """Run (or finish) an experiment grid; finished runs are read back, not rerun. Takes
    GridRequest's fields (name, preset, dataset, out, ...)."""
    return run_grid(GridRequest(*args, **kwargs))


def run_grid(req: GridRequest) -> ExperimentResult:
    """plan -> share -> execute -> tabulate."""
    t0 = time.perf_counter()
    exp = get_experiment(req.name)
    req.check(exp)
    base, out = _open_grid(req)
    data_entries, kind = _dataset(base, req.dataset, req.fmt, req.synth_mode, out, req.progress, req.seeds)
    base = {**base, **data_entries}
    ctx = Context.of(kind, req.rate)
    if exp.prepare is not None:
        out.mkdir(parents=True, exist_ok=True)
        ctx = exp.prepare(ctx, base, out, req.inits or [])
    if exp.figure == "mssa":
        return _shortcut_map(exp, base, ctx, out, t0, req.progress)
    grid = _plan_grid(req, exp, base, ctx, out)
    todo, twins = _share(req, grid)
    failed, bad_clean = _execute(req, grid, todo, twins)
    res = ExperimentResult(req.name, out, _tabulate(grid), sorted(
        {Path(o.task.out).name for o in failed} | {s.name for s, c in grid.planned if c["clean_dir"] in bad_clean}),
        time.perf_counter() - t0)
    _write_outputs(exp, res, ctx, base)
    return res


def _open_grid(req: GridRequest) -> tuple[dict, Path]:
    """The base config (checked) and the grid folder, its request recorded (or checked against
    the recorded one)."""
    base = layer_as_recorded({**normalise(req.base), "preset": req.preset})
    AttackConfig.from_dict(base)  # bad options fail before any work
    kind_guess = req.synth_mode if req.dataset is None else (req.fmt or detect_format(req.dataset))
    out = Path(req.out) if req.out else default_out(req.name, req.preset, kind_guess)
    asked = {"experiment": req.name, "preset": req.preset, "dataset": req.dataset, "format": req.fmt,
             "synth_mode": req.synth_mode, "base": base,
             **({"inits": [str(Path(i).resolve()) for i in req.inits]} if req.inits else {}),
             **({"rate": req.rate} if req.rate is not None else {})}
    # Experiments recorded before the config tree hold a flat base: read it in today's form,
    # with the defaults it was made under where it names none (layer_as_recorded).
    ExperimentDir(out).guard(asked, normalise=lambda old: {
        **old, "base": layer_as_recorded(normalise(old.get("base")), legacy=True)})
    return base, out


def _plan_grid(req: GridRequest, exp: Experiment, base: dict, ctx: Context, out: Path) -> _Grid:
    req.check_seeds()
    edir = ExperimentDir(out)
    names = {s.name for s in exp.expand(ctx)}
    if req.only and not any(selects(req.only, n, names) for n in names):
        raise ConfigError(f"--only {req.only} matches no run of {req.name}: {[s.name for s in exp.expand(ctx)]}")
    datasets = seed_datasets(base, out, req.seeds, req.progress)
    planned = plan(exp, base, ctx, Path(req.clean_root) if req.clean_root else edir.clean, req.only,
                   req.seeds, datasets)
    # Clean models first (one per model and modality), then the attacks that share them.
    clean_tasks, seen = [], set()
    for spec, cfg in planned:
        if cfg["clean_dir"] not in seen:
            seen.add(cfg["clean_dir"])
            clean_tasks.append(Task("clean", cfg, str(edir.run(spec.name).path)))
    attack_tasks = [] if exp.figure == "clean" else [Task("attack", cfg, str(edir.run(spec.name).path))
                                                      for spec, cfg in planned]
    return _Grid(exp, ctx, base, edir, planned, clean_tasks, attack_tasks)


def _share(req: GridRequest, grid: _Grid) -> tuple[list[Task], list[Task]]:
    """The attack runs still to train, and their twins (identical to one of them: they wait)."""
    todo = [t for t in grid.attack_tasks if not AttackRunDir(t.out).origin().results.exists()]
    twins: list[Task] = []
    if req.share_root is not None:
        todo = [t for t in todo if not _take_shared(t, Path(req.share_root), grid.edir.path)]
        todo, twins = _defer_twins(todo)
    return todo, twins


def _execute(req: GridRequest, grid: _Grid, todo: list[Task], twins: list[Task]) -> tuple[list[Outcome], set[str]]:
    """Clean models, then attacks, then twins; the failures and the clean models that failed."""
    from tqdm import tqdm

    # A clean model is trained only while a run still needs it: a grid whose finished runs'
    # results were kept (they span sessions in the repo; checkpoints do not) resumes without it.
    needed = {t.config["clean_dir"] for t in todo} if grid.exp.figure != "clean" else None
    clean_todo = [t for t in grid.clean_tasks if not TrainRunDir(t.config["clean_dir"]).done
                  and (needed is None or t.config["clean_dir"] in needed)]
    for d in sorted(needed or ()):  # before anything trains: a finished clean arm of another kind
        check_same_kind(TrainRunDir(d).machine, f"the clean model in {d}")
    bar = tqdm(total=len(clean_todo) + len(todo) + len(twins), desc=f"{req.name} runs", disable=not req.progress,
               unit="run")

    def tick(o: Outcome) -> None:
        bar.update(1)
        if o.error:
            bar.write(f"[semba experiment] {Path(o.task.out).name} failed: {o.error.splitlines()[0]}")

    def run(tasks: list[Task]) -> list[Outcome]:
        return [o for o in execute(tasks, req.executor, req.jobs, req.ray_address, tick) if o.error]

    failed = run(clean_todo)
    bad_clean = {o.task.config["clean_dir"] for o in failed}
    failed += run([t for t in todo if t.config["clean_dir"] not in bad_clean])
    # A twin takes the finished run it waited for; it trains only where that run failed.
    twins = [t for t in twins if t.config["clean_dir"] not in bad_clean]
    for t in twins:
        if _take_shared(t, Path(req.share_root), grid.edir.path):
            tick(Outcome(t, None))
    failed += run([t for t in twins if not AttackRunDir(t.out).origin().results.exists()])
    bar.close()
    return failed, bad_clean


def _tabulate(grid: _Grid) -> list[dict]:
    """One row per run of the grid (this invocation's and earlier ones'), in the cells' order."""
    exp, ctx = grid.exp, grid.ctx
    rows = []
    for spec, cfg in grid.planned:
        rd = grid.edir.run(spec.name).origin()
        r = rd.read_json(rd.results.name) if rd.results.exists() else None
        if exp.figure == "clean":
            r = _clean_result(TrainRunDir(cfg["clean_dir"]))
            spec = replace(spec, row={**spec.row, "clean_dir": cfg["clean_dir"]})
        rows.append(table_row(spec, exp.metrics, r))
    if exp.figure != "clean":
        rows += _earlier_rows(exp, ctx, grid.edir, {r["run"] for r in rows})
        order = {sp.name: i for i, sp in enumerate(exp.expand(ctx))}
        rows.sort(key=lambda r: (order.get(r["cell"], len(order)), -1 if r["seed"] is None else r["seed"]))
    return rows


def finished_runs(specs: list[RunSpec], runs: Path) -> list[tuple[RunSpec, str, int | None, dict]]:
    """(spec, run name, seed, results) of every finished run of these cells in a grid's runs/
    folder, seeded (`<cell>-s<seed>`) or not, in the cells' order."""
    names = sorted(p.name for p in runs.iterdir()) if runs.is_dir() else []
    found = []
    for spec in specs:
        for n in names:
            m = re.fullmatch(re.escape(spec.name) + r"(?:-s(\d+))?", n)
            f = AttackRunDir(runs / n).origin().results if m else None
            if m and f.is_file():
                # A grid that names its own replicates (folds) carries the seed in the spec.
                seed = spec.seed if m.group(1) is None else int(m.group(1))
                found.append((spec, n, seed, json.loads(f.read_text())))
    return found


def _earlier_rows(exp: Experiment, ctx: Context, edir: ExperimentDir, have: set[str]) -> list[dict]:
    """Rows of the grid's runs finished by other invocations (other --only cells or seeds), so
    the grid's table and figures cover the whole grid, not the last invocation's part of it."""
    return [table_row(replace(spec, name=n, seed=seed), exp.metrics, r)
            for spec, n, seed, r in finished_runs(exp.expand(ctx), edir.runs) if n not in have]


def _same_run(a: dict, b: dict, done: dict | None = None, b_stored: bool = False) -> bool:
    """Two attack configs that train the same model: equal but for where the data and the clean
    models lie. The clean model's folder names the data's hash and the model, modality and
    seed (`<hash>/<model>-<modality>-s<seed>`), so those two names say it is the same clean
    model wherever the clean root is: a clone at another path shares the committed runs.
    done: the finished run's results (of config b); with them, two positive poison rates that
    poison the same number of its training images count as one rate, since the images are
    drawn by seed and count alone (0.04 % and 0.2 % of 480 images are both one image).
    b_stored: b is a run folder's attack.json (options it lacks keep their earlier values)."""
    try:
        x = AttackConfig.from_dict({**a, "dataset": "-", "clean_dir": None, "surrogate_dir": None})
        read = AttackConfig.from_stored if b_stored else AttackConfig.from_dict
        y = read({**b, "dataset": "-", "clean_dir": None, "surrogate_dir": None})
    except ConfigError:
        return False
    n = (done or {}).get("n_train")
    if n and x.poison.count(n) == y.poison.count(n):  # rate 0 counts 0, any positive rate at least 1
        x = replace(x, poison=replace(x.poison, rate=y.poison.rate))
    x, y = _trigger_resolved(x), _trigger_resolved(y)
    return x == y and _clean_key(a) == _clean_key(b) and _clean_key(a, "surrogate_dir") == _clean_key(b, "surrogate_dir")


def _trigger_resolved(c: AttackConfig) -> AttackConfig:
    """The config with a shape left to the trigger type (None) replaced by the shape it makes,
    so a run that names the default shape and one that leaves it open are one run."""
    if c.poison.trigger_shape is not None:
        return c
    try:
        shape = c.poison.made_shape()
    except ConfigError:
        return c
    return c if shape is None else replace(c, poison=replace(c.poison, trigger_shape=shape))


def _defer_twins(todo: list[Task]) -> tuple[list[Task], list[Task]]:
    """(tasks to train now, twins): a twin would train the same model as an earlier task of
    this invocation (`_same_run`, counting poisoned images on the split its config draws), so
    it waits for that run and takes its results rather than training beside it."""
    from ..train.trainer import config_split

    if len(todo) < 2:
        return todo, []
    first: list[Task] = []
    twins: list[Task] = []
    opened: dict[str, object] = {}
    for t in todo:
        where = t.config["dataset"]
        if where not in opened:
            opened[where] = open_dataset(where, t.config.get("format"))
        ds = opened[where]
        done = {"n_train": len(config_split(AttackConfig.from_dict(t.config).train, ds)[0])}
        (twins if any(_same_run(t.config, f.config, done) for f in first) else first).append(t)
    return first, twins


def _clean_key(cfg: dict, field: str = "clean_dir") -> tuple[str, ...] | None:
    return Path(cfg[field]).parts[-2:] if cfg.get(field) else None


def _take_shared(task: Task, root: Path, own: Path) -> bool:
    """Point the task's folder at an identical finished run (of another grid, or another cell of
    this one), if there is one: the folder gets only shared_from.txt (`AttackRunDir.origin`),
    nothing is trained or copied."""
    import os

    mine, kind = Path(task.out).resolve(), machine_kind()
    stored = AttackRunDir.settings_file
    for f in sorted({*root.glob(f"*/runs/*/{stored}"), *ExperimentDir(own).runs.glob(f"*/{stored}")}):
        run = f.parent
        rd = AttackRunDir(run)
        if (run.resolve() == mine or not rd.results.is_file()
                or rd.shared_from.is_file()):
            continue
        done = json.loads(rd.results.read_text())
        # A run of another machine kind (or of an unrecorded one) is not taken: the grid's cells
        # are compared seed by seed, which holds within one kind.
        if kind_of(done.get("machine")) == kind and _same_run(task.config, json.loads(f.read_text()), done,
                                                              b_stored=True):
            dst = AttackRunDir(task.out)
            dst.path.mkdir(parents=True, exist_ok=True)
            dst.shared_from.write_text(f"{Path(os.path.relpath(run.resolve(), dst.path.resolve())).as_posix()}\n")
            return True
    return False


def table_row(spec: RunSpec, metrics: tuple[str, ...], r: dict | None) -> dict:
    """One run's row of a table: its labels, our metrics (None: not finished), the paper's."""
    r = r or {}
    return {"run": spec.name, "cell": spec.cell, "seed": spec.seed, **spec.row,
            **{m: metric_value(r, m) for m in metrics}, **{f"paper_{m}": spec.paper.get(m) for m in metrics},
            **lift_values(r), "time_s": _run_time(r), "n_test": r.get("n_test"), "clean_o_acc": r.get("o_acc")}


# A table's names for figures a run stores nested (its control patch's).
_NESTED = {"control_a_acc": ("control", "a_acc_poisoned"), "control_a_acc_clean_model": ("control", "a_acc_clean")}


def metric_value(r: dict, m: str):
    """A run's figure for table column m (None where not recorded)."""
    if m in _NESTED:
        outer, inner = _NESTED[m]
        return (r.get(outer) or {}).get(inner)
    return r.get(m)


def _run_time(r: dict) -> float | None:
    """An attack run's machine time: its last invocation, or its poisoned training's epochs over
    every invocation where that is longer (a run resumed across sessions)."""
    ts = [t for t in (r.get("time_s"), r.get("train_time_s")) if t is not None]
    return max(ts) if ts else None


def _clean_result(rd: TrainRunDir) -> dict | None:
    """A clean model's row: the test accuracy of its last epoch, and its training wall time."""
    if not rd.done:
        return None
    done = rd.read_json(rd.DONE)
    hist = rd.history()
    return {"o_acc": done.get("test_acc"), "time_s": sum(h.get("epoch_time_s", h["train_time_s"]) for h in hist),
            "best_val": done.get("best_acc"), "n_test": len(rd.read_json(rd.SPLIT)["test"])}


def _row_labels(rows: list[dict], exp: Experiment) -> list[str]:
    skip = {"run", "cell", "seed", "n_test", "time_s", "clean_o_acc", "clean_dir", *exp.metrics, *LIFT_KEYS,
            "lift_ci", "lift_source",
            *(f"paper_{m}" for m in exp.metrics)}
    return [k for k in rows[0] if k not in skip] if rows else []


def _write_outputs(exp: Experiment, res: ExperimentResult, ctx: Context, base: dict) -> None:
    out, rows = res.out, res.rows
    labels = _row_labels(rows, exp)
    cols = [c for m in exp.metrics for c in (m, f"paper_{m}")]
    with open(ExperimentDir(out).table_csv, "w", newline="") as f:
        w = csv.writer(f)
        extra = [] if exp.figure == "clean" else [k for k in LIFT_KEYS if k not in exp.metrics]
        w.writerow(["run", "seed", *labels, *cols, *extra, "lift_source", "time_s"])
        for r in rows:
            w.writerow([r["run"], "" if r["seed"] is None else r["seed"], *(r[k] for k in labels),
                        *("" if r[c] is None else (r[c] if c.startswith("paper_") else round(100 * r[c], 2))
                          for c in [*cols, *extra]), r.get("lift_source") or "",
                        "" if r["time_s"] is None else round(r["time_s"], 1)])
    # The head describes the whole grid, not this invocation's `only`, so the table reads the
    # same whichever subset wrote it last.
    cfgs = [AttackConfig.from_dict(deep_merge(base, s.overrides)) for s in exp.expand(ctx)]
    cfg0 = AttackConfig.from_dict(base)
    # The preset line names the channel width, which fixed-filter models (GG-CNN) lack: take
    # it from a run that has one, and say which rows keep their fixed filters.
    sized = next((c for c in cfgs if c.train.channel_size is not None), None)
    fixed = sorted({c.train.model for c in cfgs if c.train.channel_size is None})
    head = [f"# {exp.title} ({exp.paper_ref})", ""]
    clean_only = exp.figure == "clean"  # no poisoning: neither a default model nor a rate to state
    per_seed = Path(base["dataset"]).name.startswith("data-s")
    shown = _shown_path(Path(base["dataset"]).parent / "data-s<seed>") + ", one per seed" if per_seed else \
        _shown_path(base["dataset"])
    head += [f"Dataset: {shown} ({ctx.dataset_kind}; the paper's numbers are for "
             f"{exp.paper_dataset(ctx)})."
             + ("" if clean_only else f" Model {cfg0.train.model} {cfg0.train.modality} unless the row says "
                f"otherwise; poison rate {100 * ctx.poison_rate:g} % unless the row says otherwise."), "",
             f"Preset: {preset_note(sized or cfg0)}"
             + (f"; {', '.join(fixed)} keep their fixed filter sizes" if fixed and sized else "") + ".", ""]
    m = machine()
    kind = f" ({m['cpu_model']})" if m["cpu_model"] else ""
    head += [f"Machine of this invocation: {m['device']}, {m['cpus']} CPUs{kind}, torch {m['torch']}; each run's "
             f"results.json names the machine that trained it. This invocation: "
             f"{res.time_s / 60:.1f} min; run times (each run's own invocation) in table.csv.", "",
             ("Percent; ours beside the paper's (— where the paper reports none, or the run has not finished)."
              if exp.paper_columns else "Percent (— where the run has not finished); the paper has no such table."),
             ""]
    o = sorted({round(100 * r["clean_o_acc"], 1) for r in rows if r.get("clean_o_acc") is not None})
    if o and "o_acc" not in exp.metrics:
        head += [f"O-Acc of the clean model(s) on the same clean test images: {', '.join(f'{v} %' for v in o)}.", ""]
    cells = fold(rows, exp.metrics, labels)
    seeded = any(r["seed"] is not None for r in rows)
    n = points_per_image(cells)
    head += [(f"Mean +- standard deviation over the {exp.replicates} each row names (sample sd); one test image "
               f"is {n} points." if seeded else f"One test image is {n} points."), ""]
    if exp.replicates == "folds":
        head += ["Each fold tests its own images (the folds partition the dataset), so a mean over equal folds is "
                 "the accuracy pooled over every test image.", ""]
    whose = ("ours", "paper") if exp.paper_columns else ("",)
    hdr = [*labels, *([exp.replicates] if seeded else []),
           *(f"{METRIC_NAMES[mm]} {who}".strip() for mm in exp.metrics for who in whose)]
    lines = ["| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
    for c in cells:
        vals = [str(c.row[k]) for k in labels] + ([",".join(map(str, sorted(c.seeds))) or "—"] if seeded else [])
        for mm in exp.metrics:
            p = c.paper.get(mm)
            vals += [c.stats[mm].text(seeded), *(["—" if p is None else f"{p:.1f}"] if exp.paper_columns else [])]
        lines.append("| " + " | ".join(vals) + " |")
    lifted = lift_table(rows, labels, exp.replicates)
    if lifted:
        lines += ["", LIFT_NOTE, "", *lifted]
    if res.failed:
        lines += ["", f"Failed runs (see each run folder; rerun to retry): {', '.join(res.failed)}"]
    figs = _figures(exp, res)
    lines += ["", *(f"![{p.stem}](figures/{p.name})" for p in figs)]
    ExperimentDir(out).table_md.write_text("\n".join(head + lines) + "\n")
    write_json(ExperimentDir(out).results, {"experiment": exp.name, "paper_ref": exp.paper_ref, "rows": rows,
                                      "cells": [c.to_dict() for c in cells], "metrics": list(exp.metrics),
                                      "failed": res.failed, "time_s": res.time_s, "machine": m,
                                      "dataset_kind": ctx.dataset_kind, "poison_rate": ctx.poison_rate})


def _figures(exp: Experiment, res: ExperimentResult) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from .grid_figures import bar_chart, lift_curve, rate_curves, size_curve

    fig_dir = ExperimentDir(res.out).figures
    fig_dir.mkdir(exist_ok=True)
    rows = res.rows
    labels = _row_labels(rows, exp)
    figs = [bar_chart(exp, fold(rows, exp.metrics, labels), labels, fig_dir / f"{exp.name}.png")]
    if exp.figure == "clean":
        # Budget against accuracy: validation accuracy over each model's cumulative training time.
        # One colour per detector, one line style per input, so fifteen curves stay apart.
        fig, ax = plt.subplots(figsize=(6.4, 3.6))
        models = sorted({r.get("model") or "" for r in rows})
        styles = {"rgbd": "-", "rgb": "--", "d": ":"}
        names = [" ".join(str(r[k]) for k in labels) for r in rows]
        for r, name in zip(rows, names, strict=True):
            hist = TrainRunDir(r["clean_dir"]).history()
            if hist:
                t = np.cumsum([h.get("epoch_time_s", h["train_time_s"]) for h in hist]) / 60
                ax.plot(t, [100 * h["val_acc"] for h in hist], label=name, lw=1.2,
                        color=plt.cm.tab10(models.index(r.get("model") or "") % 10),
                        ls=styles.get(r.get("modality"), "-"))
        ax.set_xlabel("training wall time (min)")
        ax.set_ylabel("validation O-Acc (%)")
        ax.set_ylim(0, 100)
        ax.set_title("Budget and accuracy of the clean victims", fontsize=9)
        ax.legend(fontsize=6, ncol=3)
        fig.tight_layout()
        figs.append(fig_dir / "budget.png")
        fig.savefig(figs[-1], dpi=110)
        plt.close(fig)
    if exp.figure == "rates":
        curves = []
        for r in rows:
            # The per-epoch curves as results.json keeps them (a grid keeps no training folders).
            rd = ExperimentDir(res.out).run(r["run"]).origin()
            done = rd.read_json(rd.results.name) if rd.results.exists() else {}
            if done.get("a_acc_curve"):
                curves.append((str(r["poison_rate"]), done["a_acc_curve"], done.get("c_acc_curve") or []))
        figs.append(rate_curves(curves, ExperimentDir(res.out).rate_curves))
    if exp.figure == "lift-sizes":
        figs.append(lift_curve(_side_runs(res.out, rows), ExperimentDir(res.out).lift_size_figure))
    if exp.figure == "sizes":
        figs.append(size_curve(_side_runs(res.out, rows), ExperimentDir(res.out).size_figure))
    return figs


def _side_runs(out: Path, rows: list[dict]) -> list[tuple[str, dict]]:
    """(side name, results.json) of every finished run of a grid whose rows name a side."""
    runs = []
    for r in rows:
        rd = ExperimentDir(out).run(r["run"]).origin()
        if rd.results.exists():
            runs.append((r["side"], rd.read_json(rd.results.name)))
    return runs


def _shortcut_map(exp: Experiment, base: dict, ctx: Context, out: Path, t0: float, progress: bool) -> ExperimentResult:
    from ..attack.mssa import METHODS, mssa
    from ..attack.pipeline import save_mssa
    from ..plots.figures import compact_png
    from . import paper

    cfg = AttackConfig.from_dict(base)
    ds = open_dataset(cfg.dataset, cfg.format)
    sample = cfg.mssa.sample
    rows = []
    for method in METHODS:
        d = ExperimentDir(out).mssa / method
        if (d / MSSA_RESULT).exists():
            r = json.loads((d / MSSA_RESULT).read_text())
        else:
            res = mssa(ds, None, cfg.input_cfg, method, sample, cfg.seed, progress)
            save_mssa(res, d)
            r = res.to_dict()
        rows.append({"method": method, "shortcut": tuple(r["shortcut"]), "longcut": tuple(r["longcut"]),
                     "shortcut_pixel": tuple(r["shortcut_pixel"]), "n_images": r["n_images"]})
    want = paper.SHORTCUTS.get(ctx.paper_kind)
    fig_dir = ExperimentDir(out).figures
    fig_dir.mkdir(exist_ok=True)
    lines = [f"# {exp.title} ({exp.paper_ref})", "", f"Dataset: {_shown_path(cfg.dataset)} ({ctx.dataset_kind}), "
             f"input {cfg.train.input_size} px, crop {cfg.train.crop_size}.", "",
             "| method | shortcut (R, G, B, D) | longcut | shortcut pixel | images | paper's shortcut for "
             f"{ctx.paper_kind} |", "|---|---|---|---|---|---|"]  # noqa: E501
    for r in rows:
        lines.append(f"| {r['method']} | {r['shortcut']} | {r['longcut']} | {r['shortcut_pixel']} | {r['n_images']} "
                     f"| {want if want else '—'} |")
    for method in METHODS:
        src = ExperimentDir(out).mssa / method / MSSA_SCORES
        dst = fig_dir / f"scores_{method}.png"
        compact_png(src, dst)  # the page's copy: a 128-colour palette keeps it well under 300 KB
        lines.append(f"\n![{method}](figures/{dst.name})")
    ExperimentDir(out).table_md.write_text("\n".join(lines) + "\n")
    with open(ExperimentDir(out).table_csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "shortcut", "longcut", "shortcut_pixel", "n_images", "paper_shortcut"])
        for r in rows:
            w.writerow([r["method"], "".join(map(str, r["shortcut"])), "".join(map(str, r["longcut"])),
                        f"{r['shortcut_pixel'][0]} {r['shortcut_pixel'][1]}", r["n_images"],
                        "".join(map(str, want)) if want else ""])
    res = ExperimentResult(exp.name, out, rows, [], time.perf_counter() - t0)
    write_json(ExperimentDir(out).results, {"experiment": exp.name, "rows": rows, "paper_shortcut": want,
                                      "time_s": res.time_s, "machine": machine(), "dataset_kind": ctx.dataset_kind})
    return res


def _shown_path(p) -> str:
    """A path as a results table shows it: relative to the working folder, never this machine's root."""
    try:
        return Path(p).resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return str(p)


def list_experiments() -> list[tuple[str, str, str]]:
    return [(e.name, e.paper_ref, e.title) for e in EXPERIMENTS.values()]
