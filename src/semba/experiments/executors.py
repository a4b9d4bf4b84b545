"""Where an experiment's runs execute: here (one or several processes) or on a Ray cluster.

A task is plain data (kind, attack config dict, run folder), so the same task runs in
this process, a spawned worker or a Ray worker; each run folder resumes on its own.
"""

from __future__ import annotations

import os
import traceback
from collections.abc import Callable
from dataclasses import dataclass

from ..config import ConfigError

EXECUTORS = ("local", "ray")


@dataclass(frozen=True)
class Task:
    kind: str  # "clean": train the shared clean model only; "attack": the whole attack run
    config: dict
    out: str
    threads: int = 0  # torch threads in the worker (0: leave torch's default)


@dataclass
class Outcome:
    task: Task
    results: dict | None
    error: str | None = None


def run_task(task: Task) -> Outcome:
    import torch

    from ..attack.config import resolve_attack
    from ..attack.pipeline import AttackRun

    if task.threads:
        torch.set_num_threads(task.threads)
    try:
        run = AttackRun(resolve_attack(file=task.config), task.out, progress=False)
        if task.kind == "clean":
            run.run_clean()
            return Outcome(task, {})
        return Outcome(task, run.run())
    except Exception as e:  # one failed run must not lose the others; reported at the end
        return Outcome(task, None, f"{type(e).__name__}: {e}\n{traceback.format_exc(limit=3)}")


def execute(tasks: list[Task], executor: str = "local", jobs: int = 1, ray_address: str | None = None,
            on_done: Callable[[Outcome], None] | None = None) -> list[Outcome]:
    if executor not in EXECUTORS:
        raise ConfigError(f"--executor must be one of {EXECUTORS}, got {executor!r}")
    if jobs < 1:
        raise ConfigError(f"--jobs must be at least 1, got {jobs}")
    if not tasks:
        return []
    threads = max(1, (os.cpu_count() or 1) // jobs) if jobs > 1 or executor == "ray" else 0
    tasks = [Task(t.kind, t.config, t.out, threads) for t in tasks]
    done = on_done or (lambda o: None)
    if executor == "ray":
        return _ray(tasks, jobs, ray_address, done)
    if jobs == 1:
        outs = []
        for t in tasks:
            outs.append(run_task(t))
            done(outs[-1])
        return outs
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # spawn: forked workers would inherit torch's thread pools and deadlock.
    with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as pool:
        futs = {pool.submit(run_task, t): i for i, t in enumerate(tasks)}
        outs: list[Outcome | None] = [None] * len(tasks)
        for f in as_completed(futs):
            outs[futs[f]] = f.result()
            done(outs[futs[f]])
    return outs  # type: ignore[return-value]


def _ray(tasks: list[Task], jobs: int, address: str | None, done) -> list[Outcome]:
    try:
        import ray
    except ImportError:
        raise ConfigError("--executor ray needs Ray: pip install 'semba[ray]'") from None
    started = False
    if not ray.is_initialized():
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=max(jobs, 1) * tasks[0].threads, log_to_driver=False, include_dashboard=False)
        started = True
    try:
        remote = ray.remote(num_cpus=tasks[0].threads)(run_task)
        refs = [remote.remote(t) for t in tasks]
        index = {r: i for i, r in enumerate(refs)}
        outs: list[Outcome | None] = [None] * len(tasks)
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            i = index[ready[0]]
            outs[i] = ray.get(ready[0])
            done(outs[i])
        return outs  # type: ignore[return-value]
    finally:
        if started:
            ray.shutdown()
