"""The grasp service: routes, validation (a named 4xx for every bad input), limits, gRPC, OpenAPI."""

from __future__ import annotations

import asyncio
import concurrent.futures
import io
import json

import grpc
import httpx
import numpy as np
import open3d as o3d
import pytest
import schemathesis
import torch
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings

from clients.schemas import GraspRequest
from model.net.checkpoint import BUNDLED_WEIGHTS
from model.pipeline import planner as planner_module
from model.pipeline.nms import rotation_distance
from model.pipeline.planner import OperatingPoint, PlannerOptions
from service.app import create_app
from service.core import GraspService, Settings, scene_hash
from service.grpc_gen import grasp_pb2, grasp_pb2_grpc
from service.grpc_server import start_grpc_server
from service.openapi import SPEC_PATH, render_spec
from tests.service.service_helpers import ServerThread, b64, intrinsics_json, jpeg_bytes, npy_bytes, png_bytes, rgbd_body


@pytest.fixture(scope="module")
def client(weights):
    with TestClient(create_app(Settings(weights=weights))) as test_client:
        yield test_client


def _detail(response) -> str:
    return json.dumps(response.json()["detail"])


def test_openapi_spec_is_checked_in_and_current():
    assert SPEC_PATH.read_text() == render_spec(), "openapi/openapi.json is stale: run `make openapi`"


def test_json_and_multipart_give_the_same_scene(client, view):
    body = rgbd_body(view)
    first = client.post("/grasps", json=body)
    assert first.status_code == 200, first.text
    result = first.json()
    assert result["frame"] == "camera" and result["model"]["name"] == "sscl"
    assert set(result["timings_ms"]) >= {"forward", "cluster", "nms", "total"}
    files = {
        "depth": ("depth.png", png_bytes(view.depth_image), "image/png"),
        "color": ("color.png", png_bytes(view.color_image), "image/png"),
    }
    form = {"intrinsics": json.dumps(body["intrinsics"]), "options": json.dumps(body["options"])}
    second = client.post("/grasps", files=files, data=form)
    assert second.status_code == 200, second.text
    assert second.json()["scene_id"] == result["scene_id"]  # content hash, whatever the encoding


def test_files_are_bytes_inside_and_base64_only_in_json(view):
    encoded = png_bytes(view.depth_image)
    k = {"fx": 600.0, "fy": 600.0, "cx": 320.0, "cy": 240.0, "width": 640, "height": 480}
    from_json = GraspRequest.model_validate_json(json.dumps({"depth": b64(encoded), "intrinsics": k}))
    from_bytes = GraspRequest(depth=encoded, intrinsics=k)
    assert from_json.depth == from_bytes.depth == encoded
    assert json.loads(from_bytes.model_dump_json())["depth"] == b64(encoded)
    assert scene_hash(from_json) == scene_hash(from_bytes) != scene_hash(GraspRequest(depth=encoded[:-1] + b"x", intrinsics=k))
    with pytest.raises(ValueError, match="not valid base64"):
        GraspRequest.model_validate({"depth": "not base64!", "intrinsics": k})


def test_jpeg_colour_float_depth_and_point_clouds_are_accepted(client, view):
    body = rgbd_body(view, color=b64(jpeg_bytes(view.color_image)), depth=b64(npy_bytes(view.depth_metres)))
    assert client.post("/grasps", json=body).status_code == 200
    cloud = np.column_stack([view.points, view.colors]).astype(np.float32)
    response = client.post("/grasps", json={"points": b64(npy_bytes(cloud)), "options": {"num_points": 2048}})
    assert response.status_code == 200, response.text
    ply = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(view.points.astype(np.float64)))
    path = "/tmp/sscl-test-cloud.ply"
    o3d.io.write_point_cloud(path, ply)
    upload = client.post(
        "/grasps",
        files={"points": ("scene.ply", open(path, "rb").read(), "application/octet-stream")},
        data={"options": json.dumps({"num_points": 2048})},
    )
    assert upload.status_code == 200, upload.text


def test_graspnet_format_returns_a_17_column_npy(client, view):
    response = client.post("/grasps", params={"format": "graspnet"}, json=rgbd_body(view))
    assert response.status_code == 200
    assert np.load(io.BytesIO(response.content)).shape[1:] == (17,)


