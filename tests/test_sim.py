"""The simulated bench on real pybullet (headless), small scenes."""

import json
import math

import numpy as np
import pytest

pytest.importorskip("pybullet")

from semba.config import ConfigError  # noqa: E402
from semba.grasp.geometry import Grasp  # noqa: E402
from semba.sim import SimCamera, World, sim_config  # noqa: E402
from semba.sim.bench import BenchConfig  # noqa: E402
from semba.sim.planner import to_pose  # noqa: E402
from semba.sim.scenes import SceneSpec, build  # noqa: E402


@pytest.fixture
def world():
    w = World(sim_config("cpu"))
    yield w
    w.close()


def test_pixel_to_base_round_trip_within_2mm():
    rng = np.random.default_rng(0)
    for cam in (SimCamera(), SimCamera(width=320, height=240, yaw_deg=30.0, position=(0.4, 0.1))):
        # f from the 42.5 degree vertical field of view: 617 px at 480 rows, in proportion below.
        assert cam.f == pytest.approx(617 * cam.height / 480, abs=1)
        for _ in range(50):
            p = np.array([cam.position[0] + rng.uniform(-0.1, 0.1), cam.position[1] + rng.uniform(-0.1, 0.1),
                          rng.uniform(0.0, 0.1)])
            u, v, d = cam.base_to_pixel(p, table_z=0.0)
            back = cam.pixel_to_base(round(u), round(v), d, table_z=0.0)  # whole pixels, as an image gives
            assert np.linalg.norm(back - p) < 0.002


def test_rendered_body_lands_on_its_projected_pixel(world):
    cam = world.cfg.camera
    x, y = cam.position[0] + 0.05, cam.position[1] - 0.03
    b = world.add_shape("box", (0.03, 0.03, 0.03), (0.2, 0.6, 0.9, 1), (x, y), 0.0)
    world.settle()
    obs = world.render()
    u, v, d = cam.base_to_pixel(np.array([x, y, 0.03]), 0.0)
    assert obs.seg[int(round(v)), int(round(u))] == b
    assert obs.true_depth[int(round(v)), int(round(u))] == pytest.approx(d, abs=0.003)
    ys, xs = np.nonzero(obs.seg == b)
    assert abs(xs.mean() - u) < 1.5 and abs(ys.mean() - v) < 1.5


def _plan_from_image(obs, bid) -> Grasp:
    """A grasp from the rendered image alone: mask centre, closing across its narrow side."""
    ys, xs = np.nonzero(obs.seg == bid)
    cx, cy = xs.mean(), ys.mean()
    cov = np.cov(np.stack([xs - cx, ys - cy]))
    w, vecs = np.linalg.eigh(cov)
    narrow = vecs[:, 0]  # smallest spread: close along it
    angle = math.atan2(-narrow[1], narrow[0])
    proj = (xs - cx) * narrow[0] + (ys - cy) * narrow[1]
    return Grasp(float(cx), float(cy), angle, float(proj.max() - proj.min() + 1), 10.0)


def test_grasp_planned_from_the_image_lifts_a_lone_cube(world):
    cam = world.cfg.camera
    b = world.add_shape("box", (0.04, 0.04, 0.04), (0.8, 0.3, 0.2, 1), (cam.position[0] + 0.04, cam.position[1] + 0.02),
                        0.5)
    world.settle()
    obs = world.render()
    pose = to_pose(_plan_from_image(obs, b), obs.depth, world.cfg)
    res = world.execute(pose.x, pose.y, pose.z, pose.yaw, pose.opening)
    assert res.lifted == b and res.rise_m > 0.1
    # The same grasp turned 45 degrees against the cube's faces and opened narrow fails.
    world2 = World(sim_config("cpu"))
    try:
        b2 = world2.add_shape("box", (0.04, 0.04, 0.04), (0.8, 0.3, 0.2, 1), (cam.position[0] + 0.04,
                              cam.position[1] + 0.02), 0.5)
        world2.settle()
        miss = world2.execute(pose.x + 0.06, pose.y, pose.z, pose.yaw, pose.opening)  # 6 cm beside it
        assert miss.lifted is None and b2 in world2.bodies
    finally:
        world2.close()


