"""The simulated Jaco2 (issue #13): its URDF, made from the project's kinematics, against Kinova's
published one (read from ../shared/reference, never copied) and against the adapter's FK."""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pybullet
import pytest
from scipy.spatial.transform import Rotation

from clients.jaco2.adapter import AdapterConfig, Jaco2Adapter
from clients.jaco2.kinematics import HOME_JOINTS, forward_kinematics
from clients.jaco2.rosbridge import ExecutionAborted
from clients.schemas import GraspOut
from tools.robot.jaco2_sim import (
    ATTEMPT_OUTCOMES,
    SimulatedJaco2,
    SimulationExecutor,
    euler_errors,
    jaco2_urdf,
    turns_to_angle,
)

REFERENCE = Path(__file__).resolve().parents[3] / "shared" / "reference" / "kinova" / "j2n6s300.urdf"
ARM_JOINTS = [f"j2n6s300_joint_{index}" for index in range(1, 7)]


def _origin(joint) -> np.ndarray:
    origin = joint.find("origin")
    transform = np.eye(4)
    transform[:3, :3] = Rotation.from_euler("xyz", [float(v) for v in origin.get("rpy", "0 0 0").split()]).as_matrix()
    transform[:3, 3] = [float(v) for v in origin.get("xyz").split()]
    return transform


def urdf_forward_kinematics(text: str, joints: np.ndarray, tool: str = "j2n6s300_joint_end_effector") -> np.ndarray:
    """Base -> tool pose of a URDF's arm chain at Kinova joint angles (revolute about each axis)."""
    chain = {joint.get("name"): joint for joint in ET.fromstring(text).findall("joint")}
    pose = np.eye(4)
    for name, angle in zip(ARM_JOINTS, joints):
        axis = np.array([float(v) for v in chain[name].find("axis").get("xyz").split()])
        motion = np.eye(4)
        motion[:3, :3] = Rotation.from_rotvec(axis * angle).as_matrix()
        pose = pose @ _origin(chain[name]) @ motion
    return pose @ _origin(chain[tool])


def _configurations(count: int = 20) -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    lower, upper = np.radians([0, 50, 25, 0, 0, 0]), np.radians([360, 310, 335, 360, 360, 360])
    return [HOME_JOINTS, *rng.uniform(lower, upper, (count, 6))]


def _pose_error(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3])), float(np.degrees(Rotation.from_matrix(a[:3, :3].T @ b[:3, :3]).magnitude()))


@pytest.mark.skipif(not REFERENCE.exists(), reason="Kinova's reference URDF is not beside the repository")
def test_the_simulated_arm_matches_kinovas_urdf_chain_and_kinematics():
    ours, theirs = jaco2_urdf(), REFERENCE.read_text()
    for joints in _configurations():
        millimetres, degrees = _pose_error(urdf_forward_kinematics(ours, joints), urdf_forward_kinematics(theirs, joints))
        assert millimetres * 1000 < 1.0 and degrees < 0.5, (joints, millimetres, degrees)
    limits = {j.get("name"): j.find("limit") for j in ET.fromstring(theirs).findall("joint") if j.find("limit") is not None}
    for j in ET.fromstring(ours).findall("joint"):
        if j.get("name") in ("j2n6s300_joint_2", "j2n6s300_joint_3"):  # the two limited joints
            for bound in ("lower", "upper"):
                assert float(j.find("limit").get(bound)) == pytest.approx(float(limits[j.get("name")].get(bound)), abs=np.radians(0.5))


