"""Bounded load test against a running service on loopback (a benchmark, not a test).

    python -m tools.bench.loadtest --url http://127.0.0.1:8000 --clients 8 --seconds 30
    python -m tools.bench.loadtest --mode mixed --clients 4 --seconds 600     # the soak

``scenes``: each client posts the committed sample views in turn (distinct payloads, so the scene
cache does not answer for the model). ``mixed``: each client cycles through a valid scene, a
target query on the scene it got back, a hostile request and a client that hangs up before the
answer. Every request has the outcomes it may deliberately get (a 503 with Retry-After under
load, the named 4xx of a hostile case, a 404 naming ``scene_id`` once the cache has evicted a
scene); anything else, and every 5xx, is a failure. Reports throughput, p50/p99 latency of the
200s, the counts per kind and outcome, and the server's resident memory (from /metrics, once a
second): the median of each minute and the peak. Exits 1 on any failure, or when the last
minute's median is more than 10 % above the second minute's (the soak's leak check).
"""

from __future__ import annotations

import argparse
import base64
import io
import json
import re
import threading
import time
from collections import Counter
from dataclasses import dataclass

import httpx
import numpy as np
from PIL import Image

from clients.encoding import rgbd_request
from clients.schemas import GraspOptions
from model import SAMPLE_VIEWS
from model.geometry.camera import Intrinsics

SETTLE_SECONDS = 60.0  # the memory reference is the minute after this much of the run
MEMORY_GROWTH_LIMIT = 0.10


@dataclass(frozen=True)
class HostileCase:
    """A request the service must refuse with ``status`` (and never a 5xx)."""

    name: str
    status: int
    content: bytes
    content_type: str = "application/json"


def _bodies(num_points: int) -> list[dict]:
    bodies = []
    # The view files' images and intrinsics only, read with numpy: the load test needs no data engine.
    for path in sorted(SAMPLE_VIEWS.glob("scene_*_view_*.npz")):
        with np.load(path, allow_pickle=False) as view:
            depth, color, intrinsics = view["depth_image"], view["color_image"], Intrinsics.from_array(view["intrinsics"])
        request = rgbd_request(depth, color, intrinsics, GraspOptions(num_points=num_points))
        bodies.append(request.model_dump(mode="json", exclude_none=True))
    return bodies


def _png(width: int, height: int) -> bytes:
    buffer = io.BytesIO()
    Image.new("I;16", (width, height)).save(buffer, format="PNG")
    return buffer.getvalue()


