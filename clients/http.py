"""HTTP client of the grasp service (httpx), sync and async.

    client = GraspClient("http://127.0.0.1:8000")
    result = client.grasps_rgbd(depth_mm, color, intrinsics)     # -> clients.schemas.GraspResponse
    target = client.target(instance=result.instances[0].id, scene_id=result.scene_id)

Results are the service's own pydantic models. 503 answers are retried after their Retry-After
(bounded); a 4xx raises ``GraspServiceError`` carrying the server's field and message; timeouts
raise ``GraspServiceTimeout``, and a service that cannot be reached (refused, unknown host)
``GraspServiceUnreachable``; both are ``GraspServiceError`` subclasses with status 0.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass
from pathlib import Path

import httpx
import numpy as np
from PIL import Image

from clients.encoding import PinholeIntrinsics, cloud_request, pointcloud2_request, rgbd_request
from clients.schemas import GraspOptions, GraspRequest, GraspResponse, ModelInfo, TargetRequest, WorkspaceBox


class GraspServiceError(RuntimeError):
    """The service refused the request (4xx) or failed (5xx); ``field`` and ``problem`` come from it."""

    def __init__(self, status: int, detail, retry_after: float | None = None):
        self.status = status
        self.detail = detail
        if isinstance(detail, dict):
            self.field, self.problem = detail.get("field"), detail.get("problem")
        elif isinstance(detail, list) and detail:
            self.field = ".".join(str(part) for part in detail[0].get("loc", []))
            self.problem = detail[0].get("msg")
        else:
            self.field, self.problem = None, str(detail)
        super().__init__(f"HTTP {status}: {self.field + ': ' if self.field else ''}{self.problem}")
        self.retry_after = retry_after


class GraspServiceTimeout(GraspServiceError):
    def __init__(self, message: str):
        super().__init__(0, {"field": "timeout", "problem": message})


class GraspServiceUnreachable(GraspServiceError):
    def __init__(self, message: str):
        super().__init__(0, {"field": "server", "problem": message})


def _transport_error(error: httpx.TransportError, url: str) -> GraspServiceError:
    """The typed error of a request that got no answer."""
    if isinstance(error, httpx.TimeoutException):
        return GraspServiceTimeout(f"no answer from {url} within the timeout")
    return GraspServiceUnreachable(f"cannot reach {url} ({error or type(error).__name__})")


@dataclass(frozen=True)
class RetryPolicy:
    """Retry 503s after their Retry-After header, at most ``attempts`` times and ``max_wait`` s each."""

    attempts: int = 3
    max_wait: float = 10.0

    def delay(self, response: httpx.Response, attempt: int) -> float | None:
        """Seconds to wait before retrying, or None to stop and report."""
        if response.status_code != 503 or attempt >= self.attempts:
            return None
        try:
            return min(float(response.headers.get("retry-after", "1")), self.max_wait)
        except ValueError:
            return 1.0


def _parse(response: httpx.Response, model):
    if response.status_code >= 400:
        try:
            detail = response.json().get("detail")
        except ValueError:
            detail = response.text
        raise GraspServiceError(response.status_code, detail, response.headers.get("retry-after"))
    return model.model_validate_json(response.content)


def read_rgbd_files(color_path: str | Path, depth_path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(depth uint16 mm or float32 m, colour uint8) from a 16-bit depth PNG (or .npy) and a colour image."""
    depth_path = Path(depth_path)
    depth = np.load(depth_path, allow_pickle=False) if depth_path.suffix == ".npy" else np.asarray(Image.open(depth_path))
    return depth, np.asarray(Image.open(color_path).convert("RGB"))


class _Requests:
    """Request building shared by the sync and async clients."""

    @staticmethod
    def rgbd(depth, color, intrinsics: PinholeIntrinsics, options=None, camera_pose=None, workspace=None) -> dict:
        return rgbd_request(depth, color, intrinsics, options, camera_pose, workspace).model_dump(exclude_none=True)

    @staticmethod
    def cloud(points, colors=None, options=None, **fields) -> dict:
        return cloud_request(points, colors, options, **fields).model_dump(exclude_none=True)

    @staticmethod
    def pointcloud2(message, options=None, **fields) -> dict:
        return pointcloud2_request(message, options, **fields).model_dump(exclude_none=True)

    @staticmethod
    def target(instance, scene_id, pixel, point, scene: GraspRequest | None) -> tuple[str, dict]:
        body = TargetRequest(scene_id=scene_id, pixel=pixel, point=point, scene=scene).model_dump(exclude_none=True)
        return f"/grasps/{instance or 0}", body


def _auth(token: str | None) -> dict[str, str]:
    """The bearer header for a service started with SSCL_API_TOKEN."""
    return {"Authorization": f"Bearer {token}"} if token else {}


