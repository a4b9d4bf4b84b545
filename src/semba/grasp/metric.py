"""IoU of grasp rectangles and the rectangle metric (SPEC 2)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from shapely.geometry import Polygon

from ..config import MetricConfig
from .geometry import Grasp, angle_difference


def _polygon_iou(a: Grasp, b: Grasp) -> float:
    pa, pb = Polygon(a.to_rect()), Polygon(b.to_rect())
    inter = pa.intersection(pb).area
    union = pa.area + pb.area - inter
    return float(inter / union) if union > 0 else 0.0


def raster_mask(corners: np.ndarray, shape: tuple[int, int] | None = None) -> tuple[np.ndarray, int, int]:
    """Pixels whose integer centre lies inside a convex quadrilateral.

    Returns (mask, x0, y0): the boolean mask of the bounding box whose top-left pixel
    is (x0, y0). Pixel (i, j) has centre (x0 + j, y0 + i), the convention of
    scikit-image's polygon fill used by the published evaluation code.
    """
    p = np.asarray(corners, dtype=np.float64)
    x0 = int(np.ceil(p[:, 0].min() - 1e-9))
    x1 = int(np.floor(p[:, 0].max() + 1e-9))
    y0 = int(np.ceil(p[:, 1].min() - 1e-9))
    y1 = int(np.floor(p[:, 1].max() + 1e-9))
    if shape is not None:
        h, w = shape
        x0, y0 = max(x0, 0), max(y0, 0)
        x1, y1 = min(x1, w - 1), min(y1, h - 1)
    if x1 < x0 or y1 < y0:
        return np.zeros((0, 0), dtype=bool), x0, y0
    xs = np.arange(x0, x1 + 1, dtype=np.float64)[None, :]
    ys = np.arange(y0, y1 + 1, dtype=np.float64)[:, None]
    inside = np.ones((ys.shape[0], xs.shape[1]), dtype=bool)
    # Same-sign cross products against every edge: inside a convex polygon of either winding.
    signs = []
    for k in range(4):
        ax, ay = p[k]
        bx, by = p[(k + 1) % 4]
        signs.append((bx - ax) * (ys - ay) - (by - ay) * (xs - ax))
    pos = np.ones_like(inside)
    neg = np.ones_like(inside)
    for s in signs:
        pos &= s >= -1e-9
        neg &= s <= 1e-9
    inside = pos | neg
    return inside, x0, y0


def _raster_iou(a: Grasp, b: Grasp) -> float:
    ma, ax, ay = raster_mask(a.to_rect())
    mb, bx, by = raster_mask(b.to_rect())
    if ma.size == 0 or mb.size == 0:
        return 0.0
    x0, y0 = min(ax, bx), min(ay, by)
    x1 = max(ax + ma.shape[1], bx + mb.shape[1])
    y1 = max(ay + ma.shape[0], by + mb.shape[0])
    canvas = np.zeros((y1 - y0, x1 - x0), dtype=np.uint8)
    canvas[ay - y0 : ay - y0 + ma.shape[0], ax - x0 : ax - x0 + ma.shape[1]] += ma
    canvas[by - y0 : by - y0 + mb.shape[0], bx - x0 : bx - x0 + mb.shape[1]] += mb
    union = int((canvas > 0).sum())
    return float((canvas == 2).sum() / union) if union else 0.0


def iou(a: Grasp, b: Grasp, method: str = "polygon") -> float:
    """IoU of two grasp rectangles: exact polygon IoU, or pixel-rasterised for parity."""
    if method == "polygon":
        return _polygon_iou(a, b)
    if method == "raster":
        return _raster_iou(a, b)
    raise ValueError(f"iou method must be 'polygon' or 'raster', got {method!r}")


def is_match(
    pred: Grasp,
    truths: Sequence[Grasp],
    iou_threshold: float = MetricConfig.iou_threshold,
    angle_threshold_deg: float = MetricConfig.angle_threshold_deg,
    method: str = MetricConfig.iou_method,
) -> bool:
    """True if `pred` is within the angle threshold of, and overlaps enough with, any truth."""
    lim = np.deg2rad(angle_threshold_deg)
    rp = 0.5 * float(np.hypot(pred.width, pred.height))
    for t in truths:
        if angle_difference(pred.angle, t.angle) > lim + 1e-12:
            continue
        # Rectangles whose circumscribed circles do not meet cannot overlap (dense label sets are long).
        if np.hypot(pred.x - t.x, pred.y - t.y) > rp + 0.5 * float(np.hypot(t.width, t.height)):
            continue
        if iou(pred, t, method) > iou_threshold:
            return True
    return False


def image_correct(preds: Sequence[Grasp], truths: Sequence[Grasp], cfg: MetricConfig = MetricConfig()) -> bool:
    """An image is correct if any of its top-k predictions matches (top-1 by default)."""
    return any(
        is_match(p, truths, cfg.iou_threshold, cfg.angle_threshold_deg, cfg.iou_method) for p in preds[: cfg.top_k]
    )
