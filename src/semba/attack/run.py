"""A finished attack run as a later stage reads it (defences, the zoo, plug-in checks).

`semba.runs.AttackRunDir` names the run folder's files and nothing more; reading them back
into configs and datasets needs the attack's own types, so it lives here, above them.
(`semba.attack.AttackRun`, the pipeline in attack/pipeline.py, is what makes such a run.)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..data import GraspDataset
from ..runs import AttackRunDir, TrainRunDir
from .config import AttackConfig
from .poison import Manifest, PoisonedDataset


def attack_config(run: str | Path | AttackRunDir) -> AttackConfig:
    """The run's AttackConfig, as it was made (old flat attack.json files included)."""
    d = run if isinstance(run, AttackRunDir) else AttackRunDir(run)
    return AttackConfig.from_stored(d.settings())


@dataclass(frozen=True)
class FinishedAttack:
    """What an attack run wrote, typed: its config, the dataset and split, D' (the poisoned
    training set), the triggered validation and test images, and the clean model's run folder."""

    dir: AttackRunDir
    config: AttackConfig
    dataset: GraspDataset
    train: list[int]
    val: list[int]
    test: list[int]
    poisoned: PoisonedDataset
    triggered: PoisonedDataset
    clean: TrainRunDir

    @classmethod
    def load(cls, run: str | Path | AttackRunDir) -> FinishedAttack:
        d = run if isinstance(run, AttackRunDir) else AttackRunDir(run)
        cfg = attack_config(d)
        ds = cfg.open_dataset(d.data)
        split = d.read_json(d.split.name)
        return cls(d, cfg, ds, split["train"], split["val"], split["test"],
                   PoisonedDataset(ds, Manifest.load(d.poison_manifest)),
                   PoisonedDataset(ds, Manifest.load(d.test_manifest)), d.clean(cfg.clean_dir))


__all__ = ["FinishedAttack", "attack_config"]
