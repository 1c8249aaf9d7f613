"""How the network's bins are read: validation figures of one weights file at several
``network.choice_radius_deg`` values (0 = the largest bin) and, for weights with normal features,
``network.normal_prior`` values (0 = none), on the same views.

    .venv/bin/python tools/training/choice_radius_sweep.py --weights runs/finetune_closing_bins/weights.safetensors \
        --val data/seen --views 40 --radii 0,15,20,25,30
    .venv/bin/python tools/training/choice_radius_sweep.py --weights runs/finetune_normals/weights.safetensors \
        --val data/similar --views 40 --radii 20 --normal-priors 0,2,4,8,16 --refine false,true

Prints a markdown table (docs/TRAINING.md quotes it). The weights are not changed.
"""

from __future__ import annotations

import argparse
import itertools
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
    parser.add_argument("--skip", type=int, default=0, help="start after this many views (e.g. the model card's)")
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--radii", default="0,15,20,25,30", help="comma-separated degrees")
    parser.add_argument("--normal-priors", default="0", help="comma-separated network.normal_prior values")
    parser.add_argument("--refine", default="false", help="comma-separated network.refine_approach values (true/false)")
    args = parser.parse_args(argv)
    torch.set_num_threads(2)
    inputs = read_metadata(args.weights)["network_config"]
    normals = inputs.get("normals", False)
    paths = view_paths(args.val)[args.skip : args.skip + args.views]
    loader = DataLoader(ViewDataset(paths, args.points, normals=normals, height=inputs.get("height", False)), batch_size=1)
    print(
        "| choice radius (deg) | normal prior | refined | v_A nearest | v_C nearest | camera ray, v_A nearest | normal rule, v_A nearest |"
    )
    print("|---|---|---|---|---|---|---|")
    for radius, prior, refine in itertools.product(
        (float(text) for text in args.radii.split(",")),
        [float(text) for text in args.normal_priors.split(",")],
        [text.strip().lower() == "true" for text in args.refine.split(",")],
    ):
        decoding = {"choice_radius_deg": radius, "normal_prior": prior, "refine_approach": refine}
        figures = validate(load_network(args.weights, decoding=decoding), loader, torch.device("cpu"))
        print(f"| {radius:g} | {prior:g} | {'yes' if refine else 'no'} | " + " | ".join(f"{figures[name]:.2f}" for name in FIGURES) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
