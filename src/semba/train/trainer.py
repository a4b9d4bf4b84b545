"""The trainer: Adam, the per-model published loss, validation on un-augmented data.

A run folder holds everything a later stage reads:

    run.json         the configuration (a rerun with other settings is refused)
    split.json       training, validation and test sample ids
    metrics.jsonl    one line per epoch (losses, validation accuracies, throughput)
    epochs/epoch_NNN checkpoint after each epoch (safetensors + JSON)
    best/            the checkpoint with the best validation accuracy
    last/            the newest checkpoint plus optimiser and RNG state, for --resume
    done.json        written when the last epoch is finished, with the test accuracy

Every choice made during training (best/) looks at the validation images only; the
test images are scored once, by the last epoch's model, when training ends.

Determinism: weights are initialised from `seed`; batch order comes from a generator
seeded by (seed, epoch) and augmentation from (seed, epoch, index); the RNG state is
saved with each epoch, so a killed and resumed CPU run ends bit-identical to an
uninterrupted one. Under torchrun each rank takes an interleaved share of the same
order and gradients are averaged by DistributedDataParallel.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import torch
import torch.distributed as dist
from safetensors.torch import load_file, save_file
from torch.utils.data import DataLoader
from tqdm import tqdm

from ..config import ConfigError, MetricConfig
from ..data import open_dataset
from ..data.sample import CachedDataset, GraspDataset
from ..data.splits import held_out_split, split_three
from ..data.synth import held_out_test
from ..data.torch_dataset import GraspTorchDataset
from ..device import autocast, machine_kind, pick_device, resolve_precision
from ..inference import Predictor, evaluate
from ..jsonio import write_json
from ..models import ModelSpec, build_model, grasp_loss
from ..models.checkpoint import WEIGHTS, save_checkpoint
from ..runs import TrainRunDir
from .config import TrainConfig, with_legacy


@dataclass
class TrainResult:
    run_dir: Path
    best_epoch: int
    best_acc: float
    history: list[dict] = field(default_factory=list)
    test_acc: float | None = None  # the last epoch's model on the test images (None: no test split)

    @property
    def last_checkpoint(self) -> Path:
        return TrainRunDir(self.run_dir).last


# ---------------------------------------------------------------------------------------
def _dist_info() -> tuple[int, int]:
    if dist.is_available() and dist.is_initialized():
        return dist.get_rank(), dist.get_world_size()
    return 0, 1


def _maybe_init_distributed(device: torch.device) -> bool:
    """Join the process group torchrun describes in the environment; False when not under torchrun."""
    if int(os.environ.get("WORLD_SIZE", "1")) <= 1 or (dist.is_available() and dist.is_initialized()):
        return False
    backend = "nccl" if device.type == "cuda" else "gloo"
    dist.init_process_group(backend=backend)
    if device.type == "cuda":
        torch.cuda.set_device(int(os.environ.get("LOCAL_RANK", "0")))
    return True


def _epoch_order(n: int, seed: int, epoch: int) -> list[int]:
    g = torch.Generator().manual_seed(int(hashlib.sha256(f"{seed}:{epoch}".encode()).hexdigest()[:15], 16))
    return torch.randperm(n, generator=g).tolist()


def _batches(order: list[int], batch_size: int, rank: int, world: int, limit: int | None) -> list[list[int]]:
    share = order[rank::world][: len(order) // world] if world > 1 else order
    batches = [share[i : i + batch_size] for i in range(0, len(share), batch_size)]
    return batches[:limit] if limit else batches


def _save_state(path: Path, optimizer: torch.optim.Optimizer, epoch: int, best: dict, scaler) -> None:
    sd = optimizer.state_dict()
    tensors: dict[str, torch.Tensor] = {"rng.torch": torch.get_rng_state()}
    for pid, st in sd["state"].items():
        for k, v in st.items():
            t = v if isinstance(v, torch.Tensor) else torch.tensor(v)
            tensors[f"opt.{pid}.{k}"] = t.detach().cpu().contiguous()
    if torch.cuda.is_available():
        tensors["rng.cuda"] = torch.cuda.get_rng_state()
    meta = {"epoch": epoch, "param_groups": sd["param_groups"], "best": best,
            "scaler": scaler.state_dict() if scaler is not None else None}
    save_file(tensors, str(path / "state.safetensors.tmp"))
    (path / "state.safetensors.tmp").replace(path / "state.safetensors")
    write_json(path / "state.json", meta)


def _load_state(path: Path, optimizer: torch.optim.Optimizer, scaler) -> tuple[int, dict]:
    tensors = load_file(str(path / "state.safetensors"))
    meta = json.loads((path / "state.json").read_text())
    state: dict[int, dict] = {}
    for key, t in tensors.items():
        if key.startswith("opt."):
            _, pid, name = key.split(".", 2)
            state.setdefault(int(pid), {})[name] = t
    optimizer.load_state_dict({"state": state, "param_groups": meta["param_groups"]})
    torch.set_rng_state(tensors["rng.torch"])
    if "rng.cuda" in tensors and torch.cuda.is_available():
        torch.cuda.set_rng_state(tensors["rng.cuda"])
    if scaler is not None and meta.get("scaler"):
        scaler.load_state_dict(meta["scaler"])
    return int(meta["epoch"]), meta["best"]


# ---------------------------------------------------------------------------------------
def train(cfg: TrainConfig, out: str | Path, dataset: GraspDataset | None = None,
          train_indices: list[int] | None = None, val_indices: list[int] | None = None,
          test_indices: list[int] | None = None,
          eval_sets: dict[str, tuple[GraspDataset, list[int] | None]] | None = None,
          resume: bool = True, progress: bool = True,
          on_epoch_end: Callable[[int, dict], None] | None = None) -> TrainResult:
    """Train cfg.model on a dataset and write a run folder at `out`.

    `dataset` overrides cfg.dataset (e.g. a poisoned view served without copying).
    Without indices the dataset is split by cfg (train / validation / test); with
    train and validation indices, test_indices may be given or left out (the caller
    scores its own test set). `eval_sets` are extra (dataset, indices) pairs scored
    by the rectangle metric after every epoch and logged as acc_<name> (the attack's
    triggered validation images). Rerunning with resume=True continues a killed run,
    and returns at once when the run is already finished.
    """
    out = Path(out)
    device = pick_device(cfg.device)
    started_dist = _maybe_init_distributed(device)
    rank, world = _dist_info()
    if device.type == "cuda" and world > 1:
        device = torch.device("cuda", int(os.environ.get("LOCAL_RANK", "0")))
    where = _Where(device, rank, world, progress and rank == 0)
    try:
        data = _resolve_data(cfg, dataset, train_indices, val_indices, test_indices, eval_sets or {})
        return _train(cfg, out, where, data, resume, on_epoch_end)
    finally:
        if started_dist:
            dist.destroy_process_group()


def config_split(cfg: TrainConfig, dataset) -> tuple[list[int], list[int], list[int]]:
    """The split a training config asks for: its split file's fold; else, for synthetic data with
    held-out test scenes, those as the test side; else a seeded split."""
    if cfg.split_file:
        from ..data.split_files import read_split_file

        return read_split_file(cfg.split_file, dataset, cfg.fold)
    held = held_out_test(dataset.root)
    if held is not None:  # synthetic data with held-out test scenes: those are the test side
        return held_out_split(dataset, held, cfg.val_fraction, cfg.seed, cfg.split)
    return split_three(dataset, cfg.val_fraction, cfg.test_fraction, cfg.seed, cfg.split)


@dataclass
class _Where:
    """Where a training runs: its device, its rank among `world` torchrun processes (rank 0
    writes the run folder, validates and saves), and whether it prints progress."""

    device: torch.device
    rank: int = 0
    world: int = 1
    progress: bool = True

    @property
    def main(self) -> bool:
        return self.rank == 0


@dataclass
class _Data:
    """The dataset and its three sides; eval_sets are extra (dataset, indices) scored each epoch."""

    dataset: GraspDataset
    train: list[int]
    val: list[int]
    test: list[int]
    eval_sets: dict


@dataclass
class _Session:
    """One training's live state, from setup to the last epoch; the steps below change it in turn."""

    cfg: TrainConfig
    rd: TrainRunDir
    where: _Where
    data: _Data
    model: torch.nn.Module
    net: torch.nn.Module  # the model, or its DistributedDataParallel wrapper
    optimizer: torch.optim.Optimizer
    scaler: object
    precision: str
    start_epoch: int
    best: dict
    history: list[dict]
    board: object
    tds: GraspTorchDataset
    vds: GraspTorchDataset
    metric: MetricConfig


