"""SE-ResUNet (BIT robot group): a GR-ConvNet stem, a U-Net whose stages are
squeeze-excitation bottlenecks (reduction 16), bilinear upsampling, 3x3 heads.

Follows the published model: each SE bottleneck at 4C and 8C channels is used twice
(encoder and decoder share weights), and each decoder stage upsamples both its input
and the skip before concatenating. The published code also defines a transposed
convolution that its forward pass never uses; semba leaves it out (16,321,284
parameters for RGB-D at C = 32; 16,404,260 with it).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from .base import GraspNet, Heads


class SELayer(nn.Module):
    def __init__(self, channels: int, reduction: int = 16):
        super().__init__()
        self.fc = nn.Sequential(
            nn.Linear(channels, channels // reduction, bias=False), nn.ReLU(inplace=True),
            nn.Linear(channels // reduction, channels, bias=False), nn.Sigmoid(),
        )

    def forward(self, x):
        w = self.fc(x.mean(dim=(2, 3)))
        return x * w[:, :, None, None]


class SEBottleneck(nn.Module):
    """1x1, 3x3, 1x1 convolutions at constant width, SE, identity skip."""

    def __init__(self, channels: int, reduction: int = 16):
        super().__init__()
        c = channels
        self.conv1 = nn.Conv2d(c, c, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(c)
        self.conv2 = nn.Conv2d(c, c, 3, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(c)
        self.conv3 = nn.Conv2d(c, c, 1, bias=False)
        self.bn3 = nn.BatchNorm2d(c)
        self.se = SELayer(c, reduction)

    def forward(self, x):
        y = F.relu(self.bn1(self.conv1(x)))
        y = F.relu(self.bn2(self.conv2(y)))
        y = self.se(self.bn3(self.conv3(y)))
        return F.relu(y + x)


class DoubleConv(nn.Sequential):
    def __init__(self, cin: int, cout: int, mid: int | None = None):
        mid = mid or cout
        super().__init__(
            nn.Conv2d(cin, mid, 3, padding=1), nn.BatchNorm2d(mid), nn.ReLU(inplace=True),
            nn.Conv2d(mid, cout, 3, padding=1), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
        )


class Down(nn.Sequential):
    def __init__(self, cin: int, cout: int):
        super().__init__(nn.MaxPool2d(2), DoubleConv(cin, cout))


class Up(nn.Module):
    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.conv = DoubleConv(cin, cout, cin // 2)

    def forward(self, x, skip):
        up = lambda t: F.interpolate(t, scale_factor=2, mode="bilinear", align_corners=True)  # noqa: E731
        x, skip = up(x), up(skip)
        dy, dx = skip.shape[2] - x.shape[2], skip.shape[3] - x.shape[3]
        x = F.pad(x, [dx // 2, dx - dx // 2, dy // 2, dy - dy // 2])
        return self.conv(torch.cat([skip, x], dim=1))


class SEResUNet(GraspNet):
    loss_name = "smooth_l1"

    def __init__(self, in_channels: int = 4, channel_size: int = 32, dropout: float = 0.0, reduction: int = 16):
        super().__init__()
        C = channel_size
        self.conv1 = nn.Conv2d(in_channels, C, 9, padding=4)
        self.bn1 = nn.BatchNorm2d(C)
        self.conv2 = nn.Conv2d(C, 2 * C, 4, stride=2, padding=1)
        self.bn2 = nn.BatchNorm2d(2 * C)
        self.conv3 = nn.Conv2d(2 * C, 4 * C, 4, stride=2, padding=1)
        self.bn3 = nn.BatchNorm2d(4 * C)
        self.seres1 = SEBottleneck(2 * C, reduction)
        self.seres2 = SEBottleneck(4 * C, reduction)
        self.seres3 = SEBottleneck(8 * C, reduction)
        self.seres4 = SEBottleneck(16 * C, reduction)
        self.max_pool1 = Down(4 * C, 8 * C)
        self.max_pool2 = Down(8 * C, 16 * C)
        self.up1 = Up(32 * C, 8 * C)
        self.up2 = Up(16 * C, 4 * C)
        self.up3 = Up(8 * C, 2 * C)
        self.up4 = Up(4 * C, C)
        self.heads = Heads(C, kernel_size=3, padding=1, dropout=dropout)
        for m in self.modules():
            if isinstance(m, (nn.Conv2d, nn.ConvTranspose2d)):
                nn.init.xavier_uniform_(m.weight)

    def trunk(self, x):
        x0 = F.relu(self.bn2(self.conv2(F.relu(self.bn1(self.conv1(x))))))
        x1 = F.relu(self.bn3(self.conv3(x0)))
        x2 = self.max_pool1(self.seres2(x1))
        x3 = self.max_pool2(self.seres3(x2))
        x = self.up1(self.seres4(x3), x3)
        x = self.up2(self.seres3(x), x2)
        x = self.up3(self.seres2(x), x1)
        return self.up4(self.seres1(x), x0)
