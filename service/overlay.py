"""The colour image with each final grasp drawn as its projected gripper outline."""

from __future__ import annotations

import colorsys
import io

import numpy as np
from PIL import Image, ImageDraw

from model.geometry.boxes import box_corners
from model.geometry.camera import Intrinsics, project
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry

# Box edges as pairs of corner indices; corners are ordered by the (x, y, z) sign bits.
EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]


def instance_color(instance: int) -> tuple[int, int, int]:
    red, green, blue = colorsys.hsv_to_rgb((instance * 0.618034) % 1.0, 0.9, 1.0)
    return int(255 * red), int(255 * green), int(255 * blue)


def draw_grasps(color: np.ndarray, intrinsics: Intrinsics, grasps: GraspSet, gripper: GripperGeometry) -> bytes:
    """PNG bytes: ``color`` with the fingers and palm of every grasp projected, coloured by instance."""
    image = Image.fromarray(np.ascontiguousarray(color))
    canvas = ImageDraw.Draw(image)
    if len(grasps):
        corners = box_corners(grasps, gripper)  # (N, 3, 8, 3)
        uv, z = project(corners.reshape(-1, 3), intrinsics)
        uv = uv.reshape(len(grasps), 3, 8, 2)
        visible = (z.reshape(len(grasps), 3, 8) > 0).all(axis=(1, 2))
        for index in np.flatnonzero(visible)[::-1]:  # best grasp drawn last, on top
            tint = instance_color(int(grasps.object_ids[index]))
            for box in range(3):
                for a, b in EDGES:
                    canvas.line([tuple(uv[index, box, a]), tuple(uv[index, box, b])], fill=tint, width=2)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG")
    return buffer.getvalue()
