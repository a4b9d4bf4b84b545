"""How the defences are measured against a finished attack run."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class DefenceEvaluationConfig:
    """How `semba audit evaluate` measures the defences against a finished attack run."""

    rates: tuple[float, ...] = (0.01, 0.05, 0.25)  # data audit: D' rebuilt at each of these poison rates
    reference_scenes: int = 300  # clean synthetic reference scenes generated for a synthetic run
    reference_seed: int = 90_001  # their seed (never the run's own)
    models: int = field(default=5, metadata={"help": "clean and poisoned models for the model audit"})
    inversion_images: int = 8  # trigger inversion: clean images and steps per target cell
    inversion_steps: int = 40
    trusted_fraction: float = 0.2  # mitigation: the defender's trusted share of the clean training images
    trusted_seed: int = 0
    finetune_val_share: int = 5  # one in this many trusted images validates fine-pruning's fine-tuning
    # Clean fine-tuning of the poisoned model on the clean training images: the lift after each of these.
    finetune_epochs: tuple[int, ...] = (5, 20)
    # ... at this share of the run's learning rate (a fine-tune starts from trained weights;
    # at the full rate one epoch already cost 17 points of C-Acc on the demo's run).
    finetune_lr_ratio: float = 0.1


__all__ = ["DefenceEvaluationConfig"]
