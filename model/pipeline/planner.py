"""Observation -> instance-level, collision-free grasps: the one function everything calls.

    planner = GraspPlanner(load_network(), load_gripper())
    result = planner.plan(Observation.from_rgbd(depth_m, color, intrinsics), PlannerOptions())
    result.grasps, result.collision_free, result.instances, result.timings

Stages (each a small function with arrays in and out, timed in ``result.timings``, ms):

1. ``prepare_cloud``: back-projection, depth range, optional workspace box, sampling to N_p,
   features exactly as in training (``model.geometry.pointcloud``);
2. the network forward, for one observation or a batch;
3. ``group_instances``: mean shift on the embeddings of predicted foreground points;
4. ``select_grasps``: points whose graspable and collision-free probabilities pass the operating
   point (calibrated on validation views and stored with the weights, or the request's own);
   each grasp's ``score`` is graspable x collision-free probability, the rank of everything below;
5. ``pose_nms`` per instance (Algorithm 1), then the best ``max_grasps`` overall (optionally capped
   per instance);
6. ``refine_grasps`` (on by default, ``PlannerOptions.refine``): each candidate fitted to the
   observed surface, its score multiplied by the fit's antipodal quality squared
   (``model.pipeline.refine``); then ``points_in_gripper_local``: an exact re-check of the final
   grasps against the observed cloud with the gripper's geometry;
7. the support guard: a grasp is kept only when at least ``guard_min_points`` observed points off
   the support plane (``model.geometry.support``, estimated once per observation before stage 1)
   lie between its jaws, so that no grasp closes on a bare table, wall or bin floor. It backs the
   network's segmentation; it does not replace it. With ``crosswise_fill`` (on by default), a view
   whose candidates give fewer than ``max_grasps`` grasps is filled by the same candidates turned
   90 degrees about the approach, through stages 6-7 again, flagged ``crosswise`` and ranked below
   the rest; with ``geometric_fill`` (on by default), one still short gets antipodal grasps that
   hold likely object points (``geometric_candidates``), through stage 7, flagged ``geometric``
   and ranked below those.

Objects are visible but no grasp passes the thresholds and the re-check: the planner then ranks
every point of a found instance the same way, so a client gets the best the network has (flagged
``below_operating_point``) rather than nothing, filled like any other answer when short; it
returns nothing only when neither those candidates nor the fills pass the exact re-check.

Bad input raises ``InvalidObservation`` naming the field; an observation that is valid but yields
no grasp gives an empty result whose ``reason`` says why.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, replace

import numpy as np
import torch
from scipy import ndimage

from model.geometry.antipodal import AntipodalConfig, antipodal_grasps_near
from model.geometry.boxes import points_in_gripper_local
from model.geometry.frames import canonicalize_closing, grasp_rotation
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry
from model.geometry.pointcloud import (
    DEFAULT_NUM_POINTS,
    NORMAL_FEATURES,
    Cloud,
    box_mask,
    estimate_normals,
    grid_normals,
    point_features,
    sample_indices,
    voxel_average,
)
from model.geometry.support import NO_SUPPORT, SupportPlane, estimate_support_plane, height_feature, support_beneath
from model.net.network import SSCLNet, fuse_for_inference, resolve_precision, set_precision
from model.pipeline.clustering import BANDWIDTH, SPATIAL_WEIGHT, instance_space, mean_shift
from model.pipeline.nms import pose_nms
from model.pipeline.observation import InvalidObservation, Observation, Workspace
from model.pipeline.refine import RefineConfig, refine_grasps

MAX_RECHECKED = 1000  # candidates the exact gripper re-check tries at most, best first
# Observed off-support points a grasp must hold between its jaws (the guard); chosen on wild views:
# docs/EVALUATION.md, "The support guard".
GUARD_MIN_POINTS = 5


@dataclass(frozen=True)
class OperatingPoint:
    """Probability thresholds of grasp selection; the card calibrates them on validation views."""

    graspable_threshold: float = 0.5
    collision_threshold: float = 0.5  # minimum collision-free probability
    # Minimum object probability of a foreground point. Training decodes half of its points on
    # objects, so the semantic head learnt a prior of about one object point in two where a view
    # has one in ten or fewer; above 0.5 this threshold corrects for that (docs/TRAINING.md).
    foreground_threshold: float = 0.5

    @classmethod
    def from_metadata(cls, metadata: dict) -> OperatingPoint:
        """The operating point stored with a weights file (``model.training.card``), else the defaults."""
        return cls(**metadata.get("operating_point", {}))


@dataclass(frozen=True)
class PlannerOptions:
    num_points: int = DEFAULT_NUM_POINTS
    min_depth: float = 0.1
    max_depth: float = 2.0
    workspace: Workspace | None = None
    graspable_threshold: float | None = None  # None: the planner's calibrated operating point
    collision_threshold: float | None = None
    foreground_threshold: float | None = None
    # A view whose foreground is smaller than this many points takes its most probable points up to
    # this count as foreground too, those above ``foreground_floor``: unfamiliar objects often sit
    # below the threshold, and a view with no foreground answers no grasp (0: off).
    min_foreground_points: int = 0
    foreground_floor: float = 0.5
    min_score: float = 0.0  # minimum predicted force-closure score
    max_grasps_per_instance: int | None = None
    max_grasps: int = 50
    target_instance: int | None = None
    recheck: bool = True
    # The gripper of the exact re-check and the guard; None: the planner's own, the one the weights
    # were trained for. A robot's hand that sweeps more than that one (the KG-3's two opposed
    # fingers stand 4 cm apart) asks for its own, so that its grasps are clear of the pile for it.
    collision_gripper: GripperGeometry | None = None
    min_inner_points: int = 5  # a re-checked grasp must hold at least this many observed points
    guard_min_points: int = GUARD_MIN_POINTS  # ... this many of them off the support plane (0: no guard)
    refine: bool = True  # fit each candidate to the observed surface before the re-check, and rank by the fit (model.pipeline.refine)
    # When the network's candidates give fewer than ``max_grasps`` grasps, offer each again with its
    # jaws turned 90 degrees about the approach (across the object the other way), fitted and
    # re-checked like the rest and ranked below every one of them (``crosswise``): the benchmark
    # counts a grasp not proposed as a failure, and these won on every held-out split (session 26).
    crosswise_fill: bool = True
    # When a view is still short of ``max_grasps`` after that, antipodal grasps (model.geometry.antipodal,
    # the baseline's sampler) that hold a point the semantic head calls more likely object than
    # ``fill_probability``, re-checked like the rest, flagged ``geometric`` and ranked below every
    # grasp of the network's (``geometric_candidates``): the network finds novel objects only in
    # part. Validation AP +0.17 +- 0.10 (classic) and +0.23 +- 0.11 (varied); held out +0.51 (seen),
    # +0.54 (similar), +0.74 +- 0.25 (novel), +0.04 (wild); 0.15-0.5 s more on a short view on 2
    # cores, nothing on the others (session 29; docs/lab/2026-12-22-the-geometric-fill.md).
    geometric_fill: bool = True
    fill_probability: float = 0.3
    # normals of RGB-D input from the image grid (pointcloud.grid_normals), not a k-d tree; None:
    # as the network was trained (NetworkConfig.grid_normals)
    grid_normals: bool | None = None
    up: tuple[float, float, float] | None = None  # camera-frame "up" (from T_base_cam): the support plane along it
    # Scores are raised by each instance's confidence: its points' mean object probability to this
    # power. A cluster on a bin wall or a pedestal edge passes the foreground threshold at a lower
    # probability than an object (wild views: median 0.945 against 0.983), and the refinement's fit
    # ranks such edges well. 10: the best mean AP over both worlds' validation views (30 won on the
    # varied world's alone and cost 1.8 AP on the classic's; docs/lab/2026-12-16-instance-confidence.md).
    instance_confidence_power: float = 10.0
    nms_distance: float = 0.01
    nms_angle: float = float(np.radians(30.0))
    # A second pose-NMS over the fitted and re-checked grasps at this distance (metres; 0: none), so
    # that the list holds distinct grasps: the first, at ``nms_distance``, must stay fine, because
    # the fit moves the grasps and the re-check drops many of them. 3 cm: the best of 2-5 on both
    # validation worlds, and +0.52 +- 0.19 AP held out (session 27).
    distinct_distance: float = 0.03
    # Instances whose points' median height above the support exceeds this (metres; 0: off) rank
    # lower, their scores times exp(-excess / HEIGHT_DECAY): objects stand on the support, and what
    # the network calls object high above it is mostly a shelf board, a bin wall or a pedestal
    # (``instance_height_factor``). 15 cm: the best of 8-20 on both validation worlds (8 and 10 cost
    # the classic world 0.7 AP); held out, wild +0.30 +- 0.11 AP, classic -0.04 +- 0.03 (session 27).
    instance_height_limit: float = 0.15
    # Instances whose points form a thin upright sheet (``upright_sheets``) rank lower: their scores
    # times this factor (1: off). Bin sides, walls and board edges that the network calls object
    # are such sheets; an object seen from above is not, and a tall one shows a body, not a sheet.
    # 0.1: 0.3, 0.1 and 0.01 read the same on both validation worlds (the best 50 on an object
    # 83.6 -> 84.6 % on val_varied, AP within one view's noise on each); held out, wild +0.29 +-
    # 0.13 AP, classic unchanged (session 28).
    instance_sheet_factor: float = 0.1
    bandwidth: float = BANDWIDTH
    spatial_weight: float = SPATIAL_WEIGHT  # the points' coordinates beside the embeddings in mean shift (clustering.instance_space)
    seed: int = 0


@dataclass
class Instance:
    id: int
    point_count: int
    centroid: np.ndarray
    lower: np.ndarray  # axis-aligned bounding box, camera frame
    upper: np.ndarray
    pixels: np.ndarray  # flat pixel indices of its points (-1 without an image)
    confidence: float = 1.0  # its points' mean object probability (instance_confidence)


@dataclass
class PlanResult:
    grasps: GraspSet  # object_ids = instance ids; scores = graspable x collision-free probability x instance confidence^power (x quality^2 when refined)
    collision_free: np.ndarray  # (K,) predicted collision-free probability
    graspable: np.ndarray  # (K,) predicted graspable probability
    instances: list[Instance]
    timings: dict[str, float]  # milliseconds per stage and in total
    cloud: Cloud  # the sampled network input
    point_instances: np.ndarray  # (N_p,) instance id per sampled point, 0 = background
    network_output: NetworkOutput  # kept so that target queries can re-select without a forward
    reason: str | None = None  # why there is no grasp, when there is none
    below_operating_point: bool = False  # nothing passed the thresholds: these are the best below them
    support: SupportPlane = NO_SUPPORT  # the observation's dominant support plane, camera frame
    guard_dropped: int = 0  # re-checked candidates the support guard removed
    refined: np.ndarray | None = None  # (K,) bool: fitted to the observed surface (None: refinement off)
    contacts: np.ndarray | None = None  # (K, 2, 3) the fitted contact patches' centres, NaN where not fitted
    quality: np.ndarray | None = None  # (K,) the fit's antipodal figure in [0, 1], NaN where not fitted
    crosswise: np.ndarray | None = None  # (K,) bool: filled by a candidate turned crosswise (PlannerOptions.crosswise_fill)
    geometric: np.ndarray | None = None  # (K,) bool: filled by an antipodal grasp (PlannerOptions.geometric_fill)


@dataclass
class Selection:
    """Grasps with their per-grasp figures, indexed together."""

    grasps: GraspSet
    collision_free: np.ndarray
    graspable: np.ndarray
    refined: np.ndarray | None = None
    contacts: np.ndarray | None = None
    quality: np.ndarray | None = None
    crosswise: np.ndarray | None = None  # (K,) bool: a candidate turned 90 degrees about its approach (None: none is)
    geometric: np.ndarray | None = None  # (K,) bool: an antipodal grasp of the geometric fill (None: none is)

    def __len__(self) -> int:
        return len(self.grasps)

    def __getitem__(self, index) -> Selection:
        fields = (self.refined, self.contacts, self.quality, self.crosswise, self.geometric)
        return Selection(
            self.grasps[index], self.collision_free[index], self.graspable[index], *(None if v is None else v[index] for v in fields)
        )

    def turned_flags(self) -> np.ndarray:
        """(K,) bool: which grasps are candidates turned crosswise."""
        return np.zeros(len(self), bool) if self.crosswise is None else self.crosswise

    def geometric_flags(self) -> np.ndarray:
        """(K,) bool: which grasps the geometric fill gave."""
        return np.zeros(len(self), bool) if self.geometric is None else self.geometric

    @classmethod
    def concatenate(cls, parts: list[Selection]) -> Selection:
        def joined(name: str):
            values = [getattr(part, name) for part in parts]
            return None if any(v is None for v in values) else np.concatenate(values)

        return cls(
            GraspSet.concatenate([p.grasps for p in parts]),
            joined("collision_free"),
            joined("graspable"),
            joined("refined"),
            joined("contacts"),
            joined("quality"),
            np.concatenate([part.turned_flags() for part in parts]),
            np.concatenate([part.geometric_flags() for part in parts]),
        )


@dataclass
class NetworkOutput:
    """One observation's per-point predictions, channels last, as numpy arrays."""

    foreground: np.ndarray  # (N,) bool
    embedding: np.ndarray | None  # (N, 16)
    graspable: np.ndarray  # (N,) probability
    approach: np.ndarray  # (N, 3)
    closing: np.ndarray  # (N, 3)
    width: np.ndarray
    depth: np.ndarray
    score: np.ndarray
    collision_free: np.ndarray  # (N,) probability (1 without a collision head)
    object_probability: np.ndarray  # (N,) the semantic head's (1 without a segmentation head)
    # Grasp fields are computed at foreground points only; elsewhere they are 0.


