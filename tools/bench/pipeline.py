"""The pipeline's benchmark: RGB-D frame to grasps, in-process and through the HTTP service, beside
Contact-GraspNet's CPU port on the same frames, all in one run (a benchmark, not a test).

    python -m tools.bench.pipeline [--weights PATH] [--runs 5] [--points 20000] [--http] [--reference]
        [--unrefined] [--precision P] [--compare-precision P] [--views DIR ...] [--out bench.json]

For each view folder (default: the committed 640 x 480 sample and the two 1280 x 720 views,
``model.SAMPLE_VIEWS`` and ``model.SAMPLE_VIEWS_1280X720``) it prints the median and p90 of each
pipeline stage over every (view, run) and the wall time RGB-D in -> grasps out. ``--http`` serves the
same weights on loopback (``python -m service`` in its own process, as deployed) and times ``POST /grasps`` as JSON and as multipart,
client-side wall and the server's own total. ``--reference`` times Contact-GraspNet
(``model.evaluation.peers``, in a process of its own with glibc's default heap) on the same frames and prints our in-process median as a ratio of its
own. ``--unrefined`` also times the pipeline without the refinement (``refine=False``) on the same
frames, interleaved run by run, and prints what the refinement adds to the median; ``--compare-precision``
the pipeline at another precision of the network (``float32``, or ``bfloat16``) the same way,
against ``--precision`` (default ``auto``, as served: bfloat16 on a CPU that has it natively). Then clustering and NMS the paper's way on the same network outputs (scikit-learn MeanShift and
the plain-loop pose-NMS), and the process's peak RSS. The first line states the machine.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import multiprocessing
import os
import platform
import resource
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
from sklearn.cluster import MeanShift

from model import SAMPLE_VIEWS, SAMPLE_VIEWS_1280X720
from model.data.views import View, load_view, view_paths
from model.geometry.gripper import gripper_from_metadata, load_gripper
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network, read_metadata
from model.net.network import PRECISIONS, SSCLNet
from model.pipeline.nms import pose_nms, pose_nms_reference
from model.pipeline.observation import Observation
from model.pipeline.planner import GraspPlanner, OperatingPoint, PlannerOptions, group_instances, select_grasps
from service.core import FreedMemory
from tools.serving import running_service

ROOT = Path(__file__).resolve().parents[2]
STAGES = ("observation", "support", "prepare", "forward", "cluster", "nms", "refine", "recheck", "total")


def machine() -> str:
    """Cores and CPU model, as the figures must be read against them."""
    model_name = platform.processor() or "unknown CPU"
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model_name = line.split(":", 1)[1].strip()
                break
    return f"{os.cpu_count()} cores, {model_name}, torch {torch.__version__}, {torch.get_num_threads()} threads"


def write_json(report: dict, path: Path) -> None:
    """Through a temporary file, so an interrupted run leaves the last report whole."""
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(".partial")
    partial.write_text(json.dumps(report, indent=1) + "\n")
    partial.replace(path)


def _stats(values: list[float]) -> dict[str, float]:
    return {"median_ms": float(np.median(values)), "p90_ms": float(np.percentile(values, 90)), "count": len(values)}


def in_process(
    planner: GraspPlanner,
    views: list[View],
    options: PlannerOptions,
    runs: int,
    unrefined: bool = False,
    other: GraspPlanner | None = None,
) -> dict[str, list[float]]:
    """Frame to grasps: the back-projection of the RGB-D frame (``observation``), then the plan;
    ``wall`` is both, as Contact-GraspNet's figure includes its own back-projection. ``unrefined``:
    each plan is followed by the same one without the refinement (``..., unrefined`` entries);
    ``other``: and by this planner's, the same one at another precision (``..., <its precision>``)."""
    variants = [("", planner, options)] + ([(", unrefined", planner, replace(options, refine=False))] if unrefined else [])
    variants += [(f", {other.precision_name}", other, options)] if other is not None else []
    for warmed in [planner] + ([other] if other is not None else []):  # warm-up, once per planner
        warmed.plan(Observation.from_rgbd(views[0].depth_metres, views[0].color_image, views[0].intrinsics), options)
    timings: dict[str, list[float]] = {}
    for _ in range(runs):
        for view in views:
            for suffix, variant_planner, variant in variants:
                started = time.perf_counter()
                observation = Observation.from_rgbd(view.depth_metres, view.color_image, view.intrinsics)
                observed = 1000 * (time.perf_counter() - started)
                result = variant_planner.plan(observation, variant)
                timings.setdefault(f"wall{suffix}", []).append(1000 * (time.perf_counter() - started))
                if suffix:
                    timings.setdefault(f"total{suffix}", []).append(result.timings["total"])
                    continue
                timings.setdefault("observation", []).append(observed)
                for stage, value in result.timings.items():
                    timings.setdefault(stage, []).append(value)
                timings.setdefault("grasps", []).append(len(result.grasps))
    return timings


