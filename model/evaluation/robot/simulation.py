"""The simulated robot experiment (the paper's Table IV): clear a table of novel objects, grasp by grasp.

``SimulatedGripper`` is a small documented PyBullet body built from the project's gripper geometry
(``model/config/grippers/graspnet.yaml``): the palm is the base, moved by a fixed constraint, and
the two fingers are prismatic links that close along the grasp frame's y axis under a force limit.
Its frame is the GraspNet grasp frame, so a grasp's pose places it directly; the fingers are
``max_depth`` long, so the body sits (depth - max_depth) along the approach from t.

A pile holds the novel objects a 10 cm opening fits across (``robot_objects``). An attempt
(``attempt``): render one oblique RGB-D view of what is on the table (the data engine's
renderer and noise model), ask the method for grasps, take the best one, open, move to 10 cm before
it, approach, close, lift 15 cm, wait 1 s. Success: the grasped object is above the table and
touches both fingers. A success removes the object. A scene ends after 15 attempts, when the table
is clear, or when the method proposes no grasp. Every attempt is a row of ``attempts.csv``
(``model.evaluation.records``); a scene counts once its last row says ``scene_done``, and a rerun
redoes only scenes that never finished.
"""

from __future__ import annotations

import hashlib
import logging
import time
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cache

import numpy as np
import pybullet
from scipy.spatial.transform import Rotation

from model.data.objects import ObjectSpec, object_extents, scaled_mesh, usable_objects
from model.data.render import random_albedos, render, sample_viewpoint
from model.data.scenes import PhysicsExploded, TableSimulation, drop_objects
from model.evaluation.peers import Frame, Method
from model.evaluation.records import CsvLog
from model.geometry.camera import D435_NOMINAL, Intrinsics
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry

log = logging.getLogger(__name__)
ATTEMPT_COLUMNS = [
    "method",
    "objects",
    "seed",
    "scene",
    "layout",
    "run",
    "attempt",
    "proposed",
    "success",
    "object",
    "placed",
    "remaining",
    "plan_seconds",
    "scene_done",
]


@dataclass(frozen=True)
class ExperimentConfig:
    object_counts: tuple[int, ...] = (5, 8, 10)
    scenes_per_count: int = 10  # spread over the seeds
    seeds: tuple[int, ...] = (0, 1, 2)
    max_attempts: int = 15
    pregrasp_distance: float = 0.10
    lift_height: float = 0.15
    hold_seconds: float = 1.0
    finger_force: float = 30.0
    move_seconds: float = 0.6
    # A pile that never comes to rest (or diverges) when dropped is redrawn from the next layout
    # seed, the same for every method, so each object count still gets its scenes.
    layouts_per_scene: int = 4
    # The piles hold the novel objects whose two thinner sides fit this opening (the parallel
    # gripper's, the narrower of the two hands), so that each can be taken from above lying on its
    # widest face. The domino (11 x 22 cm lying flat) and the concave box (22 x 22 cm, simulated as
    # its hull) fit no 10 cm gripper: until session 33 they stayed in the piles and ended most
    # scenes in a run of failed attempts on them, for every method.
    object_fit_width: float = 0.10


