"""Procedural household objects: one generator per family, each with random parameters chosen to
keep the object graspable by the 0.10 m parallel-jaw gripper.

Meshes are built with manifold3d (solid modelling: revolved profiles, unions, differences), so
every object is watertight by construction; ``check_object`` verifies it anyway, and the gripper
range, before an object is used. An object is named ``<family><index>`` (``mug017``); its
parameters come from a hash of that name, so a name always means the same mesh. Meshes are in
metres, resting frame arbitrary (the scene drops them at a random orientation).

Families held out of training (for ``novel_families`` and ``wild``): ``HELD_OUT_FAMILIES``.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Callable
from pathlib import Path

import manifold3d
import numpy as np
import trimesh

from model.storage import atomic_write_bytes

SEGMENTS = 40  # circular resolution: about 3 mm facets on a 4 cm radius
# The thinnest extent must leave the fingers 5 mm of clearance each in the 0.10 m gripper.
GRASPABLE_EXTENT = 0.09
SMALLEST_EXTENT = 0.004


class RejectedObject(ValueError):
    """A generated object is unusable (not watertight, outside the gripper's range); says why."""


def _revolve(profile: list[tuple[float, float]]) -> manifold3d.Manifold:
    """Solid of revolution about z of a closed (radius, height) outline, counter-clockwise."""
    return manifold3d.Manifold.revolve(manifold3d.CrossSection([np.asarray(profile, float)]), SEGMENTS)


def _cylinder(radius: float, height: float) -> manifold3d.Manifold:
    return manifold3d.Manifold.cylinder(height, radius, radius, SEGMENTS)


def _box(x: float, y: float, z: float) -> manifold3d.Manifold:
    return manifold3d.Manifold.cube((x, y, z), True)


def make_box(rng: np.random.Generator) -> manifold3d.Manifold:
    """A carton: one side 2.5-8 cm (the grasp), the others up to 20 cm."""
    return _box(rng.uniform(0.025, 0.08), rng.uniform(0.04, 0.2), rng.uniform(0.04, 0.2))


def make_can(rng: np.random.Generator) -> manifold3d.Manifold:
    """A can or cylinder: radius 1.5-4.3 cm, 4-18 cm tall, a small bevel at both rims."""
    radius, height = rng.uniform(0.015, 0.043), rng.uniform(0.04, 0.18)
    bevel = 0.1 * radius
    return _revolve([(0, 0), (radius - bevel, 0), (radius, bevel), (radius, height - bevel), (radius - bevel, height), (0, height)])


def make_bottle(rng: np.random.Generator) -> manifold3d.Manifold:
    """A bottle: a body (radius 2.5-4.3 cm), a shoulder and a neck (radius 1-1.6 cm)."""
    body, neck = rng.uniform(0.025, 0.043), rng.uniform(0.01, 0.016)
    height = rng.uniform(0.12, 0.26)
    shoulder = height * rng.uniform(0.55, 0.75)
    neck_start = shoulder + rng.uniform(0.02, 0.05)
    return _revolve([(0, 0), (body, 0), (body, shoulder), (neck, neck_start), (neck, height), (0, height)])


def _vessel_profile(rng: np.random.Generator, radius: float, height: float, wall: float, flare: float) -> list[tuple[float, float]]:
    """Outline of an open vessel with ``wall`` thickness: outer wall up, rim, inner wall down."""
    bottom = max(wall, 0.004)
    top = radius * (1 + flare)
    return [(0, 0), (radius, 0), (top, height), (top - wall, height), (radius - wall, bottom), (0, bottom)]


def make_bowl(rng: np.random.Generator) -> manifold3d.Manifold:
    """A bowl: 4-8 cm tall, flared rim, walls 3-8 mm thick (the rim is the grasp)."""
    radius = rng.uniform(0.03, 0.06)
    return _revolve(_vessel_profile(rng, radius, rng.uniform(0.04, 0.08), rng.uniform(0.003, 0.008), rng.uniform(0.3, 0.7)))


def make_cup(rng: np.random.Generator) -> manifold3d.Manifold:
    """A cup or glass: radius 2.5-4.2 cm, 6-13 cm tall, walls 2-6 mm."""
    radius = rng.uniform(0.025, 0.042)
    return _revolve(_vessel_profile(rng, radius, rng.uniform(0.06, 0.13), rng.uniform(0.002, 0.006), rng.uniform(0.0, 0.15)))


def make_mug(rng: np.random.Generator) -> manifold3d.Manifold:
    """A mug: a straight cup and a D-shaped handle (a half torus) on its side."""
    radius, height, wall = rng.uniform(0.03, 0.042), rng.uniform(0.07, 0.11), rng.uniform(0.003, 0.006)
    body = _revolve(_vessel_profile(rng, radius, height, wall, 0.0))
    bend, thickness = rng.uniform(0.018, 0.03), rng.uniform(0.005, 0.008)
    ring = manifold3d.CrossSection.circle(thickness, 16).translate((bend, 0.0))
    handle = manifold3d.Manifold.revolve(ring, SEGMENTS, 180.0)  # the half ring in the xy plane, y >= 0
    # (x, y, z) -> (y, z, x): the ring stands in the xz plane and bulges out along +x, its ends in the wall.
    upright = np.array([[0.0, 1.0, 0.0, radius - wall / 2], [0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, height / 2]])
    handle = handle.transform(upright)
    return body + handle


def make_tool(rng: np.random.Generator) -> manifold3d.Manifold:
    """A hammer- or spatula-like tool: a handle (radius 1-1.8 cm, 10-20 cm) and a head at one end."""
    radius, length = rng.uniform(0.01, 0.018), rng.uniform(0.1, 0.2)
    handle = _cylinder(radius, length)
    if rng.random() < 0.5:  # hammer: a block across the handle's end
        head = _box(rng.uniform(0.06, 0.11), rng.uniform(0.02, 0.035), rng.uniform(0.02, 0.035))
    else:  # spatula: a thin blade continuing the handle
        head = _box(rng.uniform(0.05, 0.08), rng.uniform(0.004, 0.008), rng.uniform(0.05, 0.09))
    return handle + head.translate((0.0, 0.0, length))


def make_fruit(rng: np.random.Generator) -> manifold3d.Manifold:
    """An apple/orange/lemon-like ellipsoid, 5-8.5 cm across its narrowest axis."""
    radii = np.sort(rng.uniform(0.025, 0.055, 3))
    radii[0] = min(radii[0], 0.0425)
    return manifold3d.Manifold.sphere(1.0, SEGMENTS).scale(tuple(radii))


def make_banana(rng: np.random.Generator) -> manifold3d.Manifold:
    """A banana: a tube (radius 1.5-2 cm) bent along a 60-100 degree arc, capped by spheres."""
    radius, bend, sweep = rng.uniform(0.015, 0.02), rng.uniform(0.08, 0.13), rng.uniform(60.0, 100.0)
    tube = manifold3d.Manifold.revolve(manifold3d.CrossSection.circle(radius, 20).translate((bend, 0.0)), SEGMENTS, sweep)
    ends = [(bend * np.cos(np.radians(a)), bend * np.sin(np.radians(a)), 0.0) for a in (0.0, sweep)]
    caps = [manifold3d.Manifold.sphere(radius, 20).translate(end) for end in ends]
    return tube + caps[0] + caps[1]


def make_plate(rng: np.random.Generator) -> manifold3d.Manifold:
    """A plate: 16-26 cm across, 1.5-3 cm tall at the rim, 4-7 mm thick (the rim is the grasp)."""
    radius, rim, thickness = rng.uniform(0.08, 0.13), rng.uniform(0.015, 0.03), rng.uniform(0.004, 0.007)
    base = radius * rng.uniform(0.5, 0.65)
    return _revolve([(0, 0), (base, 0), (radius, rim), (radius - thickness, rim), (base - thickness, thickness), (0, thickness)])


def make_book(rng: np.random.Generator) -> manifold3d.Manifold:
    """A book: 1.5-5 cm thick, 12-24 cm by 9-17 cm."""
    return _box(rng.uniform(0.015, 0.05), rng.uniform(0.12, 0.24), rng.uniform(0.09, 0.17))


FAMILIES: dict[str, Callable[[np.random.Generator], manifold3d.Manifold]] = {
    "box": make_box,
    "can": make_can,
    "bottle": make_bottle,
    "bowl": make_bowl,
    "cup": make_cup,
    "mug": make_mug,
    "tool": make_tool,
    "fruit": make_fruit,
    "banana": make_banana,
    "plate": make_plate,
    "book": make_book,
}
HELD_OUT_FAMILIES = ("tool", "banana")  # never in training: the novel families of ``wild``
TRAIN_FAMILIES = tuple(f for f in FAMILIES if f not in HELD_OUT_FAMILIES)
_NAME = re.compile(r"^([a-z]+)(\d{3})$")


def parse_family_name(name: str) -> tuple[str, int] | None:
    """(family, index) of a procedural object's name, or None when the name is not one."""
    match = _NAME.match(name)
    if match is None or match.group(1) not in FAMILIES:
        return None
    return match.group(1), int(match.group(2))


def _rng(name: str) -> np.random.Generator:
    return np.random.default_rng(int.from_bytes(hashlib.sha256(f"sscl-family:{name}".encode()).digest()[:8], "little"))


def check_object(mesh: trimesh.Trimesh, name: str = "object") -> None:
    """Raise RejectedObject unless ``mesh`` is watertight and fits the gripper somewhere."""
    if not mesh.is_watertight:
        raise RejectedObject(f"{name}: mesh is not watertight")
    extents = np.sort(mesh.bounding_box_oriented.primitive.extents)
    if extents[0] > GRASPABLE_EXTENT:
        raise RejectedObject(f"{name}: thinnest extent {extents[0] * 100:.1f} cm exceeds the gripper's {GRASPABLE_EXTENT * 100:.0f} cm")
    if extents[0] < SMALLEST_EXTENT:
        raise RejectedObject(f"{name}: thinnest extent {extents[0] * 1000:.1f} mm is too thin to render or grasp")


def family_mesh(name: str) -> trimesh.Trimesh:
    """The checked mesh of procedural object ``name`` (metres); raises KeyError or RejectedObject."""
    parsed = parse_family_name(name)
    if parsed is None:
        raise KeyError(f"{name!r} is not a procedural object name (<family><3 digits>, families {sorted(FAMILIES)})")
    solid = FAMILIES[parsed[0]](_rng(name))
    result = solid.to_mesh()
    mesh = trimesh.Trimesh(np.asarray(result.vert_properties)[:, :3].astype(np.float64), np.asarray(result.tri_verts), process=True)
    mesh.apply_translation(-mesh.bounds.mean(axis=0))
    check_object(mesh, name)
    return mesh


def family_mesh_file(name: str, directory: Path) -> Path:
    """``family_mesh(name)`` written once as ``directory/<name>.obj`` (atomically); its path."""
    path = Path(directory) / f"{name}.obj"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, trimesh.exchange.obj.export_obj(family_mesh(name), include_normals=False).encode())
    return path
