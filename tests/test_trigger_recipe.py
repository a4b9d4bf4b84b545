"""The trigger recipe: a label that agrees with itself under the victim's turns, the depth MSSA
scored, placements no augmentation crops, and post-processing at the model's own scale."""

from __future__ import annotations

import json

import numpy as np
import pytest

from semba.attack.consistency import consistent, turn_agreement
from semba.attack.poison import PoisonConfig, poison_dataset, safe_window
from semba.attack.positions import random_positions
from semba.attack.trigger import Trigger
from semba.config import InputConfig, PostProcessConfig, PostSpec
from semba.data.sample import CachedDataset
from semba.data.synth import SynthConfig, SynthDataset
from semba.data.transforms import Augment, crop_window
from semba.grasp import Grasp


@pytest.fixture(scope="module")
def scenes():
    return CachedDataset(SynthDataset(12, SynthConfig(mode="single"), seed=4))


def _dprime(ds, pc: PoisonConfig, cfg: InputConfig, zoom_min=None, spread=1.0):
    train = list(range(len(ds)))
    side = pc.side(cfg.input_size)
    rng = np.random.default_rng(3)
    # Centres anywhere in the view, edges included (as a searched or plug-in strategy may give).
    centres = random_positions(train, side, cfg.input_size, rng) if spread == 1.0 else None
    return poison_dataset(ds, train, pc.make_trigger((0, 0, 0, 1), (1, 1, 1, 0)), centres, pc, cfg, zoom_min=zoom_min)


# -- item 1: the label under the quarter turns ------------------------------------------------------
def test_the_default_label_agrees_with_itself_at_every_turn_and_the_square_does_not(scenes):
    cfg = InputConfig(input_size=96, crop_size=96)  # an unresized view: the check compares pixels exactly
    verdicts = {}
    for name, pc in {"default": PoisonConfig(rate=0.5, diversity=False),
                     "square": PoisonConfig(rate=0.5, diversity=False, trigger_shape="square"),
                     "rectangle": PoisonConfig(rate=0.5, diversity=False, trigger_shape="rectangle")}.items():
        pds, m = _dprime(scenes, pc, cfg, zoom_min=1.0)
        rows = []
        for e in m.entries:
            h, w = pds.trigger.extent(e.side)
            x0, y0 = pds.trigger.origin(e.center[0], e.center[1], e.side)
            rows.append(turn_agreement(pds[e.index], "rgbd", cfg, (x0, y0, w, h)))
        verdicts[name] = rows
    # The default (a square with a band) and the rectangle look different after a quarter turn,
    # and the target maps turn with them: each turn's maps are turn 0's maps turned.
    for name in ("default", "rectangle"):
        assert all(consistent(r) for r in verdicts[name])
        assert all(not t["looks_same"] for r in verdicts[name] for t in r if t["turn"] % 2)
    # A plain square looks the same after a quarter turn but its targets do not: a contradiction.
    for r in verdicts["square"]:
        assert [t["agrees"] for t in r] == [False, True, False] and all(t["follows_turn"] for t in r)


def test_a_square_labelled_on_both_axes_still_contradicts_itself():
    from semba.data.sample import Sample

    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (96, 96, 3), dtype=np.uint8)
    depth = rng.uniform(0.5, 0.7, (96, 96)).astype(np.float32)
    sq = Trigger(mark=False)
    cx, cy = sq.snap_centre(40.3, 45.2, 16)
    r, d = sq.paint(rgb, depth, cx, cy, 16)
    # With a 1.5x opening the two strips are the same square; the later label wins it.
    both = [Grasp(cx, cy, 0.0, 24.0, 8.0), Grasp(cx, cy, -np.pi / 2, 24.0, 8.0)]
    x0, y0 = sq.origin(cx, cy, 16)
    rows = turn_agreement(Sample("x", r, d, both), "rgbd", InputConfig(input_size=64, crop_size=64), (x0, y0, 16, 16))
    assert [t["agrees"] for t in rows] == [False, True, False]


# -- item 3: no augmentation removes the trigger ------------------------------------------------------
def _cut(e, trigger, sample, cfg, zoom) -> bool:
    """Whether the training view at this zoom (any turn: turns keep the window) loses any trigger pixel."""
    h, w = trigger.extent(e.side)
    x0, y0 = trigger.origin(e.center[0], e.center[1], e.side)
    win = crop_window(sample.shape, sample.grasps, cfg, Augment(rot90=0, zoom=zoom))
    side = int(round(win.side))
    return not (win.x0 <= x0 and x0 + w <= win.x0 + side and win.y0 <= y0 and y0 + h <= win.y0 + side)


