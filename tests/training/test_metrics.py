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
