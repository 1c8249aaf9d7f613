"""Training samples from view files: network inputs, per-point labels, and augmentation.

Augmentation (training only): rotation about the table normal through the cloud centre, xyz
jitter, point dropout (dropped points are replaced by copies of kept ones, so N stays fixed) and
colour jitter. Rotations move the label vectors (and the view's candidate table) with the points,
and v_C is re-canonicalized.

A sample holds every point's labels, its candidates gathered from the table as ``cand_*``
((N, K[, 3]) with ``cand_valid``), and, when ``decode_points`` is set, ``rows``: the points at which
training runs the decoders' last step and the losses (half drawn from object points, so that the
grasp terms see enough of them).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from scipy.spatial.transform import Rotation
from torch.utils.data import Dataset

from model.data.labels import CandidateTable
from model.data.views import check_format
from model.geometry.camera import Intrinsics
from model.geometry.frames import canonicalize_closing, grasp_rotation
from model.geometry.pointcloud import depth_image_normals, point_features, sample_indices
from model.geometry.support import estimate_support_plane, height_feature

LABEL_KEYS = ("semantic", "instance", "graspable", "collision", "approach", "closing", "width", "depth", "score")
PER_POINT_KEYS = ("points", "colors", *LABEL_KEYS, "candidates")
CANDIDATE_KEYS = ("approach", "closing", "width", "depth", "score")


@dataclass(frozen=True)
class AugmentConfig:
    rotate: bool = True
    jitter_sigma: float = 0.001  # metres
    jitter_clip: float = 0.003
    max_dropout: float = 0.2
    color_jitter: float = 0.15


def load_training_arrays(path: str | Path, with_depth: bool = False) -> dict[str, np.ndarray]:
    """Points, colours, labels, candidate table and camera pose of one view file; ``with_depth``:
    also the points' pixels, the depth image in metres and the intrinsics (for grid normals)."""
    with np.load(path, allow_pickle=False) as stored:
        check_format(path, stored)
        arrays = {"points": stored["points"], "colors": stored["colors"], "camera_pose": stored["camera_pose"]}
        arrays.update({key: stored[f"label_{key}"] for key in (*LABEL_KEYS, "candidates")})
        arrays["table"] = CandidateTable.from_arrays(stored)
        if with_depth:
            arrays["pixels"] = stored["pixels"].astype(np.int64)
            arrays["depth_image"] = stored["depth_image"].astype(np.float32) / 1000.0  # the views' millimetres (View.depth_metres)
            arrays["intrinsics"] = Intrinsics.from_array(stored["intrinsics"])
    return arrays


def rotate_about_table_normal(arrays: dict[str, np.ndarray], angle: float) -> None:
    """Rotate points and grasp vectors in place about the world-up axis through the cloud centre."""
    up = arrays["camera_pose"][:3, :3].T @ np.array([0.0, 0.0, 1.0])  # world z in the camera frame
    rotation = Rotation.from_rotvec(angle * up).as_matrix()
    centre = arrays["points"].mean(axis=0)
    arrays["points"] = ((arrays["points"] - centre) @ rotation.T + centre).astype(np.float32)
    if "normals" in arrays:  # turned toward the camera again, as estimate_normals turns them
        normals = arrays["normals"] @ rotation.T
        normals[np.sum(normals * arrays["points"], axis=1) > 0] *= -1
        arrays["normals"] = normals.astype(np.float32)
    graspable = arrays["graspable"]
    arrays["approach"][graspable], arrays["closing"][graspable] = _rotated(
        rotation, arrays["approach"][graspable], arrays["closing"][graspable]
    )
    table = arrays["table"]
    table.approach, table.closing = _rotated(rotation, table.approach, table.closing)


