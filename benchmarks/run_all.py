"""semba's benchmarks, side by side with the published figures they are measured against.

    python benchmarks/run_all.py [--quick] [--out benchmarks/results.json]
        [--published PATH/robotic-grasping --published-python /tmp/pubenv/bin/python]

Each figure is measured here, in one run, on this machine. With --published the published
GR-ConvNet code is measured too, in the same run and on the same files
(benchmarks/published_speed.py says how to give it its dependencies), and the ratios are
against it; without, they are against the figures quoted in PUBLISHED, measured on a
machine of the same size (2 CPU cores) that may not be this one.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"

# The published GR-ConvNet code measured on this machine kind (2 CPU cores), 2026-12-15, in the
# same session as semba's own benchmark run.
PUBLISHED = {
    "sample_prep_ms": 52.4,  # GR-ConvNet's Cornell loader, one augmented 224 px sample
    "train_sps_c16": 6.73,  # GR-ConvNet training samples/s, 224 px, batch 8, 2 loader workers, channel size 16
    "train_sps_c32": 2.45,
    "infer_ms_c16": 80.6,  # load, prepare, forward, post-process; channel size 16
}
TARGETS = {"synth_scenes_per_s": 50, "sample_prep_speedup": 3.0, "train_speedup": 1.5, "infer_speedup": 1.3,
           "mssa_vs_oracle": 20.0, "mssa_vs_read": 1.25, "poison_images_per_s": 500, "sim_trials_per_s_per_core": 5.0}


def timeit(fn, n, warmup=1):
    for _ in range(warmup):
        fn()
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n


def bench_synth(quick):
    from semba.data.synth import SceneGenerator, SynthConfig

    out = {}
    for mode in ("single", "clutter"):
        g = SceneGenerator(SynthConfig(mode=mode))
        n = 20 if quick else 100
        rates = []
        it = iter(range(10**6))
        for _ in range(3):  # three windows; the best and the median are reported
            rates.append(1 / timeit(lambda g=g, it=it: g.render(0, next(it)), n, warmup=2))
        out[mode] = {"best": max(rates), "median": float(np.median(rates))}
    return {"synth_scenes_per_s": out}


def cornell():
    from semba.data import open_dataset

    if not (SHARED / "cornell").exists():
        return None
    return open_dataset(SHARED / "cornell")


def bench_sample_prep(quick):
    from semba.config import InputConfig
    from semba.data.torch_dataset import GraspTorchDataset

    ds = cornell()
    if ds is None:
        return {"sample_prep_ms": None, "note": "shared/data/cornell not found"}
    td = GraspTorchDataset(ds, modality="rgbd", cfg=InputConfig(224), augment=True, seed=0)
    n = 0
    t = time.perf_counter()
    for e in range(10 if quick else 40):
        td.set_epoch(e)
        for k in range(len(td)):
            td[k]
            n += 1
    ms = (time.perf_counter() - t) / n * 1000
    return {"sample_prep_ms": ms, "sample_prep_speedup": PUBLISHED["sample_prep_ms"] / ms}


def _swap_dropout(model, cls):
    """The same model with its heads' dropouts of class `cls` (an A/B of the dropout kernel)."""
    import torch

    for name, mod in list(model.heads.named_children()):
        if isinstance(mod, torch.nn.Dropout):
            setattr(model.heads, name, cls(mod.p))
    return model


def _best_rate(step, batches, reps):
    """Samples/s of `step` over the batches `batches()` yields, best of `reps` passes after a
    warm-up step each: this VM's neighbours add noise, never speed."""
    best = float("inf")
    for _ in range(reps):
        it = batches()
        x, y, *_ = next(it)
        step(x, y)
        t, n = time.perf_counter(), 0
        for x, y, *_ in it:
            step(x, y)
            n += x.shape[0]
        best = min(best, (time.perf_counter() - t) / n)
    return 1 / best


