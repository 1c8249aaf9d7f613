"""The bundled checkpoint: it loads, predicts well above chance on the committed sample, and the
pipeline's grasps lie on objects."""

import numpy as np
import pytest
import torch
from scipy.spatial import cKDTree
from sklearn.cluster import MeanShift
from sklearn.metrics import adjusted_rand_score

from model.data.views import load_view
from model.geometry.support import estimate_support_plane
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network, read_metadata
from model.pipeline.clustering import mean_shift
from model.pipeline.observation import Observation
from model.pipeline.planner import (
    MAX_RECHECKED,
    GraspPlanner,
    OperatingPoint,
    PlannerOptions,
    prepare_cloud,
    run_network,
)
from model.training.dataset import ViewDataset
from model.training.metrics import ValidationMetrics, angle_degrees


@pytest.fixture(scope="module")
def network():
    torch.set_num_threads(2)
    return load_network(BUNDLED_WEIGHTS)


@pytest.fixture(scope="module")
def views(sample_paths):
    return [load_view(path) for path in sample_paths]


def test_bundled_weights_carry_their_provenance():
    metadata = read_metadata(BUNDLED_WEIGHTS)
    assert metadata["steps"] > 0 and metadata["network_config"]["segmentation"] and metadata["network_config"]["collision"]
    assert BUNDLED_WEIGHTS.stat().st_size < 30 * 2**20


def test_graspable_precision_on_the_sample_is_well_above_chance(network, sample_paths):
    dataset = ViewDataset(sample_paths, 20000, normals=network.config.normals, height=network.config.height)
    metrics = ValidationMetrics()
    base_rate = []
    with torch.no_grad():
        for index in range(len(dataset)):
            batch = {k: v[None] for k, v in dataset[index].items()}
            metrics.add(network(batch["xyz"], batch["features"]), batch)
            base_rate.append(batch["graspable"].float().mean().item())
    figures = metrics.summary()
    chance = float(np.mean(base_rate))
    # chance = the fraction of graspable points (about 0.22 here); an untrained network sits near
    # it. Precision where half the graspable points are recalled, as the card's target reads it:
    # the weights' probabilities lean to recall (their operating point is at 0.72), so precision at
    # the 0.5 argmax says more about calibration than about ranking.
    assert figures["graspable_precision_at_recall_0.5"] > 3 * chance, (figures, chance)
    assert figures["graspable_recall"] > 0.2
    assert figures["semantic_accuracy"] > 0.85


def test_pipeline_grasps_lie_on_objects(network, gripper, views):
    planner = GraspPlanner(network, gripper)
    total = 0
    for view in views:
        result = planner.plan(Observation.from_rgbd(view.depth_metres, view.color_image, view.intrinsics))
        if len(result.grasps) == 0:
            continue
        total += len(result.grasps)
        object_points = view.points[view.labels.instance > 0]
        distance, _ = cKDTree(object_points).query(result.grasps.translations)
        # on an object: nearly all within 1 cm of one, none off by more than 2 cm (edge points)
        assert np.mean(distance < 0.01) >= 0.95 and distance.max() < 0.02, distance
    assert total > 0, "no grasp on any sample view"


