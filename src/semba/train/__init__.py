"""Training grasp detectors: one trainer for every model, resumable, DDP-ready."""

from .trainer import TrainConfig, TrainResult, train

__all__ = ["TrainConfig", "TrainResult", "train"]
