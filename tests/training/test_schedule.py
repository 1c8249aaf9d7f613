import math

import pytest

from model.training.schedule import StepSchedule, steps_for_budget


def test_warm_up_then_flat_then_cosine_to_the_floor():
    schedule = StepSchedule(lr=1e-3, planned_steps=1000, warmup_steps=100, decay_start=0.7, min_lr=1e-5)
    rates = [schedule.rate(step) for step in range(1200)]
    assert rates[0] == pytest.approx(1e-5) and rates[49] == pytest.approx(5e-4)
    assert all(a < b for a, b in zip(rates[:99], rates[1:100]))  # rising warm-up
    assert all(rate == 1e-3 for rate in rates[100:700])  # flat for most of the plan
    decay = rates[700:1000]
    assert all(a >= b for a, b in zip(decay, decay[1:]))  # monotone cosine
    assert rates[850] == pytest.approx(1e-5 + 0.5 * (1e-3 - 1e-5) * (1 + math.cos(math.pi * 150 / 299)))
    assert rates[999] == pytest.approx(1e-5) and rates[1199] == pytest.approx(1e-5)


def test_the_plan_not_the_epoch_defines_the_curve():
    short, long = StepSchedule(1e-3, 100, warmup_steps=10), StepSchedule(1e-3, 1000, warmup_steps=10)
    assert short.rate(60) == 1e-3 and short.rate(85) < 1e-3 and long.rate(850) < 1e-3
    assert short.rate(85) == pytest.approx(long.rate(850), rel=0.05)


def test_budget_and_bad_plans():
    assert steps_for_budget(25, 0.75) == 2000
    with pytest.raises(ValueError, match="planned_steps"):
        StepSchedule(1e-3, 0)
    with pytest.raises(ValueError, match="decay_start"):
        StepSchedule(1e-3, 10, decay_start=1.5)
