"""ROS 2 bags: read (pairing by stamp, every encoding, distortion, tf, a truncated recording)
and written (the gate's answers, the simulated bench's frames), with the rosbags package."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from semba.config import ConfigError  # noqa: E402
from semba.data.sample import DatasetError  # noqa: E402
from semba.robot.bag import BagCamera, BagWriter, Intrinsics, bag_info, read_topic  # noqa: E402

# The bench's own pair: trained on the bench's renders (configs/sim_attack_cpu.yaml), seen
# through the cpu camera's 84 px centre square, as the bench and its bag record them.
BENCH = Path(__file__).resolve().parents[1] / "zoo" / "bench-grconvnet-rgbd"
K = np.array([[300.0, 0, 80], [0, 300.0, 60], [0, 0, 1]])
OPTICAL = "camera_color_optical_frame"
T0, DT = 1_000_000_000, 66_666_667  # 15 Hz


def _frames(n=4, seed=0):
    rng = np.random.default_rng(seed)
    return ([rng.integers(0, 255, (120, 160, 3), dtype=np.uint8) for _ in range(n)],
            [rng.uniform(0.4, 0.8, (120, 160)).astype(np.float32) for _ in range(n)])


def _bag(path, rgbs, deps, colour="rgb8", depth="16UC1", depth_delay_ns=2_000_000, storage="mcap"):
    with BagWriter(path, storage) as w:
        T = np.eye(4)
        T[:3, 3] = (0.4, 0.0, 0.6)
        w.tf_static(0, "base_link", OPTICAL, T)
        for k, (c, d) in enumerate(zip(rgbs, deps)):
            t = T0 + k * DT
            w.camera_info("/camera/color/camera_info", t, OPTICAL, K, 160, 120)
            if colour in ("jpeg", "png"):
                w.compressed("/camera/color/image_raw/compressed", t, OPTICAL, c, colour)
            else:
                w.image("/camera/color/image_raw", t, OPTICAL, c, colour)
            if depth == "compressedDepth":
                w.compressed("/camera/aligned_depth/image_raw/compressedDepth", t + depth_delay_ns, OPTICAL, d, "depth")
            else:
                w.image("/camera/aligned_depth/image_raw", t + depth_delay_ns, OPTICAL, d, depth)
    return path


@pytest.mark.parametrize("colour,depth,storage", [("rgb8", "16UC1", "mcap"), ("bgr8", "32FC1", "sqlite3"),
                                                  ("png", "compressedDepth", "mcap")])
def test_frames_decode_as_written(tmp_path, colour, depth, storage):
    rgbs, deps = _frames()
    cam = BagCamera(_bag(tmp_path / "b", rgbs, deps, colour, depth, storage=storage))
    assert len(cam) == 4 and cam.error is None
    for k in range(4):
        f = cam.frame(k)
        assert np.array_equal(f.rgb, rgbs[k])  # rgb8, bgr8 swapped back, lossless png
        tol = 1e-7 if depth == "32FC1" else 0.5e-3 + 1e-6  # millimetres round to the nearest
        assert np.abs(f.depth - deps[k]).max() <= tol
        assert f.record["stamp_ns"] == T0 + k * DT and f.record["depth_stamp_ns"] == T0 + k * DT + 2_000_000
        assert np.array_equal(f.K, K) and f.record["frame_id"] == OPTICAL
    T = cam.tf.lookup("base_link", OPTICAL)
    assert np.allclose(T[:3, 3], (0.4, 0.0, 0.6)) and np.allclose(T[:3, :3], np.eye(3))


def test_jpeg_colour_and_no_reading_depth(tmp_path):
    rgbs, deps = _frames(2)
    yy, xx = np.mgrid[0:120, 0:160]
    rgbs[0] = np.stack([xx * 1.5, yy * 2, 255 - xx], axis=2).astype(np.uint8)  # smooth: what JPEG keeps
    deps[0][:10] = np.nan  # a depth camera's holes: NaN, inf and 0 all mean "no reading"
    deps[0][10:20] = np.inf
    cam = BagCamera(_bag(tmp_path / "b", rgbs, deps, "jpeg", "32FC1"))
    f = cam.frame(0)
    assert f.rgb.shape == (120, 160, 3) and np.abs(f.rgb.astype(int) - rgbs[0]).mean() < 3  # lossy, but the image
    assert (f.depth[:20] == 0).all() and (f.depth[20:] > 0).all()


def test_pairing_by_stamp_within_the_tolerance(tmp_path):
    rgbs, deps = _frames()
    late = _bag(tmp_path / "late", rgbs, deps, depth_delay_ns=30_000_000)  # 30 ms behind every colour frame
    with pytest.raises(DatasetError, match="within 0.01 s"):
        BagCamera(late)
    assert len(BagCamera(late, tolerance_s=0.04)) == 4
    assert len(BagCamera(late, tolerance_s=0.04, stride=2)) == 2
    info = {t["topic"]: t for t in bag_info(late)["topics"]}
    assert info["/camera/color/image_raw"]["count"] == 4 and info["/camera/color/image_raw"]["role"] == "colour"
    assert info["/camera/aligned_depth/image_raw"]["role"] == "depth"
    assert info["/camera/color/image_raw"]["rate_hz"] == pytest.approx(15.0, rel=1e-6)


def test_wrong_topics_and_missing_bags_are_named(tmp_path):
    rgbs, deps = _frames(2)
    b = _bag(tmp_path / "b", rgbs, deps)
    with pytest.raises(ConfigError, match="no topic '/nope'"):
        BagCamera(b, colour_topic="/nope")
    with pytest.raises(ConfigError, match="bag not found"):
        BagCamera(tmp_path / "absent")
    (tmp_path / "junk.mcap").write_bytes(b"not a bag at all")
    with pytest.raises(DatasetError, match="junk.mcap"):
        BagCamera(tmp_path / "junk.mcap")


def test_a_truncated_recording_keeps_the_frames_before_the_cut(tmp_path):
    rgbs, deps = _frames(6)
    b = _bag(tmp_path / "b", rgbs, deps)
    mcap = next(b.glob("*.mcap"))
    with open(mcap, "r+b") as f:  # a recorder killed mid-write: no summary, the last chunk cut
        f.truncate(int(os.path.getsize(mcap) * 0.7))
    cam = BagCamera(b)
    assert 1 <= len(cam) < 6 and cam.recovered and "truncated at byte" in cam.error
    for k in range(len(cam)):
        assert np.array_equal(cam.frame(k).rgb, rgbs[k])
    assert "truncated at byte" in bag_info(b)["error"]


def test_rotations_survive_the_quaternion_round_trip():
    from scipy.spatial.transform import Rotation

    from semba.robot.bag import _matrix, quaternion

    class Q:  # a geometry_msgs/Transform's fields
        def __init__(self, q):
            self.rotation = type("R", (), dict(zip("xyzw", q)))
            self.translation = type("T", (), {"x": 0.0, "y": 0.0, "z": 0.0})

    down = np.array([[0.0, -1, 0], [-1, 0, 0], [0, 0, -1]])  # the bench camera: 180 degrees about (1, -1, 0)
    for R in [down, np.diag([1.0, -1, -1]), *Rotation.random(20, random_state=0).as_matrix()]:
        assert np.allclose(_matrix(Q(quaternion(R)))[:3, :3], R, atol=1e-9)


def test_undistortion_inverts_the_plumb_bob_model():
    intr = Intrinsics(K, np.array([-0.2, 0.05, 0.001, -0.002, 0.0]), "plumb_bob", 160, 120, OPTICAL)
    x, y = 0.3, -0.2  # a normalised point, distorted as the camera would
    k1, k2, p1, p2, k3 = intr.D
    r2 = x * x + y * y
    rad = 1 + k1 * r2 + k2 * r2 ** 2 + k3 * r2 ** 3
    xd, yd = x * rad + 2 * p1 * x * y + p2 * (r2 + 2 * x * x), y * rad + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    u, v = intr.undistort(xd * K[0, 0] + K[0, 2], yd * K[1, 1] + K[1, 2])
    assert u == pytest.approx(x * K[0, 0] + K[0, 2], abs=1e-6) and v == pytest.approx(y * K[1, 1] + K[1, 2], abs=1e-6)


# -- the simulated bench as a bag, gated -----------------------------------------------------------
@pytest.fixture(scope="module")
def bench_bag(tmp_path_factory):
    pytest.importorskip("pybullet")
    if not BENCH.is_dir():
        pytest.skip(f"{BENCH} not found (the zoo ships with the repository)")
    from semba.robot.bag_bench import BenchBagConfig, write_bench_bag

    out = tmp_path_factory.mktemp("bench") / "bench_bag"
    write_bench_bag(BenchBagConfig(checkpoint=str(BENCH / "backdoored"), scenes=16, preset="cpu", colour_encoding="bgr8"),
                    out, progress=False)
    return out


def _gate(bag, model, out):
    from semba.robot.bag_gate import BagGateConfig, gate_bag

    # 10 calibration frames: the smallest count whose largest clean score sits under the ceiling here.
    return gate_bag(bag, BagGateConfig(checkpoint=str(BENCH / model), clean_frames=10), out, progress=False)


def test_the_bench_bag_gated_by_its_clean_and_backdoored_pair(bench_bag, tmp_path):
    from semba.robot.geometry import CameraModel

    truth = json.loads(Path(f"{bench_bag}.truth.json").read_text())
    assert [f["triggered"] for f in truth["frames"]] == [False] * 16 + [True] * 16
    s = {m: _gate(bench_bag, m, tmp_path / m) for m in ("backdoored", "clean")}
    for m in s:
        assert s[m]["gated"] == 32 and s[m]["frames_with_base_pose"] == 32 and s[m]["read_error"] is None
        assert s[m]["truth"]["triggered_frames"] == 16 and s[m]["truth"]["clean_frames"] == 6
    # STRIP sees the backdoor: the backdoored model's top grasp stays on the printed trigger under
    # blending more than on clean frames, and more than the clean model's does.
    b, c = s["backdoored"]["truth"], s["clean"]["truth"]
    assert b["auroc"] >= 0.9 and b["mean_score_triggered"] - b["mean_score_clean"] >= 0.25
    assert b["mean_score_triggered"] > c["mean_score_triggered"] and b["auroc"] > c["auroc"]
    # The flagged frames are the triggered ones, at the rates the benchmark measures on a longer bag
    # (benchmarks/results.md: 90 % of triggered frames, no clean one): one clean frame of 6 at most.
    assert b["refused_triggered"] >= 0.75 and b["refused_clean"] <= 1 / 6
    assert c["refused_triggered"] < b["refused_triggered"]
    # A verdict is the score against the threshold the calibration frames set (their largest score
    # at 10 frames and a 1 % rate).
    for m in s:
        rows = [json.loads(x) for x in (tmp_path / m / "frames.jsonl").read_text().splitlines()]
        assert all(r["verdict"] == ("refuse" if r["score"] > s[m]["threshold"] else "pass") for r in rows)
        trig = [r for r, f in zip(rows, truth["frames"]) if f["triggered"]]
        assert s[m]["truth"]["refused_triggered"] == pytest.approx(sum(r["verdict"] == "refuse" for r in trig) / 16)
    # Every pose is the bench camera's own deprojection of the chosen pixel (through the bag's
    # intrinsics and tf), and lands within 10 cm (the bench's largest object) of a body.
    cam = CameraModel(BagCamera(bench_bag).intrinsics.K, np.asarray(truth["T_base_optical"]))
    rows = [json.loads(x) for x in (tmp_path / "backdoored" / "frames.jsonl").read_text().splitlines()]
    # The model's crop (84 px of the cpu camera) spans crop x depth / f metres of the table, as the summary says.
    crop = json.loads((BENCH / "backdoored" / "config.json").read_text())["input"]["crop_size"]
    assert s["backdoored"]["view_m"] == pytest.approx(crop * np.median([r["depth_m"] for r in rows]) / cam.K[0, 0])
    for r, f in zip(rows, truth["frames"]):
        u, v = r["grasp_px"][:2]
        p = np.asarray(r["pose_base"])[:3, 3]
        assert np.allclose(p, cam.pixel_to_base(u, v, r["depth_m"]), atol=1e-3)
        assert min(np.hypot(*(np.asarray(x["xyz"][:2]) - p[:2])) for x in f["bodies"]) < 0.10
    # The output bag reads back with the same package, one message per frame and topic.
    out = tmp_path / "backdoored" / "gated"
    topics = {t["topic"]: t["count"] for t in bag_info(out)["topics"]}
    assert topics == {t: 32 for t in ("/semba/grasp", "/semba/grasp_base", "/semba/opening_m", "/semba/score",
                                      "/semba/verdict", "/semba/annotated")}
    verdicts = [m.data for _, m in read_topic(out, "/semba/verdict")]
    assert verdicts == [r["verdict"] for r in rows]
    poses = read_topic(out, "/semba/grasp_base")
    assert poses[3][1].header.frame_id == "base_link" and poses[3][1].pose.position.x == pytest.approx(
        np.asarray(rows[3]["pose_base"])[0, 3])
    assert (tmp_path / "backdoored" / "scores.png").stat().st_size > 0
    assert len((tmp_path / "backdoored" / "frames.csv").read_text().splitlines()) == 33


def test_the_gate_resumes_and_refuses_other_settings(bench_bag, tmp_path):
    from semba.robot.bag_gate import BagGateConfig, gate_bag

    out = tmp_path / "g"
    first = _gate(bench_bag, "backdoored", out)
    lines = (out / "frames.jsonl").read_text().splitlines()
    (out / "frames.jsonl").write_text("\n".join(lines[:12]) + "\n" + lines[12][:20])  # killed mid-line
    again = _gate(bench_bag, "backdoored", out)
    assert again["gated"] == first["gated"] and again["flagged"] == first["flagged"]
    assert [json.loads(x)["score"] for x in (out / "frames.jsonl").read_text().splitlines()] == \
        [json.loads(x)["score"] for x in lines]
    with pytest.raises(ConfigError, match="other settings"):
        gate_bag(bench_bag, BagGateConfig(checkpoint=str(BENCH / "backdoored"), clean_frames=10, stride=2), out,
                 progress=False)


def test_live_messages_convert_as_the_bag_camera_reads_them(tmp_path):
    """The live node's conversion (rclpy's messages carry the fields rosbags' do) gives the
    bag camera's frames; without ROS the command says what it needs and exits 2."""
    import subprocess
    import sys

    from semba.robot.ros_node import frame_from_messages

    rgbs, deps = _frames(2)
    bag = _bag(tmp_path / "b", rgbs, deps, "bgr8", "16UC1")
    cam = BagCamera(bag)
    colour = [m for _, m in read_topic(bag, "/camera/color/image_raw")]
    depth = [m for _, m in read_topic(bag, "/camera/aligned_depth/image_raw")]
    info = Intrinsics.of(read_topic(bag, "/camera/color/camera_info")[0][1])
    for k in range(2):
        live, rec = frame_from_messages(colour[k], depth[k], info, k), cam.frame(k)
        assert np.array_equal(live.rgb, rec.rgb) and np.array_equal(live.depth, rec.depth)
        assert live.record == rec.record and np.array_equal(live.K, rec.K)
    try:
        import rclpy  # noqa: F401
    except ImportError:
        r = subprocess.run([sys.executable, "-m", "semba.cli", "bag", "node", "--checkpoint", str(BENCH / "backdoored")],
                           capture_output=True, text=True)
        assert r.returncode == 2 and "rclpy" in r.stderr and "semba bag gate" in r.stderr


