"""Malformed and hostile datasets: each case is built here from a valid dataset; the reader must
end in an error or a warning that names the file (and line), never a traceback, never a
write outside --out or a read outside the dataset root."""

from __future__ import annotations

import json
import struct
import warnings
import zlib
from pathlib import Path

import numpy as np
import pytest
import tifffile

from semba.data import DatasetError, DatasetWarning, Sample, open_dataset, write_cornell, write_jacquard
from semba.data.imageio import read_rgb, read_tiff
from semba.grasp import Grasp

H, W = 48, 64


def sample(i=0, obj=None, grasps=None) -> Sample:
    rng = np.random.default_rng(i)
    rgb = rng.integers(0, 255, (H, W, 3), dtype=np.uint8)
    depth = np.full((H, W), 0.6, dtype=np.float32)
    return Sample(f"pcd{100 + i:04d}", rgb, depth, grasps or [Grasp(30, 20, 0.3, 20, 10)], object_id=obj)


@pytest.fixture
def cornell(tmp_path):
    out = tmp_path / "cornell"
    write_cornell([sample(0), sample(1)], out)
    return out


@pytest.fixture
def jacquard(tmp_path):
    out = tmp_path / "jacquard"
    write_jacquard([sample(0, "cup"), sample(1, "box")], out)
    return out


def read_all(root, **kw):
    ds = open_dataset(root, **kw)
    return ds, [ds[i] for i in range(len(ds))]


