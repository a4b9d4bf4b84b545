"""Datasets in their native layouts, the synthetic generator, and network inputs."""

from .cornell import CornellDataset, write_cornell
from .formats import FORMATS, detect_format, open_dataset
from .jacquard import JacquardDataset, write_jacquard
from .ocid import OCIDDataset
from .rectfolder import RectFolderDataset
from .sample import DatasetError, DatasetWarning, GraspDataset, MemoryDataset, Problem, Sample

WRITERS = {"cornell": write_cornell, "jacquard": write_jacquard}


def write_dataset(samples, out, format: str = "cornell"):
    """Write samples in a native layout ('cornell' or 'jacquard'); returns the written ids."""
    if format not in WRITERS:
        raise DatasetError(f"can write only {sorted(WRITERS)}, not {format!r}")
    return WRITERS[format](samples, out)


__all__ = [
    "CornellDataset",
    "DatasetError",
    "DatasetWarning",
    "FORMATS",
    "GraspDataset",
    "JacquardDataset",
    "MemoryDataset",
    "OCIDDataset",
    "Problem",
    "RectFolderDataset",
    "Sample",
    "WRITERS",
    "detect_format",
    "open_dataset",
    "write_cornell",
    "write_dataset",
    "write_jacquard",
]
