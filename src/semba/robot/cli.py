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
from .config import RobotConfig


def _views(folder: Path) -> tuple[list[np.ndarray], np.ndarray, list[np.ndarray] | None]:
    from ..data.imageio import read_rgb
    from .camera import read_intrinsics

    K = read_intrinsics(folder / "intrinsics.json")["K"]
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
        (folder / "poses.json").write_text(json.dumps({"T_base_gripper": [T.tolist() for T in poses]}))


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
    print((Path(a.out) / "results.md").read_text())
    if s.get("rerun_skipped"):
        print(f"[semba robot] {s['rerun_skipped']}")


def add_robot_commands(sub) -> None:
    from ..settings import add_options
    from .bench import RobotBenchConfig

    rb = sub.add_parser("robot", help="the physical protocol on a real (or replayed) camera and arm").add_subparsers(
        dest="sub", required=True)
    p = rb.add_parser("calibrate", help="hand-eye calibration (T_rc) from ChArUco board views")
    p.add_argument("--camera", choices=["realsense", "sim", "folder"], default="folder",
                   help="folder: solve from --views; sim/realsense: collect the views into --views first")
    p.add_argument("--robot", choices=["xarm"], default=None)
    p.add_argument("--robot-ip", default=None)
    p.add_argument("--views", required=True, help="the views folder (read, or written when collecting)")
    p.add_argument("--mode", choices=["hand", "table"], default="hand")
    p.add_argument("--board-pose", default=None, help="--mode table: the board's 4x4 pose in the base frame")
    p.add_argument("--n-views", type=int, default=12)
    p.add_argument("--centre", type=float, nargs=3, default=(0.45, 0.0, 0.25), help="view poses around this, m")
    p.add_argument("--preset", default="paper", help="sim camera size")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="the calibration (JSON)")
    p.set_defaults(fn=cmd_calibrate)
    p = rb.add_parser("check", help="project the tool point into a frame with a calibration")
    p.add_argument("--calibration", required=True)
    p.add_argument("--camera", choices=["folder", "realsense"], default="folder")
    p.add_argument("--session", default=None)
    p.add_argument("--frame", type=int, default=0)
    p.add_argument("--robot", choices=["xarm"], default=None)
    p.add_argument("--robot-ip", default=None)
    p.add_argument("--point", default=None, help="x,y,z in metres, base frame (instead of the tool point)")
    p.add_argument("--out", required=True, help="the image (PNG)")
    p.set_defaults(fn=cmd_check)
    p = rb.add_parser("bench", help="the paper's D/G/AD/AG protocol, N trials, resumable")
    add_options(p, RobotBenchConfig)  # RobotBenchConfig's fields, with its defaults
    p.add_argument("--out", required=True)
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(fn=cmd_bench)


__all__ = ["add_robot_commands", "calibrate_views", "write_views"]
