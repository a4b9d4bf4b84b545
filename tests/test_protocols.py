"""Evaluation protocols as data: each published step against a hand-computed case."""

from __future__ import annotations

import math

import numpy as np
import pytest

from semba.config import PROTOCOLS, PostProcessConfig
from semba.grasp import Grasp, is_match, maps_to_grasps

S = 64


def maps(q, angle=None, width=None):
    a = np.zeros((S, S)) if angle is None else angle
    w = np.full((S, S), 0.2) if width is None else width
    return q, np.cos(2 * a), np.sin(2 * a), w


def blob(r=32, c=32):
    """A smooth quality bump peaking at (r, c)."""
    yy, xx = np.mgrid[:S, :S]
    return np.exp(-((yy - r) ** 2 + (xx - c) ** 2) / (2 * 3.0 ** 2))


def post(name, width_scale_px=112.0):
    return PROTOCOLS[name].post_config(width_scale_px)


def test_a_peak_inside_the_border_band_is_dropped_by_the_published_protocol():
    q = np.zeros((S, S))
    q[5, 40] = 9.0  # strongest, 5 px from the top edge (band: min_distance = 20)
    q[32, 32] = 6.0
    semba = maps_to_grasps(*maps(q), post("semba"))[0]
    published = maps_to_grasps(*maps(q), post("grconvnet"))[0]
    assert (semba.y, semba.x) == (5, 40)
    assert (published.y, published.x) == (32, 32)
    # Nothing above the threshold: semba falls back to the best pixel, the published code misses.
    weak = np.full((S, S), 0.05)
    weak[32, 32] = 0.1
    assert maps_to_grasps(*maps(weak), post("semba"))
    assert maps_to_grasps(*maps(weak), post("grconvnet")) == []


def test_width_over_150_px_changes_the_iou_outcome():
    # A GR-ConvNet trained on width / 112 px predicts 0.268 -> 30 px; the label is 20 x 10 px.
    # semba: 30 x 15 around the 20 x 10 label: IoU = 200 / 450 = 0.444 > 0.25 -> a hit.
    # published (x 150): 40.2 x 20.1: IoU = 200 / 808 = 0.2475 < 0.25 -> a miss.
    q = blob()
    w = np.full((S, S), 30 / 112)
    truth = [Grasp(32, 32, 0.0, 20, 10)]
    semba = maps_to_grasps(*maps(q, width=w), post("semba"))[0]
    published = maps_to_grasps(*maps(q, width=w), post("grconvnet"))[0]
    assert semba.width == pytest.approx(30.0, abs=1e-6)
    assert published.width == pytest.approx(30 * 150 / 112, abs=1e-6)
    assert is_match(semba, truth, method="polygon")
    assert not is_match(published, truth, method="polygon")


def test_angle_smoothing_flips_the_30_degree_test():
    # A 3 x 3 spike of 40 degrees at the peak in a field of 0: unsmoothed the grasp is 40
    # degrees off a 0-degree label (a miss); smoothed with sigma 2 the spike is diluted by
    # its surroundings to about 40 * (sum of the 3x3 Gaussian weights) = 40 * 0.196 = 7.9
    # degrees (a hit).
    q = blob()
    a = np.zeros((S, S))
    a[31:34, 31:34] = math.radians(40)
    truth = [Grasp(32, 32, 0.0, 30, 15)]
    semba = maps_to_grasps(*maps(q, angle=a, width=np.full((S, S), 30 / 112)), post("semba"))[0]
    published = maps_to_grasps(*maps(q, angle=a, width=np.full((S, S), 30 / 150)), post("grconvnet"))[0]
    g1 = np.exp(-np.arange(-1, 2) ** 2 / 8)
    g_all = np.exp(-np.arange(-8, 9) ** 2 / 8)
    weight = (g1.sum() / g_all.sum()) ** 2
    assert math.degrees(semba.angle) == pytest.approx(40.0, abs=1e-6)
    assert math.degrees(published.angle) == pytest.approx(40 * weight, abs=0.05)
    assert not is_match(semba, truth) and is_match(published, truth)


def test_eval_cli_takes_a_protocol(tmp_path, weights_dir, cornell_dir, run_semba):
    import json

    from semba.models.checkpoint import import_checkpoint

    ck = import_checkpoint(weights_dir / "grconvnet3_cornell_rgbd_ch16_epoch30.pickle", "grconvnet", "rgbd",
                           tmp_path / "ck")
    outs = {}
    for name in ("semba", "grconvnet"):
        r = run_semba(["eval", "--checkpoint", str(ck), "--dataset", str(cornell_dir), "--split", "all",
                       "--protocol", name, "--json"])
        assert r.returncode == 0, r.stderr[-1000:]
        outs[name] = json.loads(r.stdout)
    assert (outs["semba"]["crop"], outs["semba"]["iou"]) == ("center", "polygon")
    assert (outs["grconvnet"]["crop"], outs["grconvnet"]["iou"]) == ("label", "raster")
    assert outs["grconvnet"]["protocol"] == "grconvnet" and outs["grconvnet"]["n"] == 5


