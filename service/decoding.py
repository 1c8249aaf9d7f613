"""Bytes at the edge -> validated arrays. Every failure names the field and the problem."""

from __future__ import annotations

import io
import os

import numpy as np
import plyfile
from PIL import Image, UnidentifiedImageError
from pypcd4 import PointCloud

from model.pipeline.observation import InvalidObservation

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


def decode_depth(data: bytes, depth_scale: float, field: str = "depth", max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """A 16-bit PNG in ``depth_scale`` units per metre, or a float .npy in metres -> float32 metres."""
    if data[:6] == b"\x93NUMPY":
        array = _npy(field, data)
        if array.dtype not in (np.float32, np.float64):
            raise InvalidObservation(field, f".npy depth must be float32 or float64 metres, got {array.dtype}")
        if array.ndim != 2:
            raise InvalidObservation(field, f".npy depth must be a 2-D image, got shape {array.shape}")
        check_pixels(field, array.shape[1], array.shape[0], max_pixels)
        return array.astype(np.float32)
    image = _open_image(data, field, "PNG or .npy", max_pixels)
    if image.format != "PNG" or image.mode not in ("I;16", "I;16B", "I"):
        raise InvalidObservation(field, f"must be a 16-bit single-channel PNG, got {image.format} mode {image.mode}")
    array = np.asarray(image)
    if image.mode == "I" and (array.min() < 0 or array.max() > 65535):
        raise InvalidObservation(field, "PNG values outside the 16-bit range")
    return (array.astype(np.float32) / depth_scale).astype(np.float32)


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


def decode_points(data: bytes, filename: str = "points.npy", field: str = "points") -> tuple[np.ndarray, np.ndarray | None]:
    """(N, 3) points and optional (N, 3) uint8 colours from .npy, .ply or .pcd bytes."""
    suffix = os.path.splitext(filename)[1].lower() or ".npy"
    if suffix == ".npy" or data[:6] == b"\x93NUMPY":
        array = _npy(field, data, MAX_INPUT_POINTS)
        if array.ndim != 2 or array.shape[1] not in (3, 6) or not np.issubdtype(array.dtype, np.number):
            raise InvalidObservation(field, f"must be a numeric (N, 3) or (N, 6) array, got {array.dtype} {array.shape}")
        points, colors = array[:, :3].astype(np.float64), (array[:, 3:] if array.shape[1] == 6 else None)
    elif suffix in (".ply", ".pcd"):
        points, colors = (_read_ply if suffix == ".ply" else _read_pcd)(data, field)
        if len(points) == 0:
            raise InvalidObservation(field, f"is an empty {suffix} point cloud")
    else:
        raise InvalidObservation(field, f"unsupported point cloud format {suffix!r}; use .npy, .ply or .pcd")
    if len(points) > MAX_INPUT_POINTS:
        raise TooLarge(field, f"has {len(points)} points; at most {MAX_INPUT_POINTS} are accepted")
    if colors is not None:
        if not np.all(np.isfinite(colors)) or colors.min() < 0 or colors.max() > 255:
            raise InvalidObservation(field, "colours must be finite and within 0-255")
        colors = colors.astype(np.uint8)
    return points, colors
