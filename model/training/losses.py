"""The SSCL losses with the paper's weights: L = L_seg + L_grasp + L_coll.

* L_seg = L_sem + L_ins; L_ins is the discriminative loss L_var + L_dist + alpha * L_reg
  (delta_v = 0.5, delta_d = 1.5, alpha = 0.01), per scene over its C objects.
* L_grasp = CE_gp (class weights 1.0 / 5.0, every point) + over ground-truth graspable points:
  L_rot(v_A) + L_rot(v_C) + beta_3 * L_orth + gamma_1 * L_w + gamma_2 * L_d + gamma_3 * L_s
  with L_rot = beta_1 * L_off + beta_2 * L_cos, beta = (5, 1, 1), gamma = (100, 1000, 10).
* L_coll: two-class CE on the collision labels of ground-truth graspable points.

L_orth: the paper prints -mean|v_A . v_C|, whose minimum is at *parallel* vectors, the opposite of
the stated intent (orthogonality). We use +mean|v_A . v_C| on the normalized predictions, which is
minimal (0) exactly when the predicted vectors are orthogonal.

Closing symmetry: labels carry the canonical v_C; L_cos uses |.| and L_off for v_C takes the
smaller of ||g - g^|| and ||g + g^||, so the loss does not change when either side flips v_C.

Multiple candidates (``labels: multi``, the default): a graspable point has up to K equally good
grasps (``model.data.labels``). The rotation, width, depth and score terms are computed against
each and each point keeps its cheapest candidate, as Contact-GraspNet's loss takes the nearest
ground-truth grasp: the network may predict any of the good grasps instead of their average.
``labels: single`` keeps the paper's loss on the primary grasp (candidate 0); with K = 1 the two
are the same.

Approach bins (``NetworkConfig.approach_bins``): v_A is a choice among fixed directions. A bin is
positive for a point when it lies within ``approach_bin_radius_deg`` of any of its valid
candidates' approaches (and each candidate's nearest bin always is); the term is
-log(sum of the softmax over the positive bins), so any good approach satisfies it, as the minimum
over candidates does for regression. v_C, width, depth and score are then learnt against the
candidate whose approach is nearest the chosen bin, the one the planner will build its grasp on.

Closing bins (``NetworkConfig.closing_bins``): v_C is then a choice among jaw-line angles about
the chosen approach. The candidates that count are those within ``approach_bin_radius_deg`` of the
chosen approach (the nearest one always does); each one's jaw line, projected on the plane normal
to the chosen approach, makes positive the angle bins within ``closing_bin_radius_deg`` of it (and
its nearest bin); the term is -log P(a positive bin), as for v_A. Width, depth and score are then
learnt against the candidate nearest the chosen approach and jaw line together.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F

from model.geometry.frames import fibonacci_sphere
from model.net.network import closing_bin_angles, closing_reference


@dataclass(frozen=True)
class LossConfig:
    delta_v: float = 0.5
    delta_d: float = 1.5
    alpha: float = 0.01
    graspable_weights: tuple[float, float] = (1.0, 5.0)
    beta: tuple[float, float, float] = (5.0, 1.0, 1.0)
    gamma: tuple[float, float, float] = (100.0, 1000.0, 10.0)
    rotation: str = "decomposed"  # or "quaternion": the paper's quaternion-angle ablation
    labels: str = "multi"  # or "single": the paper's loss on one grasp per point
    approach_bin_radius_deg: float = 15.0  # with approach bins: positives around each candidate
    approach_bin_weight: float = 1.0
    closing_bin_radius_deg: float = 10.0  # with closing bins: positives around each jaw line
    closing_bin_weight: float = 1.0
    # With approach bins: learn v_C about a good approach (a random valid candidate's, snapped to its
    # bin) instead of the chosen one, which is outside every candidate's 15 deg for most points.
    closing_teacher: bool = False
    # The semantic loss as a per-point mean (each decoded row weighted by ``row_weights``): training
    # decodes half of its rows on objects, so the plain mean teaches a prior of one object point in
    # two where a view holds one in ten or fewer, and the head calls background "object".
    semantic_per_point: bool = False
    # The semantic loss's weight on background points off the support (``off_support``: bin walls,
    # pedestals, large boxes, walls): the background whose edges look graspable and reach the best
    # grasps on held-out worlds. 1: every point alike.
    off_support_background_weight: float = 1.0
    segmentation: bool = True
    collision: bool = True

    def __post_init__(self) -> None:
        if self.rotation not in ("decomposed", "quaternion"):
            raise ValueError(f"loss.rotation must be 'decomposed' or 'quaternion', got {self.rotation!r}")
        if self.labels not in ("multi", "single"):
            raise ValueError(f"loss.labels must be 'multi' or 'single', got {self.labels!r}")
        if not math.isfinite(self.off_support_background_weight) or self.off_support_background_weight <= 0:
            raise ValueError(f"loss.off_support_background_weight must be finite and > 0, got {self.off_support_background_weight}")

    def as_dict(self) -> dict:
        return asdict(self)


def discriminative_loss(
    embedding: torch.Tensor, instance: torch.Tensor, delta_v: float, delta_d: float, alpha: float
) -> dict[str, torch.Tensor]:
    """L_var, L_dist, L_reg of one scene: embedding (N, D), instance (N,) with 0 = background."""
    foreground = instance > 0
    zero = embedding.sum() * 0.0
    if not foreground.any():
        return {"var": zero, "dist": zero, "reg": zero}
    labels, inverse = torch.unique(instance[foreground], return_inverse=True)
    vectors = embedding[foreground]  # (M, D)
    count = len(labels)
    sizes = torch.zeros(count, device=vectors.device).index_add_(0, inverse, torch.ones(len(inverse), device=vectors.device))
    centres = torch.zeros(count, vectors.shape[1], device=vectors.device).index_add_(0, inverse, vectors) / sizes[:, None]
    pull = F.relu(torch.linalg.norm(vectors - centres[inverse], dim=1) - delta_v) ** 2
    variance = (torch.zeros(count, device=vectors.device).index_add_(0, inverse, pull) / sizes).mean()
    if count > 1:
        gaps = torch.cdist(centres, centres)
        push = F.relu(2 * delta_d - gaps) ** 2
        distance = (push.sum() - push.diagonal().sum()) / (count * (count - 1))
    else:
        distance = zero
    regularization = torch.linalg.norm(centres, dim=1).mean()
    return {"var": variance, "dist": distance, "reg": regularization}


def closing_offset(target: torch.Tensor, predicted: torch.Tensor) -> torch.Tensor:
    """Per-point ||g - g^|| for v_C, up to the jaw symmetry (the nearer of g^ and -g^)."""
    return torch.minimum(torch.linalg.norm(target - predicted, dim=-1), torch.linalg.norm(target + predicted, dim=-1))


def decomposed_rotation_terms(
    approach_target: torch.Tensor, closing_target: torch.Tensor, approach: torch.Tensor, closing: torch.Tensor
) -> dict[str, torch.Tensor]:
    """Per-grasp offset and cosine terms of the paper's L_rot (inputs broadcast: (..., 3))."""
    approach_unit, closing_unit = F.normalize(approach, dim=-1), F.normalize(closing, dim=-1)
    offset = torch.linalg.norm(approach_target - approach, dim=-1) + closing_offset(closing_target, closing)
    cosine = -(approach_target * approach_unit).sum(-1).abs() - (closing_target * closing_unit).sum(-1).abs()
    return {"off": offset, "cos": cosine}


