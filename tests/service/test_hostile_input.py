"""The findings of issue #11, each a case against a real uvicorn on loopback (and through gRPC):
a 4xx whose JSON body names the field and the problem, and a healthy server afterwards."""

from __future__ import annotations

import asyncio
import io
import json
import math
import signal
import subprocess
import sys
import threading
import time
import zlib
from pathlib import Path

import grpc
import httpx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from clients.schemas import GraspRequest
from service.app import create_app
from service.core import GraspService, Settings
from service.grpc_gen import grasp_pb2, grasp_pb2_grpc
from service.grpc_server import start_grpc_server
from tests.service.service_helpers import ServerThread, b64, free_port, png_bytes, rgbd_body

NON_FINITE = [math.nan, math.inf, -math.inf]


@pytest.fixture(scope="module")
def server(weights):
    with ServerThread(create_app(Settings(weights=weights, max_pixels=1280 * 720))) as url:
        with httpx.Client(base_url=url, timeout=60) as client:
            yield client


def _post_raw(client: httpx.Client, body: dict, path: str = "/grasps") -> httpx.Response:
    # Python's json writes NaN and Infinity, as a careless client would.
    return client.post(path, content=json.dumps(body, allow_nan=True), headers={"content-type": "application/json"})


def _assert_named_4xx(response: httpx.Response, status: int, field: str, client: httpx.Client) -> None:
    assert response.status_code == status, response.text
    detail = response.json()["detail"]  # the body is valid JSON
    text = json.dumps(detail)
    assert field in text, text
    assert client.get("/healthz").status_code == 200 and client.get("/readyz").status_code == 200


def _png_header_only(width: int, height: int) -> bytes:
    """A tiny PNG that declares width x height (a decompression bomb's header, truncated data)."""
    small = io.BytesIO()
    Image.new("I;16", (1, 1)).save(small, format="PNG")
    data = bytearray(small.getvalue())
    data[16:24] = width.to_bytes(4, "big") + height.to_bytes(4, "big")  # IHDR width, height
    data[29:33] = zlib.crc32(bytes(data[12:29])).to_bytes(4, "big")  # the IHDR chunk's CRC
    return bytes(data)


@pytest.mark.parametrize("name", ["fx", "fy", "cx", "cy", "depth_scale"])
@pytest.mark.parametrize("value", NON_FINITE)
def test_non_finite_intrinsics_are_a_named_422(server, view, name, value):
    body = rgbd_body(view)
    body["intrinsics"][name] = value
    _assert_named_4xx(_post_raw(server, body), 422, name, server)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    place=st.sampled_from(
        ["workspace.lower", "workspace.upper", "camera_pose", "options.min_score", "options.collision_threshold", "point"]
    ),
    value=st.sampled_from(NON_FINITE),
)
def test_non_finite_values_anywhere_are_a_named_422(server, view, place, value):
    body = rgbd_body(view)
    path = "/grasps"
    if place.startswith("workspace"):
        body["workspace"] = {"lower": [-1, -1, 0], "upper": [1, 1, 2]}
        body["workspace"][place.split(".")[1]][1] = value
    elif place == "camera_pose":
        body["camera_pose"] = np.eye(4).tolist()
        body["camera_pose"][0][3] = value
    elif place.startswith("options"):
        body["options"][place.split(".")[1]] = value
    else:
        body, path = {"scene": body, "point": [0.0, value, 0.5]}, "/grasps/0"
    _assert_named_4xx(_post_raw(server, body, path), 422, place.split(".")[-1], server)


@pytest.mark.parametrize(
    "pose, problem",
    [
        (np.diag([2.0, 2.0, 2.0, 1.0]), "orthonormal"),
        (np.array([[1, 0.3, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]), "orthonormal"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "reflection"),
        (np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]), "last row"),
    ],
)
def test_a_camera_pose_that_is_not_rigid_is_refused(server, view, pose, problem):
    response = server.post("/grasps", json=rgbd_body(view, camera_pose=pose.tolist()))
    _assert_named_4xx(response, 422, "camera_pose", server)
    assert problem in json.dumps(response.json())


def test_a_principal_point_outside_the_image_is_refused(server, view):
    body = rgbd_body(view)
    body["intrinsics"]["cx"] = -1e9
    _assert_named_4xx(server.post("/grasps", json=body), 422, "principal point", server)


