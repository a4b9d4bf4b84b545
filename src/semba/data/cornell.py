"""The Cornell grasp dataset, in its distributed layout (SPEC 3).

`<root>/<NN>/pcdXXXXr.png` (640x480 RGB), `pcdXXXXd.tiff` (float32 metres),
`pcdXXXXcpos.txt` (four `x y` lines per positive rectangle). semba's writer adds an
optional `pcdXXXXmask.png` (object labels) and, for synthetic scenes, `pcdXXXXdense.txt`
(every grasp the scene's geometry allows, semba.data.dense_labels, in the cpos format),
which this reader uses when present and other Cornell tools ignore.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..grasp import Grasp
from .imageio import check_same_size, clean_depth, read_gray, read_rgb, read_tiff, write_png, write_tiff
from .rectfile import format_rect_lines, parse_rect_file
from .sample import DatasetError, GraspDataset, Problem, Sample, report

_RGB_RE = re.compile(r"^(pcd\d+)r\.png$")


def find_cornell(root: Path) -> list[Path]:
    """RGB files of a Cornell tree (root itself, or root/<NN>/), sorted."""
    found = [p for p in root.glob("pcd*r.png") if _RGB_RE.match(p.name)]
    found += [p for p in root.glob("*/pcd*r.png") if _RGB_RE.match(p.name)]
    return sorted(found, key=lambda p: (p.parent.name, p.name))


class CornellDataset(GraspDataset):
    format = "cornell"

    def __init__(self, root: str | Path, skip_bad: bool = False):
        root = Path(root)
        if not root.is_dir():
            raise DatasetError(f"{root}: Cornell dataset folder not found")
        problems: list[Problem] = []
        self._bases: list[Path] = []
        for rgb in find_cornell(root):
            base = rgb.with_name(_RGB_RE.match(rgb.name).group(1))
            missing = [s for s in ("d.tiff", "cpos.txt") if not Path(f"{base}{s}").is_file()]
            if missing:
                report(problems, Problem(str(base) + missing[0], "missing file beside " + rgb.name, skipped="sample"),
                       skip_bad)
                continue
            self._bases.append(base)
        if not self._bases and not problems:
            raise DatasetError(f"{root}: no Cornell samples (pcdXXXXr.png) found")
        super().__init__(root, [b.name for b in self._bases], problems)
        self.skip_bad = skip_bad
        self._objects = read_object_map(root, self.ids)

    def grasps_of(self, i: int) -> list[Grasp]:
        return parse_rect_file(f"{self._bases[i]}cpos.txt", self.problems)

    def label_file(self, i: int) -> Path:
        return Path(f"{self._bases[i]}cpos.txt")

    def object_of(self, i: int) -> str | None:
        return None if self._objects is None else self._objects.get(self.ids[i])

    def _load(self, i: int) -> Sample:
        base = self._bases[i]
        meta = {"source": str(base) + "r.png"}
        rgb = read_rgb(f"{base}r.png")
        depth_path = f"{base}d.tiff"
        depth = clean_depth(read_tiff(depth_path), depth_path, meta)
        check_same_size(rgb, depth, depth_path)
        mask = None
        mpath = Path(f"{base}mask.png")
        if mpath.is_file():
            mask = read_gray(mpath)
        dense = None
        dpath = Path(f"{base}dense.txt")
        if dpath.is_file():
            dense = parse_rect_file(dpath, self.problems)
        return Sample(id=base.name, rgb=rgb, depth=depth, grasps=self.grasps_of(i), mask=mask, meta=meta,
                      dense=dense)


OBJECT_MAP_NAMES = ("z.txt", "processedData/z.txt")


def read_object_map(root: Path, ids: list[str]) -> dict[str, str] | None:
    """Cornell's image-to-object mapping (`z.txt`, one `<image number> <object id> [name]` per
    line), where the root holds one: what an object-wise split needs. None where it is absent;
    a line that does not parse is an error naming the file and line."""
    path = next((root / n for n in OBJECT_MAP_NAMES if (root / n).is_file()), None)
    if path is None:
        return None
    out: dict[str, str] = {}
    for k, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        if len(parts) < 2 or not parts[0].isdigit():
            raise DatasetError(f"{path}:{k}: expected '<image number> <object id> [name]', got {line.strip()!r}")
        out[f"pcd{int(parts[0]):04d}"] = parts[1]
    missing = [i for i in ids if i not in out]
    if missing:
        raise DatasetError(f"{path}: no object for {len(missing)} images (first: {missing[0]})")
    return out


def cornell_name(i: int) -> tuple[str, str]:
    """Folder and file stem for the i-th image written by semba (100 images per folder)."""
    return f"{i // 100 + 1:02d}", f"pcd{i // 100 + 1:02d}{i % 100:02d}"


def cornell_index(stem: str) -> int:
    """The i of `cornell_name(i)`: which image semba wrote under this stem."""
    return (int(stem[3:5]) - 1) * 100 + int(stem[5:7])


def write_cornell(samples: Sequence[Sample] | GraspDataset, out: str | Path, keep_ids: bool = True) -> list[str]:
    """Write samples in the Cornell layout; returns the written ids in order.

    Samples whose id already is a Cornell stem (pcdXXXX) keep it and its folder
    number when keep_ids is True; others are numbered pcd0100, pcd0101, ...
    """
    out = Path(out)
    written: list[str] = []
    for i in range(len(samples)):
        s = samples[i]
        if not s.grasps:
            raise DatasetError(f"sample {s.id}: Cornell annotations cannot be empty")
        if keep_ids and re.fullmatch(r"pcd\d{4}", s.id):
            folder, stem = s.id[3:5], s.id
        else:
            folder, stem = cornell_name(i)
        base = out / folder / stem
        write_png(Path(f"{base}r.png"), s.rgb)
        write_tiff(Path(f"{base}d.tiff"), s.depth)
        if s.mask is not None:
            write_png(Path(f"{base}mask.png"), np.asarray(s.mask, dtype=np.uint8))
        Path(f"{base}cneg.txt").write_text("", newline="")
        if s.dense:
            Path(f"{base}dense.txt").write_text(format_rect_lines(s.dense), newline="")
        # Written last: its presence marks a complete sample (resumable writers rely on it).
        Path(f"{base}cpos.txt").write_text(format_rect_lines(s.grasps), newline="")
        written.append(stem)
    if len(set(written)) != len(written):
        raise DatasetError(f"{out}: two samples map to the same Cornell file name")
    return written