def test_fast_mean_shift_finds_the_instances_at_least_as_well_as_scikit_learn(network, views):
    """On the real embeddings of every sample view, our mean shift (a subsample for the mode
    search) against the labelled instances, beside scikit-learn's MeanShift on the same points.
    (Where instances are well apart the two agree; on the varied-world weights' embeddings
    scikit-learn's bin seeding merges and splits more: ARI 0.58-0.82 against ours 0.85-0.93 on the
    weights bundled in session 17 and 0.84-0.99 on session 22's midpoint (mean 0.88 -> 0.92), which
    merge more of these classic-world piles than the weights before them did (0.98); the floor is
    below the worst view's.)"""
    for view in views:
        observation = Observation.from_points(view.points, view.colors)
        support = estimate_support_plane(view.points) if network.config.height else None
        cloud, features = prepare_cloud(observation, PlannerOptions(), np.random.default_rng(0), network.config.normals, support)
        output = run_network(network, [cloud], [features], torch.device("cpu"))[0]
        foreground = np.flatnonzero(output.foreground)
        truth = view.labels.instance[cKDTree(view.points).query(cloud.points[foreground])[1]]
        sample = np.random.default_rng(0).choice(len(foreground), min(3000, len(foreground)), replace=False)
        on_object = truth[sample] > 0
        ours, _ = mean_shift(output.embedding[foreground][sample], bandwidth=1.0)
        reference = MeanShift(bandwidth=1.0, bin_seeding=True).fit_predict(output.embedding[foreground][sample])
        ours_score = adjusted_rand_score(truth[sample][on_object], ours[on_object])
        assert ours_score >= 0.8 and ours_score >= adjusted_rand_score(truth[sample][on_object], reference[on_object]) - 0.01


def test_planner_returns_the_50_best_grasps_and_never_nothing(network, gripper, views):
    planner = GraspPlanner(network, gripper, operating_point=OperatingPoint.from_metadata(read_metadata(BUNDLED_WEIGHTS)))
    observation = Observation.from_rgbd(views[0].depth_metres, views[0].color_image, views[0].intrinsics)
    # The network's ranking alone (no refinement, near neighbours kept): the best 50 of all that
    # pass the re-check. (Distinct grasps are tried group by group, best of each group first.)
    result = planner.plan(observation, PlannerOptions(refine=False, distinct_distance=0.0))
    every = planner.plan(
        observation, PlannerOptions(max_grasps=MAX_RECHECKED, refine=False, distinct_distance=0.0)
    )  # all that pass, up to the re-check's cap
    assert len(result.grasps) == min(50, len(every.grasps)) > 0 and not result.below_operating_point
    np.testing.assert_allclose(result.grasps.scores, every.grasps.scores[: len(result.grasps)])  # the best of them
    assert np.all(np.diff(result.grasps.scores) <= 1e-12)  # ranked by graspable x collision-free x the instance's confidence
    power = PlannerOptions().instance_confidence_power
    by_instance = {instance.id: instance.confidence for instance in result.instances}
    confidences = np.array([by_instance[int(i)] for i in result.grasps.object_ids]) ** power
    np.testing.assert_allclose(result.grasps.scores, result.graspable * result.collision_free * confidences, rtol=1e-5)
    # Refined (the default): the network's best candidates re-ranked by the fit's quality squared;
    # this view has 50 of them, so none is filled crosswise.
    refined = planner.plan(observation)
    assert len(refined.grasps) == 50 and refined.refined.all() and np.all(np.diff(refined.grasps.scores) <= 1e-12)
    assert not refined.crosswise.any()
    by_instance = {instance.id: instance.confidence for instance in refined.instances}
    confidences = np.array([by_instance[int(i)] for i in refined.grasps.object_ids]) ** power
    np.testing.assert_allclose(
        refined.grasps.scores, refined.graspable * refined.collision_free * confidences * refined.quality**2, rtol=1e-5
    )
    # thresholds nothing can pass: the best grasps below them, flagged, rather than an empty answer
    strict = planner.plan(observation, PlannerOptions(graspable_threshold=1.0, collision_threshold=1.0))
    assert len(strict.grasps) > 0 and strict.below_operating_point and strict.reason is None
    capped = planner.plan(observation, PlannerOptions(max_grasps_per_instance=2))
    assert np.bincount(capped.grasps.object_ids).max() <= 2


