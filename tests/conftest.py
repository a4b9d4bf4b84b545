import os
import warnings
from pathlib import Path

import pytest


def pytest_configure(config):
    """Under pytest-xdist (`make test` runs one worker per core), each worker trains with its
    share of the cores, and so do the CLI runs it starts, instead of every worker taking all."""
    workers = os.environ.get("PYTEST_XDIST_WORKER_COUNT")
    if workers:
        threads = str(max(1, (os.cpu_count() or 1) // int(workers)))
        os.environ["OMP_NUM_THREADS"] = os.environ["MKL_NUM_THREADS"] = threads
        import torch

        torch.set_num_threads(int(threads))


def pytest_collection_modifyitems(config, items):
    """Groups for xdist's loadgroup: a test file runs on one worker (its module fixtures are built
    once), and the tests that share the takes-hold grid (two trainings) run on one worker."""
    def group(item) -> str:
        return "takes_hold" if "takes_hold_grid" in getattr(item, "fixturenames", ()) else item.nodeid.split("::")[0]

    for item in items:
        item.add_marker(pytest.mark.xdist_group(group(item)))

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data"


def shared(*parts) -> Path:
    p = SHARED.joinpath(*parts)
    if not p.exists():
        pytest.skip(f"real sample data not found at {p} (the shared/ folder beside the project)")
    return p


@pytest.fixture(scope="session")
def cornell_dir():
    return shared("cornell")


@pytest.fixture(scope="session")
def cornell50_dir():
    return shared("cornell50")


@pytest.fixture(scope="session")
def jacquard_dir():
    return shared("jacquard")


@pytest.fixture(scope="session")
def weights_dir():
    return shared("weights")


@pytest.fixture(scope="session")
def synth_clutter(tmp_path_factory):
    """A small clutter dataset in the Cornell layout (written once per test session)."""
    from semba.data.synth import SynthConfig, write_synth

    out = tmp_path_factory.mktemp("synth_clutter")
    return write_synth(out, 24, SynthConfig(mode="clutter"), seed=3, progress=False)


@pytest.fixture(scope="session")
def synth_single(tmp_path_factory):
    from semba.data.synth import SynthConfig, write_synth

    out = tmp_path_factory.mktemp("synth_single")
    return write_synth(out, 16, SynthConfig(mode="single"), seed=4, progress=False)


@pytest.fixture(autouse=True)
def _quiet_dataset_warnings():
    from semba.data import DatasetWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DatasetWarning)
        yield


# Address-space cap of the `semba` subprocesses the hostile-input tests run: importing torch
# maps about 2 GiB of libraries; anything a hostile file makes semba allocate comes on top.
SUBPROCESS_AS_BYTES = 6 << 30


def _limit_memory():
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (SUBPROCESS_AS_BYTES, SUBPROCESS_AS_BYTES))


@pytest.fixture(scope="session")
def run_semba():
    """Run the `semba` command in a process with bounded memory (a generous timeout is only a
    safety net: a hang fails the test instead of stalling CI)."""
    import subprocess
    import sys

    def run(args, timeout=180):
        return subprocess.run([sys.executable, "-m", "semba.cli", *args], capture_output=True, text=True,
                              timeout=timeout, preexec_fn=_limit_memory)

    return run


# The smallest runs in which semba's backdoor shows for certain (calibrated on 2026-12-18, Xeon
# with bf16 at seeds 0-2 and fp32 at seeds 1-2, this config at seed 0 is the test's): the cpu
# preset's recipe on 120 synthetic single-object scenes (96 training, 12 test images), 16 epochs
# of batch 4, Table VIII's 90 % rate. The poisoned model's A-Acc was 100 % in all five runs, its
# top grasp on the trigger in every image; the clean model's A-Acc on the same triggered images
# 0, 50, 0, 33 and 0 % (the marked square is graspable by accident too); rechecked at seed 0 with
# semba's CPU dropout (models/dropout.py). Smaller runs (64 or 96
# training images at 8-12 epochs, 25-50 % poisoned) gave A-Acc 0-100 % across seeds.
# The attacker's agent is the zoo's surrogate (trained for the cpu preset's view on the
# attacker's own scene seeds, as the demo uses it), so the fixture trains two models, not three.
ZOO_AGENT = Path(__file__).resolve().parents[1] / "zoo" / "agents" / "single-ggcnn2-rgbd"
TAKES_HOLD_BASE = {"synth": {"scenes": 120}, "train": {"epochs": 16, "batch_size": 4}, "agent": str(ZOO_AGENT)}
TAKES_HOLD_MARGIN = 0.4  # of A-Acc over the clean model's: under the smallest gap seen (0.5)


@pytest.fixture(scope="session")
def takes_hold_grid(tmp_path_factory):
    """Table VIII's 90 % row at the takes-hold size: one clean and one poisoned training,
    shared by the end-to-end and grid tests that check the backdoor takes hold."""
    from semba.experiments import run_experiment

    out = tmp_path_factory.mktemp("takes_hold") / "poison-rate"
    return run_experiment("poison-rate", "cpu", synth_mode="single", base=TAKES_HOLD_BASE, only=["rate-0.9"],
                          out=out, jobs=1, progress=False)
