"""Depth-sensor models: what a real camera does to a perfect depth image. One named function each,
looked up in ``SENSORS`` by the world configuration.

Each takes the ray-cast depth (metres, 0 = no surface) and what the renderer knows about every
pixel (``Surface``), and returns the measured depth, quantized to 1 mm, 0 where the sensor returns
nothing. Figures (checked on planes by tests/data/test_world.py):

* ``noiseless``: the depth as cast, quantized to 1 mm;
* ``realsense``: active stereo. sigma = 0.3 mm + 2.5 mm * z^2 (D435-like: subpixel error 0.08 px
  at a 50 mm baseline), half the pixels at depth edges dropped, the stereo shadow left of every
  foreground edge (the right imager cannot see there), dropout on dark and on specular surfaces
  seen head-on, grazing surfaces and 0.3 % random pixels missing;
* ``tof``: time of flight. sigma = 1 mm + 1 mm * z, flying pixels at depth edges (depths between
  the two surfaces), a multipath bias that pushes concave corners up to 4 mm farther, dropout only
  on very dark surfaces and grazing ones.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import uniform_filter

from model.geometry.camera import Intrinsics


@dataclass
class Surface:
    """Per-pixel facts of the rendered surface."""

    facing: np.ndarray  # (H, W) |cos| between the surface normal and the viewing ray
    luminance: np.ndarray  # (H, W) albedo luminance in 0..1
    specular: np.ndarray  # (H, W) bool: a shiny material


REALSENSE_BASELINE = 0.05  # metres between the two infrared imagers
EDGE_JUMP = 0.01  # neighbouring depths further apart than this make a depth edge


def quantize_mm(depth: np.ndarray) -> np.ndarray:
    return (np.round(np.maximum(depth, 0.0) * 1000.0) / 1000.0).astype(np.float32)


def depth_edges(depth: np.ndarray, jump: float = EDGE_JUMP) -> np.ndarray:
    """True at pixels with a 4-neighbour whose depth differs by more than ``jump`` (or is missing)."""
    edges = np.zeros(depth.shape, bool)
    step_x = np.abs(np.diff(depth, axis=1)) > jump
    step_y = np.abs(np.diff(depth, axis=0)) > jump
    edges[:, 1:] |= step_x
    edges[:, :-1] |= step_x
    edges[1:, :] |= step_y
    edges[:-1, :] |= step_y
    return edges


def stereo_shadow(depth: np.ndarray, focal: float, baseline: float = REALSENSE_BASELINE, max_shift: int = 96) -> np.ndarray:
    """Pixels hidden from the second imager (``baseline`` to the right): a surface point is shadowed
    when a nearer surface to its right covers it in the other view, i.e. where the disparity of a
    pixel s columns to the right exceeds the point's own by more than s."""
    hit = depth > 0
    disparity = np.where(hit, focal * baseline / np.where(hit, depth, 1.0), 0.0)
    shadow = np.zeros(depth.shape, bool)
    for shift in range(1, min(max_shift, depth.shape[1] - 1) + 1):
        # Columns are few and fixed (at most max_shift); each step is a whole-image operation.
        shadow[:, :-shift] |= disparity[:, shift:] - disparity[:, :-shift] > shift
    return shadow & hit


def noiseless(depth: np.ndarray, surface: Surface, intrinsics: Intrinsics, rng: np.random.Generator) -> np.ndarray:
    return quantize_mm(depth)


def realsense(depth: np.ndarray, surface: Surface, intrinsics: Intrinsics, rng: np.random.Generator) -> np.ndarray:
    hit = depth > 0
    measured = depth + rng.normal(0.0, 1.0, depth.shape) * (0.0003 + 0.0025 * depth**2)
    drop = depth_edges(depth) & (rng.random(depth.shape) < 0.5)
    drop |= stereo_shadow(depth, intrinsics.fx)
    drop |= (surface.luminance < 0.12) & (rng.random(depth.shape) < 0.7)
    drop |= surface.specular & (surface.facing > 0.95) & (rng.random(depth.shape) < 0.8)
    drop |= surface.facing < 0.1
    drop |= rng.random(depth.shape) < 0.003
    return np.where(hit & ~drop, quantize_mm(measured), 0.0).astype(np.float32)


def tof(depth: np.ndarray, surface: Surface, intrinsics: Intrinsics, rng: np.random.Generator) -> np.ndarray:
    hit = depth > 0
    # Multipath: light bounced off the neighbouring surface arrives late where the surface is concave.
    neighbourhood = uniform_filter(np.where(hit, depth, 0.0), 7) / np.maximum(uniform_filter(hit.astype(float), 7), 1e-6)
    edges = depth_edges(depth, 0.02)
    bias = np.where(edges, 0.0, np.clip(2.0 * (depth - neighbourhood), 0.0, 0.004))
    sigma = (0.001 + 0.001 * depth) * (1.0 + 2.0 * (1.0 - surface.luminance))
    measured = depth + bias + rng.normal(0.0, 1.0, depth.shape) * sigma
    # Flying pixels: an edge pixel integrates both surfaces and reports a depth between them.
    neighbours = np.stack([np.roll(depth, shift, axis) for shift in (-1, 1) for axis in (0, 1)])
    neighbours = np.where(neighbours > 0, neighbours, depth)
    low, high = np.minimum(neighbours.min(axis=0), depth), np.maximum(neighbours.max(axis=0), depth)
    flying = edges & hit & (rng.random(depth.shape) < 0.7)
    measured = np.where(flying, low + rng.uniform(0.1, 0.9, depth.shape) * (high - low), measured)
    drop = (surface.luminance < 0.05) | (surface.facing < 0.08)
    return np.where(hit & ~drop, quantize_mm(measured), 0.0).astype(np.float32)


SENSORS: dict[str, Callable[[np.ndarray, Surface, Intrinsics, np.random.Generator], np.ndarray]] = {
    "noiseless": noiseless,
    "realsense": realsense,
    "tof": tof,
}
