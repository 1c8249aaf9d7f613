"""The ground-truth scene of a view, as the scorers need it: object meshes and poses in the camera frame.

GraspNet-1Billion's evaluation checks each grasp against object models (points, voxel-sampled at
8 mm), a table slab and, for force closure, dex-net's mesh + signed-distance-field pair. ``SceneModel``
rebuilds all of that from a view file; ``export_dexnet_model`` writes the OBJ + SDF pair of an object
once (cached under ``cache/eval_models``), in the text format dex-net's ``SdfFile`` reads.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import open3d as o3d

from model.data.objects import get_object, scaled_mesh
from model.data.scenes import TABLE_HALF_SIZE
from model.data.views import View
from model.data.world import Part, parts_from_arrays
from model.geometry.frames import invert_transform, transform_points
from model.storage import atomic_save_npz, atomic_target

MODEL_VOXEL = 0.008  # GraspNet's voxel size for the object model points
TABLE_GRID = 0.008
TABLE_THICKNESS = 0.05
SDF_CELLS = 80  # cells along the longest side (plus padding)
SDF_PADDING = 4  # empty cells around the mesh, so line searches start outside it
EVAL_MODEL_DIR = Path("cache") / "eval_models"


@dataclass
class SceneModel:
    names: list[str]  # catalogue names; object i is instance i + 1
    meshes: list[o3d.geometry.TriangleMesh]  # object frame (metres)
    poses: np.ndarray  # (K, 4, 4) object frame -> camera frame
    model_points: list[np.ndarray]  # object frame, voxel-sampled
    table_points: np.ndarray  # camera frame: the support and every background part near the objects

    @classmethod
    def from_view(cls, view: View) -> SceneModel:
        names = [str(name) for name in view.object_names]
        camera_from_world = invert_transform(view.camera_pose)
        poses = np.einsum("ij,kjl->kil", camera_from_world, view.object_poses)
        meshes = [object_mesh(name) for name in names]
        if len(view.part_names):
            parts = parts_from_arrays(view.part_names, view.part_shapes, view.part_sizes, view.part_poses)
            table = background_points(parts, view.object_poses[:, :3, 3], TABLE_GRID, TABLE_THICKNESS)
        else:
            table = table_points(TABLE_HALF_SIZE, TABLE_GRID, TABLE_THICKNESS)
        return cls(names, meshes, poses, [model_points(name) for name in names], transform_points(camera_from_world, table))

    def camera_meshes(self) -> list[o3d.geometry.TriangleMesh]:
        return [o3d.geometry.TriangleMesh(mesh).transform(pose) for mesh, pose in zip(self.meshes, self.poses)]

    def camera_model_points(self) -> list[np.ndarray]:
        return [transform_points(pose, points) for pose, points in zip(self.poses, self.model_points)]


@lru_cache(maxsize=256)
def object_mesh(name: str) -> o3d.geometry.TriangleMesh:
    return scaled_mesh(get_object(name))


@lru_cache(maxsize=256)
def model_points(name: str, voxel: float = MODEL_VOXEL) -> np.ndarray:
    """Surface points of an object, dense-sampled then voxel-downsampled like GraspNet's models."""
    mesh = object_mesh(name)
    count = max(2000, int(mesh.get_surface_area() / voxel**2 * 8))
    o3d.utility.random.seed(0)  # the same model points in every run and process: the scores are reproducible
    cloud = mesh.sample_points_uniformly(count, use_triangle_normal=False)
    return np.asarray(cloud.voxel_down_sample(voxel).points)


def table_points(half_size: float, grid: float, thickness: float) -> np.ndarray:
    """A grid of points filling the table slab under z = 0 (world frame)."""
    xy = np.arange(-half_size, half_size + 1e-9, grid)
    z = np.arange(-thickness, 1e-9, grid)
    return np.stack(np.meshgrid(xy, xy, z, indexing="ij"), axis=-1).reshape(-1, 3)


