"""The gripper's boxes placed at grasps: their corners, the table test, and the exact check of grasps
against an observed cloud (numpy only; the mesh tests with python-fcl are ``model.data.collision``).
"""

from __future__ import annotations

import numpy as np

from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry
from model.geometry.pointcloud import box_mask


def gripper_boxes_world(grasps: GraspSet, gripper: GripperGeometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Box centres (N, 3, 3) and sizes (N, 3, 3) in the grasps' frame, and their rotations (N, 3, 3)."""
    local_centres, sizes = gripper.box_frames(grasps.widths, grasps.depths)
    centres = np.einsum("nij,nkj->nki", grasps.rotations, local_centres) + grasps.translations[:, None, :]
    return centres, sizes, grasps.rotations


def box_corners(grasps: GraspSet, gripper: GripperGeometry) -> np.ndarray:
    """(N, 3 boxes, 8 corners, 3) gripper box corners in the grasps' frame."""
    centres, sizes, rotations = gripper_boxes_world(grasps, gripper)
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")).reshape(3, 8).T
    local = signs[None, None] * sizes[:, :, None, :] / 2  # (N, 3, 8, 3)
    return np.einsum("nij,nbkj->nbki", rotations, local) + centres[:, :, None, :]


def below_plane(grasps: GraspSet, gripper: GripperGeometry, normal: np.ndarray, offset: float) -> np.ndarray:
    """True where any gripper box reaches below the plane n . x = offset (the table top)."""
    heights = box_corners(grasps, gripper) @ np.asarray(normal, float) - offset
    return np.any(heights < 0.0, axis=(1, 2))


def _gripper_masks(grasps: GraspSet, gripper: GripperGeometry, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(grasps x points) masks: inside a finger or the palm, and in the closing region between the fingers."""
    local = np.matmul(
        points[None] - grasps.translations[:, None], grasps.rotations
    )  # R^T (p - t) as rows: matmul, about twice einsum's speed here
    x, y, z = local[..., 0], local[..., 1], local[..., 2]
    half_width = grasps.widths[:, None] / 2
    depth = grasps.depths[:, None]
    tall = np.abs(z) < gripper.height / 2
    along_fingers = (x > -gripper.base_depth) & (x < depth)
    in_finger_band = (np.abs(y) > half_width) & (np.abs(y) < half_width + gripper.finger_width)
    in_palm = (x > -gripper.base_depth - gripper.finger_width) & (x < -gripper.base_depth) & (np.abs(y) < half_width + gripper.finger_width)
    return tall & ((along_fingers & in_finger_band) | in_palm), tall & along_fingers & (np.abs(y) <= half_width)


def points_in_gripper(grasps: GraspSet, gripper: GripperGeometry, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """GraspNet-style check of grasps against an observed cloud.

    Returns, per grasp, whether any point lies inside a finger or the palm, and how many points lie
    in the closing region between the fingers. Vectorized over (grasps x points); meant for the
    few grasps that survive NMS.
    """
    inside, between = _gripper_masks(grasps, gripper, points)
    return np.any(inside, axis=1), np.sum(between, axis=1)


def points_in_gripper_local(
    grasps: GraspSet, gripper: GripperGeometry, points: np.ndarray, reach: float, chunk: int = 16, subset: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``points_in_gripper`` over a whole cloud, each chunk of nearby grasps against only the points
    within ``reach`` (the gripper's bounding radius) of its box: the (grasps x points) arrays stay
    small. Also how many of the points between the fingers are in ``subset`` (a mask over
    ``points``; None: all of them), from the same pass."""
    collides = np.zeros(len(grasps), dtype=bool)
    inner = np.zeros(len(grasps), dtype=np.int64)
    held = np.zeros(len(grasps), dtype=np.int64)
    order = np.argsort(grasps.translations[:, 0], kind="stable")  # spatially coherent chunks crop tighter
    for start in range(0, len(order), chunk):  # a loop over a few chunks, each vectorized
        members = order[start : start + chunk]
        centres = grasps.translations[members]
        nearby = np.flatnonzero(box_mask(points, centres.min(axis=0) - reach, centres.max(axis=0) + reach))
        inside, between = _gripper_masks(grasps[members], gripper, points[nearby])
        collides[members], inner[members] = np.any(inside, axis=1), np.sum(between, axis=1)
        held[members] = inner[members] if subset is None else np.sum(between & subset[nearby][None], axis=1)
    return collides, inner, held
