"""Forward and training-step timing of the SSCL network on this machine (medians of several runs).

    python -m tools.bench.forward [--points 20000] [--runs 7] [--decode-points 1024] [--profile] [--flops]
    python -m tools.bench.forward --inference-profile [--weights PATH] [--points 20000] [--threads 2]

The training step (forward, the real losses, backward, Adam) is timed on the committed sample at
batch B x N points, with every point decoded and with ``--decode-points`` decoded per view,
alternating in the same run so that both see the same machine state. ``--profile`` prints the
torch.profiler table of one step of each; ``--flops`` the forward FLOPs per module at the training
size, with every point and with ``--decode-points`` decoded. ``--inference-profile`` is where the
serving forward spends its time instead: the bundled network on the sample's first view, as the
planner prepares it, split into the network's parts (sampling and grouping geometry, each encoder
level, each decoder with its heads) and the operators inside them (torch.profiler).
"""

import argparse
import statistics
import time

import numpy as np
import torch
from torch.utils.data import default_collate

from model import SAMPLE_VIEWS
from model.data.views import load_view, view_paths
from model.geometry.gripper import load_gripper
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network
from model.net.network import SSCLNet, parameter_count
from model.pipeline.observation import Observation
from model.pipeline.planner import GraspPlanner, PlannerOptions, run_network
from model.training.dataset import ViewDataset
from model.training.losses import LossConfig, sscl_loss
from model.training.train import at_rows


def training_step(network: SSCLNet, optimizer: torch.optim.Optimizer, batch: dict, decode: bool) -> None:
    rows = batch["rows"] if decode else None
    labels = {
        k: v if k in ("xyz", "features", "row_weights") or rows is None else at_rows(v, rows) for k, v in batch.items() if k != "rows"
    }
    terms = sscl_loss(network(batch["xyz"], batch["features"], rows), labels, LossConfig())
    optimizer.zero_grad(set_to_none=True)
    terms["total"].backward()
    optimizer.step()


def print_flops(network: SSCLNet, batch: dict, decode_points: int) -> None:
    """Forward GFLOP per top-level module of one view, every point decoded and ``decode_points``."""
    from torch.utils.flop_counter import FlopCounterMode

    xyz, features = batch["xyz"][:1], batch["features"][:1]
    for rows in (None, batch["rows"][:1]):
        with FlopCounterMode(display=False, depth=2) as counter:
            network(xyz, features, rows)
        counts = counter.get_flop_counts()
        modules = {name.split(".", 1)[1]: sum(c.values()) / 1e9 for name, c in counts.items() if name.count(".") == 1}
        total = sum(counts["Global"].values()) / 1e9
        label = "every point" if rows is None else f"{rows.shape[1]} points"
        parts = ", ".join(f"{name} {value:.2f}" for name, value in modules.items())
        print(f"forward GFLOP per view, {label} decoded: total {total:.2f}; encoder {total - sum(modules.values()):.2f}; {parts}")


