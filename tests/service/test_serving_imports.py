"""Serving needs none of the training, evaluation or visualization stack (issue #14: the image
installs requirements/serve.lock alone, without Open3D and what its import pulls in)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TRAINING_ONLY = ("open3d", "plotly", "dash", "IPython", "fcl", "pybullet", "trimesh", "sklearn", "matplotlib", "pytest")
# Serves the sample view end to end (RGB-D, its overlay, a .ply cloud) through the
# app as the container runs it, then lists which of TRAINING_ONLY got imported.
PROBE = f"""
import io, sys
import numpy as np, plyfile
from fastapi.testclient import TestClient
from clients.encoding import b64, npy_bytes, rgbd_request
from clients.schemas import GraspOptions
from model.geometry.camera import Intrinsics
from service.app import create_app
from service.core import Settings

stored = np.load("model/data/sample/scene_000000_view_00.npz")
fx, fy, cx, cy, width, height = stored["intrinsics"]
intrinsics = Intrinsics(fx, fy, cx, cy, int(width), int(height))
body = rgbd_request(stored["depth_image"], stored["color_image"], intrinsics, GraspOptions(num_points=2048))
vertices = np.zeros(len(stored["points"]), dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")])
for column, axis in enumerate("xyz"):
    vertices[axis] = stored["points"][:, column]
ply = io.BytesIO()
plyfile.PlyData([plyfile.PlyElement.describe(vertices, "vertex")]).write(ply)
with TestClient(create_app(Settings())) as client:
    scene = client.post("/grasps", json=body.model_dump(exclude_none=True))
    assert scene.status_code == 200, scene.text
    assert client.get(f"/scenes/{{scene.json()['scene_id']}}/overlay.png").status_code == 200
    cloud = client.post("/grasps", files={{"points": ("scene.ply", ply.getvalue())}}, data={{"options": '{{"num_points": 2048}}'}})
    assert cloud.status_code == 200, cloud.text
print(",".join(sorted(name for name in {TRAINING_ONLY!r} if name in sys.modules)))
"""


def test_serving_imports_nothing_of_training_or_evaluation():
    result = subprocess.run([sys.executable, "-c", PROBE], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    loaded = result.stdout.strip().splitlines()[-1] if result.stdout.strip() else ""
    assert loaded == "", f"serving pulled in {loaded}"
