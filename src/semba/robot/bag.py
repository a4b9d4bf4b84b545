"""ROS 2 bags (rosbag2: MCAP or SQLite .db3) as a camera and as an output, without ROS.

Read and written with the `rosbags` package (pure Python; `pip install 'semba[bag]'`):
- `bag_info`: a bag's topics, message types, counts and rates (from header stamps).
- `BagCamera`: colour and depth paired by header stamp (not receive time) within a stated
  tolerance, decoded into the bench's `Frame`s (RGB uint8, depth in metres, 0 = no reading)
  with the CameraInfo's K and distortion. Encodings: rgb8, bgr8, rgba8, bgra8, mono8; depth
  16UC1 / mono16 (millimetres) and 32FC1 (metres); sensor_msgs/CompressedImage (jpeg, png)
  and compressedDepth (image_transport's 12-byte header, then a PNG). A malformed or
  truncated bag ends the reading with an error naming the topic and message index; the
  frames paired before it are kept (`BagCamera.error` says what happened).
- `BagWriter`: images, CameraInfo, tf, poses and scalars, stamped, with REP-103 optical
  frames (x right, y down, z forward) and REP-105 names.
"""

from __future__ import annotations

import functools
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config import DEPTH_PNG_SCALE_M, ConfigError
from ..data.sample import DatasetError
from .camera import Camera, Frame

IMAGE = "sensor_msgs/msg/Image"
COMPRESSED = "sensor_msgs/msg/CompressedImage"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
TF = "tf2_msgs/msg/TFMessage"
POSE = "geometry_msgs/msg/PoseStamped"
FLOAT32 = "std_msgs/msg/Float32"
STRING = "std_msgs/msg/String"
STORAGES = ("mcap", "sqlite3")
COLOUR_ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8", "mono8")
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
BASE_FRAME = "base_link"  # REP-105


@functools.cache  # the typestore is built once; frame reads call this on every frame
def _rosbags():
    try:
        from rosbags.rosbag2 import Reader, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise ConfigError("reading and writing ROS 2 bags needs the rosbags package: pip install 'semba[bag]'") from None
    return Reader, Writer, get_typestore(Stores.ROS2_HUMBLE)


def stamp_ns(header) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


# -- decoding ---------------------------------------------------------------------------------
def _pixels(msg, channels: int, dtype) -> np.ndarray:
    """A sensor_msgs/Image's rows (step may pad them), as H x W (x C) of `dtype`."""
    itemsize = np.dtype(dtype).itemsize
    row = msg.width * channels * itemsize
    raw = np.asarray(msg.data, dtype=np.uint8)
    if msg.step < row or raw.size < msg.step * msg.height:
        raise DatasetError(f"image of {msg.width} x {msg.height} ({msg.encoding}) holds {raw.size} bytes, step "
                           f"{msg.step}: truncated")
    rows = raw[: msg.step * msg.height].reshape(msg.height, msg.step)[:, :row]
    order = ">" if msg.is_bigendian else "<"
    a = np.ascontiguousarray(rows).view(np.dtype(dtype).newbyteorder(order) if itemsize > 1 else dtype)
    return a.reshape(msg.height, msg.width, channels) if channels > 1 else a.reshape(msg.height, msg.width)


def decode_colour(msg, msgtype: str) -> np.ndarray:
    """H x W x 3 uint8 RGB from an Image or a CompressedImage."""
    if msgtype == COMPRESSED:
        from PIL import Image as PILImage

        return np.asarray(PILImage.open(io.BytesIO(bytes(np.asarray(msg.data, np.uint8)))).convert("RGB"))
    enc = msg.encoding.lower()
    if enc not in COLOUR_ENCODINGS:
        raise DatasetError(f"colour encoding {msg.encoding!r} is not read (known: {', '.join(COLOUR_ENCODINGS)})")
    if enc == "mono8":
        return np.repeat(_pixels(msg, 1, np.uint8)[..., None], 3, axis=2)
    a = _pixels(msg, 4 if enc.endswith("a8") else 3, np.uint8)[..., :3]
    return np.ascontiguousarray(a[..., ::-1] if enc.startswith("bgr") else a)


