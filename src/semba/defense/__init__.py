"""Defences and audits against grasp-map backdoors: data, model and run-time input checks; repairs."""

from .data_audit import DataAudit, evaluate, patch_score
from .input_audit import StripGate
from .mitigation import AntiBackdoorLearning, FinePruning
from .model_audit import TriggerInversion

__all__ = ["AntiBackdoorLearning", "DataAudit", "FinePruning", "StripGate", "TriggerInversion", "evaluate",
           "patch_score"]
