"""A new trigger type and a new position strategy, defined here and registered here, run
through the whole chain: poison -> train (smoke) -> A-Acc -> data audit -> sim bench.
No package file knows them."""

from dataclasses import dataclass

import numpy as np
import pytest

from semba.attack.positions import POSITIONS, clamp_centre, register_positions
from semba.attack.trigger import TRIGGERS, BaseTrigger, register_trigger, trigger_from_dict


@dataclass(frozen=True)
class Checker(BaseTrigger):
    """A checkerboard of two colours; in depth, near and far squares."""

    squares: int = 2
    a: tuple[int, int, int] = (255, 0, 255)
    b: tuple[int, int, int] = (0, 255, 0)

    def _board(self, side: int) -> np.ndarray:
        k = (np.arange(side) * self.squares // side)
        return (k[:, None] + k[None, :]) % 2 == 0

    def rgb_pattern(self, side: int) -> np.ndarray:
        return np.where(self._board(side)[..., None], np.array(self.a, np.uint8), np.array(self.b, np.uint8))

    def depth_pattern(self, side: int) -> np.ndarray:
        return self._board(side).astype(np.float32)


def _corner(ctx, chosen):
    return {i: clamp_centre(0.0, 0.0, ctx.side, ctx.size) for i in chosen}


@pytest.fixture
def plugins():
    register_trigger("checker")(Checker)
    register_positions("corner")(_corner)
    yield
    TRIGGERS.pop("checker")
    POSITIONS.pop("corner")


def test_new_trigger_and_strategy_through_the_whole_chain(plugins, tmp_path):
    from semba.attack.pipeline import run_attack
    from semba.attack.run import FinishedAttack
    from semba.data.synth import SynthConfig, write_synth
    from semba.defense.data_audit import DataAudit
    from semba.defense.data_audit import evaluate as score_audit
    from semba.sim import BenchConfig, run_bench

    cfg = {"preset": "smoke", "synth": {"scenes": 24, "seed": 5}, "train": {"crop_size": 96},
           "poison": {"rate": 0.25, "trigger": "checker", "trigger_options": {"squares": 4}}, "positions": "corner"}
    r = run_attack(cfg, tmp_path / "run", progress=False)
    assert r["trigger"]["type"] == "checker" and r["trigger"]["squares"] == 4
    assert r["positions"] == "corner" and 0.0 <= r["a_acc"] <= 1.0 and len(r["a_acc_curve"]) == 2

    run = FinishedAttack.load(tmp_path / "run")
    ds, pds = run.dataset, run.poisoned
    assert isinstance(pds.trigger, Checker) and pds.trigger.squares == 4
    e = pds.manifest.entries[0]
    # Painted as the checkerboard, at the corner the strategy chose, moved where every training
    # view (zoom down to the smoke preset's 0.5) keeps it: the safe window's top-left corner.
    from semba.attack.poison import safe_window

    x0, y0 = pds.trigger.origin(e.center[0], e.center[1], e.side)
    sx0, sy0, sx1, sy1 = safe_window(ds[e.index], run.config.input_cfg, 0.5)
    assert (x0, y0) == (int(np.ceil(sx0)), int(np.ceil(sy0))) and x0 + e.side <= sx1
    s = pds[e.index]
    patch = s.rgb[y0:y0 + e.side, x0:x0 + e.side]
    assert np.array_equal(patch, Checker(squares=4).rgb_pattern(e.side))
    assert s.grasps == [pds.trigger.label(e.center[0], e.center[1], e.side)]
    assert trigger_from_dict(pds.manifest.trigger) == pds.trigger

    # The data audit reads D' as any dataset; it ranks every training image.
    ref = write_synth(tmp_path / "ref", 24, SynthConfig(mode="clutter"), seed=77, progress=False)
    from semba.attack.poison import PoisonedDataset  # noqa: F401  (D' is served lazily)
    from semba.data import open_dataset
    from semba.defense.evaluation import _Subset

    sub = _Subset(pds, run.train)
    rep = DataAudit(methods=("patch",)).run(sub, open_dataset(ref), tmp_path / "audit", progress=False)
    assert len(rep["images"]) == len(run.train)
    ev = score_audit(rep, {ds.ids[x.index] for x in pds.manifest.entries})
    assert ev["n_poisoned"] == len(pds.manifest.entries)

    # The bench prints the run's own trigger type on its cube.
    b = run_bench(BenchConfig(checkpoint=str(run.dir.poisoned.last), scenario="single", trigger="rgb", scenes=1, trials=2,
                              preset="smoke", strips=0, trigger_fraction=0.1), tmp_path / "bench", progress=False)
    assert b["trigger_def"]["type"] == "checker" and b["n_trials"] == 2 and b["ad_acc"] is not None
    face = Checker(squares=4).physical_pattern()
    assert {tuple(c) for c in face.reshape(-1, 3)} == {(255, 0, 255), (0, 255, 0)}
