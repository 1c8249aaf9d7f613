"""ROS ``sensor_msgs/PointCloud2`` -> points and colours, from the ROS 1 wire format or rosbridge's JSON.

The message is a header, ``height`` x ``width`` points of ``point_step`` bytes each (rows of
``row_step`` bytes, which may pad a row), ``fields`` naming each value's byte offset and type,
``is_bigendian`` and ``is_dense`` (False: some points are NaN). The points are read as one numpy
structured array over the data, so any field layout a driver writes (padding, extra fields such as
intensity or ring, organized or unorganized) is read without a copy per point. Colour is taken
from a packed ``rgb``/``rgba`` field (PCL's layout: 0x00RRGGBB in 4 bytes, float or integer) or from
``r``, ``g``, ``b`` fields. Non-finite points (an organized cloud's holes) are dropped.

Written here rather than taken from ``rosbags``: the layout is ten fields, and the serving image
stays free of a bag library. Every refusal names the message field and the problem.
"""

from __future__ import annotations

import base64
import binascii
import json
import struct

import numpy as np

from model.pipeline.observation import InvalidObservation

# sensor_msgs/PointField datatypes
DATATYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


class _Reader:
    """Little-endian ROS 1 serialization: fixed-size integers, length-prefixed strings and arrays."""

    def __init__(self, data: bytes, field: str):
        self.data, self.position, self.field = data, 0, field

    def take(self, size: int, what: str) -> bytes:
        if self.position + size > len(self.data):
            raise InvalidObservation(f"{self.field}.{what}", "the message ends early (truncated?)")
        chunk = self.data[self.position : self.position + size]
        self.position += size
        return chunk

    def uint(self, fmt: str, what: str) -> int:
        return struct.unpack("<" + fmt, self.take(struct.calcsize(fmt), what))[0]

    def string(self, what: str) -> str:
        return self.take(self.uint("I", what), what).decode("utf-8", errors="replace")


def parse_ros1(data: bytes, field: str = "points") -> dict:
    """The message's fields from its ROS 1 serialization (what rosbag and rospy write)."""
    reader = _Reader(data, field)
    reader.take(12, "header")  # seq, stamp.secs, stamp.nsecs
    reader.string("header.frame_id")
    message = {"height": reader.uint("I", "height"), "width": reader.uint("I", "width"), "fields": []}
    for _ in range(reader.uint("I", "fields")):
        name = reader.string("fields")
        offset, datatype, count = reader.uint("I", "fields"), reader.uint("B", "fields"), reader.uint("I", "fields")
        message["fields"].append({"name": name, "offset": offset, "datatype": datatype, "count": count})
    message["is_bigendian"] = bool(reader.uint("B", "is_bigendian"))
    message["point_step"], message["row_step"] = reader.uint("I", "point_step"), reader.uint("I", "row_step")
    message["data"] = reader.take(reader.uint("I", "data"), "data")
    message["is_dense"] = bool(reader.uint("B", "is_dense"))
    return message


def parse_rosbridge_json(data: bytes, field: str = "points") -> dict:
    """The message as rosbridge sends it: JSON, with ``data`` (uint8[]) in base64 or as a list."""
    try:
        message = json.loads(data)
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise InvalidObservation(field, "is not a PointCloud2 as JSON (rosbridge's encoding)") from None
    if not isinstance(message, dict):
        raise InvalidObservation(field, "must be a JSON object with the PointCloud2 fields")
    missing = [name for name in ("height", "width", "fields", "point_step", "row_step", "data") if name not in message]
    if missing:
        raise InvalidObservation(f"{field}.{missing[0]}", "is missing")
    raw = message["data"]
    try:
        message["data"] = base64.b64decode(raw, validate=True) if isinstance(raw, str) else bytes(raw)
    except (binascii.Error, TypeError, ValueError):
        raise InvalidObservation(f"{field}.data", "must be base64 (rosbridge's uint8[]) or a list of bytes") from None
    return message