@pytest.mark.parametrize("field", ["depth", "color"])
def test_decompression_bombs_and_images_past_the_pixel_budget_get_413(server, view, field):
    body = rgbd_body(view)
    body[field] = b64(_png_header_only(20000, 20000))
    _assert_named_4xx(server.post("/grasps", json=body), 413, field, server)


def test_a_large_constant_image_with_matching_intrinsics_is_refused_before_decoding(server, view):
    depth = np.full((2000, 2000), 700, dtype=np.uint16)
    body = rgbd_body(view)
    body["depth"] = b64(png_bytes(depth))
    body.pop("color")
    body["intrinsics"].update(width=2000, height=2000, cx=1000.0, cy=1000.0)
    _assert_named_4xx(server.post("/grasps", json=body), 413, "intrinsics", server)


def test_truncated_and_wrong_format_images_are_a_named_422(server, view):
    body = rgbd_body(view)
    body["depth"] = b64(png_bytes(view.depth_image)[:500])
    _assert_named_4xx(server.post("/grasps", json=body), 422, "depth", server)
    body = rgbd_body(view)
    body["color"] = b64(b"GIF89a" + bytes(100))
    _assert_named_4xx(server.post("/grasps", json=body), 422, "color", server)


def test_unknown_instance_and_unknown_scene_name_their_own_field(server, view):
    scene = server.post("/grasps", json=rgbd_body(view)).json()
    instance = server.post("/grasps/999", json={"scene_id": scene["scene_id"]})
    _assert_named_4xx(instance, 404, "instance", server)
    assert instance.json()["detail"]["field"] == "instance"
    missing = server.post("/grasps/1", json={"scene_id": "0123456789abcdef01234567"})
    assert missing.status_code == 404 and missing.json()["detail"]["field"] == "scene_id"


