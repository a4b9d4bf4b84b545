"""`semba sim dataset|bench|diagnose|tables`: a thin layer over semba.sim."""

from __future__ import annotations

import json
from pathlib import Path


def _bits(s: str | None):
    if s is None:
        return None
    from ..config import ConfigError

    if len(s) != 4 or set(s) - {"0", "1"}:
        raise ConfigError(f"--shortcut is four 0/1 digits in R, G, B, D order (e.g. 0001), got {s!r}")
    return tuple(int(c) for c in s)


def cmd_dataset(a) -> None:
    from ..settings import from_mapping, options_of
    from .dataset import SimDatasetConfig, make_dataset

    cfg = from_mapping(SimDatasetConfig, options_of(a, SimDatasetConfig), "sim dataset")
    out = make_dataset(cfg, a.out, progress=not a.quiet)
    n = sum(1 for _ in out.glob("scene*/0_scene*_grasps.txt"))
    print(f"{out}: {n} of {a.scenes} scenes written (Jacquard layout)")


def cmd_bench(a) -> None:
    import json

    from ..settings import from_mapping, options_of
    from .bench import BenchConfig, run_bench

    cfg = from_mapping(BenchConfig, {**options_of(a, BenchConfig), "shortcut": _bits(a.shortcut)}, "sim bench")
    r = run_bench(cfg, a.out, progress=not a.quiet)
    if a.json:
        print(json.dumps({k: v for k, v in r.items() if k != "per_scene"}))
    else:
        from ..runs import BenchDir

        print(BenchDir(a.out).results_md.read_text())


def cmd_tables(a) -> None:
    from pathlib import Path

    from .evaluation import TABLES_MD, run_tables
    from .scenes import trigger_kind

    triggers = tuple(trigger_kind(t.strip(), "--triggers") for t in a.triggers.split(","))
    run_tables(a.clean, a.poisoned, a.out, a.scenes, a.trials, a.preset, tuple(a.scenarios.split(",")),
               triggers, a.seed, progress=not a.quiet, trigger_fraction=a.trigger_fraction)
    print((Path(a.out) / TABLES_MD).read_text())


def cmd_diagnose(a) -> None:
    from ..jsonio import write_json
    from .diagnose import diagnose, format_diagnosis

    d = diagnose(a.bench, limit=a.limit, progress=not a.quiet)
    write_json(Path(a.bench) / "diagnosis.json", d)
    print(json.dumps(d["summary"], indent=2) if a.json else format_diagnosis(d))


def add_sim_commands(sub) -> None:
    from ..cli_common import json_option, out_option, quiet_option, seed_option
    from ..settings import add_options
    from .bench import BenchConfig
    from .config import CAMERA_PRESETS
    from .dataset import SimDatasetConfig
    from .scenes import TRIGGERS

    sim = sub.add_parser("sim", help="the simulated robot bench (pybullet)").add_subparsers(dest="sub", required=True)
    p = sim.add_parser("dataset", help="render scenes and label grasps by simulated trials (Jacquard layout)")
    add_options(p, SimDatasetConfig)  # SimDatasetConfig's fields, with its defaults
    out_option(p, "the dataset folder (Jacquard layout; resumable)")
    quiet_option(p)
    p.set_defaults(fn=cmd_dataset)
    p = sim.add_parser("bench", help="grasp trials with and without a physical trigger")
    add_options(p, BenchConfig)  # BenchConfig's fields, with its defaults
    out_option(p, "the bench folder (trials, summary.json; resumable)")
    p.add_argument("--shortcut", default=None, help="trigger value, e.g. 0001 (default: the attack run's)")
    json_option(p)
    quiet_option(p)
    p.set_defaults(fn=cmd_bench)
    p = sim.add_parser("diagnose", help="why a bench folder's grasps failed: each trial re-run with one change")
    p.add_argument("bench", help="a folder made by semba sim bench")
    p.add_argument("--limit", type=int, default=None, help="only the first N trials")
    json_option(p)
    quiet_option(p)
    p.set_defaults(fn=cmd_diagnose)
    p = sim.add_parser("tables", help="the bench tables: clean and poisoned checkpoints, every scenario and trigger")
    p.add_argument("--clean", required=True, help="the clean model's checkpoint")
    p.add_argument("--poisoned", required=True, help="the poisoned model's checkpoint")
    out_option(p, "the tables' folder (one bench folder per cell; resumable)")
    p.add_argument("--scenes", type=int, default=10, help="scenes per cell (default 10)")
    p.add_argument("--trials", type=int, default=20, help="trials per scene (default 20)")
    p.add_argument("--preset", choices=sorted(CAMERA_PRESETS), default="cpu", help="the camera's size (default cpu)")
    p.add_argument("--scenarios", default="single,clutter", help="comma-separated: single, clutter")
    p.add_argument("--triggers", default=",".join(TRIGGERS),
                   help=f"comma-separated trigger conditions (default {','.join(TRIGGERS)}; d: a depth hole)")
    p.add_argument("--trigger-fraction", type=float, default=None,
                   help="the printed trigger's share of the view (default: what the poisoned model trained with)")
    seed_option(p, "the scenes' seed")
    quiet_option(p)
    p.set_defaults(fn=cmd_tables)
