"""A simulated Kinova Jaco2 (j2n6s300) for PyBullet, made from the project's own kinematics.

``jaco2_urdf`` writes the arm's URDF from the DH parameters, joint signs, offsets and limits of
``clients.jaco2.kinematics``: each classic DH step Rz(theta) Tz(d) Tx(a) Rx(alpha) becomes a
revolute joint about its parent's z axis (axis sign = the Kinova joint's sign; the DH offset is a
fixed Rz in the joint's origin) followed by the fixed Tz(d) Tx(a) Rx(alpha) in the next joint's
origin, so the URDF's forward kinematics are the adapter's by construction. Links are capsules
along each DH segment; the hand is the KG-3's layout on the tool frame (``kg3.yaml``), each
finger a flat pad: finger 1 on tool +x, fingers 2 and 3 on -x, tips toward tool +z, each a
proximal revolute joint closing toward the tool z axis (0 open .. 1.51 rad closed; Kinova turns t
give t * 80 / 6800 degrees), open 0.17 m at the tips (the KG-3's stroke) and meeting on the axis
at 6800 turns.

Kinova's published URDF (kinova-ros) is not used to build anything here; the tests check this arm
against it (joint chain and forward kinematics).
"""

from __future__ import annotations

import os
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet
from scipy.spatial.transform import Rotation

from clients.jaco2.adapter import Plan, Step
from clients.jaco2.kinematics import (
    DH_A,
    DH_ALPHA,
    DH_D,
    HOME_JOINTS,
    JOINT_OFFSET,
    JOINT_SIGN,
    LOWER,
    UPPER,
    inverse_kinematics,
    kinova_euler,
)
from clients.jaco2.rosbridge import ExecutionAborted
from clients.schemas import GraspOptions, GraspOut
from model.evaluation.peers import Frame, Method
from model.geometry.frames import invert_transform
from service.grasp_out import grasp_outs

LINK_RADIUS = 0.04  # m, the capsules of the arm (the real links are 0.07-0.09 m across)
LINK_MASS = 0.6  # kg per link; the joints are position-controlled, so masses only shape contacts
EFFORT = (40.0, 80.0, 40.0, 20.0, 20.0, 20.0)  # N m, kinova-ros's URDF efforts
VELOCITY = np.radians((36.0, 36.0, 36.0, 48.0, 48.0, 48.0))  # rad/s, the joints' speed limits
REACHED = np.radians(0.5)  # joint error at which a move has arrived (the pose check then decides)
UNLIMITED = LOWER < -2 * np.pi  # the joints that turn freely (j1, j4, j5, j6)
FINGER_CLOSED = 1.51  # rad, the proximal joint's range (0 = open)
# Finger layout: open (0 turns) the tips are 0.17 m apart, the KG-3's stroke (kg3.yaml); closed
# (6800 turns, 80 deg) they meet on the tool z axis. Solved from x_tip = FINGER_X + L sin(splay - angle):
# L sin(splay) = 0.085 - FINGER_X and L sin(splay - 80 deg) = -FINGER_X.
FINGER_X = 0.025  # m, proximal joints this far from the tool z axis along +-x
FINGER_Y = 0.02  # m, fingers 2 and 3 sit at +-y on the -x side
FINGER_SPLAY = np.radians(59.0)  # outward tilt of an open finger from the tool z axis
FINGER_LENGTH = 0.07  # m, proximal joint to fingertip
# The finger's pad: a flat box, 2 cm wide as the KG-3's fingers are, facing the closing direction.
# A capsule touches at one point, and two point contacts leave a held object free to swing about
# the line between them (the KG-3 alone showed it: a jenga block turned 61 deg in the lift and fell).
FINGER_PAD = (0.012, 0.02)  # m, thickness (along the closing) and width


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


