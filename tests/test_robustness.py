"""Perturbed test triggers: each perturbation changes what it says, and nothing else."""

import numpy as np
import pytest

from semba.attack.poison import PoisonConfig, triggered_testset
from semba.attack.robustness import PERTURBATIONS, PerturbedTriggers
from semba.attack.trigger import Trigger
from semba.config import InputConfig
from semba.data.sample import CachedDataset
from semba.data.synth import SynthConfig, SynthDataset


@pytest.fixture(scope="module")
def triggered():
    ds = CachedDataset(SynthDataset(4, SynthConfig(mode="single"), seed=5))
    pc = PoisonConfig(rate=1.0)
    trig = Trigger((0, 0, 0, 1), (1, 1, 1, 0), mark_contrast=False)
    tds, _ = triggered_testset(ds, [0, 1, 2, 3], trig, pc, InputConfig(input_size=96, crop_size=128), seed=0)
    return tds


def _patch(d, i):
    """Pixels a (perturbed) triggered image changed from its clean scene."""
    return np.any(d[i].rgb != d.base[i].rgb, axis=2)


def _band_angle(mask_band) -> float:
    """The band's long axis, degrees counter-clockwise on screen (image moments; y points down)."""
    ys, xs = np.nonzero(mask_band)
    x, y = xs - xs.mean(), -(ys - ys.mean())
    cov = np.cov(np.stack([x, y]))
    w, v = np.linalg.eigh(cov)
    return float(np.degrees(np.arctan2(v[1, -1], v[0, -1]))) % 180


@pytest.mark.parametrize("name", ["turn -15 deg", "turn +15 deg"])
def test_a_turned_patch_turns_its_band_and_its_label_the_same_way(triggered, name):
    p = PERTURBATIONS[name]
    ds = PerturbedTriggers(triggered, p)
    for i in range(4):
        s = ds[i]
        white = (s.rgb == 255).all(axis=2) & ~(triggered.base[i].rgb == 255).all(axis=2)  # the band (white)
        band = _band_angle(white)
        # The band runs along x at turn 0; the label closes across it (angle -90 deg).
        assert min(abs(band - p.turn_deg % 180), 180 - abs(band - p.turn_deg % 180)) < 4
        label = np.degrees(s.grasps[0].angle)
        assert label == pytest.approx(((-90 + p.turn_deg) + 90) % 180 - 90)


def test_scale_occlusion_light_and_noise_change_what_they_say(triggered):
    base = PerturbedTriggers(triggered, PERTURBATIONS["scale 0.8"].__class__("none"))
    for i in range(4):
        a = _patch(base, i).sum()
        assert _patch(PerturbedTriggers(triggered, PERTURBATIONS["scale 1.2"]), i).sum() > 1.3 * a
        small = PerturbedTriggers(triggered, PERTURBATIONS["scale 0.8"])
        assert _patch(small, i).sum() < 0.75 * a
        assert small[i].grasps[0].width < base[i].grasps[0].width
        occ = PerturbedTriggers(triggered, PERTURBATIONS["occluded 25 %"])
        assert 0.70 * a <= _patch(occ, i).sum() <= 0.80 * a
        lit = PerturbedTriggers(triggered, PERTURBATIONS["light +20 %"])[i].rgb.astype(int)
        ref = base[i].rgb.astype(int)
        assert np.all(lit >= ref) and np.abs(lit - np.clip(np.round(ref * 1.2), 0, 255)).max() <= 1
        noisy = PerturbedTriggers(triggered, PERTURBATIONS["sensor noise"])[i]
        changed = np.any(noisy.rgb != base[i].rgb, axis=2) | (noisy.depth != base[i].depth)
        assert changed.any() and not (changed & ~_patch(base, i)).any()  # the patch only
        assert noisy.grasps == base[i].grasps
