"""Training: ``python -m model.train --config model/config/train_cpu.yaml``.

* Adam, step learning-rate schedule in epochs (the paper: lr 0.05 halved every 10 epochs).
* Progress bar with ETA; every step's loss terms appended to ``<out>/losses.csv``; validation
  figures after each epoch in ``<out>/validation.csv``.
* Resumable: ``<out>/last.pt`` holds model, optimizer, scheduler and position; a rerun with the
  same config continues from it. ``--max-steps`` / ``time_limit_minutes`` end a chunk cleanly.
* Distributed: under ``torchrun --nproc_per_node=K`` it runs DistributedDataParallel (gloo on the
  CPU, nccl on CUDA); at the end every rank reports a checksum of its weights, and rank 0 records
  them in ``summary.json`` so that replica drift would show.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import os
import time
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
import yaml
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader, DistributedSampler
from tqdm import tqdm

from model.checkpoint import load_training_state, save_training_state, save_weights
from model.data.views import view_paths
from model.dataset import AugmentConfig, ViewDataset
from model.losses import LossConfig, sscl_loss
from model.metrics import ValidationMetrics
from model.network import NetworkConfig, SSCLNet, parameter_count
from model.storage import atomic_save_json


@dataclass
class TrainConfig:
    train: list[str]
    val: list[str] = field(default_factory=list)
    out: str = "runs/default"
    num_points: int = 20000
    val_num_points: int = 20000
    val_views: int = 64
    batch_size: int = 64
    epochs: int = 80
    lr: float = 0.05
    lr_step_epochs: int = 10
    lr_gamma: float = 0.5
    weight_decay: float = 0.0
    workers: int = 2
    threads: int | None = None
    seed: int = 0
    max_steps: int | None = None
    time_limit_minutes: float | None = None
    checkpoint_every: int = 200
    network: dict = field(default_factory=dict)
    loss: dict = field(default_factory=dict)
    augment: dict = field(default_factory=dict)

    @classmethod
    def from_yaml(cls, path: str | Path, overrides: dict | None = None) -> "TrainConfig":
        values = yaml.safe_load(Path(path).read_text()) or {}
        values.update({k: v for k, v in (overrides or {}).items() if v is not None})
        unknown = set(values) - {f.name for f in fields(cls)}
        if unknown:
            raise ValueError(f"{path}: unknown training options {sorted(unknown)}")
        return cls(**values)

    def network_config(self) -> NetworkConfig:
        return NetworkConfig.from_dict(self.network)

    def loss_config(self) -> LossConfig:
        network = self.network_config()
        return LossConfig(segmentation=network.segmentation, collision=network.collision, **self.loss)


def _collect(directories: list[str]) -> list[Path]:
    paths = [path for directory in directories for path in view_paths(directory)]
    if directories and not paths:
        raise FileNotFoundError(f"no view files (scene_*_view_*.npz) under {directories}")
    return paths


def _distributed() -> tuple[int, int, torch.device]:
    """(rank, world size, device); initializes the process group under torchrun."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    device = torch.device(f"cuda:{local_rank}" if torch.cuda.is_available() else "cpu")
    if world > 1 and not dist.is_initialized():
        dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
    if device.type == "cuda":
        torch.cuda.set_device(device)
    return (dist.get_rank() if world > 1 else 0), world, device


def weights_checksum(network: torch.nn.Module) -> str:
    """SHA-256 of every learned parameter's bytes. Batch-norm running statistics are rank-local
    buffers (DDP re-broadcasts rank 0's before each forward), so they are left out."""
    digest = hashlib.sha256()
    for parameter in network.parameters():
        digest.update(parameter.detach().cpu().numpy().tobytes())
    return digest.hexdigest()


@torch.no_grad()
def validate(network: torch.nn.Module, loader: DataLoader, device: torch.device) -> dict[str, float]:
    network.eval()
    metrics = ValidationMetrics()
    for batch in loader:
        batch = {k: v.to(device) for k, v in batch.items()}
        metrics.add(network(batch["xyz"], batch["features"]), batch)
    network.train()
    return metrics.summary()


def _append_csv(path: Path, row: dict) -> None:
    new = not path.exists()
    with open(path, "a", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(row))
        if new:
            writer.writeheader()
        writer.writerow(row)