def prepare_cloud(
    observation: Observation, options: PlannerOptions, rng: np.random.Generator, normals: bool = False, support: SupportPlane | None = None
) -> tuple[Cloud, np.ndarray]:
    """Workspace crop and sampling to N_p; returns the sampled cloud and its network features
    (with normal features when the network takes them, and the height above ``support`` if given)."""
    keep = np.ones(len(observation.points), dtype=bool)
    if options.workspace is not None:
        keep = box_mask(observation.points, options.workspace.lower, options.workspace.upper, options.workspace.frame_from_camera)
    if not keep.any():
        raise InvalidObservation("workspace", "no point of the observation lies inside the workspace box")
    kept = np.flatnonzero(keep)
    chosen = kept[sample_indices(len(kept), options.num_points, rng)]
    cloud = Cloud(observation.points[chosen].astype(np.float32), observation.colors[chosen], observation.pixels[chosen])
    if normals and options.grid_normals and observation.intrinsics is not None:
        # An organized cloud: each normal from its pixel's neighbours in the depth image, not a k-d tree query.
        normals = grid_normals(observation.points, observation.pixels, observation.intrinsics, chosen)
    features = point_features(cloud.points, cloud.colors, normals)
    if support is not None:
        features = np.concatenate([features, height_feature(support.heights(cloud.points))], axis=1)
    return cloud, features


