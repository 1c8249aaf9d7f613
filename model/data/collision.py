"""Gripper collision with meshes (python-fcl), for the data engine's labels.

python-fcl has no batched query, so each (box, mesh) pair is one ``fcl.collide`` call (about 15 us).
To keep that loop short, a vectorized bounding-sphere vs. mesh-AABB test first discards every pair
that cannot touch; only the remaining pairs reach fcl. The boxes themselves and the table test
are ``model.geometry.boxes``.
"""

from __future__ import annotations

from dataclasses import dataclass

import fcl
import numpy as np

from model.geometry.boxes import gripper_boxes_world
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry


@dataclass
class CollisionMesh:
    """A triangle mesh placed in the grasps' frame, ready for fcl."""

    vertices: np.ndarray  # (V, 3), already transformed
    triangles: np.ndarray  # (F, 3)
    label: int = -1  # object id, so a grasp is not checked against its own object

    def __post_init__(self) -> None:
        model = fcl.BVHModel()
        model.beginModel(len(self.vertices), len(self.triangles))
        model.addSubModel(self.vertices.astype(np.float64), self.triangles.astype(np.int32))
        model.endModel()
        self.fcl_object = fcl.CollisionObject(model, fcl.Transform())
        self.lower = self.vertices.min(axis=0)
        self.upper = self.vertices.max(axis=0)


def collides_with_meshes(
    grasps: GraspSet, gripper: GripperGeometry, meshes: list[CollisionMesh], skip_own_object: bool = True
) -> np.ndarray:
    """True where a grasp's gripper intersects any mesh (a grasp's own object skipped if asked)."""
    collided = np.zeros(len(grasps), dtype=bool)
    if len(grasps) == 0 or not meshes:
        return collided
    centres, sizes, rotations = gripper_boxes_world(grasps, gripper)
    radius = gripper.bounding_radius(grasps.widths, grasps.depths)
    request = fcl.CollisionRequest()
    for mesh in meshes:
        gap = np.maximum(mesh.lower - grasps.translations, 0) + np.maximum(grasps.translations - mesh.upper, 0)
        near = np.linalg.norm(gap, axis=1) <= radius
        if skip_own_object:
            near &= grasps.object_ids != mesh.label
        for index in np.flatnonzero(near & ~collided):
            for box in range(3):
                shape = fcl.Box(*sizes[index, box])
                placed = fcl.CollisionObject(shape, fcl.Transform(rotations[index], centres[index, box]))
                if fcl.collide(placed, mesh.fcl_object, request, fcl.CollisionResult()) > 0:
                    collided[index] = True
                    break
    return collided
