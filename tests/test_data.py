import math
import shutil
import warnings

import numpy as np
import pytest
from PIL import Image

from semba.data import (
    DatasetError,
    DatasetWarning,
    MemoryDataset,
    Sample,
    detect_format,
    open_dataset,
    write_cornell,
    write_jacquard,
)
from semba.data.rectfile import format_rect_lines
from semba.grasp import Grasp


# -- real files --------------------------------------------------------------------------------
def test_cornell_real_samples(cornell_dir):
    ds = open_dataset(cornell_dir)
    assert ds.format == "cornell" and len(ds) == 5
    for s in ds:
        assert s.rgb.shape == (480, 640, 3) and s.rgb.dtype == np.uint8
        assert s.depth.shape == (480, 640) and s.depth.dtype == np.float32
        # Metres: Cornell's Kinect saw the table around 0.6-1.3 m.
        assert 0.3 < float(np.median(s.depth)) < 2.0
        assert all(0 <= g.x < 640 and 0 <= g.y < 480 for g in s.grasps)


def test_cornell_nan_rectangle_skipped_with_warning(cornell_dir):
    ds = open_dataset(cornell_dir)
    i = ds.ids.index("pcd0165")
    with pytest.warns(DatasetWarning, match="NaN"):
        grasps = open_dataset(cornell_dir).grasps_of(i)
    lines = [ln for ln in (cornell_dir / "01" / "pcd0165cpos.txt").read_text().splitlines() if ln.strip()]
    assert len(lines) // 4 == 3 and len(grasps) == 2
    assert any("NaN" in p.reason for p in ds.problems) or ds.grasps_of(i)  # listed once read
    assert any("NaN" in p.reason for p in ds.problems)


def test_jacquard_real_samples_and_lzw_depth(jacquard_dir):
    ds = open_dataset(jacquard_dir)
    assert ds.format == "jacquard" and len(ds) == 2
    s = ds[0]
    assert s.rgb.shape == (1024, 1024, 3)
    assert s.depth.shape == (1024, 1024) and s.depth.dtype == np.float32
    assert 1.2 < float(s.depth.min()) and float(s.depth.max()) < 1.8  # metres, decoded from LZW
    assert s.mask is not None and s.mask.shape == (1024, 1024)
    stereo = open_dataset(jacquard_dir, depth="stereo")[0]
    assert stereo.meta.get("invalid_depth_px", 0) > 0  # -1 marks missing stereo readings
    assert float(stereo.depth.min()) == 0.0


def _fingers_off_object(mask, grasps):
    """Fraction of grasps whose two finger points (just past the opening) lie off the object."""
    ok = 0
    for g in grasps:
        u = np.array([math.cos(g.angle), -math.sin(g.angle)])
        pts = [np.array([g.x, g.y]) + s * (g.width / 2 + 4) * u for s in (-1, 1)]
        ok += all(mask[int(round(p[1])), int(round(p[0]))] == 0 for p in pts)
    return ok / len(grasps)


def test_jacquard_angle_sign_follows_screen_convention(jacquard_dir):
    ds = open_dataset(jacquard_dir)
    for s in ds:
        correct = _fingers_off_object(s.mask, s.grasps)
        flipped = _fingers_off_object(s.mask, [g.with_(angle=-g.angle) for g in s.grasps])
        # With semba's sign the fingers close from outside the object; with the file's raw
        # sign they would land on it.
        assert correct > 0.8 and correct > flipped + 0.2


def test_cornell_writer_round_trip(cornell_dir, tmp_path):
    ds = open_dataset(cornell_dir)
    ids = write_cornell(ds, tmp_path)
    assert ids == ds.ids
    back = open_dataset(tmp_path)
    assert back.ids == ds.ids
    for a, b in zip(ds, back):
        assert np.array_equal(a.rgb, b.rgb) and np.array_equal(a.depth, b.depth)
        assert len(a.grasps) == len(b.grasps)
        for ga, gb in zip(a.grasps, b.grasps):
            assert np.allclose(ga.as_tuple(), gb.as_tuple(), atol=1e-9)


