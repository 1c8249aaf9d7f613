"""Stage 1 of the data engine: the object catalogue (meshes from ``pybullet_data``) and its splits.

Splits are fixed here and documented in docs/DATA.md:

* ``train``: random_urdfs 000-699;
* ``seen``: the train objects, in test scenes built from other seeds;
* ``similar``: random_urdfs 700-999, never used for training;
* ``novel``: named objects (mug, duck, teddy, lego, jenga, domino, torus, toys ...) whose shape
  families are absent from training;
* ``train_varied`` / ``val_varied``: the train blobs plus the procedural training families
  (``model.data.families``), in the varied world;
* ``wild``: the held-out procedural families and the named meshes of no trained family, in the
  wild world (out of domain, never trained on).

Each object gets one random scale, drawn from a hash of its name, so that its thinnest extent fits
the 0.10 m gripper; the scale is part of the object's identity and is stored with every view.
"""

from __future__ import annotations

import hashlib
import logging
from dataclasses import dataclass
from functools import cache, lru_cache
from pathlib import Path

import numpy as np
import open3d as o3d
import pybullet_data
import trimesh

from model.data.families import HELD_OUT_FAMILIES, TRAIN_FAMILIES, family_mesh_file, parse_family_name

log = logging.getLogger(__name__)

SPLITS = ("train", "seen", "similar", "novel", "train_varied", "val_varied", "wild")
# The world each split is made in (model/config/worlds/<name>.yaml); ``--world`` overrides it.
SPLIT_WORLDS = {
    "train": "classic",
    "seen": "classic",
    "similar": "classic",
    "novel": "classic",
    "train_varied": "varied",
    "val_varied": "varied",
    "wild": "wild",
}
FAMILY_INSTANCES = 80  # procedural objects per training family (names <family>000-079)
WILD_FAMILY_INSTANCES = 60
FAMILY_MESH_DIR = Path("cache/families")
TRAIN_BLOBS = range(0, 700)
SIMILAR_BLOBS = range(700, 1000)
# Named meshes of pybullet_data: name -> (visual mesh, URDF mesh scale xyz, physics mesh or None).
# A physics mesh is given where pybullet_data ships a convex decomposition of a concave shape.
NOVEL_OBJECTS = {
    "mug": ("objects/mug.obj", (1.0, 1.0, 1.0), "objects/mug_col.obj"),
    "duck": ("duck.obj", (0.05, 0.05, 0.05), "duck_vhacd.obj"),
    "teddy": ("teddy2_VHACD_CHs.obj", (0.1, 0.1, 0.1), None),
    "lego": ("lego/lego.obj", (0.1, 0.1, 0.1), "lego/lego_vhacd.obj"),
    "jenga": ("jenga/jenga.obj", (0.15, 0.05, 0.03), None),
    "domino": ("domino/domino.obj", (1.0, 1.0, 1.0), None),
    "torus": ("torus/torus_textured.obj", (1.0, 1.0, 1.0), None),
    "concave_box": ("toys/concave_box.obj", (1.0, 1.0, 1.0), None),
    "toy_cube": ("toys/cube.obj", (1.0, 1.0, 1.0), None),
    "toy_cylinder": ("toys/cylinder.obj", (1.0, 1.0, 1.0), None),
    "toy_prism": ("toys/prism.obj", (1.0, 1.0, 1.0), None),
    "shape_sorter": ("toys/shape_sorter.obj", (1.0, 1.0, 1.0), None),
    "sphere": ("textured_sphere_smooth.obj", (0.03, 0.03, 0.03), None),
    "bunny": ("bunny.obj", (1.0, 1.0, 1.0), None),
    "stone": ("stone.obj", (1.0, 1.0, 1.0), None),
}
# The shape family of each named mesh: a mesh whose family is trained on (a cube is a box) stays out of wild.
NAMED_FAMILIES = {"mug": "mug", "jenga": "box", "domino": "box", "toy_cube": "box", "toy_cylinder": "can", "sphere": "fruit"}
WILD_NAMED = tuple(name for name in NOVEL_OBJECTS if NAMED_FAMILIES.get(name, name) not in TRAIN_FAMILIES)
BLOB_URDF_SCALE = 0.015  # every random_urdfs/NNN.urdf declares this mesh scale
# Thinnest extent after scaling, in metres: leaves room for the 0.10 m gripper plus clearance.
MIN_EXTENT_RANGE = (0.025, 0.07)
MAX_EXTENT_LIMIT = 0.22


@dataclass(frozen=True)
class ObjectSpec:
    """One catalogue object. Mesh coordinates times ``scale`` (per axis) are the object frame, in metres."""

    name: str
    visual_mesh: Path
    physics_mesh: Path
    scale: tuple[float, float, float]  # URDF mesh scale times this project's random scale

    @property
    def key(self) -> str:
        return f"{self.name}@" + "x".join(f"{s:.5f}" for s in self.scale)


def data_root() -> Path:
    return Path(pybullet_data.getDataPath())


def _name_seed(name: str) -> int:
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "little")


