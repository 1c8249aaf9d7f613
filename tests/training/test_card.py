"""The model card's recalibration of committed weights: the tensors stay, the operating point is
measured again and stored, and the card says so."""

import json
import shutil

import torch

from model import SAMPLE_VIEWS
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network, read_metadata
from model.net.network import NetworkConfig
from model.training.card import main


def test_recalibrating_weights_stores_the_foreground_threshold_and_keeps_the_tensors(tmp_path):
    weights = tmp_path / "sscl.safetensors"
    shutil.copy(BUNDLED_WEIGHTS, weights)
    (tmp_path / "MODEL_CARD.md").write_text("# card\n- Operating point (stored in the weights, used by the planner): old.\n- kept line\n")
    assert main(["--recalibrate", str(weights), "--val", str(SAMPLE_VIEWS), "--val-views", "1"]) == 0
    point = read_metadata(weights)["operating_point"]
    assert 0.5 <= point["foreground_threshold"] <= 0.95 and 0 < point["graspable_threshold"] < 1
    recalibrated, bundled = read_metadata(weights), read_metadata(BUNDLED_WEIGHTS)
    # The same network: a field added to NetworkConfig since the weights were made is written out at its default.
    assert NetworkConfig.from_dict(recalibrated.pop("network_config")) == NetworkConfig.from_dict(bundled.pop("network_config"))
    assert {key: value for key, value in recalibrated.items() if key != "operating_point"} == {
        key: value for key, value in bundled.items() if key != "operating_point"
    }
    for a, b in zip(load_network(weights).state_dict().values(), load_network(BUNDLED_WEIGHTS).state_dict().values()):
        assert torch.equal(a, b)
    card = (tmp_path / "MODEL_CARD.md").read_text()
    assert f"object probability > {point['foreground_threshold']}" in card and "--recalibrate" in card and "- kept line" in card
    figures = json.loads((tmp_path / "validation.json").read_text())
    assert figures["20000"]["foreground_threshold_most_accurate"] == point["foreground_threshold"]


def test_a_foreground_threshold_chosen_by_ap_is_stored_and_named_in_the_card(tmp_path):
    weights = tmp_path / "sscl.safetensors"
    shutil.copy(BUNDLED_WEIGHTS, weights)
    (tmp_path / "MODEL_CARD.md").write_text("- Operating point (stored in the weights, used by the planner): old.\n")
    args = ["--recalibrate", str(weights), "--val", str(SAMPLE_VIEWS), "--val-views", "1", "--foreground-threshold", "0.9"]
    assert main(args) == 0
    assert read_metadata(weights)["operating_point"]["foreground_threshold"] == 0.9
    card = (tmp_path / "MODEL_CARD.md").read_text()
    assert "object probability > 0.9 (chosen by validation AP" in card and "--foreground-threshold 0.9" in card


def test_a_foreground_threshold_outside_zero_one_is_refused_by_name(tmp_path, capsys):
    try:
        main(["--recalibrate", str(BUNDLED_WEIGHTS), "--foreground-threshold", "1.5"])
    except SystemExit as stop:
        assert stop.code == 2
    else:
        raise AssertionError("a threshold of 1.5 was accepted")
    assert "--foreground-threshold must lie in (0, 1), got 1.5" in capsys.readouterr().err


def test_an_interpolated_weights_file_is_bundled_with_a_card_that_says_how_it_was_made(tmp_path):
    from model.training.interpolate import main as interpolate

    mixed = tmp_path / "mid" / "sscl.safetensors"
    assert interpolate(["--start", str(BUNDLED_WEIGHTS), "--end", str(BUNDLED_WEIGHTS), "--alpha", "0.5", "--out", str(mixed)]) == 0
    out = tmp_path / "card"
    out.mkdir()
    (out / "loss_curve.png").write_bytes(b"a curve of other weights")
    args = ["--weights", str(mixed), "--val", str(SAMPLE_VIEWS), "--val-views", "1", "--out", str(out), "--foreground-threshold", "0.9"]
    assert main(args) == 0
    bundled = read_metadata(out / "sscl.safetensors")
    assert bundled["interpolation"]["alpha"] == 0.5 and bundled["operating_point"]["foreground_threshold"] == 0.9
    card = (out / "MODEL_CARD.md").read_text()
    assert "Made without training: 0.5 of the way from" in card
    assert f"python -m model.training.interpolate --start {BUNDLED_WEIGHTS} --end {BUNDLED_WEIGHTS} --alpha 0.5 --out {mixed}" in card
    assert f"--weights {mixed} --val {SAMPLE_VIEWS} --val-views 1 --out {out} --foreground-threshold 0.9" in card
    assert not (out / "loss_curve.png").exists() and "loss curve" not in card
    assert set(json.loads((out / "validation.json").read_text())) == {"20000", "4096"}


def test_bundling_a_missing_weights_file_is_refused_by_name(tmp_path, capsys):
    try:
        main(["--weights", str(tmp_path / "none.safetensors"), "--out", str(tmp_path / "card")])
    except SystemExit as stop:
        assert stop.code == 2
    else:
        raise AssertionError("a missing weights file was accepted")
    assert f"--weights: {tmp_path / 'none.safetensors'} is not a file" in capsys.readouterr().err
