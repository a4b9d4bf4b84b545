"""What is in a dataset: counts, grasp statistics, and the files that could not be read."""

from __future__ import annotations

import math
import warnings

import numpy as np

from .sample import DatasetError, GraspDataset, Problem, problem_from_error


def dataset_info(ds: GraspDataset, read_images: bool = True, progress: bool = False) -> dict:
    from tqdm import tqdm

    problems: list[Problem] = list(ds.problems)
    counts, widths, heights, angles, sizes = [], [], [], [], {}
    invalid_depth = 0
    ok = failed = 0
    for i in tqdm(range(len(ds)), desc="reading", disable=not progress, unit="sample"):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                if read_images:
                    s = ds[i]
                    grasps = s.grasps
                    key = f"{s.shape[1]}x{s.shape[0]}"
                    sizes[key] = sizes.get(key, 0) + 1
                    invalid_depth += int(s.meta.get("invalid_depth_px", 0))
                else:
                    grasps = ds.grasps_of(i)
        except DatasetError as e:
            problems.append(problem_from_error(e))
            failed += 1
            continue
        ok += 1
        counts.append(len(grasps))
        widths += [g.width for g in grasps]
        heights += [g.height for g in grasps]
        angles += [g.angle for g in grasps]
    for p in ds.problems:  # rectangles skipped while reading (NaN corners)
        if p not in problems:
            problems.append(p)

    def stats(v):
        if not v:
            return None
        a = np.asarray(v, dtype=np.float64)
        return {"mean": float(a.mean()), "min": float(a.min()), "max": float(a.max()), "std": float(a.std())}

    hist = np.histogram(angles, bins=6, range=(-math.pi / 2, math.pi / 2))[0].tolist() if angles else []
    return {
        "path": str(ds.root),
        "format": ds.format,
        "samples": len(ds),
        "readable": ok,
        "unreadable": failed,
        "image_sizes": sizes,
        "grasps": int(sum(counts)),
        "grasps_per_image": stats(counts),
        "width_px": stats(widths),
        "height_px": stats(heights),
        "angle_histogram_6bins": hist,
        "invalid_depth_px": invalid_depth,
        "problems": [p.to_dict() for p in problems],
    }


def format_info(info: dict) -> str:
    lines = [f"{info['path']}: {info['format']} dataset, {info['samples']} samples ({info['readable']} readable)"]
    if info["image_sizes"]:
        lines.append("image sizes: " + ", ".join(f"{k} ({v})" for k, v in info["image_sizes"].items()))
    g = info["grasps_per_image"]
    if g:
        lines.append(f"grasps: {info['grasps']} ({g['mean']:.1f} per image, {g['min']:.0f}-{g['max']:.0f})")
        w, h = info["width_px"], info["height_px"]
        lines.append(f"opening {w['mean']:.1f} px ({w['min']:.1f}-{w['max']:.1f}), jaw {h['mean']:.1f} px")
        lines.append(f"angles (6 bins over [-90, 90) deg): {info['angle_histogram_6bins']}")
    if info["invalid_depth_px"]:
        lines.append(f"depth: {info['invalid_depth_px']} NaN/negative pixels read as holes (0)")
    if info["problems"]:
        lines.append(f"problems ({len(info['problems'])}):")
        for p in info["problems"]:
            loc = f"{p['path']}:{p['line']}" if p["line"] else p["path"]
            lines.append(f"  {loc}: {p['reason']} (skipped {p['skipped']})")
    else:
        lines.append("problems: none")
    return "\n".join(lines)
