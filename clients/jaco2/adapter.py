"""A camera-frame grasp -> a checked Kinova Jaco2 motion plan of kinova-ros action goals.

Frames (docs/CONVENTIONS.md for the grasp frame):

* camera -> base: eye-in-hand T_base_cam = T_base_tool(at capture) . T_tool_cam, with T_tool_cam
  from a hand-eye calibration (easy_handeye / OpenCV calibrateHandEye give the camera pose in the
  tool frame); or a fixed T_base_cam for a static camera. Both come from a YAML file.
* grasp -> Jaco2 tool: the tool frame's +z points out of the hand toward the fingertips and the
  fingers close along tool x, so tool z = grasp x (approach), tool x = grasp y (closing),
  tool y = z x x. The tool frame sits ``tool_offset`` behind the point between the fingertips.

Plan: open fingers, pre-grasp (backed off along the approach), grasp, close, lift (up in the base
frame), retreat. Every arm goal carries the finger state, so the fingers never open by accident.
"""

from __future__ import annotations

from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from clients.conventions import z_approach_from_graspnet
from clients.jaco2.kinematics import HOME_JOINTS, inverse_kinematics, kinova_euler
from clients.schemas import GraspOut

ROBOTS = {"j2n6s300": 3, "j2n6s200": 2, "j2s7s300": 3}  # robot type -> finger count
HANDS = {"kg3": Path(__file__).with_name("kg3.yaml")}
# Plausible ranges of a Jaco2 hand's fields: (low, high], metres and Kinova finger turns.
HAND_RANGES = {"stroke": (0.0, 0.3), "tool_offset": (0.0, 0.3), "closed_turns": (0.0, 10000.0), "palm_radius": (0.0, 0.3)}


@dataclass(frozen=True)
class HandConfig:
    """The hand's geometry as the adapter needs it (e.g. ``kg3.yaml``)."""

    name: str
    stroke: float  # m, widest opening
    tool_offset: float  # m, tool frame -> the point between the fingertips, along the approach
    closed_turns: float  # Kinova finger position when closed (0 = open)
    # m, the hand's body about the tool frame's origin, as a sphere: what must clear the table when
    # a grasp comes from the side (a hand YAML may leave it out)
    palm_radius: float = 0.04
    # The service's named gripper that models this hand for its re-check (options.collision_gripper;
    # GET /v1/model lists them); None: the model's own, the parallel gripper it was trained for.
    collision_gripper: str | None = None

    def __post_init__(self) -> None:
        if self.collision_gripper is not None and not (isinstance(self.collision_gripper, str) and self.collision_gripper):
            raise ValueError(f"hand collision_gripper must be a gripper name, got {self.collision_gripper!r}")
        for name, (low, high) in HAND_RANGES.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not low < value <= high:
                raise ValueError(f"hand {name} must be a number in ({low}, {high}], got {value!r}")

    @classmethod
    def load(cls, name_or_path: str | Path = "kg3") -> HandConfig:
        """A named hand (``HANDS``) or a YAML file with the same fields."""
        path = HANDS.get(str(name_or_path), Path(name_or_path))
        if not path.is_file():
            raise ValueError(f"hand {name_or_path!r} is neither one of {sorted(HANDS)} nor a YAML file")
        values = yaml.safe_load(path.read_text()) or {}
        if not isinstance(values, dict):
            raise ValueError(f"{path}: a hand YAML must be a mapping of fields")
        unknown = set(values) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"{path}: unknown hand fields {sorted(unknown)}")
        missing = {f.name for f in fields(cls) if f.default is MISSING} - set(values)
        if missing:
            raise ValueError(f"{path}: missing hand fields {sorted(missing)}")
        return cls(**values)


