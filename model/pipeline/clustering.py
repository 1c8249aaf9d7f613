"""Instance grouping: mean shift on the 16-D instance embeddings, optionally beside the points'
coordinates (``instance_space``).

scikit-learn's ``MeanShift`` (flat kernel) is the reference; at 10,000+ points it takes seconds.
``mean_shift`` follows the same algorithm on a random subsample, all seeds at once in torch:

1. shift every seed to the mean of the subsample points within ``bandwidth`` until none moves;
2. rank the converged modes by how many points lie within ``bandwidth``, drop modes supported by
   under ``min_support`` of the sample, and drop any mode within ``bandwidth`` of a better one
   (scikit-learn's de-duplication);
3. label every point with its nearest mode.
"""

from __future__ import annotations

import numpy as np
import torch

# The served grouping, which the model card's ARI measures too (model.training.metrics).
BANDWIDTH = 1.0
SPATIAL_WEIGHT = 0.0  # per metre; 0: the embeddings alone


@torch.no_grad()
def mean_shift(
    embeddings: np.ndarray | torch.Tensor,
    bandwidth: float = 1.0,
    max_samples: int = 1000,
    max_seeds: int = 120,
    max_iterations: int = 25,
    min_support: float = 0.01,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Cluster labels (N,) in 0..K-1 and modes (K, D) of ``embeddings`` (N, D)."""
    points = torch.as_tensor(embeddings, dtype=torch.float32)
    count = len(points)
    if count == 0:
        return np.zeros(0, dtype=np.int64), np.zeros((0, points.shape[1]), dtype=np.float32)
    generator = torch.Generator().manual_seed(seed)
    sample = points[torch.randperm(count, generator=generator)[:max_samples]]
    modes = sample[torch.randperm(len(sample), generator=generator)[:max_seeds]].clone()
    for _ in range(max_iterations):
        within = (torch.cdist(modes, sample) <= bandwidth).float()  # (seeds, samples)
        shifted = within @ sample / within.sum(1, keepdim=True).clamp(min=1.0)
        moved = torch.linalg.norm(shifted - modes, dim=1).max()
        modes = shifted
        if moved < 1e-3 * bandwidth:
            break
    support = (torch.cdist(modes, sample) <= bandwidth).sum(1)
    # Seeds stranded between clusters keep a handful of points; they are not modes.
    order = torch.argsort(support, descending=True, stable=True)
    order = order[support[order] >= max(min_support * len(sample), 1)]
    modes = modes[order]
    close = torch.cdist(modes, modes) <= bandwidth
    keep = torch.ones(len(modes), dtype=torch.bool)
    for index in range(len(modes)):  # at most max_seeds modes: a short loop over modes, not points
        if keep[index]:
            suppressed = close[index].clone()
            suppressed[: index + 1] = False
            keep &= ~suppressed
    modes = modes[keep]
    if len(modes) == 0:  # no seed kept any support (e.g. non-finite embeddings): one cluster, not a crash
        return np.zeros(count, dtype=np.int64), torch.nan_to_num(points).mean(0, keepdim=True).numpy()
    labels = torch.cdist(points, modes).argmin(1)
    return labels.numpy().astype(np.int64), modes.numpy()


def instance_space(embeddings: np.ndarray, points: np.ndarray, spatial_weight: float) -> np.ndarray:
    """The space that mean shift groups instances in: the embeddings (N, D), and where
    ``spatial_weight`` > 0 the points' coordinates (N, 3, metres) times it beside them. Two objects
    the embedding places close are then apart when they are apart in space (at weight 10, 10 cm
    counts as one embedding unit); the embedding still separates touching objects."""
    if not np.isfinite(spatial_weight) or spatial_weight < 0:
        raise ValueError(f"spatial_weight must be finite and >= 0, got {spatial_weight}")
    embeddings = np.asarray(embeddings, dtype=np.float32)
    if spatial_weight == 0:
        return embeddings
    return np.hstack([embeddings, np.float32(spatial_weight) * np.asarray(points, dtype=np.float32)])
