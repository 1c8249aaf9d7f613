"""The 3-D viewer: its JSON (schema, bounds, the re-check's gripper geometry), its 404 and empty
scene, the token, and the page in a real headless browser (Debian's Chromium)."""

from __future__ import annotations

import base64
import dataclasses
import os
import re
import shutil
import subprocess
from pathlib import Path

import httpx
import numpy as np
import pytest
from fastapi.testclient import TestClient
from PIL import Image

from clients.schemas import MAX_POINTS_OPTION, ViewerData
from model.geometry.boxes import box_corners
from model.geometry.grasp import GraspSet
from model.geometry.gripper import load_gripper
from service.app import create_app
from service.core import Settings
from service.viewer import MAX_VIEWER_BYTES, VIEWER_POINTS, viewer_data
from tests.service.service_helpers import ServerThread, b64, npy_bytes, rgbd_body

README_SCREENSHOT = Path(__file__).resolve().parents[2] / "docs" / "viewer.png"
TOKEN = "s3cret-viewer"


@pytest.fixture(scope="module")
def client(weights):
    with TestClient(create_app(Settings(weights=weights))) as test_client:
        yield test_client


def test_the_response_names_the_viewer_and_its_json_matches_the_response(client, view):
    response = client.post("/grasps", json=rgbd_body(view, camera_pose=view.camera_pose.tolist())).json()
    assert response["viewer"] == f"/scenes/{response['scene_id']}/viewer"
    page = client.get(response["viewer"])
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert "viewer.json" in page.text and "http://" not in page.text and "https://" not in page.text  # nothing from outside
    data = ViewerData.model_validate(client.get(f"{response['viewer']}.json").json())
    assert data.point_count == len(data.points) // 3 <= VIEWER_POINTS and data.colors is not None and len(data.colors) == len(data.points)
    assert len(data.grasps) == len(response["grasps"]) and data.instances == [i["id"] for i in response["instances"]]
    assert data.support_plane.model_dump(mode="json") == response["support_plane"]
    for shown, sent in zip(data.grasps, response["grasps"]):
        assert shown.score == sent["score"] and shown.translation_base == tuple(sent["translation_base"])
        grasp = GraspSet(
            np.array([sent["translation"]]), np.array([sent["rotation"]]), sent["width"], sent["depth"], sent["height"], 1.0, 1
        )
        np.testing.assert_allclose(np.array(shown.boxes), box_corners(grasp, load_gripper())[0], atol=1e-5)  # the re-check's boxes


def test_unknown_scene_gets_a_404_naming_scene_id(client):
    for path in ("/scenes/nope/viewer", "/scenes/nope/viewer.json"):
        response = client.get(path)
        assert response.status_code == 404 and response.json()["detail"]["field"] == "scene_id"


def _plane_scene_body() -> dict:
    """A bare table: the support guard leaves no grasp on it."""
    rng = np.random.default_rng(0)
    plane = np.column_stack([rng.uniform(-0.3, 0.3, (6000, 2)), np.full(6000, 0.7)]).astype(np.float32)
    return {"points": b64(npy_bytes(plane)), "options": {"num_points": 2048}}


def _plane_scene(client) -> dict:
    return client.post("/grasps", json=_plane_scene_body()).json()


def test_a_scene_without_grasps_still_has_its_cloud(client):
    response = _plane_scene(client)
    assert response["grasps"] == []
    data = ViewerData.model_validate(client.get(f"{response['viewer']}.json").json())
    assert data.grasps == [] and data.point_count == 2048 and data.colors is None  # uncoloured: the page colours by height