def _resolve_data(cfg: TrainConfig, dataset, train_idx, val_idx, test_idx, eval_sets) -> _Data:
    if dataset is None:
        if not cfg.dataset:
            raise ConfigError("no dataset: pass --dataset PATH")
        dataset = open_dataset(cfg.dataset, cfg.format)
    if train_idx is None or val_idx is None:
        if train_idx is not None or val_idx is not None or test_idx is not None:
            raise ConfigError("pass training and validation indices together (or none: the config's split)")
        train_idx, val_idx, test_idx = config_split(cfg, dataset)
    return _Data(dataset, train_idx, val_idx, list(test_idx or []), eval_sets)


def _record(cfg: TrainConfig, rd: TrainRunDir, data: _Data, resume: bool) -> None:
    """Record the run's settings and split (refusing other settings in an existing folder)."""
    ds = data.dataset
    run_cfg = {"train": cfg.semantic(), "n_train": len(data.train), "n_val": len(data.val), "n_test": len(data.test),
               "dataset": ds.describe()}
    if not resume and rd.last.exists():
        raise ConfigError(f"{rd.path} already holds a run; pass --resume to continue it or use a new --out")
    # Options added since a run was made take their defaults (which keep the old behaviour).
    rd.guard(run_cfg, keys=("train",),
             normalise=lambda old: {**old, "train": {**TrainConfig().semantic(), **with_legacy(old.get("train", {}))}})
    rd.write_json(rd.SPLIT, {side: [ds.ids[i] for i in idx]
                             for side, idx in (("train", data.train), ("val", data.val), ("test", data.test))})


