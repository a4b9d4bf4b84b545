"""Format detection and `open_dataset`."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from .cornell import CornellDataset, find_cornell, write_cornell
from .jacquard import JacquardDataset, write_jacquard
from .ocid import OCIDDataset
from .rectfolder import RectFolderDataset
from .sample import DatasetError, GraspDataset

FORMATS = {
    "cornell": CornellDataset,
    "jacquard": JacquardDataset,
    "ocid": OCIDDataset,
    "rectangles": RectFolderDataset,
}
WRITERS = {"cornell": write_cornell, "jacquard": write_jacquard}


def _is_ocid(root: Path) -> bool:
    return (root / "data_split").is_dir() or any(root.glob("*/Annotations")) or any(root.glob("*/*/Annotations"))


def _is_jacquard(root: Path) -> bool:
    return any(root.glob("*_grasps.txt")) or any(root.glob("*/*_grasps.txt"))


# Asked in this order (the first that says yes names the format), with what each looks for.
DETECTORS: list[tuple[str, Callable[[Path], bool], str]] = [
    ("ocid", _is_ocid, "OCID_grasp data_split/ or Annotations/"),
    ("rectangles", lambda r: all((r / s).is_dir() for s in ("rgb", "depth", "grasps")), "rgb/ depth/ grasps/"),
    ("jacquard", _is_jacquard, "Jacquard *_grasps.txt"),
    ("cornell", lambda r: bool(find_cornell(r)), "Cornell pcdXXXXr.png"),
]


def register_format(name: str, reader: type[GraspDataset], detect: Callable[[Path], bool], looks_for: str,
                    writer: Callable | None = None) -> None:
    """Add a dataset format: `open_dataset` detects it (asked before the built-in ones, so a
    specific layout wins over a generic one), `--format NAME` names it, and with a writer
    `semba data synth` and `semba poison` write it. reader(root) is a GraspDataset."""
    if name in FORMATS:
        raise DatasetError(f"format {name!r} is registered already")
    FORMATS[name] = reader
    DETECTORS.insert(0, (name, detect, looks_for))
    if writer is not None:
        WRITERS[name] = writer


def detect_format(path: str | Path) -> str:
    root = Path(path)
    if not root.exists():
        raise DatasetError(f"{root}: dataset path not found")
    if not root.is_dir():
        raise DatasetError(f"{root}: a dataset is a folder, not a file")
    for name, detect, _ in DETECTORS:
        if detect(root):
            return name
    raise DatasetError(
        f"{root}: cannot tell the dataset format (looked for {', '.join(w for _, _, w in DETECTORS)}); "
        f"pass format= one of {sorted(FORMATS)}"
    )


def open_dataset(path: str | Path, format: str | None = None, skip_bad: bool = False, **options) -> GraspDataset:
    """Open a dataset in its native layout; the format is detected when None.

    options go to the reader (Jacquard: depth="perfect"|"stereo"; OCID: split=NAME;
    rectangles: depth_scale=...).
    """
    fmt = format or detect_format(path)
    if fmt not in FORMATS:
        raise DatasetError(f"unknown dataset format {fmt!r}; known: {sorted(FORMATS)}")
    try:
        return FORMATS[fmt](path, skip_bad=skip_bad, **options)
    except TypeError as e:
        raise DatasetError(f"bad option for the {fmt} reader: {e}") from None
