import numpy as np
import open3d as o3d
import pytest

from model.data.render import render
from model.geometry.camera import D435_NOMINAL, Intrinsics, backproject, project, sample_d435_intrinsics
from model.geometry.frames import look_at
from model.geometry.pointcloud import box_mask, cloud_from_rgbd, normalized_coordinates, sample_indices
from tests.conftest import box_mesh


@pytest.mark.parametrize("resolution", [(640, 480), (1280, 720)])
def test_rendered_plane_at_known_distance_comes_back_within_1mm(resolution):
    intrinsics = sample_d435_intrinsics(np.random.default_rng(0), resolution)
    camera_pose = look_at(np.array([0.0, 0.0, 0.75]), np.zeros(3), up=(0.0, 1.0, 0.0))
    plane = box_mesh([3.0, 3.0, 0.01], [0.0, 0.0, -0.005])  # top face at z = 0, 0.75 m away
    rendering = render([plane], np.full((2, 3), 0.5), intrinsics, camera_pose, np.random.default_rng(1), noise=None, table=False)
    assert rendering.depth.shape == (resolution[1], resolution[0])
    np.testing.assert_allclose(rendering.depth, 0.75, atol=1e-3)
    assert np.all(rendering.instance == 1)


def test_tilted_plane_back_projects_onto_the_surface():
    intrinsics = D435_NOMINAL[(640, 480)]
    camera_pose = look_at(np.array([0.3, 0.1, 0.5]), np.zeros(3))
    plane = box_mesh([3.0, 3.0, 0.01], [0.0, 0.0, -0.005])
    rendering = render([plane], np.full((2, 3), 0.5), intrinsics, camera_pose, np.random.default_rng(1), noise=None, table=False)
    cloud = cloud_from_rgbd(rendering.depth, rendering.color, intrinsics)
    world = cloud.points @ camera_pose[:3, :3].T + camera_pose[:3, 3]
    assert len(world) > 0.9 * 640 * 480
    np.testing.assert_allclose(world[:, 2], 0.0, atol=1e-3)


def test_noise_drops_pixels_and_perturbs_depth():
    intrinsics = D435_NOMINAL[(640, 480)]
    camera_pose = look_at(np.array([0.0, 0.3, 0.6]), np.zeros(3))
    cube = box_mesh(0.05, [0, 0, 0.025])
    clean = render([cube], np.full((2, 3), 0.5), intrinsics, camera_pose, np.random.default_rng(2), noise=None)
    noisy = render([cube], np.full((2, 3), 0.5), intrinsics, camera_pose, np.random.default_rng(2))
    both = (clean.depth > 0) & (noisy.depth > 0)
    error = noisy.depth[both] - clean.depth[both]
    assert 0.0002 < error.std() < 0.005
    assert (noisy.depth == 0).sum() > (clean.depth == 0).sum()
    assert set(np.unique(clean.instance)) == {0, 1}


def test_backproject_project_round_trip():
    intrinsics = Intrinsics(600.0, 610.0, 321.0, 239.0, 640, 480)
    depth = np.random.default_rng(3).uniform(0.3, 1.5, (480, 640))
    points = backproject(depth, intrinsics).reshape(-1, 3)
    uv, z = project(points, intrinsics)
    u, v = np.meshgrid(np.arange(640), np.arange(480))
    np.testing.assert_allclose(uv, np.stack([u.ravel(), v.ravel()], 1), atol=1e-6)
    np.testing.assert_allclose(z, depth.ravel())


def test_backprojection_agrees_with_open3d():
    intrinsics = Intrinsics(600.0, 610.0, 321.0, 239.0, 640, 480)
    depth = np.random.default_rng(4).uniform(0.3, 1.5, (480, 640)).astype(np.float32)
    ours = backproject(depth, intrinsics).reshape(-1, 3)
    camera = o3d.camera.PinholeCameraIntrinsic(640, 480, intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy)
    theirs = np.asarray(
        o3d.geometry.PointCloud.create_from_depth_image(o3d.geometry.Image(depth), camera, depth_scale=1.0, depth_trunc=10.0).points
    )
    np.testing.assert_allclose(ours, theirs, atol=1e-5)


def test_bad_intrinsics_and_shapes_are_rejected_with_the_field_named():
    with pytest.raises(ValueError, match="fx"):
        Intrinsics(0.0, 600.0, 320, 240, 640, 480)
    with pytest.raises(ValueError, match="width"):
        Intrinsics(600.0, 600.0, 320, 240, 0, 480)
    with pytest.raises(ValueError, match="intrinsics say 640x480"):
        backproject(np.ones((10, 10)), Intrinsics(600.0, 600.0, 320, 240, 640, 480))


def test_workspace_box_keeps_exactly_the_points_inside():
    points = np.array([[0.0, 0, 0], [0.12, 0.1, 0.1], [0.2, 0, 0], [-0.05, 0, 0.05]])
    np.testing.assert_array_equal(box_mask(points, [-0.1] * 3, [0.15] * 3), [True, True, False, True])
    shift = np.eye(4)
    shift[0, 3] = -0.2  # the box given in a frame shifted by -0.2 m along x
    np.testing.assert_array_equal(box_mask(points, [-0.1] * 3, [0.15] * 3, shift), [False, True, True, False])


def test_sampling_and_normalization():
    rng = np.random.default_rng(5)
    assert len(np.unique(sample_indices(100, 50, rng))) == 50
    few = sample_indices(10, 50, rng)
    assert len(few) == 50 and set(few) == set(range(10))
    with pytest.raises(ValueError, match="empty"):
        sample_indices(0, 5, rng)
    normalized = normalized_coordinates(rng.uniform(0.2, 0.9, (1000, 3)))
    assert normalized.min() >= -1.0 - 1e-6 and normalized.max() <= 1.0 + 1e-6
    assert np.isclose(np.abs(normalized).max(), 1.0)


def test_back_projecting_chosen_pixels_equals_the_full_image_at_them():
    from model.geometry.camera import backproject_pixels

    intrinsics = Intrinsics(600.0, 610.0, 322.5, 241.0, 640, 480)
    depth = np.random.default_rng(0).uniform(0.3, 1.5, (480, 640))
    pixels = np.array([0, 639, 640, 12345, 480 * 640 - 1])
    np.testing.assert_array_equal(
        backproject_pixels(depth.reshape(-1)[pixels], pixels, intrinsics), backproject(depth, intrinsics).reshape(-1, 3)[pixels]
    )
    single = backproject_pixels(depth.reshape(-1)[pixels], pixels, intrinsics, np.float32)
    assert single.dtype == np.float32  # computed in float64, stored rounded: as a cast of the float64 points
    np.testing.assert_array_equal(single, backproject_pixels(depth.reshape(-1)[pixels], pixels, intrinsics).astype(np.float32))
    u, v = 12345 % 640, 12345 // 640
    np.testing.assert_allclose(
        backproject_pixels(depth.reshape(-1)[[12345]], np.array([12345]), intrinsics)[0, :2],
        [(u - 322.5) * depth[v, u] / 600.0, (v - 241.0) * depth[v, u] / 610.0],
    )
