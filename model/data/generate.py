"""The data engine end to end: seed -> objects -> settled scene -> rendered views -> labelled files.

Every scene depends only on (split, seed, scene index), so scenes can be generated in any order,
by any number of workers or machines (``shard``), and a rerun skips what is already on disk. Each
finished scene leaves a small JSON manifest listing its views and anything skipped, with reasons.
"""

from __future__ import annotations

import hashlib
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from model.data.annotate import AnnotationCache, AnnotationConfig
from model.data.collision import CollisionMesh
from model.data.families import RejectedObject
from model.data.labels import LabelConfig, label_points, scene_grasps_in_camera
from model.data.objects import SPLIT_WORLDS, ObjectSpec, get_object, o3d_mesh, scaled_mesh, usable_objects
from model.data.render import random_albedos, random_looks, render, render_world, sample_viewpoint
from model.data.scenes import PhysicsExploded, build_scene
from model.data.views import View, load_view_geometry, save_view
from model.data.world import BELOW_SUPPORT, Part, World, WorldConfig, parts_as_arrays, parts_from_arrays, sample_camera_pose, sample_world
from model.geometry.camera import sample_camera_intrinsics, sample_d435_intrinsics
from model.geometry.frames import transform_points
from model.geometry.gripper import GripperGeometry, load_gripper
from model.geometry.pointcloud import DEFAULT_NUM_POINTS, box_mask, cloud_from_rgbd, sample_indices
from model.storage import atomic_save_json

log = logging.getLogger(__name__)

# Workspace in the world frame (table top at z = 0): points outside are dropped from the cloud.
WORKSPACE_LOWER = np.array([-0.4, -0.4, -0.02])
WORKSPACE_UPPER = np.array([0.4, 0.4, 0.4])
RESOLUTIONS = {"640x480": [(640, 480)], "1280x720": [(1280, 720)], "mixed": [(640, 480)] * 3 + [(1280, 720)]}


@dataclass(frozen=True)
class GenerationConfig:
    split: str
    scenes: int
    views: int = 4
    seed: int = 0
    num_points: int = DEFAULT_NUM_POINTS
    min_objects: int | None = None  # None: the world's ``objects`` range
    max_objects: int | None = None
    resolution: str = "mixed"  # the classic world's image sizes; other worlds draw camera models
    world: str | WorldConfig | None = None  # a world's name or itself; None: the split's (objects.SPLIT_WORLDS)
    annotation: AnnotationConfig = field(default_factory=AnnotationConfig)
    labels: LabelConfig = field(default_factory=LabelConfig)