@dataclass(frozen=True)
class Calibration:
    """Camera pose: eye-in-hand (T_tool_cam, needs the tool pose at capture) or fixed (T_base_cam)."""

    mode: str  # "eye_in_hand" or "fixed"
    transform: np.ndarray  # T_tool_cam or T_base_cam

    @classmethod
    def from_yaml(cls, path: str | Path) -> Calibration:
        return cls.from_dict(yaml.safe_load(Path(path).read_text()), str(path))

    @classmethod
    def from_dict(cls, values, source: str = "calibration") -> Calibration:
        if not isinstance(values, dict):
            raise ValueError(f"{source}: needs T_tool_cam, T_base_cam or an easy_handeye 'transformation'")
        if "T_tool_cam" in values:
            return cls("eye_in_hand", _matrix(values["T_tool_cam"], "T_tool_cam"))
        if "T_base_cam" in values:
            return cls("fixed", _matrix(values["T_base_cam"], "T_base_cam"))
        if "transformation" in values:  # easy_handeye's eye-in-hand output
            t = values["transformation"]
            keys = ("x", "y", "z", "qx", "qy", "qz", "qw")
            if not isinstance(t, dict) or set(keys) - set(t):
                raise ValueError(f"transformation needs the fields {list(keys)}")
            rotation = Rotation.from_quat([t["qx"], t["qy"], t["qz"], t["qw"]]).as_matrix()
            return cls("eye_in_hand", _pose(rotation, [t["x"], t["y"], t["z"]]))
        raise ValueError(f"{source}: needs T_tool_cam, T_base_cam or an easy_handeye 'transformation'")

    def base_from_camera(self, tool_pose: np.ndarray | None = None) -> np.ndarray:
        if self.mode == "fixed":
            return self.transform
        if tool_pose is None:
            raise ValueError("an eye-in-hand calibration needs the tool pose at capture time (--tool-pose)")
        return tool_pose @ self.transform


def _pose(rotation, translation) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotation, translation
    return pose


def _matrix(values, name: str) -> np.ndarray:
    """A rigid transform, checked as the service checks ``camera_pose``."""
    try:
        matrix = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 4x4 matrix of numbers") from None
    if matrix.shape != (4, 4):
        raise ValueError(f"{name} must be a 4x4 homogeneous transform, got shape {matrix.shape}")
    if not np.all(np.isfinite(matrix)):
        raise ValueError(f"{name} holds NaN or inf")
    if not np.allclose(matrix[3], [0, 0, 0, 1]):
        raise ValueError(f"{name}'s last row must be 0 0 0 1, got {matrix[3].tolist()}")
    rotation = matrix[:3, :3]
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-4):
        raise ValueError(f"{name}'s rotation is not orthonormal (not a rigid transform)")
    if np.linalg.det(rotation) < 0:
        raise ValueError(f"{name}'s rotation has determinant -1 (a reflection, not a rotation)")
    return matrix


@dataclass(frozen=True)
class AdapterConfig:
    robot: str = "j2n6s300"
    robot_name: str | None = None  # kinova-ros's robot_name launch argument; None: the robot type
    hand: HandConfig = field(default_factory=HandConfig.load)
    pregrasp_distance: float = 0.10
    lift_height: float = 0.10
    open_margin: float = 0.02  # extra opening before the approach, m
    workspace_lower: tuple[float, float, float] = (-0.8, -0.8, -0.1)
    workspace_upper: tuple[float, float, float] = (0.8, 0.8, 0.9)
    table_height: float = 0.0  # z of the table top in the base frame
    table_clearance: float = 0.02  # fingertips above the table: the pads are ~1 cm thick (the simulation found 1 cm scraping it)
    max_upward_approach: float = 0.2  # reject approaches with v_A . z_base above this (from below)
    # The driver compares Kinova Euler angles; near ThetaY = +-90 deg ThetaX and ThetaZ are
    # ill-conditioned (their error is the real one over cos ThetaY), so a reached pose can be
    # reported as aborted. ThetaY = asin(tool z . base x): no turn about the approach changes it.
    max_euler_pitch_deg: float = 80.0
    # A grasp point this close to one that failed on the same pile (``plan``'s ``avoid``) is refused:
    # an attempt that did not lift the object leaves it mostly where it was, and the service, asked
    # again, proposes the same grasp first again.
    retry_distance: float = 0.02

    def __post_init__(self) -> None:
        if self.robot not in ROBOTS:
            raise ValueError(f"robot must be one of {sorted(ROBOTS)}, got {self.robot!r}")

    @classmethod
    def from_yaml(cls, path: str | Path | None) -> AdapterConfig:
        if path is None:
            return cls()
        values = yaml.safe_load(Path(path).read_text()) or {}
        if not isinstance(values, dict):
            raise ValueError(f"{path}: an adapter YAML must be a mapping of fields")
        unknown = set(values) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"{path}: unknown adapter fields {sorted(unknown)}; known: {sorted(cls.__dataclass_fields__)}")
        if "hand" in values:
            values["hand"] = HandConfig.load(values["hand"])
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})

    @property
    def name(self) -> str:
        """The prefix of the driver's actions and frames: robot_name, by default the robot type."""
        return self.robot_name or self.robot

    @property
    def base_frame(self) -> str:
        return f"{self.name}_link_base"

    def turns_for_width(self, width: float) -> float:
        """Finger goal in Kinova turns (0 open .. closed_turns closed) for an opening in metres."""
        opening = np.clip(width / self.hand.stroke, 0.0, 1.0)
        return float(self.hand.closed_turns * (1.0 - opening))


