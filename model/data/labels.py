"""Stage 5-6 of the data engine: one view's point cloud and its per-point labels.

* semantic: object (1) vs table/background (0); instance: 0 for background, i for object i;
* graspable: a scene grasp of the point's own object with score > 0.5 has its grasp point within
  5 mm of the point (the SSCL paper's point-grasp mapping);
* the assigned grasp is, among those grasps, the best-scoring collision-free one if any, else the
  best-scoring one; so a point is labelled colliding only when every nearby grasp collides. Ties
  (scores come in 0.1 steps) go to the approach nearest the camera ray, then the narrowest opening;
* collision: the assigned grasp's gripper intersects the table or another object (python-fcl).

Rotations are re-canonicalized in the camera frame, where the network predicts them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from model.collision import CollisionMesh, below_plane, collides_with_meshes
from model.frames import canonicalize_closing, invert_transform
from model.grasp import GraspSet
from model.gripper import GripperGeometry

GRASPABLE_SCORE = 0.5
MAPPING_RADIUS = 0.005
RAY_BIN_DEGREES = 10.0  # approach-to-camera-ray angles closer than this count as equal


@dataclass
class PointLabels:
    semantic: np.ndarray  # (N,) uint8
    instance: np.ndarray  # (N,) int16
    graspable: np.ndarray  # (N,) bool
    collision: np.ndarray  # (N,) bool, True = the assigned grasp collides (only where graspable)
    approach: np.ndarray  # (N, 3) float32, zero where not graspable
    closing: np.ndarray  # (N, 3) canonical
    width: np.ndarray  # (N,)
    depth: np.ndarray
    score: np.ndarray
    grasp_point: np.ndarray  # (N, 3) assigned grasp's t, NaN where not graspable

    def as_arrays(self) -> dict[str, np.ndarray]:
        return dict(self.__dict__)


def scene_grasps_in_camera(
    annotations: list[GraspSet], object_poses: np.ndarray, camera_pose: np.ndarray, min_score: float = GRASPABLE_SCORE
) -> GraspSet:
    """All objects' grasps above ``min_score`` in the camera frame, object_ids = instance ids (1..K)."""
    camera_from_world = invert_transform(camera_pose)
    sets = []
    for instance, (grasps, pose) in enumerate(zip(annotations, object_poses), start=1):
        chosen = grasps[grasps.scores > min_score].transformed(camera_from_world @ pose)
        chosen.object_ids[:] = instance
        sets.append(chosen)
    merged = GraspSet.concatenate(sets)
    merged.rotations = canonicalize_closing(merged.rotations)
    return merged


def scene_collisions(
    grasps: GraspSet, gripper: GripperGeometry, meshes: list[CollisionMesh], camera_pose: np.ndarray
) -> np.ndarray:
    """Collision of each camera-frame grasp with the table top (z = 0 in the world) or another object."""
    table_normal = camera_pose[:3, :3].T @ np.array([0.0, 0.0, 1.0])  # world up, in the camera frame
    table_offset = -float(table_normal @ (camera_pose[:3, :3].T @ camera_pose[:3, 3]))
    collided = below_plane(grasps, gripper, table_normal, table_offset)
    remaining = np.flatnonzero(~collided)
    collided[remaining] = collides_with_meshes(grasps[remaining], gripper, meshes)
    return collided


def label_points(
    points: np.ndarray,
    instance: np.ndarray,
    grasps: GraspSet,
    gripper: GripperGeometry,
    meshes: list[CollisionMesh],
    camera_pose: np.ndarray,
) -> PointLabels:
    """Per-point labels of camera-frame ``points`` with instance ids, from camera-frame scene grasps."""
    count = len(points)
    labels = PointLabels(
        semantic=(instance > 0).astype(np.uint8),
        instance=instance.astype(np.int16),
        graspable=np.zeros(count, bool),
        collision=np.zeros(count, bool),
        approach=np.zeros((count, 3), np.float32),
        closing=np.zeros((count, 3), np.float32),
        width=np.zeros(count, np.float32),
        depth=np.zeros(count, np.float32),
        score=np.zeros(count, np.float32),
        grasp_point=np.full((count, 3), np.nan, np.float32),
    )
    object_points = np.flatnonzero(instance > 0)
    if len(grasps) == 0 or len(object_points) == 0:
        return labels
    pairs = cKDTree(points[object_points]).sparse_distance_matrix(
        cKDTree(grasps.translations), MAPPING_RADIUS, output_type="ndarray"
    )
    point_of_pair = object_points[pairs["i"]]
    grasp_of_pair = pairs["j"].astype(np.int64)
    same_object = grasps.object_ids[grasp_of_pair] == instance[point_of_pair]
    point_of_pair, grasp_of_pair = point_of_pair[same_object], grasp_of_pair[same_object]
    if len(point_of_pair) == 0:
        return labels

    candidates, grasp_of_pair = np.unique(grasp_of_pair, return_inverse=True)
    collides = scene_collisions(grasps[candidates], gripper, meshes, camera_pose)
    # Rank pairs by (collision-free, score, approach nearest the camera ray, narrowest opening) and
    # keep each point's first. Scores come in 0.1 steps, so many nearby grasps tie; the two geometric
    # tie-breaks make the point -> grasp mapping a function of what the camera sees, which the
    # network can learn, instead of an arbitrary pick among equals. lexsort sorts by the last key first.
    pair_grasps = candidates[grasp_of_pair]
    rays = points[point_of_pair] / np.maximum(np.linalg.norm(points[point_of_pair], axis=1, keepdims=True), 1e-9)
    ray_angle = np.arccos(np.clip(np.sum(grasps.approaches[pair_grasps] * rays, axis=1), -1.0, 1.0))
    ray_bin = np.floor(ray_angle / np.radians(RAY_BIN_DEGREES))
    preference = np.lexsort((
        grasps.widths[pair_grasps], ray_bin, -grasps.scores[pair_grasps], collides[grasp_of_pair], point_of_pair
    ))
    ordered_points = point_of_pair[preference]
    first = np.concatenate([[True], ordered_points[1:] != ordered_points[:-1]])
    chosen_points = ordered_points[first]
    chosen = candidates[grasp_of_pair[preference][first]]

    labels.graspable[chosen_points] = True
    labels.collision[chosen_points] = collides[np.searchsorted(candidates, chosen)]
    labels.approach[chosen_points] = grasps.approaches[chosen]
    labels.closing[chosen_points] = grasps.closings[chosen]
    labels.width[chosen_points] = grasps.widths[chosen]
    labels.depth[chosen_points] = grasps.depths[chosen]
    labels.score[chosen_points] = grasps.scores[chosen]
    labels.grasp_point[chosen_points] = grasps.translations[chosen]
    return labels
