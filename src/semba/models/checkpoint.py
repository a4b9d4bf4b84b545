"""semba checkpoints: a folder with model.safetensors and config.json. No pickles.

config.json records the model spec and the input and map conventions it was
trained with, so evaluation and prediction rebuild exactly the same pipeline.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

import torch
from safetensors.torch import load_file, save_file

from ..config import ConfigError, InputConfig, MapConfig, PostProcessConfig, config_from_dict
from .registry import MODELS, ModelSpec, build_model, canonical
from .safe_pickle import load_state_dict

FORMAT = "semba-checkpoint/1"
WEIGHTS = "model.safetensors"
CONFIG = "config.json"


class CheckpointError(ValueError):
    """A checkpoint is missing, malformed or does not fit its model; names the file."""


def save_checkpoint(model: torch.nn.Module, out: str | Path, input_cfg: InputConfig | None = None,
                    map_cfg: MapConfig = MapConfig(), extra: dict[str, Any] | None = None,
                    post_cfg: PostProcessConfig | None = None) -> Path:
    """post_cfg: the post-processing the model was made with (`post` in config.json; a
    checkpoint without one is read with PostProcessConfig's defaults, `post_config`)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    spec: ModelSpec = model.spec
    tensors = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    tmp = out / (WEIGHTS + ".tmp")
    save_file(tensors, str(tmp), metadata={"format": FORMAT, "arch": spec.arch})
    tmp.replace(out / WEIGHTS)  # atomic: a killed run never leaves half a checkpoint
    cfg = {
        "format": FORMAT,
        "model": spec.to_dict(),
        "input": asdict(input_cfg or InputConfig(input_size=MODELS[spec.arch].paper_input)),
        "map": asdict(map_cfg),
        **(extra or {}),
        **({"post": asdict(post_cfg)} if post_cfg is not None else {}),
    }
    (out / (CONFIG + ".tmp")).write_text(json.dumps(cfg, indent=2, sort_keys=True))
    (out / (CONFIG + ".tmp")).replace(out / CONFIG)
    return out


def _checkpoint_dir(path: str | Path) -> Path:
    p = Path(path)
    if p.is_file() and p.suffix == ".safetensors":
        p = p.parent
    if not (p / WEIGHTS).is_file() or not (p / CONFIG).is_file():
        raise CheckpointError(f"{path}: not a semba checkpoint (needs {WEIGHTS} and {CONFIG})")
    return p


def read_config(path: str | Path) -> dict:
    p = _checkpoint_dir(path)
    try:
        cfg = json.loads((p / CONFIG).read_text())
    except json.JSONDecodeError as e:
        raise CheckpointError(f"{p / CONFIG}: invalid JSON ({e})") from None
    if cfg.get("format") != FORMAT:
        raise CheckpointError(f"{p / CONFIG}: unknown checkpoint format {cfg.get('format')!r}")
    return cfg


def load_checkpoint(path: str | Path, device: str | torch.device = "cpu"):
    """(model in eval mode, InputConfig, MapConfig, config dict)."""
    p = _checkpoint_dir(path)
    cfg = read_config(p)
    try:
        spec = ModelSpec(**cfg["model"])
        input_cfg = config_from_dict(InputConfig, cfg.get("input"))
        map_cfg = config_from_dict(MapConfig, cfg.get("map"))
    except (TypeError, KeyError, ConfigError) as e:
        raise CheckpointError(f"{p / CONFIG}: {e}") from None
    model = build_model(spec)
    try:
        state = load_file(str(p / WEIGHTS))
    except Exception as e:  # safetensors raises its own error types for corrupt files
        raise CheckpointError(f"{p / WEIGHTS}: cannot read weights ({e})") from None
    _load_strict(model, state, p / WEIGHTS)
    return model.to(device).eval(), input_cfg, map_cfg, cfg


def post_config(cfg: dict, map_cfg: MapConfig) -> PostProcessConfig:
    """The post-processing a checkpoint's config.json records: its `post`, or for checkpoints
    without one (imported, or from earlier versions) the defaults with its width scale."""
    if cfg.get("post") is None:
        return PostProcessConfig(width_scale_px=map_cfg.width_scale_px)
    try:
        return config_from_dict(PostProcessConfig, cfg["post"])
    except (TypeError, ConfigError) as e:
        raise CheckpointError(f"config.json: post: {e}") from None


def _load_strict(model: torch.nn.Module, state: dict, source) -> None:
    own = model.state_dict()
    missing = sorted(set(own) - set(state))
    unexpected = sorted(set(state) - set(own))
    bad = sorted(k for k in set(own) & set(state) if tuple(own[k].shape) != tuple(state[k].shape))
    if missing or unexpected or bad:
        parts = []
        if missing:
            parts.append(f"missing {missing[:6]}{'...' if len(missing) > 6 else ''}")
        if unexpected:
            parts.append(f"unexpected {unexpected[:6]}{'...' if len(unexpected) > 6 else ''}")
        if bad:
            parts.append("shape mismatch " + ", ".join(f"{k} {tuple(state[k].shape)} vs {tuple(own[k].shape)}"
                                                     for k in bad[:4]))
        raise CheckpointError(f"{source}: weights do not fit {model.spec.arch} ({model.spec.modality}): "
                              + "; ".join(parts))
    model.load_state_dict(state, strict=True)


HEAD_KEYS = ("pos_output", "cos_output", "sin_output", "width_output")


def map_published_keys(state: dict) -> dict:
    """Published key names -> semba's: the four heads live under `heads.`."""
    out = {}
    for k, v in state.items():
        if k.split(".")[0] in HEAD_KEYS:
            k = "heads." + k
        out[k] = v
    return out


def import_checkpoint(src: str | Path, arch: str, modality: str, out: str | Path,
                      channel_size: int | None = None, input_size: int | None = None,
                      width_scale_px: float | None = None) -> Path:
    """Convert a published torch checkpoint (state dict or whole-module pickle) to a semba checkpoint.

    The file is read by semba's restricted unpickler: nothing in it is executed.
    When channel_size is None it is read off the first convolution's width.
    """
    arch = canonical(arch)
    try:
        state, info = load_state_dict(src)
    except FileNotFoundError as e:
        raise CheckpointError(str(e)) from None
    state = map_published_keys(state)
    if channel_size is None and MODELS[arch].channel_size is not None and "conv1.weight" in state:
        channel_size = int(state["conv1.weight"].shape[0])
    try:
        spec = ModelSpec(arch, modality, channel_size)
    except ConfigError as e:
        raise CheckpointError(f"{src}: {e}") from None
    model = build_model(spec)
    _load_strict(model, {k: v.float() if v.is_floating_point() else v for k, v in state.items()}, src)
    size = input_size or MODELS[arch].paper_input
    scale = width_scale_px or MODELS[arch].published_width_scale(size)
    # The published trainers draw angle 0 outside the labels (MapConfig.masked_angles False).
    return save_checkpoint(model, out, InputConfig(input_size=size), MapConfig(width_scale_px=scale, masked_angles=False),
                           extra={"imported_from": str(src), "source_class": info.get("class"),
                                  "source_globals": info.get("globals")})
