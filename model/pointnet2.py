"""PointNet++ building blocks in pure PyTorch: no compiled extension, CPU or CUDA alike.

The point operations (farthest-point sampling, ball query, 3-NN interpolation weights) depend only
on the geometry, so ``PointGeometry.build`` computes them once per forward pass, without autograd,
and every decoder reuses them. The learned layers (``SetAbstraction``, ``FeaturePropagation``) only
gather and transform features.

Ball query keeps the first ``k`` points inside the radius in index order, as the reference CUDA op
does; the clouds here are randomly ordered, so that is a uniform sample of the ball. Rows with
fewer than ``k`` points repeat their first (the centroid itself is always inside).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d
import torch
from scipy.spatial import cKDTree
from torch import nn


@torch.no_grad()
def farthest_point_sample(xyz: torch.Tensor, count: int) -> torch.Tensor:
    """(B, N, 3) -> (B, count) indices of farthest-point samples, starting from index 0.

    On the CPU each cloud goes through Open3D's C++ implementation (about 20x faster than a torch
    loop of ``count`` steps); the point indices ride along in the normals channel, which Open3D
    copies for the selected points. On CUDA the torch loop is fast enough.
    """
    batch, points, _ = xyz.shape
    if count >= points:
        return torch.arange(points, device=xyz.device).expand(batch, points).contiguous()
    if xyz.device.type == "cpu":
        index_channel = np.repeat(np.arange(points, dtype=np.float64)[:, None], 3, axis=1)
        chosen = []
        for cloud in xyz.double().numpy():
            legacy = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud))
            legacy.normals = o3d.utility.Vector3dVector(index_channel)
            sampled = legacy.farthest_point_down_sample(count)
            chosen.append(np.asarray(sampled.normals)[:, 0])
        return torch.from_numpy(np.rint(np.stack(chosen)).astype(np.int64))
    chosen = torch.zeros(batch, count, dtype=torch.long, device=xyz.device)
    nearest = torch.full((batch, points), float("inf"), device=xyz.device)
    rows = torch.arange(batch, device=xyz.device)
    current = torch.zeros(batch, dtype=torch.long, device=xyz.device)
    for step in range(count):
        chosen[:, step] = current
        centre = xyz[rows, current].unsqueeze(1)
        nearest = torch.minimum(nearest, ((xyz - centre) ** 2).sum(-1))
        current = nearest.argmax(-1)
    return chosen


@torch.no_grad()
def ball_query(xyz: torch.Tensor, centres: torch.Tensor, radius: float, k: int, chunk: int = 1024) -> torch.Tensor:
    """Indices (B, M, k) of the first k points of ``xyz`` (B, N, 3) within ``radius`` of each centre.

    Points are scanned in index chunks and a centre stops once it has k; in a randomly ordered
    cloud most centres are full after the first chunk, so the full M x N distance matrix is never
    built.
    """
    groups = torch.full(centres.shape[:2] + (k,), -1, dtype=torch.long, device=xyz.device)
    for batch_index in range(xyz.shape[0]):
        points, found = xyz[batch_index], torch.zeros(centres.shape[1], dtype=torch.long, device=xyz.device)
        active = torch.arange(centres.shape[1], device=xyz.device)
        for start in range(0, points.shape[0], chunk):
            inside = torch.cdist(centres[batch_index, active], points[start : start + chunk]) < radius
            slot = inside.cumsum(-1) - 1 + found[active, None]
            row, column = (inside & (slot < k)).nonzero(as_tuple=True)
            groups[batch_index, active[row], slot[row, column]] = column + start
            found[active] = torch.clamp(found[active] + inside.sum(-1), max=k)
            active = active[found[active] < k]
            if len(active) == 0:
                break
    first = groups[..., :1].clamp(min=0)
    return torch.where(groups < 0, first.expand_as(groups), groups)


@torch.no_grad()
def three_nn(dense: torch.Tensor, sparse: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Indices (B, N, 3) of the 3 nearest ``sparse`` points of each ``dense`` point, and
    inverse-distance weights (B, N, 3) that sum to 1. A k-d tree (scipy) on the CPU."""
    k = min(3, sparse.shape[1])
    if dense.device.type == "cpu":
        results = [cKDTree(s).query(d, k=k) for d, s in zip(dense.numpy(), sparse.numpy())]
        distance = torch.from_numpy(np.stack([r[0] for r in results]).reshape(dense.shape[0], -1, k)).float()
        index = torch.from_numpy(np.stack([r[1] for r in results]).reshape(dense.shape[0], -1, k)).long()
    else:
        distance, index = torch.cdist(dense, sparse).topk(k, dim=-1, largest=False)
    weight = 1.0 / (distance + 1e-8)
    return index, weight / weight.sum(-1, keepdim=True)


