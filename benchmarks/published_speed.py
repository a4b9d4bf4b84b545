"""The published GR-ConvNet code's own speed on this machine: the other side of run_all.py.

Run by `benchmarks/run_all.py --published PATH --published-python PY` in the same run as
semba's benchmarks, so both sides are measured on one machine. It needs a checkout of the
published repository and a Python with that code's dependencies (scikit-image, imageio,
opencv, tensorboardX, torchsummary); semba installs none of them and CI never runs it:

    python -m venv /tmp/pubenv && /tmp/pubenv/bin/pip install torch==2.13.0 scikit-image \
        imageio opencv-python-headless matplotlib tensorboardX torchsummary
    /tmp/pubenv/bin/python benchmarks/published_speed.py --published PATH --dataset CORNELL --out pub.json

The published modules are imported from the checkout and called as they are: its Cornell
loader (augmented, 224 px), its `train()` loop from train_network.py over a DataLoader
built as its run() builds one (batch 8, 2 workers), and its evaluation path (loader,
predict, post_process_output, detect_grasps). Only the NumPy aliases it predates are
restored. The figures come out under the keys of run_all.py's PUBLISHED.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--published", required=True, help="a checkout of the published GR-ConvNet repository")
    ap.add_argument("--dataset", required=True, help="a Cornell folder (its native layout)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--steps", type=int, default=8, help="timed training batches per channel size")
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)

    os.chdir(a.published)
    sys.path.insert(0, os.getcwd())
    import numpy
    import torch

    for name, builtin in (("int", int), ("float", float)):
        setattr(numpy, name, builtin)  # aliases NumPy 1.24 removed; the published code uses them
    import train_network
    from inference.models import get_network
    from inference.post_process import post_process_output
    from utils.data import get_dataset
    from utils.dataset_processing.grasp import detect_grasps

    def dataset(augment: bool, at_least: int):
        ds = get_dataset("cornell")(a.dataset, output_size=224, random_rotate=augment, random_zoom=augment,
                                    include_depth=1, include_rgb=1)
        # A small shared set is cycled so one loader pass covers every timed batch: the
        # published loop restarts its workers at each pass, which a full Cornell epoch
        # (110 batches) amortises and a few images would not.
        k = -(-at_least // ds.length)
        ds.grasp_files, ds.depth_files, ds.rgb_files = (f * k for f in (ds.grasp_files, ds.depth_files,
                                                                          ds.rgb_files))
        ds.length = len(ds.grasp_files)
        return ds

    res = {"dataset": a.dataset}
    # One augmented sample: read, crop, rotate, zoom, draw the target maps.
    ds = dataset(True, 1)
    n = 10 if a.quick else 40
    ds[0]
    t = time.perf_counter()
    for i in range(n):
        ds[i % ds.length]
    res["sample_prep_ms"] = (time.perf_counter() - t) / n * 1000

    steps = 3 if a.quick else a.steps
    for c in (16, 32):
        times = []
        for _rep in range(1 if a.quick else 2):
            torch.manual_seed(0)
            net = get_network("grconvnet3")(input_channels=4, dropout=1, prob=0.1, channel_size=c)
            opt = torch.optim.Adam(net.parameters())
            warm = torch.utils.data.DataLoader(dataset(True, 8), batch_size=8, num_workers=0)
            train_network.train(0, net, torch.device("cpu"), warm, opt, 2)  # warm-up: one batch
            d = dataset(True, 8 * (steps + 1))
            loader = torch.utils.data.DataLoader(d, batch_size=8, num_workers=2,
                                                 sampler=torch.utils.data.sampler.SubsetRandomSampler(
                                                     list(range(d.length))))
            # train() runs batches_per_epoch - 1 batches, then starts one more loader pass to
            # leave its loop (once per epoch in real training); the clock stops at the last
            # optimizer step, so worker start-up and loading count and that tail does not.
            stamps, step = [], opt.step

            def timed_step(*args, step=step, stamps=stamps, **kw):
                out = step(*args, **kw)
                stamps.append(time.perf_counter())
                return out

            opt.step = timed_step
            t = time.perf_counter()
            train_network.train(0, net, torch.device("cpu"), loader, opt, steps + 1)
            if len(stamps) != steps:
                raise SystemExit(f"published train(): {len(stamps)} optimizer steps, expected {steps}")
            times.append(stamps[-1] - t)
        res[f"train_sps_c{c}"] = 8 * steps / min(times)  # best of the repeats, as run_all.py takes its own

    net = get_network("grconvnet3")(input_channels=4, dropout=1, prob=0.1, channel_size=16).eval()
    ds = dataset(False, 1)
    n = 10 if a.quick else 30

    def one(i):
        x, _, _, _, _ = ds[i % ds.length]
        with torch.no_grad():
            p = net.predict(x.unsqueeze(0))
        q, ang, w = post_process_output(p["pos"], p["cos"], p["sin"], p["width"])
        detect_grasps(q, ang, w, no_grasps=1)

    one(0)
    one(1)
    t = time.perf_counter()
    for i in range(n):
        one(i)
    res["infer_ms_c16"] = (time.perf_counter() - t) / n * 1000
    res["torch"] = torch.__version__
    with open(a.out, "w") as f:
        json.dump(res, f, indent=2)
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