def hostile_cases(body: dict) -> list[HostileCase]:
    """A few of the hostile suite's cases (tests/service/test_hostile_input.py), built on ``body``."""

    def variant(**changes) -> bytes:
        return json.dumps({**body, **changes}).encode()  # json writes NaN / Infinity as Python does

    sheared = [[1.0, 0.3, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    bomb = base64.b64encode(_png(20000, 20000)).decode()
    return [
        HostileCase("nan focal length", 422, variant(intrinsics={**body["intrinsics"], "fx": float("nan")})),
        HostileCase("infinite principal point", 422, variant(intrinsics={**body["intrinsics"], "cx": float("inf")})),
        HostileCase("sheared camera pose", 422, variant(camera_pose=sheared)),
        HostileCase("decompression bomb", 413, variant(depth=bomb)),
        HostileCase("truncated depth", 422, variant(depth=body["depth"][:200])),
        HostileCase("not json", 422, b"{ this is not json"),
        HostileCase("wrong content type", 422, b"depth=1", "text/plain"),
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tools.bench.loadtest", description=__doc__.splitlines()[0])
    parser.add_argument("--url", default="http://127.0.0.1:8000")
    parser.add_argument("--mode", choices=("scenes", "mixed"), default="scenes")
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--num-points", type=int, default=20000)
    args = parser.parse_args(argv)
    if not re.match(r"^http://(127\.\d+\.\d+\.\d+|localhost|\[::1\])(:\d+)?$", args.url):
        parser.error("the load test only targets loopback addresses")
    bodies = _bodies(args.num_points)
    cases = hostile_cases(bodies[0])
    kinds = ("scene",) if args.mode == "scenes" else ("scene", "target", "hostile", "disconnect")
    outcomes: Counter = Counter()
    failures: list[str] = []
    latencies, lock = [], threading.Lock()
    memory: list[tuple[float, float]] = []
    started = time.monotonic()
    deadline = started + args.seconds

    def record(kind: str, outcome: str, failed: bool = False, latency: float | None = None) -> None:
        with lock:
            outcomes[(kind, outcome)] += 1
            if failed:
                failures.append(f"{kind}: {outcome}")
            if latency is not None:
                latencies.append(latency)

    def post_scene(http: httpx.Client, index: int, sequence: int) -> tuple[str, int] | None:
        """A valid scene; returns its scene id and first instance when answered with one."""
        body = dict(bodies[sequence % len(bodies)])
        # a distinct min_score per request: a new scene id, so every request runs the model
        body["options"] = dict(body["options"], min_score=round(1e-6 * (index * 100000 + sequence), 6))
        began = time.perf_counter()
        response = http.post("/grasps", json=body)
        if response.status_code == 200:
            record("scene", "200", latency=time.perf_counter() - began)
            answer = response.json()
            return (answer["scene_id"], answer["instances"][0]["id"]) if answer["instances"] else None
        busy = response.status_code == 503 and "retry-after" in response.headers
        record("scene", str(response.status_code), failed=not busy)
        if busy:  # as a client should
            time.sleep(min(float(response.headers["retry-after"]), max(0.0, deadline - time.monotonic())))
        return None

    def ask_target(http: httpx.Client, scene: tuple[str, int] | None) -> None:
        if scene is None:
            return
        response = http.post(f"/grasps/{scene[1]}", json={"scene_id": scene[0]})
        evicted = response.status_code == 404 and response.json()["detail"].get("field") == "scene_id"
        record("target", str(response.status_code), failed=response.status_code not in (200, 503) and not evicted)

    def send_hostile(http: httpx.Client, case: HostileCase) -> None:
        response = http.post("/grasps", content=case.content, headers={"content-type": case.content_type})
        try:
            named = response.status_code == case.status and bool(response.json()["detail"])
        except ValueError:
            named = False
        record("hostile", f"{case.name}: {response.status_code}", failed=not named and response.status_code != 503)

    def hang_up(index: int, sequence: int) -> None:
        """A client that gives up 0.2 s into a scene: the server must free its slot."""
        body = dict(bodies[sequence % len(bodies)])
        body["options"] = dict(body["options"], min_score=round(1e-6 * (index * 100000 + sequence) + 0.5, 6))
        with httpx.Client(base_url=args.url, timeout=httpx.Timeout(10.0, read=0.2)) as impatient:
            try:
                response = impatient.post("/grasps", json=body)
                record("disconnect", f"answered {response.status_code}", failed=response.status_code >= 500 and response.status_code != 503)
            except httpx.ReadTimeout:
                record("disconnect", "hung up")

    def client(index: int) -> None:
        with httpx.Client(base_url=args.url, timeout=120) as http:
            sequence, scene = 0, None
            while time.monotonic() < deadline:
                kind = kinds[sequence % len(kinds)]
                try:
                    if kind == "scene":
                        scene = post_scene(http, index, sequence)
                    elif kind == "target":
                        ask_target(http, scene)
                    elif kind == "hostile":
                        send_hostile(http, cases[(sequence // len(kinds) + index) % len(cases)])
                    else:
                        hang_up(index, sequence)
                except httpx.HTTPError as error:
                    record(kind, f"error: {type(error).__name__}", failed=True)
                sequence += 1

    def watch_memory() -> None:
        with httpx.Client(base_url=args.url, timeout=10) as http:
            while time.monotonic() < deadline:
                text = http.get("/metrics").text
                match = re.search(r"^process_resident_memory_bytes (\S+)$", text, re.MULTILINE)
                if match:
                    memory.append((time.monotonic() - started, float(match.group(1))))
                time.sleep(1.0)

    threads = [threading.Thread(target=client, args=(i,)) for i in range(args.clients)] + [threading.Thread(target=watch_memory)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    elapsed = time.monotonic() - started
    print(f"{args.mode}: {args.clients} clients, {elapsed:.0f} s, {args.num_points} points: {sum(outcomes.values())} requests")
    print(f"throughput {outcomes[('scene', '200')] / elapsed:.2f} scene results/s")
    for (kind, outcome), count in sorted(outcomes.items()):
        print(f"  {kind:10s} {outcome:40s} {count}")
    if latencies:
        print(f"latency of scene 200s: p50 {1000 * np.percentile(latencies, 50):.0f} ms, p99 {1000 * np.percentile(latencies, 99):.0f} ms")
    status = 0
    if failures:
        print(f"FAILURES {len(failures)}: {sorted(set(failures))}")
        status = 1
    if memory:
        # A sample catches whatever is in flight then (up to ~150 MB a request), so the leak check
        # compares medians of whole minutes: the second minute against the last one.
        times, rss = np.array([at for at, _ in memory]), np.array([value for _, value in memory])
        end = times[-1]
        second_minute = rss[(times >= SETTLE_SECONDS) & (times < 2 * SETTLE_SECONDS)]
        last_minute = rss[times >= end - SETTLE_SECONDS]
        minutes = [np.median(rss[(times >= start) & (times < start + SETTLE_SECONDS)]) for start in np.arange(0.0, end, SETTLE_SECONDS)]
        print(
            "server RSS, median of each minute: "
            + ", ".join(f"{value / 2**20:.0f}" for value in minutes)
            + f" MB; peak {rss.max() / 2**20:.0f} MB"
        )
        if elapsed >= 3 * SETTLE_SECONDS and len(second_minute) and len(last_minute):
            growth = np.median(last_minute) / np.median(second_minute) - 1.0
            print(f"last minute against the second: {100 * growth:+.1f} %")
            if growth > MEMORY_GROWTH_LIMIT:
                print(f"FAILURE: memory grew more than {100 * MEMORY_GROWTH_LIMIT:.0f} % after the first minute")
                status = 1
    return status


if __name__ == "__main__":
    raise SystemExit(main())