def _setup(cfg: TrainConfig, rd: TrainRunDir, where: _Where, data: _Data, resume: bool) -> _Session:
    """The model (seeded, or from cfg.init), optimiser and datasets; a killed run's last state."""
    device = where.device
    torch.manual_seed(cfg.seed)
    model = build_model(ModelSpec(cfg.model, cfg.modality, cfg.channel_size, cfg.dropout))
    if cfg.init:
        from ..models.checkpoint import load_checkpoint

        init_model = load_checkpoint(cfg.init)[0]
        if init_model.spec != model.spec:
            raise ConfigError(f"--init {cfg.init}: its model {init_model.spec} differs from {model.spec}")
        model.load_state_dict(init_model.state_dict())
    model = model.to(device)
    if device.type == "cpu":
        model = model.to(memory_format=torch.channels_last)  # 1.3-1.6x faster convolutions on CPU
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    precision = resolve_precision(cfg.precision, device)
    scaler = torch.amp.GradScaler("cuda") if precision == "fp16" and device.type == "cuda" else None
    if cfg.cache:
        data = _Data(CachedDataset(data.dataset), data.train, data.val, data.test,
                     {k: (CachedDataset(d), idx) for k, (d, idx) in data.eval_sets.items()})

    start_epoch, best = 1, {"epoch": 0, "acc": -1.0, "loss": float("inf")}
    if resume and (rd.last / "state.json").exists():
        model.load_state_dict(load_file(str(rd.last / WEIGHTS)))
        done_epoch, best = _load_state(rd.last, optimizer, scaler)
        start_epoch = done_epoch + 1
    history = rd.history(upto=start_epoch - 1)
    if where.main:  # drop lines of an epoch that was being written when the run was killed
        rd.rewrite_history(history)
    board = _board(rd, cfg) if where.main else None

    net = model
    if where.world > 1:
        net = torch.nn.parallel.DistributedDataParallel(model, device_ids=[device.index] if device.type == "cuda" else None)
    tds = GraspTorchDataset(data.dataset, data.train, cfg.modality, cfg.input_cfg, augment=True, seed=cfg.seed,
                            map_cfg=cfg.map_cfg, labels=cfg.train_labels)
    vds = GraspTorchDataset(data.dataset, data.val, cfg.modality, cfg.input_cfg, augment=False, map_cfg=cfg.map_cfg,
                            labels=cfg.train_labels)
    return _Session(cfg, rd, where, data, model, net, optimizer, scaler, precision, start_epoch, best, history, board,
                    tds, vds, MetricConfig(iou_method=cfg.val_iou))