def test_pybullet_loads_the_arm_and_its_tool_pose_is_the_adapters_forward_kinematics(tmp_path):
    path = tmp_path / "j2n6s300.urdf"
    path.write_text(jaco2_urdf())
    client = pybullet.connect(pybullet.DIRECT)
    try:
        arm = pybullet.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
        names = {
            pybullet.getJointInfo(arm, i, physicsClientId=client)[1].decode(): i
            for i in range(pybullet.getNumJoints(arm, physicsClientId=client))
        }
        tool = names["j2n6s300_joint_end_effector"]
        for joints in _configurations():
            for name, angle in zip(ARM_JOINTS, joints):
                pybullet.resetJointState(arm, names[name], angle, physicsClientId=client)
            position, quaternion = pybullet.getLinkState(arm, tool, computeForwardKinematics=True, physicsClientId=client)[4:6]
            simulated = np.eye(4)
            simulated[:3, :3], simulated[:3, 3] = Rotation.from_quat(quaternion).as_matrix(), position
            millimetres, degrees = _pose_error(simulated, forward_kinematics(joints))
            assert millimetres * 1000 < 1.0 and degrees < 0.5, (joints, millimetres, degrees)
        assert {f"j2n6s300_joint_finger_{k}" for k in (1, 2, 3)} <= set(names)
    finally:
        pybullet.disconnect(client)
    assert turns_to_angle(6800) == pytest.approx(np.radians(80)) and turns_to_angle(0) == 0


def _grasp_plan(translation, approach=(0.0, 0.0, -1.0), closing=(1.0, 0.0, 0.0)):
    approach, closing = np.asarray(approach), np.asarray(closing)
    rotation = np.stack([approach, closing, np.cross(approach, closing)], axis=1)
    grasp = GraspOut(
        instance_id=1, score=0.9, collision_free_probability=0.9, width=0.05, depth=0.02, height=0.02,
        translation=tuple(translation), rotation=tuple(map(tuple, rotation.tolist())),
        quaternion=tuple(Rotation.from_matrix(rotation).as_quat().tolist()), approach=tuple(approach), closing=tuple(closing),
    )  # fmt: skip
    plan, rejected = Jaco2Adapter().plan([grasp], np.eye(4))
    assert plan is not None, rejected
    return plan


def test_the_simulation_executor_runs_a_plan_the_way_the_driver_reports_it():
    client = pybullet.connect(pybullet.DIRECT)
    try:
        arm = SimulatedJaco2(client)
        plan = _grasp_plan([0.3, -0.3, 0.12])
        assert SimulationExecutor(arm).execute(plan) == [step.name for step in plan.steps]
        retreat = next(step for step in plan.steps if step.name == "retreat").goal["pose"]["pose"]
        np.testing.assert_allclose(arm.tool_pose()[:3, 3], [retreat["position"][k] for k in "xyz"], atol=0.01)
        assert np.all(arm.finger_angles() > np.radians(60))  # closed on nothing: near the 80 deg of 6800 turns
        far = _grasp_plan([0.3, -0.3, 0.12])
        far.steps[1].goal["pose"]["pose"]["position"] = {"x": 1.5, "y": 0.0, "z": 0.3}  # out of reach
        with pytest.raises(ExecutionAborted, match="pregrasp.*no IK solution"):
            SimulationExecutor(arm).execute(far)
    finally:
        pybullet.disconnect(client)


def test_euler_errors_compare_angles_as_the_driver_does():
    goal = Rotation.from_euler("XYZ", [0.1, 0.2, 3.1]).as_matrix()
    near = Rotation.from_euler("XYZ", [0.1, 0.2, -3.1]).as_matrix()  # 2 pi - 6.2 rad apart: wrapped
    assert np.degrees(euler_errors(near, goal)).max() == pytest.approx(np.degrees(2 * np.pi - 6.2), abs=1e-6)


