"""Fast-scorer AP of proxy runs on the proxy's held-out views (the recipe choice, docs/TRAINING.md).

    python tools/training/proxy_ap.py --runs multi single normals norotate [--scenes 20] [--out results/proxy_ap]

Each run's ``runs/proxy_<name>/weights.safetensors`` is planned with at the default operating
point (the proxies have no calibrated one) on the first view of each of the first ``--scenes``
scenes of data/seen, scored by the fast scorer; prints one AP row per run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from model.evaluation.ap import benchmark
from model.evaluation.ap.precision import summarize
from model.evaluation.peers import make_method
from model.geometry.gripper import load_gripper


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="+", required=True)
    parser.add_argument("--scenes", type=int, default=20)
    parser.add_argument("--out", type=Path, default=Path("results/proxy_ap"))
    args = parser.parse_args()
    torch.set_num_threads(2)
    gripper = load_gripper()
    views = [benchmark.select_views(Path("data/seen"), "seen", args.scenes, 1)]
    methods = {f"proxy_{name}": make_method("sscl", gripper, Path(f"runs/proxy_{name}/weights.safetensors")) for name in args.runs}
    benchmark.predict(args.out, views, methods)
    benchmark.score(args.out, views, list(methods), "fast", workers=2)
    for name in methods:
        summary = summarize(benchmark.load_precisions(args.out, "fast", name, "seen"))
        print(
            f"{name}: fast AP {summary['AP']:.2f} (AP0.8 {summary['AP0.8']:.2f}, AP0.4 {summary['AP0.4']:.2f}) over {summary['views']} views"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
