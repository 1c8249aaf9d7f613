"""Per-point validation figures of the network, against view labels.

Angles are in degrees, lengths in millimetres. v_C errors use |cos|, since a closing direction and
its negation are the same jaw line.

Each grasp figure comes three ways: against the primary label (the paper's single grasp), against
the nearest candidate (the one of the point's candidates whose approach + closing error is
smallest: the network may predict any good grasp), and, beside them, what trivial predictors get
on the same points: approach along the camera ray through the point, closing along the camera x
axis made orthogonal to that approach, width = the training mean; and, for the nearest-candidate
angles, a stronger rule: approach against the estimated surface normal, closing by the same rule.
"""

from __future__ import annotations

import numpy as np
import torch
from sklearn.metrics import adjusted_rand_score, precision_recall_curve

from model.geometry.pointcloud import NORMAL_FEATURES, estimate_normals
from model.pipeline.clustering import BANDWIDTH, SPATIAL_WEIGHT, instance_space, mean_shift

TARGETS = {
    "graspable_precision_at_recall_0.5": ">= 0.6",
    "approach_error_nearest_median_deg": "<= 25, and 15 below the camera ray",
    "closing_error_nearest_median_deg": "<= 25",
    "collision_accuracy": ">= 0.8",
    "instance_ari": ">= 0.95",
}
# Each network figure and the trivial predictor's figure on the same points (model.training.metrics).
BASELINES = {
    "approach_error_nearest_median_deg": "baseline_approach_error_nearest_median_deg",
    "closing_error_nearest_median_deg": "baseline_closing_error_nearest_median_deg",
    "approach_error_median_deg": "baseline_approach_error_median_deg",
    "closing_error_median_deg": "baseline_closing_error_median_deg",
    "width_error_mean_mm": "baseline_width_error_mean_mm",
}
# The stronger rule beside it: approach against the estimated surface normal.
NORMAL_BASELINES = {
    "approach_error_nearest_median_deg": "baseline_normal_approach_error_nearest_median_deg",
    "closing_error_nearest_median_deg": "baseline_normal_closing_error_nearest_median_deg",
}


FOREGROUND_THRESHOLDS = np.round(np.arange(0.5, 0.96, 0.05), 2)  # the grid the card chooses the foreground threshold on


def angle_degrees(target: np.ndarray, predicted: np.ndarray, symmetric: bool) -> np.ndarray:
    unit = predicted / np.maximum(np.linalg.norm(predicted, axis=-1, keepdims=True), 1e-9)
    cosine = np.sum(target * unit, axis=-1)
    if symmetric:
        cosine = np.abs(cosine)
    return np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))


def rule_closing(approach: np.ndarray) -> np.ndarray:
    """The trivial jaw line: the camera x axis made orthogonal to each unit approach."""
    closing = np.array([1.0, 0.0, 0.0]) - approach[:, :1] * approach
    return closing / np.maximum(np.linalg.norm(closing, axis=1, keepdims=True), 1e-9)


def trivial_grasp_axes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The trivial predictor: approach along the camera ray, closing by ``rule_closing``."""
    approach = points / np.maximum(np.linalg.norm(points, axis=1, keepdims=True), 1e-9)
    return approach, rule_closing(approach)


def nearest_candidate_errors(
    candidates_approach: np.ndarray, candidates_closing: np.ndarray, valid: np.ndarray, approach: np.ndarray, closing: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Approach and closing errors (degrees) against each point's nearest valid candidate:
    candidates (G, K, 3) with validity (G, K), predictions (G, 3)."""
    approach_error = angle_degrees(candidates_approach, approach[:, None], False)
    closing_error = angle_degrees(candidates_closing, closing[:, None], True)
    nearest = np.where(valid, approach_error + closing_error, np.inf).argmin(axis=1)[:, None]
    return np.take_along_axis(approach_error, nearest, 1)[:, 0], np.take_along_axis(closing_error, nearest, 1)[:, 0]


def instance_rand_index(embedding: np.ndarray, points: np.ndarray, instance: np.ndarray, bandwidth: float, spatial_weight: float) -> float:
    """Adjusted Rand index of mean shift's grouping of the object points (``instance`` > 0) against
    their instance labels (one view)."""
    objects = instance > 0
    clusters, _ = mean_shift(instance_space(embedding[objects], points[objects], spatial_weight), bandwidth)
    return float(adjusted_rand_score(instance[objects], clusters))


