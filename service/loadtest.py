"""Bounded load test against a running service on loopback (a benchmark, not a test).

    python -m service.loadtest --url http://127.0.0.1:8000 --clients 8 --seconds 30

Each client posts the committed sample views in turn (distinct payloads, so the scene cache does
not answer for the model). Reports throughput, p50/p99 latency of 200s, the number of 503s, any
other failure, and the server's peak resident memory (from /metrics) seen during the run.
"""

from __future__ import annotations

import argparse
import re
import threading
import time
from pathlib import Path

import httpx
import numpy as np

from clients.encoding import rgbd_request
from clients.schemas import GraspOptions
from model.data.views import load_view, view_paths

SAMPLE = Path(__file__).resolve().parents[1] / "tests" / "data" / "sample"


def _bodies(num_points: int) -> list[dict]:
    bodies = []
    for path in view_paths(SAMPLE):
        view = load_view(path)
        request = rgbd_request(view.depth_image, view.color_image, view.intrinsics, GraspOptions(num_points=num_points))
        bodies.append(request.model_dump(exclude_none=True))
    return bodies


def _rss(client: httpx.Client) -> float:
    text = client.get("/metrics").text
    match = re.search(r"^process_resident_memory_bytes (\S+)$", text, re.MULTILINE)
    return float(match.group(1)) if match else float("nan")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m service.loadtest", description=__doc__.splitlines()[0])
    parser.add_argument("--url", default="http://127.0.0.1:8000")
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--num-points", type=int, default=20000)
    args = parser.parse_args(argv)
    if not re.match(r"^http://(127\.\d+\.\d+\.\d+|localhost|\[::1\])(:\d+)?$", args.url):
        parser.error("the load test only targets loopback addresses")
    bodies = _bodies(args.num_points)
    latencies, codes, lock = [], [], threading.Lock()
    deadline = time.monotonic() + args.seconds
    peak_rss = [0.0]

    def client(index: int) -> None:
        with httpx.Client(base_url=args.url, timeout=120) as http:
            sequence = 0
            while time.monotonic() < deadline:
                body = dict(bodies[sequence % len(bodies)])
                # a distinct min_score per request: a new scene id, so every request runs the model
                body["options"] = dict(body["options"], min_score=round(1e-6 * (index * 100000 + sequence), 6))
                started = time.perf_counter()
                retry_after = 0.0
                try:
                    response = http.post("/grasps", json=body)
                    code = response.status_code
                    retry_after = float(response.headers.get("retry-after", 0)) if code == 503 else 0.0
                except httpx.HTTPError as error:
                    code = f"error: {type(error).__name__}"
                with lock:
                    codes.append(code)
                    if code == 200:
                        latencies.append(time.perf_counter() - started)
                sequence += 1
                time.sleep(min(retry_after, max(0.0, deadline - time.monotonic())))  # as a client should

    def watch_memory() -> None:
        with httpx.Client(base_url=args.url, timeout=10) as http:
            while time.monotonic() < deadline:
                peak_rss[0] = max(peak_rss[0], _rss(http))
                time.sleep(0.5)

    threads = [threading.Thread(target=client, args=(i,)) for i in range(args.clients)] + [threading.Thread(target=watch_memory)]
    started = time.monotonic()
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    elapsed = time.monotonic() - started
    ok = codes.count(200)
    busy = codes.count(503)
    other = [c for c in codes if c not in (200, 503)]
    print(f"{args.clients} clients, {elapsed:.0f} s, {args.num_points} points: {len(codes)} requests")
    print(f"throughput {ok / elapsed:.2f} grasp results/s; 503s {busy}; other failures {len(other)} {sorted(set(map(str, other)))}")
    if latencies:
        print(f"latency of 200s: p50 {1000 * np.percentile(latencies, 50):.0f} ms, p99 {1000 * np.percentile(latencies, 99):.0f} ms")
    print(f"server peak RSS {peak_rss[0] / 2**20:.0f} MB")
    return 0 if not other else 1


if __name__ == "__main__":
    raise SystemExit(main())
