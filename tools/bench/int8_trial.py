"""Trial (issue #25, session 19): PyTorch's dynamic int8 quantization of the served network's
linear layers, against the eager network, interleaved in one process on the sample's first view.

    python -m tools.bench.int8_trial [--min-inputs 0] [--runs 5]

``--min-inputs``: quantize only the linear layers with at least this many input channels. Prints
both forwards' medians and how far the int8 outputs move from the eager ones.
"""

import argparse
import copy
import statistics
import time
import warnings

import numpy as np
import torch

from model import SAMPLE_VIEWS
from model.data.views import load_view, view_paths
from model.geometry.gripper import load_gripper
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network, read_metadata
from model.pipeline.observation import Observation
from model.pipeline.planner import GraspPlanner, OperatingPoint, PlannerOptions, run_network


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m tools.bench.int8_trial")
    parser.add_argument("--min-inputs", type=int, default=0)
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    torch.set_num_threads(2)
    planner, options = GraspPlanner(load_network(BUNDLED_WEIGHTS), load_gripper()), PlannerOptions()
    threshold = OperatingPoint.from_metadata(read_metadata(BUNDLED_WEIGHTS)).foreground_threshold
    view = load_view(view_paths(SAMPLE_VIEWS)[0])
    observation, rng = Observation.from_rgbd(view.depth_metres, view.color_image, view.intrinsics), np.random.default_rng(0)
    cloud, features = planner.prepare(observation, options, rng, planner.support(observation, options, rng))
    eager = planner.network  # batch norm folded, as served
    layers = {name for name, m in eager.named_modules() if isinstance(m, torch.nn.Linear) and m.in_features >= args.min_inputs}
    quantized = torch.ao.quantization.quantize_dynamic(copy.deepcopy(eager), layers, dtype=torch.qint8)

    def forward(network):
        return run_network(network, [cloud], [features], torch.device("cpu"), threshold)[0]

    times: dict[str, list[float]] = {"eager": [], "int8": []}
    with torch.inference_mode():
        outputs = {"eager": forward(eager), "int8": forward(quantized)}
        for _ in range(args.runs):
            for name, network in (("eager", eager), ("int8", quantized)):
                started = time.perf_counter()
                outputs[name] = forward(network)
                times[name].append(1000 * (time.perf_counter() - started))
    print(
        f"{len(layers)} linear layers quantized (>= {args.min_inputs} inputs); forward median eager {statistics.median(times['eager']):.1f} ms, int8 {statistics.median(times['int8']):.1f} ms"
    )
    for field in ("object_probability", "graspable", "collision_free"):
        difference = np.abs(getattr(outputs["eager"], field) - getattr(outputs["int8"], field))
        print(f"{field}: mean |difference| {difference.mean():.4f}, max {difference.max():.4f}")
    agree = np.mean(outputs["eager"].foreground == outputs["int8"].foreground)
    print(f"foreground labels agree at {agree:.2%} of the points")


if __name__ == "__main__":
    main()
