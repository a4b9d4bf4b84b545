import warnings
from pathlib import Path

import pytest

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
