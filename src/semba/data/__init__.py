"""Datasets in their native layouts, the synthetic generator, and network inputs."""

from .cornell import CornellDataset, write_cornell
from .formats import FORMATS, WRITERS, detect_format, open_dataset, register_format
from .jacquard import JacquardDataset, write_jacquard
from .ocid import OCIDDataset
from .rectfolder import RectFolderDataset
from .sample import DatasetError, DatasetWarning, GraspDataset, MemoryDataset, Problem, Sample


def write_dataset(samples, out, format: str = "cornell"):
    """Write samples in a native layout (a WRITERS name: cornell, jacquard, or a registered one);
    returns the written ids."""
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
    "register_format",
    "write_cornell",
    "write_dataset",
    "write_jacquard",
]