def scene_seed(split: str, seed: int, index: int) -> int:
    """Seed of one scene; distinct splits and seeds give disjoint streams of scenes."""
    digest = hashlib.sha256(f"sscl-scene:{split}:{seed}:{index}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


def shard_indices(scenes: int, shard: tuple[int, int] = (0, 1)) -> list[int]:
    """Scene indices of shard I of N: every N-th scene, so the shards' union is the whole range."""
    part, parts = shard
    if not 0 <= part < parts:
        raise ValueError(f"shard {part}/{parts}: need 0 <= I < N")
    return list(range(part, scenes, parts))


def manifest_path(out: Path, index: int) -> Path:
    return out / f"scene_{index:06d}.json"


def view_path(out: Path, index: int, view: int) -> Path:
    return out / f"scene_{index:06d}_view_{view:02d}.npz"


class SceneGenerator:
    """Generates the scenes of one configuration into ``out``; picklable, for worker processes."""

    def __init__(self, config: GenerationConfig, out: str | Path, cache: str | Path, gripper: GripperGeometry | None = None):
        self.config = config
        self.out = Path(out)
        self.gripper = gripper or load_gripper()
        self.annotations = AnnotationCache(cache, self.gripper, config.annotation)
        world = config.world or SPLIT_WORLDS[config.split]
        self.world = world if isinstance(world, WorldConfig) else WorldConfig.named(world)

    @property
    def objects(self) -> tuple[ObjectSpec, ...]:
        return usable_objects(self.config.split)

    def is_done(self, index: int) -> bool:
        return manifest_path(self.out, index).exists()

    def generate(self, index: int) -> dict:
        """Generate scene ``index`` (all its views) unless its manifest exists; returns the manifest."""
        if self.is_done(index):
            return json.loads(manifest_path(self.out, index).read_text())
        self.out.mkdir(parents=True, exist_ok=True)
        seed = scene_seed(self.config.split, self.config.seed, index)
        manifest = {"scene_index": index, "scene_seed": seed, "gripper": self.gripper.name, "views": [], "skipped": []}
        try:
            self._generate(index, seed, manifest)
        except PhysicsExploded as error:
            log.warning("scene %d rejected: physics %s", index, error)
            manifest["skipped"].append({"what": "scene", "reason": f"physics: {error}"})
        atomic_save_json(manifest_path(self.out, index), manifest)
        return manifest

    def label(
        self,
        points: np.ndarray,
        instance: np.ndarray,
        annotations: list,
        world_meshes: list,
        poses: np.ndarray,
        camera_pose: np.ndarray,
        parts: list[Part] = (),
    ):
        """Per-point labels of one view (camera-frame points, instance ids, objects in the world);
        background ``parts`` that rise above the support are obstacles for every grasp."""
        camera_from_world = np.linalg.inv(camera_pose)
        obstacles = [(np.asarray(m.vertices), np.asarray(m.triangles), i) for i, m in enumerate(world_meshes, start=1)]
        obstacles += [(m.vertices, m.faces, 0) for m in (part.mesh() for part in parts if part.name not in BELOW_SUPPORT)]
        collision_meshes = [CollisionMesh(transform_points(camera_from_world, vertices), faces, i) for vertices, faces, i in obstacles]
        grasps = scene_grasps_in_camera(annotations, poses, camera_pose)
        return label_points(points, instance, grasps, self.gripper, collision_meshes, camera_pose, self.config.labels)

    def relabelled(self, path: Path) -> View:
        """An existing view file (of any format) with its labels recomputed by this configuration:
        the same result as regenerating it, without the physics and the rendering."""
        view = load_view_geometry(path)
        specs = [get_object(str(name)) for name in view.object_names]
        annotations = [self.annotations.get(spec) for spec in specs]
        world_meshes = [scaled_mesh(spec).transform(pose) for spec, pose in zip(specs, view.object_poses)]
        parts = parts_from_arrays(view.part_names, view.part_shapes, view.part_sizes, view.part_poses)
        view.labels = self.label(view.points, view.labels.instance, annotations, world_meshes, view.object_poses, view.camera_pose, parts)
        return view

    def relabel(self, path: Path) -> None:
        """Rewrite a view file in place with recomputed labels in this code's format."""
        save_view(path, self.relabelled(path))

    def _pick_objects(self, rng: np.random.Generator, manifest: dict) -> list[tuple[ObjectSpec, object]]:
        low = self.world.objects[0] if self.config.min_objects is None else self.config.min_objects
        high = self.world.objects[1] if self.config.max_objects is None else self.config.max_objects
        count = int(rng.integers(low, high + 1))
        chosen = []
        for object_index in rng.permutation(len(self.objects)):
            if len(chosen) == count:
                break
            spec = self.objects[object_index]
            try:
                grasps = self.annotations.get(spec)
            except RejectedObject as error:
                manifest["skipped"].append({"what": spec.name, "reason": f"rejected: {error}"})
                continue
            except ValueError as error:
                manifest["skipped"].append({"what": spec.name, "reason": f"unreadable mesh: {error}"})
                continue
            if len(grasps) == 0:
                manifest["skipped"].append({"what": spec.name, "reason": "no valid grasp"})
                continue
            chosen.append((spec, grasps))
        return chosen

    def _generate(self, index: int, seed: int, manifest: dict) -> None:
        rng = np.random.default_rng(seed)
        world = sample_world(self.world, rng)  # the classic world draws nothing: its scenes stay as they were
        chosen = self._pick_objects(rng, manifest)
        scene = build_scene([spec for spec, _ in chosen], seed, world)
        if not scene.objects:
            manifest["skipped"].append({"what": "scene", "reason": "every object fell off the support"})
            return
        grasps_by_name = {spec.name: grasps for spec, grasps in chosen}
        annotations = [grasps_by_name[spec.name] for spec in scene.objects]
        world_meshes = [scaled_mesh(spec).transform(pose) for spec, pose in zip(scene.objects, scene.poses)]
        if self.world.classic:
            shots = self._classic_shots(rng, scene, world_meshes)
            parts = []
        else:
            shots = self._world_shots(rng, scene, world, world_meshes)
            parts = world.parts
        manifest["world"] = {"name": self.world.name, "kind": world.kind, "parts": [part.name for part in parts]}
        for view_index, (intrinsics, camera_pose, rendering, provenance) in enumerate(shots):
            cloud = cloud_from_rgbd(rendering.depth, rendering.color, intrinsics)
            # The classic views keep their table box; elsewhere the cloud is what the service sees (0.1-2 m).
            inside = (
                box_mask(cloud.points, WORKSPACE_LOWER, WORKSPACE_UPPER, camera_pose)
                if self.world.classic
                else np.ones(len(cloud.points), bool)
            )
            instance = rendering.instance.reshape(-1)[cloud.pixels]
            if not np.any(inside & (instance > 0)):
                manifest["skipped"].append({"what": f"view {view_index}", "reason": "no visible object"})
                continue
            kept = np.flatnonzero(inside)
            kept = kept[sample_indices(len(kept), self.config.num_points, rng)]
            points, instance = cloud.points[kept], instance[kept]
            labels = self.label(points, instance, annotations, world_meshes, scene.poses, camera_pose, parts)
            view = View(
                points=points,
                colors=cloud.colors[kept],
                pixels=cloud.pixels[kept].astype(np.int32),
                labels=labels,
                depth_image=np.round(rendering.depth * 1000.0).astype(np.uint16),
                color_image=rendering.color,
                instance_image=rendering.instance,
                intrinsics=intrinsics,
                camera_pose=camera_pose,
                object_names=np.array([spec.name for spec in scene.objects]),
                object_scales=np.array([spec.scale for spec in scene.objects]),
                object_poses=scene.poses,
                split=self.config.split,
                scene_index=index,
                scene_seed=seed,
                view_index=view_index,
                world=self.world.name,
                **provenance,
                **parts_as_arrays(parts),
            )
            save_view(view_path(self.out, index, view_index), view)
            manifest["views"].append(view_path(self.out, index, view_index).name)

    def _classic_shots(self, rng: np.random.Generator, scene, world_meshes: list):
        """The classic world's views, drawn in the first engine's order (so its seeds give its views)."""
        albedos = random_albedos(rng, len(scene.objects))
        centre = np.array([*scene.poses[:, :2, 3].mean(axis=0), 0.03])
        sizes = RESOLUTIONS[self.config.resolution]
        for _ in range(self.config.views):
            intrinsics = sample_d435_intrinsics(rng, sizes[rng.integers(len(sizes))])
            camera_pose = sample_viewpoint(rng, centre)
            yield intrinsics, camera_pose, render(world_meshes, albedos, intrinsics, camera_pose, rng), {}

    def _world_shots(self, rng: np.random.Generator, scene, world: World, world_meshes: list):
        """Views of a drawn world: a camera model, pose, sensor and colour choice per view."""
        config = self.world
        looks = random_looks(rng, len(scene.objects), len(world.parts), config.textured_object_share)
        background = [o3d_mesh(part.mesh()) for part in world.parts]
        for _ in range(self.config.views):
            camera_model = config.cameras[rng.integers(len(config.cameras))]
            intrinsics = sample_camera_intrinsics(rng, camera_model)
            camera_pose = sample_camera_pose(config, rng, scene.poses[:, :3, 3], world.camera_side)
            sensor = config.sensors[rng.integers(len(config.sensors))]
            has_color = bool(rng.random() >= config.no_color_share)
            rendering = render_world(world_meshes, background, looks, intrinsics, camera_pose, rng, sensor, has_color)
            yield intrinsics, camera_pose, rendering, {"sensor": sensor, "camera_model": camera_model, "has_color": has_color}
