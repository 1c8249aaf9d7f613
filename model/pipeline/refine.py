"""Refinement of grasps against the observed surface: the network says where and roughly how,
geometry finishes the pose. Vectorized over (grasps x candidate poses x nearby points).

For each grasp, every pose of a small neighbourhood (turns about the approach and tilts of it,
within the network's bin resolution; ``RefineConfig``) is fitted to the observed points between
its jaws: the jaws slide along the closing axis, and open wider, only as far as needed to hold
every observed point with clearance (a single view rarely sees the far side, so the fit never
narrows the network's opening), and the depth can follow the contacts. A pose is scored by an
antipodal criterion, how squarely the contact patches (the points near each jaw whose surface
faces it) face the closing axis (a jaw over a face rather than beside one counting 0), minus a small cost for leaving the network's pose (its prior); a
pose whose fingers or palm would enter the cloud is not a candidate. A grasp with no point between
its jaws in any pose is left as it was and marked unrefined; one whose every non-empty pose
collides is dropped. A refined grasp's score is the network's times the fit's antipodal figure
squared: the network finds the object and the surface, the fit ranks how well the jaws close on it.
The defaults are what won on the validation views: the slide and widening, five turns about the
approach, and that ranking.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from model.geometry.frames import grasp_rotation, normalize
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry
from model.geometry.pointcloud import tree_workers


@dataclass(frozen=True)
class RefineConfig:
    # The pose search: turns about the approach and tilts of it. The defaults won on the validation
    # views (val_varied) once the fit also ranks the grasps: tilts added nothing there and cost five
    # times the poses (docs/lab/2026-12-16-ranked-by-the-fit.md).
    turns_deg: tuple[float, ...] = (-12.0, -6.0, 0.0, 6.0, 12.0)
    tilt_deg: float = 0.0  # e.g. 8: either way about the closing or the height axis (or none)
    # Approach families searched, each a blend of the network's approach (0) toward the inward
    # surface normal at the grasp point (1), the closing axis carried along: the antipodal
    # baseline's approaches. Off: with them validation AP fell by about 1 on both worlds' views
    # (docs/lab/2026-12-17-decoding-and-support.md); the network's approach ranks better once fitted.
    approach_families: tuple[float, ...] = (0.0,)
    clearance: float = 0.012  # width = contact extent + this (6 mm a side)
    width_margin: float = 0.01  # the fit sees the points within the network's opening plus this a side
    contact_band: float = 0.003  # points this close to a jaw's extreme form its contact patch
    tip_band: float = 0.005  # points this close to the fingertips' plane are at the tips
    over_face: bool = True  # a jaw over a face, not beside one, counts as a side that fits at 0
    # A point belongs to a jaw's contact patch when |n . closing| exceeds this (60 degrees). The
    # friction cone at mu = 0.8 (0.78) won AP and the floating gripper's 5-object piles, but lost on
    # the Jaco2 arm at every count, its slips up by a third: not served
    # (docs/lab/2026-12-25-the-friction-cone-and-the-lone-stone.md).
    facing: float = 0.5
    depth_past_contact: float = 0.01
    fit_depth: bool = False  # depth from the contacts (lowered AP: off); False: the network's
    neighbours: int = 1024  # nearest points searched per grasp: a 9 cm disc at 4 points per cm^2 (20,000 points over 0.5 m^2)
    slab_points: int = 256  # of those, the ones nearest the gripper's volume that every pose is fitted to
    prior: float = 0.0005  # objective cost per degree away from the network's pose: breaks ties, yields to a better fit
    # A refined grasp's score is the network's times quality ** this (0: the network's alone). The
    # network ranks force closure poorly at low friction; the fit's antipodal figure ranks it well.
    quality_power: float = 2.0


@dataclass
class Refined:
    grasps: GraspSet  # refined poses (unrefined grasps as they came); dropped ones removed
    kept: np.ndarray  # (G,) bool: which input grasps remain, in order
    refined: np.ndarray  # (K,) bool per remaining grasp: False = empty closing slab, left as it was
    contacts: np.ndarray  # (K, 2, 3) the two contact patches' centres, NaN where unrefined or that side was not seen
    quality: np.ndarray  # (K,) antipodal figure in [0, 1] (mean |normal . closing| over the contact patches seen, a jaw over a face counting 0), NaN where unrefined


@lru_cache(maxsize=8)  # the same few configs on every request; scipy's Rotation is slow to build
def pose_offsets(config: RefineConfig) -> tuple[np.ndarray, np.ndarray]:
    """(P, 3, 3) rotations in the grasp frame (x approach, y closing, z height): each turn about the
    approach, with no tilt or one of four; and each one's angle from the network's pose (deg)."""
    tilts = [(0.0, 0.0)] + (
        [(config.tilt_deg, 0.0), (-config.tilt_deg, 0.0), (0.0, config.tilt_deg), (0.0, -config.tilt_deg)] if config.tilt_deg else []
    )
    turns = Rotation.from_rotvec(np.radians(np.outer(config.turns_deg, [1.0, 0.0, 0.0])))
    tilted = Rotation.from_rotvec(np.radians([[0.0, a, b] for a, b in tilts]))
    combined = [tilt * turn for turn in turns for tilt in tilted]  # turn about the approach, then tilt it
    rotations = np.stack([r.as_matrix() for r in combined])
    return rotations, np.degrees(np.array([r.magnitude() for r in combined]))


def family_rotations(rotations: np.ndarray, inward: np.ndarray, blends: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(G, F, 3, 3) base rotations, one per blend of each grasp's approach toward ``inward`` (G, 3)
    with its closing axis made orthogonal to the new approach, and each one's approach change (G, F), deg."""
    approach, closing = rotations[:, :, 0], rotations[:, :, 1]
    blend = np.asarray(blends, np.float64)[None, :, None]
    approaches = normalize((1 - blend) * approach[:, None] + blend * inward[:, None])  # (G, F, 3)
    degenerate = np.linalg.norm(approaches, axis=-1) < 0.5  # an approach exactly against the normal: keep the network's
    approaches = np.where(degenerate[..., None], approach[:, None], approaches)
    closings = np.broadcast_to(closing[:, None], approaches.shape)
    parallel = np.abs(np.sum(closings * approaches, axis=-1)) > 0.99  # the old closing along the new approach: the old height axis instead
    closings = np.where(parallel[..., None], rotations[:, None, :, 2], closings)
    degrees = np.degrees(np.arccos(np.clip(np.sum(approaches * approach[:, None], axis=-1), -1.0, 1.0)))
    return grasp_rotation(approaches, closings), degrees


