"""Refinement against the observed surface, on hand-made clouds."""

from functools import cache

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from model.geometry.grasp import GraspSet
from model.pipeline.refine import RefineConfig, refine_grasps
from tests.conftest import box_surface

APPROACH, CLOSING = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])  # camera looking down +z at a table


def grasp_at(centre, closing=CLOSING, width=0.06, depth=0.02) -> GraspSet:
    rotation = np.stack([APPROACH, closing, np.cross(APPROACH, closing)], axis=-1)
    return GraspSet(np.asarray(centre, float)[None], rotation[None], width, depth, 0.02, 0.9, 1)


def _turned_about_the_approach(points, normals, degrees):
    """The rotation and the cloud turned by it about the approach axis through the grasp point (0, 0, 0.5)."""
    turn = Rotation.from_rotvec(np.radians(degrees) * APPROACH).as_matrix()
    return turn, (points - [0, 0, 0.5]) @ turn.T + [0, 0, 0.5], normals @ turn.T


def test_a_box_under_a_jaw_is_moved_between_the_jaws(gripper):
    # A 2.3 cm box from 1.5 to 3.8 cm along the closing axis: the network's 6 cm jaws (+-3 cm) sit on it.
    points, normals = box_surface([0.015, -0.04, 0.49], [0.038, 0.04, 0.6])
    result = refine_grasps(grasp_at([0.0, 0.0, 0.5]), points, normals, gripper)
    assert result.kept.tolist() == [True] and result.refined.tolist() == [True]
    refined = result.grasps
    centre, half = refined.translations[0][0], refined.widths[0] / 2
    clearance = RefineConfig().clearance / 2
    assert centre - half <= 0.015 - clearance + 1e-3 and centre + half >= 0.038 + clearance - 1e-3, "the box is between the jaws"
    assert refined.widths[0] == pytest.approx(0.06), "the network's opening was wide enough: it is kept"
    assert centre == pytest.approx(0.038 + clearance - 0.03, abs=0.002), "slid only as far as needed"
    assert result.quality[0] > 0.95
    np.testing.assert_allclose(np.sort(result.contacts[0][:, 0]), [0.015, 0.038], atol=0.004)


def test_a_box_wider_than_the_opening_widens_it(gripper):
    points, normals = box_surface([-0.04, -0.04, 0.49], [0.04, 0.04, 0.6])
    result = refine_grasps(grasp_at([0.005, 0.0, 0.5], width=0.07), points, normals, gripper)
    assert result.grasps.widths[0] == pytest.approx(0.08 + RefineConfig().clearance, abs=0.003)
    assert result.grasps.translations[0][0] == pytest.approx(0.0, abs=0.003)


def test_a_tilted_slab_turns_the_closing_axis_onto_its_normals(gripper):
    # A 2 cm slab standing on the table, turned 12 degrees about the approach from the grasp's closing axis.
    turn, points, normals = _turned_about_the_approach(*box_surface([-0.01, -0.05, 0.49], [0.01, 0.05, 0.6]), 12.0)
    search = RefineConfig(tilt_deg=8.0)  # the default turns, and tilts
    result = refine_grasps(grasp_at([0.0, 0.0, 0.5]), points, normals, gripper, search)
    closing = result.grasps.rotations[0][:, 1]
    assert np.degrees(np.arccos(min(1.0, abs(closing @ turn[:, 0])))) < 3.0, "the jaws close along the slab's normal"
    assert np.degrees(np.arccos(abs(CLOSING @ turn[:, 0]))) == pytest.approx(12.0)  # where the network's grasp closed
    assert result.quality[0] > 0.95


def test_a_side_counts_as_a_contact_only_within_the_facing_cone(gripper):
    # A 4 cm cube turned 45 degrees about the approach, the grasp not allowed to turn onto it: every
    # side meets the closing axis at 45 degrees, inside the 60 degree cone of facing 0.5 and outside
    # the 39 degree one of 0.78 (the friction cone at mu 0.8).
    _, points, normals = _turned_about_the_approach(*box_surface([-0.02, -0.02, 0.49], [0.02, 0.02, 0.6]), 45.0)
    wide, narrow = (
        refine_grasps(grasp_at([0.0, 0.0, 0.5]), points, normals, gripper, RefineConfig(turns_deg=(0.0,), facing=facing))
        for facing in (0.5, 0.78)
    )
    assert wide.quality[0] == pytest.approx(np.cos(np.radians(45.0)), abs=0.01)
    assert narrow.kept.tolist() == [True] and narrow.quality[0] == 0.0
    assert np.isnan(narrow.contacts[0]).all(), "no contact patch on either side"


