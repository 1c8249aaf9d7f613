"""The SSCL model: geometry, network, pipeline, training, data engine and evaluation."""

from pathlib import Path

# The committed sample views (package data): the tests, the benchmark and the load test read them.
SAMPLE_VIEWS = Path(__file__).parent / "data" / "sample"
# Two views at a real camera's 1280 x 720 for the benchmark (python -m model.data sample --resolution 1280x720 --views 2).
SAMPLE_VIEWS_1280X720 = Path(__file__).parent / "data" / "sample_1280x720"
