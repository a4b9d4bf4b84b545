import math

import numpy as np
import pytest

from semba.config import MapConfig, MetricConfig, PostProcessConfig
from semba.grasp import (
    Grasp,
    draw_target_maps,
    encode_targets,
    find_peaks,
    image_correct,
    iou,
    is_match,
    maps_to_grasps,
    rotate_grasps,
    scale_grasps,
    translate_grasps,
    wrap_angle,
)


def random_grasps(n, seed=0):
    rng = np.random.default_rng(seed)
    return [Grasp(*rng.uniform(20, 200, 2), rng.uniform(-3, 3), rng.uniform(5, 80), rng.uniform(5, 40)) for _ in range(n)]


def test_rect_round_trip():
    for g in random_grasps(200):
        back = Grasp.from_rect(g.to_rect())
        assert back.x == pytest.approx(g.x) and back.y == pytest.approx(g.y)
        assert back.width == pytest.approx(g.width) and back.height == pytest.approx(g.height)
        assert abs(wrap_angle(back.angle - g.angle)) < 1e-9


def test_corner_order_and_screen_angle():
    g = Grasp(100, 100, math.pi / 4, 40, 10)
    r = g.to_rect()
    # Corner 0 -> 1 runs along the closing axis and is as long as the opening.
    assert np.linalg.norm(r[1] - r[0]) == pytest.approx(40)
    assert np.linalg.norm(r[2] - r[1]) == pytest.approx(10)
    d = r[1] - r[0]
    # Counter-clockwise as seen on screen, y down: +45 degrees goes right and up (dy < 0).
    assert d[0] > 0 and d[1] < 0
    assert math.atan2(-d[1], d[0]) == pytest.approx(math.pi / 4)


def test_wrap_angle_interval():
    for a in [-math.pi / 2, math.pi / 2, math.pi, -math.pi, 3.0, -1e-18, 7 * math.pi / 2]:
        w = wrap_angle(a)
        assert -math.pi / 2 <= w < math.pi / 2
        assert math.isclose(math.cos(2 * w), math.cos(2 * a), abs_tol=1e-9)
    arr = wrap_angle(np.linspace(-10, 10, 101))
    assert (arr >= -math.pi / 2).all() and (arr < math.pi / 2).all()


def test_transforms_round_trip():
    gs = random_grasps(30, seed=1)
    c = (111.0, 77.0)
    back = rotate_grasps(rotate_grasps(gs, 0.7, c), -0.7, c)
    back = scale_grasps(scale_grasps(back, 1.7, c), 1 / 1.7, c)
    back = translate_grasps(translate_grasps(back, 5, -3), -5, 3)
    for a, b in zip(gs, back):
        assert np.allclose(a.to_rect(), b.to_rect(), atol=1e-9)


def test_rotation_moves_corners_consistently():
    # Rotating the grasp must rotate its rectangle's corners about the same centre.
    g = Grasp(50, 20, 0.3, 30, 12)
    c = (40.0, 40.0)
    a = 0.9
    rot = rotate_grasps([g], a, c)[0]
    ca, sa = math.cos(a), math.sin(a)
    pts = g.to_rect() - np.array(c)
    turned = np.stack([ca * pts[:, 0] + sa * pts[:, 1], -sa * pts[:, 0] + ca * pts[:, 1]], 1) + np.array(c)
    assert np.allclose(np.sort(turned, 0), np.sort(rot.to_rect(), 0), atol=1e-9)


def test_polygon_iou_known_values():
    a = Grasp(0, 0, 0, 10, 10)
    assert iou(a, a) == pytest.approx(1.0)
    assert iou(a, Grasp(5, 0, 0, 10, 10)) == pytest.approx(50 / 150)
    assert iou(a, Grasp(100, 0, 0, 10, 10)) == 0.0
    # A square rotated by 90 degrees is the same square.
    assert iou(a, Grasp(0, 0, math.pi / 2, 10, 10)) == pytest.approx(1.0)


def test_raster_iou_close_to_polygon_for_large_rectangles():
    for g in random_grasps(20, seed=2):
        big = Grasp(g.x + 300, g.y + 300, g.angle, g.width * 3 + 30, g.height * 3 + 30)
        other = Grasp(big.x + 6, big.y - 4, big.angle + 0.1, big.width, big.height)
        assert iou(big, other, "raster") == pytest.approx(iou(big, other, "polygon"), abs=0.03)
    with pytest.raises(ValueError):
        iou(big, other, "nope")


def test_raster_iou_counts_pixel_centres():
    # 4x4 pixels with centres inside [0, 3] each way; shift by one column: 12 shared of 20.
    a = Grasp(1.5, 1.5, 0, 3, 3)
    b = Grasp(2.5, 1.5, 0, 3, 3)
    assert iou(a, b, "raster") == pytest.approx(12 / 20)


