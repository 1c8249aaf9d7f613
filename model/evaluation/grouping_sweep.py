"""The instance grouping's knobs on validation views: the model card's ARI at each mean-shift
bandwidth and spatial weight (``model.pipeline.clustering.instance_space``), one forward per view.

    python -m model.evaluation.grouping_sweep --val data/val_varied_tune --views 32 \\
        [--weights PATH] [--bandwidths 1.0,1.2,...] [--spatial-weights 0,10,...] [--out FILE.csv]

The card's protocol (``model.training.metrics.instance_rand_index``): the view's labelled object
points at 20,000 points a view, grouped by mean shift, scored by the adjusted Rand index, the mean
over views with at least two object points. Choose the knobs on views that the card does not report.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader

from model.data.views import view_paths
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network
from model.storage import atomic_target
from model.training.dataset import ViewDataset
from model.training.metrics import instance_rand_index


def parse_floats(text: str, name: str) -> list[float]:
    try:
        values = [float(part) for part in text.split(",") if part]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name}: comma-separated numbers expected, got {text!r}") from None
    if not values or any(not np.isfinite(v) or v < 0 for v in values):
        raise argparse.ArgumentTypeError(f"{name}: finite numbers >= 0 expected, got {text!r}")
    return values


def sweep(weights: Path, paths: list[Path], bandwidths: list[float], spatial_weights: list[float]) -> list[dict]:
    """One row per (bandwidth, spatial weight): the mean and median ARI over ``paths``."""
    network = load_network(weights).eval()
    loader = DataLoader(ViewDataset(paths, 20000, normals=network.config.normals, height=network.config.height), batch_size=1)
    scores: dict[tuple[float, float], list[float]] = {(b, w): [] for b in bandwidths for w in spatial_weights}
    with torch.no_grad():
        for batch in loader:
            instance = batch["instance"][0].numpy()
            if (instance > 0).sum() < 2:
                continue
            embedding = network(batch["xyz"], batch["features"])["embedding"][0].numpy()
            points = batch["xyz"][0].numpy()
            for bandwidth, weight in scores:
                scores[bandwidth, weight].append(instance_rand_index(embedding, points, instance, bandwidth, weight))
    return [
        {
            "bandwidth": b,
            "spatial_weight": w,
            "views": len(v),
            "ari_mean": round(float(np.mean(v)), 4),
            "ari_median": round(float(np.median(v)), 4),
        }
        for (b, w), v in scores.items()
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m model.evaluation.grouping_sweep", description=__doc__.splitlines()[0])
    parser.add_argument("--val", type=Path, required=True, help="a folder of validation view files")
    parser.add_argument("--views", type=int, default=32)
    parser.add_argument("--weights", type=Path, default=BUNDLED_WEIGHTS)
    parser.add_argument("--bandwidths", type=lambda t: parse_floats(t, "--bandwidths"), default=[1.0, 1.2, 1.3, 1.4, 1.5, 1.7])
    parser.add_argument("--spatial-weights", type=lambda t: parse_floats(t, "--spatial-weights"), default=[0.0, 7.0, 10.0, 14.0])
    parser.add_argument("--out", type=Path, help="also write the rows here (CSV)")
    args = parser.parse_args(argv)
    if args.views < 1:
        parser.error(f"--views must be at least 1, got {args.views}")
    paths = view_paths(args.val)[: args.views]
    if not paths:
        parser.error(f"--val {args.val}: no view files")
    rows = sweep(args.weights, paths, args.bandwidths, args.spatial_weights)
    print(f"| bandwidth | spatial weight (per m) | ARI mean | ARI median |  ({rows[0]['views']} views of {args.val})\n|---|---|---|---|")
    for row in rows:
        print(f"| {row['bandwidth']:g} | {row['spatial_weight']:g} | {row['ari_mean']:.3f} | {row['ari_median']:.3f} |")
    if args.out:
        with atomic_target(args.out) as temporary, open(temporary, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
