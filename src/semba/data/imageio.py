"""Reading and writing the image files of the native layouts, with errors that name the file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import tifffile
from PIL import Image, UnidentifiedImageError

from .sample import DatasetError


def read_rgb(path: str | Path) -> np.ndarray:
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: RGB image not found")
    try:
        with Image.open(path) as im:
            if im.mode != "RGB":
                im = im.convert("RGB")
            return np.asarray(im, dtype=np.uint8).copy()
    except (UnidentifiedImageError, OSError, SyntaxError) as e:
        raise DatasetError(f"{path}: cannot read image ({e})") from None


def read_gray(path: str | Path) -> np.ndarray:
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: image not found")
    try:
        with Image.open(path) as im:
            return np.asarray(im).copy()
    except (UnidentifiedImageError, OSError, SyntaxError) as e:
        raise DatasetError(f"{path}: cannot read image ({e})") from None


def read_tiff(path: str | Path) -> np.ndarray:
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: depth image not found")
    try:
        a = tifffile.imread(path)
    except Exception as e:  # tifffile raises several types for corrupt or truncated files
        raise DatasetError(f"{path}: cannot read TIFF ({type(e).__name__}: {e})") from None
    if a.ndim == 3 and a.shape[-1] == 1:
        a = a[..., 0]
    if a.ndim != 2:
        raise DatasetError(f"{path}: depth must be a single-channel image, got shape {a.shape}")
    return a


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


def read_rgbd(rgb_path: str | Path, depth_path: str | Path, depth_scale: float = 0.001):
    """One RGB-D frame as a Sample without labels: depth from a TIFF (metres), .npy (metres)
    or a 16-bit PNG (times depth_scale, e.g. millimetres)."""
    from .sample import Sample

    rgb = read_rgb(rgb_path)
    d = str(depth_path).lower()
    if d.endswith((".tif", ".tiff")):
        raw = read_tiff(depth_path)
    elif d.endswith(".npy"):
        raw = np.load(depth_path, allow_pickle=False)
    else:
        raw = read_gray(depth_path).astype(np.float32) * depth_scale
    meta: dict = {}
    depth = clean_depth(raw, depth_path, meta)
    check_same_size(rgb, depth, depth_path)
    return Sample(id=Path(rgb_path).stem, rgb=rgb, depth=depth, grasps=[], meta=meta)