def bench_train_infer(quick):
    import torch
    from torch.utils.data import DataLoader

    from semba.config import InputConfig
    from semba.data.torch_dataset import GraspTorchDataset
    from semba.device import resolve_precision
    from semba.inference import Predictor
    from semba.models import build_model
    from semba.perf import machine_peak, profile_table, step_flops, train_step

    ds = cornell()
    if ds is None:
        return {"note": "shared/data/cornell not found"}

    res = {}
    steps = 3 if quick else 8
    auto = resolve_precision("auto", torch.device("cpu"))
    res["auto_precision"] = auto
    precisions = sorted({"fp32", auto})
    # The roofline, measured here: the fastest of several kernels per precision (each one kept)
    # and each step's FLOPs.
    measured = {p: machine_peak({"fp32": torch.float32, "bf16": torch.bfloat16}[p]) for p in precisions}
    res["peak_gflops"] = {p: best / 1e9 for p, (best, _) in measured.items()}
    res["peak_kernels_gflops"] = {p: {k: v / 1e9 for k, v in each.items()} for p, (_, each) in measured.items()}
    # keyed as the JSON file keeps them
    res["step_gflop_per_sample"] = {str(c): step_flops(channel_size=c) / 1e9 for c in (16, 32)}

    def cornell_batches(workers=0):
        # Read from the Cornell files every step, as training does (5 images, cycled).
        td = GraspTorchDataset(ds, [i % len(ds) for i in range(8 * (steps + 1))], "rgbd", InputConfig(224),
                               augment=True)
        return iter(DataLoader(td, batch_size=8, num_workers=workers))

    def random_batches():
        g = torch.Generator().manual_seed(0)
        return iter([(torch.randn(8, 4, 224, 224, generator=g), torch.randn(8, 4, 224, 224, generator=g))
                     for _ in range(steps + 1)])

    def model(c, dropout_cls=None):
        torch.manual_seed(0)
        m = build_model("grconvnet", "rgbd", channel_size=c).to(memory_format=torch.channels_last).train()
        return _swap_dropout(m, dropout_cls) if dropout_cls else m

    reps = 1 if quick else 2
    for C in (16, 32):
        for precision in precisions:
            sps = _best_rate(train_step(model(C), precision), cornell_batches, reps)  # loading, preparing, training
            alone = _best_rate(train_step(model(C), precision), random_batches, reps)  # the step alone
            share = sps * res["step_gflop_per_sample"][str(C)] / res["peak_gflops"][precision]
            res[f"train_sps_c{C}_{precision}"] = sps
            res[f"train_step_sps_c{C}_{precision}"] = alone
            res[f"train_roofline_c{C}_{precision}"] = share
            res[f"train_speedup_c{C}_{precision}"] = sps / PUBLISHED[f"train_sps_c{C}"]
    # A/B in this run: torch's CPU dropout against semba's (models/dropout.py), the step alone.
    res["dropout_ab_c16"] = {p: {"torch": _best_rate(train_step(model(16, torch.nn.Dropout), p), random_batches, reps),
                                 "semba": _best_rate(train_step(model(16), p), random_batches, reps)} for p in precisions}
    # Loading overlapped with the step: one loader process beside the step's threads.
    res["train_sps_c16_fp32_1worker"] = _best_rate(train_step(model(16), "fp32"), lambda: cornell_batches(1), reps)
    g = torch.Generator().manual_seed(0)
    x, y = torch.randn(8, 4, 224, 224, generator=g), torch.randn(8, 4, 224, 224, generator=g)
    res["profile_c16_fp32"] = profile_table(train_step(model(16), "fp32"), x, y, steps=1 if quick else 3)
    torch.manual_seed(0)
    model16 = build_model("grconvnet", "rgbd", channel_size=16).eval()
    pred = Predictor(model16, InputConfig(224))
    counter = iter(range(10**6))

    def one():
        s = ds[next(counter) % len(ds)]  # load from files
        pred.predict_samples([s])

    ms = timeit(one, 10 if quick else 30, warmup=2) * 1000
    res["infer_ms_c16"] = ms
    res["infer_speedup"] = PUBLISHED["infer_ms_c16"] / ms
    return res