def _seen_faces(points, normals, *outward):
    """The points of the faces whose outward normals are given: what one view of a box sees."""
    keep = np.zeros(len(points), bool)
    for normal in outward:
        keep |= np.all(np.isclose(normals, normal), axis=1)
    return points[keep], normals[keep]


def test_a_jaw_over_a_top_face_counts_as_a_side_that_does_not_fit(gripper):
    """A 9 x 9 x 3 cm slab on the table, its top and one side seen. A grasp across its rim, one jaw
    beside the side and the other over the top (the closing axis tilted 27 degrees toward the
    camera), closes on the top at a glancing angle: that jaw's side counts, at 0, so the figure
    halves. A 5 cm box seen the same way and grasped square keeps its one-sided figure: its far
    jaw's nearest points, the top's far edge, lie above the fingertips, beside the unseen side."""
    from model.geometry.frames import normalize

    slab = _seen_faces(*box_surface([-0.045, -0.045, 0.57], [0.045, 0.045, 0.6]), (0, 0, -1), (-1, 0, 0))
    approach, closing = normalize(np.array([0.5, 0.0, 1.0])), normalize(np.array([1.0, 0.0, -0.5]))
    rim = GraspSet([[-0.03, 0.0, 0.565]], np.stack([approach, closing, np.cross(approach, closing)], -1)[None], 0.06, 0.02, 0.02, 0.9, 1)
    counted, unseen = (refine_grasps(rim, *slab, gripper, RefineConfig(over_face=over)) for over in (True, False))
    assert counted.refined.tolist() == [True] and unseen.refined.tolist() == [True]
    assert unseen.quality[0] > 0.85 and counted.quality[0] == pytest.approx(unseen.quality[0] / 2)
    assert np.isnan(counted.contacts[0][1]).all(), "no patch on the top: the jaw is over it"
    box = _seen_faces(*box_surface([-0.025, -0.025, 0.57], [0.025, 0.025, 0.6], 600), (0, 0, -1), (-1, 0, 0))
    square = refine_grasps(grasp_at([0.0, 0.0, 0.57]), *box, gripper)
    assert square.quality[0] > 0.95 and np.isnan(square.contacts[0][1]).all()


def test_a_grasp_whose_refined_pose_collides_is_dropped(gripper):
    # An object wider than the gripper opens: whatever the pose, the fingers land inside it.
    points, normals = box_surface([-0.07, -0.07, 0.49], [0.07, 0.07, 0.6], 4000)
    small, small_normals = box_surface([0.3, -0.02, 0.49], [0.33, 0.02, 0.6])
    grasps = GraspSet.concatenate([grasp_at([0.0, 0.0, 0.5]), grasp_at([0.315, 0.0, 0.5])])
    for config in (RefineConfig(), RefineConfig(turns_deg=(-6.0, 0.0, 6.0), tilt_deg=8.0)):
        result = refine_grasps(grasps, np.concatenate([points, small]), np.concatenate([normals, small_normals]), gripper, config)
        assert result.kept.tolist() == [False, True] and len(result.grasps) == 1


def test_an_empty_closing_region_leaves_the_grasp_unchanged_and_marks_it(gripper):
    points, normals = box_surface([0.3, -0.02, 0.49], [0.33, 0.02, 0.6])
    original = grasp_at([-0.3, 0.0, 0.5])
    result = refine_grasps(original, points, normals, gripper)
    assert result.kept.tolist() == [True] and result.refined.tolist() == [False]
    np.testing.assert_array_equal(result.grasps.translations, original.translations)
    np.testing.assert_array_equal(result.grasps.rotations, original.rotations)
    assert np.isnan(result.quality[0]) and np.isnan(result.contacts[0]).all()
    assert len(refine_grasps(GraspSet.empty(), points, normals, gripper).grasps) == 0
    nothing = refine_grasps(original, np.zeros((0, 3)), np.zeros((0, 3)), gripper)  # every point was on the support
    assert nothing.kept.tolist() == [True] and nothing.refined.tolist() == [False] and np.isnan(nothing.quality[0])


