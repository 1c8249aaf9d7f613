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
from model.data.labels import LabelConfig, label_points, scene_grasps_in_camera
from model.data.objects import ObjectSpec, get_object, scaled_mesh, usable_objects
from model.data.render import random_albedos, render, sample_viewpoint
from model.data.scenes import PhysicsExploded, build_scene
from model.data.views import View, load_view_geometry, save_view
from model.geometry.camera import sample_d435_intrinsics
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
    min_objects: int = 1
    max_objects: int = 10
    resolution: str = "mixed"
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
        manifest = {"scene_index": index, "scene_seed": seed, "views": [], "skipped": []}
        try:
            self._generate(index, seed, manifest)
        except PhysicsExploded as error:
            log.warning("scene %d rejected: physics %s", index, error)
            manifest["skipped"].append({"what": "scene", "reason": f"physics: {error}"})
        atomic_save_json(manifest_path(self.out, index), manifest)
        return manifest

    def label(
        self, points: np.ndarray, instance: np.ndarray, annotations: list, world_meshes: list, poses: np.ndarray, camera_pose: np.ndarray
    ):
        """Per-point labels of one view (camera-frame points, instance ids, objects in the world)."""
        camera_from_world = np.linalg.inv(camera_pose)
        collision_meshes = [
            CollisionMesh(transform_points(camera_from_world, np.asarray(mesh.vertices)), np.asarray(mesh.triangles), i)
            for i, mesh in enumerate(world_meshes, start=1)
        ]
        grasps = scene_grasps_in_camera(annotations, poses, camera_pose)
        return label_points(points, instance, grasps, self.gripper, collision_meshes, camera_pose, self.config.labels)

    def relabelled(self, path: Path) -> View:
        """An existing view file (of any format) with its labels recomputed by this configuration:
        the same result as regenerating it, without the physics and the rendering."""
        view = load_view_geometry(path)
        specs = [get_object(str(name)) for name in view.object_names]
        annotations = [self.annotations.get(spec) for spec in specs]
        world_meshes = [scaled_mesh(spec).transform(pose) for spec, pose in zip(specs, view.object_poses)]
        view.labels = self.label(view.points, view.labels.instance, annotations, world_meshes, view.object_poses, view.camera_pose)
        return view

    def relabel(self, path: Path) -> None:
        """Rewrite a view file in place with recomputed labels in this code's format."""
        save_view(path, self.relabelled(path))

    def _pick_objects(self, rng: np.random.Generator, manifest: dict) -> list[tuple[ObjectSpec, object]]:
        count = int(rng.integers(self.config.min_objects, self.config.max_objects + 1))
        chosen = []
        for object_index in rng.permutation(len(self.objects)):
            if len(chosen) == count:
                break
            spec = self.objects[object_index]
            try:
                grasps = self.annotations.get(spec)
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
        chosen = self._pick_objects(rng, manifest)
        scene = build_scene([spec for spec, _ in chosen], seed)
        if not scene.objects:
            manifest["skipped"].append({"what": "scene", "reason": "every object fell off the table"})
            return
        grasps_by_name = {spec.name: grasps for spec, grasps in chosen}
        annotations = [grasps_by_name[spec.name] for spec in scene.objects]
        world_meshes = [scaled_mesh(spec).transform(pose) for spec, pose in zip(scene.objects, scene.poses)]
        albedos = random_albedos(rng, len(scene.objects))
        centre = np.array([*scene.poses[:, :2, 3].mean(axis=0), 0.03])
        for view_index in range(self.config.views):
            resolution = RESOLUTIONS[self.config.resolution][rng.integers(len(RESOLUTIONS[self.config.resolution]))]
            intrinsics = sample_d435_intrinsics(rng, resolution)
            camera_pose = sample_viewpoint(rng, centre)
            rendering = render(world_meshes, albedos, intrinsics, camera_pose, rng)
            cloud = cloud_from_rgbd(rendering.depth, rendering.color, intrinsics)
            inside = box_mask(cloud.points, WORKSPACE_LOWER, WORKSPACE_UPPER, camera_pose)
            instance = rendering.instance.reshape(-1)[cloud.pixels]
            if not np.any(inside & (instance > 0)):
                manifest["skipped"].append({"what": f"view {view_index}", "reason": "no visible object"})
                continue
            kept = np.flatnonzero(inside)
            kept = kept[sample_indices(len(kept), self.config.num_points, rng)]
            points, instance = cloud.points[kept], instance[kept]
            labels = self.label(points, instance, annotations, world_meshes, scene.poses, camera_pose)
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
            )
            save_view(view_path(self.out, index, view_index), view)
            manifest["views"].append(view_path(self.out, index, view_index).name)
