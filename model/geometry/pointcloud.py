"""Observation -> network input, identical for training data and inference.

RGB-D is back-projected in the camera frame, invalid and out-of-range depth is removed, an
optional workspace box crops it, and the cloud is sampled to N_p points. Features are RGB in [0, 1]
plus coordinates normalized to the cloud's bounding box (C = 6), as the SSCL paper builds them;
optionally (``NetworkConfig.normals``) also surface normals estimated from the sampled cloud and
turned toward the camera (C = 9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from model.geometry.camera import Intrinsics, backproject_pixels
from model.geometry.frames import transform_points

DEFAULT_NUM_POINTS = 20000
NORMAL_RADIUS = 0.015  # metres; at most NORMAL_NEIGHBOURS points of the ball fit each plane
NORMAL_NEIGHBOURS = 24
NORMAL_FEATURES = slice(6, 9)  # where ``point_features`` puts the normals: after RGB and xyz


PARALLEL_QUERY_ROWS = 4096  # a k-d tree query of fewer rows runs on one thread: starting the others costs more


def tree_workers(rows: int) -> int:
    """cKDTree.query's ``workers`` for a query of ``rows`` points: every core for a large one, one
    for a small one (256 rows against 64 points: 0.36 ms on one thread, 4 ms on two)."""
    return -1 if rows >= PARALLEL_QUERY_ROWS else 1


@dataclass
class Cloud:
    points: np.ndarray  # (N, 3) float32, camera frame, metres
    colors: np.ndarray  # (N, 3) uint8
    pixels: np.ndarray  # (N,) int64 flat pixel index (row * width + col), -1 for non-image input


def cloud_from_rgbd(depth: np.ndarray, color: np.ndarray, intrinsics: Intrinsics, min_depth: float = 0.1, max_depth: float = 2.0) -> Cloud:
    """Back-project valid depth (metres) with its colour; depth outside [min, max] is dropped."""
    if color.shape[:2] != depth.shape:
        raise ValueError(f"color is {color.shape[1]}x{color.shape[0]} but depth is {depth.shape[1]}x{depth.shape[0]}")
    flat_depth = depth.reshape(-1)
    pixels = valid_depth_pixels(flat_depth, min_depth, max_depth)
    points = backproject_pixels(flat_depth[pixels], pixels, intrinsics, np.float32)  # the valid pixels only: a frame is mostly far or empty
    return Cloud(points, np.take(color.reshape(-1, 3), pixels, axis=0), pixels)  # take: 3x faster than indexing rows of 3 bytes


def valid_depth_pixels(flat_depth: np.ndarray, min_depth: float = 0.1, max_depth: float = 2.0) -> np.ndarray:
    """Flat indices of the pixels whose depth (metres) is finite and within [min, max]."""
    return np.flatnonzero(np.isfinite(flat_depth) & (flat_depth >= min_depth) & (flat_depth <= max_depth))


def box_mask(points: np.ndarray, lower: np.ndarray, upper: np.ndarray, transform: np.ndarray | None = None) -> np.ndarray:
    """Points inside the axis-aligned box [lower, upper], the box given in the frame ``transform`` maps into."""
    framed = points if transform is None else transform_points(transform, points)
    return np.all((framed >= np.asarray(lower)) & (framed <= np.asarray(upper)), axis=1)


def sample_indices(count: int, num_points: int, rng: np.random.Generator) -> np.ndarray:
    """``num_points`` indices into ``count`` points: without replacement when possible, else with."""
    if count == 0:
        raise ValueError("cannot sample from an empty cloud")
    if count >= num_points:
        return np.sort(rng.choice(count, num_points, replace=False))
    return np.concatenate([np.arange(count), rng.choice(count, num_points - count, replace=True)])


def voxel_average(points: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mean of the points in each occupied cube of ``size`` metres (Open3D's voxel
    downsampling: it averages the sensor's noise out of a surface), with each point's voxel
    (``inverse``) and one member point of each voxel (``member``)."""
    points = np.asarray(points, np.float64).reshape(-1, 3)
    if len(points) == 0:
        return points, np.zeros(0, np.int64), np.zeros(0, np.int64)
    cells = np.floor(points / size).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]  # one integer per cube: a 1-D unique is several times faster
    _, member, inverse, counts = np.unique(keys, return_index=True, return_inverse=True, return_counts=True)
    centres = np.stack([np.bincount(inverse, points[:, axis]) for axis in range(3)], axis=1) / counts[:, None]
    return centres, inverse, member


def normalized_coordinates(points: np.ndarray) -> np.ndarray:
    """Coordinates centred on the bounding-box centre and scaled by its largest half-extent: [-1, 1]."""
    lower, upper = points.min(axis=0), points.max(axis=0)
    half = max(float(np.max(upper - lower)) / 2, 1e-6)
    return ((points - (lower + upper) / 2) / half).astype(np.float32)


