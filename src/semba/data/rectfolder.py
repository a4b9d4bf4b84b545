"""A generic "rectangles folder" layout, for datasets without a documented loader (CBRGD).

    <root>/rgb/<id>.png          RGB (or any image PIL reads)
    <root>/depth/<id>.tiff       float32 metres   (or <id>.png: uint16, times depth_scale;
                                                   or <id>.npy: float metres)
    <root>/grasps/<id>.txt       four `x y` corner lines per rectangle, Cornell order
    <root>/mask/<id>.png         optional object labels

CBRGD is read by arranging its files this way; no public loader documents its layout.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config import DEPTH_PNG_SCALE_M
from ..grasp import Grasp
from .imageio import check_same_size, clean_depth, read_gray, read_npy_depth, read_rgb, read_tiff
from .rectfile import parse_rect_file
from .sample import DatasetError, GraspDataset, Problem, Sample, report

RGB_EXT = (".png", ".jpg", ".jpeg", ".bmp")
DEPTH_EXT = (".tiff", ".tif", ".png", ".npy")


class RectFolderDataset(GraspDataset):
    format = "rectangles"

    def __init__(self, root: str | Path, depth_scale: float = DEPTH_PNG_SCALE_M, skip_bad: bool = False):
        root = Path(root)
        for sub in ("rgb", "depth", "grasps"):
            if not (root / sub).is_dir():
                raise DatasetError(f"{root}: a rectangles folder needs rgb/, depth/ and grasps/ (missing {sub}/)")
        self.depth_scale = depth_scale
        problems: list[Problem] = []
        self._items: list[tuple[Path, Path, Path]] = []
        for rgb in sorted(p for p in (root / "rgb").iterdir() if p.suffix.lower() in RGB_EXT):
            depth = next((root / "depth" / (rgb.stem + e) for e in DEPTH_EXT if (root / "depth" / (rgb.stem + e)).is_file()),
                         None)
            rect = root / "grasps" / (rgb.stem + ".txt")
            if depth is None or not rect.is_file():
                miss = rect if depth is not None else root / "depth" / (rgb.stem + ".tiff")
                report(problems, Problem(str(miss), "missing file beside " + rgb.name, skipped="sample"), skip_bad)
                continue
            self._items.append((rgb, depth, rect))
        if not self._items and not problems:
            raise DatasetError(f"{root}: no samples in rgb/")
        super().__init__(root, [r.stem for r, _, _ in self._items], problems)

    def grasps_of(self, i: int) -> list[Grasp]:
        return parse_rect_file(self._items[i][2], self.problems)

    def _load(self, i: int) -> Sample:
        rgb_p, depth_p, _ = self._items[i]
        meta = {"source": str(rgb_p)}
        rgb = read_rgb(rgb_p)
        if depth_p.suffix == ".npy":
            raw = read_npy_depth(depth_p)
        elif depth_p.suffix == ".png":
            raw = read_gray(depth_p).astype(np.float32) * self.depth_scale
        else:
            raw = read_tiff(depth_p)
        depth = clean_depth(raw, depth_p, meta)
        check_same_size(rgb, depth, depth_p)
        mpath = self.root / "mask" / (rgb_p.stem + ".png")
        mask = read_gray(mpath) if mpath.is_file() else None
        return Sample(id=rgb_p.stem, rgb=rgb, depth=depth, grasps=self.grasps_of(i), mask=mask, meta=meta)
