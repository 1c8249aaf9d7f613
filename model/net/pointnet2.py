"""PointNet++ building blocks in pure PyTorch: no compiled extension, CPU or CUDA alike.

The point operations (farthest-point sampling, ball query, 3-NN interpolation weights) depend only
on the geometry, so ``PointGeometry.build`` computes them once per forward pass, without autograd,
and every decoder reuses them. The learned layers (``SetAbstraction``, ``FeaturePropagation``) only
gather and transform features.

Ball query keeps the first ``k`` points inside the radius in index order, as the reference CUDA op
does. Clouds from a depth image come in raster order, where "the first k" would be the top rows
of each ball, so ``PointGeometry.build`` scans the input in a fixed pseudo-random order: the
neighbourhoods are then a uniform sample of each ball whatever order the caller's points are in
(and the farthest-point sampling starts at a random point). Rows with fewer than ``k`` points
repeat their first (the centroid itself is always inside).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import fpsample
import numpy as np
import torch
from scipy.spatial import cKDTree
from torch import nn

from model.geometry.pointcloud import tree_workers

warnings.filterwarnings("ignore", message="Sparse CSR tensor support is in beta state")

FPS_TREE_HEIGHT = 5  # the k-d line tree's height: 5 was the fastest tried (3-9) on the 20,000-point sample, 6 % of the loop's time


@torch.no_grad()
def farthest_point_sample(xyz: torch.Tensor, count: int) -> torch.Tensor:
    """(B, N, 3) -> (B, count) indices of farthest-point samples, sorted.

    On the CPU each cloud goes through fpsample's bucket sampler on a k-d line tree (QuickFPS), from
    index 0: a farthest-point sample of the same coverage as the plain O(N x count) loop's at about
    a tenth of its time, though often not the same points (the card's figures moved less than a
    different neighbourhood sample moves them; docs/lab/2026-12-16-inference-speed.md). On CUDA
    the torch loop, from index 0, is fast enough.
    """
    batch, points, _ = xyz.shape
    if count >= points:
        return torch.arange(points, device=xyz.device).expand(batch, points).contiguous()
    if xyz.device.type == "cpu":
        chosen = [
            np.sort(fpsample.bucket_fps_kdline_sampling(cloud, count, h=FPS_TREE_HEIGHT, start_idx=0)) for cloud in xyz.float().numpy()
        ]
        return torch.from_numpy(np.stack(chosen).astype(np.int64))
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
def ball_query(xyz: torch.Tensor, centres: torch.Tensor, radius: float, k: int, chunk: int = 512) -> torch.Tensor:
    """Indices (B, M, k) of the first k points of ``xyz`` (B, N, 3) within ``radius`` of each centre.

    Points are scanned in index blocks of ``chunk``, and only the centres still short of k go on to
    the next block: in a randomly ordered cloud most centres fill up in the first blocks, so the
    full M x N distance matrix is never built.
    """
    groups = torch.full(centres.shape[:2] + (k,), -1, dtype=torch.long, device=xyz.device)
    for batch_index in range(xyz.shape[0]):
        points, found = xyz[batch_index], torch.zeros(centres.shape[1], dtype=torch.long, device=xyz.device)
        active = torch.arange(centres.shape[1], device=xyz.device)
        for start in range(0, points.shape[0], chunk):
            if len(active) == 0:
                break
            stop = start + chunk
            inside = torch.cdist(centres[batch_index, active], points[start:stop]) < radius
            slot = inside.cumsum(-1) - 1 + found[active, None]
            row, column = (inside & (slot < k)).nonzero(as_tuple=True)
            groups[batch_index, active[row], slot[row, column]] = column + start
            found[active] = torch.clamp(found[active] + inside.sum(-1), max=k)
            active = active[found[active] < k]
    first = groups[..., :1].clamp(min=0)
    return torch.where(groups < 0, first.expand_as(groups), groups)


@torch.no_grad()
def three_nn(dense: torch.Tensor, sparse: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Indices (B, N, 3) of the 3 nearest ``sparse`` points of each ``dense`` point, and
    inverse-distance weights (B, N, 3) that sum to 1. A k-d tree (scipy) on the CPU."""
    k = min(3, sparse.shape[1])
    if dense.device.type == "cpu":
        results = [cKDTree(s).query(d, k=k, workers=tree_workers(len(d))) for d, s in zip(dense.numpy(), sparse.numpy())]
        distance = torch.from_numpy(np.stack([r[0] for r in results]).reshape(dense.shape[0], -1, k)).float()
        index = torch.from_numpy(np.stack([r[1] for r in results]).reshape(dense.shape[0], -1, k)).long()
    else:
        distance, index = torch.cdist(dense, sparse).topk(k, dim=-1, largest=False)
    weight = 1.0 / (distance + 1e-8)
    return index, weight / weight.sum(-1, keepdim=True)


