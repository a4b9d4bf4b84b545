"""The Jacquard dataset, in its distributed layout (SPEC 3).

`<root>/<object>/<k>_<object>_RGB.png`, `_perfect_depth.tiff`, `_stereo_depth.tiff`
(LZW-compressed float32 metres), `_mask.png` and `_grasps.txt` with lines
`x;y;theta_deg;opening;jaw`. Jacquard measures theta with the opposite sign to
semba's screen convention, so angle = -radians(theta).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..grasp import Grasp
from .imageio import check_same_size, clean_depth, read_gray, read_rgb, read_tiff, write_png, write_tiff
from .label_checks import grasp_problem, skip_label
from .paths import inside, safe_name
from .sample import DatasetError, GraspDataset, Problem, Sample, report

_RGB_RE = re.compile(r"^(\d+)_(.+)_RGB\.png$")
DEPTH_KINDS = ("perfect", "stereo")


def parse_jacquard_grasps(path: str | Path, problems: list[Problem] | None = None) -> list[Grasp]:
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: grasp file not found")
    grasps = []
    for no, raw in enumerate(path.read_text(encoding="ascii", errors="replace").splitlines(), start=1):
        s = raw.strip()
        if not s:
            continue
        parts = s.split(";")
        if len(parts) != 5:
            raise DatasetError(f"{path}:{no}: expected 'x;y;theta;opening;jaw', got {s!r}")
        try:
            x, y, theta, opening, jaw = (float(p) for p in parts)
        except ValueError:
            raise DatasetError(f"{path}:{no}: expected five numbers, got {s!r}") from None
        if not all(map(math.isfinite, (x, y, theta, opening, jaw))):
            raise DatasetError(f"{path}:{no}: non-finite value in {s!r}")
        if opening < 0 or jaw < 0:
            raise DatasetError(f"{path}:{no}: negative opening or jaw in {s!r}")
        reason = grasp_problem(x, y, opening, jaw)
        if reason:
            skip_label(problems, path, no, reason)
            continue
        grasps.append(Grasp(x=x, y=y, angle=-math.radians(theta), width=opening, height=jaw))
    if not grasps:
        raise DatasetError(f"{path}: no usable grasp (empty file, or every line skipped)")
    return grasps


def format_jacquard_grasps(grasps: Sequence[Grasp]) -> str:
    return "".join(
        # float(): NumPy scalars would print as np.float32(...) (repr keeps full precision).
        f"{float(g.x)!r};{float(g.y)!r};{-math.degrees(g.angle)!r};{float(g.width)!r};{float(g.height)!r}\n"
        for g in grasps
    )


class JacquardDataset(GraspDataset):
    format = "jacquard"

    def __init__(self, root: str | Path, depth: str = "perfect", skip_bad: bool = False):
        root = Path(root)
        if not root.is_dir():
            raise DatasetError(f"{root}: Jacquard dataset folder not found")
        if depth not in DEPTH_KINDS:
            raise DatasetError(f"depth must be one of {DEPTH_KINDS}, got {depth!r}")
        self.depth_kind = depth
        problems: list[Problem] = []
        self._bases: list[Path] = []
        self._objects: list[str] = []
        rgbs = sorted(list(root.glob("*_RGB.png")) + list(root.glob("*/*_RGB.png")), key=lambda p: (p.parent.name, _key(p)))
        for rgb in rgbs:
            m = _RGB_RE.match(rgb.name)
            if not m:
                continue
            base = rgb.with_name(f"{m.group(1)}_{m.group(2)}")
            missing = [s for s in (f"_{depth}_depth.tiff", "_grasps.txt") if not Path(f"{base}{s}").is_file()]
            if missing:
                report(problems, Problem(f"{base}{missing[0]}", "missing file beside " + rgb.name, skipped="sample"),
                       skip_bad)
                continue
            self._bases.append(base)
            self._objects.append(m.group(2))
        if not self._bases and not problems:
            raise DatasetError(f"{root}: no Jacquard samples (<k>_<object>_RGB.png) found")
        super().__init__(root, [b.name for b in self._bases], problems)

    def grasps_of(self, i: int) -> list[Grasp]:
        return parse_jacquard_grasps(f"{self._bases[i]}_grasps.txt", self.problems)

    def object_of(self, i: int) -> str | None:
        return self._objects[i]

    def label_file(self, i: int) -> Path:
        return Path(f"{self._bases[i]}_grasps.txt")

    def _load(self, i: int) -> Sample:
        base = self._bases[i]
        meta = {"source": f"{base}_RGB.png", "depth_kind": self.depth_kind}
        rgb = read_rgb(f"{base}_RGB.png")
        dpath = f"{base}_{self.depth_kind}_depth.tiff"
        depth = clean_depth(read_tiff(dpath), dpath, meta)
        check_same_size(rgb, depth, dpath)
        mask = None
        mpath = Path(f"{base}_mask.png")
        if mpath.is_file():
            mask = read_gray(mpath)
            if mask.ndim == 3:
                mask = mask[..., 0]
        return Sample(id=base.name, rgb=rgb, depth=depth, grasps=self.grasps_of(i), mask=mask,
                      object_id=self._objects[i], meta=meta)


def _key(p: Path):
    m = _RGB_RE.match(p.name)
    return (int(m.group(1)), m.group(2)) if m else (1 << 30, p.name)


def write_jacquard(samples: Sequence[Sample] | GraspDataset, out: str | Path) -> list[str]:
    """Write samples in the Jacquard layout (LZW TIFFs); returns the written ids.

    A sample keeps its object (object_id, or its id when it has none); views of one
    object are numbered 0, 1, ... in order. Both depth files get the sample's depth.
    """
    out = Path(out)
    counts: dict[str, int] = {}
    written = []
    for i in range(len(samples)):
        s = samples[i]
        if not s.grasps:
            raise DatasetError(f"sample {s.id}: Jacquard grasp files cannot be empty")
        m = re.fullmatch(r"(\d+)_(.+)", s.id)
        obj = s.object_id or (m.group(2) if m else s.id)
        obj = safe_name(obj)
        k = counts.get(obj, 0)
        counts[obj] = k + 1
        base = inside(out, out / obj / f"{k}_{obj}", "a written sample")
        write_png(Path(f"{base}_RGB.png"), s.rgb)
        for kind in DEPTH_KINDS:
            write_tiff(Path(f"{base}_{kind}_depth.tiff"), s.depth, compression="lzw")
        mask = s.mask if s.mask is not None else np.zeros(s.depth.shape, dtype=np.uint8)
        write_png(Path(f"{base}_mask.png"), np.asarray(mask, dtype=np.uint8))
        Path(f"{base}_grasps.txt").write_text(format_jacquard_grasps(s.grasps), newline="")
        written.append(f"{k}_{obj}")
    return written
