import numpy as np
import pytest

from model.geometry.frames import random_rotations
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry, load_gripper


def _random_grasps(count=20, seed=0):
    rng = np.random.default_rng(seed)
    return GraspSet(
        translations=rng.normal(size=(count, 3)),
        rotations=random_rotations(rng, count),
        widths=rng.uniform(0.01, 0.1, count),
        depths=rng.choice([0.01, 0.02, 0.03, 0.04], count),
        heights=0.02,
        scores=rng.uniform(0, 1, count),
        object_ids=rng.integers(0, 5, count),
    )


def test_graspnet_rows_follow_the_17_float_layout_and_round_trip():
    grasps = _random_grasps()
    rows = grasps.to_graspnet_array()
    assert rows.shape == (20, 17)
    np.testing.assert_allclose(rows[:, 0], grasps.scores)
    np.testing.assert_allclose(rows[:, 1], grasps.widths)
    np.testing.assert_allclose(rows[:, 2], grasps.heights)
    np.testing.assert_allclose(rows[:, 3], grasps.depths)
    np.testing.assert_allclose(rows[:, 4:13].reshape(-1, 3, 3), grasps.rotations)  # row-major
    np.testing.assert_allclose(rows[:, 13:16], grasps.translations)
    back = GraspSet.from_graspnet_array(rows)
    np.testing.assert_array_equal(back.object_ids, grasps.object_ids)
    np.testing.assert_allclose(back.rotations, grasps.rotations)
    with pytest.raises(ValueError, match="17"):
        GraspSet.from_graspnet_array(np.zeros((3, 16)))


def test_transform_and_fingertips():
    grasps = _random_grasps()
    shift = np.eye(4)
    shift[:3, 3] = [1.0, 2.0, 3.0]
    moved = grasps.transformed(shift)
    np.testing.assert_allclose(moved.translations, grasps.translations + [1, 2, 3])
    np.testing.assert_allclose(grasps.fingertip_centres, grasps.translations + grasps.depths[:, None] * grasps.approaches)


def test_gripper_yaml_and_validation(tmp_path):
    gripper = load_gripper()
    assert (gripper.max_width, gripper.finger_width, gripper.height, gripper.base_depth) == (0.10, 0.01, 0.02, 0.02)
    assert (gripper.min_depth, gripper.max_depth) == (0.01, 0.04)
    other = tmp_path / "g.yaml"
    other.write_text("name: wide\nmax_width: 0.2\nfinger_width: 0.01\nheight: 0.02\nbase_depth: 0.02\nmin_depth: 0.01\nmax_depth: 0.05\n")
    assert GripperGeometry.from_yaml(other).max_width == 0.2
    other.write_text("name: bad\nmax_width: -1\nfinger_width: 0.01\nheight: 0.02\nbase_depth: 0.02\nmin_depth: 0.01\nmax_depth: 0.05\n")
    with pytest.raises(ValueError, match="max_width"):
        GripperGeometry.from_yaml(other)


def test_gripper_boxes_match_graspnet_layout(gripper):
    centres, sizes = gripper.box_frames(np.array([0.06]), np.array([0.03]))
    # fingers span x in [-base_depth, depth], y in +-[w/2, w/2 + finger_width]
    for box, sign in ((0, -1), (1, 1)):
        lower = centres[0, box] - sizes[0, box] / 2
        upper = centres[0, box] + sizes[0, box] / 2
        np.testing.assert_allclose([lower[0], upper[0]], [-0.02, 0.03])
        np.testing.assert_allclose(sorted([sign * lower[1], sign * upper[1]]), [0.03, 0.04])
        np.testing.assert_allclose([lower[2], upper[2]], [-0.01, 0.01])
    palm_lower = centres[0, 2] - sizes[0, 2] / 2
    palm_upper = centres[0, 2] + sizes[0, 2] / 2
    np.testing.assert_allclose([palm_lower[0], palm_upper[0]], [-0.03, -0.02])
    np.testing.assert_allclose([palm_lower[1], palm_upper[1]], [-0.04, 0.04])
