"""sensor_msgs/PointCloud2: the ROS 1 serialization and rosbridge's JSON, decoded by the service."""

import base64
import json
import struct

import numpy as np
import pytest

from model.pipeline.observation import InvalidObservation
from service.decoding import decode_points

FLOAT32, UINT8, UINT32 = 7, 2, 6


def _cloud(count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.3, 0.3, (count, 3)) + [0, 0, 0.8], rng.integers(0, 256, (count, 3))


def message(points, colors=None, *, height=1, bigendian=False, point_step=32, row_padding=0, packing="rgb_float") -> dict:
    """A PointCloud2 as a driver writes it: x, y, z float32 at 0, 4, 8, colour at 16, padding to ``point_step``."""
    order = ">" if bigendian else "<"
    count = len(points)
    width = count // height
    fields = [{"name": axis, "offset": 4 * i, "datatype": FLOAT32, "count": 1} for i, axis in enumerate("xyz")]
    record = np.zeros(
        count, np.dtype({"names": ["x", "y", "z"], "formats": [order + "f4"] * 3, "offsets": [0, 4, 8], "itemsize": point_step})
    )
    for i, axis in enumerate("xyz"):
        record[axis] = points[:, i]
    raw = bytearray(record.tobytes())
    if colors is not None:
        colors = np.asarray(colors, np.uint32)
        if packing == "channels":
            fields += [{"name": name, "offset": 16 + i, "datatype": UINT8, "count": 1} for i, name in enumerate("rgb")]
            for i in range(3):
                view = np.frombuffer(raw, np.uint8).reshape(count, point_step)
                view[:, 16 + i] = colors[:, i]
        else:
            packed = (colors[:, 0] << 16) | (colors[:, 1] << 8) | colors[:, 2]
            name, datatype = ("rgb", FLOAT32) if packing == "rgb_float" else ("rgba", UINT32)
            fields.append({"name": name, "offset": 16, "datatype": datatype, "count": 1})
            np.frombuffer(raw, np.uint8).reshape(count, point_step)[:, 16:20] = packed.astype(order + "u4").view(np.uint8).reshape(count, 4)
    rows = np.frombuffer(bytes(raw), np.uint8).reshape(height, width * point_step)
    data = np.concatenate([rows, np.zeros((height, row_padding), np.uint8)], axis=1).tobytes()
    return {
        "header": {"seq": 7, "stamp": {"secs": 1, "nsecs": 2}, "frame_id": "camera_color_optical_frame"},
        "height": height,
        "width": width,
        "fields": fields,
        "is_bigendian": bigendian,
        "point_step": point_step,
        "row_step": width * point_step + row_padding,
        "data": data,
        "is_dense": True,
    }


def ros1_bytes(msg: dict) -> bytes:
    """The ROS 1 serialization (little-endian, length-prefixed strings and arrays), as rospy writes it."""

    def string(text: str) -> bytes:
        return struct.pack("<I", len(text)) + text.encode()

    out = struct.pack("<III", 7, 1, 2) + string(msg["header"]["frame_id"]) + struct.pack("<II", msg["height"], msg["width"])
    out += struct.pack("<I", len(msg["fields"]))
    for field in msg["fields"]:
        out += string(field["name"]) + struct.pack("<IBI", field["offset"], field["datatype"], field["count"])
    out += struct.pack("<BII", msg["is_bigendian"], msg["point_step"], msg["row_step"])
    return out + struct.pack("<I", len(msg["data"])) + msg["data"] + struct.pack("<B", msg["is_dense"])


def rosbridge_json(msg: dict) -> bytes:
    return json.dumps({**msg, "data": base64.b64encode(msg["data"]).decode()}).encode()


ENCODINGS = {"pointcloud2": ros1_bytes, "pointcloud2_json": rosbridge_json}


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
@pytest.mark.parametrize("bigendian", [False, True])
@pytest.mark.parametrize("height,row_padding", [(1, 0), (4, 12)])  # unorganized; organized with padded rows
def test_points_come_back_in_any_layout_and_byte_order(encoding, bigendian, height, row_padding):
    points, colors = _cloud(48)
    msg = message(points, colors, height=height, bigendian=bigendian, row_padding=row_padding)
    read_points, read_colors = decode_points(ENCODINGS[encoding](msg), encoding)
    np.testing.assert_allclose(read_points, points, atol=1e-6)
    np.testing.assert_array_equal(read_colors, colors)


@pytest.mark.parametrize("packing", ["rgb_float", "rgba", "channels"])
def test_colour_is_read_packed_or_as_channels_and_is_optional(packing):
    points, colors = _cloud(10)
    _, read_colors = decode_points(ros1_bytes(message(points, colors, packing=packing, bigendian=True)), "pointcloud2")
    np.testing.assert_array_equal(read_colors, colors)
    read_points, no_colors = decode_points(ros1_bytes(message(points, point_step=16)), "pointcloud2")
    assert no_colors is None and read_points.shape == (10, 3)


def test_the_holes_of_an_organized_cloud_are_dropped():
    points, _ = _cloud(12)
    points[[2, 5]] = np.nan
    msg = {**message(points, height=3), "is_dense": False}
    read_points, _ = decode_points(rosbridge_json(msg), "pointcloud2_json")
    assert len(read_points) == 10 and np.isfinite(read_points).all()


def _without_z(msg):
    return {**msg, "fields": [f for f in msg["fields"] if f["name"] != "z"]}


def _short_step(msg):
    return {**msg, "point_step": 8, "row_step": 8 * msg["width"]}


def _truncated(msg):
    return {**msg, "data": msg["data"][: len(msg["data"]) // 2]}


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
@pytest.mark.parametrize(
    "spoil,field,words",
    [
        (_without_z, "points.fields", "missing z"),
        (_short_step, "points.point_step", "field 'z' ends at byte 12"),
        (_truncated, "points.data", "truncated"),
    ],
)
def test_bad_messages_are_refused_naming_the_field(encoding, spoil, field, words):
    points, colors = _cloud(20)
    with pytest.raises(InvalidObservation) as error:
        decode_points(ENCODINGS[encoding](spoil(message(points, colors))), encoding)
    assert error.value.field == field and words in error.value.problem


def test_a_serialized_message_cut_in_its_header_is_refused():
    points, _ = _cloud(5)
    with pytest.raises(InvalidObservation, match="ends early"):
        decode_points(ros1_bytes(message(points))[:20], "pointcloud2")
    with pytest.raises(InvalidObservation) as error:
        decode_points(b'{"height": 1}', "pointcloud2_json")
    assert error.value.field == "points.width"


def test_an_unknown_format_is_refused_naming_the_format_field():
    with pytest.raises(InvalidObservation) as error:
        decode_points(b"\x00", "las")
    assert error.value.field == "points_format" and "pointcloud2" in error.value.problem


def test_the_schema_and_the_decoders_name_the_same_formats():
    from typing import get_args

    from clients.schemas import DepthFormat, PointsFormat
    from service.decoding import DEPTH_FORMATS, POINT_FORMATS

    assert set(get_args(PointsFormat)) == set(POINT_FORMATS)
    assert set(get_args(DepthFormat)) == set(DEPTH_FORMATS)
