"""Ask the service for grasps, pick the best safe one, and plan (or execute) it on a Jaco2.

    python -m clients.jaco2 --server http://HOST:8000 --color c.png --depth d.png --intrinsics k.json \\
        --calib handeye.yaml [--tool-pose pose.json] [--instance N | --pixel U,V] [--config adapter.yaml] \\
        [--dry-run | --rosbridge ws://HOST:9090]

Prints the chosen grasp, why other grasps were rejected, and the plan (JSON). ``k.json`` holds
fx, fy, cx, cy, width, height; ``pose.json`` the tool pose at capture time as {"position": [x, y, z],
"theta_xyz": [tx, ty, tz]} (Kinova's convention) or {"matrix": 4x4}.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from pathlib import Path

import numpy as np

from clients.http import GraspClient, GraspServiceError, read_rgbd_files
from clients.jaco2.adapter import AdapterConfig, Calibration, HandConfig, Jaco2Adapter
from clients.jaco2.kinematics import rotation_from_kinova_euler
from clients.schemas import CameraIntrinsics, GraspOptions


def read_tool_pose(path: Path | None) -> np.ndarray | None:
    if path is None:
        return None
    values = json.loads(path.read_text())
    if "matrix" in values:
        return np.asarray(values["matrix"], float)
    pose = np.eye(4)
    pose[:3, :3] = rotation_from_kinova_euler(values["theta_xyz"])
    pose[:3, 3] = values["position"]
    return pose


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m clients.jaco2", description=__doc__.splitlines()[0])
    parser.add_argument("--server", required=True)
    parser.add_argument("--token", default=os.environ.get("SSCL_API_TOKEN"), help="the service's bearer token (default: $SSCL_API_TOKEN)")
    parser.add_argument("--color", type=Path, required=True)
    parser.add_argument("--depth", type=Path, required=True)
    parser.add_argument("--intrinsics", type=Path, required=True)
    parser.add_argument("--calib", type=Path, required=True)
    parser.add_argument("--tool-pose", type=Path)
    parser.add_argument("--config", type=Path, help="adapter YAML (robot type, hand, workspace, table)")
    parser.add_argument("--robot-name", help="kinova-ros's robot_name launch argument (default: the robot type)")
    parser.add_argument("--hand", help="a named hand (kg3) or a hand YAML; overrides the config's")
    target = parser.add_mutually_exclusive_group()
    target.add_argument("--instance", type=int)
    target.add_argument("--pixel", type=lambda text: tuple(int(v) for v in text.split(",")))
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--dry-run", action="store_true", help="print the plan only (the default)")
    mode.add_argument("--rosbridge", help="ws://HOST:9090: execute the plan through rosbridge")
    parser.add_argument("--num-points", type=int, default=20000)
    args = parser.parse_args(argv)

    config = AdapterConfig.from_yaml(args.config)
    overrides = {"robot_name": args.robot_name} if args.robot_name else {}
    if args.hand:
        overrides["hand"] = HandConfig.load(args.hand)
    config = dataclasses.replace(config, **overrides)
    calibration = Calibration.from_yaml(args.calib)
    base_from_camera = calibration.base_from_camera(read_tool_pose(args.tool_pose))
    intrinsics = CameraIntrinsics.model_validate_json(args.intrinsics.read_text())
    depth, color = read_rgbd_files(args.color, args.depth)
    with GraspClient(args.server, token=args.token) as client:
        try:
            result = client.grasps_rgbd(depth, color, intrinsics, GraspOptions(num_points=args.num_points), camera_pose=base_from_camera)
            if args.instance is not None or args.pixel is not None:
                result = client.target(instance=args.instance, pixel=args.pixel, scene_id=result.scene_id)
        except GraspServiceError as error:
            print(f"the service refused the request: {error}", file=sys.stderr)
            return 2
    plan, rejected = Jaco2Adapter(config).plan(result.grasps, base_from_camera)
    for grasp, reason in rejected:
        print(f"rejected grasp (instance {grasp.instance_id}, score {grasp.score:.2f}): {reason}", file=sys.stderr)
    if plan is None:
        print(f"no grasp passed the checks ({len(result.grasps)} proposed; {result.reason or 'all rejected'})", file=sys.stderr)
        return 1
    print(json.dumps({"scene_id": result.scene_id, **plan.as_dict()}, indent=1))
    if args.rosbridge:
        from clients.jaco2.rosbridge import RosbridgeExecutor

        done = RosbridgeExecutor(args.rosbridge).execute(plan)
        print(f"executed: {', '.join(done)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
