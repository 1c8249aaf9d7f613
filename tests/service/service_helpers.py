"""Shared builders for the service tests: encoded sample observations and a running server."""

from __future__ import annotations

import threading
import time

import uvicorn

from clients.encoding import b64, intrinsics_schema, jpeg_bytes, npy_bytes, png_bytes, rgbd_request  # noqa: F401
from clients.schemas import GraspOptions
from model.data.views import View
from tools.serving import free_port  # noqa: F401  (the tests' import of it)


def intrinsics_json(view: View) -> dict:
    return intrinsics_schema(view.intrinsics).model_dump(exclude={"depth_scale"})


def rgbd_body(view: View, num_points: int = 2048, **extra) -> dict:
    """A JSON /grasps body with the view's depth PNG (mm) and colour PNG."""
    request = rgbd_request(view.depth_image, view.color_image, view.intrinsics, GraspOptions(num_points=num_points))
    body = request.model_dump(exclude_none=True)
    body.update(extra)
    return body


class ServerThread:
    """A real uvicorn server on loopback, in a thread; ``with ServerThread(app) as url: ...``."""

    def __init__(self, app, port: int | None = None):
        self.port = port or free_port()
        self.server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=self.port, log_level="warning"))
        self.thread = threading.Thread(target=self.server.run, daemon=True)

    def __enter__(self) -> str:
        self.thread.start()
        deadline = time.monotonic() + 60
        while not self.server.started:
            if time.monotonic() > deadline or not self.thread.is_alive():
                raise RuntimeError("uvicorn did not start")
            time.sleep(0.05)
        return f"http://127.0.0.1:{self.port}"

    def __exit__(self, *exc) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=30)
