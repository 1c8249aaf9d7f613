"""The robot-side command under bad input, run as an operator runs it: a subprocess, one line on
stderr and a documented exit code, never a stack trace (without --verbose)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from clients.encoding import png_bytes
from clients.jaco2.__main__ import BAD_INPUT, NO_GRASP, REFUSED, ROBOT, UNREACHABLE
from tests.service.service_helpers import ServerThread, free_port

REPO = Path(__file__).resolve().parents[2]
CALIBRATION = "T_base_cam: [[1, 0, 0, 0.3], [0, -1, 0, -0.2], [0, 0, -1, 0.6], [0, 0, 0, 1]]\n"


@pytest.fixture(scope="module")
def files(tmp_path_factory, sample_paths):
    """The sample view as an operator's files: colour PNG, 16-bit depth PNG, intrinsics, calibration."""
    from model.data.views import load_view

    folder = tmp_path_factory.mktemp("operator")
    view = load_view(sample_paths[0])
    (folder / "c.png").write_bytes(png_bytes(view.color_image))
    (folder / "d.png").write_bytes(png_bytes(view.depth_image))
    k = view.intrinsics
    (folder / "k.json").write_text(json.dumps({"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy, "width": k.width, "height": k.height}))
    (folder / "calib.yaml").write_text(CALIBRATION)
    return folder


def run(files: Path, *extra: str, server: str | None = None, env: dict | None = None, replace: dict | None = None, rgbd: bool = True):
    """Run the command in a subprocess with the sample files, some of them replaced (``rgbd=False``:
    the calibration only, for a cloud input)."""
    paths = {"--color": files / "c.png", "--depth": files / "d.png", "--intrinsics": files / "k.json"} if rgbd else {}
    paths["--calib"] = files / "calib.yaml"
    paths.update(replace or {})
    argv = [sys.executable, "-m", "clients.jaco2", "--server", server or f"http://127.0.0.1:{free_port()}", "--num-points", "2048"]
    for flag, path in paths.items():
        argv += [flag, str(path)]
    environment = {k: v for k, v in os.environ.items() if k != "SSCL_API_TOKEN"} | (env or {})
    done = subprocess.run(argv + list(extra), cwd=REPO, capture_output=True, text=True, timeout=120, env=environment)
    return done.returncode, done.stdout, done.stderr


def assert_one_line(code: int, err: str, expected_code: int, *words: str) -> None:
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == expected_code, err
    assert "Traceback" not in err
    assert len(lines) == 1, lines
    for word in words:
        assert word in lines[0], lines[0]


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


def _png(folder: Path, name: str, array: np.ndarray) -> Path:
    path = folder / name
    Image.fromarray(array).save(path)
    return path


def test_bad_files_each_get_one_line_naming_the_file_and_field(files, tmp_path):
    h, w = np.asarray(Image.open(files / "d.png")).shape
    cases = [
        ({"--calib": tmp_path / "missing.yaml"}, (), ["calibration", "missing.yaml", "no such file"]),
        ({"--calib": _write(tmp_path, "short.yaml", "T_base_cam: [1, 2]\n")}, (), ["T_base_cam", "4x4"]),
        (
            {"--calib": _write(tmp_path, "mirror.yaml", "T_base_cam: [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n")},
            (),
            ["determinant -1"],
        ),
        (
            {"--calib": _write(tmp_path, "row.yaml", "T_base_cam: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]\n")},
            (),
            ["last row"],
        ),
        ({"--calib": _write(tmp_path, "bad.yaml", "T_base_cam: [[1, 0\n")}, (), ["calibration", "not valid YAML"]),
        (
            {"--calib": _write(tmp_path, "hand.yaml", "T_tool_cam: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n")},
            (),
            ["--tool-pose"],
        ),
        ({"--intrinsics": tmp_path / "nope.json"}, (), ["intrinsics", "no such file"]),
        ({"--intrinsics": _write(tmp_path, "k1.json", "{fx: 1}")}, (), ["intrinsics", "not valid JSON"]),
        (
            {"--intrinsics": _write(tmp_path, "k2.json", json.dumps({"fx": 600, "fy": 600, "cx": 320, "cy": 240, "width": 640}))},
            (),
            ["intrinsics", "height"],
        ),
        (
            {
                "--intrinsics": _write(
                    tmp_path, "k3.json", json.dumps({"fx": 600, "fy": 600, "cx": 160, "cy": 120, "width": 320, "height": 240})
                )
            },
            (),
            ["depth", "intrinsics say 320x240"],
        ),
        ({"--color": tmp_path / "none.png"}, (), ["colour", "no such file"]),
        ({"--color": _write(tmp_path, "text.png", "not an image")}, (), ["colour", "not an image"]),
        ({"--color": _png(tmp_path, "small.png", np.zeros((10, 10, 3), np.uint8))}, (), ["colour", "is 10x10"]),
        ({"--depth": _png(tmp_path, "d8.png", np.zeros((h, w), np.uint8))}, (), ["depth", "8-bit", "millimetres"]),
        ({"--depth": _png(tmp_path, "drgb.png", np.zeros((h, w, 3), np.uint8))}, (), ["depth", "colour (RGB)"]),
        ({}, ("--tool-pose", str(_write(tmp_path, "pose.json", json.dumps({"position": [0, 0]})))), ["tool pose", "theta_xyz"]),
        (
            {},
            ("--hand", str(_write(tmp_path, "h1.yaml", "name: x\nstroke: 0.1\ntool_offset: 0.05\n"))),
            ["hand", "missing hand fields", "closed_turns"],
        ),
        (
            {},
            ("--hand", str(_write(tmp_path, "h2.yaml", "name: x\nstroke: 5\ntool_offset: 0.05\nclosed_turns: 6800\n"))),
            ["hand", "stroke"],
        ),
        ({}, ("--hand", "kg9"), ["hand", "kg9"]),
        ({}, ("--config", str(_write(tmp_path, "a.yaml", "robt: j2n6s300\n"))), ["config", "unknown adapter fields", "robt"]),
        ({}, ("--config", str(_write(tmp_path, "b.yaml", "robot: j9\n"))), ["config", "robot must be one of"]),
        ({}, ("--config", str(tmp_path / "none.yaml")), ["config", "no such file"]),
        ({}, ("--rosbridge", "http://robot:9090"), ["--rosbridge", "ws://"]),
        ({}, ("--num-points", "5"), ["--num-points"]),
    ]
    for replace, extra, words in cases:
        code, out, err = run(files, *extra, replace=replace, server="http://127.0.0.1:9")
        assert_one_line(code, err, BAD_INPUT, *words)
        assert out == ""
    code, _, err = run(files, "--verbose", replace=cases[0][0])
    assert code == BAD_INPUT and "Traceback" in err  # the stack only on request


def test_a_depth_image_in_the_wrong_scale_is_warned_about(files, tmp_path):
    depth = np.asarray(Image.open(files / "d.png")).astype(np.uint16) // 100  # decimetres read as millimetres
    code, _, err = run(files, replace={"--depth": _png(tmp_path, "dm.png", depth)})
    assert code == UNREACHABLE and "warning: depth" in err and "check the depth scale" in err


def test_an_unreachable_service(files):
    code, out, err = run(files)
    assert_one_line(code, err, UNREACHABLE, "service http://127.0.0.1:", "cannot reach", "make serve")
    assert out == ""
    code, _, err = run(files, server="not-a-url")
    assert_one_line(code, err, BAD_INPUT, "--server")


@pytest.fixture(scope="module")
def server(weights):
    from service.app import create_app
    from service.core import Settings

    with ServerThread(create_app(Settings(weights=weights, api_token="s3cret"))) as url:
        yield url


def test_a_token_protected_service(files, server):
    code, _, err = run(files, server=server)
    assert_one_line(code, err, REFUSED, "the service needs a token", "--token")
    code, _, err = run(files, "--token", "wrong", server=server)
    assert_one_line(code, err, REFUSED, "the service needs a token")


def test_a_422_from_the_service_names_its_field(files, server, tmp_path):
    empty = np.zeros(np.asarray(Image.open(files / "d.png")).shape, np.uint16)  # no valid pixel: the service refuses
    code, _, err = run(files, server=server, env={"SSCL_API_TOKEN": "s3cret"}, replace={"--depth": _png(tmp_path, "empty.png", empty)})
    assert_one_line(code, err, REFUSED, "HTTP 422", "depth")


def test_no_grasp_passing_the_checks_gives_the_counts_per_reason(files, server, tmp_path):
    # A workspace that holds nothing: every proposed grasp is rejected, with its reason counted.
    config = _write(tmp_path, "tiny.yaml", "workspace_lower: [5, 5, 5]\nworkspace_upper: [5.1, 5.1, 5.1]\n")
    code, out, err = run(files, "--config", str(config), "--json", server=server, env={"SSCL_API_TOKEN": "s3cret"})
    assert_one_line(code, err, NO_GRASP, "no grasp passed the safety checks")
    result = json.loads(out)
    assert result["plan"] is None and result["proposed"] >= 0
    if result["proposed"]:
        assert result["rejected"] == {"outside the workspace": result["proposed"]} and "outside the workspace" in err


def test_a_rosbridge_address_with_nothing_listening(files, server):
    port = free_port()
    code, out, err = run(
        files, "--rosbridge", f"ws://127.0.0.1:{port}", "--robot-timeout", "2", server=server, env={"SSCL_API_TOKEN": "s3cret"}
    )
    assert_one_line(code, err, ROBOT, f"rosbridge ws://127.0.0.1:{port}", "unreachable")
    assert out == ""


def test_json_output_of_a_plan(files, server):
    """With the service's grasps and the default checks, a plan (or the reasons there is none) as one object."""
    code, out, err = run(files, "--json", server=server, env={"SSCL_API_TOKEN": "s3cret"})
    assert code in (0, NO_GRASP), err
    result = json.loads(out)
    assert {"scene_id", "proposed", "rejected", "grasp", "plan"} <= set(result)
    if code == 0:
        assert [step["name"] for step in result["plan"]["steps"]] == ["open", "pregrasp", "grasp", "close", "lift", "retreat"]
        assert result["grasp"]["score"] > 0 and result["executed"] == []


def _cloud_message(sample_paths) -> dict:
    """The sample view's points as the PointCloud2 dict rosbridge delivers (data in base64)."""
    from model.data.views import load_view
    from tests.service.test_pointcloud2 import message, rosbridge_json

    view = load_view(sample_paths[0])
    return json.loads(rosbridge_json(message(view.points, view.colors)))


def test_the_camera_pointcloud2_from_rosbridge_is_planned_on(files, server, sample_paths):
    from tests.clients.rosbridge_peer import RosbridgePeer

    topic = "/camera/depth/color/points"
    with RosbridgePeer(clouds={topic: _cloud_message(sample_paths)}) as peer:
        url = f"ws://127.0.0.1:{peer.port}"
        code, out, err = run(
            files, "--cloud-topic", topic, "--camera-rosbridge", url, "--json", server=server, env={"SSCL_API_TOKEN": "s3cret"}, rgbd=False
        )
        assert code in (0, NO_GRASP), err
        assert json.loads(out)["proposed"] >= 0
        assert any(op.get("op") == "subscribe" and op.get("topic") == topic for op in peer.operations)
        code, _, err = run(
            files, "--cloud-topic", "/nothing/here", "--camera-rosbridge", url, "--robot-timeout", "2", server=server, rgbd=False
        )
        assert_one_line(code, err, ROBOT, "no PointCloud2 on /nothing/here")


def test_a_cloud_file_goes_in_the_format_its_suffix_or_flag_names(files, server, sample_paths, tmp_path):
    scan = _write(tmp_path, "scan.json", json.dumps(_cloud_message(sample_paths)))
    code, out, err = run(files, "--cloud", str(scan), "--json", server=server, env={"SSCL_API_TOKEN": "s3cret"}, rgbd=False)
    assert code in (0, NO_GRASP), err
    odd = _write(tmp_path, "scan.xyz", "1 2 3")
    code, _, err = run(files, "--cloud", str(odd), server=server, rgbd=False)
    assert_one_line(code, err, BAD_INPUT, "scan.xyz", "--cloud-format")
    code, _, err = run(files, "--cloud", str(odd), "--cloud-format", "ply", server=server, env={"SSCL_API_TOKEN": "s3cret"}, rgbd=False)
    assert_one_line(code, err, REFUSED, "HTTP 422", "points")


@pytest.mark.parametrize(
    "extra,words",
    [
        (["--cloud", "scan.ply", "--pixel", "3,4"], "--pixel"),
        (["--cloud-topic", "/points"], "--camera-rosbridge"),
        ([], "missing --color, --depth, --intrinsics"),
    ],
)
def test_cloud_and_rgbd_inputs_are_checked_before_any_request(files, extra, words):
    code, _, err = run(files, *extra, rgbd=False)
    assert_one_line(code, err, BAD_INPUT, words)
    code, _, err = run(files, "--cloud", "scan.ply")  # with the RGB-D files too
    assert_one_line(code, err, BAD_INPUT, "--color is for RGB-D input")
