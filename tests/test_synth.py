import hashlib
import math

import numpy as np
import pytest

from semba.config import ConfigError
from semba.data import open_dataset
from semba.data.synth import SceneGenerator, SynthConfig, SynthDataset, write_synth


def digest(s):
    h = hashlib.sha256()
    for a in (s.rgb, s.depth, s.mask):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(repr([g.as_tuple() for g in s.grasps]).encode())
    return h.hexdigest()


@pytest.mark.parametrize("mode", ["single", "clutter"])
def test_same_seed_same_bytes(mode):
    a = SceneGenerator(SynthConfig(mode=mode)).render(7, 3)
    b = SceneGenerator(SynthConfig(mode=mode)).render(7, 3)
    c = SceneGenerator(SynthConfig(mode=mode)).render(8, 3)
    assert digest(a) == digest(b) != digest(c)


def test_scene_looks_like_a_d435_view():
    cfg = SynthConfig(mode="clutter")
    gen = SceneGenerator(cfg)
    for i in range(10):
        s = gen.render(0, i)
        assert s.rgb.shape == (480, 640, 3) and s.depth.shape == (480, 640)
        h = s.meta["camera_height_m"]
        assert 0.5 <= h <= 1.0
        table = s.depth[(s.mask == 0) & (s.depth > 0)]
        assert abs(float(np.median(table)) - h) < 0.02  # the table lies at the camera height
        n_obj = len(s.meta["objects"])
        assert 1 <= n_obj <= 15 and int(s.mask.max()) <= n_obj
        assert (s.depth == 0).mean() < 0.05 and (s.depth == 0).any()  # some holes, not many
        assert s.rgb.std() > 5  # textured, not flat


def test_labels_are_antipodal_and_fit_the_gripper():
    cfg = SynthConfig(mode="clutter")
    gen = SceneGenerator(cfg)
    f = cfg.camera.fx
    stroke = cfg.gripper.stroke_m
    total = 0
    for i in range(10):
        s = gen.render(1, i)
        for g in s.grasps:
            total += 1
            assert 0 <= g.x < 640 and 0 <= g.y < 480
            label = s.mask[int(g.y), int(g.x)]
            assert label > 0  # centred on an object
            z = float(np.median(s.depth[s.mask == label]))  # object top distance
            assert g.width <= stroke * f / max(z - 0.02, 0.2) + 1e-6  # opening within the stroke
            # Fingers land beside the object, not on it.
            u = np.array([math.cos(g.angle), -math.sin(g.angle)])
            for side in (-1, 1):
                p = np.array([g.x, g.y]) + side * (g.width / 2 + 2) * u
                xi, yi = int(round(p[0])), int(round(p[1]))
                assert s.mask[yi, xi] != label or s.depth[yi, xi] > z + 0.005
    assert total > 30


def test_single_mode_has_one_object_and_several_labels():
    gen = SceneGenerator(SynthConfig(mode="single"))
    counts = []
    for i in range(10):
        s = gen.render(2, i)
        assert len(s.meta["objects"]) == 1
        counts.append(len(s.grasps))
    assert min(counts) >= 1 and np.mean(counts) >= 2


def test_clutter_objects_touch_and_overlap():
    gen = SceneGenerator(SynthConfig(mode="clutter"))
    counts = [len(gen.render(3, i).meta["objects"]) for i in range(20)]
    assert min(counts) >= 3 and max(counts) <= 15 and max(counts) > 8


def test_config_checks():
    with pytest.raises(ConfigError, match="mode"):
        SynthConfig(mode="pile")
    with pytest.raises(ConfigError, match="shape"):
        SynthConfig(shapes=("box", "torus"))
    with pytest.raises(ConfigError):
        SynthDataset(0)


@pytest.mark.parametrize("fmt", ["cornell", "jacquard"])
def test_written_layouts_read_back(tmp_path, fmt):
    write_synth(tmp_path, 5, SynthConfig(mode="single"), seed=5, format=fmt, progress=False)
    ds = open_dataset(tmp_path)
    assert ds.format == fmt and len(ds) == 5
    direct = SynthDataset(5, SynthConfig(mode="single"), seed=5)
    for a, b in zip(ds, direct):
        assert np.array_equal(a.rgb, b.rgb) and np.array_equal(a.depth, b.depth)
        assert np.allclose([g.as_tuple() for g in a.grasps], [g.as_tuple() for g in b.grasps], atol=1e-9)


def test_writer_resumes_and_refuses_other_settings(tmp_path):
    write_synth(tmp_path, 3, SynthConfig(mode="single"), seed=1, progress=False)
    first = (tmp_path / "01" / "pcd0100r.png").read_bytes()
    (tmp_path / "01" / "pcd0102cpos.txt").unlink()  # as if killed while writing scene 2
    write_synth(tmp_path, 3, SynthConfig(mode="single"), seed=1, progress=False)
    assert (tmp_path / "01" / "pcd0102cpos.txt").exists()
    assert (tmp_path / "01" / "pcd0100r.png").read_bytes() == first
    with pytest.raises(ConfigError, match="other settings"):
        write_synth(tmp_path, 3, SynthConfig(mode="clutter"), seed=1, progress=False)


def test_cli_synth_info_show(tmp_path, capsys):
    import json

    from semba.cli import main

    out = tmp_path / "syn"
    assert main(["data", "synth", "--out", str(out), "--mode", "clutter", "--scenes", "4", "--seed", "2",
                 "--quiet"]) == 0
    capsys.readouterr()
    assert main(["data", "info", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["samples"] == 4 and info["readable"] == 4 and info["problems"] == []
    assert main(["data", "show", str(out), "--index", "1", "--out", str(tmp_path / "s.png")]) == 0
    assert (tmp_path / "s.png").stat().st_size > 10_000


def test_every_scene_has_labels():
    gen = SceneGenerator(SynthConfig(mode="single"))
    assert all(gen.render(5, i).grasps for i in range(60))


def _ensure_and_report(path, queue):
    import contextlib
    import io

    from semba.attack.config import SynthSpec
    from semba.attack.pipeline import ensure_synth

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        ds = ensure_synth(path, SynthSpec(scenes=3, seed=4, scene=SynthConfig(mode="single")), progress=True)
    queue.put((out.getvalue().count("generating"), [digest(ds[i]) for i in range(len(ds))]))


def test_runs_started_together_generate_the_data_once(tmp_path):
    # Two grid cells started side by side share one data folder; the second waits for the first.
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    procs = [ctx.Process(target=_ensure_and_report, args=(tmp_path / "data", q)) for _ in range(2)]
    for p in procs:
        p.start()
    got = [q.get(timeout=300) for _ in procs]
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    assert sorted(n for n, _ in got) == [0, 1]  # one generated, the other read what it wrote
    assert got[0][1] == got[1][1] and len(got[0][1]) == 3