def _whole(message: dict, name: str, field: str) -> int:
    value = message.get(name)
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise InvalidObservation(f"{field}.{name}", f"must be a non-negative integer, got {value!r}")
    return value


def _point_dtype(message: dict, field: str) -> np.dtype:
    """The structured dtype of one point (``itemsize`` = point_step) over the fields it declares."""
    step, order = _whole(message, "point_step", field), ">" if message.get("is_bigendian") else "<"
    names, formats, offsets = [], [], []
    fields = message["fields"]
    if not isinstance(fields, list):
        raise InvalidObservation(f"{field}.fields", "must be a list of PointField")
    for entry in fields:
        try:
            name, offset, datatype, count = entry["name"], int(entry["offset"]), int(entry["datatype"]), int(entry.get("count", 1))
        except (KeyError, TypeError, ValueError):
            raise InvalidObservation(f"{field}.fields", "each needs name, offset, datatype and count") from None
        if datatype not in DATATYPES:
            raise InvalidObservation(f"{field}.fields", f"{name!r} has unknown datatype {datatype} (1-8)")
        if name in names or count < 1:
            continue  # a repeated name or an empty field carries nothing we read
        kind = np.dtype(order + DATATYPES[datatype])
        if offset + kind.itemsize * count > step:
            raise InvalidObservation(
                f"{field}.point_step", f"is {step} bytes, but field {name!r} ends at byte {offset + kind.itemsize * count}"
            )
        names.append(name)
        formats.append(kind)
        offsets.append(offset)
    missing = [axis for axis in "xyz" if axis not in names]
    if missing:
        raise InvalidObservation(f"{field}.fields", f"need x, y and z; missing {', '.join(missing)} (got {names})")
    return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": step})


def _colors(points: np.ndarray, order: str) -> np.ndarray | None:
    names = points.dtype.names
    packed = next((name for name in ("rgb", "rgba") if name in names and points.dtype[name].itemsize == 4), None)
    if packed is not None:
        # Reinterpret the 4 bytes as an integer of the message's byte order (PCL packs 0x00RRGGBB into a float).
        value = points[packed].copy().view(order + "u4").astype(np.uint32)
        return np.stack([(value >> 16) & 255, (value >> 8) & 255, value & 255], axis=1).astype(np.uint8)
    if {"r", "g", "b"} <= set(names):
        channels = np.stack([points[name].astype(np.float64) for name in "rgb"], axis=1)
        if points.dtype["r"].kind == "f" and channels.size and channels.max() <= 1.0:
            channels = channels * 255.0
        return np.clip(channels, 0, 255).astype(np.uint8)
    return None


def decode_pointcloud2(message: dict, field: str = "points") -> tuple[np.ndarray, np.ndarray | None]:
    """(N, 3) float64 points and optional (N, 3) uint8 colours of a parsed message (non-finite points dropped)."""
    height, width = _whole(message, "height", field), _whole(message, "width", field)
    dtype = _point_dtype(message, field)
    row_step = _whole(message, "row_step", field)
    if row_step < width * dtype.itemsize:
        raise InvalidObservation(f"{field}.row_step", f"is {row_step} bytes, less than width x point_step = {width * dtype.itemsize}")
    data = message["data"]
    if len(data) < height * row_step:
        raise InvalidObservation(f"{field}.data", f"has {len(data)} bytes; height x row_step needs {height * row_step} (truncated?)")
    if height * width == 0:
        raise InvalidObservation(field, "is an empty PointCloud2 (height x width = 0)")
    rows = np.frombuffer(data, np.uint8, count=height * row_step).reshape(height, row_step)[:, : width * dtype.itemsize]
    points = np.ascontiguousarray(rows).view(dtype).reshape(-1)  # the row padding is cut away first
    xyz = np.stack([points[axis].astype(np.float64) for axis in "xyz"], axis=1)
    colors = _colors(points, ">" if message.get("is_bigendian") else "<")
    finite = np.isfinite(xyz).all(axis=1)
    if not finite.any():
        raise InvalidObservation(field, "has no finite point")
    return xyz[finite], None if colors is None else colors[finite]