def orthogonality(approach: torch.Tensor, closing: torch.Tensor) -> torch.Tensor:
    """mean |v_A . v_C| of the normalized predictions: 0 exactly when they are orthogonal."""
    return (F.normalize(approach, dim=-1) * F.normalize(closing, dim=-1)).sum(-1).abs().mean()


def decomposed_rotation_loss(
    approach_target: torch.Tensor,
    closing_target: torch.Tensor,
    approach: torch.Tensor,
    closing: torch.Tensor,
    beta: tuple[float, float, float],
) -> dict[str, torch.Tensor]:
    """The paper's L_rot for (G, 3) targets and raw predictions."""
    terms = {name: value.mean() for name, value in decomposed_rotation_terms(approach_target, closing_target, approach, closing).items()}
    terms["orth"] = orthogonality(approach, closing)
    terms["rot"] = beta[0] * terms["off"] + beta[1] * terms["cos"] + beta[2] * terms["orth"]
    return {"rot": terms["rot"], "off": terms["off"], "cos": terms["cos"], "orth": terms["orth"]}


def rotation_matrices(approach: torch.Tensor, closing: torch.Tensor) -> torch.Tensor:
    """(G, 3, 3) R = [v_A, v_C, v_A x v_C] with Gram-Schmidt, differentiable."""
    a = F.normalize(approach, dim=-1)
    c = F.normalize(closing - (closing * a).sum(-1, keepdim=True) * a, dim=-1)
    return torch.stack([a, c, torch.cross(a, c, dim=-1)], dim=-1)


