"""How the network's bins are read: validation figures of one weights file at several
``network.choice_radius_deg`` values (0 = the largest bin), on the same views.

    .venv/bin/python scripts/choice_radius_sweep.py --weights runs/finetune_closing_bins/weights.safetensors \
        --val data/seen --views 40 --radii 0,15,20,25,30

Prints a markdown table (docs/TRAINING.md quotes it). The weights are not changed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch
from torch.utils.data import DataLoader

from model.data.views import view_paths
from model.net.checkpoint import load_network, read_metadata
from model.training.dataset import ViewDataset
from model.training.train import validate

FIGURES = (
    "approach_error_nearest_median_deg",
    "closing_error_nearest_median_deg",
    "baseline_approach_error_nearest_median_deg",
    "baseline_normal_approach_error_nearest_median_deg",
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--weights", type=Path, required=True)
    parser.add_argument("--val", type=Path, default=Path("data/seen"))
    parser.add_argument("--views", type=int, default=40)
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--radii", default="0,15,20,25,30", help="comma-separated degrees")
    args = parser.parse_args(argv)
    torch.set_num_threads(2)
    normals = read_metadata(args.weights)["network_config"].get("normals", False)
    loader = DataLoader(ViewDataset(view_paths(args.val)[: args.views], args.points, normals=normals), batch_size=1)
    print("| choice radius (deg) | v_A nearest | v_C nearest | camera ray, v_A nearest | normal rule, v_A nearest |")
    print("|---|---|---|---|---|")
    for radius in (float(text) for text in args.radii.split(",")):
        figures = validate(load_network(args.weights, decoding={"choice_radius_deg": radius}), loader, torch.device("cpu"))
        print(f"| {radius:g} | " + " | ".join(f"{figures[name]:.2f}" for name in FIGURES) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
