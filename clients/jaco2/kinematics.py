"""Kinova Jaco2 6-DoF (j2n6s300, 60 degree curved wrist) kinematics: classic DH, FK and numerical IK.

Lengths from Kinova's Jaco2 6-DoF specification (metres): D1 0.2755, D2 0.41, D3 0.2073,
D4 = D5 0.0741, D6 0.160, e2 0.0098; wrist angle aa = 30 degrees (60 degree wrist). Kinova's
joint angles q map to the DH angles as theta = (-q1, q2 - 90, q3 + 90, q4, q5 - 180, q6 + 90) deg.
FK returns the tool pose in ``<robot>_link_base``, as the driver reports it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

D1, D2, D3, D4, D5, D6, E2 = 0.2755, 0.41, 0.2073, 0.0741, 0.0741, 0.160, 0.0098
AA = np.radians(30.0)
_RATIO = np.sin(AA) / np.sin(2 * AA)
D4B, D5B, D6B = D3 + _RATIO * D4, _RATIO * D4 + _RATIO * D5, _RATIO * D5 + D6
DH_ALPHA = np.array([np.pi / 2, np.pi, np.pi / 2, 2 * AA, 2 * AA, np.pi])
DH_A = np.array([0.0, D2, 0.0, 0.0, 0.0, 0.0])
DH_D = np.array([D1, 0.0, -E2, -D4B, -D5B, -D6B])
JOINT_SIGN = np.array([-1.0, 1, 1, 1, 1, 1])
JOINT_OFFSET = np.radians([0.0, -90.0, 90.0, 0.0, -180.0, 90.0])
# Joint limits (radians): j2 and j3 are mechanically limited; the others turn freely.
LOWER = np.radians([-10000.0, 47.0, 19.0, -10000.0, -10000.0, -10000.0])
UPPER = np.radians([10000.0, 313.0, 341.0, 10000.0, 10000.0, 10000.0])
HOME_JOINTS = np.array([4.8047, 2.9248, 1.002, 4.2032, 1.4458, 1.3233])


def _dh(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1.0]])


def forward_kinematics(joints: np.ndarray) -> np.ndarray:
    """Kinova joint angles (6,) in radians -> 4x4 tool pose in the base frame."""
    theta = JOINT_SIGN * np.asarray(joints, float) + JOINT_OFFSET
    pose = np.eye(4)
    for index in range(6):
        pose = pose @ _dh(theta[index], DH_D[index], DH_A[index], DH_ALPHA[index])
    return pose


def kinova_euler(rotation: np.ndarray) -> np.ndarray:
    """Kinova ThetaX/Y/Z (radians): R = Rx(tx) Ry(ty) Rz(tz), scipy's intrinsic 'XYZ'."""
    return Rotation.from_matrix(rotation).as_euler("XYZ")


def rotation_from_kinova_euler(angles: np.ndarray) -> np.ndarray:
    return Rotation.from_euler("XYZ", angles).as_matrix()


@dataclass
class IKResult:
    joints: np.ndarray
    position_error: float  # metres
    angle_error: float  # radians
    success: bool


def inverse_kinematics(
    target: np.ndarray,
    seed: np.ndarray = HOME_JOINTS,
    tolerance: tuple[float, float] = (1e-3, np.radians(1.0)),
    restarts: int = 8,
    rng_seed: int = 0,
) -> IKResult:
    """Numerical IK (bounded least squares on position and rotation error) within the joint limits.

    Starts from ``seed`` and, if that fails, from random configurations; returns the best found.
    """
    target = np.asarray(target, float)

    def residual(joints: np.ndarray) -> np.ndarray:
        pose = forward_kinematics(joints)
        rotation_error = Rotation.from_matrix(target[:3, :3] @ pose[:3, :3].T).as_rotvec()
        return np.concatenate([pose[:3, 3] - target[:3, 3], 0.2 * rotation_error])  # 0.2 m per radian

    rng = np.random.default_rng(rng_seed)
    lower, upper = LOWER.copy(), UPPER.copy()
    free = lower < -100
    lower[free], upper[free] = -4 * np.pi, 4 * np.pi
    best = None
    starts = [np.clip(seed, lower, upper)] + [
        rng.uniform(np.where(free, -np.pi, lower), np.where(free, np.pi, upper)) for _ in range(restarts)
    ]
    for start in starts:
        solution = least_squares(residual, start, bounds=(lower, upper), xtol=1e-10, ftol=1e-10)
        pose = forward_kinematics(solution.x)
        position_error = float(np.linalg.norm(pose[:3, 3] - target[:3, 3]))
        angle_error = float(np.linalg.norm(Rotation.from_matrix(target[:3, :3] @ pose[:3, :3].T).as_rotvec()))
        result = IKResult(solution.x, position_error, angle_error, position_error < tolerance[0] and angle_error < tolerance[1])
        if best is None or (result.position_error + 0.2 * result.angle_error) < (best.position_error + 0.2 * best.angle_error):
            best = result
        if result.success:
            return result
    return best