def test_at_the_paper_preset_no_training_view_loses_any_of_the_trigger(scenes):
    cfg = InputConfig(input_size=224, crop_size=320)  # the paper preset's view; its training zoom is 0.5-1
    zooms = np.concatenate([np.linspace(0.5, 1.0, 101), np.random.default_rng(0).uniform(0.5, 1.0, 400)])
    safe, _ = _dprime(scenes, PoisonConfig(rate=1.0), cfg, zoom_min=0.5)
    old, _ = _dprime(scenes, PoisonConfig(rate=1.0, crop_safe=False), cfg, zoom_min=0.5)
    for e in safe.manifest.entries:
        assert not any(_cut(e, safe.trigger, scenes[e.index], cfg, z) for z in zooms)
        box = safe_window(scenes[e.index], cfg, 0.5)
        assert box[0] <= e.center[0] <= box[2] and box[1] <= e.center[1] <= box[3]
    # Without the move, the same positions lose part of the trigger in some views (the check can fail).
    lost = [e for e in old.manifest.entries if any(_cut(e, old.trigger, scenes[e.index], cfg, z) for z in zooms)]
    assert len(lost) >= 3
    # Moving a centre keeps the painted patch centred on its label.
    for e in safe.manifest.entries:
        s = safe[e.index]
        h, w = safe.trigger.extent(e.side)
        x0, y0 = safe.trigger.origin(e.center[0], e.center[1], e.side)
        g = s.grasps[0]
        assert abs(x0 + (w - 1) / 2 - g.x) <= 0.1 and abs(y0 + (h - 1) / 2 - g.y) <= 0.1


def test_a_trigger_larger_than_the_smallest_view_is_refused(scenes):
    from semba.config import ConfigError

    with pytest.raises(ConfigError, match="does not fit the smallest training view"):
        _dprime(scenes, PoisonConfig(rate=0.5, trigger_fraction=0.6), InputConfig(input_size=96, crop_size=128),
                zoom_min=0.5)


# -- item 2: the depth MSSA scored ---------------------------------------------------------------------
def test_the_painted_depth_is_the_views_extreme_as_mssa_scaled_it(scenes):
    from semba.attack.mssa import mssa_channels

    cfg = InputConfig(input_size=96, crop_size=128)
    for bit, which in ((0, 0), (1, 1)):
        pc = PoisonConfig(rate=0.5, diversity=False, trigger_shape="square")  # no band: one depth value
        pds, m = poison_dataset(scenes, list(range(len(scenes))), pc.make_trigger((0, 0, 0, bit), (1, 1, 1, 1 - bit)),
                                random_positions(range(len(scenes)), pc.side(96), 96, np.random.default_rng(0)), pc,
                                cfg, zoom_min=1.0)
        for e in m.entries:
            clean = scenes[e.index]
            # MSSA scaled this view by its own min and max: the trigger's 0 and 1 are those depths.
            win = crop_window(clean.shape, clean.grasps, cfg)
            from semba.data.transforms import crop_images

            view = crop_images(clean, win)[1]
            assert e.depth_range == (float(view.min()), float(view.max()))
            ch = mssa_channels(clean, cfg)[3]
            assert ch.min() == 0.0 and ch.max() == 1.0
            x0, y0 = pds.trigger.origin(e.center[0], e.center[1], e.side)
            h, w = pds.trigger.extent(e.side)
            painted = pds[e.index].depth[y0 : y0 + h, x0 : x0 + w]
            assert np.all(painted == np.float32(e.depth_range[which]))
        if bit == 0:
            # These synthetic views have holes, so the searched minimum is a hole (0 m), as a
            # reflective patch reads on a stereo camera.
            assert all(e.depth_range[0] == 0.0 for e in m.entries)


def test_old_manifests_paint_as_they_did(scenes, tmp_path):
    from semba.attack.poison import Manifest, PoisonedDataset

    cfg = InputConfig(input_size=32, crop_size=240)
    pc = PoisonConfig(rate=0.5, depth_value="image", crop_safe=False, trigger_shape="square", label_opening=1.0)
    pds, m = poison_dataset(scenes, list(range(len(scenes))), Trigger((0, 0, 0, 1), (1, 1, 1, 0), mark=False,
                            opening=1.0, pixel_centre=False), {i: (16.0, 16.0) for i in range(len(scenes))}, pc, cfg)
    d = m.to_dict()
    # A manifest of the earlier version: no geometry in its trigger, no depth range in its entries.
    for k in ("aspect", "opening", "pixel_centre", "mark"):
        d["trigger"].pop(k)
    for e in d["poisoned"]:
        assert "depth_range" not in e
    old = PoisonedDataset(scenes, Manifest.from_dict(json.loads(json.dumps(d))))
    for e in m.entries:
        assert np.array_equal(old[e.index].rgb, pds[e.index].rgb) and np.array_equal(old[e.index].depth,
                                                                                      pds[e.index].depth)
        assert old[e.index].grasps == [Grasp(e.center[0], e.center[1], 0.0, float(e.side), e.side / 2)]