class GraspClient:
    def __init__(self, base_url: str, timeout: float = 30.0, retry: RetryPolicy = RetryPolicy(), transport=None, token: str | None = None):
        self.http = httpx.Client(base_url=base_url, timeout=timeout, transport=transport, headers=_auth(token))
        self.retry = retry

    def __enter__(self) -> GraspClient:
        return self

    def __exit__(self, *exc) -> None:
        self.http.close()

    def _post(self, path: str, body: dict) -> GraspResponse:
        attempt = 0
        while True:
            try:
                response = self.http.post(path, json=body)
            except httpx.TransportError as error:
                raise _transport_error(error, f"{self.http.base_url}{path}") from error
            wait = self.retry.delay(response, attempt)
            if wait is None:
                return _parse(response, GraspResponse)
            time.sleep(wait)
            attempt += 1

    def grasps(self, request: GraspRequest) -> GraspResponse:
        """``POST /grasps`` with a request built by ``clients.encoding`` (or by hand)."""
        return self._post("/grasps", request.model_dump(exclude_none=True))

    def grasps_rgbd(
        self,
        depth: np.ndarray,
        color: np.ndarray | None,
        intrinsics: PinholeIntrinsics,
        options: GraspOptions | None = None,
        camera_pose: np.ndarray | None = None,
        workspace: WorkspaceBox | None = None,
    ) -> GraspResponse:
        return self._post("/grasps", _Requests.rgbd(depth, color, intrinsics, options, camera_pose, workspace))

    def grasps_files(self, color_path, depth_path, intrinsics: PinholeIntrinsics, **kwargs) -> GraspResponse:
        depth, color = read_rgbd_files(color_path, depth_path)
        return self.grasps_rgbd(depth, color, intrinsics, **kwargs)

    def grasps_cloud(
        self, points: np.ndarray, colors: np.ndarray | None = None, options: GraspOptions | None = None, **fields
    ) -> GraspResponse:
        return self._post("/grasps", _Requests.cloud(points, colors, options, **fields))

    def grasps_pointcloud2(self, message: dict | bytes, options: GraspOptions | None = None, **fields) -> GraspResponse:
        """Grasps on a ``sensor_msgs/PointCloud2``: rosbridge's dict or the ROS 1 serialized bytes."""
        return self._post("/grasps", _Requests.pointcloud2(message, options, **fields))

    def target(
        self, instance: int | None = None, scene_id: str | None = None, pixel=None, point=None, scene: GraspRequest | None = None
    ) -> GraspResponse:
        return self._post(*_Requests.target(instance, scene_id, pixel, point, scene))

    def model(self) -> ModelInfo:
        return _parse(self.http.get("/v1/model"), ModelInfo)

    def ready(self) -> bool:
        return self.http.get("/readyz").status_code == 200


class AsyncGraspClient:
    def __init__(self, base_url: str, timeout: float = 30.0, retry: RetryPolicy = RetryPolicy(), transport=None, token: str | None = None):
        self.http = httpx.AsyncClient(base_url=base_url, timeout=timeout, transport=transport, headers=_auth(token))
        self.retry = retry

    async def __aenter__(self) -> AsyncGraspClient:
        return self

    async def __aexit__(self, *exc) -> None:
        await self.http.aclose()

    async def _post(self, path: str, body: dict) -> GraspResponse:
        attempt = 0
        while True:
            try:
                response = await self.http.post(path, json=body)
            except httpx.TransportError as error:
                raise _transport_error(error, f"{self.http.base_url}{path}") from error
            wait = self.retry.delay(response, attempt)
            if wait is None:
                return _parse(response, GraspResponse)
            await asyncio.sleep(wait)
            attempt += 1

    async def grasps_rgbd(
        self, depth, color, intrinsics: PinholeIntrinsics, options=None, camera_pose=None, workspace=None
    ) -> GraspResponse:
        return await self._post("/grasps", _Requests.rgbd(depth, color, intrinsics, options, camera_pose, workspace))

    async def grasps_cloud(self, points, colors=None, options=None, **fields) -> GraspResponse:
        return await self._post("/grasps", _Requests.cloud(points, colors, options, **fields))

    async def grasps_pointcloud2(self, message: dict | bytes, options=None, **fields) -> GraspResponse:
        return await self._post("/grasps", _Requests.pointcloud2(message, options, **fields))

    async def target(self, instance=None, scene_id=None, pixel=None, point=None, scene=None) -> GraspResponse:
        return await self._post(*_Requests.target(instance, scene_id, pixel, point, scene))

    async def model(self) -> ModelInfo:
        return _parse(await self.http.get("/v1/model"), ModelInfo)
