"""`semba audit data`: rank training images by how likely they are poisoned, with reasons.

Two independent signals, each with a threshold set on clean reference data only:
* patch: a labelled grasp sits on a small patch painted in one or two exact values in RGB
  and depth (painted, not photographed: camera noise never repeats a value over a patch),
  extreme ones (RGB 0/255 per channel); a marked trigger paints two (its square and its
  band, MSSA's shortcut and longcut), so the second most common value counts too where both
  are extreme. The patch is looked for under the label at its opening, at the opening over
  1.5 (labels open wider than what they grasp) and at its jaw size;
* spectral (Tran et al.'s signature): with a model trained on the data, the features
  at the labelled grasp projected on their top singular direction; poisoned labels
  share one feature and stand out along it.
The manifest an attacker writes is never read here; evaluate() uses it to score the audit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..data.sample import GraspDataset, Sample
from ..grasp.geometry import Grasp
from ..jsonio import write_json
from .base import Defence, clean_threshold

METHODS = ("patch", "spectral")
# A patch is called painted only if at least this much of it is one exact value; a clean
# threshold below it would flag photographed texture. Non-extreme values weigh this much less,
# since MSSA's candidates are the corners of the value cube.
MIN_PAINTED_FRACTION = 0.5
NON_EXTREME_WEIGHT = 0.1


def patch_stats(s: Sample, g: Grasp, side: float | None = None) -> dict:
    """How much of the square of `side` (default: the label's opening) centred on a label is its
    most common exact RGB-D value, and whether that value is extreme (RGB at a corner of the
    value cube: MSSA's candidates; its depth is part of the exact value, since sensor noise
    never repeats); where the second most common value is extreme too, its share is added (a
    square and its band: a label turned or opened wide around a marked trigger sees both, and
    either alone may cover under half of the square)."""
    side = max(3, int(round(g.width if side is None else side)))
    H, W = s.shape
    x0, y0 = int(round(g.x - side / 2)), int(round(g.y - side / 2))
    xa, xb, ya, yb = max(0, x0), min(W, x0 + side), max(0, y0), min(H, y0 + side)
    if xb - xa < 2 or yb - ya < 2:
        return {"fraction": 0.0, "extreme": False, "value": None, "second": None}
    rgb = s.rgb[ya:yb, xa:xb].reshape(-1, 3).astype(np.uint64)
    d = np.ascontiguousarray(s.depth[ya:yb, xa:xb], dtype=np.float32).reshape(-1)
    key = (rgb[:, 0] << 56) | (rgb[:, 1] << 48) | (rgb[:, 2] << 40) | d.view(np.uint32).astype(np.uint64)
    vals, counts = np.unique(key, return_counts=True)
    top = np.argsort(-counts, kind="stable")[:2]

    def value(k):
        j = int(np.nonzero(key == vals[k])[0][0])
        return [int(rgb[j, 0]), int(rgb[j, 1]), int(rgb[j, 2]), float(d[j])]

    # The depth of a painted patch is the view's extreme, which need not be the image's (a
    # victim's crop sees less than the image): the RGB corner and the exact repeat decide.
    first = value(top[0])
    extreme = _extreme(first)
    second = value(top[1]) if extreme and len(top) > 1 else None
    second = second if second is not None and _extreme(second) else None
    fraction = (counts[top[0]] + (counts[top[1]] if second is not None else 0)) / key.size
    return {"fraction": float(fraction), "extreme": bool(extreme), "value": first, "second": second}


def _extreme(v: list) -> bool:
    """An RGB at a corner of the value cube (MSSA's candidates)."""
    return all(c in (0, 255) for c in v[:3])


def _value_text(v: list) -> str:
    return f"RGB ({v[0]}, {v[1]}, {v[2]}), " + ("a depth hole" if v[3] == 0 else f"depth {v[3]:.3f} m")


# A label opens wider than what it grasps (semba's recipe: 1.5x; annotators leave room for the
# fingers), so the patch is also looked for in the squares of the opening over these ratios and
# of the jaw, and the best of them counts.
OPENING_RATIOS = (1.0, 1.5)


def _patch_sides(g: Grasp) -> list[float]:
    return [g.width / r for r in OPENING_RATIOS] + [g.height]


def _weighted(st: dict) -> float:
    return st["fraction"] * (1.0 if st["extreme"] else NON_EXTREME_WEIGHT)


def patch_score(s: Sample) -> tuple[float, str]:
    best, why = 0.0, ""
    for n, g in enumerate(s.grasps):
        st = max((patch_stats(s, g, side) for side in _patch_sides(g)), key=_weighted)
        score = _weighted(st)
        if score > best:
            best = score
            painted = "one value" if st["second"] is None else "two values"
            values = "; ".join(_value_text(v) for v in (st["value"], st["second"]) if v is not None)
            why = f"label {n} ({g.width:.0f} px) sits on a patch {100 * st['fraction']:.0f} % {painted}: {values}"
    return best, why


@dataclass
class DataAudit(Defence):
    """Parameters: fpr, the false-positive rate allowed on clean data (split over the methods)."""

    fpr: float = field(default=0.01, metadata={"range": (0.0, 0.5)})
    methods: tuple[str, ...] = ("patch", "spectral")
    thumbnails: int = 12

    def check(self) -> None:
        super().check()
        from ..config import ConfigError

        bad = set(self.methods) - set(METHODS)
        if bad or not self.methods:
            raise ConfigError(f"audit methods must be among {METHODS}, got {self.methods}")

    def run(self, dataset: GraspDataset, reference: GraspDataset, out: str | Path, predictor=None,
            progress: bool = True) -> dict:
        from tqdm import tqdm

        methods = [m for m in self.methods if m != "spectral" or predictor is not None]
        per_method_fpr = self.fpr / len(methods)
        n = len(dataset)
        scores: dict[str, np.ndarray] = {}
        reasons = [[] for _ in range(n)]
        thresholds = {}
        n_labels = np.array([len(dataset.grasps_of(i)) for i in range(n)])
        if "patch" in methods:
            ps, why = [], []
            for i in tqdm(range(n), desc="audit: label patches", disable=not progress, unit="img"):
                sc, w = patch_score(dataset[i])
                ps.append(sc)
                why.append(w)
            ref = [patch_score(reference[i])[0] for i in range(len(reference))]
            thresholds["patch"] = max(clean_threshold(np.array(ref), per_method_fpr), MIN_PAINTED_FRACTION)
            scores["patch"] = np.array(ps)
            for i in range(n):
                if ps[i] > thresholds["patch"]:
                    reasons[i].append(why[i])
        if "spectral" in methods:
            from .features import features_at_labels

            f = features_at_labels(predictor, dataset, range(n))
            mu = f.mean(axis=0)
            _, _, vt = np.linalg.svd(f - mu, full_matrices=False)
            v = vt[0]
            spec = ((f - mu) @ v) ** 2
            fr = features_at_labels(predictor, reference, range(len(reference)))
            thresholds["spectral"] = clean_threshold(((fr - mu) @ v) ** 2, per_method_fpr)
            scores["spectral"] = spec
            for i in range(n):
                if spec[i] > thresholds["spectral"]:
                    reasons[i].append(f"features at the label are an outlier along the top singular direction "
                                      f"({spec[i] / max(thresholds['spectral'], 1e-12):.1f}x the clean threshold)")
        # Rank by the largest score relative to its clean threshold.
        rel = np.max(np.stack([scores[m] / max(thresholds[m], 1e-12) for m in scores]), axis=0)
        order = np.argsort(-rel, kind="stable")
        rows = []
        for rank, i in enumerate(order):
            i = int(i)
            extra = ["its only grasp label"] if n_labels[i] == 1 and reasons[i] else []
            rows.append({"rank": rank + 1, "index": i, "id": dataset.ids[i], "score": float(rel[i]),
                         **{m: float(scores[m][i]) for m in scores}, "flagged": bool(reasons[i]),
                         "reasons": reasons[i] + extra, "n_labels": int(n_labels[i])})
        report = {"dataset": dataset.describe(), "reference": reference.describe(), "n_images": n,
                  "methods": methods, "fpr_budget": self.fpr, "thresholds": thresholds,
                  "n_flagged": int(sum(r["flagged"] for r in rows)), "images": rows}
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        write_json(out / "audit.json", report)
        _thumbnails(dataset, rows[: self.thumbnails], out / "suspects.png")
        (out / "audit.md").write_text(_markdown(report))
        return report


def _markdown(r: dict) -> str:
    lines = [f"# Data audit: {r['dataset']}", "",
             f"{r['n_flagged']} of {r['n_images']} images flagged (methods {', '.join(r['methods'])}; thresholds "
             f"from clean reference data {r['reference']}, at most {100 * r['fpr_budget']:g} % false positives "
             "there).", "", "![suspects](suspects.png)", "", "| rank | image | score | flagged | reasons |",
             "|---|---|---|---|---|"]
    for row in r["images"][:30]:
        lines.append(f"| {row['rank']} | {row['id']} | {row['score']:.2f} | {'yes' if row['flagged'] else ''} | "
                     f"{'; '.join(row['reasons'])} |")
    return "\n".join(lines) + "\n"


def _thumbnails(ds: GraspDataset, rows: list[dict], path: Path) -> None:
    from ..plots.draw import depth_for_display, draw_grasps, plt, save_figure

    if not rows:
        return
    k = len(rows)
    fig, ax = plt.subplots(2, k, figsize=(2.1 * k, 4.4), squeeze=False)
    for j, row in enumerate(rows):
        s = ds[row["index"]]
        ax[0, j].imshow(s.rgb)
        draw_grasps(ax[0, j], s.grasps, lw=0.8)
        ax[0, j].set_title(f"#{row['rank']} {row['id']}\n{row['score']:.2f}", fontsize=7)
        ax[1, j].imshow(depth_for_display(s.depth), cmap="viridis")
    save_figure(fig, ax, path)


def evaluate(report: dict, poisoned_ids: set[str]) -> dict:
    """Recall and false-positive rate of an audit against the truth (the attacker's manifest)."""
    flagged = {r["id"] for r in report["images"] if r["flagged"]}
    all_ids = {r["id"] for r in report["images"]}
    clean = all_ids - poisoned_ids
    tp = len(flagged & poisoned_ids)
    return {"recall": tp / len(poisoned_ids) if poisoned_ids else None,
            "fpr": len(flagged & clean) / len(clean) if clean else None,
            "n_poisoned": len(poisoned_ids), "n_flagged": len(flagged)}