def _positive_probability(logits: torch.Tensor) -> np.ndarray:
    return torch.softmax(logits.float(), dim=-1)[..., 1].cpu().numpy()


def foreground_mask(object_probability: np.ndarray, threshold: float, min_points: int = 0, floor: float = 0.5) -> np.ndarray:
    """(B, N) object probabilities -> the flat (B * N,) foreground: above ``threshold``, and in each
    view with fewer than ``min_points`` such points, its ``min_points`` most probable above ``floor``."""
    foreground = object_probability > threshold
    count = object_probability.shape[1]
    if 0 < min_points:
        k = min(min_points, count)
        kth = np.partition(object_probability, count - k, axis=1)[:, count - k]  # each view's k-th highest
        short = foreground.sum(axis=1) < min_points
        foreground |= short[:, None] & (object_probability >= kth[:, None]) & (object_probability > floor)
    return foreground.reshape(-1)


@torch.no_grad()
def run_network(
    network: SSCLNet,
    clouds: list[Cloud],
    features: list[np.ndarray],
    device: torch.device,
    foreground_threshold: float = 0.5,
    min_foreground_points: int = 0,
    foreground_floor: float = 0.5,
) -> list[NetworkOutput]:
    """One batched forward pass over observations sampled to the same N_p; a point is foreground
    where its object probability exceeds ``foreground_threshold``, and, in a view with fewer such
    points than ``min_foreground_points``, where it is among that view's ``min_foreground_points``
    most probable and above ``foreground_floor``.

    The grasp and collision decoders' last, per-point step, and the instance embedding, run only at
    predicted foreground points: their outputs elsewhere are never used (they are 0 there), and
    per-point layers do not mix points, so the values computed are exactly those of the full
    forward (a test checks).
    """
    xyz = torch.from_numpy(np.stack([cloud.points for cloud in clouds])).to(device)
    feats = torch.from_numpy(np.stack(features)).to(device)
    batch, count = xyz.shape[:2]
    geometry, encoded = network.encode(xyz, feats)
    embedding = None
    if network.config.segmentation:
        segmentation = network.segmentation_decoder(geometry, encoded).reshape(batch * count, -1)
        object_probability = _positive_probability(network.semantic_head(segmentation))
    else:
        object_probability = np.ones(batch * count, dtype=np.float32)
    foreground = foreground_mask(object_probability.reshape(batch, count), foreground_threshold, min_foreground_points, foreground_floor)
    rows = np.flatnonzero(foreground)
    selected = torch.from_numpy(rows).to(device)
    partial = network.grasp_at(geometry, encoded, selected)

    def scatter(values: np.ndarray, fill: float = 0.0) -> np.ndarray:
        full = np.full((batch * count, *values.shape[1:]), fill, dtype=np.float32)
        full[rows] = values
        return full.reshape(batch, count, *values.shape[1:])

    if network.config.segmentation:  # the embedding too only where it is read: clustering groups the foreground
        embedding = scatter(network.embedding_head(segmentation[selected]).float().cpu().numpy())

    graspable = scatter(_positive_probability(partial["graspable_logits"]))
    collision_free = (
        scatter(_positive_probability(partial["collision_free_logits"]))
        if "collision_free_logits" in partial
        else np.ones((batch, count), dtype=np.float32)
    )
    fields = {name: scatter(partial[name].float().cpu().numpy()) for name in ("approach", "closing", "width", "depth", "score")}
    foreground, object_probability = foreground.reshape(batch, count), object_probability.reshape(batch, count)
    return [
        NetworkOutput(
            foreground=foreground[index],
            embedding=None if embedding is None else embedding[index],
            graspable=graspable[index],
            collision_free=collision_free[index],
            object_probability=object_probability[index],
            **{name: value[index] for name, value in fields.items()},
        )
        for index in range(batch)
    ]