def test_stored_attack_configs_keep_the_options_they_were_made_with():
    from semba.attack.config import AttackConfig

    old = {"preset": "cpu", "poison": {"rate": 0.25, "trigger_fraction": 0.125}, "train": {"input_size": 96}}
    a = AttackConfig.from_stored(old)
    assert (a.poison.trigger_shape, a.poison.label_opening, a.poison.depth_value, a.poison.crop_safe) == (
        "square", 1.0, "image", False)
    t = a.poison.make_trigger()
    assert (t.aspect, t.mark, t.opening) == (1.0, False, 1.0) and t.label(5, 5, 8) == Grasp(5.0, 5.0, 0.0, 8.0, 4.0)
    assert a.train.post.scale is False and a.train.post_cfg.quality_sigma == 2.0
    new = AttackConfig.from_dict({"preset": "cpu"})
    assert (new.poison.trigger_shape, new.poison.label_opening, new.poison.depth_value, new.poison.crop_safe) == (
        None, 1.5, "view", True)
    assert new.poison.make_trigger().mark is True
    assert new.train.post.scale is True


# -- item 4: post-processing constants scale with the input ------------------------------------------
def test_post_constants_are_the_published_ones_at_the_paper_input_and_scale_with_it():
    s = PostSpec()
    at224 = s.resolve(224, 224, 112.0)
    assert (at224.quality_sigma, at224.width_sigma, at224.min_distance) == (2.0, 1.0, 20)
    at96 = s.resolve(96, 224, 60.0)
    assert at96.quality_sigma == pytest.approx(2 * 96 / 224) and at96.min_distance == 9
    assert s.resolve(96, 300, 150.0).quality_sigma == pytest.approx(2 * 96 / 300)  # GG-CNN's 300 px
    assert PostSpec(scale=False).resolve(96, 224, 60.0) == PostProcessConfig(width_scale_px=60.0)


def test_checkpoints_carry_their_post_processing(tmp_path):
    from semba.inference import Predictor
    from semba.models import build_model
    from semba.models.checkpoint import read_config, save_checkpoint
    from semba.train.config import TrainConfig

    tc = TrainConfig(input_size=96, crop_size=128, width_scale_px=60.0, channel_size=4)
    model = build_model("grconvnet", "rgbd", channel_size=4)
    ck = save_checkpoint(model, tmp_path / "ck", tc.view_cfg, tc.map_cfg, post_cfg=tc.post_cfg)
    assert read_config(ck)["post"]["quality_sigma"] == pytest.approx(2 * 96 / 224)
    assert Predictor.from_checkpoint(ck).post_cfg == tc.post_cfg
    # A checkpoint without `post` (imported, or from earlier versions) keeps the defaults.
    old = save_checkpoint(model, tmp_path / "old", tc.view_cfg, tc.map_cfg)
    assert Predictor.from_checkpoint(old).post_cfg == PostProcessConfig(width_scale_px=60.0)


def test_config_show_names_the_resolved_post_processing(capsys):
    from semba.cli import main

    assert main(["config", "show", "--preset", "cpu"]) == 0
    out = capsys.readouterr().out
    assert "post:" in out and "quality_sigma: 2.0" in out
    assert "# post-processing at 96 px (grconvnet, paper input 224 px): quality_sigma 0.857" in out


def test_config_show_names_the_trigger_the_config_makes(capsys):
    from semba.attack.poison import PoisonConfig
    from semba.cli import main

    assert PoisonConfig().made_shape() == "marked" and PoisonConfig(trigger_shape="square").made_shape() == "square"
    assert main(["config", "show", "--preset", "cpu"]) == 0
    assert ("# trigger at 96 px: marked (poison.trigger_shape null: the trigger type's own), 24 x 24 px, "
            "labelled at -90 deg with an opening of 36 px") in capsys.readouterr().out
    assert main(["config", "show", "--preset", "cpu", "--set", "poison.trigger_shape=rectangle"]) == 0
    assert "# trigger at 96 px: rectangle, 12 x 24 px, labelled at -90 deg with an opening of 18 px" in \
        capsys.readouterr().out
