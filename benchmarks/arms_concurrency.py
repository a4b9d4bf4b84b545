"""Two arms' trainings one after the other (every core each) against both at once (a core each).

    python benchmarks/arms_concurrency.py [--epochs 3] [--out benchmarks/arms_concurrency.json]

An attack trains two models of one recipe, the clean arm and the poisoned one; where the
attacker's agent is not the clean arm, neither waits for the other. This measures, on this
machine and in one run, whether training them side by side with one torch thread each
finishes sooner than training them in turn with all the cores: the demo's recipe
(src/semba/configs/demo.yaml), its data and split, a few epochs each way.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _setup(root: Path, epochs: int):
    from semba.attack.config import resolve_attack
    from semba.attack.pipeline import AttackRun

    cfg = resolve_attack(ROOT / "src" / "semba" / "configs" / "demo.yaml", cli={"train": {"epochs": epochs}})
    run = AttackRun(cfg, root / "attack", progress=False)
    cfg = cfg.config
    ds = run.dataset()
    return cfg, ds, run.split(ds)


def _train(root: str, name: str, epochs: int, threads: int) -> float:
    import torch

    from semba.train import train

    torch.set_num_threads(threads)
    cfg, ds, (tr, va, te) = _setup(Path(root), epochs)
    t = time.perf_counter()
    train(cfg.train, Path(root) / name, ds, tr, va, te, resume=False, progress=False)
    return time.perf_counter() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--epochs", type=int, default=3, help="epochs per training (default 3)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "arms_concurrency.json"), help="the result's JSON")
    a = ap.parse_args(argv)
    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as tmp:
        _setup(Path(tmp), a.epochs)  # the data once, outside both timings
        ctx = mp.get_context("spawn")
        t0 = time.perf_counter()
        with ctx.Pool(1) as pool:  # in turn, every core each (a fresh process, as the side-by-side arms get)
            seq = [pool.apply(_train, (tmp, f"seq{i}", a.epochs, cores)) for i in range(2)]
        t_seq = time.perf_counter() - t0
        t0 = time.perf_counter()
        with ctx.Pool(2) as pool:  # side by side, a core each
            par = pool.starmap(_train, [(tmp, f"par{i}", a.epochs, max(1, cores // 2)) for i in range(2)])
        t_par = time.perf_counter() - t0
    res = {"machine": platform.processor() or platform.machine(), "cores": cores, "epochs": a.epochs,
           "in_turn_s": round(t_seq, 1), "in_turn_each_s": [round(v, 1) for v in seq],
           "side_by_side_s": round(t_par, 1), "side_by_side_each_s": [round(v, 1) for v in par],
           "speedup_side_by_side": round(t_seq / t_par, 3), "python": sys.version.split()[0]}
    Path(a.out).write_text(json.dumps(res, indent=2) + "\n")
    print(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
