"""The SSCL model: geometry, network, pipeline, training, data engine and evaluation."""

from pathlib import Path

# The committed sample views (package data): the tests, the benchmark and the load test read them.
SAMPLE_VIEWS = Path(__file__).parent / "data" / "sample"