class ValidationMetrics:
    """Accumulates per-view predictions; ``summary()`` gives the figures of the model card."""

    def __init__(self, bandwidth: float = BANDWIDTH, baseline_width: float = 0.05, spatial_weight: float = SPATIAL_WEIGHT):
        self.bandwidth = bandwidth
        self.spatial_weight = spatial_weight
        self.baseline_width = baseline_width
        self.errors: dict[str, list[np.ndarray]] = {}
        self.true_positive = self.false_positive = self.false_negative = 0
        self.approach_errors: list[np.ndarray] = []
        self.closing_errors: list[np.ndarray] = []
        self.width_errors: list[np.ndarray] = []
        self.depth_errors: list[np.ndarray] = []
        self.collision_correct: list[np.ndarray] = []
        self.semantic_correct: list[np.ndarray] = []
        self.rand_indices: list[float] = []
        self.graspable_probabilities: list[np.ndarray] = []
        self.graspable_labels: list[np.ndarray] = []
        self.object_probabilities: list[np.ndarray] = []
        self.object_labels: list[np.ndarray] = []

    @torch.no_grad()
    def add(self, outputs: dict[str, torch.Tensor], batch: dict[str, torch.Tensor]) -> None:
        for index in range(batch["xyz"].shape[0]):
            self._add_view({k: v[index].cpu().numpy() for k, v in outputs.items()}, {k: v[index].cpu().numpy() for k, v in batch.items()})

    def _add_view(self, out: dict[str, np.ndarray], labels: dict[str, np.ndarray]) -> None:
        graspable = labels["graspable"].astype(bool)
        predicted = out["graspable_logits"][:, 1] > out["graspable_logits"][:, 0]
        logits = out["graspable_logits"]
        self.graspable_probabilities.append(1.0 / (1.0 + np.exp(logits[:, 0] - logits[:, 1])))
        self.graspable_labels.append(graspable)
        self.true_positive += int(np.sum(predicted & graspable))
        self.false_positive += int(np.sum(predicted & ~graspable))
        self.false_negative += int(np.sum(~predicted & graspable))
        if graspable.any():
            self.approach_errors.append(angle_degrees(labels["approach"][graspable], out["approach"][graspable], False))
            self.closing_errors.append(angle_degrees(labels["closing"][graspable], out["closing"][graspable], True))
            self.width_errors.append(1000 * np.abs(out["width"][graspable] - labels["width"][graspable]))
            self._add_candidate_errors(out, labels, graspable)
            self.depth_errors.append(1000 * np.abs(out["depth"][graspable] - labels["depth"][graspable]))
            if "collision_free_logits" in out:
                free = out["collision_free_logits"][:, 1] > out["collision_free_logits"][:, 0]
                self.collision_correct.append(free[graspable] == ~labels["collision"][graspable].astype(bool))
        if "embedding" in out:
            self.semantic_correct.append((out["semantic_logits"][:, 1] > out["semantic_logits"][:, 0]) == (labels["semantic"] > 0))
            self.object_probabilities.append(1.0 / (1.0 + np.exp(out["semantic_logits"][:, 0] - out["semantic_logits"][:, 1])))
            self.object_labels.append(labels["semantic"] > 0)
            if (labels["instance"] > 0).sum() > 1:
                self.rand_indices.append(
                    instance_rand_index(out["embedding"], labels["xyz"], labels["instance"], self.bandwidth, self.spatial_weight)
                )

    def _record(self, name: str, values: np.ndarray) -> None:
        self.errors.setdefault(name, []).append(values)

    def _add_candidate_errors(self, out: dict[str, np.ndarray], labels: dict[str, np.ndarray], graspable: np.ndarray) -> None:
        """Nearest-candidate errors of the network and of the trivial predictor, primary-label
        errors of the trivial predictor, and the width baseline."""
        ray_approach, ray_closing = trivial_grasp_axes(labels["xyz"][graspable])
        self._record("baseline_approach_error_median_deg", angle_degrees(labels["approach"][graspable], ray_approach, False))
        self._record("baseline_closing_error_median_deg", angle_degrees(labels["closing"][graspable], ray_closing, True))
        self._record("baseline_width_error_mean_mm", 1000 * np.abs(self.baseline_width - labels["width"][graspable]))
        if "cand_valid" not in labels:
            return
        candidates = labels["cand_approach"][graspable], labels["cand_closing"][graspable], labels["cand_valid"][graspable]
        approach, closing = nearest_candidate_errors(*candidates, out["approach"][graspable], out["closing"][graspable])
        self._record("approach_error_nearest_median_deg", approach)
        self._record("closing_error_nearest_median_deg", closing)
        approach, closing = nearest_candidate_errors(*candidates, ray_approach, ray_closing)
        self._record("baseline_approach_error_nearest_median_deg", approach)
        self._record("baseline_closing_error_nearest_median_deg", closing)
        # The stronger rule: approach into the surface, against its estimated normal (the network's
        # own normal features where it has them, else estimated here on the whole cloud).
        features = labels.get("features")
        has_normals = features is not None and features.shape[1] >= NORMAL_FEATURES.stop
        normals = features[:, NORMAL_FEATURES] if has_normals else estimate_normals(labels["xyz"])
        inward = -normals[graspable]
        approach, closing = nearest_candidate_errors(*candidates, inward, rule_closing(inward))
        self._record("baseline_normal_approach_error_nearest_median_deg", approach)
        self._record("baseline_normal_closing_error_nearest_median_deg", closing)

    def precision_at_recall(self, recall: float) -> float:
        """Best precision among the probability thresholds that still reach ``recall``."""
        return self._operating_point(recall)[0]

    def threshold_at_recall(self, recall: float) -> float:
        """The graspable-probability threshold of ``precision_at_recall``: the planner's operating point."""
        return self._operating_point(recall)[1]

    def _operating_point(self, recall: float) -> tuple[float, float]:
        if not self.graspable_labels:
            return float("nan"), float("nan")
        labels = np.concatenate(self.graspable_labels)
        if not labels.any():
            return float("nan"), float("nan")
        precision, achieved, thresholds = precision_recall_curve(labels, np.concatenate(self.graspable_probabilities))
        # precision[i] and achieved[i] belong to thresholds[i]; the last pair (recall 0) has none.
        reaching = np.flatnonzero(achieved[:-1] >= recall)
        best = reaching[np.argmax(precision[reaching])]
        return float(precision[best]), float(thresholds[best])

    def foreground_figures(self) -> dict[str, float]:
        """The object-probability threshold of the most accurate foreground on these views (the
        planner's ``foreground_threshold``; the semantic head's prior is the training sampler's,
        about one object point in two), and at 0.5 and at it: the share of background points
        labelled object and of object points kept."""
        if not self.object_probabilities:
            return {}
        probability, is_object = np.concatenate(self.object_probabilities), np.concatenate(self.object_labels)
        accuracy = [np.mean((probability > t) == is_object) for t in FOREGROUND_THRESHOLDS]
        chosen = float(FOREGROUND_THRESHOLDS[int(np.argmax(accuracy))])
        figures = {"foreground_threshold_most_accurate": chosen}
        for label, threshold in (("0.5", 0.5), ("threshold", chosen)):
            foreground = probability > threshold
            figures[f"background_as_object_at_{label}"] = float(np.mean(foreground[~is_object])) if (~is_object).any() else float("nan")
            figures[f"object_recall_at_{label}"] = float(np.mean(foreground[is_object])) if is_object.any() else float("nan")
        return figures

    def summary(self) -> dict[str, float]:
        def median(chunks):
            return float(np.median(np.concatenate(chunks))) if chunks else float("nan")

        def mean(chunks):
            return float(np.mean(np.concatenate(chunks))) if chunks else float("nan")

        predicted = self.true_positive + self.false_positive
        actual = self.true_positive + self.false_negative
        return {
            "graspable_precision": self.true_positive / predicted if predicted else float("nan"),
            "graspable_recall": self.true_positive / actual if actual else float("nan"),
            "graspable_precision_at_recall_0.5": self.precision_at_recall(0.5),
            "graspable_threshold_at_recall_0.5": self.threshold_at_recall(0.5),
            "graspable_precision_at_recall_0.9": self.precision_at_recall(0.9),
            "graspable_threshold_at_recall_0.9": self.threshold_at_recall(0.9),
            "approach_error_median_deg": median(self.approach_errors),
            "approach_error_mean_deg": mean(self.approach_errors),
            "closing_error_median_deg": median(self.closing_errors),
            "closing_error_mean_deg": mean(self.closing_errors),
            "width_error_mean_mm": mean(self.width_errors),
            "depth_error_mean_mm": mean(self.depth_errors),
            "collision_accuracy": mean(self.collision_correct),
            "semantic_accuracy": mean(self.semantic_correct),
            "instance_ari": float(np.mean(self.rand_indices)) if self.rand_indices else float("nan"),
            **self.foreground_figures(),
            **{name: (mean if name.endswith("_mean_mm") else median)(chunks) for name, chunks in sorted(self.errors.items())},
        }


def validation_table(figures: dict[int, dict[str, float]]) -> list[str]:
    """Markdown rows of a validation run (``validate`` at each point density): each figure at every
    density, the trivial predictors' beside it, the target."""

    def columns(template: str) -> str:
        return " | ".join(template.format(f"{density:,}") for density in figures)

    def cells(name: str, baselines: dict[str, str]) -> str:
        return " | ".join(f"{f[baselines[name]]:.3f}" if name in baselines and baselines[name] in f else "" for f in figures.values())

    lines = [
        f"| figure | {columns('{} points')} | {columns('trivial, {}')} | {columns('normal rule, {}')} | target |",
        "|---|" + "---|" * (3 * len(figures) + 1),
    ]
    shown = [name for name in next(iter(figures.values())) if not name.startswith("baseline_")]
    for name in shown:
        values = " | ".join(f"{f[name]:.3f}" for f in figures.values())
        lines.append(f"| {name} | {values} | {cells(name, BASELINES)} | {cells(name, NORMAL_BASELINES)} | {TARGETS.get(name, '')} |")
    return lines
