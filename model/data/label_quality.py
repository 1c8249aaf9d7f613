"""How learnable a view's labels are: the figures of docs/DATA.md's "Label quality" table.

* ``mask_agreement``: on object points, the share whose graspable label equals the majority label
  of their 8 nearest neighbours. A speckled mask (low agreement) is one that no smooth classifier
  can reach high precision on.
* ``neighbour_approach_deg`` / ``neighbour_closing_deg``: for pairs of graspable points of the same
  object 5-10 mm apart, the smallest angle between any candidate of one and any candidate of the
  other (closing sign-free), median over pairs. Large values mean the regression target jumps
  between neighbouring points. ``primary_*``: the same between the two points' primary grasps,
  the single label that the paper's loss regresses.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from model.data.labels import PointLabels

NEIGHBOURS = 8
PAIR_RANGE = (0.005, 0.010)
MAX_PAIRS = 4000


def mask_agreement(points: np.ndarray, labels: PointLabels) -> float:
    objects = np.flatnonzero(labels.instance > 0)
    if len(objects) <= NEIGHBOURS:
        return float("nan")
    _, neighbours = cKDTree(points[objects]).query(points[objects], k=NEIGHBOURS + 1)
    votes = labels.graspable[objects][neighbours[:, 1:]].mean(axis=1)
    majority = votes > 0.5
    return float(np.mean(majority == labels.graspable[objects]))


def _candidate_vectors(labels: PointLabels, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P, K, 3) approach and closing of each point's candidates, and the (P, K) validity mask."""
    rows = labels.candidates[points]
    valid = rows >= 0
    safe = np.where(valid, rows, 0)
    return labels.table.approach[safe], labels.table.closing[safe], valid


def neighbour_differences(points: np.ndarray, labels: PointLabels, rng: np.random.Generator) -> tuple[float, ...]:
    """Median (approach, closing) difference in degrees between the nearest candidates of nearby
    points, then between their primary grasps."""
    graspable = np.flatnonzero(labels.graspable)
    tree = cKDTree(points[graspable])
    pairs = tree.query_pairs(PAIR_RANGE[1], output_type="ndarray")
    if len(pairs) == 0:
        return (float("nan"),) * 4
    first, second = graspable[pairs[:, 0]], graspable[pairs[:, 1]]
    distance = np.linalg.norm(points[first] - points[second], axis=1)
    keep = (distance >= PAIR_RANGE[0]) & (labels.instance[first] == labels.instance[second])
    first, second = first[keep], second[keep]
    if len(first) > MAX_PAIRS:
        chosen = rng.choice(len(first), MAX_PAIRS, replace=False)
        first, second = first[chosen], second[chosen]
    if len(first) == 0:
        return (float("nan"),) * 4
    approach_a, closing_a, valid_a = _candidate_vectors(labels, first)
    approach_b, closing_b, valid_b = _candidate_vectors(labels, second)
    both = valid_a[:, :, None] & valid_b[:, None, :]
    approach_cos = np.where(both, np.einsum("pkc,plc->pkl", approach_a, approach_b), -1.0)
    closing_cos = np.where(both, np.abs(np.einsum("pkc,plc->pkl", closing_a, closing_b)), 0.0)
    nearest = (approach_cos.reshape(len(first), -1).max(axis=1), closing_cos.reshape(len(first), -1).max(axis=1))
    primary = (approach_cos[:, 0, 0], closing_cos[:, 0, 0])
    return tuple(float(np.median(np.degrees(np.arccos(np.clip(c, -1, 1))))) for c in (*nearest, *primary))


def label_quality(points: np.ndarray, labels: PointLabels, seed: int = 0) -> dict[str, float]:
    """The label-quality figures of one view."""
    approach, closing, primary_approach, primary_closing = neighbour_differences(points, labels, np.random.default_rng(seed))
    counts = (labels.candidates[labels.graspable] >= 0).sum(axis=1)
    return {
        "mask_agreement": mask_agreement(points, labels),
        "neighbour_approach_deg": approach,
        "neighbour_closing_deg": closing,
        "primary_approach_deg": primary_approach,
        "primary_closing_deg": primary_closing,
        "graspable_share_of_object_points": float(labels.graspable[labels.instance > 0].mean()),
        "candidates_median": float(np.median(counts)) if len(counts) else float("nan"),
        "candidates_p90": float(np.percentile(counts, 90)) if len(counts) else float("nan"),
        "table_rows": float(len(labels.table.score)),
    }
