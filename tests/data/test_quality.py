"""Force closure on a box: the friction-cone test decides, at the friction level it should."""

import numpy as np
import pytest

from model.data.annotate import AnnotationConfig, annotate_mesh
from model.data.collision import CollisionMesh, collides_with_meshes
from model.data.quality import find_jaw_contacts, minimum_friction, raycasting_scene, score_from_friction
from tests.conftest import box_mesh


def _tilted_closing(degrees):
    angle = np.radians(degrees)
    return np.array([[np.cos(angle), 0.0, np.sin(angle)]])


def _mu_min(degrees):
    scene = raycasting_scene(box_mesh(0.04))
    closing = _tilted_closing(degrees)
    contacts = find_jaw_contacts(scene, np.zeros((1, 3)), closing, reach=0.06)
    assert contacts.valid[0]
    # the jaws touch the two x faces of the box
    np.testing.assert_allclose(contacts.positive_normal[0], [1, 0, 0], atol=1e-6)
    np.testing.assert_allclose(contacts.negative_normal[0], [-1, 0, 0], atol=1e-6)
    return minimum_friction(closing, contacts.positive_normal, contacts.negative_normal)[0]


def test_grasp_tilted_8_degrees_force_closes_at_mu_0_2():
    # tan(8 deg) = 0.14 < 0.2 but > 0.1
    assert _mu_min(8.0) == pytest.approx(0.2)
    assert score_from_friction(np.array([0.2]))[0] == pytest.approx(0.9)


def test_grasp_tilted_15_degrees_does_not_force_close_at_mu_0_2():
    # tan(15 deg) = 0.27: outside the mu = 0.2 cone (11.3 deg), inside mu = 0.3 (16.7 deg)
    mu = _mu_min(15.0)
    assert mu > 0.2
    assert mu == pytest.approx(0.3)


def test_grasp_that_never_force_closes_scores_zero():
    normals_pos = np.array([[0.0, 0.0, 1.0]])  # surfaces parallel to the closing direction
    mu = minimum_friction(np.array([[1.0, 0, 0]]), normals_pos, -normals_pos)
    assert np.isinf(mu[0])
    assert score_from_friction(mu)[0] == 0.0


def test_jaw_line_missing_the_object_is_invalid():
    scene = raycasting_scene(box_mesh(0.04))
    contacts = find_jaw_contacts(scene, np.array([[0.0, 0.0, 0.1]]), np.array([[1.0, 0, 0]]), reach=0.06)
    assert not contacts.valid[0]


def test_annotating_a_box_gives_valid_self_collision_free_grasps(gripper):
    mesh = box_mesh([0.05, 0.03, 0.06])
    grasps = annotate_mesh(mesh, gripper, AnnotationConfig(surface_points=150))
    assert len(grasps) > 500
    assert np.all((grasps.scores > 0) & (grasps.scores <= 1.0 + 1e-9))
    assert np.all(grasps.widths <= gripper.max_width)
    assert np.all(grasps.closings[:, 0] >= 0)  # canonical
    # every jaw line (through the fingertip centre along v_C) crosses the box: slab test
    half = np.array([0.025, 0.015, 0.03])
    with np.errstate(divide="ignore"):
        near = (-half - grasps.fingertip_centres) / grasps.closings
        far = (half - grasps.fingertip_centres) / grasps.closings
    entry = np.minimum(near, far).max(axis=1)
    exit_ = np.maximum(near, far).min(axis=1)
    assert np.all(entry <= exit_)
    # and the opening holds the whole crossing: width/2 >= each contact's distance from the centre
    assert np.all(grasps.widths / 2 >= np.maximum(np.abs(entry), np.abs(exit_)) - 1e-6)
    own = CollisionMesh(np.asarray(mesh.vertices), np.asarray(mesh.triangles))
    assert not collides_with_meshes(grasps, gripper, [own], skip_own_object=False).any()
    # face-aligned box grasps close at the lowest friction level
    assert grasps.scores.max() == pytest.approx(1.0)


def test_object_too_large_for_the_gripper_has_no_grasp(gripper):
    grasps = annotate_mesh(box_mesh(0.3), gripper, AnnotationConfig(surface_points=100))
    assert len(grasps) == 0
