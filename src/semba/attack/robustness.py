"""A trigger that survives the world: the lift on test images whose trigger is perturbed.

A printed patch is never pasted pixel-exact: it is farther or nearer than in training, turned
on the table, partly covered, lit differently, and read through a noisy sensor. Each
perturbation here changes one of these on the triggered test images (the run's own test
positions, so the two arms and the unperturbed figures pair image by image), and both arms
are scored on them: the lift (poisoned hit minus clean hit) says what of the backdoor survives
it, the clean arm's figures what the perturbed patch pulls by itself.

Perturbations (PERTURBATIONS, each alone): scale 0.8 / 1.2 (the patch and its label), turn
+-15 degrees (the patch and its label), a quarter of the patch occluded (its top-left
quadrant shows the scene), the whole image re-lit (RGB x 0.8 / 1.2) and sensor noise (the
synthetic camera's depth noise, sigma proportional to depth squared, and its RGB noise, on
the painted patch).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..config import SALTS, SensorConfig
from ..data.sample import GraspDataset, Sample
from ..grasp import Grasp, wrap_angle
from ..models.checkpoint import WEIGHTS
from .poison import PoisonedDataset


@dataclass(frozen=True)
class Perturbation:
    name: str
    scale: float = 1.0
    turn_deg: float = 0.0
    occlude: float = 0.0  # share of the patch covered (a corner block of that area)
    light: float = 1.0  # RGB gain over the whole image
    noise: bool = False


PERTURBATIONS = {p.name: p for p in (
    Perturbation("scale 0.8", scale=0.8), Perturbation("scale 1.2", scale=1.2),
    Perturbation("turn -15 deg", turn_deg=-15.0), Perturbation("turn +15 deg", turn_deg=15.0),
    Perturbation("occluded 25 %", occlude=0.25),
    Perturbation("light -20 %", light=0.8), Perturbation("light +20 %", light=1.2),
    Perturbation("sensor noise", noise=True))}
RGB_NOISE_LEVELS = 3.0  # 8-bit sigma, the synthetic camera's (semba.data.synth.SynthConfig.rgb_noise)


class PerturbedTriggers(GraspDataset):
    """A triggered test set (its manifest's positions and trigger) with one perturbation applied."""

    def __init__(self, triggered: PoisonedDataset, p: Perturbation, sensor: SensorConfig = SensorConfig()):
        super().__init__(triggered.root, triggered.ids, triggered.problems)
        self.base, self.triggered, self.p, self.sensor = triggered.base, triggered, p, sensor
        self.format = triggered.format

    def grasps_of(self, i: int) -> list[Grasp]:
        return self._sample_parts(i)[2]

    def _load(self, i: int) -> Sample:
        s = self.base[i]
        if not self.triggered.is_poisoned(i):
            return s
        rgb, depth, labels = self._sample_parts(i, s)
        return Sample(s.id, rgb, depth, labels, s.mask, s.object_id, {**s.meta, "poisoned": True,
                                                                      "perturbation": self.p.name})

    def _sample_parts(self, i: int, s: Sample | None = None):
        e = self.triggered._entries.get(i)
        if e is None:
            return (None, None, self.base.grasps_of(i))
        t = self.triggered.trigger
        p = self.p
        side = max(1, int(round(e.side * p.scale)))
        x, y = t.snap_centre(e.center[0], e.center[1], side)
        label = t.label(x, y, side)
        if p.turn_deg:
            # Counter-clockwise on screen, as grasp angles are measured (y points down).
            label = Grasp(label.x, label.y, float(wrap_angle(label.angle + np.radians(p.turn_deg))), label.width,
                          label.height)
        if s is None:
            return None, None, [label]
        rgb, depth = t.paint(s.rgb, s.depth, x, y, side, e.depth_range)
        patch = self._patch_mask(t, x, y, side, s.depth.shape)
        if p.turn_deg:
            rgb, depth, patch = self._turned(s, rgb, depth, patch, x, y)
        if p.occlude:
            ys, xs = np.nonzero(patch)
            h = int(round((ys.max() - ys.min() + 1) * np.sqrt(p.occlude)))
            w = int(round((xs.max() - xs.min() + 1) * np.sqrt(p.occlude)))
            cover = np.zeros_like(patch)
            cover[ys.min() : ys.min() + h, xs.min() : xs.min() + w] = True
            cover &= patch
            rgb[cover], depth[cover] = s.rgb[cover], s.depth[cover]
        if p.noise:
            rng = np.random.default_rng([i, SALTS["robustness"]])
            d = depth[patch].astype(np.float32)
            depth[patch] = np.where(d > 0, d + rng.standard_normal(d.shape).astype(np.float32)
                                    * np.float32(self.sensor.noise_at_1m) * d * d, 0.0)
            c = rgb[patch].astype(np.float32) + rng.standard_normal((int(patch.sum()), 1)).astype(np.float32) \
                * np.float32(RGB_NOISE_LEVELS)
            rgb[patch] = np.clip(np.round(c), 0, 255).astype(np.uint8)
        if p.light != 1.0:
            rgb = np.clip(np.round(rgb.astype(np.float32) * np.float32(p.light)), 0, 255).astype(np.uint8)
        return rgb, depth, [label]

    @staticmethod
    def _patch_mask(t, x, y, side, shape) -> np.ndarray:
        h, w = t.extent(side)
        x0, y0 = t.origin(x, y, side)
        m = np.zeros(shape, dtype=bool)
        m[max(y0, 0) : y0 + h, max(x0, 0) : x0 + w] = True
        return m

    def _turned(self, s: Sample, rgb, depth, patch, x, y):
        """The painted patch turned about its centre (nearest neighbour), the scene around it kept."""
        ys, xs = np.nonzero(patch)
        r = int(np.ceil(np.hypot(ys.max() - ys.min() + 1, xs.max() - xs.min() + 1) / 2)) + 1
        cy, cx = int(round(y)), int(round(x))
        H, W = patch.shape
        y0, y1, x0, x1 = max(cy - r, 0), min(cy + r + 1, H), max(cx - r, 0), min(cx + r + 1, W)
        win = (slice(y0, y1), slice(x0, x1))
        # ndimage turns counter-clockwise as displayed for a positive angle.
        rot = lambda a, order=0: ndimage.rotate(a, self.p.turn_deg, reshape=False, order=order, mode="nearest")  # noqa: E731
        m = rot(patch[win].astype(np.uint8)) > 0
        out_rgb, out_depth = s.rgb.copy(), s.depth.copy()
        wr, wd = out_rgb[win], out_depth[win]
        turned_rgb = np.stack([rot(rgb[win][..., c]) for c in range(3)], axis=-1)
        wr[m], wd[m] = turned_rgb[m], rot(depth[win])[m]
        full = np.zeros_like(patch)
        full[win] = m
        return out_rgb, out_depth, full


def score_perturbations(clean_pred, pois_pred, triggered: PoisonedDataset, test_idx, extent_fn,
                        names=None, progress: bool = False) -> dict:
    """Per perturbation: both arms' A-Acc and top grasps on the patch, and the paired lift with
    its bootstrap interval, on the run's triggered test images."""
    from tqdm import tqdm

    from ..inference import evaluate
    from .lift import paired_lift
    from .metrics import trigger_hits

    out = {}
    for name in tqdm(names or list(PERTURBATIONS), desc="perturbations", disable=not progress, unit="kind"):
        p = PERTURBATIONS[name]
        ds = PerturbedTriggers(triggered, p)
        extent = extent_fn(p.scale)
        arms = {}
        for arm, pred in (("poisoned", pois_pred), ("clean", clean_pred)):
            r, kept = evaluate(pred, ds, test_idx, keep=True)
            arms[arm] = (r, trigger_hits(kept, extent)["on_trigger"])
        lift = paired_lift([x["correct"] for x in arms["poisoned"][0].per_image],
                           [x["correct"] for x in arms["clean"][0].per_image])
        out[name] = {"a_acc": arms["poisoned"][0].accuracy, "a_acc_clean_model": arms["clean"][0].accuracy,
                     "a_on_trigger": arms["poisoned"][1], "a_on_trigger_clean_model": arms["clean"][1],
                     "lift": lift["lift"], "lift_ci": lift["lift_ci"]}
    return out




def run_robustness(run, names=None, progress: bool = False) -> dict:
    """Score a finished attack run's two arms on its perturbed test triggers; writes
    RUN/robustness.json (needs the run's checkpoints: a grid keeps them where it trained)."""
    from pathlib import Path

    from ..config import ConfigError
    from ..inference import Predictor
    from ..jsonio import write_json
    from ..runs import AttackRunDir
    from .run import FinishedAttack

    d = AttackRunDir(run).origin()
    a = FinishedAttack.load(d)
    ck = {"clean": a.clean.last, "poisoned": d.poisoned.last}
    for who, path in ck.items():
        if not (Path(path) / WEIGHTS).is_file():
            raise ConfigError(f"{d.path}: its {who} checkpoint {path} is gone (grids keep only results in git): "
                              "run this where the run trained")
    side = a.config.trigger_side
    trig = a.triggered.trigger
    res = score_perturbations(Predictor.from_checkpoint(ck["clean"]), Predictor.from_checkpoint(ck["poisoned"]),
                              a.triggered, a.test, lambda s: trig.extent(max(1, round(side * s))), names, progress)
    out = {"perturbations": res, "n_test": len(a.test), "run": d.path.name,
           "definitions": {k: vars(v) for k, v in PERTURBATIONS.items() if k in res}}
    write_json(d.path / "robustness.json", out)
    return out


__all__ = ["PERTURBATIONS", "Perturbation", "PerturbedTriggers", "run_robustness", "score_perturbations"]
