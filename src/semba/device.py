"""Device policy: which device and numeric precision a model runs at (training and inference)."""

from __future__ import annotations

import re

import torch

from .config import PRECISIONS, ConfigError


def cpu_has_fast_bf16() -> bool:
    """True on CPUs with AMX or AVX-512 BF16 units, where bf16 convolutions run 2-4x faster."""
    try:
        flags = open("/proc/cpuinfo").read()
    except OSError:
        return False
    return " amx_bf16" in flags or " avx512_bf16" in flags


def cpu_model() -> str:
    """The CPU's model name ("" where /proc/cpuinfo is absent): training is bit-identical on one
    CPU kind, not across kinds, so a run's results say which kind trained it."""
    try:
        info = open("/proc/cpuinfo").read()
    except OSError:
        return ""
    m = re.search(r"^model name\s*:\s*(.+)$", info, re.MULTILINE)
    return m.group(1).strip() if m else ""


def resolve_precision(precision: str, device: torch.device) -> str:
    """auto: fp16 on cuda, bf16 on CPUs with bf16 units, fp32 elsewhere."""
    if precision not in PRECISIONS:
        raise ConfigError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    if precision != "auto":
        return precision
    if device.type == "cuda":
        return "fp16"
    if device.type == "cpu" and cpu_has_fast_bf16():
        return "bf16"
    return "fp32"


def autocast(device: torch.device, precision: str):
    dtype = {"bf16": torch.bfloat16, "fp16": torch.float16}.get(precision)
    return torch.autocast(device.type, dtype=dtype or torch.float32, enabled=dtype is not None)


def pick_device(name: str = "auto") -> torch.device:
    if name != "auto":
        return torch.device(name)
    if torch.cuda.is_available():
        return torch.device("cuda")
    if getattr(torch.backends, "mps", None) is not None and torch.backends.mps.is_available():
        return torch.device("mps")
    return torch.device("cpu")


__all__ = ["autocast", "cpu_has_fast_bf16", "cpu_model", "pick_device", "resolve_precision"]