def rotation_angle(target: torch.Tensor, predicted: torch.Tensor) -> torch.Tensor:
    """Geodesic angle arccos((trace(R R^T) - 1) / 2) between rotation batches."""
    cosine = ((target * predicted).sum((-1, -2)) - 1.0) / 2.0
    return torch.arccos(cosine.clamp(-1.0 + 1e-6, 1.0 - 1e-6))


def quaternion_angle(
    approach_target: torch.Tensor, closing_target: torch.Tensor, approach: torch.Tensor, closing: torch.Tensor
) -> torch.Tensor:
    """Per-grasp angle between the rotations, up to the jaw symmetry (inputs broadcast: (..., 3))."""
    approach, closing = torch.broadcast_tensors(approach, closing)
    approach_target, closing_target = torch.broadcast_tensors(approach_target, closing_target)
    shape = torch.broadcast_shapes(approach.shape, approach_target.shape)[:-1]
    predicted = rotation_matrices(approach.expand(*shape, 3).reshape(-1, 3), closing.expand(*shape, 3).reshape(-1, 3))
    target = rotation_matrices(approach_target.expand(*shape, 3).reshape(-1, 3), closing_target.expand(*shape, 3).reshape(-1, 3))
    flipped = target * torch.tensor([1.0, -1.0, -1.0], device=target.device)  # 180 deg about v_A
    return torch.minimum(rotation_angle(target, predicted), rotation_angle(flipped, predicted)).reshape(shape)


def quaternion_rotation_loss(
    approach_target: torch.Tensor, closing_target: torch.Tensor, approach: torch.Tensor, closing: torch.Tensor
) -> dict[str, torch.Tensor]:
    """The ablation's L_quat: mean angle between the rotations, up to the jaw symmetry."""
    angle = quaternion_angle(approach_target, closing_target, approach, closing).mean()
    return {"rot": angle, "angle": angle}


def candidate_targets(batch: dict[str, torch.Tensor], graspable: torch.Tensor, labels: str) -> dict[str, torch.Tensor]:
    """(G, K[, 3]) targets of the graspable points and their (G, K) validity. Without candidate
    arrays in the batch (or with ``labels == "single"``) K = 1: the primary grasp."""
    if labels == "multi" and "cand_valid" in batch:
        return {name: batch[f"cand_{name}"][graspable] for name in ("approach", "closing", "width", "depth", "score", "valid")}
    targets = {name: batch[name][graspable].unsqueeze(1) for name in ("approach", "closing", "width", "depth", "score")}
    targets["valid"] = torch.ones(targets["width"].shape, dtype=torch.bool, device=targets["width"].device)
    return targets


@functools.lru_cache(maxsize=4)
def _bin_directions(count: int) -> torch.Tensor:
    return torch.from_numpy(fibonacci_sphere(count)).float()


def approach_bin_loss(logits: torch.Tensor, approach: torch.Tensor, valid: torch.Tensor, radius_deg: float) -> torch.Tensor:
    """-log P(a positive bin) per point: logits (G, V), candidate approaches (G, K, 3), valid (G, K)."""
    directions = _bin_directions(logits.shape[-1]).to(logits.device)
    cosine = approach @ directions.T  # (G, K, V)
    nearest = cosine >= cosine.max(dim=-1, keepdim=True).values
    positive = ((cosine >= math.cos(math.radians(radius_deg))) | nearest) & valid[..., None]
    return positive_bin_loss(logits, positive.any(dim=1))


def positive_bin_loss(logits: torch.Tensor, positive: torch.Tensor) -> torch.Tensor:
    """-log of the softmax mass on the positive bins, per row: logits and positive (G, V)."""
    return torch.logsumexp(logits, -1) - torch.logsumexp(logits.masked_fill(~positive, -torch.inf), -1)


