"""A new detector and a new dataset format are each two pieces: the module and its registry
line. Both are defined and registered here, in the test, and run through semba's own
commands (synthesise, detect, train, checkpoint, evaluate)."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from torch import nn

from semba.data import FORMATS, WRITERS, GraspDataset, Sample, detect_format, open_dataset, register_format
from semba.data.formats import DETECTORS
from semba.grasp import Grasp
from semba.models.base import GraspNet, Heads
from semba.models.registry import MODELS, build_model, register_model


# -- the detector's module: two convolutions and semba's four heads -----------------------------
class TinyNet(GraspNet):
    loss_name = "mse"

    def __init__(self, in_channels: int = 4, channel_size: int = 8, dropout: float = 0.0):
        super().__init__()
        self.body = nn.Sequential(nn.Conv2d(in_channels, channel_size, 3, padding=1), nn.ReLU(),
                                  nn.Conv2d(channel_size, channel_size, 3, padding=1), nn.ReLU())
        self.heads = Heads(channel_size, kernel_size=1, dropout=dropout)

    def trunk(self, x):
        return self.body(x)


# -- the format's module: one .npz file per image (rgb, depth, rectangles) -----------------------
class NpzFolder(GraspDataset):
    format = "npzfolder"

    def __init__(self, root, skip_bad: bool = False):
        super().__init__(root, sorted(p.stem for p in Path(root).glob("*.npz")))

    def _load(self, i):
        with np.load(Path(self.root) / f"{self.ids[i]}.npz") as z:
            grasps = [Grasp(*row) for row in z["grasps"]]
            return Sample(self.ids[i], z["rgb"], z["depth"], grasps)


def write_npzfolder(samples, out) -> list[str]:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ids = []
    for s in samples:
        rows = np.array([[g.x, g.y, g.angle, g.width, g.height] for g in s.grasps], dtype=np.float64)
        np.savez(out / f"{s.id}.npz", rgb=s.rgb, depth=s.depth, grasps=rows)
        ids.append(s.id)
    return ids


@pytest.fixture
def registered():
    """The two registry lines (undone afterwards, so other tests see the built-in sets)."""
    register_model("tinynet", TinyNet, channel_size=8, dropout=0.0, paper_input=224)
    register_format("npzfolder", NpzFolder, lambda root: any(root.glob("*.npz")), "*.npz files",
                    writer=write_npzfolder)
    yield
    MODELS.pop("tinynet")
    FORMATS.pop("npzfolder")
    WRITERS.pop("npzfolder")
    DETECTORS[:] = [d for d in DETECTORS if d[0] != "npzfolder"]


def test_a_new_detector_and_format_run_through_the_commands(registered, tmp_path, capsys):
    from semba.cli import main

    data = tmp_path / "npz"
    assert main(["data", "synth", "--out", str(data), "--mode", "single", "--scenes", "12", "--format", "npzfolder",
                 "--quiet"]) == 0
    assert len(list(data.glob("*.npz"))) == 12 and detect_format(data) == "npzfolder"
    ds = open_dataset(data)
    assert isinstance(ds, NpzFolder) and ds[0].grasps
    m = build_model("tinynet", "rgbd")
    assert m.spec.channel_size == 8 and m(torch.zeros(1, 4, 32, 32)).shape == (1, 4, 32, 32)

    run = tmp_path / "run"
    assert main(["train", "--dataset", str(data), "--model", "tinynet", "--modality", "rgbd", "--epochs", "1",
                 "--batch-size", "4", "--input-size", "32", "--out", str(run), "--quiet"]) == 0
    stored = json.loads((run / "last" / "config.json").read_text())
    assert stored["model"]["arch"] == "tinynet"
    capsys.readouterr()
    assert main(["eval", "--checkpoint", str(run / "last"), "--dataset", str(data), "--split", "all", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n"] == 12 and 0.0 <= out["accuracy"] <= 1.0
    # The parsers read the registries: the new names are choices where a list is offered.
    from semba.cli import build_parser

    ap = build_parser()
    with pytest.raises(SystemExit):
        ap.parse_args(["checkpoint", "import", "f.pt", "--arch", "nonesuch", "--modality", "rgbd", "--out", "x"])
    assert ap.parse_args(["checkpoint", "import", "f.pt", "--arch", "tinynet", "--modality", "rgbd",
                          "--out", "x"]).arch == "tinynet"


def test_a_registered_name_cannot_be_taken_twice(registered):
    from semba.config import ConfigError
    from semba.data import DatasetError

    with pytest.raises(ConfigError, match="registered already"):
        register_model("tinynet", TinyNet)
    with pytest.raises(DatasetError, match="registered already"):
        register_format("npzfolder", NpzFolder, lambda r: False, "nothing")
