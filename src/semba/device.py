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


# What a run's numbers depend on besides its inputs and seed: training is bit-identical within
# one kind, and across kinds a run's lift moved by up to 35 points (docs/conventions.md), so a
# clean arm and its poisoned arm, or a shared run and the grid taking it, must be of one kind.
KIND_KEYS = ("device", "cpu_model", "cpu_bf16_units", "torch")


def machine_kind() -> dict:
    """This machine's kind, as KIND_KEYS name it."""
    dev = "cuda:" + torch.cuda.get_device_name(0) if torch.cuda.is_available() else "cpu"
    return {"device": dev, "cpu_model": cpu_model(), "cpu_bf16_units": cpu_has_fast_bf16(), "torch": torch.__version__}


def kind_of(record: dict | None) -> dict | None:
    """The kind a run's machine record names; None where the record predates some of KIND_KEYS."""
    if not isinstance(record, dict) or any(k not in record for k in KIND_KEYS):
        return None
    return {k: record[k] for k in KIND_KEYS}


def describe_kind(kind: dict) -> str:
    bf16 = " with bf16 units" if kind["cpu_bf16_units"] else ""
    where = kind["device"] if kind["device"] != "cpu" else f"cpu {kind['cpu_model'] or '(model unknown)'}{bf16}"
    return f"{where}, torch {kind['torch']}"


def check_same_kind(record: dict | None, what: str) -> None:
    """Refuse to pair with `what` (a finished training) where its record names another machine
    kind than this one; a record without the kind (older runs) is taken as it is."""
    theirs, mine = kind_of(record), machine_kind()
    if theirs is not None and theirs != mine:
        raise ConfigError(f"{what} was trained on {describe_kind(theirs)}, this machine is {describe_kind(mine)}: "
                          "its runs would pair arms of two machine kinds, whose results differ; give --clean-root "
                          "(or clean_dir) a folder for this kind, or remove that one to train it again here")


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


__all__ = ["KIND_KEYS", "autocast", "check_same_kind", "cpu_has_fast_bf16", "cpu_model", "describe_kind", "kind_of",
           "machine_kind", "pick_device", "resolve_precision"]
