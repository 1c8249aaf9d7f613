"""The SSCL network (paper Table I): a PointNet++ encoder and three separate decoders.

Encoder: SA(1024, 0.1, [32,32,64]) -> SA(256, 0.2, [64,64,128]) -> SA(64, 0.4, [128,128,256])
-> SA(None, None, [256,256,512]). Each decoder: FP[256,256] -> FP[256,256] -> FP[256,128] ->
FP[128,128,128], then its heads:

* segmentation: MLP(128,128,2) semantic logits, MLP(128,128,16) instance embedding;
* grasp: MLP(128,128,2) graspable logits, MLP(128,128,6) v_A and v_C, MLP(128,128,3) width,
  depth, score; or, with ``NetworkConfig.approach_bins`` = V > 0, MLP(128,128,V) logits over V
  fixed approach directions (a Fibonacci sphere) and MLP(131,128,3) v_C given the chosen
  approach (its direction appended to the features). A regressed v_A averages the several good
  approaches of a point; a classification picks one of them (graspnet-baseline scores 300 views).
  With ``NetworkConfig.closing_bins`` = B > 0 as well, v_C is a choice too: MLP(131,128,B) logits
  over B angles of the jaw line about the chosen approach (180 deg / B apart, graspnet-baseline
  uses 12), measured from a reference axis that depends on the approach only
  (``closing_reference``), since a regressed v_C averages a point's several good jaw lines.
  With ``NetworkConfig.choice_radius_deg`` > 0, each bin is picked by the probability within that
  angle of it (``choose_bin``) instead of by its own; with ``NetworkConfig.normal_prior`` = k > 0
  (and normals as inputs), approach bins are picked from the logits plus k cos(bin, -normal);
* collision: MLP(128,128,2) logits, class 1 = collision-free.

Neighbours per ball: 32 at every level (PointNet++'s segmentation setting). At 20,000 points a
0.1 m ball holds hundreds of points, so 32 is a sample of it; more costs time in the first level
(the largest tensor of the encoder) without changing the receptive field.

The ablations of the paper's Table II drop the segmentation and/or collision decoders
(``NetworkConfig.segmentation`` / ``.collision``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import torch
import torch.nn.functional as F
from torch import nn

from model.geometry.frames import fibonacci_sphere
from model.geometry.pointcloud import NORMAL_FEATURES
from model.net.pointnet2 import FeaturePropagation, LevelSpec, PointGeometry, PointMLP, SetAbstraction

FEATURE_CHANNELS = 6  # RGB + normalized xyz (+ 3 with NetworkConfig.normals, + 1 with NetworkConfig.height)
EMBEDDING_DIM = 16

ENCODER_LEVELS = (
    LevelSpec(1024, 0.1, 32, (32, 32, 64)),
    LevelSpec(256, 0.2, 32, (64, 64, 128)),
    LevelSpec(64, 0.4, 32, (128, 128, 256)),
    LevelSpec(None, None, None, (256, 256, 512)),
)
DECODER_WIDTHS = ((256, 256), (256, 256), (256, 128), (128, 128, 128))


@dataclass(frozen=True)
class NetworkConfig:
    segmentation: bool = True
    collision: bool = True
    normals: bool = False  # estimated surface normals as three more input features
    # with normals: trained on normals from the depth image's grid, which the planner then uses for
    # RGB-D input (pointcloud.grid_normals; a k-d tree's are still used for point clouds)
    grid_normals: bool = False
    height: bool = False  # each point's signed height above the support plane (model.geometry.support), one more, last
    # metres per unit of the height input: the network reads height / height_unit. Adam moves a
    # weight by about the learning rate per step whatever its input's scale, so a centimetre-scale
    # cue given in metres stays too weak to learn (#23: a 2,700-step fine-tune ignored it)
    height_unit: float = 1.0
    approach_bins: int = 0  # > 0: classify v_A over this many directions instead of regressing it
    closing_bins: int = 0  # > 0 (with approach_bins): classify v_C's angle about v_A over 180 deg
    # > 0: a bin is chosen by the probability within this angle of it, not by its own (below)
    choice_radius_deg: float = 0.0
    # > 0 (with normals and approach_bins): approach bins are chosen from the logits plus this
    # times the cosine to the direction into the surface (against the normal feature): the
    # network's distribution times a von Mises-Fisher prior about the normal rule
    normal_prior: float = 0.0
    # with choice_radius_deg: v_A is the probability-weighted mean direction of the chosen bin's
    # neighbourhood instead of the bin itself (the bins are ~12 deg apart; the mean is not a bin)
    refine_approach: bool = False
    levels: tuple[LevelSpec, ...] = field(default=ENCODER_LEVELS)

    def __post_init__(self) -> None:
        if self.closing_bins and not self.approach_bins:
            raise ValueError("network.closing_bins needs network.approach_bins: the angle is measured about a chosen approach")
        if self.normal_prior and not (self.normals and self.approach_bins):
            raise ValueError("network.normal_prior needs network.normals and network.approach_bins: it weighs bins by the normal feature")
        if self.grid_normals and not self.normals:
            raise ValueError("network.grid_normals needs network.normals: it says where the normal features come from")
        if not self.height_unit > 0:
            raise ValueError(f"network.height_unit must be a positive length in metres, got {self.height_unit}")

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, values: dict) -> NetworkConfig:
        values = dict(values)
        if "levels" in values:
            values["levels"] = tuple(
                LevelSpec(level["centroids"], level["radius"], level["neighbours"], tuple(level["widths"])) for level in values["levels"]
            )
        return cls(**values)


class Decoder(nn.Module):
    """Four feature-propagation steps from the global feature back to every input point."""

    def __init__(self, encoder_widths: list[int]):
        super().__init__()
        # encoder_widths: channels at levels 0 (input features) .. 4 (global)
        layers, sparse = [], encoder_widths[-1]
        for step, widths in enumerate(DECODER_WIDTHS):
            skip = encoder_widths[len(encoder_widths) - 2 - step]
            layers.append(FeaturePropagation(sparse + skip, widths))
            sparse = widths[-1]
        self.layers = nn.ModuleList(layers)

    def forward(self, geometry: PointGeometry, encoded: list[torch.Tensor], rows: torch.Tensor | None = None) -> torch.Tensor:
        """(B, N, 128) features of every input point, or (R, 128) of the flat ``rows`` only: the
        coarse levels are cheap, the last step is where the per-point cost is."""
        features = encoded[-1]
        last = len(self.layers) - 1
        for step, layer in enumerate(self.layers):
            dense_level = len(encoded) - 2 - step
            features = layer(geometry.interpolation[dense_level], features, encoded[dense_level], rows if step == last else None)
            if step < last or rows is None:
                features = features.reshape(*encoded[dense_level].shape[:2], features.shape[-1])
        return features


def closing_reference(approach: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Unit vectors (u, w) spanning the plane normal to each unit approach (..., 3): u is the
    camera x axis made orthogonal to the approach (the y axis when the approach is within 25 deg
    of x), w = approach x u. A jaw line at angle t about the approach is cos t u + sin t w."""
    axes = torch.eye(3, dtype=approach.dtype, device=approach.device)
    reference = torch.where(approach[..., :1].abs() > 0.9, axes[1], axes[0])
    u = F.normalize(reference - (reference * approach).sum(-1, keepdim=True) * approach, dim=-1)
    return u, torch.cross(approach, u, dim=-1)


