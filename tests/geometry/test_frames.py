import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from model.geometry.frames import (
    canonicalize_closing,
    grasp_rotation,
    invert_transform,
    is_proper_rotation,
    look_at,
    make_transform,
    random_rotations,
    transform_points,
)


def test_grasp_rotation_is_proper_and_keeps_approach():
    rng = np.random.default_rng(0)
    approach = rng.normal(size=(500, 3))
    closing = rng.normal(size=(500, 3))
    rotations = grasp_rotation(approach, closing)
    assert is_proper_rotation(rotations).all()
    unit_approach = approach / np.linalg.norm(approach, axis=1, keepdims=True)
    np.testing.assert_allclose(rotations[:, :, 0], unit_approach, atol=1e-12)
    # closing keeps its component orthogonal to the approach
    assert np.all(np.sum(rotations[:, :, 1] * closing, axis=1) > 0)


def test_canonicalization_flips_only_negative_closings_and_stays_proper():
    rotations = random_rotations(np.random.default_rng(1), 1000)
    canonical = canonicalize_closing(rotations)
    assert is_proper_rotation(canonical).all()
    assert np.all(canonical[:, 0, 1] >= 0)
    np.testing.assert_allclose(canonical[:, :, 0], rotations[:, :, 0])  # same approach
    flipped = rotations[:, 0, 1] < 0
    assert 300 < flipped.sum() < 700
    np.testing.assert_allclose(canonical[flipped][:, :, 1], -rotations[flipped][:, :, 1])
    np.testing.assert_allclose(canonical[~flipped], rotations[~flipped])
    # The flip is a 180 degree turn about the approach axis.
    relative = np.swapaxes(rotations[flipped], 1, 2) @ canonical[flipped]
    np.testing.assert_allclose(relative, np.broadcast_to(np.diag([1.0, -1.0, -1.0]), relative.shape), atol=1e-12)
    np.testing.assert_allclose(canonicalize_closing(canonical), canonical)


def test_look_at_builds_an_optical_frame():
    pose = look_at(np.array([0.5, 0.0, 0.5]), np.zeros(3))
    assert is_proper_rotation(pose[:3, :3])
    forward = pose[:3, 2]
    np.testing.assert_allclose(forward, -np.array([0.5, 0, 0.5]) / np.linalg.norm([0.5, 0, 0.5]))
    assert pose[:3, 1] @ np.array([0, 0, 1.0]) < 0  # image y points down in the world
    target_in_camera = transform_points(invert_transform(pose), np.zeros((1, 3)))[0]
    np.testing.assert_allclose(target_in_camera[:2], 0.0, atol=1e-12)
    assert target_in_camera[2] == pytest.approx(np.sqrt(0.5))


def test_invert_transform_round_trip():
    rng = np.random.default_rng(2)
    transforms = make_transform(random_rotations(rng, 10), rng.normal(size=(10, 3)))
    np.testing.assert_allclose(invert_transform(transforms) @ transforms, np.broadcast_to(np.eye(4), (10, 4, 4)), atol=1e-12)


def test_the_core_and_the_client_agree_on_the_z_approach_convention():
    from clients.conventions import graspnet_from_z_approach as client_graspnet_from_z_approach
    from clients.conventions import z_approach_from_graspnet
    from model.geometry.frames import graspnet_from_z_approach

    rotations = Rotation.random(5, random_state=3).as_matrix()
    np.testing.assert_array_equal(graspnet_from_z_approach(rotations), client_graspnet_from_z_approach(rotations))
    np.testing.assert_allclose(graspnet_from_z_approach(z_approach_from_graspnet(rotations)), rotations)
    assert np.allclose(np.linalg.det(graspnet_from_z_approach(rotations)), 1.0)
