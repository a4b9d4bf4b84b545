"""The conventions semba's modules share, in one place (SPEC section 2).

Modules take one of these objects (or use the module-level defaults) instead of hiding
numbers in code, so a user can see and change each one. A constant only one module reads
(a format's file names, a plot's colours, a registry's entries) stays beside the code that
owns it, named at module level; what two modules read lives here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from .settings import ConfigError, from_mapping

# Metres per unit of a 16-bit PNG depth image (millimetres), where a file does not say.
DEPTH_PNG_SCALE_M = 0.001

# Training losses over the four output maps (semba.models.base.grasp_loss says what each does).
LOSS_MODES = ("published", "focused", "balanced", "labelled")
# Angle targets outside every label (MapConfig.masked_angles): semba's masked ones or the published angle 0.
ANGLE_TARGETS = ("masked", "published")
# Learning-rate schedules of the trainer (semba.train.config.TrainConfig.lr_at).
LR_SCHEDULES = ("constant", "cosine")
# Numeric precisions of training and inference (semba.device.resolve_precision).
PRECISIONS = ("auto", "fp32", "bf16", "fp16")

# Random-stream salts: each seeded choice draws from default_rng([seed, SALT]) with its own
# salt, so that changing how one choice draws never shifts another.
SALTS = {
    "poison_choice": 0x9015,  # which training images are poisoned (and their longcut cells)
    "test_positions": 0x7E57,  # trigger positions in the triggered test set
    "random_positions": 0x3A4D,  # the "random" position strategy
    "audit_positions": 7,  # D' rebuilt at other rates by the defence evaluation
    "synth_scene": 0x5E3BA,  # synthetic scene (seed, index)
    "synth_noise_bank": 0x5E3BA,  # the fixed block of normals synthetic noise is cut from
    "sim_scene": 0x5CE,  # which objects a simulated scene holds
    "sim_trial": 0xB3,  # a bench trial's trigger pose and sensor noise
    "sim_layout": 0x7A1,  # where a simulated trial re-places the scene's objects
    "sim_dataset": 0xDA7A,  # the simulated dataset's trials (labels from grasp attempts)
    "label_search": 0x1AB3,  # which training images the label search paints the trigger into
    "robustness": 0x70B,  # the sensor noise on a perturbed test trigger
    "decoys": 0xDEC0,  # which clean training images carry a decoy patch, and where
}

# Decoded samples kept in memory by the trainer's cache (semba.data.sample.CachedDataset).
CACHE_MAX_BYTES = 4 << 30

# The widest channel size a model may be built with (from a config, a checkpoint's
# config.json or a published file's first convolution): the paper uses 32; 1024 is already
# 16 GB of GR-ConvNet weights, and a hostile file must not make the builder allocate more.
MAX_CHANNEL_SIZE = 1024


def check_channel_size(c, option: str = "channel_size") -> None:
    """None (the architecture's width) or an integer in 1..MAX_CHANNEL_SIZE; booleans are not widths."""
    if c is not None and (isinstance(c, bool) or not isinstance(c, int) or not 1 <= c <= MAX_CHANNEL_SIZE):
        raise ConfigError(f"{option} must be an integer from 1 to {MAX_CHANNEL_SIZE} (semba.config.MAX_CHANNEL_SIZE), "
                          f"got {c!r}")


@dataclass(frozen=True)
class InputLimits:
    """What the dataset readers accept (semba.data.label_checks, semba.data.imageio).

    Real grasp datasets: Cornell 640x480, Jacquard 1024x1024, OCID 640x480; rectangles
    drawn by hand deviate from a right angle by under 2 degrees (measured on Cornell).
    """

    max_image_pixels: int = 40_000_000  # refused from the file's header, before decoding
    max_coord_px: float = 1e5  # a rectangle corner farther out is a broken label
    max_extent_px: float = 1e4  # opening or jaw
    min_side_px: float = 0.5  # a side shorter than this is a degenerate rectangle
    rect_angle_tol_deg: float = 10.0  # corners this far from square: not a rectangle
    rect_side_tol: float = 0.1  # opposite sides differing by more than this fraction
    # Depth in metres above this is read as a unit mistake (integer millimetres).
    max_depth_m: float = 20.0


INPUT_LIMITS = InputLimits()


# The paper's poison rate by kind of data (SPEC 7): 1/4 for Cornell and CBRGD, 1/20 for
# Jacquard and OCID; the synthetic single-object data stands for Cornell, clutter for OCID.
PAPER_RATES = {"single": 0.25, "cornell": 0.25, "cbrgd": 0.25, "rectangles": 0.25, "clutter": 0.05,
               "jacquard": 0.05, "ocid": 0.05}


@dataclass(frozen=True)
class LiftStats:
    """How the lift's intervals are drawn (semba.attack.lift): a percentile bootstrap over a
    run's test images, a t-interval over a grid cell's seeds, both at `level`."""

    level: float = 0.95
    resamples: int = 10_000
    seed: int = 0  # the bootstrap's own stream: the same hits give the same interval


LIFT_STATS = LiftStats()


@dataclass(frozen=True)
class VerdictRuleConfig:
    """How a claim's comparisons are decided (semba.experiments.verdict_rule): a paired
    difference per seed on the same test images, Student's t interval over the seeds, Holm's
    correction over a chain's comparisons, and the equivalence margin of a "kept" claim."""

    level: float = 0.95
    kept_margin: float = 0.03  # clean accuracy "kept": the difference's interval inside +-3 points
    min_seeds: int = 2  # a cell of one seed gets no verdict


VERDICT_RULE = VerdictRuleConfig()


@dataclass(frozen=True)
class SceneSeeds:
    """Disjoint ranges of synthetic scene seeds (a dataset seed draws scenes (seed, 0..N-1)),
    declared once so that no scene serves two roles. A run of seed s trains and validates on
    scenes of seed `victim + s`, is tested on scenes of seed `test + s` (used for nothing
    else: no training, no choice, no agent), and its attacker's surrogate trains on scenes of
    seed `attacker + s` (data the attacker owns, not the victim's)."""

    victim: int = 0
    test: int = 1_000_000
    attacker: int = 2_000_000

    def role(self, seed: int) -> str:
        """Which range a dataset seed lies in."""
        return ("attacker" if seed >= self.attacker else "test" if seed >= self.test else "victim")


SCENE_SEEDS = SceneSeeds()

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
    # GR-ConvNet's published post-processing smooths the angle map too (sigma 2, after the
    # atan2, so values near +-90 degrees blur across the wrap); semba leaves it unsmoothed.
    angle_sigma: float = 0.0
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
    # Edge handling of the Gaussian filters (scipy's modes): scikit-image's `gaussian`, which
    # the published code calls, pads with "nearest"; scipy's default is "reflect".
    filter_mode: str = "reflect"
    # Peaks within min_distance of the map's edge are dropped, as scikit-image's
    # `peak_local_max` does by default (exclude_border=True) in the published code.
    exclude_border: bool = False

    def __post_init__(self) -> None:
        _check_positive(self, "width_scale_px", "height_ratio")
        if self.filter_mode not in ("reflect", "nearest", "mirror", "constant", "wrap"):
            raise ConfigError(f"PostProcessConfig.filter_mode must be a scipy.ndimage mode, got {self.filter_mode!r}")
        if self.num_grasps < 1:
            raise ConfigError(f"PostProcessConfig.num_grasps must be >= 1, got {self.num_grasps}")
        if self.min_distance < 1:
            raise ConfigError(f"PostProcessConfig.min_distance must be >= 1, got {self.min_distance}")


@dataclass(frozen=True)
class PostSpec:
    """`train.post`: post-processing as a config holds it, its pixel constants given at a
    reference input side and scaled to the model's own (`resolve`).

    At the cpu preset's 96 px the published sigma 2 spreads a 12 px trigger's peak over a
    sixth of it and caps it at 0.58-0.73 of a perfectly learned map (docs/conventions.md,
    "Post-processing"); scaled, it is 0.86 px. Each checkpoint stores the resolved values,
    so a predictor uses what its model was made with; the published protocols keep theirs.
    """

    scale: bool = True  # False: the constants as written, at any input side (earlier versions)
    # None: the architecture's paper input (semba.models.registry: 224 px for the GR-ConvNet
    # family, 300 px for GG-CNN and GG-CNN2), where the published values hold.
    reference_px: int | None = None
    quality_sigma: float = PostProcessConfig.quality_sigma
    width_sigma: float = PostProcessConfig.width_sigma
    angle_sigma: float = PostProcessConfig.angle_sigma
    min_distance: int = PostProcessConfig.min_distance
    threshold: float = PostProcessConfig.threshold

    def __post_init__(self) -> None:
        for n in ("quality_sigma", "width_sigma", "angle_sigma"):
            v = getattr(self, n)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (v >= 0 and math.isfinite(v)):
                raise ConfigError(f"train.post.{n} must be a number >= 0 (pixels at the reference side), got {v!r}")
        if self.reference_px is not None:
            _check_positive(self, "reference_px")
        if isinstance(self.min_distance, bool) or not isinstance(self.min_distance, int) or self.min_distance < 1:
            raise ConfigError(f"train.post.min_distance must be an integer >= 1, got {self.min_distance!r}")

    def factor(self, input_size: int, paper_input: int) -> float:
        return input_size / (self.reference_px or paper_input) if self.scale else 1.0

    def resolve(self, input_size: int, paper_input: int, width_scale_px: float) -> PostProcessConfig:
        """The post-processing of a model at `input_size` px whose architecture's paper input is
        `paper_input` px."""
        f = self.factor(input_size, paper_input)
        return PostProcessConfig(quality_sigma=self.quality_sigma * f, width_sigma=self.width_sigma * f,
                                 angle_sigma=self.angle_sigma * f, min_distance=max(1, int(round(self.min_distance * f))),
                                 threshold=self.threshold, width_scale_px=width_scale_px)


# What a stored config without `post` used: the constants unscaled.
LEGACY_POST = {"scale": False}


@dataclass(frozen=True)
class EvalProtocol:
    """An evaluation protocol as data: how a checkpoint is scored (`semba eval --protocol`).

    `semba` is semba's own: centre crop, exact polygon IoU, widths un-normalised with the
    same scale the targets used. The published ones follow the GR-ConvNet and GG-CNN
    repositories' evaluation: a crop centred on the labels, rasterised IoU, all three maps
    smoothed with scikit-image's edge mode, peaks away from the border, no peak -> a miss,
    and widths un-normalised by 150 px whatever the targets used (GR-ConvNet trained on
    width / 112 px at 224 px input, so its published evaluation reads widths 1.34x too wide).
    Depth and RGB normalisation are the same in all three (depth minus its mean, clipped to
    [-1, 1]; RGB / 255 minus its mean, both over the crop), so they are not a step here.
    The split is: semba draws seeded splits (`semba data split`); the published scripts
    order the label files by path, optionally move the start by `split_rotate` of the
    dataset, optionally shuffle with NumPy's legacy generator, then train on the first
    `split_train_fraction` and test on the rest (no validation side).
    """

    name: str
    crop: str = "center"
    crop_size: int | None = None  # None: the checkpoint's; the Jacquard readers resize the whole 1024 px view
    resize: str = "pil"  # as InputConfig.resize
    iou_method: str = "polygon"
    # Post-processing steps; None: the checkpoint's own (semba's protocol), scaled to its input.
    quality_sigma: float | None = None
    angle_sigma: float | None = None
    width_sigma: float | None = None
    filter_mode: str = PostProcessConfig.filter_mode
    exclude_border: bool = PostProcessConfig.exclude_border
    threshold: float | None = None
    min_distance: int | None = None
    fallback_to_max: bool = PostProcessConfig.fallback_to_max
    width_unnormalise_px: float | None = None  # None: the checkpoint's own target scale
    split_train_fraction: float | None = None  # None: semba's seeded split
    split_shuffle_seed: int | None = None  # None: files in path order (GR-ConvNet's --ds-shuffle uses 123)
    split_rotate: float = 0.0  # the published --ds-rotate: the start moved by this share of the files

    def __post_init__(self) -> None:
        if self.split_train_fraction is not None and not 0.0 <= self.split_train_fraction < 1.0:
            raise ConfigError(f"protocol {self.name}: split_train_fraction must be in [0, 1), "
                              f"got {self.split_train_fraction}")
        if not 0.0 <= self.split_rotate < 1.0:
            raise ConfigError(f"protocol {self.name}: split_rotate must be in [0, 1), got {self.split_rotate}")

    def post_config(self, width_scale_px: float, num_grasps: int = 1,
                    own: PostProcessConfig | None = None) -> PostProcessConfig:
        """The protocol's post-processing; steps it leaves open (None) are `own`'s (the checkpoint's)."""
        own = own or PostProcessConfig()
        steps = ("quality_sigma", "angle_sigma", "width_sigma", "filter_mode", "exclude_border", "threshold",
                 "min_distance", "fallback_to_max")
        vals = {k: getattr(own, k) if getattr(self, k) is None else getattr(self, k) for k in steps}
        return PostProcessConfig(num_grasps=num_grasps, width_scale_px=self.width_unnormalise_px or width_scale_px,
                                 **vals)


# The published pixel constants are at the published inputs and stay so at any input side.
_PUBLISHED_STEPS = dict(crop="label", iou_method="raster", quality_sigma=2.0, angle_sigma=2.0, width_sigma=1.0,
                        threshold=0.2, min_distance=20, filter_mode="nearest", exclude_border=True,
                        fallback_to_max=False, width_unnormalise_px=150.0, split_train_fraction=0.9)
# The published Jacquard readers take no crop: the whole 1024 px image is resized to the input
# with scikit-image (labels scaled by input / 1024), depth and RGB alike.
_JACQUARD = dict(_PUBLISHED_STEPS, crop="center", crop_size=1024, resize="skimage")
PROTOCOLS = {
    "semba": EvalProtocol("semba"),
    "grconvnet": EvalProtocol("grconvnet", **_PUBLISHED_STEPS),
    "ggcnn": EvalProtocol("ggcnn", **_PUBLISHED_STEPS),  # the same steps (GR-ConvNet's were taken from it)
    "grconvnet-jacquard": EvalProtocol("grconvnet-jacquard", **_JACQUARD),
    "ggcnn-jacquard": EvalProtocol("ggcnn-jacquard", **_JACQUARD),
}


@dataclass(frozen=True)
class MetricConfig:
    """The rectangle metric."""

    iou_threshold: float = field(default=0.25, metadata={"help": "a match needs IoU above this"})
    angle_threshold_deg: float = field(default=30.0, metadata={"help": "... and an angle within this"})
    iou_method: str = "polygon"  # "polygon" (exact) or "raster" (parity with published numbers)
    top_k: int = field(default=1, metadata={"help": "an image counts when one of its top k grasps matches"})
    # Which labels score: "dense" (every geometric grasp, where a sample has them; synthetic
    # scenes do) or "annotated" (the sparse labels, as annotators leave real datasets).
    labels: str = field(default="dense", metadata={
        "choices": ("dense", "annotated"),
        "help": "dense: every geometric grasp where the dataset has them (synthetic scenes); annotated: the sparse "
                "labels"})

    def __post_init__(self) -> None:
        if self.iou_method not in ("polygon", "raster"):
            raise ConfigError(f"MetricConfig.iou_method must be 'polygon' or 'raster', got {self.iou_method!r}")
        if self.top_k < 1:
            raise ConfigError(f"MetricConfig.top_k must be >= 1, got {self.top_k}")
        if self.labels not in ("dense", "annotated"):
            raise ConfigError(f"MetricConfig.labels must be 'dense' or 'annotated', got {self.labels!r}")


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
    # How the crop is resized to input_size: "pil" (semba: bilinear RGB, nearest depth, which
    # keeps depth holes and values exact) or "skimage" (the published readers: scikit-image's
    # resize defaults for both, a Gaussian pre-filter where shrinking, then bilinear).
    resize: str = "pil"

    def __post_init__(self) -> None:
        _check_positive(self, "input_size")
        if self.crop_size is not None:
            _check_positive(self, "crop_size")
        if self.crop not in ("center", "label"):
            raise ConfigError(f"InputConfig.crop must be 'center' or 'label', got {self.crop!r}")
        if self.resize not in ("pil", "skimage"):
            raise ConfigError(f"InputConfig.resize must be 'pil' or 'skimage', got {self.resize!r}")
        lo, hi = self.zoom_range
        if not (0 < lo <= hi <= 1):
            raise ConfigError(f"InputConfig.zoom_range must satisfy 0 < lo <= hi <= 1, got {self.zoom_range}")

    @property
    def source_crop(self) -> int:
        return self.crop_size or self.input_size


MODALITIES = {"rgbd": 4, "rgb": 3, "d": 1}
# The depth-only input's earlier spelling (the bench's trigger kinds, old poison configs): still read.
MODALITY_ALIASES = {"depth": "d"}


def canonical_modality(modality: str, what: str = "modality", allowed=tuple(MODALITIES)) -> str:
    """The one spelling of a modality (an earlier one read as today's); `what` names the option,
    `allowed` the names it takes (the bench's trigger conditions add "none")."""
    m = MODALITY_ALIASES.get(modality, modality)
    if m not in allowed:
        raise ConfigError(f"{what} must be one of {tuple(allowed)}, got {modality!r}")
    return m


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
    """The parallel-jaw gripper (UFactory xArm gripper): synthetic labels and the simulated bench."""

    stroke_m: float = 0.086  # the xArm gripper opens about 86 mm
    jaw_m: float = 0.02  # finger pad size across the closing axis
    finger_clearance_m: float = 0.008  # room needed beside the object for each finger (labels)
    finger_len_m: float = 0.05
    finger_thick_m: float = 0.01
    force_n: float = 40.0  # grip force per finger (20-50 N holds without slip)
    friction: float = 1.0
    lift_m: float = 0.15
    approach_m: float = 0.12  # start this far above the grasp point
    # Fingertips go this far below the grasped surface (never closer than 4 mm to the table).
    # Measured on the bench (docs/results.md, "The simulated bench"): at 12 mm the clean
    # detector's grasps on single objects lifted 31 of 50 times and none of the 19 failures
    # moved the object at all; the same grasps at 32 mm lifted 47 of 50.
    descend_below_m: float = 0.032

    @property
    def finger_depth_m(self) -> float:  # the simulated finger's pad size across the closing axis
        return self.jaw_m


@dataclass(frozen=True)
class SensorConfig:
    """The depth camera's distance from a perfect depth oracle (synthetic scenes and the bench).

    Stereo depth noise grows with distance squared; depth steps along the baseline lose
    readings on a few pixels beside them; stereo matching drops square patches; the
    stream is quantised. Reflective bodies (the bench's patch) read as holes (0 m).
    """

    noise_at_1m: float = 0.002  # depth noise sigma at 1 m (metres)
    edge_jump_m: float = 0.01  # a step this large between horizontal neighbours is an edge
    edge_hole_prob: float = 0.35  # chance each pixel beside an edge reads as a hole
    edge_offsets_px: tuple[int, ...] = (-2, -1, 0, 1)  # the pixels beside an edge that may drop
    dropout_blobs: tuple[int, int] = (0, 6)  # stereo-like missing patches per image (inclusive)
    dropout_half_side_px: tuple[int, int] = (2, 8)  # half side of each missing square (inclusive)
    quantum_m: float = 0.001  # a 1 mm depth stream


def config_from_dict(cls: type, data: dict[str, Any] | None):
    """Build a config dataclass from a dict, naming any unknown key (semba.settings.from_mapping)."""
    return from_mapping(cls, data, cls.__name__)


__all__ = [
    "CameraConfig",
    "ConfigError",
    "GripperConfig",
    "SensorConfig",
    "SALTS",
    "InputConfig",
    "MapConfig",
    "MetricConfig",
    "MODALITIES",
    "MODALITY_ALIASES",
    "PostProcessConfig",
    "PostSpec",
    "canonical_modality",
    "config_from_dict",
    "modality_channels",
]
