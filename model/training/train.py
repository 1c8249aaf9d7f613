"""Training: ``python -m model.training.train --config model/config/train_cpu.yaml``.

* Adam with a step-based schedule (``model.training.schedule``: warm-up, flat, cosine) over ``steps``
  planned steps; ``--budget-minutes`` plans them from the step time measured in the first steps.
* The decoders' last level and the losses run at ``decode_points`` points per view (None: all).
* Progress bar with ETA; every step's loss terms appended to ``<out>/losses.csv``; validation
  figures every ``val_every`` steps in ``<out>/validation.csv``.
* Resumable: ``<out>/last.pt`` holds model, optimizer, the planned steps and position; a rerun with
  the same config continues the same schedule. ``--max-steps`` / ``time_limit_minutes`` end a
  chunk cleanly.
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
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
import yaml
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader, DistributedSampler
from tqdm import tqdm

from model.data.views import view_paths
from model.geometry.gripper import DEFAULT_GRIPPER, load_gripper
from model.net.checkpoint import load_network, load_training_state, save_training_state, save_weights
from model.net.network import NetworkConfig, SSCLNet, parameter_count
from model.storage import atomic_save_json
from model.training.dataset import AugmentConfig, ViewDataset
from model.training.losses import LossConfig, head_losses, sscl_loss, teacher_approaches
from model.training.metrics import ValidationMetrics
from model.training.schedule import StepSchedule, steps_for_budget


@dataclass
class TrainConfig:
    train: list[str]
    val: list[str] = field(default_factory=list)
    out: str = "runs/default"
    num_points: int = 20000
    val_num_points: int = 20000
    val_views: int = 64
    val_every: int = 500
    batch_size: int = 64
    steps: int | None = 10000  # planned optimizer steps; None: plan them from budget_minutes
    budget_minutes: float | None = None
    lr: float = 0.001
    warmup_steps: int = 100
    decay_start: float = 0.7
    min_lr: float = 1e-5
    decode_points: int | None = None
    init_weights: str | None = None  # start from these weights (shared tensors) instead of from scratch
    gripper: str = DEFAULT_GRIPPER  # the gripper the views were labelled for; recorded in the weights
    weight_decay: float = 0.0
    workers: int = 2
    threads: int | None = None
    seed: int = 0
    max_steps: int | None = None
    time_limit_minutes: float | None = None
    checkpoint_every: int = 200
    grad_norm_every: int = 100  # log each head's gradient norm at the last shared layer (0: never)
    network: dict = field(default_factory=dict)
    loss: dict = field(default_factory=dict)
    augment: dict = field(default_factory=dict)
    # the share of training views given grid normals (the rest a k-d tree's, as point clouds get);
    # None: all of them with network.grid_normals, else none. Validation gets what the planner gives RGB-D.
    grid_normals_share: float | None = None

    @classmethod
    def from_yaml(cls, path: str | Path, overrides: dict | None = None) -> TrainConfig:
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
        loss = LossConfig(segmentation=network.segmentation, collision=network.collision, **self.loss)
        if loss.closing_teacher and not network.approach_bins:
            raise ValueError("loss.closing_teacher needs network.approach_bins: v_C is taught about a chosen approach bin")
        return loss


def _collect(sources: list[str]) -> list[Path]:
    """View files of folders (every scene_*_view_*.npz in each) and of single files, in order; a
    file listed twice is two samples (the overfit check's batch of subsamples of one view)."""
    paths = [path for source in sources for path in ([Path(source)] if Path(source).is_file() else view_paths(source))]
    if sources and not paths:
        raise FileNotFoundError(f"no view files (scene_*_view_*.npz) under {sources}")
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


def with_new_inputs(initial: dict[str, torch.Tensor], own: dict[str, torch.Tensor], added: int) -> dict[str, torch.Tensor]:
    """``initial`` (a network without the newest ``added`` input features) for ``own`` (one with
    them): the layers that read the input features (the first set abstraction, each decoder's last
    propagation), where new features are the last columns, get zero columns for them, so the
    network starts as the one it came from and learns to use them from there."""
    widened = dict(initial)
    for name, tensor in initial.items():
        target = own.get(name)
        if added and target is not None and tensor.dim() == 2 and target.shape == (tensor.shape[0], tensor.shape[1] + added):
            widened[name] = torch.cat([tensor, tensor.new_zeros(tensor.shape[0], added)], dim=1)
    return widened


def added_inputs(network: NetworkConfig, initial: NetworkConfig) -> int:
    """Input features ``network`` reads that ``initial`` did not: normals (3), then the height (1).
    Only features appended at the end can be added; a network that drops one is another network."""
    if (initial.normals and not network.normals) or (initial.height and not network.height):
        raise ValueError("init_weights: the run's network reads fewer input features than the weights it starts from")
    if initial.height and not initial.normals and network.normals:
        raise ValueError("init_weights: normals cannot be added after a height feature (the columns would not line up)")
    return 3 * (network.normals and not initial.normals) + (network.height and not initial.height)


@torch.no_grad()
def initialize_from(network: torch.nn.Module, initial: dict[str, torch.Tensor], source: str, added: int = 0) -> list[str]:
    """Copy the tensors of ``initial`` into ``network`` by name; returns the names left as they
    were (e.g. a new head). A shared name with another shape is a different network: an error,
    except the input layers that gain ``added`` feature columns (``with_new_inputs``)."""
    own = network.state_dict()
    initial = with_new_inputs(initial, own, added)
    mismatched = [name for name, tensor in initial.items() if name in own and own[name].shape != tensor.shape]
    if mismatched:
        raise ValueError(f"init_weights {source}: {len(mismatched)} tensors differ in shape from this run's network, e.g. {mismatched[0]}")
    network.load_state_dict({name: tensor for name, tensor in initial.items() if name in own}, strict=False)
    return [name for name in own if name not in initial]


def validate(network: torch.nn.Module, loader: DataLoader, device: torch.device, baseline_width: float = 0.05) -> dict[str, float]:
    """Validation figures; ``baseline_width`` is the trivial width predictor's (the training mean)."""
    network.eval()
    metrics = ValidationMetrics(baseline_width=baseline_width)
    for batch in loader:
        batch = {k: v.to(device) for k, v in batch.items()}
        metrics.add(network(batch["xyz"], batch["features"]), batch)
    network.train()
    return metrics.summary()


def head_gradient_norms(network: SSCLNet, terms: dict[str, torch.Tensor], config: LossConfig) -> dict[str, float]:
    """L2 norm of each head's loss gradient with respect to the last shared layer (the encoder's
    last level): which decoder drives the shared features, and whether one drowns the others."""
    shared = [parameter for parameter in network.encoder[-1].parameters() if parameter.requires_grad]
    norms = {}
    for name, loss in head_losses(terms, config).items():
        gradients = torch.autograd.grad(loss, shared, retain_graph=True, allow_unused=True)
        norms[name] = round(float(torch.sqrt(sum((g.detach() ** 2).sum() for g in gradients if g is not None))), 6)
    return norms


def at_rows(values: torch.Tensor, rows: torch.Tensor) -> torch.Tensor:
    """Per-point values (B, N, ...) at point indices ``rows`` (B, R) -> (B, R, ...)."""
    index = rows.view(*rows.shape, *([1] * (values.dim() - 2))).expand(-1, -1, *values.shape[2:])
    return values.gather(1, index)


def _append_csv(path: Path, row: dict) -> None:
    new = not path.exists()
    with open(path, "a", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(row))
        if new:
            writer.writeheader()
        writer.writerow(row)


TIMING_STEPS = 12  # steps timed to plan a --budget-minutes run (the first 2 are warm-up, not counted)


def make_loaders(
    config: TrainConfig, rank: int, world: int
) -> tuple[ViewDataset, DistributedSampler | None, DataLoader, DataLoader | None]:
    """The training set, its (distributed) sampler and loader, and the validation loader on rank 0."""
    network = config.network_config()
    normals, height, served = network.normals, network.height, float(network.grid_normals)
    share = served if config.grid_normals_share is None else config.grid_normals_share
    train_set = ViewDataset(
        _collect(config.train),
        config.num_points,
        AugmentConfig(**config.augment),
        config.seed,
        config.decode_points,
        normals,
        height,
        share,
    )
    sampler = DistributedSampler(train_set, world, rank, shuffle=True, seed=config.seed) if world > 1 else None
    loader = DataLoader(
        train_set,
        batch_size=config.batch_size,
        shuffle=sampler is None,
        sampler=sampler,
        drop_last=len(train_set) >= config.batch_size * world,
        num_workers=config.workers,
        generator=torch.Generator().manual_seed(config.seed),
        persistent_workers=False,
    )
    val_loader = None
    if config.val and rank == 0:
        val_set = ViewDataset(
            _collect(config.val)[: config.val_views], config.val_num_points, normals=normals, height=height, grid_normals=served
        )
        val_loader = DataLoader(val_set, batch_size=1, num_workers=config.workers)
    return train_set, sampler, loader, val_loader


@dataclass
class Progress:
    """What a resumed run continues from (saved in ``last.pt`` with the weights and Adam's state)."""

    planned_steps: int | None
    epoch: int = 0
    step: int = 0
    elapsed: float = 0.0  # seconds of training before this process
    width_sum: float = 0.0  # graspable label widths seen, for the card's trivial width predictor
    width_count: int = 0


def restore(config: TrainConfig, network: SSCLNet, optimizer: torch.optim.Optimizer, resume: Path, rank: int) -> Progress:
    """Continue from ``resume`` when it exists; else start, from ``init_weights`` if given."""
    progress = Progress(config.steps)
    if not resume.exists():
        if config.init_weights:
            initial = load_network(config.init_weights)
            added = added_inputs(network.config, initial.config)
            fresh = initialize_from(network, initial.state_dict(), config.init_weights, added)
            if added and rank == 0:
                print(f"init_weights: {config.init_weights} reads {added} input features fewer; they start with zero weights")
            if fresh and rank == 0:
                heads = ", ".join(sorted({name.split(".")[0] for name in fresh}))
                print(f"init_weights: {len(fresh)} tensors not in {config.init_weights} start fresh ({heads})")
        return progress
    state = load_training_state(resume)
    network.load_state_dict(state["model"])
    optimizer.load_state_dict(state["optimizer"])
    progress = Progress(
        int(state["planned_steps"]) or config.steps,
        int(state["epoch"]),
        int(state["step"]),
        float(state["elapsed"]),
        float(state.get("width_sum", 0.0)),
        int(state.get("width_count", 0)),
    )
    if rank == 0:
        print(f"resuming from {resume}: step {progress.step} of {progress.planned_steps or 'a budget-planned number'}")
    return progress


def save_progress(path: Path, network: SSCLNet, optimizer: torch.optim.Optimizer, progress: Progress, elapsed: float) -> None:
    state = {**asdict(progress), "planned_steps": progress.planned_steps or 0, "elapsed": progress.elapsed + elapsed}
    save_training_state(path, {"model": network.state_dict(), "optimizer": optimizer.state_dict(), **state})


def optimize(
    model: torch.nn.Module,
    optimizer: torch.optim.Optimizer,
    batch: dict[str, torch.Tensor],
    rate: float,
    loss_config: LossConfig,
    before_backward=None,
):
    """One step on a batch: labels gathered at the decoded rows, the loss, backward, Adam.
    ``before_backward(terms)`` may look at the graph first (the per-head gradient norms)."""
    rows = batch.pop("rows", None)
    if rows is not None:  # labels at the decoded points only
        batch = {k: v if k in ("xyz", "features", "row_weights") else at_rows(v, rows) for k, v in batch.items()}
    for group in optimizer.param_groups:
        group["lr"] = rate
    network = getattr(model, "module", model)  # under DistributedDataParallel
    closing_about = teacher_approaches(batch, network.approach_directions) if loss_config.closing_teacher else None
    terms = sscl_loss(model(batch["xyz"], batch["features"], rows, closing_about=closing_about), batch, loss_config)
    if before_backward is not None:
        before_backward(terms)
    optimizer.zero_grad(set_to_none=True)
    terms["total"].backward()
    optimizer.step()
    return terms, batch


def summarize(config: TrainConfig, network: SSCLNet, progress: Progress, world: int, elapsed: float) -> dict:
    """The run's summary (replica checksums gathered across ranks); rank 0 writes it with the weights."""
    checksums = [weights_checksum(network)] * world
    if world > 1:
        dist.all_gather_object(checksums, weights_checksum(network))
    return {
        "steps": progress.step,
        "planned_steps": progress.planned_steps,
        "epochs_completed": progress.epoch,
        "world_size": world,
        "train_width_mean_m": progress.width_sum / progress.width_count if progress.width_count else None,
        "wall_seconds": progress.elapsed + elapsed,
        "parameters": parameter_count(network),
        "replica_checksums": checksums,
    }


def train(config: TrainConfig) -> dict:
    if config.steps is None and config.budget_minutes is None:
        raise ValueError("set either steps or budget_minutes")
    rank, world, device = _distributed()
    if config.threads:
        torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    train_set, sampler, loader, val_loader = make_loaders(config, rank, world)
    network = SSCLNet(config.network_config()).to(device)
    optimizer = torch.optim.Adam(network.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    resume = out / "last.pt"
    progress = restore(config, network, optimizer, resume, rank)
    model = DistributedDataParallel(network) if world > 1 else network
    loss_config = config.loss_config()
    stop_at = progress.step + config.max_steps if config.max_steps is not None else math.inf
    deadline = time.monotonic() + 60 * config.time_limit_minutes if config.time_limit_minutes else math.inf
    started = time.monotonic()
    step_seconds: list[float] = []

    def schedule() -> StepSchedule:
        # Until a budget run has timed its first steps, only the warm-up part of the curve is used.
        return StepSchedule(config.lr, progress.planned_steps or 10**9, config.warmup_steps, config.decay_start, config.min_lr)

    def save() -> None:
        if rank == 0:
            save_progress(resume, network, optimizer, progress, time.monotonic() - started)

    def log_head_norms(terms: dict[str, torch.Tensor]) -> None:
        _append_csv(out / "grad_norms.csv", {"step": progress.step, **head_gradient_norms(network, terms, loss_config)})

    def finished() -> bool:
        planned = progress.planned_steps
        return (planned is not None and progress.step >= planned) or progress.step >= stop_at or time.monotonic() > deadline

    if rank == 0:
        print(
            f"{parameter_count(network):,} parameters, {len(train_set)} training views, {len(loader)} steps/epoch, world size {world}, "
            f"device {device}, planned steps {progress.planned_steps or f'from a {config.budget_minutes} min budget'}"
        )
    bar = tqdm(total=progress.planned_steps, initial=progress.step, unit="step", disable=rank != 0, dynamic_ncols=True)
    # Resuming mid-epoch restarts that epoch's data order: the skipped part is re-drawn, not lost.
    while not finished():
        train_set.set_epoch(progress.epoch)
        if sampler is not None:
            sampler.set_epoch(progress.epoch)
        model.train()
        for batch in loader:
            step_started = time.perf_counter()
            rate = schedule().rate(progress.step)
            batch = {k: v.to(device, non_blocking=True) for k, v in batch.items()}
            measure = world == 1 and config.grad_norm_every and progress.step % config.grad_norm_every == 0
            terms, batch = optimize(model, optimizer, batch, rate, loss_config, log_head_norms if measure else None)
            graspable = batch["graspable"].bool()
            progress.width_sum += float(batch["width"][graspable].sum())
            progress.width_count += int(graspable.sum())
            progress.step += 1
            step_seconds.append(time.perf_counter() - step_started)
            if progress.planned_steps is None and len(step_seconds) == TIMING_STEPS:
                progress.planned_steps = steps_for_budget(config.budget_minutes, float(np.median(step_seconds[2:])))
                bar.total = progress.planned_steps
                bar.refresh()
            bar.update(1)
            bar.set_postfix(loss=f"{terms['total'].item():.3f}", epoch=progress.epoch)
            if rank == 0:
                row = {"step": progress.step, "epoch": progress.epoch, "lr": rate, "seconds": round(step_seconds[-1], 4)}
                _append_csv(out / "losses.csv", {**row, **{name: round(value.item(), 6) for name, value in terms.items()}})
            if progress.step % config.checkpoint_every == 0:
                save()
            last = progress.planned_steps is not None and progress.step == progress.planned_steps
            if val_loader is not None and (progress.step % config.val_every == 0 or last):
                figures = validate(network, val_loader, device, progress.width_sum / max(progress.width_count, 1))
                _append_csv(out / "validation.csv", {"step": progress.step, **{k: round(v, 5) for k, v in figures.items()}})
                bar.write(f"step {progress.step}: " + ", ".join(f"{k} {v:.3f}" for k, v in figures.items()))
            if finished():
                break
        else:
            progress.epoch += 1
    save()
    bar.close()

    summary = summarize(config, network, progress, world, time.monotonic() - started)
    if rank == 0:
        metadata = {"train_config": json.loads(json.dumps(config.__dict__)), "gripper": load_gripper(config.gripper).as_dict()}
        save_weights(out / "weights.safetensors", network, {**metadata, **summary})
        atomic_save_json(out / "summary.json", summary)
    if world > 1:
        dist.barrier()
        dist.destroy_process_group()
    return summary


def apply_override(config: TrainConfig, item: str) -> None:
    """Apply one ``KEY=YAML`` override; KEY may be ``section.name`` for network / loss / augment."""
    key, separator, text = item.partition("=")
    if not separator:
        raise ValueError(f"--set {item!r}: expected KEY=VALUE")
    value = yaml.safe_load(text)
    section, _, name = key.rpartition(".")
    if section:
        if section not in ("network", "loss", "augment"):
            raise ValueError(f"--set {item!r}: unknown section {section!r}")
        getattr(config, section)[name] = value
    elif key in {f.name for f in fields(config)}:
        setattr(config, key, value)
    else:
        raise ValueError(f"--set {item!r}: unknown training option {key!r}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m model.training.train", description="Train the SSCL network.")
    parser.add_argument("--config", required=True, type=Path)
    parser.add_argument("--out", help="override the config's output folder")
    parser.add_argument("--max-steps", type=int, help="stop after this many more steps (resumable)")
    parser.add_argument("--time-limit-minutes", type=float, help="end this chunk after so many minutes (resumable)")
    parser.add_argument("--budget-minutes", type=float, help="plan the schedule's steps to fill this much training time")
    parser.add_argument("--gripper", help="the gripper the views were labelled for: a name or a YAML file (default: the config's)")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=YAML",
        help="override a config entry, e.g. --set loss.labels=single --set lr=0.002",
    )
    args = parser.parse_args(argv)
    overrides = {
        "out": args.out,
        "max_steps": args.max_steps,
        "time_limit_minutes": args.time_limit_minutes,
        "budget_minutes": args.budget_minutes,
        "gripper": args.gripper,
    }
    config = TrainConfig.from_yaml(args.config, overrides)
    if args.budget_minutes is not None:  # the budget replaces the config's planned steps
        config.steps = None
    for item in args.set:
        apply_override(config, item)
    try:
        load_gripper(config.gripper)
    except (ValueError, TypeError) as error:
        parser.error(f"--gripper: {error}")
    np.random.seed(config.seed)
    train(config)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
