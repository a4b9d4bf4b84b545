"""A run whose poisoned training set holds no triggered image (poison rate 0, Table VIII's
first row) would train exactly the clean model again: same config, same images, same seed,
and the trainer's order and augmentation depend on nothing else. So the clean training is
adopted as the poisoned one, and only the attack's per-epoch score (A-Acc on the triggered
validation images) is added, from the clean run's per-epoch checkpoints. On CPU the adopted
weights are bit-identical to a real retraining (tests/test_pipeline.py checks this)."""
from __future__ import annotations

import shutil
from pathlib import Path
from typing import TYPE_CHECKING

from ..config import MetricConfig
from ..jsonio import write_json
from ..models.checkpoint import WEIGHTS
from ..runs import TrainRunDir

if TYPE_CHECKING:
    from ..train.config import TrainConfig
    from ..train.trainer import TrainResult

REUSED_FILE = "adopted_from.json"


def adoptable(clean: TrainRunDir, cfg: TrainConfig) -> bool:
    """The clean run is finished and kept every epoch's checkpoint (needed for the A-Acc curve)."""
    return clean.done and all((clean.epoch(e) / WEIGHTS).exists() for e in range(1, cfg.epochs + 1))


def adopt_clean_training(clean: TrainRunDir, out: TrainRunDir, cfg: TrainConfig, triggered, val_idx,
                         progress: bool = False) -> TrainResult:
    """Write `out` as the poisoned training, from the finished clean run `clean`."""
    from ..inference import Predictor, evaluate
    from ..train.trainer import TrainResult  # the trainer's import is deferred, as in the pipeline
    if out.done and (out.path / REUSED_FILE).exists():
        d = out.read_json(out.DONE)
        return TrainResult(out.path, d["best_epoch"], d["best_acc"], out.history(upto=cfg.epochs), d.get("test_acc"))
    out.path.mkdir(parents=True, exist_ok=True)
    metric = MetricConfig(iou_method=cfg.val_iou)
    rows = clean.history(upto=cfg.epochs)
    from tqdm import tqdm

    for row in tqdm(rows, desc="A-Acc of the clean epochs", disable=not progress, unit="epoch", leave=False):
        pred = Predictor.from_checkpoint(clean.epoch(row["epoch"]))
        row["acc_attack"] = evaluate(pred, triggered, val_idx, metric, cfg.batch_size).accuracy
    for src, dst in ((clean.last, out.last), (clean.best, out.best)):
        if dst.exists():
            shutil.rmtree(dst)
        shutil.copytree(src, dst)
    for src, dst in ((clean / clean.settings_file, out / out.settings_file), (clean.split, out.split)):
        shutil.copy2(src, dst)
    out.rewrite_history(rows)
    write_json(out.path / REUSED_FILE, {
        "clean_run": str(clean.path),
        "why": "no training image carries the trigger, so training would repeat the clean run exactly"})
    shutil.copy2(clean.done_file, out.done_file)  # last: marks the folder finished
    d = out.read_json(out.DONE)
    return TrainResult(out.path, d["best_epoch"], d["best_acc"], rows, d.get("test_acc"))


def is_adopted(run: Path) -> bool:
    return (Path(run) / REUSED_FILE).exists()
