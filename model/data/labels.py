"""Stage 5-6 of the data engine: one view's point cloud and its per-point labels.

* semantic: object (1) vs table/background (0); instance: 0 for background, i for object i;
* graspable: a scene grasp of the point's own object with score > 0.5 has its grasp point within
  ``mapping_radius`` of the point (the SSCL paper maps at 5 mm; see ``LabelConfig`` for ours);
* candidates: every such grasp whose score is within ``score_margin`` of the best one there, up to
  ``max_candidates``, ranked collision-free first, then by score, then by the approach nearest the
  camera ray (10 degree bins), then by the narrowest opening. Neighbouring points then share most
  of their candidates, so "any of these grasps" is a smooth target where "this one grasp" is not;
* the primary grasp (candidate 0) fills the per-point fields ``approach`` ... ``grasp_point`` and
  ``collision``: a point is labelled colliding only when every nearby grasp collides.

The candidate grasps of a view are stored once, as a table (``CandidateTable``), and each point
holds up to K row indices into it (-1 pads). Rotations are canonical in the camera frame, where
the network predicts them.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from scipy.spatial import cKDTree

from model.data.collision import CollisionMesh, collides_with_meshes
from model.geometry.boxes import below_plane
from model.geometry.frames import canonicalize_closing, invert_transform
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry

GRASPABLE_SCORE = 0.5
RAY_BIN_DEGREES = 10.0  # approach-to-camera-ray angles closer than this count as equal


@dataclass(frozen=True)
class LabelConfig:
    """How scene grasps map onto points. The defaults were chosen by the label-quality figures
    of docs/DATA.md (``python -m model.data label-quality``): at the paper's 5 mm the mask is
    speckled, because the annotation's grasp points lie about 9 mm apart on the surface."""

    mapping_radius: float = 0.015
    score_margin: float = 0.1
    max_candidates: int = 16