def test_outputs_do_not_depend_on_the_order_of_the_points(network, sample_paths):
    """Permuting the cloud (at random, or into raster order) changes the outputs no more than
    drawing another neighbourhood sample of the same cloud does."""
    sample = ViewDataset(sample_paths[:1], 4096, normals=network.config.normals, height=network.config.height)[0]
    xyz, features = sample["xyz"][None], sample["features"][None]

    def graspable(order: torch.Tensor, seed: int) -> torch.Tensor:
        with torch.no_grad():
            geometry, encoded = network.encode(xyz[:, order], features[:, order], seed)
            probability = torch.softmax(network.grasp_at(geometry, encoded)["graspable_logits"][0], -1)[:, 1]
        restored = torch.empty_like(probability)
        restored[order] = probability
        return restored

    identity = torch.arange(xyz.shape[1])
    reference = graspable(identity, 0)
    noise = (graspable(identity, 1) - reference).abs().mean().item()
    assert noise > 0  # the neighbourhoods are a sample, not the first points in index order
    raster = torch.from_numpy(np.lexsort((xyz[0, :, 0].numpy(), np.round(xyz[0, :, 1].numpy(), 3))))
    for order in (torch.randperm(xyz.shape[1], generator=torch.Generator().manual_seed(5)), raster):
        assert (graspable(order, 0) - reference).abs().mean().item() < 2 * noise


def test_the_foreground_threshold_is_the_operating_points_or_the_options(network, gripper, views):
    """A higher object-probability threshold keeps a subset of the foreground, from the weights'
    operating point or from the request's options, and labels no more background object."""
    view = views[0]
    observation, options = Observation.from_rgbd(view.depth_metres, view.color_image, view.intrinsics), PlannerOptions()
    rng = np.random.default_rng(0)
    planner = GraspPlanner(network, gripper)
    cloud, features = planner.prepare(observation, options, rng, planner.support(observation, options, rng))
    default = planner.forward([cloud], [features])[0].foreground
    strict = (
        GraspPlanner(network, gripper, operating_point=OperatingPoint(foreground_threshold=0.95)).forward([cloud], [features])[0].foreground
    )
    assert strict.sum() < default.sum() and not np.any(strict & ~default)
    np.testing.assert_array_equal(planner.forward([cloud], [features], PlannerOptions(foreground_threshold=0.95))[0].foreground, strict)
    background = view.instance_image.reshape(-1)[cloud.pixels] == 0
    assert np.sum(strict & background) <= np.sum(default & background)


def test_the_bfloat16_forward_matches_float32_on_the_sample_within_the_stated_bounds(network, gripper, views):
    """``precision="bfloat16"``, as served on a CPU that has it natively (``auto``): on every sample view the
    bundled network's outputs stay within these bounds of the float32 forward's. Measured (session
    36): probabilities within 0.02, widths 0.8 mm, depths 0.3 mm, median angles 0.06 deg, and
    1.5-4.2 % of the points' approach or jaw line in another bin (over 5 deg)."""
    planners = {precision: GraspPlanner(network, gripper, precision=precision) for precision in ("float32", "bfloat16")}
    options, reference = PlannerOptions(), planners["float32"]
    for view in views:
        observation, rng = Observation.from_rgbd(view.depth_metres, view.color_image, view.intrinsics), np.random.default_rng(0)
        cloud, features = reference.prepare(observation, options, rng, reference.support(observation, options, rng))
        full, half = (run_network(planner.network, [cloud], [features], planner.device)[0] for planner in planners.values())
        assert np.mean(full.foreground == half.foreground) > 0.999
        both = (full.foreground & half.foreground).reshape(-1)
        for name, bound in (
            ("object_probability", 0.05),
            ("graspable", 0.05),
            ("collision_free", 0.05),
            ("width", 0.002),
            ("depth", 0.001),
        ):
            assert np.abs(getattr(full, name) - getattr(half, name)).reshape(-1)[both].max() < bound, name
        for name in ("approach", "closing"):
            angles = angle_degrees(getattr(full, name).reshape(-1, 3), getattr(half, name).reshape(-1, 3), symmetric=True)[both]
            assert np.median(angles) < 0.5 and np.mean(angles > 5) < 0.08, (name, np.median(angles), np.mean(angles > 5))