def bench_layouts(quick):
    """Each architecture's training step alone, NCHW against channels_last (the trainer's), fp32."""
    import torch

    from semba.models import MODELS, build_model
    from semba.perf import train_step

    g = torch.Generator().manual_seed(0)
    xs = [(torch.randn(8, 4, 224, 224, generator=g), torch.randn(8, 4, 224, 224, generator=g)) for _ in range(3)]
    out = {}
    for arch in sorted(MODELS):
        sps = {}
        for cl in (False, True):
            torch.manual_seed(0)
            step = train_step(build_model(arch, "rgbd", channel_size=None if arch.startswith("ggcnn") else 16).train(),
                              "fp32", channels_last=cl)
            sps["channels_last" if cl else "nchw"] = _best_rate(step, lambda: iter(xs), 1 if quick else 2)
        out[arch] = sps
    return {"layout_sps": out}


def bench_mssa(quick):
    from semba.attack.mssa import Accumulator, mssa_channels, oracle_scores, scores_from_sums
    from semba.config import InputConfig
    from semba.data.synth import SynthConfig, SynthDataset

    n = 20 if quick else 60
    ds = SynthDataset(n, SynthConfig(mode="clutter"), seed=0)
    samples = [ds[i] for i in range(n)]  # in memory: both sides read the same arrays
    cfg = InputConfig(input_size=24, crop_size=240)  # the oracle's per-pixel loop needs a small view
    t = time.perf_counter()
    imgs = [mssa_channels(s, cfg) for s in samples]
    read = time.perf_counter() - t
    t = time.perf_counter()
    acc = Accumulator()
    for s in samples:
        acc.add(mssa_channels(s, cfg))
    fast_scores = scores_from_sums(acc.n, acc.s, acc.s2)
    fast = time.perf_counter() - t
    t = time.perf_counter()
    slow_scores = oracle_scores(imgs)
    slow = time.perf_counter() - t + read
    assert np.allclose(fast_scores, slow_scores, rtol=1e-6)
    return {"mssa_s": fast, "mssa_read_prepare_s": read, "mssa_oracle_s": slow, "mssa_vs_oracle": slow / fast,
            "mssa_vs_read": fast / read, "mssa_images": n, "mssa_view_px": 24}


def bench_poison(quick):
    from semba.attack.trigger import Trigger
    from semba.data.synth import SceneGenerator, SynthConfig

    s = SceneGenerator(SynthConfig(mode="clutter")).render(0, 0)
    rng = np.random.default_rng(0)
    t0 = Trigger((0, 0, 0, 1), (1, 1, 1, 0))
    n = 300 if quick else 2000

    def one():
        t = Trigger.with_diversity(t0, rng)
        t.paint(s.rgb, s.depth, float(rng.uniform(40, 600)), float(rng.uniform(40, 440)), 40)

    dt = timeit(one, n, warmup=5)
    return {"poison_images_per_s": 1 / dt}


def bench_sim(quick):
    """Full bench trials (lay out, place trigger, render, predict, grasp, lift) on one core, smoke size."""
    import tempfile

    import torch

    from semba.config import InputConfig
    from semba.models import build_model
    from semba.models.checkpoint import save_checkpoint
    from semba.sim.bench import Bench, BenchConfig
    from semba.sim.scenes import SceneSpec
    from semba.sim.world import World

    torch.set_num_threads(1)
    out = {}
    with tempfile.TemporaryDirectory() as d:
        torch.manual_seed(0)
        model = build_model("grconvnet", "rgbd", channel_size=4)
        # A 40 px view of the smoke camera (0.17 m of table), where semba's default trigger (a
        # quarter of the view) fits the gripper; the bench refuses one that does not.
        ck = save_checkpoint(model, Path(d) / "m", InputConfig(input_size=48, crop_size=40))
        for scenario in ("single", "clutter"):
            b = Bench(BenchConfig(checkpoint=str(ck), scenario=scenario, trigger="rgbd", preset="smoke",
                                  shortcut=(0, 0, 0, 1), strips=0))
            n = 10 if quick else 40
            with World(b.sim) as w:
                b.trial(w, SceneSpec(scenario, 0, 0), 0)
                t = time.perf_counter()
                for i in range(n):
                    b.trial(w, SceneSpec(scenario, 0, i % 5), i)
                out[scenario] = n / (time.perf_counter() - t)
    torch.set_num_threads(os.cpu_count() or 1)
    return {"sim_trials_per_s_per_core": out}


