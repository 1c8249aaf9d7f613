"""The clutter-removal experiment with the simulated Jaco2 arm (issue #13).

    python -m tools.robot.arm_experiment --out results/arm [--methods sscl,geometric]
        [--scenes 10] [--minutes M] [--picture docs/evaluation/arm_grasp.png] [--hand-only]

The piles, layouts and camera are the floating-gripper experiment's (``model.evaluation.robot.simulation``:
the same seeds give the same objects, drop and viewpoint), so the two compare scene by scene. The
arm stands at the table's -x edge (``ARM_BASE_IN_WORLD``); the camera is a static one on a stand
(T_base_cam), or with ``--camera hand`` one on the hand (T_tool_cam), the arm looking down at the
table from 0.5 m for every capture (``camera_setup``).

* ``sscl``: the bundled weights behind the real service, ``python -m service`` started by this
  command on a free loopback port and asked over HTTP by ``clients.http``, exactly as on a robot:
  with the hand's ``collision_gripper`` (``kg3.yaml``) as the Jaco2 client sends it, or with
  ``--model-gripper-check`` the model's own gripper.
* ``geometric``: the learning-free antipodal baseline, called in-process (it is not a service);
  its grasps go to the same adapter.

An attempt (``jaco2_sim.arm_attempt``): render RGB-D, propose grasps, ``clients.jaco2``'s adapter
plans the best grasp that passes its checks, the simulation executor runs open, pre-grasp, grasp,
close, lift 10 cm and retreat with the driver's tolerances, then a 1 s hold. Success: an object's
lowest point is above 5 cm and it touches the hand. A success removes the object and the arm goes
home. A scene ends after 15 attempts, when the table is clear, when nothing is proposed or the
adapter refuses every proposed grasp (the arm can do nothing else there), or when the physics
diverges. Outcomes: success, no grasp, rejected (the adapter's reason: unreachable, Euler-singular,
outside the workspace, too close to the table, ...), aborted (the executor: IK, tolerance, stall),
collision (an aborted or failed attempt in which the arm touched the table, or the pile with more
than its fingers), missed (executed, but the fingers closed on no object), slip (an object was
between the fingers when they closed, none was held after the lift).

``--hand-only`` plays the same piles with the KG-3 hand alone (``jaco2_sim.FloatingKG3``: the
arm's hand, fingers and force, without the arm, placed at the pre-grasp and moved in straight
lines as the floating parallel gripper is; the adapter checks only what the hand needs), rows
named ``<method>_kg3``: what the hand loses against the parallel gripper, apart from what the arm
loses against the hand.

Rows go to ``out/arm_attempts.csv`` as they happen; a rerun continues the scenes not finished.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import logging
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pybullet

from clients.http import GraspClient
from clients.jaco2.adapter import AdapterConfig, Calibration, Jaco2Adapter
from clients.jaco2.kinematics import HOME_JOINTS, inverse_kinematics
from clients.schemas import GraspOptions
from model.data.scenes import PhysicsExploded, TableSimulation
from model.evaluation.peers import METHODS, PEERS, make_method
from model.evaluation.records import CsvLog
from model.evaluation.report import PAPER_ROBOT
from model.evaluation.robot.simulation import (
    ATTEMPT_COLUMNS,
    ExperimentConfig,
    Pile,
    remove_fallen,
    run_experiment,
    set_up_pile,
    summarize_attempts,
)
from model.geometry.frames import invert_transform
from model.geometry.gripper import add_gripper_option
from tools.robot.jaco2_sim import (
    ATTEMPT_OUTCOMES,
    FloatingKG3,
    GraspSource,
    SimulatedJaco2,
    arm_attempt,
    method_source,
    service_source,
    world_from_arm_base,
)
from tools.serving import running_service

log = logging.getLogger(__name__)
# The floating experiment's columns, with the outcome and its reason, and the whole attempt's wall time.
ARM_COLUMNS = [c for c in ATTEMPT_COLUMNS if c not in ("plan_seconds", "scene_done")] + [
    "outcome",
    "reason",
    "gripped",
    "collided",
    "seconds",
    "target",
    "picked_target",
    "scene_done",
]
SCENE_ENDING = ("no grasp", "rejected")  # whole-scene picking: nothing the arm could do with what it was given
# Eye-in-hand: a camera beside the hand looking along the approach (tool z), 7 cm off the hand's
# axis, and the pose the arm takes to look at the table: 0.5 m above its centre, tool z down.
T_TOOL_CAMERA = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.07], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
LOOK_AT_TABLE = np.array([[0.0, 1.0, 0.0, 0.45], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.5], [0.0, 0.0, 0.0, 1.0]])  # T_base_tool


def camera_setup(kind: str, world_from_base: np.ndarray, world_from_stand: np.ndarray) -> tuple[Calibration, np.ndarray]:
    """The calibration the client is given and the joints the arm rests at between attempts:
    ``stand``, a static camera at ``world_from_stand`` (T_base_cam), the arm resting at home;
    ``hand``, the eye-in-hand camera (T_tool_cam), the arm resting at ``LOOK_AT_TABLE``, where
    every capture is taken (its tool pose goes with it, as ``--tool-pose`` does on a robot)."""
    if kind == "stand":
        return Calibration("fixed", invert_transform(world_from_base) @ world_from_stand), HOME_JOINTS
    if kind == "hand":
        solution = inverse_kinematics(LOOK_AT_TABLE, seed=HOME_JOINTS)
        if not solution.success:
            raise RuntimeError("the arm cannot reach its pose above the table")
        return Calibration("eye_in_hand", T_TOOL_CAMERA), solution.joints
    raise ValueError(f"camera must be 'stand' or 'hand', got {kind!r}")


def run_arm_scene(
    propose: GraspSource,
    count: int,
    seed: int,
    config: ExperimentConfig,
    picture: Path | None = None,
    pick_target: bool = False,
    camera: str = "stand",
    hand_only: bool = False,
    retry_memory: bool = True,
):
    """Yield one row per attempt of one pile cleared by the arm (the last has scene_done = 1);
    with ``pick_target``, each attempt asks for one visible object, drawn at random; ``camera``:
    ``stand`` (the floating experiment's viewpoint) or ``hand`` (``camera_setup``); with
    ``hand_only``, the KG-3 hand without the arm (``FloatingKG3``) clears the pile instead. With
    ``retry_memory``, the adapter refuses the grasps near one that failed on this pile (its ``avoid``)."""
    if hand_only and camera != "stand":
        raise ValueError("the hand alone has no arm to carry a camera: use the stand camera")
    rng = np.random.default_rng(seed)
    with TableSimulation() as simulation:
        pile = set_up_pile(simulation, count, rng, config.object_fit_width)
        arm = FloatingKG3(simulation.client) if hand_only else SimulatedJaco2(simulation.client, world_from_arm_base())
        calibration, rest = camera_setup(camera, arm.world_from_base, pile.camera_pose)
        arm.reset(rest)
        adapter = Jaco2Adapter(AdapterConfig(table_height=0.0))
        failed: list[np.ndarray] = []  # the grasp points of this pile's executed attempts that lifted nothing
        for attempt_index in range(config.max_attempts):
            attempt = arm_attempt(
                propose,
                simulation,
                arm,
                adapter,
                calibration,
                pile.intrinsics,
                functools.partial(pile.meshes_and_albedos, simulation),
                rng,
                pick_target,
                np.array(failed) if retry_memory else None,
            )
            if attempt.grasp_point is not None and attempt.outcome != "success":
                failed.append(attempt.grasp_point)
            row = {
                "attempt": attempt_index,
                "proposed": attempt.grasps,
                "success": int(attempt.outcome == "success"),
                "outcome": attempt.outcome,
                "reason": attempt.reason.replace(",", ";").replace("\n", " "),
                "object": pile.placed[attempt.lifted_body][0].name if attempt.lifted_body is not None else "",
                "gripped": pile.placed[attempt.gripped_body][0].name if attempt.gripped_body is not None else "",
                "placed": len(pile.placed),
                "collided": int(attempt.collided),
                "seconds": attempt.seconds,
                "target": pile.placed[attempt.target_body][0].name if attempt.target_body is not None else "",
                "picked_target": int(attempt.target_body is not None and attempt.lifted_body == attempt.target_body),
            }
            if attempt.lifted_body is not None:
                if picture is not None and not picture.exists():
                    save_picture(simulation, arm, pile, picture)
                simulation.remove(attempt.lifted_body)
            arm.reset(rest)
            try:
                simulation.settle(max_seconds=2.0)
            except PhysicsExploded as error:
                log.warning("scene %d: attempt %d ended the scene: %s", seed, attempt_index, error)
                yield {**row, "remaining": len(simulation.bodies), "scene_done": 1}
                return
            remove_fallen(simulation)
            stuck = attempt.outcome in SCENE_ENDING and not pick_target  # a target-driven attempt asks for another object next
            done = stuck or not simulation.bodies or attempt_index == config.max_attempts - 1
            yield {**row, "remaining": len(simulation.bodies), "scene_done": int(done)}
            if done:
                return


def save_picture(simulation: TableSimulation, arm: SimulatedJaco2, pile: Pile, path: Path, size: tuple[int, int] = (640, 480)) -> None:
    """A rendered frame (PyBullet's software renderer) of the arm holding what it lifted."""
    from PIL import Image

    client = simulation.client
    for link in range(-1, pybullet.getNumJoints(arm.body, physicsClientId=client)):
        colour = (0.1, 0.1, 0.1, 1.0) if link in arm.finger_joints else (0.35, 0.37, 0.42, 1.0)
        pybullet.changeVisualShape(arm.body, link, rgbaColor=colour, physicsClientId=client)
    pybullet.changeVisualShape(simulation.table, -1, rgbaColor=(*pile.table_albedo[:3], 1.0), physicsClientId=client)
    for body in simulation.bodies:
        pybullet.changeVisualShape(body, -1, rgbaColor=(*pile.placed[body][1][:3], 1.0), physicsClientId=client)
    target = arm.world_from_base @ arm.tool_pose()
    view = pybullet.computeViewMatrix([0.45, -0.6, 0.55], target[:3, 3].tolist(), [0, 0, 1], physicsClientId=client)
    projection = pybullet.computeProjectionMatrixFOV(55, size[0] / size[1], 0.05, 5.0, physicsClientId=client)
    _, _, rgba, _, _ = pybullet.getCameraImage(*size, view, projection, renderer=pybullet.ER_TINY_RENDERER, physicsClientId=client)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(".partial.png")
    Image.fromarray(np.asarray(rgba, np.uint8).reshape(size[1], size[0], 4)[..., :3]).save(partial)
    partial.replace(path)


def summarize_arm(rows: list[dict[str, str]]) -> dict[tuple[str, int], dict[str, float]]:
    """Per (method, object count): the floating experiment's success and completion figures, the
    share of attempts ending in each outcome and the median wall time per attempt."""
    table = summarize_attempts(rows)
    finished = {r["run"] for r in rows if r["scene_done"] == "1"}
    for key, figures in table.items():
        mine = [r for r in rows if r["run"] in finished and (r["method"], int(r["objects"])) == key]
        outcomes = Counter(r["outcome"] for r in mine)
        figures.update({f"share {outcome}": count / len(mine) for outcome, count in outcomes.items()})
        figures["median seconds per attempt"] = float(np.median([float(r["seconds"]) for r in mine]))
        successes = [r for r in mine if r["success"] == "1" and r["target"]]
        if successes:  # target-driven picking: how often the lifted object was the one asked for
            figures["target share of successes"] = sum(r["picked_target"] == "1" for r in successes) / len(successes)
    return table


def arm_report(arm_rows: list[dict[str, str]], floating_rows: list[dict[str, str]], command: str) -> str:
    """Markdown: the arm's figures beside the floating gripper's on the same piles (by method and
    object count, ``_target`` / ``_hand`` / ``_kg3`` runs beside their method's), the paper's, and the share of
    the arm's attempts that ended in each outcome."""
    arm, floating = summarize_arm(arm_rows), summarize_attempts(floating_rows)
    lines = [
        f"Made by `{command}`; the floating gripper's rows are those of its `--floating` files (default `docs/evaluation/attempts.csv`).",
        "",
        "| method | objects | scenes | arm success | arm completion | floating success | floating completion | s per attempt (median) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (method, count), figures in sorted(arm.items()):
        base = floating.get((method.split("_target")[0].split("_hand")[0].split("_kg3")[0], count), {})
        cells = [
            f"{100 * figures['success_rate']:.1f}%",
            f"{100 * figures['completion_rate']:.1f}%",
            f"{100 * base['success_rate']:.1f}%" if base else "-",
            f"{100 * base['completion_rate']:.1f}%" if base else "-",
        ]
        lines.append(
            f"| {method} | {count} | {figures['scenes']} | " + " | ".join(cells) + f" | {figures['median seconds per attempt']:.1f} |"
        )
    for name, (success, completion) in PAPER_ROBOT.items():
        lines.append(f"| {name} | 5/8/10 | 9 | {success:.1f}% | {completion:.1f}% | | | |")
    lines += [
        "",
        "Share of the arm's attempts by outcome:",
        "",
        "| method | objects | " + " | ".join(ATTEMPT_OUTCOMES) + " | target picked |",
    ]
    lines.append("|---|---|" + "---|" * (len(ATTEMPT_OUTCOMES) + 1))
    for (method, count), figures in sorted(arm.items()):
        shares = " | ".join(f"{100 * figures.get(f'share {outcome}', 0.0):.0f}%" for outcome in ATTEMPT_OUTCOMES)
        target = figures.get("target share of successes")
        lines.append(f"| {method} | {count} | {shares} | {'' if target is None else f'{100 * target:.0f}% of successes'} |")
    return "\n".join(lines) + "\n"


def floating_rows(paths: list[Path]) -> list[dict]:
    """The floating gripper's attempts from several files: each method's from the last file that
    has it (e.g. #7's report, then a newer run of one method with the weights of the day)."""
    by_method: dict[str, list[dict]] = {}
    for path in paths:
        if not path.exists():
            raise FileNotFoundError(f"--floating {path} does not exist")
        rows = CsvLog(path, ATTEMPT_COLUMNS).rows()
        by_method.update({method: [row for row in rows if row["method"] == method] for method in {row["method"] for row in rows}})
    return [row for rows in by_method.values() for row in rows]


def make_players(
    sources: dict[str, GraspSource],
    config: ExperimentConfig,
    picture: Path | None = None,
    pick_target: bool = False,
    camera: str = "stand",
    hand_only: bool = False,
    retry_memory: bool = True,
) -> dict:
    """One scene player per grasp source, named by the source and the mode (``sscl``,
    ``sscl_target``, ``geometric_hand``, ``geometric_kg3``, ...), so the modes' rows stay apart in one CSV."""
    suffix = ("_target" if pick_target else "") + ("_hand" if camera == "hand" else "") + ("_kg3" if hand_only else "")
    modes = dict(config=config, picture=picture, pick_target=pick_target, camera=camera, hand_only=hand_only, retry_memory=retry_memory)
    return {name + suffix: functools.partial(run_arm_scene, source, **modes) for name, source in sources.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tools.robot.arm_experiment", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/arm"))
    parser.add_argument(
        "--methods", default="sscl,geometric", help=f"comma-separated, of {', '.join(METHODS)}; a served one goes through the service"
    )
    parser.add_argument("--scenes", type=int, default=10, help="scenes per object count")
    add_gripper_option(parser, "the floating gripper's and the in-process methods' gripper (the served one uses the weights')")
    parser.add_argument("--counts", default="5,8,10")
    parser.add_argument("--minutes", type=float, default=None, help="stop starting scenes after this long; rerun to continue")
    parser.add_argument("--picture", type=Path, default=None, help="save a frame of the first successful grasp here")
    parser.add_argument("--camera", choices=("stand", "hand"), default="stand", help="a static camera, or eye-in-hand")
    parser.add_argument("--report", type=Path, default=None, help="write the markdown comparison here")
    parser.add_argument(
        "--floating",
        type=Path,
        action="append",
        help="the floating gripper's attempts (default docs/evaluation/attempts.csv); repeat it: "
        "each method's rows come from the last file that has that method",
    )
    parser.add_argument("--target", action="store_true", help="target-driven picking: each attempt asks for one object by a pixel on it")
    parser.add_argument(
        "--hand-only",
        action="store_true",
        help="the KG-3 hand alone, floating as the parallel gripper does (rows named <method>_kg3): the hand's losses apart from the arm's",
    )
    parser.add_argument(
        "--model-gripper-check",
        action="store_true",
        help="the served method's re-check with the model's gripper, not the hand's (options.collision_gripper unset; "
        "the clients did so before session 31)",
    )
    parser.add_argument(
        "--no-retry-memory",
        action="store_true",
        help="let the adapter choose a grasp near one that failed on the same pile (the experiment did so before session 31)",
    )
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    logging.getLogger("httpx").setLevel(logging.WARNING)  # not a line per request
    methods = [name.strip() for name in args.methods.split(",") if name.strip()]
    unknown = sorted(set(methods) - set(METHODS))
    if unknown:
        parser.error(f"unknown methods {unknown}; choose from {', '.join(METHODS)}")
    if args.hand_only and args.camera != "stand":
        parser.error("--hand-only has no arm to carry a camera: use --camera stand")
    if args.target and not all(PEERS[name].served for name in methods):
        parser.error(
            "--target asks the service for an instance: use it with served methods only ("
            + ", ".join(n for n in METHODS if PEERS[n].served)
            + ")"
        )
    config = ExperimentConfig(object_counts=tuple(int(c) for c in args.counts.split(",")), scenes_per_count=args.scenes)
    deadline = time.monotonic() + 60 * args.minutes if args.minutes else None
    attempts = CsvLog(args.out / "arm_attempts.csv", ARM_COLUMNS)
    with contextlib.ExitStack() as stack:
        sources = {}
        for name in methods:
            if PEERS[name].served:
                client = stack.enter_context(GraspClient(stack.enter_context(running_service())[0], timeout=120))
                hand_gripper = None if args.model_gripper_check else AdapterConfig().hand.collision_gripper
                sources[name] = service_source(client, GraspOptions(collision_gripper=hand_gripper))
            else:
                sources[name] = method_source(make_method(name, args.gripper))
        run_experiment(
            attempts,
            make_players(sources, config, args.picture, args.target, args.camera, args.hand_only, not args.no_retry_memory),
            config,
            deadline,
        )
    for (method, count), figures in summarize_arm(attempts.rows()).items():
        print(method, count, {name: round(value, 3) for name, value in figures.items()})
    if args.report is not None:
        floating = floating_rows(args.floating or [Path("docs/evaluation/attempts.csv")])
        command = "python -m tools.robot.arm_experiment " + " ".join(argv if argv is not None else sys.argv[1:])
        partial = args.report.with_suffix(".partial")
        partial.write_text(arm_report(attempts.rows(), floating, command))
        partial.replace(args.report)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