def group_instances(
    output: NetworkOutput, points: np.ndarray, bandwidth: float = BANDWIDTH, spatial_weight: float = SPATIAL_WEIGHT, seed: int = 0
) -> np.ndarray:
    """(N,) instance ids, 1..K by decreasing size, 0 for background, by mean shift on the
    foreground's embeddings beside its ``points`` times ``spatial_weight`` (``instance_space``).
    Without embeddings every foreground point is one instance."""
    labels = np.zeros(len(output.foreground), dtype=np.int64)
    foreground = np.flatnonzero(output.foreground)
    if len(foreground) == 0:
        return labels
    if output.embedding is None:
        labels[foreground] = 1
        return labels
    clusters, _ = mean_shift(instance_space(output.embedding[foreground], points[foreground], spatial_weight), bandwidth, seed=seed)
    sizes = np.bincount(clusters)
    rank = np.empty_like(sizes)
    rank[np.argsort(-sizes, kind="stable")] = np.arange(1, len(sizes) + 1)
    labels[foreground] = rank[clusters]
    return labels


def instance_confidence(instances: np.ndarray, object_probability: np.ndarray) -> np.ndarray:
    """(N,) each point's instance's mean object probability (0 on background, label 0)."""
    sums = np.bincount(instances, weights=object_probability, minlength=1)
    means = sums / np.maximum(np.bincount(instances, minlength=1), 1)
    means[0] = 0.0
    return means[instances]


HEIGHT_DECAY = 0.05  # metres of median height past ``instance_height_limit`` that divide a score by e


def instance_height_factor(instances: np.ndarray, heights: np.ndarray, limit: float) -> np.ndarray:
    """(N,) each point's rank factor from its instance's median height above the support
    (``heights``, metres): 1 up to ``limit``, then exp(-excess / HEIGHT_DECAY); 1 everywhere at limit 0."""
    if limit <= 0 or not (instances > 0).any():
        return np.ones(len(instances))
    ids = np.arange(instances.max() + 1)
    medians = np.nan_to_num(np.asarray(ndimage.median(heights, instances, ids), float))  # an id without points: 0
    medians[0] = 0.0  # background: no rank
    return np.exp(-np.maximum(medians - limit, 0.0) / HEIGHT_DECAY)[instances]


SHEET_MAX_UPRIGHTNESS = 0.3  # |least-spread axis . support normal| below this: the instance stands upright
SHEET_MAX_THICKNESS = 0.3  # its least spread over its middle spread below this: a sheet, not a body
SHEET_MIN_POINTS = 10  # fewer points tell no shape


def upright_sheets(instances: np.ndarray, points: np.ndarray, up: np.ndarray) -> np.ndarray:
    """(max id + 1,) True for each instance whose ``points`` form a thin sheet standing upright
    along ``up`` (the support's normal): the least-spread axis of its covariance is within
    ``SHEET_MAX_UPRIGHTNESS`` of horizontal, and its spread there is under ``SHEET_MAX_THICKNESS``
    of the middle axis's. Background (id 0) is never a sheet."""
    size = int(instances.max()) + 1 if len(instances) else 1
    counts = np.bincount(instances, minlength=size).astype(np.float64)
    weight = 1.0 / np.maximum(counts, 1.0)
    points = np.asarray(points, np.float64)
    means = np.stack([np.bincount(instances, weights=points[:, a], minlength=size) for a in range(3)], axis=1) * weight[:, None]
    centred = points - means[instances]
    covariance = np.empty((size, 3, 3))
    for a in range(3):
        for b in range(a, 3):
            covariance[:, a, b] = covariance[:, b, a] = (
                np.bincount(instances, weights=centred[:, a] * centred[:, b], minlength=size) * weight
            )
    spreads, axes = np.linalg.eigh(covariance)  # ascending
    spreads = np.sqrt(np.maximum(spreads, 0.0))
    upright = np.abs(axes[:, :, 0] @ np.asarray(up, np.float64)) < SHEET_MAX_UPRIGHTNESS
    thin = spreads[:, 0] < SHEET_MAX_THICKNESS * spreads[:, 1]
    sheets = upright & thin & (counts >= SHEET_MIN_POINTS)
    sheets[0] = False
    return sheets