def paper_way(planner: GraspPlanner, views: list[View], options: PlannerOptions) -> tuple[list[float], list[float]]:
    """Clustering + NMS, ours against scikit-learn MeanShift + the loop NMS, on the same outputs."""
    ours, theirs = [], []
    for view in views:
        observation, rng = Observation.from_rgbd(view.depth_metres, view.color_image, view.intrinsics), np.random.default_rng(0)
        cloud, features = planner.prepare(observation, options, rng, planner.support(observation, options, rng))
        output = planner.forward([cloud], [features], options)[0]
        started = time.perf_counter()
        labels = group_instances(output, cloud.points, options.bandwidth, options.spatial_weight)
        candidates, _, _ = select_grasps(cloud, output, labels, planner.gripper, options, planner.operating_point)
        pose_nms(candidates, options.nms_distance, options.nms_angle)
        ours.append(1000 * (time.perf_counter() - started))
        started = time.perf_counter()
        if output.embedding is not None and output.foreground.any():
            MeanShift(bandwidth=options.bandwidth, bin_seeding=True).fit(output.embedding[output.foreground])
        pose_nms_reference(candidates, options.nms_distance, options.nms_angle)
        theirs.append(1000 * (time.perf_counter() - started))
    return ours, theirs


def _time_reference(view_files: list[Path], runs: int, gripper, threads: int) -> list[float]:
    from model.evaluation.peers import Frame, make_method

    torch.set_num_threads(threads)
    method = make_method("contact_graspnet", gripper)
    frames = [Frame.from_view(load_view(path)) for path in view_files]
    method(frames[0])  # warm-up
    seconds = []
    for _ in range(runs):
        for frame in frames:
            started = time.perf_counter()
            method(frame)
            seconds.append(1000 * (time.perf_counter() - started))
    return seconds


def reference(view_files: list[Path], runs: int, gripper, threads: int) -> list[float]:
    """Contact-GraspNet's CPU port on the same frames (its own sampling of 20,000 points), in a
    fresh process with glibc's default heap, as the port runs on its own: in this process, which
    keeps its freed pages as the service does, it ran 1.5-2.2x faster (session 24)."""
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(_time_reference, view_files, runs, gripper, threads).result()


