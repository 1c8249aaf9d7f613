"""The world around the objects: supports, backgrounds, cameras and sensors, randomized per scene.

A world is described by a named YAML file, ``model/config/worlds/<name>.yaml`` (``WorldConfig``):

* ``classic``: the engine's first world (one 0.8 m table, cameras 0.4-0.9 m, one noise model);
  the splits train / seen / similar / novel keep it, so their figures stay comparable;
* ``varied``: tables of any size above a floor, bins and trays, walls and shelves, pedestals and
  large boxes, cameras 0.3-1.6 m of common sensors, three depth-sensor models, random colour;
* ``wild``: held-out combinations for the out-of-domain split (bins and large tables from
  1.1-1.6 m, noiseless and ToF-like depth, the pedestal always there).

Every support and background part is made of boxes and cylinders (``Part``): PyBullet simulates
them as static bodies, the renderer casts rays at their meshes, and the labels treat them as
background (semantic 0, never graspable) and as obstacles for the gripper. The support top is
always the world plane z = 0 (the table top, or the floor of a bin), as in the classic world.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import trimesh
import yaml

from model.data.sensors import SENSORS
from model.geometry.camera import CAMERA_MODELS
from model.geometry.frames import look_at, make_transform, rotation_about_z

WORLD_DIR = Path(__file__).resolve().parents[1] / "config" / "worlds"
MIN_CAMERA_DISTANCE = 0.2  # metres: closer than any depth camera of CAMERA_MODELS can measure
FLOOR_SIZE = 8.0


class WorldConfigError(ValueError):
    """A world configuration outside its ranges; the message names the field."""


@dataclass(frozen=True)
class WorldConfig:
    """Ranges are [low, high]; shares are probabilities per scene (per view for the camera/sensor)."""

    name: str
    classic: bool = False  # the first engine's fixed table, camera sampler and noise model
    objects: tuple[int, int] = (1, 10)
    table_side: tuple[float, float] = (0.5, 2.0)
    table_thickness: tuple[float, float] = (0.02, 0.06)
    table_height: tuple[float, float] = (0.6, 0.9)  # table top above the floor
    drop_half: tuple[float, float] = (0.1, 0.2)  # half side of the area objects are dropped in
    bin_share: float = 0.3
    bin_side: tuple[float, float] = (0.25, 0.6)  # inner side
    bin_wall_height: tuple[float, float] = (0.04, 0.25)
    bin_wall_thickness: tuple[float, float] = (0.005, 0.02)
    wall_share: float = 0.3
    shelf_share: float = 0.5  # of the scenes with a wall, a shelf board above the objects
    wall_distance: tuple[float, float] = (0.1, 0.4)  # from the drop area's edge
    pedestal_share: float = 0.35
    pedestal_diameter: tuple[float, float] = (0.10, 0.20)
    pedestal_height: tuple[float, float] = (0.15, 0.6)
    large_box_share: float = 0.2
    camera_distance: tuple[float, float] = (0.3, 1.6)
    camera_elevation_deg: tuple[float, float] = (15.0, 90.0)
    camera_roll_deg: tuple[float, float] = (-180.0, 180.0)
    cameras: tuple[str, ...] = tuple(CAMERA_MODELS)
    sensors: tuple[str, ...] = ("noiseless", "realsense", "realsense", "tof")  # drawn uniformly: repeat to weight
    no_color_share: float = 0.2
    textured_object_share: float = 0.3

    def __post_init__(self) -> None:
        for item in fields(self):
            value = getattr(self, item.name)
            if item.name.endswith("_share") and not 0.0 <= value <= 1.0:
                raise WorldConfigError(f"world {self.name}: {item.name} must be a probability in [0, 1], got {value}")
            if isinstance(value, tuple) and value and isinstance(value[0], (int, float)):
                if len(value) != 2 or value[0] > value[1]:
                    raise WorldConfigError(f"world {self.name}: {item.name} must be [low, high] with low <= high, got {list(value)}")
                if item.name != "camera_roll_deg" and value[0] < 0:
                    raise WorldConfigError(f"world {self.name}: {item.name} must not be negative, got {list(value)}")
        if self.camera_distance[0] < MIN_CAMERA_DISTANCE:
            raise WorldConfigError(
                f"world {self.name}: camera_distance {self.camera_distance[0]} m is closer than the {MIN_CAMERA_DISTANCE} m a depth camera measures"
            )
        if not (0.0 <= self.camera_elevation_deg[0] and self.camera_elevation_deg[1] <= 90.0):
            raise WorldConfigError(f"world {self.name}: camera_elevation_deg must lie in [0, 90], got {list(self.camera_elevation_deg)}")
        if self.objects[0] < 1:
            raise WorldConfigError(f"world {self.name}: objects must be at least 1, got {list(self.objects)}")
        for name in self.sensors:
            if name not in SENSORS:
                raise WorldConfigError(f"world {self.name}: sensors: unknown sensor {name!r}; choose from {sorted(SENSORS)}")
        for name in self.cameras:
            if name not in CAMERA_MODELS:
                raise WorldConfigError(f"world {self.name}: cameras: unknown camera {name!r}; choose from {sorted(CAMERA_MODELS)}")
        if not self.sensors or not self.cameras:
            raise WorldConfigError(f"world {self.name}: sensors and cameras must each name at least one")

    @classmethod
    def from_dict(cls, values: dict) -> WorldConfig:
        known = {item.name for item in fields(cls)}
        unknown = set(values) - known
        if unknown:
            raise WorldConfigError(f"world {values.get('name', '?')}: unknown fields {sorted(unknown)}")
        return cls(**{key: tuple(value) if isinstance(value, list) else value for key, value in values.items()})

    @classmethod
    def named(cls, name: str) -> WorldConfig:
        path = WORLD_DIR / f"{name}.yaml"
        if not path.is_file():
            choices = sorted(p.stem for p in WORLD_DIR.glob("*.yaml"))
            raise WorldConfigError(f"world: unknown world {name!r}; choose from {choices}")
        return cls.from_dict({"name": name, **(yaml.safe_load(path.read_text()) or {})})


@dataclass(frozen=True)
class Part:
    """One static box or cylinder of the background, centred at ``pose`` (world frame)."""

    name: str  # table, floor, bin_floor, bin_wall, wall, shelf, pedestal, large_box
    shape: str  # "box": size = full extents; "cylinder": size = (radius, radius, height)
    size: tuple[float, float, float]
    pose: np.ndarray  # (4, 4)

    def mesh(self) -> trimesh.Trimesh:
        if self.shape == "box":
            return trimesh.creation.box(extents=self.size, transform=self.pose)
        return trimesh.creation.cylinder(radius=self.size[0], height=self.size[2], sections=48, transform=self.pose)


# Parts whose tops lie at or below the support plane z = 0: the labels' plane test covers them.
BELOW_SUPPORT = ("table", "floor", "bin_floor")


def parts_as_arrays(parts: list[Part]) -> dict[str, np.ndarray]:
    """The view file's columns for ``parts`` (docs/DATA.md)."""
    return {
        "part_names": np.array([p.name for p in parts], dtype="<U16"),
        "part_shapes": np.array([p.shape for p in parts], dtype="<U16"),
        "part_sizes": np.array([p.size for p in parts], dtype=np.float64).reshape(-1, 3),
        "part_poses": np.array([p.pose for p in parts], dtype=np.float64).reshape(-1, 4, 4),
    }