def test_the_fit_ranks_the_grasps(gripper):
    # Two grasps on the same slab: one closing across its faces, one turned 45 degrees to them (beyond
    # the search's 12) with the better network score. The fit's quality squared reorders them.
    points, normals = box_surface([-0.01, -0.05, 0.49], [0.01, 0.05, 0.6])
    diagonal = np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0)
    grasps = GraspSet.concatenate([grasp_at([0.0, 0.0, 0.5]), grasp_at([0.0, 0.0, 0.5], closing=diagonal, width=0.09)])
    grasps.scores = np.array([0.7, 0.8])
    result = refine_grasps(grasps, points, normals, gripper)
    assert result.refined.all()
    np.testing.assert_allclose(result.grasps.scores, grasps.scores[result.kept] * result.quality**2)
    assert result.grasps.scores[0] > result.grasps.scores[-1], "the squarely closing grasp now ranks first"
    unranked = refine_grasps(grasps, points, normals, gripper, RefineConfig(quality_power=0.0))
    np.testing.assert_array_equal(unranked.grasps.scores, grasps.scores[unranked.kept])


def test_an_unrefined_grasp_ranks_last(gripper):
    points, normals = box_surface([0.3, -0.02, 0.49], [0.33, 0.02, 0.6])
    grasps = GraspSet.concatenate([grasp_at([-0.3, 0.0, 0.5]), grasp_at([0.315, 0.0, 0.5])])
    grasps.scores = np.array([0.9, 0.5])
    result = refine_grasps(grasps, points, normals, gripper)
    assert result.refined.tolist() == [False, True]
    assert result.grasps.scores[0] == 0.0 < result.grasps.scores[1], "nothing observed between its jaws: no evidence of a grasp"


def test_an_approach_family_turns_a_tilted_approach_onto_the_surface_normal(gripper):
    # A 2 cm slab seen from above; the network's approach is tilted 30 degrees from the top face's
    # inward normal (+z) about its height axis, so its jaws close 30 degrees off the slab's faces.
    points, normals = box_surface([-0.01, -0.05, 0.49], [0.01, 0.05, 0.6])
    tilt = np.radians(30.0)
    approach, closing = np.array([np.sin(tilt), 0.0, np.cos(tilt)]), np.array([np.cos(tilt), 0.0, -np.sin(tilt)])
    tilted = GraspSet(
        np.array([[0.0, 0.0, 0.49]]), np.stack([approach, closing, np.cross(approach, closing)], axis=-1)[None], 0.06, 0.02, 0.02, 0.9, 1
    )
    families = refine_grasps(tilted, points, normals, gripper, RefineConfig(approach_families=(0.0, 1.0)))
    assert families.refined.tolist() == [True]
    assert np.degrees(np.arccos(families.grasps.rotations[0][:, 0] @ APPROACH)) < 3.0, "the approach is the inward normal"
    assert abs(families.grasps.rotations[0][:, 1] @ CLOSING) > np.cos(np.radians(3.0)), "the jaws close across the slab"
    assert families.quality[0] > 0.95
    alone = refine_grasps(tilted, points, normals, gripper)  # the network's approach family only: turns about it
    assert len(alone.grasps) == 0 or np.degrees(np.arccos(alone.grasps.rotations[0][:, 0] @ APPROACH)) == pytest.approx(30.0, abs=0.5)


@cache
def bar_and_cube():
    """The points and normals of ``bar_and_cube_planner``'s scene: a bar 14 cm long and a 3 cm cube 20 cm beside it.
    Drawn once, read-only: ``box_surface`` draws new points at each call, and a test that checks
    the planner's grasps against the cloud must see the planner's cloud, whatever ran before it."""
    parts = box_surface([-0.015, -0.07, 0.49], [0.015, 0.07, 0.6], 3000), box_surface([0.2, -0.015, 0.49], [0.23, 0.015, 0.6])
    for array in (array for part in parts for array in part):
        array.setflags(write=False)
    return parts


