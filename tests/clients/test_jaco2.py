"""Jaco2 kinematics, frames and the safety checks of the motion plan."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from clients.conventions import graspnet_from_z_approach, z_approach_from_graspnet
from clients.jaco2.adapter import AdapterConfig, Calibration, HandConfig, Jaco2Adapter
from clients.jaco2.kinematics import HOME_JOINTS, forward_kinematics, inverse_kinematics, kinova_euler, rotation_from_kinova_euler
from clients.schemas import GraspOut

HOME_POSITION = np.array([0.2123, -0.2572, 0.5096])
HOME_THETA = np.array([1.6377, 1.1132, 0.1341])


def test_forward_kinematics_of_the_home_joints_matches_the_published_home_pose():
    pose = forward_kinematics(HOME_JOINTS)
    assert np.linalg.norm(pose[:3, 3] - HOME_POSITION) < 0.005
    difference = Rotation.from_matrix(pose[:3, :3].T @ rotation_from_kinova_euler(HOME_THETA))
    assert np.degrees(difference.magnitude()) < 2.0


def test_inverse_kinematics_round_trips_on_reachable_poses():
    rng = np.random.default_rng(0)
    for _ in range(4):
        joints = HOME_JOINTS + rng.uniform(-0.4, 0.4, 6)
        target = forward_kinematics(joints)
        solution = inverse_kinematics(target, seed=HOME_JOINTS)
        assert solution.success, (solution.position_error, solution.angle_error)
        reached = forward_kinematics(solution.joints)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-3
        assert np.all(solution.joints[1:3] >= np.radians([47, 19]) - 1e-9) and np.all(solution.joints[1:3] <= np.radians([313, 341]) + 1e-9)


def test_kinova_euler_is_scipy_intrinsic_xyz_and_round_trips():
    rng = np.random.default_rng(1)
    for angles in rng.uniform(-1.2, 1.2, (20, 3)):
        rotation = rotation_from_kinova_euler(angles)
        rx, ry, rz = (Rotation.from_euler(axis, a).as_matrix() for axis, a in zip("xyz", angles))
        np.testing.assert_allclose(rotation, rx @ ry @ rz, atol=1e-12)
        np.testing.assert_allclose(kinova_euler(rotation), angles, atol=1e-9)
        quaternion = Rotation.from_matrix(rotation).as_quat()
        np.testing.assert_allclose(Rotation.from_quat(quaternion).as_euler("XYZ"), angles, atol=1e-9)


def _grasp(translation, approach, closing, width=0.05, score=0.9) -> GraspOut:
    rotation = np.stack([approach, closing, np.cross(approach, closing)], axis=1)
    return GraspOut(
        instance_id=1,
        score=score,
        collision_free_probability=0.9,
        width=width,
        depth=0.02,
        height=0.02,
        translation=tuple(translation),
        rotation=tuple(map(tuple, rotation.tolist())),
        quaternion=tuple(Rotation.from_matrix(rotation).as_quat().tolist()),
        approach=tuple(approach),
        closing=tuple(closing),
    )


DOWN = np.array([0.0, 0.0, -1.0])


def test_a_top_down_grasp_gives_a_tool_pose_whose_z_points_down():
    adapter = Jaco2Adapter()
    grasp = _grasp([0.3, -0.3, 0.1], DOWN, np.array([1.0, 0, 0]))
    poses = adapter.tool_poses(grasp, np.eye(4))  # camera frame = base frame here
    np.testing.assert_allclose(poses["grasp"][:3, 2], DOWN)
    np.testing.assert_allclose(poses["grasp"][:3, 0], [1.0, 0, 0])
    assert poses["pregrasp"][2, 3] == pytest.approx(poses["grasp"][2, 3] + 0.10)
    assert poses["lift"][2, 3] == pytest.approx(poses["grasp"][2, 3] + 0.10)
    np.testing.assert_allclose(
        z_approach_from_graspnet(np.stack([DOWN, [1.0, 0, 0], np.cross(DOWN, [1.0, 0, 0])], 1)), poses["grasp"][:3, :3]
    )


def test_unreachable_below_table_and_too_wide_grasps_are_rejected_with_reasons():
    adapter = Jaco2Adapter(AdapterConfig(table_height=0.0))
    good = _grasp([0.3, -0.3, 0.12], DOWN, np.array([1.0, 0, 0]), score=0.5)
    unreachable = _grasp([1.5, 0.0, 0.3], DOWN, np.array([1.0, 0, 0]), score=0.95)
    from_below = _grasp([0.3, -0.3, 0.12], -DOWN, np.array([1.0, 0, 0]), score=0.9)
    too_wide = _grasp([0.3, -0.3, 0.12], DOWN, np.array([1.0, 0, 0]), width=0.3, score=0.8)
    plan, rejected = adapter.plan([good, unreachable, from_below, too_wide], np.eye(4))
    reasons = {round(g.score, 2): reason for g, reason in rejected}
    assert "outside the workspace" in reasons[0.95] or "unreachable" in reasons[0.95]
    assert "below" in reasons[0.9]
    assert "too wide" in reasons[0.8]
    assert plan is not None and plan.grasp.score == 0.5
    assert [s.name for s in plan.steps] == ["open", "pregrasp", "grasp", "close", "lift", "retreat"]
    far = _grasp([1.1, 0.0, 0.3], DOWN, np.array([1.0, 0, 0]), score=0.7)
    roomy = Jaco2Adapter(AdapterConfig(workspace_lower=(-2, -2, -1), workspace_upper=(2, 2, 2)))
    reason, _, _ = roomy.check(far, np.eye(4))
    assert reason is not None and "unreachable" in reason


def test_a_grasp_near_one_that_failed_is_refused_and_the_next_one_planned():
    """``plan``'s ``avoid``: the grasp points (base frame) of the attempts that failed on this pile.
    The best grasp, 1 cm from one of them, is refused as tried before; the next, 5 cm away, is
    planned; without ``avoid``, the best is."""
    adapter = Jaco2Adapter(AdapterConfig(table_height=0.0))
    camera = np.eye(4)
    camera[:3, 3] = [0.01, 0.0, 0.0]  # a camera frame apart from the base frame: the points compare in the base's
    best = _grasp([0.3, -0.3, 0.12], DOWN, np.array([1.0, 0, 0]), score=0.9)
    other = _grasp([0.3, -0.25, 0.12], DOWN, np.array([1.0, 0, 0]), score=0.6)
    failed = np.array([[0.32, -0.3, 0.12], [0.0, 0.5, 0.1]])  # the first 1 cm from the best's point in the base frame
    plan, rejected = adapter.plan([other, best], camera, avoid=failed)
    assert plan.grasp.score == 0.6
    assert [(g.score, reason) for g, reason in rejected] == [(0.9, "tried before: 10 mm from a grasp that failed")]
    assert adapter.plan([other, best], camera)[0].grasp.score == 0.9
    assert adapter.plan([other, best], camera, avoid=np.zeros((0, 3)))[0].grasp.score == 0.9


def test_a_side_grasp_low_over_the_table_is_refused_for_the_palm_and_the_hand_alone_skips_the_arms_checks():
    adapter = Jaco2Adapter(AdapterConfig(table_height=0.0))
    sideways = np.array([1.0, 0.0, 0.0])  # the approach along the table, closing across it (z)
    low = _grasp([0.3, -0.3, 0.05], sideways, np.array([0.0, 0.0, 1.0]))  # palm centre 5 cm up: its 4 cm body scrapes
    high = _grasp([0.3, -0.3, 0.09], sideways, np.array([0.0, 0.0, 1.0]))
    reason, _, _ = adapter.check(low, np.eye(4), with_arm=False)
    assert reason is not None and "palm would touch the table" in reason
    assert adapter.check(high, np.eye(4), with_arm=False)[0] is None
    unreachable = _grasp([1.5, 0.0, 0.3], DOWN, np.array([1.0, 0, 0]))  # past the arm's reach and workspace
    assert adapter.check(unreachable, np.eye(4))[0] is not None
    assert adapter.check(unreachable, np.eye(4), with_arm=False)[0] is None  # nothing about it troubles the hand


def test_eye_in_hand_calibration_composes_with_the_tool_pose(tmp_path):
    path = tmp_path / "handeye.yaml"
    path.write_text("transformation: {x: 0.0, y: 0.05, z: 0.1, qx: 0.0, qy: 0.0, qz: 0.0, qw: 1.0}\n")
    calibration = Calibration.from_yaml(path)
    tool = forward_kinematics(HOME_JOINTS)
    expected = tool @ np.array([[1, 0, 0, 0], [0, 1, 0, 0.05], [0, 0, 1, 0.1], [0, 0, 0, 1.0]])
    np.testing.assert_allclose(calibration.base_from_camera(tool), expected)
    with pytest.raises(ValueError, match="tool pose"):
        calibration.base_from_camera(None)
    path.write_text("T_base_cam: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n")
    np.testing.assert_allclose(Calibration.from_yaml(path).base_from_camera(), np.eye(4))
    path.write_text("T_base_cam: [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n")
    with pytest.raises(ValueError, match="rotation"):
        Calibration.from_yaml(path)


def test_finger_goals_and_robot_types():
    config = AdapterConfig(robot="j2n6s200")
    adapter = Jaco2Adapter(config)
    grasp = _grasp([0.3, -0.3, 0.12], DOWN, np.array([1.0, 0, 0]), width=0.06)
    plan, _ = adapter.plan([grasp], np.eye(4))
    close = plan.steps[3]
    assert close.action == "/j2n6s200_driver/fingers_action/finger_positions"
    assert close.goal == {"fingers": {"finger1": 6800.0, "finger2": 6800.0, "finger3": 0.0}}
    arm = plan.steps[1]
    assert arm.action == "/j2n6s200_driver/pose_action/tool_pose" and arm.goal["pose"]["header"]["frame_id"] == "j2n6s200_link_base"
    assert set(arm.goal) == {"pose"} and set(arm.goal["pose"]["pose"]["orientation"]) == {"x", "y", "z", "w"}
    assert 0 < config.turns_for_width(0.08) < 6800 and config.turns_for_width(0.0) == 6800 and config.turns_for_width(1.0) == 0
    with pytest.raises(ValueError, match="robot"):
        AdapterConfig(robot="ur5")


def test_robot_name_prefixes_the_actions_and_the_base_frame(tmp_path):
    adapter = Jaco2Adapter(AdapterConfig(robot_name="left_arm"))
    plan, _ = adapter.plan([_grasp([0.3, -0.3, 0.12], DOWN, np.array([1.0, 0, 0]), width=0.06)], np.eye(4))
    assert {step.action.split("/")[1] for step in plan.steps} == {"left_arm_driver"}
    assert plan.steps[1].goal["pose"]["header"]["frame_id"] == "left_arm_link_base"
    path = tmp_path / "adapter.yaml"
    path.write_text("robot: j2n6s300\nrobot_name: right_arm\nhand: kg3\n")
    config = AdapterConfig.from_yaml(path)
    assert config.base_frame == "right_arm_link_base" and config.hand == HandConfig.load("kg3")


def test_the_hand_comes_from_its_yaml_and_bounds_the_opening(tmp_path):
    hand = HandConfig.load("kg3")
    assert (hand.name, hand.stroke, hand.tool_offset, hand.palm_radius) == ("kinova-kg3", 0.17, 0.068, 0.04)
    assert hand.collision_gripper == "kinova-kg3"  # the service's boxes of this hand, asked for with every request
    narrow = tmp_path / "narrow.yaml"
    narrow.write_text("name: narrow\nstroke: 0.05\ntool_offset: 0.12\nclosed_turns: 6800\n")
    adapter = Jaco2Adapter(AdapterConfig(hand=HandConfig.load(narrow)))
    grasp = _grasp([0.3, -0.3, 0.12], DOWN, np.array([1.0, 0, 0]), width=0.06)
    reason, _, _ = adapter.check(grasp, np.eye(4))
    assert reason.startswith("too wide") and "narrow" in reason
    wide = Jaco2Adapter()  # the KG-3 takes it; its tool frame sits tool_offset behind the fingertips
    poses = wide.tool_poses(grasp, np.eye(4))
    fingertip = np.asarray(grasp.translation) + grasp.depth * DOWN
    np.testing.assert_allclose(poses["grasp"][:3, 3], fingertip - hand.tool_offset * DOWN, atol=1e-9)
    for text, problem in (
        ("name: x\nstroke: -1\ntool_offset: 0.1\nclosed_turns: 1\n", "stroke"),
        ("name: x\ngrip: 1\n", "unknown"),
        ("name: x\nstroke: 0.1\ntool_offset: 0.1\nclosed_turns: 1\ncollision_gripper: 3\n", "collision_gripper"),
    ):
        narrow.write_text(text)
        with pytest.raises(ValueError, match=problem):
            HandConfig.load(narrow)
    with pytest.raises(ValueError, match="neither"):
        HandConfig.load("kg9")


def test_the_z_approach_convention_inverts_the_graspnet_frame():
    rotations = Rotation.random(20, random_state=0).as_matrix()
    tool = z_approach_from_graspnet(rotations)
    np.testing.assert_allclose(tool[:, :, 2], rotations[:, :, 0])  # tool z = approach
    np.testing.assert_allclose(tool[:, :, 0], rotations[:, :, 1])  # tool x = closing
    np.testing.assert_allclose(np.linalg.det(tool), 1.0)
    np.testing.assert_allclose(graspnet_from_z_approach(tool), rotations)


def _plan():
    adapter = Jaco2Adapter()
    plan, _ = adapter.plan([_grasp([0.3, -0.3, 0.12], DOWN, np.array([1.0, 0, 0]), width=0.06)], np.eye(4))
    return plan


def test_rosbridge_executor_sends_kinova_goals_to_a_real_protocol_peer():
    from clients.jaco2.rosbridge import RosbridgeExecutor
    from tests.clients.rosbridge_peer import RosbridgePeer

    plan = _plan()
    with RosbridgePeer() as peer:
        done = RosbridgeExecutor(f"ws://127.0.0.1:{peer.port}", timeout=10).execute(plan)
    assert done == ["open", "pregrasp", "grasp", "close", "lift", "retreat"]
    arm = [goal for server, goal in peer.goals if server == "/j2n6s300_driver/pose_action/tool_pose"]
    fingers = [goal for server, goal in peer.goals if server == "/j2n6s300_driver/fingers_action/finger_positions"]
    assert len(arm) == 4 and len(fingers) == 2  # open, close; arm goals keep the finger state already sent
    # kinova_msgs/ArmPoseGoal: a PoseStamped in j2n6s300_link_base, metres and a unit quaternion
    pose = arm[1]["pose"]
    assert pose["header"]["frame_id"] == "j2n6s300_link_base"
    assert set(pose["pose"]["position"]) == {"x", "y", "z"} and set(pose["pose"]["orientation"]) == {"x", "y", "z", "w"}
    assert np.linalg.norm([pose["pose"]["orientation"][k] for k in "xyzw"]) == pytest.approx(1.0)
    assert 0.0 < pose["pose"]["position"]["z"] < 0.5
    # kinova_msgs/SetFingersPositionGoal: fingers.finger1..3 in turns, 6800 = closed
    assert fingers[1] == {"fingers": {"finger1": 6800.0, "finger2": 6800.0, "finger3": 6800.0}}
    advertised = {op["topic"]: op["type"] for op in peer.operations if op["op"] == "advertise"}
    assert advertised["/j2n6s300_driver/pose_action/tool_pose/goal"] == "kinova_msgs/ArmPoseActionGoal"
    assert advertised["/j2n6s300_driver/fingers_action/finger_positions/goal"] == "kinova_msgs/SetFingersPositionActionGoal"


def test_rosbridge_executor_aborts_on_a_failed_goal():
    from clients.jaco2.rosbridge import ExecutionAborted, RosbridgeExecutor
    from tests.clients.rosbridge_peer import RosbridgePeer

    with RosbridgePeer(fail=("/j2n6s300_driver/pose_action/tool_pose",)) as peer:
        with pytest.raises(ExecutionAborted) as error:
            RosbridgeExecutor(f"ws://127.0.0.1:{peer.port}", timeout=10).execute(_plan())
    assert error.value.step == "pregrasp"
    assert len([s for s, _ in peer.goals if s.endswith("tool_pose")]) == 1  # nothing sent after the failure


def test_cli_dry_run_against_a_real_server(tmp_path, sample_paths, capsys):
    """The CLI end to end on loopback: files in, the service's grasps, checks, a printed plan or
    the reason there is none (the weights here are untrained, so none may pass)."""
    import json as json_module

    import torch

    from clients.encoding import png_bytes
    from clients.jaco2.__main__ import main
    from model.data.views import load_view
    from model.net.checkpoint import save_weights
    from model.net.network import SSCLNet
    from service.app import create_app
    from service.core import Settings
    from tests.service.service_helpers import ServerThread

    view = load_view(sample_paths[0])
    (tmp_path / "c.png").write_bytes(png_bytes(view.color_image))
    (tmp_path / "d.png").write_bytes(png_bytes(view.depth_image))
    k = view.intrinsics
    (tmp_path / "k.json").write_text(
        json_module.dumps({"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy, "width": k.width, "height": k.height})
    )
    # a static camera 0.6 m above the base, looking down
    (tmp_path / "calib.yaml").write_text("T_base_cam: [[1, 0, 0, 0.3], [0, -1, 0, -0.2], [0, 0, -1, 0.6], [0, 0, 0, 1]]\n")
    torch.manual_seed(0)
    save_weights(tmp_path / "w.safetensors", SSCLNet().eval())
    with ServerThread(create_app(Settings(weights=tmp_path / "w.safetensors"))) as url:
        code = main(
            [
                "--server",
                url,
                "--color",
                str(tmp_path / "c.png"),
                "--depth",
                str(tmp_path / "d.png"),
                "--intrinsics",
                str(tmp_path / "k.json"),
                "--calib",
                str(tmp_path / "calib.yaml"),
                "--dry-run",
                "--num-points",
                "2048",
            ]
        )
    out, err = capsys.readouterr()
    if code == 0:
        plan = json_module.loads(out)
        assert [step["name"] for step in plan["steps"]] == ["open", "pregrasp", "grasp", "close", "lift", "retreat"]
    else:
        assert code == 5 and "no grasp passed the safety checks" in err


def test_the_service_base_frame_pose_is_used_when_it_came_with_the_grasp():
    camera_grasp = _grasp([0.0, 0.0, 0.5], np.array([0.0, 0.0, 1.0]), np.array([1.0, 0, 0]), width=0.06)
    base_rotation = np.stack([DOWN, [1.0, 0, 0], np.cross(DOWN, [1.0, 0, 0])], axis=1)
    grasp = camera_grasp.model_copy(
        update={"translation_base": (0.3, -0.3, 0.12), "rotation_base": tuple(map(tuple, base_rotation.tolist()))}
    )
    adapter = Jaco2Adapter()
    plan, rejected = adapter.plan([grasp])  # no camera pose needed: the service sent the base-frame pose
    assert plan is not None, rejected
    wrong_camera_pose = np.diag([1.0, -1.0, -1.0, 1.0])  # ignored: the service's pose wins
    np.testing.assert_allclose(adapter.tool_poses(grasp, wrong_camera_pose)["grasp"], adapter.tool_poses(grasp)["grasp"])
    np.testing.assert_allclose(adapter.tool_poses(grasp)["grasp"][:3, 2], DOWN)
    with pytest.raises(ValueError, match="camera_pose"):
        adapter.tool_poses(camera_grasp)


def test_goals_near_the_euler_singularity_are_refused_with_a_reason():
    adapter = Jaco2Adapter()
    along_x = _grasp([0.3, -0.3, 0.2], np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), width=0.06)  # tool z = base x
    reason, _, _ = adapter.check(along_x, np.eye(4))
    assert reason.startswith("Euler-singular") and "ThetaY 90" in reason
    tilted = np.array([np.cos(np.radians(60)), 0, -np.sin(np.radians(60))])  # ThetaY 30 deg: fine
    reason, _, _ = adapter.check(_grasp([0.3, -0.3, 0.2], tilted, np.array([0, 1.0, 0]), width=0.06), np.eye(4))
    assert reason is None or not reason.startswith("Euler-singular")
    pose = adapter.tool_poses(along_x, np.eye(4))["grasp"]
    assert abs(np.degrees(kinova_euler(pose[:3, :3])[1])) == pytest.approx(90.0, abs=1e-6)