def gather(features: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """Features (B, C, N) at ``index`` (B, ...) -> (B, C, ...)."""
    batch, channels, _ = features.shape
    flat = index.reshape(batch, 1, -1).expand(-1, channels, -1)
    return features.gather(2, flat).reshape(batch, channels, *index.shape[1:])


@dataclass(frozen=True)
class LevelSpec:
    """One set-abstraction level: K centroids (None: group everything), radius, neighbours."""

    centroids: int | None
    radius: float | None
    neighbours: int | None
    widths: tuple[int, ...]


@dataclass
class PointGeometry:
    """Geometry of every level, shared by the encoder and all decoders."""

    xyz: list[torch.Tensor]  # level 0 = input points (B, N, 3), then each level's centroids
    groups: list[torch.Tensor | None]  # per SA level: (B, M, k) indices into the previous level
    interpolation: list[tuple[torch.Tensor, torch.Tensor] | None]  # per FP step: dense <- sparse

    @classmethod
    @torch.no_grad()
    def build(cls, xyz: torch.Tensor, levels: list[LevelSpec]) -> "PointGeometry":
        positions, groups = [xyz], []
        for level in levels:
            previous = positions[-1]
            if level.centroids is None:
                positions.append(previous.mean(dim=1, keepdim=True))
                groups.append(None)
                continue
            centre_index = farthest_point_sample(previous, level.centroids)
            centres = previous.gather(1, centre_index.unsqueeze(-1).expand(-1, -1, 3))
            groups.append(ball_query(previous, centres, level.radius, level.neighbours))
            positions.append(centres)
        interpolation = [
            None if positions[i + 1].shape[1] == 1 else three_nn(positions[i], positions[i + 1])
            for i in range(len(levels))
        ]
        return cls(positions, groups, interpolation)


def shared_mlp(widths: list[int], dims: int, final_activation: bool = True) -> nn.Sequential:
    """1x1 convolutions with batch norm and ReLU; ``dims`` is 1 (per point) or 2 (per group)."""
    conv, norm = (nn.Conv1d, nn.BatchNorm1d) if dims == 1 else (nn.Conv2d, nn.BatchNorm2d)
    layers: list[nn.Module] = []
    for index, (width_in, width_out) in enumerate(zip(widths[:-1], widths[1:])):
        last = index == len(widths) - 2
        if last and not final_activation:
            layers.append(conv(width_in, width_out, 1))
        else:
            layers += [conv(width_in, width_out, 1, bias=False), norm(width_out), nn.ReLU(inplace=True)]
    return nn.Sequential(*layers)


class SetAbstraction(nn.Module):
    """Group neighbours (relative xyz + features), shared MLP, max-pool over each group."""

    def __init__(self, level: LevelSpec, in_channels: int):
        super().__init__()
        self.level = level
        self.mlp = shared_mlp([in_channels + 3, *level.widths], dims=2)

    def forward(self, geometry: PointGeometry, depth: int, features: torch.Tensor) -> torch.Tensor:
        xyz, centres = geometry.xyz[depth], geometry.xyz[depth + 1]
        points = xyz.transpose(1, 2)  # (B, 3, N)
        group = geometry.groups[depth]
        if group is None:  # group everything around the mean
            grouped = torch.cat([points - centres.transpose(1, 2), features], dim=1).unsqueeze(-1)
        else:
            relative = gather(points, group) - centres.transpose(1, 2).unsqueeze(-1)
            grouped = torch.cat([relative, gather(features, group)], dim=1)  # (B, 3 + C, M, k)
        return self.mlp(grouped).max(dim=-1).values


class FeaturePropagation(nn.Module):
    """Interpolate sparse features onto the denser level (3-NN), concatenate skip features, MLP."""

    def __init__(self, in_channels: int, widths: tuple[int, ...]):
        super().__init__()
        self.mlp = shared_mlp([in_channels, *widths], dims=1)

    def forward(
        self, interpolation: tuple[torch.Tensor, torch.Tensor] | None, sparse: torch.Tensor, skip: torch.Tensor
    ) -> torch.Tensor:
        if interpolation is None:  # a single global feature: broadcast it
            dense = sparse.expand(-1, -1, skip.shape[-1])
        else:
            index, weight = interpolation
            dense = (gather(sparse, index) * weight.unsqueeze(1)).sum(-1)
        return self.mlp(torch.cat([dense, skip], dim=1))
