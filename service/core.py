"""The service's logic, shared by the HTTP and gRPC front ends.

``GraspService`` owns the planner, a bounded worker pool with a bounded queue, the LRU cache of
recent scenes and the Prometheus metrics. It takes validated schema objects and returns schema
objects; the front ends only translate transports and errors.
"""

from __future__ import annotations

import asyncio
import base64
import ctypes
import hashlib
import hmac
import json
import logging
import os
import threading
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, fields, is_dataclass, replace
from pathlib import Path

import numpy as np
import torch
from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram, ProcessCollector

from clients.schemas import (
    Box2D,
    Box3D,
    GraspRequest,
    GraspResponse,
    InstanceOut,
    ModelInfo,
    TargetRequest,
    ViewerData,
)
from model.geometry.camera import Intrinsics
from model.geometry.gripper import GripperGeometry, gripper_from_metadata, gripper_names, load_gripper
from model.geometry.support import camera_up
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network, read_metadata
from model.net.network import PRECISIONS, parameter_count
from model.pipeline.observation import NO_COLOR_GREY, InvalidObservation, Observation, Workspace
from model.pipeline.planner import GraspPlanner, OperatingPoint, PlannerOptions, PlanResult
from service.decoding import DEFAULT_MAX_PIXELS, check_pixels, decode_color, decode_depth, decode_points
from service.grasp_out import plan_grasp_outs
from service.viewer import support_plane_out, viewer_data

log = logging.getLogger("service")


class ServiceBusy(RuntimeError):
    """Every worker and queue slot is taken (or the service is draining); the client should retry
    after ``retry_after`` s."""

    def __init__(self, retry_after: int, reason: str = "the grasp service is at capacity"):
        super().__init__(reason)
        self.retry_after = retry_after


class NotFound(LookupError):
    """An unknown scene or instance; ``field`` says which was not found."""

    def __init__(self, field_name: str, problem: str):
        super().__init__(problem)
        self.field = field_name
        self.problem = problem


@dataclass(frozen=True)
class Settings:
    """Configuration from environment variables (documented in README)."""

    weights: Path = BUNDLED_WEIGHTS
    device: str = "cpu"
    precision: str = "auto"  # the shared MLPs' dtype: bfloat16 where the CPU has it natively (model.net.network.resolve_precision)
    workers: int = 1
    queue_size: int = 4
    cache_size: int = 32
    cache_bytes: int = 512 * 1024 * 1024  # the scene cache's arrays, at most
    torch_threads: int = 2
    max_body_bytes: int = 32 * 1024 * 1024
    max_pixels: int = DEFAULT_MAX_PIXELS
    request_timeout_s: float = 30.0
    log_level: str = "INFO"
    host: str = "127.0.0.1"
    port: int = 8000
    grpc_port: int = 0  # 0: no gRPC server in this process
    api_token: str = ""  # when set, every route but /healthz needs "Authorization: Bearer <token>"
    gripper: str = ""  # a named gripper YAML (or a path); it must be the one the weights were trained for

    def authorized(self, authorization: str | None) -> bool:
        """Whether an Authorization header (or gRPC metadata) value passes; constant-time. The
        token goes as "Bearer <token>", or as the password of HTTP Basic credentials (any user
        name), which is what a browser can send when it opens the viewer page."""
        if not self.api_token:
            return True
        value = (authorization or "").strip()
        if value[:6].lower() == "basic ":
            try:
                value = "Bearer " + base64.b64decode(value[6:], validate=True).decode().partition(":")[2]
            except (ValueError, UnicodeDecodeError):
                return False
        return hmac.compare_digest(value.encode(), f"Bearer {self.api_token}".encode())

    @classmethod
    def from_env(cls, environ: dict | None = None) -> Settings:
        environ = os.environ if environ is None else environ
        kinds = {
            "weights": Path,
            "device": str,
            "precision": str,
            "workers": int,
            "queue_size": int,
            "cache_size": int,
            "cache_bytes": int,
            "torch_threads": int,
            "max_body_bytes": int,
            "max_pixels": int,
            "request_timeout_s": float,
            "log_level": str,
            "host": str,
            "port": int,
            "grpc_port": int,
            "api_token": str,
            "gripper": str,
        }
        values = {}
        for name, kind in kinds.items():
            key = f"SSCL_{name.upper()}"
            if key in environ:
                try:
                    values[name] = kind(environ[key])
                except ValueError:
                    raise ValueError(f"{key}={environ[key]!r} is not a valid {kind.__name__}") from None
        if values.get("precision", "auto") not in PRECISIONS:
            raise ValueError(f"SSCL_PRECISION={values['precision']!r} is not one of {', '.join(PRECISIONS)}")
        return cls(**values)


