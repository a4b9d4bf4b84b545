"""Reading rectangle label files: the whole file's rectangles checked and built at once
against one rectangle at a time, side by side in one run, on the same files.

    python benchmarks/label_reading.py [--dataset DIR ...] [--out benchmarks/label_reading.json]

Default files: the shared Cornell samples and a 40-scene synthetic set with its dense
labels (the labels every training epoch and evaluation of a synthetic grid reads).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"


def one_by_one(path: Path) -> list:
    """The same checks and grasps, one rectangle at a time (the reader before batching)."""
    from semba.data.label_checks import rect_problem
    from semba.grasp import Grasp

    pts = [tuple(map(float, s.split())) for s in path.read_text().splitlines() if s.strip()]
    out = []
    for rect in np.array(pts, dtype=np.float64).reshape(-1, 4, 2):
        if not np.isnan(rect).any() and rect_problem(rect) is None:
            out.append(Grasp.from_rect(rect))
    return out


def main(argv=None):
    from semba.data.rectfile import parse_rect_file
    from semba.data.synth import SynthConfig, write_synth

    ap = argparse.ArgumentParser()
    ap.add_argument("--dataset", action="append", default=None)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "label_reading.json"))
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    tmp = tempfile.TemporaryDirectory()
    if a.dataset:
        roots, names = [Path(d) for d in a.dataset], list(a.dataset)
    else:
        roots = [*([SHARED / "cornell"] if (SHARED / "cornell").is_dir() else []),
                 write_synth(Path(tmp.name) / "synth", 40, SynthConfig(mode="single"), seed=0, progress=False)]
        names = [*(["shared/data/cornell"] if len(roots) == 2 else []), "synthetic single objects, 40 scenes, seed 0"]
    files = sorted(f for r in roots for f in Path(r).rglob("*.txt") if f.name.endswith(("cpos.txt", "dense.txt")))
    if not files:
        sys.exit("no cpos.txt / dense.txt label files under " + ", ".join(map(str, roots)))
    times = {"batch": [], "one_by_one": []}
    rects = 0
    for _ in range(3):  # three passes, alternating, so both see the same machine state
        for name, fn in (("batch", lambda f: parse_rect_file(f, [])), ("one_by_one", one_by_one)):
            t = time.perf_counter()
            got = [fn(f) for f in files]
            times[name].append(time.perf_counter() - t)
            if name == "batch":
                rects = sum(len(g) for g in got)
                batch = got
            else:
                assert got == batch, "the two readers disagree"
    res = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "python": sys.version.split()[0]},
           "files": len(files), "grasps": rects, "datasets": names,
           "ms_per_file": {k: 1000 * min(v) / len(files) for k, v in times.items()}}
    res["speedup"] = res["ms_per_file"]["one_by_one"] / res["ms_per_file"]["batch"]
    Path(a.out).write_text(json.dumps(res, indent=2))
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
