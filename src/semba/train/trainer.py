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
from ..data.splits import split_three
from ..data.torch_dataset import GraspTorchDataset
from ..device import autocast, pick_device, resolve_precision
from ..inference import Predictor, evaluate
from ..models import ModelSpec, build_model, grasp_loss
from ..models.checkpoint import save_checkpoint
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
    (path / "state.json").write_text(json.dumps(meta, indent=2))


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
    main = rank == 0
    try:
        return _train(cfg, out, device, rank, world, main, dataset, train_indices, val_indices, test_indices,
                      eval_sets or {}, resume, progress and main, on_epoch_end)
    finally:
        if started_dist:
            dist.destroy_process_group()


def config_split(cfg: TrainConfig, dataset) -> tuple[list[int], list[int], list[int]]:
    """The split a training config asks for: its split file's fold, else a seeded split."""
    if cfg.split_file:
        from ..data.split_files import read_split_file

        return read_split_file(cfg.split_file, dataset, cfg.fold)
    return split_three(dataset, cfg.val_fraction, cfg.test_fraction, cfg.seed, cfg.split)


def _train(cfg, out, device, rank, world, main, dataset, train_idx, val_idx, test_idx, eval_sets, resume, progress,
           on_epoch_end) -> TrainResult:
    if dataset is None:
        if not cfg.dataset:
            raise ConfigError("no dataset: pass --dataset PATH")
        dataset = open_dataset(cfg.dataset, cfg.format)
    if train_idx is None or val_idx is None:
        if train_idx is not None or val_idx is not None or test_idx is not None:
            raise ConfigError("pass training and validation indices together (or none: the config's split)")
        train_idx, val_idx, test_idx = config_split(cfg, dataset)
    test_idx = list(test_idx or [])
    run_cfg = {"train": cfg.semantic(), "n_train": len(train_idx), "n_val": len(val_idx), "n_test": len(test_idx),
               "dataset": dataset.describe()}
    rd = TrainRunDir(out)
    if main:
        if not resume and rd.last.exists():
            raise ConfigError(f"{out} already holds a run; pass --resume to continue it or use a new --out")
        # Options added since a run was made take their defaults (which keep the old behaviour).
        rd.guard(run_cfg, keys=("train",),
                 normalise=lambda old: {**old, "train": {**TrainConfig().semantic(), **with_legacy(old.get("train", {}))}})
        rd.write_json("split.json", {"train": [dataset.ids[i] for i in train_idx],
                                     "val": [dataset.ids[i] for i in val_idx],
                                     "test": [dataset.ids[i] for i in test_idx]})
    if resume and rd.done:
        d = rd.read_json("done.json")
        return TrainResult(out, d["best_epoch"], d["best_acc"], rd.history(upto=cfg.epochs), d.get("test_acc"))

    torch.manual_seed(cfg.seed)
    model = build_model(ModelSpec(cfg.model, cfg.modality, cfg.channel_size, cfg.dropout))
    spec = model.spec
    if cfg.init:
        from ..models.checkpoint import load_checkpoint

        init_model = load_checkpoint(cfg.init)[0]
        if init_model.spec != spec:
            raise ConfigError(f"--init {cfg.init}: its model {init_model.spec} differs from {spec}")
        model.load_state_dict(init_model.state_dict())
    model = model.to(device)
    if device.type == "cpu":
        model = model.to(memory_format=torch.channels_last)  # 1.3-1.6x faster convolutions on CPU
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    precision = resolve_precision(cfg.precision, device)
    scaler = torch.amp.GradScaler("cuda") if precision == "fp16" and device.type == "cuda" else None
    if cfg.cache:
        dataset = CachedDataset(dataset)
        eval_sets = {k: (CachedDataset(d), idx) for k, (d, idx) in eval_sets.items()}

    start_epoch, best = 1, {"epoch": 0, "acc": -1.0, "loss": float("inf")}
    last = out / "last"
    if resume and (last / "state.json").exists():
        model.load_state_dict(load_file(str(last / "model.safetensors")))
        done_epoch, best = _load_state(last, optimizer, scaler)
        start_epoch = done_epoch + 1
    history = rd.history(upto=start_epoch - 1)
    if main:  # drop lines of an epoch that was being written when the run was killed
        rd.rewrite_history(history)
    board = _board(rd, cfg) if main else None

    net = model
    if world > 1:
        net = torch.nn.parallel.DistributedDataParallel(model, device_ids=[device.index] if device.type == "cuda" else None)

    tds = GraspTorchDataset(dataset, train_idx, cfg.modality, cfg.input_cfg, augment=True, seed=cfg.seed,
                            map_cfg=cfg.map_cfg, labels=cfg.train_labels)
    vds = GraspTorchDataset(dataset, val_idx, cfg.modality, cfg.input_cfg, augment=False, map_cfg=cfg.map_cfg,
                            labels=cfg.train_labels)
    metric = MetricConfig(iou_method=cfg.val_iou)
    for epoch in range(start_epoch, cfg.epochs + 1):
        tds.set_epoch(epoch)
        for group in optimizer.param_groups:
            group["lr"] = cfg.lr_at(epoch)
        net.train()
        batches = _batches(_epoch_order(len(tds), cfg.seed, epoch), cfg.batch_size, rank, world, cfg.batches_per_epoch)
        loader = DataLoader(tds, batch_sampler=batches, num_workers=cfg.workers,
                            generator=torch.Generator().manual_seed(cfg.seed),
                            persistent_workers=False, pin_memory=device.type == "cuda")
        t0 = time.perf_counter()
        total, count, parts_sum = 0.0, 0, dict.fromkeys(("quality", "cos2", "sin2", "width"), 0.0)
        bar = tqdm(loader, desc=f"epoch {epoch}/{cfg.epochs}", disable=not progress, unit="batch", leave=False)
        for x, y, _ in bar:
            x, y = x.to(device, non_blocking=True), y.to(device, non_blocking=True)
            if device.type == "cpu":
                x = x.contiguous(memory_format=torch.channels_last)
            optimizer.zero_grad(set_to_none=True)
            with autocast(device, precision):
                pred = net(x)
            loss, parts = grasp_loss(pred.float(), y, spec_loss(spec), cfg.loss_mode)
            if scaler is not None:
                scaler.scale(loss).backward()
                scaler.step(optimizer)
                scaler.update()
            else:
                loss.backward()
                optimizer.step()
            n = x.shape[0]
            total += float(loss.detach()) * n
            count += n
            for k in parts_sum:
                parts_sum[k] += parts[k] * n
            bar.set_postfix(loss=f"{total / count:.4f}")
        train_time = time.perf_counter() - t0
        row = {"epoch": epoch, "precision": precision, "train_loss": total / max(count, 1),
               "train_samples": count * world,
               "samples_per_s": count * world / train_time if train_time > 0 else 0.0, "train_time_s": train_time,
               **{f"loss_{k}": v / max(count, 1) for k, v in parts_sum.items()}}
        if main:
            model.eval()
            with autocast(device, precision):
                row["val_loss"] = _val_loss(model, vds, cfg, device, spec)
            pred = Predictor(model, cfg.input_cfg, cfg.map_cfg, cfg.post_cfg, device=device, precision=precision)
            row["val_acc"] = evaluate(pred, dataset, val_idx, metric, cfg.batch_size).accuracy if val_idx else 0.0
            for name, (ds, idx) in eval_sets.items():
                row[f"acc_{name}"] = evaluate(pred, ds, idx, metric, cfg.batch_size).accuracy
            if device.type == "cpu":
                model.to(memory_format=torch.channels_last)
            improved = row["val_acc"] > best["acc"]
            if improved:
                best = {"epoch": epoch, "acc": row["val_acc"], "loss": row["val_loss"]}
            extra = {"epoch": epoch, "metrics": row, "train": cfg.semantic()}
            if cfg.keep_epochs:
                save_checkpoint(model, rd.epoch(epoch), cfg.input_cfg, cfg.map_cfg, extra,
                                cfg.post_cfg)
            if improved:
                save_checkpoint(model, out / "best.tmp", cfg.input_cfg, cfg.map_cfg, extra, cfg.post_cfg)
                if (out / "best").exists():
                    shutil.rmtree(out / "best")
                (out / "best.tmp").replace(out / "best")
            save_checkpoint(model, last, cfg.input_cfg, cfg.map_cfg, extra, cfg.post_cfg)
            _save_state(last, optimizer, epoch, best, scaler)
            row["epoch_time_s"] = time.perf_counter() - t0  # training, validation and checkpoints
            rd.append_history(row)
            history.append(row)
            if board is not None:
                board.epoch(epoch, row, model, vds, device)
            if progress:
                accs = " ".join(f"{k}={v:.3f}" for k, v in row.items() if k.startswith("acc_") or k == "val_acc")
                tqdm.write(f"epoch {epoch}: loss {row['train_loss']:.4f} val_loss {row['val_loss']:.4f} {accs}")
            if on_epoch_end is not None:
                on_epoch_end(epoch, row)
        if world > 1:
            dist.barrier()
    if board is not None:
        board.close()
    test_acc = None
    if main:
        if test_idx:  # read once, from the last epoch's model
            model.eval()
            pred = Predictor(model, cfg.input_cfg, cfg.map_cfg, cfg.post_cfg, device=device, precision=precision)
            test_acc = evaluate(pred, dataset, test_idx, metric, cfg.batch_size).accuracy
        rd.write_json("done.json", {"best_epoch": best["epoch"], "best_acc": best["acc"], "epochs": cfg.epochs,
                                    "test_acc": test_acc, "test_labels": metric.labels}, sort_keys=True)
    return TrainResult(out, best["epoch"], best["acc"], history, test_acc)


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
