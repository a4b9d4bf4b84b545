"""Procedural top-down RGB-D grasping scenes: semba's embedded default dataset.

A D435-like camera (640x480, fx = fy = 615 px) looks down on a textured table from
0.5 to 1.0 m. Objects of varied shapes (boxes, standing and lying cylinders, bars,
L and T shapes, rings), sizes, heights and colours lie on it: one near the centre
(single mode, Cornell-like) or a pile of 3 to 15 that touch and overlap (clutter
mode, OCID-like). RGB is shaded from the depth normals; depth gets distance-growing
noise, holes along edges and stereo-like dropouts. Grasp labels are analytic
antipodal grasps, kept only where the gripper's stroke spans the object and both
fingers clear everything around it; like human annotators, only a few of the
valid grasps of each object are labelled.

Every scene depends only on (seed, index): the same seed gives the same bytes, and
scenes can be generated in any order or in parallel.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

from ..config import SALTS, CameraConfig, ConfigError, GripperConfig, SensorConfig
from ..grasp import Grasp
from ..jsonio import write_json
from .dense_labels import DenseLabelConfig, ObjectGeometry, dense_grasps, fingers_clear
from .sample import GraspDataset, Sample
from .sensor import noise, sense_depth

SHAPES = ("box", "cylinder", "lying_cylinder", "bar", "L", "T", "ring")


@dataclass(frozen=True)
class ShapeSizes:
    """Size ranges (metres) of the shapes whose proportions differ from a box's."""

    long_min_m: float = 0.04  # every shape's long extent is at least this
    short_max_m: float = 0.085  # and its short extent at most this (the stroke spans it)
    bar_width_m: tuple[float, float] = (0.012, 0.03)
    bar_length_min_m: float = 0.08
    bar_length_ref_m: float = 0.09  # bars reach 1.4 x max(object_size_m[1], this)
    bar_length_factor: float = 1.4
    bar_height_max_m: float = 0.04
    cylinder_diameter_m: tuple[float, float] = (0.035, 0.09)
    lying_cylinder_diameter_m: tuple[float, float] = (0.02, 0.07)
    ring_diameter_m: tuple[float, float] = (0.06, 0.11)
    ring_wall_m: tuple[float, float] = (0.008, 0.025)
    ring_height_m: tuple[float, float] = (0.01, 0.04)
    lt_long_m: tuple[float, float] = (0.06, 0.12)  # L and T shapes
    lt_short_m: tuple[float, float] = (0.05, 0.1)
    lt_arm_m: tuple[float, float] = (0.015, 0.035)
    lt_height_m: tuple[float, float] = (0.015, 0.05)
    pile_jitter_m: float = 0.03  # the clutter pile's centre moves this far from the view centre


# SynthConfig keys of earlier versions, now inside its sensor model.
_LEGACY_SENSOR_KEYS = {"depth_noise_m_at_1m": "noise_at_1m", "edge_hole_prob": "edge_hole_prob",
                       "dropout_blobs": "dropout_blobs"}