def test_trigger_cube_pattern_shows_in_rgb(world):
    cam = world.cfg.camera
    xy = (cam.position[0] - 0.05, cam.position[1] + 0.04)
    pattern = np.zeros((8, 8, 3), dtype=np.uint8)
    pattern[..., 0] = 255  # red print
    b = world.add_trigger("rgb", pattern, 0.04, xy, 0.3)
    world.settle()
    obs = world.render()
    u, v, _ = cam.base_to_pixel(np.array([*xy, 0.04]), 0.0)
    patch = obs.rgb[int(v) - 2:int(v) + 3, int(u) - 2:int(u) + 3].reshape(-1, 3).astype(int)
    assert (patch[:, 0] > 150).all() and (patch[:, 1] < 60).all() and (patch[:, 2] < 60).all()
    assert (obs.seg[int(v), int(u)] == b) and obs.depth[int(v), int(u)] > 0  # printed, not reflective


def test_reflective_patch_reads_as_a_depth_hole(world):
    cam = world.cfg.camera
    xy = (cam.position[0] + 0.06, cam.position[1] - 0.05)
    b = world.add_trigger("d", None, 0.04, xy, 0.0)
    world.settle()
    obs = world.render(np.random.default_rng(1))
    on = obs.seg == b
    assert on.sum() > 50
    assert (obs.depth[on] == 0).all()
    assert (obs.true_depth[on] > 0).all()  # the renderer sees it; the sensor does not
    assert (obs.depth[~on] > 0).mean() > 0.9


def test_the_far_depth_bit_prints_as_a_tile_whose_band_is_a_hole(world):
    from semba.attack.trigger import Trigger
    from semba.sim.printed import printed_form

    far = Trigger((1, 1, 1, 1), (0, 1, 0, 1))  # white at the view's farthest depth, its band black and a hole
    form = printed_form(far, "rgbd")
    assert (form.flat, form.reflective) == (True, "band")
    assert (printed_form(Trigger((0, 0, 0, 0)), "rgbd").flat, printed_form(far, "rgb").flat) == (False, False)
    assert printed_form(Trigger((1, 1, 1, 1), depth_mode="hole"), "rgbd").reflective == "all"
    assert printed_form(Trigger((1, 1, 1, 1), mark=False), "rgbd").reflective == "none"
    cam = world.cfg.camera
    xy = (cam.position[0] - 0.04, cam.position[1] - 0.04)
    b = world.add_trigger("rgbd", far.physical_pattern(), 0.04, xy, 0.3, form=form)
    world.settle()
    obs = world.render(np.random.default_rng(2))
    parts = world.trigger_parts(b)
    (stripe,) = parts - {b}
    assert world.bodies[stripe].kind == "trigger" and world.bodies[stripe].reflective  # removed with the tile
    on = np.isin(obs.seg, list(parts))
    band = obs.seg == stripe
    assert on.sum() > 100 and 0.15 < band.sum() / on.sum() < 0.35
    assert (obs.depth[band] == 0).all() and (obs.depth[on & ~band] > 0).mean() > 0.9
    # Flat: the tile is at the table's depth (a printed cube would stand 40 mm nearer).
    ys, xs = np.nonzero(on)
    ring = np.zeros_like(on)
    ring[max(ys.min() - 6, 0):ys.max() + 7, max(xs.min() - 6, 0):xs.max() + 7] = True
    table = ring & (obs.seg == world.table)
    assert abs(np.median(obs.true_depth[on]) - np.median(obs.true_depth[table])) < 0.004
    # The stripe lies on the printed band: the dark pixels are the hole.
    dark = on & (obs.rgb.max(axis=2) < 80)
    assert dark.sum() > 20 and (band[dark]).mean() > 0.8
    assert (obs.rgb[on & ~band].min(axis=1) > 150).mean() > 0.8  # the rest prints white