def estimate_normals(points: np.ndarray) -> np.ndarray:
    """(N, 3) unit surface normals by local plane fits, each turned toward the camera at the
    origin; points with fewer than 3 neighbours get the direction to the camera. A plane is fit to
    each point's ``NORMAL_NEIGHBOURS`` nearest within ``NORMAL_RADIUS`` (Open3D's hybrid search):
    the normal is its covariance's least eigenvector."""
    points = np.asarray(points, np.float64)
    distances, neighbours = cKDTree(points).query(
        points, k=NORMAL_NEIGHBOURS, distance_upper_bound=NORMAL_RADIUS, workers=tree_workers(len(points))
    )
    found = np.isfinite(distances)  # a missing neighbour has index N and infinite distance
    padded = np.vstack([points, np.zeros((1, 3))]).T.copy()  # one row per axis: gathers 4x faster than (N+1, 3)
    return _plane_normals(points, (padded[0][neighbours], padded[1][neighbours], padded[2][neighbours]), found)


GRID_HALF_WINDOW = 2  # image-grid normals sample a 5 x 5 window (as many points as the k-d tree's), strided to span NORMAL_RADIUS


def grid_normals(depth_points: np.ndarray, depth_pixels: np.ndarray, intrinsics: Intrinsics, query: np.ndarray) -> np.ndarray:
    """Normals of the points ``depth_points[query]`` of an organized cloud (one point per pixel of a
    depth image, ``depth_pixels`` their flat indices): the neighbours are pixels of the image, not a
    k-d tree query. Each normal is the cross product of the differences between the pixels a stride
    left and right, and above and below (the stride spans ``NORMAL_RADIUS`` at the point's depth);
    where one of those four is missing or across a depth edge, a plane is fit to a strided 5 x 5
    window instead (the k-d tree path's fit)."""
    width, height = intrinsics.width, intrinsics.height
    depth_points = np.asarray(depth_points, np.float32)
    # One row per axis (the last column: outside the image or no depth): scattering and gathering
    # single floats is several times faster than rows of three.
    grid = np.zeros((3, height * width + 1), np.float32)
    for axis in range(3):
        grid[axis, depth_pixels] = depth_points[:, axis]
    valid = np.zeros(height * width + 1, bool)
    valid[depth_pixels] = True
    centres = depth_points[query]
    rows, cols = np.divmod(depth_pixels[query], width)
    stride = np.clip(np.round(NORMAL_RADIUS * intrinsics.fx / np.maximum(centres[:, 2], 1e-3) / GRID_HALF_WINDOW), 1, 16).astype(np.int64)
    reach = np.array([0, 0, -1, 1]) * GRID_HALF_WINDOW, np.array([-1, 1, 0, 0]) * GRID_HALF_WINDOW
    cross, usable = _grid_neighbours(grid, valid, width, height, rows, cols, stride, centres, *reach)
    normals = np.cross((cross[:, :, 1] - cross[:, :, 0]).T, (cross[:, :, 3] - cross[:, :, 2]).T)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    simple = usable.all(axis=1) & (length[:, 0] > 1e-12)
    normals = normals / np.maximum(length, 1e-12)
    towards_camera = -centres / np.maximum(np.linalg.norm(centres, axis=1, keepdims=True), 1e-9)
    normals[np.sum(normals * towards_camera, axis=1) < 0] *= -1
    hard = np.flatnonzero(~simple)
    if len(hard):
        steps = np.arange(-GRID_HALF_WINDOW, GRID_HALF_WINDOW + 1)
        window = np.repeat(steps, len(steps)), np.tile(steps, len(steps))
        gathered, found = _grid_neighbours(grid, valid, width, height, rows[hard], cols[hard], stride[hard], centres[hard], *window)
        normals[hard] = _plane_normals(centres[hard].astype(np.float64), tuple(gathered), found)
    return normals.astype(np.float32)


def depth_image_normals(depth: np.ndarray, intrinsics: Intrinsics, pixels: np.ndarray) -> np.ndarray | None:
    """``grid_normals`` of the points at flat ``pixels`` of a depth image (metres), as the planner
    computes them for RGB-D input; None where one of those pixels has no depth in range."""
    flat_depth = depth.reshape(-1)
    valid = valid_depth_pixels(flat_depth)
    query = np.minimum(np.searchsorted(valid, pixels), len(valid) - 1)
    if len(valid) == 0 or np.any(valid[query] != pixels):
        return None
    return grid_normals(backproject_pixels(flat_depth[valid], valid, intrinsics, np.float32), valid, intrinsics, query)


