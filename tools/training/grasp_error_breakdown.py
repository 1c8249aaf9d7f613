"""Where the grasp head's angle errors are: per-point errors against the nearest candidate, on any
views (held-out or training ones: a model that is as wrong on the views it trained on underfits),
and the closing error by how far the approach is from every candidate.

    .venv/bin/python tools/training/grasp_error_breakdown.py --weights model/weights/sscl.safetensors --views data/seen --count 20
    .venv/bin/python tools/training/grasp_error_breakdown.py --weights model/weights/sscl.safetensors --views data/train --count 20

(docs/TRAINING.md quotes it for the weights bundled at b0ca2b4.)

Prints markdown (docs/TRAINING.md quotes it).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader

from model.data.views import view_paths
from model.net.checkpoint import load_network
from model.training.dataset import ViewDataset
from model.training.metrics import angle_degrees, nearest_candidate_errors

BANDS = ((0, 10), (10, 15), (15, 20), (20, 30), (30, 60), (60, 181))


def point_errors(weights: Path, views: Path, count: int, points: int) -> dict[str, np.ndarray]:
    """Per graspable point: approach and closing errors against the nearest candidate (the pair's
    sum smallest, as the model card measures them) and the approach error to the nearest candidate
    approach alone."""
    network = load_network(weights)
    dataset = ViewDataset(view_paths(views)[:count], points, normals=network.config.normals, height=network.config.height)
    chunks: dict[str, list[np.ndarray]] = {"approach": [], "closing": [], "approach_alone": []}
    with torch.no_grad():
        for batch in DataLoader(dataset, batch_size=1):
            outputs = network(batch["xyz"], batch["features"])
            graspable = batch["graspable"][0].numpy().astype(bool)
            candidates = [batch[name][0].numpy()[graspable] for name in ("cand_approach", "cand_closing", "cand_valid")]
            approach = outputs["approach"][0].numpy()[graspable]
            approach_error, closing_error = nearest_candidate_errors(*candidates, approach, outputs["closing"][0].numpy()[graspable])
            alone = angle_degrees(candidates[0], approach[:, None], False)
            chunks["approach"].append(approach_error)
            chunks["closing"].append(closing_error)
            chunks["approach_alone"].append(np.where(candidates[2], alone, np.inf).min(axis=1))
    return {name: np.concatenate(values) for name, values in chunks.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--weights", type=Path, required=True)
    parser.add_argument("--views", type=Path, required=True)
    parser.add_argument("--count", type=int, default=20)
    parser.add_argument("--points", type=int, default=20000)
    args = parser.parse_args(argv)
    torch.set_num_threads(2)
    errors = point_errors(args.weights, args.views, args.count, args.points)
    print(
        f"{args.count} views of `{args.views}`, {len(errors['approach']):,} graspable points: median v_A nearest "
        f"{np.median(errors['approach']):.1f} deg, v_C nearest {np.median(errors['closing']):.1f} deg\n"
    )
    print("| v_A to the nearest candidate approach (deg) | share of points | v_C nearest, median (deg) |")
    print("|---|---|---|")
    for low, high in BANDS:
        band = (errors["approach_alone"] >= low) & (errors["approach_alone"] < high)
        closing = f"{np.median(errors['closing'][band]):.1f}" if band.any() else ""
        print(f"| {low}-{min(high, 180)} | {band.mean():.2f} | {closing} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
