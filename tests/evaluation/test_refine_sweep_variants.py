"""Every refine_sweep variant names real planner options and means what its name says."""

from dataclasses import fields

import pytest

from model.evaluation.refine_sweep import VARIANTS
from model.pipeline.planner import PlannerOptions


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_variant_builds_planner_options(name):
    _, planner_options = VARIANTS[name]
    assert set(planner_options) <= {field.name for field in fields(PlannerOptions)}
    PlannerOptions(**planner_options)


def test_foreground_variants_set_the_threshold_and_keep_the_served_rank():
    config, planner_options = VARIANTS["foreground0.3"]
    assert planner_options["foreground_threshold"] == 0.3
    assert planner_options["instance_confidence_power"] == VARIANTS["confidence10"][1]["instance_confidence_power"]
    assert config == VARIANTS["confidence10"][0]
    assert "foreground_threshold" not in VARIANTS["confidence10"][1]