@pytest.mark.parametrize(
    "pick_target, camera", [(False, "stand"), (True, "stand"), (False, "hand")], ids=["whole scene", "target by pixel", "eye in hand"]
)
def test_one_arm_episode_end_to_end_lifts_an_object(pick_target, camera):
    """Service on loopback -> clients.http -> clients.jaco2 plan -> simulated arm -> a lifted mug
    (within 8 attempts, inside the clutter experiment's budget of 15 for a pile: the weights bundled
    in session 17 lift it at the first attempt from the stand, at the sixth eye in hand, after a
    slip, three collisions and a miss; the weights before them within five); by pixel, the
    service's /grasps/0 names the mug; eye in hand, the capture is taken from the tool."""
    from clients.http import GraspClient
    from model.data.objects import scaled_mesh, usable_objects
    from model.data.render import random_albedos
    from model.data.scenes import TableSimulation, drop_objects
    from model.geometry.camera import D435_NOMINAL
    from model.geometry.frames import look_at
    from service.app import create_app
    from service.core import Settings
    from tests.service.service_helpers import ServerThread
    from tools.robot.arm_experiment import camera_setup
    from tools.robot.jaco2_sim import arm_attempt, service_source, world_from_arm_base

    rng = np.random.default_rng(0)
    mug = next(spec for spec in usable_objects("novel") if spec.name == "mug")
    with TableSimulation() as simulation, ServerThread(create_app(Settings())) as url, GraspClient(url) as client:
        drop_objects(simulation, [mug], rng)
        albedos = random_albedos(rng, 1)
        arm = SimulatedJaco2(simulation.client, world_from_arm_base())
        calibration, rest = camera_setup(camera, arm.world_from_base, look_at(np.array([-0.3, 0.35, 0.55]), np.zeros(3)))
        adapter = Jaco2Adapter(AdapterConfig(table_height=0.0))
        scene = lambda: ([scaled_mesh(mug).transform(pose) for pose in simulation.poses()], albedos)  # noqa: E731
        attempts = []
        for _ in range(8):
            arm.reset(rest)
            attempt = arm_attempt(
                service_source(client), simulation, arm, adapter, calibration, D435_NOMINAL[(640, 480)], scene, rng, pick_target
            )
            attempts.append(attempt)
            if attempts[-1].outcome == "success":
                break
    assert attempts[-1].outcome == "success", [attempt.outcome for attempt in attempts]
    assert attempts[-1].steps_done == ["open", "pregrasp", "grasp", "close", "lift", "retreat"]
    assert attempts[-1].target_body == (attempts[-1].lifted_body if pick_target else None)


def test_the_hand_yaml_is_calibrated_on_the_simulated_hand():
    from clients.jaco2.adapter import HandConfig
    from tools.robot.jaco2_sim import measure_hand

    measured, hand = measure_hand(), HandConfig.load("kg3")
    assert hand.stroke == pytest.approx(measured.stroke, abs=1e-3)
    assert hand.tool_offset == pytest.approx(measured.tool_offset, abs=1e-3)
    depths = np.array(list(measured.contact_depth.values()))
    assert np.all((depths > 0.055) & (depths < 0.075))  # the tips close 6-7 cm ahead of the tool frame


def test_the_hands_collision_gripper_holds_the_simulated_fingers():
    """kinova-kg3.yaml, the service's boxes of the KG-3 (kg3.yaml's collision_gripper): as tall as
    fingers 2 and 3 stand apart with their pads, each finger box as thick as a pad plus what the
    adapter opens beyond the grasp's width on that side, starting where the fingers do."""
    from clients.jaco2.adapter import AdapterConfig, HandConfig
    from model.geometry.gripper import load_gripper
    from tools.robot.jaco2_sim import FINGER_PAD, FINGER_Y

    hand = HandConfig.load("kg3")
    boxes = load_gripper(hand.collision_gripper)
    assert boxes.height == pytest.approx(2 * FINGER_Y + FINGER_PAD[1])
    assert boxes.finger_width == pytest.approx(FINGER_PAD[0] + AdapterConfig().open_margin / 2)
    # The fingers start at the tool frame, tool_offset behind their tips, and the tips sit one grasp
    # depth past the grasp point: the boxes start there for the network's typical depths, 2-3 cm.
    assert hand.tool_offset - 0.03 <= boxes.base_depth <= hand.tool_offset - 0.02