def png_header_only(path: Path, w: int, h: int) -> Path:
    """A PNG whose header claims w x h pixels with a tiny compressed body: a decompression bomb."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    body = zlib.compress(b"\x00" * 1024)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", body) + chunk(b"IEND", b""))
    return path


# -- item 5: errors, not tracebacks -------------------------------------------------------------
def test_png_decompression_bomb_is_refused_from_its_header(cornell):
    f = next(cornell.glob("*/pcd0100r.png"))
    png_header_only(f, 60000, 60000)
    with pytest.raises(DatasetError, match=r"pcd0100r\.png: image is larger than \d+ pixels"):
        read_rgb(f)
    png_header_only(f, 8000, 8000)  # under PIL's own guard, over semba's
    with pytest.raises(DatasetError, match=r"pcd0100r\.png: image of 8000x8000 pixels is larger than"):
        read_rgb(f)
    ds = open_dataset(cornell)
    with pytest.raises(DatasetError, match="pcd0100r.png"):
        ds[0]


def test_huge_deflated_tiff_is_refused_before_decoding(tmp_path, monkeypatch):
    import semba.data.imageio as imageio
    from semba.config import InputLimits

    f = tmp_path / "big.tiff"
    tifffile.imwrite(f, np.zeros((3000, 3000), np.float32), compression="zlib")
    assert f.stat().st_size < 1 << 20
    monkeypatch.setattr(imageio, "INPUT_LIMITS", InputLimits(max_image_pixels=1_000_000))
    with pytest.raises(DatasetError, match="big.tiff: image of 3000x3000 pixels is larger than"):
        read_tiff(f)


def test_jacquard_negative_width_names_file_and_line(jacquard):
    g = next(jacquard.glob("cup/*_grasps.txt"))
    g.write_text(g.read_text() + "470;253;68;-25.5;20\n")
    ds = open_dataset(jacquard)
    i = ds.ids.index(g.name.replace("_grasps.txt", ""))
    with pytest.raises(DatasetError, match=rf"{g.name}:2: negative opening or jaw"):
        ds[i]


@pytest.mark.parametrize("what", ["strings", "complex", "object", "3d"])
def test_bad_npy_depth(tmp_path, what):
    root = tmp_path / "rects"
    for sub in ("rgb", "depth", "grasps"):
        (root / sub).mkdir(parents=True)
    from PIL import Image

    Image.fromarray(sample().rgb).save(root / "rgb" / "a.png")
    (root / "grasps" / "a.txt").write_text("10 10\n30 10\n30 20\n10 20\n")
    arr = {"strings": np.array([["a"] * W] * H), "complex": np.ones((H, W), np.complex64),
           "object": None, "3d": np.ones((2, H, W), np.float32)}[what]
    f = root / "depth" / "a.npy"
    if arr is None:
        np.save(f, np.array([[{"x": 1}]], dtype=object), allow_pickle=True)
    else:
        np.save(f, arr)
    ds = open_dataset(root)
    with pytest.raises(DatasetError, match=r"a\.npy"):
        ds[0]


# -- item 6: nonsense that parses -------------------------------------------------------------
def test_integer_millimetre_depth_tiff_is_named(jacquard):
    d = next(jacquard.glob("cup/*_perfect_depth.tiff"))
    tifffile.imwrite(d, np.full((H, W), 600, np.uint16))
    ds = open_dataset(jacquard)
    i = next(k for k, b in enumerate(ds.ids) if "cup" in b)
    with pytest.raises(DatasetError, match="looks like integer millimetres"):
        ds[i]


def test_all_zero_depth_is_an_error(cornell):
    d = next(cornell.glob("*/pcd0100d.tiff"))
    tifffile.imwrite(d, np.zeros((H, W), np.float32))
    with pytest.raises(DatasetError, match=r"pcd0100d\.tiff: depth has no valid reading \(all zero\)"):
        open_dataset(cornell)[0]


@pytest.mark.parametrize("rect,why", [
    ("10 10\n10 10\n10 10\n10 10", "degenerate"),
    ("10 10\n30 10\n40 30\n10 20", "not a rectangle"),
    ("1e9 1e9\n1e9 1e9\n1e9 1e9\n1e9 1e9", "beyond"),
])
def test_bad_rectangles_are_skipped_with_file_and_line(cornell, rect, why):
    f = next(cornell.glob("*/pcd0100cpos.txt"))
    good = f.read_text()
    f.write_text(good + rect.replace("\n", "\r\n") + "\r\n")
    ds = open_dataset(cornell)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always", DatasetWarning)
        s = ds[0]
    assert len(s.grasps) == 1  # the good one kept
    msgs = [str(x.message) for x in w if issubclass(x.category, DatasetWarning)]
    assert any(f"{f}:5: " in m and why in m for m in msgs), msgs
    assert any(p.line == 5 and why in p.reason for p in ds.problems)
    # A file with no usable rectangle left is an error.
    f.write_text(rect + "\n")
    with pytest.raises(DatasetError, match="no usable rectangle"):
        open_dataset(cornell)[0]


@pytest.mark.parametrize("line,why", [("30;20;10;20;0", "degenerate"), ("30;20;10;1e12;10", "over"),
                                      ("1e9;20;10;20;10", "beyond")])
def test_bad_jacquard_lines_are_skipped(jacquard, line, why):
    g = next(jacquard.glob("cup/*_grasps.txt"))
    g.write_text(g.read_text() + line + "\n")
    ds = open_dataset(jacquard)
    i = ds.ids.index(g.name.replace("_grasps.txt", ""))
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always", DatasetWarning)
        assert len(ds[i].grasps) == 1
    assert any(f"{g}:2: " in str(x.message) and why in str(x.message) for x in w)


# -- item 7: data info --------------------------------------------------------------------------
def test_data_info_fails_without_skip_bad_and_locates_problems(cornell, run_semba):
    f = next(cornell.glob("*/pcd0101cpos.txt"))
    f.write_text("10 10\n30 10\nbad line\n10 20\n")
    r = run_semba(["data", "info", str(cornell)])
    assert r.returncode == 2 and "semba: error:" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert "1 of 2 samples could not be read" in r.stderr
    line = next(x for x in r.stdout.splitlines() if "pcd0101cpos.txt" in x)
    assert line.count(str(f)) == 1, line  # the path once, not twice
    r = run_semba(["data", "info", str(cornell), "--json", "--skip-bad"])
    assert r.returncode == 0, r.stderr
    probs = json.loads(r.stdout)["problems"]
    assert probs == [{"path": str(f), "line": 3, "reason": "expected two numbers, got 'bad line'", "skipped": "sample"}]


# -- item 8: paths ------------------------------------------------------------------------------
def test_object_id_dotdot_stays_inside_out(tmp_path):
    out = tmp_path / "deep" / "out"
    write_jacquard([sample(0, ".."), sample(1, "../../x"), sample(2, ".hidden")], out)
    written = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert written and all(out in p.parents for p in written), written


def test_poison_cli_with_a_dotdot_object_writes_only_under_out(tmp_path, run_semba):
    src = tmp_path / "in"
    write_jacquard([sample(0, "cup")], src)
    cup = src / "cup"
    for f in list(cup.iterdir()):  # rename the object to ".." inside its folder
        f.rename(cup / f.name.replace("_cup_", "_.._"))
    before = {p for p in tmp_path.rglob("*")}
    out = src / ".." / "out"
    r = run_semba(["poison", "--dataset", str(src), "--rate", "1", "--positions", "static", "--input-size", "48",
                   "--crop-size", "48",
                   "--out", str(out)])
    assert r.returncode == 0, r.stderr[-1500:]
    new = {p for p in tmp_path.rglob("*")} - before
    assert new and all(p == out.resolve() or out.resolve() in p.resolve().parents for p in new), sorted(new)


def test_ocid_split_lines_cannot_leave_the_root(tmp_path):
    root = tmp_path / "ocid"
    seq = root / "ARID20" / "table" / "top" / "seq01"
    for sub in ("rgb", "depth", "Annotations"):
        (seq / sub).mkdir(parents=True)
    (root / "data_split").mkdir()
    (root / "data_split" / "train.txt").write_text("../../etc,passwd\nARID20/table/top/seq01,a.png\n")
    with pytest.raises(DatasetError, match=r"train\.txt:1: \.\./\.\./etc,passwd lies outside the dataset root"):
        open_dataset(root, format="ocid")