def test_rectangle_metric_thresholds():
    t = Grasp(100, 100, 0.0, 40, 20)
    assert is_match(Grasp(100, 100, math.radians(29), 40, 20), [t])
    assert not is_match(Grasp(100, 100, math.radians(31), 40, 20), [t])
    # Angle difference is taken modulo pi.
    assert is_match(Grasp(100, 100, math.radians(179), 40, 20), [t])
    # IoU must exceed 0.25: a far shift fails, any truth may match.
    far = Grasp(135, 100, 0.0, 40, 20)
    assert not is_match(far, [t])
    assert is_match(far, [t, Grasp(135, 101, 0.0, 40, 20)])
    preds = [far, Grasp(100, 100, 0.0, 40, 20)]
    assert not image_correct(preds, [t])
    assert image_correct(preds, [t], MetricConfig(top_k=2))


def test_target_maps_centre_third():
    g = Grasp(50, 50, 0.0, 60, 20)
    pos, ang, wid = draw_target_maps([g], (100, 100))
    ys, xs = np.nonzero(pos)
    assert xs.min() >= 50 - 10 - 1 and xs.max() <= 50 + 10 + 1  # a third of the 60 px opening
    assert ys.min() >= 40 - 1 and ys.max() <= 60 + 1  # the whole jaw
    assert pos.sum() == pytest.approx(21 * 21, rel=0.1)
    assert np.allclose(wid[pos > 0], 60) and np.allclose(ang[pos > 0], 0)
    y = encode_targets(pos, ang, wid, MapConfig(width_scale_px=150))
    assert y.shape == (4, 100, 100)
    assert np.allclose(y[3][pos > 0], 60 / 150) and np.allclose(y[1][pos > 0], 1.0)
    # Outside the rectangles: no angle (masked, the default) or angle 0 (the published targets).
    assert (y[1][pos == 0] == 0).all() and (y[2][pos == 0] == 0).all()
    pub = encode_targets(pos, ang, wid, MapConfig(masked_angles=False))
    assert (pub[1][pos == 0] == 1).all() and np.array_equal(pub[1][pos > 0], y[1][pos > 0])


def test_maps_round_trip_to_grasps():
    truth = [Grasp(40, 60, 0.6, 45, 22), Grasp(150, 120, -1.0, 30, 15)]
    pos, ang, wid = draw_target_maps(truth, (200, 200))
    y = encode_targets(pos, ang, wid)
    got = maps_to_grasps(*y, cfg=PostProcessConfig(num_grasps=2))
    assert len(got) == 2
    for g in got:
        t = min(truth, key=lambda t: math.hypot(t.x - g.x, t.y - g.y))
        assert math.hypot(t.x - g.x, t.y - g.y) < 3
        assert abs(wrap_angle(t.angle - g.angle)) < 0.05
        assert g.width == pytest.approx(t.width, rel=0.1)
        assert g.height == pytest.approx(g.width / 2)
        assert is_match(g, truth)


def test_peaks_respect_distance_and_threshold():
    q = np.zeros((100, 100))
    q[20, 20] = 1.0
    q[25, 25] = 0.9  # too close to the first
    q[70, 70] = 0.5
    q[80, 10] = 0.1  # below threshold
    peaks = find_peaks(q, min_distance=10, threshold=0.2, num=10)
    assert peaks == [(20, 20), (70, 70)]
    nothing = PostProcessConfig(fallback_to_max=False)  # the published behaviour
    assert maps_to_grasps(np.zeros((50, 50)), np.ones((50, 50)), np.zeros((50, 50)), np.zeros((50, 50)), nothing) == []
    fb = maps_to_grasps(np.zeros((50, 50)), np.ones((50, 50)), np.zeros((50, 50)), np.zeros((50, 50)),
                        PostProcessConfig(fallback_to_max=True))
    assert len(fb) == 1


def test_bad_grasp_values_rejected():
    with pytest.raises(ValueError):
        Grasp(float("nan"), 0, 0, 1, 1)
    with pytest.raises(ValueError):
        Grasp(0, 0, 0, -1, 1)
    with pytest.raises(ValueError):
        Grasp.from_rect(np.zeros((3, 2)))


def test_batch_rect_readers_equal_the_one_by_one_ones():
    from semba.data.label_checks import rect_problems
    from semba.grasp.geometry import grasps_from_rects

    rng = np.random.default_rng(5)
    rects = np.array([g.to_rect() for g in random_grasps(300, seed=5)])
    rects[::7] += rng.normal(0, 4, (len(rects[::7]), 4, 2))  # some skewed, some still rectangles
    rects[3, 2] = np.nan
    rects[5] = 10.0  # degenerate
    rects[11, 1] = 1e9  # far
    one_by_one = [Grasp.from_rect(r) if np.isfinite(r).all() else None for r in rects]
    assert grasps_from_rects(rects) == one_by_one  # the same floats, bit for bit
    reasons = rect_problems(rects)
    assert reasons[5].startswith("degenerate") and reasons[11].startswith("corner beyond")
    assert any(r == "not a rectangle (opposite sides differ)" for r in reasons[::7])
    assert sum(r is None for r in reasons) >= 250