def _bad_bodies(view):
    good = rgbd_body(view)
    small = dict(good["intrinsics"], width=320, height=240, cx=160.0, cy=120.0)
    depth_float = view.depth_metres.copy()
    nan_depth = depth_float.copy()
    nan_depth[100, 100] = np.nan
    return {
        "depth size differs from intrinsics": ({**good, "intrinsics": small}, "depth"),
        "colour size differs from depth": ({**good, "color": b64(png_bytes(view.color_image[:200]))}, "color"),
        "corrupt PNG": ({**good, "depth": b64(b"\x89PNG\r\n\x1a\n" + b"garbage" * 10)}, "depth"),
        "corrupt JPEG": ({**good, "color": b64(b"\xff\xd8\xff\xe0" + b"garbage" * 10)}, "color"),
        "8-bit depth PNG": ({**good, "depth": b64(png_bytes((view.depth_image // 256).astype(np.uint8)))}, "depth"),
        "integer .npy depth": ({**good, "depth": b64(npy_bytes(view.depth_image.astype(np.int32)))}, "depth"),
        "NaN depth": ({**good, "depth": b64(npy_bytes(nan_depth))}, "depth"),
        "inf depth": ({**good, "depth": b64(npy_bytes(np.where(depth_float > 0, np.inf, 0).astype(np.float32)))}, "depth"),
        "all-zero depth": ({**good, "depth": b64(png_bytes(np.zeros_like(view.depth_image)))}, "depth"),
        "zero focal length": ({**good, "intrinsics": dict(good["intrinsics"], fx=0.0)}, "fx"),
        "negative focal length": ({**good, "intrinsics": dict(good["intrinsics"], fy=-5.0)}, "fy"),
        "too many points": ({**good, "options": {"num_points": 10_000_000}}, "num_points"),
        "foreground threshold above 1": ({**good, "options": {"foreground_threshold": 1.5}}, "foreground_threshold"),
        "negative distinct distance": ({**good, "options": {"distinct_distance": -0.01}}, "distinct_distance"),
        "height limit not a number": ({**good, "options": {"instance_height_limit": "tall"}}, "instance_height_limit"),
        "sheet factor above 1": ({**good, "options": {"instance_sheet_factor": 2.0}}, "instance_sheet_factor"),
        "crosswise fill not a boolean": ({**good, "options": {"crosswise_fill": "sometimes"}}, "crosswise_fill"),
        "geometric fill not a boolean": ({**good, "options": {"geometric_fill": "maybe"}}, "geometric_fill"),
        "unknown collision gripper": ({**good, "options": {"collision_gripper": "robotiq-3f"}}, "collision_gripper"),
        "collision gripper as a path": (
            {**good, "options": {"collision_gripper": "model/config/grippers/graspnet.yaml"}},
            "collision_gripper",
        ),
        "empty workspace": ({**good, "workspace": {"lower": [5, 5, 5], "upper": [6, 6, 6]}}, "workspace"),
        "unknown option": ({**good, "options": {"bogus": 1}}, "bogus"),
        "unknown field": ({**good, "dpeth": "x"}, "dpeth"),
        "invalid base64": ({**good, "depth": "not base64!"}, "depth"),
        "no input": ({"options": {}}, "depth"),
        "NaN points": ({"points": b64(npy_bytes(np.full((10, 3), np.nan, np.float32)))}, "points"),
        "object .npy": ({"points": b64(npy_bytes(np.array([{"a": 1}], dtype=object)))}, "points"),
    }


BAD_CASES = [
    "depth size differs from intrinsics",
    "colour size differs from depth",
    "corrupt PNG",
    "corrupt JPEG",
    "8-bit depth PNG",
    "integer .npy depth",
    "NaN depth",
    "inf depth",
    "all-zero depth",
    "zero focal length",
    "negative focal length",
    "too many points",
    "foreground threshold above 1",
    "negative distinct distance",
    "height limit not a number",
    "crosswise fill not a boolean",
    "geometric fill not a boolean",
    "unknown collision gripper",
    "collision gripper as a path",
    "empty workspace",
    "unknown option",
    "unknown field",
    "invalid base64",
    "no input",
    "NaN points",
    "object .npy",
]


@pytest.mark.parametrize("case", BAD_CASES)
def test_bad_input_gets_a_422_naming_the_field(client, view, case):
    body, field = _bad_bodies(view)[case]
    response = client.post("/grasps", json=body)
    assert response.status_code == 422, response.text
    assert field in _detail(response)


def test_unsupported_content_type_and_oversized_bodies(client, weights, view):
    response = client.post("/grasps", content=b"x", headers={"content-type": "text/plain"})
    assert response.status_code == 422 and "content-type" in _detail(response)
    with TestClient(create_app(Settings(weights=weights, max_body_bytes=10_000))) as small:
        response = small.post("/grasps", json=rgbd_body(view))
        assert response.status_code == 413 and "limit" in _detail(response)


def test_target_queries_by_id_pixel_and_point(client, view):
    # Without the height rank (options.instance_height_limit) and the geometric fill (its grasps carry
    # no network figure), both tested apart: the rest of the rank from the response alone.
    body = rgbd_body(view, options={"num_points": 2048, "collision_threshold": 0.0, "instance_height_limit": 0.0, "geometric_fill": False})
    scene = client.post("/grasps", json=body).json()
    assert scene["instances"], "the sample has objects"
    # The rank: the network's probabilities x the instance's confidence^power x the fit's quality^2,
    # and for a grasp filled crosswise, x the least score above 0 of the network's own.
    confidence, power = {i["id"]: i["confidence"] for i in scene["instances"]}, PlannerOptions().instance_confidence_power
    assert all(0.0 < c <= 1.0 for c in confidence.values())
    least_own = min((g["score"] for g in scene["grasps"] if not g["crosswise"] and g["score"] > 0), default=1.0)
    for grasp in scene["grasps"]:
        expected = grasp["graspable_probability"] * grasp["collision_free_probability"] * confidence[grasp["instance_id"]] ** power
        expected *= (grasp["quality"] ** 2 if grasp["refined"] else 0.0) * (least_own if grasp["crosswise"] else 1.0)
        assert grasp["score"] == pytest.approx(expected, rel=1e-4, abs=1e-9)
    instance = scene["instances"][0]
    by_id = client.post(f"/grasps/{instance['id']}", json={"scene_id": scene["scene_id"]})
    assert by_id.status_code == 200 and all(g["instance_id"] == instance["id"] for g in by_id.json()["grasps"])
    box = instance["box_2d"]
    pixel = [(box["u_min"] + box["u_max"]) // 2, (box["v_min"] + box["v_max"]) // 2]
    assert client.post("/grasps/0", json={"scene_id": scene["scene_id"], "pixel": pixel}).status_code in (200, 404)
    by_point = client.post("/grasps/0", json={"scene_id": scene["scene_id"], "point": instance["centroid"]})
    assert by_point.status_code in (200, 404)
    missing_scene = client.post("/grasps/1", json={"scene_id": "0123456789abcdef01234567"})
    assert missing_scene.status_code == 404 and "0123456789abcdef01234567" in _detail(missing_scene)
    missing_instance = client.post("/grasps/999", json={"scene_id": scene["scene_id"]})
    assert missing_instance.status_code == 404 and "999" in _detail(missing_instance)
    resent = client.post(f"/grasps/{instance['id']}", json={"scene": body})  # a replica without the cache
    assert resent.status_code == 200 and resent.json()["scene_id"] == scene["scene_id"]


def test_every_route_on_a_real_server(weights, view):
    app = create_app(Settings(weights=weights))
    with ServerThread(app) as url, httpx.Client(base_url=url, timeout=60) as http:
        assert http.get("/healthz").json() == {"status": "ok"}
        assert http.get("/readyz").status_code == 200
        assert http.get("/v1/model").json()["gripper"]["max_width"] == 0.1
        scene = http.post("/grasps", json=rgbd_body(view, options={"num_points": 2048, "collision_threshold": 0.0})).json()
        first = scene["instances"][0]["id"]
        assert http.post(f"/grasps/{first}", json={"scene_id": scene["scene_id"]}).status_code == 200
        overlay = http.get(f"/scenes/{scene['scene_id']}/overlay.png")
        assert overlay.status_code == 200 and overlay.content[:8] == b"\x89PNG\r\n\x1a\n"
        assert http.get("/scenes/unknown/overlay.png").status_code == 404
        for index in range(3):
            assert http.get(f"/no-such-route-{index}").status_code == 404
        metrics = http.get("/metrics").text
        assert 'sscl_requests_total{route="/grasps",status="200"}' in metrics
        assert 'route="/scenes/{scene_id}/overlay.png",status="404"' in metrics
        assert 'sscl_requests_total{route="unmatched",status="404"} 3.0' in metrics and "no-such-route" not in metrics
        assert "sscl_stage_seconds_bucket" in metrics and "process_resident_memory_bytes" in metrics


def test_full_queue_answers_503_with_retry_after(weights, view):
    app = create_app(Settings(weights=weights, workers=1, queue_size=0))
    body = rgbd_body(view, num_points=20000)
    with ServerThread(app) as url:

        def post(index):
            payload = dict(body, options={"num_points": 20000, "min_score": index / 1000})  # distinct scenes
            return httpx.post(f"{url}/grasps", json=payload, timeout=120)

        with concurrent.futures.ThreadPoolExecutor(6) as pool:
            responses = list(pool.map(post, range(6)))
    codes = [r.status_code for r in responses]
    assert 200 in codes and 503 in codes, codes
    assert all(r.headers.get("retry-after") for r in responses if r.status_code == 503)


def test_grpc_detect_and_target_over_loopback(weights, view):
    async def scenario():
        service = GraspService(Settings(weights=weights))
        service.warm_up()
        server, port = await start_grpc_server(service, "127.0.0.1", 0)
        k = intrinsics_json(view)
        request = grasp_pb2.GraspRequest(
            depth=png_bytes(view.depth_image),
            color=png_bytes(view.color_image),
            intrinsics=grasp_pb2.Intrinsics(**k),
            options=grasp_pb2.Options(num_points=2048, collision_threshold=0.0),
        )
        try:
            async with grpc.aio.insecure_channel(f"127.0.0.1:{port}", options=[("grpc.max_send_message_length", 64 << 20)]) as channel:
                stub = grasp_pb2_grpc.GraspsStub(channel)
                response = await stub.DetectGrasps(request)
                assert response.scene_id and response.model_name == "sscl" and "forward" in response.timings_ms
                assert response.support_plane.source in ("ransac", "none") and len(response.support_plane.normal) == 3
                as_json = {"depth": b64(request.depth), "color": b64(request.color), "intrinsics": k,
                           "options": {"num_points": 2048, "collision_threshold": 0.0}}  # fmt: skip
                assert response.scene_id == scene_hash(GraspRequest.model_validate_json(json.dumps(as_json)))  # one id, any encoding
                assert all(0.0 < i.confidence <= 1.0 for i in response.instances)
                target = await stub.TargetGrasps(grasp_pb2.TargetRequest(scene_id=response.scene_id, instance=response.instances[0].id))
                assert all(g.instance_id == response.instances[0].id for g in target.grasps)
                with pytest.raises(grpc.aio.AioRpcError) as error:
                    await stub.DetectGrasps(grasp_pb2.GraspRequest(depth=b"junk", intrinsics=request.intrinsics))
                assert error.value.code() == grpc.StatusCode.INVALID_ARGUMENT and "depth" in error.value.details()
                with pytest.raises(grpc.aio.AioRpcError) as error:
                    await stub.TargetGrasps(grasp_pb2.TargetRequest(scene_id="nope", instance=1))
                assert error.value.code() == grpc.StatusCode.NOT_FOUND
        finally:
            await server.stop(0)
            service.close()

    asyncio.run(scenario())


def test_the_support_plane_and_the_guard_in_the_response(client, view):
    """The plane comes back in the camera frame (along camera_pose's up when given), with its
    timing; the guard's count and its option go through JSON and multipart alike."""
    body = rgbd_body(view, camera_pose=view.camera_pose.tolist())
    result = client.post("/grasps", json=body).json()
    plane = result["support_plane"]
    world_up = view.camera_pose[:3, :3].T @ np.array([0.0, 0.0, 1.0])  # the sample's world is z-up, table top at z = 0
    assert plane["source"] == "camera_pose" and np.allclose(plane["normal"], world_up, atol=1e-6)
    table = float(world_up @ (view.camera_pose[:3, :3].T @ -view.camera_pose[:3, 3]))
    assert plane["offset"] == pytest.approx(table, abs=0.01) and plane["inlier_share"] > 0.2
    assert "support" in result["timings_ms"] and result["guard_dropped"] >= 0
    fitted = client.post("/grasps", json=rgbd_body(view)).json()["support_plane"]
    assert fitted["source"] == "ransac" and np.dot(fitted["normal"], world_up) > 0.99
    off = rgbd_body(view, num_points=2048)
    off["options"]["guard_min_points"] = 0
    assert client.post("/grasps", json=off).json()["guard_dropped"] == 0
    files = {"depth": ("depth.png", png_bytes(view.depth_image), "image/png")}
    form = {"intrinsics": json.dumps(off["intrinsics"]), "options": json.dumps({"num_points": 2048, "guard_min_points": 0})}
    assert client.post("/grasps", files=files, data=form).json()["guard_dropped"] == 0
    bad = rgbd_body(view)
    bad["options"]["guard_min_points"] = -1
    response = client.post("/grasps", json=bad)
    assert response.status_code == 422 and "guard_min_points" in _detail(response)


def detect_over_grpc(weights, request: grasp_pb2.GraspRequest) -> grasp_pb2.GraspResponse:
    """One DetectGrasps call to a fresh service's gRPC server on loopback."""

    async def call():
        service = GraspService(Settings(weights=weights))
        service.warm_up()
        server, port = await start_grpc_server(service, "127.0.0.1", 0)
        try:
            async with grpc.aio.insecure_channel(f"127.0.0.1:{port}") as channel:
                return await grasp_pb2_grpc.GraspsStub(channel).DetectGrasps(request)
        finally:
            await server.stop(0)
            service.close()

    return asyncio.run(call())


def test_refinement_through_json_multipart_and_grpc(client, weights, view):
    """options.refine (on by default): each grasp carries whether it was fitted, its contacts and
    its quality, and the stage its timing; false turns it off; the same option through every encoding."""
    result = client.post("/grasps", json=rgbd_body(view)).json()
    assert "refine" in result["timings_ms"]
    body = rgbd_body(view)
    body["options"]["refine"] = False
    plain = client.post("/grasps", json=body).json()
    assert "refine" not in plain["timings_ms"] and all(g["refined"] is None for g in plain["grasps"])
    for grasp in result["grasps"]:
        assert grasp["refined"] in (True, False)
        if grasp["refined"]:
            seen = [point for point in grasp["contacts"] if point is not None]
            assert 0.0 <= grasp["quality"] <= 1.0 and len(grasp["contacts"]) == 2
            assert seen or grasp["quality"] == 0.0, "no patch facing a jaw: the fit has no antipodal support"
            assert all(np.linalg.norm(np.subtract(point, grasp["translation"])) < 0.1 for point in seen)
        else:
            assert grasp["quality"] is None and grasp["contacts"] is None
    files = {"depth": ("depth.png", png_bytes(view.depth_image), "image/png")}
    form = {"intrinsics": json.dumps(body["intrinsics"]), "options": json.dumps(body["options"])}
    assert "refine" not in client.post("/grasps", files=files, data=form).json()["timings_ms"]
    form["options"] = json.dumps({**body["options"], "refine": True})
    assert "refine" in client.post("/grasps", files=files, data=form).json()["timings_ms"]

    request = grasp_pb2.GraspRequest(
        depth=png_bytes(view.depth_image), intrinsics=grasp_pb2.Intrinsics(**intrinsics_json(view)),
        options=grasp_pb2.Options(num_points=2048, refine=True),
    )  # fmt: skip
    response = detect_over_grpc(weights, request)
    assert "refine" in response.timings_ms
    assert all(g.HasField("refined") and (len(g.contacts) == 6) == g.refined for g in response.grasps)
    request.options.refine = False
    assert "refine" not in detect_over_grpc(weights, request).timings_ms


@pytest.fixture(scope="module")
def bundled_client():
    """The service with the bundled weights: the untrained network's candidates are too few for
    what needs many."""
    with TestClient(create_app(Settings(weights=BUNDLED_WEIGHTS))) as test_client:
        yield test_client


def test_the_crosswise_fill_through_json_multipart_and_grpc(bundled_client, view):
    """options.crosswise_fill (on by default): a view short of max_grasps is filled by candidates
    turned 90 degrees about their approach, each flagged and ranked below every grasp that is not
    and scores above 0 (a fit with no contact patch scores 0); false returns the network's own
    only, the same grasps; the same option through every encoding."""
    client = bundled_client
    body = rgbd_body(view)
    body["options"]["max_grasps"] = 1000  # far more than this view's candidates give
    body["options"]["geometric_fill"] = False  # the fill after this one: its own test
    filled = client.post("/grasps", json=body).json()["grasps"]
    flags = [g["crosswise"] for g in filled]
    assert any(flags) and not all(flags)
    scoring = min(g["score"] for g in filled if not g["crosswise"] and g["score"] > 0)
    assert max(g["score"] for g in filled if g["crosswise"]) <= scoring, "every filled grasp ranks below the network's own"
    body["options"]["crosswise_fill"] = False
    alone = client.post("/grasps", json=body).json()["grasps"]
    assert alone == [g for g in filled if not g["crosswise"]]
    files = {
        "depth": ("depth.png", png_bytes(view.depth_image), "image/png"),
        "color": ("color.png", png_bytes(view.color_image), "image/png"),
    }
    form = {"intrinsics": json.dumps(body["intrinsics"]), "options": json.dumps(body["options"])}
    assert not any(g["crosswise"] for g in client.post("/grasps", files=files, data=form).json()["grasps"])
    form["options"] = json.dumps({**body["options"], "crosswise_fill": True})
    assert any(g["crosswise"] for g in client.post("/grasps", files=files, data=form).json()["grasps"])
    request = grasp_pb2.GraspRequest(
        depth=png_bytes(view.depth_image), color=png_bytes(view.color_image), intrinsics=grasp_pb2.Intrinsics(**intrinsics_json(view)),
        options=grasp_pb2.Options(num_points=2048, max_grasps=1000, geometric_fill=False),
    )  # fmt: skip
    assert [g.crosswise for g in detect_over_grpc(BUNDLED_WEIGHTS, request).grasps] == flags
    request.options.crosswise_fill = False
    assert not any(g.crosswise for g in detect_over_grpc(BUNDLED_WEIGHTS, request).grasps)


def test_the_geometric_fill_through_json_multipart_and_grpc(bundled_client, view):
    """options.geometric_fill (on by default): a view still short of max_grasps after the crosswise
    fill gets antipodal grasps, each flagged, without network probabilities and ranked below every
    grasp that is not and scores above 0; false returns the same list without them (less a grasp
    scoring 0 that gave way to one); the same option through every encoding."""
    client = bundled_client
    body = rgbd_body(view)
    body["options"]["max_grasps"] = 1000  # far more than this view's candidates give
    del body["options"]["geometric_fill"]  # the default
    filled = client.post("/grasps", json=body).json()["grasps"]
    flags = [g["geometric"] for g in filled]
    assert any(flags) and not all(flags)
    geometric = [g for g in filled if g["geometric"]]
    assert all(g["graspable_probability"] == 0.0 and g["collision_free_probability"] == 0.0 and not g["crosswise"] for g in geometric)
    scoring = min(g["score"] for g in filled if not g["geometric"] and g["score"] > 0)
    assert max(g["score"] for g in geometric) <= scoring, "every geometric grasp ranks below the others"
    assert min(g["score"] for g in geometric) > 0, "none scaled to 0 by a grasp whose fit found no contact"
    body["options"]["geometric_fill"] = False
    alone = client.post("/grasps", json=body).json()["grasps"]
    # The same grasps that score, in the same order; one that scores 0 may give way to a fill
    # within 3 cm and 30 degrees of it (distinct grasps), which now ranks above it.
    scoring = lambda grasps: [g for g in grasps if not g["geometric"] and g["score"] > 0]  # noqa: E731
    assert scoring(alone) == scoring(filled) and len(alone) >= len(filled) - len(geometric)
    files = {
        "depth": ("depth.png", png_bytes(view.depth_image), "image/png"),
        "color": ("color.png", png_bytes(view.color_image), "image/png"),
    }
    form = {"intrinsics": json.dumps(body["intrinsics"]), "options": json.dumps(body["options"])}
    assert not any(g["geometric"] for g in client.post("/grasps", files=files, data=form).json()["grasps"])
    form["options"] = json.dumps({key: value for key, value in body["options"].items() if key != "geometric_fill"})
    assert [g["geometric"] for g in client.post("/grasps", files=files, data=form).json()["grasps"]] == flags
    request = grasp_pb2.GraspRequest(
        depth=png_bytes(view.depth_image), color=png_bytes(view.color_image), intrinsics=grasp_pb2.Intrinsics(**intrinsics_json(view)),
        options=grasp_pb2.Options(num_points=2048, max_grasps=1000),
    )  # fmt: skip
    assert [g.geometric for g in detect_over_grpc(BUNDLED_WEIGHTS, request).grasps] == flags
    request.options.geometric_fill = False
    assert not any(g.geometric for g in detect_over_grpc(BUNDLED_WEIGHTS, request).grasps)


def test_a_collision_gripper_through_json_multipart_and_grpc(bundled_client, view):
    """options.collision_gripper: the re-check with a named gripper that sweeps more than the
    model's (the KG-3's boxes, 6 cm tall) passes fewer of the network's grasps, fills the rest as a
    short view is filled; GET /v1/model names the grippers; the same answer through every encoding."""
    client = bundled_client
    assert "kinova-kg3" in client.get("/v1/model").json()["collision_grippers"]
    body = rgbd_body(view)
    body["options"].update(crosswise_fill=False, geometric_fill=False)
    own = client.post("/grasps", json=body).json()["grasps"]
    body["options"]["collision_gripper"] = "kinova-kg3"
    hand = client.post("/grasps", json=body).json()["grasps"]
    assert 0 < len(hand) < len(own), "the taller fingers refuse some of the model gripper's grasps"
    body["options"]["collision_gripper"] = "graspnet"  # the model's own, by name: the same list
    assert client.post("/grasps", json=body).json()["grasps"] == own
    body["options"]["collision_gripper"] = "kinova-kg3"
    files = {
        "depth": ("depth.png", png_bytes(view.depth_image), "image/png"),
        "color": ("color.png", png_bytes(view.color_image), "image/png"),
    }
    form = {"intrinsics": json.dumps(body["intrinsics"]), "options": json.dumps(body["options"])}
    assert client.post("/grasps", files=files, data=form).json()["grasps"] == hand
    request = grasp_pb2.GraspRequest(
        depth=png_bytes(view.depth_image), color=png_bytes(view.color_image), intrinsics=grasp_pb2.Intrinsics(**intrinsics_json(view)),
        options=grasp_pb2.Options(num_points=2048, crosswise_fill=False, geometric_fill=False, collision_gripper="kinova-kg3"),
    )  # fmt: skip
    assert [list(g.translation) for g in detect_over_grpc(BUNDLED_WEIGHTS, request).grasps] == [g["translation"] for g in hand]


def _near_pairs(translations, rotations, instances, distance=0.03) -> int:
    """Pairs of grasps of one instance within ``distance`` and 30 degrees of each other."""
    translations, rotations, instances = np.asarray(translations), np.asarray(rotations).reshape(-1, 3, 3), np.asarray(instances)
    near = np.linalg.norm(translations[:, None] - translations[None], axis=-1) < distance
    near &= (rotation_distance(rotations, rotations) < np.radians(30.0)) & (instances[:, None] == instances[None])
    return int(np.triu(near, 1).sum())


def test_distinct_grasps_through_json_multipart_and_grpc(bundled_client, view):
    """options.distinct_distance (3 cm by default): no two grasps of an instance within it and 30
    degrees; 0 keeps near neighbours; the same option through every encoding."""
    client, body = bundled_client, rgbd_body(view)

    def near(grasps) -> int:
        return _near_pairs([g["translation"] for g in grasps], [g["rotation"] for g in grasps], [g["instance_id"] for g in grasps])

    spread = client.post("/grasps", json=body).json()["grasps"]
    body["options"]["distinct_distance"] = 0.0
    crowded = client.post("/grasps", json=body).json()["grasps"]
    assert len(spread) > 0 and near(spread) == 0 < near(crowded)
    files = {
        "depth": ("depth.png", png_bytes(view.depth_image), "image/png"),
        "color": ("color.png", png_bytes(view.color_image), "image/png"),
    }
    form = {"intrinsics": json.dumps(body["intrinsics"]), "options": json.dumps(body["options"])}
    assert near(client.post("/grasps", files=files, data=form).json()["grasps"]) > 0
    request = grasp_pb2.GraspRequest(
        depth=png_bytes(view.depth_image), color=png_bytes(view.color_image), intrinsics=grasp_pb2.Intrinsics(**intrinsics_json(view)),
        options=grasp_pb2.Options(num_points=2048, distinct_distance=0.0),
    )  # fmt: skip
    grasps = detect_over_grpc(BUNDLED_WEIGHTS, request).grasps
    assert _near_pairs([g.translation for g in grasps], [g.rotation for g in grasps], [g.instance_id for g in grasps]) > 0
    request.options.ClearField("distinct_distance")
    grasps = detect_over_grpc(BUNDLED_WEIGHTS, request).grasps
    assert _near_pairs([g.translation for g in grasps], [g.rotation for g in grasps], [g.instance_id for g in grasps]) == 0


def test_the_height_rank_through_json_multipart_and_grpc(bundled_client, view):
    """options.instance_height_limit (15 cm by default): every object of the sample stands lower, so
    the default ranks as 0 (off) does; at 1 mm every instance stands higher and every score falls
    by exp(-excess / 5 cm); the same option through every encoding."""
    client, body = bundled_client, rgbd_body(view)

    def best(options: dict) -> float:
        return client.post("/grasps", json={**body, "options": {**body["options"], **options}}).json()["grasps"][0]["score"]

    assert best({}) == best({"instance_height_limit": 0.0}) > 0
    assert best({"instance_height_limit": 0.001}) < best({}) * np.exp(-0.01 / 0.05), "the sample's objects stand over 1 cm high"
    files = {
        "depth": ("depth.png", png_bytes(view.depth_image), "image/png"),
        "color": ("color.png", png_bytes(view.color_image), "image/png"),
    }
    form = {"intrinsics": json.dumps(body["intrinsics"]), "options": json.dumps({**body["options"], "instance_height_limit": 0.001})}
    assert client.post("/grasps", files=files, data=form).json()["grasps"][0]["score"] == pytest.approx(
        best({"instance_height_limit": 0.001})
    )
    request = grasp_pb2.GraspRequest(
        depth=png_bytes(view.depth_image), color=png_bytes(view.color_image), intrinsics=grasp_pb2.Intrinsics(**intrinsics_json(view)),
        options=grasp_pb2.Options(num_points=2048, instance_height_limit=0.001),
    )  # fmt: skip
    assert detect_over_grpc(BUNDLED_WEIGHTS, request).grasps[0].score == pytest.approx(best({"instance_height_limit": 0.001}))


def test_the_sheet_rank_through_json_multipart_and_grpc(view, monkeypatch):
    """options.instance_sheet_factor (0.1 by default): no instance of the sample is an upright
    sheet, so the default ranks as 1 (off) does; with every instance taken for a sheet, each score
    is the factor times its own; the same option through every encoding. A fresh service: its scene
    cache holds no answer planned before the patch."""
    body = rgbd_body(view)
    with TestClient(create_app(Settings(weights=BUNDLED_WEIGHTS))) as client:

        def best(options: dict) -> float:
            return client.post("/grasps", json={**body, "options": {**body["options"], **options}}).json()["grasps"][0]["score"]

        unranked = best({"instance_sheet_factor": 1.0})
        assert best({}) == unranked > 0
        monkeypatch.setattr(planner_module, "upright_sheets", lambda instances, points, up: np.arange(instances.max() + 1) > 0)
        assert best({"instance_sheet_factor": 0.5}) == pytest.approx(0.5 * unranked)
        files = {
            "depth": ("depth.png", png_bytes(view.depth_image), "image/png"),
            "color": ("color.png", png_bytes(view.color_image), "image/png"),
        }
        form = {"intrinsics": json.dumps(body["intrinsics"]), "options": json.dumps({**body["options"], "instance_sheet_factor": 0.25})}
        assert client.post("/grasps", files=files, data=form).json()["grasps"][0]["score"] == pytest.approx(0.25 * unranked)
    request = grasp_pb2.GraspRequest(
        depth=png_bytes(view.depth_image), color=png_bytes(view.color_image), intrinsics=grasp_pb2.Intrinsics(**intrinsics_json(view)),
        options=grasp_pb2.Options(num_points=2048, instance_sheet_factor=0.25),
    )  # fmt: skip
    assert detect_over_grpc(BUNDLED_WEIGHTS, request).grasps[0].score == pytest.approx(0.25 * unranked)


def test_the_foreground_threshold_through_json_multipart_and_grpc(client, weights, view):
    """options.foreground_threshold: unset is the model's own (GET /v1/model), and 1.0 leaves no
    object point: grasps of the geometric fill alone, of no instance, and with that fill off no
    grasp and the reason; the same option through every encoding."""
    stored = client.get("/v1/model").json()["data_card"].get("operating_point", {})  # these test weights store none
    model_threshold = stored.get("foreground_threshold", OperatingPoint().foreground_threshold)
    body = rgbd_body(view, num_points=2048)
    default = client.post("/grasps", json=body).json()
    body["options"]["foreground_threshold"] = model_threshold
    explicit = client.post("/grasps", json=body).json()
    assert [explicit[key] for key in ("grasps", "instances", "reason")] == [default[key] for key in ("grasps", "instances", "reason")]
    body["options"]["foreground_threshold"] = 0.0
    assert client.post("/grasps", json=body).json()["instances"], "every point is an object point at 0"
    body["options"]["foreground_threshold"] = 1.0
    filled = client.post("/grasps", json=body).json()  # no instance: the last pass's geometric fill alone
    assert filled["instances"] == [] and filled["grasps"] and filled["below_operating_point"]
    assert all(grasp["geometric"] and grasp["instance_id"] == 0 for grasp in filled["grasps"])
    body["options"]["geometric_fill"] = False
    strict = client.post("/grasps", json=body).json()
    assert strict["grasps"] == [] and strict["reason"] == "no object found in the cloud"
    files = {"depth": ("depth.png", png_bytes(view.depth_image), "image/png")}
    form = {"intrinsics": json.dumps(body["intrinsics"]), "options": json.dumps(body["options"])}
    assert client.post("/grasps", files=files, data=form).json()["reason"] == "no object found in the cloud"
    request = grasp_pb2.GraspRequest(
        depth=png_bytes(view.depth_image), intrinsics=grasp_pb2.Intrinsics(**intrinsics_json(view)),
        options=grasp_pb2.Options(num_points=2048, foreground_threshold=1.0, geometric_fill=False),
    )  # fmt: skip
    response = detect_over_grpc(weights, request)
    assert len(response.grasps) == 0 and response.reason == "no object found in the cloud"


def test_an_uncoloured_point_cloud_is_served(client, view):
    body = {"points": b64(npy_bytes(view.points.astype(np.float32))), "options": {"num_points": 2048}}
    response = client.post("/grasps", json=body)
    assert response.status_code == 200, response.text
    result = response.json()
    assert result["support_plane"]["source"] in ("ransac", "none") and isinstance(result["grasps"], list)


@pytest.fixture(scope="module")
def api_schema(weights):
    app = create_app(Settings(weights=weights))
    service = GraspService(Settings(weights=weights))
    service.warm_up()
    app.state.service = service
    return schemathesis.openapi.from_asgi("/openapi.json", app)


def test_schemathesis_finds_no_server_error(api_schema):
    """Bounded property-based run over every operation of the spec: no 5xx, whatever the input."""
    failures, calls = [], []
    for result in api_schema.get_all_operations():
        operation = result.ok()

        @settings(max_examples=15, deadline=None, suppress_health_check=list(HealthCheck), database=None)
        @given(operation.as_strategy())
        def check(case):
            response = case.call()
            calls.append(response.status_code)
            if response.status_code >= 500:
                failures.append(f"{case.method} {case.formatted_path}: {response.status_code} {response.text[:200]}")

        check()
    assert len(calls) > 30, "schemathesis generated too few cases to mean anything"
    assert not failures, failures


def test_a_pointcloud2_through_json_multipart_and_grpc(client, weights, view):
    """The camera's PointCloud2, as rosbridge sends it and as ROS 1 bytes, gets the same grasps
    as the same points in .npy; a bad message is a 422 naming the message's field."""
    from tests.service.test_pointcloud2 import message, ros1_bytes, rosbridge_json

    points = view.points.astype(np.float32)
    msg = message(points, view.colors, height=1)
    reference = client.post(
        "/grasps",
        json={"points": b64(npy_bytes(np.column_stack([points, view.colors]).astype(np.float32))), "options": {"num_points": 2048}},
    )
    assert reference.status_code == 200, reference.text
    expected = [g["translation"] for g in reference.json()["grasps"]]
    as_json = client.post(
        "/grasps", json={"points": b64(rosbridge_json(msg)), "points_format": "pointcloud2_json", "options": {"num_points": 2048}}
    )
    assert as_json.status_code == 200, as_json.text
    np.testing.assert_allclose([g["translation"] for g in as_json.json()["grasps"]], expected, atol=1e-5)
    form = {"points_format": "pointcloud2", "options": json.dumps({"num_points": 2048})}
    multipart = client.post("/grasps", files={"points": ("cloud.bin", ros1_bytes(msg), "application/octet-stream")}, data=form)
    assert multipart.status_code == 200, multipart.text
    np.testing.assert_allclose([g["translation"] for g in multipart.json()["grasps"]], expected, atol=1e-5)
    truncated = {**msg, "data": msg["data"][:100]}
    refused = client.post("/grasps", json={"points": b64(rosbridge_json(truncated)), "points_format": "pointcloud2_json"})
    assert refused.status_code == 422 and refused.json()["detail"]["field"] == "points.data", refused.text
    unknown = client.post("/grasps", json={"points": b64(ros1_bytes(msg)), "points_format": "las"})
    assert unknown.status_code == 422 and "points_format" in unknown.text
    nameless = client.post("/grasps", files={"points": ("cloud.xyz", b"1 2 3", "application/octet-stream")})
    assert nameless.status_code == 422 and nameless.json()["detail"]["field"] == "points_format"
    request = grasp_pb2.GraspRequest(points=ros1_bytes(msg), points_format="pointcloud2", options=grasp_pb2.Options(num_points=2048))
    response = detect_over_grpc(weights, request)
    np.testing.assert_allclose([list(g.translation) for g in response.grasps], expected, atol=1e-5)


def test_the_precision_setting_is_checked_and_reported(weights):
    with pytest.raises(ValueError, match="SSCL_PRECISION='half' is not one of auto, float32, bfloat16"):
        Settings.from_env({"SSCL_PRECISION": "half"})
    assert Settings.from_env({}).precision == "auto"
    with TestClient(create_app(Settings.from_env({"SSCL_WEIGHTS": str(weights), "SSCL_PRECISION": "bfloat16"}))) as reduced:
        assert reduced.get("/v1/model").json()["precision"] == "bfloat16"
        assert reduced.app.state.service.planner.network.grasp_decoder.layers[0].mlp[0].weight.dtype == torch.bfloat16