def _random_scale(name: str, extents: np.ndarray) -> float:
    """Factor that puts the thinnest extent in MIN_EXTENT_RANGE, capped so no side exceeds the limit."""
    rng = np.random.default_rng(_name_seed(name))
    extents = np.sort(extents)
    factor = rng.uniform(*MIN_EXTENT_RANGE) / extents[0]
    return float(min(factor, MAX_EXTENT_LIMIT / extents[-1]))


@lru_cache(maxsize=2048)
def load_mesh(path: Path) -> trimesh.Trimesh:
    """Read a mesh file (cached per process); raises ValueError on an unreadable or empty mesh.

    trimesh, not Open3D, reads the files: Open3D drops all but the first object of the
    multi-object OBJ files that pybullet_data ships (the mug, for one).
    """
    if not Path(path).is_file() and parse_family_name(Path(path).stem) is not None:
        family_mesh_file(Path(path).stem, Path(path).parent)  # made on first use; RejectedObject says why not
    if not Path(path).is_file():
        raise ValueError(f"{path}: mesh file missing")
    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as error:  # trimesh raises many types for malformed files
        raise ValueError(f"{path}: unreadable mesh ({error})") from error
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0 or not np.all(np.isfinite(mesh.vertices)):
        raise ValueError(f"{path}: unreadable or empty mesh")
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    return mesh


def _make_spec(name: str, visual: Path, urdf_scale: tuple[float, float, float], physics: Path | None) -> ObjectSpec:
    vertices = load_mesh(visual).vertices * np.asarray(urdf_scale)
    extents = vertices.max(axis=0) - vertices.min(axis=0)
    if np.min(extents) <= 0:
        raise ValueError(f"{visual}: mesh is flat")
    factor = _random_scale(name, extents)
    scale = tuple(float(s * factor) for s in urdf_scale)
    return ObjectSpec(name, visual, physics or visual, scale)


def split_object_names(split: str) -> list[str]:
    """Object names of a split, in a fixed order."""
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; choose one of {SPLITS}")
    if split in ("train", "seen"):
        return [f"blob{i:03d}" for i in TRAIN_BLOBS]
    if split == "similar":
        return [f"blob{i:03d}" for i in SIMILAR_BLOBS]
    if split == "novel":
        return list(NOVEL_OBJECTS)
    if split == "wild":
        return [f"{family}{i:03d}" for family in HELD_OUT_FAMILIES for i in range(WILD_FAMILY_INSTANCES)] + list(WILD_NAMED)
    return [f"blob{i:03d}" for i in TRAIN_BLOBS] + [f"{family}{i:03d}" for family in TRAIN_FAMILIES for i in range(FAMILY_INSTANCES)]


def object_family(name: str) -> str:
    """The shape family of a catalogue object: blob, a procedural family, or a named mesh's."""
    parsed = parse_family_name(name)
    if parsed is not None:
        return parsed[0]
    if name.startswith("blob"):
        return "blob"
    return NAMED_FAMILIES.get(name, name)


@lru_cache(maxsize=2048)
def get_object(name: str) -> ObjectSpec:
    """The catalogue entry of ``name``; raises KeyError for an unknown name, ValueError for a bad mesh."""
    root = data_root()
    if name.startswith("blob") and name[4:].isdigit():
        index = name[4:]
        mesh = root / "random_urdfs" / index / f"{index}.obj"
        return _make_spec(name, mesh, (BLOB_URDF_SCALE,) * 3, None)
    if name in NOVEL_OBJECTS:
        visual, urdf_scale, physics = NOVEL_OBJECTS[name]
        return _make_spec(name, root / visual, urdf_scale, root / physics if physics else None)
    if parse_family_name(name) is not None:  # the mesh is made (and checked) when first loaded
        path = FAMILY_MESH_DIR.resolve() / f"{name}.obj"
        return ObjectSpec(name, path, path, (1.0, 1.0, 1.0))
    raise KeyError(f"unknown object {name!r}")


def o3d_mesh(mesh: trimesh.Trimesh, scale=(1.0, 1.0, 1.0)) -> o3d.geometry.TriangleMesh:
    """A trimesh mesh, scaled per axis, as an Open3D mesh with triangle normals (for ray casting)."""
    result = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(np.asarray(mesh.vertices) * np.asarray(scale)),
        o3d.utility.Vector3iVector(np.asarray(mesh.faces, dtype=np.int32)),
    )
    result.compute_triangle_normals()
    return result


def scaled_mesh(spec: ObjectSpec) -> o3d.geometry.TriangleMesh:
    """The visual mesh in the object frame, in metres, as an Open3D mesh with triangle normals."""
    return o3d_mesh(load_mesh(spec.visual_mesh), spec.scale)


def object_extents(spec: ObjectSpec) -> np.ndarray:
    """The sides of the object's oriented bounding box, in metres, thinnest first."""
    mesh = load_mesh(spec.visual_mesh).copy()
    mesh.apply_transform(np.diag([*spec.scale, 1.0]))
    return np.sort(mesh.bounding_box_oriented.primitive.extents)


@cache
def usable_objects(split: str) -> tuple[ObjectSpec, ...]:
    """The split's objects whose meshes load; an unreadable one is skipped with a logged reason."""
    specs = []
    for name in split_object_names(split):
        try:
            specs.append(get_object(name))
        except ValueError as error:
            log.warning("skipping object %s: %s", name, error)
    return tuple(specs)
