"""The training configuration: one dataclass, the source of `semba train`'s options too.

Kept apart from the trainer so that reading, merging and showing configs never
imports torch.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

from ..config import (
    ANGLE_TARGETS,
    LEGACY_POST,
    LOSS_MODES,
    LR_SCHEDULES,
    MODALITIES,
    PRECISIONS,
    ConfigError,
    InputConfig,
    MapConfig,
    PostProcessConfig,
    PostSpec,
    check_channel_size,
    modality_channels,
)
from ..data.sample import FORMAT_HELP, LABEL_SETS

# Fields that do not change the result; a resumed run may differ in these.
RUNTIME_FIELDS = {"workers", "device", "progress", "keep_epochs", "cache", "tensorboard"}
# Fields added since runs were first stored, and the values that keep a stored run without
# them what it was (semba.train.trainer's settings guard, semba.attack.config.stored_config).
LEGACY_TRAIN = {"post": LEGACY_POST}


def _opt(default, help: str = "", **meta):
    return field(default=default, metadata={"help": help, **meta})


@dataclass(frozen=True)
class TrainConfig:
    dataset: str | None = _opt(None, "dataset folder, in its native layout")
    format: str | None = _opt(None, FORMAT_HELP)
    model: str = _opt("grconvnet", "detector: a name in the model registry (semba.models.MODELS)")
    modality: str = _opt("rgbd", "network input", choices=tuple(MODALITIES))
    channel_size: int | None = _opt(None, "channel width of the GR-ConvNet family (default: the architecture's)")
    dropout: float | None = None
    epochs: int = _opt(50)
    batch_size: int = _opt(8)
    input_size: int = _opt(224, "network input side in pixels")
    crop_size: int | None = _opt(None, "source pixels cropped before resizing (default: input size)")
    lr: float = _opt(1e-3)
    # constant (the published recipe) or cosine: the rate decays to lr_min_ratio * lr by the
    # last epoch, so the final weights are a settled model rather than one noisy step.
    lr_schedule: str = _opt("constant", choices=LR_SCHEDULES)
    lr_min_ratio: float = 0.05
    seed: int = _opt(0)
    test_fraction: float = 0.1
    split: str = _opt("image", "image-wise or object-wise split", choices=("image", "object"))
    # A split file (`semba data split`) names the exact images instead; split and the fractions
    # are then ignored.
    split_file: str | None = _opt(None, "train / validation / test ids from `semba data split` (overrides --split)")
    fold: int = _opt(0, "which fold of --split-file")
    width_scale_px: float = _opt(MapConfig.width_scale_px, "width target normaliser in pixels", flag="--width-scale")
    # Angle targets outside every label: masked (0, 0: no angle; trains faster from scratch) or
    # published (cos 2a = 1, sin 2a = 0, what the released models were trained on).
    angle_targets: str = _opt("masked", "angle targets outside labels: masked (0, 0) or published (angle 0)",
                              choices=ANGLE_TARGETS)
    # Smallest training zoom (crop side fraction); 1.0 trains at the test scale only.
    zoom_min: float = _opt(0.5, "smallest training zoom (crop side fraction); 1.0 trains at the test scale")
    batches_per_epoch: int | None = _opt(None, "cap on batches per epoch (default: the whole training set)")
    val_iou: str = "polygon"
    # auto: fp16 mixed precision on cuda, bf16 on CPUs with bf16 units (AMX / AVX-512 BF16), else fp32.
    precision: str = _opt("auto", "auto: fp16 on cuda, bf16 on CPUs with bf16 units, else fp32", choices=PRECISIONS)
    loss_mode: str = _opt("published", "published: the per-model published loss; focused: angle and width over "
                          "labelled pixels; balanced: quality also balanced; labelled: focused with the quality "
                          "term on the angle terms' scale", choices=LOSS_MODES, flag="--loss")
    # Labels the targets are drawn from: the annotations, or the dense geometric set where a
    # sample has one (synthetic scenes); poisoned samples always train on their own label.
    train_labels: str = _opt("annotated", "annotated or dense (synthetic scenes)", choices=LABEL_SETS)
    # Share of the images held out for validation (best/, early choices); test_fraction more for test.
    val_fraction: float = 0.1
    cache: bool = True  # keep decoded images in memory after the first epoch
    workers: int = _opt(0, "data loader processes")
    device: str = _opt("auto", "auto, cpu, cuda or cuda:N")
    keep_epochs: bool = True  # keep a checkpoint for every epoch (best/ and last/ are always kept)
    init: str | None = None  # start from this checkpoint's weights (fine-tuning, e.g. a defence's repair)
    # Also write TensorBoard event files (losses, accuracies, quality maps) into RUN/tensorboard.
    tensorboard: bool = _opt(False, "also log losses, accuracies and quality maps for TensorBoard (RUN/tensorboard)")
    # Post-processing (validation, and every checkpoint's config.json): pixel constants at the
    # architecture's paper input, scaled to input_size.
    post: PostSpec = field(default_factory=PostSpec)

    def __post_init__(self) -> None:
        from ..models.registry import canonical

        canonical(self.model)
        modality_channels(self.modality)
        for name in ("epochs", "batch_size", "input_size"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ConfigError(f"--{name.replace('_', '-')} must be a positive integer, got {v!r}")
        cs = self.crop_size
        if cs is not None and (isinstance(cs, bool) or not isinstance(cs, int) or cs < 1):
            raise ConfigError(f"--crop-size (crop_size) must be a positive integer of pixels or null, got {cs!r}")
        check_channel_size(self.channel_size, "--channel-size")
        if not (isinstance(self.lr, (int, float)) and self.lr > 0 and math.isfinite(self.lr)):
            raise ConfigError(f"--lr must be positive, got {self.lr}")
        if self.workers < 0:
            raise ConfigError(f"--workers must be >= 0, got {self.workers}")
        if self.loss_mode not in LOSS_MODES:
            raise ConfigError(f"--loss must be one of {LOSS_MODES}, got {self.loss_mode!r}")
        if not (isinstance(self.zoom_min, (int, float)) and 0 < self.zoom_min <= 1):
            raise ConfigError(f"--zoom-min must be in (0, 1], got {self.zoom_min!r}")
        w = self.width_scale_px
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not (w > 0 and math.isfinite(w)):
            raise ConfigError(f"width_scale_px (--width-scale) must be a positive number of pixels, got {w!r}")
        if self.angle_targets not in ANGLE_TARGETS:
            raise ConfigError(f"--angle-targets must be one of {ANGLE_TARGETS}, got {self.angle_targets!r}")
        if self.lr_schedule not in LR_SCHEDULES:
            raise ConfigError(f"--lr-schedule must be one of {LR_SCHEDULES}, got {self.lr_schedule!r}")
        if self.precision not in PRECISIONS:
            raise ConfigError(f"--precision must be one of {PRECISIONS}, got {self.precision!r}")
        if self.train_labels not in LABEL_SETS:
            raise ConfigError(f"--train-labels must be one of {LABEL_SETS}, got {self.train_labels!r}")
        if not 0 <= self.val_fraction < 1 or self.val_fraction + self.test_fraction >= 1:
            raise ConfigError(f"val_fraction must be in [0, 1) with val_fraction + test_fraction < 1, got "
                              f"{self.val_fraction} and {self.test_fraction}")
        if not 0 <= self.test_fraction < 1:
            raise ConfigError(f"test_fraction must be in [0, 1), got {self.test_fraction}")

    def lr_at(self, epoch: int) -> float:
        """The learning rate of an epoch (1-based); a function of the epoch alone, so resuming is exact."""
        if self.lr_schedule == "constant" or self.epochs == 1:
            return self.lr
        lo = self.lr * self.lr_min_ratio
        return lo + (self.lr - lo) * 0.5 * (1 + math.cos(math.pi * (epoch - 1) / (self.epochs - 1)))

    @property
    def view_cfg(self) -> InputConfig:
        """The un-augmented view (test images, MSSA, trigger positions)."""
        return InputConfig(input_size=self.input_size, crop_size=self.crop_size)

    @property
    def input_cfg(self) -> InputConfig:
        return InputConfig(input_size=self.input_size, crop_size=self.crop_size, zoom_range=(self.zoom_min, 1.0))

    @property
    def map_cfg(self) -> MapConfig:
        return MapConfig(width_scale_px=self.width_scale_px, masked_angles=self.angle_targets == "masked")

    @property
    def post_cfg(self) -> PostProcessConfig:
        """train.post resolved at this input size (what validation and the checkpoints use)."""
        from ..models.registry import MODELS, canonical

        return self.post.resolve(self.input_size, MODELS[canonical(self.model)].paper_input, self.width_scale_px)

    @classmethod
    def of_checkpoint(cls, model, input_cfg: InputConfig, map_cfg: MapConfig, stored: dict | None, **changes):
        """The training config a checkpoint was made with (its stored `train` section), or, for an
        imported checkpoint without one, the one its model and views imply; `changes` on top."""
        from dataclasses import replace

        from ..settings import from_mapping

        if stored and stored.get("train"):
            base = from_mapping(cls, with_legacy({k: v for k, v in stored["train"].items()
                                                  if k not in ("dataset", "format")}), "train")
        else:
            s = model.spec
            base = cls(model=s.arch, modality=s.modality, channel_size=s.channel_size, dropout=s.dropout,
                       input_size=input_cfg.input_size, crop_size=input_cfg.crop_size,
                       width_scale_px=map_cfg.width_scale_px)
        return replace(base, **changes)

    def semantic(self) -> dict[str, Any]:
        return {k: v for k, v in asdict(self).items() if k not in RUNTIME_FIELDS}

    @classmethod
    def from_dict(cls, d: dict) -> TrainConfig:
        from ..settings import from_mapping

        return from_mapping(cls, d, "train")


def with_legacy(train: dict) -> dict:
    """A stored `train` mapping with the fields it lacks at the values that keep its behaviour."""
    from ..settings import to_mapping

    legacy = {"post": to_mapping(PostSpec(**LEGACY_TRAIN["post"]))}
    return {**{k: v for k, v in legacy.items() if k not in train}, **train}


__all__ = ["LEGACY_TRAIN", "RUNTIME_FIELDS", "TrainConfig", "with_legacy"]