def _rotated(rotation: np.ndarray, approach: np.ndarray, closing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    turned = canonicalize_closing(rotation @ grasp_rotation(approach, closing))
    return turned[:, :, 0].astype(np.float32), turned[:, :, 1].astype(np.float32)


def augment(arrays: dict[str, np.ndarray], config: AugmentConfig, rng: np.random.Generator) -> None:
    """Apply the training augmentations to one view's arrays, in place."""
    count = len(arrays["points"])
    if config.rotate:
        rotate_about_table_normal(arrays, rng.uniform(-np.pi, np.pi))
    if config.jitter_sigma > 0:
        noise = np.clip(rng.normal(0, config.jitter_sigma, (count, 3)), -config.jitter_clip, config.jitter_clip)
        arrays["points"] = (arrays["points"] + noise).astype(np.float32)
    if config.max_dropout > 0:
        dropped = rng.random(count) < rng.uniform(0, config.max_dropout)
        if dropped.any() and not dropped.all():
            source = rng.choice(np.flatnonzero(~dropped), dropped.sum())
            for key in PER_POINT_KEYS + (("normals",) if "normals" in arrays else ()):
                arrays[key][dropped] = arrays[key][source]
    if config.color_jitter > 0:
        gain = rng.uniform(1 - config.color_jitter, 1 + config.color_jitter, 3)
        offset = rng.uniform(-config.color_jitter, config.color_jitter) * 255 / 2
        arrays["colors"] = np.clip(arrays["colors"] * gain + offset, 0, 255).astype(np.uint8)


def to_sample(arrays: dict[str, np.ndarray], normals: bool = False, height: bool = False, seed: int = 0) -> dict[str, torch.Tensor]:
    """Tensors for the network (``normals``: with normal features, ``arrays["normals"]`` where
    given, else estimated from the points; ``height``: with the height above
    the support plane, estimated from the cloud by RANSAC as the planner does without a camera
    pose, and ``off_support``: the points above that plane's band) and the losses."""
    features = point_features(arrays["points"], arrays["colors"], arrays["normals"] if normals and "normals" in arrays else normals)
    sample = {"xyz": torch.from_numpy(np.ascontiguousarray(arrays["points"], dtype=np.float32))}
    if height:
        support = estimate_support_plane(arrays["points"], rng=np.random.default_rng(seed))
        features = np.concatenate([features, height_feature(support.heights(arrays["points"]))], axis=1)
        sample["off_support"] = torch.from_numpy(support.found & ~support.on_support(arrays["points"]))
    sample["features"] = torch.from_numpy(features)
    for key in LABEL_KEYS:
        value = np.ascontiguousarray(arrays[key])
        sample[key] = torch.from_numpy(value.astype(np.int64) if key in ("semantic", "instance") else value)
    rows = arrays["candidates"]
    valid = rows >= 0
    table = arrays["table"]
    for key in CANDIDATE_KEYS:
        values = getattr(table, key).astype(np.float32)
        padded = np.concatenate([values, np.zeros((1, *values.shape[1:]), np.float32)])  # row -1: the zero pad
        sample[f"cand_{key}"] = torch.from_numpy(np.ascontiguousarray(padded[rows]))
    sample["cand_valid"] = torch.from_numpy(valid)
    return sample


def decoding_rows(instance: np.ndarray, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``count`` point indices: half uniform over the cloud, half over object points; and each
    row's weight for a per-point mean (the uniform density over its sampling density), so that a
    loss weighted by it sees objects as often as the cloud holds them, not one row in two."""
    objects = np.flatnonzero(instance > 0)
    from_objects = count // 2 if len(objects) else 0
    uniform = sample_indices(len(instance), count - from_objects, rng)
    if from_objects == 0:
        return uniform, np.ones(count, np.float32)
    rows = np.concatenate([uniform, objects[sample_indices(len(objects), from_objects, rng)]])
    density = (count - from_objects) / len(instance) + (instance[rows] > 0) * (from_objects / len(objects))
    weights = 1.0 / density
    return rows, (weights / weights.mean()).astype(np.float32)


class ViewDataset(Dataset):
    """Samples of the view files in ``directories``; sub-sampled to ``num_points`` per view."""

    def __init__(
        self,
        paths: list[Path],
        num_points: int = 20000,
        augmentation: AugmentConfig | None = None,
        seed: int = 0,
        decode_points: int | None = None,
        normals: bool = False,
        height: bool = False,
        grid_normals: float = 0.0,
    ):
        """``grid_normals``: the share of views whose normal features come from the depth image's
        grid (``depth_image_normals``, the planner's for RGB-D input with
        ``NetworkConfig.grid_normals``); the others' from a k-d tree on the sampled points."""
        if not paths:
            raise ValueError("no view files given")
        if not 0.0 <= grid_normals <= 1.0 or (grid_normals and not normals):
            raise ValueError(f"grid_normals must be a share in [0, 1] of views with normal features, got {grid_normals}")
        self.paths = list(paths)
        self.num_points = num_points
        self.augmentation = augmentation
        self.seed = seed
        self.decode_points = decode_points
        self.normals = normals
        self.height = height
        self.grid_normals = grid_normals
        self.epoch = 0

    def set_epoch(self, epoch: int) -> None:
        """Vary the random augmentation and sub-sampling per epoch, reproducibly."""
        self.epoch = epoch

    def __len__(self) -> int:
        return len(self.paths)

    def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
        draw = (self.seed, self.epoch if self.augmentation else 0, index)
        # Its own stream, so that the share of grid normals changes nothing else of the sample.
        grid = self.grid_normals > 0 and np.random.default_rng((*draw, 1)).random() < self.grid_normals
        arrays = load_training_arrays(self.paths[index], with_depth=grid)
        rng = np.random.default_rng(draw)
        keep = sample_indices(len(arrays["points"]), self.num_points, rng)
        for key in PER_POINT_KEYS:
            arrays[key] = arrays[key][keep]
        if grid:
            normals = depth_image_normals(arrays.pop("depth_image"), arrays.pop("intrinsics"), arrays.pop("pixels")[keep])
            if normals is not None:  # else the k-d tree's, from the points
                arrays["normals"] = normals
        if self.augmentation is not None:
            augment(arrays, self.augmentation, rng)
        sample = to_sample(arrays, self.normals, self.height, seed=index)
        if self.decode_points:
            rows, weights = decoding_rows(arrays["instance"], self.decode_points, rng)
            sample["rows"], sample["row_weights"] = torch.from_numpy(rows), torch.from_numpy(weights)
        return sample
