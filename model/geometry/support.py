"""The dominant support plane of an observation (table top, bin floor, shelf board), camera frame.

Objects stand on a support, and supports are large flat surfaces: the plane and each point's
signed height above it tell the network and the planner's guard what is not an object, in any
world. Two estimates:

* with the camera's pose (T_base_cam), "up" is known: the support is the densest height band
  along it, or a band well above it that holds half as many points (a table, not the floor
  beyond it);
* without it, RANSAC: many three-point planes at once on a subsample, the one with the most
  inliers, refit to its inliers by least squares (SVD); its normal is then "up" as above. With
  no pose a wall that fills most of the view can win: send ``camera_pose`` where it is known.

Either way the normal points to the camera's side (the camera has positive height). When no plane
holds ``MIN_INLIER_SHARE`` of the points there is no dominant support: ``source`` is "none" and
every height is 0. The dominant plane need not be what the objects stand on (a shelf board that
fills more of the view than the table under it): once the network has found the objects, the
planner moves the plane down to the band beneath them (``support_beneath``) for the guard, the
refinement and the response; the network's height input is the dominant plane's. RANSAC is
written here, vectorized over hypotheses, rather than taken from scikit-learn or Open3D: serving
ships neither.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SUPPORT_BAND = 0.01  # metres: points this close to the plane belong to the support
MIN_INLIER_SHARE = 0.15
FLOOR_GAP = 0.5  # metres: a large band this far above the densest one is a table over the floor
RANSAC_HYPOTHESES = 256
RANSAC_SAMPLE = 4000
BENEATH_MIN_OBJECTS = 20  # found object points below which ``support_beneath`` keeps the plane as it is
BENEATH_MIN_SHARE = 0.05  # a band beneath the objects holding this share of the points is their support
HEIGHT_CLIP = (-0.5, 1.0)  # metres, the network's height feature is clipped to this


@dataclass(frozen=True)
class SupportPlane:
    """The plane normal . x = offset in the camera frame, ``normal`` unit and toward the camera."""

    normal: np.ndarray  # (3,)
    offset: float
    source: str  # "camera_pose", "ransac" or "none"
    inlier_share: float  # share of the points within SUPPORT_BAND of it

    @classmethod
    def none(cls) -> SupportPlane:
        return cls(np.array([0.0, 0.0, -1.0]), 0.0, "none", 0.0)

    @property
    def found(self) -> bool:
        return self.source != "none"

    def heights(self, points: np.ndarray) -> np.ndarray:
        """(N,) signed distance above the plane, metres; zeros when there is no plane."""
        if not self.found:
            return np.zeros(len(points), np.float32)
        return (np.asarray(points, np.float64) @ self.normal - self.offset).astype(np.float32)

    def on_support(self, points: np.ndarray, band: float = SUPPORT_BAND) -> np.ndarray:
        """True for points within ``band`` of the plane, or below it (under the support's top)."""
        if not self.found:
            return np.zeros(len(points), bool)
        return self.heights(points) < band


NO_SUPPORT = SupportPlane.none()


def _oriented(normal: np.ndarray, offset: float) -> tuple[np.ndarray, float]:
    """The same plane with the camera (the origin) on its positive side."""
    return (-normal, -offset) if offset > 0 else (normal, offset)


def ransac_sample(points: np.ndarray, rng: np.random.Generator, count: int = RANSAC_SAMPLE) -> np.ndarray:
    """At most ``count`` of ``points``, drawn without replacement: what RANSAC scores its planes on."""
    return points if len(points) <= count else points[rng.choice(len(points), count, replace=False)]


def height_bands(heights: np.ndarray, band: float) -> tuple[np.ndarray, np.ndarray]:
    """Bin edges ``band`` apart over ``heights``, and the point count of each two-bin band starting
    at an edge (a band may straddle two bins)."""
    edges = np.arange(heights.min(), heights.max() + 2 * band, band)
    counts, _ = np.histogram(heights, edges)
    return edges, (counts[:-1] + counts[1:] if len(counts) > 1 else counts)


def band_level(heights: np.ndarray, edges: np.ndarray, index: int) -> float:
    """The median height of the points in the two-bin band starting at ``edges[index]``."""
    return float(np.median(heights[(heights >= edges[index]) & (heights < edges[index + 2])]))


def plane_from_up(points: np.ndarray, up: np.ndarray, band: float = SUPPORT_BAND) -> tuple[np.ndarray, float, float]:
    """Normal, offset and inlier share of the support along camera-frame ``up``: the densest height
    band below the camera, unless a band at least ``FLOOR_GAP`` higher holds half as many points:
    then the densest was the floor beyond a table, and the table (the lowest such band) is taken."""
    up = np.asarray(up, np.float64) / np.linalg.norm(up)
    heights = np.asarray(points, np.float64) @ up
    edges, paired = height_bands(heights, band)
    levels = edges[: len(paired)] + band
    below_camera = levels < 0
    if not below_camera.any():
        return up, float(np.median(heights)), 0.0
    densest = int(np.argmax(np.where(below_camera, paired, -1)))
    above_floor = np.flatnonzero(below_camera & (levels >= levels[densest] + FLOOR_GAP) & (paired >= 0.5 * paired[densest]))
    best = int(above_floor.min()) if len(above_floor) else densest
    level = band_level(heights, edges, best)
    share = float(np.mean(np.abs(heights - level) < band))
    return up, level, share


def plane_by_ransac(points: np.ndarray, rng: np.random.Generator, band: float = SUPPORT_BAND) -> tuple[np.ndarray, float, float]:
    """Normal, offset and inlier share of the plane with the most inliers (RANSAC, then an SVD refit)."""
    sample = np.asarray(points, np.float64)
    triples = sample[rng.integers(0, len(sample), (RANSAC_HYPOTHESES, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    length = np.linalg.norm(normals, axis=1)
    usable = length > 1e-9
    if not usable.any():
        return np.array([0.0, 0.0, -1.0]), 0.0, 0.0
    normals = normals[usable] / length[usable, None]
    offsets = np.einsum("hd,hd->h", normals, triples[usable, 0])
    inliers = np.abs(sample @ normals.T - offsets) < band  # (points, hypotheses)
    best = int(np.argmax(inliers.sum(axis=0)))
    members = sample[inliers[:, best]]
    centre = members.mean(axis=0)
    normal = np.linalg.svd(members - centre, full_matrices=False)[2][-1]
    offset = float(normal @ centre)
    share = float(np.mean(np.abs(sample @ normal - offset) < band))
    return normal, offset, share


def estimate_support_plane(
    points: np.ndarray, up: np.ndarray | None = None, rng: np.random.Generator | None = None, min_share: float = MIN_INLIER_SHARE
) -> SupportPlane:
    """The dominant support of camera-frame ``points``: along ``up`` (camera frame, from the camera
    pose) when given, else by RANSAC; ``SupportPlane.none()`` when no plane holds ``min_share``."""
    rng = rng or np.random.default_rng(0)
    points = np.asarray(points, np.float64)
    if len(points) < 3:
        return NO_SUPPORT
    sample = ransac_sample(points, rng)
    if up is not None:
        normal, offset, share = plane_from_up(sample, up)
        source = "camera_pose"
        if offset > 0:  # the densest band lies above the camera: a ceiling, or "up" is wrong
            return NO_SUPPORT
    else:
        normal, offset, share = plane_by_ransac(sample, rng)
        normal, offset = _oriented(normal, offset)
        if share >= min_share:  # the largest plane gives the direction; the support is the highest large band along it
            normal, offset, share = plane_from_up(sample, normal)
        source = "ransac"
    if share < min_share:
        return NO_SUPPORT
    return SupportPlane(normal, offset, source, share)


def support_beneath(plane: SupportPlane, points: np.ndarray, objects: np.ndarray, band: float = SUPPORT_BAND) -> SupportPlane:
    """``plane``, unless the ``objects`` points (a mask: what the network found) lie under it at
    the median: then it is a board above what they stand on (a shelf over a table), and the support
    is the highest band along the same normal beneath the objects' lowest points that holds
    ``BENEATH_MIN_SHARE`` of ``points``; ``NO_SUPPORT`` when there is none."""
    if not plane.found or int(np.sum(objects)) < BENEATH_MIN_OBJECTS:
        return plane
    heights = plane.heights(points).astype(np.float64)
    if np.median(heights[objects]) >= -band:
        return plane
    lowest = float(np.percentile(heights[objects], 5))
    beneath = heights[~objects & (heights < lowest + band)]
    if len(beneath) == 0:
        return NO_SUPPORT
    edges, paired = height_bands(beneath, band)
    large = np.flatnonzero(paired >= BENEATH_MIN_SHARE * len(points))
    if len(large) == 0:
        return NO_SUPPORT
    highest = int(large.max())
    level = band_level(beneath, edges, highest)
    share = float(np.mean(np.abs(heights - level) < band))
    return SupportPlane(plane.normal, plane.offset + level, plane.source, share)


def camera_up(camera_pose: np.ndarray) -> np.ndarray:
    """The base frame's +z (gravity up for a robot on the floor) in the camera frame, from T_base_cam."""
    return np.asarray(camera_pose, np.float64)[:3, :3].T @ np.array([0.0, 0.0, 1.0])


def height_feature(heights: np.ndarray) -> np.ndarray:
    """The network's (N, 1) height input: metres above the support, clipped to HEIGHT_CLIP."""
    return np.clip(heights, *HEIGHT_CLIP).astype(np.float32)[:, None]