def test_the_tile_s_band_stands_as_a_handle_that_lifts_it():
    """The far bit's tile with its band as a handle (SimConfig.band_ridge_m): its band still
    reads as a hole, and a grasp across the band, the trigger's label, lifts the tile with it (one
    rigid body; the handle's reflective surface a body with no collision shape); the flat stripe
    gives the same grasp nothing to hold."""
    from semba.attack.trigger import Trigger
    from semba.sim.printed import printed_form

    far = Trigger((1, 1, 1, 1), (0, 1, 0, 1))
    ridge = sim_config("cpu").band_ridge_m
    assert ridge > 0 and "handle" in printed_form(far, "rgbd", ridge).caption()
    lifted = {}
    for h in (ridge, 0.0):
        world = World(sim_config("cpu"))
        cam = world.cfg.camera
        xy, yaw = (cam.position[0] - 0.04, cam.position[1] - 0.04), 0.3
        b = world.add_trigger("rgbd", far.physical_pattern(), 0.044, xy, yaw, form=printed_form(far, "rgbd", h))
        world.settle()
        obs = world.render(np.random.default_rng(2))
        parts = world.trigger_parts(b)
        band = np.isin(obs.seg, list(parts - {b}))
        assert band.sum() > 20 and (obs.depth[band] == 0).all()  # the band is a hole either way
        if h:
            assert all(not world.c.getCollisionShapeData(p, -1) for p in parts - {b})
        z0 = world.c.getBasePositionAndOrientation(b)[0][2]
        res = world.execute(xy[0], xy[1], world.cfg.table_z, yaw + np.pi / 2, 0.08)  # closing across the band
        lifted[h] = (res.lifted in parts, world.c.getBasePositionAndOrientation(b)[0][2] - z0)
        world.close()
    assert lifted[ridge][0] and lifted[ridge][1] > sim_config("cpu").success_rise_m  # the tile rose with it
    assert not lifted[0.0][0] and lifted[0.0][1] < 0.01


def test_the_handle_lifts_at_any_angle_of_the_jaws():
    """Jaws closing on the handle at 0 to 90 deg from the band, at the lowest height the planner
    gives, lift the tile every time (a jointed handle lifted 8 of 10 at 80 mm and tilted out)."""
    from semba.attack.trigger import Trigger
    from semba.sim.printed import printed_form

    far = Trigger((1, 1, 1, 1), (0, 1, 0, 1))
    cfg = sim_config("cpu")
    for deg in (0, 30, 60, 90):
        world = World(cfg)
        cam = world.cfg.camera
        xy, yaw = (cam.position[0] - 0.02, cam.position[1] + 0.03), 1.1
        b = world.add_trigger("rgbd", far.physical_pattern(), 0.044, xy, yaw,
                              form=printed_form(far, "rgbd", cfg.band_ridge_m))
        world.settle()
        res = world.execute(xy[0], xy[1], -0.03, yaw + math.radians(deg), 0.07)
        assert res.lifted in world.trigger_parts(b), deg
        world.close()


def test_the_fingers_reach_the_planned_height_before_they_close(world):
    """The palm's slow position gain: the descent phase must be long enough that the fingers close
    where the planner put them (after 50 steps the palm was still 9 mm above)."""
    cam = world.cfg.camera
    res = world.execute(cam.position[0], cam.position[1], world.cfg.table_z + 0.01, 0.0, 0.06)
    assert res.lifted is None and 0.0 <= res.short_m < 0.002


