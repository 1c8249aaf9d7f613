"""Grasp quality: jaw contacts on a mesh and the friction-cone force-closure score.

A parallel-jaw grasp closes along the line through its fingertip centre c = t + depth * v_A in
direction v_C (as dex-net's ParallelJawPtGrasp3D does in graspnetAPI's evaluation). The jaws start
outside the object, so the contacts are the first surface hits of two rays cast inward along that
line from either side; Open3D's RaycastingScene casts all of them at once.

Two point contacts force-close under Coulomb friction mu when the line between them lies inside
both friction cones: the angle between each jaw force and the inward surface normal is at most
atan(mu). mu_min is the smallest level of ``FRICTION_LEVELS`` that passes; score = 1.1 - mu_min.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

FRICTION_LEVELS = np.round(np.arange(1, 11) * 0.1, 1)  # 0.1, 0.2, ..., 1.0
SCORE_OFFSET = 1.1


@dataclass
class JawContacts:
    """Contacts of N jaw lines; ``valid`` is False where the line misses or cannot close."""

    valid: np.ndarray  # (N,) bool
    positive_point: np.ndarray  # (N, 3) contact on the +v_C side
    negative_point: np.ndarray  # (N, 3) contact on the -v_C side
    positive_normal: np.ndarray  # (N, 3) outward surface normals at the contacts
    negative_normal: np.ndarray
    half_extent: np.ndarray  # (N,) farthest contact from the jaw centre, along v_C


def raycasting_scene(mesh: o3d.geometry.TriangleMesh) -> o3d.t.geometry.RaycastingScene:
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(mesh))
    return scene


def find_jaw_contacts(
    scene: o3d.t.geometry.RaycastingScene, centres: np.ndarray, closings: np.ndarray, reach: float | np.ndarray
) -> JawContacts:
    """Contacts of jaws that start ``reach`` (one value, or one per jaw) from ``centres`` on both
    sides and close along ``closings``."""
    count = len(centres)
    reach = np.broadcast_to(np.asarray(reach, dtype=np.float64), (count,))
    origins = np.concatenate([centres + reach[:, None] * closings, centres - reach[:, None] * closings])
    directions = np.concatenate([-closings, closings])
    rays = np.concatenate([origins, directions], axis=1).astype(np.float32)
    hits = scene.cast_rays(o3d.core.Tensor(rays))
    distance = hits["t_hit"].numpy().astype(np.float64)
    normals = hits["primitive_normals"].numpy().astype(np.float64)
    # A jaw whose start lies inside the object hits a back face first: it could never close there.
    entering = np.sum(normals * directions, axis=1) < 0
    hit = np.isfinite(distance) & entering
    points = origins + np.where(np.isfinite(distance), distance, 0.0)[:, None] * directions
    positive, negative = slice(0, count), slice(count, 2 * count)
    offsets_positive = reach - np.where(hit[positive], distance[positive], reach)
    offsets_negative = reach - np.where(hit[negative], distance[negative], reach)
    # Both first hits on their own side of each other, i.e. the jaws meet the object before crossing.
    valid = hit[positive] & hit[negative] & (offsets_positive + offsets_negative > 0)
    return JawContacts(
        valid=valid,
        positive_point=points[positive],
        negative_point=points[negative],
        positive_normal=normals[positive],
        negative_normal=normals[negative],
        half_extent=np.maximum(np.abs(offsets_positive), np.abs(offsets_negative)),
    )


def minimum_friction(
    closings: np.ndarray, positive_normals: np.ndarray, negative_normals: np.ndarray, levels: np.ndarray = FRICTION_LEVELS
) -> np.ndarray:
    """Smallest friction level at which each two-contact grasp force-closes (inf where none does).

    The +v_C jaw pushes along -v_C against a surface with outward normal n+, so its force makes an
    angle arccos(v_C . n+) with the inward normal; symmetrically arccos(-v_C . n-) on the other side.
    """
    cos_positive = np.sum(closings * positive_normals, axis=-1)
    cos_negative = -np.sum(closings * negative_normals, axis=-1)
    worst_angle = np.arccos(np.clip(np.minimum(cos_positive, cos_negative), -1.0, 1.0))
    closes = worst_angle[:, None] <= np.arctan(levels)[None, :] + 1e-9
    first = np.argmax(closes, axis=1)
    return np.where(closes.any(axis=1), levels[first], np.inf)


def score_from_friction(mu_min: np.ndarray) -> np.ndarray:
    """GraspNet score 1.1 - mu_min; 0 for grasps that never force-close."""
    # Rounded so that mu = 0.6 scores exactly 0.5 (not 0.5000000000000001), which thresholds rely on.
    return np.where(np.isfinite(mu_min), np.round(SCORE_OFFSET - mu_min, 6), 0.0)
