"""Faults of issue #11 against a real uvicorn on loopback: a client that leaves while queued
frees its slot, and a request past the timeout gets 504 and leaves the worker free afterwards."""

from __future__ import annotations

import threading
import time

import httpx
import pytest

from service.app import create_app
from service.core import GraspService, Settings
from tests.service.service_helpers import ServerThread, rgbd_body


class HeldPlanner:
    """Wraps the planner so that each plan waits until the test lets it go."""

    def __init__(self, service: GraspService):
        self.plan = service.planner.plan
        self.go = threading.Event()
        service.planner.plan = self

    def __call__(self, *args, **kwargs):
        assert self.go.wait(30), "the test never released the planner"
        return self.plan(*args, **kwargs)


def _wait_for(condition, seconds: float = 10.0) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return False


def _post_in_background(url: str, body: dict, results: list, timeout: float = 60.0) -> threading.Thread:
    def post():
        try:
            results.append(httpx.post(f"{url}/grasps", json=body, timeout=timeout).status_code)
        except httpx.TimeoutException:
            results.append("client gave up")

    thread = threading.Thread(target=post, daemon=True)
    thread.start()
    return thread


@pytest.fixture
def held_service(weights):
    settings = Settings(weights=weights, workers=1, queue_size=1, request_timeout_s=30)
    service = GraspService(settings)
    with ServerThread(create_app(settings, service)) as url:
        held = HeldPlanner(service)  # after the start-up's warm-up plan
        yield service, held, url, settings
        held.go.set()


def test_a_client_that_leaves_while_queued_frees_its_slot(held_service, view):
    service, held, url, _settings = held_service
    first, gone, third = (rgbd_body(view, num_points=n) for n in (2048, 2049, 2050))  # three scenes: no cache hits
    results: list = []
    running = _post_in_background(url, first, results)
    assert _wait_for(lambda: service.in_flight == 1)
    leaving = _post_in_background(url, gone, results, timeout=1.0)  # queued behind the first, then the client leaves
    assert _wait_for(lambda: service.in_flight == 2)
    leaving.join(10)
    assert _wait_for(lambda: service.in_flight == 1), "the departed client still holds its queue slot"
    waiting = _post_in_background(url, third, results)  # takes the freed slot instead of a 503
    assert _wait_for(lambda: service.in_flight == 2)
    held.go.set()
    running.join(60)
    waiting.join(60)
    assert sorted(map(str, results)) == ["200", "200", "client gave up"]


def test_a_request_past_the_timeout_gets_504_and_the_worker_is_free_afterwards(weights, view):
    # long enough for the second, free plan (with the refinement) on a loaded CI machine
    settings = Settings(weights=weights, workers=1, queue_size=1, request_timeout_s=5.0)
    service = GraspService(settings)
    with ServerThread(create_app(settings, service)) as url:
        held = HeldPlanner(service)
        slow = httpx.post(f"{url}/grasps", json=rgbd_body(view), timeout=30)
        assert slow.status_code == 504 and slow.json()["detail"]["field"] == "service"
        held.go.set()  # the timed-out plan ends on its own; its worker then serves the next request
        assert _wait_for(lambda: service.in_flight == 0)
        again = httpx.post(f"{url}/grasps", json=rgbd_body(view, num_points=2049), timeout=30)
        assert again.status_code == 200, again.text
        assert httpx.get(f"{url}/readyz", timeout=5).status_code == 200
