import numpy as np
import pytest

from semba.config import ConfigError, InputConfig
from semba.data import open_dataset
from semba.data.splits import split_indices
from semba.data.synth import SynthConfig, SynthDataset
from semba.data.torch_dataset import GraspTorchDataset
from semba.data.transforms import Augment, crop_window, prepare


@pytest.fixture(scope="module")
def scenes():
    return SynthDataset(12, SynthConfig(mode="clutter"), seed=11)


@pytest.mark.parametrize("modality,channels", [("rgbd", 4), ("rgb", 3), ("d", 1)])
def test_modalities_and_normalisation(scenes, modality, channels):
    p = prepare(scenes[0], modality, InputConfig(input_size=96, crop_size=320))
    assert p.x.shape == (channels, 96, 96) and p.x.dtype == np.float32
    assert p.y.shape == (4, 96, 96)
    if modality in ("rgbd", "d"):
        d = p.x[0]
        assert d.min() >= -1 and d.max() <= 1 and abs(float(d.mean())) < 0.05  # clip(d - mean)
    if modality in ("rgbd", "rgb"):
        rgb = p.x[-3:]
        assert abs(float(rgb.mean())) < 1e-5 and rgb.max() - rgb.min() <= 1.0 + 1e-6


def test_depth_first_channel_order(scenes):
    s = scenes[1]
    x = prepare(s, "rgbd", InputConfig(input_size=64, crop_size=320)).x
    xd = prepare(s, "d", InputConfig(input_size=64, crop_size=320)).x
    xr = prepare(s, "rgb", InputConfig(input_size=64, crop_size=320)).x
    assert np.array_equal(x[0], xd[0]) and np.array_equal(x[1:], xr)


def test_augmentation_keeps_labels_on_their_pixels(scenes):
    cfg = InputConfig(input_size=128, crop_size=320)
    s = scenes[2]
    for k in range(4):
        for zoom in (1.0, 0.6):
            p = prepare(s, "rgbd", cfg, Augment(rot90=k, zoom=zoom))
            inside = [g for g in p.grasps if 2 <= g.x < 126 and 2 <= g.y < 126]
            assert inside
            hits = [p.y[0, int(round(g.y)), int(round(g.x))] for g in inside]
            assert np.mean(hits) > 0.9  # the quality target sits under each transformed label
            # The label's object is under its centre in the transformed depth, too.
            base = prepare(s, "rgbd", cfg, Augment(0, zoom))
            assert np.allclose(np.rot90(base.x, k, axes=(1, 2)), p.x, atol=1e-6)


def test_crop_window_round_trip(scenes):
    s = scenes[3]
    win = crop_window(s.shape, s.grasps, InputConfig(input_size=100, crop_size=300), Augment(rot90=3, zoom=0.7))
    back = win.to_source(win.to_input(s.grasps))
    for a, b in zip(s.grasps, back):
        assert np.allclose(a.to_rect(), b.to_rect(), atol=1e-6)


def test_label_centred_crop_follows_labels(cornell_dir):
    ds = open_dataset(cornell_dir)
    s = ds[0]
    c = crop_window(s.shape, s.grasps, InputConfig(crop="center"))
    lab = crop_window(s.shape, s.grasps, InputConfig(crop="label"))
    cx = np.mean([g.x for g in s.grasps])
    assert c.x0 == int((640 - 1) / 2 - 112)
    assert lab.x0 == int(cx) - 112


def test_torch_dataset_is_seeded(scenes):
    a = GraspTorchDataset(scenes, [0, 1, 2], "rgbd", InputConfig(64, 320), augment=True, seed=5)
    b = GraspTorchDataset(scenes, [0, 1, 2], "rgbd", InputConfig(64, 320), augment=True, seed=5)
    assert all(np.array_equal(a[k][0].numpy(), b[k][0].numpy()) for k in range(3))
    augs = set()
    for e in range(6):
        a.set_epoch(e)
        augs.add(a.augmentation(0))
    assert len(augs) > 1  # the draw changes with the epoch
    x, y, i = a[1]
    assert i == 1 and tuple(x.shape) == (4, 64, 64) and tuple(y.shape) == (4, 64, 64)


def test_splits(scenes):
    tr, te = split_indices(scenes, 0.25, seed=1)
    assert sorted(tr + te) == list(range(12)) and len(te) == 3
    assert split_indices(scenes, 0.25, seed=1) == (tr, te)
    assert split_indices(scenes, 0.25, seed=2) != (tr, te)
    otr, ote = split_indices(scenes, 0.25, seed=1, by="object")
    assert not {scenes.object_of(i) for i in otr} & {scenes.object_of(i) for i in ote}
    with pytest.raises(ConfigError):
        split_indices(scenes, 1.5)


def test_object_split_needs_ids(cornell_dir):
    with pytest.raises(ConfigError, match="object ids"):
        split_indices(open_dataset(cornell_dir), 0.2, by="object")


def test_input_config_checks():
    with pytest.raises(ConfigError, match="crop"):
        InputConfig(crop="random")
    with pytest.raises(ConfigError, match="zoom"):
        InputConfig(zoom_range=(0.0, 1.0))