def _masked_mean(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Mean of ``values`` (..., K, 3) over the points ``mask`` (..., K) selects."""
    count = mask.sum(axis=-1, keepdims=True)
    return (values * mask[..., None]).sum(axis=-2) / np.maximum(count, 1)


def refine_grasps(
    grasps: GraspSet, points: np.ndarray, normals: np.ndarray, gripper: GripperGeometry, config: RefineConfig = RefineConfig()
) -> Refined:
    count = len(grasps)
    if count == 0:
        return Refined(grasps, np.zeros(0, bool), np.zeros(0, bool), np.zeros((0, 2, 3)), np.zeros(0))
    points, normals = np.asarray(points, np.float64), np.asarray(normals, np.float64)
    if len(points) == 0:  # nothing observed to fit to (every point on the support): each grasp as it came, unrefined
        return Refined(grasps, np.ones(count, bool), np.zeros(count, bool), np.full((count, 2, 3), np.nan), np.full(count, np.nan))
    reach = float(gripper.bounding_radius(np.array([gripper.max_width]), np.array([gripper.max_depth]))[0])
    k = min(config.neighbours, len(points))
    # An unbalanced tree builds faster and answers the same; the query runs on every core.
    tree = cKDTree(points, balanced_tree=False, compact_nodes=False)
    _, index = tree.query(grasps.translations, k=k, distance_upper_bound=reach, workers=tree_workers(len(grasps)))
    index = index.reshape(count, k)
    nearest = index[:, 0]  # each grasp point's nearest observed point (len(points): none within reach)
    # Keep, per grasp, the points in a loose box around the gripper's widest volume (a few hundred):
    # every pose is then fitted to those only.
    found = index < len(points)
    padded_points = np.vstack([points, np.zeros((1, 3))])  # index len(points): "no neighbour", at the origin
    near = padded_points[index]
    frame = (
        near - grasps.translations[:, None]
    ) @ grasps.rotations  # (G, k, 3) in each grasp's frame; matmul, not einsum: several times faster
    margin = 0.015
    loose = found & (frame[..., 0] > -gripper.base_depth - gripper.finger_width - margin) & (frame[..., 0] < gripper.max_depth + margin)
    loose &= (np.abs(frame[..., 1]) < gripper.max_width / 2 + gripper.finger_width + margin) & (
        np.abs(frame[..., 2]) < gripper.height / 2 + margin
    )
    keep = min(config.slab_points, k)
    order = np.argsort(~loose, axis=1, kind="stable")[:, :keep]  # the loose-box points first, nearest first
    index = np.where(np.take_along_axis(loose, order, 1), np.take_along_axis(index, order, 1), len(points))
    valid = index < len(points)
    padded = padded_points.astype(np.float32)[index]  # (G, K, 3)
    padded_normals = np.vstack([normals, np.zeros((1, 3))]).astype(np.float32)[index]
    offsets, offset_deg = pose_offsets(config)
    if config.approach_families == (0.0,):
        base, family_deg = grasps.rotations[:, None], np.zeros((count, 1))
    else:
        # The surface normal at each grasp point: its nearest observed point's, the camera ray where none.
        has_neighbour = (nearest < len(points))[:, None]
        surface = np.where(has_neighbour, normals[np.minimum(nearest, len(points) - 1)], -normalize(grasps.translations))
        base, family_deg = family_rotations(grasps.rotations, -surface, config.approach_families)
    # (G, F x P, 3, 3), columns: approach, closing, height; each pose's distance from the network's (an upper bound, deg)
    rotations = np.einsum("gfij,pjk->gfpik", base, offsets).reshape(count, -1, 3, 3)
    offset_deg = (family_deg[:, :, None] + offset_deg[None, None]).reshape(count, -1)
    relative = (padded - grasps.translations[:, None]).astype(np.float32)
    # Each pose's axes against the points, (G, P, 3, K): x, y and z come out contiguous along K.
    x, y, z = np.moveaxis(rotations.astype(np.float32).transpose(0, 1, 3, 2) @ relative.transpose(0, 2, 1)[:, None], 2, 0)
    slab = valid[:, None] & (np.abs(z) < gripper.height / 2) & (x > -gripper.base_depth) & (x < grasps.depths[:, None, None])
    # Between the network's jaws (plus a margin), not the widest opening: a neighbour beside the object must not pull the fit.
    slab &= np.abs(y) <= np.minimum(gripper.max_width, grasps.widths + 2 * config.width_margin)[:, None, None] / 2
    occupied = slab.any(axis=-1)  # (G, P)
    low = np.where(occupied, np.where(slab, y, np.inf).min(axis=-1), 0.0)  # 0 where nothing is between the jaws
    high = np.where(occupied, np.where(slab, y, -np.inf).max(axis=-1), 0.0)
    # The least correction that puts every observed point between the jaws with the clearance: a
    # single view rarely sees an object's far side, so the fit never narrows the network's opening;
    # it widens it, or slides the jaws along the closing axis, only as far as the points demand.
    needed = np.where(occupied, high - low, 0.0) + config.clearance
    width = np.clip(np.maximum(grasps.widths[:, None], needed), 0.0, gripper.max_width)
    lowest_shift, highest_shift = high + config.clearance / 2 - width / 2, low - config.clearance / 2 + width / 2
    shift = np.where(lowest_shift <= highest_shift, np.clip(0.0, lowest_shift, highest_shift), (low + high) / 2)
    shift = np.where(occupied, shift, 0.0)
    closing = rotations[..., 1].astype(np.float32)  # (G, P, 3)
    # A contact patch: the points near a jaw's extreme whose surface faces that jaw (|n . closing| > ``facing``);
    # the edge of a top face there is not where the finger touches.
    alignment = np.abs(closing @ padded_normals.transpose(0, 2, 1))  # (G, P, K)
    facing = alignment > config.facing
    near_low = slab & (y <= low[..., None] + config.contact_band)
    near_high = slab & (y >= high[..., None] - config.contact_band)
    left, right = near_low & facing, near_high & facing
    # A single view often sees one side only: the figure is the mean over the patches that were seen.
    # A jaw whose nearest points face away from it and lie at its fingertips is over a face, not
    # beside one: the surface runs on under the fingertip (the rim of a wide, flat object grasped
    # with one jaw beside its side and the other over its top). That side was seen: it counts, as 0.
    at_tips = x > grasps.depths[:, None, None] - config.tip_band
    over_low, over_high = (
        near.any(axis=-1) & ~(near & facing).any(axis=-1) & ~(near & ~at_tips).any(axis=-1) for near in (near_low, near_high)
    )
    if not config.over_face:
        over_low, over_high = np.zeros_like(occupied), np.zeros_like(occupied)
    sides = left.any(axis=-1).astype(np.float32) + right.any(axis=-1) + over_low + over_high
    left_fit = (alignment * left).sum(-1) / np.maximum(left.sum(-1), 1)
    right_fit = (alignment * right).sum(-1) / np.maximum(right.sum(-1), 1)
    antipodal = (left_fit + right_fit) / np.maximum(sides, 1)
    contact_x = np.where(left | right, x, -np.inf).max(axis=-1)
    depth = np.clip(contact_x + config.depth_past_contact, gripper.min_depth, gripper.max_depth)
    if not config.fit_depth:
        depth = np.broadcast_to(grasps.depths[:, None], depth.shape)
    # The re-centred gripper's fingers and palm against the nearby cloud.
    centred = y - shift[..., None]
    half = width[..., None] / 2
    tall = valid[:, None] & (np.abs(z) < gripper.height / 2)
    finger = (x > -gripper.base_depth) & (x < depth[..., None]) & (np.abs(centred) > half) & (np.abs(centred) < half + gripper.finger_width)
    palm = (x > -gripper.base_depth - gripper.finger_width) & (x < -gripper.base_depth) & (np.abs(centred) < half + gripper.finger_width)
    collides = np.any(tall & (finger | palm), axis=-1)
    objective = np.where(occupied & ~collides, antipodal - config.prior * offset_deg, -np.inf)
    best = np.argmax(objective, axis=1)
    rows = np.arange(count)
    chosen_ok = np.isfinite(objective[rows, best])
    empty = ~occupied.any(axis=1)  # nothing between the jaws in any pose: left as it was
    kept = chosen_ok | empty
    refined = chosen_ok
    pose = rotations[rows, best]
    translations = grasps.translations + pose[:, :, 1] * shift[rows, best][:, None]
    out = GraspSet(
        translations=np.where(refined[:, None], translations, grasps.translations),
        rotations=np.where(refined[:, None, None], pose, grasps.rotations),
        widths=np.where(refined, width[rows, best], grasps.widths),
        depths=np.where(refined, depth[rows, best], grasps.depths),
        heights=grasps.heights,
        scores=grasps.scores * np.where(refined, antipodal[rows, best], 0.0) ** config.quality_power,
        object_ids=grasps.object_ids,
    )
    chosen_left, chosen_right = left[rows, best], right[rows, best]
    patches = np.stack([_masked_mean(padded, chosen_left), _masked_mean(padded, chosen_right)], axis=1).astype(np.float64)
    seen = np.stack([chosen_left.any(-1), chosen_right.any(-1)], axis=1)  # a side the camera did not see has no patch
    contacts = np.where((refined[:, None] & seen)[..., None], patches, np.nan)
    quality = np.where(refined, antipodal[rows, best], np.nan)
    return Refined(out[kept], kept, refined[kept], contacts[kept], quality[kept])