def _grid_neighbours(grid, valid, width, height, rows, cols, stride, centres, offset_rows, offset_cols):
    """Each point's pixels at the given offsets (times its stride): their coordinates (3, Q, K), one
    row per axis of ``grid``, and whether each has depth within 2 x NORMAL_RADIUS of the point (not
    across a depth edge)."""
    r = rows[:, None] + offset_rows[None] * stride[:, None]
    c = cols[:, None] + offset_cols[None] * stride[:, None]
    flat = np.where((r >= 0) & (r < height) & (c >= 0) & (c < width), r * width + c, height * width)
    gathered = np.stack([grid[axis][flat] for axis in range(3)])
    squared = [(gathered[axis] - centres[:, axis, None]) ** 2 for axis in range(3)]
    close = squared[0] + squared[1] + squared[2] <= (2 * NORMAL_RADIUS) ** 2
    return gathered, valid[flat] & close


def _plane_normals(points: np.ndarray, neighbours: tuple[np.ndarray, np.ndarray, np.ndarray], found: np.ndarray) -> np.ndarray:
    """Least-eigenvector normals of each point's ``found`` neighbours (their x, y and z, each
    (N, K)), turned toward the camera."""
    found_count = found.sum(axis=1)
    count = np.maximum(found_count, 1)
    # About the point itself (no cancellation), then each neighbourhood's six covariance entries.
    offsets = [(neighbours[axis] - points[:, axis, None]) * found for axis in range(3)]
    means = [offset.sum(axis=1) / count for offset in offsets]
    entries = [np.einsum("nk,nk->n", offsets[i], offsets[j]) / count - means[i] * means[j] for i, j in _UPPER_TRIANGLE]
    towards_camera = -points / np.maximum(np.linalg.norm(points, axis=1, keepdims=True), 1e-9)
    normals = np.where((found_count >= 3)[:, None], least_eigenvectors(*entries), towards_camera)
    flip = np.sum(normals * towards_camera, axis=1) < 0
    normals[flip] *= -1
    return normals.astype(np.float32)


_UPPER_TRIANGLE = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def least_eigenvectors(a00, a01, a02, a11, a12, a22) -> np.ndarray:
    """(N, 3) unit eigenvectors of the least eigenvalue of the symmetric 3 x 3 matrices given by
    their six entries (each (N,)), in closed form: the eigenvalue by the trigonometric solution of
    the characteristic cubic, the vector as the longest cross product of two rows of A - lambda I.
    Several times ``np.linalg.eigh``'s speed on 20,000 matrices; where the least eigenvalue is not
    single (a neighbourhood on a line or a point) the vector is as arbitrary as eigh's."""
    mean = (a00 + a11 + a22) / 3
    d0, d1, d2 = a00 - mean, a11 - mean, a22 - mean
    spread = np.sqrt((d0**2 + d1**2 + d2**2 + 2 * (a01**2 + a02**2 + a12**2)) / 6)
    determinant = d0 * (d1 * d2 - a12**2) - a01 * (a01 * d2 - a12 * a02) + a02 * (a01 * a12 - d1 * a02)
    cosine = np.divide(determinant, 2 * spread**3, out=np.zeros_like(spread), where=spread > 0)  # A = mean I: any angle
    least = mean + 2 * spread * np.cos(np.arccos(np.clip(cosine, -1.0, 1.0)) / 3 + 2 * np.pi / 3)
    b00, b11, b22 = a00 - least, a11 - least, a22 - least  # A - lambda I; its rows' cross products:
    crosses = np.stack(
        [
            np.stack([a01 * a12 - a02 * b11, a02 * a01 - b00 * a12, b00 * b11 - a01**2], axis=-1),
            np.stack([a01 * b22 - a02 * a12, a02**2 - b00 * b22, b00 * a12 - a01 * a02], axis=-1),
            np.stack([b11 * b22 - a12**2, a12 * a02 - a01 * b22, a01 * a12 - b11 * a02], axis=-1),
        ]
    )
    lengths = np.sqrt(np.sum(crosses**2, axis=-1))
    best = np.argmax(lengths, axis=0)
    rows = np.arange(len(best))
    picked, length = crosses[best, rows], lengths[best, rows]
    # No cross product: A - lambda I has rank <= 1 (a double least eigenvalue, or A = lambda I);
    # any vector of its null space serves, as eigh gives one.
    degenerate = np.flatnonzero(length <= 1e-12 * spread**2)
    if len(degenerate):
        matrices = np.stack([[b00, a01, a02], [a01, b11, a12], [a02, a12, b22]])[:, :, degenerate].transpose(2, 0, 1)
        picked[degenerate], length[degenerate] = np.linalg.eigh(matrices)[1][:, :, 0], 1.0
    return picked / length[:, None]


def point_features(points: np.ndarray, colors: np.ndarray, normals: bool | np.ndarray = False) -> np.ndarray:
    """(N, 6) per-point features: RGB in [0, 1] then normalized coordinates; (N, 9) with normals,
    estimated here from ``points`` (True) or given as an (N, 3) array (e.g. ``grid_normals``)."""
    parts = [colors.astype(np.float32) / 255.0, normalized_coordinates(points)]
    if isinstance(normals, np.ndarray):
        parts.append(normals.astype(np.float32))
    elif normals:
        parts.append(estimate_normals(points))
    return np.concatenate(parts, axis=1)