def closing_bin_loss(
    logits: torch.Tensor, approach: torch.Tensor, targets: dict[str, torch.Tensor], approach_radius_deg: float, radius_deg: float
) -> torch.Tensor:
    """-log P(a positive jaw-line bin) per point: logits (G, B), the chosen unit approaches
    (G, 3), the candidates' (G, K, 3) approach / closing and (G, K) validity."""
    nearness = torch.where(targets["valid"], (targets["approach"] * approach[:, None]).sum(-1), -torch.inf)
    counted = (nearness >= math.cos(math.radians(approach_radius_deg))) | (nearness >= nearness.max(dim=1, keepdim=True).values)
    u, w = closing_reference(approach)
    closing = targets["closing"]
    angle = torch.atan2((closing * w[:, None]).sum(-1), (closing * u[:, None]).sum(-1))  # (G, K)
    offset = angle[..., None] - closing_bin_angles(logits.shape[-1], logits.device)  # (G, K, B)
    distance = torch.remainder(offset + math.pi / 2, math.pi) - math.pi / 2  # the jaw line is sign-free
    distance = distance.abs()
    nearest = distance <= distance.min(dim=-1, keepdim=True).values
    positive = ((distance <= math.radians(radius_deg)) | nearest) & (counted & targets["valid"])[..., None]
    return positive_bin_loss(logits, positive.any(dim=1))