def closing_bin_angles(count: int, device: torch.device | None = None) -> torch.Tensor:
    """(count,) bin centres in [0, pi): the jaw line is symmetric, so 180 deg covers it."""
    return (torch.arange(count, device=device) + 0.5) * (math.pi / count)


def neighbourhood(angles: torch.Tensor, radius_deg: float) -> torch.Tensor:
    """(K, K) 0/1 matrix of the bins within ``radius_deg`` of each other, from their pairwise
    ``angles`` (radians). Probabilities (..., K) @ it sum each bin's neighbourhood."""
    return (angles <= math.radians(radius_deg) + 1e-6).float()


def choose_bin(logits: torch.Tensor, neighbours: torch.Tensor | None, probabilities: torch.Tensor | None = None) -> torch.Tensor:
    """The bin of each row of ``logits`` (..., K): the largest, or, with ``neighbours``, the one
    whose neighbourhood holds the most probability. The losses reward probability anywhere near a
    good grasp, so the mass is spread over neighbouring bins, and a lone peak beside a broad mode
    is the worse pick (on 40 held-out views: 1.1 deg on v_A, 1.1 on v_C; docs/TRAINING.md).
    ``probabilities``: the logits' softmax where the caller has it already."""
    logits = logits.detach()
    if neighbours is None:
        return logits.argmax(-1)
    return neighbourhood_sums(logits.softmax(-1) if probabilities is None else probabilities, neighbours).argmax(-1)


