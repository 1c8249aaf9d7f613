"""Inference stages with real geometry, and the pipeline's handling of bad input."""

import os
from pathlib import Path

import numpy as np
import pytest
import torch
from sklearn.cluster import MeanShift
from sklearn.metrics import adjusted_rand_score

from model.data.views import load_view
from model.geometry.boxes import points_in_gripper
from model.geometry.camera import Intrinsics
from model.geometry.frames import random_rotations
from model.geometry.grasp import GraspSet
from model.geometry.support import NO_SUPPORT, SupportPlane
from model.net.network import SSCLNet
from model.pipeline.clustering import instance_space, mean_shift
from model.pipeline.nms import pose_nms, pose_nms_reference
from model.pipeline.observation import InvalidObservation, Observation, Workspace
from model.pipeline.planner import (
    SHEET_MIN_POINTS,
    GraspPlanner,
    PlannerOptions,
    foreground_mask,
    instance_confidence,
    instance_height_factor,
    instance_sheet_factor,
    top_k,
    upright_sheets,
)

TOP_DOWN = np.stack([[0, 0, -1.0], [1.0, 0, 0], [0, -1.0, 0]], axis=1)  # approach -z, closing +x

ROOT = Path(__file__).resolve().parents[2]


def _about_approach(rotation, angle):
    """``rotation`` turned by ``angle`` about its own approach (x) axis."""
    turn = np.array([[1, 0, 0], [0, np.cos(angle), -np.sin(angle)], [0, np.sin(angle), np.cos(angle)]])
    return rotation @ turn


def test_nms_hand_worked_case():
    rotations = [
        TOP_DOWN,  # A: best
        TOP_DOWN,  # B: 5 mm from A, same rotation -> suppressed by A
        _about_approach(TOP_DOWN, np.radians(45)),  # C: 5 mm from A but 45 deg apart -> kept
        _about_approach(TOP_DOWN, np.pi),  # D: A's closing-flipped twin 3 mm away -> suppressed
        TOP_DOWN,  # E: 2 cm from A -> kept
        TOP_DOWN,  # F: at A, but another instance -> kept
        _about_approach(TOP_DOWN, np.radians(50)),  # G: 4 mm from C, 5 deg from it -> suppressed by C
    ]
    translations = [[0, 0, 0], [0.005, 0, 0], [0, 0.005, 0], [0.003, 0, 0], [0.02, 0, 0], [0, 0, 0], [0, 0.009, 0]]
    grasps = GraspSet(translations, rotations, 0.05, 0.02, 0.02, [0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3], [1, 1, 1, 1, 1, 2, 1])
    expected = [0, 2, 4, 5]
    assert pose_nms(grasps).tolist() == expected
    assert pose_nms_reference(grasps).tolist() == expected


def test_nms_matches_the_reference_loop_on_random_grasps():
    rng = np.random.default_rng(0)
    count = 300
    grasps = GraspSet(
        rng.uniform(-0.02, 0.02, (count, 3)),
        random_rotations(rng, count),
        0.05,
        0.02,
        0.02,
        rng.uniform(0, 1, count),
        rng.integers(1, 4, count),
    )
    np.testing.assert_array_equal(pose_nms(grasps, 0.01, np.radians(60)), pose_nms_reference(grasps, 0.01, np.radians(60)))


def test_top_k_per_instance_and_overall():
    grasps = GraspSet(
        np.zeros((6, 3)), np.broadcast_to(np.eye(3), (6, 3, 3)), 0.05, 0.02, 0.02, [0.9, 0.8, 0.7, 0.6, 0.5, 0.4], [1, 1, 1, 2, 2, 3]
    )
    assert top_k(grasps, 2, 10).tolist() == [0, 1, 3, 4, 5]
    assert top_k(grasps, 2, 3).tolist() == [0, 1, 3]


def test_instance_confidence_is_each_instance_mean_object_probability():
    labels = np.array([0, 1, 1, 2, 2, 2, 0])
    probability = np.array([0.3, 0.9, 0.95, 0.99, 0.97, 0.98, 0.6])
    np.testing.assert_allclose(instance_confidence(labels, probability), [0.0, 0.925, 0.925, 0.98, 0.98, 0.98, 0.0])


