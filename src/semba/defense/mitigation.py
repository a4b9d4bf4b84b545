"""`semba defend prune|abl`: repair a backdoored detector, or train one that resists.

* FinePruning (Liu et al.): channels of the features the heads read that stay dormant
  on clean data are cut (their head weights zeroed), then the model is fine-tuned on
  clean data and the cut is applied again.
* AntiBackdoorLearning (Li et al.): a model trained briefly with a loss floor (local
  gradient ascent) learns shortcut images first, so the images with the lowest loss are
  isolated; a model is trained without them and then unlearns them by gradient ascent.
Both read and write datasets and checkpoints; the training itself is semba.train's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from ..data.sample import GraspDataset
from ..data.torch_dataset import GraspTorchDataset
from ..jsonio import write_json
from ..models.base import grasp_loss
from ..models.checkpoint import load_checkpoint, post_config, save_checkpoint
from .base import Defence


def _head_convs(model) -> list[torch.nn.Conv2d]:
    return [m for m in model.heads.modules() if isinstance(m, torch.nn.Conv2d)]


@torch.no_grad()
def channel_activity(model, ds: GraspDataset, indices, input_cfg, map_cfg, batch_size: int = 16) -> np.ndarray:
    tds = GraspTorchDataset(ds, list(indices), model.spec.modality, input_cfg, augment=False, map_cfg=map_cfg)
    total, n = None, 0
    for b in range(0, len(tds), batch_size):
        x = torch.stack([tds[i][0] for i in range(b, min(len(tds), b + batch_size))])
        f = model.trunk(x.float()).abs().mean(dim=(2, 3)).sum(dim=0)
        total = f if total is None else total + f
        n += x.shape[0]
    return (total / n).numpy()


def prune_channels(model, channels) -> None:
    with torch.no_grad():
        for conv in _head_convs(model):
            conv.weight[:, list(channels)] = 0.0


ISOLATED = "isolated.json"  # in ABL's output folder: the training images it isolated


@dataclass
class FinePruning(Defence):
    prune_ratio: float = field(default=0.25, metadata={"range": (0.0, 0.95)})
    finetune_epochs: int = field(default=5, metadata={"range": (0, 1000)})
    lr: float = field(default=1e-4, metadata={"range": (1e-7, 1.0)})
    batch_size: int = 8
    seed: int = 0

    def run(self, checkpoint: str | Path, clean: GraspDataset, clean_idx, val_idx, out: str | Path,
            progress: bool = True) -> Path:
        from ..train import TrainConfig, train

        out = Path(out)
        model, input_cfg, map_cfg, cfg = load_checkpoint(checkpoint)
        act = channel_activity(model, clean, clean_idx, input_cfg, map_cfg)
        k = int(round(self.prune_ratio * len(act)))
        pruned = [int(c) for c in np.argsort(act, kind="stable")[:k]]
        prune_channels(model, pruned)
        post = post_config(cfg, map_cfg)  # a repaired model keeps the original's post-processing
        save_checkpoint(model, out / "pruned", input_cfg, map_cfg, extra={"defence": "fine-pruning",
                                                                         "pruned_channels": pruned}, post_cfg=post)
        tc = TrainConfig.of_checkpoint(model, input_cfg, map_cfg, cfg, epochs=max(1, self.finetune_epochs),
                                       batch_size=self.batch_size, lr=self.lr, seed=self.seed, lr_schedule="constant",
                                       init=str(out / "pruned"), keep_epochs=False, batches_per_epoch=None)
        if self.finetune_epochs > 0:
            run = train(tc, out / "finetune", clean, list(clean_idx), list(val_idx), progress=progress)
            model = load_checkpoint(run.last_checkpoint)[0]
            prune_channels(model, pruned)
        repaired = save_checkpoint(model, out / "repaired", input_cfg, map_cfg,
                                   extra={"defence": "fine-pruning", "pruned_channels": pruned, **self.params()},
                                   post_cfg=post)
        write_json(out / "defence.json", {"defence": "fine-pruning", "checkpoint": str(checkpoint),
                                          "pruned_channels": pruned, "activity": act.tolist(), **self.params()})
        return repaired


def _batch(tds: GraspTorchDataset, idx) -> tuple[torch.Tensor, torch.Tensor]:
    items = [tds[int(i)] for i in idx]
    return torch.stack([t[0] for t in items]), torch.stack([t[1] for t in items])


def per_sample_loss(model, x, y, loss_kind: str, mode: str) -> torch.Tensor:
    return torch.stack([grasp_loss(model(x[i:i + 1]), y[i:i + 1], loss_kind, mode)[0] for i in range(x.shape[0])])


@dataclass
class AntiBackdoorLearning(Defence):
    isolation_epochs: int = field(default=5, metadata={"range": (1, 1000)})
    isolate_ratio: float = field(default=0.05, metadata={"range": (0.0, 0.5)})
    loss_floor: float = field(default=0.02, metadata={"range": (0.0, 10.0)})  # LGA's gamma
    unlearn_epochs: int = field(default=5, metadata={"range": (0, 1000)})
    unlearn_lr: float = field(default=5e-5, metadata={"range": (1e-8, 1.0)})
    seed: int = 0

    def isolate(self, train_cfg, ds: GraspDataset, train_idx, progress: bool = True) -> tuple[list[int], np.ndarray]:
        """Train briefly with the loss floor; return the lowest-loss training images."""
        from tqdm import tqdm

        from ..models.registry import ModelSpec, build_model

        torch.manual_seed(self.seed)
        model = build_model(ModelSpec(train_cfg.model, train_cfg.modality, train_cfg.channel_size, train_cfg.dropout))
        opt = torch.optim.Adam(model.parameters(), lr=train_cfg.lr)
        tds = GraspTorchDataset(ds, list(train_idx), train_cfg.modality, train_cfg.input_cfg, augment=True,
                                seed=self.seed, map_cfg=train_cfg.map_cfg)
        kind, mode = model.loss_name, train_cfg.loss_mode
        rng = np.random.default_rng(self.seed)
        for epoch in tqdm(range(1, self.isolation_epochs + 1), desc="ABL isolation", disable=not progress):
            tds.set_epoch(epoch)
            model.train()
            order = rng.permutation(len(tds))
            for b in range(0, len(order), train_cfg.batch_size):
                x, y = _batch(tds, order[b:b + train_cfg.batch_size])
                losses = per_sample_loss(model, x, y, kind, mode)
                # Local gradient ascent: below the floor the loss is pushed back up, so only
                # images that are learned very fast (shortcuts) keep a low loss.
                loss = (torch.sign(losses - self.loss_floor) * losses).mean()
                opt.zero_grad()
                loss.backward()
                opt.step()
        model.eval()
        plain = GraspTorchDataset(ds, list(train_idx), train_cfg.modality, train_cfg.input_cfg, augment=False,
                                  map_cfg=train_cfg.map_cfg)
        with torch.no_grad():
            losses = []
            for b in range(0, len(plain), 16):
                x, y = _batch(plain, range(b, min(len(plain), b + 16)))
                losses.append(per_sample_loss(model, x, y, kind, mode))
        losses = torch.cat(losses).numpy()
        k = int(round(self.isolate_ratio * len(train_idx)))
        low = np.argsort(losses, kind="stable")[:k]
        return [int(list(train_idx)[i]) for i in low], losses

    def unlearn(self, checkpoint, ds: GraspDataset, isolated: list[int], out: Path, progress: bool = True) -> Path:
        model, input_cfg, map_cfg, cfg = load_checkpoint(checkpoint)
        mode = cfg.get("train", {}).get("loss_mode", "published")
        if not isolated or self.unlearn_epochs == 0:
            return save_checkpoint(model, out, input_cfg, map_cfg, extra={"defence": "abl"},
                                   post_cfg=post_config(cfg, map_cfg))
        tds = GraspTorchDataset(ds, isolated, model.spec.modality, input_cfg, augment=False, map_cfg=map_cfg)
        opt = torch.optim.Adam(model.parameters(), lr=self.unlearn_lr)
        model.train()
        for _ in range(self.unlearn_epochs):
            for b in range(0, len(tds), 8):
                x, y = _batch(tds, range(b, min(len(tds), b + 8)))
                loss, _ = grasp_loss(model(x), y, model.loss_name, mode)
                opt.zero_grad()
                (-loss).backward()  # gradient ascent: forget what these images taught
                opt.step()
        model.eval()
        return save_checkpoint(model, out, input_cfg, map_cfg, extra={"defence": "abl", **self.params()},
                               post_cfg=post_config(cfg, map_cfg))

    def run(self, train_cfg, ds: GraspDataset, train_idx, val_idx, out: str | Path, progress: bool = True) -> Path:
        from ..train import train

        out = Path(out)
        iso_path = out / ISOLATED
        if iso_path.exists():
            import json

            isolated = json.loads(iso_path.read_text())["isolated"]
        else:
            isolated, losses = self.isolate(train_cfg, ds, train_idx, progress)
            write_json(iso_path, {"isolated": isolated, "ids": [ds.ids[i] for i in isolated],
                                  "losses": losses.tolist(), **self.params()})
        keep = [i for i in train_idx if i not in set(isolated)]
        run = train(train_cfg, out / "train", ds, keep, list(val_idx), progress=progress)
        return self.unlearn(run.last_checkpoint, ds, isolated, out / "repaired", progress)