def instance_sheet_factor(instances: np.ndarray, points: np.ndarray, support: SupportPlane, factor: float) -> np.ndarray:
    """(N,) each point's rank factor: ``factor`` on the instances that are upright sheets over
    ``support`` (``upright_sheets``), 1 elsewhere; 1 everywhere at factor 1 or without a support."""
    if factor == 1.0 or not support.found or not (instances > 0).any():
        return np.ones(len(instances))
    return np.where(upright_sheets(instances, points, support.normal)[instances], factor, 1.0)


def instance_rank(
    instances: np.ndarray, points: np.ndarray, object_probability: np.ndarray, support: SupportPlane, options: PlannerOptions
) -> np.ndarray:
    """(N,) each point's instance rank: the instance's confidence to
    ``options.instance_confidence_power`` (``instance_confidence``), times its height factor over
    ``support`` (``instance_height_factor``) and its sheet factor (``instance_sheet_factor``). It
    depends on the instances alone, not on the thresholds: computed once per plan."""
    return (
        instance_confidence(instances, object_probability) ** options.instance_confidence_power
        * instance_height_factor(instances, support.heights(points), options.instance_height_limit)
        * instance_sheet_factor(instances, points, support, options.instance_sheet_factor)
    )


def select_grasps(
    cloud: Cloud,
    output: NetworkOutput,
    instances: np.ndarray,
    gripper: GripperGeometry,
    options: PlannerOptions,
    thresholds: OperatingPoint,
    rank: np.ndarray | None = None,
) -> tuple[GraspSet, np.ndarray, np.ndarray]:
    """Grasps at the points of found instances that pass ``thresholds`` (G_C of Algorithm 1), with
    their collision-free and graspable probabilities; scores = their product times each point's
    ``rank`` (``instance_rank``; None: computed here, without a support plane)."""
    if rank is None:
        rank = instance_rank(instances, cloud.points, output.object_probability, NO_SUPPORT, options)
    chosen = (
        (output.graspable >= thresholds.graspable_threshold)
        & (output.collision_free >= thresholds.collision_threshold)
        & (instances > 0)
        & (output.score >= options.min_score)
    )
    if options.target_instance is not None:
        chosen &= instances == options.target_instance
    index = np.flatnonzero(chosen)
    rotations = canonicalize_closing(grasp_rotation(output.approach[index], output.closing[index]))
    grasps = GraspSet(
        translations=cloud.points[index],
        rotations=rotations,
        widths=np.clip(output.width[index], 0.0, gripper.max_width),
        depths=np.clip(output.depth[index], gripper.min_depth, gripper.max_depth),
        heights=gripper.height,
        scores=output.graspable[index] * output.collision_free[index] * rank[index],
        object_ids=instances[index],
    )
    return grasps, output.collision_free[index], output.graspable[index]


def crosswise(selection: Selection) -> Selection:
    """The same candidates with their jaws turned 90 degrees about the approach: the closing axis
    becomes the height axis, so that the jaws close across the object the other way."""
    grasps = selection.grasps[:]
    approach, closing, height = np.moveaxis(grasps.rotations, 2, 0)
    grasps.rotations = canonicalize_closing(np.stack([approach, height, -closing], axis=2))
    return Selection(grasps, selection.collision_free, selection.graspable)


FILL_SEEDS = 300  # seed points of the geometric fill, as the antipodal baseline draws: 36 candidates each (model.geometry.antipodal)
FILL_CONFIG = AntipodalConfig(depths=(0.02,))  # one depth, not the baseline's two: the same validation AP at half the cost
FILL_RECHECKED = 4  # of those, at most this many per grasp still missing go to the re-check


def geometric_candidates(
    cloud: Cloud,
    object_probability: np.ndarray,
    labels: np.ndarray,
    off_support: np.ndarray,
    gripper: GripperGeometry,
    options: PlannerOptions,
) -> Selection:
    """The geometric fill's grasps, best first: antipodal grasps at a draw of the points off the
    support that hold a point more likely object than ``options.fill_probability`` between their
    jaws, each of its seed's instance (0: none). They carry no network probability (0) and no fit
    (they are fitted by construction). As the antipodal baseline does, on the cloud averaged over
    3 mm voxels with its own normals: on the raw sample, validation AP gained a fifth as much. And
    seeded anywhere off the support, not only at those points: the parts of an object that the
    network missed are where the fill is needed (seeded at the likely points only, a third)."""
    points, inverse, member = voxel_average(cloud.points, FILL_CONFIG.voxel)
    share = lambda mask: np.bincount(inverse, mask, minlength=len(points)) / np.bincount(inverse, minlength=len(points))  # noqa: E731
    seeds = np.flatnonzero(share(off_support) > 0.5)
    if len(seeds) > FILL_SEEDS:
        seeds = np.random.default_rng(options.seed).choice(seeds, FILL_SEEDS, replace=False)
    likely = share(object_probability > options.fill_probability) > 0
    grasps = GraspSet.empty()
    if likely.any():
        grasps = antipodal_grasps_near(points, estimate_normals(points), seeds, gripper, FILL_CONFIG, required=likely)
        grasps = grasps[np.argsort(-grasps.scores, kind="stable")]
        grasps.object_ids = labels[member[grasps.object_ids]]
        if options.target_instance is not None:  # a target query's fill holds its target only
            grasps = grasps[grasps.object_ids == options.target_instance]
    count = len(grasps)
    unscored = np.zeros(count, np.float32)
    return Selection(
        grasps,
        unscored,
        unscored,
        np.zeros(count, bool),
        np.full((count, 2, 3), np.nan),
        np.full(count, np.nan),
        None,
        np.ones(count, bool),
    )


