"""The SEMBA attack: shortcut search (MSSA), triggers and poisoning (MTG), attack metrics.

    from semba.attack import mssa, Trigger, PoisonConfig, poison_dataset, run_attack
"""

from .config import AttackConfig, MSSAConfig, SynthSpec, resolve_attack
from .metrics import attack_summary, average_a_acc
from .mssa import MSSAResult, candidates, mssa
from .pipeline import AttackRun, run_attack
from .poison import Manifest, PoisonConfig, PoisonedDataset, poison_dataset, triggered_testset, write_poisoned
from .positions import POSITIONS, PositionContext, random_positions, register_positions, searched_positions, static_positions
from .trigger import TRIGGERS, BaseTrigger, Trigger, register_trigger, trigger_from_dict

__all__ = [
    "POSITIONS",
    "TRIGGERS",
    "AttackConfig",
    "BaseTrigger",
    "MSSAConfig",
    "PositionContext",
    "SynthSpec",
    "register_positions",
    "register_trigger",
    "resolve_attack",
    "trigger_from_dict",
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
