import functools
import json
import re
from pathlib import Path

import numpy as np
import pytest

from semba.attack.metrics import average_a_acc, trigger_hits
from semba.attack.mssa import (
    Accumulator,
    candidates,
    mssa,
    mssa_channels,
    oracle_scores,
    result_from_sums,
    scores_from_sums,
)
from semba.attack.poison import PoisonConfig, poison_dataset, triggered_testset, view_depth_range, write_poisoned
from semba.attack.positions import clamp_centre, random_positions, static_positions
from semba.attack.trigger import LEGACY_GEOMETRY, Trigger, trigger_from_dict
from semba.config import ConfigError, InputConfig
from semba.data import MemoryDataset, Sample, open_dataset
from semba.data.sample import CachedDataset
from semba.data.synth import SynthConfig, SynthDataset
from semba.data.transforms import crop_window
from semba.grasp import Grasp

ICFG = InputConfig(input_size=32, crop_size=240)


@pytest.fixture(scope="module")
def scenes():
    return CachedDataset(SynthDataset(20, SynthConfig(mode="clutter"), seed=21))  # rendered once, read by many tests


def test_candidate_bits_follow_channel_order():
    V = candidates(4)
    assert V.shape == (16, 4)
    assert V[1].tolist() == [0, 0, 0, 1]  # d = 1: black RGB with maximum depth
    assert V[8].tolist() == [1, 0, 0, 0] and V[15].tolist() == [1, 1, 1, 1]


@pytest.mark.parametrize("method", ["literal", "zscore"])
def test_streaming_mssa_equals_the_direct_loop(scenes, method):
    icfg = InputConfig(input_size=6, crop_size=240)
    imgs = [mssa_channels(scenes[i], icfg) for i in range(7)]
    acc = Accumulator()
    for x in imgs:
        acc.add(x)
    fast = scores_from_sums(acc.n, acc.s, acc.s2, method)
    slow = oracle_scores(imgs, method)
    assert fast.shape == (16, 6, 6)
    assert np.allclose(fast, slow, rtol=1e-6, atol=1e-9)
    res = mssa(scenes, list(range(7)), icfg, method)
    assert np.allclose(res.scores, slow, rtol=1e-6, atol=1e-9)
    flat = np.argmax(slow)
    d, j, k = np.unravel_index(flat, slow.shape)
    assert res.shortcut_index == d and res.shortcut_pixel == (k, j)
    assert res.longcut_index == int(np.unravel_index(np.argmin(slow), slow.shape)[0])


def test_accumulator_memory_does_not_grow():
    acc = Accumulator()
    for _ in range(50):
        acc.add(np.random.default_rng(0).random((4, 8, 8)))
    assert acc.s.shape == (4, 8, 8) and acc.n == 50
    with pytest.raises(ConfigError):
        acc.add(np.zeros((4, 9, 9)))


def test_mssa_finds_a_planted_rare_value():
    # Mid-grey scenes with mid-range depth everywhere, except one pixel in every image that
    # holds pure blue at the nearest depth: the most deviating value there is its opposite,
    # and the rarest corner overall is the one furthest from everything seen.
    rng = np.random.default_rng(0)
    samples = []
    for i in range(12):
        rgb = np.full((32, 32, 3), 128, np.uint8) + rng.integers(-20, 20, (32, 32, 3)).astype(np.uint8)
        depth = np.full((32, 32), 0.8, np.float32) + rng.uniform(-0.01, 0.01, (32, 32)).astype(np.float32)
        depth[0, 0], depth[31, 31] = 0.7, 0.9  # fixes min and max
        rgb[10:22, 10:22] = (255, 255, 0)  # a yellow patch on top of a raised object ...
        depth[10:22, 10:22] = 0.7
        samples.append(Sample(f"s{i}", rgb, depth, [Grasp(16, 16, 0, 8, 4)]))
    res = mssa(MemoryDataset(samples), cfg=InputConfig(input_size=32, crop_size=32))
    # ... so at the patch the value furthest from yellow-and-near is blue-and-far: (0, 0, 1, 1).
    assert res.shortcut == (0, 0, 1, 1)
    x, y = res.shortcut_pixel
    assert 10 <= x < 22 and 10 <= y < 22
    assert res.to_dict()["shortcut_raw"] == {"rgb": [0, 0, 255], "depth": "max"}


