"""The learning-free peer: GPD-style antipodal sampling on the observed cloud, then a collision check.

1. The cloud is voxel-downsampled and its normals estimated (Open3D); the table is removed as the
   dominant RANSAC plane.
2. Seeds are random object points; the candidates at them, their openings, the collision check and
   the antipodal score are ``model.geometry.antipodal``'s (which the planner's geometric fill shares).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import open3d as o3d

from model.evaluation.peers import Method
from model.geometry.antipodal import AntipodalConfig, antipodal_grasps_at
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry
from model.geometry.support import plane_by_ransac, ransac_sample

TABLE_BAND = 0.006  # metres from the dominant plane that count as the table


def remove_table(cloud: o3d.geometry.PointCloud, rng: np.random.Generator) -> np.ndarray:
    """Indices of the points off the dominant plane."""
    if len(cloud.points) < 100:
        return np.arange(len(cloud.points))
    # The project's RANSAC, not Open3D's: that one runs its hypotheses on several threads, and
    # under load the same seed gave different planes (and grasps) from one run to the next.
    points = np.asarray(cloud.points)
    normal, offset, _ = plane_by_ransac(ransac_sample(points, rng), rng, TABLE_BAND)
    return np.flatnonzero(np.abs(points @ normal - offset) >= TABLE_BAND)


def antipodal_grasps(
    points: np.ndarray, gripper: GripperGeometry, rng: np.random.Generator, config: AntipodalConfig | None = None
) -> GraspSet:
    """Scored, collision-checked antipodal grasps on a camera-frame cloud (no NMS)."""
    config = config or AntipodalConfig()
    points = np.asarray(points, dtype=np.float64)
    if len(points) > config.max_points:
        points = points[rng.choice(len(points), config.max_points, replace=False)]
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud = cloud.voxel_down_sample(config.voxel)
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=0.012, max_nn=30))
    cloud.orient_normals_towards_camera_location(np.zeros(3))
    all_points, all_normals = np.asarray(cloud.points), np.asarray(cloud.normals)
    objects = remove_table(cloud, rng)
    if len(objects) == 0:
        return GraspSet.empty()
    grasps = antipodal_grasps_at(
        all_points, all_normals, rng.choice(objects, min(config.seeds, len(objects)), replace=False), gripper, config
    )
    grasps.object_ids = np.full(len(grasps), -1)
    return grasps


def build(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The peers' registry entry (``weights`` unused: nothing is learned)."""
    rng = np.random.default_rng(seed)
    return lambda frame: antipodal_grasps(frame.observation().points, gripper, rng)
