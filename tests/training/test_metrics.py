import numpy as np
import pytest

from model.training.metrics import ValidationMetrics, angle_degrees


def test_precision_at_recall_picks_the_strictest_threshold_that_reaches_it():
    metrics = ValidationMetrics()
    metrics.graspable_labels = [np.array([True, True, False, False])]
    metrics.graspable_probabilities = [np.array([0.9, 0.4, 0.6, 0.1])]
    assert metrics.precision_at_recall(0.5) == pytest.approx(1.0)
    assert metrics.precision_at_recall(1.0) == pytest.approx(2 / 3)


def test_closing_error_ignores_the_sign_and_approach_error_does_not():
    target = np.array([[1.0, 0.0, 0.0]])
    assert angle_degrees(target, -target, symmetric=True)[0] == pytest.approx(0.0)
    assert angle_degrees(target, -target, symmetric=False)[0] == pytest.approx(180.0)
    assert angle_degrees(target, np.array([[1.0, 1.0, 0.0]]), symmetric=False)[0] == pytest.approx(45.0)


def test_the_normal_rule_is_measured_against_the_candidates():
    """On a tilted plane whose good grasps approach against its normal, the normal rule is exact
    and the camera ray is not; the network's figure is measured beside both."""
    rng = np.random.default_rng(0)
    normal = np.array([0.0, -np.sin(0.6), -np.cos(0.6)])  # faces the camera, tilted 34 deg
    tangent = np.cross(normal, [1.0, 0.0, 0.0])
    tangent /= np.linalg.norm(tangent)
    grid = rng.uniform(-0.1, 0.1, (4000, 2))
    xyz = (np.array([0.0, 0.0, 0.6]) + grid[:, :1] * np.array([1.0, 0, 0]) + grid[:, 1:] * tangent).astype(np.float32)
    count = len(xyz)
    approach = np.tile(-normal, (count, 1)).astype(np.float32)
    closing = np.tile([1.0, 0.0, 0.0], (count, 1)).astype(np.float32)
    labels = {
        "xyz": xyz,
        "graspable": np.ones(count, bool),
        "approach": approach,
        "closing": closing,
        "width": np.full(count, 0.05, np.float32),
        "depth": np.zeros(count, np.float32),
        "collision": np.zeros(count, bool),
        "cand_approach": approach[:, None],
        "cand_closing": closing[:, None],
        "cand_valid": np.ones((count, 1), bool),
    }
    outputs = {
        "graspable_logits": np.tile([0.0, 1.0], (count, 1)),
        "approach": np.tile([0.0, 0.0, 1.0], (count, 1)),
        "closing": closing,
        "width": np.full(count, 0.05),
        "depth": np.zeros(count),
    }
    metrics = ValidationMetrics()
    metrics._add_view(outputs, labels)
    figures = metrics.summary()
    assert figures["baseline_normal_approach_error_nearest_median_deg"] < 1.0
    assert figures["baseline_approach_error_nearest_median_deg"] > 20.0
    assert abs(figures["approach_error_nearest_median_deg"] - np.degrees(0.6)) < 0.5


def test_the_validation_table_sets_each_figure_beside_its_trivial_predictors_and_target():
    from model.training.metrics import validation_table

    figures = {
        density: {"instance_ari": 0.9, "approach_error_nearest_median_deg": 17.0 + offset,
                  "baseline_approach_error_nearest_median_deg": 33.0, "baseline_normal_approach_error_nearest_median_deg": 17.5}
        for density, offset in ((20000, 0.0), (4096, 1.0))
    }  # fmt: skip
    header, rule, *rows = validation_table(figures)
    assert header.count("|") == rule.count("|") == 9  # figure, 2 densities x (network, trivial, normal rule), target
    approach = next(row for row in rows if row.startswith("| approach_error_nearest_median_deg |"))
    assert approach.split(" | ")[1:7] == ["17.000", "18.000", "33.000", "33.000", "17.500", "17.500"]
    assert "15 below the camera ray" in approach
    assert not any(row.startswith("| baseline_") for row in rows)  # the baselines are columns, not rows


def test_the_foreground_threshold_is_the_most_accurate_one_on_the_views():
    """Background points at object probability 0.8 and objects at 0.97: 0.5 calls all of them
    object; the most accurate threshold of the grid (0.8 <= t < 0.97) keeps the objects alone."""
    metrics = ValidationMetrics()
    probability = np.array([0.8] * 90 + [0.97] * 10)
    metrics.object_probabilities.append(probability)
    metrics.object_labels.append(np.arange(100) >= 90)
    figures = metrics.foreground_figures()
    assert figures["foreground_threshold_most_accurate"] == 0.8
    assert figures["background_as_object_at_0.5"] == 1.0 and figures["background_as_object_at_threshold"] == 0.0
    assert figures["object_recall_at_threshold"] == 1.0
    assert ValidationMetrics().foreground_figures() == {}