def _epoch(s: _Session, epoch: int) -> dict:
    """One pass over this rank's share of the training images; the epoch's losses and throughput."""
    cfg, device, world = s.cfg, s.where.device, s.where.world
    s.tds.set_epoch(epoch)
    for group in s.optimizer.param_groups:
        group["lr"] = cfg.lr_at(epoch)
    s.net.train()
    batches = _batches(_epoch_order(len(s.tds), cfg.seed, epoch), cfg.batch_size, s.where.rank, world,
                       cfg.batches_per_epoch)
    loader = DataLoader(s.tds, batch_sampler=batches, num_workers=cfg.workers,
                        generator=torch.Generator().manual_seed(cfg.seed),
                        persistent_workers=False, pin_memory=device.type == "cuda")
    loss_name = spec_loss(s.model.spec)
    t0 = time.perf_counter()
    total, count, parts_sum = 0.0, 0, dict.fromkeys(("quality", "cos2", "sin2", "width"), 0.0)
    bar = tqdm(loader, desc=f"epoch {epoch}/{cfg.epochs}", disable=not s.where.progress, unit="batch", leave=False)
    for x, y, _ in bar:
        x, y = x.to(device, non_blocking=True), y.to(device, non_blocking=True)
        if device.type == "cpu":
            x = x.contiguous(memory_format=torch.channels_last)
        s.optimizer.zero_grad(set_to_none=True)
        with autocast(device, s.precision):
            pred = s.net(x)
        loss, parts = grasp_loss(pred.float(), y, loss_name, cfg.loss_mode)
        if s.scaler is not None:
            s.scaler.scale(loss).backward()
            s.scaler.step(s.optimizer)
            s.scaler.update()
        else:
            loss.backward()
            s.optimizer.step()
        n = x.shape[0]
        total += float(loss.detach()) * n
        count += n
        for k in parts_sum:
            parts_sum[k] += parts[k] * n
        bar.set_postfix(loss=f"{total / count:.4f}")
    train_time = time.perf_counter() - t0
    return {"epoch": epoch, "precision": s.precision, "train_loss": total / max(count, 1),
            "train_samples": count * world,
            "samples_per_s": count * world / train_time if train_time > 0 else 0.0, "train_time_s": train_time,
            **{f"loss_{k}": v / max(count, 1) for k, v in parts_sum.items()}}


def _validate(s: _Session, row: dict) -> bool:
    """Validation loss and accuracy (and each eval set's) into `row`; True when best/ improves."""
    cfg, device = s.cfg, s.where.device
    s.model.eval()
    with autocast(device, s.precision):
        row["val_loss"] = _val_loss(s.model, s.vds, cfg, device, s.model.spec)
    pred = Predictor(s.model, cfg.input_cfg, cfg.map_cfg, cfg.post_cfg, device=device, precision=s.precision)
    row["val_acc"] = (evaluate(pred, s.data.dataset, s.data.val, s.metric, cfg.batch_size).accuracy
                      if s.data.val else 0.0)
    for name, (ds, idx) in s.data.eval_sets.items():
        row[f"acc_{name}"] = evaluate(pred, ds, idx, s.metric, cfg.batch_size).accuracy
    if device.type == "cpu":
        s.model.to(memory_format=torch.channels_last)
    improved = row["val_acc"] > s.best["acc"]
    if improved:
        s.best = {"epoch": row["epoch"], "acc": row["val_acc"], "loss": row["val_loss"]}
    return improved