def test_the_same_cases_through_grpc(weights, view):
    async def run():
        service = GraspService(Settings(weights=weights, max_pixels=1280 * 720))
        service.warm_up()
        server, port = await start_grpc_server(service, "127.0.0.1", 0)
        k = rgbd_body(view)["intrinsics"]
        try:
            async with grpc.aio.insecure_channel(f"127.0.0.1:{port}") as channel:
                stub = grasp_pb2_grpc.GraspsStub(channel)
                cases = [
                    (
                        dict(depth=png_bytes(view.depth_image), intrinsics=grasp_pb2.Intrinsics(**{**k, "fx": math.nan})),
                        grpc.StatusCode.INVALID_ARGUMENT,
                        "fx",
                    ),
                    (
                        dict(depth=_png_header_only(20000, 20000), intrinsics=grasp_pb2.Intrinsics(**k)),
                        grpc.StatusCode.RESOURCE_EXHAUSTED,
                        "depth",
                    ),
                    (
                        dict(
                            depth=png_bytes(view.depth_image),
                            intrinsics=grasp_pb2.Intrinsics(**k),
                            camera_pose=np.diag([2.0, 2, 2, 1]).ravel().tolist(),
                        ),
                        grpc.StatusCode.INVALID_ARGUMENT,
                        "camera_pose",
                    ),
                ]
                status_codes = {413: grpc.StatusCode.RESOURCE_EXHAUSTED, 422: grpc.StatusCode.INVALID_ARGUMENT}
                cases += [(dict(points=data), status_codes[status], "points") for data, status in _cloud_cases().values()]
                intrinsics = grasp_pb2.Intrinsics(**k)
                wrong_depths = (png_bytes((view.depth_image // 256).astype(np.uint8)), png_bytes(view.color_image), b"not an image")
                cases += [(dict(depth=depth, intrinsics=intrinsics), grpc.StatusCode.INVALID_ARGUMENT, "depth") for depth in wrong_depths]
                small_colour = png_bytes(view.color_image[::2, ::2].copy())
                cases.append(
                    (
                        dict(depth=png_bytes(view.depth_image), color=small_colour, intrinsics=intrinsics),
                        grpc.StatusCode.INVALID_ARGUMENT,
                        "color",
                    )
                )
                for fields, code, named in cases:
                    with pytest.raises(grpc.aio.AioRpcError) as caught:
                        await stub.DetectGrasps(grasp_pb2.GraspRequest(**fields))
                    assert caught.value.code() == code and named in caught.value.details()
                    json.loads(caught.value.details())
                scene = await stub.DetectGrasps(
                    grasp_pb2.GraspRequest(depth=png_bytes(view.depth_image), intrinsics=grasp_pb2.Intrinsics(**k))
                )
                with pytest.raises(grpc.aio.AioRpcError) as caught:
                    await stub.TargetGrasps(grasp_pb2.TargetRequest(scene_id=scene.scene_id, instance=999))
                assert caught.value.code() == grpc.StatusCode.NOT_FOUND and json.loads(caught.value.details())["field"] == "instance"
        finally:
            await server.stop(grace=0)
            service.close()

    asyncio.run(run())


def test_with_a_token_every_route_but_healthz_needs_it(weights, view):
    with ServerThread(create_app(Settings(weights=weights, api_token="s3cret"))) as url:
        with httpx.Client(base_url=url, timeout=60) as client:
            assert client.get("/healthz").status_code == 200
            for response in (
                client.get("/readyz"),
                client.get("/v1/model"),
                client.post("/grasps", json=rgbd_body(view)),
                client.get("/metrics"),
                client.get("/readyz", headers={"Authorization": "Bearer wrong"}),
            ):
                assert response.status_code == 401 and response.json()["detail"]["field"] == "authorization"
                assert response.headers["www-authenticate"] == "Bearer"
            from clients.http import GraspClient

            with GraspClient(url, token="s3cret") as authorized:
                assert authorized.http.get("/readyz").status_code == 200


def test_grpc_refuses_calls_without_the_token(weights, view):
    async def run():
        service = GraspService(Settings(weights=weights, api_token="s3cret"))
        service.warm_up()
        server, port = await start_grpc_server(service, "127.0.0.1", 0)
        k = rgbd_body(view)["intrinsics"]
        request = grasp_pb2.GraspRequest(depth=png_bytes(view.depth_image), intrinsics=grasp_pb2.Intrinsics(**k))
        try:
            async with grpc.aio.insecure_channel(f"127.0.0.1:{port}") as channel:
                stub = grasp_pb2_grpc.GraspsStub(channel)
                with pytest.raises(grpc.aio.AioRpcError) as caught:
                    await stub.DetectGrasps(request)
                assert caught.value.code() == grpc.StatusCode.UNAUTHENTICATED
                assert json.loads(caught.value.details())["field"] == "authorization"
                answer = await stub.DetectGrasps(request, metadata=(("authorization", "Bearer s3cret"),))
                assert answer.scene_id
        finally:
            await server.stop(grace=0)
            service.close()

    asyncio.run(run())


@pytest.mark.parametrize("content", [None, b"not a safetensors file"])
def test_missing_or_corrupt_weights_end_the_process_with_one_line(tmp_path, content):

    weights = tmp_path / "weights.safetensors"
    if content is not None:
        weights.write_bytes(content)
    environment = {"SSCL_WEIGHTS": str(weights), "SSCL_PORT": "0", "PATH": "/usr/bin:/bin"}
    result = subprocess.run(
        [sys.executable, "-m", "service"],
        env=environment,
        capture_output=True,
        text=True,
        timeout=120,
        cwd=Path(__file__).resolve().parents[2],
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sscl-grasp: cannot start:") and "Traceback" not in result.stderr, result.stderr


@pytest.mark.slow
def test_sigterm_drains_in_flight_work_then_exits_zero(weights, view):

    port = free_port()
    environment = {"SSCL_WEIGHTS": str(weights), "SSCL_PORT": str(port), "SSCL_REQUEST_TIMEOUT_S": "60", "PATH": "/usr/bin:/bin"}
    process = subprocess.Popen(
        [sys.executable, "-m", "service"],
        env=environment,
        cwd=Path(__file__).resolve().parents[2],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    url = f"http://127.0.0.1:{port}"
    try:
        with httpx.Client(base_url=url, timeout=120) as client:
            deadline = time.monotonic() + 120
            while True:
                try:
                    if client.get("/readyz").status_code == 200:
                        break
                except httpx.TransportError:
                    pass
                assert time.monotonic() < deadline and process.poll() is None, (
                    process.stderr.read() if process.poll() is not None else "timeout"
                )
                time.sleep(0.2)
            slow: dict = {}
            body = rgbd_body(view, num_points=50000)
            worker = threading.Thread(target=lambda: slow.update(response=client.post("/grasps", json=body)))
            worker.start()
            while "sscl_queue_depth 1.0" not in client.get("/metrics").text:
                assert worker.is_alive(), "the slow request ended before SIGTERM"
                time.sleep(0.01)
            process.send_signal(signal.SIGTERM)
            time.sleep(0.3)
            assert client.get("/readyz").status_code == 503
            refused = client.post("/grasps", json=rgbd_body(view, num_points=2048))
            assert refused.status_code == 503 and "retry-after" in refused.headers
            worker.join(timeout=120)
            assert slow["response"].status_code == 200  # the in-flight request finished
        assert process.wait(timeout=30) == 0
    finally:
        if process.poll() is None:
            process.kill()


def test_the_scene_cache_is_bounded_in_bytes_as_well_as_entries(weights, view):

    requests = [GraspRequest.model_validate({**rgbd_body(view), "options": {"num_points": 2048 + i}}) for i in range(4)]

    async def cache_after_all(cache_bytes: int) -> tuple[list[str], list[str], int, int]:
        service = GraspService(Settings(weights=weights, cache_size=32, cache_bytes=cache_bytes))
        try:
            ids = [(await service.detect(request)).scene_id for request in requests]
            last = service._cache.get(ids[-1])
            return ids, [i for i in ids if i in service._cache], service._cache_bytes, last.nbytes if last else 0
        finally:
            service.close()

    ids, kept, total, scene_bytes = asyncio.run(cache_after_all(2**30))
    assert kept == ids and total > 4 * 0.9 * scene_bytes > 0
    ids, kept, total, _ = asyncio.run(cache_after_all(int(2.5 * scene_bytes)))
    assert kept == ids[-2:] and total <= 2.5 * scene_bytes  # the two most recent
    ids, kept, total, _ = asyncio.run(cache_after_all(1))
    assert kept == [] and total == 0  # a scene over the whole budget is not kept


def _npy_header_only(rows: int) -> bytes:
    """A .npy that declares (rows, 3) float32 and holds no data: a cloud too large to load."""
    stream = io.BytesIO()
    np.lib.format.write_array_header_1_0(stream, {"descr": "<f4", "fortran_order": False, "shape": (rows, 3)})
    return stream.getvalue()


def _npy(array) -> bytes:
    stream = io.BytesIO()
    np.save(stream, array, allow_pickle=True)
    return stream.getvalue()


def _cloud_cases():
    return {
        "empty cloud": (_npy(np.zeros((0, 3), np.float32)), 422),
        "1-point cloud": (_npy(np.array([[0.0, 0.0, 0.5]], np.float32)), 422),
        "all-NaN cloud": (_npy(np.full((100, 3), np.nan, np.float32)), 422),
        "10-million-point cloud": (_npy_header_only(10_000_000), 413),
        "pickled .npy": (_npy(np.array([{"points": 1}], dtype=object)), 422),
        "not a .npy": (b"PK\x03\x04 a zip, not an array", 422),
    }


@pytest.mark.parametrize("case", sorted(_cloud_cases()))
def test_hostile_point_clouds_get_a_named_4xx(server, case):
    data, status = _cloud_cases()[case]
    _assert_named_4xx(_post_raw(server, {"points": b64(data)}), status, "points", server)


def test_depth_images_of_the_wrong_kind_or_size_are_a_named_422(server, view):
    depth_8bit = (view.depth_image // 256).astype(np.uint8)
    jpeg = io.BytesIO()
    Image.fromarray(view.color_image).save(jpeg, format="JPEG")
    for depth, field in ((png_bytes(depth_8bit), "depth"), (png_bytes(view.color_image), "depth"), (jpeg.getvalue(), "depth")):
        _assert_named_4xx(_post_raw(server, rgbd_body(view, depth=b64(depth))), 422, field, server)
    small_colour = png_bytes(view.color_image[::2, ::2].copy())
    _assert_named_4xx(_post_raw(server, rgbd_body(view, color=b64(small_colour))), 422, "color", server)


def test_wrong_content_type_and_broken_multipart_are_a_named_422(server, view):
    body = rgbd_body(view)
    text = server.post("/grasps", content=b"depth=...", headers={"content-type": "text/plain"})
    _assert_named_4xx(text, 422, "content-type", server)
    form = {"intrinsics": json.dumps(body["intrinsics"])}
    depth = ("depth.png", png_bytes(view.depth_image), "image/png")
    _assert_named_4xx(
        server.post("/grasps", data=form, files={"color": ("c.png", png_bytes(view.color_image), "image/png")}), 422, "depth", server
    )
    duplicated = server.post("/grasps", data=form, files=[("depth", depth), ("depth", depth)])
    _assert_named_4xx(duplicated, 422, "depth", server)
    assert "more than once" in duplicated.text