def neighbourhood_sums(probabilities: torch.Tensor, neighbours: torch.Tensor) -> torch.Tensor:
    """``probabilities`` (..., K) @ ``neighbours`` (K, K, a symmetric 0/1 ``neighbourhood``) as a
    sparse product: an approach bin has about 8 of the 300 as neighbours, so the dense product
    (9.7 ms of a 1280 x 720 forward) was 97 % multiplications by zero."""
    flat = probabilities.reshape(-1, probabilities.shape[-1])
    return torch.sparse.mm(neighbours.to_sparse_csr(), flat.T.contiguous()).T.reshape(probabilities.shape)


def neighbour_table(neighbours: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Each bin's neighbours (a ``neighbourhood``) as indices (K, M), padded with the bin itself,
    and 1 where an index is a neighbour, 0 where it is padding (K, M)."""
    counts = neighbours.sum(1).long()
    inside = torch.arange(int(counts.max()))[None] < counts[:, None]
    first = torch.argsort(-neighbours, dim=1, stable=True)[:, : inside.shape[1]]  # the neighbours first, in bin order
    return torch.where(inside, first, torch.arange(len(neighbours))[:, None]), inside.float()


def head(outputs: int) -> PointMLP:
    """MLP(128, 128, outputs) on per-point 128-d decoder features."""
    return PointMLP([128, 128, 128, outputs], final_activation=False)


class SSCLNet(nn.Module):
    """Outputs are channels last: (B, N, k) per point; or (R, k) for ``rows`` in ``grasp_at``."""

    def __init__(self, config: NetworkConfig = NetworkConfig()):
        super().__init__()
        self.config = config
        channels = [FEATURE_CHANNELS + 3 * config.normals + config.height]
        encoder = []
        for level in config.levels:
            encoder.append(SetAbstraction(level, channels[-1]))
            channels.append(level.widths[-1])
        self.encoder = nn.ModuleList(encoder)
        self.grasp_decoder = Decoder(channels)
        self.graspable_head, self.grasp_values_head = head(2), head(3)
        if config.approach_bins:
            self.approach_head = head(config.approach_bins)
            if config.closing_bins:  # its own name: weights with a regressed v_C still initialize the rest
                self.closing_bin_head = PointMLP([128 + 3, 128, 128, config.closing_bins], final_activation=False)
            else:
                self.closing_head = PointMLP([128 + 3, 128, 128, 3], final_activation=False)
            directions = torch.from_numpy(fibonacci_sphere(config.approach_bins)).float()
            self.register_buffer("approach_directions", directions, persistent=False)
            approach_neighbours = closing_neighbours = None
            if config.choice_radius_deg > 0:
                approach_neighbours = neighbourhood(torch.arccos((directions @ directions.T).clamp(-1, 1)), config.choice_radius_deg)
                if config.closing_bins:
                    steps = torch.arange(config.closing_bins)
                    apart = (steps[:, None] - steps[None]).abs()
                    apart = torch.minimum(apart, config.closing_bins - apart) * (math.pi / config.closing_bins)  # 180 deg periodic
                    closing_neighbours = neighbourhood(apart, config.choice_radius_deg)
            self.register_buffer("approach_neighbours", approach_neighbours, persistent=False)
            table = (None, None) if approach_neighbours is None else neighbour_table(approach_neighbours)
            self.register_buffer("approach_neighbour_index", table[0], persistent=False)
            self.register_buffer("approach_neighbour_inside", table[1], persistent=False)
            self.register_buffer("closing_neighbours", closing_neighbours, persistent=False)
        else:
            self.rotation_head = head(6)
        if config.segmentation:
            self.segmentation_decoder = Decoder(channels)
            self.semantic_head, self.embedding_head = head(2), head(EMBEDDING_DIM)
        if config.collision:
            self.collision_decoder = Decoder(channels)
            self.collision_head = head(2)

    def encode(self, xyz: torch.Tensor, features: torch.Tensor, scan_seed: int = 0) -> tuple[PointGeometry, list[torch.Tensor]]:
        """xyz (B, N, 3) camera-frame metres, features (B, N, 6) -> geometry and per-level features.
        ``scan_seed`` picks the neighbourhood sample (``PointGeometry.build``)."""
        geometry = PointGeometry.build(xyz, list(self.config.levels), scan_seed)
        if self.config.height and self.config.height_unit != 1.0:
            features = torch.cat([features[..., :-1], features[..., -1:] / self.config.height_unit], dim=-1)
        encoded = [features]
        for depth, layer in enumerate(self.encoder):
            encoded.append(layer(geometry, depth, encoded[-1]))
        return geometry, encoded

    def segment(self, geometry: PointGeometry, encoded: list[torch.Tensor], rows: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """Segmentation outputs at every point, or only at flat ``rows`` into B * N."""
        features = self.segmentation_decoder(geometry, encoded, rows)
        return {"semantic_logits": self.semantic_head(features), "embedding": self.embedding_head(features)}

    def grasp_at(
        self,
        geometry: PointGeometry,
        encoded: list[torch.Tensor],
        rows: torch.Tensor | None = None,
        closing_about: torch.Tensor | None = None,
    ) -> dict[str, torch.Tensor]:
        """Grasp (and collision) outputs at every point, or only at flat ``rows`` into B * N;
        ``closing_about``: see ``forward``."""
        grasp = self.grasp_decoder(geometry, encoded, rows)
        values = self.grasp_values_head(grasp)
        inward = None
        if self.config.normal_prior:
            inward = -encoded[0][..., NORMAL_FEATURES]
            inward = inward.reshape(-1, 3)[rows] if rows is not None else inward
        outputs = {
            "graspable_logits": self.graspable_head(grasp),
            **self._rotation(grasp, closing_about, inward),
            "width": values[..., 0],
            "depth": values[..., 1],
            "score": values[..., 2],
        }
        if self.config.collision:
            outputs["collision_free_logits"] = self.collision_head(self.collision_decoder(geometry, encoded, rows))
        return outputs

    def _rotation(
        self, grasp: torch.Tensor, closing_about: torch.Tensor | None = None, inward: torch.Tensor | None = None
    ) -> dict[str, torch.Tensor]:
        """v_A and v_C from the grasp features: regressed, or v_A the best of the approach bins and
        v_C predicted (regressed or the best angle bin) given it, or given ``closing_about`` where
        that is a unit vector (training's teacher forcing; it is then returned as well).
        ``inward``: the directions into the surface that ``normal_prior`` weighs the bins by."""
        if not self.config.approach_bins:
            rotation = self.rotation_head(grasp)
            return {"approach": rotation[..., :3], "closing": rotation[..., 3:]}
        logits = self.approach_head(grasp)
        weighed = logits if inward is None else logits + self.config.normal_prior * (inward @ self.approach_directions.T)
        # One softmax for both the choice and the refinement.
        probabilities = None if self.approach_neighbours is None else weighed.detach().softmax(-1)
        chosen = choose_bin(weighed, self.approach_neighbours, probabilities)
        approach = self.approach_directions[chosen]
        if self.config.refine_approach and probabilities is not None:
            # The chosen bin's neighbours only: gathering all 300 bins' rows cost 5x as long.
            index = self.approach_neighbour_index[chosen]
            mass = probabilities.gather(-1, index) * self.approach_neighbour_inside[chosen]
            approach = F.normalize((mass.unsqueeze(-1) * self.approach_directions[index]).sum(-2), dim=-1)
        about = approach
        if closing_about is not None:
            closing_about = closing_about.reshape(approach.shape)
            about = torch.where(closing_about.norm(dim=-1, keepdim=True) > 0.5, closing_about, approach)
        conditioned = torch.cat([grasp, about], dim=-1)
        outputs = {"approach_logits": logits, "approach": approach}
        if closing_about is not None:
            outputs["closing_about"] = about
        if not self.config.closing_bins:
            return {**outputs, "closing": self.closing_head(conditioned)}
        closing_logits = self.closing_bin_head(conditioned)
        angle = closing_bin_angles(self.config.closing_bins, grasp.device)[choose_bin(closing_logits, self.closing_neighbours)]
        u, w = closing_reference(about)
        closing = torch.cos(angle)[..., None] * u + torch.sin(angle)[..., None] * w
        return {**outputs, "closing_logits": closing_logits, "closing": closing}

    def forward(
        self, xyz: torch.Tensor, features: torch.Tensor, rows: torch.Tensor | None = None, closing_about: torch.Tensor | None = None
    ) -> dict[str, torch.Tensor]:
        """Every output at every point, (B, N, k); or, given ``rows`` (B, R) point indices, at those
        points only, (B, R, k). The encoder and the coarse decoder levels see the whole cloud either
        way; training decodes a sample of points, since the last level is most of the cost.
        ``closing_about`` (B, N or R, 3): with approach bins, the approaches to predict v_C about
        instead of the chosen ones where they are unit vectors (zero elsewhere)."""
        geometry, encoded = self.encode(xyz, features)
        flat = None if rows is None else (rows + torch.arange(len(rows), device=rows.device)[:, None] * xyz.shape[1]).reshape(-1)
        outputs = self.grasp_at(geometry, encoded, flat, closing_about)
        if self.config.segmentation:
            outputs.update(self.segment(geometry, encoded, flat))
        if rows is not None:
            outputs = {name: value.reshape(*rows.shape, *value.shape[1:]) for name, value in outputs.items()}
        return outputs


def parameter_count(network: nn.Module) -> int:
    return sum(parameter.numel() for parameter in network.parameters())


def fuse_for_inference(network: SSCLNet) -> SSCLNet:
    """Fold every batch norm into the linear layer before it (eval mode; same outputs up to float
    rounding, one pass over each activation fewer). Returns the network, modified."""
    from torch.nn.utils.fusion import fuse_linear_bn_eval

    network.eval()
    for module in list(network.modules()):
        if not isinstance(module, PointMLP):
            continue
        layers, fused, index = list(module), [], 0
        while index < len(layers):
            layer = layers[index]
            following = layers[index + 1] if index + 1 < len(layers) else None
            if isinstance(layer, nn.Linear) and isinstance(following, nn.BatchNorm1d):
                fused.append(fuse_linear_bn_eval(layer, following))
                index += 2
            else:
                fused.append(layer)
                index += 1
        for name in list(module._modules):
            del module._modules[name]
        for position, layer in enumerate(fused):
            module.add_module(str(position), layer)
    return network


PRECISIONS = ("auto", "float32", "bfloat16")
NATIVE_BFLOAT16_FLAGS = ("avx512_bf16", "amx_bf16")  # /proc/cpuinfo flags of a CPU with bfloat16 dot products


def native_bfloat16(cpuinfo: Path = Path("/proc/cpuinfo")) -> bool:
    """Whether this CPU multiplies bfloat16 matrices in hardware (AVX-512 BF16 or AMX). Without
    them oneDNN emulates bfloat16, slower than float32; where the flags cannot be read, no."""
    try:
        flags = next((line.split(":", 1)[1].split() for line in cpuinfo.read_text().splitlines() if line.startswith("flags")), [])
    except OSError:
        return False
    return any(flag in flags for flag in NATIVE_BFLOAT16_FLAGS)


def resolve_precision(precision: str, device: torch.device) -> torch.dtype:
    """The dtype of the shared MLPs' matrix products for ``precision`` (one of ``PRECISIONS``):
    ``auto`` is bfloat16 on a CPU that has it natively, else float32."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}, got {precision!r}")
    if precision == "auto":
        return torch.bfloat16 if device.type == "cpu" and native_bfloat16() else torch.float32
    return getattr(torch, precision)


def set_precision(network: SSCLNet, dtype: torch.dtype) -> SSCLNet:
    """Cast the weights of every shared MLP to ``dtype``, in place: their matrix products run in
    it, and the geometry, buffers and outputs stay float32 (``PointMLP``). Returns the network."""
    for module in network.modules():
        if isinstance(module, PointMLP):
            module.to(dtype)
    return network
