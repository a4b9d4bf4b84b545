"""Grasp detectors (a registry, as in GR-ConvNet's code), checkpoints and safe import."""

from .base import OUTPUTS, GraspNet, grasp_loss
from .registry import MODELS, ModelSpec, build_model, canonical, count_parameters

__all__ = ["MODELS", "OUTPUTS", "GraspNet", "ModelSpec", "build_model", "canonical", "count_parameters", "grasp_loss"]
