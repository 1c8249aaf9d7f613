"""The learning-free peer: GPD-style antipodal sampling on the observed cloud, then a collision check.

1. The table is removed as the dominant RANSAC plane (Open3D); normals come from the cloud itself.
2. Seeds are random object points. At each, the approach goes into the surface (the inward normal,
   the camera ray, and halfway between) and the closing axis takes ``angles`` directions about it.
3. For each candidate the observed points between the open fingers set the opening (their extent
   along the closing axis plus clearance); too few points, too wide an opening, or any point in a
   finger or the palm (at that opening) rejects it.
4. The score is antipodality: how well the normals at the jaw contacts line up with the closing
   axis. In one view the far side of an object is usually unseen (the points at that jaw's extreme
   are then a top edge, normals across the axis), so the score is the cosine at the better-seen
   contact, and a grasp whose other contact faces the wrong way (cosine < -0.2) is rejected.

Everything after the seeding works on whole candidate chunks (candidates x nearby points).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import open3d as o3d

from model.evaluation.peers import Method
from model.geometry.frames import grasp_rotation, normalize
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry
from model.geometry.pointcloud import box_mask
from model.geometry.support import plane_by_ransac, ransac_sample


@dataclass(frozen=True)
class AntipodalConfig:
    max_points: int = 20000  # the same input budget as the networks
    seeds: int = 300
    angles: int = 6
    depths: tuple[float, ...] = (0.02, 0.035)
    voxel: float = 0.003
    clearance: float = 0.005
    min_inner_points: int = 10
    contact_band: float = 0.003  # points this close to a jaw's extreme count as its contact
    chunk: int = 128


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


def _candidates(seeds: np.ndarray, normals: np.ndarray, config: AntipodalConfig) -> GraspSet:
    rays = normalize(seeds)  # the camera sits at the origin of the camera frame
    approaches = np.stack([-normals, rays, normalize(rays - normals)], axis=1)  # (S, 3, 3)
    helper = np.where(np.abs(approaches[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    first = normalize(np.cross(approaches, helper))
    second = np.cross(approaches, first)
    theta = np.pi * np.arange(config.angles) / config.angles
    closings = first[:, :, None] * np.cos(theta)[:, None] + second[:, :, None] * np.sin(theta)[:, None]  # (S, 3, A, 3)
    shape = closings.shape[:3]
    approach = np.broadcast_to(approaches[:, :, None], shape + (3,))
    depth_count = len(config.depths)
    return GraspSet(
        translations=np.repeat(np.broadcast_to(seeds[:, None, None], shape + (3,)).reshape(-1, 3), depth_count, axis=0),
        rotations=np.repeat(grasp_rotation(approach.reshape(-1, 3), closings.reshape(-1, 3)), depth_count, axis=0),
        widths=0.0,
        depths=np.tile(config.depths, int(np.prod(shape))),
        heights=0.0,
        scores=0.0,
        object_ids=-1,
    )


def _evaluate_chunk(
    grasps: GraspSet, points: np.ndarray, normals: np.ndarray, gripper: GripperGeometry, config: AntipodalConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Opening width and antipodal score per candidate (score -1 where rejected)."""
    local = np.einsum("nji,npj->npi", grasps.rotations, points[None] - grasps.translations[:, None])
    x, y, z = local[..., 0], local[..., 1], local[..., 2]
    tall = np.abs(z) < gripper.height / 2
    along = (x > -gripper.base_depth) & (x < grasps.depths[:, None])
    between = tall & along & (np.abs(y) <= gripper.max_width / 2)
    count = between.sum(axis=1)
    upper = np.where(between, y, -np.inf).max(axis=1)
    lower = np.where(between, y, np.inf).min(axis=1)
    widths = 2 * np.maximum(np.abs(upper), np.abs(lower)) + 2 * config.clearance
    half = widths[:, None] / 2
    finger = tall & along & (np.abs(y) > half) & (np.abs(y) < half + gripper.finger_width)
    palm = tall & (x > -gripper.base_depth - gripper.finger_width) & (x < -gripper.base_depth) & (np.abs(y) < half + gripper.finger_width)
    valid = (count >= config.min_inner_points) & (widths <= gripper.max_width) & ~np.any(finger | palm, axis=1)
    # Outward normals at the +y jaw contact should point along +v_C, at the -y contact along -v_C.
    alignment = np.einsum("npj,nj->np", normals[None].repeat(len(grasps), 0), grasps.closings)
    at_upper = between & (y >= upper[:, None] - config.contact_band)
    at_lower = between & (y <= lower[:, None] + config.contact_band)
    cos_upper = np.where(at_upper, alignment, 0).sum(1) / np.maximum(at_upper.sum(1), 1)
    cos_lower = np.where(at_lower, -alignment, 0).sum(1) / np.maximum(at_lower.sum(1), 1)
    plausible = np.minimum(cos_upper, cos_lower) > -0.2
    return widths, np.where(valid & plausible, np.maximum(cos_upper, cos_lower), -1.0)


def antipodal_grasps(
    points: np.ndarray, gripper: GripperGeometry, rng: np.random.Generator, config: AntipodalConfig = AntipodalConfig()
) -> GraspSet:
    """Scored, collision-checked antipodal grasps on a camera-frame cloud (no NMS)."""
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
    seeds = rng.choice(objects, min(config.seeds, len(objects)), replace=False)
    seeds = seeds[np.argsort(all_points[seeds, 0])]  # spatially coherent chunks crop better
    candidates = _candidates(all_points[seeds], all_normals[seeds], config)
    reach = float(gripper.bounding_radius(np.array([gripper.max_width]), np.array([max(config.depths)]))[0])
    widths, scores = np.zeros(len(candidates)), np.full(len(candidates), -1.0)
    for start in range(0, len(candidates), config.chunk):  # chunks bound the (candidates x points) arrays
        part = slice(start, start + config.chunk)
        centres = candidates.translations[part]
        near = box_mask(all_points, centres.min(axis=0) - reach, centres.max(axis=0) + reach)
        widths[part], scores[part] = _evaluate_chunk(candidates[part], all_points[near], all_normals[near], gripper, config)
    keep = scores > 0
    result = candidates[keep]
    result.widths, result.scores, result.heights = widths[keep], scores[keep], np.full(int(keep.sum()), gripper.height)
    return result


def build(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The peers' registry entry (``weights`` unused: nothing is learned)."""
    rng = np.random.default_rng(seed)
    return lambda frame: antipodal_grasps(frame.observation().points, gripper, rng)