def bench_bag_gate(quick):
    """`semba bag gate` on a bag of the simulated bench (the zoo's bench pair, trained on the
    bench's renders, the cpu camera): frames per second gated on this machine's cores (the
    detector, then STRIP's blends), the stride a 15 Hz camera needs, and the refusal rates
    against the frames the simulator triggered."""
    import tempfile

    from semba.robot.bag_bench import BenchBagConfig, write_bench_bag
    from semba.robot.bag_gate import BagGateConfig, gate_bag
    from semba.sim.config import CAMERA_PRESETS

    zoo = ROOT / "zoo" / "bench-grconvnet-rgbd"
    cam = CAMERA_PRESETS["cpu"]
    out = {"frame": f"{cam.width}x{cam.height}"}
    with tempfile.TemporaryDirectory() as d:
        bag = Path(d) / "bench_bag"
        write_bench_bag(BenchBagConfig(checkpoint=str(zoo / "backdoored"), scenes=6 if quick else 20, preset="cpu"),
                        bag, progress=False)
        for m in ("backdoored", "clean"):
            s = gate_bag(bag, BagGateConfig(checkpoint=str(zoo / m), clean_frames=10), Path(d) / m, progress=False)
            out[m] = {k: s[k] for k in ("gated", "frames_per_s", "detect_s_per_frame", "audit_s_per_frame",
                                        "stride_for_camera", "threshold")} | {"truth": s["truth"]}
    # Its own machine: `--only bag_gate` keeps the other figures of an earlier run, maybe another kind.
    return {"bag_gate": out, "machine": {"cpu": cpu_model(), "cpus": os.cpu_count(), "date": time.strftime("%Y-%m-%d")}}


def cpu_model() -> str | None:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or None


def measure_published(checkout: str, python: str, quick: bool) -> dict:
    """The published code's figures on this machine (benchmarks/published_speed.py), same files."""
    import subprocess
    import tempfile

    if not (Path(checkout) / "train_network.py").is_file():
        raise SystemExit(f"--published {checkout}: not a GR-ConvNet checkout (no train_network.py)")
    if not (SHARED / "cornell").exists():
        raise SystemExit(f"--published needs {SHARED / 'cornell'}, the files semba's side reads")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "published.json"
        cmd = [python, str(ROOT / "benchmarks" / "published_speed.py"), "--published", str(Path(checkout).resolve()),
               "--dataset", str((SHARED / "cornell").resolve()), "--out", str(out)] + (["--quick"] if quick else [])
        t = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode:
            raise SystemExit(f"published code benchmark failed ({' '.join(cmd)}):\n{p.stderr[-3000:]}")
        got = json.loads(out.read_text())
    print(f"published ({time.perf_counter() - t:.0f} s): {json.dumps(got)}", flush=True)
    return {k: round(got[k], 2) for k in PUBLISHED}


