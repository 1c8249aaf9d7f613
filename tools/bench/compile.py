"""Eager vs torch.compile on this machine (same process, same inputs; medians of interleaved runs).

python -m tools.bench.compile [--weights model/weights/sscl.safetensors] [--runs 5]

Two measurements, each with the largest difference from the eager outputs:
- the full forward (every output at every point) at 20,000 points, compiled whole;
- the planner's own forward (``run_network``: the decoders' last step and the heads at foreground
  points only, so their row counts change from view to view) on the committed sample views, with
  every shared MLP compiled for dynamic row counts, or with the encoder and each decoder compiled whole.
"""

import argparse
import copy
import statistics
import time
from pathlib import Path

import numpy as np
import torch

from model import SAMPLE_VIEWS
from model.data.views import load_view, view_paths
from model.evaluation.peers.sscl import calibrated_planner
from model.geometry.gripper import load_gripper
from model.net.checkpoint import BUNDLED_WEIGHTS
from model.net.network import Decoder
from model.net.pointnet2 import PointMLP
from model.pipeline.observation import Observation
from model.pipeline.planner import PlannerOptions, run_network


def median_ms(function, runs: int) -> float:
    function()
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return 1000 * statistics.median(times)


def compiled_copy(eager: torch.nn.Module, kinds: tuple[type, ...], encoder: bool):
    """A copy of ``eager`` with each module of ``kinds`` (outermost only), and its encoder when
    ``encoder``, compiled for dynamic shapes: each module instance is its own compiled graph."""
    network = copy.deepcopy(eager)
    done: list[str] = []
    for name, module in network.named_modules():
        if isinstance(module, kinds) and not any(name.startswith(outer + ".") for outer in done):
            module.forward = torch.compile(module.forward, dynamic=True)
            done.append(name)
    if encoder:
        network.encode = torch.compile(network.encode, dynamic=True)
    return network


def largest_difference(first, second) -> float:
    pairs = [
        (getattr(a, f), getattr(b, f)) for a, b in zip(first, second) for f in ("graspable", "object_probability", "approach", "width")
    ]
    return max(float(np.abs(x - y).max()) for x, y in pairs)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, default=BUNDLED_WEIGHTS)
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(2)
    torch._dynamo.config.recompile_limit = 256  # one graph per module instance: the network has about 60 MLPs
    planner = calibrated_planner(load_gripper(), args.weights)  # as served: the weights' operating point
    eager = planner.network  # as served: batch norm folded
    options, rng = PlannerOptions(), np.random.default_rng(0)
    prepared = []
    for path in view_paths(SAMPLE_VIEWS):
        view = load_view(path)
        observation = Observation.from_points(view.points, view.colors)
        prepared.append(planner.prepare(observation, options, rng, planner.support(observation, options, rng)))
    cloud, features = prepared[0]
    xyz, feats = torch.from_numpy(cloud.points[None]), torch.from_numpy(features[None])
    with torch.no_grad():  # dynamo fails its guards on from_numpy under inference_mode (torch 2.13)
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
        threshold = planner.operating_point.foreground_threshold

        def planner_forward(network):
            return [run_network(network, [c], [f], torch.device("cpu"), threshold)[0] for c, f in prepared]

        eager_outputs = planner_forward(eager)
        trials = {"every shared MLP": ((PointMLP,), False), "the encoder, each decoder and head whole": ((Decoder, PointMLP), True)}
        for label, (kinds, encoder) in trials.items():
            network = compiled_copy(eager, kinds, encoder)
            started = time.perf_counter()
            compiled_outputs = planner_forward(network)  # each view once: the compilations
            compile_s = time.perf_counter() - started
            times = {"eager": [], "compiled": []}
            for _ in range(args.runs):  # interleaved, so that both see the same machine
                for name, model in (("eager", eager), ("compiled", network)):
                    started = time.perf_counter()
                    planner_forward(model)
                    times[name].append(1000 * (time.perf_counter() - started) / len(prepared))
            print(
                f"planner forward, {label} compiled: eager {statistics.median(times['eager']):.0f} ms, "
                f"compiled {statistics.median(times['compiled']):.0f} ms per view over {len(prepared)} views "
                f"(first pass {compile_s:.0f} s, max |difference| {largest_difference(eager_outputs, compiled_outputs):.2e})"
            )


if __name__ == "__main__":
    main()
