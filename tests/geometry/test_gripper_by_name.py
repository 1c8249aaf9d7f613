"""Grippers by name: every CLI that makes or uses labels takes ``--gripper``, and the name reaches the labels."""

import pytest
import yaml

from model.geometry.gripper import GRIPPER_DIR, gripper_names, load_gripper


def _narrow_gripper(tmp_path):
    values = {**load_gripper().as_dict(), "name": "narrow", "max_width": 0.04}
    path = tmp_path / "narrow.yaml"
    path.write_text(yaml.safe_dump(values))
    return path


def test_the_named_grippers_are_the_yaml_files_of_their_folder():
    assert "graspnet" in gripper_names()
    assert sorted(path.stem for path in GRIPPER_DIR.glob("*.yaml")) == gripper_names()


@pytest.mark.parametrize(
    "command",
    [
        ["model.data", "generate", "--split", "seen", "--scenes", "1", "--out", "unused"],
        ["model.evaluation", "--small"],
        ["model.evaluation.world_figures", "--out", "unused"],
        ["model.evaluation.refine_sweep", "--out", "unused"],
        ["tools.robot.arm_experiment"],
    ],
)
def test_an_unknown_gripper_is_refused_by_name_before_anything_runs(command, capsys):
    import importlib

    main = importlib.import_module(command[0] + ("" if command[0].count(".") > 1 else ".__main__")).main
    with pytest.raises(SystemExit) as exit_info:
        main([*command[1:], "--gripper", "robotiq-3f"])
    assert exit_info.value.code == 2
    error = capsys.readouterr().err
    assert "--gripper" in error and f"'robotiq-3f' is neither one of {gripper_names()}" in error


def test_training_refuses_an_unknown_gripper(capsys):
    from model.training.train import main

    with pytest.raises(SystemExit) as exit_info:
        main(["--config", "model/config/smoke_train.yaml", "--gripper", "robotiq-3f"])
    assert exit_info.value.code == 2
    assert "robotiq-3f" in capsys.readouterr().err


def test_labels_are_made_for_the_gripper_named_on_the_command_line(tmp_path):
    """A 4 cm gripper gets no annotated grasp wider than 4 cm, and its cache folder is its own."""
    from model.data.annotate import AnnotationCache
    from model.data.objects import get_object

    narrow, default = load_gripper(_narrow_gripper(tmp_path)), load_gripper()
    spec = get_object("blob000")
    wide_grasps = AnnotationCache(tmp_path / "cache", default).get(spec)
    narrow_cache = AnnotationCache(tmp_path / "cache", narrow)
    narrow_grasps = narrow_cache.get(spec)
    assert len(narrow_grasps) and narrow_grasps.widths.max() <= 0.04
    assert wide_grasps.widths.max() > 0.04
    assert narrow_cache.directory.name.startswith("narrow-")
