"""Antipodal grasps on an observed cloud, learning-free: the candidates at seed points and their
antipodal score. One definition for the antipodal baseline (``model.evaluation.peers.geometric``)
and the planner's geometric fill of a view short of grasps (``PlannerOptions.geometric_fill``).

At each seed the approach goes into the surface (the inward normal, the camera ray, and halfway
between) and the closing axis takes ``angles`` directions about it. For each candidate the observed
points between the open fingers set the opening (their extent along the closing axis plus
clearance); too few points, too wide an opening, or any point in a finger or the palm (at that
opening) rejects it. The score is antipodality: how well the normals at the jaw contacts line up
with the closing axis. In one view the far side of an object is usually unseen (the points at that
jaw's extreme are then a top edge, normals across the axis), so the score is the cosine at the
better-seen contact, and a grasp whose other contact faces the wrong way (cosine < -0.2) is rejected.
Everything works on whole candidate chunks (candidates x nearby points).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from model.geometry.frames import grasp_rotation, normalize
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry
from model.geometry.pointcloud import box_mask, tree_workers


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


def antipodal_candidates(seeds: np.ndarray, normals: np.ndarray, config: AntipodalConfig) -> GraspSet:
    """Every candidate at each seed point (camera frame) with its outward normal: three approaches
    x ``angles`` closing directions x ``depths``, unscored (width 0)."""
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


def antipodal_scores(
    grasps: GraspSet,
    local: tuple[np.ndarray, np.ndarray, np.ndarray],
    alignment: np.ndarray,
    gripper: GripperGeometry,
    config: AntipodalConfig,
    valid: np.ndarray | None = None,
    required: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Opening width and antipodal score per candidate (score -1 where rejected), from the points
    near it in its own frame (``local``: their x, y and z, each (N, P)) and the cosines of their outward normals with
    its closing axis (``alignment``, (N, P)); ``valid`` (N, P) marks padding out; with ``required``
    (N, P), a candidate holding none of those points between its opened jaws is rejected too."""
    x, y, z = local
    tall = np.abs(z) < gripper.height / 2
    if valid is not None:
        tall &= valid
    inside = tall & (x > -gripper.base_depth) & (x < grasps.depths[:, None])  # between the fingertips and the palm
    reach = np.abs(y)
    between = inside & (reach <= gripper.max_width / 2)
    count = between.sum(axis=1)
    upper = np.where(between, y, -np.inf).max(axis=1)
    lower = np.where(between, y, np.inf).min(axis=1)
    widths = 2 * np.maximum(np.abs(upper), np.abs(lower)) + 2 * config.clearance
    scores = np.full(len(grasps), -1.0)
    # The rest only for the candidates still standing: most fail on their opening or their points.
    rows = np.flatnonzero((count >= config.min_inner_points) & (widths <= gripper.max_width))
    if len(rows) == 0:
        return widths, scores
    x, y, reach, tall, inside, between = x[rows], y[rows], reach[rows], tall[rows], inside[rows], between[rows]
    half = widths[rows, None] / 2
    palm_x = (x > -gripper.base_depth - gripper.finger_width) & (x < -gripper.base_depth)
    hits = (reach < half + gripper.finger_width) & ((inside & (reach > half)) | (tall & palm_x))  # a finger or the palm
    clear = ~np.any(hits, axis=1)
    if required is not None:  # one of those between the jaws as opened, not just within the widest opening
        clear &= np.any(inside & (reach <= half) & required[rows], axis=1)
    # Outward normals at the +y jaw contact should point along +v_C, at the -y contact along -v_C.
    at_upper = between & (y >= upper[rows, None] - config.contact_band)
    at_lower = between & (y <= lower[rows, None] + config.contact_band)
    alignment = alignment[rows]
    cos_upper = np.where(at_upper, alignment, 0).sum(1) / np.maximum(at_upper.sum(1), 1)
    cos_lower = np.where(at_lower, -alignment, 0).sum(1) / np.maximum(at_lower.sum(1), 1)
    plausible = np.minimum(cos_upper, cos_lower) > -0.2
    scores[rows] = np.where(clear & plausible, np.maximum(cos_upper, cos_lower), -1.0)
    return widths, scores


