"""Inference benchmark on the committed sample views (a benchmark, not a test).

    python -m model.pipeline.bench [--weights PATH] [--runs 5] [--points 20000]

Prints the median and p90 of each pipeline stage over every (view, run), then times clustering
and NMS the paper's way on the same network outputs (scikit-learn MeanShift and the plain-loop
pose-NMS) and prints our time as a ratio of theirs, and the process's peak RSS.
"""

from __future__ import annotations

import argparse
import resource
import time
from pathlib import Path

import numpy as np
import torch
from sklearn.cluster import MeanShift

from model import SAMPLE_VIEWS
from model.data.views import load_view, view_paths
from model.geometry.gripper import gripper_from_metadata, load_gripper
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network, read_metadata
from model.net.network import SSCLNet
from model.pipeline.nms import pose_nms, pose_nms_reference
from model.pipeline.observation import Observation
from model.pipeline.planner import GraspPlanner, PlannerOptions, group_instances, run_network, select_grasps


def _stats(values: list[float]) -> str:
    return f"median {np.median(values):7.1f} ms   p90 {np.percentile(values, 90):7.1f} ms"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m model.pipeline.bench", description=__doc__.splitlines()[0])
    parser.add_argument("--weights", type=Path, default=BUNDLED_WEIGHTS)
    parser.add_argument("--views", type=Path, default=SAMPLE_VIEWS)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    if args.weights.is_file():
        network, label, gripper = load_network(args.weights), str(args.weights), gripper_from_metadata(read_metadata(args.weights))
    else:
        network, label, gripper = SSCLNet().eval(), "untrained weights (no checkpoint found)", load_gripper()
    planner = GraspPlanner(network, gripper)
    options = PlannerOptions(num_points=args.points)
    views = [load_view(path) for path in view_paths(args.views)]
    observations = [Observation.from_rgbd(v.depth_metres, v.color_image, v.intrinsics) for v in views]
    print(f"{len(views)} views x {args.runs} runs, {args.points} points, {args.threads} threads, {label}")

    planner.plan(observations[0], options)  # warm-up
    timings: dict[str, list[float]] = {}
    ours, theirs, grasp_counts = [], [], []
    for _ in range(args.runs):
        for observation in observations:
            started = time.perf_counter()
            result = planner.plan(observation, options)
            wall = 1000 * (time.perf_counter() - started)
            for stage, value in result.timings.items():
                timings.setdefault(stage, []).append(value)
            timings.setdefault("wall (RGB-D in -> grasps out)", []).append(wall)
            grasp_counts.append(len(result.grasps))
    # The paper's way on the same outputs: scikit-learn MeanShift + the loop NMS, against ours.
    for observation in observations:
        rng = np.random.default_rng(0)
        cloud, features = planner.prepare(observation, options, rng, planner.support(observation, options, rng))
        output = run_network(network, [cloud], [features], planner.device)[0]
        started = time.perf_counter()
        labels = group_instances(output, options.bandwidth)
        candidates, _, _ = select_grasps(cloud, output, labels, planner.gripper, options, planner.operating_point)
        pose_nms(candidates, options.nms_distance, options.nms_angle)
        ours.append(1000 * (time.perf_counter() - started))
        started = time.perf_counter()
        if output.embedding is not None and output.foreground.any():
            MeanShift(bandwidth=options.bandwidth, bin_seeding=True).fit(output.embedding[output.foreground])
        pose_nms_reference(candidates, options.nms_distance, options.nms_angle)
        theirs.append(1000 * (time.perf_counter() - started))

    for stage in ("support", "prepare", "forward", "cluster", "nms", "recheck", "total", "wall (RGB-D in -> grasps out)"):
        print(f"{stage:32s} {_stats(timings[stage])}")
    print(f"{'cluster + NMS, ours':32s} {_stats(ours)}")
    print(f"{'cluster + NMS, sklearn + loop':32s} {_stats(theirs)}")
    print(f"ours / paper's way: {np.median(ours) / np.median(theirs):.3f} (median ratio, same outputs, same run)")
    print(f"grasps per view: median {np.median(grasp_counts):.0f}")
    print(f"peak RSS: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
