"""What the planner takes: an observation (a camera-frame cloud, from RGB-D or points), the
workspace box, and the error that names a bad input's field (numpy only, no torch: the service's
decoding raises it too).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from model.geometry.camera import Intrinsics
from model.geometry.pointcloud import cloud_from_rgbd

MIN_POINTS = 100  # fewer observed points cannot fill the network's neighbourhoods: a 1-point "cloud" is no scene


NO_COLOR_GREY = 128  # the colour of every pixel of an RGB-D observation sent without colour


class InvalidObservation(ValueError):
    """The input cannot be used; the message names the field and the problem."""

    def __init__(self, field_name: str, problem: str):
        super().__init__(f"{field_name}: {problem}")
        self.field = field_name
        self.problem = problem


@dataclass(frozen=True)
class Workspace:
    """An axis-aligned box; ``frame_from_camera`` (4x4) maps camera points into the box's frame
    (e.g. T_base_cam for a box in the robot base frame). None: the box is in the camera frame."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    frame_from_camera: np.ndarray | None = None

    def __post_init__(self) -> None:
        if np.any(np.asarray(self.lower) >= np.asarray(self.upper)):
            raise InvalidObservation("workspace", f"lower {tuple(self.lower)} must be below upper {tuple(self.upper)} on every axis")


@dataclass
class Observation:
    """A camera-frame point cloud with colours, optionally with the image it came from."""

    points: np.ndarray  # (N, 3) metres, camera frame
    colors: np.ndarray  # (N, 3) uint8
    pixels: np.ndarray  # (N,) flat pixel index, -1 without an image
    intrinsics: Intrinsics | None = None

    @classmethod
    def from_rgbd(
        cls, depth: np.ndarray, color: np.ndarray, intrinsics: Intrinsics, min_depth: float = 0.1, max_depth: float = 2.0
    ) -> Observation:
        """Depth in metres (H, W) and colour (H, W, 3) uint8 at the intrinsics' size."""
        depth = np.asarray(depth)
        if depth.ndim != 2:
            raise InvalidObservation("depth", f"must be a 2-D image, got shape {depth.shape}")
        if depth.shape != (intrinsics.height, intrinsics.width):
            raise InvalidObservation(
                "depth", f"is {depth.shape[1]}x{depth.shape[0]} but the intrinsics say {intrinsics.width}x{intrinsics.height}"
            )
        if color.shape != depth.shape + (3,):
            raise InvalidObservation(
                "color", f"is {color.shape[1]}x{color.shape[0]} (shape {color.shape}) but depth is {depth.shape[1]}x{depth.shape[0]}"
            )
        if not np.issubdtype(depth.dtype, np.floating) or not np.all(np.isfinite(depth)):
            raise InvalidObservation(
                "depth",
                "must be finite floating-point metres (NaN or inf found)"
                if np.issubdtype(depth.dtype, np.floating)
                else f"must be floating-point metres, got dtype {depth.dtype}",
            )
        if not np.any(depth > 0):
            raise InvalidObservation("depth", "has no valid (non-zero) pixel")
        cloud = cloud_from_rgbd(depth, np.asarray(color, dtype=np.uint8), intrinsics, min_depth, max_depth)
        if len(cloud.points) < MIN_POINTS:
            raise InvalidObservation(
                "depth",
                f"{len(cloud.points)} pixels lie between min_depth {min_depth} m and max_depth {max_depth} m; at least {MIN_POINTS} are needed",
            )
        return cls(cloud.points, cloud.colors, cloud.pixels, intrinsics)

    @classmethod
    def from_points(cls, points: np.ndarray, colors: np.ndarray | None = None) -> Observation:
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise InvalidObservation("points", f"must be (N, 3), got shape {points.shape}")
        if len(points) < MIN_POINTS:
            raise InvalidObservation("points", f"has {len(points)} points; at least {MIN_POINTS} are needed")
        if not np.all(np.isfinite(points)):
            raise InvalidObservation("points", "contains NaN or inf")
        if colors is None:
            colors = np.full((len(points), 3), 128, dtype=np.uint8)
        colors = np.asarray(colors)
        if colors.shape != points.shape:
            raise InvalidObservation("colors", f"must be (N, 3) like points {points.shape}, got {colors.shape}")
        if np.issubdtype(colors.dtype, np.floating):  # accept 0..1 floats as well as 0..255 integers
            colors = np.clip(colors * 255.0 if colors.max() <= 1.0 else colors, 0, 255)
        return cls(points.astype(np.float32), colors.astype(np.uint8), np.full(len(points), -1, dtype=np.int64))
