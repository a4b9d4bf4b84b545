"""OCID_grasp, in its distributed layout (SPEC 3).

`<root>/data_split/*.txt` list `sequence_path,image.png`; each sequence folder has
`rgb/<image>.png`, `depth/<image>.png` (uint16 millimetres),
`seg_mask_labeled_combi/<image>.png` and `Annotations/<image stem>.txt` (four
`x y` lines per rectangle). Without split files, every `*/Annotations/*.txt` is used.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config import DEPTH_PNG_SCALE_M  # OCID depth PNGs hold millimetres
from ..grasp import Grasp
from .imageio import check_same_size, clean_depth, read_gray, read_rgb
from .paths import is_inside
from .rectfile import parse_rect_file
from .sample import DatasetError, GraspDataset, Problem, Sample, report

MASK_DIRS = ("seg_mask_labeled_combi", "seg_mask_instances_combi", "seg_mask_labeled")


class OCIDDataset(GraspDataset):
    format = "ocid"

    def __init__(self, root: str | Path, split: str | None = None, skip_bad: bool = False):
        root = Path(root)
        if not root.is_dir():
            raise DatasetError(f"{root}: OCID_grasp folder not found")
        entries = self._entries(root, split)
        problems: list[Problem] = []
        self._items: list[tuple[Path, str]] = []
        for seq, image, src in entries:
            seqdir = root / seq
            if not is_inside(root, seqdir / "rgb" / image):
                raise DatasetError(f"{src}: {seq},{image} lies outside the dataset root {root}")
            need = [seqdir / "rgb" / image, seqdir / "depth" / image, seqdir / "Annotations" / (Path(image).stem + ".txt")]
            missing = [p for p in need if not p.is_file()]
            if missing:
                report(problems, Problem(str(missing[0]), f"missing file listed in {src}", skipped="sample"), skip_bad)
                continue
            self._items.append((seqdir, image))
        if not self._items and not problems:
            raise DatasetError(f"{root}: no OCID_grasp samples found")
        ids = [f"{seq.relative_to(root).as_posix()}/{Path(img).stem}" for seq, img in self._items]
        super().__init__(root, ids, problems)

    @staticmethod
    def _entries(root: Path, split: str | None) -> list[tuple[str, str, str]]:
        split_dir = root / "data_split"
        files = sorted(split_dir.glob("*.txt")) if split_dir.is_dir() else []
        if split is not None:
            files = [f for f in files if f.stem == split]
            if not files:
                raise DatasetError(f"{split_dir}: no split file named {split}.txt")
        seen: dict[tuple[str, str], str] = {}
        for f in files:
            for no, raw in enumerate(f.read_text().splitlines(), start=1):
                s = raw.strip()
                if not s:
                    continue
                parts = [p.strip() for p in s.split(",")]
                if len(parts) != 2 or not parts[1]:
                    raise DatasetError(f"{f}:{no}: expected 'sequence_path,image.png', got {s!r}")
                seen.setdefault((parts[0].strip("/"), parts[1]), f"{f}:{no}")
        if not files:
            for ann in sorted(root.glob("**/Annotations/*.txt")):
                seq = ann.parent.parent.relative_to(root).as_posix()
                seen.setdefault((seq, ann.stem + ".png"), str(ann))
        return [(seq, img, src) for (seq, img), src in seen.items()]

    def grasps_of(self, i: int) -> list[Grasp]:
        seqdir, image = self._items[i]
        return parse_rect_file(seqdir / "Annotations" / (Path(image).stem + ".txt"), self.problems)

    def object_of(self, i: int) -> str | None:
        return self._items[i][0].name  # a sequence is one arrangement of objects

    def _load(self, i: int) -> Sample:
        seqdir, image = self._items[i]
        meta = {"source": str(seqdir / "rgb" / image)}
        rgb = read_rgb(seqdir / "rgb" / image)
        dpath = seqdir / "depth" / image
        raw = read_gray(dpath)
        if raw.ndim != 2 or raw.dtype not in (np.uint16, np.int32, np.uint8):
            raise DatasetError(f"{dpath}: expected a 16-bit single-channel depth PNG, got {raw.dtype} {raw.shape}")
        depth = clean_depth(raw.astype(np.float32) * DEPTH_PNG_SCALE_M, dpath, meta)
        check_same_size(rgb, depth, dpath)
        mask = None
        for d in MASK_DIRS:
            p = seqdir / d / image
            if p.is_file():
                mask = read_gray(p)
                break
        return Sample(id=self.ids[i], rgb=rgb, depth=depth, grasps=self.grasps_of(i), mask=mask,
                      object_id=self.object_of(i), meta=meta)
