"""A simulated Kinova Jaco2 (j2n6s300) for PyBullet, made from the project's own kinematics.

``jaco2_urdf`` writes the arm's URDF from the DH parameters, joint signs, offsets and limits of
``clients.jaco2.kinematics``: each classic DH step Rz(theta) Tz(d) Tx(a) Rx(alpha) becomes a
revolute joint about its parent's z axis (axis sign = the Kinova joint's sign; the DH offset is a
fixed Rz in the joint's origin) followed by the fixed Tz(d) Tx(a) Rx(alpha) in the next joint's
origin, so the URDF's forward kinematics are the adapter's by construction. Links are capsules
along each DH segment; the hand is the KG-3's layout on the tool frame (``kg3.yaml``): finger 1 on
tool +x, fingers 2 and 3 on -x, tips toward tool +z, each a proximal revolute joint closing toward
the tool z axis (0 open .. 1.51 rad closed; Kinova turns t give t * 80 / 6800 degrees). The
fingers' lengths and spread are round numbers for now, not yet the KG-3's measured stroke.

Kinova's published URDF (kinova-ros) is not used to build anything here; the tests check this arm
against it (joint chain and forward kinematics).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.spatial.transform import Rotation

from clients.jaco2.kinematics import DH_A, DH_ALPHA, DH_D, JOINT_OFFSET, JOINT_SIGN, LOWER, UPPER

LINK_RADIUS = 0.04  # m, the capsules of the arm (the real links are 0.07-0.09 m across)
LINK_MASS = 0.6  # kg per link; the joints are position-controlled, so masses only shape contacts
EFFORT = (40.0, 80.0, 40.0, 20.0, 20.0, 20.0)  # N m, kinova-ros's URDF efforts
VELOCITY = np.radians((36.0, 36.0, 36.0, 48.0, 48.0, 48.0))  # rad/s, the joints' speed limits
FINGER_CLOSED = 1.51  # rad, the proximal joint's range (0 = open)
FINGER_LENGTH = 0.06  # m, proximal joint to fingertip
FINGER_X = 0.025  # m, proximal joints this far from the tool z axis along +-x
FINGER_Y = 0.02  # m, fingers 2 and 3 sit at +-y on the -x side


def turns_to_angle(turns: float) -> float:
    """Kinova finger position (turns, 0..6800) -> proximal joint angle (radians)."""
    return float(np.radians(turns * 80.0 / 6800.0))


def _origin(transform: np.ndarray) -> str:
    xyz = " ".join(f"{value:.9f}" for value in transform[:3, 3])
    with warnings.catch_warnings():  # at pitch +-90 deg any split of roll and yaw is the same rotation
        warnings.simplefilter("ignore", UserWarning)
        angles = Rotation.from_matrix(transform[:3, :3]).as_euler("xyz")
    rpy = " ".join(f"{value:.9f}" for value in angles)
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _transform(rotation: np.ndarray | None = None, translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    transform = np.eye(4)
    if rotation is not None:
        transform[:3, :3] = rotation
    transform[:3, 3] = translation
    return transform


def _dh_fixed(index: int) -> np.ndarray:
    """Tz(d) Tx(a) Rx(alpha) of DH step ``index``."""
    return _transform(Rotation.from_euler("x", DH_ALPHA[index]).as_matrix(), (DH_A[index], 0.0, DH_D[index]))


def _segment(name: str, end: np.ndarray, radius: float, mass: float) -> str:
    """A link whose capsule runs from its frame's origin to ``end`` (in its frame)."""
    length = float(np.linalg.norm(end))
    if length < 1e-6:  # a joint right on the previous one: a small sphere keeps the link's inertia
        shape, placement = f'<sphere radius="{radius}"/>', _transform()
    else:
        axis = end / length
        rotation, _ = Rotation.align_vectors([axis], [[0.0, 0.0, 1.0]])
        shape, placement = f'<capsule radius="{radius}" length="{length}"/>', _transform(rotation.as_matrix(), end / 2)
    inertia = 0.4 * mass * radius**2 + mass * length**2 / 12
    return (
        f'<link name="{name}"><inertial>{_origin(placement)}<mass value="{mass}"/>'
        f'<inertia ixx="{inertia}" iyy="{inertia}" izz="{inertia}" ixy="0" ixz="0" iyz="0"/></inertial>'
        f"<visual>{_origin(placement)}<geometry>{shape}</geometry></visual>"
        f"<collision>{_origin(placement)}<geometry>{shape}</geometry></collision></link>"
    )


def _revolute(
    name: str, parent: str, child: str, origin: np.ndarray, axis, lower: float, upper: float, effort: float, velocity: float
) -> str:
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>{_origin(origin)}'
        f'<axis xyz="{" ".join(str(float(v)) for v in axis)}"/>'
        f'<limit lower="{lower}" upper="{upper}" effort="{effort}" velocity="{velocity}"/></joint>'
    )


def jaco2_urdf(robot: str = "j2n6s300") -> str:
    """The arm and its hand as URDF text; links ``<robot>_link_base``, ``_link_1..6``,
    ``_end_effector`` (the driver's tool frame) and ``_link_finger_1..3``."""
    parts = [f'<?xml version="1.0"?><robot name="{robot}">', _segment(f"{robot}_link_base", np.zeros(3), 0.05, 2.0)]
    parent, parent_fixed = f"{robot}_link_base", _transform()
    for index in range(6):
        child = f"{robot}_link_{index + 1}"
        origin = parent_fixed @ _transform(Rotation.from_euler("z", JOINT_OFFSET[index]).as_matrix())
        # Limits in Kinova's joint angles; the unlimited joints get +-2 turns, plenty for any plan.
        lower, upper = (max(LOWER[index], -4 * np.pi), min(UPPER[index], 4 * np.pi))
        parts.append(
            _revolute(
                f"{robot}_joint_{index + 1}", parent, child, origin, (0, 0, JOINT_SIGN[index]), lower, upper, EFFORT[index], VELOCITY[index]
            )
        )
        end = np.array([DH_A[index], 0.0, DH_D[index]])  # the next joint's origin in this link's frame
        parts.append(_segment(child, end, LINK_RADIUS, LINK_MASS))
        parent, parent_fixed = child, _dh_fixed(index)
    tool = f"{robot}_end_effector"
    parts.append(_segment(tool, np.zeros(3), 0.035, 0.3))
    parts.append(
        f'<joint name="{robot}_joint_end_effector" type="fixed"><parent link="{parent}"/><child link="{tool}"/>{_origin(parent_fixed)}</joint>'
    )
    # Fingers on the tool frame: proximal joints around the tool z axis at the palm (tool z = 0),
    # each closing its tip toward the z axis (finger 1 from +x, fingers 2 and 3 from -x).
    for finger, (x, y) in enumerate(((FINGER_X, 0.0), (-FINGER_X, FINGER_Y), (-FINGER_X, -FINGER_Y)), start=1):
        name = f"{robot}_link_finger_{finger}"
        axis = (0.0, -1.0, 0.0) if x > 0 else (0.0, 1.0, 0.0)  # positive angle swings the tip toward -x (finger 1) or +x
        parts.append(
            _revolute(f"{robot}_joint_finger_{finger}", tool, name, _transform(translation=(x, y, 0.0)), axis, 0.0, FINGER_CLOSED, 2.0, 1.0)
        )
        parts.append(_segment(name, np.array([0.0, 0.0, FINGER_LENGTH]), 0.01, 0.02))
    parts.append("</robot>")
    return "".join(parts)
