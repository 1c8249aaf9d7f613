"""Grasps as the response's ``GraspOut`` rows: the one conversion the service and the simulated
arm's in-process baseline share."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from clients.schemas import GraspOut
from model.geometry.grasp import GraspSet
from model.pipeline.planner import PlanResult


def grasp_outs(
    grasps: GraspSet,
    collision_free: np.ndarray,
    graspable: np.ndarray | None = None,
    base_from_camera: np.ndarray | None = None,
    refined: np.ndarray | None = None,
    contacts: np.ndarray | None = None,
    quality: np.ndarray | None = None,
    crosswise: np.ndarray | None = None,
    geometric: np.ndarray | None = None,
) -> list[GraspOut]:
    """Camera-frame ``grasps`` with their probabilities; base-frame poses too when
    ``base_from_camera`` (T_base_cam) is given; the refinement's fit when it ran (``refined``);
    which were filled crosswise (``crosswise``) and by the geometric fill (``geometric``; None: none)."""
    quaternions = Rotation.from_matrix(grasps.rotations).as_quat() if len(grasps) else np.zeros((0, 4))
    if base_from_camera is not None:
        base_rotations = base_from_camera[:3, :3] @ grasps.rotations
        base_translations = grasps.translations @ base_from_camera[:3, :3].T + base_from_camera[:3, 3]
    out = []
    for index in range(len(grasps)):  # one response object per returned grasp (<= max_grasps)
        rotation = grasps.rotations[index]
        entry = dict(
            instance_id=int(grasps.object_ids[index]),
            score=float(grasps.scores[index]),
            collision_free_probability=float(collision_free[index]),
            graspable_probability=None if graspable is None else float(graspable[index]),
            width=float(grasps.widths[index]),
            depth=float(grasps.depths[index]),
            height=float(grasps.heights[index]),
            translation=tuple(grasps.translations[index].tolist()),
            rotation=tuple(map(tuple, rotation.tolist())),
            quaternion=tuple(quaternions[index].tolist()),
            approach=tuple(rotation[:, 0].tolist()),
            closing=tuple(rotation[:, 1].tolist()),
            crosswise=crosswise is not None and bool(crosswise[index]),
            geometric=geometric is not None and bool(geometric[index]),
        )
        if refined is not None:
            entry["refined"] = bool(refined[index])
            if refined[index]:
                entry["contacts"] = tuple(None if np.isnan(point).any() else tuple(point.tolist()) for point in contacts[index])
                entry["quality"] = float(quality[index])
        if base_from_camera is not None:
            entry["translation_base"] = tuple(base_translations[index].tolist())
            entry["rotation_base"] = tuple(map(tuple, base_rotations[index].tolist()))
        out.append(GraspOut(**entry))
    return out


def plan_grasp_outs(result: PlanResult, base_from_camera: np.ndarray | None = None) -> list[GraspOut]:
    """A plan's grasps with every per-grasp figure it carries."""
    return grasp_outs(
        result.grasps,
        result.collision_free,
        result.graspable,
        base_from_camera,
        result.refined,
        result.contacts,
        result.quality,
        result.crosswise,
        result.geometric,
    )