@dataclass
class CandidateTable:
    """The distinct candidate grasps of one view (M rows), camera frame."""

    translation: np.ndarray  # (M, 3) float32
    approach: np.ndarray  # (M, 3) float32
    closing: np.ndarray  # (M, 3) float32, canonical
    width: np.ndarray  # (M,) float32
    depth: np.ndarray  # (M,) float32
    score: np.ndarray  # (M,) float32
    collision: np.ndarray  # (M,) bool

    @classmethod
    def from_grasps(cls, grasps: GraspSet, collision: np.ndarray) -> CandidateTable:
        return cls(
            translation=grasps.translations.astype(np.float32),
            approach=grasps.approaches.astype(np.float32),
            closing=grasps.closings.astype(np.float32),
            width=grasps.widths.astype(np.float32),
            depth=grasps.depths.astype(np.float32),
            score=grasps.scores.astype(np.float32),
            collision=np.asarray(collision, bool),
        )

    def as_arrays(self) -> dict[str, np.ndarray]:
        return {f"candidate_{f.name}": getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_arrays(cls, arrays) -> CandidateTable:
        return cls(**{f.name: arrays[f"candidate_{f.name}"] for f in fields(cls)})


@dataclass
class PointLabels:
    semantic: np.ndarray  # (N,) uint8
    instance: np.ndarray  # (N,) int16
    graspable: np.ndarray  # (N,) bool
    collision: np.ndarray  # (N,) bool, True = the primary grasp collides (only where graspable)
    approach: np.ndarray  # (N, 3) float32, the primary grasp's; zero where not graspable
    closing: np.ndarray  # (N, 3) canonical
    width: np.ndarray  # (N,)
    depth: np.ndarray
    score: np.ndarray
    grasp_point: np.ndarray  # (N, 3) primary grasp's t, NaN where not graspable
    candidates: np.ndarray  # (N, K) int32 rows of ``table``, best first, -1 pads
    table: CandidateTable

    @classmethod
    def per_point_fields(cls) -> list[str]:
        return [f.name for f in fields(cls) if f.name != "table"]

    def as_arrays(self) -> dict[str, np.ndarray]:
        arrays = {f"label_{name}": getattr(self, name) for name in self.per_point_fields()}
        return {**arrays, **self.table.as_arrays()}

    @classmethod
    def from_arrays(cls, arrays) -> PointLabels:
        return cls(
            table=CandidateTable.from_arrays(arrays),
            **{name: arrays[f"label_{name}"] for name in cls.per_point_fields()},
        )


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


def scene_collisions(grasps: GraspSet, gripper: GripperGeometry, meshes: list[CollisionMesh], camera_pose: np.ndarray) -> np.ndarray:
    """Collision of each camera-frame grasp with the table top (z = 0 in the world) or another object."""
    table_normal = camera_pose[:3, :3].T @ np.array([0.0, 0.0, 1.0])  # world up, in the camera frame
    table_offset = -float(table_normal @ (camera_pose[:3, :3].T @ camera_pose[:3, 3]))
    collided = below_plane(grasps, gripper, table_normal, table_offset)
    remaining = np.flatnonzero(~collided)
    collided[remaining] = collides_with_meshes(grasps[remaining], gripper, meshes)
    return collided


def empty_labels(instance: np.ndarray, max_candidates: int = LabelConfig.max_candidates) -> PointLabels:
    """Labels of a view with no grasp: instances only."""
    count = len(instance)
    return PointLabels(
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
        candidates=np.full((count, max_candidates), -1, np.int32),
        table=CandidateTable.from_grasps(GraspSet.empty(), np.zeros(0, bool)),
    )


def _runs(sorted_keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start index of each run of equal keys, and each element's rank inside its run."""
    start = np.flatnonzero(np.concatenate([[True], sorted_keys[1:] != sorted_keys[:-1]]))
    lengths = np.diff(np.append(start, len(sorted_keys)))
    return start, np.arange(len(sorted_keys)) - np.repeat(start, lengths)


def label_points(
    points: np.ndarray,
    instance: np.ndarray,
    grasps: GraspSet,
    gripper: GripperGeometry,
    meshes: list[CollisionMesh],
    camera_pose: np.ndarray,
    config: LabelConfig = LabelConfig(),
) -> PointLabels:
    """Per-point labels of camera-frame ``points`` with instance ids, from camera-frame scene grasps."""
    labels = empty_labels(instance, config.max_candidates)
    object_points = np.flatnonzero(instance > 0)
    if len(grasps) == 0 or len(object_points) == 0:
        return labels
    pairs = cKDTree(points[object_points]).sparse_distance_matrix(
        cKDTree(grasps.translations), config.mapping_radius, output_type="ndarray"
    )
    point_of_pair = object_points[pairs["i"]]
    grasp_of_pair = pairs["j"].astype(np.int64)
    same_object = grasps.object_ids[grasp_of_pair] == instance[point_of_pair]
    point_of_pair, grasp_of_pair = point_of_pair[same_object], grasp_of_pair[same_object]
    if len(point_of_pair) == 0:
        return labels

    nearby, grasp_of_pair = np.unique(grasp_of_pair, return_inverse=True)
    collides = scene_collisions(grasps[nearby], gripper, meshes, camera_pose)
    pair_grasps = nearby[grasp_of_pair]
    rays = points[point_of_pair] / np.maximum(np.linalg.norm(points[point_of_pair], axis=1, keepdims=True), 1e-9)
    ray_angle = np.arccos(np.clip(np.sum(grasps.approaches[pair_grasps] * rays, axis=1), -1.0, 1.0))
    ray_bin = np.floor(ray_angle / np.radians(RAY_BIN_DEGREES))
    pair_scores = grasps.scores[pair_grasps]
    # lexsort sorts by the last key first: per point, collision-free, best score, nearest the ray, narrowest.
    order = np.lexsort((grasps.widths[pair_grasps], ray_bin, -pair_scores, collides[grasp_of_pair], point_of_pair))
    run_start, _ = _runs(point_of_pair[order])
    # Within the margin of the primary (the run's first: the best collision-free grasp, if any).
    primary_score = np.repeat(pair_scores[order][run_start], np.diff(np.append(run_start, len(order))))
    order = order[pair_scores[order] >= primary_score - config.score_margin - 1e-6]
    _, rank = _runs(point_of_pair[order])
    kept_rows, kept_rank = order[rank < config.max_candidates], rank[rank < config.max_candidates]

    table_grasps, table_row = np.unique(grasp_of_pair[kept_rows], return_inverse=True)
    labels.table = CandidateTable.from_grasps(grasps[nearby[table_grasps]], collides[table_grasps])
    labels.candidates[point_of_pair[kept_rows], kept_rank] = table_row.astype(np.int32)

    chosen_points = np.unique(point_of_pair[kept_rows])
    primary = labels.candidates[chosen_points, 0]
    table = labels.table
    labels.graspable[chosen_points] = True
    labels.collision[chosen_points] = table.collision[primary]
    labels.approach[chosen_points] = table.approach[primary]
    labels.closing[chosen_points] = table.closing[primary]
    labels.width[chosen_points] = table.width[primary]
    labels.depth[chosen_points] = table.depth[primary]
    labels.score[chosen_points] = table.score[primary]
    labels.grasp_point[chosen_points] = table.translation[primary]
    return labels
