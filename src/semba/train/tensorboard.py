"""TensorBoard logging beside metrics.jsonl (`semba train --tensorboard`, `train: {tensorboard: true}`).

Per epoch: every number of the epoch's metrics line (losses, O/C/A-Acc as val_acc and
acc_<set>, throughput) as a scalar, and the predicted quality maps of a few fixed
validation images as images, so a run can be watched while it trains.
"""

from __future__ import annotations

from pathlib import Path

import torch

# Validation images whose quality maps are logged each epoch (the first few, always the same).
IMAGES_PER_EPOCH = 3


class Board:
    def __init__(self, folder: str | Path):
        try:
            from torch.utils.tensorboard import SummaryWriter
        except ImportError as e:  # the tensorboard package is an optional extra
            from ..config import ConfigError

            raise ConfigError(f"--tensorboard needs the tensorboard package (pip install 'semba[tensorboard]'): {e}") \
                from None
        self.writer = SummaryWriter(str(folder))

    def epoch(self, epoch: int, row: dict, model, vds, device) -> None:
        for k, v in row.items():
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k != "epoch":
                self.writer.add_scalar(k, v, epoch)
        n = min(IMAGES_PER_EPOCH, len(vds))
        if n:
            with torch.no_grad():
                x = torch.stack([vds[i][0] for i in range(n)]).to(device)
                q = model(x.float())[:, 0:1].float().clamp(0, 1).cpu()
            self.writer.add_images("quality", q, epoch)
        self.writer.flush()

    def close(self) -> None:
        self.writer.close()
