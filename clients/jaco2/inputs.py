"""The robot-side command's input files, read and checked before any request: each problem is an
``InputError`` whose message names the file, the field and what is wrong.

Depth is a 16-bit PNG in millimetres or a .npy in millimetres (uint16) or metres (float); an 8-bit
or colour image is refused, since that is a visualization, not a measurement.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import get_args

import numpy as np
import yaml
from PIL import Image, UnidentifiedImageError
from pydantic import ValidationError

from clients.jaco2.adapter import AdapterConfig, Calibration, HandConfig, _matrix
from clients.jaco2.kinematics import rotation_from_kinova_euler
from clients.schemas import CameraIntrinsics, PointsFormat

PLAUSIBLE_DEPTH_M = (0.1, 3.0)  # a median outside this usually means a wrong depth scale


class InputError(ValueError):
    """An input file the command cannot use."""


def _text(path: Path, what: str) -> str:
    try:
        return Path(path).read_text()
    except FileNotFoundError:
        raise InputError(f"{what} {path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{what} {path}: is a folder, not a file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"{what} {path}: cannot be read ({error})") from None


def read_json(path: Path, what: str):
    try:
        return json.loads(_text(path, what))
    except json.JSONDecodeError as error:
        raise InputError(f"{what} {path}: not valid JSON ({error.msg} at line {error.lineno})") from None


def read_yaml(path: Path, what: str):
    try:
        return yaml.safe_load(_text(path, what))
    except yaml.YAMLError as error:
        raise InputError(f"{what} {path}: not valid YAML ({str(error).splitlines()[0]})") from None


def read_intrinsics(path: Path) -> CameraIntrinsics:
    values = read_json(path, "intrinsics")
    try:
        return CameraIntrinsics.model_validate(values)
    except ValidationError as error:
        first = error.errors()[0]
        field = ".".join(str(part) for part in first["loc"]) or "(the whole file)"
        raise InputError(f"intrinsics {path}: {field}: {first['msg']}") from None


def read_calibration(path: Path) -> Calibration:
    values = read_yaml(path, "calibration")
    try:
        return Calibration.from_dict(values, f"calibration {path}")
    except ValueError as error:
        message = str(error)
        raise InputError(message if message.startswith("calibration ") else f"calibration {path}: {message}") from None


def read_tool_pose(path: Path | None) -> np.ndarray | None:
    """T_base_tool at capture: {"matrix": 4x4} or {"position": [x, y, z], "theta_xyz": [tx, ty, tz]} (Kinova's)."""
    if path is None:
        return None
    values = read_json(path, "tool pose")
    try:
        if isinstance(values, dict) and "matrix" in values:
            return _matrix(values["matrix"], "matrix")
        if not isinstance(values, dict) or {"position", "theta_xyz"} - set(values):
            raise ValueError('needs "matrix" (4x4) or "position" [x, y, z] and "theta_xyz" [tx, ty, tz]')
        position, theta = np.asarray(values["position"], float), np.asarray(values["theta_xyz"], float)
        if position.shape != (3,) or theta.shape != (3,) or not np.all(np.isfinite([*position, *theta])):
            raise ValueError("position and theta_xyz must each be 3 finite numbers")
    except (TypeError, ValueError) as error:
        raise InputError(f"tool pose {path}: {error}") from None
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotation_from_kinova_euler(theta), position
    return pose


def _image(path: Path, what: str) -> Image.Image:
    try:
        image = Image.open(path)
        image.load()
        return image
    except FileNotFoundError:
        raise InputError(f"{what} {path}: no such file") from None
    except (UnidentifiedImageError, OSError) as error:
        raise InputError(f"{what} {path}: not an image that can be read ({error})") from None


def _check_size(array: np.ndarray, intrinsics: CameraIntrinsics, path: Path, what: str) -> None:
    if array.shape[:2] != (intrinsics.height, intrinsics.width):
        raise InputError(
            f"{what} {path}: is {array.shape[1]}x{array.shape[0]} but the intrinsics say {intrinsics.width}x{intrinsics.height}"
        )


def read_depth(path: Path, intrinsics: CameraIntrinsics) -> tuple[np.ndarray, str | None]:
    """The depth image as sent (uint16 mm or float32 m) and a warning when its scale looks wrong."""
    hint = "depth must be a 16-bit PNG or uint16 .npy in millimetres, or a float .npy in metres"
    if Path(path).suffix == ".npy":
        try:
            depth = np.load(path, allow_pickle=False)
        except FileNotFoundError:
            raise InputError(f"depth {path}: no such file") from None
        except (OSError, ValueError) as error:
            raise InputError(f"depth {path}: not a readable .npy array ({error})") from None
    else:
        image = _image(path, "depth")
        if image.mode in ("RGB", "RGBA", "P", "L", "LA", "1", "CMYK", "YCbCr"):
            kind = "an 8-bit" if image.mode in ("L", "LA", "1", "P") else f"a colour ({image.mode})"
            raise InputError(f"depth {path}: is {kind} image, a picture of depth rather than a measurement; {hint}")
        depth = np.asarray(image)
    if depth.ndim != 2:
        raise InputError(f"depth {path}: must be one channel, got shape {depth.shape}; {hint}")
    if depth.dtype == np.uint8:
        raise InputError(f"depth {path}: is 8-bit; {hint}")
    if not (np.issubdtype(depth.dtype, np.floating) or depth.dtype in (np.uint16, np.int32, np.uint32)):
        raise InputError(f"depth {path}: dtype {depth.dtype}; {hint}")
    _check_size(depth, intrinsics, path, "depth")
    metres = depth.astype(np.float64) / (1.0 if np.issubdtype(depth.dtype, np.floating) else intrinsics.depth_scale)
    valid = metres[np.isfinite(metres) & (metres > 0)]
    warning = None
    if len(valid) and not PLAUSIBLE_DEPTH_M[0] <= np.median(valid) <= PLAUSIBLE_DEPTH_M[1]:
        warning = (
            f"depth {path}: the median of the valid pixels reads {np.median(valid):.3g} m, outside "
            f"{PLAUSIBLE_DEPTH_M[0]}-{PLAUSIBLE_DEPTH_M[1]} m: check the depth scale"
        )
    return depth, warning


def read_color(path: Path, intrinsics: CameraIntrinsics) -> np.ndarray:
    color = np.asarray(_image(path, "colour").convert("RGB"))
    _check_size(color, intrinsics, path, "colour")
    return color


def read_cloud(path: Path) -> bytes:
    """A point cloud file's bytes, sent as they are (the service decodes and checks them)."""
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError(f"cloud {path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"cloud {path}: is a folder, not a file") from None
    except OSError as error:
        raise InputError(f"cloud {path}: cannot be read ({error})") from None
    if not data:
        raise InputError(f"cloud {path}: is empty")
    return data


def cloud_format(path: Path, named: str | None) -> str:
    """--cloud-format, or the format the file's suffix names (.json: rosbridge's PointCloud2 JSON)."""
    if named is not None:
        return named
    suffix = Path(path).suffix.lower().lstrip(".")
    by_suffix = {"json": "pointcloud2_json", **{name: name for name in get_args(PointsFormat)}}
    if suffix not in by_suffix:
        raise InputError(f"cloud {path}: the suffix names no format; pass --cloud-format ({', '.join(get_args(PointsFormat))})")
    return by_suffix[suffix]


def read_hand(name_or_path: str) -> HandConfig:
    try:
        return HandConfig.load(name_or_path)
    except yaml.YAMLError as error:
        raise InputError(f"hand {name_or_path}: not valid YAML ({str(error).splitlines()[0]})") from None
    except (ValueError, TypeError) as error:
        raise InputError(f"hand {name_or_path}: {error}") from None


def read_config(path: Path | None) -> AdapterConfig:
    if path is None:
        return AdapterConfig()
    _text(path, "config")  # a missing or unreadable file named as such
    try:
        return AdapterConfig.from_yaml(path)
    except yaml.YAMLError as error:
        raise InputError(f"config {path}: not valid YAML ({str(error).splitlines()[0]})") from None
    except (ValueError, TypeError) as error:
        message = str(error)
        raise InputError(f"config {message}" if message.startswith(str(path)) else f"config {path}: {message}") from None