def teacher_approaches(batch: dict[str, torch.Tensor], directions: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
    """(B, N, 3): for each point, the approach of one of its valid candidates drawn at random,
    snapped to the nearest of ``directions`` (V, 3), the bins the network chooses from; zero where
    a point has no valid candidate."""
    valid = batch["cand_valid"].bool()
    weights = valid.float().flatten(0, -2) + 1e-9  # rows without a candidate draw anything; masked below
    drawn = torch.multinomial(weights, 1, generator=generator).reshape(valid.shape[:-1])
    approach = batch["cand_approach"].gather(-2, drawn[..., None, None].expand(*drawn.shape, 1, 3))[..., 0, :]
    snapped = directions[(approach @ directions.T).argmax(-1)]
    return snapped * valid.any(-1, keepdim=True)


def binned_rotation_loss(
    outputs: dict[str, torch.Tensor], targets: dict[str, torch.Tensor], graspable: torch.Tensor, config: LossConfig
) -> dict[str, torch.Tensor]:
    """Approach-bin, closing, width, depth and score terms of a network that classifies v_A."""
    about = outputs.get("closing_about", outputs["approach"])[graspable].unsqueeze(1)  # what v_C was predicted about
    approach, closing = outputs["approach"][graspable].unsqueeze(1), outputs["closing"][graspable].unsqueeze(1)
    nearness = (targets["approach"] * about).sum(-1)
    terms = {
        "rot_bins": approach_bin_loss(
            outputs["approach_logits"][graspable], targets["approach"], targets["valid"], config.approach_bin_radius_deg
        ).mean(),
    }
    if "closing_logits" in outputs:
        terms["rot_closing_bins"] = closing_bin_loss(
            outputs["closing_logits"][graspable], about[:, 0], targets, config.approach_bin_radius_deg, config.closing_bin_radius_deg
        ).mean()
        terms["rot"] = config.approach_bin_weight * terms["rot_bins"] + config.closing_bin_weight * terms["rot_closing_bins"]
        nearness = nearness + (targets["closing"] * closing).sum(-1).abs()
    chosen = torch.where(targets["valid"], nearness, -torch.inf).argmax(dim=1, keepdim=True)
    if "closing_logits" not in outputs:
        closing_target = targets["closing"].gather(1, chosen[..., None].expand(-1, -1, 3))
        terms["rot_off"] = closing_offset(closing_target, closing).mean()
        terms["rot_cos"] = -(closing_target * F.normalize(closing, dim=-1)).sum(-1).abs().mean()
        terms["rot_orth"] = orthogonality(approach, closing)
        terms["rot"] = (
            config.beta[0] * terms["rot_off"]
            + config.beta[1] * terms["rot_cos"]
            + config.beta[2] * terms["rot_orth"]
            + config.approach_bin_weight * terms["rot_bins"]
        )
    for name in ("width", "depth", "score"):
        terms[name] = ((outputs[name][graspable] - targets[name].gather(1, chosen)[:, 0]) ** 2).mean()
    return terms


def grasp_pose_loss(
    outputs: dict[str, torch.Tensor], targets: dict[str, torch.Tensor], graspable: torch.Tensor, config: LossConfig
) -> dict[str, torch.Tensor]:
    """Rotation, width, depth and score terms, each point against its cheapest candidate."""
    if "approach_logits" in outputs:
        return binned_rotation_loss(outputs, targets, graspable, config)
    predicted = {name: outputs[name][graspable].unsqueeze(1) for name in ("approach", "closing", "width", "depth", "score")}
    if config.rotation == "decomposed":
        per_candidate = decomposed_rotation_terms(targets["approach"], targets["closing"], predicted["approach"], predicted["closing"])
        rotation_cost = config.beta[0] * per_candidate["off"] + config.beta[1] * per_candidate["cos"]
    else:
        per_candidate = {"angle": quaternion_angle(targets["approach"], targets["closing"], predicted["approach"], predicted["closing"])}
        rotation_cost = per_candidate["angle"]
    for name in ("width", "depth", "score"):
        per_candidate[name] = (predicted[name] - targets[name]) ** 2
    cost = rotation_cost + sum(weight * per_candidate[name] for name, weight in zip(("width", "depth", "score"), config.gamma))
    chosen = torch.where(targets["valid"], cost, torch.inf).argmin(dim=1, keepdim=True)
    terms = {name: value.gather(1, chosen).mean() for name, value in per_candidate.items()}
    if config.rotation == "decomposed":
        terms["orth"] = orthogonality(predicted["approach"], predicted["closing"])
        terms["rot"] = config.beta[0] * terms["off"] + config.beta[1] * terms["cos"] + config.beta[2] * terms["orth"]
        terms = {("rot_" + name if name in ("off", "cos", "orth") else name): value for name, value in terms.items()}
    else:
        terms["rot"] = terms["rot_angle"] = terms.pop("angle")
    return terms


def weighted_cross_entropy(logits: torch.Tensor, target: torch.Tensor, weights: tuple[float, float]) -> torch.Tensor:
    """Class-weighted CE, normalized by the summed weights (PyTorch's weighted mean)."""
    return F.cross_entropy(logits, target.long(), weight=torch.tensor(weights, device=logits.device))


def sscl_loss(outputs: dict[str, torch.Tensor], batch: dict[str, torch.Tensor], config: LossConfig) -> dict[str, torch.Tensor]:
    """All terms (each a scalar tensor) and their weighted sum under ``"total"``.

    ``outputs`` come from ``SSCLNet`` (B, N, k); ``batch`` holds the per-point labels
    (B, N[, 3]) of ``model.training.dataset``.
    """
    terms: dict[str, torch.Tensor] = {}
    graspable = batch["graspable"].bool()
    terms["gp"] = weighted_cross_entropy(outputs["graspable_logits"].reshape(-1, 2), graspable.reshape(-1), config.graspable_weights)
    total = terms["gp"]

    if graspable.any():
        terms.update(grasp_pose_loss(outputs, candidate_targets(batch, graspable, config.labels), graspable, config))
        total = total + terms["rot"] + sum(weight * terms[name] for name, weight in zip(("width", "depth", "score"), config.gamma))

    if config.segmentation:
        semantic = F.cross_entropy(outputs["semantic_logits"].reshape(-1, 2), batch["semantic"].reshape(-1).long(), reduction="none")
        weights = batch["row_weights"].reshape(-1) if config.semantic_per_point and "row_weights" in batch else torch.ones_like(semantic)
        if config.off_support_background_weight != 1.0 and "off_support" in batch:
            structure = batch["off_support"].reshape(-1).bool() & (batch["semantic"].reshape(-1) == 0)
            weights = torch.where(structure, weights * config.off_support_background_weight, weights)
        terms["sem"] = (semantic * weights).sum() / weights.sum().clamp(min=1e-12)
        parts = [
            discriminative_loss(embedding, instance, config.delta_v, config.delta_d, config.alpha)
            for embedding, instance in zip(outputs["embedding"], batch["instance"])
        ]
        for name in ("var", "dist", "reg"):
            terms[name] = torch.stack([part[name] for part in parts]).mean()
        terms["ins"] = terms["var"] + terms["dist"] + config.alpha * terms["reg"]
        total = total + terms["sem"] + terms["ins"]

    if config.collision and graspable.any():
        logits = outputs["collision_free_logits"][graspable]
        collision_free = ~batch["collision"].bool()[graspable]
        terms["coll"] = F.cross_entropy(logits, collision_free.long())
        total = total + terms["coll"]

    terms["total"] = total
    return terms


def head_losses(terms: dict[str, torch.Tensor], config: LossConfig) -> dict[str, torch.Tensor]:
    """The weighted share of ``terms["total"]`` that each decoder's outputs carry."""
    heads = {"grasp": terms["gp"]}
    if "rot" in terms:
        heads["grasp"] = heads["grasp"] + terms["rot"] + sum(w * terms[n] for n, w in zip(("width", "depth", "score"), config.gamma))
    if "sem" in terms:
        heads["segmentation"] = terms["sem"] + terms["ins"]
    if "coll" in terms:
        heads["collision"] = terms["coll"]
    return heads
