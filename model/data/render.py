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
from model.data.sensors import SENSORS, Surface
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


@dataclass
class RayHits:
    depth: np.ndarray  # (H, W) float64 optical-frame depth, 0 where nothing was hit
    hit: np.ndarray  # (H, W) bool
    surface: np.ndarray  # (H, W) int64 index into the cast meshes, -1 where nothing was hit
    normals: np.ndarray  # (H, W, 3) world-frame surface normals
    rays: np.ndarray  # (H, W, 6) world-frame origins and directions
    facing: np.ndarray  # (H, W) |cos| between normal and ray

    @property
    def points(self) -> np.ndarray:
        return self.rays[..., :3] + self.depth[..., None] * self.rays[..., 3:]


def cast_rays(meshes: list[o3d.geometry.TriangleMesh], intrinsics: Intrinsics, camera_pose: np.ndarray) -> RayHits:
    """Cast one ray per pixel at world-frame ``meshes``; which mesh each pixel sees, and where."""
    scene = o3d.t.geometry.RaycastingScene()
    geometry_to_surface = {scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(mesh)): index for index, mesh in enumerate(meshes)}
    rays = camera_rays(intrinsics, camera_pose)
    hits = scene.cast_rays(o3d.core.Tensor(rays))
    depth = hits["t_hit"].numpy().astype(np.float64)
    hit = np.isfinite(depth)
    depth[~hit] = 0.0
    geometry = hits["geometry_ids"].numpy().astype(np.int64)
    lookup = np.full(max(geometry_to_surface, default=0) + 2, -1, dtype=np.int64)
    for geometry_id, index in geometry_to_surface.items():
        lookup[geometry_id] = index
    surface = np.where(hit, lookup[np.clip(geometry, 0, len(lookup) - 1)], -1)
    normals = hits["primitive_normals"].numpy().astype(np.float64)
    facing = np.abs(np.sum(normals * normalize(rays[..., 3:].astype(np.float64)), axis=-1))
    return RayHits(depth, hit, surface, normals, rays, facing)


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
    surfaces = list(meshes) + ([table_mesh()] if table else [])
    cast = cast_rays(surfaces, intrinsics, camera_pose)
    depth, hit, normals, rays = cast.depth, cast.hit, cast.normals, cast.rays
    ids = np.append(np.arange(1, len(meshes) + 1), [BACKGROUND] * (table + 1)).astype(np.int16)  # last: no hit
    instance_map = ids[cast.surface]
    facing = cast.facing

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


TEXTURES = ("plain", "checker", "stripes", "grain")


@dataclass
class Looks:
    """How each surface looks (one row per rendered mesh): albedo, a second colour for its texture,
    the texture and its period (m), and whether it is shiny."""

    albedo: np.ndarray  # (S, 3) RGB 0..1
    second: np.ndarray  # (S, 3)
    texture: np.ndarray  # (S,) index into TEXTURES
    period: np.ndarray  # (S,) metres
    specular: np.ndarray  # (S,) bool


def _hsv(rng: np.random.Generator, count: int, saturation: tuple[float, float], value: tuple[float, float]) -> np.ndarray:
    hsv = np.stack([rng.uniform(0, 1, count), rng.uniform(*saturation, count), rng.uniform(*value, count)], axis=1)
    return np.array([colorsys.hsv_to_rgb(*row) for row in hsv]).reshape(count, 3)


def random_looks(rng: np.random.Generator, objects: int, parts: int, textured_object_share: float) -> Looks:
    """Looks of ``objects`` objects then ``parts`` background parts: any colour for objects (dark and
    shiny ones included, which depth sensors drop), mostly textured, duller backgrounds."""
    count = objects + parts
    albedo = np.concatenate([_hsv(rng, objects, (0.0, 1.0), (0.05, 1.0)), _hsv(rng, parts, (0.0, 0.5), (0.15, 0.9))])
    second = np.clip(albedo * rng.uniform(0.4, 1.4, (count, 1)) + rng.normal(0, 0.1, (count, 3)), 0, 1)
    textured = np.concatenate([rng.random(objects) < textured_object_share, rng.random(parts) < 0.8])
    texture = np.where(textured, rng.integers(1, len(TEXTURES), count), 0)
    period = rng.uniform(0.01, 0.15, count)
    specular = np.concatenate([rng.random(objects) < 0.2, rng.random(parts) < 0.1])
    return Looks(albedo, second, texture, period, specular)


def _texture_weight(kind: np.ndarray, points: np.ndarray, period: np.ndarray) -> np.ndarray:
    """(H, W) share of the second colour at each point, by the texture of its surface."""
    scaled = points / period[..., None]
    checker = (np.floor(scaled).sum(axis=-1) % 2).astype(float)
    stripes = 0.5 + 0.5 * np.sin(2 * np.pi * scaled[..., 0] + np.pi * scaled[..., 1])
    grain = 0.5 + 0.5 * np.sin(2 * np.pi * np.hypot(scaled[..., 0], scaled[..., 1]) + 2.0 * np.sin(5.0 * scaled[..., 2]))
    return np.select([kind == 1, kind == 2, kind == 3], [checker, stripes, grain], 0.0)


def render_world(
    meshes: list[o3d.geometry.TriangleMesh],
    background: list[o3d.geometry.TriangleMesh],
    looks: Looks,
    intrinsics: Intrinsics,
    camera_pose: np.ndarray,
    rng: np.random.Generator,
    sensor: str,
    with_color: bool = True,
) -> Rendering:
    """Render objects (instance i + 1 is meshes[i]) and background parts (instance 0) through the
    named depth ``sensor`` (model.data.sensors), under one to two random lights; without colour the
    image is the service's grey fill."""
    cast = cast_rays(list(meshes) + list(background), intrinsics, camera_pose)
    surface = cast.surface
    ids = np.append(np.arange(1, len(meshes) + 1), [BACKGROUND] * (len(background) + 1)).astype(np.int16)
    instance_map = ids[surface]
    index = np.where(surface >= 0, surface, 0)
    weight = _texture_weight(looks.texture[index], cast.points, looks.period[index])[..., None]
    albedo = (1 - weight) * looks.albedo[index] + weight * looks.second[index]
    specular = looks.specular[index] & cast.hit
    lights = normalize(np.column_stack([rng.uniform(-1, 1, (2, 2)), rng.uniform(0.3, 1.0, 2)]))
    strength = np.array([rng.uniform(0.5, 0.9), rng.uniform(0.0, 0.4)])
    diffuse = np.clip(np.abs(cast.normals @ lights.T), 0.0, 1.0) @ strength
    shade = rng.uniform(0.15, 0.45) + diffuse
    # Blinn-Phong highlight on shiny surfaces (the light's half vector against the normal).
    view = -normalize(cast.rays[..., 3:].astype(np.float64))
    half = normalize(view + lights[0])
    highlight = np.where(specular, np.clip(np.abs(np.sum(cast.normals * half, axis=-1)), 0, 1) ** 40, 0.0)
    color = np.where(cast.hit[..., None], albedo * shade[..., None] + highlight[..., None], 0.05) * 255.0
    color += rng.normal(0.0, 3.0, color.shape)
    if not with_color:
        color = np.full(color.shape, 128.0)
    luminance = albedo @ np.array([0.299, 0.587, 0.114])
    depth = SENSORS[sensor](cast.depth, Surface(cast.facing, luminance, specular), intrinsics, rng)
    return Rendering(depth, np.clip(color, 0, 255).astype(np.uint8), instance_map)