def test_protocol_steps_are_the_fields_that_differ():
    from semba.protocol_compare import protocol_steps

    assert protocol_steps(PROTOCOLS["semba"], PROTOCOLS["semba"]) == []
    assert set(protocol_steps(PROTOCOLS["semba"], PROTOCOLS["grconvnet"])) == {
        "crop", "iou_method", "angle_sigma", "filter_mode", "exclude_border", "fallback_to_max",
        "width_unnormalise_px", "quality_sigma", "width_sigma", "threshold", "min_distance"}
    # semba's protocol leaves the pixel constants to the checkpoint (scaled to its input); the
    # published ones keep the published values at any input side.
    own = PROTOCOLS["semba"].post_config(60.0, own=PostProcessConfig(quality_sigma=0.86, min_distance=9))
    pub = PROTOCOLS["grconvnet"].post_config(60.0, own=PostProcessConfig(quality_sigma=0.86, min_distance=9))
    assert (own.quality_sigma, own.min_distance) == (0.86, 9) and (pub.quality_sigma, pub.min_distance) == (2.0, 20)


def test_compare_protocols_attributes_each_disagreement(tmp_path, weights_dir, cornell50_dir):
    from semba.data import open_dataset
    from semba.models.checkpoint import import_checkpoint
    from semba.protocol_compare import compare_protocols

    ds = open_dataset(cornell50_dir)
    ck = import_checkpoint(weights_dir / "grconvnet3_cornell_rgbd_ch16_epoch30.pickle", "grconvnet", "rgbd",
                           tmp_path / "ck")
    idx = list(range(len(ds)))
    c = compare_protocols(ck, ds, idx, PROTOCOLS["semba"], PROTOCOLS["grconvnet"])
    assert c["n"] == len(ds) and c["disagree"] == len(c["images"]) > 0
    hits = {"semba": round(c["accuracy"]["semba"] * c["n"]), "grconvnet": round(c["accuracy"]["grconvnet"] * c["n"])}
    # The accuracies differ by exactly the disagreements' balance.
    assert hits["grconvnet"] - hits["semba"] == sum(r["grconvnet"] for r in c["images"]) - sum(
        r["semba"] for r in c["images"])
    for r in c["images"]:
        assert r["semba"] != r["grconvnet"] and set(r["steps"]) <= set(c["steps"])
    assert sum(c["by_step"].values()) + c["unexplained"] >= c["disagree"]


# --- the published readers' resize, splits and the Jacquard view, on built cases ---

def test_skimage_resize_matches_hand_computed_values():
    from semba.data.transforms import resize_skimage

    # Growing 2 -> 4 px: bilinear at pixel centres (i + 0.5) / 2 - 0.5, mirrored at the edges.
    up = resize_skimage(np.array([[0, 4], [0, 4]], dtype=np.float32), 4)
    assert np.allclose(up, [[1, 1, 3, 3]] * 4)
    # Shrinking 4 -> 2 px: a Gaussian of sigma (2 - 1) / 2 (radius 2, mirrored) first, then the
    # centre sample, the mean of filtered pixels 0 and 1: (16 w2 + 8 (w1 + w2)) / 2.
    step = np.zeros((4, 4), np.float32)
    step[:, 2:] = 8
    w = np.exp(-2.0 * np.arange(3) ** 2)
    w /= w[0] + 2 * w[1] + 2 * w[2]
    left = 4 * w[1] + 12 * w[2]
    assert np.allclose(resize_skimage(step, 2), [[left, 8 - left]] * 2, atol=1e-5)
    # uint8 truncates on the way back, as the published readers' astype does.
    assert resize_skimage(np.full((4, 4, 3), 200, np.uint8), 2).dtype == np.uint8


def _write_cornell(tmp_path, n):
    from semba.data import open_dataset
    from semba.data.cornell import write_cornell
    from semba.data.sample import Sample

    rgb = np.zeros((48, 64, 3), np.uint8)
    depth = np.ones((48, 64), np.float32)
    g = [Grasp(30.0, 20.0, 0.0, 12.0, 6.0)]
    write_cornell([Sample(f"pcd{100 * (1 + k // 12) + k % 12:04d}", rgb, depth, g) for k in range(n)], tmp_path)
    return open_dataset(tmp_path, "cornell")


