"""The paper's experiments (SPEC 7) as named, resumable grids of attack runs."""

from .catalog import EXPERIMENTS, Experiment, RunSpec, get_experiment
from .executors import EXECUTORS, Task, execute
from .runner import ExperimentResult, list_experiments, run_experiment

__all__ = ["EXECUTORS", "EXPERIMENTS", "Experiment", "ExperimentResult", "RunSpec", "Task", "execute",
           "get_experiment", "list_experiments", "run_experiment"]