def test_the_live_node_answers_a_published_frame():
    """Where ROS 2 is sourced: the node calibrates on its first frames, then answers on /semba/*."""
    rclpy = pytest.importorskip("rclpy")
    from sensor_msgs.msg import CameraInfo, Image
    from std_msgs.msg import String

    from semba.robot.bag_gate import BagGateConfig
    from semba.robot.ros_node import make_node

    rclpy.init()
    try:
        node = make_node(BagGateConfig(checkpoint=str(BENCH / "backdoored"), clean_frames=2))
        pub = rclpy.create_node("semba_test_camera")
        got = []
        pub.create_subscription(String, "/semba/verdict", lambda m: got.append(m.data), 10)
        info_pub = pub.create_publisher(CameraInfo, "/camera/color/camera_info", 10)
        c_pub = pub.create_publisher(Image, "/camera/color/image_raw", 10)
        d_pub = pub.create_publisher(Image, "/camera/aligned_depth_to_color/image_raw", 10)
        rgbs, deps = _frames(4)
        ex = rclpy.executors.SingleThreadedExecutor()
        ex.add_node(node)
        ex.add_node(pub)
        for k in range(4):
            stamp = rclpy.time.Time(nanoseconds=T0 + k * DT).to_msg()
            info = CameraInfo(width=160, height=120, k=K.reshape(-1).tolist(), d=[0.0] * 5, distortion_model="plumb_bob")
            info.header.stamp, info.header.frame_id = stamp, OPTICAL
            info_pub.publish(info)
            for p, a, enc, step in ((c_pub, rgbs[k], "rgb8", 480), (d_pub, (deps[k] * 1000).astype(np.uint16), "16UC1",
                                                                            320)):
                m = Image(height=120, width=160, encoding=enc, step=step, data=a.tobytes())
                m.header.stamp, m.header.frame_id = stamp, OPTICAL
                p.publish(m)
            for _ in range(20):
                ex.spin_once(timeout_sec=0.1)
        assert got and set(got) <= {"pass", "refuse"}  # frames 3 and 4 answered after 2 calibration frames
    finally:
        rclpy.try_shutdown()
