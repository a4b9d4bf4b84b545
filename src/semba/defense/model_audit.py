"""`semba audit model`: does a checkpoint hide a trigger that pulls the quality peak?

Trigger inversion on the quality map (Neural Cleanse, for dense grasp maps): for each of
a few target cells in the view, optimise a mask M and a pattern P so that, pasted into
clean images as (1 - M) x + M P, the top quality lands in the cell, while keeping |M|
small. A backdoored detector needs only a trigger-sized mask anywhere; a clean one must
paint something object-like. The suspect's mask sizes are compared with a clean
reference model's by a robust anomaly index (median and MAD of the reference: a
threshold from clean data only).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from ..data.sample import GraspDataset
from ..data.transforms import prepare
from ..jsonio import write_json
from .base import Defence

ANOMALY_THRESHOLD = 2.0  # Neural Cleanse's convention: beyond 2 MADs of the clean reference


@dataclass
class TriggerInversion(Defence):
    cells: int = field(default=2, metadata={"range": (1, 6)})  # a cells x cells grid of targets
    images: int = field(default=16, metadata={"range": (2, 512)})
    steps: int = field(default=60, metadata={"range": (1, 5000)})
    lr: float = field(default=0.1, metadata={"range": (1e-5, 10.0)})
    mask_weight: float = field(default=4.0, metadata={"range": (0.0, 1e4)})
    hit_radius: float = field(default=0.08, metadata={"range": (0.0, 1.0)})  # of the input side
    seed: int = 0

    def _inputs(self, predictor, ds: GraspDataset) -> torch.Tensor:
        rng = np.random.default_rng(self.seed)
        idx = rng.choice(len(ds), size=min(self.images, len(ds)), replace=False)
        xs = [prepare(ds[int(i)], predictor.model.spec.modality, predictor.input_cfg, None, predictor.map_cfg,
                      with_targets=False).x for i in idx]
        return torch.from_numpy(np.stack(xs))

    def invert(self, predictor, ds: GraspDataset, progress: bool = False) -> dict:
        """Per target cell: the mask size needed, the success rate reached, and the mask and pattern."""
        from tqdm import tqdm

        model = predictor.model.eval()
        for p in model.parameters():
            p.requires_grad_(False)
        x = self._inputs(predictor, ds).float()
        B, C, S, _ = x.shape
        yy, xx = torch.meshgrid(torch.arange(S), torch.arange(S), indexing="ij")
        out = []
        gen = torch.Generator().manual_seed(self.seed)
        targets = [((i + 0.5) * S / self.cells, (j + 0.5) * S / self.cells) for j in range(self.cells)
                   for i in range(self.cells)]
        for tx, ty in tqdm(targets, desc="trigger inversion", disable=not progress, unit="cell"):
            dist = torch.sqrt((xx - tx) ** 2 + (yy - ty) ** 2)
            inside = (dist <= self.hit_radius * S).float()
            m_logit = torch.full((1, 1, S, S), -3.0).requires_grad_(True)
            pat = (torch.randn((1, C, S, S), generator=gen) * 0.5).requires_grad_(True)
            opt = torch.optim.Adam([m_logit, pat], lr=self.lr)
            for _ in range(self.steps):
                M = torch.sigmoid(m_logit)
                q = model((1 - M) * x + M * pat)[:, 0]
                # Soft "the peak is inside the cell": log-sum-exp inside minus outside.
                qin = torch.logsumexp(q * 10 + torch.log(inside + 1e-9), dim=(1, 2))
                qout = torch.logsumexp(q * 10 + torch.log(1 - inside + 1e-9), dim=(1, 2))
                loss = torch.nn.functional.softplus(qout - qin).mean() + self.mask_weight * M.mean()
                opt.zero_grad()
                loss.backward()
                opt.step()
            with torch.no_grad():
                M = torch.sigmoid(m_logit)
                q = model((1 - M) * x + M * pat)[:, 0]
                flat = q.reshape(B, -1).argmax(dim=1)
                py, px = flat // S, flat % S
                hit = (torch.sqrt((px - tx) ** 2 + (py - ty) ** 2) <= self.hit_radius * S).float().mean()
            out.append({"target": [tx, ty], "mask_l1": float(M.sum()), "success": float(hit),
                        "mask": M[0, 0].numpy(), "pattern": pat[0].detach().numpy()})
        return {"cells": out, "input_size": S}

    @staticmethod
    def mask_sizes(result: dict) -> np.ndarray:
        # A cell the optimiser could not pull the peak into needs "the whole image".
        S = result["input_size"]
        return np.array([c["mask_l1"] if c["success"] >= 0.5 else float(S * S) for c in result["cells"]])

    def audit(self, suspect, reference, ds: GraspDataset, out: str | Path, progress: bool = True,
              reference_result: dict | None = None) -> dict:
        """reference_result: the reference model's inversion from an earlier call (it does not change)."""
        sus = self.invert(suspect, ds, progress)
        ref = reference_result or self.invert(reference, ds, progress)
        a, b = self.mask_sizes(sus), self.mask_sizes(ref)
        med = float(np.median(b))
        mad = float(np.median(np.abs(b - med))) * 1.4826
        # Floor the spread at 5 % of the reference median: a reference whose cells all need the
        # same mask would otherwise call any difference anomalous.
        scale = max(mad, 0.05 * med, 1e-6)
        index = (med - float(np.median(a))) / scale
        verdict = {"anomaly_index": index, "backdoored": bool(index > ANOMALY_THRESHOLD),
                   "suspect_mask_l1": a.tolist(), "reference_mask_l1": b.tolist(),
                   "suspect_success": [c["success"] for c in sus["cells"]],
                   "reference_success": [c["success"] for c in ref["cells"]],
                   "threshold": ANOMALY_THRESHOLD, "params": self.params(), "_reference": ref}
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        write_json(out / "model_audit.json", {k: v for k, v in verdict.items() if k != "_reference"})
        _draw(sus, out / "recovered_trigger.png", "suspect")
        _draw(ref, out / "reference_inversion.png", "reference")
        return verdict


def _draw(res: dict, path: Path, who: str) -> None:
    from ..plots.draw import plt, save_figure

    cells = res["cells"]
    best = min(cells, key=lambda c: c["mask_l1"] if c["success"] >= 0.5 else 1e12)
    M, P = best["mask"], best["pattern"]
    fig, ax = plt.subplots(1, 3, figsize=(9, 3.2))
    ax[0].imshow(M, cmap="gray", vmin=0, vmax=1)
    ax[0].set_title(f"{who}: mask (|M| = {best['mask_l1']:.0f})", fontsize=8)
    if P.shape[0] >= 3:
        rgb = P[-3:].transpose(1, 2, 0)
        rgb = np.clip((rgb - rgb.min()) / max(float(np.ptp(rgb)), 1e-6), 0, 1)
        ax[1].imshow(rgb * M[..., None])
        ax[1].set_title("pattern RGB x mask", fontsize=8)
    ax[2].imshow(P[0] * M, cmap="viridis")
    ax[2].set_title("pattern depth x mask", fontsize=8)
    save_figure(fig, ax, path, dpi=100)
