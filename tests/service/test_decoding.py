"""Point-cloud files at the edge: what other tools write reads back, and bad files name the field."""

import io
import tempfile

import numpy as np
import open3d as o3d
import pytest
from pypcd4 import Encoding, PointCloud

from model.pipeline.observation import InvalidObservation
from service.decoding import decode_points


@pytest.fixture(scope="module")
def cloud():
    rng = np.random.default_rng(3)
    return rng.uniform(-0.5, 0.5, (500, 3)) + [0.0, 0.0, 1.0], rng.integers(0, 256, (500, 3))


def _open3d_bytes(points, colors, suffix, ascii):
    written = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    if colors is not None:
        written.colors = o3d.utility.Vector3dVector(colors / 255.0)
    with tempfile.NamedTemporaryFile(suffix=suffix) as handle:
        o3d.io.write_point_cloud(handle.name, written, write_ascii=ascii)
        return open(handle.name, "rb").read()


@pytest.mark.parametrize("suffix", [".ply", ".pcd"])
@pytest.mark.parametrize("ascii", [False, True])
@pytest.mark.parametrize("coloured", [False, True])
def test_open3d_written_clouds_read_back(cloud, suffix, ascii, coloured):
    points, colors = cloud
    read_points, read_colors = decode_points(_open3d_bytes(points, colors if coloured else None, suffix, ascii), suffix[1:])
    np.testing.assert_allclose(read_points, points, atol=1e-5 if ascii else 1e-6)  # ASCII keeps 6-7 digits
    if coloured:
        assert read_colors.dtype == np.uint8
        assert np.abs(read_colors.astype(int) - colors).max() <= 1
    else:
        assert read_colors is None


# (pypcd4 writes ASCII floats to 10 decimals, which loses a packed rgb: Open3D's ASCII case is above)
@pytest.mark.parametrize("encoding", [Encoding.BINARY, Encoding.BINARY_COMPRESSED])
def test_pcl_style_pcd_with_packed_rgb_reads_back(cloud, encoding):
    points, colors = cloud
    packed = PointCloud.encode_rgb(colors.astype(np.uint8))
    written = PointCloud.from_xyzrgb_points(np.column_stack([points.astype(np.float32), packed]))
    stream = io.BytesIO()
    written.save(stream, encoding=encoding)
    read_points, read_colors = decode_points(stream.getvalue(), "pcd")
    np.testing.assert_allclose(read_points, points, atol=1e-6)
    np.testing.assert_array_equal(read_colors, colors)


def test_float_colours_in_a_ply_are_taken_as_0_to_1(cloud):
    points, colors = cloud
    header = (
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
        "property float red\nproperty float green\nproperty float blue\nend_header\n"
    )
    data = (header + "0 0 1 1.0 0.5 0\n0.1 0 1 0 0 0.25\n").encode()
    read_points, read_colors = decode_points(data, "ply")
    assert read_points.shape == (2, 3)
    np.testing.assert_array_equal(read_colors, [[255, 127, 0], [0, 0, 63]])


@pytest.mark.parametrize(
    ("data", "points_format", "problem"),
    [
        (b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n2\n3\n", "ply", "x, y and z"),
        (b"ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\n", "ply", "not a readable .ply"),
        (b"not a point cloud at all", "ply", "not a readable .ply"),
        (
            b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 9\nHEIGHT 1\nPOINTS 9\nDATA binary\n\x00",
            "pcd",
            "readable .pcd",
        ),
        (b"garbage", "pcd", "not a readable .pcd"),
        (b"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n", "ply", "empty"),
    ],
)
def test_bad_cloud_files_name_the_field_and_the_problem(data, points_format, problem):
    with pytest.raises(InvalidObservation, match=problem) as raised:
        decode_points(data, points_format)
    assert raised.value.field == "points"


def test_every_request_option_is_a_planner_option_of_the_same_name():
    """The wire's GraspOptions map onto PlannerOptions by name, so a new option cannot be dropped on the way."""
    from dataclasses import fields

    from clients.schemas import GraspOptions
    from model.pipeline.planner import PlannerOptions

    assert set(GraspOptions.model_fields) <= {f.name for f in fields(PlannerOptions)}
