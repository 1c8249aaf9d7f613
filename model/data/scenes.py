"""Stage 3 of the data engine: cluttered table scenes settled with real physics (PyBullet).

A small wrapper around one headless PyBullet client: a table whose top is the world plane z = 0,
objects dropped one after another from above it, then stepped until everything is at rest.
Object poses are returned as 4x4 transforms from each object's mesh frame to the world.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pybullet
from scipy.spatial.transform import Rotation

from model.data.objects import ObjectSpec, load_mesh
from model.data.world import Part, World, classic_world
from model.geometry.frames import make_transform, random_rotations

log = logging.getLogger(__name__)

TABLE_HALF_SIZE = 0.4  # metres; the table top spans [-0.4, 0.4]^2 at z = 0
TIME_STEP = 1.0 / 240.0


class PhysicsExploded(RuntimeError):
    """The simulation diverged (NaN or absurd poses/velocities); the scene must be rejected."""


@dataclass
class Scene:
    """A settled scene: objects (instance i + 1 is ``objects[i]``) and their mesh-to-world poses."""

    objects: list[ObjectSpec]
    poses: np.ndarray  # (K, 4, 4)
    seed: int


class TableSimulation:
    """One PyBullet DIRECT client with the table, or a world's static parts, loaded; use as a context manager."""

    def __init__(self, friction: float = 0.8, parts: list[Part] | None = None):
        self.client = pybullet.connect(pybullet.DIRECT)
        pybullet.setGravity(0, 0, -9.81, physicsClientId=self.client)
        pybullet.setTimeStep(TIME_STEP, physicsClientId=self.client)
        self.friction = friction
        if parts is None:
            table = pybullet.createCollisionShape(
                pybullet.GEOM_BOX, halfExtents=[TABLE_HALF_SIZE, TABLE_HALF_SIZE, 0.02], physicsClientId=self.client
            )
            self.table = pybullet.createMultiBody(0, table, basePosition=[0, 0, -0.02], physicsClientId=self.client)
            pybullet.changeDynamics(self.table, -1, lateralFriction=friction, physicsClientId=self.client)
        for part in parts or []:
            self.add_static(part)
        self.bodies: list[int] = []
        self.centres: list[np.ndarray] = []

    def __enter__(self) -> TableSimulation:
        return self

    def __exit__(self, *exc) -> None:
        pybullet.disconnect(self.client)

    def add_static(self, part: Part) -> int:
        """A fixed box or cylinder of the background."""
        if part.shape == "box":
            shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[s / 2 for s in part.size], physicsClientId=self.client)
        else:
            shape = pybullet.createCollisionShape(
                pybullet.GEOM_CYLINDER, radius=part.size[0], height=part.size[2], physicsClientId=self.client
            )
        body = pybullet.createMultiBody(
            0,
            shape,
            basePosition=list(part.pose[:3, 3]),
            baseOrientation=list(Rotation.from_matrix(part.pose[:3, :3]).as_quat()),
            physicsClientId=self.client,
        )
        pybullet.changeDynamics(body, -1, lateralFriction=self.friction, physicsClientId=self.client)
        return body

    def add_object(self, spec: ObjectSpec, position: np.ndarray, rotation: np.ndarray, mass: float = 0.1) -> int:
        """Add a dynamic body whose centre of mass is its mesh's bounding-box centre."""
        centre = load_mesh(spec.physics_mesh).bounds.mean(axis=0) * np.asarray(spec.scale)
        shape = pybullet.createCollisionShape(
            pybullet.GEOM_MESH, fileName=str(spec.physics_mesh), meshScale=list(spec.scale), physicsClientId=self.client
        )
        if shape < 0:
            raise ValueError(f"PyBullet cannot load {spec.physics_mesh}")
        body = pybullet.createMultiBody(
            baseMass=mass,
            baseCollisionShapeIndex=shape,
            basePosition=list(position),
            baseOrientation=list(Rotation.from_matrix(rotation).as_quat()),
            baseInertialFramePosition=list(centre),
            physicsClientId=self.client,
        )
        pybullet.changeDynamics(
            body,
            -1,
            lateralFriction=self.friction,
            rollingFriction=0.001,
            spinningFriction=0.001,
            physicsClientId=self.client,
        )
        self.bodies.append(body)
        self.centres.append(centre)
        return body

    def remove(self, body: int) -> None:
        index = self.bodies.index(body)
        pybullet.removeBody(body, physicsClientId=self.client)
        del self.bodies[index], self.centres[index]

    def top_height(self) -> float:
        """Highest point of any body's bounding box (0 for an empty table)."""
        tops = [pybullet.getAABB(body, physicsClientId=self.client)[1][2] for body in self.bodies]
        return max(tops + [0.0])

    def step(self, steps: int) -> None:
        for _ in range(steps):
            pybullet.stepSimulation(physicsClientId=self.client)

    def poses(self) -> np.ndarray:
        """(K, 4, 4) mesh-frame-to-world transforms of all bodies."""
        poses = []
        for body, centre in zip(self.bodies, self.centres):
            position, orientation = pybullet.getBasePositionAndOrientation(body, physicsClientId=self.client)
            rotation = Rotation.from_quat(orientation).as_matrix()
            # PyBullet reports the centre-of-mass frame; the mesh frame sits -centre from it.
            poses.append(make_transform(rotation, np.asarray(position) - rotation @ centre))
        return np.array(poses).reshape(-1, 4, 4)

    def speeds(self) -> np.ndarray:
        """(K, 2) linear and angular speed of every body."""
        return np.array(
            [[np.linalg.norm(v) for v in pybullet.getBaseVelocity(body, physicsClientId=self.client)] for body in self.bodies]
        ).reshape(-1, 2)

    def check_sane(self) -> None:
        poses, speeds = self.poses(), self.speeds()
        if not (np.all(np.isfinite(poses)) and np.all(np.isfinite(speeds))):
            raise PhysicsExploded("non-finite pose or velocity")
        if np.any(np.abs(poses[:, :3, 3]) > 3.0) or np.any(speeds[:, 0] > 20.0):
            raise PhysicsExploded("body thrown out of the workspace")

    def settle(self, max_seconds: float = 4.0, linear_tol: float = 0.005, angular_tol: float = 0.05) -> bool:
        """Step until every body is at rest; False if that takes longer than ``max_seconds``."""
        chunk = 24
        for _ in range(int(max_seconds / TIME_STEP / chunk)):
            self.step(chunk)
            self.check_sane()
            speeds = self.speeds()
            if np.all(speeds[:, 0] < linear_tol) and np.all(speeds[:, 1] < angular_tol):
                return True
        return False


