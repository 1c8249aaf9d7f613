"""Worst-case cost of one request (issue #11): CPU time, wall time and peak memory of the largest
requests the service accepts, beside a typical one, each in a fresh process (peak RSS is per process).

    .venv/bin/python -m tools.bench.worst_case [--runs 3] [--out worst_case.json]

Cases: the committed sample view (640 x 480, 20,000 points); a committed 1280 x 720 frame (the
serving figure of issue #25's peak RSS); RGB-D at the pixel budget (3840 x 2160,
the largest options: 50,000 points, 1,000 grasps); a cloud at the point budget (2,000,000 points).
Prints the median of ``--runs`` per case; the service's model load and warm-up are not counted.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

from tools.bench.pipeline import machine, write_json

ROOT = Path(__file__).resolve().parents[2]
CASE = """
import asyncio, io, json, resource, sys, time
import numpy as np
from clients.encoding import png_bytes, npy_bytes, rgbd_request
from clients.schemas import CameraIntrinsics, GraspOptions, GraspRequest
from model import SAMPLE_VIEWS, SAMPLE_VIEWS_1280X720
from model.data.views import load_view, view_paths
from service.core import GraspService, Settings
from service.decoding import MAX_INPUT_POINTS

case = sys.argv[1]
rng = np.random.default_rng(0)
if case in ("sample view", "1280x720 RGB-D frame"):
    view = load_view(view_paths(SAMPLE_VIEWS if case == "sample view" else SAMPLE_VIEWS_1280X720)[0])
    request = rgbd_request(view.depth_image, view.color_image, view.intrinsics, GraspOptions())
elif case == "3840x2160 RGB-D":
    height, width = 2160, 3840
    depth = (700 + 50 * np.sin(np.arange(width) / 200.0)[None] + rng.normal(0, 2, (height, width))).astype(np.uint16)
    color = rng.integers(0, 255, (height, width, 3), dtype=np.uint8)
    k = CameraIntrinsics(fx=2800.0, fy=2800.0, cx=width / 2, cy=height / 2, width=width, height=height)
    request = rgbd_request(depth, color, k, GraspOptions(num_points=50000, max_grasps=1000))
else:
    points = rng.uniform([-0.4, -0.3, 0.5], [0.4, 0.3, 0.9], (MAX_INPUT_POINTS, 3)).astype(np.float32)
    request = GraspRequest(points=npy_bytes(points), options=GraspOptions(num_points=50000, max_grasps=1000))
body = request.model_dump_json()
service = GraspService(Settings(max_body_bytes=1 << 30))
service.warm_up()
before_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
cpu, wall = time.process_time(), time.perf_counter()
response = asyncio.run(service.detect(GraspRequest.model_validate_json(body)))
print(json.dumps({"cpu_s": time.process_time() - cpu, "wall_s": time.perf_counter() - wall,
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "rss_before_mb": before_rss / 1024, "grasps": len(response.grasps), "body_mb": len(body) / 1e6}))
service.close()
"""
CASES = ("sample view", "1280x720 RGB-D frame", "3840x2160 RGB-D", "2,000,000-point cloud")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--out", type=Path, help="write each case's medians as JSON here too (docs/RESULTS.md reads it)")
    args = parser.parse_args()
    report = {"machine": machine(), "runs": args.runs, "cases": {}}
    print(f"machine: {report['machine']}")
    print("| request | body (MB) | CPU time (s) | wall (s) | peak RSS (MB) | RSS before it (MB) | grasps |")
    print("|---|---|---|---|---|---|---|")
    for case in CASES:
        runs = []
        for _ in range(args.runs):
            result = subprocess.run([sys.executable, "-c", CASE, case], cwd=ROOT, capture_output=True, text=True, timeout=600)
            if result.returncode != 0:
                raise SystemExit(f"{case}: {result.stderr[-2000:]}")
            runs.append(json.loads(result.stdout.strip().splitlines()[-1]))
        median = {key: statistics.median(run[key] for run in runs) for key in runs[0]}
        report["cases"][case] = median
        print(
            f"| {case} | {median['body_mb']:.1f} | {median['cpu_s']:.2f} | {median['wall_s']:.2f} | "
            f"{median['peak_rss_mb']:.0f} | {median['rss_before_mb']:.0f} | {median['grasps']:.0f} |"
        )
    if args.out is not None:
        write_json(report, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