def test_jacquard_writer_round_trip(jacquard_dir, tmp_path):
    ds = open_dataset(jacquard_dir)
    write_jacquard(ds, tmp_path)
    back = open_dataset(tmp_path)
    assert back.ids == ds.ids
    for a, b in zip(ds, back):
        assert np.array_equal(a.rgb, b.rgb) and np.array_equal(a.depth, b.depth)
        assert np.array_equal(a.mask, b.mask)
        assert np.allclose([g.as_tuple() for g in a.grasps], [g.as_tuple() for g in b.grasps], atol=1e-9)
    tif = next(tmp_path.glob("*/*_perfect_depth.tiff"))
    import tifffile

    assert tifffile.TiffFile(tif).pages[0].compression.name == "LZW"


# -- layouts made here -------------------------------------------------------------------------
def _samples(n=3):
    from semba.data.synth import SceneGenerator, SynthConfig

    gen = SceneGenerator(SynthConfig(mode="clutter"))
    return [gen.render(9, i) for i in range(n)]


def test_ocid_layout(tmp_path):
    samples = _samples(3)
    seq = tmp_path / "ARID20" / "table" / "top" / "seq01"
    for sub in ("rgb", "depth", "Annotations", "seg_mask_labeled_combi"):
        (seq / sub).mkdir(parents=True)
    lines = []
    for k, s in enumerate(samples):
        name = f"result_{k:03d}.png"
        Image.fromarray(s.rgb).save(seq / "rgb" / name)
        Image.fromarray(np.round(s.depth * 1000).astype(np.uint16)).save(seq / "depth" / name)
        Image.fromarray(s.mask).save(seq / "seg_mask_labeled_combi" / name)
        (seq / "Annotations" / f"result_{k:03d}.txt").write_text(format_rect_lines(s.grasps, "\n"))
        lines.append(f"ARID20/table/top/seq01,{name}")
    (tmp_path / "data_split").mkdir()
    (tmp_path / "data_split" / "training_0.txt").write_text("\n".join(lines[:2]) + "\n")
    (tmp_path / "data_split" / "validation_0.txt").write_text(lines[2] + "\n")
    assert detect_format(tmp_path) == "ocid"
    ds = open_dataset(tmp_path)
    assert len(ds) == 3
    assert len(open_dataset(tmp_path, split="validation_0")) == 1
    s = ds[1]
    assert np.array_equal(s.rgb, samples[1].rgb)
    assert np.allclose(s.depth, np.round(samples[1].depth * 1000) / 1000, atol=1e-6)  # millimetres -> metres
    assert len(s.grasps) == len(samples[1].grasps) and s.mask is not None
    (tmp_path / "data_split" / "bad.txt").write_text("no comma here\n")
    with pytest.raises(DatasetError, match=r"bad\.txt:1"):
        open_dataset(tmp_path)


def test_rectangles_folder_layout(tmp_path):
    samples = _samples(2)
    for sub in ("rgb", "depth", "grasps"):
        (tmp_path / sub).mkdir()
    for k, s in enumerate(samples):
        Image.fromarray(s.rgb).save(tmp_path / "rgb" / f"img{k}.png")
        np.save(tmp_path / "depth" / f"img{k}.npy", s.depth)
        (tmp_path / "grasps" / f"img{k}.txt").write_text(format_rect_lines(s.grasps))
    assert detect_format(tmp_path) == "rectangles"
    ds = open_dataset(tmp_path)
    assert ds.ids == ["img0", "img1"]
    assert np.array_equal(ds[0].depth, samples[0].depth)


# -- bad input ---------------------------------------------------------------------------------
@pytest.fixture
def cornell_copy(cornell_dir, tmp_path):
    dst = tmp_path / "cornell"
    shutil.copytree(cornell_dir, dst)
    for p in dst.rglob("*"):
        p.chmod(0o644 if p.is_file() else 0o755)
    return dst


def test_missing_depth_names_file_or_is_skipped(cornell_copy):
    (cornell_copy / "01" / "pcd0101d.tiff").unlink()
    with pytest.raises(DatasetError, match="pcd0101d.tiff"):
        open_dataset(cornell_copy)
    with pytest.warns(DatasetWarning, match="pcd0101d.tiff"):
        ds = open_dataset(cornell_copy, skip_bad=True)
    assert len(ds) == 4 and "pcd0101" not in ds.ids
    assert any("pcd0101d.tiff" in p.path for p in ds.problems)


