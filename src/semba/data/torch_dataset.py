"""A torch Dataset of network inputs and target maps."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch.utils.data import Dataset

from ..config import InputConfig, MapConfig, modality_channels
from .sample import GraspDataset
from .transforms import Augment, prepare


class GraspTorchDataset(Dataset):
    """Items are (x, y, index): x is CxSxS, y the 4 target maps, index into `source`.

    With augment=True each item draws a rotation and zoom from a generator seeded by
    (seed, epoch, index): the same seed gives the same batches on every run, in any
    number of workers. Call set_epoch(e) to change the draw each epoch.
    """

    def __init__(self, source: GraspDataset, indices: Sequence[int] | None = None, modality: str = "rgbd",
                 cfg: InputConfig = InputConfig(), augment: bool = False, seed: int = 0,
                 map_cfg: MapConfig = MapConfig(), labels: str = "annotated"):
        modality_channels(modality)
        self.labels = labels  # which label set draws the targets (Sample.labels)
        self.source = source
        self.indices = list(range(len(source))) if indices is None else list(indices)
        self.modality, self.cfg, self.augment, self.seed, self.map_cfg = modality, cfg, augment, seed, map_cfg
        self.epoch = 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return len(self.indices)

    def augmentation(self, k: int) -> Augment | None:
        if not self.augment:
            return None
        rng = np.random.default_rng([self.seed, self.epoch, self.indices[k]])
        return Augment.draw(rng, self.cfg)

    def __getitem__(self, k: int):
        i = self.indices[k]
        p = prepare(self.source[i], self.modality, self.cfg, self.augmentation(k), self.map_cfg, labels=self.labels)
        return torch.from_numpy(p.x), torch.from_numpy(p.y), i