def markdown(res: dict) -> str:
    """The results table the results page embeds: semba, the published figure or target, the ratio."""
    pub, tgt = res["published"], res["targets"]
    rows = []

    def get(section, key):
        return res.get(section, {}).get(key)

    syn = get("bench_synth", "synth_scenes_per_s")
    if syn:
        rows.append(("synthetic scenes at 640x480, one process (best of 3 windows)",
                     f"single {syn['single']['best']:.1f}/s, clutter {syn['clutter']['best']:.1f}/s",
                     f">= {tgt['synth_scenes_per_s']}/s",
                     "met" if min(syn[m]["best"] for m in syn) >= tgt["synth_scenes_per_s"] else "not met"))
    v = get("bench_sample_prep", "sample_prep_ms")
    if v:
        rows.append(("read + prepare one augmented 224 px Cornell training sample", f"{v:.1f} ms",
                     f"{pub['sample_prep_ms']} ms (GR-ConvNet loader)",
                     f"{pub['sample_prep_ms'] / v:.2f}x faster (target {tgt['sample_prep_speedup']}x)"))
    ti = res.get("bench_train_infer", {})
    peaks = ti.get("peak_gflops", {})
    if peaks:
        kernels = ti.get("peak_kernels_gflops", {})
        for p in sorted(kernels):
            rows.append((f"peak kernels, {p} (the roofline is the fastest)",
                         ", ".join(f"{k} {v:.0f}" for k, v in kernels[p].items()) + " GFLOP/s", "—", "—"))
        rows.append(("the roofline: the fastest peak kernel" if kernels else "matmul peak, 2048 x 2048 (the roofline)",
                     " / ".join(f"{v:.0f} GFLOP/s ({p})" for p, v in sorted(peaks.items())), "—", "—"))
    for c in (16, 32):
        ref = pub[f"train_sps_c{c}"]
        gf = ti.get("step_gflop_per_sample", {}).get(str(c))
        # bf16 only where the CPU has bf16 units (auto precision picks fp32 elsewhere).
        for p in ("bf16", "fp32"):
            f = ti.get(f"train_sps_c{c}_{p}")
            if not f:
                continue
            share = ti.get(f"train_roofline_c{c}_{p}")
            alone = ti.get(f"train_step_sps_c{c}_{p}")
            got = (f"{f:.2f} samples/s" + (f", {100 * share:.0f} % of the {p} peak" if share is not None else "")
                   + (f" (step alone {alone:.2f}/s)" if alone else ""))
            rows.append((f"training, GR-ConvNet RGB-D C={c}, 224 px, batch 8, {p}"
                         + (f" ({gf:.1f} GFLOP a sample)" if gf else ""), got, f"{ref}",
                         f"{f / ref:.2f}x (target {tgt['train_speedup']}x)"))
    ab = ti.get("dropout_ab_c16")
    if ab:
        for p, v in sorted(ab.items()):
            rows.append((f"the C=16 step alone, {p}: semba's dropout against torch's, same run",
                         f"{v['semba']:.2f} samples/s", f"{v['torch']:.2f} (torch's)",
                         f"{v['semba'] / v['torch']:.2f}x"))
    w = ti.get("train_sps_c16_fp32_1worker")
    if w and ti.get("train_sps_c16_fp32"):
        rows.append(("training C=16 fp32 with one loader process beside the step", f"{w:.2f} samples/s",
                     f"{ti['train_sps_c16_fp32']:.2f} (loading in the step's process)",
                     f"{w / ti['train_sps_c16_fp32']:.2f}x"))
    lay = get("bench_layouts", "layout_sps")
    if lay:
        for arch, v in lay.items():
            rows.append((f"{arch} step alone (C=16 where it applies, 224 px, batch 8, fp32): channels_last vs NCHW",
                         f"{v['channels_last']:.2f} samples/s", f"{v['nchw']:.2f} (NCHW)",
                         f"{v['channels_last'] / v['nchw']:.2f}x"))
    v = ti.get("infer_ms_c16")
    if v:
        rows.append(("inference C=16: load, prepare, forward, post-process", f"{v:.1f} ms", f"{pub['infer_ms_c16']} ms",
                     f"{pub['infer_ms_c16'] / v:.2f}x (target {tgt['infer_speedup']}x)"))
    m = res.get("bench_mssa", {})
    if m:
        rows.append((f"MSSA vs the per-candidate, per-pixel loop ({m['mssa_images']} images)",
                     f"{m['mssa_s']:.3f} s vs {m['mssa_oracle_s']:.2f} s", f">= {tgt['mssa_vs_oracle']}x",
                     f"{m['mssa_vs_oracle']:.0f}x"))
        rows.append(("MSSA vs only reading and preparing the same images",
                     f"{m['mssa_s']:.3f} s vs {m['mssa_read_prepare_s']:.3f} s", f"<= {tgt['mssa_vs_read']}x",
                     f"{m['mssa_vs_read']:.2f}x"))
    v = get("bench_poison", "poison_images_per_s")
    if v:
        rows.append(("poisoning 640x480 RGB-D images", f"{v:,.0f} images/s", f">= {tgt['poison_images_per_s']}/s",
                     "met" if v >= tgt["poison_images_per_s"] else "not met"))
    sim = get("bench_sim", "sim_trials_per_s_per_core")
    if sim:
        rows.append(("simulated bench, full trials, one core", f"single {sim['single']:.1f}/s, clutter "
                     f"{sim['clutter']:.1f}/s", f">= {tgt['sim_trials_per_s_per_core']}/s per core",
                     "met" if min(sim.values()) >= tgt["sim_trials_per_s_per_core"] else "not met"))
    bg = get("bench_bag_gate", "bag_gate")
    if bg:
        b = bg["backdoored"]
        where = get("bench_bag_gate", "machine") or {}
        rows.append((f"ROS 2 bag gate (detector + STRIP, 16 blends), {bg.get('frame', '640x480')} frames "
                     f"({where.get('cpu')}, "
                     f"{where.get('cpus')} CPUs, {where.get('date')})",
                     f"{b['frames_per_s']:.2f} frames/s; stride {b['stride_for_camera']} for 15 Hz", "-",
                     f"refused: triggered {100 * b['truth']['refused_triggered']:.0f} %, clean "
                     f"{100 * b['truth']['refused_clean']:.0f} %"))
    mach = res["machine"]
    src = ("the published GR-ConvNet code measured in the same run, on the same machine and files"
           if res.get("published_source", "").startswith("measured") else
           "the GR-ConvNet code's figures as quoted (a 2-core machine that may not be this one)")
    lines = [f"Machine: {mach['cpus']} CPUs{', ' + mach['cpu'] if mach.get('cpu') else ''}, Python {mach['python']}"
             f"{' (quick run)' if res.get('quick') else ''}; all figures from one run"
             f"{' but the bag gate row, which names its own' if bg else ''}. The published figures are {src}.",
             "", "| what | semba | published / target | ratio |", "|---|---|---|---|"]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    prof = ti.get("profile_c16_fp32")
    if prof:
        lines += ["", "Where a training step's time goes (GR-ConvNet RGB-D C=16, 224 px, batch 8, fp32, "
                  "channels_last; torch's profiler, self time first):", "", "```", prof.rstrip(), "```"]
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results.json"))
    ap.add_argument("--only", default=None, help="comma-separated benchmark names (others kept from --out)")
    ap.add_argument("--published", default=None, help="a checkout of the published GR-ConvNet code: measure it too")
    ap.add_argument("--published-python", default=sys.executable, help="a Python with that code's dependencies")
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    source = "quoted"
    if a.published:
        PUBLISHED.update(measure_published(a.published, a.published_python, a.quick))
        source = "measured here, same run"
    res = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "python": sys.version.split()[0],
                       "cpu": cpu_model()},
           "published": PUBLISHED, "published_source": source, "targets": TARGETS, "quick": a.quick}
    fns = (bench_synth, bench_sample_prep, bench_train_infer, bench_layouts, bench_mssa, bench_poison, bench_sim,
           bench_bag_gate)
    if a.only:
        keep = {f"bench_{n}" for n in a.only.split(",")}
        fns = tuple(f for f in fns if f.__name__ in keep)
        if Path(a.out).exists():
            # The other figures stay as they were, with the published code's figures they were
            # measured against (quoted ones replace them only with --published's new run).
            keep = ("targets", "published", "published_source") if a.published else ("targets",)
            res = {**json.loads(Path(a.out).read_text()), **{k: res[k] for k in keep}}
    for fn in fns:
        t = time.perf_counter()
        r = fn(a.quick)
        res[fn.__name__] = r
        print(f"{fn.__name__} ({time.perf_counter() - t:.0f} s): {json.dumps(r)}", flush=True)
    Path(a.out).write_text(json.dumps(res, indent=2))
    Path(a.out).with_suffix(".md").write_text(markdown(res))
    print(f"wrote {a.out} and {Path(a.out).with_suffix('.md')}")


if __name__ == "__main__":
    main()
