"""The support plane (with and without the camera pose), the height feature and the support guard."""

import numpy as np
import pytest

from model.geometry.frames import look_at
from model.geometry.grasp import GraspSet
from model.geometry.support import HEIGHT_CLIP, NO_SUPPORT, camera_up, estimate_support_plane, height_feature, support_beneath
from model.pipeline.planner import recheck

RNG = np.random.default_rng(0)
# A camera 0.8 m from the table's centre, 50 degrees up, looking at it: T_world_cam, world z up.
CAMERA = look_at(np.array([0.5, 0.0, 0.6]), np.array([0.0, 0.0, 0.0]))


def to_camera(world: np.ndarray) -> np.ndarray:
    return (world - CAMERA[:3, 3]) @ CAMERA[:3, :3]


def grid(lower, upper, count: int) -> np.ndarray:
    return RNG.uniform(lower, upper, (count, 3))


def true_plane(height: float = 0.0):
    normal = CAMERA[:3, :3].T @ np.array([0.0, 0.0, 1.0])
    return normal, float(normal @ to_camera(np.array([[0.0, 0.0, height]]))[0])


def check(plane, height: float = 0.0) -> None:
    normal, offset = true_plane(height)
    assert plane.found
    assert np.degrees(np.arccos(np.clip(plane.normal @ normal, -1, 1))) < 2.0
    assert plane.offset == pytest.approx(offset, abs=0.005)


def table_scene() -> np.ndarray:
    table = grid([-0.4, -0.4, -0.002], [0.4, 0.4, 0.002], 8000)
    boxes = np.concatenate([grid([-0.05, -0.05, 0.0], [0.05, 0.0, 0.08], 1500), grid([0.1, 0.1, 0.0], [0.14, 0.2, 0.2], 1500)])
    return to_camera(np.concatenate([table, boxes]))


@pytest.mark.parametrize("with_pose", [True, False])
def test_the_table_is_found_with_and_without_the_camera_pose(with_pose):
    points = table_scene()
    plane = estimate_support_plane(points, camera_up(CAMERA) if with_pose else None)
    check(plane)
    assert plane.source == ("camera_pose" if with_pose else "ransac") and 0.5 < plane.inlier_share < 0.9
    assert plane.normal @ (-points.mean(axis=0)) > 0, "the normal points to the camera's side"


def test_a_bin_floor_is_found_not_its_walls():
    floor = grid([-0.2, -0.15, 0.098], [0.2, 0.15, 0.102], 6000)
    walls = np.concatenate([grid([-0.2, 0.15, 0.1], [0.2, 0.16, 0.3], 1500), grid([0.2, -0.15, 0.1], [0.21, 0.15, 0.3], 1500)])
    toys = grid([-0.05, -0.05, 0.1], [0.05, 0.05, 0.15], 800)
    points = to_camera(np.concatenate([floor, walls, toys]))
    check(estimate_support_plane(points, camera_up(CAMERA)), 0.1)
    check(estimate_support_plane(points), 0.1)


def test_the_table_wins_over_a_floor_that_fills_more_of_the_view():
    floor = grid([-2.0, -2.0, -0.752], [2.0, 2.0, -0.748], 12000)
    table = grid([-0.3, -0.3, -0.002], [0.3, 0.3, 0.002], 7000)
    points = to_camera(np.concatenate([floor, table]))
    check(estimate_support_plane(points, camera_up(CAMERA)))
    check(estimate_support_plane(points))


def test_a_cloud_with_no_plane_falls_back_to_no_support():
    # What a camera sees of an object held up in the air: a curved surface, nothing flat and large.
    ball = RNG.normal(0.0, 1.0, (5000, 3))
    ball = 0.15 * ball / np.linalg.norm(ball, axis=1, keepdims=True) + [0, 0, 0.7]
    for up in (None, camera_up(CAMERA)):
        plane = estimate_support_plane(ball, up)
        assert plane is NO_SUPPORT and not plane.found
        assert np.all(plane.heights(ball) == 0) and not plane.on_support(ball).any()
    assert estimate_support_plane(ball[:2]) is NO_SUPPORT


def test_height_is_signed_metres_above_the_support():
    plane = estimate_support_plane(table_scene(), camera_up(CAMERA))
    probes = to_camera(np.array([[0.0, 0.0, 0.05], [0.1, -0.1, -0.03], [0.2, 0.2, 0.0], [0.0, 0.0, 2.0]]))
    heights = plane.heights(probes)
    np.testing.assert_allclose(heights, [0.05, -0.03, 0.0, 2.0], atol=0.004)
    np.testing.assert_allclose(height_feature(heights)[:, 0], np.clip(heights, *HEIGHT_CLIP))
    assert plane.on_support(probes).tolist() == [False, True, True, False]


