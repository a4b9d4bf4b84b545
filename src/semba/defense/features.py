"""Network features at a grasp: what the spectral and clustering audits look at."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from ..data.sample import GraspDataset
from ..data.transforms import prepare


@torch.no_grad()
def features_at_labels(predictor, dataset: GraspDataset, indices: Sequence[int], batch_size: int = 16,
                       radius: int = 2) -> np.ndarray:
    """N x F: each image's trunk features averaged over small windows at its labelled grasp centres."""
    model = predictor.model
    spec = model.spec
    out = []
    idx = list(indices)
    for b in range(0, len(idx), batch_size):
        preps = [prepare(dataset[i], spec.modality, predictor.input_cfg, None, predictor.map_cfg, with_targets=False)
                 for i in idx[b:b + batch_size]]
        x = torch.from_numpy(np.stack([p.x for p in preps])).to(predictor.device)
        f = model.trunk(x).float()
        if f.shape[-2:] != x.shape[-2:]:
            f = torch.nn.functional.interpolate(f, size=x.shape[-2:], mode="bilinear", align_corners=False)
        f = f.cpu().numpy()
        S = f.shape[-1]
        for j, p in enumerate(preps):
            vecs = []
            for g in p.grasps or []:
                cx, cy = int(np.clip(round(g.x), 0, S - 1)), int(np.clip(round(g.y), 0, S - 1))
                win = f[j, :, max(0, cy - radius):cy + radius + 1, max(0, cx - radius):cx + radius + 1]
                vecs.append(win.reshape(win.shape[0], -1).mean(axis=1))
            out.append(np.mean(vecs, axis=0) if vecs else np.zeros(f.shape[1], dtype=np.float32))
    return np.asarray(out, dtype=np.float64)