def lowest_score(selection: Selection) -> float:
    """The factor that puts a fill's scores (in [0, 1]) below every grasp of ``selection`` that
    scores above 0: the least of those, or 1 when there is none. Not the least of all: a grasp
    whose fit found no antipodal pose scores 0 (quality 0), and every fill scaled by 0 would tie
    with it, the fill's own order lost (half the grasps of the classic views, session 32)."""
    scores = selection.grasps.scores
    positive = scores[scores > 0]
    return float(positive.min()) if len(positive) else 1.0


def distinct(selection: Selection, options: PlannerOptions) -> Selection:
    """``selection`` less the grasps within ``options.distinct_distance`` and ``nms_angle`` of a better
    one of their instance (all of it when the distance is 0)."""
    if options.distinct_distance <= 0 or len(selection) == 0:
        return selection
    return selection[np.sort(pose_nms(selection.grasps, options.distinct_distance, options.nms_angle, max_candidates=MAX_RECHECKED))]


def top_k(grasps: GraspSet, per_instance: int | None, overall: int) -> np.ndarray:
    """Indices of the best ``per_instance`` grasps of each instance (None: no cap), then the best
    ``overall``."""
    order = np.argsort(-grasps.scores, kind="stable")
    if per_instance is None:
        return order[:overall]
    ids = grasps.object_ids[order]
    by_instance = np.argsort(ids, kind="stable")  # groups instances, keeps score order inside each
    sorted_ids = ids[by_instance]
    ranks = np.empty(len(order), dtype=np.int64)
    ranks[by_instance] = np.arange(len(order)) - np.searchsorted(sorted_ids, sorted_ids, side="left")
    return order[ranks < per_instance][:overall]


def gripper_reach(gripper: GripperGeometry) -> float:
    """The farthest any part of ``gripper`` gets from its grasp point: crops the re-check cloud."""
    return float(gripper.bounding_radius(np.array([gripper.max_width]), np.array([gripper.max_depth]))[0])


def recheck(
    grasps: GraspSet,
    gripper: GripperGeometry,
    points: np.ndarray,
    off_support: np.ndarray,
    reach: float,
    min_inner_points: int,
    guard_min_points: int,
) -> tuple[np.ndarray, np.ndarray]:
    """The exact re-check against the observed cloud, and the support guard, in one pass over the
    points near each grasp: per grasp, whether it is clear (no point inside a finger or the palm, at
    least ``min_inner_points`` between the fingers) and whether the guard keeps it (at least
    ``guard_min_points`` of the points between the fingers off the support: a grasp closing on a
    bare table, wall or bin floor holds none; 0: no guard)."""
    collides, inner, held = points_in_gripper_local(grasps, gripper, points, reach, subset=off_support)
    return ~collides & (inner >= min_inner_points), held >= guard_min_points


def describe_instances(cloud: Cloud, labels: np.ndarray, object_probability: np.ndarray) -> list[Instance]:
    confidence = instance_confidence(labels, object_probability)
    instances = []
    for instance in range(1, int(labels.max(initial=0)) + 1):  # one entry per instance, a handful
        members = labels == instance
        if not members.any():
            continue
        points = cloud.points[members]
        instances.append(
            Instance(
                instance,
                int(members.sum()),
                points.mean(axis=0),
                points.min(axis=0),
                points.max(axis=0),
                np.unique(cloud.pixels[members]),
                float(confidence[members][0]),
            )
        )
    return instances


