"""How often a training view cuts the trigger, with and without crop-safe positions.

docs/conventions.md ("The trigger", placement) quotes this script's output:
    .venv/bin/python docs/notes/measure_crop_cuts.py
200 synthetic single-object scenes, every one poisoned with semba's default trigger (1/4 of
the view) at a uniformly random centre in the paper preset's view (224 px input from a
320 px crop); 20 training zooms drawn from 0.5-1 per image (turns keep what a zoom keeps).
"""

import numpy as np

from semba.attack.poison import PoisonConfig, poison_dataset
from semba.attack.positions import random_positions
from semba.config import InputConfig
from semba.data.synth import SynthConfig, SynthDataset
from semba.data.transforms import Augment, crop_window

ds = SynthDataset(200, SynthConfig(mode="single"), seed=11)
cfg = InputConfig(input_size=224, crop_size=320)
for safe in (False, True):
    pc = PoisonConfig(rate=1.0, crop_safe=safe)
    side = pc.side(cfg.input_size)
    centres = random_positions(range(len(ds)), side, cfg.input_size, np.random.default_rng(1))
    pds, m = poison_dataset(ds, list(range(len(ds))), pc.make_trigger(), centres, pc, cfg, zoom_min=0.5)
    cut = lost = n = 0
    zooms = np.random.default_rng(2)
    for e in m.entries:
        s = ds[e.index]
        h, w = pds.trigger.extent(e.side)
        x0, y0 = pds.trigger.origin(*e.center, e.side)
        for z in zooms.uniform(0.5, 1.0, 20):
            win = crop_window(s.shape, s.grasps, cfg, Augment(zoom=float(z)))
            S = int(round(win.side))
            ix = max(0, min(x0 + w, win.x0 + S) - max(x0, win.x0))
            iy = max(0, min(y0 + h, win.y0 + S) - max(y0, win.y0))
            kept = ix * iy / (w * h)
            n, cut, lost = n + 1, cut + (kept < 1), lost + (kept == 0)
    print(f"crop_safe {safe}: {n} views of a {side} px trigger, {100 * cut / n:.1f} % cut, {100 * lost / n:.1f} % lost")
