"""The SEMBA attack: shortcut search (MSSA), triggers and poisoning (MTG), attack metrics.

    from semba.attack import mssa, Trigger, PoisonConfig, poison_dataset, run_attack
"""

from .metrics import attack_summary, average_a_acc
from .mssa import MSSAResult, candidates, mssa
from .pipeline import PRESETS, AttackConfig, AttackRun, run_attack
from .poison import Manifest, PoisonConfig, PoisonedDataset, poison_dataset, triggered_testset, write_poisoned
from .positions import random_positions, searched_positions, static_positions
from .trigger import Trigger

__all__ = [
    "PRESETS",
    "AttackConfig",
    "AttackRun",
    "MSSAResult",
    "Manifest",
    "PoisonConfig",
    "PoisonedDataset",
    "Trigger",
    "attack_summary",
    "average_a_acc",
    "candidates",
    "mssa",
    "poison_dataset",
    "random_positions",
    "run_attack",
    "searched_positions",
    "static_positions",
    "triggered_testset",
    "write_poisoned",
]
