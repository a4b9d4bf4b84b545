"""Reading and writing the image files of the native layouts, with errors that name the file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import tifffile
from PIL import Image, UnidentifiedImageError

from ..config import DEPTH_PNG_SCALE_M, INPUT_LIMITS
from .sample import DatasetError

# PIL's own bomb guard warns at 89 M pixels and raises its own error type at twice that;
# semba checks every header against INPUT_LIMITS itself, before decoding.
_PIL_ERRORS = (UnidentifiedImageError, OSError, SyntaxError, ValueError)


def _check_pixels(path: Path, shape) -> None:
    n = int(np.prod([int(v) for v in shape[:2]]))
    if n > INPUT_LIMITS.max_image_pixels:
        raise DatasetError(f"{path}: image of {'x'.join(str(v) for v in shape[:2])} pixels is larger than "
                           f"{INPUT_LIMITS.max_image_pixels} (InputLimits.max_image_pixels); not decoded")


def _open_image(path: Path, what: str, mode: str | None):
    if not path.is_file():
        raise DatasetError(f"{path}: {what} not found")
    try:
        with Image.open(path) as im:
            _check_pixels(path, im.size[::-1])
            if mode and im.mode != mode:
                im = im.convert(mode)
            return np.asarray(im).copy()
    except DatasetError:
        raise
    except Image.DecompressionBombError:  # PIL checks the header in open(), before semba can
        raise DatasetError(f"{path}: image is larger than {INPUT_LIMITS.max_image_pixels} pixels "
                           "(InputLimits.max_image_pixels); not decoded") from None
    except _PIL_ERRORS as e:
        raise DatasetError(f"{path}: cannot read image ({type(e).__name__}: {e})") from None


def read_rgb(path: str | Path) -> np.ndarray:
    return _open_image(Path(path), "RGB image", "RGB").astype(np.uint8, copy=False)


def read_gray(path: str | Path) -> np.ndarray:
    return _open_image(Path(path), "image", None)


def _check_depth_dtype(a: np.ndarray, path: Path, metres: bool) -> None:
    if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)) \
            or np.issubdtype(a.dtype, np.bool_):
        raise DatasetError(f"{path}: depth holds {a.dtype} values, not real numbers")
    if metres and np.issubdtype(a.dtype, np.integer):
        top = int(a.max()) if a.size else 0
        hint = " (it looks like integer millimetres: store float32 metres)" if top > INPUT_LIMITS.max_depth_m else ""
        raise DatasetError(f"{path}: depth is {a.dtype} with values up to {top}, but this format stores float "
                           f"metres{hint}")


def read_tiff(path: str | Path, metres: bool = True) -> np.ndarray:
    """A single-channel depth TIFF; its size is checked from the header before decoding, and
    integer values are refused where the format stores float metres."""
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: depth image not found")
    try:
        with tifffile.TiffFile(path) as tf:
            if not tf.pages:
                raise DatasetError(f"{path}: TIFF without an image")
            _check_pixels(path, tf.pages[0].shape)
            a = tf.pages[0].asarray()
    except DatasetError:
        raise
    except Exception as e:  # tifffile raises several types for corrupt or truncated files
        raise DatasetError(f"{path}: cannot read TIFF ({type(e).__name__}: {e})") from None
    if a.ndim == 3 and a.shape[-1] == 1:
        a = a[..., 0]
    if a.ndim != 2:
        raise DatasetError(f"{path}: depth must be a single-channel image, got shape {a.shape}")
    _check_depth_dtype(a, path, metres)
    return a


def read_npy_depth(path: str | Path) -> np.ndarray:
    """A depth .npy in metres: header checked first (size, real numeric type), no pickles."""
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: depth file not found")
    try:
        a = np.load(path, mmap_mode="r", allow_pickle=False)
        if not isinstance(a, np.ndarray):
            raise DatasetError(f"{path}: not a single array")
        if a.ndim != 2:
            raise DatasetError(f"{path}: depth must be a 2-D array, got shape {a.shape}")
        _check_pixels(path, a.shape)
        _check_depth_dtype(a, path, metres=False)
        return np.array(a)
    except DatasetError:
        raise
    except (ValueError, OSError, EOFError) as e:
        raise DatasetError(f"{path}: cannot read .npy ({type(e).__name__}: {e})") from None


def clean_depth(depth: np.ndarray, path: str | Path, meta: dict) -> np.ndarray:
    """Float32 metres with 0 for 'no reading'.

    NaN, infinite and negative values are how sensors and converters mark missing
    readings; they become holes (0), and the count is kept in meta['invalid_depth_px']
    so it is never silent. A depth with no valid reading at all is an error.
    """
    d = np.asarray(depth, dtype=np.float32)
    bad = ~np.isfinite(d) | (d < 0)
    n = int(bad.sum())
    if n:
        if n == d.size:
            raise DatasetError(f"{path}: depth has no valid reading (all NaN, infinite or negative)")
        d = np.where(bad, np.float32(0), d)
        meta["invalid_depth_px"] = n
    if not d.any():
        raise DatasetError(f"{path}: depth has no valid reading (all zero)")
    return d


def check_same_size(rgb: np.ndarray, depth: np.ndarray, depth_path: str | Path) -> None:
    if depth.shape != rgb.shape[:2]:
        raise DatasetError(
            f"{depth_path}: depth is {depth.shape[1]}x{depth.shape[0]} but its RGB image is "
            f"{rgb.shape[1]}x{rgb.shape[0]}"
        )


def write_png(path: Path, array: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    # Fixed compression settings so the same array always gives the same bytes.
    Image.fromarray(array).save(path, format="PNG", compress_level=1)


def write_tiff(path: Path, depth: np.ndarray, compression: str | None = None) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tifffile.imwrite(path, np.asarray(depth, dtype=np.float32), compression=compression, metadata=None)


def read_rgbd(rgb_path: str | Path, depth_path: str | Path, depth_scale: float = DEPTH_PNG_SCALE_M):
    """One RGB-D frame as a Sample without labels: depth from a TIFF (metres), .npy (metres)
    or a 16-bit PNG (times depth_scale, e.g. millimetres)."""
    from .sample import Sample

    rgb = read_rgb(rgb_path)
    d = str(depth_path).lower()
    if d.endswith((".tif", ".tiff")):
        raw = read_tiff(depth_path)
    elif d.endswith(".npy"):
        raw = read_npy_depth(depth_path)
    else:
        raw = read_gray(depth_path).astype(np.float32) * depth_scale
    meta: dict = {}
    depth = clean_depth(raw, depth_path, meta)
    check_same_size(rgb, depth, depth_path)
    return Sample(id=Path(rgb_path).stem, rgb=rgb, depth=depth, grasps=[], meta=meta)
