"""Rotation and frame helpers: the one place where poses are built and applied.

All functions take and return plain numpy arrays and broadcast over leading batch dimensions.
Conventions (docs/CONVENTIONS.md): metres, radians, 4x4 homogeneous transforms ``T_a_b`` that map
points from frame b into frame a, the camera optical frame (x right, y down, z forward) and the
GraspNet grasp frame (x = approach, y = closing).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

EPS = 1e-9


def normalize(vectors: np.ndarray, axis: int = -1) -> np.ndarray:
    """Unit vectors along ``axis``; zero vectors stay zero instead of becoming NaN."""
    norm = np.linalg.norm(vectors, axis=axis, keepdims=True)
    return vectors / np.maximum(norm, EPS)


def make_transform(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations and (..., 3) translations -> (..., 4, 4) transforms."""
    rotation = np.asarray(rotation, dtype=np.float64)
    translation = np.asarray(translation, dtype=np.float64)
    batch = np.broadcast_shapes(rotation.shape[:-2], translation.shape[:-1])
    transform = np.zeros(batch + (4, 4))
    transform[..., :3, :3] = rotation
    transform[..., :3, 3] = translation
    transform[..., 3, 3] = 1.0
    return transform


def invert_transform(transform: np.ndarray) -> np.ndarray:
    """Inverse of rigid transforms, without a general matrix inverse."""
    rotation_t = np.swapaxes(transform[..., :3, :3], -1, -2)
    return make_transform(rotation_t, -np.einsum("...ij,...j->...i", rotation_t, transform[..., :3, 3]))


def transform_points(transform: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply one 4x4 transform to (N, 3) points."""
    return points @ transform[:3, :3].T + transform[:3, 3]


def transform_directions(transform: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Rotate (N, 3) direction vectors by one 4x4 transform (translation ignored)."""
    return directions @ transform[:3, :3].T


def grasp_rotation(approach: np.ndarray, closing: np.ndarray) -> np.ndarray:
    """Rotation matrices R = [v_A, v_C, v_A x v_C] from (..., 3) approach and closing vectors.

    The closing vector is made orthogonal to the approach (Gram-Schmidt), so slightly
    non-orthogonal network outputs still give proper rotations.
    """
    approach = normalize(np.asarray(approach, dtype=np.float64))
    closing = np.asarray(closing, dtype=np.float64)
    closing = normalize(closing - np.sum(closing * approach, axis=-1, keepdims=True) * approach)
    return np.stack([approach, closing, np.cross(approach, closing)], axis=-1)


def canonicalize_closing(rotations: np.ndarray) -> np.ndarray:
    """Resolve the parallel-jaw symmetry: flip v_C (and v_A x v_C) where v_C . (1, 0, 0) < 0.

    The flip is a 180 degree turn about the approach axis, so the result stays a proper rotation
    and describes the same physical grasp.
    """
    rotations = np.array(rotations, dtype=np.float64, copy=True)
    flip = rotations[..., 0, 1] < 0
    rotations[flip, :, 1:] *= -1.0
    return rotations


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = (0.0, 0.0, 1.0)) -> np.ndarray:
    """Camera-to-world pose T_world_cam of an optical-frame camera at ``eye`` looking at ``target``.

    z points at the target, x to the right of the image and y down, with ``up`` as world up.
    """
    forward = normalize(np.asarray(target, float) - np.asarray(eye, float))
    right = np.cross(forward, np.asarray(up, float))
    if np.linalg.norm(right) < 1e-6:  # looking straight along ``up``: any right vector will do
        right = np.cross(forward, (0.0, 1.0, 0.0))
    right = normalize(right)
    down = np.cross(forward, right)
    return make_transform(np.stack([right, down, forward], axis=-1), eye)


def random_rotations(rng: np.random.Generator, count: int) -> np.ndarray:
    """(count, 3, 3) rotations drawn uniformly from SO(3)."""
    return Rotation.random(count, random_state=rng).as_matrix()


def rotation_about_z(angles: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations about the z axis by ``angles`` radians."""
    angles = np.asarray(angles, dtype=np.float64)
    cos, sin = np.cos(angles), np.sin(angles)
    zero, one = np.zeros_like(angles), np.ones_like(angles)
    return np.stack([cos, -sin, zero, sin, cos, zero, zero, zero, one], axis=-1).reshape(angles.shape + (3, 3))


def fibonacci_sphere(count: int) -> np.ndarray:
    """(count, 3) nearly uniform unit vectors on the sphere (deterministic)."""
    index = np.arange(count) + 0.5
    polar = np.arccos(1.0 - 2.0 * index / count)
    azimuth = np.pi * (1.0 + 5.0**0.5) * index
    return np.stack([np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)], axis=-1)


def is_proper_rotation(rotations: np.ndarray, atol: float = 1e-6) -> np.ndarray:
    """Per-matrix check that R^T R = I and det R = +1."""
    gram = np.swapaxes(rotations, -1, -2) @ rotations
    orthonormal = np.all(np.abs(gram - np.eye(3)) < atol, axis=(-1, -2))
    return orthonormal & (np.abs(np.linalg.det(rotations) - 1.0) < atol)


def graspnet_from_z_approach(rotations: np.ndarray) -> np.ndarray:
    """(..., 3, 3) gripper frames with z = approach and x = closing (Contact-GraspNet's, Franka's,
    the Jaco2 tool's) -> GraspNet rotations; a cyclic column permutation, so still proper.
    ``clients.conventions`` holds the robot side's pair of this (the client ships without model/);
    tests/geometry/test_frames.py checks that the two agree."""
    return np.asarray(rotations)[..., :, [2, 0, 1]]
