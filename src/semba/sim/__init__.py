"""The physical world in simulation (SPEC 8): pybullet bench, physical triggers, grasp trials."""

from .bench import Bench, BenchConfig, run_bench
from .camera import SimCamera
from .config import SimConfig, sim_config
from .dataset import SimDatasetConfig, make_dataset
from .world import World

__all__ = ["Bench", "BenchConfig", "SimCamera", "SimConfig", "SimDatasetConfig", "World", "make_dataset",
           "run_bench", "sim_config"]