def bar_and_cube_planner(gripper, bar_probability: float = 1.0, found: bool = True):
    """A 14 cm bar and a 3 cm cube, and a stand-in network whose candidates are their top faces,
    approached from above and closing along y (along the bar, too long for the 10 cm opening):
    ``plan(**options)`` runs the planner's stages after the forward on them. Below 1,
    ``bar_probability`` is the bar's object probability, and the network finds the cube only;
    not ``found``, it finds no foreground point at all."""
    import torch

    from model.geometry.pointcloud import Cloud
    from model.net.network import SSCLNet
    from model.pipeline.planner import GraspPlanner, NetworkOutput, PlannerOptions

    (bar, bar_normals), (cube, cube_normals) = bar_and_cube()
    points = np.concatenate([bar, cube]).astype(np.float32)
    count = len(points)
    top = np.abs(points[:, 2] - 0.49) < 1e-6
    probability = np.ones(count, np.float32)
    if bar_probability < 1.0:
        probability[: len(bar)] = bar_probability
        top[: len(bar)] = False
    top &= found
    output = NetworkOutput(
        foreground=top,
        embedding=None,
        graspable=np.ones(count, np.float32),
        approach=np.tile(APPROACH, (count, 1)).astype(np.float32),
        closing=np.tile([0.0, 1.0, 0.0], (count, 1)).astype(np.float32),
        width=np.full(count, 0.06, np.float32),
        depth=np.full(count, 0.02, np.float32),
        score=np.ones(count, np.float32),
        collision_free=np.ones(count, np.float32),
        object_probability=probability,
    )
    torch.manual_seed(0)
    planner = GraspPlanner(SSCLNet(), gripper)
    cloud = Cloud(points, np.zeros((count, 3), np.uint8), np.full(count, -1))
    normals = np.concatenate([bar_normals, cube_normals])

    def plan(**options):
        return planner.finish(
            cloud, output, PlannerOptions(max_grasps=100, graspable_threshold=0.0, collision_threshold=0.0, **options), normals=normals
        )

    return plan


def test_a_view_short_of_grasps_is_filled_crosswise_below_the_networks_own(gripper):
    """PlannerOptions.crosswise_fill (on by default), on ``bar_and_cube_planner``'s scene. Alone,
    the planner finds the cube's grasps only; filled, the same candidates turned 90 degrees about
    the approach hold the bar too, ranked below every grasp of the network's own."""
    planned = bar_and_cube_planner(gripper)
    on_bar = lambda grasps: np.abs(grasps.translations[:, 0]) < 0.1  # noqa: E731
    along_y = lambda grasps: np.abs(grasps.closings[:, 1]) > np.cos(np.radians(15.0))  # noqa: E731
    result = planned(geometric_fill=False)  # the fill after this one: its own test
    alone, filled = planned(crosswise_fill=False, geometric_fill=False), result.grasps
    assert not alone.crosswise.any()
    alone = alone.grasps
    assert len(alone) > 0 and not on_bar(alone).any() and along_y(alone).all()
    assert on_bar(filled).any() and not along_y(filled[on_bar(filled)]).any(), "the bar is held across its 3 cm"
    turned = ~along_y(filled)
    assert turned.any() and filled.scores[turned].max() <= filled.scores[~turned].min()
    np.testing.assert_array_equal(result.crosswise, turned)  # each filled grasp flagged, and only those
    np.testing.assert_array_equal(np.sort(filled.scores[~turned]), np.sort(alone.scores))
    assert np.allclose(np.linalg.det(filled.rotations), 1.0)


def test_a_view_still_short_is_filled_by_antipodal_grasps_on_likely_object_points(gripper):
    """PlannerOptions.geometric_fill (on by default), on ``bar_and_cube_planner``'s scene with the
    network finding the cube only. Where the segmentation calls the bar likely object (0.6, below
    its threshold), antipodal grasps hold it (across its 3 cm, never along it), flagged, of no instance (0), without
    network probabilities and ranked below every grasp of the network's own, whose list is
    unchanged; where it calls the bar background (0.1), none is on the bar; off, none at all."""
    on_bar = lambda grasps: np.abs(grasps.translations[:, 0]) < 0.1  # noqa: E731
    likely = bar_and_cube_planner(gripper, bar_probability=0.6)
    alone = likely(crosswise_fill=False, geometric_fill=False)
    result = likely(crosswise_fill=False, geometric_fill=True)
    assert len(alone.grasps) > 0 and not on_bar(alone.grasps).any() and alone.geometric is not None and not alone.geometric.any()
    filled = result.grasps[result.geometric]
    bar = filled[on_bar(filled)]  # the fill seeds anywhere: the cube's other faces get some too
    assert len(bar) > 0 and np.all(bar.object_ids == 0)
    assert np.any(np.abs(bar.closings[:, 0]) > np.cos(np.radians(5.0))), "straight across the bar's 3 cm"
    assert np.all(np.abs(bar.closings[:, 1]) < np.cos(np.radians(25.0))), "none along its 14 cm"
    assert np.all(result.graspable[result.geometric] == 0) and np.all(result.collision_free[result.geometric] == 0)
    own = result.grasps[~result.geometric]
    assert filled.scores.max() <= own.scores.min()
    np.testing.assert_array_equal(own.translations, alone.grasps.translations)
    background = bar_and_cube_planner(gripper, bar_probability=0.1)(crosswise_fill=False, geometric_fill=True)
    assert not on_bar(background.grasps).any()


