"""Dense geometric labels: complete enough that a good grasp is counted right, strict enough
that a bad one is not."""

import math

import numpy as np
import pytest

from semba.config import ConfigError, GripperConfig
from semba.data import open_dataset
from semba.data.dense_labels import DenseLabelConfig, ObjectGeometry, dense_grasps
from semba.data.splits import split_indices, split_three
from semba.data.synth import SceneGenerator, SynthConfig, write_synth
from semba.grasp import Grasp, angle_difference, is_match

PPM = 1000.0  # pixels per metre in the hand-made scenes


def _box_scene(w_px=40, h_px=24, angle_deg=0.0, blocker=False):
    """A flat box on an empty table, its long axis at angle_deg (screen convention)."""
    H = W = 200
    ys, xs = np.mgrid[0:H, 0:W].astype(np.float64)
    a = math.radians(angle_deg)
    u = (xs - 100) * math.cos(a) - (ys - 100) * math.sin(a)
    v = (xs - 100) * math.sin(a) + (ys - 100) * math.cos(a)
    label = ((np.abs(u) <= w_px / 2) & (np.abs(v) <= h_px / 2)).astype(np.uint8)
    height = np.where(label > 0, 0.03, 0.0)
    if blocker:  # a tall post right beside the box's long side: fingers closing across it hit it
        post = (np.abs(xs - 100) <= 30) & (ys >= 100 + h_px / 2 + 3) & (ys <= 100 + h_px / 2 + 15)
        label[post] = 2
        height[post] = 0.2
    return label, height.astype(np.float32)


def _grasps(label, height, k=1):
    return dense_grasps(label, height, [ObjectGeometry(k, 0.03, 0.03, PPM)], GripperConfig())


def test_box_labels_close_across_its_faces():
    label, height = _box_scene(angle_deg=25.0)
    gs = _grasps(label, height)
    assert len(gs) > 20
    for g in gs:
        # Antipodal on a box: the closing axis is along one of its two axes, within the friction cone.
        off = min(angle_difference(g.angle, math.radians(25.0)), angle_difference(g.angle, math.radians(115.0)))
        assert off <= math.radians(DenseLabelConfig().friction_cone_deg) + 1e-9
        assert label[int(round(g.y)), int(round(g.x))] == 1
    # Across the short side the opening is the side plus the margins; across the long side too.
    short = [g for g in gs if angle_difference(g.angle, math.radians(115.0)) < math.radians(8)]
    assert short and all(24 + 2 * 12 - 3 <= g.width <= 24 + 2 * 24 + 3 for g in short)


def test_blocked_fingers_remove_the_grasps_they_block():
    free = _grasps(*_box_scene())
    blocked = _grasps(*_box_scene(blocker=True))
    across = [g for g in free if angle_difference(g.angle, math.pi / 2) < 0.3]
    across_blocked = [g for g in blocked if angle_difference(g.angle, math.pi / 2) < 0.3]
    assert across and len(across_blocked) < len(across) / 2
    assert any(angle_difference(g.angle, 0.0) < 0.3 for g in blocked)  # the other axis is still free


def test_too_wide_for_the_stroke_has_no_label():
    # 120 mm square at 1000 px/m: wider than the 86 mm stroke along both axes.
    assert _grasps(*_box_scene(w_px=120, h_px=120)) == []


def test_dense_labels_cover_the_annotations():
    gen = SceneGenerator(SynthConfig(mode="single"))
    matched = total = 0
    for i in range(12):
        s = gen.render(5, i)
        assert s.dense and len(s.dense) >= len(s.grasps)
        angles = {round(math.degrees(g.angle)) % 180 for g in s.dense}
        assert len(angles) >= 2
        for g in s.grasps:
            total += 1
            matched += is_match(g, s.dense)
    assert matched / total >= 0.95


def test_label_geometry_is_cornell_like():
    s = SceneGenerator(SynthConfig()).render(2, 0)
    for g in s.grasps + s.dense:
        assert g.height == pytest.approx(0.66 * g.width)


def test_dense_labels_round_trip_the_cornell_layout(tmp_path):
    write_synth(tmp_path, 3, SynthConfig(), seed=4, progress=False)
    ds = open_dataset(tmp_path, "cornell")
    gen = SceneGenerator(SynthConfig())
    for i in range(3):
        a, b = ds[i], gen.render(4, i)
        assert len(a.dense) == len(b.dense)
        assert np.allclose([g.to_rect() for g in a.dense], [g.to_rect() for g in b.dense])
        assert a.labels("annotated") == a.grasps and a.labels("dense") is a.dense


def test_a_dense_label_config_needs_12_angles():
    with pytest.raises(ConfigError, match="12 angles"):
        DenseLabelConfig(angles=8)


def test_poisoned_samples_score_on_their_own_label():
    from semba.data.sample import Sample

    s = Sample("x", np.zeros((4, 4, 3), np.uint8), np.zeros((4, 4), np.float32), [Grasp(1, 1, 0, 2, 1)])
    assert s.labels("dense") == s.grasps  # no dense set: the annotations


def test_validation_split_leaves_the_test_side_alone(synth_clutter):
    ds = open_dataset(synth_clutter)
    tr, va, te = split_three(ds, 0.2, 0.1, seed=7)
    assert te == split_indices(ds, 0.1, 7)[1]
    assert len(va) == round(0.2 * len(ds)) and not (set(tr) & set(va) or set(va) & set(te) or set(tr) & set(te))
    assert sorted(tr + va + te) == list(range(len(ds)))
    assert split_three(ds, 0.2, 0.1, seed=7) == (tr, va, te)


def test_object_wise_validation_keeps_objects_on_one_side():
    from semba.data.sample import MemoryDataset, Sample

    img, dep = np.zeros((4, 4, 3), np.uint8), np.zeros((4, 4), np.float32)
    ds = MemoryDataset([Sample(f"s{i}", img, dep, [Grasp(1, 1, 0, 2, 1)], object_id=f"o{i // 3}") for i in range(30)])
    tr, va, te = split_three(ds, 0.2, 0.2, seed=1, by="object")
    objs = lambda idx: {ds.object_of(i) for i in idx}  # noqa: E731
    assert va and not (objs(va) & objs(tr) or objs(va) & objs(te) or objs(tr) & objs(te))