def test_an_arm_driven_into_the_table_has_collided_and_aborts():
    from model.data.scenes import TableSimulation
    from tools.robot.jaco2_sim import world_from_arm_base

    with TableSimulation() as simulation:
        arm = SimulatedJaco2(simulation.client, world_from_arm_base())
        free = _grasp_plan([0.3, -0.3, 0.12])  # in the arm's base frame: above the table at world x -0.15
        SimulationExecutor(arm).execute(free)
        assert not arm.collided(simulation.table, simulation.bodies)
        arm.reset(HOME_JOINTS)
        arm.clear_contacts()
        into = _grasp_plan([0.3, -0.3, 0.12])
        for step in into.steps[1:3]:  # pre-grasp and grasp 5 cm below the table top
            step.goal["pose"]["pose"]["position"]["z"] = -0.05
        with pytest.raises(ExecutionAborted, match="stalled|not there|reached"):
            SimulationExecutor(arm).execute(into)
        assert arm.collided(simulation.table, simulation.bodies)


def test_the_hand_alone_lifts_a_block_and_driven_into_the_table_has_collided():
    from model.data.scenes import TableSimulation
    from tools.robot.jaco2_sim import FloatingExecutor, FloatingKG3, goal_pose, kg3_hand_urdf

    assert "joint_1" not in kg3_hand_urdf() and kg3_hand_urdf().count("_joint_finger_") == 3  # the hand, not the arm
    down, closing = np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])
    rotation = np.stack([down, closing, np.cross(down, closing)], axis=1)
    grasp = GraspOut(
        instance_id=1, score=0.9, collision_free_probability=0.9, width=0.05, depth=0.02, height=0.02,
        translation=(0.0, 0.0, 0.07), rotation=tuple(map(tuple, rotation.tolist())),
        quaternion=tuple(Rotation.from_matrix(rotation).as_quat().tolist()), approach=tuple(down), closing=tuple(closing),
    )  # fmt: skip  # top-down across a 4 x 4 x 8 cm block standing on the table (world = the plan's base frame)
    with TableSimulation() as simulation:
        client = simulation.client
        shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.02, 0.02, 0.04], physicsClientId=client)
        block = pybullet.createMultiBody(0.1, shape, basePosition=[0.0, 0.0, 0.04], physicsClientId=client)
        pybullet.changeDynamics(block, -1, lateralFriction=0.8, physicsClientId=client)
        hand = FloatingKG3(client)
        plan, rejected = Jaco2Adapter(AdapterConfig(table_height=0.0)).plan([grasp], np.eye(4), with_arm=False)
        assert plan is not None, rejected
        executor = FloatingExecutor(hand)
        assert executor.execute(plan) == [step.name for step in plan.steps]
        assert block in executor.between_fingers_at_close
        np.testing.assert_allclose(hand.tool_pose()[:3, 3], goal_pose(plan.steps[-1])[:3, 3], atol=0.01)
        assert pybullet.getAABB(block, physicsClientId=client)[0][2] > 0.05  # lifted and held
        assert not hand.collided(simulation.table, [block])
        hand.reset()
        hand.clear_contacts()
        into = Jaco2Adapter(AdapterConfig(table_height=-0.2)).plan([grasp], np.eye(4), with_arm=False)[0]  # believes the table lower
        for step in into.steps[1:3]:
            step.goal["pose"]["pose"]["position"].update(x=0.2, z=0.03)  # beside the block, the fingertips below the table top
        FloatingExecutor(hand).execute(into)
        assert hand.collided(simulation.table, [block])


