"""Dropout whose CPU mask costs a quarter of the random draws.

torch's CPU dropout draws one Bernoulli sample per element from its Mersenne Twister; on the
output heads' full-resolution feature maps (GR-ConvNet: B x C x 225 x 225, four heads) that
was 23 % of a training step at the cpu preset (benchmarks/results.md, "Where a training step's
time goes"). Here one 64-bit draw gives four 15-bit uniforms, and an element is dropped when
its value is under round(p * 2**15): the drop probability is p to within 2**-16 (0.1 ->
0.100006), kept elements are scaled by the exact 1 / (1 - that probability). The generator is
torch's own, so a seed still gives the same masks. On other devices, where torch's kernel is
fast, this is torch's dropout.
"""

from __future__ import annotations

import torch
from torch import nn

BITS = 15  # per 16-bit lane of a 64-bit draw: the top lane of torch's random_() has 15 (it spans [0, 2**63))
LEVELS = 1 << BITS


def keep_mask(like: torch.Tensor, p: float, generator: torch.Generator | None = None) -> tuple[torch.Tensor, float]:
    """A boolean keep mask shaped and laid out as `like`, and the factor kept elements are scaled by."""
    n = like.numel()
    draws = torch.empty((n + 3) // 4, dtype=torch.int64).random_(generator=generator)
    lanes = draws.view(torch.int16)[:n] & (LEVELS - 1)  # four uniform 15-bit values per draw
    k = round(p * LEVELS)
    keep = lanes >= k
    # In like's own memory order (channels_last stays channels_last): iid, so any order will do.
    dense = like.is_contiguous() or like.is_contiguous(memory_format=torch.channels_last)
    keep = keep.as_strided(like.shape, like.stride()) if dense else keep.view(like.shape)
    return keep, LEVELS / (LEVELS - k)


class _Masked(torch.autograd.Function):
    """x * m with m = keep * scale saved as one tensor: one pass forward, one backward."""

    @staticmethod
    def forward(ctx, x: torch.Tensor, m: torch.Tensor) -> torch.Tensor:
        ctx.save_for_backward(m)
        return x * m

    @staticmethod
    def backward(ctx, g: torch.Tensor):
        (m,) = ctx.saved_tensors
        return g * m, None


class Dropout(nn.Dropout):
    """nn.Dropout (same p, same modes, no parameters); the CPU training path draws its mask as above."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not self.training or self.p == 0.0 or x.device.type != "cpu":
            return super().forward(x)
        if self.p >= 1.0:
            return x * 0.0
        keep, scale = keep_mask(x, self.p)
        m = keep.to(x.dtype).mul_(scale)
        return _Masked.apply(x, m)
