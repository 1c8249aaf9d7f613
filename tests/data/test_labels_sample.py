"""Labels of the committed sample views are consistent with the geometry they came from."""

import numpy as np
import pytest

from model.data.labels import GRASPABLE_SCORE, LabelConfig
from model.data.views import load_view
from model.geometry.frames import grasp_rotation, is_proper_rotation, transform_points


@pytest.fixture(scope="module")
def views(sample_paths):
    return [load_view(path) for path in sample_paths]


def test_every_graspable_point_has_its_grasp_within_5mm(views):
    for view in views:
        labels = view.labels
        assert labels.graspable.sum() > 100
        distance = np.linalg.norm(labels.grasp_point[labels.graspable] - view.points[labels.graspable], axis=1)
        assert distance.max() <= LabelConfig().mapping_radius + 1e-6
        assert np.all(np.isnan(labels.grasp_point[~labels.graspable]))


def test_graspable_points_are_object_points_with_good_proper_canonical_grasps(views):
    for view in views:
        labels = view.labels
        graspable = labels.graspable
        assert np.all(labels.semantic[graspable] == 1)
        assert np.all(labels.score[graspable] > GRASPABLE_SCORE)
        rotations = grasp_rotation(labels.approach[graspable], labels.closing[graspable])
        assert is_proper_rotation(rotations, atol=1e-5).all()
        np.testing.assert_allclose(rotations[:, :, 1], labels.closing[graspable], atol=1e-5)  # already orthogonal
        assert np.all(labels.closing[graspable][:, 0] >= -1e-6)  # canonical in the camera frame
        assert np.all((labels.width[graspable] > 0) & (labels.width[graspable] <= 0.1 + 1e-6))
        assert set(np.unique(labels.depth[graspable]).astype(float).round(3)) <= {0.01, 0.02, 0.03, 0.04}


def test_both_collision_classes_occur(views):
    colliding = np.concatenate([view.labels.collision[view.labels.graspable] for view in views])
    assert 0.05 < colliding.mean() < 0.95


def test_instances_match_the_noiseless_mask_and_the_object_poses(views):
    for view in views:
        labels = view.labels
        assert np.array_equal(labels.semantic, (labels.instance > 0).astype(np.uint8))
        np.testing.assert_array_equal(labels.instance, view.instance_image.reshape(-1)[view.pixels])
        assert set(np.unique(labels.instance)) <= set(range(len(view.object_names) + 1))
        # object points lie near their object's pose (within the 0.22 m object size limit)
        world = transform_points(view.camera_pose, view.points)
        for instance in np.unique(labels.instance[labels.instance > 0]):
            centre = view.object_poses[instance - 1][:3, 3]
            assert np.linalg.norm(world[labels.instance == instance] - centre, axis=1).max() < 0.25


def test_view_file_holds_what_evaluation_needs(views):
    view = views[0]
    assert view.points.shape == (20000, 3) and view.colors.shape == (20000, 3)
    assert view.depth_image.shape == (view.intrinsics.height, view.intrinsics.width)
    assert view.color_image.shape == (view.intrinsics.height, view.intrinsics.width, 3)
    assert view.object_poses.shape == (len(view.object_names), 4, 4)
    assert view.object_scales.shape == (len(view.object_names), 3)
    # the stored cloud is the back-projected depth image at the stored pixels (mm rounding)
    rows, cols = np.divmod(view.pixels.astype(np.int64), view.intrinsics.width)
    depth = view.depth_metres[rows, cols]
    np.testing.assert_allclose(view.points[:, 2], depth, atol=0.0006)
