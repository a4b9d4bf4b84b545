"""Format detection and `open_dataset`."""

from __future__ import annotations

from pathlib import Path

from .cornell import CornellDataset, find_cornell
from .jacquard import JacquardDataset
from .ocid import OCIDDataset
from .rectfolder import RectFolderDataset
from .sample import DatasetError, GraspDataset

FORMATS = {
    "cornell": CornellDataset,
    "jacquard": JacquardDataset,
    "ocid": OCIDDataset,
    "rectangles": RectFolderDataset,
}


def detect_format(path: str | Path) -> str:
    root = Path(path)
    if not root.exists():
        raise DatasetError(f"{root}: dataset path not found")
    if not root.is_dir():
        raise DatasetError(f"{root}: a dataset is a folder, not a file")
    if (root / "data_split").is_dir() or any(root.glob("*/Annotations")) or any(root.glob("*/*/Annotations")):
        return "ocid"
    if all((root / s).is_dir() for s in ("rgb", "depth", "grasps")):
        return "rectangles"
    if any(root.glob("*_grasps.txt")) or any(root.glob("*/*_grasps.txt")):
        return "jacquard"
    if find_cornell(root):
        return "cornell"
    raise DatasetError(
        f"{root}: cannot tell the dataset format (looked for Cornell pcdXXXXr.png, Jacquard *_grasps.txt, "
        f"OCID_grasp data_split/ or Annotations/, and rgb/ depth/ grasps/); pass format= one of {sorted(FORMATS)}"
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
