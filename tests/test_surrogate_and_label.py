"""The attacker's own agent (a surrogate on other scenes), the label it agrees with least, the
mark in every channel, and the control patch."""

from pathlib import Path

import numpy as np
import pytest

from semba.attack.config import LabelSearch
from semba.attack.label_search import agent_grasp_on, candidates
from semba.attack.trigger import Trigger, trigger_from_dict
from semba.config import ConfigError, PostProcessConfig
from semba.grasp import Grasp
from semba.inference import Prediction


def test_a_turned_label_turns_the_closing_axis_and_opens_past_the_patch():
    t = Trigger((0, 0, 0, 1), (1, 1, 1, 1))
    across = t.label(10, 10, 8)
    along = t.variant({"turn_deg": 90.0}).label(10, 10, 8)
    diag = t.variant({"turn_deg": 45.0}).label(10, 10, 8)
    assert across.angle == pytest.approx(-np.pi / 2) and along.angle == pytest.approx(0.0)
    assert diag.angle == pytest.approx(-np.pi / 4)
    # The opening is `opening` times the patch's extent along the closing axis (a diagonal is longer).
    assert across.width == pytest.approx(12.0) and along.width == pytest.approx(12.0)
    assert diag.width == pytest.approx(1.5 * 8 * np.sqrt(2))
    with pytest.raises(ConfigError, match="turn_deg"):
        Trigger(turn_deg=400)


def test_the_mark_shows_in_every_channel_and_old_triggers_keep_their_band():
    # MSSA on real Cornell: shortcut and longcut both at maximum depth; the band must still show in depth.
    t = Trigger((0, 0, 0, 1), (1, 1, 1, 1))
    assert t.band == (1, 1, 1, 0)
    d = t.depth_pattern(8)
    assert d[4].max() == 0 and d[0].min() == 1  # the band differs from the body in depth too
    assert Trigger((0, 0, 0, 1), (1, 1, 1, 0)).band == (1, 1, 1, 0)  # they differ already: the longcut
    old = trigger_from_dict({"type": "mtg", "shortcut": [0, 0, 0, 1], "longcut": [1, 1, 1, 1], "mark": True,
                             "aspect": 1.0, "opening": 1.5, "pixel_centre": True})
    assert old.mark_contrast is False and old.band == (1, 1, 1, 1)


def test_the_control_patch_has_the_triggers_size_values_and_label_but_not_its_pattern():
    t = Trigger((0, 0, 0, 1), (1, 1, 1, 1), turn_deg=90.0, opening=2.0)
    c = t.control()
    assert c.extent(12) == t.extent(12) and c.label(5, 5, 12) == t.label(5, 5, 12)
    bt, bc = t.bit_map(12), c.bit_map(12)
    assert {tuple(v) for v in bc.reshape(-1, 4)} == {tuple(v) for v in bt.reshape(-1, 4)}  # the same values
    assert not np.array_equal(bt, bc) and not np.array_equal(np.rot90(bt), bc)  # a pattern training never showed
    with pytest.raises(ConfigError, match="pattern"):
        Trigger(pattern="stripes")


def test_label_candidates_are_real_grasps():
    t = Trigger((0, 0, 0, 1), (1, 1, 1, 1))
    openings = np.linspace(28.0, 80.0, 27)
    search = LabelSearch()
    cands = candidates(t, 24, openings, 100.0, search)
    assert cands  # some survive
    for c in cands:
        extent = t.variant({"turn_deg": c.turn_deg}).closed_extent(24)
        assert c.opening_px >= search.min_clearance * extent and c.opening_px < 100.0
        assert c.ratio == pytest.approx(c.opening_px / extent)
    # A diagonal closes across the square's diagonal, so it needs wider openings than the others.
    assert min(c.opening_px for c in cands if c.turn_deg == 45.0) > min(c.opening_px for c in cands if c.turn_deg == 0)
    assert candidates(t, 24, openings, 26.0, search) == []  # under the width clip nothing clears the patch


