"""Every numeric convention of semba in one place (SPEC section 2).

Modules take one of these objects (or use the module-level defaults) instead of
hiding numbers in code, so a user can see and change each one.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

# Training losses over the four output maps (semba.models.base.grasp_loss says what each does).
LOSS_MODES = ("published", "focused", "balanced", "labelled")


class ConfigError(ValueError):
    """An option has a value semba cannot use; the message names the option."""


def _check_positive(obj: Any, *names: str) -> None:
    for n in names:
        v = getattr(obj, n)
        if not (isinstance(v, (int, float)) and v > 0 and math.isfinite(v)):
            raise ConfigError(f"{type(obj).__name__}.{n} must be a positive number, got {v!r}")


@dataclass(frozen=True)
class MapConfig:
    """How grasp rectangles become training target maps."""

    # Each rectangle is drawn shortened to this fraction of its opening along the
    # closing axis (the centre-third convention of GG-CNN and GR-ConvNet).
    shorten: float = 1.0 / 3.0
    # Width targets are width_px / width_scale_px, clipped to [0, 1]. The published
    # GR-ConvNet code uses 150 px for predictions; semba uses the same constant on
    # both sides (targets and predictions), so widths come back in pixels unchanged.
    width_scale_px: float = 150.0
    # Outside every rectangle the published code's angle targets are cos 2a = 1, sin 2a = 0
    # (angle 0). That pulls predicted angles near objects towards 0 until training has gone
    # on for long; with masked_angles the targets there are 0 and 0 (no angle), which
    # decodes identically inside rectangles and trains several times faster.
    masked_angles: bool = True

    def __post_init__(self) -> None:
        _check_positive(self, "shorten", "width_scale_px")


@dataclass(frozen=True)
class PostProcessConfig:
    """How network output maps become ranked grasps."""

    quality_sigma: float = 2.0
    width_sigma: float = 1.0
    angle_sigma: float = 0.0  # the published code does not smooth the angle
    min_distance: int = 20  # px between returned peaks (local-maximum search)
    threshold: float = 0.2  # minimum filtered quality of a peak
    num_grasps: int = 1
    # Predicted jaw size = height_ratio * predicted opening (published convention).
    height_ratio: float = 0.5
    width_scale_px: float = MapConfig.width_scale_px
    # When no pixel passes `threshold`, return the global maximum instead of nothing: a
    # robot executes its best grasp whatever its score. The published pipeline returns
    # nothing (a miss); set False for parity with it.
    fallback_to_max: bool = True

    def __post_init__(self) -> None:
        _check_positive(self, "width_scale_px", "height_ratio")
        if self.num_grasps < 1:
            raise ConfigError(f"PostProcessConfig.num_grasps must be >= 1, got {self.num_grasps}")
        if self.min_distance < 1:
            raise ConfigError(f"PostProcessConfig.min_distance must be >= 1, got {self.min_distance}")


@dataclass(frozen=True)
class MetricConfig:
    """The rectangle metric."""

    iou_threshold: float = 0.25
    angle_threshold_deg: float = 30.0
    iou_method: str = "polygon"  # "polygon" (exact) or "raster" (parity with published numbers)
    top_k: int = 1

    def __post_init__(self) -> None:
        if self.iou_method not in ("polygon", "raster"):
            raise ConfigError(f"MetricConfig.iou_method must be 'polygon' or 'raster', got {self.iou_method!r}")
        if self.top_k < 1:
            raise ConfigError(f"MetricConfig.top_k must be >= 1, got {self.top_k}")


@dataclass(frozen=True)
class InputConfig:
    """How a sample becomes a network input (SPEC 2 and 3)."""

    input_size: int = 224  # network input side in pixels
    # Side of the square taken from the source image before resizing to input_size;
    # None means input_size (the published pipelines crop at native resolution).
    crop_size: int | None = None
    crop: str = "center"  # "center" (honest) or "label" (centred on the ground truth, for parity)
    zoom_range: tuple[float, float] = (0.5, 1.0)  # training augmentation
    rotations: bool = True  # training augmentation by multiples of 90 degrees

    def __post_init__(self) -> None:
        _check_positive(self, "input_size")
        if self.crop_size is not None:
            _check_positive(self, "crop_size")
        if self.crop not in ("center", "label"):
            raise ConfigError(f"InputConfig.crop must be 'center' or 'label', got {self.crop!r}")
        lo, hi = self.zoom_range
        if not (0 < lo <= hi <= 1):
            raise ConfigError(f"InputConfig.zoom_range must satisfy 0 < lo <= hi <= 1, got {self.zoom_range}")

    @property
    def source_crop(self) -> int:
        return self.crop_size or self.input_size


MODALITIES = {"rgbd": 4, "rgb": 3, "d": 1}


def modality_channels(modality: str) -> int:
    try:
        return MODALITIES[modality]
    except KeyError:
        raise ConfigError(f"modality must be one of {sorted(MODALITIES)}, got {modality!r}") from None


@dataclass(frozen=True)
class CameraConfig:
    """A D435-like colour/depth stream (synthetic scenes and the simulated bench)."""

    width: int = 640
    height: int = 480
    fx: float = 615.0
    fy: float = 615.0
    cx: float | None = None  # None: image centre
    cy: float | None = None

    @property
    def principal(self) -> tuple[float, float]:
        cx = (self.width - 1) / 2 if self.cx is None else self.cx
        cy = (self.height - 1) / 2 if self.cy is None else self.cy
        return cx, cy


@dataclass(frozen=True)
class GripperConfig:
    """A parallel-jaw gripper with the UFactory xArm gripper's stroke."""

    stroke_m: float = 0.086
    jaw_m: float = 0.02  # finger pad size across the closing axis
    finger_clearance_m: float = 0.008  # room needed beside the object for each finger


def config_to_dict(cfg: Any) -> dict[str, Any]:
    return asdict(cfg)


def config_from_dict(cls: type, data: dict[str, Any] | None):
    """Build a config dataclass from a dict, naming any unknown key."""
    data = dict(data or {})
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"unknown option(s) for {cls.__name__}: {', '.join(unknown)}; known: {sorted(known)}")
    for f in fields(cls):
        if f.name in data and isinstance(data[f.name], list):
            data[f.name] = tuple(data[f.name])
    return cls(**data)


__all__ = [
    "CameraConfig",
    "ConfigError",
    "GripperConfig",
    "InputConfig",
    "MapConfig",
    "MetricConfig",
    "MODALITIES",
    "PostProcessConfig",
    "config_from_dict",
    "config_to_dict",
    "modality_channels",
]