def train(config: TrainConfig) -> dict:
    rank, world, device = _distributed()
    if config.threads:
        torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)

    train_set = ViewDataset(_collect(config.train), config.num_points, AugmentConfig(**config.augment), config.seed)
    sampler = DistributedSampler(train_set, world, rank, shuffle=True, seed=config.seed) if world > 1 else None
    generator = torch.Generator().manual_seed(config.seed)
    loader = DataLoader(
        train_set, batch_size=config.batch_size, shuffle=sampler is None, sampler=sampler, drop_last=len(train_set) >= config.batch_size * world,
        num_workers=config.workers, generator=generator, persistent_workers=False,
    )
    val_loader = None
    if config.val and rank == 0:
        val_paths = _collect(config.val)[: config.val_views]
        val_loader = DataLoader(ViewDataset(val_paths, config.val_num_points), batch_size=1, num_workers=config.workers)

    network = SSCLNet(config.network_config()).to(device)
    optimizer = torch.optim.Adam(network.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    scheduler = torch.optim.lr_scheduler.StepLR(optimizer, step_size=config.lr_step_epochs, gamma=config.lr_gamma)
    start_epoch, step, elapsed_before = 0, 0, 0.0
    resume = out / "last.pt"
    if resume.exists():
        state = load_training_state(resume)
        network.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        scheduler.load_state_dict(state["scheduler"])
        start_epoch, step, elapsed_before = int(state["epoch"]), int(state["step"]), float(state["elapsed"])
        if rank == 0:
            print(f"resuming from {resume}: epoch {start_epoch}, step {step}")
    model = DistributedDataParallel(network) if world > 1 else network
    loss_config = config.loss_config()
    steps_per_epoch = len(loader)
    total_steps = config.epochs * steps_per_epoch
    if config.max_steps is not None:
        total_steps = min(total_steps, step + config.max_steps)
    deadline = time.monotonic() + 60 * config.time_limit_minutes if config.time_limit_minutes else math.inf
    started = time.monotonic()

    def save(epoch: int) -> None:
        if rank == 0:
            save_training_state(resume, {
                "model": network.state_dict(), "optimizer": optimizer.state_dict(), "scheduler": scheduler.state_dict(),
                "epoch": epoch, "step": step, "elapsed": elapsed_before + time.monotonic() - started,
            })

    if rank == 0:
        print(f"{parameter_count(network):,} parameters, {len(train_set)} training views, {steps_per_epoch} steps/epoch, "
              f"world size {world}, device {device}")
    progress = tqdm(total=total_steps, initial=step, unit="step", disable=rank != 0, dynamic_ncols=True)
    epoch = start_epoch
    stopped = False
    # Resuming mid-epoch restarts that epoch's data order: the skipped part is re-drawn, not lost.
    while epoch < config.epochs and step < total_steps and not stopped:
        train_set.set_epoch(epoch)
        if sampler is not None:
            sampler.set_epoch(epoch)
        model.train()
        for batch in loader:
            step_started = time.perf_counter()
            batch = {k: v.to(device, non_blocking=True) for k, v in batch.items()}
            terms = sscl_loss(model(batch["xyz"], batch["features"]), batch, loss_config)
            optimizer.zero_grad(set_to_none=True)
            terms["total"].backward()
            optimizer.step()
            step += 1
            progress.update(1)
            progress.set_postfix(loss=f"{terms['total'].item():.3f}", epoch=epoch)
            if rank == 0:
                _append_csv(out / "losses.csv", {
                    "step": step, "epoch": epoch, "lr": optimizer.param_groups[0]["lr"],
                    "seconds": round(time.perf_counter() - step_started, 4),
                    **{name: round(value.item(), 6) for name, value in terms.items()},
                })
            if step % config.checkpoint_every == 0:
                save(epoch)
            if step >= total_steps or time.monotonic() > deadline:
                stopped = True
                break
        if not stopped:
            epoch += 1
            scheduler.step()
            if val_loader is not None:
                figures = validate(network, val_loader, device)
                _append_csv(out / "validation.csv", {"epoch": epoch, "step": step, **{k: round(v, 5) for k, v in figures.items()}})
                progress.write(f"epoch {epoch}: " + ", ".join(f"{k} {v:.3f}" for k, v in figures.items()))
        save(epoch)
    progress.close()

    checksums = [weights_checksum(network)] * world
    if world > 1:
        dist.all_gather_object(checksums, weights_checksum(network))
    summary = {
        "steps": step, "epochs_completed": epoch, "world_size": world,
        "wall_seconds": elapsed_before + time.monotonic() - started,
        "parameters": parameter_count(network),
        "replica_checksums": checksums,
    }
    if rank == 0:
        save_weights(out / "weights.safetensors", network, {"train_config": json.loads(json.dumps(config.__dict__)), **summary})
        atomic_save_json(out / "summary.json", summary)
    if world > 1:
        dist.barrier()
        dist.destroy_process_group()
    return summary


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m model.train", description="Train the SSCL network.")
    parser.add_argument("--config", required=True, type=Path)
    parser.add_argument("--out", help="override the config's output folder")
    parser.add_argument("--max-steps", type=int, help="stop after this many more steps (resumable)")
    parser.add_argument("--time-limit-minutes", type=float)
    args = parser.parse_args(argv)
    config = TrainConfig.from_yaml(
        args.config, {"out": args.out, "max_steps": args.max_steps, "time_limit_minutes": args.time_limit_minutes}
    )
    np.random.seed(config.seed)
    train(config)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
