"""Running a detector: batched forward passes, post-processing, evaluation by the rectangle metric."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import torch

from .config import EvalProtocol, InputConfig, MapConfig, MetricConfig, PostProcessConfig
from .data.sample import GraspDataset, Sample
from .data.transforms import CropWindow, prepare
from .device import autocast, resolve_precision
from .grasp import Grasp, image_correct, maps_to_grasps


@dataclass
class Prediction:
    grasps: list[Grasp]  # in network-input pixels, best first
    truths: list[Grasp]  # labels in network-input pixels
    maps: np.ndarray  # 4xSxS raw outputs
    x: np.ndarray  # the network input
    window: CropWindow

    def source_grasps(self) -> list[Grasp]:
        return self.window.to_source(self.grasps)


class Predictor:
    """A model plus the conventions it was trained with."""

    def __init__(self, model: torch.nn.Module, input_cfg: InputConfig, map_cfg: MapConfig = MapConfig(),
                 post_cfg: PostProcessConfig | None = None, device: str | torch.device = "cpu",
                 precision: str = "fp32", protocol: EvalProtocol | None = None):
        self.device = torch.device(device) if not isinstance(device, torch.device) else device
        self.precision = resolve_precision(precision, self.device)
        self.model = model.to(self.device).eval()
        self.modality = model.spec.modality
        self.input_cfg = input_cfg
        self.map_cfg = map_cfg
        self.protocol = protocol
        if protocol is not None:
            post_cfg = protocol.post_config(map_cfg.width_scale_px, own=post_cfg)
        self.post_cfg = post_cfg or PostProcessConfig(width_scale_px=map_cfg.width_scale_px)
        # A published protocol may un-normalise widths with another scale on purpose (that is
        # the difference it reproduces); anything else must match the targets.
        published_scale = protocol is not None and protocol.width_unnormalise_px is not None
        if self.post_cfg.width_scale_px != map_cfg.width_scale_px and not published_scale:
            raise ValueError("post-processing and targets must use the same width scale "
                             f"({self.post_cfg.width_scale_px} vs {map_cfg.width_scale_px})")

    @classmethod
    def from_checkpoint(cls, path, device="cpu", protocol: EvalProtocol | None = None, **overrides) -> Predictor:
        """A checkpoint's predictor; `protocol` sets the crop and post-processing (an explicit
        crop override still wins)."""
        from .models.checkpoint import load_checkpoint, post_config

        model, input_cfg, map_cfg, cfg = load_checkpoint(path, device)
        if protocol is not None:
            for k in ("crop", "crop_size", "resize"):
                if overrides.get(k) is None and (k != "crop_size" or protocol.crop_size is not None):
                    overrides[k] = getattr(protocol, k)
        if overrides:
            input_cfg = replace(input_cfg, **{k: v for k, v in overrides.items() if v is not None})
        return cls(model, input_cfg, map_cfg, post_config(cfg, map_cfg), device=device, protocol=protocol)

    @torch.no_grad()
    def forward(self, xs: np.ndarray) -> np.ndarray:
        t = torch.from_numpy(np.ascontiguousarray(xs)).to(self.device)
        if self.device.type == "cpu":
            t = t.contiguous(memory_format=torch.channels_last)
        with autocast(self.device, self.precision):
            out = self.model(t)
        return out.float().cpu().numpy()

    def predict_samples(self, samples: Sequence[Sample], batch_size: int = 8, num: int | None = None,
                        labels: str = "annotated") -> list[Prediction]:
        """Ranked grasps per sample; each Prediction's truths are the sample's `labels` set in view pixels."""
        out: list[Prediction] = []
        for b in range(0, len(samples), batch_size):
            preps = [prepare(s, self.modality, self.input_cfg, None, self.map_cfg, with_targets=False)
                     for s in samples[b : b + batch_size]]
            maps = self.forward(np.stack([p.x for p in preps]))
            for s, p, m in zip(samples[b : b + batch_size], preps, maps):
                g = maps_to_grasps(m[0], m[1], m[2], m[3], self.post_cfg, num)
                truths = p.grasps if labels == "annotated" or s.dense is None else p.window.to_input(s.labels(labels))
                out.append(Prediction(g, truths, m, p.x, p.window))
        return out


@dataclass
class EvalResult:
    accuracy: float
    per_image: list[dict]

    def to_dict(self) -> dict:
        return {"accuracy": self.accuracy, "n": len(self.per_image), "per_image": self.per_image}


def evaluate(predictor: Predictor, dataset: GraspDataset, indices: Sequence[int] | None = None,
             metric: MetricConfig = MetricConfig(), batch_size: int = 8, keep: bool = False):
    """O-Acc-style accuracy: an image is correct if its top-k prediction matches a label.

    Labels are the metric's `labels` set: dense where samples have them (synthetic scenes),
    else the annotations.
    """
    idx = list(range(len(dataset))) if indices is None else list(indices)
    per_image, kept = [], []
    for b in range(0, len(idx), batch_size):
        chunk = idx[b : b + batch_size]
        preds = predictor.predict_samples([dataset[i] for i in chunk], batch_size, num=metric.top_k,
                                          labels=metric.labels)
        for i, p in zip(chunk, preds):
            ok = bool(p.grasps) and image_correct(p.grasps, p.truths, metric)
            top = p.grasps[0].to_dict() if p.grasps else None
            per_image.append({"id": dataset.ids[i], "index": i, "correct": ok, "top": top})
            if keep:
                kept.append(p)
    acc = float(np.mean([r["correct"] for r in per_image])) if per_image else 0.0
    res = EvalResult(acc, per_image)
    return (res, kept) if keep else res


def both_label_sets(predictor: Predictor, dataset: GraspDataset, indices: Sequence[int], metric: MetricConfig,
                    first: EvalResult) -> tuple[str, dict | None]:
    """The label set `first` was scored with (dense falls back to annotated where samples have
    none) and, where both exist, both accuracies and how many misses under the annotated labels
    are grasps the dense labels count right."""
    from dataclasses import replace

    idx = list(indices)
    if not idx or dataset[idx[0]].dense is None:
        return "annotated", None
    other = evaluate(predictor, dataset, idx, replace(metric, labels="annotated" if metric.labels == "dense" else "dense"))
    dense, annotated = (first, other) if metric.labels == "dense" else (other, first)
    misses = [k for k, r in enumerate(annotated.per_image) if not r["correct"]]
    good = sum(dense.per_image[k]["correct"] for k in misses)
    return metric.labels, {"dense": dense.accuracy, "annotated": annotated.accuracy,
                           "annotated_misses": len(misses), "good_grasps_among_misses": good}