@dataclass
class CachedScene:
    result: PlanResult
    options: PlannerOptions
    color: np.ndarray | None
    intrinsics: Intrinsics | None
    camera_pose: np.ndarray | None

    @property
    def nbytes(self) -> int:
        """Bytes of every array the scene holds (cloud, network outputs, grasps, colour image)."""
        return _array_bytes(self)


def _array_bytes(value) -> int:
    if isinstance(value, np.ndarray):
        return value.nbytes
    if is_dataclass(value) and not isinstance(value, type):
        return sum(_array_bytes(getattr(value, f.name)) for f in fields(value))
    if isinstance(value, (list, tuple)):
        return sum(_array_bytes(item) for item in value)
    return 0


@dataclass
class Metrics:
    registry: CollectorRegistry = field(default_factory=CollectorRegistry)

    def __post_init__(self) -> None:
        self.requests = Counter("sscl_requests", "Requests by route and status", ["route", "status"], registry=self.registry)
        self.latency = Histogram(
            "sscl_stage_seconds",
            "Latency per pipeline stage",
            ["stage"],
            registry=self.registry,
            buckets=(0.005, 0.01, 0.025, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 5.0, 10.0),
        )
        self.queue_depth = Gauge("sscl_queue_depth", "Requests running or waiting for a worker", registry=self.registry)
        self.cache_bytes = Gauge("sscl_scene_cache_bytes", "Bytes of arrays held by the scene cache", registry=self.registry)
        ProcessCollector(registry=self.registry)  # process_resident_memory_bytes and friends


HEAP_KEPT_BYTES = 768 * 1024 * 1024  # the resident size up to which freed heap pages are kept for the next request
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # mallopt's parameter numbers (malloc.h)
_LARGEST_HEAP_ALLOCATION = 32 * 1024 * 1024  # glibc's ceiling for M_MMAP_THRESHOLD on 64-bit


class FreedMemory:
    """Keeps freed heap pages for the next request, up to ``kept_bytes`` of resident size.

    By default glibc maps every large block (a frame's arrays, each layer's activations) afresh and
    unmaps it when freed, so each request page-faults its working set in again: 10,000-17,000
    faults and 40-70 MB zeroed per 1280 x 720 plan. ``reuse`` raises the mmap threshold to its
    ceiling and stops free() from trimming, so those blocks come from the heap and are reused.
    ``release`` after a request hands the freed pages back only once the process is resident
    above ``kept_bytes``: without any trimming, requests of varying size creep the heap up over
    hours (docs/lab/2026-12-14-load-and-soak.md). A C library without mallopt (musl): no-ops."""

    def __init__(self, kept_bytes: int = HEAP_KEPT_BYTES):
        self.kept_bytes = kept_bytes
        libc = ctypes.CDLL(None)
        self._mallopt, self._trim = getattr(libc, "mallopt", None), getattr(libc, "malloc_trim", None)
        if self._trim is not None:
            self._trim.argtypes, self._trim.restype = [ctypes.c_size_t], ctypes.c_int
        self._page = os.sysconf("SC_PAGE_SIZE")

    def reuse(self) -> None:
        """Large blocks from the heap, kept when freed (process-wide: call once, at start)."""
        if self._mallopt is not None:
            self._mallopt(_M_MMAP_THRESHOLD, _LARGEST_HEAP_ALLOCATION)
            self._mallopt(_M_TRIM_THRESHOLD, self.kept_bytes)

    def resident_bytes(self) -> int:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * self._page

    def release(self) -> bool:
        """Hand the freed pages back if the process is resident above ``kept_bytes``; whether it did."""
        if self._trim is None or self.resident_bytes() <= self.kept_bytes:
            return False
        self._trim(0)
        return True


def scene_hash(request: GraspRequest) -> str:
    """The id of an observation: its decoded files and its other fields, however they were encoded."""
    digest = hashlib.sha256(request.model_dump_json(exclude={"depth", "color", "points"}).encode())
    for name in ("depth", "color", "points"):
        blob = getattr(request, name)
        digest.update(f"{name}:{'none' if blob is None else len(blob)}:".encode() + (blob or b""))
    return digest.hexdigest()[:24]


