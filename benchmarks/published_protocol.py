"""Check semba's `--protocol grconvnet` image by image against the published GR-ConvNet code.

A check, not a test: it needs a checkout of the published repository (CI has none) and
that repository's own dependencies (scikit-image, imageio, opencv), which semba does not
install. The published code is run unmodified, once per image, on a one-image copy of the
dataset (its `evaluate.py --split 0 --iou-eval` then scores exactly that image), so its
verdict per image is read from its own log line. semba scores the same images from the
same released checkpoint, imported without unpickling, under `--protocol grconvnet`.

    python -m venv /tmp/pubenv && /tmp/pubenv/bin/pip install torch==2.13.0 scikit-image imageio \
        opencv-python-headless matplotlib
    python benchmarks/published_protocol.py --published PATH/robotic-grasping \
        --python /tmp/pubenv/bin/python --dataset ../shared/data/cornell50 \
        --pickle ../shared/data/weights/grconvnet3_cornell_rgbd_ch16_epoch30.pickle \
        --out docs/results/protocol_check

Writes per_image.csv (image, published, semba) and summary.json; prints the disagreements.
The published script loads the whole-module pickle with `torch.load`: run it only on a
file you trust (this one is the released checkpoint whose globals were listed beforehand).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RESULT = re.compile(r"IOU Results: (\d+)/(\d+)")


# The published code predates the torch and NumPy this machine has: the released pickle holds
# CUDA tensors, torch >= 2.6 refuses whole-module pickles by default, NumPy 1.24 removed the
# aliases it uses (np.int was the builtin int), and today's DataLoader hands its rotation and
# zoom to get_gtbb as one-element tensors, which its rotation matrix cannot take. This runner
# adapts exactly those four boundaries and then runs evaluate.py itself, unchanged.
SHIM = """
import functools, runpy, sys
import numpy, torch
numpy.int, numpy.float = int, float
torch.load = functools.partial(torch.load, map_location="cpu", weights_only=False)
sys.path.insert(0, ".")
from utils.data.cornell_data import CornellDataset
_get_gtbb = CornellDataset.get_gtbb
CornellDataset.get_gtbb = lambda self, idx, rot=0, zoom=1.0: _get_gtbb(self, int(idx), float(rot), float(zoom))
sys.argv = sys.argv[1:]
runpy.run_path(sys.argv[0], run_name="__main__")
"""


def published_verdict(published: Path, python: str, pickle: Path, one_dir: Path, env: dict, shim: Path) -> bool:
    cmd = [python, str(shim), "evaluate.py", "--network", str(pickle), "--dataset", "cornell", "--dataset-path", str(one_dir),
           "--split", "0", "--iou-eval", "--cpu", "--num-workers", "0"]
    p = subprocess.run(cmd, cwd=published, env=env, capture_output=True, text=True, timeout=600)
    m = RESULT.search(p.stderr + p.stdout)
    if m is None or m.group(2) != "1":
        raise RuntimeError(f"published evaluate.py on {one_dir}: no one-image result\n{p.stderr[-2000:]}")
    return m.group(1) == "1"


def one_image_copy(stem: Path, root: Path) -> Path:
    """A Cornell folder holding one sample, as the published reader globs it (root/*/pcd*cpos.txt)."""
    d = root / stem.name / stem.parent.name
    d.mkdir(parents=True)
    for suffix in ("r.png", "d.tiff", "cpos.txt"):
        (d / f"{stem.name}{suffix}").symlink_to(Path(f"{stem}{suffix}").resolve())
    return d.parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--published", required=True, help="a checkout of the published GR-ConvNet repository")
    ap.add_argument("--python", default=sys.executable, help="a Python with the published code's dependencies")
    ap.add_argument("--pickle", required=True, help="the released whole-module checkpoint")
    ap.add_argument("--dataset", required=True, help="a Cornell folder")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)

    from semba.config import PROTOCOLS, MetricConfig
    from semba.data import open_dataset
    from semba.models.checkpoint import import_checkpoint
    from semba.protocol_compare import _outcomes

    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    ds = open_dataset(a.dataset, "cornell")
    stems = sorted(Path(a.dataset).glob("*/pcd*cpos.txt"))
    stems = [p.with_name(p.name[: -len("cpos.txt")]) for p in stems]
    if [s.name for s in stems] != list(ds.ids):
        raise SystemExit(f"{a.dataset}: semba's sample order {list(ds.ids)[:3]}... differs from the published "
                         f"reader's sorted glob {[s.name for s in stems][:3]}...")
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        ck = import_checkpoint(a.pickle, "grconvnet", "rgbd", Path(tmp) / "ck")
        ours = _outcomes(ck, ds, list(range(len(ds))), PROTOCOLS["grconvnet"], MetricConfig())
        t_semba = time.perf_counter() - t0
        shim = Path(tmp) / "run_published.py"
        shim.write_text(SHIM)
        env = {**os.environ, "OMP_NUM_THREADS": "1"}
        theirs = []
        for k, stem in enumerate(stems):
            theirs.append(published_verdict(Path(a.published), a.python, Path(a.pickle).resolve(),
                                            one_image_copy(stem, Path(tmp) / f"one{k}"), env, shim))
            print(f"{stem.name}: published {'hit' if theirs[-1] else 'miss'}, semba {'hit' if ours[k] else 'miss'}",
                  file=sys.stderr)
    rows = [{"image": s.name, "published": int(t), "semba": int(o)} for s, t, o in zip(stems, theirs, ours, strict=True)]
    with open(out / "per_image.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["image", "published", "semba"])
        w.writeheader()
        w.writerows(rows)
    differ = [r["image"] for r in rows if r["published"] != r["semba"]]
    summary = {"dataset": str(a.dataset), "n": len(rows), "published_acc": sum(theirs) / len(rows),
               "semba_acc": sum(ours) / len(rows), "agree": len(rows) - len(differ), "differ": differ,
               "semba_time_s": t_semba, "total_time_s": time.perf_counter() - t0}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    pct = lambda v: f"{100 * v:.1f} %"  # noqa: E731
    (out / "summary.md").write_text(
        "# The published GR-ConvNet evaluation, image by image\n\n"
        "| checkpoint | images | published `evaluate.py` | `semba eval --protocol grconvnet` | images that differ |\n"
        "|---|---|---|---|---|\n"
        f"| {Path(a.pickle).name} | {len(rows)} (`{Path(a.dataset).name}`) | {pct(summary['published_acc'])} | "
        f"{pct(summary['semba_acc'])} | {', '.join(differ) or 'none'} |\n\n"
        "Per image: [per_image.csv](per_image.csv). The protocols step by step, GG-CNN and GG-CNN2 under "
        "both, and what each step is worth: docs/reproducing.md.\n")
    print(json.dumps(summary, indent=2))
    return 0 if not differ else 1


if __name__ == "__main__":
    raise SystemExit(main())