def test_the_json_stays_within_its_bound_on_the_largest_cloud(client, weights):
    rng = np.random.default_rng(1)
    cloud = np.concatenate(
        [rng.uniform(-0.3, 0.3, (MAX_POINTS_OPTION, 3)) * [1, 1, 0.1] + [0, 0, 0.7], rng.integers(0, 255, (MAX_POINTS_OPTION, 3))], 1
    )
    body = {"points": b64(npy_bytes(cloud.astype(np.float32))), "options": {"num_points": MAX_POINTS_OPTION, "max_grasps": 1000}}
    response = client.post("/grasps", json=body).json()
    size = len(client.get(f"{response['viewer']}.json").content)
    assert size <= MAX_VIEWER_BYTES
    # The worst case: the same cloud with the most grasps a request may ask for (1000), each a full record.
    service = client.app.state.service
    scene = service.cached(response["scene_id"])
    many = GraspSet.concatenate([GraspSet(np.zeros((1, 3)) + 0.123456, np.eye(3)[None], 0.0812345, 0.02, 0.02, 0.912345, 12)] * 1000)
    result = dataclasses.replace(
        scene.result,
        grasps=many,
        collision_free=np.full(1000, 0.987654),
        graspable=np.full(1000, 0.876543),
        refined=np.ones(1000, bool),  # refined (the default): each record also carries its contacts and quality
        contacts=np.full((1000, 2, 3), 0.123456),
        quality=np.full(1000, 0.912345),
        crosswise=np.ones(1000, bool),
        geometric=np.zeros(1000, bool),  # "false" is the longer flag
    )
    worst = viewer_data("x" * 24, dataclasses.replace(scene, result=result, camera_pose=np.eye(4)), service.gripper)
    assert worst.point_count == VIEWER_POINTS and len(worst.model_dump_json()) <= MAX_VIEWER_BYTES


def test_the_viewer_follows_the_token(weights, view):
    with TestClient(create_app(Settings(weights=weights, api_token=TOKEN))) as client:
        response = client.post("/grasps", json=rgbd_body(view), headers={"Authorization": f"Bearer {TOKEN}"}).json()
        for path in (response["viewer"], f"{response['viewer']}.json"):
            refused = client.get(path)
            assert refused.status_code == 401 and "Basic" in refused.headers["www-authenticate"]  # a browser asks for it
            basic = base64.b64encode(f"operator:{TOKEN}".encode()).decode()
            assert client.get(path, headers={"Authorization": f"Basic {basic}"}).status_code == 200
            assert client.get(path, headers={"Authorization": f"Bearer {TOKEN}"}).status_code == 200
            wrong = base64.b64encode(b"operator:guess").decode()
            assert client.get(path, headers={"Authorization": f"Basic {wrong}"}).status_code == 401
        assert client.get(response["viewer"], headers={"Authorization": "Basic !!!"}).status_code == 401


def _chromium() -> str:
    found = shutil.which("chromium") or shutil.which("chromium-browser")
    assert found, "Debian's chromium is missing: make test installs it (scripts/install-system-deps.sh)"
    return found


def _browse(url: str, *mode: str) -> str:
    command = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--window-size=1100,750",
               "--virtual-time-budget=15000", *mode, url]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def test_the_page_in_a_real_browser(tmp_path, view):
    """The bundled weights on the sample view, through a real server with a token; Chromium opens
    the page with the token as Basic credentials (never in the request's URL), draws it, and the
    screenshot is the one in README (written there with SSCL_UPDATE_SCREENSHOT=1)."""
    with ServerThread(create_app(Settings(api_token=TOKEN))) as url:
        headers = {"Authorization": f"Bearer {TOKEN}"}
        response = httpx.post(f"{url}/grasps", json=rgbd_body(view, num_points=20000), headers=headers, timeout=120).json()
        empty = httpx.post(f"{url}/grasps", json=_plane_scene_body(), headers=headers, timeout=60).json()
        page = url.replace("http://", f"http://operator:{TOKEN}@") + response["viewer"]
        dom = _browse(page, "--dump-dom")
        drawn = int(re.search(r'id="drawn-count">(\d+)<', dom).group(1))
        assert drawn == len(response["grasps"]) > 0, "every grasp of the response is drawn"
        assert re.search(r'id="summary">\d+ of \d+ points', dom), "the data arrived"
        screenshot = tmp_path / "viewer.png"
        _browse(page, f"--screenshot={screenshot}")
        empty_dom = _browse(url.replace("http://", f"http://operator:{TOKEN}@") + empty["viewer"], "--dump-dom")
        assert "no grasps in this scene" in empty_dom and re.search(r'id="summary">2048 of 2048 points, 0 grasps', empty_dom)
    pixels = np.asarray(Image.open(screenshot).convert("RGB")).astype(int)
    assert pixels.shape[:2] == (750, 1100)
    background = np.all(np.abs(pixels - [0x15, 0x17, 0x1C]) < 6, axis=-1)
    assert background.mean() < 0.9, "the canvas shows the cloud, not only the background"
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 500, "colours of the cloud and the grippers"
    if os.environ.get("SSCL_UPDATE_SCREENSHOT") == "1":
        Image.open(screenshot).convert("RGB").quantize(256).save(README_SCREENSHOT, optimize=True)