def background_points(parts: list[Part], object_positions: np.ndarray, grid: float, thickness: float, reach: float = 0.35) -> np.ndarray:
    """Grid points of the parts (world frame) within ``thickness`` of their surfaces, near the objects'
    area (``reach``): the obstacles a gripper meets there, like GraspNet's table slab."""
    lower = np.asarray(object_positions)[:, :2].min(axis=0) - reach
    upper = np.asarray(object_positions)[:, :2].max(axis=0) + reach
    clouds = []
    for part in parts:
        if part.name == "floor":  # 0.6-0.9 m under the support: no grasp reaches it
            continue
        half = np.array(part.size) / 2 if part.shape == "box" else np.array([part.size[0], part.size[0], part.size[2] / 2])
        axes = [np.arange(-h, h + 1e-9, grid) if 2 * h > grid else np.zeros(1) for h in half]
        local = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        inside = half - np.abs(local)  # depth below each pair of faces
        if part.shape == "cylinder":
            inside[:, 0] = inside[:, 1] = part.size[0] - np.hypot(local[:, 0], local[:, 1])
        local = local[(inside.min(axis=1) >= -1e-9) & (inside.min(axis=1) <= thickness)]
        world = transform_points(part.pose, local)
        clouds.append(world[np.all((world[:, :2] >= lower) & (world[:, :2] <= upper), axis=1)])
    return np.concatenate(clouds) if clouds else np.zeros((0, 3))


def sdf_resolution(mesh: o3d.geometry.TriangleMesh, cells: int = SDF_CELLS) -> float:
    """Cell size of the exported SDF: the longest side of the mesh's box over ``cells``."""
    return float(np.max(np.asarray(mesh.get_max_bound()) - np.asarray(mesh.get_min_bound())) / cells)


def signed_distance_grid(
    mesh: o3d.geometry.TriangleMesh, cells: int = SDF_CELLS, padding: int = SDF_PADDING
) -> tuple[np.ndarray, np.ndarray, float]:
    """Signed distances (negative inside) on a cubic-celled grid around the mesh: values (nx, ny, nz), origin, resolution."""
    lower, upper = np.asarray(mesh.get_min_bound()), np.asarray(mesh.get_max_bound())
    resolution = sdf_resolution(mesh, cells)
    origin = lower - padding * resolution
    dims = np.ceil((upper - lower) / resolution).astype(int) + 2 * padding + 1
    axes = [origin[i] + resolution * np.arange(dims[i]) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).astype(np.float32)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(mesh))
    distances = scene.compute_signed_distance(o3d.core.Tensor(grid.reshape(-1, 3))).numpy().reshape(grid.shape[:3])
    return distances.astype(np.float64), origin, resolution


def object_sdf(name: str, directory: Path = EVAL_MODEL_DIR) -> tuple[np.ndarray, np.ndarray, float]:
    """The object's SDF grid (values, origin, resolution), computed once and cached as npz."""
    path = Path(directory) / f"{get_object(name).key}.sdf.npz"
    if path.exists():
        with np.load(path) as stored:
            return stored["values"], stored["origin"], float(stored["resolution"])
    values, origin, resolution = signed_distance_grid(object_mesh(name))
    atomic_save_npz(path, values=values.astype(np.float32), origin=origin, resolution=np.float64(resolution))
    return values.astype(np.float32), origin, resolution


def export_dexnet_model(name: str, directory: Path = EVAL_MODEL_DIR) -> Path:
    """Write ``<name>.obj`` and ``<name>.sdf`` (once) and return the path without extension."""
    stem = Path(directory) / get_object(name).key  # keys hold dots: append, never with_suffix
    obj_path, sdf_path = Path(f"{stem}.obj"), Path(f"{stem}.sdf")
    if not sdf_path.exists():
        mesh = object_mesh(name)
        lines = [f"v {x:.7f} {y:.7f} {z:.7f}" for x, y, z in np.asarray(mesh.vertices)]
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in np.asarray(mesh.triangles)]
        with atomic_target(obj_path) as temporary:
            Path(temporary).write_text("\n".join(lines) + "\n")
        values, origin, resolution = object_sdf(name, directory)
        # dex-net's SdfFile: dims, origin, resolution, then one value a line with x varying fastest.
        (nx, ny, nz), (ox, oy, oz) = values.shape, origin
        header = f"{nx} {ny} {nz}\n{ox:.7f} {oy:.7f} {oz:.7f}\n{resolution:.9f}\n"
        with atomic_target(sdf_path) as temporary:
            with open(temporary, "w") as stream:
                stream.write(header)
                np.savetxt(stream, values.transpose(2, 1, 0).reshape(-1), fmt="%.6f")
    return stem