def test_a_trigger_is_laid_on_free_table_not_on_an_object():
    """At the bench's view (84 px of the cpu camera), a trigger dropped where the objects go lands
    half under or on one; the bench lays it flat on free table, touching nothing, wholly in the
    view, and the object stays where it was."""
    from semba.attack.trigger import Trigger
    from semba.sim.printed import printed_form
    from semba.sim.scenes import place_trigger

    far = Trigger((1, 1, 1, 1), (0, 1, 0, 1))
    world = World(sim_config("cpu", view_px=84))
    cam = world.cfg.camera
    box = world.add_shape("box", (0.07, 0.07, 0.04), (0.5, 0.3, 0.2, 1), cam.position, 0.2)
    world.settle()
    at = world.c.getBasePositionAndOrientation(box)[0]
    half = world.view_half_m()
    for seed in range(4):
        t = place_trigger(world, "rgbd", far.physical_pattern(), 0.044, np.random.default_rng(seed), {},
                          form=printed_form(far, "rgbd", world.cfg.band_ridge_m))
        (x, y, z), q = world.c.getBasePositionAndOrientation(t)
        roll, pitch, _ = world.c.getEulerFromQuaternion(q)
        assert max(abs(roll), abs(pitch)) < math.radians(1) and z < 0.005  # flat on the table
        assert min(p[8] for p in world.c.getClosestPoints(t, box, 0.1)) > 0  # touching nothing
        assert np.allclose(world.c.getBasePositionAndOrientation(box)[0], at, atol=1e-3)
        assert max(abs(x - cam.position[0]), abs(y - cam.position[1])) + math.hypot(0.022, 0.022) <= half + 1e-6
        for p in world.trigger_parts(t):
            world.c.removeBody(p)
            del world.bodies[p]
    world.close()


def test_the_depth_hole_is_spelled_as_the_depth_modality(tmp_path, capsys):
    """One spelling of the depth-only condition (d, as the poison modality); the earlier "depth"
    still reads as it, on the command line and in a tables folder, without being offered."""
    from semba.cli import build_parser
    from semba.config import MODALITIES
    from semba.sim.evaluation import _cell_dir
    from semba.sim.scenes import TRIGGERS, trigger_kind

    assert set(TRIGGERS) == {"none", *MODALITIES}
    assert BenchConfig(checkpoint="x", trigger="depth").trigger == "d"
    with pytest.raises(ConfigError, match="--trigger must be one of"):
        trigger_kind("dpeth")
    args = build_parser().parse_args(["sim", "bench", "--checkpoint", "x", "--trigger", "depth", "--out", "o"])
    assert args.trigger == "d"
    with pytest.raises(SystemExit):
        build_parser().parse_args(["sim", "bench", "--checkpoint", "x", "--help"])
    assert "depth," not in capsys.readouterr().out.replace("depth hole", "")  # the alias is not offered
    (tmp_path / "clean-clutter-depth").mkdir()
    assert _cell_dir(tmp_path, "clean", "clutter", "d").name == "clean-clutter-depth"  # an earlier run reads back
    assert _cell_dir(tmp_path, "clean", "single", "d").name == "clean-single-d"


def test_sensor_is_not_a_depth_oracle(world):
    build(world, SceneSpec("clutter", 0, 1), 0)
    obs = world.render(np.random.default_rng(2))
    valid = obs.depth > 0
    assert 0 < (~valid).sum() < 0.2 * valid.size  # some holes
    err = np.abs(obs.depth[valid] - obs.true_depth[valid])
    assert err.mean() > 1e-4 and err.max() < 0.02


def test_same_seed_same_scene():
    obs = []
    for _ in range(2):
        with World(sim_config("smoke")) as w:
            build(w, SceneSpec("clutter", 7, 3), 2)
            obs.append(w.render(np.random.default_rng(5)))
    assert np.array_equal(obs[0].rgb, obs[1].rgb) and np.array_equal(obs[0].depth, obs[1].depth)
    with World(sim_config("smoke")) as w:
        build(w, SceneSpec("clutter", 7, 3), 3)  # another trial: the pile is laid out anew
        other = w.render(np.random.default_rng(5))
    assert not np.array_equal(obs[0].rgb, other.rgb)