def test_a_view_where_the_network_finds_no_object_gets_the_geometric_fill_alone(gripper):
    """No foreground point, but points the segmentation calls likely object (the bar at 0.6, the
    cube at 1, both below a threshold that left none): the last pass's geometric fill holds them,
    every grasp flagged, of no instance and below the operating point; with the fill off, none and
    the reason."""
    planned = bar_and_cube_planner(gripper, bar_probability=0.6, found=False)
    result = planned()
    assert len(result.grasps) > 0 and result.geometric.all() and result.below_operating_point and result.reason is None
    assert result.instances == [] and np.all(result.grasps.object_ids == 0)
    on_bar = np.abs(result.grasps.translations[:, 0]) < 0.1
    assert on_bar.any() and (~on_bar).any(), "both objects held"
    off = planned(geometric_fill=False)
    assert len(off.grasps) == 0 and off.reason == "no object found in the cloud"


def test_a_target_querys_fill_holds_its_target_only(gripper):
    """options.target_instance with the geometric fill, on ``bar_and_cube_planner``'s scene with
    the network finding the cube only: the whole scene's fill holds the bar (of no instance), the
    cube's query gets the cube's grasps only, its fill's among them."""
    planned = bar_and_cube_planner(gripper, bar_probability=0.6)
    scene = planned(crosswise_fill=False)
    assert np.any(scene.grasps.object_ids == 0), "the scene's fill holds the bar, which no instance covers"
    cube = scene.instances[0].id
    target = planned(crosswise_fill=False, target_instance=cube)
    assert len(target.grasps) > 0 and target.geometric.any() and np.all(target.grasps.object_ids == cube)
    assert np.all(target.grasps.translations[:, 0] > 0.19), "on the cube"


def test_fills_rank_below_every_grasp_that_scores_and_above_those_that_score_0():
    """``lowest_score``, the factor of a fill's scores: the least positive score of the grasps so
    far, so that a network grasp whose fit found no contact patch (quality 0, score 0) does not
    scale every fill to 0 and erase their order; 1 when nothing scores above 0."""
    from model.pipeline.planner import Selection, lowest_score

    def selection(*scores):
        count = len(scores)
        grasps = GraspSet(np.zeros((count, 3)), np.tile(np.eye(3), (count, 1, 1)), 0.05, 0.02, 0.02, np.array(scores, float), 1)
        return Selection(grasps, np.ones(count, np.float32), np.ones(count, np.float32))

    assert lowest_score(selection(0.5, 0.2, 0.0)) == pytest.approx(0.2)
    assert lowest_score(selection(0.0, 0.0)) == 1.0 and lowest_score(selection()) == 1.0
    fills = np.array([0.9, 0.6, 0.3]) * lowest_score(selection(0.5, 0.2, 0.0))
    assert np.all(np.diff(fills) < 0) and fills.min() > 0.0 and fills.max() <= 0.2


def test_a_fill_with_no_likely_object_point_leaves_the_networks_grasps_and_their_fits(gripper):
    """The geometric fill with nothing to seed from (no point more likely object than
    ``fill_probability``): an empty fill, not an error, and the network's grasps as they were,
    their refined contacts and qualities kept."""
    planned = bar_and_cube_planner(gripper, bar_probability=0.6)
    alone = planned(crosswise_fill=False, geometric_fill=False)
    result = planned(crosswise_fill=False, geometric_fill=True, fill_probability=1.0)
    assert 0 < len(result.grasps) < 100 and not result.geometric.any()
    np.testing.assert_array_equal(result.grasps.translations, alone.grasps.translations)
    assert result.contacts is not None and result.quality is not None
    np.testing.assert_array_equal(result.quality, alone.quality)


