"""The fast own scorer: graspnetAPI's evaluation steps, vectorized, with this project's geometry code.

The same steps as ``graspnetAPI.utils.eval_utils.eval_grasp``: pose-NMS (3 cm, 30 deg), each grasp
assigned to the object with the nearest model point, the best 10 per object kept and then those
scoring at least the 50th best overall, a collision and emptiness test of the gripper against the
model points and the table (cropped to the object's box + 5 cm, as there), and force closure at
mu in {0.2, ..., 1.2}. Force closure uses ray-cast jaw contacts on the mesh (``model.quality``)
instead of dex-net's SDF line search: both close the jaws along the same line from the open
fingers, and both test the contact line against each friction cone. ``tests/test_evaluation.py``
checks that the labels agree with graspnetAPI's on at least 95% of the grasps.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree

from model.collision import points_in_gripper
from model.evaluation.ap import FRICTIONS, TOP_K
from model.evaluation.scene_model import SceneModel, sdf_resolution
from model.frames import normalize, invert_transform, transform_directions, transform_points
from model.grasp import GraspSet
from model.gripper import GripperGeometry, load_gripper
from model.nms import pose_nms
from model.pointcloud import box_mask
from model.quality import find_jaw_contacts, minimum_friction, raycasting_scene

PER_OBJECT = 10
CROP_MARGIN = 0.05
EMPTY_THRESHOLD = 10  # fewer model points than this between the fingers: an empty grasp
NORMAL_STEP_CELLS = 1.5  # dex-net fits its normal plane to surface cells within 1.5 cells


def select_for_evaluation(grasps: GraspSet, scene: SceneModel, per_object: int = PER_OBJECT, top_k: int = TOP_K) -> GraspSet:
    """NMS, nearest-object assignment and the top-10-per-object / top-50 cut; object_ids = object index."""
    if len(grasps) == 0:
        return grasps
    grasps = grasps[:]
    grasps.widths = np.clip(grasps.widths, 0.0, 0.1)
    grasps.object_ids = np.zeros(len(grasps), dtype=np.int64)  # NMS over the whole view
    grasps = grasps[pose_nms(grasps, 0.03, np.radians(30.0), max_candidates=len(grasps))]
    points = scene.camera_model_points()
    owner = np.concatenate([np.full(len(p), i) for i, p in enumerate(points)])
    grasps.object_ids = owner[cKDTree(np.concatenate(points)).query(grasps.translations)[1]]
    order = np.lexsort((-grasps.scores, grasps.object_ids))  # by object, best first
    ids = grasps.object_ids[order]
    rank = np.arange(len(order)) - np.searchsorted(ids, ids, side="left")
    kept = grasps[order[rank < per_object]]
    threshold = np.sort(kept.scores)[::-1][min(top_k, len(kept)) - 1]
    kept = kept[kept.scores >= threshold]
    return kept[np.argsort(-kept.scores, kind="stable")]


def distance_gradient(raycaster, points: np.ndarray, step: float) -> np.ndarray:
    """Unit gradients of the signed distance at ``points`` by central differences.

    dex-net takes contact normals from its SDF grid's gradient, which smooths over a cell; the
    faceted mesh's triangle normal can differ by several degrees, enough to move a grasp across a
    friction level. The same step as the exported grid reproduces that smoothing.
    """
    offsets = np.concatenate([np.eye(3), -np.eye(3)]) * step
    probes = (points[:, None, :] + offsets[None]).reshape(-1, 3).astype(np.float32)
    distance = raycaster.compute_signed_distance(o3d.core.Tensor(probes)).numpy().reshape(len(points), 6)
    return normalize(distance[:, :3] - distance[:, 3:])


def label_grasps(grasps: GraspSet, scene: SceneModel, gripper: GripperGeometry | None = None) -> np.ndarray:
    """Per grasp (object_ids = object index): smallest force-closing friction, or -1."""
    gripper = gripper or load_gripper()
    labels = np.full(len(grasps), -1.0)
    model_points = scene.camera_model_points()
    all_points = np.concatenate(model_points + [scene.table_points])
    for index in np.unique(grasps.object_ids):  # a loop over the few objects, each step vectorized
        members = np.flatnonzero(grasps.object_ids == index)
        group = grasps[members]
        own = model_points[index]
        nearby = all_points[box_mask(all_points, own.min(axis=0) - CROP_MARGIN, own.max(axis=0) + CROP_MARGIN)]
        collides, inner = points_in_gripper(group, gripper, nearby)
        free = ~collides & (inner >= EMPTY_THRESHOLD)
        if not free.any():
            continue
        group = group[free]
        object_from_camera = invert_transform(scene.poses[index])
        centres = transform_points(object_from_camera, group.fingertip_centres)
        closings = transform_directions(object_from_camera, group.closings)
        # dex-net starts each jaw at the grasp's own half-width from the fingertip centre.
        raycaster = raycasting_scene(scene.meshes[index])
        contacts = find_jaw_contacts(raycaster, centres, closings, reach=group.widths / 2)
        step = NORMAL_STEP_CELLS * sdf_resolution(scene.meshes[index])
        normals = [distance_gradient(raycaster, points, step) for points in (contacts.positive_point, contacts.negative_point)]
        mu = minimum_friction(closings, *normals, FRICTIONS)
        # Each dex-net jaw searches only from its open position to the centre, within a surface tolerance.
        tolerance = step * np.sqrt(2) / 2
        reached = (np.sum((contacts.positive_point - centres) * closings, axis=1) >= -tolerance) & (
            np.sum((centres - contacts.negative_point) * closings, axis=1) >= -tolerance
        )
        mu = np.where(contacts.valid & reached, mu, np.inf)
        labels[members[free]] = np.where(np.isfinite(mu), mu, -1.0)
    return labels
