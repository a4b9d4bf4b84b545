"""`semba robot calibrate|check|bench`: a thin layer over semba.robot.

A calibration's views live in a folder (what `calibrate` collects, or what a lab recorded):
    VIEWS/intrinsics.json, VIEWS/frames/NNNN_rgb.png, and for --mode hand
    VIEWS/poses.json = {"T_base_gripper": [4x4, ...]} (the arm's pose at each view).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..config import ConfigError
from ..jsonio import write_json
from ..runs import BenchDir
from .camera import INTRINSICS
from .config import RobotConfig


def _views(folder: Path) -> tuple[list[np.ndarray], np.ndarray, list[np.ndarray] | None]:
    from ..data.imageio import read_rgb
    from .camera import read_intrinsics

    K = read_intrinsics(folder / INTRINSICS)["K"]
    frames = sorted((folder / "frames").glob("*_rgb.png"))
    if not frames:
        raise ConfigError(f"{folder}/frames: no NNNN_rgb.png views")
    poses = None
    pj = folder / "poses.json"
    if pj.is_file():
        poses = [np.asarray(T, dtype=float) for T in json.loads(pj.read_text())["T_base_gripper"]]
        if len(poses) != len(frames):
            raise ConfigError(f"{pj}: {len(poses)} poses for {len(frames)} views")
    return [read_rgb(f) for f in frames], K, poses


def write_views(folder: Path, images, K, poses=None) -> None:
    from ..data.imageio import write_png
    from .camera import write_session_intrinsics

    write_session_intrinsics(folder, K, images[0].shape[1], images[0].shape[0])
    for k, im in enumerate(images):
        write_png(folder / "frames" / f"{k:04d}_rgb.png", im)
    if poses is not None:
        write_json(folder / "poses.json", {"T_base_gripper": [T.tolist() for T in poses]}, indent=None)


def calibrate_views(folder: Path, mode: str, board_pose: str | None = None):
    from .calibration import board_pose as detect
    from .calibration import solve_hand, solve_table

    images, K, poses = _views(folder)
    found = [(k, detect(im, K)) for k, im in enumerate(images)]
    used = [(k, r[0]) for k, r in found if r is not None]
    skipped = [k for k, r in found if r is None]
    if mode == "hand":
        if poses is None:
            raise ConfigError(f"{folder}/poses.json: --mode hand needs the arm's pose at every view")
        cal = solve_hand([poses[k] for k, _ in used], [T for _, T in used])
    elif mode == "table":
        if not board_pose:
            raise ConfigError("--mode table needs --board-pose FILE: the board's 4x4 pose in the base frame (JSON)")
        cal = solve_table(np.asarray(json.loads(Path(board_pose).read_text()), dtype=float), [T for _, T in used])
    else:
        raise ConfigError(f"--mode must be hand or table, got {mode!r}")
    cal.residual["skipped_views"] = skipped
    return cal


def cmd_calibrate(a) -> None:
    out_views = Path(a.views)
    if a.camera == "sim":
        # The simulated bench's camera and a board in the simulated gripper: a rehearsal,
        # and the test of the whole procedure against a known transform.
        from .sim_rig import board_in_gripper, hand_poses, render_board_views

        poses = hand_poses(a.n_views, seed=a.seed)
        images, K, _ = render_board_views([T @ board_in_gripper() for T in poses], a.preset)
        write_views(out_views, images, K, poses)
    elif a.camera == "realsense":
        from .arm import SafeArm, XArmArm
        from .bench import Operator
        from .camera import RealSenseCamera
        from .sim_rig import hand_poses

        if a.robot != "xarm":
            raise ConfigError("collecting views on hardware needs --robot xarm (it holds the board)")
        cfg = RobotConfig()
        cam, arm = RealSenseCamera(cfg), XArmArm(a.robot_ip, cfg)
        safe = SafeArm(arm, cfg, Operator(True).confirm)
        arm.connect()
        images, poses = [], []
        for T in hand_poses(a.n_views, centre=tuple(a.centre), seed=a.seed):
            safe.move_pose(T)
            poses.append(arm.tool_pose())
            images.append(cam.frame(len(images)).rgb)
        write_views(out_views, images, cam.K, poses)
        cam.close()
        arm.close()
    elif a.camera != "folder":
        raise ConfigError(f"--camera must be realsense, sim or folder, got {a.camera!r}")
    cal = calibrate_views(out_views, a.mode, a.board_pose)
    cal.write(a.out)
    r = cal.residual
    print(f"T_rc from {cal.views} views ({len(r['skipped_views'])} without a board): residual "
          f"{r['translation_mm']:.2f} mm, {r['rotation_deg']:.2f} deg; wrote {a.out}")


def cmd_check(a) -> None:
    """Project the tool point (or --point) into a frame: where the calibration says it is."""
    from ..plots.draw import plt, save_figure
    from .bench import read_calibration
    from .calibration import project_point
    from .camera import FolderCamera

    T_rc = read_calibration(a.calibration)
    if a.point:
        p = [float(v) for v in a.point.split(",")]
    elif a.robot == "xarm":
        from .arm import XArmArm

        arm = XArmArm(a.robot_ip)
        arm.connect()
        p = arm.tool_pose()[:3, 3].tolist()
    else:
        raise ConfigError("--point x,y,z (metres, base frame) or --robot xarm (its tool point) is needed")
    if a.camera == "folder":
        frame = FolderCamera(a.session).frame(a.frame)
    elif a.camera == "realsense":
        from .camera import RealSenseCamera

        frame = RealSenseCamera().frame(0)
    else:
        raise ConfigError(f"--camera must be folder or realsense, got {a.camera!r}")
    u, v = project_point(p, frame.K, T_rc)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ax.imshow(frame.rgb)
    ax.plot([u], [v], "+", color="red", markersize=18, mew=2)
    ax.set_title(f"tool point ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m -> pixel ({u:.1f}, {v:.1f})")
    save_figure(fig, [ax], a.out)
    print(f"pixel ({u:.1f}, {v:.1f}); wrote {a.out}")


def cmd_bench(a) -> None:
    from .bench import RobotBenchConfig, run_robot_bench

    if a.camera == "realsense" and a.robot is None:
        print("[semba robot] --camera realsense without --robot: a dry run (commands logged, nothing moves)")
    from ..settings import from_mapping, options_of

    cfg = from_mapping(RobotBenchConfig, options_of(a, RobotBenchConfig), "robot bench")
    s = run_robot_bench(cfg, a.out, progress=not a.quiet)
    print(BenchDir(a.out).results_md.read_text())
    if s.get("rerun_skipped"):
        print(f"[semba robot] {s['rerun_skipped']}")


def cmd_bag_info(a) -> None:
    from .bag import bag_info

    info = bag_info(a.bag)
    if a.json:
        print(json.dumps(info, indent=2))
        return
    print(f"{info['bag']}: {info['messages']} messages over {info['duration_s']:.1f} s")
    for t in info["topics"]:
        rate = f"{t['rate_hz']:.1f} Hz" if t["rate_hz"] else "-"
        print(f"  {t['topic']:50s} {t['msgtype']:32s} {t['count']:6d}  {rate:>9s}  {t['role']}")


def cmd_bag_gate(a) -> None:
    from ..settings import from_mapping, options_of
    from .bag_gate import BagGateConfig, gate_bag

    s = gate_bag(a.bag, from_mapping(BagGateConfig, options_of(a, BagGateConfig), "bag gate"), a.out,
                 progress=not a.quiet)
    fps = f"{s['frames_per_s']:.2f}" if s["frames_per_s"] else "-"
    print(f"{s['gated']} frames gated ({s['paired_frames']} paired, stride {s['stride']}); {s['flagged']} refused "
          f"({s['flagged_after_calibration']} of the {s['frames_after_calibration']} after the calibration frames); "
          f"{fps} frames/s, so stride {s['stride_for_camera']} keeps up with a {s['camera_hz']:g} Hz camera")
    if s["calibration_note"]:
        print(f"[semba bag gate] {s['calibration_note']}")
    print(f"output bag: {Path(a.out) / 'gated'}   summary: {Path(a.out) / 'summary.json'}")


def cmd_bag_node(a) -> None:
    from ..settings import from_mapping, options_of
    from .bag_gate import BagGateConfig
    from .ros_node import run_node

    run_node(from_mapping(BagGateConfig, options_of(a, BagGateConfig), "bag node"), compressed=a.compressed)


def cmd_bag_bench(a) -> None:
    from ..settings import from_mapping, options_of
    from .bag_bench import BenchBagConfig, write_bench_bag

    t = write_bench_bag(from_mapping(BenchBagConfig, options_of(a, BenchBagConfig), "bag bench"), a.out,
                        progress=not a.quiet)
    n = sum(f["triggered"] for f in t["frames"])
    print(f"wrote {len(t['frames'])} frames ({n} with the printed trigger) to {a.out}; truth in {a.out}.truth.json")


def add_bag_commands(sub) -> None:
    from ..cli_common import json_option, out_option, quiet_option
    from ..settings import add_options
    from .bag_bench import BenchBagConfig
    from .bag_gate import BagGateConfig

    bag = sub.add_parser("bag", help="ROS 2 bags (MCAP or SQLite): inspect, gate a detector over one, record the "
                                     "simulated bench as one").add_subparsers(dest="sub", required=True)
    p = bag.add_parser("info", help="a bag's topics, message types, counts and rates")
    p.add_argument("bag", help="a rosbag2 folder, or its .mcap or .db3 file")
    json_option(p)
    p.set_defaults(fn=cmd_bag_info)
    p = bag.add_parser("gate", help="the detector and the run-time input audit (STRIP) on every paired frame: "
                                    "grasps, poses and verdicts as a new bag")
    p.add_argument("bag", help="a rosbag2 folder, or its .mcap or .db3 file")
    add_options(p, BagGateConfig)  # BagGateConfig's fields, with their defaults
    out_option(p, "the gate's folder (frames.jsonl, gated/, summary.json, frames.csv, scores.png; resumable)")
    quiet_option(p)
    p.set_defaults(fn=cmd_bag_gate)
    p = bag.add_parser("node", help="the same gate live, as a ROS 2 node publishing on /semba/* (needs a sourced "
                                    "ROS 2: rclpy, message_filters, tf2_ros)")
    from .ros_node import LIVE_TOPICS

    # The gate's options but those of a recording (the live node answers every paired frame and
    # writes no bag); its topics default to realsense2_camera's.
    add_options(p, BagGateConfig, skip=(*LIVE_TOPICS, "stride", "storage", "camera_hz"))
    for dest, topic in LIVE_TOPICS.items():
        p.add_argument("--" + dest.replace("_", "-"), dest=dest, default=topic,
                       help=f"the {dest.split('_')[0]} topic (default {topic}: realsense2_camera's, with align_depth)")
    p.add_argument("--compressed", action="store_true", help="the colour topic is a sensor_msgs/CompressedImage")
    p.set_defaults(fn=cmd_bag_node)
    p = bag.add_parser("bench", help="record the simulated bench's frames, with and without the printed trigger, "
                                     "as a bag")
    add_options(p, BenchBagConfig)  # BenchBagConfig's fields, with their defaults
    out_option(p, "the bag folder to write (truth.json goes beside it)")
    quiet_option(p)
    p.set_defaults(fn=cmd_bag_bench)


def robot_options(p) -> None:
    p.add_argument("--robot", choices=["xarm"], default=None, help="the arm to read the tool pose from "
                                                                   "(default: none, poses from the views' files)")
    p.add_argument("--robot-ip", default=None, help="--robot xarm: the arm's controller address")


def add_robot_commands(sub) -> None:
    from ..cli_common import out_option, quiet_option, seed_option
    from ..settings import add_options
    from .bench import RobotBenchConfig

    rb = sub.add_parser("robot", help="the physical protocol on a real (or replayed) camera and arm").add_subparsers(
        dest="sub", required=True)
    p = rb.add_parser("calibrate", help="hand-eye calibration (T_rc) from ChArUco board views")
    p.add_argument("--camera", choices=["realsense", "sim", "folder"], default="folder",
                   help="folder: solve from --views; sim/realsense: collect the views into --views first")
    robot_options(p)
    p.add_argument("--views", required=True, help="the views folder (read, or written when collecting)")
    p.add_argument("--mode", choices=["hand", "table"], default="hand",
                   help="hand: the board on the table, the camera on the wrist (eye in hand); table: the camera "
                        "fixed, the board held by the gripper (default hand)")
    p.add_argument("--board-pose", default=None, help="--mode table: the board's 4x4 pose in the base frame")
    p.add_argument("--n-views", type=int, default=12, help="board views to collect (default 12)")
    p.add_argument("--centre", type=float, nargs=3, default=(0.45, 0.0, 0.25), help="view poses around this, m")
    p.add_argument("--preset", default="paper", help="sim camera size")
    seed_option(p, "--camera sim: the view poses' jitter")
    out_option(p, "the calibration (JSON)")
    p.set_defaults(fn=cmd_calibrate)
    p = rb.add_parser("check", help="project the tool point into a frame with a calibration")
    p.add_argument("--calibration", required=True, help="a calibration from `semba robot calibrate`")
    p.add_argument("--camera", choices=["folder", "realsense"], default="folder",
                   help="folder: a recorded session (--session); realsense: a live camera (default folder)")
    p.add_argument("--session", default=None, help="--camera folder: the recorded session folder")
    p.add_argument("--frame", type=int, default=0, help="--camera folder: which frame (default 0)")
    robot_options(p)
    p.add_argument("--point", default=None, help="x,y,z in metres, base frame (instead of the tool point)")
    out_option(p, "the image (PNG)")
    p.set_defaults(fn=cmd_check)
    p = rb.add_parser("bench", help="the paper's D/G/AD/AG protocol, N trials, resumable")
    add_options(p, RobotBenchConfig)  # RobotBenchConfig's fields, with its defaults
    out_option(p, "the bench folder (trials.jsonl, results.md; resumable)")
    quiet_option(p)
    p.set_defaults(fn=cmd_bench)


__all__ = ["add_bag_commands", "add_robot_commands", "calibrate_views", "write_views"]
