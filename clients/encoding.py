"""Encoding observations into the service's request schema (shared by the client, tools, tests)."""

from __future__ import annotations

import base64
import io
import json
from typing import Protocol

import numpy as np
from PIL import Image

from clients.schemas import CameraIntrinsics, GraspOptions, GraspRequest, WorkspaceBox


class PinholeIntrinsics(Protocol):
    """Anything with a pinhole camera's fields (the schema, a camera driver's info, ...)."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int


# zlib level 1, not Pillow's 6: a 1280 x 720 depth image encodes in 43 ms instead of 232 (colour:
# 122 against 215) for 13 % more bytes, and the encoding is part of every request's latency
# (docs/INFERENCE.md); PNG stays lossless at any level.
PNG_COMPRESS_LEVEL = 1


def png_bytes(array: np.ndarray) -> bytes:
    """PNG of an 8-bit RGB/grey image or a 16-bit single-channel image."""
    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(array)).save(buffer, format="PNG", compress_level=PNG_COMPRESS_LEVEL)
    return buffer.getvalue()


def jpeg_bytes(array: np.ndarray, quality: int = 90) -> bytes:
    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(array)).save(buffer, format="JPEG", quality=quality)
    return buffer.getvalue()


def npy_bytes(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


def b64(data: bytes) -> str:
    return base64.b64encode(data).decode()


def intrinsics_schema(intrinsics: PinholeIntrinsics, depth_scale: float | None = None) -> CameraIntrinsics:
    """The request's intrinsics; a ``CameraIntrinsics`` keeps its own depth scale unless one is given."""
    if depth_scale is None:
        depth_scale = getattr(intrinsics, "depth_scale", 1000.0)
    pinhole = {name: getattr(intrinsics, name) for name in PinholeIntrinsics.__annotations__}
    return CameraIntrinsics(**pinhole, depth_scale=depth_scale)


def rgbd_request(
    depth: np.ndarray,
    color: np.ndarray | None,
    intrinsics: PinholeIntrinsics,
    options: GraspOptions | None = None,
    camera_pose: np.ndarray | None = None,
    workspace: WorkspaceBox | None = None,
) -> GraspRequest:
    """uint16 depth in millimetres goes as a 16-bit PNG, float depth in metres as .npy."""
    depth = np.asarray(depth)
    encoded = png_bytes(depth) if depth.dtype == np.uint16 else npy_bytes(depth.astype(np.float32))
    return GraspRequest(
        depth=encoded,
        color=png_bytes(color) if color is not None else None,
        intrinsics=intrinsics_schema(intrinsics),
        camera_pose=None if camera_pose is None else tuple(map(tuple, np.asarray(camera_pose, float).tolist())),
        workspace=workspace,
        options=options or GraspOptions(),
    )


def pointcloud2_request(message: dict | bytes, options: GraspOptions | None = None, **fields) -> GraspRequest:
    """A ``sensor_msgs/PointCloud2`` as it comes: the dict rosbridge (roslibpy) delivers, ``data`` in
    base64, or the ROS 1 serialized bytes (rosbag, rospy's ``serialize``). The service reads the
    fields, byte order and row layout of the message itself."""
    if isinstance(message, dict):
        return GraspRequest(
            points=json.dumps(message).encode(), points_format="pointcloud2_json", options=options or GraspOptions(), **fields
        )
    return GraspRequest(points=bytes(message), points_format="pointcloud2", options=options or GraspOptions(), **fields)


def cloud_request(points: np.ndarray, colors: np.ndarray | None = None, options: GraspOptions | None = None, **fields) -> GraspRequest:
    array = np.asarray(points, np.float32) if colors is None else np.column_stack([points, colors]).astype(np.float32)
    return GraspRequest(points=npy_bytes(array), options=options or GraspOptions(), **fields)