def parts_from_arrays(names, shapes, sizes, poses) -> list[Part]:
    return [Part(str(n), str(s), tuple(float(v) for v in size), np.asarray(pose)) for n, s, size, pose in zip(names, shapes, sizes, poses)]


@dataclass
class World:
    """One scene's background and where its objects go."""

    config: WorldConfig
    parts: list[Part]
    drop_centre: np.ndarray  # (2,) world xy
    drop_half: float
    support_lower: np.ndarray  # (2,) xy of the support top; objects that leave it are dropped
    support_upper: np.ndarray
    kind: str  # "table" or "bin"
    camera_side: float | None = None  # azimuth (rad) the cameras look from when a wall closes one side

    def on_support(self, positions: np.ndarray) -> np.ndarray:
        """True for object origins resting on the support (not fallen to the floor or off the table)."""
        positions = np.asarray(positions).reshape(-1, 3)
        inside = np.all((positions[:, :2] > self.support_lower) & (positions[:, :2] < self.support_upper), axis=1)
        return inside & (positions[:, 2] > -0.05)


def _box(name: str, size, centre, yaw: float = 0.0) -> Part:
    return Part(name, "box", tuple(float(s) for s in size), make_transform(rotation_about_z(yaw), np.asarray(centre, float)))


def classic_world(config: WorldConfig | None = None) -> World:
    """The first engine's world: a 0.8 m square table, top at z = 0, objects dropped within 0.12 m."""
    config = config or WorldConfig(name="classic", classic=True)
    table = _box("table", (0.8, 0.8, 0.02), (0.0, 0.0, -0.01))
    return World(config, [table], np.zeros(2), 0.12, np.full(2, -0.38), np.full(2, 0.38), "table")


