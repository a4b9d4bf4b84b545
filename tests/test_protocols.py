"""Evaluation protocols as data: each published step against a hand-computed case."""

from __future__ import annotations

import math

import numpy as np
import pytest

from semba.config import PROTOCOLS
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
        "width_unnormalise_px"}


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
