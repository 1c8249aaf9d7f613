"""Pinhole intrinsics, projection and back-projection in the camera optical frame.

Pixel (u, v) has u along image columns (camera x, right) and v along rows (camera y, down);
z is the depth along the optical axis, in metres.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        for name in ("fx", "fy"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"intrinsics.{name} must be a positive focal length in pixels, got {value}")
        for name in ("width", "height"):
            value = getattr(self, name)
            if int(value) != value or value <= 0:
                raise ValueError(f"intrinsics.{name} must be a positive whole number of pixels, got {value}")
        for name in ("cx", "cy"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"intrinsics.{name} must be finite")

    @property
    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_array(cls, values: np.ndarray) -> Intrinsics:
        """From the stored [fx, fy, cx, cy, width, height] vector."""
        fx, fy, cx, cy, width, height = (float(v) for v in values)
        return cls(fx, fy, cx, cy, int(width), int(height))

    def to_array(self) -> np.ndarray:
        return np.array([self.fx, self.fy, self.cx, self.cy, self.width, self.height], dtype=np.float64)


# Depth cameras as a robot carries them, depth aligned to the colour stream (nominal factory-like values;
# docs/DATA.md lists them). "random" draws a pinhole of 50-90 degrees horizontal field of view.
CAMERA_MODELS = {
    "d435_1280x720": Intrinsics(922.5, 922.5, 640.0, 360.0, 1280, 720),
    "d435_640x480": Intrinsics(615.0, 615.0, 320.0, 240.0, 640, 480),
    "d415_1280x720": Intrinsics(935.0, 935.0, 640.0, 360.0, 1280, 720),
    "d415_640x480": Intrinsics(605.0, 605.0, 320.0, 240.0, 640, 480),
    "azure_kinect_nfov": Intrinsics(504.0, 504.0, 320.0, 288.0, 640, 576),
    "random": Intrinsics(600.0, 600.0, 320.0, 240.0, 640, 480),  # placeholder: drawn by sample_camera_intrinsics
}
RANDOM_FOV_DEG = (50.0, 90.0)
D435_NOMINAL = {(640, 480): CAMERA_MODELS["d435_640x480"], (1280, 720): CAMERA_MODELS["d435_1280x720"]}


def _jittered(nominal: Intrinsics, rng: np.random.Generator) -> Intrinsics:
    """One unit of a camera model: focal +-3 %, aspect +-0.5 %, principal point +-2 %."""
    focal = nominal.fx * rng.uniform(0.97, 1.03)
    return Intrinsics(
        fx=focal,
        fy=focal * rng.uniform(0.995, 1.005),
        cx=nominal.cx * rng.uniform(0.98, 1.02),
        cy=nominal.cy * rng.uniform(0.98, 1.02),
        width=nominal.width,
        height=nominal.height,
    )


def sample_d435_intrinsics(rng: np.random.Generator, resolution: tuple[int, int] = (640, 480)) -> Intrinsics:
    """Intrinsics drawn around a D435 at ``resolution`` (the classic world's camera)."""
    return _jittered(D435_NOMINAL[tuple(resolution)], rng)


def sample_camera_intrinsics(rng: np.random.Generator, model: str) -> Intrinsics:
    """Intrinsics of one unit of camera ``model``; for "random", a field of view in RANDOM_FOV_DEG
    at 640x480 or 1280x720."""
    if model not in CAMERA_MODELS:
        raise ValueError(f"camera: unknown model {model!r}; choose from {sorted(CAMERA_MODELS)}")
    if model == "random":
        width, height = ((640, 480), (1280, 720))[rng.integers(2)]
        focal = width / 2 / np.tan(np.radians(rng.uniform(*RANDOM_FOV_DEG)) / 2)
        return Intrinsics(focal, focal, width / 2, height / 2, width, height)
    return _jittered(CAMERA_MODELS[model], rng)


def pixel_grid(intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) arrays of pixel column and row coordinates."""
    return np.meshgrid(np.arange(intrinsics.width, dtype=np.float64), np.arange(intrinsics.height, dtype=np.float64))


def backproject(depth: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
    """(H, W) depth in metres -> (H, W, 3) points in the camera frame (zero depth gives the origin)."""
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(f"depth is {depth.shape[1]}x{depth.shape[0]} but intrinsics say {intrinsics.width}x{intrinsics.height}")
    return backproject_pixels(depth.reshape(-1), np.arange(depth.size), intrinsics).reshape(*depth.shape, 3)


def backproject_pixels(depths: np.ndarray, pixels: np.ndarray, intrinsics: Intrinsics, dtype=np.float64) -> np.ndarray:
    """(N, 3) camera-frame points of the flat pixel indices ``pixels`` (row * width + col) at their
    ``depths`` in metres: only the pixels asked for are computed, in float64, and stored as
    ``dtype`` (each column written in place: a stack and a cast took 3x as long at 1280 x 720)."""
    rows, cols = np.divmod(pixels, intrinsics.width)
    z = np.asarray(depths, np.float64)
    points = np.empty((len(z), 3), dtype)
    points[:, 0] = (cols - intrinsics.cx) * z / intrinsics.fx
    points[:, 1] = (rows - intrinsics.cy) * z / intrinsics.fy
    points[:, 2] = z
    return points


def project(points: np.ndarray, intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) camera-frame points -> (N, 2) pixel coordinates (u, v) and (N,) depths."""
    z = points[:, 2]
    safe_z = np.where(np.abs(z) < 1e-12, 1e-12, z)
    u = intrinsics.fx * points[:, 0] / safe_z + intrinsics.cx
    v = intrinsics.fy * points[:, 1] / safe_z + intrinsics.cy
    return np.stack([u, v], axis=-1), z
