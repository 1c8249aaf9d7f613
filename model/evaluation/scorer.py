"""The fast own scorer: graspnetAPI's evaluation steps, vectorized, with this project's geometry code.

The same steps as ``graspnetAPI.utils.eval_utils.eval_grasp``: pose-NMS (3 cm, 30 deg), each grasp
assigned to the object with the nearest model point, the best 10 per object kept and then those
scoring at least the 50th best overall, a collision and emptiness test of the gripper against the
model points and the table (cropped to the object's box + 5 cm, as there), and force closure at
mu in {0.2, ..., 1.2}. Force closure uses ray-cast jaw contacts on the mesh (``model.quality``)
instead of dex-net's SDF line search: both close the jaws along the same line from the open
fingers, and both test the contact line against each friction cone. The contact normals are
dex-net's (a plane fitted to the SDF around the contact, ``surface_normals``): with the mesh's
own triangle normals a tenth of the grasps moved by one friction level. ``tests/test_evaluation.py``
checks the agreement with graspnetAPI on the committed sample; the report gives it on every
graspnetAPI-scored view.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from scipy.ndimage import map_coordinates
from scipy.spatial import cKDTree

from model.collision import points_in_gripper
from model.evaluation.ap import FRICTIONS, TOP_K
from model.evaluation.scene_model import SceneModel, object_sdf
from model.frames import invert_transform, transform_directions, transform_points
from model.grasp import GraspSet
from model.gripper import GripperGeometry, load_gripper
from model.nms import pose_nms
from model.pointcloud import box_mask
from model.quality import find_jaw_contacts, minimum_friction, raycasting_scene

PER_OBJECT = 10
CROP_MARGIN = 0.05
EMPTY_THRESHOLD = 10  # fewer model points than this between the fingers: an empty grasp
NORMAL_RADIUS_CELLS = 1.5  # dex-net fits its normal plane to surface probes 1.5 cells around the contact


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


@lru_cache(maxsize=256)
def cached_sdf(name: str) -> tuple[np.ndarray, np.ndarray, float]:
    """The object's signed-distance grid: the same one ``export_dexnet_model`` writes for dex-net."""
    return object_sdf(name)


def sdf_values(grid: tuple[np.ndarray, np.ndarray, float], coords: np.ndarray) -> np.ndarray:
    """Trilinear SDF values at (..., 3) grid coordinates (dex-net interpolates the same way)."""
    values = grid[0]
    flat = coords.reshape(-1, 3).T
    return map_coordinates(values, flat, order=1, mode="nearest").reshape(coords.shape[:-1])


def surface_normals(grid: tuple[np.ndarray, np.ndarray, float], points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward normals at object-frame ``points`` as dex-net computes them, and where that works.

    dex-net's ``Sdf3D.surface_normal``: probe 26 directions at 1.5 cells around the point (and the
    point), keep the probes on the surface (|sdf| < resolution * sqrt(2) / 2), fit a plane (the
    smallest principal axis), and orient it up the distance field. A point off the surface has no
    normal, and then no contact. Here all points at once, the plane fit as a batched eigenproblem.
    """
    _, origin, resolution = grid
    threshold = resolution * np.sqrt(2) / 2
    coords = (points - origin) / resolution
    offsets = np.array(np.meshgrid(*[[-NORMAL_RADIUS_CELLS, 0.0, NORMAL_RADIUS_CELLS]] * 3, indexing="ij")).reshape(3, -1).T
    lengths = np.linalg.norm(offsets, axis=1, keepdims=True)
    offsets = np.where(lengths > 0, NORMAL_RADIUS_CELLS * offsets / np.maximum(lengths, 1e-12), 0.0)
    probes = coords[:, None, :] + offsets[None]
    on_surface = np.abs(sdf_values(grid, probes)) < threshold
    weight = on_surface.astype(np.float64)
    count = weight.sum(axis=1)
    mean = np.einsum("nk,nki->ni", weight, probes) / np.maximum(count, 1)[:, None]
    centred = (probes - mean[:, None]) * weight[..., None]
    _, vectors = np.linalg.eigh(np.einsum("nki,nkj->nij", centred, centred))
    normals = vectors[:, :, 0]
    uphill = sdf_values(grid, coords + 0.01 * normals) >= sdf_values(grid, coords)
    normals = np.where(uphill[:, None], normals, -normals)
    valid = (np.abs(sdf_values(grid, coords)) < threshold) & (count >= 3)
    return normals, valid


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
        contacts = find_jaw_contacts(raycasting_scene(scene.meshes[index]), centres, closings, reach=group.widths / 2)
        grid = cached_sdf(scene.names[index])
        (positive, positive_ok), (negative, negative_ok) = (surface_normals(grid, p) for p in (contacts.positive_point, contacts.negative_point))
        # dex-net's friction test uses |n . axis| (normal orientation ignored): orient both along the jaw forces.
        positive *= np.sign(np.sum(positive * closings, axis=1, keepdims=True) + 1e-12)
        negative *= -np.sign(np.sum(negative * closings, axis=1, keepdims=True) - 1e-12)
        mu = minimum_friction(closings, positive, negative, FRICTIONS)
        # Each dex-net jaw searches only from its open position to the centre, within the surface tolerance.
        tolerance = grid[2] * np.sqrt(2) / 2
        reached = (np.sum((contacts.positive_point - centres) * closings, axis=1) >= -tolerance) & (
            np.sum((centres - contacts.negative_point) * closings, axis=1) >= -tolerance
        )
        mu = np.where(contacts.valid & reached & positive_ok & negative_ok, mu, np.inf)
        labels[members[free]] = np.where(np.isfinite(mu), mu, -1.0)
    return labels