def test_an_arm_scene_writes_a_row_per_attempt_and_resumes(tmp_path):
    import functools

    from model.evaluation.peers import make_method
    from model.evaluation.records import CsvLog
    from model.evaluation.robot.simulation import ExperimentConfig, run_experiment
    from model.geometry.gripper import load_gripper
    from tools.robot.arm_experiment import ARM_COLUMNS, make_players, run_arm_scene
    from tools.robot.jaco2_sim import method_source

    config = ExperimentConfig(object_counts=(3,), scenes_per_count=1, max_attempts=2)
    players = {"geometric": functools.partial(run_arm_scene, method_source(make_method("geometric", load_gripper())), config=config)}
    log = CsvLog(tmp_path / "arm_attempts.csv", ARM_COLUMNS)
    run_experiment(log, players, config)
    rows = log.rows()
    assert 1 <= len(rows) <= 2 and rows[-1]["scene_done"] == "1"
    assert all(row["outcome"] in ATTEMPT_OUTCOMES and float(row["seconds"]) > 0 for row in rows)
    assert all(
        (row["success"] == "1") == (row["outcome"] == "success") and (row["object"] != "") == (row["success"] == "1") for row in rows
    )
    assert all(row["gripped"] != "" for row in rows if row["outcome"] == "slip")
    assert all(row["gripped"] == "" for row in rows if row["outcome"] in ("missed", "no grasp", "rejected"))
    run_experiment(log, players, config)  # finished: nothing is redone
    assert len(log.rows()) == len(rows)
    whole_scene = players["geometric"].args[0]
    any_object = lambda frame, base_from_camera, pixel: whole_scene(frame, base_from_camera, None)  # noqa: E731 - ignores the target
    target_players = make_players({"stand-in": any_object}, config, pick_target=True)  # as --target builds them
    assert list(target_players) == ["stand-in_target"] and target_players["stand-in_target"].keywords["pick_target"]
    assert make_players({"sscl": any_object}, config, camera="hand")["sscl_hand"].keywords["camera"] == "hand"
    assert make_players({"sscl": any_object}, config, hand_only=True)["sscl_kg3"].keywords["hand_only"]
    run_experiment(log, target_players, config)
    targeted = [row for row in log.rows() if row["method"] == "stand-in_target"]
    assert targeted and all(row["target"] != "" for row in targeted)
    assert all(row["picked_target"] == str(int(row["object"] == row["target"] and row["success"] == "1")) for row in targeted)


def test_a_grasp_that_missed_is_not_tried_again_on_the_same_pile():
    """The scene loop's retry memory: a source that proposes one grasp in the air beside the pile
    misses with it, and is then refused it as tried before, which ends the scene; without the
    memory the arm misses with it again."""
    from model.evaluation.robot.simulation import ExperimentConfig
    from tools.robot.arm_experiment import run_arm_scene

    def in_the_air(frame, base_from_camera, pixel):
        plan = _grasp_plan([0.3, -0.3, 0.12])  # in the base frame, 12 cm above the table, away from the pile
        camera_from_base = np.linalg.inv(base_from_camera)
        base = plan.grasp
        translation = camera_from_base[:3, :3] @ np.asarray(base.translation) + camera_from_base[:3, 3]
        rotation = camera_from_base[:3, :3] @ np.asarray(base.rotation)
        return [
            base.model_copy(
                update={
                    "translation": tuple(translation),
                    "rotation": tuple(map(tuple, rotation)),
                    "translation_base": base.translation,
                    "rotation_base": base.rotation,
                }
            )
        ]

    config = ExperimentConfig(object_counts=(2,), scenes_per_count=1, max_attempts=2)
    remembered = list(run_arm_scene(in_the_air, 2, 0, config))
    assert [row["outcome"] for row in remembered] == ["missed", "rejected"]
    assert remembered[1]["reason"].startswith("tried before: 0 mm") and remembered[1]["scene_done"] == 1
    forgotten = list(run_arm_scene(in_the_air, 2, 0, config, retry_memory=False))
    assert [row["outcome"] for row in forgotten] == ["missed", "missed"]


def test_floating_rows_take_each_method_from_the_last_file_that_has_it(tmp_path):
    from model.evaluation.records import CsvLog
    from model.evaluation.robot.simulation import ATTEMPT_COLUMNS
    from tools.robot.arm_experiment import floating_rows

    def write(name, rows):
        log = CsvLog(tmp_path / name, ATTEMPT_COLUMNS)
        for method, success in rows:
            log.append(**{**dict.fromkeys(ATTEMPT_COLUMNS, 0), "method": method, "success": success})
        return tmp_path / name

    old = write("old.csv", [("geometric", 1), ("sscl", 0), ("sscl", 0)])
    new = write("new.csv", [("sscl", 1)])
    rows = floating_rows([old, new])
    assert sorted((row["method"], row["success"]) for row in rows) == [("geometric", "1"), ("sscl", "1")]
    with pytest.raises(FileNotFoundError, match="missing.csv"):
        floating_rows([tmp_path / "missing.csv"])