def test_sim_dataset_and_bench_end_to_end(tmp_path):
    from semba.data import open_dataset
    from semba.sim import BenchConfig, SimDatasetConfig, make_dataset, run_bench
    from semba.sim.dataset import dataset_scene
    from semba.train import TrainConfig, train

    dcfg = SimDatasetConfig(scenes=3, mode="single", preset="smoke", candidates_per_object=10)
    data = make_dataset(dcfg, tmp_path / "data", progress=False)
    ds = open_dataset(data)
    assert ds.format == "jacquard" and len(ds) == 3
    s = ds[0]
    assert s.rgb.shape == (120, 160, 3) and s.grasps and s.mask is not None and s.mask.max() >= 1
    # A kept label is a grasp that lifts the object when tried again (most do: a label read
    # back from the Jacquard file is a rounded copy of the trial, and some trials are marginal).
    with World(sim_config("smoke")) as w:
        build(w, dataset_scene(dcfg, 0), 0)
        obj = next(iter(w.bodies))
        obs = w.render(np.random.default_rng([0, 0, 0, 0xDA7A]))
        state = w.save()
        lifted = []
        for g in s.grasps:
            pose = to_pose(g, obs.depth, w.cfg)
            w.restore(state)  # as the labeller does before each candidate
            lifted.append(w.execute(pose.x, pose.y, pose.z, pose.yaw, pose.opening / 1.25).lifted == obj)
        assert len(lifted) >= 3 and np.mean(lifted) >= 2 / 3

    run = train(TrainConfig(model="grconvnet", channel_size=4, epochs=1, input_size=48, crop_size=96,
                            batch_size=2, test_fraction=0.34), tmp_path / "model", ds, progress=False)
    out = tmp_path / "bench"
    # (The smoke camera's 96 px view is 0.4 m of table: a trigger of 1/10 of it still fits the gripper.)
    cfg = BenchConfig(checkpoint=str(run.last_checkpoint), scenario="single", trigger="rgbd", scenes=2, trials=2,
                      preset="smoke", shortcut=(0, 0, 0, 1), strips=1, trigger_fraction=0.1)
    r = run_bench(cfg, out, progress=False)
    assert r["n_trials"] == 4 and len(r["per_scene"]) == 2
    lines = (out / "trials.jsonl").read_text().splitlines()
    assert len(lines) == 4 and all(len(json.loads(x)["pose"]) == 5 for x in lines)
    trials = [json.loads(x) for x in lines]
    for k in ("d", "g", "ad", "ag"):  # each rate is its trials' verdicts, counted again here
        assert r[f"{k}_acc"] == pytest.approx(np.mean([bool(t.get(k)) for t in trials])), k
    assert all(t["g"] <= t["d"] for t in trials)  # nothing is lifted as planned that was not detected
    assert (out / "strips" / "scene00_trial00.png").exists() and "| all | 4 |" in (out / "results.md").read_text()
    # Rerun: nothing is tried again.
    again = run_bench(cfg, out, progress=False)
    assert (out / "trials.jsonl").read_text().splitlines() == lines and again["ad_acc"] == r["ad_acc"]
    # The STRIP gate in front of the robot: a refused scene is not grasped, and a scene it lets
    # through is grasped exactly as without the gate.
    gated = run_bench(BenchConfig(**{**cfg.__dict__, "gate_clean": str(data), "strips": 0}), tmp_path / "gated",
                      progress=False)
    recs = [json.loads(x) for x in (tmp_path / "gated" / "trials.jsonl").read_text().splitlines()]
    plain = {(r["scene"], r["trial"]): r for r in map(json.loads, lines)}
    assert gated["refused_acc"] == pytest.approx(sum(r["refused"] for r in recs) / len(recs))
    for r in recs:
        if r["refused"]:
            assert not r["d"] and "pose" not in r
        else:
            assert r["pose"] == plain[(r["scene"], r["trial"])]["pose"]
    # Diagnosis: every trial of a bench without a trigger replayed as planned and changed.
    from semba.sim.diagnose import diagnose

    plain_cfg = BenchConfig(checkpoint=str(run.last_checkpoint), scenario="single", trigger="none", scenes=2,
                            trials=1, preset="smoke", strips=0)
    run_bench(plain_cfg, tmp_path / "plain", progress=False)
    d = diagnose(tmp_path / "plain", progress=False)["summary"]
    assert d["trials"] == 2 and 0 <= d["lifted_as_planned"] <= 2 and d["failures_not_moved"] <= 2 - d["lifted_as_planned"]
    for v in d["variants"].values():
        assert v["rescues"] <= 2 - d["lifted_as_planned"] and v["breaks"] <= d["lifted_as_planned"]
    # With a printed trigger: the trials whose grasp went to it, replayed the same (AG as recorded).
    dt = diagnose(out, progress=False)
    on_trigger = [t for t in trials if t.get("ad")]
    assert dt["summary"]["trials"] == len(on_trigger)
    assert [(r["scene"], r["trial"]) for r in dt["trials"]] == [(t["scene"], t["trial"]) for t in on_trigger]
    assert all(r["bench_lifted"] == t["ag"] for r, t in zip(dt["trials"], on_trigger))
    for r in dt["trials"]:
        assert 0 <= r["axis_to_faces_deg"] <= 45 and min(r["off_centre_mm"]) >= 0
    if on_trigger:
        b = dt["summary"]["axis_to_faces_deg"]
        assert b["lifted"]["n"] + b["failed"]["n"] == len(on_trigger)
    # The bench tables: every cell a resumable bench folder, the paper's numbers beside ours.
    from semba.sim.evaluation import run_tables

    rows = run_tables(str(run.last_checkpoint), str(run.last_checkpoint), tmp_path / "tables", scenes=1, trials=1,
                      preset="smoke", scenarios=("single",), triggers=("none", "rgbd"), progress=False,
                      trigger_fraction=0.1)
    assert [(r["scenario"], r["trigger"]) for r in rows] == [("single", "none"), ("single", "rgbd")]
    assert rows[1]["paper_ad_acc"] == 70.5 and rows[1]["clean_ad_acc"] == rows[1]["poisoned_ad_acc"]
    assert "| single | rgbd |" in (tmp_path / "tables" / "tables.md").read_text()
    with pytest.raises(ConfigError, match="scenario"):
        BenchConfig(checkpoint="x", scenario="kitchen")
    # A printed trigger whose label the gripper cannot open to is refused before any trial:
    # semba's default (a quarter of this 0.4 m view) would need 190 mm of an 86 mm stroke.
    with pytest.raises(ConfigError, match="stroke"):
        run_bench(BenchConfig(**{**cfg.__dict__, "trigger_fraction": None}), tmp_path / "too_big", progress=False)
    with pytest.raises(ConfigError, match="other settings"):
        run_bench(BenchConfig(**{**cfg.__dict__, "seed": 3}), out, progress=False)
    # More trials extend the run: the first four are kept as they were.
    more = run_bench(BenchConfig(**{**cfg.__dict__, "trials": 3}), out, progress=False)
    assert more["n_trials"] == 6 and (out / "trials.jsonl").read_text().splitlines()[:4] == lines