def gather(features: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """Channels-last features (B, N, C) at ``index`` (B, ...) -> (B, ..., C)."""
    batch = torch.arange(features.shape[0], device=features.device).view(-1, *([1] * (index.dim() - 1)))
    return features[batch, index]


def interpolate(sparse: torch.Tensor, index: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """Weighted sum of rows: sparse (M, C), index and weight (R, k) -> (R, C).

    As a CSR matrix product: about 5x faster on the CPU than gathering (R, k, C) and summing, and
    differentiable with respect to ``sparse``. In float32 whatever ``sparse``'s dtype (MKL's sparse
    product has no bfloat16 kernel), returned in that dtype.
    """
    rows, k = index.shape
    matrix = torch.sparse_csr_tensor(
        torch.arange(0, rows * k + 1, k, device=index.device),
        index.reshape(-1),
        weight.reshape(-1).float(),
        size=(rows, sparse.shape[0]),
        check_invariants=False,  # built right here: row pointers are exact, indices in range
    )
    return torch.sparse.mm(matrix, sparse.float()).to(sparse.dtype)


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
    # per level below the top: (B * N_level, 3) indices into the flattened (B * N_level+1) level
    # above, and their weights; None where the level above is the single global point.
    interpolation: list[tuple[torch.Tensor, torch.Tensor] | None]

    @classmethod
    @torch.no_grad()
    def build(cls, xyz: torch.Tensor, levels: list[LevelSpec], seed: int = 0) -> PointGeometry:
        """Geometry of ``xyz`` (B, N, 3); ``seed`` fixes the scan order of the input points, so
        the same cloud always gives the same geometry."""
        generator = torch.Generator().manual_seed(seed)
        scan = torch.stack([torch.randperm(xyz.shape[1], generator=generator) for _ in range(xyz.shape[0])]).to(xyz.device)
        positions, groups = [xyz], []
        for depth, level in enumerate(levels):
            previous = positions[-1]
            if level.centroids is None:
                positions.append(previous.mean(dim=1, keepdim=True))
                groups.append(None)
                continue
            # The input level is scanned in the shuffled order; indices are mapped back to the caller's.
            order = scan if depth == 0 else None
            scanned = previous if order is None else previous.gather(1, order.unsqueeze(-1).expand(-1, -1, 3))
            centre_index = farthest_point_sample(scanned, level.centroids)
            centres = scanned.gather(1, centre_index.unsqueeze(-1).expand(-1, -1, 3))
            group = ball_query(scanned, centres, level.radius, level.neighbours)
            groups.append(group if order is None else order.gather(1, group.reshape(len(group), -1)).reshape(group.shape))
            positions.append(centres)
        interpolation = []
        for dense, sparse in zip(positions[:-1], positions[1:]):
            if sparse.shape[1] == 1:
                interpolation.append(None)
                continue
            index, weight = three_nn(dense, sparse)
            offset = (torch.arange(dense.shape[0], device=dense.device) * sparse.shape[1]).view(-1, 1, 1)
            interpolation.append(((index + offset).reshape(-1, index.shape[-1]), weight.reshape(-1, weight.shape[-1])))
        return cls(positions, groups, interpolation)


class PointMLP(nn.Sequential):
    """Shared per-point MLP on channels-last features (..., C): linear layers with batch norm and
    ReLU (the last layer bare when ``final_activation`` is False). Linear on (points, C) is the
    faster layout for these matrix products on the CPU. Each linear layer computes in its weights'
    dtype and the MLP returns its input's, so a network whose layers alone are cast
    (``set_precision``) keeps float32 geometry and outputs."""

    def __init__(self, widths: list[int], final_activation: bool = True):
        layers: list[nn.Module] = []
        for index, (width_in, width_out) in enumerate(zip(widths[:-1], widths[1:])):
            if index == len(widths) - 2 and not final_activation:
                layers.append(nn.Linear(width_in, width_out))
            else:
                layers += [nn.Linear(width_in, width_out, bias=False), nn.BatchNorm1d(width_out), nn.ReLU(inplace=True)]
        super().__init__(*layers)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        shape = features.shape
        out = self._layers(features.reshape(-1, shape[-1]), list(self))
        return out.to(features.dtype).reshape(*shape[:-1], out.shape[-1])

    @staticmethod
    def _layers(out: torch.Tensor, layers: list[nn.Module]) -> torch.Tensor:
        for layer in layers:
            out = layer(out.to(layer.weight.dtype) if isinstance(layer, nn.Linear) else out)
        return out

    def split_first(self, moved: torch.Tensor, moved_to, kept: torch.Tensor, kept_first: bool = False) -> torch.Tensor:
        """The MLP of ``cat([moved_to(moved), kept], -1)`` (``cat([kept, moved_to(moved)], -1)``
        with ``kept_first``) for a linear ``moved_to`` (a gather or an interpolation), with its
        first layer applied to ``moved`` before ``moved_to``: the same sums (up to float rounding)
        at the fewer rows of ``moved``, and no concatenated copy. ``moved`` (M, C), ``kept`` (R, C2)
        -> (R, C'), in ``kept``'s dtype."""
        first, width, returned = self[0], moved.shape[-1], kept.dtype
        moved, kept = moved.to(first.weight.dtype), kept.to(first.weight.dtype)
        moved_columns, kept_columns = (slice(-width, None), slice(0, -width)) if kept_first else (slice(0, width), slice(width, None))
        # The bias goes with the moved part: a gather keeps it, and interpolation weights sum to 1.
        projected = (
            moved @ first.weight[:, moved_columns].T
            if first.bias is None
            else torch.addmm(first.bias, moved, first.weight[:, moved_columns].T)
        )
        out = moved_to(projected).addmm_(kept, first.weight[:, kept_columns].T)
        return self._layers(out, list(self)[1:]).to(returned)


class SetAbstraction(nn.Module):
    """Group neighbours (relative xyz + features), shared MLP, max-pool over each group."""

    def __init__(self, level: LevelSpec, in_channels: int):
        super().__init__()
        self.level = level
        self.mlp = PointMLP([in_channels + 3, *level.widths])

    def forward(self, geometry: PointGeometry, depth: int, features: torch.Tensor) -> torch.Tensor:
        """Features (B, N, C) of level ``depth`` -> (B, M, C') of the next level."""
        xyz, centres = geometry.xyz[depth], geometry.xyz[depth + 1]
        group = geometry.groups[depth]
        if group is None:  # group everything around the mean
            grouped = torch.cat([xyz - centres, features], dim=-1).unsqueeze(1)  # (B, 1, N, 3 + C)
            return self.mlp(grouped).max(dim=2).values
        relative = gather(xyz, group) - centres.unsqueeze(2)  # (B, M, k, 3)
        # Each point's features are projected once, not once per ball that holds it (k times).
        width = self.mlp[0].out_features
        out = self.mlp.split_first(
            features.reshape(-1, features.shape[-1]),
            lambda projected: gather(projected.reshape(*features.shape[:2], width), group).reshape(-1, width),
            relative.reshape(-1, 3),
            kept_first=True,
        )
        return out.reshape(*group.shape, -1).max(dim=2).values


class FeaturePropagation(nn.Module):
    """Interpolate sparse features onto the denser level (3-NN), concatenate skip features, MLP."""

    def __init__(self, in_channels: int, widths: tuple[int, ...]):
        super().__init__()
        self.mlp = PointMLP([in_channels, *widths])

    def forward(
        self,
        interpolation: tuple[torch.Tensor, torch.Tensor] | None,
        sparse: torch.Tensor,
        skip: torch.Tensor,
        rows: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """sparse (B, M, C), skip (B, N, C2) -> (B, N, C'); or, given flat ``rows`` into B * N,
        only those points -> (R, C')."""
        batch, count = skip.shape[:2]
        skip_rows = skip.reshape(batch * count, -1)
        if rows is None:
            rows = torch.arange(batch * count, device=skip.device)
        if interpolation is None:  # a single global feature per cloud: broadcast it
            spread = lambda projected: projected[torch.div(rows, count, rounding_mode="floor")]  # noqa: E731
        else:
            index, weight = interpolation
            spread = lambda projected: interpolate(projected, index[rows], weight[rows])  # noqa: E731
        # The sparse features are projected by the first layer at the M sparse points, then
        # interpolated: the same sums as interpolating first, at far fewer rows than the R dense ones.
        return self.mlp.split_first(sparse.reshape(-1, sparse.shape[-1]), spread, skip_rows[rows])
