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
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F


@dataclass(frozen=True)
class LossConfig:
    delta_v: float = 0.5
    delta_d: float = 1.5
    alpha: float = 0.01
    graspable_weights: tuple[float, float] = (1.0, 5.0)
    beta: tuple[float, float, float] = (5.0, 1.0, 1.0)
    gamma: tuple[float, float, float] = (100.0, 1000.0, 10.0)
    rotation: str = "decomposed"  # or "quaternion": the paper's quaternion-angle ablation
    segmentation: bool = True
    collision: bool = True

    def __post_init__(self) -> None:
        if self.rotation not in ("decomposed", "quaternion"):
            raise ValueError(f"loss.rotation must be 'decomposed' or 'quaternion', got {self.rotation!r}")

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


def decomposed_rotation_loss(
    approach_target: torch.Tensor,
    closing_target: torch.Tensor,
    approach: torch.Tensor,
    closing: torch.Tensor,
    beta: tuple[float, float, float],
) -> dict[str, torch.Tensor]:
    """The paper's L_rot for (G, 3) targets and raw predictions."""
    approach_unit, closing_unit = F.normalize(approach, dim=-1), F.normalize(closing, dim=-1)
    offset = torch.linalg.norm(approach_target - approach, dim=-1).mean() + closing_offset(closing_target, closing).mean()
    cosine = -(approach_target * approach_unit).sum(-1).abs().mean() - (closing_target * closing_unit).sum(-1).abs().mean()
    orthogonality = (approach_unit * closing_unit).sum(-1).abs().mean()
    total = beta[0] * offset + beta[1] * cosine + beta[2] * orthogonality
    return {"rot": total, "off": offset, "cos": cosine, "orth": orthogonality}


def rotation_matrices(approach: torch.Tensor, closing: torch.Tensor) -> torch.Tensor:
    """(G, 3, 3) R = [v_A, v_C, v_A x v_C] with Gram-Schmidt, differentiable."""
    a = F.normalize(approach, dim=-1)
    c = F.normalize(closing - (closing * a).sum(-1, keepdim=True) * a, dim=-1)
    return torch.stack([a, c, torch.cross(a, c, dim=-1)], dim=-1)


def rotation_angle(target: torch.Tensor, predicted: torch.Tensor) -> torch.Tensor:
    """Geodesic angle arccos((trace(R R^T) - 1) / 2) between rotation batches."""
    cosine = ((target * predicted).sum((-1, -2)) - 1.0) / 2.0
    return torch.arccos(cosine.clamp(-1.0 + 1e-6, 1.0 - 1e-6))


def quaternion_rotation_loss(
    approach_target: torch.Tensor, closing_target: torch.Tensor, approach: torch.Tensor, closing: torch.Tensor
) -> dict[str, torch.Tensor]:
    """The ablation's L_quat: mean angle between the rotations, up to the jaw symmetry."""
    predicted = rotation_matrices(approach, closing)
    target = rotation_matrices(approach_target, closing_target)
    flipped = target * torch.tensor([1.0, -1.0, -1.0], device=target.device)  # 180 deg about v_A
    angle = torch.minimum(rotation_angle(target, predicted), rotation_angle(flipped, predicted)).mean()
    return {"rot": angle, "angle": angle}


def weighted_cross_entropy(logits: torch.Tensor, target: torch.Tensor, weights: tuple[float, float]) -> torch.Tensor:
    """Class-weighted CE, normalized by the summed weights (PyTorch's weighted mean)."""
    return F.cross_entropy(logits, target.long(), weight=torch.tensor(weights, device=logits.device))


def sscl_loss(outputs: dict[str, torch.Tensor], batch: dict[str, torch.Tensor], config: LossConfig) -> dict[str, torch.Tensor]:
    """All terms (each a scalar tensor) and their weighted sum under ``"total"``.

    ``outputs`` come from ``SSCLNet`` (B, N, k); ``batch`` holds the per-point labels
    (B, N[, 3]) of ``model.dataset``.
    """
    terms: dict[str, torch.Tensor] = {}
    graspable = batch["graspable"].bool()
    terms["gp"] = weighted_cross_entropy(outputs["graspable_logits"].reshape(-1, 2), graspable.reshape(-1), config.graspable_weights)
    total = terms["gp"]

    if graspable.any():
        approach, closing = outputs["approach"][graspable], outputs["closing"][graspable]
        approach_target, closing_target = batch["approach"][graspable], batch["closing"][graspable]
        if config.rotation == "decomposed":
            rotation = decomposed_rotation_loss(approach_target, closing_target, approach, closing, config.beta)
        else:
            rotation = quaternion_rotation_loss(approach_target, closing_target, approach, closing)
        terms.update({f"rot_{k}" if k != "rot" else "rot": v for k, v in rotation.items()})
        for name, weight in zip(("width", "depth", "score"), config.gamma):
            terms[name] = F.mse_loss(outputs[name][graspable], batch[name][graspable])
            total = total + weight * terms[name]
        total = total + rotation["rot"]

    if config.segmentation:
        terms["sem"] = F.cross_entropy(outputs["semantic_logits"].reshape(-1, 2), batch["semantic"].reshape(-1).long())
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