@dataclass
class Step:
    kind: str  # "arm" or "fingers"
    name: str
    goal: dict  # the kinova_msgs goal message, as rosbridge JSON
    action: str  # action server name
    action_type: str
    fingers: dict  # finger goal held during this step (SetFingersPositionGoal); the executor re-asserts it
    theta_xyz: list[float] | None = None  # Kinova ThetaX/Y/Z of an arm goal (R = Rx Ry Rz), radians


@dataclass
class Plan:
    grasp: GraspOut
    steps: list[Step]
    joints: dict[str, list[float]] = field(default_factory=dict)  # IK solution per arm step

    def as_dict(self) -> dict:
        return {"grasp": self.grasp.model_dump(), "steps": [asdict(s) for s in self.steps], "joints": self.joints}


class Jaco2Adapter:
    def __init__(self, config: AdapterConfig = AdapterConfig()):
        self.config = config

    def _finger_goal(self, turns: float) -> dict:
        count = ROBOTS[self.config.robot]
        values = [turns] * count + [0.0] * (3 - count)
        return {"fingers": {"finger1": values[0], "finger2": values[1], "finger3": values[2]}}

    def _arm_step(self, name: str, pose: np.ndarray, finger_turns: float) -> Step:
        quaternion = Rotation.from_matrix(pose[:3, :3]).as_quat()
        goal = {
            "pose": {
                "header": {"frame_id": self.config.base_frame},
                "pose": {"position": dict(zip("xyz", map(float, pose[:3, 3]))), "orientation": dict(zip("xyzw", map(float, quaternion)))},
            },
        }
        return Step(
            "arm",
            name,
            goal,
            f"/{self.config.name}_driver/pose_action/tool_pose",
            "kinova_msgs/ArmPoseAction",
            self._finger_goal(finger_turns),
            list(map(float, kinova_euler(pose[:3, :3]))),
        )

    def _finger_step(self, name: str, turns: float) -> Step:
        goal = self._finger_goal(turns)
        return Step("fingers", name, goal, self.finger_action, "kinova_msgs/SetFingersPositionAction", goal)

    @property
    def finger_action(self) -> str:
        return f"/{self.config.name}_driver/fingers_action/finger_positions"

    @staticmethod
    def base_grasp(grasp: GraspOut, base_from_camera: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """The grasp's base-frame rotation and translation: the service's own when it sent them
        (the request carried camera_pose), else the camera-frame grasp moved by base_from_camera."""
        if grasp.rotation_base is not None and grasp.translation_base is not None:
            return np.asarray(grasp.rotation_base), np.asarray(grasp.translation_base)
        if base_from_camera is None:
            raise ValueError("the grasp has no base-frame pose: send camera_pose with the request or give base_from_camera")
        return base_from_camera[:3, :3] @ np.asarray(grasp.rotation), base_from_camera[:3, :3] @ np.asarray(
            grasp.translation
        ) + base_from_camera[:3, 3]

    def tool_poses(self, grasp: GraspOut, base_from_camera: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Base-frame tool poses of the plan's arm steps for one grasp."""
        rotation, translation = self.base_grasp(grasp, base_from_camera)
        approach = rotation[:, 0]
        fingertip = translation + grasp.depth * approach
        tool = z_approach_from_graspnet(rotation)
        at_grasp = fingertip - self.config.hand.tool_offset * approach
        poses = {
            "pregrasp": _pose(tool, at_grasp - self.config.pregrasp_distance * approach),
            "grasp": _pose(tool, at_grasp),
            "lift": _pose(tool, at_grasp + [0.0, 0.0, self.config.lift_height]),
        }
        poses["retreat"] = _pose(tool, poses["lift"][:3, 3] - self.config.pregrasp_distance * approach)
        return poses

    def check(self, grasp: GraspOut, base_from_camera: np.ndarray | None = None, with_arm: bool = True) -> tuple[str | None, dict, dict]:
        """None if the grasp passes every safety check, else the reason; the tool poses and their
        IK solutions. ``with_arm=False`` checks only what the hand needs (its stroke, no approach
        from below, the fingertips and the palm above the table): a hand without its arm, as in simulation."""
        config = self.config
        if grasp.width > config.hand.stroke:
            return f"too wide: {grasp.width:.3f} m exceeds the {config.hand.name} stroke {config.hand.stroke:.3f} m", {}, {}
        poses = self.tool_poses(grasp, base_from_camera)
        approach = poses["grasp"][:3, 2]  # tool z is the approach
        if approach[2] > config.max_upward_approach:
            return f"approach from below the table (approach z component {approach[2]:.2f})", {}, {}
        fingertip = poses["grasp"][:3, 3] + config.hand.tool_offset * approach
        if with_arm:
            pitch = np.degrees(abs(np.arcsin(np.clip(poses["grasp"][0, 2], -1.0, 1.0))))
            if pitch > config.max_euler_pitch_deg:
                return (
                    f"Euler-singular: ThetaY {pitch:.0f} deg (approach along the base x axis), past {config.max_euler_pitch_deg:.0f}",
                    poses,
                    {},
                )
            lower, upper = np.asarray(config.workspace_lower), np.asarray(config.workspace_upper)
            for name, point in [("grasp point", fingertip)] + [(n, p[:3, 3]) for n, p in poses.items()]:
                if np.any(point < lower) or np.any(point > upper):
                    return f"outside the workspace: {name} at {np.round(point, 3).tolist()}", poses, {}
        if fingertip[2] < config.table_height + config.table_clearance:
            return f"too close to the table: fingertips at z {fingertip[2]:.3f} m", poses, {}
        # A side grasp low over the table drags the palm along it (the simulated hand alone showed it).
        palm = min(poses["pregrasp"][2, 3], poses["grasp"][2, 3]) - config.hand.palm_radius
        if palm < config.table_height + config.table_clearance:
            return f"the palm would touch the table: its lowest point at z {palm:.3f} m", poses, {}
        if not with_arm:
            return None, poses, {}
        joints = {}
        if config.robot.startswith("j2n6"):
            seed = HOME_JOINTS
            for name in ("pregrasp", "grasp", "lift", "retreat"):
                solution = inverse_kinematics(poses[name], seed=seed)
                if not solution.success:
                    return f"unreachable: no IK solution for the {name} pose ({solution.position_error * 1000:.0f} mm off)", poses, {}
                joints[name] = solution.joints.tolist()
                seed = solution.joints
        return None, poses, joints

    def plan(
        self,
        grasps: list[GraspOut],
        base_from_camera: np.ndarray | None = None,
        with_arm: bool = True,
        avoid: np.ndarray | None = None,
    ) -> tuple[Plan | None, list[tuple[GraspOut, str]]]:
        """The best-scoring grasp that passes every check (``check``), its plan, and why the others
        were refused. ``base_from_camera`` may be left out when the service answered with base-frame
        poses. ``avoid``: the base-frame grasp points (K, 3) of the attempts that failed on this
        pile; a grasp within ``retry_distance`` of one is refused."""
        rejected = []
        failed = np.zeros((0, 3)) if avoid is None else np.asarray(avoid, dtype=float).reshape(-1, 3)
        for grasp in sorted(grasps, key=lambda g: -g.score):
            if len(failed):
                nearest = float(np.min(np.linalg.norm(failed - self.base_grasp(grasp, base_from_camera)[1], axis=1)))
                if nearest < self.config.retry_distance:
                    rejected.append((grasp, f"tried before: {nearest * 1000:.0f} mm from a grasp that failed"))
                    continue
            reason, poses, joints = self.check(grasp, base_from_camera, with_arm)
            if reason is not None:
                rejected.append((grasp, reason))
                continue
            opened = self.config.turns_for_width(grasp.width + self.config.open_margin)
            closed = self.config.hand.closed_turns
            steps = [
                self._finger_step("open", opened),
                self._arm_step("pregrasp", poses["pregrasp"], opened),
                self._arm_step("grasp", poses["grasp"], opened),
                self._finger_step("close", closed),
                self._arm_step("lift", poses["lift"], closed),
                self._arm_step("retreat", poses["retreat"], closed),
            ]
            return Plan(grasp, steps, joints), rejected
        return None, rejected
