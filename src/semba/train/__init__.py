"""Training grasp detectors: one trainer for every model, resumable, DDP-ready.

`TrainConfig` (semba.train.config) imports no torch; the trainer is loaded on first use.
"""

from .config import TrainConfig


def __getattr__(name):
    if name in ("TrainResult", "train"):
        from . import trainer

        return getattr(trainer, name)
    raise AttributeError(name)


__all__ = ["TrainConfig", "TrainResult", "train"]