def test_an_instance_high_above_the_support_ranks_lower_by_its_median_height():
    """instance_height_factor: 1 up to the limit, then e^-1 per 5 cm of median height past it; the
    median, so a tall object's few high points do not count; background and limit 0 are untouched."""
    labels = np.array([0, 1, 1, 1, 2, 2, 2])
    heights = np.array([0.5, 0.02, 0.04, 0.40, 0.25, 0.30, 0.35])  # instance 1: median 4 cm; instance 2: 30 cm
    np.testing.assert_allclose(instance_height_factor(labels, heights, 0.10), [1, 1, 1, 1, *[np.exp(-4.0)] * 3])
    np.testing.assert_allclose(instance_height_factor(labels, heights, 0.0), np.ones(7))
    np.testing.assert_allclose(instance_height_factor(np.zeros(3, int), heights[:3], 0.1), np.ones(3))


def _sheet_scene(up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Four instances over a support of normal ``up`` (world z turned to ``up``): 1, a thin upright
    wall; 2, a box's top seen from above; 3, a box's top and one side (a body); 4, a thin board
    lying flat; and background (0) that is itself a wall."""
    rng = np.random.default_rng(0)
    n = 200
    wall = np.c_[rng.uniform(0, 0.10, n), rng.normal(0, 0.002, n), rng.uniform(0, 0.08, n)]
    top = np.c_[rng.uniform(0, 0.06, n), rng.uniform(0, 0.04, n), rng.normal(0.05, 0.002, n)]
    side = np.c_[rng.uniform(0, 0.06, n), rng.normal(0, 0.002, n), rng.uniform(0, 0.05, n)]
    board = np.c_[rng.uniform(0, 0.12, n), rng.uniform(0, 0.10, n), rng.normal(0.3, 0.002, n)]
    points = np.concatenate([wall, wall + [0, 0.3, 0], top, np.concatenate([top[: n // 2], side[: n // 2]]), board])
    labels = np.repeat([1, 0, 2, 3, 4], n)
    z = np.asarray(up, float) / np.linalg.norm(up)
    x = np.cross(z, [0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.cross(z, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    frame = np.stack([x, np.cross(z, x), z], axis=1)  # world -> these coordinates: the support's normal is up
    return points @ frame.T, labels


@pytest.mark.parametrize("up", [[0.0, 0.0, 1.0], [0.0, -0.6, -0.8]])
def test_a_thin_upright_sheet_is_told_from_a_top_a_body_and_a_flat_board(up):
    """upright_sheets: the wall only, whatever the support's direction in the camera frame; the
    background (id 0) never, though it is a wall too."""
    points, labels = _sheet_scene(np.array(up))
    assert upright_sheets(labels, points, np.array(up) / np.linalg.norm(up)).tolist() == [False, True, False, False, False]


def test_the_sheet_factor_scales_the_sheets_scores_only_when_there_is_a_support():
    points, labels = _sheet_scene(np.array([0.0, 0.0, 1.0]))
    support = SupportPlane(np.array([0.0, 0.0, 1.0]), -0.01, "ransac", 0.5)
    factor = instance_sheet_factor(labels, points, support, 0.1)
    np.testing.assert_allclose(factor, np.where(labels == 1, 0.1, 1.0))
    np.testing.assert_allclose(instance_sheet_factor(labels, points, support, 1.0), np.ones(len(labels)))
    np.testing.assert_allclose(instance_sheet_factor(labels, points, NO_SUPPORT, 0.1), np.ones(len(labels)))
    few = SHEET_MIN_POINTS - 1  # a wall of too few points tells no shape
    labels_few = np.r_[labels[labels != 1], np.ones(few, int)]
    assert not upright_sheets(labels_few, np.r_[points[labels != 1], points[labels == 1][:few]], support.normal)[1]


def test_a_sparse_view_takes_its_most_probable_points_above_the_floor_as_foreground():
    probability = np.array(
        [
            [0.95, 0.97, 0.2, 0.6, 0.7, 0.4],  # two above 0.9: short of three, so 0.7 joins (the third highest)
            [0.95, 0.96, 0.99, 0.6, 0.7, 0.8],  # three above 0.9: unchanged
            [0.1, 0.2, 0.3, 0.45, 0.4, 0.3],  # nothing above the floor 0.5: still nothing
        ]
    )
    assert foreground_mask(probability, 0.9).reshape(3, 6).sum(axis=1).tolist() == [2, 3, 0]  # off by default
    mask = foreground_mask(probability, 0.9, min_points=3, floor=0.5).reshape(3, 6)
    assert mask.tolist() == [
        [True, True, False, False, True, False],
        [True, True, True, False, False, False],
        [False] * 6,
    ]
    assert foreground_mask(probability, 0.9, min_points=100, floor=0.5).reshape(3, 6).sum(axis=1).tolist() == [4, 6, 0]  # k capped at N


def test_fast_mean_shift_agrees_with_scikit_learn_on_synthetic_clusters():
    rng = np.random.default_rng(1)
    centres = rng.normal(0, 3, (6, 16))
    truth = rng.integers(0, 6, 2000)
    embeddings = centres[truth] + rng.normal(0, 0.25, (2000, 16))
    ours, modes = mean_shift(embeddings, bandwidth=1.0)
    reference = MeanShift(bandwidth=1.0, bin_seeding=True).fit_predict(embeddings)
    assert adjusted_rand_score(reference, ours) >= 0.95
    assert adjusted_rand_score(truth, ours) >= 0.95
    assert len(modes) == 6


def test_spatial_weight_separates_objects_the_embedding_confuses_and_keeps_touching_ones_apart():
    """Two objects 30 cm apart share an embedding; a third touches the first with its own."""
    rng = np.random.default_rng(2)
    centres = np.array([[0.0, 0.0, 0.7], [0.3, 0.0, 0.7], [0.05, 0.0, 0.7]])
    codes = np.array([[0.0] * 16, [0.0] * 16, [3.0] + [0.0] * 15])
    truth = np.repeat([0, 1, 2], 400)
    points = centres[truth] + rng.normal(0, 0.01, (1200, 3))
    embeddings = codes[truth] + rng.normal(0, 0.15, (1200, 16))
    alone, _ = mean_shift(instance_space(embeddings, points, 0.0), bandwidth=1.0)
    beside, _ = mean_shift(instance_space(embeddings, points, 10.0), bandwidth=1.0)
    assert len(np.unique(alone)) == 2 and adjusted_rand_score(truth, alone) < 0.7
    assert adjusted_rand_score(truth, beside) >= 0.95
    assert instance_space(embeddings, points, 10.0).shape == (1200, 19)
    with pytest.raises(ValueError, match="spatial_weight"):
        instance_space(embeddings, points, float("nan"))


def test_points_in_gripper(gripper):
    grasp = GraspSet([[0, 0, 0.0]], [TOP_DOWN], 0.06, 0.02, 0.02, 1.0, 1)
    between = np.column_stack([np.linspace(-0.02, 0.02, 20), np.zeros(20), np.linspace(-0.015, 0.0, 20)])
    collides, inner = points_in_gripper(grasp, gripper, between)
    assert not collides[0] and inner[0] == 20
    in_finger = np.array([[0.035, 0.0, -0.01]])  # closing +x: the +x finger spans x 0.03-0.04
    assert points_in_gripper(grasp, gripper, in_finger)[0][0]
    in_palm = np.array([[0.0, 0.0, 0.025]])  # palm 2-3 cm above t
    assert points_in_gripper(grasp, gripper, in_palm)[0][0]


@pytest.fixture(scope="module")
def sample_view(sample_paths):
    return load_view(sample_paths[0])


@pytest.fixture(scope="module")
def random_planner(gripper):
    torch.manual_seed(0)
    return GraspPlanner(SSCLNet(), gripper)


def test_pipeline_runs_on_rgbd_and_is_deterministic(random_planner, sample_view):
    observation = Observation.from_rgbd(sample_view.depth_metres, sample_view.color_image, sample_view.intrinsics)
    options = PlannerOptions(num_points=4096, graspable_threshold=0.0, collision_threshold=0.0, recheck=False)
    first = random_planner.plan(observation, options)
    second = random_planner.plan(observation, options)
    assert set(first.timings) == {"support", "prepare", "forward", "cluster", "nms", "recheck", "total"}
    np.testing.assert_array_equal(first.grasps.to_graspnet_array(), second.grasps.to_graspnet_array())
    assert first.grasps.to_graspnet_array().shape[1] == 17
    assert len(first.cloud.points) == 4096


def test_a_network_trained_on_grid_normals_gets_them_for_rgbd_and_a_k_d_trees_for_clouds(gripper, sample_view):
    """NetworkConfig.grid_normals picks the planner's normals (PlannerOptions.grid_normals None);
    a point cloud has no image grid, so it keeps the k-d tree's, and the option overrides."""
    from model.geometry.pointcloud import NORMAL_FEATURES, estimate_normals, grid_normals
    from model.net.network import NetworkConfig

    planner = GraspPlanner(SSCLNet(NetworkConfig(normals=True, grid_normals=True)), gripper)
    observation = Observation.from_rgbd(sample_view.depth_metres, sample_view.color_image, sample_view.intrinsics)

    def prepared(observation, **options):
        options, rng = PlannerOptions(num_points=4096, **options), np.random.default_rng(0)
        return planner.prepare(observation, options, rng, planner.support(observation, options, rng))

    cloud, features = prepared(observation)
    chosen = np.searchsorted(observation.pixels, cloud.pixels)
    np.testing.assert_allclose(
        features[:, NORMAL_FEATURES], grid_normals(observation.points, observation.pixels, sample_view.intrinsics, chosen), atol=1e-6
    )
    cloud, features = prepared(observation, grid_normals=False)
    np.testing.assert_allclose(features[:, NORMAL_FEATURES], estimate_normals(cloud.points), atol=1e-6)
    points = Observation.from_points(observation.points, observation.colors)
    cloud, features = prepared(points)
    np.testing.assert_allclose(features[:, NORMAL_FEATURES], estimate_normals(cloud.points), atol=1e-6)


def test_pipeline_accepts_point_clouds_with_fewer_points_than_requested(random_planner, sample_view):
    observation = Observation.from_points(sample_view.points[:500], sample_view.colors[:500])
    result = random_planner.plan(observation, PlannerOptions(num_points=2048))
    assert len(result.cloud.points) == 2048  # sampled with replacement
    assert result.reason is None or isinstance(result.reason, str)


def test_workspace_box_crops_the_input(random_planner, sample_view):
    observation = Observation.from_points(sample_view.points, sample_view.colors)
    lower = np.median(sample_view.points, axis=0) - 0.05
    upper = lower + 0.1
    result = random_planner.plan(observation, PlannerOptions(num_points=1024, workspace=Workspace(tuple(lower), tuple(upper))))
    assert np.all((result.cloud.points >= lower - 1e-6) & (result.cloud.points <= upper + 1e-6))


@pytest.mark.parametrize(
    "change, field",
    [
        (lambda d, c, k: (np.full_like(d, np.nan), c, k), "depth"),
        (lambda d, c, k: (np.where(d > 0, np.inf, 0).astype(np.float32), c, k), "depth"),
        (lambda d, c, k: (np.zeros_like(d), c, k), "depth"),
        (lambda d, c, k: (d[:100], c[:100], k), "depth"),
        (lambda d, c, k: (d, c[:, :100], k), "color"),
        (lambda d, c, k: ((d * 1000).astype(np.uint16), c, k), "depth"),
    ],
)
def test_bad_rgbd_raises_with_the_field_named(sample_view, change, field):
    depth, color, intrinsics = change(sample_view.depth_metres, sample_view.color_image, sample_view.intrinsics)
    with pytest.raises(InvalidObservation) as error:
        Observation.from_rgbd(depth, color, intrinsics)
    assert error.value.field == field and field in str(error.value)


def test_empty_workspace_and_bad_points_raise(random_planner, sample_view):
    observation = Observation.from_points(sample_view.points, sample_view.colors)
    with pytest.raises(InvalidObservation, match="workspace"):
        random_planner.plan(observation, PlannerOptions(workspace=Workspace((5, 5, 5), (6, 6, 6))))
    with pytest.raises(InvalidObservation, match="workspace"):
        Workspace((0, 0, 0), (0, 1, 1))
    with pytest.raises(InvalidObservation, match="points"):
        Observation.from_points(np.array([[0, 0, np.nan]]))
    with pytest.raises(InvalidObservation, match="points"):
        Observation.from_points(np.zeros((0, 3)))
    with pytest.raises(ValueError, match="fx"):
        Intrinsics(-1.0, 600, 320, 240, 640, 480)


def test_no_graspable_point_gives_an_empty_result_with_a_reason(random_planner, sample_view):
    observation = Observation.from_points(sample_view.points, sample_view.colors)
    # Unrefined: the random network's poses all fail the exact re-check (a fit could rescue some),
    # and without the fills, which would rescue the last pass.
    plain = PlannerOptions(num_points=1024, graspable_threshold=1.0, refine=False, crosswise_fill=False, geometric_fill=False)
    result = random_planner.plan(observation, plain)
    assert len(result.grasps) == 0 and result.reason


def test_fused_network_matches_eager(gripper, sample_view):
    torch.manual_seed(1)
    network = SSCLNet()
    network.train()
    xyz = torch.from_numpy(sample_view.points[None, :4096].copy())
    features = torch.rand(1, 4096, 6)
    with torch.no_grad():
        network(xyz, features)  # non-trivial batch-norm statistics
    network.eval()
    fused = GraspPlanner(network, gripper, precision="float32").network  # the folding alone
    assert not any(isinstance(m, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d)) for m in fused.modules())
    with torch.inference_mode():
        eager, fast = network(xyz, features), fused(xyz, features)
    for name in eager:
        torch.testing.assert_close(fast[name], eager[name], rtol=1e-4, atol=1e-5)


