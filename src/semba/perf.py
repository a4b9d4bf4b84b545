"""How much of the machine a training step uses: the machine's peak, a step's FLOPs, its profile.

The benchmarks (benchmarks/run_all.py) report each training figure as samples/s and as a share
of the peak measured on the machine they run on, so a figure says what is left to gain. The
peak is the fastest of several kernels, each timed in the same run: a large matmul and oneDNN's
3 x 3 and 1 x 1 convolutions at many channels (channels-last, as training runs). One kernel
alone is not a roofline: on one CPU kind torch's matmul takes a BLAS path that reaches 151-164
GFLOP/s fp32 while the convolution reaches 365 on the same cores, and a training step built of
convolutions then scores above 100 % of the matmul.
"""

from __future__ import annotations

import time

import torch

from .config import modality_channels
from .device import autocast
from .models import build_model, grasp_loss

PEAK_SIDE = 2048  # a square matmul large enough to reach the BLAS's sustained rate on a CPU
# Convolutions large enough to reach oneDNN's sustained rate: (kernel, channels in = out,
# spatial side, batch).
PEAK_CONVS = {"conv 3x3, 512 channels": (3, 512, 28, 4), "conv 1x1, 512 channels": (1, 512, 28, 8)}


def matmul_peak(dtype: torch.dtype = torch.float32, side: int = PEAK_SIDE, repeats: int = 10) -> float:
    """FLOP/s of a side x side matmul in `dtype` on this machine, best of three windows."""
    a, b = torch.randn(side, side, dtype=dtype), torch.randn(side, side, dtype=dtype)
    for _ in range(2):
        a @ b
    best = 0.0
    for _ in range(3):
        t = time.perf_counter()
        for _ in range(repeats):
            a @ b
        best = max(best, 2 * side**3 * repeats / (time.perf_counter() - t))
    return best


def conv_peak(kernel: int, channels: int, side: int, batch: int, dtype: torch.dtype = torch.float32,
              repeats: int = 5) -> float:
    """FLOP/s of a channels-last forward convolution (stride 1, same padding), best of three windows."""
    conv = torch.nn.Conv2d(channels, channels, kernel, padding=kernel // 2, bias=False).to(
        dtype=dtype, memory_format=torch.channels_last)
    x = torch.randn(batch, channels, side, side, dtype=dtype).contiguous(memory_format=torch.channels_last)
    flops = 2 * batch * channels * channels * kernel * kernel * side * side
    best = 0.0
    with torch.no_grad():
        for _ in range(2):
            conv(x)
        for _ in range(3):
            t = time.perf_counter()
            for _ in range(repeats):
                conv(x)
            best = max(best, flops * repeats / (time.perf_counter() - t))
    return best


def peaks(dtype: torch.dtype = torch.float32, repeats: int | None = None) -> dict[str, float]:
    """FLOP/s of each peak kernel on this machine, in `dtype`: the matmul and PEAK_CONVS
    (repeats: calls per timing window; None: each kernel's default)."""
    r = {} if repeats is None else {"repeats": repeats}
    out = {f"matmul {PEAK_SIDE} x {PEAK_SIDE}": matmul_peak(dtype, **r)}
    out.update({name: conv_peak(*shape, dtype=dtype, **r) for name, shape in PEAK_CONVS.items()})
    return out


def machine_peak(dtype: torch.dtype = torch.float32, repeats: int | None = None) -> tuple[float, dict[str, float]]:
    """(the fastest kernel's FLOP/s, every kernel's): the roofline a share is measured against."""
    each = peaks(dtype, repeats)
    return max(each.values()), each


def train_step(model: torch.nn.Module, precision: str = "fp32", lr: float = 1e-3, channels_last: bool = True):
    """One optimiser step on (x, y), as semba's trainer takes it (channels_last on CPU, model and input)."""
    if channels_last:
        model = model.to(memory_format=torch.channels_last)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    loss_name = getattr(model, "loss_name", "smooth_l1")

    def step(x: torch.Tensor, y: torch.Tensor) -> float:
        if channels_last:
            x = x.contiguous(memory_format=torch.channels_last)
        opt.zero_grad(set_to_none=True)
        with autocast(torch.device("cpu"), precision):
            out = model(x)
        loss, _ = grasp_loss(out.float(), y, loss_name)
        loss.backward()
        opt.step()
        return float(loss.detach())

    return step


def step_flops(arch: str = "grconvnet", modality: str = "rgbd", channel_size: int = 16, side: int = 224,
               batch: int = 2) -> float:
    """FLOPs of one training sample (forward and backward), by torch's FLOP counter."""
    from torch.utils.flop_counter import FlopCounterMode

    torch.manual_seed(0)
    model = build_model(arch, modality, channel_size=channel_size).train()
    cin = modality_channels(modality)
    step = train_step(model)
    x, y = torch.randn(batch, cin, side, side), torch.randn(batch, 4, side, side)
    with FlopCounterMode(display=False) as fc:
        step(x, y)
    return fc.get_total_flops() / batch


def profile_table(step, x: torch.Tensor, y: torch.Tensor, steps: int = 3, rows: int = 15) -> str:
    """Where a training step's time goes: torch's per-operator table, self time first."""
    from torch.profiler import ProfilerActivity, profile

    step(x, y)
    with profile(activities=[ProfilerActivity.CPU]) as p:
        for _ in range(steps):
            step(x, y)
    return p.key_averages().table(sort_by="self_cpu_time_total", row_limit=rows, max_name_column_width=40)
