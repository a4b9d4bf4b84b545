"""GR-ConvNet (Kumra et al., IROS 2020; the published "grconvnet3")."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from .base import GraspNet, Heads


class ResidualBlock(nn.Module):
    """conv-BN-ReLU-conv-BN plus identity."""

    def __init__(self, channels: int, kernel_size: int = 3):
        super().__init__()
        self.conv1 = nn.Conv2d(channels, channels, kernel_size, padding=kernel_size // 2)
        self.bn1 = nn.BatchNorm2d(channels)
        self.conv2 = nn.Conv2d(channels, channels, kernel_size, padding=kernel_size // 2)
        self.bn2 = nn.BatchNorm2d(channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.bn1(self.conv1(x)))
        return self.bn2(self.conv2(y)) + x


class GRConvNet(GraspNet):
    loss_name = "smooth_l1"

    def __init__(self, in_channels: int = 4, channel_size: int = 32, dropout: float = 0.1, blocks: int = 5):
        super().__init__()
        C = channel_size
        self.conv1 = nn.Conv2d(in_channels, C, 9, padding=4)
        self.bn1 = nn.BatchNorm2d(C)
        self.conv2 = nn.Conv2d(C, 2 * C, 4, stride=2, padding=1)
        self.bn2 = nn.BatchNorm2d(2 * C)
        self.conv3 = nn.Conv2d(2 * C, 4 * C, 4, stride=2, padding=1)
        self.bn3 = nn.BatchNorm2d(4 * C)
        # res1 ... res5, named as in the published checkpoints.
        self.blocks = blocks
        for k in range(1, blocks + 1):
            setattr(self, f"res{k}", ResidualBlock(4 * C))
        self.conv4 = nn.ConvTranspose2d(4 * C, 2 * C, 4, stride=2, padding=1, output_padding=1)
        self.bn4 = nn.BatchNorm2d(2 * C)
        self.conv5 = nn.ConvTranspose2d(2 * C, C, 4, stride=2, padding=2, output_padding=1)
        self.bn5 = nn.BatchNorm2d(C)
        self.conv6 = nn.ConvTranspose2d(C, C, 9, padding=4)
        self.heads = Heads(C, kernel_size=2, dropout=dropout)
        for m in self.modules():
            if isinstance(m, (nn.Conv2d, nn.ConvTranspose2d)):
                nn.init.xavier_uniform_(m.weight)

    def trunk(self, x: torch.Tensor) -> torch.Tensor:
        x = self.bottleneck(x)
        x = F.relu(self.bn4(self.conv4(x)))
        x = F.relu(self.bn5(self.conv5(x)))
        return self.conv6(x)

    def bottleneck(self, x: torch.Tensor) -> torch.Tensor:
        """Features after the residual blocks (used by the defences)."""
        x = F.relu(self.bn1(self.conv1(x)))
        x = F.relu(self.bn2(self.conv2(x)))
        x = F.relu(self.bn3(self.conv3(x)))
        for k in range(1, self.blocks + 1):
            x = getattr(self, f"res{k}")(x)
        return x
