"""The service as deployed, ``python -m service`` in a process of its own on a free loopback port,
for the tools that measure or drive it (the benchmark, the arm experiment)."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import httpx


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@contextlib.contextmanager
def running_service(settings: dict[str, str] | None = None, ready_seconds: float = 120.0):
    """Starts the service with these SSCL_* ``settings`` on top of the environment, waits for
    ``/readyz``, yields its URL and its process, and stops it with SIGTERM (its drain) at the end.
    A SIGTERM to this process ends the block too (SystemExit), so that a tool stopped with ``kill``
    does not leave its service running."""
    port = free_port()
    environment = {**os.environ, "SSCL_HOST": "127.0.0.1", "SSCL_PORT": str(port), "SSCL_LOG_LEVEL": "WARNING", **(settings or {})}
    process = subprocess.Popen([sys.executable, "-m", "service"], env=environment)
    url = f"http://127.0.0.1:{port}"
    in_main_thread = threading.current_thread() is threading.main_thread()  # only there may a handler be set
    previous = signal.signal(signal.SIGTERM, _exit_on_sigterm) if in_main_thread else None
    try:
        deadline = time.monotonic() + ready_seconds
        while True:
            if process.poll() is not None:
                raise RuntimeError(f"the service exited with status {process.returncode} before it was ready")
            with contextlib.suppress(httpx.HTTPError):
                if httpx.get(f"{url}/readyz", timeout=2).status_code == 200:
                    break
            if time.monotonic() > deadline:
                raise RuntimeError(f"the service was not ready within {ready_seconds:.0f} s")
            time.sleep(0.2)
        yield url, process
    finally:
        process.terminate()
        try:
            process.wait(timeout=60)
        except subprocess.TimeoutExpired:
            process.kill()
        if in_main_thread:  # None: a handler not set from Python, which cannot be put back
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)


def _exit_on_sigterm(signum, _frame) -> None:
    raise SystemExit(128 + signum)