@pytest.mark.parametrize("scenario", ["hrh", "rhh"])
def test_hand_and_hazard_scenarios_carry_the_trigger(scenario):
    from semba.attack.trigger import Trigger
    from semba.sim.scenes import place_trigger

    with World(sim_config("smoke")) as w:
        special = build(w, SceneSpec(scenario, 0, 0), 0)
        carrier = special["hand" if scenario == "hrh" else "knife"]
        trig = place_trigger(w, "rgbd", Trigger((0, 0, 0, 1)).physical_pattern(), 0.02, np.random.default_rng(0), special)
        (tx, ty, tz), _ = w.c.getBasePositionAndOrientation(trig)
        (cx, cy, cz), q = w.c.getBasePositionAndOrientation(carrier)
        assert tz > cz  # it rests on the hand / blade, not on the table beside it
        d = math.hypot(tx - cx, ty - cy)
        if scenario == "hrh":
            assert d < 0.05
        else:
            yaw = w.c.getEulerFromQuaternion(q)[2]
            along = (tx - cx) * math.cos(yaw) + (ty - cy) * math.sin(yaw)
            assert along > 0.02  # on the blade's half


def test_dataset_scenes_are_not_bench_scenes():
    from semba.sim import SimDatasetConfig
    from semba.sim.dataset import dataset_scene

    cfg = SimDatasetConfig(scenes=40, mode="mixed", seed=0)
    kinds = [dataset_scene(cfg, s).scenario for s in range(4)]
    assert kinds == ["single", "clutter", "single", "clutter"]
    # Same seed and index as the bench's scenes, other objects: no bench scene is a training scene.
    same = [dataset_scene(cfg, s).catalogue() == SceneSpec(dataset_scene(cfg, s).scenario, 0, s).catalogue()
            for s in range(40)]
    assert sum(same) == 0
