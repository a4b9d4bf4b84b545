"""What every grasp detector shares: four output maps at input resolution."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from ..config import LOSS_MODES
from .dropout import Dropout

OUTPUTS = ("quality", "cos2", "sin2", "width")


class Heads(nn.Module):
    """The four 1-channel output convolutions, named as in the published checkpoints."""

    def __init__(self, channels: int, kernel_size: int, padding: int = 0, dropout: float = 0.0):
        super().__init__()
        self.pos_output = nn.Conv2d(channels, 1, kernel_size, padding=padding)
        self.cos_output = nn.Conv2d(channels, 1, kernel_size, padding=padding)
        self.sin_output = nn.Conv2d(channels, 1, kernel_size, padding=padding)
        self.width_output = nn.Conv2d(channels, 1, kernel_size, padding=padding)
        # One dropout per head (GR-ConvNet's layout); p = 0 makes them identities. semba's
        # Dropout: torch's, with a CPU mask a quarter of the random draws (models/dropout.py).
        self.dropout_pos = Dropout(dropout)
        self.dropout_cos = Dropout(dropout)
        self.dropout_sin = Dropout(dropout)
        self.dropout_wid = Dropout(dropout)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.cat(
            [
                self.pos_output(self.dropout_pos(x)),
                self.cos_output(self.dropout_cos(x)),
                self.sin_output(self.dropout_sin(x)),
                self.width_output(self.dropout_wid(x)),
            ],
            dim=1,
        )


class GraspNet(nn.Module):
    """Base class: forward(x: Bx C x S x S) -> B x 4 x S x S (quality, cos 2a, sin 2a, width)."""

    loss_name = "smooth_l1"

    def trunk(self, x: torch.Tensor) -> torch.Tensor:  # pragma: no cover - abstract
        raise NotImplementedError

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = self.heads(self.trunk(x))
        if out.shape[-2:] != x.shape[-2:]:
            # Architectures made for one size (GG-CNN: 300 px) come back a few pixels off
            # at others; resample so every model answers at input resolution.
            out = F.interpolate(out, size=x.shape[-2:], mode="bilinear", align_corners=False)
        return out


def grasp_loss(pred: torch.Tensor, target: torch.Tensor, kind: str, mode: str = "published"
               ) -> tuple[torch.Tensor, dict[str, float]]:
    """Sum over the four maps of the per-map loss ('mse' or 'smooth_l1').

    mode="published": every map averaged over all pixels, as the published code does.
    mode="focused": quality as published; angle and width averaged over the pixels
    inside grasp rectangles only. Outside them these maps mean nothing, and averaging
    over the whole image shrinks their gradients by the (small) labelled fraction, so
    angles are learned only after tens of thousands of steps; focused, a few hundred.
    mode="balanced": as focused, and the quality loss is the mean over labelled pixels plus
    the mean over the rest. Labelled pixels are a few percent of an image, so averaged
    together the map first learns to be near zero everywhere and its peaks stay low for
    many epochs (filtered max ~0.1 after 30-40 cpu-preset epochs). Balanced, the clean
    detector learned faster at the cpu preset; the backdoor did not (docs/results.md).
    mode="labelled": as focused, with the quality loss summed over every pixel and divided by
    the number of labelled pixels, the normaliser of the other three. Its minimum is the
    published loss's (the per-pixel targets and their weights are unchanged, so a pixel
    pattern labelled in a fraction p of images is still pulled to p), but its gradient is no
    longer 1/(labelled fraction), ~50x, smaller than the angles': focused, the shared layers
    follow the angle terms and the quality map stays near its trivial all-zero solution for
    the whole cpu budget (docs/results.md).
    """
    fn = {"mse": F.mse_loss, "smooth_l1": F.smooth_l1_loss}[kind]
    if mode == "published":
        parts = [fn(pred[:, k], target[:, k]) for k in range(4)]
    elif mode in ("focused", "balanced", "labelled"):
        w = (target[:, 0] > 0).float()
        n = w.sum().clamp_min(1.0)
        if mode == "focused":
            parts = [fn(pred[:, 0], target[:, 0])]
        elif mode == "labelled":
            parts = [fn(pred[:, 0], target[:, 0], reduction="sum") / n]
        else:
            q = fn(pred[:, 0], target[:, 0], reduction="none")
            parts = [(q * w).sum() / n + (q * (1 - w)).sum() / (1 - w).sum().clamp_min(1.0)]
        parts += [(fn(pred[:, k], target[:, k], reduction="none") * w).sum() / n for k in (1, 2, 3)]
    else:
        raise ValueError(f"loss mode must be one of {LOSS_MODES}, got {mode!r}")
    total = parts[0] + parts[1] + parts[2] + parts[3]
    return total, {name: float(p.detach()) for name, p in zip(OUTPUTS, parts)}
