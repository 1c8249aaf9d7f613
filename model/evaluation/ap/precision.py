"""GraspNet-1Billion's Precision@k and AP, from per-grasp labels.

A view's evaluated grasps are sorted by confidence; each has a label, the smallest friction
coefficient at which it force-closes (-1: collision, empty or never). Precision@k at friction mu is
the fraction of the first k grasps with 0 < label <= mu, divided by k even when fewer than k grasps
were proposed (as graspnetAPI's ``eval_scene`` does). AP is the mean over k = 1..50 and over mu.
"""

from __future__ import annotations

import numpy as np

FRICTIONS = np.array([0.2, 0.4, 0.6, 0.8, 1.0, 1.2])
TOP_K = 50


def precision_at_k(labels: np.ndarray, frictions: np.ndarray = FRICTIONS, top_k: int = TOP_K) -> np.ndarray:
    """(top_k, len(frictions)) precision of one view's confidence-sorted labels."""
    labels = np.asarray(labels, dtype=np.float64)[:top_k]
    success = (labels[:, None] > 0) & (labels[:, None] <= frictions[None, :] + 1e-9)
    hits = np.zeros((top_k, len(frictions)))
    hits[: len(labels)] = np.cumsum(success, axis=0)
    hits[len(labels) :] = hits[len(labels) - 1] if len(labels) else 0.0
    return hits / np.arange(1, top_k + 1)[:, None]


def summarize(precisions: list[np.ndarray]) -> dict[str, float]:
    """AP, AP_0.8 and AP_0.4 (in percent, as the paper reports them) over views."""
    if not precisions:
        return {"AP": float("nan"), "AP0.8": float("nan"), "AP0.4": float("nan"), "views": 0}
    stacked = np.stack(precisions)  # (views, k, mu)
    column = {float(mu): i for i, mu in enumerate(FRICTIONS)}
    return {
        "AP": 100 * float(stacked.mean()),
        "AP0.8": 100 * float(stacked[:, :, column[0.8]].mean()),
        "AP0.4": 100 * float(stacked[:, :, column[0.4]].mean()),
        "views": len(precisions),
    }
