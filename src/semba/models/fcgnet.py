"""FCG-Net (ICICML 2022): a GR-ConvNet stem with Mish activations, CSP-style bodies,
residual blocks with a long skip, and nearest-upsample side branches into the decoder.

Layer facts follow the published model (clee-jaist/QFAAP). Two details of that model
are reproduced on purpose: one CSP body is applied five times with shared weights,
and two modules (`res0`, `up3`) are defined but unused by its forward pass. They are
kept so that published checkpoints import key for key and the parameter count
(2,194,180 for RGB-D at C = 32) matches.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from .base import GraspNet, Heads
from .grconvnet import ResidualBlock


class Mish(nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x * torch.tanh(F.softplus(x))


class ConvBNMish(nn.Module):
    def __init__(self, cin: int, cout: int, k: int):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, k, 1, k // 2, bias=False)
        self.bn = nn.BatchNorm2d(cout)
        self.activation = Mish()

    def forward(self, x):
        return self.activation(self.bn(self.conv(x)))


class CSPBody(nn.Module):
    """Conv, split off half the channels, two convs on that half, concat, 1x1, concat with the first conv."""

    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.out_channels = cout
        self.conv1 = ConvBNMish(cin, cout, 3)
        self.conv2 = ConvBNMish(cout // 2, cout // 2, 3)
        self.conv3 = ConvBNMish(cout // 2, cout // 2, 3)
        self.conv4 = ConvBNMish(cout, cout, 1)

    def forward(self, x):
        route = self.conv1(x)
        half = torch.split(route, self.out_channels // 2, dim=1)[1]
        a = self.conv2(half)
        b = self.conv3(a)
        y = self.conv4(torch.cat([b, a], dim=1))
        return torch.cat([route, y], dim=1)


class SideUpsample(nn.Module):
    """1x1 conv, BN, LeakyReLU(0.1), then nearest x2."""

    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.upsample = nn.Sequential(
            nn.Sequential(nn.Conv2d(cin, cout, 1, bias=False), nn.BatchNorm2d(cout), nn.LeakyReLU(0.1)),
            nn.Upsample(scale_factor=2, mode="nearest"),
        )

    def forward(self, x):
        return self.upsample(x)


class FCGNet(GraspNet):
    loss_name = "smooth_l1"

    def __init__(self, in_channels: int = 4, channel_size: int = 32, dropout: float = 0.0, body_repeats: int = 5):
        super().__init__()
        C = channel_size
        self.activation = Mish()
        self.up1 = SideUpsample(4 * C, 2 * C)
        self.up2 = SideUpsample(2 * C, C)
        self.up3 = SideUpsample(C, C)  # unused by the published forward pass (see module doc)
        self.resbody1 = CSPBody(4 * C, 2 * C)
        self.body_repeats = body_repeats
        self.conv0 = nn.Conv2d(C, C, 2, padding=1)
        self.conv1 = nn.Conv2d(in_channels, C, 9, padding=4)
        self.bn1 = nn.BatchNorm2d(C)
        self.conv2 = nn.Conv2d(C, 2 * C, 4, stride=2, padding=1)
        self.bn2 = nn.BatchNorm2d(2 * C)
        self.conv3 = nn.Conv2d(2 * C, 4 * C, 4, stride=2, padding=1)
        self.bn3 = nn.BatchNorm2d(4 * C)
        self.res0 = CSPBody(4 * C, 4 * C)  # unused by the published forward pass (see module doc)
        for k in range(1, 6):
            setattr(self, f"res{k}", ResidualBlock(4 * C))
        self.conv4 = nn.ConvTranspose2d(4 * C, 2 * C, 3, stride=2, padding=1, output_padding=1)
        self.bn4 = nn.BatchNorm2d(2 * C)
        self.conv5 = nn.ConvTranspose2d(2 * C, C, 4, stride=2, padding=1, output_padding=1)
        self.bn5 = nn.BatchNorm2d(C)
        self.conv6 = nn.ConvTranspose2d(C, C, 9, padding=4)
        self.heads = Heads(C, kernel_size=2, dropout=dropout)
        for m in self.modules():
            if isinstance(m, (nn.Conv2d, nn.ConvTranspose2d)):
                nn.init.xavier_uniform_(m.weight)

    def bottleneck(self, x):
        act = self.activation
        x = act(self.bn1(self.conv1(x)))
        x = act(self.bn2(self.conv2(x)))
        x = act(self.bn3(self.conv3(x)))
        for _ in range(self.body_repeats):
            x = self.resbody1(x)
        x = self.res1(x)
        skip = x
        x = self.res5(self.res4(self.res3(self.res2(x))))
        return skip + x

    def trunk(self, x):
        x = self.bottleneck(x)
        x = self.activation(self.bn4(self.conv4(x))) + self.up1(x)
        side = self.conv0(self.up2(x))
        x = self.activation(self.bn5(self.conv5(x)))
        return self.conv6(x) + side
