"""Request and response schemas of the grasp service: the one definition, shared with the client.

Units are metres and radians; poses and grasps are in the camera optical frame unless a field says
``base`` (docs/CONVENTIONS.md). Unknown fields are rejected (422), so a typo in an option name is
an error rather than silently ignored.
"""

from __future__ import annotations

import base64
import binascii
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, PlainSerializer, WithJsonSchema, field_validator, model_validator

Vector3 = tuple[float, float, float]
Matrix3 = tuple[Vector3, Vector3, Vector3]
Matrix4 = tuple[
    tuple[float, float, float, float],
    tuple[float, float, float, float],
    tuple[float, float, float, float],
    tuple[float, float, float, float],
]

MAX_POINTS_OPTION = 50000
RIGID_TOLERANCE = 1e-3  # camera_pose: max |R^T R - I| entry, and |last row - (0, 0, 0, 1)|


class Strict(BaseModel):
    # NaN and infinity are refused in every float field (Python's json writes both).
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


def _from_base64(value):
    if isinstance(value, str):
        try:
            return base64.b64decode(value, validate=True)
        except (binascii.Error, ValueError):
            raise ValueError("is not valid base64") from None
    return value


# An encoded file (PNG, JPEG, .npy, ...): base64 text in JSON, the bytes themselves in Python, so
# multipart uploads and gRPC's bytes fields need no base64 round trip.
Blob = Annotated[
    bytes,
    BeforeValidator(_from_base64),
    PlainSerializer(lambda data: base64.b64encode(data).decode(), return_type=str),
    WithJsonSchema({"type": "string"}),
]
# The encodings the service decodes (service.decoding.DEPTH_FORMATS / POINT_FORMATS; a test keeps them equal).
PointsFormat = Literal["npy", "ply", "pcd", "pointcloud2", "pointcloud2_json"]
DepthFormat = Literal["png", "npy"]


def rigid_transform_problem(matrix) -> str | None:
    """Why a 4x4 matrix is not a rigid transform (rotation orthonormal with det +1 and last row
    0 0 0 1, within ``RIGID_TOLERANCE``), or None when it is one."""
    matrix = np.asarray(matrix, dtype=np.float64)
    rotation = matrix[:3, :3]
    if np.abs(matrix[3] - [0.0, 0.0, 0.0, 1.0]).max() > RIGID_TOLERANCE:
        return f"last row must be 0 0 0 1, got {matrix[3].tolist()}"
    deviation = np.abs(rotation.T @ rotation - np.eye(3)).max()
    if deviation > RIGID_TOLERANCE:
        return f"rotation part is not orthonormal (|R^T R - I| reaches {deviation:.3g}, tolerance {RIGID_TOLERANCE}): a scale or shear"
    if np.linalg.det(rotation) < 0:
        return "rotation part has determinant -1 (a reflection)"
    return None


class CameraIntrinsics(Strict):
    fx: float = Field(gt=0, description="focal length along x, pixels")
    fy: float = Field(gt=0, description="focal length along y, pixels")
    cx: float
    cy: float
    width: int = Field(gt=0, le=8192)
    height: int = Field(gt=0, le=8192)
    depth_scale: float = Field(
        1000.0, gt=0, description="depth PNG units per metre (1000: millimetres); ignored for float .npy depth in metres"
    )

    @model_validator(mode="after")
    def _principal_point_inside(self) -> CameraIntrinsics:
        if not (0 <= self.cx <= self.width and 0 <= self.cy <= self.height):
            raise ValueError(f"principal point ({self.cx}, {self.cy}) lies outside the {self.width}x{self.height} image")
        return self


class WorkspaceBox(Strict):
    lower: Vector3
    upper: Vector3
    frame: Literal["camera", "base"] = Field("camera", description="'base' needs camera_pose")

    @model_validator(mode="after")
    def _ordered(self) -> WorkspaceBox:
        if any(low >= high for low, high in zip(self.lower, self.upper)):
            raise ValueError("workspace.lower must be below workspace.upper on every axis")
        return self