class SimulatedGripper:
    """A floating parallel-jaw gripper in one PyBullet client."""

    PARK = np.array([0.0, 0.0, 1.5])

    def __init__(self, client: int, gripper: GripperGeometry, friction: float = 1.0):
        self.client, self.gripper = client, gripper
        g = gripper
        finger_length = g.max_depth + g.base_depth
        palm = pybullet.createCollisionShape(
            pybullet.GEOM_BOX,
            halfExtents=[g.finger_width / 2, g.max_width / 2 + g.finger_width, g.height / 2],
            collisionFramePosition=[-g.base_depth - g.finger_width / 2, 0, 0],
            physicsClientId=client,
        )
        finger = pybullet.createCollisionShape(
            pybullet.GEOM_BOX, halfExtents=[finger_length / 2, g.finger_width / 2, g.height / 2], physicsClientId=client
        )
        finger_x = (g.max_depth - g.base_depth) / 2
        offset = g.max_width / 2 + g.finger_width / 2  # finger centre at full opening
        self.body = pybullet.createMultiBody(
            baseMass=0.5,
            baseCollisionShapeIndex=palm,
            basePosition=self.PARK.tolist(),
            linkMasses=[0.05, 0.05],
            linkCollisionShapeIndices=[finger, finger],
            linkVisualShapeIndices=[-1, -1],
            linkPositions=[[finger_x, -offset, 0], [finger_x, offset, 0]],
            linkOrientations=[[0, 0, 0, 1]] * 2,
            linkInertialFramePositions=[[0, 0, 0]] * 2,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2,
            linkParentIndices=[0, 0],
            linkJointTypes=[pybullet.JOINT_PRISMATIC] * 2,
            linkJointAxis=[[0, 1, 0], [0, -1, 0]],  # positive joint values close each finger
            physicsClientId=client,
        )
        for link in (-1, 0, 1):
            pybullet.changeDynamics(self.body, link, lateralFriction=friction, spinningFriction=0.002, physicsClientId=client)
        self.constraint = pybullet.createConstraint(
            self.body, -1, -1, -1, pybullet.JOINT_FIXED, [0, 0, 0], [0, 0, 0], self.PARK.tolist(), physicsClientId=client
        )

    def teleport(self, pose: np.ndarray, width: float) -> None:
        position, orientation = pose[:3, 3].tolist(), Rotation.from_matrix(pose[:3, :3]).as_quat().tolist()
        pybullet.resetBasePositionAndOrientation(self.body, position, orientation, physicsClientId=self.client)
        closing = (self.gripper.max_width - width) / 2
        for joint in (0, 1):
            pybullet.resetJointState(self.body, joint, closing, physicsClientId=self.client)
        self.hold(closing)
        pybullet.changeConstraint(self.constraint, position, orientation, maxForce=500, physicsClientId=self.client)

    def hold(self, closing: float, force: float = 200.0) -> None:
        for joint in (0, 1):
            pybullet.setJointMotorControl2(
                self.body, joint, pybullet.POSITION_CONTROL, targetPosition=closing, force=force, physicsClientId=self.client
            )

    def move(self, target: np.ndarray, steps: int) -> None:
        """Move the palm in a straight line to ``target`` (4x4) over ``steps`` simulation steps."""
        start, orientation = pybullet.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        for fraction in np.linspace(0, 1, steps)[1:]:
            position = (1 - fraction) * np.asarray(start) + fraction * target[:3, 3]
            pybullet.changeConstraint(
                self.constraint,
                position.tolist(),
                Rotation.from_matrix(target[:3, :3]).as_quat().tolist(),
                maxForce=500,
                physicsClientId=self.client,
            )
            pybullet.stepSimulation(physicsClientId=self.client)

    def touching(self, body: int) -> bool:
        return all(pybullet.getContactPoints(self.body, body, linkIndexA=link, physicsClientId=self.client) for link in (0, 1))

    def park(self) -> None:
        self.teleport(np.block([[np.eye(3), self.PARK[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]), self.gripper.max_width)


def body_pose(grasps: GraspSet, index: int, gripper: GripperGeometry) -> np.ndarray:
    """Palm pose for grasp ``index``: the grasp frame moved so the fingertips reach t + depth * v_A."""
    pose = grasps.poses()[index]
    pose[:3, 3] += (grasps.depths[index] - gripper.max_depth) * grasps.approaches[index]
    return pose


def execute_grasp(simulation: TableSimulation, hand: SimulatedGripper, grasp: GraspSet, config: ExperimentConfig) -> int | None:
    """Pre-grasp, approach, close, lift and wait with one world-frame grasp; the held body or None."""
    gripper = hand.gripper
    target = body_pose(grasp, 0, gripper)
    pregrasp = target.copy()
    pregrasp[:3, 3] -= config.pregrasp_distance * grasp.approaches[0]
    steps = int(config.move_seconds * 240)
    hand.teleport(pregrasp, min(gripper.max_width, grasp.widths[0] + 0.01))
    hand.move(target, steps)
    hand.hold(gripper.max_width / 2, config.finger_force)  # close until the force limit stops the fingers
    simulation.step(int(0.5 * 240))
    lifted = target.copy()
    lifted[2, 3] += config.lift_height
    hand.move(lifted, steps)
    simulation.step(int(config.hold_seconds * 240))
    held = [body for body in simulation.bodies if hand.touching(body) and lowest_point(simulation, body) > 0.05]
    return held[0] if held else None


def scene_seed(method_seed: int, objects: int, scene: int, layout: int = 0) -> int:
    digest = hashlib.sha256(f"sscl-sim:{method_seed}:{objects}:{scene}:{layout}".encode()).digest()
    return int.from_bytes(digest[:8], "little")


@dataclass
class Pile:
    """A dropped pile of novel objects, their colours and the camera that looks at it."""

    placed: dict[int, tuple[ObjectSpec, np.ndarray]]  # body -> (object, albedo) of what is on the table
    table_albedo: np.ndarray
    camera_pose: np.ndarray  # T_world_cam
    intrinsics: Intrinsics

    def meshes_and_albedos(self, simulation: TableSimulation) -> tuple[list, np.ndarray]:
        """World-frame meshes of the objects still on the table and the colours (the table's last)."""
        meshes = [scaled_mesh(self.placed[body][0]).transform(pose) for body, pose in zip(simulation.bodies, simulation.poses())]
        return meshes, np.array([self.placed[body][1] for body in simulation.bodies] + [self.table_albedo])

    def render(self, simulation: TableSimulation, rng: np.random.Generator):
        return render(*self.meshes_and_albedos(simulation), self.intrinsics, self.camera_pose, rng)


@cache  # every pile asks again; the bounding boxes need computing once
def robot_objects(fit_width: float) -> tuple[ObjectSpec, ...]:
    """The novel objects whose two thinner sides are narrower than ``fit_width`` (ExperimentConfig.object_fit_width)."""
    return tuple(spec for spec in usable_objects("novel") if object_extents(spec)[1] < fit_width)


def set_up_pile(simulation: TableSimulation, count: int, rng: np.random.Generator, fit_width: float) -> Pile:
    """Drop ``count`` of the objects of ``robot_objects(fit_width)`` drawn by ``rng`` and place the
    camera: the same pile and view for every method, and for the floating gripper and the arm,
    given the same seed."""
    catalogue = robot_objects(fit_width)
    specs = [catalogue[i] for i in rng.choice(len(catalogue), count, replace=count > len(catalogue))]
    on_table = drop_objects(simulation, specs, rng)
    albedos = random_albedos(rng, len(specs))
    placed = {}
    for body, spec, albedo, keep in zip(list(simulation.bodies), specs, albedos, on_table):
        if keep:
            placed[body] = (spec, albedo)
        else:
            simulation.remove(body)
    camera_pose = sample_viewpoint(rng, np.zeros(3), elevation_deg=(40.0, 60.0), distance=(0.6, 0.7), aim_jitter=0.0)
    return Pile(placed, albedos[-1], camera_pose, D435_NOMINAL[(640, 480)])


def remove_fallen(simulation: TableSimulation) -> None:
    """Take off what fell from the table (below it or past its edges)."""
    for body, pose in zip(list(simulation.bodies), simulation.poses()):
        if pose[2, 3] < -0.05 or np.any(np.abs(pose[:2, 3]) > 0.45):
            simulation.remove(body)


def run_scene(method: Method, gripper: GripperGeometry, count: int, seed: int, config: ExperimentConfig):
    """Yield one dict per attempt of one scene (the last has scene_done = 1)."""
    rng = np.random.default_rng(seed)
    with TableSimulation() as simulation:
        pile = set_up_pile(simulation, count, rng, config.object_fit_width)
        hand = SimulatedGripper(simulation.client, gripper)
        for attempt in range(config.max_attempts):
            view = pile.render(simulation, rng)
            frame = Frame(view.depth, view.color, pile.intrinsics, pile.camera_pose)
            started = time.perf_counter()
            grasps = method(frame) if np.any(view.depth > 0) else GraspSet.empty()
            plan_seconds = time.perf_counter() - started
            row = {
                "attempt": attempt,
                "proposed": len(grasps),
                "success": 0,
                "object": "",
                "placed": len(pile.placed),
                "plan_seconds": plan_seconds,
            }
            if len(grasps) == 0:
                yield {**row, "remaining": len(simulation.bodies), "scene_done": 1}
                return
            best = int(np.argmax(grasps.scores))
            try:
                held = execute_grasp(simulation, hand, grasps.transformed(pile.camera_pose)[best : best + 1], config)
                if held is not None:
                    row.update(success=1, object=pile.placed[held][0].name)
                    simulation.remove(held)
                hand.park()
                simulation.settle(max_seconds=2.0)
            except PhysicsExploded as error:
                # The gripper was driven into the pile hard enough to make the physics diverge: like a
                # robot that sweeps the table, the scene cannot go on. It ends here, on the same layout.
                log.warning("scene %d: attempt %d ended the scene: %s", seed, attempt, error)
                yield {**row, "remaining": len(simulation.bodies), "scene_done": 1}
                return
            remove_fallen(simulation)
            done = not simulation.bodies or attempt == config.max_attempts - 1
            yield {**row, "remaining": len(simulation.bodies), "scene_done": int(done)}
            if done:
                return


def lowest_point(simulation: TableSimulation, body: int) -> float:
    return float(pybullet.getAABB(body, physicsClientId=simulation.client)[0][2])


# One scene of one method: (object count, scene seed) -> the rows of its attempts, the last with
# scene_done = 1; it raises PhysicsExploded before its first row when the pile does not come to rest.
ScenePlayer = Callable[[int, int], Iterator[dict]]


def run_experiment(attempts: CsvLog, players: dict[str, ScenePlayer], config: ExperimentConfig, deadline: float | None = None) -> None:
    """Run every (method, object count, scene) not yet finished in ``attempts``.

    Scenes are the outer loop, so a run cut short by ``deadline`` (a ``time.monotonic`` value) has
    covered every method and object count about equally; the next run continues it.
    """
    finished = {(r["method"], r["objects"], r["scene"]) for r in attempts.rows() if r["scene_done"] == "1"}
    for scene in range(config.scenes_per_count):
        for count in config.object_counts:
            for name, play in players.items():
                if (name, str(count), str(scene)) in finished:
                    continue
                if deadline is not None and time.monotonic() > deadline:
                    log.info("time limit reached; rerun to continue from %s", attempts.path)
                    return
                run_scene_layouts(attempts, name, play, count, scene, config)


def run_scene_layouts(attempts: CsvLog, name: str, play: ScenePlayer, count: int, scene: int, config: ExperimentConfig) -> None:
    """Run one scene into ``attempts``, redrawing its layout while the physics rejects the drop.

    Only the drop, which does not depend on the method, can reject a layout (a player raises
    before its first attempt); so every method plays the same layout of each scene.
    """
    seed = config.seeds[scene % len(config.seeds)]
    for layout in range(config.layouts_per_scene):
        run = uuid.uuid4().hex[:8]  # rows of an interrupted or rejected run of this scene are ignored
        try:
            for row in play(count, scene_seed(seed, count, scene, layout)):
                attempts.append(method=name, objects=count, seed=seed, scene=scene, layout=layout, run=run, **row)
            return
        except PhysicsExploded as error:
            log.warning("%s: %d objects, scene %d, layout %d rejected: %s", name, count, scene, layout, error)
    log.warning("%s: %d objects, scene %d skipped: no layout of %d came to rest", name, count, scene, config.layouts_per_scene)


def summarize_attempts(rows: list[dict[str, str]]) -> dict[tuple[str, int], dict[str, float]]:
    """Success and completion rates per (method, object count), from finished scene runs only."""
    finished_runs = {r["run"] for r in rows if r["scene_done"] == "1"}
    table: dict[tuple[str, int], dict[str, float]] = {}
    for key in sorted({(r["method"], int(r["objects"])) for r in rows if r["run"] in finished_runs}):
        mine = [r for r in rows if r["run"] in finished_runs and (r["method"], int(r["objects"])) == key]
        tries = [r for r in mine if int(r["proposed"]) > 0]
        successes = sum(int(r["success"]) for r in mine)
        runs = {r["run"] for r in mine}
        placed = sum(int(r["placed"]) for r in mine if r["attempt"] == "0")  # objects on the table at the start
        table[key] = {
            "scenes": len(runs),
            "placed": placed,
            "attempts": len(tries),
            "success_rate": successes / len(tries) if tries else float("nan"),
            "completion_rate": successes / placed if placed else float("nan"),
        }
    return table
