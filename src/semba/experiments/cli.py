"""`semba experiment list|run`: a thin layer over semba.experiments."""

from __future__ import annotations

import json
from pathlib import Path


def cmd_list(a) -> None:
    from .runner import list_experiments

    rows = list_experiments()
    if a.json:
        print(json.dumps([{"name": n, "paper": ref, "title": t} for n, ref, t in rows], indent=2))
        return
    for name, ref, title in rows:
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
    from ..settings import options_of
    from .runner import GridRequest

    r = run_experiment(**{**options_of(a, GridRequest), "base": base, "progress": not a.quiet})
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


def add_experiment_commands(sub) -> None:
    from ..cli_common import json_option, out_option, quiet_option
    from ..settings import add_options
    from .catalog import EXPERIMENTS
    from .runner import GridRequest

    ex = sub.add_parser("experiment", help="the paper's experiments (Tables I-IX, Figs. 9-10)").add_subparsers(
        dest="sub", required=True)
    p = ex.add_parser("list", help="the experiments and the paper tables they reproduce")
    json_option(p)
    p.set_defaults(fn=cmd_list)
    p = ex.add_parser("run", help="run (or finish) one experiment; finished runs are skipped")
    p.add_argument("name", choices=list(EXPERIMENTS), help="the experiment (semba experiment list names them)")
    # GridRequest's fields, with its defaults (the name is positional; --config fills `base`).
    add_options(p, GridRequest, skip=("name", "base", "progress"))
    p.add_argument("--config", default=None, help="YAML of attack options applied to every run")
    quiet_option(p)
    p.set_defaults(fn=cmd_run)
    p = ex.add_parser("report", help="build the results page from the run folders its recipe names")
    p.add_argument("--recipe", default="configs/results_page.yaml",
                   help="which run folders and texts make the page (default configs/results_page.yaml)")
    out_option(p, "the page", required=False, default="docs/results.md")
    p.add_argument("--repo", default=".", help="the folder the recipe's paths are relative to")
    p.add_argument("--check", action="store_true", help="fail if --out differs from the page, write nothing")
    p.set_defaults(fn=cmd_report)
