"""The world figures: grasps on an object or beside it, and background labelled object."""

import numpy as np

from model.evaluation.world_figures import background_as_object, object_points, on_object_share, summary
from model.geometry.grasp import GraspSet
from model.net.checkpoint import load_network
from model.pipeline.planner import GraspPlanner


def _grasps(centres, scores):
    approach, closing = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    rotation = np.stack([approach, closing, np.cross(approach, closing)], axis=-1)
    count = len(centres)
    return GraspSet(np.asarray(centres, float), np.stack([rotation] * count), 0.06, 0.02, 0.02, np.asarray(scores, float), -1)


def test_a_grasp_counts_only_with_an_object_point_between_its_jaws(gripper):
    rng = np.random.default_rng(0)
    box = rng.uniform(-0.015, 0.015, (500, 3)) + [0.0, 0.0, 0.5]
    grasps = _grasps([[0.0, 0.0, 0.5], [0.3, 0.0, 0.5], [0.0, 0.3, 0.5]], [0.9, 0.8, 0.1])
    assert on_object_share(grasps, box, gripper) == np.float64(1 / 3)
    assert on_object_share(grasps, box, gripper, top_k=1) == 1.0  # the best one is on the box
    assert on_object_share(grasps[np.array([1, 2])], box, gripper) == 0.0
    assert np.isnan(on_object_share(GraspSet.empty(), box, gripper))


def test_figures_of_a_sample_view(view, weights, gripper):
    points = object_points(view)
    assert 0 < len(points) < len(view.depth_image.reshape(-1))
    share = background_as_object(GraspPlanner(load_network(weights), gripper), view)
    assert 0.0 <= share <= 1.0
    rows = [
        {"method": "sscl", "split": "seen", "view": "a", "top50_on_object": "0.5", "background_as_object": str(share)},
        {"method": "geometric", "split": "seen", "view": "a", "top50_on_object": "1.0", "background_as_object": "nan"},
    ]
    table = "\n".join(summary(rows))
    assert "| geometric | seen | 1 | 100.0 % | - |" in table and "| sscl | seen | 1 | 50.0 % |" in table


def test_grasps_on_no_object_by_kind_of_scene(tmp_path, sample_paths, view, gripper):
    """One sample view as a bin scene with a pedestal: of its two saved grasps the one on an object
    counts, the other's height is its centre's world z."""
    import json
    import shutil

    from model.evaluation.ap.benchmark import prediction_path, select_views
    from model.evaluation.world_figures import by_scene_parts

    views = tmp_path / "wild"
    views.mkdir()
    path = views / sample_paths[0].name
    shutil.copy(sample_paths[0], path)
    world = {"name": "wild", "kind": "bin", "parts": ["table", "floor", "bin_floor", "bin_wall", "pedestal"]}
    (views / f"scene_{int(view.scene_index):06d}.json").write_text(json.dumps({"world": world}))
    on_object = object_points(view).mean(axis=0)
    away = on_object + [0.0, 0.5, 0.0]  # half a metre beside the objects, nothing between the jaws
    saved = prediction_path(tmp_path / "out", "m", "wild", path)
    saved.parent.mkdir(parents=True)
    np.save(saved, _grasps([on_object, away], [0.9, 0.8]).to_graspnet_array())
    [row] = by_scene_parts(tmp_path / "out", [select_views(views, "wild", 1, 1)], "m", gripper)
    assert row["scene"] == "bin: bin_wall, pedestal" and row["views"] == 1 and row["off_object"] == 1
    assert row["on_object"] == 0.5
    expected = (view.camera_pose @ np.append(away, 1.0))[2]
    assert abs(row["height_median"] - expected) < 1e-6


def test_the_sheet_audit_counts_the_best_grasps_by_where_they_land(sample_paths, gripper, monkeypatch):
    """On a sample view (objects on a table, no sheet among them) every best grasp is counted; with
    every instance taken for a sheet, every grasp on an object is on one."""
    from model.evaluation import world_figures
    from model.evaluation.peers.sscl import calibrated_planner
    from model.net.checkpoint import BUNDLED_WEIGHTS

    planner = calibrated_planner(gripper, BUNDLED_WEIGHTS)
    plain = world_figures.sheet_audit(planner, sample_paths[:1])
    assert 0 < plain["grasps"] <= world_figures.TOP_K and plain["on_object_sheet"] == 0.0
    monkeypatch.setattr(world_figures, "upright_sheets", lambda instances, points, up: np.arange(instances.max() + 1) > 0)
    marked = world_figures.sheet_audit(planner, sample_paths[:1])
    assert marked["grasps"] == plain["grasps"] and marked["on_object_sheet"] == 1.0
