"""Ask the service for grasps, pick the best safe one, and plan (or execute) it on a Jaco2.

    python -m clients.jaco2 --server http://HOST:8000 --color c.png --depth d.png --intrinsics k.json \\
        --calib handeye.yaml [--tool-pose pose.json] [--instance N | --pixel U,V] [--config adapter.yaml] \\
        [--dry-run | --rosbridge ws://HOST:9090] [--json] [--verbose]
    python -m clients.jaco2 --server http://HOST:8000 --cloud-topic /camera/depth/color/points \\
        --camera-rosbridge ws://HOST:9090 --calib handeye.yaml [...]     # the camera's PointCloud2, as it is
    python -m clients.jaco2 --server http://HOST:8000 --cloud scan.ply --calib handeye.yaml [...]

Prints the plan (JSON) on stdout, or with --json one object holding the chosen grasp, the plan and
the rejection counts. ``k.json`` holds fx, fy, cx, cy, width, height; ``pose.json`` the tool pose at
capture time as {"position": [x, y, z], "theta_xyz": [tx, ty, tz]} (Kinova's convention) or
{"matrix": 4x4}. Every input is checked before the request; any failure is one line on stderr
and an exit code (below); --verbose adds the stack for developers.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import sys
import traceback
from collections import Counter
from pathlib import Path
from typing import get_args
from urllib.parse import urlparse

from pydantic import ValidationError

from clients.encoding import pointcloud2_request, rgbd_request
from clients.http import GraspClient, GraspServiceError, GraspServiceTimeout, GraspServiceUnreachable
from clients.jaco2.adapter import Jaco2Adapter
from clients.jaco2.inputs import (
    InputError,
    cloud_format,
    read_calibration,
    read_cloud,
    read_color,
    read_config,
    read_depth,
    read_hand,
    read_intrinsics,
    read_tool_pose,
)
from clients.jaco2.rosbridge import ExecutionAborted, RobotUnavailable, RosbridgeExecutor
from clients.schemas import GraspOptions, GraspRequest, PointsFormat

CLOUD_FORMATS = get_args(PointsFormat)
OK, BAD_INPUT, UNREACHABLE, REFUSED, NO_GRASP, ROBOT = 0, 2, 3, 4, 5, 6
EXIT_CODES = {
    OK: "a plan was made (and executed, with --rosbridge)",
    BAD_INPUT: "bad input: a file, field or option (named in the message)",
    UNREACHABLE: "the service is unreachable, timed out, or failed (5xx)",
    REFUSED: "the service refused the request (4xx, with its field; 401: it needs a token)",
    NO_GRASP: "no grasp passed the safety checks (the count rejected per reason)",
    ROBOT: "robot-side failure: rosbridge unreachable, roslibpy missing, an action server missing, a goal aborted or timed out",
}


class CommandError(Exception):
    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = code


def rejection_counts(rejected) -> dict[str, int]:
    """Rejected grasps per reason, the reason's words before its figures ("too close to the table": 3)."""
    return dict(Counter(re.split(r"[:(]", reason, maxsplit=1)[0].strip() for _, reason in rejected).most_common())


def service_error(error: GraspServiceError, server: str) -> CommandError:
    if isinstance(error, GraspServiceUnreachable):
        return CommandError(UNREACHABLE, f"service {server}: {error.problem}; is it running (make serve) and is the address right?")
    if isinstance(error, GraspServiceTimeout):
        return CommandError(UNREACHABLE, f"service {server}: {error.problem}")
    if error.status == 401:
        return CommandError(REFUSED, f"service {server}: the service needs a token: pass --token or set SSCL_API_TOKEN")
    if error.status >= 500:
        return CommandError(UNREACHABLE, f"service {server}: failed with HTTP {error.status}: {error.problem}")
    field = f"{error.field}: " if error.field else ""
    return CommandError(REFUSED, f"service {server}: refused the request (HTTP {error.status}): {field}{error.problem}")


