"""`semba experiment list|run`: a thin layer over semba.experiments."""

from __future__ import annotations

from pathlib import Path


def cmd_list(a) -> None:
    from .runner import list_experiments

    for name, ref, title in list_experiments():
        print(f"{name:16s} {ref:20s} {title}")


def cmd_run(a) -> None:
    from ..config import ConfigError
    from .runner import run_experiment

    base = {}
    if a.config:
        import yaml

        p = Path(a.config)
        if not p.is_file():
            raise ConfigError(f"{p}: config not found")
        base = yaml.safe_load(p.read_text()) or {}
        if not isinstance(base, dict):
            raise ConfigError(f"{p}: a config is a mapping of attack options")
        base.pop("preset", None)  # --preset decides
    r = run_experiment(a.name, a.preset, a.dataset, a.out, a.executor, a.jobs, a.synth, a.format, base,
                       progress=not a.quiet, ray_address=a.ray_address,
                       only=a.only.split(",") if a.only else None, clean_root=a.clean_root,
                     seeds=_seeds(a.seeds), share_root=a.share_root,
                       inits=a.init.split(",") if a.init else None)
    print(r.table_path.read_text())
    print(f"table: {r.table_path}  csv: {r.out / 'table.csv'}")
    if r.failed:
        raise ConfigError(f"{len(r.failed)} run(s) failed: {', '.join(r.failed)}; rerun the same command to retry")


def cmd_report(a) -> None:
    from ..config import ConfigError
    from .results_page import write_page

    page, same = write_page(a.recipe, a.out, a.repo, check=a.check)
    if a.check:
        if not same:
            raise ConfigError(f"{a.out} differs from the page the runs give; run `semba experiment report`")
        print(f"{a.out} is the page the runs give")
    else:
        print(f"wrote {a.out} ({len(page.splitlines())} lines)")


def _seeds(text: str | None) -> list[int] | None:
    from ..config import ConfigError

    if text is None:
        return None
    try:
        return [int(x) for x in text.split(",")]
    except ValueError:
        raise ConfigError(f"--seeds takes comma-separated integers, e.g. 0,1,2; got {text!r}") from None


def add_experiment_commands(sub) -> None:
    from .catalog import EXPERIMENTS
    from .executors import EXECUTORS

    ex = sub.add_parser("experiment", help="the paper's experiments (Tables I-IX, Figs. 9-10)").add_subparsers(
        dest="sub", required=True)
    p = ex.add_parser("list", help="the experiments and the paper tables they reproduce")
    p.set_defaults(fn=cmd_list)
    p = ex.add_parser("run", help="run (or finish) one experiment; finished runs are skipped")
    p.add_argument("name", choices=list(EXPERIMENTS))
    p.add_argument("--preset", choices=["smoke", "cpu", "paper"], default="cpu")
    p.add_argument("--dataset", default=None, help="a dataset folder (default: synthetic data generated once)")
    p.add_argument("--format", default=None, help="the dataset's format (default: detected)")
    p.add_argument("--synth", choices=["single", "clutter"], default="clutter", help="synthetic scene kind")
    p.add_argument("--config", default=None, help="YAML of attack options applied to every run")
    p.add_argument("--out", default=None)
    p.add_argument("--executor", choices=list(EXECUTORS), default="local")
    p.add_argument("--jobs", type=int, default=1, help="runs at a time")
    p.add_argument("--ray-address", default=None, help="an existing Ray cluster (default: start a local one)")
    p.add_argument("--only", default=None, help="comma-separated words: run only the cells whose name has one")
    p.add_argument("--clean-root", default=None, help="a folder of clean models shared between experiments")
    p.add_argument("--share-root", default=None,
                   help="a folder of other grids: a run identical to a finished one there takes its results")
    p.add_argument("--seeds", default=None,
                   help="comma-separated seeds: every cell once per seed, the table gives mean +- sd")
    p.add_argument("--init", default=None,
                   help="comma-separated semba checkpoints an experiment fine-tunes (real-images)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(fn=cmd_run)
    p = ex.add_parser("report", help="build the results page from the run folders its recipe names")
    p.add_argument("--recipe", default="configs/results_page.yaml")
    p.add_argument("--out", default="docs/results.md")
    p.add_argument("--repo", default=".", help="the folder the recipe's paths are relative to")
    p.add_argument("--check", action="store_true", help="fail if --out differs from the page, write nothing")
    p.set_defaults(fn=cmd_report)
