import numpy as np
import pytest

from model.data.collision import CollisionMesh, collides_with_meshes
from model.geometry.boxes import below_plane, box_corners, points_in_gripper, points_in_gripper_local
from model.geometry.frames import random_rotations
from model.geometry.grasp import GraspSet
from tests.conftest import box_mesh


def _grasp_at(translation, width=0.04, depth=0.02, object_id=-1):
    # approach along -z (top-down), closing along x
    rotation = np.stack([[0, 0, -1.0], [1.0, 0, 0], np.cross([0, 0, -1.0], [1.0, 0, 0])], axis=1)
    return GraspSet([translation], [rotation], [width], [depth], [0.02], [1.0], [object_id])


def _mesh(size, centre):
    mesh = box_mesh(size, centre)
    return CollisionMesh(np.asarray(mesh.vertices), np.asarray(mesh.triangles), label=7)


def test_finger_inside_a_box_collides_and_beside_it_does_not(gripper):
    obstacle = _mesh([0.02, 0.02, 0.02], [0.0, 0.0, 0.0])
    # the +x finger (closing is +x) of a 4 cm grasp centred 2.5 cm left of the box sits inside it
    inside = _grasp_at([-0.025, 0.0, 0.0])
    # fingers straddle the box with 1 cm clearance each side: nothing touches
    straddle = _grasp_at([0.0, 0.0, 0.0], width=0.04)
    # far away beside it
    beside = _grasp_at([0.1, 0.0, 0.0])
    grasps = GraspSet.concatenate([inside, straddle, beside])
    np.testing.assert_array_equal(collides_with_meshes(grasps, gripper, [obstacle]), [True, False, False])


def test_palm_collides_when_the_grasp_goes_too_deep(gripper):
    obstacle = _mesh([0.02, 0.02, 0.02], [0.0, 0.0, 0.0])
    # Top-down: the palm spans 2-3 cm above t and the box top is at z = 0.01.
    clear = _grasp_at([0.0, 0.0, 0.0], width=0.04)  # palm at z 0.02-0.03
    deep = _grasp_at([0.0, 0.0, -0.015], width=0.04)  # palm at z 0.005-0.015 crosses the top
    grasps = GraspSet.concatenate([clear, deep])
    np.testing.assert_array_equal(collides_with_meshes(grasps, gripper, [obstacle]), [False, True])


def test_own_object_is_skipped_when_asked(gripper):
    obstacle = _mesh([0.02, 0.02, 0.02], [0.0, 0.0, 0.0])
    inside = _grasp_at([-0.025, 0.0, 0.0], object_id=7)
    assert collides_with_meshes(inside, gripper, [obstacle], skip_own_object=True).tolist() == [False]
    assert collides_with_meshes(inside, gripper, [obstacle], skip_own_object=False).tolist() == [True]


def test_table_plane(gripper):
    grasp = _grasp_at([0.0, 0.0, 0.02], depth=0.01)  # fingertips reach z = 0.01, box half height 0.01
    corners = box_corners(grasp, gripper)
    assert corners.shape == (1, 3, 8, 3)
    assert corners[..., 2].min() == pytest.approx(0.01)
    up = np.array([0, 0, 1.0])
    assert below_plane(grasp, gripper, up, 0.0).tolist() == [False]
    assert below_plane(grasp, gripper, up, 0.015).tolist() == [True]


def test_chunked_local_recheck_equals_the_full_cloud_check(gripper):
    rng = np.random.default_rng(3)
    points = rng.uniform(-0.2, 0.2, (3000, 3))
    count = 60
    grasps = GraspSet(
        rng.uniform(-0.15, 0.15, (count, 3)),
        random_rotations(rng, count),
        rng.uniform(0.02, 0.1, count),
        rng.uniform(0.01, 0.04, count),
        gripper.height,
        1.0,
        1,
    )
    reach = float(gripper.bounding_radius(np.array([gripper.max_width]), np.array([gripper.max_depth]))[0])
    collides, inner = points_in_gripper(grasps, gripper, points)
    local_collides, local_inner, local_held = points_in_gripper_local(grasps, gripper, points, reach, chunk=7)
    assert collides.any() and not collides.all()
    np.testing.assert_array_equal(local_collides, collides)
    np.testing.assert_array_equal(local_inner, inner)
    np.testing.assert_array_equal(local_held, inner)  # no subset: every point between the fingers counts
    upper = points[:, 2] > 0  # a subset: the held count is the full check's on those points alone
    _, subset_inner = points_in_gripper(grasps, gripper, points[upper])
    np.testing.assert_array_equal(points_in_gripper_local(grasps, gripper, points, reach, chunk=7, subset=upper)[2], subset_inner)
    assert 0 < subset_inner.sum() < inner.sum()