def sample_world(config: WorldConfig, rng: np.random.Generator) -> World:
    """The background of one scene, drawn from ``config``'s ranges (the classic world draws nothing)."""
    if config.classic:
        return classic_world(config)
    uniform = rng.uniform
    side = uniform(*config.table_side, 2)
    thickness, height = uniform(*config.table_thickness), uniform(*config.table_height)
    drop_half = uniform(*config.drop_half)
    in_bin = rng.random() < config.bin_share
    parts: list[Part] = []
    if in_bin:
        inner = uniform(*config.bin_side, 2)
        wall_height, wall = uniform(*config.bin_wall_height), uniform(*config.bin_wall_thickness)
        bin_floor = 0.01
        side = np.maximum(side, inner + 2 * wall + 0.2)  # the bin stands on the table
        drop_half = max(0.03, min(drop_half, float(np.min(inner)) / 2 - 0.03))
    # Objects land somewhere on the table, not always in its middle; the table's centre is the origin.
    margin = np.maximum(side / 2 - max(drop_half, 0.1) - 0.05, 0.0)
    centre = uniform(-margin, margin)
    top = -bin_floor if in_bin else 0.0
    parts.append(_box("table", (*side, thickness), (0.0, 0.0, top - thickness / 2)))
    parts.append(_box("floor", (FLOOR_SIZE, FLOOR_SIZE, 0.02), (0.0, 0.0, top - height - 0.01)))
    support_lower, support_upper = -side / 2, side / 2
    if in_bin:
        half = inner / 2 + wall
        parts.append(_box("bin_floor", (*(2 * half), bin_floor), (*centre, -bin_floor / 2)))
        for axis in (0, 1):
            for sign in (-1.0, 1.0):
                size = np.array([2 * half[0], 2 * half[1], wall_height])
                size[axis] = wall
                offset = np.zeros(2)
                offset[axis] = sign * (half[axis] - wall / 2)
                parts.append(_box("bin_wall", size, (*(centre + offset), wall_height / 2)))
    # Around the drop area: a wall (maybe with a shelf), a pedestal, a large box, on random sides.
    directions = rng.permutation(4) * (np.pi / 2) + uniform(-0.4, 0.4)
    camera_side = None
    reach = drop_half + (float(np.max(inner)) / 2 + wall if in_bin else 0.0)
    if rng.random() < config.wall_share:
        angle = directions[0]
        camera_side = angle + np.pi  # a camera behind the wall would see nothing but the wall
        normal = np.array([np.cos(angle), np.sin(angle)])
        distance = reach + uniform(*config.wall_distance)
        wall_height = uniform(0.3, 0.8)
        parts.append(_box("wall", (0.03, side.max() + 0.4, wall_height), (*(centre + distance * normal), wall_height / 2), angle))
        if rng.random() < config.shelf_share:
            depth, level = uniform(0.2, 0.35), uniform(0.3, 0.5)
            board = centre + (distance - depth / 2) * normal
            parts.append(_box("shelf", (depth, side.max() + 0.4, 0.02), (*board, level), angle))
    if rng.random() < config.pedestal_share:
        angle, radius = directions[1], uniform(*config.pedestal_diameter) / 2
        pedestal_height = uniform(*config.pedestal_height)
        position = centre + (reach + radius + uniform(0.05, 0.25)) * np.array([np.cos(angle), np.sin(angle)])
        parts.append(
            Part("pedestal", "cylinder", (radius, radius, pedestal_height), make_transform(np.eye(3), [*position, pedestal_height / 2]))
        )
    if rng.random() < config.large_box_share:
        angle, size = directions[2], uniform(0.2, 0.4, 3)
        position = centre + (reach + size.max() / 2 + uniform(0.05, 0.2)) * np.array([np.cos(angle), np.sin(angle)])
        parts.append(_box("large_box", size, (*position, size[2] / 2), uniform(0, np.pi)))
    return World(config, parts, centre, float(drop_half), support_lower, support_upper, "bin" if in_bin else "table", camera_side)


def sample_camera_pose(
    config: WorldConfig, rng: np.random.Generator, object_positions: np.ndarray, camera_side: float | None = None
) -> np.ndarray:
    """T_world_cam of a camera aimed anywhere over the objects' area, at a random distance,
    elevation and roll about its optical axis; within 70 degrees of azimuth ``camera_side`` if given."""
    xy = np.asarray(object_positions)[:, :2]
    target = np.array([*rng.uniform(xy.min(axis=0) - 0.03, xy.max(axis=0) + 0.03), rng.uniform(0.0, 0.05)])
    elevation = np.radians(rng.uniform(*config.camera_elevation_deg))
    azimuth = rng.uniform(0, 2 * np.pi) if camera_side is None else camera_side + rng.uniform(-1.2, 1.2)
    distance = rng.uniform(*config.camera_distance)
    offset = distance * np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
    pose = look_at(target + offset, target)
    roll = np.radians(rng.uniform(*config.camera_roll_deg))
    return pose @ make_transform(rotation_about_z(roll), np.zeros(3))