class GraspOptions(Strict):
    max_grasps: int = Field(50, ge=1, le=1000)
    max_grasps_per_instance: int | None = Field(
        None, ge=1, le=1000, description="cap per instance after the overall ranking; none by default"
    )
    min_score: float = Field(0.0, ge=0.0, le=1.0, description="minimum predicted force-closure score")
    graspable_threshold: float | None = Field(
        None,
        ge=0.0,
        le=1.0,
        description="minimum predicted graspable probability; default: the model's calibrated operating point (GET /v1/model)",
    )
    collision_threshold: float | None = Field(
        None, ge=0.0, le=1.0, description="minimum predicted collision-free probability; default: the model's calibrated operating point"
    )
    foreground_threshold: float | None = Field(
        None,
        ge=0.0,
        le=1.0,
        description="object probability a point must exceed to count as an object point; lower finds more of the objects and calls "
        "more of the background object; default: the model's calibrated operating point",
    )
    num_points: int = Field(20000, ge=1024, le=MAX_POINTS_OPTION)
    recheck: bool = Field(True, description="exact point-in-gripper re-check of the final grasps")
    collision_gripper: str | None = Field(
        None,
        min_length=1,
        max_length=64,
        description="a named gripper (GET /v1/model lists them) for the exact re-check and the support guard, when the robot's "
        "hand sweeps more than the gripper the model was trained for (kinova-kg3: the Jaco2's three-finger hand); fewer grasps "
        "pass, each clear of the observed cloud for that hand; default: the model's gripper",
    )
    refine: bool = Field(
        True,
        description="fit each candidate to the observed surface before the re-check (turns about the approach, centring, width) "
        "and rank the grasps by the fit; false: the network's poses and scores; needs recheck",
    )
    crosswise_fill: bool = Field(
        True,
        description="when the candidates give fewer than max_grasps grasps, offer each again with its jaws turned 90 degrees "
        "about the approach, fitted and re-checked like the rest, flagged crosswise and ranked below every other grasp; "
        "false: only the network's own candidates",
    )
    geometric_fill: bool = Field(
        True,
        description="when a view is still short of max_grasps after that, add antipodal grasps (the learning-free sampler's) "
        "that hold points the segmentation calls likely object, re-checked like the rest, flagged geometric and ranked below "
        "every other grasp; up to half a second more on such a view; false: only the network's candidates",
    )
    distinct_distance: float = Field(
        0.03,
        ge=0.0,
        le=0.2,
        description="metres: no two returned grasps of an instance lie closer than this with their rotations within 30 degrees "
        "(a pose-NMS over the fitted, re-checked grasps); 0: near neighbours stay in the list",
    )
    instance_height_limit: float = Field(
        0.15,
        ge=0.0,
        le=5.0,
        description="metres: an instance whose points' median height above the support plane exceeds this ranks lower, its "
        "scores times exp(-excess / 0.05 m) (what stands high above the support is mostly a shelf, a wall or a pedestal); "
        "0: no such rank, for objects taller than about twice this or on a board above the support",
    )
    instance_sheet_factor: float = Field(
        0.1,
        ge=0.0,
        le=1.0,
        description="an instance whose points form a thin sheet standing upright on the support plane (a bin side, a wall, "
        "a board's edge) has its scores multiplied by this; 1: no such rank",
    )
    guard_min_points: int | None = Field(
        None,
        ge=0,
        le=1000,
        description="observed points off the support plane a grasp must hold between its jaws (the support guard); 0: no guard; "
        "default: the planner's",
    )


class GraspRequest(Strict):
    """Either depth (+ colour) with intrinsics, or a point cloud."""

    depth: Blob | None = Field(None, description="base64 16-bit PNG (depth_scale units) or float32 .npy (metres)")
    color: Blob | None = Field(None, description="base64 PNG or JPEG, same size as depth")
    intrinsics: CameraIntrinsics | None = None
    points: Blob | None = Field(None, description="base64 point cloud in points_format")
    points_format: PointsFormat | None = Field(
        None,
        description="npy (default): (N, 3) float or (N, 6) with RGB 0-255; ply; pcd; pointcloud2: a ROS 1 serialized "
        "sensor_msgs/PointCloud2; pointcloud2_json: the message as rosbridge's JSON (data in base64)",
    )
    depth_format: DepthFormat | None = Field(None, description="png or npy; default: told by the file's first bytes")
    camera_pose: Matrix4 | None = Field(None, description="T_base_cam: camera -> robot base, row-major 4x4")
    workspace: WorkspaceBox | None = None
    options: GraspOptions = Field(default_factory=GraspOptions)

    @model_validator(mode="after")
    def _one_input(self) -> GraspRequest:
        if (self.depth is None) == (self.points is None):
            raise ValueError("give exactly one of depth (with intrinsics) or points")
        if self.depth is not None and self.intrinsics is None:
            raise ValueError("intrinsics are required with depth")
        if self.points_format is not None and self.points is None:
            raise ValueError("points_format names the format of points, which is missing")
        if self.depth_format is not None and self.depth is None:
            raise ValueError("depth_format names the format of depth, which is missing")
        if self.workspace is not None and self.workspace.frame == "base" and self.camera_pose is None:
            raise ValueError("workspace.frame 'base' needs camera_pose")
        return self

    @field_validator("camera_pose")
    @classmethod
    def _rigid(cls, value):
        if value is not None and (problem := rigid_transform_problem(value)):
            raise ValueError(problem)
        return value


class TargetRequest(Strict):
    """Name the instance of ``POST /grasps/{instance}`` by id (path), pixel or 3-D point."""

    scene_id: str | None = Field(None, description="id of an earlier /grasps result; else send the scene again below")
    pixel: tuple[int, int] | None = Field(None, description="(u, v): the instance seen at this pixel")
    point: Vector3 | None = Field(None, description="camera-frame point: the instance nearest to it")
    scene: GraspRequest | None = Field(None, description="the observation, when the scene is not (or no longer) cached")

    @field_validator("pixel")
    @classmethod
    def _non_negative(cls, value):
        if value is not None and min(value) < 0:
            raise ValueError("pixel coordinates must be non-negative")
        return value


class Box3D(Strict):
    lower: Vector3
    upper: Vector3