def inference_profile(weights: str, points: int, runs: int) -> None:
    """The serving forward's time by network part (labelled with torch.profiler.record_function)
    and by operator, medians over ``runs`` profiled forwards after a warm-up."""
    from torch.profiler import ProfilerActivity, profile, record_function

    network = load_network(weights)
    planner, options = GraspPlanner(network, load_gripper()), PlannerOptions(num_points=points)
    view = load_view(view_paths(SAMPLE_VIEWS)[0])
    observation, rng = Observation.from_rgbd(view.depth_metres, view.color_image, view.intrinsics), np.random.default_rng(0)
    cloud, features = planner.prepare(observation, options, rng, planner.support(observation, options, rng))
    network = planner.network  # as served: batch norm folded into the layers before it

    def labelled(module: torch.nn.Module, name: str) -> None:
        forward = module.forward
        module.forward = lambda *a, **k: _recorded(name, forward, *a, **k)

    def _recorded(name, function, *args, **kwargs):
        with record_function(name):
            return function(*args, **kwargs)

    from model.net import network as network_module

    build = network_module.PointGeometry.build
    network_module.PointGeometry.build = staticmethod(
        lambda *a, **k: _recorded("geometry: sampling, grouping, interpolation weights", build, *a, **k)
    )
    for level, layer in enumerate(network.encoder):
        labelled(layer, f"encoder level {level + 1}")
    for name in ("grasp_decoder", "segmentation_decoder", "collision_decoder"):
        if hasattr(network, name):
            labelled(getattr(network, name), name.replace("_", " "))
    heads = [name for name, module in network.named_children() if name.endswith("head")]
    for name in heads:
        labelled(getattr(network, name), "heads")
    labels = {
        "geometry: sampling, grouping, interpolation weights",
        "heads",
        *(f"encoder level {i + 1}" for i in range(len(network.encoder))),
    }
    labels |= {name.replace("_", " ") for name in ("grasp_decoder", "segmentation_decoder", "collision_decoder")}
    totals: dict[str, list[float]] = {}
    operators = None

    def forward() -> None:  # as the planner runs it: the grasp heads only at predicted foreground points
        run_network(network, [cloud], [features], planner.device)

    with torch.inference_mode():
        forward()
        for _ in range(runs):
            with profile(activities=[ProfilerActivity.CPU]) as profiler:
                with record_function("forward"):
                    forward()
            averages = profiler.key_averages()
            for event in averages:
                if event.key == "forward" or not event.key.startswith("aten::"):
                    totals.setdefault(event.key, []).append(event.cpu_time_total / 1000)
            operators = averages
    whole = statistics.median(totals["forward"])
    print(
        f"the planner's forward (run_network) of the bundled network at {points} points, {torch.get_num_threads()} threads, median of {runs} profiled runs: {whole:.0f} ms"
    )
    print("(rest: outside the labelled parts: reading the bins, softmax and the neighbourhood means, copies to numpy)")
    print("| part | ms | share |\n|---|---|---|")
    for key, values in sorted(totals.items(), key=lambda item: -statistics.median(item[1])):
        if key in labels:
            print(f"| {key} | {statistics.median(values):.1f} | {statistics.median(values) / whole:.0%} |")
    print("\noperators of the last run, by self CPU time:")
    print(operators.table(sort_by="self_cpu_time_total", row_limit=10))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--train-batch", type=int, default=4)
    parser.add_argument("--train-points", type=int, default=4096)
    parser.add_argument("--decode-points", type=int, default=1024)
    parser.add_argument("--profile", action="store_true")
    parser.add_argument("--flops", action="store_true")
    parser.add_argument("--inference-profile", action="store_true", help="only the serving forward's profile by network part")
    parser.add_argument("--weights", default=str(BUNDLED_WEIGHTS))
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    if args.inference_profile:
        inference_profile(args.weights, args.points, args.runs)
        return
    network = SSCLNet().eval()
    generator = torch.Generator().manual_seed(0)
    xyz = torch.rand(1, args.points, 3, generator=generator) * torch.tensor([0.6, 0.6, 0.2]) + torch.tensor([0, 0, 0.5])
    features = torch.rand(1, args.points, 6, generator=generator)
    times = []
    with torch.inference_mode():
        network(xyz, features)
        for _ in range(args.runs):
            started = time.perf_counter()
            network(xyz, features)
            times.append(time.perf_counter() - started)
    print(
        f"parameters {parameter_count(network):,}; forward at {args.points} points: median {1000 * statistics.median(times):.0f} ms "
        f"(min {1000 * min(times):.0f}, max {1000 * max(times):.0f}) over {args.runs} runs, {args.threads} threads"
    )

    network.train()
    optimizer = torch.optim.Adam(network.parameters(), lr=1e-4)
    paths = view_paths(SAMPLE_VIEWS)
    dataset = ViewDataset([paths[i % len(paths)] for i in range(args.train_batch)], args.train_points, decode_points=args.decode_points)
    batch = default_collate([dataset[i] for i in range(args.train_batch)])
    steps: dict[bool, list[float]] = {False: [], True: []}
    for _ in range(2):  # warm-up
        for decode in steps:
            training_step(network, optimizer, batch, decode)
    for _ in range(args.runs):
        for decode in steps:
            started = time.perf_counter()
            training_step(network, optimizer, batch, decode)
            steps[decode].append(time.perf_counter() - started)
    full, partial = statistics.median(steps[False]), statistics.median(steps[True])
    print(
        f"training step (forward, losses, backward, Adam), batch {args.train_batch} x {args.train_points} points, "
        f"median of {args.runs}: every point decoded {full:.3f} s; {args.decode_points} decoded per view {partial:.3f} s "
        f"({full / partial:.2f}x the views per second)"
    )
    if args.flops:
        print_flops(network, batch, args.decode_points)
    if args.profile:
        from torch.profiler import ProfilerActivity, profile

        for decode in steps:
            with profile(activities=[ProfilerActivity.CPU]) as profiler:
                training_step(network, optimizer, batch, decode)
            print(f"\nprofile of one step, {'partial' if decode else 'full'} decoding")
            print(profiler.key_averages().table(sort_by="self_cpu_time_total", row_limit=12))


if __name__ == "__main__":
    main()