def parse(argv: list[str] | None) -> argparse.Namespace:
    codes = "\n".join(f"  {code}  {text}" for code, text in EXIT_CODES.items())
    parser = argparse.ArgumentParser(
        prog="python -m clients.jaco2",
        description=__doc__.splitlines()[0],
        epilog=f"exit codes:\n{codes}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--server", required=True, help="the service's URL, http://HOST:8000")
    parser.add_argument("--token", default=os.environ.get("SSCL_API_TOKEN"), help="the service's bearer token (default: $SSCL_API_TOKEN)")
    parser.add_argument("--color", type=Path, help="the colour image (with --depth and --intrinsics)")
    parser.add_argument("--depth", type=Path, help="16-bit PNG (mm) or .npy (uint16 mm or float m)")
    parser.add_argument("--intrinsics", type=Path)
    cloud = parser.add_mutually_exclusive_group()
    cloud.add_argument("--cloud", type=Path, help="a camera-frame point cloud file instead of RGB-D (format: --cloud-format)")
    cloud.add_argument("--cloud-topic", help="take one sensor_msgs/PointCloud2 from this topic through rosbridge instead of RGB-D")
    parser.add_argument(
        "--cloud-format",
        choices=CLOUD_FORMATS,
        help="--cloud's format; default: its suffix (.npy, .ply, .pcd, .pointcloud2: ROS 1 bytes, .json: rosbridge's JSON)",
    )
    parser.add_argument("--camera-rosbridge", help="ws://HOST:9090 that publishes --cloud-topic (default: --rosbridge)")
    parser.add_argument("--calib", type=Path, required=True, help="YAML: T_base_cam, T_tool_cam or easy_handeye's transformation")
    parser.add_argument("--tool-pose", type=Path)
    parser.add_argument("--config", type=Path, help="adapter YAML (robot type, hand, workspace, table)")
    parser.add_argument("--robot-name", help="kinova-ros's robot_name launch argument (default: the robot type)")
    parser.add_argument("--hand", help="a named hand (kg3) or a hand YAML; overrides the config's")
    target = parser.add_mutually_exclusive_group()
    target.add_argument("--instance", type=int)
    target.add_argument("--pixel", type=_pixel, help="U,V")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--dry-run", action="store_true", help="print the plan only (the default)")
    mode.add_argument("--rosbridge", help="ws://HOST:9090: execute the plan through rosbridge")
    parser.add_argument("--robot-timeout", type=float, default=30.0, help="seconds to wait for rosbridge and each goal")
    parser.add_argument("--num-points", type=int, default=20000)
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout: grasp, plan, rejections")
    parser.add_argument("--verbose", action="store_true", help="print each rejected grasp, and the stack of a failure")
    return parser.parse_args(argv)


