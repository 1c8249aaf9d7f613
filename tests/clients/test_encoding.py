"""The client's image encodings: PNG at the fast zlib level stays lossless for 16-bit depth and RGB."""

import io

import numpy as np
from PIL import Image

from clients.encoding import png_bytes


def test_png_round_trips_depth_and_colour_exactly():
    rng = np.random.default_rng(0)
    depth = rng.integers(0, 65535, (72, 128), dtype=np.uint16)
    colour = rng.integers(0, 255, (72, 128, 3), dtype=np.uint8)
    for image in (depth, colour):
        decoded = np.asarray(Image.open(io.BytesIO(png_bytes(image))))
        assert decoded.dtype == image.dtype and np.array_equal(decoded, image)
