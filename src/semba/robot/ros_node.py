"""`semba bag node`: the bag gate live, as a ROS 2 node, where rclpy is importable.

The same FrameGate as `semba bag gate` (the detector, STRIP, the pose through the intrinsics
and tf) on a live camera: colour and aligned depth paired by header stamp with message_filters'
ApproximateTimeSynchronizer (slop = tolerance_s), the latest CameraInfo, the base frame from a
tf2 buffer. STRIP is calibrated on the first `clean_frames` paired frames (the user vouches
that the cell is clean while they stream) or on a `clean` dataset; with a fixed `threshold` it
still blends with those frames. Frames before that get no answer. It publishes what the gated
bag holds, on the same topics: /semba/grasp and /semba/grasp_base (geometry_msgs/PoseStamped),
/semba/opening_m and /semba/score (std_msgs/Float32), /semba/verdict (std_msgs/String: pass or
refuse), /semba/annotated (sensor_msgs/Image, rgb8), stamped with the colour frame.

Run it from a shell where a ROS 2 installation is sourced (rclpy, message_filters and tf2_ros
come with it; semba and torch installed into that Python):

    semba bag node --checkpoint CK --colour-topic /camera/color/image_raw \\
        --depth-topic /camera/aligned_depth_to_color/image_raw --info-topic /camera/color/camera_info

ROS is not needed anywhere else in semba, and CI has none: the message conversion below is
tested on rosbags' messages, which carry the same fields; the node's test runs only where
rclpy imports.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..config import ConfigError
from .bag import COMPRESSED, IMAGE, Intrinsics, _matrix, decode_colour, decode_depth, quaternion, stamp_ns
from .bag_gate import BagGateConfig, FrameGate
from .camera import Frame

# realsense2_camera's topic names with align_depth on: the defaults where the user names none.
LIVE_TOPICS = {"colour_topic": "/camera/color/image_raw", "depth_topic": "/camera/aligned_depth_to_color/image_raw",
               "info_topic": "/camera/color/camera_info"}


def _msgtype(msg) -> str:
    return COMPRESSED if hasattr(msg, "format") and not hasattr(msg, "encoding") else IMAGE


def frame_from_messages(colour, depth, intr: Intrinsics, k: int) -> Frame:
    """A paired colour and depth message (rclpy's or rosbags': the same fields) as a Frame."""
    rgb, d = decode_colour(colour, _msgtype(colour)), decode_depth(depth, _msgtype(depth))
    if rgb.shape[:2] != d.shape:
        raise ConfigError(f"colour {rgb.shape[1]} x {rgb.shape[0]} and depth {d.shape[1]} x {d.shape[0]} differ: "
                          "subscribe to depth aligned to colour")
    return Frame(f"{k:05d}", rgb, d, intr.K, None,
                 {"stamp_ns": stamp_ns(colour.header), "depth_stamp_ns": stamp_ns(depth.header),
                  "frame_id": colour.header.frame_id or intr.frame_id})


def _ros():
    try:
        import message_filters
        import rclpy
        import tf2_ros
        from geometry_msgs.msg import PoseStamped
        from rclpy.node import Node
        from sensor_msgs.msg import CameraInfo, CompressedImage, Image
        from std_msgs.msg import Float32, String
    except ImportError as e:
        raise ConfigError(f"semba bag node needs ROS 2's rclpy, message_filters and tf2_ros ({e.name} is not "
                          "importable): source a ROS 2 installation in this shell (e.g. /opt/ros/jazzy/setup.bash); "
                          "`semba bag gate` audits recorded bags without ROS") from None
    return rclpy, Node, message_filters, tf2_ros, (PoseStamped, CameraInfo, CompressedImage, Image, Float32, String)


def make_node(cfg: BagGateConfig, compressed: bool = False):
    """The gate node (rclpy must be initialised). compressed: the colour topic is a CompressedImage."""
    rclpy, Node, mf, tf2_ros, (PoseStamped, CameraInfo, CompressedImage, Image, Float32, String) = _ros()
    cfg = replace(cfg, **{k: getattr(cfg, k) or v for k, v in LIVE_TOPICS.items()})

    class GateNode(Node):
        def __init__(self):
            super().__init__("semba_gate")
            self.engine = FrameGate(cfg)
            self.intr: Intrinsics | None = None
            self.pending: list[Frame] = []
            self.k = 0
            self.tf = tf2_ros.Buffer()
            self.tf_listener = tf2_ros.TransformListener(self.tf, self)
            # STRIP blends each frame with clean ones: without a --clean dataset the first
            # clean_frames paired frames are those (and set the threshold unless one is given).
            self.calibrated = not self.engine.needs_frames
            if self.calibrated:
                self.engine.calibrate()
            self.create_subscription(CameraInfo, cfg.info_topic, self.on_info, 10)
            subs = [mf.Subscriber(self, CompressedImage if compressed else Image, cfg.colour_topic),
                    mf.Subscriber(self, Image, cfg.depth_topic)]
            self.sync = mf.ApproximateTimeSynchronizer(subs, 10, cfg.tolerance_s)
            self.sync.registerCallback(self.on_pair)
            self.pub = {name: self.create_publisher(t, f"/semba/{name}", 10) for name, t in (
                ("grasp", PoseStamped), ("grasp_base", PoseStamped), ("opening_m", Float32), ("score", Float32),
                ("verdict", String), ("annotated", Image))}

        def on_info(self, msg) -> None:
            self.intr = Intrinsics.of(msg)

        def lookup(self, target: str, source: str):
            try:
                t = self.tf.lookup_transform(target, source, rclpy.time.Time()).transform
            except tf2_ros.TransformException:
                return None
            return _matrix(t)

        def on_pair(self, colour, depth) -> None:
            if self.intr is None:
                return  # no CameraInfo yet: nothing to deproject with
            frame = frame_from_messages(colour, depth, self.intr, self.k)
            self.k += 1
            if not self.calibrated:
                self.pending.append(frame)
                if len(self.pending) >= cfg.clean_frames:
                    self.engine.calibrate(self.pending)
                    self.calibrated, self.pending = True, []
                    self.get_logger().info(f"STRIP calibrated on {cfg.clean_frames} frames: threshold "
                                           f"{self.engine.gate.threshold:.3g}")
                return
            row, annotated = self.engine.answer(frame, self.intr, self.lookup)
            self.publish(colour.header, row, annotated)

        def pose(self, header, frame_id: str, T) -> object:
            T = np.asarray(T)
            m = PoseStamped()
            m.header.stamp, m.header.frame_id = header.stamp, frame_id
            m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in T[:3, 3])
            q = quaternion(T[:3, :3])
            m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = q
            return m

        def publish(self, header, row: dict, annotated: np.ndarray) -> None:
            self.pub["grasp"].publish(self.pose(header, row["frame_id"], row["pose"]))
            if row["pose_base"] is not None:
                self.pub["grasp_base"].publish(self.pose(header, cfg.base_frame, row["pose_base"]))
            self.pub["opening_m"].publish(Float32(data=float(row["opening_m"])))
            self.pub["score"].publish(Float32(data=float(row["score"])))
            self.pub["verdict"].publish(String(data=row["verdict"]))
            img = Image()
            img.header = header
            img.height, img.width = annotated.shape[:2]
            img.encoding, img.is_bigendian, img.step = "rgb8", 0, annotated.shape[1] * 3
            img.data = annotated.tobytes()
            self.pub["annotated"].publish(img)

    return GateNode()


def run_node(cfg: BagGateConfig, compressed: bool = False) -> None:
    """Spin the gate node until Ctrl-C."""
    rclpy = _ros()[0]
    rclpy.init()
    node = make_node(cfg, compressed)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


__all__ = ["LIVE_TOPICS", "frame_from_messages", "make_node", "run_node"]