class Box2D(Strict):
    u_min: int
    v_min: int
    u_max: int
    v_max: int


class InstanceOut(Strict):
    id: int
    point_count: int
    centroid: Vector3
    bbox: Box3D
    box_2d: Box2D | None = Field(None, description="image-space box of the instance's sampled points (RGB-D input only)")
    confidence: float | None = Field(
        None, description="the mean object probability of the instance's points; a grasp's score carries it to the power 10"
    )


class GraspOut(Strict):
    instance_id: int
    score: float
    collision_free_probability: float
    graspable_probability: float | None = Field(
        None,
        description="predicted graspable probability; score = graspable_probability x collision_free_probability "
        "x the instance's confidence^10 (x quality^2 when refined; x the least score above 0 of the others when crosswise or geometric; x the height "
        "rank of an instance high above the support, options.instance_height_limit; x options.instance_sheet_factor for an "
        "instance that is an upright sheet), the rank",
    )
    width: float
    depth: float
    height: float
    translation: Vector3
    rotation: Matrix3 = Field(description="columns: approach, closing, approach x closing")
    quaternion: tuple[float, float, float, float] = Field(description="(x, y, z, w)")
    approach: Vector3
    closing: Vector3
    translation_base: Vector3 | None = None
    rotation_base: Matrix3 | None = None
    refined: bool | None = Field(None, description="fitted to the observed surface (options.refine); false: its closing region was empty")
    contacts: tuple[Vector3 | None, Vector3 | None] | None = Field(
        None, description="the fitted contact patches' centres, camera frame (refined grasps); null for a side the camera did not see"
    )
    quality: float | None = Field(
        None, description="the fit's antipodal figure in [0, 1]: how squarely both contact patches face the closing axis (refined grasps)"
    )
    crosswise: bool = Field(
        False,
        description="a candidate turned 90 degrees about its approach to fill a view short of grasps (options.crosswise_fill); "
        "ranked below every grasp that is not",
    )
    geometric: bool = Field(
        False,
        description="an antipodal grasp of the learning-free sampler that fills a view short of grasps (options.geometric_fill): "
        "its probabilities are 0 (no network prediction), its score the antipodal figure x the least score above 0 of the others",
    )


class SupportPlaneOut(Strict):
    normal: Vector3 = Field(description="unit normal toward the camera, camera frame")
    offset: float = Field(description="the plane is normal . x = offset, metres")
    source: Literal["camera_pose", "ransac", "none"] = Field(
        description="camera_pose: along the base's +z from camera_pose; ransac: fit to the cloud; none: no dominant plane"
    )
    inlier_share: float = Field(description="share of the observed points within 1 cm of the plane")


class ModelInfo(Strict):
    name: str
    version: str
    architecture: str
    parameters: int
    gripper: dict
    collision_grippers: list[str] = Field(default_factory=list, description="the named grippers options.collision_gripper may ask for")
    precision: str = Field("float32", description="the dtype of the network's matrix products on the serving machine (SSCL_PRECISION)")
    data_card: dict


class GraspResponse(Strict):
    scene_id: str
    model: ModelInfo
    frame: Literal["camera"] = "camera"
    base_frame_included: bool
    instances: list[InstanceOut]
    grasps: list[GraspOut]
    reason: str | None = Field(None, description="why there is no grasp, when there is none")
    below_operating_point: bool = Field(
        False,
        description="no grasp passed the model's thresholds; these are the best below them and the fills "
        "(each passed the gripper re-check; where the network found no object, the geometric fill's alone)",
    )
    timings_ms: dict[str, float]
    support_plane: SupportPlaneOut | None = Field(None, description="the observation's dominant support, camera frame")
    viewer: str | None = Field(None, description="path of this scene's 3-D viewer page on this service (GET, same token)")
    guard_dropped: int = Field(0, description="candidates the support guard removed (no observed object points between the jaws)")


class ViewerGrasp(GraspOut):
    index: int = Field(description="rank in the scene's response, 0 = best")
    boxes: list[list[Vector3]] = Field(
        description="the gripper as the re-check sees it: left finger, right finger, palm; 8 corners each, camera frame, "
        "corner k at the (x, y, z) signs of bits 2, 1, 0 of k along the box's axes"
    )


class ViewerData(Strict):
    """GET /scenes/{scene_id}/viewer.json: what the 3-D viewer draws, for any tool to read."""

    format: Literal["sscl-viewer/1"] = "sscl-viewer/1"
    scene_id: str
    frame: Literal["camera"] = "camera"
    point_count: int
    point_budget: int = Field(description="at most this many points are sent (uniformly subsampled)")
    observed_points: int = Field(description="points of the scene's network cloud before subsampling")
    points: list[float] = Field(description="x, y, z of each point, flat, metres rounded to 0.1 mm")
    colors: list[int] | None = Field(description="r, g, b of each point, flat; null when the observation had no colour")
    support_plane: SupportPlaneOut | None
    instances: list[int]
    grasps: list[ViewerGrasp]


class ErrorDetail(Strict):
    field: str
    problem: str


class ErrorResponse(Strict):
    detail: str | list[dict] | ErrorDetail
