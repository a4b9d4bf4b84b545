"""The model registry: name -> architecture, with its published defaults."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

from torch import nn

from ..config import MODALITIES, ConfigError, check_channel_size, modality_channels
from .fcgnet import FCGNet
from .ggcnn import GGCNN
from .ggcnn2 import GGCNN2
from .grconvnet import GRConvNet
from .seresunet import SEResUNet


@dataclass(frozen=True)
class ModelSpec:
    """Everything needed to rebuild a model (saved beside every checkpoint)."""

    arch: str
    modality: str = "rgbd"
    channel_size: int | None = None  # None: the architecture's published width
    dropout: float | None = None  # None: the published default

    def __post_init__(self):
        if not isinstance(self.arch, str):
            raise ConfigError(f"model arch must be a name, got {self.arch!r}")
        if self.modality not in MODALITIES:
            raise ConfigError(f"modality must be one of {tuple(MODALITIES)}, got {self.modality!r}")
        # A width read from a file is untrusted: 100,000 channels would allocate terabytes.
        check_channel_size(self.channel_size)
        d = self.dropout
        if d is not None and (isinstance(d, bool) or not isinstance(d, (int, float)) or not 0 <= d < 1):
            raise ConfigError(f"dropout must be a number in [0, 1), got {d!r}")

    def to_dict(self) -> dict:
        return asdict(self)


def _over_150_px(size: int) -> float:
    return 150.0


def _over_half_the_input(size: int) -> float:
    return size / 2


@dataclass(frozen=True)
class _Entry:
    """A detector's registry line: its class (which names its loss, `loss_name`), published
    width and dropout, the input side its paper used, and its published width-target rule."""

    cls: Callable[..., nn.Module]
    channel_size: int | None  # published width (None: fixed filters)
    dropout: float | None
    paper_input: int  # the input size the paper used
    # How the publisher normalised width targets, given the input side in px (what an imported
    # checkpoint's width scale is): GG-CNN divides by 150 px, GR-ConvNet's family by half the
    # input (and un-normalises its predictions by 150, a mismatch semba does not copy).
    published_width_scale: Callable[[int], float] = _over_half_the_input


MODELS: dict[str, _Entry] = {
    "ggcnn": _Entry(GGCNN, None, None, 300, _over_150_px),
    "ggcnn2": _Entry(GGCNN2, None, None, 300, _over_150_px),
    "grconvnet": _Entry(GRConvNet, 32, 0.1, 224),
    "fcgnet": _Entry(FCGNet, 32, 0.0, 224),
    "seresunet": _Entry(SEResUNet, 32, 0.0, 224),
}


def register_model(name: str, cls: Callable[..., nn.Module], channel_size: int | None = None,
                   dropout: float | None = None, paper_input: int = 224,
                   published_width_scale: Callable[[int], float] = _over_half_the_input) -> None:
    """Add a detector: every command, experiment grid and checkpoint reader finds it by name.
    `cls(in_channels=..., [channel_size=..., dropout=...])` answers B x 4 x S x S (GraspNet)."""
    if not name.isidentifier() or name != name.lower():
        raise ConfigError(f"a model name is a lower-case identifier, got {name!r}")
    if name in MODELS:
        raise ConfigError(f"model {name!r} is registered already")
    MODELS[name] = _Entry(cls, channel_size, dropout, paper_input, published_width_scale)


ALIASES = {"grconvnet3": "grconvnet", "gr-convnet": "grconvnet", "fcg-net": "fcgnet", "se-resunet": "seresunet",
           "gg-cnn": "ggcnn", "gg-cnn2": "ggcnn2"}


def canonical(arch: str) -> str:
    a = ALIASES.get(arch.lower(), arch.lower())
    if a not in MODELS:
        raise ConfigError(f"unknown model {arch!r}; known: {sorted(MODELS)}")
    return a


def build_model(spec: ModelSpec | str, modality: str | None = None, **kw) -> nn.Module:
    if isinstance(spec, str):
        spec = ModelSpec(arch=spec, modality=modality or "rgbd", **kw)
    e = MODELS[canonical(spec.arch)]
    args = {"in_channels": modality_channels(spec.modality)}
    if e.channel_size is not None:
        args["channel_size"] = spec.channel_size or e.channel_size
        args["dropout"] = e.dropout if spec.dropout is None else spec.dropout
    elif spec.channel_size is not None:
        raise ConfigError(f"{spec.arch} has fixed filter sizes; channel_size does not apply")
    model = e.cls(**args)
    model.spec = ModelSpec(canonical(spec.arch), spec.modality, args.get("channel_size"), args.get("dropout"))
    return model


def count_parameters(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
