"""Instance-based pose-NMS (the SSCL paper's Algorithm 1).

Within each instance: sort by score, keep the best, suppress every grasp within ``distance`` (m)
and ``angle`` (rad) of it, repeat. The angle is the geodesic angle between rotations, taken as the
smaller of the angle to R and to its closing-flipped twin R·diag(1, -1, -1) (a turn of 180° about
the approach axis), so a grasp and its twin count as one.

``pose_nms`` builds the whole suppression matrix in numpy; its greedy pass then loops only over
the grasps it keeps. ``pose_nms_reference`` is the plain loop of the paper, for the tests.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from model.geometry.grasp import GraspSet

FLIP = np.diag([1.0, -1.0, -1.0])


def rotation_distance(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Pairwise symmetric angles (A, B) between rotations (A, 3, 3) and (B, 3, 3)."""
    # trace(R1^T R2) = sum of the elementwise product, for all pairs at once; likewise for the twin.
    return _angle(np.einsum("aij,bij->ab", first, second), np.einsum("aij,bij->ab", first, second @ FLIP))


def paired_rotation_distance(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Symmetric angles (N,) between rotations first[n] and second[n]."""
    return _angle(np.einsum("nij,nij->n", first, second), np.einsum("nij,nij->n", first, second @ FLIP))


def _angle(traces: np.ndarray, twin_traces: np.ndarray) -> np.ndarray:
    # trace(R1^T R2) = 1 + 2 cos(angle); the twin's trace gives the angle to the flipped grasp.
    return np.arccos(np.clip((np.maximum(traces, twin_traces) - 1.0) / 2.0, -1.0, 1.0))


def suppression_matrix(grasps: GraspSet, distance: float, angle: float) -> np.ndarray:
    """(N, N) True where grasp j is within both thresholds of grasp i (and of the same instance).

    A k-d tree finds the pairs within ``distance`` first; only those (a small fraction of N^2)
    get the rotation test.
    """
    count = len(grasps)
    close = np.zeros((count, count), dtype=bool)
    pairs = cKDTree(grasps.translations).query_pairs(distance, output_type="ndarray")
    first, second = pairs[:, 0], pairs[:, 1]
    near = paired_rotation_distance(grasps.rotations[first], grasps.rotations[second]) < angle
    near &= grasps.object_ids[first] == grasps.object_ids[second]
    close[first[near], second[near]] = close[second[near], first[near]] = True
    close[np.arange(count), np.arange(count)] = True
    return close


def pose_nms(grasps: GraspSet, distance: float = 0.01, angle: float = np.radians(30.0), max_candidates: int = 512) -> np.ndarray:
    """Indices of the surviving grasps, best score first.

    ``object_ids`` hold the instance of each grasp; grasps of different instances never suppress
    each other, so each instance gets its own (n_i x n_i) matrix (a loop over the few instances).
    Only the ``max_candidates`` best grasps of each instance are considered.
    """
    kept = []
    for instance in np.unique(grasps.object_ids):
        members = np.flatnonzero(grasps.object_ids == instance)
        order = members[np.argsort(-grasps.scores[members], kind="stable")[:max_candidates]]
        close = suppression_matrix(grasps[order], distance, angle)
        remaining = np.ones(len(order), dtype=bool)
        while remaining.any():
            best = int(np.argmax(remaining))  # first remaining = best remaining score
            kept.append(order[best])
            remaining &= ~close[best]
            remaining[best] = False
    kept = np.array(kept, dtype=np.int64)
    return kept[np.lexsort((kept, -grasps.scores[kept]))]


def pose_nms_reference(grasps: GraspSet, distance: float = 0.01, angle: float = np.radians(30.0)) -> np.ndarray:
    """Algorithm 1 as printed: per instance, repeatedly take the best and delete its neighbours."""
    survivors = []
    for instance in np.unique(grasps.object_ids):
        pool = sorted(np.flatnonzero(grasps.object_ids == instance), key=lambda i: -grasps.scores[i])
        while pool:
            best = pool.pop(0)
            survivors.append(best)
            pool = [
                other
                for other in pool
                if not (
                    np.linalg.norm(grasps.translations[best] - grasps.translations[other]) < distance
                    and rotation_distance(grasps.rotations[best][None], grasps.rotations[other][None])[0, 0] < angle
                )
            ]
    return np.array(sorted(survivors, key=lambda i: (-grasps.scores[i], i)), dtype=np.int64)