def _checkpoint(s: _Session, row: dict, improved: bool) -> None:
    """The epoch's checkpoints (epochs/, best/ through a staging folder, last/ with its state)."""
    cfg, rd, epoch = s.cfg, s.rd, row["epoch"]
    extra = {"epoch": epoch, "metrics": row, "train": cfg.semantic()}
    if cfg.keep_epochs:
        save_checkpoint(s.model, rd.epoch(epoch), cfg.input_cfg, cfg.map_cfg, extra, cfg.post_cfg)
    if improved:
        save_checkpoint(s.model, rd.staging_best, cfg.input_cfg, cfg.map_cfg, extra, cfg.post_cfg)
        if rd.best.exists():
            shutil.rmtree(rd.best)
        rd.staging_best.replace(rd.best)
    save_checkpoint(s.model, rd.last, cfg.input_cfg, cfg.map_cfg, extra, cfg.post_cfg)
    _save_state(rd.last, s.optimizer, epoch, s.best, s.scaler)


def _finish(s: _Session) -> float | None:
    """The test images, read once by the last epoch's model; done.json marks the run finished."""
    cfg, data = s.cfg, s.data
    test_acc = None
    if data.test:
        s.model.eval()
        pred = Predictor(s.model, cfg.input_cfg, cfg.map_cfg, cfg.post_cfg, device=s.where.device,
                         precision=s.precision)
        test_acc = evaluate(pred, data.dataset, data.test, s.metric, cfg.batch_size).accuracy
    # The machine's kind, so a later run pairing with this model can tell it is of its own kind.
    s.rd.write_json(s.rd.DONE, {"best_epoch": s.best["epoch"], "best_acc": s.best["acc"], "epochs": cfg.epochs,
                                "test_acc": test_acc, "test_labels": s.metric.labels, "machine": machine_kind()},
                    sort_keys=True)
    return test_acc


def _train(cfg: TrainConfig, out: Path, where: _Where, data: _Data, resume: bool,
           on_epoch_end: Callable[[int, dict], None] | None) -> TrainResult:
    rd = TrainRunDir(out)
    if where.main:
        _record(cfg, rd, data, resume)
    if resume and rd.done:
        d = rd.read_json(rd.DONE)
        return TrainResult(out, d["best_epoch"], d["best_acc"], rd.history(upto=cfg.epochs), d.get("test_acc"))
    s = _setup(cfg, rd, where, data, resume)
    for epoch in range(s.start_epoch, cfg.epochs + 1):
        row = _epoch(s, epoch)
        if where.main:
            t0 = time.perf_counter() - row["train_time_s"]
            improved = _validate(s, row)
            _checkpoint(s, row, improved)
            row["epoch_time_s"] = time.perf_counter() - t0  # training, validation and checkpoints
            rd.append_history(row)
            s.history.append(row)
            if s.board is not None:
                s.board.epoch(epoch, row, s.model, s.vds, where.device)
            if where.progress:
                accs = " ".join(f"{k}={v:.3f}" for k, v in row.items() if k.startswith("acc_") or k == "val_acc")
                tqdm.write(f"epoch {epoch}: loss {row['train_loss']:.4f} val_loss {row['val_loss']:.4f} {accs}")
            if on_epoch_end is not None:
                on_epoch_end(epoch, row)
        if where.world > 1:
            dist.barrier()
    if s.board is not None:
        s.board.close()
    test_acc = _finish(s) if where.main else None
    return TrainResult(out, s.best["epoch"], s.best["acc"], s.history, test_acc)


def _board(rd: TrainRunDir, cfg: TrainConfig):
    if not cfg.tensorboard:
        return None
    from .tensorboard import Board

    return Board(rd.tensorboard)


def spec_loss(spec: ModelSpec) -> str:
    from ..models.registry import MODELS

    return MODELS[spec.arch].cls.loss_name


@torch.no_grad()
def _val_loss(model, vds: GraspTorchDataset, cfg: TrainConfig, device, spec) -> float:
    if len(vds) == 0:
        return float("nan")
    total, n = 0.0, 0
    for b in range(0, len(vds), cfg.batch_size):
        items = [vds[k] for k in range(b, min(b + cfg.batch_size, len(vds)))]
        x = torch.stack([it[0] for it in items]).to(device)
        y = torch.stack([it[1] for it in items]).to(device)
        loss, _ = grasp_loss(model(x).float(), y, spec_loss(spec), cfg.loss_mode)
        total += float(loss) * len(items)
        n += len(items)
    return total / n


__all__ = ["TrainConfig", "TrainResult", "train"]
