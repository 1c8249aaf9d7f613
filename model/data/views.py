"""The view file format: one compressed npz per rendered view (documented in docs/DATA.md).

A file holds the sampled cloud with its labels, the RGB-D images it came from, the intrinsics and
camera pose, and each object's name, scale and pose, so that the scene can be rebuilt exactly.
Files are read with ``allow_pickle=False``: a view file can never run code.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from model.data.labels import PointLabels, empty_labels
from model.geometry.camera import Intrinsics
from model.storage import atomic_save_npz

# 2: per-point candidate grasps (``label_candidates``) into a per-view table (``candidate_*``).
FORMAT_VERSION = 2


class ViewFormatError(ValueError):
    """A view file written by another version of the data engine."""


@dataclass
class View:
    points: np.ndarray  # (N, 3) float32, camera frame
    colors: np.ndarray  # (N, 3) uint8
    pixels: np.ndarray  # (N,) int32 flat pixel index of each point
    labels: PointLabels
    depth_image: np.ndarray  # (H, W) uint16, millimetres, 0 = missing
    color_image: np.ndarray  # (H, W, 3) uint8
    instance_image: np.ndarray  # (H, W) int16, noiseless instance ids
    intrinsics: Intrinsics
    camera_pose: np.ndarray  # (4, 4) T_world_cam
    object_names: np.ndarray  # (K,) str; instance i is object i - 1
    object_scales: np.ndarray  # (K, 3)
    object_poses: np.ndarray  # (K, 4, 4) mesh frame -> world
    split: str
    scene_index: int
    scene_seed: int
    view_index: int
    # Provenance of the world (absent from files of the classic engine: these defaults).
    world: str = "classic"
    sensor: str = "classic"
    camera_model: str = "d435"
    has_color: bool = True
    # The background parts (model.data.world.Part), one row each; the classic table is implicit.
    part_names: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype="<U16"))
    part_shapes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype="<U16"))
    part_sizes: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    part_poses: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 4)))

    @property
    def depth_metres(self) -> np.ndarray:
        return self.depth_image.astype(np.float32) / 1000.0


def save_view(path: str | Path, view: View) -> None:
    arrays = {f.name: getattr(view, f.name) for f in fields(View) if f.name not in ("labels", "intrinsics")}
    arrays.update(view.labels.as_arrays())
    arrays["intrinsics"] = view.intrinsics.to_array()
    arrays["format_version"] = np.int64(FORMAT_VERSION)
    atomic_save_npz(path, **{name: np.asarray(value) for name, value in arrays.items()})


def load_view(path: str | Path) -> View:
    """A view file of this code's format, labels included."""
    return _read_view(path, with_labels=True)


def load_view_geometry(path: str | Path) -> View:
    """A view file of any format with empty labels (instances only): what ``relabel`` rebuilds from."""
    return _read_view(path, with_labels=False)


def check_format(path: str | Path, stored) -> None:
    """Raise ``ViewFormatError`` unless the open npz ``stored`` is of this code's format."""
    version = int(stored["format_version"])
    if version != FORMAT_VERSION:
        raise ViewFormatError(
            f"{path}: view format {version}, this code reads format {FORMAT_VERSION}; "
            f"upgrade it in place with `python -m model.data relabel --dir {Path(path).parent}`"
        )


def _read_view(path: str | Path, with_labels: bool) -> View:
    with np.load(path, allow_pickle=False) as stored:
        if with_labels:
            check_format(path, stored)
            labels = PointLabels.from_arrays(stored)
        else:
            labels = empty_labels(stored["label_instance"])
        values = {f.name: stored[f.name] for f in fields(View) if f.name not in ("labels", "intrinsics") and f.name in stored}
        intrinsics = Intrinsics.from_array(stored["intrinsics"])
    for name in ("split", "world", "sensor", "camera_model"):
        if name in values:
            values[name] = str(values[name])
    if "has_color" in values:
        values["has_color"] = bool(values["has_color"])
    for name in ("scene_index", "scene_seed", "view_index"):
        values[name] = int(values[name])
    return View(labels=labels, intrinsics=intrinsics, **values)


def view_paths(directory: str | Path) -> list[Path]:
    return sorted(Path(directory).glob("scene_*_view_*.npz"))
