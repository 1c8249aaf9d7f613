"""Stage 2 of the data engine: dense per-object grasp annotation, cached on disk.

GraspNet-style candidates: surface points t, approach views v_A around the inward normal, in-plane
closing angles and several depths. Each candidate's jaw contacts come from ray casting, its score
from the friction-cone test at every mu, and a grasp whose gripper intersects the object itself
(python-fcl) is dropped. All steps but the fcl calls work on whole candidate arrays.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import open3d as o3d

from model.data.collision import CollisionMesh, collides_with_meshes
from model.data.objects import ObjectSpec, get_object, scaled_mesh
from model.data.quality import find_jaw_contacts, minimum_friction, raycasting_scene, score_from_friction
from model.geometry.frames import canonicalize_closing, fibonacci_sphere, grasp_rotation, normalize
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry
from model.storage import atomic_save_npz

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class AnnotationConfig:
    surface_points: int = 400
    views: int = 64  # approach directions on the sphere; those near the inward normal are used
    max_view_angle_deg: float = 60.0
    angles: int = 8  # in-plane closing angles over [0, pi) (the jaw is symmetric)
    depths: tuple[float, ...] = (0.01, 0.02, 0.03, 0.04)
    clearance: float = 0.005  # free space between each finger and its contact when open
    max_collision_checks: int = 12000  # force-closing candidates sent to fcl, sampled uniformly
    seed: int = 0

    def digest(self) -> str:
        return hashlib.sha256(json.dumps(asdict(self), sort_keys=True).encode()).hexdigest()[:10]


def candidate_grasps(points: np.ndarray, normals: np.ndarray, config: AnnotationConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Translations (M, 3), rotations (M, 3, 3) and depths (M,) of all candidates."""
    views = fibonacci_sphere(config.views)
    # Approach into the surface: v_A within max_view_angle of the inward normal -n.
    alignment = -normals @ views.T  # (P, V)
    point_index, view_index = np.nonzero(alignment >= np.cos(np.radians(config.max_view_angle_deg)))
    approach = views[view_index]
    # In-plane basis orthogonal to each approach, then closing directions at evenly spaced angles.
    helper = np.where(np.abs(approach[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    first = normalize(np.cross(approach, helper))
    second = np.cross(approach, first)
    theta = np.arange(config.angles) * np.pi / config.angles
    closing = first[:, None] * np.cos(theta)[None, :, None] + second[:, None] * np.sin(theta)[None, :, None]
    rotations = grasp_rotation(np.repeat(approach, config.angles, axis=0), closing.reshape(-1, 3))
    pair_points = np.repeat(points[point_index], config.angles, axis=0)
    depths = np.asarray(config.depths)
    return (
        np.repeat(pair_points, len(depths), axis=0),
        np.repeat(rotations, len(depths), axis=0),
        np.tile(depths, len(pair_points)),
    )


def annotate_mesh(mesh: o3d.geometry.TriangleMesh, gripper: GripperGeometry, config: AnnotationConfig, object_id: int = -1) -> GraspSet:
    """Force-closing, self-collision-free grasps of one mesh, in its frame, canonical v_C."""
    o3d.utility.random.seed(config.seed)
    samples = mesh.sample_points_uniformly(config.surface_points, use_triangle_normal=True)
    points, normals = np.asarray(samples.points), normalize(np.asarray(samples.normals))
    translations, rotations, depths = candidate_grasps(points, normals, config)
    centres = translations + depths[:, None] * rotations[:, :, 0]
    contacts = find_jaw_contacts(raycasting_scene(mesh), centres, rotations[:, :, 1], gripper.max_width / 2 + 0.01)
    widths = 2 * (contacts.half_extent + config.clearance)
    mu_min = minimum_friction(rotations[:, :, 1], contacts.positive_normal, contacts.negative_normal)
    keep = contacts.valid & (widths <= gripper.max_width) & np.isfinite(mu_min)
    index = np.flatnonzero(keep)
    if len(index) > config.max_collision_checks:
        index = np.sort(np.random.default_rng(config.seed).choice(index, config.max_collision_checks, replace=False))
    grasps = GraspSet(
        translations=translations[index],
        rotations=canonicalize_closing(rotations[index]),
        widths=widths[index],
        depths=depths[index],
        heights=gripper.height,
        scores=score_from_friction(mu_min[index]),
        object_ids=object_id,
    )
    own = CollisionMesh(np.asarray(mesh.vertices), np.asarray(mesh.triangles))
    return grasps[~collides_with_meshes(grasps, gripper, [own], skip_own_object=False)]


class AnnotationCache:
    """Per-object grasp annotations on disk: ``<root>/<config digest>/<object key>.npz``.

    An object with no valid grasp is cached as an empty file too, so it is skipped, not retried.
    """

    def __init__(self, root: str | Path, gripper: GripperGeometry, config: AnnotationConfig = AnnotationConfig()):
        self.gripper = gripper
        self.config = config
        self.directory = Path(root) / f"{gripper.name}-{config.digest()}"

    def path(self, spec: ObjectSpec) -> Path:
        return self.directory / f"{spec.key}.npz"

    def get(self, spec: ObjectSpec) -> GraspSet:
        """Cached grasps of ``spec`` in its object frame, computing them on first use."""
        path = self.path(spec)
        if path.exists():
            with np.load(path) as stored:
                return GraspSet.from_arrays(stored)
        started = time.perf_counter()
        stored = annotate_mesh(scaled_mesh(spec), self.gripper, self.config).to_arrays()
        atomic_save_npz(path, **stored, seconds=np.float64(time.perf_counter() - started))
        if len(stored["grasp_scores"]) == 0:
            log.warning("object %s has no valid grasp; scenes will not use it", spec.name)
        # Return what was stored (float32), so results never depend on whether the cache was warm.
        return GraspSet.from_arrays(stored)


def annotate_object(cache: AnnotationCache, name: str) -> tuple[str, int, float]:
    """Fill the cache for one object: (name, grasp count, seconds, NaN if it was cached already)."""
    spec = get_object(name)
    already = cache.path(spec).exists()
    started = time.perf_counter()
    grasps = cache.get(spec)
    return name, len(grasps), (float("nan") if already else time.perf_counter() - started)
