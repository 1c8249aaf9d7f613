"""Stage 4 of the data engine: RGB-D and instance masks by ray casting (Open3D RaycastingScene).

Rays go through pixel coordinates exactly as ``model.geometry.camera.backproject`` reads them, so a noiseless
render back-projects onto the true surface. Depth noise follows a structured-light camera: Gaussian
noise growing with z squared, dropout at depth edges and at grazing angles, and random missing
pixels. Colour is Lambertian shading of a per-object albedo under a random light, plus sensor noise.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import numpy as np
import open3d as o3d

from model.data.scenes import TABLE_HALF_SIZE
from model.geometry.camera import Intrinsics, pixel_grid
from model.geometry.frames import look_at, normalize

BACKGROUND = 0  # instance id of the table and of empty space


@dataclass
class Rendering:
    depth: np.ndarray  # (H, W) float32 metres, 0 where missing
    color: np.ndarray  # (H, W, 3) uint8
    instance: np.ndarray  # (H, W) int16, 0 = table/background, i = objects[i - 1]


@dataclass(frozen=True)
class NoiseModel:
    sigma_base: float = 0.0005  # metres
    sigma_quadratic: float = 0.0025  # metres per metre^2 of depth
    edge_jump: float = 0.01  # depth step (m) between neighbours that counts as an edge
    edge_dropout: float = 0.5
    grazing_cosine: float = 0.12  # surfaces seen more obliquely than this return nothing
    missing: float = 0.005
    color_sigma: float = 4.0  # uint8 levels


def table_mesh() -> o3d.geometry.TriangleMesh:
    box = o3d.geometry.TriangleMesh.create_box(2 * TABLE_HALF_SIZE, 2 * TABLE_HALF_SIZE, 0.02)
    box.translate((-TABLE_HALF_SIZE, -TABLE_HALF_SIZE, -0.02))
    return box


def sample_viewpoint(
    rng: np.random.Generator,
    centre: np.ndarray,
    elevation_deg: tuple[float, float] = (20.0, 80.0),
    distance: tuple[float, float] = (0.4, 0.9),
    aim_jitter: float = 0.03,
) -> np.ndarray:
    """T_world_cam of an oblique camera aimed near ``centre``."""
    elevation = np.radians(rng.uniform(*elevation_deg))
    azimuth = rng.uniform(0, 2 * np.pi)
    radius = rng.uniform(*distance)
    target = np.asarray(centre, float) + rng.uniform(-aim_jitter, aim_jitter, 3) * (1, 1, 0.3)
    offset = radius * np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
    return look_at(target + offset, target)


def camera_rays(intrinsics: Intrinsics, camera_pose: np.ndarray) -> np.ndarray:
    """(H, W, 6) world-frame rays whose hit distance t is the optical-frame depth z."""
    u, v = pixel_grid(intrinsics)
    directions = np.stack([(u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy, np.ones_like(u)], -1)
    world = directions @ camera_pose[:3, :3].T
    origins = np.broadcast_to(camera_pose[:3, 3], world.shape)
    return np.concatenate([origins, world], axis=-1).astype(np.float32)


def render(
    meshes: list[o3d.geometry.TriangleMesh],
    albedos: np.ndarray,
    intrinsics: Intrinsics,
    camera_pose: np.ndarray,
    rng: np.random.Generator,
    noise: NoiseModel | None = NoiseModel(),
    table: bool = True,
) -> Rendering:
    """Render world-frame ``meshes`` (instance i + 1 is meshes[i]) and optionally the table.

    ``albedos`` has one RGB row (0..1) per mesh plus a last row for the table.
    """
    scene = o3d.t.geometry.RaycastingScene()
    geometry_to_instance = {}
    for instance, mesh in enumerate(meshes, start=1):
        geometry_to_instance[scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(mesh))] = instance
    if table:
        geometry_to_instance[scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(table_mesh()))] = BACKGROUND
    rays = camera_rays(intrinsics, camera_pose)
    hits = scene.cast_rays(o3d.core.Tensor(rays))
    depth = hits["t_hit"].numpy().astype(np.float64)
    hit = np.isfinite(depth)
    depth[~hit] = 0.0
    geometry = hits["geometry_ids"].numpy().astype(np.int64)
    lookup = np.full(max(geometry_to_instance, default=0) + 2, BACKGROUND, dtype=np.int16)
    for geometry_id, instance in geometry_to_instance.items():
        lookup[geometry_id] = instance
    instance_map = np.where(hit, lookup[np.clip(geometry, 0, len(lookup) - 1)], BACKGROUND).astype(np.int16)
    normals = hits["primitive_normals"].numpy().astype(np.float64)
    view_directions = normalize(rays[..., 3:].astype(np.float64))
    facing = np.abs(np.sum(normals * view_directions, axis=-1))

    # Lambertian shading: per-instance albedo, table row last; the table gets a soft texture.
    albedo_index = np.where(instance_map > 0, instance_map - 1, len(albedos) - 1)
    albedo = albedos[albedo_index]
    if table:
        points = rays[..., :3] + depth[..., None] * rays[..., 3:]
        grain = 0.9 + 0.1 * np.sin(40.0 * points[..., 0] + 3.0 * np.sin(25.0 * points[..., 1]))
        albedo = np.where((instance_map == BACKGROUND)[..., None], albedo * grain[..., None], albedo)
    light = normalize(np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), 1.0]))
    diffuse = np.clip(np.abs(normals @ light), 0.0, 1.0)
    shade = rng.uniform(0.25, 0.4) + rng.uniform(0.5, 0.75) * diffuse
    color = np.where(hit[..., None], albedo * shade[..., None], 0.05) * 255.0
    if noise is None:
        return Rendering(depth.astype(np.float32), np.clip(color, 0, 255).astype(np.uint8), instance_map)

    color += rng.normal(0.0, noise.color_sigma, color.shape)
    depth = depth + rng.normal(0.0, 1.0, depth.shape) * (noise.sigma_base + noise.sigma_quadratic * depth**2)
    jump = np.zeros_like(depth, dtype=bool)
    jump[:, 1:] |= np.abs(np.diff(depth, axis=1)) > noise.edge_jump
    jump[1:, :] |= np.abs(np.diff(depth, axis=0)) > noise.edge_jump
    drop = (jump & (rng.random(depth.shape) < noise.edge_dropout)) | (facing < noise.grazing_cosine)
    drop |= rng.random(depth.shape) < noise.missing
    depth[drop | ~hit] = 0.0
    return Rendering(depth.astype(np.float32), np.clip(color, 0, 255).astype(np.uint8), instance_map)


def random_albedos(rng: np.random.Generator, count: int) -> np.ndarray:
    """(count + 1, 3) object colours plus a last, duller table colour, RGB in 0..1."""
    hue = rng.uniform(0, 1, count + 1)
    saturation = np.concatenate([rng.uniform(0.35, 1.0, count), rng.uniform(0.05, 0.3, 1)])
    value = np.concatenate([rng.uniform(0.4, 1.0, count), rng.uniform(0.4, 0.8, 1)])
    return np.array([colorsys.hsv_to_rgb(*hsv) for hsv in zip(hue, saturation, value)])
