"""Training samples with normals from the depth image's grid (NetworkConfig.grid_normals)."""

import numpy as np
import pytest

from model.geometry.pointcloud import NORMAL_FEATURES, depth_image_normals, grid_normals
from model.pipeline.observation import Observation
from model.training.dataset import AugmentConfig, ViewDataset


def _normals(sample) -> np.ndarray:
    return sample["features"][:, NORMAL_FEATURES].numpy()


def test_grid_normals_are_the_planners_for_the_same_points(sample_paths, view):
    """Without augmentation a sample's grid normals are those the planner computes from the view's
    RGB-D frame for the same points, and the share changes nothing else of the sample."""
    grid = ViewDataset(sample_paths[:1], 4096, normals=True, grid_normals=1.0)[0]
    tree = ViewDataset(sample_paths[:1], 4096, normals=True)[0]
    np.testing.assert_array_equal(grid["xyz"].numpy(), tree["xyz"].numpy())
    observation = Observation.from_rgbd(view.depth_metres, view.color_image, view.intrinsics)
    pixel_of = {point.tobytes(): pixel for point, pixel in zip(view.points, view.pixels)}
    pixels = np.array([pixel_of[point.tobytes()] for point in grid["xyz"].numpy()])
    planned = grid_normals(observation.points, observation.pixels, view.intrinsics, np.searchsorted(observation.pixels, pixels))
    np.testing.assert_allclose(_normals(grid), planned, atol=1e-6)
    assert not np.allclose(_normals(grid), _normals(tree), atol=1e-2), "the k-d tree's normals at 4,096 points are another estimate"


def test_grid_normals_turn_with_the_rotation_augmentation_and_face_the_camera(sample_paths):
    rotated = ViewDataset(sample_paths[:1], 4096, AugmentConfig(jitter_sigma=0.0, max_dropout=0.0), normals=True, grid_normals=1.0)[0]
    normals, xyz = _normals(rotated), rotated["xyz"].numpy()
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-4)
    assert np.all(np.sum(normals * xyz, axis=1) <= 1e-6), "every normal turned toward the camera at the origin"
    # On the table the grid normals stay along the rotation's axis (world up): the table is flat.
    from model.data.views import load_view

    up = load_view(sample_paths[0]).camera_pose[:3, :3].T @ np.array([0.0, 0.0, 1.0])
    table = rotated["semantic"].numpy() == 0
    assert np.median(np.abs(normals[table] @ up)) > np.cos(np.radians(10))


def test_depth_image_normals_refuse_a_pixel_without_depth(view):
    pixels = np.flatnonzero(view.depth_image.reshape(-1) > 0)[:10]
    assert depth_image_normals(view.depth_metres, view.intrinsics, pixels).shape == (10, 3)
    empty = np.flatnonzero(view.depth_image.reshape(-1) == 0)
    if len(empty) == 0:
        pytest.skip("the sample view has depth at every pixel")
    assert depth_image_normals(view.depth_metres, view.intrinsics, np.sort(np.r_[pixels, empty[:1]])) is None


def test_a_grid_share_needs_normal_features(sample_paths):
    with pytest.raises(ValueError, match="grid_normals"):
        ViewDataset(sample_paths[:1], 1024, grid_normals=0.5)
    with pytest.raises(ValueError, match="grid_normals"):
        ViewDataset(sample_paths[:1], 1024, normals=True, grid_normals=1.5)