def peak_rss_mb(pid: int) -> float:
    """A live process's peak resident set (VmHWM), MB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError(f"no VmHWM in /proc/{pid}/status")


def over_http(url: str, views: list[View], options: PlannerOptions, runs: int) -> dict[str, list[float]]:
    """POST /grasps as JSON (base64 PNGs) and as multipart (the PNG files), each view a fresh
    payload per run (an unseen depth pixel), so the scene cache never answers for the model. The
    client's encoding of the frame (``client encode``) is timed apart from the request (``client wall``)."""
    import httpx

    from clients.encoding import png_bytes, rgbd_request
    from clients.schemas import GraspOptions

    timings: dict[str, list[float]] = {}
    wire = GraspOptions(num_points=options.num_points)
    with httpx.Client(base_url=url, timeout=120) as client:
        for run in range(runs + 1):  # run 0 warms the server up
            for view in views:
                depth = view.depth_image.copy()
                depth[0, 0] = run + 1  # a new payload: the cache hashes the request
                started = time.perf_counter()
                body = rgbd_request(depth, view.color_image, view.intrinsics, wire).model_dump(mode="json", exclude_none=True)
                encoded = {"json": 1000 * (time.perf_counter() - started)}
                form = {"intrinsics": json.dumps(body["intrinsics"]), "options": json.dumps(body["options"])}
                depth[0, 1] = run + 1  # and another for the multipart request
                started = time.perf_counter()
                files = {
                    "depth": ("depth.png", png_bytes(depth), "image/png"),
                    "color": ("color.png", png_bytes(view.color_image), "image/png"),
                }
                encoded["multipart"] = 1000 * (time.perf_counter() - started)
                for kind, request in (("json", {"json": body}), ("multipart", {"files": files, "data": form})):
                    started = time.perf_counter()
                    response = client.post("/grasps", **request)
                    wall = 1000 * (time.perf_counter() - started)
                    response.raise_for_status()
                    if run:
                        timings.setdefault(f"http {kind}, client encode", []).append(encoded[kind])
                        timings.setdefault(f"http {kind}, client wall", []).append(wall)
                        timings.setdefault(f"http {kind}, server total", []).append(response.json()["timings_ms"]["total"])
    return timings


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tools.bench.pipeline", description=__doc__.splitlines()[0])
    parser.add_argument("--weights", type=Path, default=BUNDLED_WEIGHTS)
    parser.add_argument("--views", type=Path, action="append", help="a folder of view files (repeat); default: both committed samples")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--http", action="store_true", help="also time POST /grasps (JSON and multipart) through the service on loopback")
    parser.add_argument("--reference", action="store_true", help="also time Contact-GraspNet's CPU port on the same frames")
    parser.add_argument("--unrefined", action="store_true", help="also time the pipeline without the refinement, on the same frames")
    parser.add_argument("--precision", choices=PRECISIONS, default="auto", help="the shared MLPs' dtype (default: as served)")
    parser.add_argument("--compare-precision", choices=PRECISIONS, help="also time the pipeline at this precision, on the same frames")
    parser.add_argument("--out", type=Path, help="write every figure as JSON here too")
    args = parser.parse_args(argv)
    logging.getLogger("httpx").setLevel(logging.WARNING)  # not a line per request
    torch.set_num_threads(args.threads)
    FreedMemory().reuse()  # the heap as the service keeps it
    if args.weights.is_file():
        label = str(args.weights.resolve().relative_to(ROOT)) if args.weights.resolve().is_relative_to(ROOT) else str(args.weights)
        network, gripper = load_network(args.weights), gripper_from_metadata(read_metadata(args.weights))
    else:
        network, label, gripper = SSCLNet().eval(), "untrained weights (no checkpoint found)", load_gripper()
    point = OperatingPoint.from_metadata(read_metadata(args.weights)) if args.weights.is_file() else OperatingPoint()
    planner, options = (
        GraspPlanner(network, gripper, operating_point=point, precision=args.precision),
        PlannerOptions(num_points=args.points),
    )
    other = GraspPlanner(network, gripper, operating_point=point, precision=args.compare_precision) if args.compare_precision else None
    folders = args.views or [folder for folder in (SAMPLE_VIEWS, SAMPLE_VIEWS_1280X720) if view_paths(folder)]
    precision = planner.precision_name
    report = {"machine": machine(), "weights": label, "points": args.points, "runs": args.runs, "precision": precision, "sizes": {}}
    print(f"machine: {report['machine']}")
    print(f"weights: {label}; {args.points} points; {args.runs} runs per view; precision {precision} (--precision {args.precision})")
    measured = {}
    for folder in folders:
        view_files = view_paths(folder)
        views = [load_view(path) for path in view_files]
        timings = in_process(planner, views, options, args.runs, args.unrefined, other)
        if args.reference:
            timings["contact_graspnet"] = reference(view_files, args.runs, gripper, args.threads)
        ours, theirs = paper_way(planner, views, options)
        timings["cluster + NMS, ours"], timings["cluster + NMS, sklearn + loop"] = ours, theirs
        measured[folder] = views, timings
    if args.http:
        # The service as deployed, in a process of its own: beside this process's torch threads, a
        # service in a thread ran slower than it serves (session 15).
        environment = {"SSCL_WEIGHTS": str(args.weights), "SSCL_TORCH_THREADS": str(args.threads), "SSCL_PRECISION": args.precision}
        with running_service(environment) as (url, service):
            for views, timings in measured.values():
                timings.update(over_http(url, views, options, args.runs))
            report["service_peak_rss_mb"] = peak_rss_mb(service.pid)
    for folder, (views, timings) in measured.items():
        size = f"{views[0].intrinsics.width}x{views[0].intrinsics.height}"
        print(f"\n{size}: {len(views)} views from {folder}")
        order = [
            *STAGES,
            "wall",
            "total, unrefined",
            "wall, unrefined",
            *(f"{stage}, {other.precision_name}" for stage in ("total", "wall") if other is not None),
            *sorted(k for k in timings if k.startswith("http")),
            "contact_graspnet",
            "cluster + NMS, ours",
            "cluster + NMS, sklearn + loop",
        ]
        report["sizes"][size] = {name: _stats(timings[name]) for name in order if name in timings}
        for name, figures in report["sizes"][size].items():
            print(f"{name:34s} median {figures['median_ms']:8.1f} ms   p90 {figures['p90_ms']:8.1f} ms")
        if args.reference:
            ratio = np.median(timings["contact_graspnet"]) / np.median(timings["wall"])
            report["sizes"][size]["contact_graspnet / ours"] = float(ratio)
            print(f"Contact-GraspNet / ours (in-process wall, medians, same run): {ratio:.2f}x")
        if args.unrefined:
            added = float(np.median(timings["total"]) - np.median(timings["total, unrefined"]))
            report["sizes"][size]["refinement adds to the median total, ms"] = added
            print(f"the refinement adds {added:.1f} ms to the median total (same run, interleaved)")
        if other is not None:
            compared = other.precision_name
            ratio = float(np.median(timings[f"wall, {compared}"]) / np.median(timings["wall"]))
            report["sizes"][size][f"wall in {compared} / wall"] = ratio
            print(f"the wall in {compared} against {precision}: {ratio:.2f}x (medians, same run, interleaved)")
        print(f"grasps per view: median {np.median(timings['grasps']):.0f}")
    report["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak RSS of this process: {report['peak_rss_mb']:.0f} MB")
    if args.http:
        print(f"peak RSS of the service (its own process, every frame above served): {report['service_peak_rss_mb']:.0f} MB")
    if args.out is not None:
        write_json(report, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