def _to_options(request: GraspRequest, grippers: dict[str, GripperGeometry]) -> PlannerOptions:
    """The planner's options of ``request``; ``grippers``: the named grippers its re-check may ask for."""
    options = request.options
    workspace = None
    if request.workspace is not None:
        frame = np.asarray(request.camera_pose) if request.workspace.frame == "base" else None
        workspace = Workspace(tuple(request.workspace.lower), tuple(request.workspace.upper), frame)
    # The request's options carry the planner's names; an option the request leaves unset keeps the planner's default.
    named = {
        name: value
        for name, value in options.model_dump(exclude={"collision_gripper"}).items()
        if not (name == "guard_min_points" and value is None)
    }
    up = None if request.camera_pose is None else tuple(camera_up(np.asarray(request.camera_pose)).tolist())
    # By name only, from those loaded at start-up: a path would let a client read the server's files.
    name = options.collision_gripper
    if name is not None and name not in grippers:
        raise InvalidObservation("options.collision_gripper", f"unknown gripper {name!r}; the named ones are {sorted(grippers)}")
    return PlannerOptions(**named, workspace=workspace, up=up, collision_gripper=None if name is None else grippers[name])


_IMAGE_DECODER = ThreadPoolExecutor(max_workers=2, thread_name_prefix="decode")


def decode_observation(request: GraspRequest, max_pixels: int = DEFAULT_MAX_PIXELS) -> tuple[Observation, np.ndarray | None]:
    """The request's observation and its colour image (None for point clouds)."""
    if request.points is not None:
        points, colors = decode_points(request.points, request.points_format or "npy")
        return Observation.from_points(points, colors), None
    k = request.intrinsics
    intrinsics = Intrinsics(**k.model_dump(exclude={"depth_scale"}))  # the wire's pinhole fields are the core's
    check_pixels("intrinsics", k.width, k.height, max_pixels)
    # The colour decodes beside the depth: zlib releases the GIL (1280 x 720: 20 ms each).
    color = None if request.color is None else _IMAGE_DECODER.submit(decode_color, request.color, max_pixels=max_pixels)
    depth = decode_depth(request.depth, k.depth_scale, request.depth_format, max_pixels=max_pixels)
    color = np.full(depth.shape + (3,), NO_COLOR_GREY, dtype=np.uint8) if color is None else color.result()
    if request.camera_pose is not None and not np.all(np.isfinite(request.camera_pose)):
        raise InvalidObservation("camera_pose", "contains NaN or inf")
    return Observation.from_rgbd(depth, color, intrinsics), color


