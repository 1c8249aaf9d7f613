"""Parallel-jaw gripper geometry: one value, loaded from YAML, imported by everything.

In the grasp frame (x = approach, y = closing, origin at the grasp point t) the gripper is three
boxes, as in graspnetAPI's collision model:

* two fingers spanning x in [-base_depth, depth], y in +-[width/2, width/2 + finger_width];
* a palm spanning x in [-base_depth - finger_width, -base_depth], y in +-(width/2 + finger_width);

all of them ``height`` tall along z. The volume between the fingers is the closing region.
"""

from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import yaml

GRIPPER_DIR = Path(__file__).resolve().parents[1] / "config" / "grippers"
DEFAULT_GRIPPER = "graspnet"  # model/config/grippers/<name>.yaml
DEFAULT_GRIPPER_PATH = GRIPPER_DIR / f"{DEFAULT_GRIPPER}.yaml"


@dataclass(frozen=True)
class GripperGeometry:
    name: str
    max_width: float
    finger_width: float
    height: float
    base_depth: float
    min_depth: float
    max_depth: float

    def __post_init__(self) -> None:
        for field in ("max_width", "finger_width", "height", "base_depth", "min_depth", "max_depth"):
            if not getattr(self, field) > 0:
                raise ValueError(f"gripper {field} must be positive, got {getattr(self, field)}")
        if self.min_depth > self.max_depth:
            raise ValueError(f"gripper min_depth {self.min_depth} exceeds max_depth {self.max_depth}")

    @classmethod
    def from_yaml(cls, path: str | Path = DEFAULT_GRIPPER_PATH) -> GripperGeometry:
        with open(path) as stream:
            values = yaml.safe_load(stream)
        unknown = set(values) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"{path}: unknown gripper fields {sorted(unknown)}")
        return cls(**values)

    def as_dict(self) -> dict:
        return asdict(self)

    def box_frames(self, widths: np.ndarray, depths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Boxes of N grasps in their grasp frames: centres (N, 3, 3) and full sizes (N, 3, 3).

        Axis 1 orders the boxes as (left finger at -y, right finger at +y, palm).
        """
        widths = np.asarray(widths, dtype=np.float64)
        depths = np.asarray(depths, dtype=np.float64)
        count = widths.shape[0]
        finger_length = depths + self.base_depth
        finger_x = (depths - self.base_depth) / 2
        finger_y = widths / 2 + self.finger_width / 2
        centres = np.zeros((count, 3, 3))
        centres[:, 0, 0] = finger_x
        centres[:, 0, 1] = -finger_y
        centres[:, 1, 0] = finger_x
        centres[:, 1, 1] = finger_y
        centres[:, 2, 0] = -self.base_depth - self.finger_width / 2
        sizes = np.empty((count, 3, 3))
        sizes[:, :2, 0] = finger_length[:, None]
        sizes[:, :2, 1] = self.finger_width
        sizes[:, 2, 0] = self.finger_width
        sizes[:, 2, 1] = widths + 2 * self.finger_width
        sizes[:, :, 2] = self.height
        return centres, sizes

    def bounding_radius(self, widths: np.ndarray, depths: np.ndarray) -> np.ndarray:
        """Radius around the grasp point t that contains the whole gripper, per grasp."""
        half_y = np.asarray(widths) / 2 + self.finger_width
        reach_x = np.maximum(np.asarray(depths), self.base_depth + self.finger_width)
        return np.sqrt(half_y**2 + reach_x**2 + (self.height / 2) ** 2)


def gripper_names() -> list[str]:
    return sorted(path.stem for path in GRIPPER_DIR.glob("*.yaml"))


def load_gripper(name_or_path: str | Path | None = None) -> GripperGeometry:
    """A named gripper (``model/config/grippers/<name>.yaml``) or a YAML file; the GraspNet
    evaluation gripper by default."""
    name_or_path = name_or_path or DEFAULT_GRIPPER
    named = GRIPPER_DIR / f"{name_or_path}.yaml"
    path = named if named.is_file() else Path(name_or_path)
    if not path.is_file():
        raise ValueError(f"gripper {str(name_or_path)!r} is neither one of {gripper_names()} nor a YAML file")
    return GripperGeometry.from_yaml(path)


def gripper_argument(value: str) -> GripperGeometry:
    """``type=`` of the CLIs' ``--gripper`` option: a named gripper or a YAML file, refused by name."""
    try:
        return load_gripper(value)
    except (ValueError, TypeError) as error:  # a YAML with missing or bad fields
        raise argparse.ArgumentTypeError(str(error)) from None


def add_gripper_option(parser: argparse.ArgumentParser, what: str) -> None:
    """The CLIs' ``--gripper``: ``args.gripper`` is a ``GripperGeometry``, the default one unless named."""
    parser.add_argument(
        "--gripper",
        type=gripper_argument,
        default=DEFAULT_GRIPPER,
        help=f"{what}: a named gripper ({', '.join(gripper_names())}) or a YAML file",
    )


def gripper_from_metadata(metadata: dict) -> GripperGeometry:
    """The gripper a weights file was trained for. Files written before it was recorded were all
    trained on labels of the default gripper."""
    return GripperGeometry(**metadata["gripper"]) if "gripper" in metadata else load_gripper()