class GraspPlanner:
    """The planner: a loaded network and a gripper; ``plan`` maps an observation to grasps."""

    def __init__(
        self,
        network: SSCLNet,
        gripper: GripperGeometry,
        device: str | torch.device = "cpu",
        fuse: bool = True,
        operating_point: OperatingPoint = OperatingPoint(),
        refine_config: RefineConfig | None = None,
        precision: str = "auto",
    ):
        self.operating_point = operating_point
        self.refine_config = refine_config or RefineConfig()  # how options.refine fits grasps (model.pipeline.refine)
        self.device = torch.device(device)
        # ``auto``: the shared MLPs' products in bfloat16 where the CPU has it natively, the whole
        # pipeline 14 % faster there, its outputs within the bounds a test states and its AP within
        # the noise of the point sampling (docs/lab/2026-12-25-bfloat16-and-fewer-points.md).
        self.precision = resolve_precision(precision, self.device)
        # Batch norms folded into the linear layers before them: same outputs, a faster forward (a test compares).
        network = fuse_for_inference(copy.deepcopy(network)) if fuse else network.eval()
        if self.precision != torch.float32:  # cast a copy: the caller's network stays as it was
            network = set_precision(network if fuse else copy.deepcopy(network), self.precision)
        self.network = network.to(self.device)
        self.gripper = gripper
        self.reach = gripper_reach(gripper)

    @property
    def precision_name(self) -> str:
        """The network's compute dtype as ``PRECISIONS`` names it."""
        return str(self.precision).removeprefix("torch.")

    @staticmethod
    def support(observation: Observation, options: PlannerOptions, rng: np.random.Generator) -> SupportPlane:
        """The observation's support plane: along ``options.up`` when the camera pose gave it, else by RANSAC."""
        return estimate_support_plane(observation.points, None if options.up is None else np.asarray(options.up, np.float64), rng)

    def prepare(
        self, observation: Observation, options: PlannerOptions, rng: np.random.Generator, support: SupportPlane
    ) -> tuple[Cloud, np.ndarray]:
        """The network's sampled cloud and its features, as this network reads them."""
        config = self.network.config
        if options.grid_normals is None:
            options = replace(options, grid_normals=config.grid_normals)
        return prepare_cloud(observation, options, rng, config.normals, support if config.height else None)

    def forward(self, clouds: list[Cloud], features: list[np.ndarray], options: PlannerOptions = PlannerOptions()) -> list[NetworkOutput]:
        """The network on prepared clouds, foreground at this planner's (or the options') threshold."""
        threshold = self.operating_point.foreground_threshold if options.foreground_threshold is None else options.foreground_threshold
        return run_network(self.network, clouds, features, self.device, threshold, options.min_foreground_points, options.foreground_floor)

    def plan(self, observation: Observation, options: PlannerOptions = PlannerOptions()) -> PlanResult:
        return self.plan_batch([observation], options)[0]

    def plan_batch(self, observations: list[Observation], options: PlannerOptions = PlannerOptions()) -> list[PlanResult]:
        """Plan several observations with one batched forward pass."""
        started = time.perf_counter()
        rng = np.random.default_rng(options.seed)
        supports = [self.support(observation, options, rng) for observation in observations]
        support_ms = 1000 * (time.perf_counter() - started) / len(observations)
        clock = time.perf_counter()
        prepared = [self.prepare(observation, options, rng, support) for observation, support in zip(observations, supports)]
        prepare_ms = 1000 * (time.perf_counter() - clock) / len(observations)
        forward_started = time.perf_counter()
        outputs = self.forward([c for c, _ in prepared], [f for _, f in prepared], options)
        forward_ms = 1000 * (time.perf_counter() - forward_started) / len(observations)
        normals = [features[:, NORMAL_FEATURES] if self.network.config.normals else None for _, features in prepared]
        timings = {"support": support_ms, "prepare": prepare_ms, "forward": forward_ms}
        return [
            self.finish(cloud, output, options, timings, started, support, normal)
            for (cloud, _), output, support, normal in zip(prepared, outputs, supports, normals)
        ]

    def finish(
        self,
        cloud: Cloud,
        output: NetworkOutput,
        options: PlannerOptions,
        timings: dict | None = None,
        started: float | None = None,
        support: SupportPlane = NO_SUPPORT,
        normals: np.ndarray | None = None,
    ) -> PlanResult:
        """Stages 3-7 on a network output: also how a target query re-selects on a cached scene.
        ``normals`` (of the cloud's points) serve the refinement; None: estimated when needed."""
        timings = dict(timings or {})
        started = time.perf_counter() if started is None else started
        clock = time.perf_counter()
        labels = group_instances(output, cloud.points, options.bandwidth, options.spatial_weight, options.seed)
        timings["cluster"] = 1000 * (time.perf_counter() - clock)
        thresholds = OperatingPoint(
            self.operating_point.graspable_threshold if options.graspable_threshold is None else options.graspable_threshold,
            self.operating_point.collision_threshold if options.collision_threshold is None else options.collision_threshold,
        )
        clock = time.perf_counter()
        support = support_beneath(support, cloud.points, output.foreground)  # a shelf above the objects is not their support
        off_support = ~support.on_support(cloud.points)
        rank = instance_rank(labels, cloud.points, output.object_probability, support, options)
        ranking_ms = 1000 * (time.perf_counter() - clock)
        selection, dropped = self._select(cloud, output, labels, options, thresholds, timings, off_support, rank, normals)
        below = False
        if len(selection) == 0:  # also when no instance was found: the fills may still find grasps
            selection, dropped = self._select(
                cloud, output, labels, options, OperatingPoint(0.0, 0.0), timings, off_support, rank, normals, last_resort=True
            )
            below = len(selection) > 0
        timings["nms"] += ranking_ms  # the instances' rank belongs to the selection, which the NMS stage times
        grasps = selection.grasps
        instances = describe_instances(cloud, labels, output.object_probability)
        timings["total"] = 1000 * (time.perf_counter() - started)
        reason = None
        if len(grasps) == 0:
            if not output.foreground.any():
                reason = "no object found in the cloud"
            elif options.target_instance is not None and options.target_instance not in {i.id for i in instances}:
                reason = f"instance {options.target_instance} not found"
            elif dropped:
                reason = f"the support guard dropped every candidate ({dropped}): none holds object points between its jaws"
            else:
                reason = "no candidate grasp passes the gripper re-check"
        return PlanResult(
            grasps,
            selection.collision_free,
            selection.graspable,
            instances,
            timings,
            cloud,
            labels,
            output,
            reason,
            below,
            support,
            dropped,
            selection.refined,
            selection.contacts,
            selection.quality,
            selection.turned_flags(),
            selection.geometric_flags(),
        )

    def _select(
        self,
        cloud: Cloud,
        output: NetworkOutput,
        labels: np.ndarray,
        options: PlannerOptions,
        thresholds: OperatingPoint,
        timings: dict,
        off_support: np.ndarray,
        rank: np.ndarray,
        normals: np.ndarray | None = None,
        last_resort: bool = False,
    ) -> tuple[Selection, int]:
        """Stages 4-7: the final grasps with their probabilities (and fits, when refined), and how
        many candidates the support guard dropped (``off_support``: the cloud's points off the
        support plane; ``rank``: ``instance_rank``). ``last_resort``: the pass below the operating
        point, whose fills run even when none of the network's candidates passed, or when there
        were none."""
        clock = time.perf_counter()
        candidates, collision_free, graspable = select_grasps(cloud, output, labels, self.gripper, options, thresholds, rank)
        survivors = pose_nms(candidates, options.nms_distance, options.nms_angle)
        grasps, collision_free, graspable = candidates[survivors], collision_free[survivors], graspable[survivors]
        timings["nms"] = 1000 * (time.perf_counter() - clock)
        clock = time.perf_counter()
        selection = Selection(grasps, collision_free, graspable)
        dropped, refine_seconds = 0, 0.0
        if options.recheck and (len(grasps) or last_resort):
            ranked = top_k(grasps, None, MAX_RECHECKED)
            if options.distinct_distance > 0:
                # Each group of near neighbours' best first, the rest after as its stand-ins: the
                # re-check loop then finds ``max_grasps`` distinct grasps in fewer chunks.
                leaders = np.zeros(len(ranked), bool)
                leaders[pose_nms(grasps[ranked], options.distinct_distance, options.nms_angle, max_candidates=MAX_RECHECKED)] = True
                ranked = np.concatenate([ranked[leaders], ranked[~leaders]])
            if options.refine and normals is None:
                refine_started = time.perf_counter()
                normals = estimate_normals(cloud.points)
                refine_seconds += time.perf_counter() - refine_started
            candidates = selection[ranked]
            selection, dropped, fitting = self._fit_and_check(candidates, cloud, options, off_support, normals)
            refine_seconds += fitting
            # Not when the network's candidates give none: the planner's answer is then its best
            # below the operating point (``finish``), filled in turn, even when those give none
            # either (a hand's boxes larger than the training gripper's refuse every candidate).
            fills = last_resort or len(selection) > 0
            if options.crosswise_fill and fills and len(selection) < options.max_grasps:
                turned, turned_dropped, fitting = self._fit_and_check(crosswise(candidates), cloud, options, off_support, normals)
                refine_seconds += fitting
                turned.crosswise = np.ones(len(turned), bool)
                turned.grasps.scores *= lowest_score(selection)
                selection, dropped = distinct(Selection.concatenate([selection, turned]), options), dropped + turned_dropped
            if options.geometric_fill and fills and len(selection) < options.max_grasps:
                candidates = geometric_candidates(cloud, output.object_probability, labels, off_support, self.gripper, options)
                # The distinct ones only, a few per grasp missing: the re-check is the costly part.
                leaders = pose_nms(
                    candidates.grasps, max(options.distinct_distance, options.nms_distance), options.nms_angle, MAX_RECHECKED
                )
                candidates = candidates[np.sort(leaders)[: FILL_RECHECKED * (options.max_grasps - len(selection))]]
                # Not refined again: the antipodal sampler fitted their openings to the points already;
                # re-checked until the grasps still missing pass.
                missing = replace(options, refine=False, max_grasps=options.max_grasps - len(selection))
                filled, filled_dropped, _ = self._fit_and_check(candidates, cloud, missing, off_support, normals)
                filled.grasps.scores *= lowest_score(selection)
                selection, dropped = distinct(Selection.concatenate([selection, filled]), options), dropped + filled_dropped
        best = top_k(selection.grasps, options.max_grasps_per_instance, options.max_grasps)
        timings["recheck"] = 1000 * (time.perf_counter() - clock - refine_seconds)
        if options.refine and options.recheck:  # the fit runs inside the re-check's loop
            timings["refine"] = timings.get("refine", 0.0) + 1000 * refine_seconds
        return selection[best], dropped

    def _fit_and_check(
        self,
        ranked: Selection,
        cloud: Cloud,
        options: PlannerOptions,
        off_support: np.ndarray,
        normals: np.ndarray | None,
    ) -> tuple[Selection, int, float]:
        """The refinement (when asked for), the exact re-check and the support guard on ``ranked``
        candidates, best first: the kept ones, how many the guard dropped, and the seconds the
        refinement took. The exact test is (grasps x points), so it runs in chunks of twice the
        grasps asked for, each against the points near it, until enough pass."""
        guarded = options.guard_min_points > 0 and not off_support.all()
        checked_with = options.collision_gripper or self.gripper
        reach = gripper_reach(checked_with)
        # Fitted to the points off the support: a table between the fingertips is not a contact.
        object_points = cloud.points[off_support]
        object_normals = normals[off_support] if options.refine else None
        passed: list[Selection] = []
        dropped, refine_seconds = 0, 0.0
        for start in range(0, len(ranked), 2 * options.max_grasps):
            chunk = ranked[start : start + 2 * options.max_grasps]
            if options.refine:
                refine_started = time.perf_counter()
                fitted = refine_grasps(chunk.grasps, object_points, object_normals, self.gripper, self.refine_config)
                chunk = Selection(
                    fitted.grasps,
                    chunk.collision_free[fitted.kept],
                    chunk.graspable[fitted.kept],
                    fitted.refined,
                    fitted.contacts,
                    fitted.quality,
                )
                refine_seconds += time.perf_counter() - refine_started
            clear, guard_keeps = recheck(
                chunk.grasps,
                checked_with,
                cloud.points,
                off_support,
                reach,
                options.min_inner_points,
                options.guard_min_points if guarded else 0,
            )
            dropped += int(np.sum(clear & ~guard_keeps))
            passed = [distinct(Selection.concatenate([*passed, chunk[clear & guard_keeps]]), options)]
            if len(passed[0]) >= options.max_grasps and options.max_grasps_per_instance is None:
                break
        # No candidates: the loop never ran, and ``ranked`` is the empty selection.
        return (passed[0] if passed else ranked), dropped, refine_seconds