class GraspService:
    def __init__(self, settings: Settings):
        self.settings = settings
        self.freed_memory = FreedMemory()
        self.freed_memory.reuse()
        torch.set_num_threads(settings.torch_threads)
        network = load_network(settings.weights, settings.device)
        self.metadata = read_metadata(settings.weights)
        self.gripper = gripper_from_metadata(self.metadata)
        self.collision_grippers = {name: load_gripper(name) for name in gripper_names()}  # options.collision_gripper
        if settings.gripper and load_gripper(settings.gripper) != self.gripper:
            raise ValueError(
                f"SSCL_GRIPPER={settings.gripper} is not the gripper {settings.weights} was trained for "
                f"({self.gripper.name}: {self.gripper.as_dict()}); unset it or use weights trained for it"
            )
        self.planner = GraspPlanner(
            network,
            self.gripper,
            settings.device,
            operating_point=OperatingPoint.from_metadata(self.metadata),
            precision=settings.precision,
        )
        self.model_info = ModelInfo(
            name="sscl",
            version=str(self.metadata.get("version", "0.1.0")),
            architecture="SSCL: PointNet++ encoder + segmentation/grasp/collision decoders (Li et al. 2021, Table I)",
            parameters=parameter_count(network),
            gripper=self.gripper.as_dict(),
            collision_grippers=sorted(self.collision_grippers),
            precision=self.planner.precision_name,
            data_card={
                k: v
                for k, v in self.metadata.items()
                if k in ("steps", "epochs_completed", "wall_seconds", "train_config", "operating_point")
            },
        )
        self.executor = ThreadPoolExecutor(max_workers=settings.workers, thread_name_prefix="planner")
        self._slots = threading.BoundedSemaphore(settings.workers + settings.queue_size)
        self._in_flight = 0
        self._lock = threading.Lock()
        self._cache: OrderedDict[str, CachedScene] = OrderedDict()
        self._cache_bytes = 0
        self.metrics = Metrics()
        self.ready = False
        self.draining = False  # set on SIGTERM: new work gets 503, /readyz says not ready

    def warm_up(self) -> None:
        """One small plan, so the first real request does not pay for lazy initialization."""
        rng = np.random.default_rng(0)
        points = rng.uniform([-0.2, -0.2, 0.5], [0.2, 0.2, 0.8], (2048, 3))
        self.planner.plan(Observation.from_points(points), PlannerOptions(num_points=2048))
        self.ready = True

    def close(self) -> None:
        self.executor.shutdown(wait=False, cancel_futures=True)

    @property
    def in_flight(self) -> int:
        with self._lock:
            return self._in_flight

    async def _run(self, function, *args):
        """Run blocking work on the bounded pool; ServiceBusy at once when the queue is full or
        the service is shutting down."""
        if self.draining:
            raise ServiceBusy(retry_after=5, reason="shutting down; send it to another replica or retry")
        if not self._slots.acquire(blocking=False):
            raise ServiceBusy(retry_after=max(1, int(np.ceil(self.settings.queue_size * 0.5))))
        with self._lock:
            self._in_flight += 1
            self.metrics.queue_depth.set(self._in_flight)

        def release(_future) -> None:
            with self._lock:
                self._in_flight -= 1
                self.metrics.queue_depth.set(self._in_flight)
            self._slots.release()
            self.freed_memory.release()

        future = self.executor.submit(function, *args)
        answer = asyncio.wrap_future(future)  # first, so that the answer does not wait for the heap trim
        future.add_done_callback(release)  # the slot frees when the work ends, even after a timeout
        return await asyncio.wait_for(answer, timeout=self.settings.request_timeout_s)

    # -- scenes -------------------------------------------------------------------------------
    def _remember(self, scene_id: str, scene: CachedScene) -> None:
        """Cache a scene; the least recently used ones go when there are more than cache_size
        entries or their arrays hold more than cache_bytes (a scene over that is not kept)."""
        with self._lock:
            if scene_id in self._cache:
                self._cache_bytes -= self._cache.pop(scene_id).nbytes
            self._cache[scene_id] = scene
            self._cache_bytes += scene.nbytes
            while self._cache and (len(self._cache) > self.settings.cache_size or self._cache_bytes > self.settings.cache_bytes):
                self._cache_bytes -= self._cache.popitem(last=False)[1].nbytes
            self.metrics.cache_bytes.set(self._cache_bytes)

    def cached(self, scene_id: str) -> CachedScene:
        with self._lock:
            scene = self._cache.get(scene_id)
            if scene is not None:
                self._cache.move_to_end(scene_id)
        if scene is None:
            raise NotFound("scene_id", f"scene {scene_id} is not in the cache (it may have been evicted); send the observation again")
        return scene

    def _plan(self, request: GraspRequest, scene_id: str) -> CachedScene:
        observation, color = decode_observation(request, self.settings.max_pixels)
        options = _to_options(request, self.collision_grippers)
        result = self.planner.plan(observation, options)
        for stage, value in result.timings.items():
            self.metrics.latency.labels(stage).observe(value / 1000)
        pose = np.asarray(request.camera_pose) if request.camera_pose is not None else None
        scene = CachedScene(result, options, color, observation.intrinsics, pose)
        self._remember(scene_id, scene)
        return scene

    async def scene(self, request: GraspRequest, scene_id: str | None = None) -> tuple[str, CachedScene]:
        """The planned scene of a request (from the cache when the same observation came before)."""
        scene_id = scene_id or scene_hash(request)
        try:
            return scene_id, self.cached(scene_id)
        except NotFound:
            return scene_id, await self._run(self._plan, request, scene_id)

    async def detect(self, request: GraspRequest) -> GraspResponse:
        scene_id, scene = await self.scene(request)
        return self.response(scene_id, scene, scene.result)

    async def target(self, instance: int | None, target: TargetRequest) -> GraspResponse:
        """Grasps for one instance, named by id, pixel or point, on a cached or resent scene."""
        if target.scene is not None:
            scene_id, scene = await self.scene(target.scene, target.scene_id)
        elif target.scene_id is None:
            raise InvalidObservation("scene_id", "give scene_id of an earlier /grasps response, or the scene itself")
        else:
            scene_id, scene = target.scene_id, self.cached(target.scene_id)
        instance = self._resolve_instance(scene, instance, target)
        options = replace(scene.options, target_instance=instance)
        cached = scene.result
        result = await self._run(self.planner.finish, cached.cloud, cached.network_output, options, None, None, cached.support)
        return self.response(scene_id, scene, result)

    def _resolve_instance(self, scene: CachedScene, instance: int | None, target: TargetRequest) -> int:
        result = scene.result
        known = {i.id for i in result.instances}
        if target.pixel is not None:
            if scene.intrinsics is None:
                raise InvalidObservation("pixel", "the scene was sent as a point cloud; name the instance by id or point")
            u, v = target.pixel
            if u >= scene.intrinsics.width or v >= scene.intrinsics.height:
                raise InvalidObservation("pixel", f"({u}, {v}) lies outside the {scene.intrinsics.width}x{scene.intrinsics.height} image")
            rows, cols = np.divmod(result.cloud.pixels, scene.intrinsics.width)
            distance = np.hypot(cols - u, rows - v)
            nearest = int(np.argmin(distance))
            instance = int(result.point_instances[nearest]) if distance[nearest] <= 10 else 0
            if instance == 0:
                raise NotFound("pixel", f"no object instance at pixel ({u}, {v})")
        elif target.point is not None:
            distance = np.linalg.norm(result.cloud.points - np.asarray(target.point), axis=1)
            nearest = int(np.argmin(distance))
            instance = int(result.point_instances[nearest]) if distance[nearest] <= 0.02 else 0
            if instance == 0:
                raise NotFound("point", f"no object instance within 2 cm of point {tuple(target.point)}")
        if instance is None:
            raise InvalidObservation("instance", "name the instance by id (path), pixel or point")
        if instance not in known:
            raise NotFound("instance", f"instance {instance} is not in scene (known: {sorted(known)})")
        return instance

    # -- responses ----------------------------------------------------------------------------
    def response(self, scene_id: str, scene: CachedScene, result: PlanResult) -> GraspResponse:
        out = plan_grasp_outs(result, scene.camera_pose)
        instances = []
        for instance in result.instances:
            box = None
            pixels = instance.pixels[instance.pixels >= 0]
            if scene.intrinsics is not None and len(pixels):
                rows, cols = np.divmod(pixels, scene.intrinsics.width)
                box = Box2D(u_min=int(cols.min()), v_min=int(rows.min()), u_max=int(cols.max()), v_max=int(rows.max()))
            instances.append(
                InstanceOut(
                    id=instance.id,
                    point_count=instance.point_count,
                    centroid=tuple(instance.centroid.tolist()),
                    bbox=Box3D(lower=tuple(instance.lower.tolist()), upper=tuple(instance.upper.tolist())),
                    box_2d=box,
                    confidence=instance.confidence,
                )
            )
        return GraspResponse(
            scene_id=scene_id,
            model=self.model_info,
            base_frame_included=scene.camera_pose is not None,
            instances=instances,
            grasps=out,
            reason=result.reason,
            below_operating_point=result.below_operating_point,
            timings_ms={k: round(v, 2) for k, v in result.timings.items()},
            support_plane=support_plane_out(result.support),
            guard_dropped=result.guard_dropped,
            viewer=f"/scenes/{scene_id}/viewer",
        )

    async def viewer(self, scene_id: str) -> ViewerData:
        """The viewer's data of a cached scene (404 naming scene_id when it is not cached)."""
        return await self._run(viewer_data, scene_id, self.cached(scene_id), self.gripper)

    def overlay_png(self, scene_id: str) -> bytes:
        from service.overlay import draw_grasps

        scene = self.cached(scene_id)
        if scene.color is None or scene.intrinsics is None:
            raise NotFound("scene_id", f"scene {scene_id} was sent as a point cloud: there is no image to draw on")
        return draw_grasps(scene.color, scene.intrinsics, scene.result.grasps, self.gripper)

    def model_card(self) -> dict:
        return json.loads(self.model_info.model_dump_json())
