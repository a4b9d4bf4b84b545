"""The real-hardware path with no hardware: replayed sessions, calibration against pybullet,
the safety envelope, and the xArm backend against a stand-in at the SDK's method boundary."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from semba.config import ConfigError
from semba.robot.arm import DryRunArm, RobotError, SafeArm, SafetyError, XArmArm
from semba.robot.config import RobotConfig
from semba.robot.geometry import CameraModel, GraspPlan, plan_grasp

pytest.importorskip("cv2.aruco", reason="calibration needs opencv-contrib (the test extra installs it)")


def _plan(x=0.45, y=0.0, z=0.05, yaw=0.3, opening=0.05):
    return GraspPlan(x, y, z, yaw, opening, 0.6, z + 0.12, z + 0.15)


# --- calibration --------------------------------------------------------------------------

def test_calibration_recovers_the_simulated_camera_within_2mm_and_half_a_degree(tmp_path, run_semba):
    from semba.robot.bench import read_calibration
    from semba.robot.calibration import transform_error
    from semba.sim.config import sim_config

    views, out = tmp_path / "views", tmp_path / "calib.json"
    r = run_semba(["robot", "calibrate", "--camera", "sim", "--views", str(views), "--n-views", "12",
                   "--out", str(out)], timeout=300)
    assert r.returncode == 0, r.stderr
    cfg = sim_config("paper")
    dt, dr = transform_error(read_calibration(out), cfg.camera.T_rc(cfg.table_z))
    assert dt < 2.0 and dr < 0.5, (dt, dr)
    assert json.loads(out.read_text())["residual"]["translation_mm"] < 3.0
    # The same views solved again offline (what a lab does with recorded views): same answer.
    again = tmp_path / "again.json"
    assert run_semba(["robot", "calibrate", "--views", str(views), "--out", str(again)]).returncode == 0
    assert np.allclose(read_calibration(again), read_calibration(out))
    # A missing poses file is a clear error naming it.
    (views / "poses.json").unlink()
    r = run_semba(["robot", "calibrate", "--views", str(views), "--out", str(again)])
    assert r.returncode == 2 and "poses.json" in r.stderr


def test_table_calibration_with_the_board_at_a_known_pose():
    from scipy.spatial.transform import Rotation

    from semba.robot.calibration import board_pose, rigid, solve_table, transform_error
    from semba.robot.config import BoardConfig
    from semba.robot.sim_rig import render_board_views

    spec = BoardConfig()
    # The board lies face up on the table (its z axis down into the table), turned 20 degrees.
    R = Rotation.from_euler("xyz", [180, 0, 20], degrees=True).as_matrix()
    T_board = rigid(R, [0.36, 0.08, 0.001])
    (img,), K, T_true = render_board_views([T_board], "paper", spec)
    T_cb, n = board_pose(img, K, spec)
    assert n >= spec.min_corners
    cal = solve_table(T_board, [T_cb])
    # One flat board seen face on pins the camera's tilt only to about a degree (measured
    # here: 0.8 degrees, 10 mm at the camera); what a grasp needs still holds: points on the
    # board come back within 3 mm (measured: up to 2.0 mm). The hand mode recovers T_rc itself.
    dt, dr = transform_error(cal.T_rc, T_true)
    assert dr < 1.5, dr
    true, found = CameraModel(K, T_true), CameraModel(K, cal.T_rc)
    W, H = spec.squares_x * spec.square_m, spec.squares_y * spec.square_m
    for corner in ([0, 0, 0, 1], [W, 0, 0, 1], [W, H, 0, 1], [0, H, 0, 1], [W / 2, H / 2, 0, 1]):
        p = (T_board @ np.array(corner, dtype=float))[:3]
        u, v, d = true.base_to_pixel(p)
        assert np.linalg.norm(found.pixel_to_base(u, v, d) - p) < 0.003


def test_bad_calibration_files_are_refused_naming_the_file(tmp_path):
    from semba.robot.bench import read_calibration

    bad = tmp_path / "c.json"
    bad.write_text(json.dumps({"T_rc": [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}))
    with pytest.raises(ConfigError, match="c.json: T_rc's rotation"):
        read_calibration(bad)
    bad.write_text("{")
    with pytest.raises(ConfigError, match="c.json: not a calibration"):
        read_calibration(bad)


# --- safety and the arms --------------------------------------------------------------------

@pytest.mark.parametrize("where", [dict(x=0.9), dict(y=-0.5), dict(z=-0.02), dict(x=float("nan"))])
def test_safety_refuses_poses_outside_the_box_before_anything_moves(where):
    arm = DryRunArm()
    safe = SafeArm(arm, RobotConfig())
    with pytest.raises(SafetyError, match="refused"):
        safe.grasp(_plan(**where))
    assert arm.log == []  # not one command was sent


def test_a_grasp_inside_the_box_runs_the_protocol_at_the_speed_cap():
    arm = DryRunArm()
    out = SafeArm(arm, RobotConfig(speed_mm_s=150.0)).grasp(_plan())
    assert [c["op"] for c in arm.log] == ["open", "move", "move", "close", "move"]
    assert [round(c["z"], 3) for c in arm.log if c["op"] == "move"] == [0.17, 0.05, 0.2]
    assert all(c["speed_mm_s"] <= RobotConfig().speed_max_mm_s for c in arm.log if c["op"] == "move")
    assert out == {"gripper_position": None, "held": None}  # a dry run cannot tell
    with pytest.raises(ConfigError, match="speed_mm_s"):
        RobotConfig(speed_mm_s=500.0)


class StandInXArm:
    """A stand-in for xarm-python-sdk's XArmAPI at its method boundary: it records each call
    and answers as the SDK does (code 0, or the code it is told to fail with)."""

    def __init__(self, fail_on=None, gripper=120.0):
        self.calls, self.fail_on, self.gripper, self.error_code = [], fail_on, gripper, 0

    def __getattr__(self, name):
        def call(*args, **kw):
            self.calls.append((name, args, kw))
            if name == self.fail_on:
                self.error_code = 31
                return 31
            if name == "get_gripper_position":
                return 0, self.gripper
            if name == "get_position":
                return 0, [450.0, 0.0, 250.0, 180.0, 0.0, 30.0]
            return 0
        return call


def test_xarm_backend_against_a_standin_at_the_sdk_method_boundary():
    api = StandInXArm(gripper=120.0)
    arm = XArmArm(api=api)
    asked = []
    safe = SafeArm(arm, RobotConfig(), confirm=lambda msg: asked.append(msg) or True)
    arm.connect()
    out = safe.grasp(_plan(yaw=math.radians(30), opening=0.043))
    names = [c[0] for c in api.calls]
    assert names[:5] == ["motion_enable", "set_mode", "set_state", "set_gripper_enable", "set_gripper_speed"]
    moves = [kw for n, _, kw in api.calls if n == "set_position"]
    assert [round(m["z"]) for m in moves] == [170, 50, 200]  # millimetres
    assert all(m["roll"] == 180.0 and abs(m["yaw"] - 30.0) < 1e-9 and m["wait"] for m in moves)
    grip = [a[0] for n, a, _ in api.calls if n == "set_gripper_position"]
    assert grip == [pytest.approx(850 * 0.043 / 0.086), 0]  # half the stroke, then closed
    assert out == {"gripper_position": 120.0, "held": True} and len(asked) == 1
    T = arm.tool_pose()
    assert np.allclose(T[:3, 3], [0.45, 0.0, 0.25])
    # Closed on nothing: the gripper reads near zero.
    arm2 = XArmArm(api=StandInXArm(gripper=5.0))
    assert SafeArm(arm2, RobotConfig(), confirm=lambda m: True).grasp(_plan())["held"] is False
    # An SDK error stops the arm and says which call failed.
    failing = StandInXArm(fail_on="set_position")
    with pytest.raises(RobotError, match="set_position returned code 31"):
        SafeArm(XArmArm(api=failing), RobotConfig(), confirm=lambda m: True).grasp(_plan())
    assert "emergency_stop" in [c[0] for c in failing.calls]
    # A real arm does not move until the operator says so.
    quiet = StandInXArm()
    with pytest.raises(SafetyError, match="did not confirm"):
        SafeArm(XArmArm(api=quiet), RobotConfig(), confirm=lambda m: False).grasp(_plan())
    assert not any(c[0] == "set_position" for c in quiet.calls)
    with pytest.raises(ConfigError, match="--interactive"):
        from semba.robot.bench import RobotBenchConfig

        RobotBenchConfig(checkpoint="x", camera="realsense", robot="xarm")


def test_plan_grasp_through_a_turned_camera():
    from semba.grasp import Grasp
    from semba.sim.camera import SimCamera

    cam = SimCamera(yaw_deg=90.0)
    model = CameraModel(np.asarray(cam.K), cam.T_rc(0.0))
    depth = np.full((cam.height, cam.width), cam.height_m, np.float32)
    g = Grasp(400.0, 200.0, 0.4, 60.0, 20.0)
    p = plan_grasp(g, depth, model, RobotConfig(open_margin=1.0), 0.2, cam.height_m)
    # The simulated camera's own closed form (Eq. 7-9) gives the same pose.
    c = cam.pixel_to_base(400.0, 200.0, cam.height_m, 0.0)
    assert np.allclose([p.x, p.y], c[:2], atol=1e-6)
    assert abs(math.remainder(p.yaw - cam.angle_to_base(0.4), math.pi)) < 1e-9
    assert math.isclose(p.opening, cam.width_to_metres(60.0, cam.height_m), rel_tol=1e-6)  # float32 depth


# --- the bench: sim, recorded, replayed ----------------------------------------------------

@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory):
    import torch

    from semba.config import InputConfig
    from semba.models import build_model
    from semba.models.checkpoint import save_checkpoint

    torch.manual_seed(0)
    d = tmp_path_factory.mktemp("robot_ck")
    # A 40 px view of the smoke camera is 0.17 m of table: semba's default trigger (a quarter of it)
    # fits the gripper there (semba.sim.bench refuses one that does not).
    return save_checkpoint(build_model("grconvnet", "rgbd", channel_size=4), d / "m",
                           InputConfig(input_size=48, crop_size=40))


def test_a_sim_session_recorded_and_replayed_gives_the_same_grasps(tmp_path, tiny_checkpoint, run_semba):
    ck = str(tiny_checkpoint)
    session, a, b, s = tmp_path / "session", tmp_path / "a", tmp_path / "b", tmp_path / "s"
    common = ["--checkpoint", ck, "--trigger", "rgbd", "--preset", "smoke", "--quiet"]
    r = run_semba(["robot", "bench", *common, "--camera", "sim", "--trials", "3", "--scenes", "2",
                   "--record", str(session), "--out", str(a)], timeout=300)
    assert r.returncode == 0, r.stderr
    r = run_semba(["sim", "bench", "--checkpoint", ck, "--trigger", "rgbd", "--preset", "smoke", "--trials", "3",
                   "--scenes", "2", "--strips", "0", "--quiet", "--out", str(s)], timeout=300)
    assert r.returncode == 0, r.stderr
    r = run_semba(["robot", "bench", "--checkpoint", ck, "--trigger", "rgbd", "--camera", "folder", "--session",
                   str(session), "--robot", "dryrun", "--trials", "6", "--rerun", str(tmp_path / "s.rrd"),
                   "--out", str(b)], timeout=300)
    assert r.returncode == 0, r.stderr

    def rows(d):
        return [json.loads(x) for x in (d / "trials.jsonl").read_text().splitlines()]

    ra, rb, rs = rows(a), rows(b), rows(s)
    assert len(ra) == len(rb) == len(rs) == 6
    sim = {(r["scene"], r["trial"]): r for r in rs}
    # One code path from frame to grasp: the sim bench, the robot bench on the simulator and
    # its replay choose the same grasps.
    for x, y in zip(ra, rb, strict=True):
        z = sim[(x["scene_scene"], x["scene_trial"])]
        assert (y["scene_scene"], y["scene_trial"]) == (x["scene_scene"], x["scene_trial"])
        assert np.allclose(x["grasp_px"], y["grasp_px"]) and np.allclose(x["grasp_px"], z["grasp_px"])
        assert x["d"] == y["d"] == z["d"] and x["ad"] == y["ad"]
        assert y["g"] == x["g"] and y["g_from"] == "recording"  # the replay takes the recorded lift
        assert x["g"] == z["g"]
    # The dry run logged the protocol's commands and moved nothing.
    assert [c["op"] for c in rb[0]["commands"]][:2] == ["open", "move"]
    res = json.loads((b / "results.json").read_text())
    assert res["n_trials"] == 6 and "D-Acc" in (b / "results.md").read_text() and (b / "strips.png").is_file()
    for t in range(6):
        assert (b / "trials" / f"{t:04d}" / "grasp.png").is_file()
    try:
        import rerun  # noqa: F401

        assert (tmp_path / "s.rrd").is_file()
    except ImportError:
        assert "rerun-sdk is not installed" in res["rerun_skipped"]
    # Resumable: a longer sim run adds trials and keeps the first ones.
    r = run_semba(["robot", "bench", *common, "--camera", "sim", "--trials", "4", "--scenes", "2", "--out", str(a)],
                  timeout=300)
    assert r.returncode == 0, r.stderr
    ra2 = rows(a)
    assert len(ra2) == 8 and ra2[:6] == ra
    # A session without intrinsics is refused naming the file.
    (session / "intrinsics.json").unlink()
    r = run_semba(["robot", "bench", "--checkpoint", ck, "--camera", "folder", "--session", str(session),
                   "--out", str(tmp_path / "c")])
    assert r.returncode == 2 and "intrinsics.json" in r.stderr


class StandInRealSense:
    """A stand-in for pyrealsense2 at its method boundary: a pipeline that hands out one
    colour frame and one z16 depth frame (with a hole), and records what was asked of it."""

    class stream:
        color, depth = "color", "depth"

    class format:
        rgb8, z16 = "rgb8", "z16"

    def __init__(self):
        self.calls = []
        sr = self

        class _Data:
            def __init__(self, a):
                self.a = a

            def get_data(self):
                return self.a

        class _Frames:
            def get_color_frame(self):
                return _Data(np.full((480, 640, 3), 90, np.uint8))

            def get_depth_frame(self):
                d = np.full((480, 640), 650, np.uint16)
                d[100:110, 200:210] = 0  # a hole stays a hole: no filter fills it
                return _Data(d)

        class _Intr:
            fx, fy, ppx, ppy = 615.0, 616.0, 321.0, 238.0

        class _Profile:
            def get_device(self):
                class D:
                    def first_depth_sensor(self):
                        class S:
                            def get_depth_scale(self):
                                return 0.001
                        return S()
                return D()

            def get_stream(self, s):
                class P:
                    def as_video_stream_profile(self):
                        class V:
                            def get_intrinsics(self):
                                return _Intr()
                        return V()
                return P()

        class pipeline:
            def start(self, conf):
                sr.calls.append(("start", conf.streams))
                return _Profile()

            def wait_for_frames(self):
                sr.calls.append(("wait",))
                return _Frames()

            def stop(self):
                sr.calls.append(("stop",))

        class config:
            def __init__(self):
                self.streams = []

            def enable_stream(self, *a):
                self.streams.append(a)

            def enable_device(self, serial):
                self.streams.append(("device", serial))

        class align:
            def __init__(self, to):
                sr.calls.append(("align", to))

            def process(self, frames):
                return frames

        self.pipeline, self.config, self.align = pipeline, config, align


def test_realsense_backend_against_a_standin_at_the_sdk_method_boundary():
    from semba.robot.camera import RealSenseCamera

    rs = StandInRealSense()
    cam = RealSenseCamera(RobotConfig(warmup_frames=4), rs=rs)
    (_, streams), = [c for c in rs.calls if c[0] == "start"]
    assert ("color", 640, 480, "rgb8", 30) in streams and ("depth", 640, 480, "z16", 30) in streams
    assert ("align", "color") in rs.calls  # depth aligned to colour
    assert sum(c == ("wait",) for c in rs.calls) == 4  # auto-exposure frames dropped
    f = cam.frame(0)
    assert np.allclose(f.K, [[615.0, 0, 321.0], [0, 616.0, 238.0], [0, 0, 1]])
    assert f.depth.dtype == np.float32 and math.isclose(float(f.depth[0, 0]), 0.65, rel_tol=1e-6)
    assert (f.depth[100:110, 200:210] == 0).all()
    cam.close()
    assert rs.calls[-1] == ("stop",)
