import io
import os
import pickle

import pytest
import torch

from semba.config import ConfigError, MetricConfig
from semba.data import open_dataset
from semba.inference import Predictor, evaluate
from semba.models import build_model, count_parameters
from semba.models.checkpoint import CheckpointError, import_checkpoint, load_checkpoint, save_checkpoint
from semba.models.safe_pickle import UnsafePickleError, safe_load

PUBLISHED_COUNTS = [
    ("ggcnn", "d", None, 62_420),
    ("ggcnn2", "d", None, 66_676),
    ("grconvnet", "rgbd", 32, 1_900_900),
    ("grconvnet", "d", 32, 1_893_124),
    ("grconvnet", "rgbd", 16, 479_156),
    ("fcgnet", "rgbd", 32, 2_194_180),
    ("fcgnet", "d", 32, 2_186_404),
]


@pytest.mark.parametrize("arch,modality,c,count", PUBLISHED_COUNTS)
def test_parameter_counts_match_published(arch, modality, c, count):
    assert count_parameters(build_model(arch, modality, channel_size=c)) == count


def test_seresunet_size():
    n = count_parameters(build_model("seresunet", "rgbd"))
    assert abs(n - 16.3e6) / 16.3e6 < 0.01


@pytest.mark.parametrize("arch", ["ggcnn", "ggcnn2", "grconvnet", "fcgnet", "seresunet"])
@pytest.mark.parametrize("modality", ["rgbd", "rgb", "d"])
def test_outputs_at_input_resolution(arch, modality):
    c = 8 if arch in ("grconvnet", "fcgnet", "seresunet") else None
    net = build_model(arch, modality, channel_size=c).eval()
    ch = {"rgbd": 4, "rgb": 3, "d": 1}[modality]
    for size in (64, 96):
        out = net(torch.zeros(2, ch, size, size))
        assert tuple(out.shape) == (2, 4, size, size)


def test_unknown_model_and_modality():
    with pytest.raises(ConfigError, match="unknown model"):
        build_model("resnet50")
    with pytest.raises(ConfigError, match="modality"):
        build_model("grconvnet", "ir")


def test_safetensors_round_trip(tmp_path):
    torch.manual_seed(0)
    net = build_model("grconvnet", "rgb", channel_size=8)
    save_checkpoint(net, tmp_path / "ck")
    assert sorted(p.name for p in (tmp_path / "ck").iterdir()) == ["config.json", "model.safetensors"]
    back, input_cfg, map_cfg, cfg = load_checkpoint(tmp_path / "ck")
    x = torch.randn(1, 3, 64, 64)
    assert torch.equal(net.eval()(x), back(x))
    assert back.spec == net.spec and cfg["model"]["arch"] == "grconvnet"
    with pytest.raises(CheckpointError, match="not a semba checkpoint"):
        load_checkpoint(tmp_path)
    (tmp_path / "ck" / "model.safetensors").write_bytes(b"garbage")
    with pytest.raises(CheckpointError, match="cannot read weights"):
        load_checkpoint(tmp_path / "ck")


def test_import_published_state_dicts(weights_dir, tmp_path):
    for arch, name in (("ggcnn", "ggcnn_cornell_statedict.pt"), ("ggcnn2", "ggcnn2_cornell_statedict.pt")):
        out = import_checkpoint(weights_dir / name, arch, "d", tmp_path / arch)
        model, *_ = load_checkpoint(out)
        ref = torch.load(weights_dir / name, weights_only=True, map_location="cpu")
        ours = model.state_dict()
        for k, v in ref.items():
            key = "heads." + k if k.split(".")[0].endswith("_output") else k
            assert torch.equal(ours[key], v)


def test_import_whole_module_pickle_and_parity(weights_dir, cornell_dir, tmp_path):
    out = import_checkpoint(weights_dir / "grconvnet3_cornell_rgbd_ch16_epoch30.pickle", "grconvnet", "rgbd",
                            tmp_path / "gr")
    model, input_cfg, map_cfg, cfg = load_checkpoint(out)
    assert model.spec.channel_size == 16 and count_parameters(model) == 479_156
    assert cfg["source_class"] == "inference.models.grconvnet3.GenerativeResnet"
    # Parity mode: label-centred 224 crop, rasterised IoU, top-1 -> all five right, as published.
    pred = Predictor.from_checkpoint(out, crop="label")
    res = evaluate(pred, open_dataset(cornell_dir), metric=MetricConfig(iou_method="raster"))
    assert [r["correct"] for r in res.per_image] == [True] * 5


class _Evil:
    def __reduce__(self):
        return (os.system, ("touch /tmp/semba-pwned",))


def _legacy_file(obj) -> bytes:
    buf = io.BytesIO()
    for header in (0x1950A86A20F9469CFC6C, 1001, {"protocol_version": 1001}):
        pickle.dump(header, buf, protocol=2)
    pickle.dump(obj, buf, protocol=2)
    pickle.dump([], buf, protocol=2)
    return buf.getvalue()


def test_restricted_unpickler_refuses_code(tmp_path):
    marker = "/tmp/semba-pwned"
    if os.path.exists(marker):
        os.remove(marker)
    bad = tmp_path / "evil.pt"
    bad.write_bytes(_legacy_file({"conv1.weight": _Evil()}))
    with pytest.raises(UnsafePickleError, match="refused global 'posix.system'"):
        safe_load(bad)
    torch.save({"x": _Evil()}, tmp_path / "evil_zip.pt")  # the modern zip layout
    with pytest.raises(UnsafePickleError, match="system"):
        safe_load(tmp_path / "evil_zip.pt")
    assert not os.path.exists(marker)
    with pytest.raises(UnsafePickleError):
        import_checkpoint(bad, "ggcnn", "d", tmp_path / "out")


