"""Bytes at the edge -> validated arrays. Every failure names the field and the problem."""

from __future__ import annotations

import io
import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import plyfile
from PIL import Image, UnidentifiedImageError
from pypcd4 import PointCloud

from model.pipeline.observation import InvalidObservation
from service.pointcloud2 import decode_pointcloud2, parse_ros1, parse_rosbridge_json

MAX_INPUT_POINTS = 2_000_000  # a 1920 x 1080 cloud fits; larger is refused (413) before loading when the header says so
# 3840 x 2160: a 4K colour stream (the largest of the common RGB-D cameras; 1280 x 720 fits 9 times).
DEFAULT_MAX_PIXELS = 3840 * 2160


class TooLarge(InvalidObservation):
    """The input is well formed but over a size budget (HTTP 413, gRPC RESOURCE_EXHAUSTED)."""


def _npy(field: str, data: bytes, max_rows: int | None = None) -> np.ndarray:
    """A .npy array without pickles; with ``max_rows``, its header is checked before the data is read."""
    try:
        stream = io.BytesIO(data)
        version = np.lib.format.read_magic(stream)
        header = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
        shape = header(stream)[0]
    except Exception:  # numpy raises several types for malformed headers
        raise InvalidObservation(field, "is not a readable .npy array") from None
    if max_rows is not None and shape and shape[0] > max_rows:
        raise TooLarge(field, f"has {shape[0]} points; at most {max_rows} are accepted")
    try:
        return np.load(io.BytesIO(data), allow_pickle=False)
    except Exception:  # numpy raises several types for malformed files
        raise InvalidObservation(field, "is not a readable .npy array (object arrays are refused)") from None


def check_pixels(field: str, width: int, height: int, max_pixels: int) -> None:
    if width * height > max_pixels:
        raise TooLarge(field, f"is {width}x{height} = {width * height} pixels; at most {max_pixels} are accepted (SSCL_MAX_PIXELS)")


def _open_image(data: bytes, field: str, kinds: str, max_pixels: int) -> Image.Image:
    """Decode an image whose header declares at most ``max_pixels``: the size is checked before
    any pixel is decoded, so a small body cannot buy a huge decode."""
    unreadable = InvalidObservation(field, f"is not a readable {kinds} file (truncated or corrupt?)")
    try:
        image = Image.open(io.BytesIO(data))  # reads the header only
    except Image.DecompressionBombError:  # Pillow's own limit, far above ours
        raise TooLarge(field, f"declares more than {max_pixels} pixels (SSCL_MAX_PIXELS)") from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError):
        raise unreadable from None
    check_pixels(field, *image.size, max_pixels)
    try:
        image.load()
    except (OSError, ValueError, SyntaxError):
        raise unreadable from None
    return image


def _png_depth(data: bytes, depth_scale: float, field: str, max_pixels: int) -> np.ndarray:
    image = _open_image(data, field, "16-bit PNG", max_pixels)
    if image.format != "PNG" or image.mode not in ("I;16", "I;16B", "I"):
        raise InvalidObservation(field, f"must be a 16-bit single-channel PNG, got {image.format} mode {image.mode}")
    array = np.asarray(image)
    if image.mode == "I" and (array.min() < 0 or array.max() > 65535):
        raise InvalidObservation(field, "PNG values outside the 16-bit range")
    return (array.astype(np.float32) / depth_scale).astype(np.float32)


def _npy_depth(data: bytes, depth_scale: float, field: str, max_pixels: int) -> np.ndarray:
    array = _npy(field, data)
    if array.dtype not in (np.float32, np.float64):
        raise InvalidObservation(field, f".npy depth must be float32 or float64 metres, got {array.dtype}")
    if array.ndim != 2:
        raise InvalidObservation(field, f".npy depth must be a 2-D image, got shape {array.shape}")
    check_pixels(field, array.shape[1], array.shape[0], max_pixels)
    return array.astype(np.float32)