def antipodal_grasps_at(
    points: np.ndarray, normals: np.ndarray, seeds: np.ndarray, gripper: GripperGeometry, config: AntipodalConfig = AntipodalConfig()
) -> GraspSet:
    """The accepted candidates (score > 0) at the points ``seeds`` (indices) of a camera-frame
    cloud with its outward ``normals``, scored against the whole cloud (no NMS); each grasp's
    object id is the index of its seed."""
    points, normals = np.asarray(points, np.float64), np.asarray(normals, np.float64)
    seeds = seeds[np.argsort(points[seeds, 0])]  # spatially coherent chunks crop better
    candidates = antipodal_candidates(points[seeds], normals[seeds], config)
    per_seed = len(candidates) // max(len(seeds), 1)
    candidates.object_ids = np.repeat(seeds, per_seed)
    reach = float(gripper.bounding_radius(np.array([gripper.max_width]), np.array([max(config.depths)]))[0])
    widths, scores = np.zeros(len(candidates)), np.full(len(candidates), -1.0)
    for start in range(0, len(candidates), config.chunk):  # chunks bound the (candidates x points) arrays
        part = slice(start, start + config.chunk)
        centres = candidates.translations[part]
        near = box_mask(points, centres.min(axis=0) - reach, centres.max(axis=0) + reach)
        chunk = candidates[part]
        local = np.einsum("nji,npj->npi", chunk.rotations, points[near][None] - chunk.translations[:, None])
        alignment = np.einsum("npj,nj->np", normals[near][None].repeat(len(chunk), 0), chunk.closings)
        widths[part], scores[part] = antipodal_scores(chunk, (local[..., 0], local[..., 1], local[..., 2]), alignment, gripper, config)
    keep = scores > 0
    result = candidates[keep]
    result.widths, result.scores, result.heights = widths[keep], scores[keep], np.full(int(keep.sum()), gripper.height)
    return result


FILL_NEIGHBOURS = 1024  # nearest points per seed its candidates are scored against: the gripper's reach on a 3 mm voxel cloud


def antipodal_grasps_near(
    points: np.ndarray,
    normals: np.ndarray,
    seeds: np.ndarray,
    gripper: GripperGeometry,
    config: AntipodalConfig = AntipodalConfig(),
    required: np.ndarray | None = None,
) -> GraspSet:
    """``antipodal_grasps_at`` for a few seeds, fast: each seed's candidates are scored against its
    ``FILL_NEIGHBOURS`` nearest points within the gripper's reach only, not against every point of a
    box around a chunk; a point beyond those is not seen (the planner's exact re-check follows).
    ``required`` (N,) bool: only grasps that hold one of those points between their jaws."""
    points, normals = np.asarray(points, np.float64), np.asarray(normals, np.float64)
    if len(seeds) == 0 or len(points) == 0:
        return GraspSet.empty()
    reach = float(gripper.bounding_radius(np.array([gripper.max_width]), np.array([max(config.depths)]))[0])
    k = min(FILL_NEIGHBOURS, len(points))
    _, index = cKDTree(points).query(points[seeds], k=k, distance_upper_bound=reach, workers=tree_workers(len(seeds)))
    index = index.reshape(len(seeds), k)
    found = index < len(points)
    index = np.minimum(index, len(points) - 1)
    if required is not None:  # a seed with none of those points near it has no candidate to keep: not scored
        hopeful = np.any(np.asarray(required, bool)[index] & found, axis=1)
        seeds, index, found = seeds[hopeful], index[hopeful], found[hopeful]
        if len(seeds) == 0:
            return GraspSet.empty()
    candidates = antipodal_candidates(points[seeds], normals[seeds], config)
    per_seed = len(candidates) // len(seeds)
    candidates.object_ids = np.repeat(seeds, per_seed)
    valid = np.repeat(found, per_seed, axis=0)
    # Each seed's neighbourhood in each of its candidates' frames, one matrix product per seed (float32
    # is plenty here), laid out (S, candidates, axis, K): x, y and z come out contiguous along K.
    rotations = candidates.rotations.reshape(len(seeds), per_seed, 3, 3).astype(np.float32)
    relative = (points[index] - points[seeds][:, None]).astype(np.float32)  # every candidate of a seed sits at it
    axes = rotations.transpose(0, 1, 3, 2).reshape(len(seeds), per_seed * 3, 3)  # each candidate's three axes as rows
    local = (axes @ relative.transpose(0, 2, 1)).reshape(len(seeds), per_seed, 3, k)  # one product per seed, not per candidate
    x, y, z = (local[:, :, axis].reshape(len(candidates), k) for axis in range(3))
    closings = rotations[..., 1]  # (S, candidates, 3)
    alignment = (closings @ normals[index].astype(np.float32).transpose(0, 2, 1)).reshape(len(candidates), k)
    needed = None if required is None else np.repeat(np.asarray(required, bool)[index], per_seed, axis=0)
    widths, scores = antipodal_scores(candidates, (x, y, z), alignment, gripper, config, valid, needed)
    keep = scores > 0
    result = candidates[keep]
    result.widths, result.scores, result.heights = widths[keep], scores[keep], np.full(int(keep.sum()), gripper.height)
    return result
