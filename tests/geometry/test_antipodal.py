"""The antipodal sampler shared by the learning-free baseline and the planner's geometric fill."""

import numpy as np
import pytest

import model.geometry.antipodal as antipodal
from tests.conftest import box_surface

RNG = np.random.default_rng(0)


def test_a_thin_box_is_grasped_across_its_thin_side(gripper):
    """A 3 x 14 cm bar seen from above: the best grasp at its top face closes straight across the
    3 cm, opened to hold it; none closes along the 14 cm (the closing directions
    step by 30 degrees: the nearest to the length, 30 degrees off it, would be too wide)."""
    points, normals = box_surface([-0.015, -0.07, 0.49], [0.015, 0.07, 0.6])
    top = np.flatnonzero((np.abs(points[:, 2] - 0.49) < 1e-9) & (np.abs(points[:, 1]) < 0.04))
    grasps = antipodal.antipodal_grasps_at(points, normals, top[:20], gripper)
    assert len(grasps) > 0
    best = np.argmax(grasps.scores)
    assert abs(grasps.closings[best, 0]) > np.cos(np.radians(5.0))
    # The jaws open symmetrically about the seed: to the bar's farther side, plus the clearance.
    reach = 0.015 + abs(points[grasps.object_ids[best], 0])
    assert grasps.widths[best] == pytest.approx(2 * reach + 2 * antipodal.AntipodalConfig().clearance, abs=0.002)
    assert np.all(np.abs(grasps.closings[:, 1]) < np.cos(np.radians(25.0)))
    assert set(grasps.object_ids) <= set(top[:20].tolist())  # each grasp names its seed


def test_the_fill_s_neighbourhood_scoring_equals_the_whole_cloud_s_when_it_covers_the_reach(gripper, monkeypatch):
    """``antipodal_grasps_near`` scores each seed's candidates against its nearest points only; with
    enough of them to hold every point within the gripper's reach it accepts the same grasps with
    the same openings and scores as ``antipodal_grasps_at`` against the whole cloud; with too few
    it sees less of the cloud and accepts more (the planner's exact re-check follows)."""
    bar, bar_normals = box_surface([-0.015, -0.07, 0.49], [0.015, 0.07, 0.6])
    cube, cube_normals = box_surface([0.05, -0.02, 0.52], [0.09, 0.02, 0.6], 1500)
    points, normals = np.concatenate([bar, cube]), np.concatenate([bar_normals, cube_normals])
    seeds = np.sort(RNG.choice(len(points), 40, replace=False))
    whole = antipodal.antipodal_grasps_at(points, normals, seeds, gripper)
    monkeypatch.setattr(antipodal, "FILL_NEIGHBOURS", len(points))
    near = antipodal.antipodal_grasps_near(points, normals, seeds, gripper)
    key = lambda g: np.lexsort((g.depths, *np.round(g.rotations.reshape(-1, 9), 6).T, g.object_ids))  # noqa: E731
    whole, near = whole[key(whole)], near[key(near)]
    assert len(whole) > 0 and len(near) == len(whole)
    np.testing.assert_array_equal(near.object_ids, whole.object_ids)
    np.testing.assert_allclose(near.widths, whole.widths, atol=1e-6)
    np.testing.assert_allclose(near.scores, whole.scores, atol=1e-5)
    monkeypatch.setattr(antipodal, "FILL_NEIGHBOURS", 16)
    assert len(antipodal.antipodal_grasps_near(points, normals, seeds, gripper)) >= len(whole)


def test_voxel_average_is_the_mean_of_each_cube_s_points():
    """``voxel_average``: one centre per occupied cube, the mean of its points; each point's voxel
    and each voxel's member point agree."""
    from model.geometry.pointcloud import voxel_average

    points = RNG.uniform([-0.2, -0.1, 0.5], [0.2, 0.1, 0.6], (5000, 3))
    centres, inverse, member = voxel_average(points, 0.01)
    cells = np.floor(points / 0.01).astype(np.int64)
    assert len(centres) == len(np.unique(cells, axis=0))
    np.testing.assert_array_equal(np.floor(centres / 0.01).astype(np.int64), cells[member])  # a mean stays in its cube
    np.testing.assert_array_equal(inverse[member], np.arange(len(centres)))
    for voxel in (0, len(centres) // 2, len(centres) - 1):
        np.testing.assert_allclose(centres[voxel], points[inverse == voxel].mean(axis=0))
    empty = voxel_average(np.zeros((0, 3)), 0.01)
    assert [len(part) for part in empty] == [0, 0, 0] and empty[0].shape == (0, 3)
