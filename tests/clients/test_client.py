"""The HTTP client against the real service on loopback: results, 4xx errors, 503 retries, timeouts."""

import asyncio

import httpx
import numpy as np
import pytest

from clients.http import AsyncGraspClient, GraspClient, GraspServiceError, GraspServiceTimeout, RetryPolicy
from clients.schemas import GraspOptions, GraspResponse
from service.app import create_app
from service.core import Settings
from tests.service.service_helpers import ServerThread

OPTIONS = GraspOptions(num_points=2048, collision_threshold=0.0)


@pytest.fixture(scope="module")
def server(weights):
    with ServerThread(create_app(Settings(weights=weights))) as url:
        yield url


def test_sync_client_rgbd_cloud_and_target(server, view):
    with GraspClient(server) as client:
        assert client.ready() and client.model().name == "sscl"
        result = client.grasps_rgbd(view.depth_image, view.color_image, view.intrinsics, OPTIONS)
        assert isinstance(result, GraspResponse) and result.instances
        cloud = client.grasps_cloud(view.points, view.colors, OPTIONS)
        assert isinstance(cloud, GraspResponse)
        target = client.target(instance=result.instances[0].id, scene_id=result.scene_id)
        assert all(g.instance_id == result.instances[0].id for g in target.grasps)


def test_4xx_raises_with_the_servers_field_and_message(server, view):
    with GraspClient(server) as client:
        with pytest.raises(GraspServiceError) as error:
            client.grasps_rgbd(np.zeros_like(view.depth_image), view.color_image, view.intrinsics, OPTIONS)
        assert error.value.status == 422 and error.value.field == "depth" and "valid" in error.value.problem
        with pytest.raises(GraspServiceError) as error:
            client.target(instance=1, scene_id="0123456789abcdef01234567")
        assert error.value.status == 404 and "0123456789abcdef01234567" in str(error.value)


def test_async_client(server, view):
    async def scenario():
        async with AsyncGraspClient(server) as client:
            result = await client.grasps_rgbd(view.depth_metres, view.color_image, view.intrinsics, OPTIONS)
            assert result.instances
            return (await client.model()).parameters

    assert asyncio.run(scenario()) > 1_000_000


def test_503_is_retried_after_retry_after():
    calls = []

    def handler(request):
        calls.append(request)
        if len(calls) < 3:
            return httpx.Response(503, headers={"Retry-After": "0"}, json={"detail": {"field": "service", "problem": "busy"}})
        return httpx.Response(422, json={"detail": {"field": "depth", "problem": "bad"}})

    client = GraspClient("http://127.0.0.1:1", transport=httpx.MockTransport(handler), retry=RetryPolicy(attempts=5))
    with pytest.raises(GraspServiceError) as error:
        client.grasps_cloud(np.zeros((10, 3)))
    assert len(calls) == 3 and error.value.status == 422
    gives_up = GraspClient(
        "http://127.0.0.1:1",
        transport=httpx.MockTransport(lambda r: httpx.Response(503, headers={"Retry-After": "0"}, json={"detail": "busy"})),
        retry=RetryPolicy(attempts=2),
    )
    with pytest.raises(GraspServiceError) as error:
        gives_up.grasps_cloud(np.zeros((10, 3)))
    assert error.value.status == 503


def test_timeout_is_reported():
    def slow(request):
        raise httpx.ReadTimeout("too slow", request=request)

    with pytest.raises(GraspServiceTimeout):
        GraspClient("http://127.0.0.1:1", transport=httpx.MockTransport(slow)).grasps_cloud(np.zeros((10, 3)))