def test_mean_shift_of_degenerate_embeddings_gives_one_cluster_instead_of_failing():
    # found by tools/bench/worst_case.py: a 4K frame of noise left no mode with support
    embeddings = np.full((500, 16), np.nan, dtype=np.float32)
    labels, modes = mean_shift(embeddings)
    assert labels.shape == (500,) and np.all(labels == 0) and modes.shape == (1, 16)


def test_the_benchmark_times_the_pipeline_with_and_without_the_refinement_and_at_another_precision(random_planner, sample_view):
    from tools.bench.pipeline import in_process

    reduced = GraspPlanner(SSCLNet(), random_planner.gripper, precision="bfloat16")
    options = PlannerOptions(num_points=2048, graspable_threshold=0.0)
    timings = in_process(random_planner, [sample_view], options, 2, unrefined=True, other=reduced)
    assert (
        len(timings["wall"]) == len(timings["wall, unrefined"]) == len(timings["total, unrefined"]) == len(timings["wall, bfloat16"]) == 2
    )
    assert "refine" in timings and all(u <= w for u, w in zip(timings["total, unrefined"], timings["wall, unrefined"]))


def test_a_tool_stopped_with_sigterm_stops_its_service():
    """tools.serving.running_service in a process that is then sent SIGTERM, as ``kill`` does to a
    background experiment: the block ends, and the service it started is gone too."""
    import signal
    import subprocess
    import sys

    script = (
        "import time\nfrom tools.serving import running_service\n"
        "with running_service({'SSCL_TORCH_THREADS': '1'}) as (url, service):\n"
        "    print(service.pid, flush=True)\n    time.sleep(600)\n"
    )
    tool = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        service_pid = int(tool.stdout.readline())
        tool.send_signal(signal.SIGTERM)
        assert tool.wait(timeout=90) == 128 + signal.SIGTERM
    finally:
        tool.kill()
    with pytest.raises(ProcessLookupError):
        os.kill(service_pid, 0)


def test_the_benchmark_serves_from_a_process_of_its_own():
    import httpx

    from model.net.checkpoint import BUNDLED_WEIGHTS
    from tools.bench.pipeline import peak_rss_mb
    from tools.serving import running_service

    with running_service({"SSCL_WEIGHTS": str(BUNDLED_WEIGHTS), "SSCL_TORCH_THREADS": "1"}) as (url, service):
        assert httpx.get(f"{url}/readyz", timeout=10).status_code == 200
        assert 100 < peak_rss_mb(service.pid) < 4000  # the model is loaded: far more than an empty interpreter
    with pytest.raises(httpx.ConnectError):  # stopped with the block
        httpx.get(f"{url}/readyz", timeout=2)
