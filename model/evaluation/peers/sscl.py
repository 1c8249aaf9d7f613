"""Ours as peers: the SSCL pipeline, with and without refinement, and the grasp head's trivial baseline.

``sscl`` is the planner as served, with the refinement against the observed surface
(``model.pipeline.refine``, on by default since issue #24); ``sscl_unrefined`` the same pipeline
without it (the network's poses and scores), ``sscl_no_guard`` without the support guard,
``sscl_grid_normals`` with the normals from the image grid, ``sscl_min_foreground`` with a per-view
foreground floor, ``sscl_no_crosswise`` without the crosswise fill of a view short of grasps, ``sscl_no_geometric_fill``
without the antipodal grasps that fill a view still short of them, ``sscl_no_distinct`` without
the second pose-NMS after the re-check, ``sscl_no_height`` without the lower rank of instances high
above the support, ``sscl_no_sheet`` without the lower rank of instances that are upright sheets, ``sscl_friction_facing`` with the fit's
contact patches inside the friction cone, ``sscl_float32`` with the network in float32 throughout
(the served one runs in bfloat16 on a CPU that has it natively). ``sscl_camera_ray`` is the trivial baseline of the grasp head: the SSCL
pipeline (same points, instances, graspable and collision probabilities, NMS and re-check) with every
rotation and width replaced by the trivial predictor of ``model.training.metrics`` (approach along
the camera ray, closing along camera x, the training-mean width). SSCL beats it only where its grasp
head has learned.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from model.evaluation.peers import Frame, Method
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry
from model.net.checkpoint import load_network, read_metadata
from model.pipeline.planner import GraspPlanner, OperatingPoint, PlannerOptions
from model.pipeline.refine import RefineConfig
from model.training.metrics import trivial_grasp_axes


def calibrated_planner(
    gripper: GripperGeometry, weights: Path, refine_config: RefineConfig | None = None, precision: str = "auto"
) -> GraspPlanner:
    """The planner of ``weights`` at the operating point stored with them (the fit and the
    precision as served unless ``refine_config`` or ``precision``)."""
    operating_point = OperatingPoint.from_metadata(read_metadata(weights))
    return GraspPlanner(load_network(weights), gripper, operating_point=operating_point, refine_config=refine_config, precision=precision)


def _plan(planner: GraspPlanner, options: PlannerOptions) -> Method:
    return lambda frame: planner.plan(frame.observation(), options).grasps


def build(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    # More grasps than the service's default, so that the evaluation's own NMS and top-k do the
    # cut; the weights' calibrated operating point.
    return _plan(calibrated_planner(gripper, weights), PlannerOptions(max_grasps=100, seed=seed))


def build_unrefined(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    return _plan(calibrated_planner(gripper, weights), PlannerOptions(max_grasps=100, seed=seed, refine=False))


def build_no_guard(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The same pipeline with the support guard off (``guard_min_points=0``): issue #23's
    best-50-on-an-object figure is the network's and the ranking's, without the guard's help."""
    return _plan(calibrated_planner(gripper, weights), PlannerOptions(max_grasps=100, seed=seed, guard_min_points=0))


def build_min_foreground(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The planner as served, with a view short of 1,000 foreground points taking its 1,000 most
    probable above 0.5 (PlannerOptions.min_foreground_points; the best of 500-2,000 on validation views)."""
    return _plan(calibrated_planner(gripper, weights), PlannerOptions(max_grasps=100, seed=seed, min_foreground_points=1000))


def build_no_crosswise(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The planner as served but for the crosswise fill (``PlannerOptions.crosswise_fill``, on by
    default since session 27): a view whose candidates give fewer than the grasps asked for returns
    only those."""
    return _plan(calibrated_planner(gripper, weights), PlannerOptions(max_grasps=100, seed=seed, crosswise_fill=False))


def build_no_geometric_fill(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The planner as served but for the geometric fill (``PlannerOptions.geometric_fill``, on by
    default since session 29): a view still short of grasps after the crosswise fill returns only
    the network's candidates."""
    return _plan(calibrated_planner(gripper, weights), PlannerOptions(max_grasps=100, seed=seed, geometric_fill=False))


def build_no_distinct(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The planner as served but without the second pose-NMS over the fitted, re-checked grasps
    (``PlannerOptions.distinct_distance``, 3 cm since session 27): near neighbours stay in the list."""
    return _plan(calibrated_planner(gripper, weights), PlannerOptions(max_grasps=100, seed=seed, distinct_distance=0.0))


def build_no_height(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The planner as served but without the rank of instances high above the support
    (``PlannerOptions.instance_height_limit``, 15 cm since session 27)."""
    return _plan(calibrated_planner(gripper, weights), PlannerOptions(max_grasps=100, seed=seed, instance_height_limit=0.0))


def build_no_sheet(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The planner as served but without the lower rank of instances that are thin upright sheets
    (``PlannerOptions.instance_sheet_factor``, 0.1 since session 28)."""
    return _plan(calibrated_planner(gripper, weights), PlannerOptions(max_grasps=100, seed=seed, instance_sheet_factor=1.0))


def build_grid_normals(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The same pipeline with the normal features from the depth image's grid instead of a k-d tree
    (``PlannerOptions.grid_normals``, issue #25): kept as the default only if the AP holds."""
    return _plan(calibrated_planner(gripper, weights), PlannerOptions(max_grasps=100, seed=seed, grid_normals=True))


def build_friction_facing(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The planner as served, its fit taking a point as facing a jaw only inside the friction cone
    at mu = 0.8 (``RefineConfig.facing`` 0.78, 39 degrees, against 0.5)."""
    return _plan(calibrated_planner(gripper, weights, RefineConfig(facing=0.78)), PlannerOptions(max_grasps=100, seed=seed))


def build_float32(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The planner as served, its network in float32 throughout (``SSCL_PRECISION=float32``): on a
    CPU with native bfloat16, where the served network's shared MLPs run in bfloat16, what that
    costs or gains; elsewhere the served planner itself."""
    return _plan(calibrated_planner(gripper, weights, precision="float32"), PlannerOptions(max_grasps=100, seed=seed))


def build_no_color(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    """The same pipeline on the same frames with the colour removed, as the service fills an RGB-D
    request that sends none (mid-grey): what colour is worth (issue #23 asks for <= 10 % relative)."""
    plan = _plan(calibrated_planner(gripper, weights), PlannerOptions(max_grasps=100, seed=seed))
    return lambda frame: plan(frame.without_color())


def build_camera_ray(gripper: GripperGeometry, weights: Path, seed: int) -> Method:
    planner = calibrated_planner(gripper, weights)
    options = PlannerOptions(max_grasps=100, seed=seed)
    width = read_metadata(weights).get("train_width_mean_m") or 0.05

    def camera_ray(frame: Frame) -> GraspSet:
        observation, rng = frame.observation(), np.random.default_rng(options.seed)
        support = planner.support(observation, options, rng)
        cloud, features = planner.prepare(observation, options, rng, support)
        output = planner.forward([cloud], [features], options)[0]
        approach, closing = trivial_grasp_axes(cloud.points)
        output = replace(output, approach=approach, closing=closing, width=np.full_like(output.width, width))
        return planner.finish(cloud, output, options, support=support).grasps

    return camera_ray
