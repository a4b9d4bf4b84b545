"""GG-CNN2 (Morrison et al., IJRR 2019): dilated convolutions and bilinear upsampling."""

from __future__ import annotations

import torch
from torch import nn

from .base import GraspNet, Heads


class GGCNN2(GraspNet):
    loss_name = "mse"

    def __init__(self, in_channels: int = 1, filters=(16, 16, 32, 16), dilations=(2, 4)):
        super().__init__()
        f = filters
        relu = lambda: nn.ReLU(inplace=True)  # noqa: E731
        # One Sequential, so the indices match the published state dict (features.0 ... features.18).
        self.features = nn.Sequential(
            nn.Conv2d(in_channels, f[0], 11, padding=5), relu(),
            nn.Conv2d(f[0], f[0], 5, padding=2), relu(),
            nn.MaxPool2d(2, 2),
            nn.Conv2d(f[0], f[1], 5, padding=2), relu(),
            nn.Conv2d(f[1], f[1], 5, padding=2), relu(),
            nn.MaxPool2d(2, 2),
            nn.Conv2d(f[1], f[2], 5, dilation=dilations[0], padding=2 * dilations[0]), relu(),
            nn.Conv2d(f[2], f[2], 5, dilation=dilations[1], padding=2 * dilations[1]), relu(),
            nn.UpsamplingBilinear2d(scale_factor=2),
            nn.Conv2d(f[2], f[3], 3, padding=1), relu(),
            nn.UpsamplingBilinear2d(scale_factor=2),
            nn.Conv2d(f[3], f[3], 3, padding=1), relu(),
        )
        self.heads = Heads(f[3], kernel_size=1)
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.xavier_uniform_(m.weight)

    def trunk(self, x: torch.Tensor) -> torch.Tensor:
        return self.features(x)