def _pad(name: str, mass: float) -> str:
    """A finger link: the flat pad along its frame's z, from the proximal joint to half its
    thickness past the tip point at ``FINGER_LENGTH``."""
    length = FINGER_LENGTH + FINGER_PAD[0] / 2  # the pad's end rounds past the tip point, as a finger's does
    size = (*FINGER_PAD, length)
    placement = _origin(_transform(translation=(0.0, 0.0, length / 2)))
    inertia = mass * length**2 / 12
    box = f'<box size="{" ".join(str(v) for v in size)}"/>'
    return (
        f'<link name="{name}"><inertial>{placement}<mass value="{mass}"/>'
        f'<inertia ixx="{inertia}" iyy="{inertia}" izz="{inertia / 10}" ixy="0" ixz="0" iyz="0"/></inertial>'
        f"<visual>{placement}<geometry>{box}</geometry></visual>"
        f"<collision>{placement}<geometry>{box}</geometry></collision></link>"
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
    parts.append(_tool_link(tool))
    parts.append(
        f'<joint name="{robot}_joint_end_effector" type="fixed"><parent link="{parent}"/><child link="{tool}"/>{_origin(parent_fixed)}</joint>'
    )
    parts += _kg3_fingers(robot, tool)
    parts.append("</robot>")
    return "".join(parts)


def kg3_hand_urdf(robot: str = "j2n6s300") -> str:
    """The arm's hand alone as URDF text: its root link is the tool frame (``<robot>_end_effector``,
    the wrist's palm sphere), with the same three fingers as ``jaco2_urdf``."""
    tool = f"{robot}_end_effector"
    parts = [f'<?xml version="1.0"?><robot name="{robot}_hand">', _tool_link(tool), *_kg3_fingers(robot, tool), "</robot>"]
    return "".join(parts)


def _tool_link(tool: str) -> str:
    """The tool frame's link: a sphere for the palm at the wrist."""
    return _segment(tool, np.zeros(3), 0.035, 0.3)


def _kg3_fingers(robot: str, tool: str) -> list[str]:
    """Fingers on the tool frame: proximal joints around the tool z axis at the palm (tool z = 0),
    each closing its tip toward the z axis (finger 1 from +x, fingers 2 and 3 from -x)."""
    parts = []
    for finger, (x, y) in enumerate(((FINGER_X, 0.0), (-FINGER_X, FINGER_Y), (-FINGER_X, -FINGER_Y)), start=1):
        name = f"{robot}_link_finger_{finger}"
        side = np.sign(x)  # +1: finger 1, splayed toward +x and closing toward -x; -1: fingers 2 and 3
        splayed = _transform(Rotation.from_euler("y", side * FINGER_SPLAY).as_matrix(), (x, y, 0.0))
        axis = (0.0, -side, 0.0)
        parts.append(_revolute(f"{robot}_joint_finger_{finger}", tool, name, splayed, axis, 0.0, FINGER_CLOSED, 2.0, 1.0))
        parts.append(_pad(name, 0.02))
    return parts


@dataclass(frozen=True)
class HandMeasurement:
    """The simulated hand's opening and where its fingertips close, in its tool frame."""

    stroke: float  # m, between finger 1's tip and the middle of fingers 2 and 3's tips, fully open
    contact_depth: dict[float, float]  # object width -> tool z of the fingertips when they reach it

    @property
    def tool_offset(self) -> float:
        """The tool frame's distance behind the point between the fingertips, over the widths."""
        return float(np.median(list(self.contact_depth.values())))


def measure_hand(widths: tuple[float, ...] = (0.02, 0.04, 0.06, 0.08, 0.10, 0.12), robot: str = "j2n6s300") -> HandMeasurement:
    """Calibrate ``kg3.yaml`` from the simulated hand: load the arm, turn the finger joints over
    their range and read the fingertips in the tool frame from PyBullet's link states. For each
    width, the fingertips' depth along tool z when finger 1's tip is width / 2 from the axis (where
    closing on an object of that width stops)."""
    client = pybullet.connect(pybullet.DIRECT)
    try:
        arm = SimulatedJaco2(client, robot=robot)
        tool_from_world = invert_transform(arm.world_from_base @ arm.tool_pose())

        def tips(angle: float) -> np.ndarray:
            for joint in arm.finger_joints:
                pybullet.resetJointState(arm.body, joint, angle, physicsClientId=client)
            points = []
            for joint in arm.finger_joints:
                position, quaternion = pybullet.getLinkState(arm.body, joint, computeForwardKinematics=True, physicsClientId=client)[4:6]
                tip = np.asarray(position) + Rotation.from_quat(quaternion).apply([0.0, 0.0, FINGER_LENGTH])
                points.append(tool_from_world[:3, :3] @ tip + tool_from_world[:3, 3])
            return np.array(points)

        angles = np.linspace(0.0, FINGER_CLOSED, 400)
        finger_tips = np.array([tips(angle) for angle in angles])  # (angles, 3 fingers, xyz)
        opposite = finger_tips[0, 1:].mean(axis=0)
        stroke = float(np.linalg.norm(finger_tips[0, 0] - opposite))
        reach = finger_tips[:, 0, 0]  # finger 1's tip x: falls as it closes
        depth = {
            float(width): float(np.interp(width / 2, reach[::-1], finger_tips[::-1, 0, 2]))
            for width in widths
            if reach.min() <= width / 2 <= reach.max()
        }
        return HandMeasurement(stroke, depth)
    finally:
        pybullet.disconnect(client)


@dataclass(frozen=True)
class DriverTolerances:
    """When kinova-ros's pose action reports success or aborts (the reference README's facts)."""

    position: float = 0.01  # m
    euler: float = float(np.radians(2.0))  # per Kinova Euler angle (ThetaX, ThetaY, ThetaZ)
    stall_seconds: float = 1.0  # no joint moving for this long before the goal: aborted
    timeout_seconds: float = 30.0


class KG3Body:
    """What the arm and the hand alone share: a body in a PyBullet client with the KG-3's three
    fingers, which close under a force limit and stop on contact, and a record of what it touches."""

    TIME_STEP = 1.0 / 240.0
    FINGER_FORCE = 5.0  # N m at each proximal joint: about 70 N at the tip, a firm KG-3 grip
    FINGER_FRICTION = 1.0  # the fingers' rubber pads

    def __init__(self, client: int, urdf: str, world_pose: np.ndarray, fixed: bool, robot: str):
        self.client = client
        with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as stream:
            stream.write(urdf)
        quaternion = Rotation.from_matrix(world_pose[:3, :3]).as_quat()
        self.body = pybullet.loadURDF(stream.name, world_pose[:3, 3], quaternion, useFixedBase=fixed, physicsClientId=client)
        os.unlink(stream.name)
        self.joint_index = {
            pybullet.getJointInfo(self.body, i, physicsClientId=client)[1].decode(): i
            for i in range(pybullet.getNumJoints(self.body, physicsClientId=client))
        }
        self.finger_joints = [self.joint_index[f"{robot}_joint_finger_{k}"] for k in range(1, 4)]
        for joint in self.finger_joints:
            pybullet.changeDynamics(self.body, joint, lateralFriction=self.FINGER_FRICTION, physicsClientId=client)
        self.contacts: set[tuple[int, int]] = set()  # (other body, own link) touched since clear_contacts

    def step(self) -> None:
        """One physics step, recording what the body touches."""
        pybullet.stepSimulation(physicsClientId=self.client)
        self.contacts.update((point[2], point[3]) for point in pybullet.getContactPoints(bodyA=self.body, physicsClientId=self.client))

    def clear_contacts(self) -> None:
        self.contacts = set()

    def bodies_between_fingers(self) -> set[int]:
        """The bodies that finger 1 and at least one of fingers 2 and 3 (its opposite side) touch now."""
        touching = [
            {point[2] for point in pybullet.getContactPoints(bodyA=self.body, linkIndexA=joint, physicsClientId=self.client)}
            for joint in self.finger_joints
        ]
        return touching[0] & (touching[1] | touching[2])

    def finger_angles(self) -> np.ndarray:
        return np.array([state[0] for state in pybullet.getJointStates(self.body, self.finger_joints, physicsClientId=self.client)])

    def open_fingers_now(self) -> None:
        for joint in self.finger_joints:
            pybullet.resetJointState(self.body, joint, 0.0, physicsClientId=self.client)
        self.hold_fingers(0.0)

    def hold_fingers(self, angle: float) -> None:
        pybullet.setJointMotorControlArray(
            self.body,
            self.finger_joints,
            pybullet.POSITION_CONTROL,
            targetPositions=[angle] * 3,
            forces=[self.FINGER_FORCE] * 3,
            physicsClientId=self.client,
        )

    def keep_still(self) -> None:
        """Hold the hand where it is while the fingers move (the arm re-asserts its joints)."""

    def close_fingers(self, angle: float, seconds: float = 1.5) -> np.ndarray:
        """Drive the fingers toward ``angle`` under the force limit; they stop on contact."""
        self.keep_still()
        self.hold_fingers(angle)
        for _ in range(int(seconds / self.TIME_STEP)):
            self.step()
        return self.finger_angles()


class SimulatedJaco2(KG3Body):
    """The arm in a PyBullet client: joint position control under the joints' speed limits, and
    the KG-3's fingers. Poses are in ``<robot>_link_base``."""

    has_arm = True  # the adapter checks the arm's reach, the driver's Euler angles and the workspace

    def __init__(self, client: int, world_from_base: np.ndarray | None = None, robot: str = "j2n6s300"):
        self.world_from_base = np.eye(4) if world_from_base is None else np.asarray(world_from_base, float)
        super().__init__(client, jaco2_urdf(robot), self.world_from_base, fixed=True, robot=robot)
        index = self.joint_index
        self.arm_joints = [index[f"{robot}_joint_{k}"] for k in range(1, 7)]
        self.tool_link = index[f"{robot}_joint_end_effector"]
        self.hand_links = [index[f"{robot}_joint_6"], self.tool_link, *self.finger_joints]  # the wrist link carries the hand
        self.reset(HOME_JOINTS)

    def collided(self, table: int, objects: list[int]) -> bool:
        """Whether, since clear_contacts, any link touched the table or the arm above the hand touched
        an object (the hand, palm and fingers, touching the pile is what grasping in clutter is)."""
        objects, hand = set(objects), set(self.hand_links)
        return any(body == table or (body in objects and link not in hand) for body, link in self.contacts)

    def reset(self, joints: np.ndarray) -> None:
        for joint, angle in zip(self.arm_joints, joints):
            pybullet.resetJointState(self.body, joint, float(angle), physicsClientId=self.client)
        self.open_fingers_now()
        self.hold(self.joint_angles(), None)

    def joint_angles(self) -> np.ndarray:
        return np.array([state[0] for state in pybullet.getJointStates(self.body, self.arm_joints, physicsClientId=self.client)])

    def tool_pose(self) -> np.ndarray:
        position, quaternion = pybullet.getLinkState(self.body, self.tool_link, computeForwardKinematics=True, physicsClientId=self.client)[
            4:6
        ]
        world = np.eye(4)
        world[:3, :3], world[:3, 3] = Rotation.from_quat(quaternion).as_matrix(), position
        return invert_transform(self.world_from_base) @ world

    def hold(self, joints: np.ndarray, finger_angle: float | None) -> None:
        """Command the arm joints to ``joints`` and, unless None, the fingers to ``finger_angle``."""
        pybullet.setJointMotorControlArray(
            self.body,
            self.arm_joints,
            pybullet.POSITION_CONTROL,
            targetPositions=list(joints),
            forces=list(EFFORT),
            physicsClientId=self.client,
        )
        if finger_angle is not None:
            self.hold_fingers(finger_angle)

    def keep_still(self) -> None:
        self.hold(self.joint_angles(), None)

    def move_joints(self, target: np.ndarray, tolerances: DriverTolerances = DriverTolerances()) -> str | None:
        """Joint-space interpolation to ``target`` at the joints' speed limits; None when it got
        there, else why not (stalled, timed out)."""
        start = self.joint_angles()
        target = start + _wrapped(np.asarray(target, float) - start, UNLIMITED)
        duration = float(np.max(np.abs(target - start) / VELOCITY))
        steps, still, previous = int(np.ceil(duration / self.TIME_STEP)), 0, start
        for step in range(int((duration + tolerances.timeout_seconds) / self.TIME_STEP)):
            fraction = min(1.0, (step + 1) / max(steps, 1))
            self.hold(start + fraction * (target - start), None)
            self.step()
            now = self.joint_angles()
            if fraction >= 1.0 and np.max(np.abs(now - target)) < REACHED:
                return None
            still = still + 1 if np.max(np.abs(now - previous)) < 1e-5 else 0
            if still * self.TIME_STEP >= tolerances.stall_seconds:
                return f"stalled {np.degrees(np.max(np.abs(now - target))):.1f} deg from the goal"
            previous = now
        return f"not there within {tolerances.timeout_seconds} s"

    def executor(self) -> SimulationExecutor:
        return SimulationExecutor(self)


class FloatingKG3(KG3Body):
    """The KG-3 hand alone, its tool frame held by a fixed constraint and moved in straight lines:
    the arm's hand without the arm, on the same piles, to tell what the hand loses from what the
    arm loses. Poses are in the world frame (its "base" frame is the world)."""

    has_arm = False  # the adapter checks only what the hand needs: the stroke and the table
    PARK = np.array([0.0, 0.0, 1.5])
    MOVE_SECONDS = 0.6  # per straight move, as the floating parallel gripper moves
    world_from_base = np.eye(4)

    def __init__(self, client: int, robot: str = "j2n6s300"):
        super().__init__(client, kg3_hand_urdf(robot), self.parked(), fixed=False, robot=robot)
        self.constraint = pybullet.createConstraint(
            self.body, -1, -1, -1, pybullet.JOINT_FIXED, [0, 0, 0], [0, 0, 0], self.PARK.tolist(), physicsClientId=client
        )
        self.reset()

    def tool_pose(self) -> np.ndarray:
        position, quaternion = pybullet.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = Rotation.from_quat(quaternion).as_matrix(), position
        return pose

    def _hold_pose(self, pose: np.ndarray) -> None:
        quaternion = Rotation.from_matrix(pose[:3, :3]).as_quat().tolist()
        pybullet.changeConstraint(self.constraint, pose[:3, 3].tolist(), quaternion, maxForce=500, physicsClientId=self.client)

    def place(self, pose: np.ndarray, finger_angle: float) -> None:
        """Put the hand at ``pose`` at once, its fingers at ``finger_angle`` (as the floating gripper
        is put at its pre-grasp)."""
        quaternion = Rotation.from_matrix(pose[:3, :3]).as_quat().tolist()
        pybullet.resetBasePositionAndOrientation(self.body, pose[:3, 3].tolist(), quaternion, physicsClientId=self.client)
        for joint in self.finger_joints:
            pybullet.resetJointState(self.body, joint, finger_angle, physicsClientId=self.client)
        self.hold_fingers(finger_angle)
        self._hold_pose(pose)

    def move_to(self, pose: np.ndarray, finger_angle: float) -> None:
        """A straight line from where the hand is to ``pose`` over MOVE_SECONDS, the fingers held."""
        self.hold_fingers(finger_angle)
        start = self.tool_pose()[:3, 3]
        for fraction in np.linspace(0.0, 1.0, int(self.MOVE_SECONDS / self.TIME_STEP))[1:]:
            waypoint = pose.copy()
            waypoint[:3, 3] = (1 - fraction) * start + fraction * pose[:3, 3]
            self._hold_pose(waypoint)
            self.step()

    def reset(self, _rest: object = None) -> None:
        """Park the open hand above the table (``_rest``, the arm's resting joints, has no use here)."""
        self.place(self.parked(), 0.0)

    @classmethod
    def parked(cls) -> np.ndarray:
        """The hand's pose out of the way, above the table."""
        pose = np.eye(4)
        pose[:3, 3] = cls.PARK
        return pose

    def collided(self, table: int, objects: list[int]) -> bool:
        """Whether, since clear_contacts, the hand touched the table (touching the pile is grasping)."""
        return any(body == table for body, _link in self.contacts)

    def executor(self) -> FloatingExecutor:
        return FloatingExecutor(self)


def _wrapped(delta: np.ndarray, unlimited: np.ndarray) -> np.ndarray:
    """The shortest turn for the unlimited joints (any multiple of 2 pi is the same pose)."""
    return np.where(unlimited, (delta + np.pi) % (2 * np.pi) - np.pi, delta)


def euler_errors(reached: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Per-angle difference of Kinova Euler angles (radians, wrapped), as the driver compares them."""
    return np.abs(_wrapped(kinova_euler(reached) - kinova_euler(goal), np.ones(3, bool)))


def goal_pose(step: Step) -> np.ndarray:
    """An arm step's tool pose goal (4x4, in the plan's base frame)."""
    pose = step.goal["pose"]["pose"]
    goal = np.eye(4)
    goal[:3, :3] = Rotation.from_quat([pose["orientation"][k] for k in "xyzw"]).as_matrix()
    goal[:3, 3] = [pose["position"][k] for k in "xyz"]
    return goal


class SimulationExecutor:
    """Runs a ``clients.jaco2`` plan on the simulated arm, with the rosbridge executor's interface:
    ``execute(plan)`` returns the names of the steps done, or raises ``ExecutionAborted`` with the
    step and the reason, judged the way the driver judges (``DriverTolerances``)."""

    def __init__(self, arm: SimulatedJaco2, tolerances: DriverTolerances = DriverTolerances()):
        self.arm, self.tolerances = arm, tolerances
        self.between_fingers_at_close: set[int] = set()  # after the last finger step

    def execute(self, plan: Plan) -> list[str]:
        done = []
        for step in plan.steps:
            if step.kind == "fingers":
                self.arm.close_fingers(turns_to_angle(step.goal["fingers"]["finger1"]))
                self.between_fingers_at_close = self.arm.bodies_between_fingers()
            else:
                self._move(step)
            done.append(step.name)
        return done

    def _move(self, step: Step) -> None:
        goal = goal_pose(step)
        solution = inverse_kinematics(goal, seed=self.arm.joint_angles())
        if not solution.success:
            raise ExecutionAborted(step.name, f"no IK solution ({solution.position_error * 1000:.0f} mm off)")
        self.arm.hold(self.arm.joint_angles(), turns_to_angle(step.fingers["fingers"]["finger1"]))
        problem = self.arm.move_joints(solution.joints, self.tolerances)
        if problem is not None:
            raise ExecutionAborted(step.name, problem)
        reached = self.arm.tool_pose()
        position_error = float(np.linalg.norm(reached[:3, 3] - goal[:3, 3]))
        angles = euler_errors(reached[:3, :3], goal[:3, :3])
        if position_error > self.tolerances.position or np.any(angles > self.tolerances.euler):
            raise ExecutionAborted(
                step.name, f"reached {position_error * 1000:.0f} mm and {np.degrees(angles.max()):.1f} deg (Euler) from the goal"
            )


class FloatingExecutor(SimulationExecutor):
    """Runs a plan on the hand alone: its first arm goal (the pre-grasp) places the hand, the later
    ones move it there in straight lines; nothing aborts (there is no arm to stall)."""

    def __init__(self, hand: FloatingKG3):
        super().__init__(hand)  # type: ignore[arg-type]  # the same finger interface as the arm
        self.placed = False

    def _move(self, step: Step) -> None:
        angle = turns_to_angle(step.fingers["fingers"]["finger1"])
        if self.placed:
            self.arm.move_to(goal_pose(step), angle)
        else:
            self.arm.place(goal_pose(step), angle)
            self.placed = True


ARM_BASE_IN_WORLD = np.array([-0.45, 0.0, 0.0])  # the arm stands at the table's -x edge, facing +x
LIFTED = 0.05  # m: an object whose lowest point is this far above the table after the plan is held
HOLD_SECONDS = 1.0


# What proposes grasps to the arm: the rendered frame (camera pose = T_world_cam), the camera in
# the arm's base frame and, when picking one object, a pixel (u, v) on it -> grasps as the service
# answers them. ``service_source`` asks the running service; ``method_source`` wraps an evaluation
# method (e.g. the antipodal baseline, which has no instances: whole scene only) instead.
GraspSource = Callable[[Frame, np.ndarray, "tuple[int, int] | None"], list[GraspOut]]


def service_source(client, options: GraspOptions | None = None) -> GraspSource:
    """Grasps from the running service over HTTP (``clients.http.GraspClient``), in both frames:
    ``POST /grasps``, or ``POST /grasps/0`` naming the target by pixel with the scene in the body.
    A target pixel on no instance the service found proposes nothing."""
    from clients.encoding import rgbd_request
    from clients.http import GraspServiceError

    def propose(frame: Frame, base_from_camera: np.ndarray, pixel: tuple[int, int] | None = None) -> list[GraspOut]:
        request = options or GraspOptions()
        if pixel is None:
            return client.grasps_rgbd(frame.depth, frame.color, frame.intrinsics, request, camera_pose=base_from_camera).grasps
        scene = rgbd_request(frame.depth, frame.color, frame.intrinsics, request, camera_pose=base_from_camera)
        try:
            return client.target(pixel=pixel, scene=scene).grasps
        except GraspServiceError as error:
            if error.status == 404:
                return []
            raise

    return propose


def method_source(method: Method, max_grasps: int = 50) -> GraspSource:
    """Grasps from an evaluation method, best first, as the service would send them."""

    def propose(frame: Frame, base_from_camera: np.ndarray, pixel: tuple[int, int] | None = None) -> list[GraspOut]:
        if pixel is not None:
            raise ValueError("this method has no instances: it cannot pick a target")
        grasps = method(frame)
        order = np.argsort(-grasps.scores)[:max_grasps]
        best = grasps[order]
        return grasp_outs(best, np.ones(len(best)), base_from_camera=base_from_camera)

    return propose


# How an attempt ends. "missed": the plan ran but no object was between the fingers when they
# closed (touched by finger 1 and by finger 2 or 3: the grasp was off, or the approach pushed the
# object away); "slip": one was, and none was held after the lift, the retreat and the hold.
ATTEMPT_OUTCOMES = ("success", "no grasp", "rejected", "aborted", "collision", "missed", "slip")


@dataclass
class ArmAttempt:
    """One attempt of the closed loop: render -> grasp source -> adapter -> simulated arm."""

    grasps: int  # grasps proposed
    outcome: str  # one of ATTEMPT_OUTCOMES
    reason: str  # for a failure, what the adapter, the executor or the check said
    steps_done: list[str]
    lifted_body: int | None
    collided: bool  # the arm touched the table, or the pile with more than its fingers
    seconds: float
    target_body: int | None = None  # the object asked for, when picking one
    gripped_body: int | None = None  # the object between the fingers when they closed
    grasp_point: np.ndarray | None = None  # (3,) the planned grasp's point in the arm's base frame


def target_pixel(instance: np.ndarray, index: int) -> tuple[int, int] | None:
    """A pixel (u, v) well inside instance ``index``'s visible mask (the mask pixel nearest the
    mask's mean), or None when it is not in view."""
    rows, cols = np.nonzero(instance == index)
    if len(rows) == 0:
        return None
    nearest = int(np.argmin((rows - rows.mean()) ** 2 + (cols - cols.mean()) ** 2))
    return int(cols[nearest]), int(rows[nearest])


def world_from_arm_base() -> np.ndarray:
    transform = np.eye(4)
    transform[:3, 3] = ARM_BASE_IN_WORLD
    return transform


def arm_attempt(
    propose: GraspSource,
    simulation,
    arm: KG3Body,
    adapter,
    calibration,
    intrinsics,
    meshes_and_albedos,
    rng: np.random.Generator,
    pick_target: bool = False,
    avoid: np.ndarray | None = None,
) -> ArmAttempt:
    """Render the scene from the calibrated camera (a static one, or on the tool at the arm's
    current pose), ask ``propose`` for grasps, plan with the adapter and execute on the simulated
    arm, then hold for a second. ``meshes_and_albedos`` gives the world-frame meshes of
    ``simulation.bodies`` and their colours (plus the table's). With ``pick_target``, one visible
    object is drawn by ``rng`` and asked for by a pixel on it. The arm itself is not rendered. The
    arm is left where the plan ended (``arm.reset`` sends it home). ``arm`` may also be the hand
    alone (``FloatingKG3``): the adapter then checks only what the hand needs. ``avoid``: the
    base-frame grasp points of the attempts that failed on this pile (the adapter's ``plan``)."""
    from model.data.render import render

    started = time.perf_counter()
    base_from_camera = calibration.base_from_camera(arm.tool_pose())
    world_from_camera = arm.world_from_base @ base_from_camera
    meshes, albedos = meshes_and_albedos()
    view = render(meshes, albedos, intrinsics, world_from_camera, rng)
    pixel = target = None
    if pick_target:
        visible = [index for index in range(1, len(meshes) + 1) if np.any(view.instance == index)]
        if visible:
            index = int(rng.choice(visible))
            pixel, target = target_pixel(view.instance, index), simulation.bodies[index - 1]
    grasps = (
        []
        if pick_target and pixel is None
        else propose(Frame(view.depth, view.color, intrinsics, world_from_camera), base_from_camera, pixel)
    )

    executor = arm.executor()

    def gripped() -> int | None:
        between = sorted(executor.between_fingers_at_close & set(simulation.bodies))
        return between[0] if between else None

    point = None

    def ended(outcome: str, reason: str = "", done: list[str] | None = None, body: int | None = None) -> ArmAttempt:
        collided = arm.collided(simulation.table, simulation.bodies)
        if outcome in ("aborted", "missed", "slip") and collided:
            outcome, reason = "collision", f"{outcome}: {reason}".rstrip(": ")
        seconds = time.perf_counter() - started
        return ArmAttempt(len(grasps), outcome, reason, done or [], body, collided, seconds, target, gripped(), point)

    arm.clear_contacts()
    if not grasps:
        return ended("no grasp")
    plan, rejected = adapter.plan(grasps, base_from_camera, with_arm=arm.has_arm, avoid=avoid)
    if plan is None:
        return ended("rejected", rejected[0][1])
    point = adapter.base_grasp(plan.grasp, base_from_camera)[1]
    try:
        done = executor.execute(plan)
    except ExecutionAborted as error:
        return ended("aborted", str(error))
    for _ in range(int(HOLD_SECONDS / arm.TIME_STEP)):
        arm.step()
    held = [
        body
        for body in simulation.bodies
        if pybullet.getAABB(body, physicsClientId=simulation.client)[0][2] > LIFTED
        and pybullet.getContactPoints(body, arm.body, physicsClientId=simulation.client)
    ]
    if held:
        return ended("success", "", done, held[0])
    if executor.between_fingers_at_close & set(simulation.bodies):
        return ended("slip", "held when the fingers closed, not after the lift", done)
    return ended("missed", "the fingers closed on no object", done)