def _top_down_grasp(centre, width=0.06):
    approach, closing = np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])
    rotation = np.stack([approach, closing, np.cross(approach, closing)], axis=-1)
    return GraspSet(np.asarray(centre, float)[None], rotation[None], width, 0.02, 0.02, 1.0, 1)


def test_the_guard_drops_a_grasp_on_a_bare_plane_and_keeps_one_across_a_thin_box(gripper):
    # A z-up frame with the camera at its origin, 0.6 m above a table, and a 1.5 cm thin box standing on it.
    table = grid([-0.3, -0.3, -0.601], [0.3, 0.3, -0.599], 20000)
    box = grid([0.1 - 0.0075, -0.04, -0.6], [0.1 + 0.0075, 0.04, -0.5], 1500)
    cloud = np.concatenate([table, box])
    plane = estimate_support_plane(cloud, np.array([0.0, 0.0, 1.0]))
    assert plane.found and plane.offset == pytest.approx(-0.6, abs=0.003)
    off_support = ~plane.on_support(cloud)
    everything = np.ones(len(cloud), bool)

    def kept(grasps, split):
        return recheck(grasps, gripper, cloud, split, 0.2, 0, 5)[1].tolist()

    # Both grasps have their fingertips 1 cm above the table top; only one has anything between its jaws but the table.
    grasps = GraspSet.concatenate([_top_down_grasp([-0.1, 0.0, -0.57]), _top_down_grasp([0.1, 0.0, -0.57])])
    assert kept(grasps, off_support) == [False, True]
    assert kept(grasps, everything) == [False, True]  # no table points between fingers 1 cm up either
    assert recheck(grasps, gripper, cloud, off_support, 0.2, 0, 0)[1].tolist() == [True, True]  # 0: no guard
    low = GraspSet.concatenate(
        [_top_down_grasp([-0.1, 0.0, -0.585]), _top_down_grasp([0.1, 0.0, -0.585])]
    )  # fingertips in the table's band
    assert kept(low, everything) == [True, True], "without the guard's split the table fills the jaws"
    assert kept(low, off_support) == [False, True]
    assert not recheck(low, gripper, cloud, off_support, 0.2, 0, 5)[0].any()  # and the fingers in the table collide


def test_a_shelf_board_above_the_objects_is_not_their_support(gripper):
    # A z-up frame, the camera at its origin: a table 0.6 m below it with a thin box on it, and a shelf
    # board 0.3 m above the table that fills more of the view. The dominant plane is the board.
    table = grid([-0.3, -0.3, -0.601], [0.3, 0.3, -0.599], 8000)
    board = grid([-0.4, -0.4, -0.301], [0.4, 0.4, -0.299], 12000)
    box = grid([0.1 - 0.0075, -0.04, -0.6], [0.1 + 0.0075, 0.04, -0.5], 1500)
    cloud = np.concatenate([table, board, box])
    objects = np.arange(len(cloud)) >= len(table) + len(board)
    for up in (np.array([0.0, 0.0, 1.0]), None):
        dominant = estimate_support_plane(cloud, up)
        assert dominant.offset == pytest.approx(-0.3, abs=0.005), "the premise: the board is the dominant plane"
        support = support_beneath(dominant, cloud, objects)
        assert support.offset == pytest.approx(-0.6, abs=0.005) and support.source == dominant.source
        np.testing.assert_allclose(support.normal, dominant.normal)
        assert 0.3 < support.inlier_share < 0.5  # the table's share of the points
        grasp = _top_down_grasp([0.1, 0.0, -0.57])
        assert recheck(grasp, gripper, cloud, ~dominant.on_support(cloud), 0.2, 0, 5)[1].tolist() == [False], "under the board: no object"
        assert recheck(grasp, gripper, cloud, ~support.on_support(cloud), 0.2, 0, 5)[1].tolist() == [True]
    assert support_beneath(dominant, cloud, np.zeros(len(cloud), bool)) is dominant, "nothing found: the plane as it was"
    assert support_beneath(dominant, cloud[len(table) :], objects[len(table) :]) is NO_SUPPORT, "no band beneath the objects"


def test_objects_on_the_dominant_plane_keep_it():
    points = table_scene()
    plane = estimate_support_plane(points, camera_up(CAMERA))
    assert support_beneath(plane, points, np.arange(len(points)) >= 8000) is plane
    thin = to_camera(np.concatenate([grid([-0.4, -0.4, -0.002], [0.4, 0.4, 0.002], 8000), grid([0.0, 0.0, 0.0], [0.1, 0.1, 0.006], 500)]))
    flat = estimate_support_plane(thin, camera_up(CAMERA))
    assert support_beneath(flat, thin, np.arange(len(thin)) >= 8000) is flat, "a flat object lies within the support's band, not under it"
    assert support_beneath(NO_SUPPORT, points, np.ones(len(points), bool)) is NO_SUPPORT
