"""The robot-side client is its own light distribution (issue #12): no torch, Open3D, fcl or
PyBullet on the robot, and no import of the server's packages."""

import shutil
import subprocess
import sys
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CLIENT_MODULES = (
    "clients.http",
    "clients.encoding",
    "clients.schemas",
    "clients.jaco2",
    "clients.jaco2.adapter",
    "clients.jaco2.kinematics",
    "clients.jaco2.rosbridge",
    "clients.jaco2.__main__",
)
HEAVY = ("torch", "open3d", "fcl", "pybullet", "trimesh", "model", "service")
PROBE = f"""
import sys
for name in {CLIENT_MODULES!r}:
    __import__(name)
loaded = sorted(name for name in {HEAVY!r} if name in sys.modules)
print(",".join(loaded))
"""


def test_the_client_modules_import_nothing_heavy_or_server_side():
    result = subprocess.run([sys.executable, "-c", PROBE], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "", f"the client pulled in {result.stdout.strip()}"


@pytest.mark.slow
def test_pip_install_of_the_client_into_a_fresh_venv_works_without_torch(tmp_path):
    source = tmp_path / "clients"
    shutil.copytree(ROOT / "clients", source, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    environment = tmp_path / "venv"
    venv.create(environment, with_pip=True)
    python = environment / "bin" / "python"
    install = subprocess.run([python, "-m", "pip", "install", "--quiet", str(source)], capture_output=True, text=True, timeout=600)
    assert install.returncode == 0, install.stderr[-2000:]
    probe = subprocess.run([python, "-c", PROBE], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.strip() == ""
    missing = subprocess.run([python, "-c", "import torch"], capture_output=True, text=True)
    assert missing.returncode != 0  # the fresh venv really has no torch: the imports above did not need it
