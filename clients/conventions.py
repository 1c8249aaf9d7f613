"""Gripper-frame conventions shared by the service and the robot side (numpy only).

The service's grasps use the GraspNet frame: columns [approach, closing, approach x closing]
(docs/CONVENTIONS.md). Many grippers and tools (the Kinova Jaco2's tool frame, Contact-GraspNet's
and Franka's gripper frames) instead put the approach along z and the closing along x. The two
differ by a cyclic permutation of the columns, so each is a proper rotation when the other is.
"""

from __future__ import annotations

import numpy as np


def z_approach_from_graspnet(rotations: np.ndarray) -> np.ndarray:
    """(..., 3, 3) GraspNet rotations -> frames with z = approach, x = closing, y = z x x."""
    return np.asarray(rotations)[..., :, [1, 2, 0]]


def graspnet_from_z_approach(rotations: np.ndarray) -> np.ndarray:
    """(..., 3, 3) frames with z = approach and x = closing -> GraspNet rotations."""
    return np.asarray(rotations)[..., :, [2, 0, 1]]