def _compressed_depth(msg) -> np.ndarray:
    """image_transport's compressedDepth: a 12-byte header (format, two floats), then a PNG
    of millimetres (16UC1) or of quantised inverse depth (32FC1)."""
    from PIL import Image as PILImage

    raw = bytes(np.asarray(msg.data, np.uint8))
    if len(raw) < 12:
        raise DatasetError(f"compressedDepth message of {len(raw)} bytes: truncated")
    quant_a, quant_b = np.frombuffer(raw[4:12], "<f4")
    v = np.asarray(PILImage.open(io.BytesIO(raw[12:]))).astype(np.float64)
    if msg.format.split(";")[0].strip() == "32FC1":
        with np.errstate(divide="ignore"):
            d = np.where(v > 0, quant_a / (v - quant_b), 0.0)
        return d.astype(np.float32)
    return (v * DEPTH_PNG_SCALE_M).astype(np.float32)


def decode_depth(msg, msgtype: str) -> np.ndarray:
    """H x W float32 metres, 0 where the camera gave no reading (NaN, inf, 0)."""
    if msgtype == COMPRESSED:
        d = _compressed_depth(msg) if "compresseddepth" in msg.format.lower() else None
        if d is None:
            raise DatasetError(f"a compressed depth image must be compressedDepth, got format {msg.format!r}")
    else:
        enc = msg.encoding
        if enc not in DEPTH_ENCODINGS:
            raise DatasetError(f"depth encoding {enc!r} is not read (known: {', '.join(DEPTH_ENCODINGS)})")
        d = (_pixels(msg, 1, np.uint16).astype(np.float32) * np.float32(DEPTH_PNG_SCALE_M) if enc != "32FC1"
             else _pixels(msg, 1, np.float32).astype(np.float32))
    return np.where(np.isfinite(d) & (d > 0), d, 0).astype(np.float32)


@dataclass(frozen=True)
class Intrinsics:
    K: np.ndarray
    D: np.ndarray
    model: str
    width: int
    height: int
    frame_id: str

    @classmethod
    def of(cls, msg) -> Intrinsics:
        K = np.asarray(msg.k, dtype=float).reshape(3, 3)
        if K[0, 0] <= 0 or K[1, 1] <= 0 or not np.isfinite(K).all():
            raise DatasetError(f"CameraInfo of {msg.header.frame_id!r}: K has no positive focal lengths ({K.tolist()})")
        return cls(K, np.asarray(msg.d, dtype=float), msg.distortion_model, int(msg.width), int(msg.height),
                   msg.header.frame_id)

    def undistort(self, u: float, v: float) -> tuple[float, float]:
        """The pixel a distortion-free camera would see (plumb_bob / rational_polynomial's
        first five terms, by fixed-point iteration); other models pass unchanged."""
        if self.model not in ("plumb_bob", "rational_polynomial") or not np.any(self.D):
            return u, v
        k1, k2, p1, p2, k3 = (list(self.D) + [0.0] * 5)[:5]
        fx, fy, cx, cy = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]
        xd, yd = (u - cx) / fx, (v - cy) / fy
        x, y = xd, yd
        for _ in range(20):
            r2 = x * x + y * y
            radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 ** 3
            dx, dy = 2 * p1 * x * y + p2 * (r2 + 2 * x * x), p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
            x, y = (xd - dx) / radial, (yd - dy) / radial
        return x * fx + cx, y * fy + cy


# -- tf ---------------------------------------------------------------------------------------
def _matrix(t) -> np.ndarray:
    q = t.rotation
    x, y, z, w = q.x, q.y, q.z, q.w
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, (t.translation.x, t.translation.y, t.translation.z)
    return T


