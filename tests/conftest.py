import numpy as np
import open3d as o3d
import pytest

from model import SAMPLE_VIEWS
from model.geometry.gripper import load_gripper


@pytest.fixture(scope="session")
def gripper():
    return load_gripper()


@pytest.fixture(scope="session")
def sample_paths():
    paths = sorted(SAMPLE_VIEWS.glob("scene_*_view_*.npz"))
    assert paths, f"committed sample missing under {SAMPLE_VIEWS} (make sample)"
    return paths


@pytest.fixture(scope="session")
def view(sample_paths):
    """The first committed sample view."""
    from model.data.views import load_view

    return load_view(sample_paths[0])


@pytest.fixture(scope="session")
def weights(tmp_path_factory):
    """A weights file of an untrained network (seed 0): what the service tests serve."""
    import torch

    from model.net.checkpoint import save_weights
    from model.net.network import SSCLNet

    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("weights") / "random.safetensors"
    save_weights(path, SSCLNet().eval(), {"version": "test"})
    return path


SURFACE_RNG = np.random.default_rng(0)


def box_surface(lower, upper, count=1200):
    """Points on a box's faces (about 4 per cm^2 on small boxes, as a 20,000-point view of a table), with outward normals."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    points, normals = [], []
    for axis in range(3):
        for side, value in ((-1, lower[axis]), (1, upper[axis])):
            face = SURFACE_RNG.uniform(lower, upper, (count // 6, 3))
            face[:, axis] = value
            normal = np.zeros((count // 6, 3))
            normal[:, axis] = side
            points.append(face)
            normals.append(normal)
    return np.concatenate(points), np.concatenate(normals)


def box_mesh(size, centre=(0.0, 0.0, 0.0)) -> o3d.geometry.TriangleMesh:
    """A closed box with the given full size, centred at ``centre``."""
    size = np.broadcast_to(np.asarray(size, float), (3,))
    mesh = o3d.geometry.TriangleMesh.create_box(*size)
    mesh.translate(np.asarray(centre, float) - size / 2)
    mesh.compute_triangle_normals()
    return mesh