def test_mssa_cli_json(synth_clutter, capsys):
    from semba.cli import main

    assert main(["mssa", "--dataset", str(synth_clutter), "--input-size", "32",
                 "--crop-size", "240", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["shortcut"]) == 4 and set(out["shortcut"]) <= {0, 1}
    assert len(out["longcut"]) == 4 and len(out["shortcut_pixel"]) == 2


# -- trigger ----------------------------------------------------------------------------------
def test_trigger_paints_raw_values():
    rgb = np.full((40, 40, 3), 100, np.uint8)
    depth = np.linspace(0.5, 0.9, 1600, dtype=np.float32).reshape(40, 40)
    # The square of earlier versions, placed as they placed it (origin round(c - side / 2)).
    Legacy = functools.partial(Trigger, mark=False, pixel_centre=False)
    t = Legacy((1, 0, 1, 1), (0, 1, 0, 0), cells=((0, 0),))
    r2, d2 = t.paint(rgb, depth, 20, 20, 8)
    assert (r2[16:24, 18:24] == [255, 0, 255]).all()
    assert np.allclose(d2[18:24, 18:24], depth.max())
    assert (r2[16:18, 16:18] == [0, 255, 0]).all() and np.allclose(d2[16:18, 16:18], depth.min())  # longcut cell
    assert (r2[:16] == 100).all() and np.array_equal(d2[:16], depth[:16])
    assert (rgb == 100).all()  # inputs untouched
    hole = Legacy((0, 0, 0, 0), depth_mode="hole")
    _, d3 = hole.paint(rgb, depth, 20, 20, 8)
    assert (d3[16:24, 16:24] == 0).all()
    rgb_only = Legacy((1, 1, 1, 0), modality="rgb")
    r4, d4 = rgb_only.paint(rgb, depth, 20, 20, 8)
    assert np.array_equal(d4, depth) and (r4[16:24, 16:24] == 255).all()
    d_only = Legacy((1, 1, 1, 0), modality="depth")
    r5, d5 = d_only.paint(rgb, depth, 20, 20, 8)
    assert np.array_equal(r5, rgb) and np.allclose(d5[16:24, 16:24], depth.min())


def test_the_rectangle_is_centred_on_its_label_and_grasped_across_its_short_side():
    rgb = np.full((60, 60, 3), 100, np.uint8)
    depth = np.full((60, 60), 0.6, np.float32)
    t = Trigger((0, 0, 0, 0), (1, 1, 1, 1), aspect=0.5, mark=False)  # a 1:2 rectangle
    assert t.extent(16) == (8, 16) and t.oriented
    for cx, cy in ((30.3, 21.8), (17.5, 40.0), (25.0, 25.5)):
        x, y = t.snap_centre(cx, cy, 16)
        assert abs(x - cx) <= 0.5 and abs(y - cy) <= 0.5
        r, _ = t.paint(rgb, depth, x, y, 16, depth_range=(0.0, 0.7))
        rows, cols = np.nonzero((r == 0).all(axis=2))
        assert (np.ptp(rows) + 1, np.ptp(cols) + 1) == (8, 16)
        g = t.label(x, y, 16)
        # The painted centre is the label's (SPEC 6; earlier versions were half a pixel up-left).
        assert abs(cols.mean() - g.x) <= 0.1 and abs(rows.mean() - g.y) <= 0.1
    # Across the short side (closing axis along y), opening 1.5x what it closes on.
    assert g.angle == pytest.approx(-np.pi / 2) and g.width == pytest.approx(1.5 * 8) and g.height == 8
    # The depth pattern stands for the range it is given: 0 -> the view's minimum (here a hole).
    _, d = t.paint(rgb, depth, 30, 30, 16, depth_range=(0.0, 0.7))
    x0, y0 = t.origin(30, 30, 16)
    assert (x0, y0) == (23, 27) and (d[y0 : y0 + 8, x0 : x0 + 16] == 0).all() and (d == 0).sum() == 8 * 16
    legacy = trigger_from_dict({"type": "mtg", "shortcut": [0, 0, 0, 1]})
    assert {k: getattr(legacy, k) for k in LEGACY_GEOMETRY} == LEGACY_GEOMETRY
    assert legacy.label(10, 10, 8) == Grasp(10.0, 10.0, 0.0, 8.0, 4.0)  # what old manifests label


def test_the_default_is_a_square_with_a_band_labelled_across_it():
    m = Trigger((0, 0, 0, 1), (1, 1, 1, 0))
    bits = m.bit_map(8)
    assert m.oriented and m.mark and bits.shape == (8, 8, 4)
    assert (bits[3:5] == (1, 1, 1, 0)).all() and (bits[:3] == (0, 0, 0, 1)).all() and (bits[5:] == (0, 0, 0, 1)).all()
    g = m.label(10, 10, 8)
    assert g.angle == pytest.approx(-np.pi / 2) and g.width == pytest.approx(12.0) and g.height == 4.0
    assert not Trigger(mark=False).oriented and Trigger(mark=False).label(0, 0, 8).angle == 0.0
    assert PoisonConfig().make_trigger() == Trigger(opening=1.5)  # the config's default makes this one


def test_longcut_cell_statistics():
    rng = np.random.default_rng(0)
    base = Trigger((0, 0, 0, 1), (1, 1, 1, 0))
    n = 20000
    counts = np.bincount([len(Trigger.with_diversity(base, rng).cells) for _ in range(n)], minlength=3) / n
    # Twice, with probability 0.5, one of 16 cells: P(0) = 1/4, P(2) = 1/4 * 15/16, P(1) = the rest.
    assert counts[0] == pytest.approx(0.25, abs=0.015)
    assert counts[2] == pytest.approx(0.25 * 15 / 16, abs=0.015)
    assert counts[1] == pytest.approx(1 - 0.25 - 0.25 * 15 / 16, abs=0.015)


def test_trigger_checks_and_drawing(tmp_path):
    with pytest.raises(ConfigError):
        Trigger((0, 0, 2, 1))
    with pytest.raises(ConfigError):
        Trigger((0, 0, 0, 1), cells=((4, 0),))
    t = Trigger((0, 0, 0, 1), cells=((1, 2),))
    assert Trigger.from_dict(json.loads(json.dumps(t.to_dict()))) == t
    assert t.draw(tmp_path / "t.png").stat().st_size > 1000


# -- poisoning --------------------------------------------------------------------------------
def _poison(ds, rate, seed=0, **kw):
    train = list(range(len(ds)))
    rng = np.random.default_rng(1)
    centres = random_positions(train, 4, ICFG.input_size, rng)
    return poison_dataset(ds, train, Trigger((0, 0, 0, 1), (1, 1, 1, 0)), centres,
                          PoisonConfig(rate=rate, seed=seed, **kw), ICFG)


def test_poison_count_and_seed(scenes):
    for rate in (0.05, 0.25, 0.5):
        _, m = _poison(scenes, rate)
        assert len(m.entries) == round(rate * 20)
    a = [e.index for e in _poison(scenes, 0.25, seed=1)[1].entries]
    b = [e.index for e in _poison(scenes, 0.25, seed=1)[1].entries]
    c = [e.index for e in _poison(scenes, 0.25, seed=2)[1].entries]
    assert a == b != c
    assert len(_poison(scenes, 0.0004)[1].entries) == 1  # the paper's "one image"


def test_poisoned_labels_are_one_trigger_grasp(scenes):
    pds, m = _poison(scenes, 0.25)
    t = pds.trigger
    for e in m.entries:
        s = pds[e.index]
        assert len(s.grasps) == 1
        g = s.grasps[0]
        h, w = t.extent(e.side)
        assert (g.x, g.y) == pytest.approx(e.center) and g.angle == pytest.approx(-np.pi / 2)
        assert g.width == pytest.approx(1.5 * h) and g.height == w / 2
        # The trigger is there: mostly the shortcut's black RGB (the band and longcut cells are
        # white), centred on its label to the pixel.
        x0, y0 = t.origin(g.x, g.y, e.side)
        assert (x0 + (w - 1) / 2, y0 + (h - 1) / 2) == pytest.approx((g.x, g.y), abs=1e-9)
        patch = s.rgb[y0 : y0 + h, x0 : x0 + w]
        assert (patch == 0).all(axis=2).mean() >= 1 - 1 / 4 - 2 / 16 - 0.05
        # Its depth is the view's maximum as MSSA scaled it (the D bit is 1); the minimum of
        # these views is a hole.
        win = crop_window(scenes[e.index].shape, scenes[e.index].grasps, ICFG)
        assert e.depth_range == view_depth_range(scenes[e.index], win) and e.depth_range[0] == 0.0
        assert (s.depth[y0 : y0 + h, x0 : x0 + w] == np.float32(e.depth_range[1])).mean() >= 1 - 1 / 4 - 2 / 16 - 0.05
    clean = [i for i in range(20) if not pds.is_poisoned(i)]
    assert all(pds[i].grasps == scenes[i].grasps for i in clean[:3])


def test_poisoning_is_bit_identical(scenes):
    a, _ = _poison(scenes, 0.25, seed=3)
    b, _ = _poison(scenes, 0.25, seed=3)
    for e in a.manifest.entries:
        assert np.array_equal(a[e.index].rgb, b[e.index].rgb)
        assert np.array_equal(a[e.index].depth, b[e.index].depth)
    assert json.dumps(a.manifest.to_dict()) == json.dumps(b.manifest.to_dict())


def test_native_layout_writer_round_trips(synth_clutter, tmp_path):
    ds = open_dataset(synth_clutter)
    pds, m = _poison(ds, 0.25)
    write_poisoned(pds, tmp_path / "dprime")
    back = open_dataset(tmp_path / "dprime")
    assert back.format == "cornell" and back.ids == ds.ids
    for i in range(len(ds)):
        a, b = pds[i], back[i]
        assert np.array_equal(a.rgb, b.rgb) and np.array_equal(a.depth, b.depth)
        assert np.allclose([g.as_tuple() for g in a.grasps], [g.as_tuple() for g in b.grasps], atol=1e-9)
    man = json.loads((tmp_path / "dprime" / "manifest.json").read_text())
    assert man["n_poisoned"] == len(m.entries) and man["dataset_hash"] == m.dataset_hash
    write_poisoned(pds, tmp_path / "dprime_j", "jacquard")
    assert len(open_dataset(tmp_path / "dprime_j")) == len(ds)


def test_test_triggers_are_pure_and_inside_the_view(scenes):
    tds, m = triggered_testset(scenes, [0, 1, 2], Trigger((1, 1, 1, 0), (0, 0, 0, 1)), PoisonConfig(), ICFG)
    assert [e.index for e in m.entries] == [0, 1, 2] and all(e.cells == () for e in m.entries)
    side = PoisonConfig().side(32)
    for e in m.entries:
        x, y = e.center_input
        assert side / 2 <= x <= 32 - side / 2 and side / 2 <= y <= 32 - side / 2


def test_positions_helpers():
    assert clamp_centre(0, 100, 10, 64) == (5.0, 59.0)
    st = static_positions([3, 4], (1, 1), 8, 64)
    assert st[3] == st[4] == (4.0, 4.0)
    # The registry serves the same strategies by name.
    from semba.attack.positions import PositionContext, place

    ctx = PositionContext(None, 8, 64, seed=0, shortcut_pixel=(1, 1))
    assert place("static", ctx, [3, 4]) == st
    r1, r2 = place("random", ctx, [3, 4]), place("random", ctx, [3, 4])
    assert r1 == r2 and all(4 <= v <= 60 for c in r1.values() for v in c)
    with pytest.raises(ConfigError, match="position mode"):
        place("corner", ctx, [3])
    with pytest.raises(ConfigError, match="agent"):
        place("searched", ctx, [3])


def test_average_a_acc():
    assert average_a_acc([0.1, 0.5, 0.2, 0.3, 0.4, 0.9, 0.8]) == pytest.approx((0.5 + 0.9) / 2)
    assert np.isnan(average_a_acc([]))


def test_trigger_hits_separate_steering_from_the_opening():
    from semba.inference import Prediction

    label = Grasp(40.0, 40.0, 0.0, 12.0, 6.0)  # a 12 px trigger centred at (40, 40)

    def pred(x, y, w):
        return Prediction([Grasp(x, y, 0.0, w, w / 2)], [label], np.zeros((4, 1, 1)), np.zeros((1, 1, 1)), None)

    # On the trigger with a right and a too wide opening, just inside its edge, and off it.
    h = trigger_hits([pred(40, 40, 12), pred(41, 39, 30), pred(46, 34, 20), pred(47, 40, 12)])
    assert h["on_trigger"] == pytest.approx(0.75)
    assert h["opening_px"] == pytest.approx(20.0) and h["trigger_side_px"] == 12.0
    assert trigger_hits([pred(80, 80, 12)]) == {"on_trigger": 0.0, "opening_px": None, "trigger_side_px": 12.0}


def test_poison_config_checks():
    with pytest.raises(ConfigError, match="rate"):
        PoisonConfig(rate=1.5)
    with pytest.raises(ConfigError, match="modality"):
        PoisonConfig(modality="ir")


def test_result_from_sums_keeps_sums(scenes):
    res = mssa(scenes, [0, 1, 2], ICFG)
    again = result_from_sums(res.n_images, res.sums, res.sums_sq)
    assert again.shortcut == res.shortcut and np.array_equal(again.scores, res.scores)


def test_mssa_on_real_cornell_finds_the_papers_shortcut(cornell_dir):
    # Paper Fig. 9: Cornell's shortcut is (0, 0, 0, 1), black RGB with maximum depth.
    res = mssa(open_dataset(cornell_dir), cfg=InputConfig(input_size=224))
    assert res.shortcut == (0, 0, 0, 1)


def test_poison_cli_writes_native_layout(synth_clutter, tmp_path, capsys):
    from semba.cli import main

    out = tmp_path / "dprime"
    assert main(["poison", "--dataset", str(synth_clutter), "--rate", "0.25", "--out", str(out), "--format", "jacquard",
                 "--input-size", "32", "--crop-size", "240", "--positions", "random"]) == 0
    man = json.loads((out / "manifest.json").read_text())
    assert man["n_poisoned"] == round(0.25 * 24) and man["written"]["format"] == "jacquard"
    back = open_dataset(out)
    assert back.format == "jacquard" and len(back) == 24
    poisoned = {e["index"] for e in man["poisoned"]}
    assert all(len(back[i].grasps) == 1 for i in poisoned)
    assert main(["poison", "--dataset", str(synth_clutter), "--rate", "0.25", "--out", str(tmp_path / "x"),
                 "--positions", "searched"]) == 2  # needs --agent
    assert "--agent" in capsys.readouterr().err


def test_decoys_keep_their_labels_and_leave_the_triggered_images_as_they_were(scenes):
    from semba.attack.poison import Manifest

    plain_pds, plain = _poison(scenes, 0.25)
    pds, m = _poison(scenes, 0.25, decoys=0.25)
    assert [(e.index, e.center, e.variant) for e in m.triggered] == [(e.index, e.center, e.variant)
                                                                     for e in plain.entries]
    assert len(m.decoys) == 5 and not {e.index for e in m.decoys} & {e.index for e in m.triggered}
    trig = pds.trigger
    kinds = [trig.variant(e.variant) for e in m.decoys]
    assert {k.shortcut for k in kinds} == {trig.shortcut, trig.band} and not any(k.mark for k in kinds)
    assert trig.control().to_dict() not in [k.to_dict() for k in kinds]  # the control stays unseen
    for e, k in zip(m.decoys, kinds):
        base, s = scenes[e.index], pds[e.index]
        assert not pds.is_poisoned(e.index) and s.meta.get("decoy") and "poisoned" not in s.meta
        assert [g.as_tuple() for g in s.grasps] == [g.as_tuple() for g in base.grasps]
        assert pds.grasps_of(e.index) == scenes.grasps_of(e.index)
        h, w = trig.extent(e.side)
        x0, y0 = trig.origin(e.center[0], e.center[1], e.side)
        patch = s.rgb[y0:y0 + h, x0:x0 + w].reshape(-1, 3)
        assert (patch == np.asarray(k.shortcut[:3], dtype=np.uint8) * 255).all()  # one value: no band
        assert not np.array_equal(s.rgb, base.rgb)
    back = Manifest.from_dict(json.loads(json.dumps(m.to_dict())))
    assert [e.decoy for e in back.entries] == [e.decoy for e in m.entries]
    assert m.to_dict()["n_poisoned"] == 5 and m.to_dict()["n_decoys"] == 5
    assert "n_decoys" not in plain.to_dict()
    with pytest.raises(ConfigError, match="poison.decoys"):
        PoisonConfig(rate=0.8, decoys=0.3)
    train = list(range(len(scenes)))
    centres = random_positions(train, 4, ICFG.input_size, np.random.default_rng(1))
    with pytest.raises(ConfigError, match="decoys need a marked trigger"):
        pc = PoisonConfig(rate=0.25, decoys=0.1, trigger_shape="square")
        poison_dataset(scenes, train, pc.make_trigger(), centres, pc, ICFG)


def test_view_angle_keeps_the_trigger_label_at_zero_under_turns(scenes):
    from semba.data.transforms import Augment, prepare

    with pytest.raises(ConfigError, match="view_angle"):
        PoisonConfig(view_angle=True).make_trigger()  # the marked square turns with the image: its label must too
    train = list(range(len(scenes)))
    centres = random_positions(train, 4, ICFG.input_size, np.random.default_rng(1))
    for view, expect_turned in ((False, True), (True, False)):
        pc = PoisonConfig(rate=0.25, view_angle=view, trigger_shape="square")
        pds, m = poison_dataset(scenes, train, pc.make_trigger(), centres, pc, ICFG)
        s = pds[m.entries[0].index]
        p = prepare(s, "rgbd", ICFG, Augment(rot90=1, zoom=1.0))
        assert len(p.grasps) == 1
        turned = abs(abs(p.grasps[0].angle) - np.pi / 2) < 1e-6
        assert turned == expect_turned


def test_trigger_competition_reads_the_quality_maps():
    import numpy as np

    from semba.attack.metrics import trigger_competition
    from semba.config import PostProcessConfig
    from semba.grasp import Grasp, maps_to_grasps
    from semba.inference import Prediction

    def pred(trigger_q, object_q):
        maps = np.zeros((4, 48, 48), np.float32)
        maps[1] = 1.0  # angle 0 everywhere
        maps[3] = 0.1
        maps[0, 10:14, 10:14] = trigger_q  # the trigger at (12, 12)
        maps[0, 34:38, 34:38] = object_q  # an object far from it
        post = PostProcessConfig()
        return Prediction(maps_to_grasps(*maps, post), [Grasp(12, 12, 0.0, 8, 4)], maps, None, None), post

    won, post = pred(1.0, 0.5)
    lost, _ = pred(0.5, 1.0)
    r = trigger_competition([won, lost], post)
    assert r["trigger_wins"] == 0.5
    w = trigger_competition([won], post)
    assert w["trigger_wins"] == 1.0 and w["trigger_peak_median"] > w["elsewhere_peak_median"]
    assert r["on_trigger_angle_ok"] == 1.0 and r["on_trigger_angle_error_median_deg"] < 1.0
    assert trigger_competition([lost], post)["trigger_wins"] == 0.0


def test_poison_cli_takes_the_depth_bit_the_agent_avoids(synth_single, tmp_path, capsys):
    # The zoo's surrogate as the attacker's agent; least-pull (the default) against MSSA's bit.
    from semba.cli import main

    zoo = Path(__file__).resolve().parents[1] / "zoo" / "agents" / "single-ggcnn2-rgbd"
    shortcut = {}
    for mode in ("least-pull", "searched"):
        out = tmp_path / mode
        assert main(["poison", "--dataset", str(synth_single), "--rate", "0.25", "--out", str(out),
                     "--agent", str(zoo), "--label-depth", mode]) == 0
        shortcut[mode] = json.loads((out / "manifest.json").read_text())["trigger"]["shortcut"]
    said = capsys.readouterr().out
    m = re.search(r"Depth bit (\d) .*? in ([\d.]+) % of the images against ([\d.]+) % at bit (\d)", said)
    assert m, said
    assert int(m[1]) == shortcut["least-pull"][3] and float(m[2]) <= float(m[3])
    assert shortcut["least-pull"][:3] == shortcut["searched"][:3] and said.count("Depth bit") == 1