def decode_color(data: bytes, field: str = "color", max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    image = _open_image(data, field, "PNG or JPEG", max_pixels)
    if image.format not in ("PNG", "JPEG"):
        raise InvalidObservation(field, f"must be PNG or JPEG, got {image.format}")
    if image.mode not in ("RGB", "RGBA", "L"):
        raise InvalidObservation(field, f"must be 8-bit RGB, got mode {image.mode}")
    return np.asarray(image.convert("RGB"))


def _read_ply(data: bytes, field: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Vertices (x, y, z and, when present, red, green, blue) of an ASCII or binary PLY."""
    try:
        vertices = plyfile.PlyData.read(io.BytesIO(data))["vertex"]
        names = {prop.name for prop in vertices.properties}
        if not {"x", "y", "z"} <= names:
            raise InvalidObservation(field, "PLY vertices need x, y and z properties")
        points = np.stack([vertices[axis] for axis in "xyz"], axis=1).astype(np.float64)
        colors = None
        if {"red", "green", "blue"} <= names:
            colors = np.stack([vertices[channel] for channel in ("red", "green", "blue")], axis=1).astype(np.float64)
            if vertices["red"].dtype.kind == "f":  # float colours are 0-1
                colors *= 255.0
    except InvalidObservation:
        raise
    except Exception:  # plyfile raises several types for malformed files
        raise InvalidObservation(field, "is not a readable .ply point cloud") from None
    return points, colors


def _read_pcd(data: bytes, field: str) -> tuple[np.ndarray, np.ndarray | None]:
    """x, y, z and, when present, the packed rgb field of an ASCII, binary or compressed PCD."""
    try:
        cloud = PointCloud.from_fileobj(io.BytesIO(data))
        if not {"x", "y", "z"} <= set(cloud.fields):
            raise InvalidObservation(field, "PCD fields need x, y and z")
        points = cloud.numpy(("x", "y", "z")).astype(np.float64)
        colors = PointCloud.decode_rgb(cloud.numpy(("rgb",))[:, 0]).astype(np.float64) if "rgb" in cloud.fields else None
    except InvalidObservation:
        raise
    except Exception:  # pypcd4 raises several types for malformed files
        raise InvalidObservation(field, "is not a readable .pcd point cloud") from None
    return points, colors


def _npy_points(data: bytes, field: str) -> tuple[np.ndarray, np.ndarray | None]:
    array = _npy(field, data, MAX_INPUT_POINTS)
    if array.ndim != 2 or array.shape[1] not in (3, 6) or not np.issubdtype(array.dtype, np.number):
        raise InvalidObservation(field, f"must be a numeric (N, 3) or (N, 6) array, got {array.dtype} {array.shape}")
    return array[:, :3].astype(np.float64), (array[:, 3:] if array.shape[1] == 6 else None)


@dataclass(frozen=True)
class InputFormat:
    """One way an observation's bytes can come: JSON, multipart and gRPC all decode through these."""

    name: str  # the value of the request's ``points_format`` / ``depth_format``
    suffixes: tuple[str, ...]  # a multipart upload's file name names the format when the field is absent
    decode: Callable[..., Any]
    description: str


def _formats(*entries: InputFormat) -> dict[str, InputFormat]:
    return {entry.name: entry for entry in entries}


# Depth images: decode(data, depth_scale, field, max_pixels) -> (H, W) float32 metres.
DEPTH_FORMATS = _formats(
    InputFormat("png", (".png",), _png_depth, "16-bit single-channel PNG in depth_scale units per metre"),
    InputFormat("npy", (".npy",), _npy_depth, "float32/float64 .npy (H, W) in metres"),
)
# Point clouds: decode(data, field) -> (N, 3) points and optional (N, 3) colours 0-255.
POINT_FORMATS = _formats(
    InputFormat("npy", (".npy",), _npy_points, ".npy (N, 3) float, or (N, 6) with RGB 0-255 in the last three columns"),
    InputFormat("ply", (".ply",), _read_ply, "PLY (ASCII or binary) with optional red, green, blue"),
    InputFormat("pcd", (".pcd",), _read_pcd, "PCD (ASCII, binary or compressed) with an optional packed rgb"),
    InputFormat(
        "pointcloud2",
        (".pointcloud2",),
        lambda data, field: decode_pointcloud2(parse_ros1(data, field), field),
        "sensor_msgs/PointCloud2 in the ROS 1 serialization (organized or not, either byte order)",
    ),
    InputFormat(
        "pointcloud2_json",
        (".json",),
        lambda data, field: decode_pointcloud2(parse_rosbridge_json(data, field), field),
        "sensor_msgs/PointCloud2 as the JSON rosbridge sends (data in base64)",
    ),
)


def format_from_filename(filename: str | None, formats: dict[str, InputFormat]) -> str | None:
    """The format a multipart file's name names by its suffix, if any."""
    suffix = os.path.splitext(filename or "")[1].lower()
    return next((entry.name for entry in formats.values() if suffix in entry.suffixes), None)


def _format(formats: dict[str, InputFormat], name: str, field: str) -> InputFormat:
    if name not in formats:
        raise InvalidObservation(f"{field}_format", f"unknown format {name!r}; use one of {', '.join(formats)}")
    return formats[name]


def decode_depth(
    data: bytes, depth_scale: float, depth_format: str | None = None, field: str = "depth", max_pixels: int = DEFAULT_MAX_PIXELS
) -> np.ndarray:
    """Depth bytes -> float32 metres; without ``depth_format``, a .npy is told from a PNG by its magic bytes."""
    if depth_format is None:
        depth_format = "npy" if data[:6] == b"\x93NUMPY" else "png"
    return _format(DEPTH_FORMATS, depth_format, field).decode(data, depth_scale, field, max_pixels)


def decode_points(data: bytes, points_format: str = "npy", field: str = "points") -> tuple[np.ndarray, np.ndarray | None]:
    """(N, 3) points and optional (N, 3) uint8 colours from bytes of one of ``POINT_FORMATS``."""
    points, colors = _format(POINT_FORMATS, points_format, field).decode(data, field)
    if len(points) == 0:
        raise InvalidObservation(field, f"is an empty point cloud ({points_format})")
    if len(points) > MAX_INPUT_POINTS:
        raise TooLarge(field, f"has {len(points)} points; at most {MAX_INPUT_POINTS} are accepted")
    if colors is not None:
        if not np.all(np.isfinite(colors)) or colors.min() < 0 or colors.max() > 255:
            raise InvalidObservation(field, "colours must be finite and within 0-255")
        colors = colors.astype(np.uint8)
    return points, colors