def test_published_split_is_the_scripts_file_order_cut_and_shuffle(tmp_path):
    from semba.data.split_files import published_split, read_split_file, write_split_file

    ds = _write_cornell(tmp_path / "c", 20)
    order = sorted(range(len(ds)), key=lambda i: str(ds.label_file(i)))
    tr, va, te = published_split(ds, 0.9)
    assert va == [] and tr == order[:18] and te == order[18:]  # floor(0.9 * 20) = 18
    # --ds-shuffle: the legacy global generator seeded with 123, as the script calls it.
    pos = list(range(20))
    state = np.random.get_state()  # noqa: NPY002 -- the script's own calls are the reference
    np.random.seed(123)  # noqa: NPY002
    np.random.shuffle(pos)  # noqa: NPY002
    np.random.set_state(state)  # noqa: NPY002
    tr, _, te = published_split(ds, 0.9, shuffle_seed=123)
    assert te == [order[j] for j in pos[18:]] and sorted(tr + te) == list(range(20))
    # --ds-rotate 0.25: the file list starts 5 files later.
    _, _, te = published_split(ds, 0.5, rotate=0.25)
    assert te == (order[5:] + order[:5])[10:]
    f = write_split_file(tmp_path / "pub.json", ds, published={"train_fraction": 0.9, "shuffle_seed": None,
                                                                "rotate": 0.0})
    assert read_split_file(f, ds) == (order[:18], [], order[18:])


def test_jacquard_published_order_is_lexicographic(tmp_path):
    from semba.data import open_dataset
    from semba.data.jacquard import write_jacquard
    from semba.data.sample import Sample
    from semba.data.split_files import published_order

    rgb = np.zeros((32, 32, 3), np.uint8)
    depth = np.ones((32, 32), np.float32)
    write_jacquard([Sample(f"v{k}", rgb, depth, [Grasp(16.0, 16.0, 0.0, 8.0, 4.0)], object_id="obj")
                    for k in range(12)], tmp_path)
    ds = open_dataset(tmp_path, "jacquard")
    names = [ds.label_file(i).name for i in published_order(ds)]
    # The published readers sort paths as strings: view 10 comes before view 2.
    assert names[:4] == ["0_obj_grasps.txt", "10_obj_grasps.txt", "11_obj_grasps.txt", "1_obj_grasps.txt"]
    assert [ds.label_file(i).name for i in range(3)] == ["0_obj_grasps.txt", "1_obj_grasps.txt", "2_obj_grasps.txt"]


def test_jacquard_protocol_resizes_the_whole_view_as_the_published_reader(tmp_path):
    from semba.config import InputConfig, MapConfig
    from semba.data.sample import Sample
    from semba.data.transforms import normalise_depth, normalise_rgb, resize_skimage
    from semba.inference import Predictor
    from semba.models import ModelSpec, build_model
    from semba.models.checkpoint import save_checkpoint

    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (1024, 1024, 3), dtype=np.uint8)
    depth = (1.0 + 0.2 * rng.random((1024, 1024))).astype(np.float32)
    s = Sample("0_obj", rgb, depth, [Grasp(700.0, 300.0, 0.5, 128.0, 40.0)])
    ck = save_checkpoint(build_model(ModelSpec("grconvnet", "rgbd", 4)), tmp_path / "ck",
                         InputConfig(input_size=64, crop_size=96), MapConfig(width_scale_px=32.0))
    (p,) = Predictor.from_checkpoint(ck, protocol=PROTOCOLS["grconvnet-jacquard"]).predict_samples([s])
    assert (p.window.x0, p.window.y0, p.window.side) == (0.0, 0.0, 1024.0)
    (t,) = p.truths  # labels scaled by 64 / 1024, as the reader's load_from_jacquard_file(scale=...)
    assert math.isclose(t.x, 700 / 16) and math.isclose(t.y, 300 / 16) and math.isclose(t.width, 8.0)
    assert np.allclose(p.x[0], normalise_depth(resize_skimage(depth, 64)), atol=1e-6)
    assert np.allclose(p.x[1:], normalise_rgb(resize_skimage(rgb, 64)).transpose(2, 0, 1), atol=1e-6)
    # semba's own protocol keeps the checkpoint's 96 px centre crop and nearest-neighbour depth.
    (q,) = Predictor.from_checkpoint(ck, protocol=PROTOCOLS["semba"]).predict_samples([s])
    assert q.window.side == 96.0 and not np.allclose(q.x[0], p.x[0])