def quaternion(R: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix, from its largest diagonal term (stable at 180 degrees,
    where the plain trace formula loses the axis' signs: a camera looking straight down)."""
    t = R[0, 0] + R[1, 1] + R[2, 2]
    if t > 0:
        s = 2 * math.sqrt(t + 1)
        q = ((R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4)
    elif R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
        s = 2 * math.sqrt(1 + R[0, 0] - R[1, 1] - R[2, 2])
        q = (s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s)
    elif R[1, 1] >= R[2, 2]:
        s = 2 * math.sqrt(1 + R[1, 1] - R[0, 0] - R[2, 2])
        q = ((R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s)
    else:
        s = 2 * math.sqrt(1 + R[2, 2] - R[0, 0] - R[1, 1])
        q = ((R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4, (R[1, 0] - R[0, 1]) / s)
    return tuple(float(v) for v in q)


@dataclass
class TfTree:
    """parent <- child transforms seen in /tf_static and /tf (the latest of each)."""

    edges: dict[str, tuple[str, np.ndarray]] = field(default_factory=dict)  # child -> (parent, T_parent_child)

    def add(self, msg) -> None:
        for t in msg.transforms:
            self.edges[t.child_frame_id] = (t.header.frame_id, _matrix(t.transform))

    def lookup(self, target: str, source: str) -> np.ndarray | None:
        """T_target_source (a point in `source` -> `target`), or None where no chain joins them."""
        chain, f = {source: np.eye(4)}, source
        while f in self.edges:  # source up to its root
            parent, T = self.edges[f]
            chain[parent] = T @ chain[f]
            f = parent
        up, g = np.eye(4), target
        while g not in chain:
            if g not in self.edges:
                return None
            parent, T = self.edges[g]
            up, g = up @ np.linalg.inv(T), parent
        return up @ chain[g]


# -- reading ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class TopicInfo:
    topic: str
    msgtype: str
    count: int
    rate_hz: float | None  # from the messages' header stamps where they have one
    role: str  # colour, depth, camera_info, tf or other


def _role(topic: str, msgtype: str) -> str:
    t = topic.lower()
    if msgtype == CAMERA_INFO:
        return "camera_info"
    if msgtype == TF:
        return "tf"
    if msgtype in (IMAGE, COMPRESSED):
        return "depth" if "depth" in t else "colour"
    return "other"


def bag_info(path: str | Path) -> dict:
    """The bag's topics (type, count, rate from header stamps, the role semba would give it).
    A truncated MCAP recording is read front to back up to its last whole record; `error`
    says where it stopped."""
    Reader, _, ts = _rosbags()
    path = _existing(path)
    by_topic: dict[tuple[str, str], list[int]] = {}
    counts: dict[tuple[str, str], int] = {}
    stream, error = _stream(path)
    n = 0
    try:
        for topic, msgtype, t, raw in stream:
            key = (topic, msgtype)
            counts[key] = counts.get(key, 0) + 1
            n += 1
            if len(by_topic.setdefault(key, [])) < 400:  # rates from the first 400 stamps of a topic
                try:
                    by_topic[key].append(stamp_ns(ts.deserialize_cdr(raw, msgtype).header))
                except Exception:  # a type without a header: the bag's own timestamps
                    by_topic[key].append(t)
    except DatasetError as e:
        if n == 0:  # nothing readable at all: not a bag
            raise
        error = str(e)
    topics = []
    for (topic, msgtype), st in sorted(by_topic.items()):
        st = sorted(st)
        rate = (len(st) - 1) / ((st[-1] - st[0]) / 1e9) if len(st) > 1 and st[-1] > st[0] else None
        topics.append(TopicInfo(topic, msgtype, counts[(topic, msgtype)], rate, _role(topic, msgtype)).__dict__)
    stamps = [x for st in by_topic.values() for x in st]
    return {"bag": str(path), "duration_s": (max(stamps) - min(stamps)) / 1e9 if stamps else 0.0, "messages": n,
            "topics": topics, "error": error}


def _stream(path: Path):
    """(messages as (topic, msgtype, bag time, raw), None) through rosbags' indexed reader, or
    where it cannot open an MCAP recording (no summary: a killed recorder), the front-to-back
    scan and the reason it was needed."""
    Reader, _, _ = _rosbags()
    try:
        opened = _open(Reader, path)
    except DatasetError as e:
        mcap = _mcap_file(path)
        if mcap is None:
            raise
        return scan_mcap(mcap), f"{e}; read front to back instead"

    def gen():
        with opened as r:
            for conn, t, raw in r.messages():
                yield conn.topic, conn.msgtype, t, raw

    return gen(), None


def _existing(path) -> Path:
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"{path}: bag not found (a rosbag2 folder, or its .mcap or .db3 file)")
    return path


class _Opened:
    """An open rosbags Reader as a context (opening raises ours, naming the file)."""

    def __init__(self, reader):
        self.reader = reader

    def __enter__(self):
        return self.reader

    def __exit__(self, *exc) -> None:
        self.reader.close()


def _open(Reader, path: Path) -> _Opened:
    try:
        r = Reader(path)
        r.open()
    except Exception as e:  # rosbags' ReaderError and what a broken file raises underneath
        raise DatasetError(f"{path}: not a readable ROS 2 bag ({type(e).__name__}: {e})") from None
    return _Opened(r)


def _pick(infos: list[TopicInfo], role: str, given: str | None, path: Path) -> str | None:
    if given is not None:
        if given not in {t.topic for t in infos}:
            raise ConfigError(f"{path}: no topic {given!r} (topics: {', '.join(t.topic for t in infos)})")
        return given
    found = [t.topic for t in infos if t.role == role]
    if len(found) > 1:
        raise ConfigError(f"{path}: several {role} topics ({', '.join(found)}); name one with --{role}-topic")
    return found[0] if found else None

MCAP_MAGIC = b"\x89MCAP0\r\n"


def _mcap_file(path: Path) -> Path | None:
    if path.suffix == ".mcap":
        return path
    found = sorted(path.glob("*.mcap")) if path.is_dir() else []
    return found[0] if len(found) == 1 else None


def scan_mcap(path: Path):
    """The messages of an MCAP file read front to back without its index, as (topic, msgtype,
    log time, raw CDR): how a truncated recording (a killed recorder writes no summary) is
    read up to its last whole record. Ends by raising DatasetError at the first broken one,
    naming its byte offset and the topic it was reading."""
    import struct

    data = path.read_bytes()
    if not data.startswith(MCAP_MAGIC):
        raise DatasetError(f"{path}: not an MCAP file (no magic at byte 0)")
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, int]] = {}

    def string(b: bytes, o: int) -> tuple[str, int]:
        n = struct.unpack_from("<I", b, o)[0]
        return b[o + 4:o + 4 + n].decode(), o + 4 + n

    def records(b: bytes, base: int, end: int, in_chunk: bool):
        o = base
        while o < end:
            if o + 9 > end:
                raise DatasetError(f"{path}: truncated at byte {o}{' of a chunk' if in_chunk else ''}: a record header "
                                   "is cut")
            op, n = struct.unpack_from("<BQ", b, o)
            if o + 9 + n > end:
                what = (f"a message of {channels.get(struct.unpack_from('<H', b, o + 9)[0], ('?', 0))[0]}"
                        if op == 5 and o + 11 <= end else "a chunk of messages" if op == 6 else f"a record (op {op})")
                cut = DatasetError(f"{path}: truncated at byte {o}{' of a chunk' if in_chunk else ''}: {what} "
                                   f"({n} bytes) is cut short")
                if op == 6 and not in_chunk and o + 9 + 40 <= end:  # an uncompressed chunk's whole records still read
                    yield op, b, o + 9, end
                raise cut
            yield op, b, o + 9, o + 9 + n
            o += 9 + n

    def walk(b: bytes, base: int, end: int, in_chunk: bool = False):
        for op, buf, c, e in records(b, base, end, in_chunk):
            if op == 0x03:  # schema: id, name (the ROS type), encoding, data
                sid = struct.unpack_from("<H", buf, c)[0]
                schemas[sid] = string(buf, c + 2)[0]
            elif op == 0x04:  # channel: id, schema id, topic, ...
                cid, sid = struct.unpack_from("<HH", buf, c)
                channels[cid] = (string(buf, c + 4)[0], sid)
            elif op == 0x05:  # message: channel id, sequence, log time, publish time, data
                cid, _, log_time, _ = struct.unpack_from("<HIQQ", buf, c)
                topic, sid = channels.get(cid, (None, 0))
                if topic is not None:
                    yield topic, schemas.get(sid, ""), log_time, buf[c + 22:e]
            elif op == 0x06:  # chunk: start, end, size, crc, compression, records
                comp, r = string(buf, c + 28)
                n = struct.unpack_from("<Q", buf, r)[0]
                body = buf[r + 8:min(r + 8 + n, e)]
                if len(body) < n:  # a cut chunk: its whole records up to the cut, unless compressed
                    if not comp:
                        try:
                            yield from walk(body, 0, len(body), True)
                        except DatasetError:
                            pass
                    continue  # the records generator then raises the cut
                if comp == "zstd":  # what rosbags itself decompresses with
                    try:
                        from compression import zstd
                    except ImportError:
                        from backports import zstd
                    body = zstd.decompress(body)
                elif comp:
                    raise DatasetError(f"{path}: chunk compressed with {comp!r}, which this reader does not open")
                yield from walk(body, 0, len(body), True)
            elif op == 0x02:  # footer: the end
                return

    yield from walk(data, len(MCAP_MAGIC), len(data))



class BagCamera(Camera):
    """A bag's colour and depth frames, paired by header stamp within `tolerance_s`; every
    k-th pair when `stride` > 1. Frames carry K, the distortion and the stamp in `record`."""

    name = "bag"

    def __init__(self, path: str | Path, colour_topic: str | None = None, depth_topic: str | None = None,
                 info_topic: str | None = None, tolerance_s: float = 0.01, stride: int = 1):
        if stride < 1 or not tolerance_s >= 0:
            raise ConfigError(f"--stride must be at least 1 and --tolerance-s at least 0, got {stride}, {tolerance_s}")
        self.path = _existing(path)
        info = bag_info(self.path)
        infos = [TopicInfo(**t) for t in info["topics"]]
        self.error = info["error"]
        self.colour_topic = _pick(infos, "colour", colour_topic, self.path)
        self.depth_topic = _pick(infos, "depth", depth_topic, self.path)
        self.info_topic = _pick(infos, "camera_info", info_topic, self.path)
        if not (self.colour_topic and self.depth_topic and self.info_topic):
            raise ConfigError(f"{self.path}: a bag camera needs colour, depth and camera-info topics; found "
                              f"{self.colour_topic}, {self.depth_topic}, {self.info_topic}")
        self.tolerance_ns, self.stride = int(tolerance_s * 1e9), stride
        self.tf = TfTree()
        self.intrinsics: Intrinsics | None = None
        self._frames: list[tuple[int, int, int, int]] = []  # colour stamp, depth stamp, their bag times
        self._reader = None
        self.recovered: str | None = None
        self._raw: dict[tuple[str, int], tuple[bytes, str]] = {}
        self._read()
        if self.recovered:  # only the paired images' bytes are needed
            keep = {(self.colour_topic, f[2]) for f in self._frames} | {(self.depth_topic, f[3]) for f in self._frames}
            self._raw = {k: v for k, v in self._raw.items() if k in keep}
        if self.intrinsics is None:
            raise DatasetError(f"{self.path}: {self.info_topic} holds no readable CameraInfo"
                               + (f" ({self.error})" if self.error else ""))
        if not self._frames:
            raise DatasetError(f"{self.path}: no colour frame has a depth frame within {tolerance_s} s of its stamp"
                               + (f" ({self.error})" if self.error else ""))
        self._frames = self._frames[::stride]

    def _read(self) -> None:
        """One pass over the bag: the camera info, tf, and each image's header stamp and bag
        time (frames are decoded when asked for, so a long bag is not held in memory; a
        recovered recording keeps its images' bytes, having no index to read them again)."""
        _, _, ts = _rosbags()
        pending: dict[str, dict[int, int]] = {"colour": {}, "depth": {}}  # stamp -> bag time
        roles = {self.colour_topic: "colour", self.depth_topic: "depth"}
        counts: dict[str, int] = {}
        stream, self.recovered = _stream(self.path)
        it = iter(stream)
        while True:
            try:
                topic, msgtype, t, raw = next(it)
            except StopIteration:
                break
            except Exception as e:  # a truncated record or chunk: keep what was read
                self.error = f"reading stopped after {sum(counts.values())} messages: {e}"
                break
            k = counts[topic] = counts.get(topic, 0) + 1
            try:
                msg = ts.deserialize_cdr(raw, msgtype)
            except Exception as e:
                self.error = f"{topic}, message {k - 1}: not a {msgtype} ({type(e).__name__}: {e})"
                break
            if msgtype == TF:
                self.tf.add(msg)
            elif topic == self.info_topic and self.intrinsics is None:
                self.intrinsics = Intrinsics.of(msg)
            elif topic in roles:
                pending[roles[topic]][stamp_ns(msg.header)] = t
                if self.recovered:
                    self._raw[(topic, t)] = (raw, msgtype)
                self._pair(pending)

    def _pair(self, pending) -> None:
        """Pair each colour frame with the depth frame nearest its stamp, once both are in."""
        for sc in sorted(pending["colour"]):
            if not pending["depth"]:
                return
            sd = min(pending["depth"], key=lambda s: abs(s - sc))
            if abs(sd - sc) > self.tolerance_ns:
                if sd > sc:  # depth already past it: this colour frame has no partner
                    del pending["colour"][sc]
                continue
            self._frames.append((sc, sd, pending["colour"].pop(sc), pending["depth"].pop(sd)))
            for s in [s for s in pending["depth"] if s < sd]:  # older depth frames can no longer pair
                del pending["depth"][s]

    def _message(self, topic: str, t: int, stamp: int):
        Reader, _, ts = _rosbags()
        if self.recovered:
            raw, msgtype = self._raw[(topic, t)]
            return ts.deserialize_cdr(raw, msgtype), msgtype
        if self._reader is None:
            self._reader = _open(Reader, self.path).reader
        conns = [c for c in self._reader.connections if c.topic == topic]
        for c, _, raw in self._reader.messages(connections=conns, start=t, stop=t + 1):
            msg = ts.deserialize_cdr(raw, c.msgtype)
            if stamp_ns(msg.header) == stamp:
                return msg, c.msgtype
        raise DatasetError(f"{self.path}: {topic} at bag time {t} (stamp {stamp}) could not be read again")

    def frame(self, k: int) -> Frame:
        if not 0 <= k < len(self._frames):
            raise ConfigError(f"{self.path}: {len(self._frames)} paired frames, frame {k} asked for")
        sc, sd, tc, td = self._frames[k]
        cm, ct = self._message(self.colour_topic, tc, sc)
        dm, dt = self._message(self.depth_topic, td, sd)
        rgb, depth = decode_colour(cm, ct), decode_depth(dm, dt)
        if rgb.shape[:2] != depth.shape:
            raise DatasetError(f"{self.path}: colour {rgb.shape[1]} x {rgb.shape[0]} and depth {depth.shape[1]} x "
                               f"{depth.shape[0]} at stamp {sc} differ: record depth aligned to colour")
        intr = self.intrinsics
        return Frame(f"{k:05d}", rgb, depth, intr.K, None,
                     {"stamp_ns": sc, "depth_stamp_ns": sd, "frame_id": cm.header.frame_id or intr.frame_id})

    def close(self) -> None:
        if self._reader is not None:
            self._reader.close()
            self._reader = None

    def __len__(self) -> int:
        return len(self._frames)


# -- writing ----------------------------------------------------------------------------------
class BagWriter:
    """A new rosbag2 folder (MCAP or SQLite), messages added by topic; `with` closes it."""

    def __init__(self, path: str | Path, storage: str = "mcap"):
        if storage not in STORAGES:
            raise ConfigError(f"--storage must be one of {STORAGES}, got {storage!r}")
        _, Writer, self.ts = _rosbags()
        from rosbags.rosbag2 import StoragePlugin

        self.path = Path(path)
        if self.path.exists():
            raise ConfigError(f"{self.path} exists: a bag is written once (remove it, or name another)")
        self.w = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP if storage == "mcap"
                        else StoragePlugin.SQLITE3)
        self.conns: dict[str, object] = {}
        self.T = self.ts.types

    def __enter__(self) -> BagWriter:
        self.w.open()
        return self

    def __exit__(self, *exc) -> None:
        self.w.close()

    def _write(self, topic: str, msgtype: str, t_ns: int, msg) -> None:
        if topic not in self.conns:
            self.conns[topic] = self.w.add_connection(topic, msgtype, typestore=self.ts)
        self.w.write(self.conns[topic], int(t_ns), self.ts.serialize_cdr(msg, msgtype))

    def header(self, t_ns: int, frame_id: str):
        T = self.T
        return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
            sec=int(t_ns // 1_000_000_000), nanosec=int(t_ns % 1_000_000_000)), frame_id=frame_id)

    def image(self, topic: str, t_ns: int, frame_id: str, a: np.ndarray, encoding: str) -> None:
        """rgb8 / bgr8 (H x W x 3 uint8 RGB, swapped for bgr8), 16UC1 (metres in, millimetres
        out, 0 where no reading) or 32FC1 (metres)."""
        if encoding == "bgr8":
            a = a[..., ::-1]
        elif encoding == "16UC1":
            a = np.where(np.isfinite(a), np.round(a / DEPTH_PNG_SCALE_M), 0).clip(0, 65535).astype("<u2")
        elif encoding == "32FC1":
            a = a.astype("<f4")
        a = np.ascontiguousarray(a)
        h, w = a.shape[:2]
        self._write(topic, IMAGE, t_ns, self.T[IMAGE](
            header=self.header(t_ns, frame_id), height=h, width=w, encoding=encoding, is_bigendian=0,
            step=a.strides[0], data=a.view(np.uint8).reshape(-1)))

    def compressed(self, topic: str, t_ns: int, frame_id: str, a: np.ndarray, kind: str = "jpeg") -> None:
        """A colour image as jpeg or png, or (kind "depth") metres as compressedDepth 16UC1."""
        from PIL import Image as PILImage

        buf = io.BytesIO()
        if kind == "depth":
            mm = np.where(np.isfinite(a), np.round(a / DEPTH_PNG_SCALE_M), 0).clip(0, 65535).astype(np.uint16)
            PILImage.fromarray(mm).save(buf, format="PNG")
            data, fmt = np.zeros(3, "<i4").tobytes() + buf.getvalue(), "16UC1; compressedDepth png"
        else:
            PILImage.fromarray(a).save(buf, format="JPEG" if kind == "jpeg" else "PNG", quality=95)
            data, fmt = buf.getvalue(), f"rgb8; {kind} compressed bgr8"
        self._write(topic, COMPRESSED, t_ns, self.T[COMPRESSED](
            header=self.header(t_ns, frame_id), format=fmt, data=np.frombuffer(data, np.uint8)))

    def camera_info(self, topic: str, t_ns: int, frame_id: str, K: np.ndarray, width: int, height: int,
                    D=(0.0, 0.0, 0.0, 0.0, 0.0)) -> None:
        K = np.asarray(K, dtype=float)
        P = np.hstack([K, np.zeros((3, 1))])
        self._write(topic, CAMERA_INFO, t_ns, self.T[CAMERA_INFO](
            header=self.header(t_ns, frame_id), height=height, width=width, distortion_model="plumb_bob",
            d=np.asarray(D, dtype=float), k=K.reshape(-1), r=np.eye(3).reshape(-1), p=P.reshape(-1), binning_x=0,
            binning_y=0, roi=self.T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0,
                                                                        do_rectify=False)))

    def _transform(self, T: np.ndarray):
        x, y, z, w = quaternion(T[:3, :3])
        Tt = self.T
        return Tt["geometry_msgs/msg/Transform"](
            translation=Tt["geometry_msgs/msg/Vector3"](x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
            rotation=Tt["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w))

    def tf_static(self, t_ns: int, parent: str, child: str, T_parent_child: np.ndarray) -> None:
        self._write("/tf_static", TF, t_ns, self.T[TF](transforms=[self.T["geometry_msgs/msg/TransformStamped"](
            header=self.header(t_ns, parent), child_frame_id=child, transform=self._transform(T_parent_child))]))

    def pose(self, topic: str, t_ns: int, frame_id: str, T: np.ndarray) -> None:
        Tt = self.T
        x, y, z, w = quaternion(T[:3, :3])
        self._write(topic, POSE, t_ns, Tt[POSE](header=self.header(t_ns, frame_id), pose=Tt["geometry_msgs/msg/Pose"](
            position=Tt["geometry_msgs/msg/Point"](x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
            orientation=Tt["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w))))

    def float32(self, topic: str, t_ns: int, v: float) -> None:
        self._write(topic, FLOAT32, t_ns, self.T[FLOAT32](data=float(v)))

    def string(self, topic: str, t_ns: int, v: str) -> None:
        self._write(topic, STRING, t_ns, self.T[STRING](data=v))


def read_topic(path: str | Path, topic: str) -> list[tuple[int, object]]:
    """Every message of one topic as (bag time, message): what a test or a script reads back."""
    Reader, _, ts = _rosbags()
    with _open(Reader, _existing(path)) as r:
        conns = [c for c in r.connections if c.topic == topic]
        return [(t, ts.deserialize_cdr(raw, c.msgtype)) for c, t, raw in r.messages(connections=conns)]


__all__ = ["BASE_FRAME", "BagCamera", "BagWriter", "Intrinsics", "TfTree", "bag_info", "decode_colour",
           "decode_depth", "quaternion", "read_topic", "stamp_ns"]