def test_malformed_and_empty_annotations(cornell_copy):
    f = cornell_copy / "01" / "pcd0100cpos.txt"
    lines = f.read_text().splitlines()
    lines[5] = "253 oops"
    f.write_text("\n".join(lines))
    with pytest.raises(DatasetError, match=r"pcd0100cpos.txt:6"):
        open_dataset(cornell_copy)[0]
    f.write_text("")
    with pytest.raises(DatasetError, match="empty annotation"):
        open_dataset(cornell_copy)[0]
    f.write_text("1 2\n3 4\n5 6\n")
    with pytest.raises(DatasetError, match="multiple of 4"):
        open_dataset(cornell_copy).grasps_of(0)


def test_corrupt_image_and_wrong_size_depth(cornell_copy):
    (cornell_copy / "01" / "pcd0100r.png").write_bytes(b"not a png")
    with pytest.raises(DatasetError, match="pcd0100r.png"):
        open_dataset(cornell_copy)[0]
    import tifffile

    tifffile.imwrite(cornell_copy / "01" / "pcd0101d.tiff", np.ones((10, 10), np.float32))
    with pytest.raises(DatasetError, match=r"pcd0101d.tiff: depth is 10x10 but its RGB image is 640x480"):
        open_dataset(cornell_copy)[1]


def test_nan_depth_becomes_counted_holes(cornell_copy):
    import tifffile

    p = cornell_copy / "01" / "pcd0102d.tiff"
    d = tifffile.imread(p)
    d[:10, :10] = np.nan
    tifffile.imwrite(p, d)
    s = open_dataset(cornell_copy)[2]
    assert s.meta["invalid_depth_px"] == 100 and (s.depth[:10, :10] == 0).all()
    tifffile.imwrite(p, np.full_like(d, np.nan))
    with pytest.raises(DatasetError, match="no valid reading"):
        open_dataset(cornell_copy)[2]


def test_unknown_format_and_missing_path(tmp_path):
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(DatasetError, match="cannot tell the dataset format"):
        open_dataset(tmp_path)
    with pytest.raises(DatasetError, match="unknown dataset format"):
        open_dataset(tmp_path, format="coco")
    with pytest.raises(DatasetError, match="not found"):
        open_dataset(tmp_path / "nope")


def test_memory_dataset_and_sample_checks():
    rgb = np.zeros((4, 5, 3), np.uint8)
    with pytest.raises(DatasetError, match="depth is 4x4 but rgb is 5x4"):
        Sample("a", rgb, np.zeros((4, 4), np.float32), [])
    ds = MemoryDataset([Sample("a", rgb, np.zeros((4, 5), np.float32), [Grasp(1, 1, 0, 2, 1)])])
    assert len(ds) == 1 and ds[0].id == "a" and ds[-1].id == "a"
    with pytest.raises(IndexError):
        ds[1]


def test_cli_info_json_and_show(cornell_dir, tmp_path, capsys):
    import json

    from semba.cli import main

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["data", "info", str(cornell_dir), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["format"] == "cornell" and info["samples"] == 5 and info["readable"] == 5
    assert info["grasps"] == 18 and any("NaN" in p["reason"] for p in info["problems"])
    out = tmp_path / "s.png"
    assert main(["data", "show", str(cornell_dir), "--index", "4", "--out", str(out)]) == 0
    assert Image.open(out).size[0] > 500
    assert main(["data", "show", str(cornell_dir), "--index", "9", "--out", str(out)]) == 2


def test_cached_dataset_serves_the_same_samples(cornell_dir):
    from semba.data.sample import CachedDataset

    base = open_dataset(cornell_dir)
    c = CachedDataset(base)
    a, b = c[1], c[1]
    assert a is b and np.array_equal(a.rgb, base[1].rgb) and c.ids == base.ids
    small = CachedDataset(base, max_bytes=1)
    assert small[0] is not small[0]  # over its budget it reads through