def test_a_collision_gripper_that_sweeps_more_refuses_what_its_fingers_would_enter(gripper):
    """PlannerOptions.collision_gripper, on ``bar_and_cube_planner``'s scene: the network's gripper
    holds the cube, whose grasp stands 21 cm from the bar along the grasp's height axis. Boxes
    30 cm tall along that axis stay clear of the bar and keep the grasp; boxes 50 cm tall reach the
    bar, and the re-check with them refuses it. Named as the planner's own, the same grasps."""
    from dataclasses import replace

    from model.geometry.boxes import points_in_gripper_local
    from model.pipeline.planner import gripper_reach

    planned = bar_and_cube_planner(gripper, bar_probability=0.6)  # the network finds the cube only
    plain = dict(crosswise_fill=False, geometric_fill=False)
    own = planned(**plain).grasps
    assert len(own) > 0 and np.all(own.translations[:, 0] > 0.19), "the cube's grasps"
    np.testing.assert_array_equal(planned(collision_gripper=gripper, **plain).grasps.translations, own.translations)
    points = np.concatenate([cloud for cloud, _ in bar_and_cube()])
    for height, refused in ((0.3, False), (0.5, True)):
        tall = replace(gripper, name="tall", height=height)
        assert points_in_gripper_local(own, tall, points, gripper_reach(tall))[0].all() == refused
        checked = planned(collision_gripper=tall, **plain).grasps
        assert len(checked) == (0 if refused else len(own)), height


def test_when_the_recheck_refuses_every_candidate_the_fills_still_run(gripper):
    """The planner's last pass, below the operating point, fills even when none of the network's
    candidates passes: on ``bar_and_cube_planner``'s scene with the network finding the cube only,
    boxes 50 cm tall refuse every grasp of the network's, at the operating point and below it.
    Turned crosswise, the cube's candidates stand their tall fingers beside the cube, clear of
    the bar, and antipodal grasps join them: grasps, each flagged as a fill, where the planner
    used to answer none."""
    from dataclasses import replace

    from model.geometry.boxes import points_in_gripper_local
    from model.pipeline.planner import gripper_reach

    planned = bar_and_cube_planner(gripper, bar_probability=0.6)
    tall = replace(gripper, name="tall", height=0.5)
    unfilled = planned(collision_gripper=tall, crosswise_fill=False, geometric_fill=False)
    assert len(unfilled.grasps) == 0 and unfilled.reason == "no candidate grasp passes the gripper re-check"
    filled = planned(collision_gripper=tall)
    assert len(filled.grasps) > 0 and filled.reason is None and filled.below_operating_point
    assert filled.crosswise.any() and filled.geometric.any()
    np.testing.assert_array_equal(filled.crosswise | filled.geometric, np.ones(len(filled.grasps), bool))
    assert filled.grasps.scores[filled.geometric].max() <= filled.grasps.scores[filled.crosswise].min()
    collides = points_in_gripper_local(filled.grasps, tall, np.concatenate([cloud for cloud, _ in bar_and_cube()]), gripper_reach(tall))[0]
    assert not collides.any(), "every fill passed the tall boxes' re-check"


def test_distinct_grasps_are_apart_by_the_distance_or_the_angle(gripper):
    """PlannerOptions.distinct_distance (3 cm by default): after the fit and the re-check, no two
    grasps of an instance are within 3 cm and 30 degrees of each other; at 0 many are."""
    from model.pipeline.nms import rotation_distance

    planned = bar_and_cube_planner(gripper)

    def close_pairs(grasps, distance):
        near = np.linalg.norm(grasps.translations[:, None] - grasps.translations[None], axis=-1) < distance
        near &= rotation_distance(grasps.rotations, grasps.rotations) < np.radians(30.0)
        near &= grasps.object_ids[:, None] == grasps.object_ids[None]
        return int(np.triu(near, 1).sum())

    plain, spread = planned(distinct_distance=0.0).grasps, planned().grasps
    assert close_pairs(plain, 0.03) > 0 and close_pairs(spread, 0.03) == 0
    assert len(spread) > 0 and set(np.unique(spread.object_ids)) == set(np.unique(plain.object_ids)), "every object keeps grasps"