def test_import_cli_refuses_and_converts(weights_dir, tmp_path, capsys):
    from semba.cli import main

    bad = tmp_path / "evil.pt"
    bad.write_bytes(_legacy_file(_Evil()))
    assert main(["checkpoint", "import", str(bad), "--arch", "ggcnn", "--modality", "d", "--out",
                 str(tmp_path / "o")]) == 2
    assert "refused global" in capsys.readouterr().err
    assert main(["checkpoint", "import", str(weights_dir / "ggcnn_cornell_statedict.pt"), "--arch", "ggcnn",
                 "--modality", "d", "--out", str(tmp_path / "g")]) == 0
    # A state dict for one modality does not silently load into another.
    assert main(["checkpoint", "import", str(weights_dir / "ggcnn_cornell_statedict.pt"), "--arch", "ggcnn",
                 "--modality", "rgbd", "--out", str(tmp_path / "g2")]) == 2
    assert "shape mismatch" in capsys.readouterr().err


def test_zip_state_dict_import(tmp_path):
    torch.manual_seed(1)
    net = build_model("ggcnn", "d")
    sd = {k.replace("heads.", ""): v for k, v in net.state_dict().items()}
    torch.save(sd, tmp_path / "sd.pt")
    out = import_checkpoint(tmp_path / "sd.pt", "ggcnn", "d", tmp_path / "ck")
    back, *_ = load_checkpoint(out)
    x = torch.randn(1, 1, 300, 300)
    assert torch.equal(net.eval()(x), back(x))


def test_focused_loss_weighs_labelled_pixels_only():
    from semba.models import grasp_loss

    target = torch.zeros(1, 4, 8, 8)
    target[0, 0, 2:4, 2:4] = 1
    target[0, 1, 2:4, 2:4] = -1  # cos 2a = -1 there
    pred = torch.zeros(1, 4, 8, 8)
    _, pub = grasp_loss(pred, target, "mse", "published")
    _, foc = grasp_loss(pred, target, "mse", "focused")
    assert pub["cos2"] == pytest.approx(4 / 64) and foc["cos2"] == pytest.approx(1.0)
    assert pub["quality"] == foc["quality"]
    pred[0, 1, 5, 5] = 3.0  # error outside every rectangle: ignored by the focused loss
    assert grasp_loss(pred, target, "mse", "focused")[1]["cos2"] == pytest.approx(1.0)
    with pytest.raises(ValueError):
        grasp_loss(pred, target, "mse", "nope")


def test_balanced_loss_weighs_labelled_and_other_pixels_alike():
    from semba.models import grasp_loss

    target = torch.zeros(1, 4, 8, 8)
    target[0, 0, 2:4, 2:4] = 1  # 4 labelled pixels of 64
    pred = torch.zeros(1, 4, 8, 8)
    _, foc = grasp_loss(pred, target, "mse", "focused")
    _, bal = grasp_loss(pred, target, "mse", "balanced")
    # All-zero quality: a small loss averaged over the image, the full miss when balanced.
    assert foc["quality"] == pytest.approx(4 / 64) and bal["quality"] == pytest.approx(1.0)
    pred[0, 0] = 1.0  # all-one quality: now the 60 other pixels carry the whole error
    assert grasp_loss(pred, target, "mse", "balanced")[1]["quality"] == pytest.approx(1.0)
    assert grasp_loss(pred, target, "mse", "focused")[1]["quality"] == pytest.approx(60 / 64)
    # Angle and width terms as in the focused mode.
    assert bal["cos2"] == foc["cos2"] and bal["width"] == foc["width"]


def test_labelled_loss_keeps_the_published_minimum_on_the_angle_scale():
    from semba.models import grasp_loss

    target = torch.zeros(2, 4, 8, 8)
    target[0, 0, 2:4, 2:4] = 1  # 4 labelled pixels in one image of two (128 pixels)
    target[0, 1, 2:4, 2:4] = -1
    pred = torch.zeros(2, 4, 8, 8, requires_grad=True)
    _, foc = grasp_loss(pred, target, "mse", "focused")
    _, lab = grasp_loss(pred, target, "mse", "labelled")
    # Quality summed over every pixel, divided by the labelled count like the angle terms:
    # the all-zero map costs a full miss per labelled pixel, as a wrong angle does.
    assert foc["quality"] == pytest.approx(4 / 128) and lab["quality"] == pytest.approx(1.0)
    assert lab["cos2"] == foc["cos2"] == pytest.approx(1.0)
    # Same per-pixel weights as the published loss, so the same minimum: the gradient of the
    # quality term is the published one scaled by (all pixels / labelled pixels) = 32.
    q = torch.rand(2, 4, 8, 8, requires_grad=True)
    g_pub = torch.autograd.grad(grasp_loss(q, target, "mse", "published")[0], q)[0][:, 0]
    g_lab = torch.autograd.grad(grasp_loss(q, target, "mse", "labelled")[0], q)[0][:, 0]
    assert torch.allclose(g_lab, 32 * g_pub, atol=1e-6)
    assert grasp_loss(target.clone(), target, "mse", "labelled")[0] == 0  # a perfect prediction costs nothing


def test_precision_resolution():
    from semba.device import resolve_precision

    cpu = torch.device("cpu")
    assert resolve_precision("fp32", cpu) == "fp32"
    assert resolve_precision("auto", cpu) in ("fp32", "bf16")
    with pytest.raises(ConfigError):
        resolve_precision("fp8", cpu)
