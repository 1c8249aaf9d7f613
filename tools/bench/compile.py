"""Eager vs torch.compile forward at 20,000 points (same process, same input; median of runs).

python -m tools.bench.compile [--weights model/weights/sscl.safetensors]
"""

import argparse
import statistics
import time

import numpy as np
import torch

from model import SAMPLE_VIEWS
from model.data.views import load_view, view_paths
from model.geometry.gripper import load_gripper
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network
from model.pipeline.observation import Observation
from model.pipeline.planner import GraspPlanner, PlannerOptions


def median_ms(function, runs: int) -> float:
    function()
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return 1000 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", default=str(BUNDLED_WEIGHTS))
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(2)
    view = load_view(view_paths(SAMPLE_VIEWS)[0])
    planner = GraspPlanner(load_network(args.weights), load_gripper())
    eager = planner.network  # as served: batch norm folded
    observation, options, rng = Observation.from_points(view.points, view.colors), PlannerOptions(), np.random.default_rng(0)
    cloud, features = planner.prepare(observation, options, rng, planner.support(observation, options, rng))
    xyz, feats = torch.from_numpy(cloud.points[None]), torch.from_numpy(features[None])
    with torch.inference_mode():
        reference = eager(xyz, feats)
        eager_ms = median_ms(lambda: eager(xyz, feats), args.runs)
        started = time.perf_counter()
        compiled = torch.compile(eager)
        compiled(xyz, feats)
        compile_s = time.perf_counter() - started
        compiled_ms = median_ms(lambda: compiled(xyz, feats), args.runs)
        outputs = compiled(xyz, feats)
    worst = max(float((outputs[k] - reference[k]).abs().max()) for k in reference)
    print(
        f"full forward at 20000 points: eager {eager_ms:.0f} ms, torch.compile {compiled_ms:.0f} ms "
        f"(compile {compile_s:.0f} s, max |difference| {worst:.2e}), median of {args.runs}"
    )


if __name__ == "__main__":
    main()