@dataclass(frozen=True)
class SynthConfig:
    mode: str = field(default="single", metadata={"choices": ("single", "clutter"), "help": "one object or a pile"})
    camera: CameraConfig = field(default_factory=CameraConfig)
    gripper: GripperConfig = field(default_factory=GripperConfig)
    camera_height_m: tuple[float, float] = (0.5, 1.0)
    table_tilt_deg: float = 2.0
    objects_single: tuple[int, int] = (1, 1)
    objects_clutter: tuple[int, int] = (3, 15)
    pile_radius_m: float = 0.12  # clutter objects are dropped within this radius of the pile centre
    single_offset_m: float = 0.04  # single objects lie within this distance of the view centre
    object_size_m: tuple[float, float] = (0.03, 0.12)  # footprint extent
    object_height_m: tuple[float, float] = (0.015, 0.10)
    shapes: tuple[str, ...] = SHAPES
    # Labels: each object is labelled with probability label_prob, with a number of
    # grasps drawn from labels_per_object among its valid analytic candidates.
    label_prob_single: float = 1.0
    label_prob_clutter: float = 0.85
    labels_per_object: tuple[int, int] = (2, 5)
    candidates_per_object: int = 24
    grasp_margin_m: float = 0.012  # opening beyond the object's width, each label
    label_spread: float = 0.4  # labels lie within this fraction of a part's half-length from its middle
    sensor: SensorConfig = field(default_factory=SensorConfig)  # the depth camera (semba.data.sensor)
    shape_sizes: ShapeSizes = field(default_factory=ShapeSizes)
    rgb_noise: float = 3.0  # luminance noise sigma, 8-bit levels
    # Label rectangles' jaw (the side across the closing axis) as a fraction of their opening,
    # as annotators draw them (Cornell: 24.7 / 37.4 px, about 0.66); None: the gripper's pad size.
    label_jaw_ratio: float | None = 0.66
    # Dense labels (semba.data.dense_labels): every grasp the geometry allows, for scoring.
    dense_labels: bool = True
    dense: DenseLabelConfig = field(default_factory=DenseLabelConfig)

    def __post_init__(self) -> None:
        if self.mode not in ("single", "clutter"):
            raise ConfigError(f"synthetic mode must be 'single' or 'clutter', got {self.mode!r}")
        bad = sorted(set(self.shapes) - set(SHAPES))
        if bad:
            raise ConfigError(f"unknown synthetic shape(s) {bad}; known: {list(SHAPES)}")
        lo, hi = self.camera_height_m
        if not 0.2 <= lo <= hi:
            raise ConfigError(f"camera_height_m must satisfy 0.2 <= lo <= hi, got {self.camera_height_m}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict | None) -> SynthConfig:
        """From a mapping; the sensor keys of earlier versions (depth_noise_m_at_1m, edge_hole_prob,
        dropout_blobs at the top level) are read into `sensor`."""
        from ..settings import from_mapping

        d = dict(d or {})
        legacy = {new: d.pop(old) for old, new in _LEGACY_SENSOR_KEYS.items() if old in d}
        if legacy:
            d["sensor"] = {**legacy, **d.get("sensor", {})}
        return from_mapping(cls, d, "synth")


@dataclass
class _Object:
    shape: str
    cx: float  # centre, pixels
    cy: float
    theta: float  # rotation of the object's long axis (screen convention, radians)
    a: float  # metres: long extent
    b: float  # metres: short extent / diameter
    h: float  # metres: height
    t: float  # metres: arm width (L, T) or wall (ring)
    color: np.ndarray
    base: float = 0.0  # height of its support above the table (stacking)


def _hsv_to_rgb(h: float, s: float, v: float) -> np.ndarray:
    i = int(h * 6) % 6
    f = h * 6 - int(h * 6)
    p, q, t = v * (1 - s), v * (1 - f * s), v * (1 - (1 - f) * s)
    return np.array([(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i], dtype=np.float32)


def _object_color(rng: np.random.Generator) -> np.ndarray:
    r = rng.random()
    if r < 0.12:
        return np.full(3, rng.uniform(0.75, 0.95), dtype=np.float32)  # white-ish
    if r < 0.22:
        return np.full(3, rng.uniform(0.08, 0.3), dtype=np.float32)  # dark
    return _hsv_to_rgb(rng.random(), rng.uniform(0.35, 0.95), rng.uniform(0.35, 0.95))


def _table_color(rng: np.random.Generator) -> np.ndarray:
    kind = rng.integers(3)
    if kind == 0:  # wood
        return _hsv_to_rgb(rng.uniform(0.05, 0.11), rng.uniform(0.3, 0.6), rng.uniform(0.45, 0.75))
    if kind == 1:  # grey laminate
        return np.full(3, rng.uniform(0.45, 0.8), dtype=np.float32)
    return _hsv_to_rgb(rng.random(), rng.uniform(0.05, 0.25), rng.uniform(0.5, 0.85))  # tinted


def _footprint(o: _Object, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inside mask and top height (metres above the support) in object coordinates (metres)."""
    a, b, h, t = o.a, o.b, o.h, o.t
    if o.shape in ("box", "bar"):
        m = (np.abs(u) <= a / 2) & (np.abs(v) <= b / 2)
        return m, np.where(m, h, 0.0)
    if o.shape == "cylinder":
        m = u * u + v * v <= (b / 2) ** 2
        return m, np.where(m, h, 0.0)
    if o.shape == "lying_cylinder":
        r = b / 2
        m = (np.abs(u) <= a / 2) & (np.abs(v) <= r)
        return m, np.where(m, r + np.sqrt(np.clip(r * r - v * v, 0, None)), 0.0)
    if o.shape == "ring":
        rr = u * u + v * v
        m = (rr <= (b / 2) ** 2) & (rr >= (b / 2 - t) ** 2)
        return m, np.where(m, h, 0.0)
    if o.shape == "L":
        m = ((np.abs(u) <= a / 2) & (v >= b / 2 - t) & (v <= b / 2)) | (
            (u >= -a / 2) & (u <= -a / 2 + t) & (np.abs(v) <= b / 2)
        )
        return m, np.where(m, h, 0.0)
    if o.shape == "T":
        m = ((np.abs(u) <= a / 2) & (v >= -b / 2) & (v <= -b / 2 + t)) | ((np.abs(u) <= t / 2) & (np.abs(v) <= b / 2))
        return m, np.where(m, h, 0.0)
    raise ValueError(o.shape)


def _grasp_candidates(o: _Object, rng: np.random.Generator, gripper: GripperConfig, n: int,
                      cfg_spread: float = 0.4):
    """Antipodal grasps in object coordinates: (u, v, angle about the object axis, span in metres).

    Only spans the stroke can open around (plus finger clearance) are returned.
    """
    fit = gripper.stroke_m - 2 * gripper.finger_clearance_m
    out = []
    half_jaw = gripper.jaw_m / 2

    def along(length, width, v0=0.0, u0=0.0, axis_angle=0.0, k=n):
        # Close across `width` at positions along `length` (the jaws must stay on the part).
        if width > fit or length < gripper.jaw_m * 0.8:
            return
        # Annotators favour the middle of a part: positions spread over its central stretch.
        lim = min(max(length / 2 - half_jaw, 0.0), cfg_spread * length / 2)
        for s in rng.uniform(-lim, lim, size=k):
            if axis_angle == 0.0:
                out.append((u0 + s, v0, math.pi / 2, width))
            else:
                out.append((u0, v0 + s, 0.0, width))

    a, b, t = o.a, o.b, o.t
    if o.shape in ("box", "bar", "lying_cylinder"):
        along(a, b)
        if o.shape == "box":
            along(b, a, axis_angle=1.0, k=max(n // 3, 1))
    elif o.shape == "cylinder":
        if b <= fit:
            for ang in rng.uniform(-math.pi / 2, math.pi / 2, size=n):
                out.append((0.0, 0.0, ang, b))
    elif o.shape == "ring":
        rm = b / 2 - t / 2
        if t <= fit:
            for ang in rng.uniform(-math.pi, math.pi, size=n):
                # Across the wall, radially (closing axis along the radius).
                out.append((rm * math.cos(ang), rm * math.sin(ang), -ang, t))
        if b <= fit:
            for ang in rng.uniform(-math.pi / 2, math.pi / 2, size=max(n // 3, 1)):
                out.append((0.0, 0.0, ang, b))
    elif o.shape == "L":
        along(a - t, t, v0=b / 2 - t / 2, u0=t / 2)  # top arm, across its width
        along(b - t, t, u0=-a / 2 + t / 2, v0=-t / 2, axis_angle=1.0)  # left arm
    elif o.shape == "T":
        along(a, t, v0=-b / 2 + t / 2)
        along(b - t, t, v0=t / 2, axis_angle=1.0)
    return out


class SceneGenerator:
    """Renders one scene from (seed, index) under a SynthConfig."""

    def __init__(self, cfg: SynthConfig = SynthConfig()):
        self.cfg = cfg
        cam = cfg.camera
        self.H, self.W = cam.height, cam.width
        self.cx, self.cy = cam.principal
        self.f = cam.fx
        self._xs = np.arange(self.W, dtype=np.float32)[None, :]
        self._ys = np.arange(self.H, dtype=np.float32)[:, None]

    # -- scene layout -------------------------------------------------------------------
    def _objects(self, rng: np.random.Generator, zc: float) -> list[_Object]:
        cfg = self.cfg
        lo, hi = cfg.objects_single if cfg.mode == "single" else cfg.objects_clutter
        count = int(rng.integers(lo, hi + 1))
        ppm = self.f / zc  # pixels per metre at the table
        z = cfg.shape_sizes
        pile = np.array([self.cx, self.cy]) + rng.uniform(-z.pile_jitter_m, z.pile_jitter_m, 2) * ppm
        objs: list[_Object] = []
        for _ in range(count):
            shape = cfg.shapes[int(rng.integers(len(cfg.shapes)))]
            s0, s1 = cfg.object_size_m
            a = rng.uniform(max(s0, z.long_min_m), s1)
            b = rng.uniform(s0, min(a, z.short_max_m))
            h = rng.uniform(*cfg.object_height_m)
            t = 0.0
            if shape == "bar":
                b = rng.uniform(*z.bar_width_m)
                a = rng.uniform(z.bar_length_min_m, max(s1, z.bar_length_ref_m) * z.bar_length_factor)
                h = min(h, z.bar_height_max_m)
            elif shape == "cylinder":
                b = rng.uniform(*z.cylinder_diameter_m)
            elif shape == "lying_cylinder":
                b = rng.uniform(*z.lying_cylinder_diameter_m)
                h = b
            elif shape == "ring":
                b = rng.uniform(*z.ring_diameter_m)
                t = rng.uniform(*z.ring_wall_m)
                h = rng.uniform(*z.ring_height_m)
            elif shape in ("L", "T"):
                a = rng.uniform(*z.lt_long_m)
                b = rng.uniform(*z.lt_short_m)
                t = rng.uniform(*z.lt_arm_m)
                h = rng.uniform(*z.lt_height_m)
            if cfg.mode == "single":
                r = cfg.single_offset_m * math.sqrt(rng.random())
            else:
                r = cfg.pile_radius_m * math.sqrt(rng.random())
            phi = rng.uniform(0, 2 * math.pi)
            centre = (pile if cfg.mode == "clutter" else np.array([self.cx, self.cy])) + r * ppm * np.array(
                [math.cos(phi), math.sin(phi)]
            )
            objs.append(_Object(shape, float(centre[0]), float(centre[1]), rng.uniform(-math.pi, math.pi),
                                a, b, h, t, _object_color(rng)))
        return objs

    # -- rendering ----------------------------------------------------------------------
    def render(self, seed: int, index: int) -> Sample:
        """The scene for (seed, index); redrawn (deterministically) until it has a graspable object."""
        for attempt in range(32):
            s = self._render(seed, index, attempt)
            if s.grasps:
                return s
        raise RuntimeError(f"no graspable object in 32 draws of scene {index} (seed {seed}); check the SynthConfig sizes")

    def _render(self, seed: int, index: int, attempt: int) -> Sample:
        cfg = self.cfg
        key = [int(seed), int(index), SALTS["synth_scene"]] + ([attempt] if attempt else [])
        rng = np.random.default_rng(key)
        H, W = self.H, self.W
        zc = float(rng.uniform(*cfg.camera_height_m))
        # Table: a slightly tilted plane filling the view; its depth is the camera height.
        tilt = math.radians(cfg.table_tilt_deg)
        gx, gy = rng.uniform(-tilt, tilt, 2)
        ppm = self.f / zc
        table_z = (zc + (self._xs - self.cx) / ppm * math.tan(gx) + (self._ys - self.cy) / ppm * math.tan(gy)).astype(
            np.float32
        )
        height = np.zeros((H, W), dtype=np.float32)  # metres above the table
        label = np.zeros((H, W), dtype=np.uint8)
        tc = _table_color(rng)
        # Table texture: coarse and fine smooth noise, combined on a small grid, upsampled once.
        coarse = np.asarray(Image.fromarray(rng.uniform(-1, 1, (9, 12)).astype(np.float32), mode="F").resize(
            (80, 60), Image.BILINEAR))
        grid = 0.06 * coarse + 0.03 * rng.uniform(-1, 1, (60, 80)).astype(np.float32)
        tex = np.asarray(Image.fromarray(grid.astype(np.float32), mode="F").resize((W, H), Image.BILINEAR))
        albedo = tc[None, None, :] * (1 + tex[..., None])

        objs = self._objects(rng, zc)
        placed: list[tuple[_Object, tuple[slice, slice], np.ndarray]] = []
        for k, o in enumerate(objs, start=1):
            s = self.f / max(zc - o.h, 0.2)  # pixels per metre at the object's top (perspective)
            ext = 0.5 * math.hypot(o.a, o.b) * s + 2
            x0, x1 = max(int(o.cx - ext), 0), min(int(o.cx + ext) + 1, W)
            y0, y1 = max(int(o.cy - ext), 0), min(int(o.cy + ext) + 1, H)
            if x1 <= x0 or y1 <= y0:
                continue
            sl = (slice(y0, y1), slice(x0, x1))
            dx = (self._xs[:, x0:x1] - o.cx) / s
            dy = (self._ys[y0:y1, :] - o.cy) / s
            c, sn = math.cos(o.theta), math.sin(o.theta)
            # Object frame: u along the long axis (screen angle theta), v across it.
            u = c * dx - sn * dy
            v = sn * dx + c * dy
            inside, top = _footprint(o, u, v)
            if not inside.any():
                continue
            # Rests on whatever already lies beneath (piles), or the table.
            o.base = float(height[sl][inside].max()) * 0.9 if cfg.mode == "clutter" else 0.0
            top = np.where(inside, top + o.base, 0.0).astype(np.float32)
            win = top > height[sl]
            height[sl][win] = top[win]
            label[sl][win] = k
            # A linear tint across the object (cheap, and enough to vary its shade).
            gx_, gy_ = rng.uniform(-0.04, 0.04, 2) / max(x1 - x0, y1 - y0)
            tint = 1 + gx_ * (self._xs[:, x0:x1] - o.cx) + gy_ * (self._ys[y0:y1, :] - o.cy)
            albedo[sl][win] = np.clip(o.color[None, :] * tint[win][:, None], 0, 1)
            placed.append((o, sl, inside))

        depth_clean = (table_z - height).astype(np.float32)
        region = self._region(placed)
        rgb = self._shade(rng, albedo, depth_clean, ppm, region)
        depth = sense_depth(depth_clean, rng, cfg.sensor)
        grasps = self._labels(rng, placed, height, label, zc)
        dense = self._dense(placed, height, label, zc) if cfg.dense_labels else None
        meta = {"camera_height_m": zc, "objects": [o.shape for o, _, _ in placed], "seed": int(seed),
                "index": int(index), "mode": cfg.mode}
        return Sample(id=f"synth_{index:06d}", rgb=rgb, depth=depth, grasps=grasps, mask=label,
                      object_id=f"scene{index:06d}", meta=meta, dense=dense)

    def _dense(self, placed, height, label, zc) -> list[Grasp]:
        objs = [ObjectGeometry(k, o.base + o.h, o.h, self.f / max(zc - o.base - o.h, 0.2))
                for k, (o, _sl, _inside) in enumerate(placed, start=1)]
        return dense_grasps(label, height, objs, self.cfg.gripper, self.cfg.dense, self.cfg.label_jaw_ratio)

    @staticmethod
    def _region(placed) -> tuple[slice, slice] | None:
        """Bounding box (padded) of all objects: outside it the table's normal is constant."""
        if not placed:
            return None
        y0 = min(sl[0].start for _, sl, _ in placed)
        y1 = max(sl[0].stop for _, sl, _ in placed)
        x0 = min(sl[1].start for _, sl, _ in placed)
        x1 = max(sl[1].stop for _, sl, _ in placed)
        return slice(max(y0 - 2, 0), y1 + 2), slice(max(x0 - 2, 0), x1 + 2)

    def _shade(self, rng, albedo, depth, ppm, region):
        # Lambertian shading from the depth normals, light from a random direction above.
        el = rng.uniform(math.radians(45), math.radians(80))
        az = rng.uniform(0, 2 * math.pi)
        lx, ly, lz = (np.float32(v) for v in (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)))

        def lambert(d):
            dzdy, dzdx = np.gradient(d * np.float32(ppm))  # depth in pixel units -> slopes
            # Surface normal towards the camera: (dz/dx, dz/dy, -1) normalised (depth grows away).
            nz = 1.0 / np.sqrt(1 + dzdx * dzdx + dzdy * dzdy)
            return np.float32(0.35 * 255) + np.float32(0.65 * 255) * np.clip((dzdx * lx + dzdy * ly + lz) * nz, 0, 1)

        H, W = depth.shape
        corner = lambert(depth[:3, :3])[1, 1]  # the table plane's shade (its slope is constant)
        shade = np.full((H, W), corner, dtype=np.float32)
        if region is not None:
            shade[region] = lambert(depth[region])
        # Sensor noise is mostly luminance: one draw per pixel.
        shade += noise(rng, (H, W)) * np.float32(self.cfg.rgb_noise)
        img = albedo * shade[..., None]
        np.clip(img, 0, 255, out=img)
        return (img + np.float32(0.5)).astype(np.uint8)

    def _labels(self, rng, placed, height, label, zc) -> list[Grasp]:
        cfg = self.cfg
        g = cfg.gripper
        prob = cfg.label_prob_single if cfg.mode == "single" else cfg.label_prob_clutter
        grasps: list[Grasp] = []
        fallback: list[Grasp] = []
        H, W = height.shape
        for k, (o, _sl, _inside) in enumerate(placed, start=1):
            top = o.base + o.h
            s = self.f / max(zc - top, 0.2)
            grip_z = top - min(o.h / 2, 0.02)  # fingers reach this height above the table
            cands = _grasp_candidates(o, rng, g, cfg.candidates_per_object, cfg.label_spread)
            if not cands:
                continue
            u, v, ang, span = np.array(cands, dtype=np.float64).T
            c, sn = math.cos(o.theta), math.sin(o.theta)
            # Object frame -> screen: inverse of the rotation used when rendering.
            px = o.cx + (c * u + sn * v) * s
            py = o.cy + (-sn * u + c * v) * s
            angle = o.theta + ang
            opening = (span + 2 * cfg.grasp_margin_m) * s
            jaw = g.jaw_m * s
            ok = (px >= 0) & (px < W) & (py >= 0) & (py < H)
            ok[ok] = label[py[ok].astype(np.int64), px[ok].astype(np.int64)] == k  # not covered by another object
            ok &= fingers_clear(height, px, py, angle, opening, jaw, grip_z, g.finger_clearance_m * s)
            opening = np.minimum(opening, g.stroke_m * s)
            valid = [Grasp(float(px[i]), float(py[i]), float(angle[i]), float(opening[i]),
                           float(cfg.label_jaw_ratio * opening[i]) if cfg.label_jaw_ratio else jaw)
                     for i in np.flatnonzero(ok)]
            if not valid:
                continue
            fallback.append(valid[0])
            if rng.random() >= prob:
                continue
            lo, hi = cfg.labels_per_object
            n = min(int(rng.integers(lo, hi + 1)), len(valid))
            grasps.extend(valid[:n])
        if not grasps and fallback:
            grasps = fallback[:1]  # every scene keeps at least one label
        return grasps


class SynthDataset(GraspDataset):
    """Synthetic scenes generated on demand: no files, deterministic for a seed."""

    format = "synth"

    def __init__(self, n: int, cfg: SynthConfig = SynthConfig(), seed: int = 0):
        if n < 1:
            raise ConfigError(f"number of synthetic scenes must be >= 1, got {n}")
        super().__init__(None, [f"synth_{i:06d}" for i in range(n)])
        self.cfg, self.seed = cfg, seed
        self._gen = SceneGenerator(cfg)

    def _load(self, i: int) -> Sample:
        return self._gen.render(self.seed, i)

    def object_of(self, i: int) -> str | None:
        return f"scene{i:06d}"


def scene_key(i: int, n: int, seed: int, test_scenes: int = 0) -> tuple[int, int]:
    """(dataset seed, index) of the i-th of n scenes written with `seed`: the last test_scenes
    of them come from the held-out test range (semba.config.SCENE_SEEDS.test + seed)."""
    from ..config import SCENE_SEEDS

    first_test = n - test_scenes
    return (seed, i) if i < first_test else (SCENE_SEEDS.test + seed, i - first_test)


SYNTH_INFO = "synth.json"  # what a synthetic folder was generated with (its seed, config, held-out scenes)


def held_out_test(root: str | Path | None) -> list[str] | None:
    """The sample ids of a synthetic folder's held-out test scenes (its synth.json), or None for
    data written without them (a split draws its test images from all of it)."""
    from .cornell import cornell_name

    f = Path(root) / SYNTH_INFO if root is not None else None
    if f is None or not f.is_file():
        return None
    info = json.loads(f.read_text())
    k, n = int(info.get("test_scenes") or 0), int(info.get("scenes") or 0)
    if not k:
        return None
    if info.get("format", "cornell") != "cornell":
        return [f"scene{i:06d}" for i in range(n - k, n)]
    return [cornell_name(i)[1] for i in range(n - k, n)]


def write_synth(out: str | Path, n: int, cfg: SynthConfig = SynthConfig(), seed: int = 0, format: str = "cornell",
                progress: bool = True, test_scenes: int = 0) -> Path:
    """Generate n scenes and write them in a native layout; resumes where a killed run stopped.
    test_scenes: how many of the n (the last) come from the held-out test range of scene seeds."""
    from tqdm import tqdm

    from . import write_dataset
    from .cornell import cornell_name

    if not 0 <= test_scenes < n:
        raise ConfigError(f"test_scenes must be in [0, {n}) for {n} scenes, got {test_scenes}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    info = json.loads(json.dumps(
        {"generator": "semba.data.synth", "seed": seed, "format": format, "config": cfg.to_dict(),
         # Held-out scenes are the last test_scenes of n: n is part of what the folder is.
         **({"test_scenes": test_scenes, "scenes": n} if test_scenes else {})}))
    info_path = out / SYNTH_INFO
    if info_path.exists():
        old = json.loads(info_path.read_text())
        try:  # synth.json of earlier versions holds the sensor options at the top level
            old["config"] = json.loads(json.dumps(SynthConfig.from_dict(old.get("config")).to_dict()))
        except ConfigError:
            pass
        if {k: old.get(k) for k in info} != info:
            raise ConfigError(f"{out} holds synthetic data made with other settings ({info_path}); use a new --out")
    # Recorded first, so that a killed run is recognised and resumed with the same settings.
    write_json(info_path, {**info, "scenes": n}, sort_keys=True)
    gen = SceneGenerator(cfg)
    for i in tqdm(range(n), desc="synth", disable=not progress, unit="scene"):
        if format == "cornell":
            folder, stem = cornell_name(i)
            if (out / folder / f"{stem}cpos.txt").exists():
                continue  # written by an earlier, interrupted run (the annotation is written last)
            s = gen.render(*scene_key(i, n, seed, test_scenes))
            s.id = stem
            write_dataset([s], out, format)
        else:
            s = gen.render(*scene_key(i, n, seed, test_scenes))
            s.object_id = f"scene{i:06d}"
            if (out / s.object_id / f"0_{s.object_id}_grasps.txt").exists():
                continue
            write_dataset([s], out, format)
    return out
