"""The fast own scorer: graspnetAPI's evaluation steps, vectorized, with this project's geometry code.

The same steps as ``graspnetAPI.utils.eval_utils.eval_grasp``: pose-NMS (3 cm, 30 deg), each grasp
assigned to the object with the nearest model point, the best 10 per object kept and then those
scoring at least the 50th best overall, a collision and emptiness test of the gripper against the
model points and the table (cropped to the object's box + 5 cm, as there), and force closure at
mu in {0.2, ..., 1.2}. Force closure follows dex-net on the same SDF grid that is exported for
it: its line search for each jaw's contact with the quadratic zero-crossing fit
(``sdf_jaw_contact``), its plane-fit normals (``surface_normals``) and its friction-cone test, all
vectorized over the grasps. Ray-cast contacts on the mesh with these normals agreed on 93.6% of
the labels; the line search moves contacts near edges and thin parts, where the grid and the mesh
differ, and brings that up. ``tests/evaluation/test_evaluation.py``
checks the agreement with graspnetAPI on the committed sample; the report gives it on every
graspnetAPI-scored view.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.ndimage import map_coordinates
from scipy.spatial import cKDTree

from model.data.quality import minimum_friction
from model.evaluation.ap.precision import FRICTIONS, TOP_K
from model.evaluation.ap.scene_model import SceneModel, object_sdf
from model.geometry.boxes import points_in_gripper
from model.geometry.frames import invert_transform, transform_directions, transform_points
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry, load_gripper
from model.geometry.pointcloud import box_mask
from model.pipeline.nms import pose_nms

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
    """The object's signed-distance grid as dex-net reads it from ``export_dexnet_model``'s text file
    (float64 of values written with 6 decimals): its zero-crossing fits are that sensitive."""
    values, origin, resolution = object_sdf(name)
    return np.round(values.astype(np.float64), 6), origin, resolution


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
        grid = cached_sdf(scene.names[index])
        # dex-net's jaws: one starts at c - w/2 v_C and closes along +v_C, the other from c + w/2 v_C along -v_C.
        (negative_point, negative_found), (positive_point, positive_found) = (
            sdf_jaw_contact(grid, centres - sign * group.widths[:, None] / 2 * closings, sign * closings, group.widths)
            for sign in (1.0, -1.0)
        )
        (positive, positive_ok), (negative, negative_ok) = (surface_normals(grid, p) for p in (positive_point, negative_point))
        # dex-net's friction test uses |n . axis| (normal orientation ignored): orient both along the jaw forces.
        positive *= np.sign(np.sum(positive * closings, axis=1, keepdims=True) + 1e-12)
        negative *= -np.sign(np.sum(negative * closings, axis=1, keepdims=True) - 1e-12)
        mu = minimum_friction(closings, positive, negative, FRICTIONS)
        distinct = np.any(positive_point != negative_point, axis=1)
        mu = np.where(positive_found & negative_found & positive_ok & negative_ok & distinct, mu, np.inf)
        labels[members[free]] = np.where(np.isfinite(mu), mu, -1.0)
    return labels


def sdf_jaw_contact(
    grid: tuple[np.ndarray, np.ndarray, float], starts: np.ndarray, directions: np.ndarray, widths: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """dex-net's ``find_contact`` for many jaws at once: object-frame contact points and whether found.

    Each jaw samples its line from ``starts`` along ``directions`` for half its grasp's width, at
    max(int(width / resolution), 3) points. The contact is the first sample on the surface
    (|sdf| < resolution * sqrt(2) / 2) whose quadratic zero crossing exists and whose next sample
    is not closer to the surface; it is moved to that zero crossing. As in dex-net, the search
    stops at that sample: if the crossing is off the surface the jaw finds no contact.
    """
    _, origin, resolution = grid
    threshold = resolution * np.sqrt(2) / 2
    counts = np.maximum((widths / resolution).astype(np.int64), 3)
    longest = int(counts.max())
    step = np.arange(longest)[None, :]
    fractions = step / np.maximum(counts[:, None] - 1, 1)
    line = starts[:, None, :] + (fractions * widths[:, None] / 2)[..., None] * directions[:, None, :]
    # dex-net's PointCloud holds the line in float32; on flat stretches of the SDF that rounding is
    # what lifts the parabola's leading coefficient over 1e-10, so it is kept.
    coords = (line.astype(np.float32).astype(np.float64) - origin) / resolution
    inside_line = step < counts[:, None]
    values = sdf_values(grid, coords)
    # The three samples of each quadratic fit: (k-1, k, k+1), shifted inwards at the two ends.
    first = np.clip(step - 1, 0, counts[:, None] - 3)
    rows = np.arange(len(starts))[:, None]
    x1, x2, x3 = (coords[rows, np.minimum(first + i, longest - 1)] for i in range(3))
    y1, y2, y3 = (values[rows, np.minimum(first + i, longest - 1)] for i in range(3))
    zero_crossing, has_crossing = quadratic_zero_crossing(x1, y1, x2, y2, x3, y3)
    after = values[rows, np.minimum(step + 1, longest - 1)]
    last = step == counts[:, None] - 1
    candidate = inside_line & (np.abs(values) < threshold) & has_crossing & (last | (np.abs(after) >= np.abs(values)))
    found = candidate.any(axis=1)
    chosen = zero_crossing[np.arange(len(starts)), np.argmax(candidate, axis=1)]
    on_surface = np.abs(sdf_values(grid, chosen)) < threshold
    return origin + resolution * chosen, found & on_surface


def quadratic_zero_crossing(x1, y1, x2, y2, x3, y3, eps: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """dex-net's ``Sdf3D.find_zero_crossing_quadratic`` over arrays of collinear sample triples.

    The parabola through (0, y1), (t2, y2), (t3, y3) along the line; its last real root in [0, 10]
    in NumPy's ``roots`` order, else its vertex; none when it is (nearly) a line, with a leading
    coefficient below 1e-10, or when the crossing lies more than ``eps`` grid cells from x1.
    """
    t2 = np.linalg.norm(x2 - x1, axis=-1)
    t3 = np.linalg.norm(x3 - x1, axis=-1)
    ones, zeros = np.ones_like(t2), np.zeros_like(t2)
    design = np.stack([np.stack([zeros, zeros, ones], -1), np.stack([t2**2, t2, ones], -1), np.stack([t3**2, t3, ones], -1)], -2)
    a, b, c = np.moveaxis(np.linalg.solve(design, np.stack([y1, y2, y3], -1)[..., None])[..., 0], -1, 0)
    curved = np.abs(a) >= 1e-10
    safe_a = np.where(curved, a, 1.0)
    # numpy.roots takes the eigenvalues of the companion matrix; the same batched call keeps its order.
    companion = np.stack([np.stack([-b / safe_a, -c / safe_a], -1), np.stack([ones, zeros], -1)], -2)
    roots = np.linalg.eigvals(companion)
    usable = (roots.imag == 0) & (roots.real >= 0) & (roots.real <= 10)
    last_usable = np.where(usable[..., 1], roots.real[..., 1], roots.real[..., 0])
    t_zero = np.where(usable.any(-1), last_usable, -b / (2 * safe_a))
    valid = curved & (np.abs(t_zero) <= eps)
    direction = (x2 - x1) / np.maximum(t2, 1e-12)[..., None]
    return x1 + t_zero[..., None] * direction, valid
