"""`semba audit input`: a run-time gate before a grasp is executed (STRIP on the top grasp).

Blend the scene with clean scenes; on a clean scene the top grasp moves to whatever
the blend shows, on a triggered one it stays pinned to the trigger. The statistic is
the fraction of blends whose top grasp stays within a radius of the scene's own; the
threshold is set on clean scenes only (at most `fpr` of them refused).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field

import numpy as np

from ..data.sample import GraspDataset, Sample
from ..data.transforms import prepare
from .base import Defence, clean_threshold


@dataclass
class StripGate(Defence):
    blends: int = field(default=16, metadata={"range": (1, 256)})
    alpha: float = field(default=0.5, metadata={"range": (0.0, 1.0)})  # weight of the scene under test
    radius: float = field(default=0.08, metadata={"range": (0.0, 1.0)})  # of the input side
    fpr: float = field(default=0.01, metadata={"range": (0.0, 0.5)})
    seed: int = 0
    threshold: float | None = field(default=None, metadata={"help": "refuse above this pinned share (default: set "
                                                                    "on the clean scenes at --fpr)"})

    def _x(self, predictor, s: Sample) -> np.ndarray:
        return prepare(s, predictor.model.spec.modality, predictor.input_cfg, None, predictor.map_cfg,
                       with_targets=False).x

    def pinned(self, predictor, sample: Sample, clean: GraspDataset, exclude: int | None = None) -> float:
        x = self._x(predictor, sample)
        S = x.shape[-1]
        rng = np.random.default_rng([self.seed, zlib.crc32(sample.id.encode())])
        pool = [i for i in range(len(clean)) if i != exclude]
        picks = rng.choice(pool, size=min(self.blends, len(pool)), replace=False)
        blends = [self.alpha * x + (1 - self.alpha) * self._x(predictor, clean[int(i)]) for i in picks]
        maps = predictor.forward(np.stack([x, *blends]).astype(np.float32))
        peaks = [np.unravel_index(int(np.argmax(m[0])), m[0].shape) for m in maps]
        (y0, x0), rest = peaks[0], peaks[1:]
        d = np.array([np.hypot(px - x0, py - y0) for py, px in rest])
        return float((d <= self.radius * S).mean())

    def calibrate(self, predictor, clean: GraspDataset, n: int = 40) -> float:
        """Threshold from clean scenes only: held-out clean scenes blended with the others."""
        rng = np.random.default_rng(self.seed + 1)
        idx = rng.choice(len(clean), size=min(n, len(clean)), replace=False)
        stats = [self.pinned(predictor, clean[int(i)], clean, exclude=int(i)) for i in idx]
        # A pinned fraction above the clean quantile is refused.
        self.threshold = clean_threshold(np.array(stats), self.fpr)
        return self.threshold

    def check_input(self, predictor, sample: Sample, clean: GraspDataset) -> dict:
        if self.threshold is None:
            self.calibrate(predictor, clean)
        p = self.pinned(predictor, sample, clean)
        return {"pinned": p, "threshold": self.threshold, "refuse": bool(p > self.threshold)}