def drop_objects(
    simulation: TableSimulation, objects: list[ObjectSpec], rng: np.random.Generator, world: World | None = None
) -> np.ndarray:
    """Drop ``objects`` one by one into ``simulation`` over the world's drop area (the classic
    table's by default) and let them settle; True per object left on the support.

    Raises PhysicsExploded when the simulation diverges or never comes to rest.
    """
    world = world or classic_world()
    rotations = random_rotations(rng, len(objects))
    for spec, rotation in zip(objects, rotations):
        position = np.array([*(world.drop_centre + rng.uniform(-world.drop_half, world.drop_half, 2)), 0.0])
        # Start just above everything placed so far, so that no two bodies start interpenetrating.
        radius = np.linalg.norm(load_mesh(spec.physics_mesh).extents * np.asarray(spec.scale)) / 2
        position[2] = simulation.top_height() + radius + 0.01
        simulation.add_object(spec, position, rotation)
        simulation.step(60)
        simulation.check_sane()
    if not simulation.settle():
        raise PhysicsExploded("objects did not come to rest")
    return world.on_support(simulation.poses()[:, :3, 3])


def build_scene(objects: list[ObjectSpec], seed: int, world: World) -> Scene:
    """A settled scene of ``objects`` in ``world``; those that roll off the support are left out of it."""
    with TableSimulation(parts=None if world.config.classic else world.parts) as simulation:
        on_table = drop_objects(simulation, objects, np.random.default_rng(seed), world)
        poses = simulation.poses()
    for spec in np.array(objects, dtype=object)[~on_table]:
        log.info("scene %d: %s fell off the table and is left out", seed, spec.name)
    return Scene([spec for spec, keep in zip(objects, on_table) if keep], poses[on_table], seed)
