"""The gripper travels with the weights (issue #12): the service serves the gripper a weights file
was trained for and refuses a configured one that differs."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

from model.geometry.gripper import DEFAULT_GRIPPER_PATH, GripperGeometry, gripper_from_metadata, load_gripper
from model.net.checkpoint import load_network, read_metadata, save_weights
from service.core import GraspService, Settings

ROOT = Path(__file__).resolve().parents[2]


def _weights_for(gripper: GripperGeometry, source: Path, target: Path) -> Path:
    metadata = read_metadata(source)
    metadata.pop("network_config")
    save_weights(target, load_network(source), {**metadata, "gripper": gripper.as_dict()})
    return target


def test_grippers_load_by_name_or_path_and_unknown_ones_are_named():
    assert load_gripper("graspnet") == load_gripper() == load_gripper(DEFAULT_GRIPPER_PATH)
    with pytest.raises(ValueError, match="neither one of \\['graspnet'"):
        load_gripper("robotiq-3f")
    assert gripper_from_metadata({}) == load_gripper()  # files from before the gripper was recorded


def test_the_service_serves_the_gripper_recorded_in_its_weights(weights, tmp_path):
    narrow = dataclasses.replace(load_gripper(), name="narrow", max_width=0.06)
    service = GraspService(Settings(weights=_weights_for(narrow, weights, tmp_path / "narrow.safetensors")))
    try:
        assert service.gripper == narrow and service.model_info.gripper["max_width"] == 0.06
        assert service.planner.gripper == narrow
    finally:
        service.close()


@pytest.mark.parametrize("configured, problem", [("graspnet", "is not the gripper"), ("robotiq-3f", "neither one of")])
def test_a_configured_gripper_that_differs_stops_the_start_with_one_line(weights, tmp_path, configured, problem):
    narrow = dataclasses.replace(load_gripper(), name="narrow", max_width=0.06)
    path = _weights_for(narrow, weights, tmp_path / "narrow.safetensors")
    environment = {"SSCL_WEIGHTS": str(path), "SSCL_GRIPPER": configured, "SSCL_PORT": "0", "PATH": "/usr/bin:/bin"}
    result = subprocess.run([sys.executable, "-m", "service"], env=environment, capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and problem in lines[0], result.stderr


def test_the_matching_gripper_may_be_configured(weights):
    service = GraspService(Settings(weights=weights, gripper="graspnet"))
    try:
        assert service.gripper == load_gripper("graspnet")
    finally:
        service.close()