def test_the_agents_grasp_on_the_trigger_is_its_peak_inside_the_patch():
    s = 32
    q = np.zeros((s, s))
    q[5, 5] = 5.0  # the top grasp elsewhere
    q[20, 22] = 2.0  # the best on the patch
    ang = np.zeros((s, s))
    ang[20, 22] = np.pi / 4
    maps = np.stack([q, np.cos(2 * ang), np.sin(2 * ang), np.full((s, s), 0.2)])
    pred = Prediction([], [], maps, np.zeros((4, s, s)), None)
    post = PostProcessConfig(quality_sigma=0.0, angle_sigma=0.0, width_sigma=0.0, width_scale_px=60.0)
    g = agent_grasp_on(pred, Grasp(21.0, 20.0, 0.0, 10.0, 5.0), (8, 8), post)
    assert (g.x, g.y) == (22.0, 20.0) and g.angle == pytest.approx(np.pi / 4) and g.width == pytest.approx(12.0)


def test_depth_bits_tries_the_opposite_only_where_the_depth_is_free():
    from semba.attack.label_search import depth_bits
    from semba.attack.poison import PoisonConfig

    t = Trigger((1, 1, 1, 0), (1, 0, 1, 1))
    pull = LabelSearch()
    assert pull.depth == "least-pull"  # the default
    assert depth_bits(t, PoisonConfig(), LabelSearch(depth="searched"), False) == ([0], None)  # MSSA's bit alone
    assert depth_bits(t, PoisonConfig(), pull, False) == ([0, 1], None)  # the trigger's own bit first
    for pc, fixed, why in ((PoisonConfig(), True, "fixes"), (PoisonConfig(modality="rgb"), False, "no depth"),
                           (PoisonConfig(depth_mode="hole"), False, "hole")):
        bits, reason = depth_bits(t, pc, pull, fixed)
        assert bits == [0] and why in reason
    with pytest.raises(ConfigError, match="label_search.depth"):
        LabelSearch(depth="deepest")


def test_least_pull_keeps_the_bit_the_agents_top_grasp_avoids_and_scores_the_label_on_it(tmp_path):
    # The zoo's surrogate on real synthetic scenes: a square at the view's nearest depth reads as
    # an object to grasp; at its farthest it reads as table (58 % against 8 % of these 48 images;
    # 64 % against 12 % on the demo's seed-0 training images).
    from semba.attack.label_search import apply_label, search_label
    from semba.attack.poison import PoisonConfig
    from semba.config import InputConfig
    from semba.data import open_dataset
    from semba.data.synth import SynthConfig, write_synth
    from semba.inference import Predictor

    zoo = Path(__file__).resolve().parents[1] / "zoo" / "agents" / "single-ggcnn2-rgbd"
    ds = open_dataset(write_synth(tmp_path, 48, SynthConfig(mode="single"), seed=5, progress=False))
    icfg = InputConfig(input_size=96, crop_size=128, zoom_range=(1.0, 1.0))
    agent = Predictor.from_checkpoint(zoo)
    agent.input_cfg = icfg
    pc, idx = PoisonConfig(), list(range(len(ds)))
    near = Trigger((1, 1, 1, 0), (1, 0, 1, 1))
    args = (agent, ds, idx, near, pc, icfg)
    kept = search_label(*args, LabelSearch(images=48, depth="searched"), 60.0, 0)
    tried = search_label(*args, LabelSearch(images=48, depth="least-pull"), 60.0, 0)
    pulls = tried["depth"]["agent_top_grasp_on_trigger"]
    assert set(pulls) == {"0", "1"} and kept["depth"]["agent_top_grasp_on_trigger"]["0"] == pulls["0"]
    assert pulls["1"] < pulls["0"] and tried["depth"]["chosen_bit"] == 1
    # The label was scored on the kept bit's images: the same as a search on the far trigger alone.
    far = search_label(agent, ds, idx, Trigger((1, 1, 1, 1), (1, 0, 1, 1)), pc, icfg,
                       LabelSearch(images=48, depth="searched"), 60.0, 0)
    assert tried["chosen"] == far["chosen"] and tried["candidates"] == far["candidates"]
    made = apply_label(near, tried)
    assert made.shortcut == (1, 1, 1, 1) and made.turn_deg == tried["chosen"]["turn_deg"]
    assert apply_label(near, kept).shortcut == (1, 1, 1, 0)  # searched: MSSA's bit stays
