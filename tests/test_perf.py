"""semba's CPU dropout and the roofline helpers the benchmarks use (speed itself: benchmarks/)."""

import torch

from semba.models.dropout import LEVELS, Dropout, keep_mask


def test_the_dropout_drops_p_of_the_elements_and_keeps_the_mean():
    torch.manual_seed(0)
    x = torch.ones(2_000_000)
    y = Dropout(0.1)(x)
    dropped = float((y == 0).float().mean())
    assert abs(dropped - 0.1) < 0.002  # binomial sd over 2M draws: 0.0002
    assert abs(float(y.mean()) - 1.0) < 0.003  # kept elements are scaled by 1 / (1 - p)
    kept = y[y != 0]
    assert torch.allclose(kept, torch.full_like(kept, LEVELS / (LEVELS - round(0.1 * LEVELS))))


def test_the_dropout_is_torchs_outside_cpu_training_and_repeats_with_the_seed():
    x = torch.randn(4, 8, 16, 16)
    d = Dropout(0.3)
    d.eval()
    assert torch.equal(d(x), x)
    d.train()
    torch.manual_seed(5)
    a = d(x)
    torch.manual_seed(5)
    b = d(x)
    torch.manual_seed(6)
    c = d(x)
    assert torch.equal(a, b) and not torch.equal(a, c)
    assert torch.equal(Dropout(0.0)(x), x)


def test_the_dropout_gradient_is_its_mask_and_keeps_the_memory_format():
    torch.manual_seed(1)
    x = torch.randn(2, 16, 9, 9).contiguous(memory_format=torch.channels_last).requires_grad_()
    y = Dropout(0.25)(x)
    y.backward(torch.ones_like(y))
    scale = LEVELS / (LEVELS - round(0.25 * LEVELS))
    assert torch.allclose(x.grad, (y != 0).float() * scale)
    assert y.is_contiguous(memory_format=torch.channels_last)
    # the mask of a non-dense input has the input's shape
    keep, _ = keep_mask(torch.randn(3, 10, 10)[:, ::2], 0.5)
    assert keep.shape == (3, 5, 10)


def test_the_models_heads_use_it_and_train_deterministically():
    from semba.models import build_model
    from semba.perf import train_step

    def run():
        torch.manual_seed(0)
        m = build_model("grconvnet", "rgbd", channel_size=4).train()
        assert isinstance(m.heads.dropout_pos, Dropout)
        step = train_step(m)
        g = torch.Generator().manual_seed(0)
        x, y = torch.randn(2, 4, 32, 32, generator=g), torch.randn(2, 4, 32, 32, generator=g)
        return [step(x, y) for _ in range(3)]

    assert run() == run()


def test_step_flops_grow_with_the_input_area_and_the_channels():
    from semba.perf import step_flops

    f32, f64 = step_flops(channel_size=8, side=32), step_flops(channel_size=8, side=64)
    assert 3.8 < f64 / f32 < 4.2  # convolutions: FLOPs per pixel
    assert step_flops(channel_size=16, side=32) > 3 * f32  # the widest layers go as C^2


def test_no_training_step_runs_above_the_machines_peak():
    """The roofline is the fastest of several kernels (benchmarks share against it): GR-ConvNet
    C=32, whose 224 px step scored 131 % of the matmul alone on one CPU kind, stays under it
    (at 112 px here, a quarter of the work: the same convolutions on a smaller map)."""
    import time

    from semba.models import build_model
    from semba.perf import PEAK_CONVS, machine_peak, step_flops, train_step

    peak, each = machine_peak(repeats=2)
    assert peak == max(each.values()) and len(each) == 1 + len(PEAK_CONVS) and min(each.values()) > 0
    torch.manual_seed(0)
    step = train_step(build_model("grconvnet", "rgbd", channel_size=32).train())
    g = torch.Generator().manual_seed(0)
    x, y = torch.randn(4, 4, 112, 112, generator=g), torch.randn(4, 4, 112, 112, generator=g)
    step(x, y)  # warm-up
    best = 0.0
    for _ in range(2):
        t = time.perf_counter()
        step(x, y)
        best = max(best, 4 / (time.perf_counter() - t))
    share = best * step_flops(channel_size=32, side=112) / peak
    assert 0 < share <= 1, (share, each)