def _pixel(text: str) -> tuple[int, int]:
    try:
        u, v = (int(value) for value in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be U,V (two whole pixel numbers), got {text!r}") from None
    return u, v


def _rows(matrix) -> tuple:
    return tuple(map(tuple, matrix.tolist()))


def read_observation(args: argparse.Namespace) -> GraspRequest:
    """The request's observation: RGB-D files, a cloud file, or one PointCloud2 from rosbridge."""
    rgbd = [name for name in ("color", "depth", "intrinsics") if getattr(args, name) is not None]
    if args.cloud is None and args.cloud_topic is None:
        missing = [f"--{name}" for name in ("color", "depth", "intrinsics") if name not in rgbd]
        if missing:
            raise CommandError(
                BAD_INPUT, f"give --color, --depth and --intrinsics, or --cloud / --cloud-topic; missing {', '.join(missing)}"
            )
        intrinsics = read_intrinsics(args.intrinsics)
        depth, warning = read_depth(args.depth, intrinsics)
        if warning:
            print(f"warning: {warning}", file=sys.stderr)
        return rgbd_request(depth, read_color(args.color, intrinsics), intrinsics)
    if rgbd:
        raise CommandError(BAD_INPUT, f"--{rgbd[0]} is for RGB-D input; a cloud input replaces --color, --depth and --intrinsics")
    if args.pixel is not None:
        raise CommandError(BAD_INPUT, "--pixel names an image pixel; a point cloud has no image: use --instance")
    if args.cloud is not None:
        return GraspRequest(points=read_cloud(args.cloud), points_format=cloud_format(args.cloud, args.cloud_format))
    url = args.camera_rosbridge or args.rosbridge
    if url is None:
        raise CommandError(BAD_INPUT, "--cloud-topic needs --camera-rosbridge (or --rosbridge) to read it from")
    try:
        message = RosbridgeExecutor(url, timeout=args.robot_timeout).receive_pointcloud2(args.cloud_topic)
    except ValueError as error:
        raise CommandError(BAD_INPUT, f"--camera-rosbridge: {error}") from None
    except RobotUnavailable as error:
        raise CommandError(ROBOT, str(error)) from None
    return pointcloud2_request(message)


def run(args: argparse.Namespace) -> int:
    if urlparse(args.server).scheme not in ("http", "https") or not urlparse(args.server).hostname:
        raise CommandError(BAD_INPUT, f"--server must look like http://HOST:8000, got {args.server!r}")
    config = read_config(args.config)
    overrides = {"robot_name": args.robot_name} if args.robot_name else {}
    if args.hand:
        overrides["hand"] = read_hand(args.hand)
    config = dataclasses.replace(config, **overrides)
    calibration = read_calibration(args.calib)
    try:
        base_from_camera = calibration.base_from_camera(read_tool_pose(args.tool_pose))
    except ValueError as error:  # an eye-in-hand calibration without --tool-pose
        raise CommandError(BAD_INPUT, f"calibration {args.calib}: {error}") from None
    observation = read_observation(args)
    executor = None
    if args.rosbridge:  # before asking for grasps: an unreachable robot fails fast, nothing half done
        try:
            executor = RosbridgeExecutor(args.rosbridge, timeout=args.robot_timeout)
        except ValueError as error:
            raise CommandError(BAD_INPUT, f"--rosbridge: {error}") from None
        try:
            executor.check_reachable()
        except RobotUnavailable as error:
            raise CommandError(ROBOT, str(error)) from None
    try:
        options = GraspOptions(num_points=args.num_points, collision_gripper=config.hand.collision_gripper)
    except ValidationError as error:  # the flag's value, or the hand YAML's gripper name
        first = error.errors()[0]
        source = "--num-points" if first["loc"][0] == "num_points" else f"hand {first['loc'][0]}"
        raise CommandError(BAD_INPUT, f"{source}: {first['msg']}") from None
    with GraspClient(args.server, token=args.token) as client:
        try:
            result = client.grasps(observation.model_copy(update={"options": options, "camera_pose": _rows(base_from_camera)}))
            if args.instance is not None or args.pixel is not None:
                result = client.target(instance=args.instance, pixel=args.pixel, scene_id=result.scene_id)
        except GraspServiceError as error:
            raise service_error(error, args.server) from error
    plan, rejected = Jaco2Adapter(config).plan(result.grasps, base_from_camera)
    counts = rejection_counts(rejected)
    if args.verbose:
        for grasp, reason in rejected:
            print(f"rejected grasp (instance {grasp.instance_id}, score {grasp.score:.2f}): {reason}", file=sys.stderr)
    summary = {"scene_id": result.scene_id, "proposed": len(result.grasps), "rejected": counts}
    if plan is None:
        if args.json:
            print(json.dumps({**summary, "grasp": None, "plan": None}))
        why = (
            ", ".join(f"{count} {reason}" for reason, count in counts.items())
            or f"the service proposed none ({result.reason or 'no reason given'})"
        )
        raise CommandError(NO_GRASP, f"no grasp passed the safety checks: {len(result.grasps)} proposed; rejected: {why}")
    executed = []
    if executor is not None:
        try:
            executed = executor.execute(plan)
        except (ExecutionAborted, RobotUnavailable) as error:
            raise CommandError(ROBOT, f"robot: {error}") from error
    plan_dict = plan.as_dict()
    if args.json:
        print(json.dumps({**summary, "grasp": plan_dict.pop("grasp"), "plan": plan_dict, "executed": executed}))
    else:
        print(json.dumps({"scene_id": result.scene_id, **plan_dict}, indent=1))
        if executed:
            print(f"executed: {', '.join(executed)}", file=sys.stderr)
    return OK


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    try:
        return run(args)
    except (CommandError, InputError) as error:
        code = error.code if isinstance(error, CommandError) else BAD_INPUT
        if args.verbose:
            traceback.print_exc()
        print(f"sscl-jaco2: error: {error}", file=sys.stderr)
        return code
    except Exception as error:  # a bug: still one line, the stack on request
        if args.verbose:
            traceback.print_exc()
        print(f"sscl-jaco2: internal error: {type(error).__name__}: {error} (rerun with --verbose for the stack)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
