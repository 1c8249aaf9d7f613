"""Ours and the peers behind one signature: ``method(frame) -> GraspSet`` in the camera frame.

A ``Frame`` is what a robot's camera gives: RGB-D, intrinsics and the camera pose in a z-up table
frame (Contact-GraspNet needs the pose; the others ignore it). ``make_method`` builds each by name,
so the AP benchmark and the simulated robot call exactly the same thing.

``sscl_refined`` is the same pipeline with the refinement against the observed surface
(``model.pipeline.refine``). ``sscl_camera_ray`` is the trivial baseline of the grasp head: the SSCL pipeline (same points,
instances, graspable and collision probabilities, NMS and re-check) with every rotation and width
replaced by the trivial predictor of ``model.training.metrics`` (approach along the camera ray, closing
along camera x, the training-mean width). SSCL beats it only where its grasp head has learned.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from model.data.views import View
from model.evaluation.geometric import antipodal_grasps
from model.geometry.camera import Intrinsics
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network, read_metadata
from model.pipeline.observation import Observation
from model.pipeline.planner import GraspPlanner, OperatingPoint, PlannerOptions, run_network
from model.training.metrics import trivial_grasp_axes

METHODS = ("sscl", "sscl_refined", "sscl_camera_ray", "geometric", "contact_graspnet")


@dataclass
class Frame:
    depth: np.ndarray  # (H, W) metres, 0 = missing
    color: np.ndarray  # (H, W, 3) uint8
    intrinsics: Intrinsics
    camera_pose: np.ndarray  # T_table_cam

    @classmethod
    def from_view(cls, view: View) -> Frame:
        return cls(view.depth_metres, view.color_image, view.intrinsics, view.camera_pose)

    def observation(self) -> Observation:
        return Observation.from_rgbd(self.depth, self.color, self.intrinsics)


Method = Callable[[Frame], GraspSet]


def make_method(name: str, gripper: GripperGeometry, weights: Path = BUNDLED_WEIGHTS, seed: int = 0) -> Method:
    if name in ("sscl", "sscl_refined"):
        planner = GraspPlanner(load_network(weights), gripper, operating_point=OperatingPoint.from_metadata(read_metadata(weights)))
        # More grasps than the service's default, so that the evaluation's own NMS and top-k do the
        # cut; the weights' calibrated operating point; sscl_refined fits each grasp to the observed surface.
        options = PlannerOptions(max_grasps=100, seed=seed, refine=name == "sscl_refined")
        return lambda frame: planner.plan(frame.observation(), options).grasps
    if name == "sscl_camera_ray":
        metadata = read_metadata(weights)
        planner = GraspPlanner(load_network(weights), gripper, operating_point=OperatingPoint.from_metadata(metadata))
        options = PlannerOptions(max_grasps=100, seed=seed)
        width = metadata.get("train_width_mean_m") or 0.05

        def camera_ray(frame: Frame) -> GraspSet:
            observation, rng = frame.observation(), np.random.default_rng(options.seed)
            support = planner.support(observation, options, rng)
            cloud, features = planner.prepare(observation, options, rng, support)
            output = run_network(planner.network, [cloud], [features], planner.device)[0]
            approach, closing = trivial_grasp_axes(cloud.points)
            output = replace(output, approach=approach, closing=closing, width=np.full_like(output.width, width))
            return planner.finish(cloud, output, options, support=support).grasps

        return camera_ray
    if name == "geometric":
        rng = np.random.default_rng(seed)
        return lambda frame: antipodal_grasps(frame.observation().points, gripper, rng)
    if name == "contact_graspnet":
        from model.evaluation.contact_graspnet import ContactGraspNet

        network = ContactGraspNet(gripper, seed)
        return lambda frame: network.predict(frame.observation().points, frame.camera_pose)
    raise ValueError(f"unknown method {name!r}; choose from {METHODS}")
