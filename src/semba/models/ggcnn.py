"""GG-CNN (Morrison et al., RSS 2018): three strided convs, three transposed convs."""

from __future__ import annotations

import torch
from torch import nn

from .base import GraspNet, Heads


class GGCNN(GraspNet):
    loss_name = "mse"

    def __init__(self, in_channels: int = 1, filters=(32, 16, 8, 8, 16, 32)):
        super().__init__()
        f = filters
        self.conv1 = nn.Conv2d(in_channels, f[0], 9, stride=3, padding=3)
        self.conv2 = nn.Conv2d(f[0], f[1], 5, stride=2, padding=2)
        self.conv3 = nn.Conv2d(f[1], f[2], 3, stride=2, padding=1)
        self.convt1 = nn.ConvTranspose2d(f[2], f[3], 3, stride=2, padding=1, output_padding=1)
        self.convt2 = nn.ConvTranspose2d(f[3], f[4], 5, stride=2, padding=2, output_padding=1)
        self.convt3 = nn.ConvTranspose2d(f[4], f[5], 9, stride=3, padding=3, output_padding=1)
        self.heads = Heads(f[5], kernel_size=2)
        for m in self.modules():
            if isinstance(m, (nn.Conv2d, nn.ConvTranspose2d)):
                nn.init.xavier_uniform_(m.weight)

    def trunk(self, x: torch.Tensor) -> torch.Tensor:
        for layer in (self.conv1, self.conv2, self.conv3, self.convt1, self.convt2, self.convt3):
            x = torch.relu(layer(x))
        return x
