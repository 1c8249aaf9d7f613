"""Each loss on hand-made tensors with known values."""

import math

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from model.geometry.frames import fibonacci_sphere, random_rotations
from model.net.network import closing_bin_angles, closing_reference
from model.training.losses import (
    LossConfig,
    approach_bin_loss,
    candidate_targets,
    closing_bin_loss,
    decomposed_rotation_loss,
    discriminative_loss,
    grasp_pose_loss,
    quaternion_rotation_loss,
    rotation_angle,
    rotation_matrices,
    sscl_loss,
    teacher_approaches,
    weighted_cross_entropy,
)

BETA = (5.0, 1.0, 1.0)


def test_variance_term_is_zero_inside_delta_v():
    # two instances; every embedding within 0.4 of its centre (delta_v = 0.5)
    embedding = torch.tensor([[0.0, 0.4, -0.4, 5.0, 5.3, 4.7], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]).T
    instance = torch.tensor([1, 1, 1, 2, 2, 2])
    terms = discriminative_loss(embedding, instance, 0.5, 1.5, 0.01)
    assert terms["var"].item() == 0.0
    assert terms["dist"].item() == 0.0  # centres 5 apart > 2 * delta_d = 3


def test_variance_term_known_value():
    # one instance at x = -1, +1: centre 0, distances 1, hinge (1 - 0.5)^2 = 0.25
    terms = discriminative_loss(torch.tensor([[-1.0], [1.0]]), torch.tensor([3, 3]), 0.5, 1.5, 0.01)
    assert terms["var"].item() == pytest.approx(0.25)
    assert terms["reg"].item() == pytest.approx(0.0)
    assert terms["dist"].item() == 0.0  # a single instance pushes against nothing


def test_distance_term_positive_when_centres_closer_than_2_delta_d():
    instance = torch.tensor([1, 2])
    close = discriminative_loss(torch.tensor([[0.0], [2.0]]), instance, 0.5, 1.5, 0.01)
    # C = 2: (1 / (C (C - 1))) * 2 * (3 - 2)^2 = 1
    assert close["dist"].item() == pytest.approx(1.0)
    far = discriminative_loss(torch.tensor([[0.0], [3.5]]), instance, 0.5, 1.5, 0.01)
    assert far["dist"].item() == 0.0
    assert far["reg"].item() == pytest.approx((0.0 + 3.5) / 2)


def test_background_points_are_ignored():
    embedding = torch.tensor([[100.0], [0.0], [0.0]])
    terms = discriminative_loss(embedding, torch.tensor([0, 1, 1]), 0.5, 1.5, 0.01)
    assert terms["var"].item() == 0.0 and terms["reg"].item() == 0.0


def _targets(count=64, seed=0):
    rotations = torch.tensor(random_rotations(np.random.default_rng(seed), count), dtype=torch.float32)
    rotations[rotations[:, 0, 1] < 0, :, 1:] *= -1  # canonical v_C
    return rotations[:, :, 0], rotations[:, :, 1]


def test_decomposed_rotation_loss_is_minimal_at_the_ground_truth():
    approach, closing = _targets()
    at_truth = decomposed_rotation_loss(approach, closing, approach, closing, BETA)
    # offset 0, cosine -2 (both |cos| = 1), orthogonality 0
    assert at_truth["rot"].item() == pytest.approx(-2.0, abs=1e-5)
    generator = torch.Generator().manual_seed(1)
    for _ in range(5):
        noisy_a = approach + 0.2 * torch.randn(approach.shape, generator=generator)
        noisy_c = closing + 0.2 * torch.randn(closing.shape, generator=generator)
        assert decomposed_rotation_loss(approach, closing, noisy_a, noisy_c, BETA)["rot"] > at_truth["rot"]


def test_rotation_losses_do_not_change_with_the_closing_flip():
    approach, closing = _targets()
    predicted_a, predicted_c = approach + 0.1, closing - 0.05
    decomposed = decomposed_rotation_loss(approach, closing, predicted_a, predicted_c, BETA)["rot"]
    assert decomposed_rotation_loss(approach, closing, predicted_a, -predicted_c, BETA)["rot"].item() == pytest.approx(decomposed.item())
    assert decomposed_rotation_loss(approach, -closing, predicted_a, predicted_c, BETA)["rot"].item() == pytest.approx(decomposed.item())
    quaternion = quaternion_rotation_loss(approach, closing, predicted_a, predicted_c)["rot"]
    assert quaternion_rotation_loss(approach, closing, predicted_a, -predicted_c)["rot"].item() == pytest.approx(
        quaternion.item(), abs=1e-5
    )


def test_orthogonality_term_is_zero_for_orthogonal_and_grows_with_alignment():
    approach = torch.tensor([[1.0, 0.0, 0.0]])
    orthogonal = decomposed_rotation_loss(approach, torch.tensor([[0.0, 1.0, 0.0]]), approach, torch.tensor([[0.0, 1.0, 0.0]]), BETA)
    tilted = decomposed_rotation_loss(approach, torch.tensor([[0.0, 1.0, 0.0]]), approach, torch.tensor([[0.5, 1.0, 0.0]]), BETA)
    assert orthogonal["orth"].item() == 0.0
    assert tilted["orth"].item() == pytest.approx(0.5 / math.sqrt(1.25))


def test_quaternion_angle_matches_the_geodesic_angle():
    approach, closing = _targets(8)
    target = rotation_matrices(approach, closing)
    turn = torch.tensor([[1, 0, 0], [0, math.cos(0.3), -math.sin(0.3)], [0, math.sin(0.3), math.cos(0.3)]])
    turned = target @ turn  # 0.3 rad about each grasp's own approach axis
    np.testing.assert_allclose(rotation_angle(target, turned).numpy(), 0.3, atol=1e-3)
    loss = quaternion_rotation_loss(approach, closing, turned[:, :, 0], turned[:, :, 1])["rot"]
    assert loss.item() == pytest.approx(0.3, abs=1e-3)


def test_weighted_cross_entropy_matches_a_hand_computation():
    logits = torch.tensor([[2.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    target = torch.tensor([0, 1, 1])
    log_p = F.log_softmax(logits, dim=1)
    weights = [1.0, 5.0, 5.0]
    expected = -(weights[0] * log_p[0, 0] + weights[1] * log_p[1, 1] + weights[2] * log_p[2, 1]) / sum(weights)
    assert weighted_cross_entropy(logits, target, (1.0, 5.0)).item() == pytest.approx(expected.item())


def _fake_batch_and_outputs(points=50):
    generator = torch.Generator().manual_seed(0)
    approach, closing = _targets(points)
    graspable = torch.zeros(1, points, dtype=torch.bool)
    graspable[0, :20] = True
    batch = {
        "graspable": graspable,
        "approach": approach[None],
        "closing": closing[None],
        "width": torch.full((1, points), 0.05),
        "depth": torch.full((1, points), 0.02),
        "score": torch.full((1, points), 0.8),
        "semantic": torch.ones(1, points, dtype=torch.long),
        "instance": torch.randint(1, 3, (1, points), generator=generator),
        "collision": torch.zeros(1, points, dtype=torch.bool),
    }
    outputs = {
        "graspable_logits": torch.randn(1, points, 2, generator=generator),
        "approach": approach[None].clone(),
        "closing": closing[None].clone(),
        "width": torch.full((1, points), 0.06),
        "depth": torch.full((1, points), 0.02),
        "score": torch.full((1, points), 0.8),
        "semantic_logits": torch.randn(1, points, 2, generator=generator),
        "embedding": torch.randn(1, points, 16, generator=generator),
        "collision_free_logits": torch.randn(1, points, 2, generator=generator),
    }
    return outputs, batch


def test_total_combines_the_terms_with_the_paper_weights():
    outputs, batch = _fake_batch_and_outputs()
    terms = sscl_loss(outputs, batch, LossConfig())
    assert terms["width"].item() == pytest.approx(0.01**2)
    expected = terms["gp"] + terms["rot"] + 100 * terms["width"] + 1000 * terms["depth"] + 10 * terms["score"]
    expected = expected + terms["sem"] + terms["var"] + terms["dist"] + 0.01 * terms["reg"] + terms["coll"]
    assert terms["total"].item() == pytest.approx(expected.item(), rel=1e-5)
    pose_only = sscl_loss(outputs, batch, LossConfig(segmentation=False, collision=False))
    assert "sem" not in pose_only and "coll" not in pose_only
    with pytest.raises(ValueError, match="rotation"):
        LossConfig(rotation="euler")


def _candidate_batch(count=6, candidates=4, seed=3):
    """Graspable points with ``candidates`` distinct valid grasps each (the last one padding)."""
    generator = torch.Generator().manual_seed(seed)
    approach, closing = _targets(count * candidates)
    shape = (1, count, candidates)
    batch = {
        "graspable": torch.ones(1, count, dtype=torch.bool),
        "cand_approach": approach.reshape(*shape, 3),
        "cand_closing": closing.reshape(*shape, 3),
        "cand_width": 0.02 + 0.06 * torch.rand(shape, generator=generator),
        "cand_depth": torch.full(shape, 0.02),
        "cand_score": torch.full(shape, 0.8),
        "cand_valid": torch.ones(shape, dtype=torch.bool),
    }
    batch["cand_valid"][..., -1] = False
    for name in ("approach", "closing", "width", "depth", "score"):  # the primary = candidate 0
        batch[name] = batch[f"cand_{name}"][:, :, 0].clone()
    return batch


def _predict(batch, index):
    return {name: batch[f"cand_{name}"][:, :, index].clone() for name in ("approach", "closing", "width", "depth", "score")}


def test_min_over_candidates_is_minimal_at_every_valid_candidate_and_ignores_padding():
    batch = _candidate_batch()
    mask = batch["graspable"]
    targets = candidate_targets(batch, mask, "multi")
    for index in range(3):  # any valid candidate is a perfect answer
        terms = grasp_pose_loss(_predict(batch, index), targets, mask, LossConfig())
        assert terms["rot"].item() == pytest.approx(-2.0, abs=1e-5)
        assert terms["width"].item() == pytest.approx(0.0, abs=1e-10)
    padded = grasp_pose_loss(_predict(batch, 3), targets, mask, LossConfig())  # the padding is not a target
    assert padded["rot"].item() > -1.9
    single = grasp_pose_loss(_predict(batch, 1), candidate_targets(batch, mask, "single"), mask, LossConfig())
    assert single["rot"].item() > -1.9  # the paper's loss only accepts the primary


def test_min_over_candidates_does_not_change_with_the_jaw_flip():
    batch = _candidate_batch()
    mask = batch["graspable"]
    prediction = _predict(batch, 1)
    prediction["approach"] = prediction["approach"] + 0.1
    for rotation in ("decomposed", "quaternion"):
        config = LossConfig(rotation=rotation)
        base = grasp_pose_loss(prediction, candidate_targets(batch, mask, "multi"), mask, config)["rot"].item()
        flipped = dict(prediction, closing=-prediction["closing"])
        assert grasp_pose_loss(flipped, candidate_targets(batch, mask, "multi"), mask, config)["rot"].item() == pytest.approx(
            base, abs=1e-5
        )


def test_with_one_candidate_multi_equals_the_single_label_loss():
    outputs, fake = _fake_batch_and_outputs()
    points = fake["graspable"].shape[1]
    batch = _candidate_batch(count=points, candidates=1)
    batch["cand_valid"][:] = True
    merged = {**fake, **batch}
    multi = sscl_loss(outputs, merged, LossConfig(labels="multi"))
    single = sscl_loss(outputs, merged, LossConfig(labels="single"))
    for name in ("rot", "width", "depth", "score", "total"):
        assert multi[name].item() == pytest.approx(single[name].item(), rel=1e-6)
    with pytest.raises(ValueError, match="labels"):
        LossConfig(labels="many")


def _binned_prediction(batch, bins, logits, index):
    """Outputs of an approach-bin network that chose bin ``argmax(logits)`` and, given it, the
    closing, width, ... of candidate ``index``."""
    directions = torch.from_numpy(fibonacci_sphere(bins)).float()
    prediction = _predict(batch, index)
    prediction["approach_logits"] = logits
    prediction["approach"] = directions[logits.argmax(-1)]
    return prediction


def _binned_case(bins=300):
    """Candidates, their targets, the bin directions and each candidate's nearest bin (G, K)."""
    batch = _candidate_batch()
    mask = batch["graspable"]
    targets = candidate_targets(batch, mask, "multi")
    directions = torch.from_numpy(fibonacci_sphere(bins)).float()
    return batch, mask, targets, directions, (targets["approach"] @ directions.T).argmax(-1)


def test_approach_bin_loss_accepts_any_candidate_and_ignores_padding():
    bins = 300
    batch, mask, targets, directions, nearest_bin = _binned_case(bins)
    confident = torch.full((len(nearest_bin), bins), -20.0)
    for index in range(3):  # all the mass on the nearest bin of any valid candidate: ~zero loss
        logits = confident.scatter(1, nearest_bin[:, index : index + 1], 20.0)
        assert approach_bin_loss(logits, targets["approach"], targets["valid"], 15.0).max().item() < 1e-6
    padding_only = confident.scatter(1, nearest_bin[:, 3:4], 20.0)
    far = (targets["approach"][:, :3] @ directions[nearest_bin[:, 3]].unsqueeze(-1)).squeeze(-1).max(1).values < np.cos(np.radians(15))
    assert (approach_bin_loss(padding_only, targets["approach"], targets["valid"], 15.0)[far] > 10).all()
    uniform = approach_bin_loss(torch.zeros(len(nearest_bin), bins), targets["approach"], targets["valid"], 15.0)
    assert ((uniform > 0) & (uniform < math.log(bins))).all()  # some bins are positive, not all


def test_binned_rotation_loss_learns_closing_of_the_candidate_nearest_the_chosen_bin():
    bins = 300
    batch, mask, targets, directions, nearest_bin = _binned_case(bins)
    logits = torch.full((1, len(nearest_bin), bins), -20.0)
    logits[0] = logits[0].scatter(1, nearest_bin[:, 1:2], 20.0)  # the network picks candidate 1
    right = grasp_pose_loss(_binned_prediction(batch, bins, logits, 1), targets, mask, LossConfig())
    wrong = grasp_pose_loss(_binned_prediction(batch, bins, logits, 2), targets, mask, LossConfig())
    assert right["rot_cos"].item() == pytest.approx(-1.0, abs=1e-5) and right["width"].item() < 1e-10
    assert wrong["rot_cos"].item() > -0.99 and wrong["rot"].item() > right["rot"].item()
    flipped = _binned_prediction(batch, bins, logits, 1)
    flipped["closing"] = -flipped["closing"]  # the jaw symmetry
    assert grasp_pose_loss(flipped, targets, mask, LossConfig())["rot"].item() == pytest.approx(right["rot"].item(), abs=1e-5)


def _jaw_line(approach: torch.Tensor, angle: float) -> torch.Tensor:
    u, w = closing_reference(approach)
    return math.cos(angle) * u + math.sin(angle) * w


def _confident(count: int, chosen: int) -> torch.Tensor:
    return torch.full((1, count), -20.0).scatter(1, torch.tensor([[chosen]]), 20.0)


def test_closing_bin_loss_accepts_the_bin_of_any_near_candidate_and_is_sign_free():
    bins, approach = 12, F.normalize(torch.tensor([[0.2, -0.3, 1.0]]), dim=-1)
    tilted = F.normalize(approach + torch.tensor([[0.5, 0.0, 0.0]]), dim=-1)  # ~25 deg: not counted
    targets = {
        "approach": torch.cat([approach, approach, tilted, approach])[None],
        "closing": torch.stack([_jaw_line(approach, 0.4), -_jaw_line(approach, 2.0), _jaw_line(tilted, 1.2), _jaw_line(approach, 2.9)], 1),
        "valid": torch.tensor([[True, True, True, False]]),
    }
    centres = closing_bin_angles(bins)
    loss = {int(k): closing_bin_loss(_confident(bins, int(k)), approach, targets, 15.0, 10.0).item() for k in range(bins)}
    for angle in (0.4, 2.0):  # candidate 1 is stored with the other sign of the same jaw line
        assert loss[int((centres - angle).abs().argmin())] < 1e-6
    assert loss[int((centres - 1.2).abs().argmin())] > 10  # its candidate's approach is too far
    assert loss[int((centres - 2.9).abs().argmin())] > 10  # padding
    assert sum(value < 1e-6 for value in loss.values()) == 2
    uniform = closing_bin_loss(torch.zeros(1, bins), approach, targets, 15.0, 10.0).item()
    assert uniform == pytest.approx(math.log(bins / 2), abs=1e-5)


def test_closing_bin_loss_falls_back_to_the_nearest_candidate():
    approach = torch.tensor([[0.0, 0.0, 1.0]])
    far = F.normalize(torch.tensor([[1.0, 0.0, 1.0]]), dim=-1)  # 45 deg from the chosen approach
    targets = {"approach": far[None], "closing": torch.tensor([[[0.0, 1.0, 0.0]]]), "valid": torch.tensor([[True]])}
    u, w = closing_reference(approach)
    angle = math.atan2(w[0, 1].item(), u[0, 1].item()) % math.pi
    best = int((closing_bin_angles(12) - angle).abs().argmin())
    assert closing_bin_loss(_confident(12, best), approach, targets, 15.0, 10.0).item() < 1e-6


def test_teacher_approaches_draw_a_valid_candidate_snapped_to_its_bin():
    directions = torch.from_numpy(fibonacci_sphere(300)).float()
    generator = torch.Generator().manual_seed(0)
    approaches = F.normalize(torch.randn(2, 5, 4, 3, generator=generator), dim=-1)
    valid = torch.tensor([[True, False, True, False]] * 5 + [[False] * 4] * 5).reshape(2, 5, 4)
    teacher = teacher_approaches({"cand_approach": approaches, "cand_valid": valid}, directions, generator)
    assert torch.equal(teacher[1], torch.zeros(5, 3))  # no valid candidate: zero, the network's own choice
    snapped = directions[(approaches @ directions.T).argmax(-1)]  # (2, 5, 4, 3)
    for point in range(5):
        drawn = [k for k in range(4) if torch.equal(teacher[0, point], snapped[0, point, k])]
        assert drawn and all(valid[0, point, k] for k in drawn)
    draws = torch.stack(
        [teacher_approaches({"cand_approach": approaches, "cand_valid": valid}, directions, generator)[0, 0] for _ in range(40)]
    )
    assert len(torch.unique(draws, dim=0)) == 2  # both valid candidates are drawn, never the padding


def test_closing_is_taught_about_the_given_approach_where_one_is_given():
    from model.net.network import NetworkConfig, SSCLNet

    torch.manual_seed(0)
    network = SSCLNet(NetworkConfig(approach_bins=50, closing_bins=12)).eval()
    xyz = torch.rand(1, 256, 3) * 0.3 + torch.tensor([0.0, 0.0, 0.6])
    features = torch.rand(1, 256, 6)
    teacher = torch.zeros(1, 256, 3)
    teacher[0, :128] = network.approach_directions[7]
    outputs = network(xyz, features, closing_about=teacher)
    about = outputs["closing_about"]
    assert torch.equal(about[0, :128], teacher[0, :128]) and torch.equal(about[0, 128:], outputs["approach"][0, 128:])
    assert torch.allclose((about * outputs["closing"]).sum(-1), torch.zeros(1, 256), atol=1e-5)
    assert "closing_about" not in network(xyz, features)


def test_the_closing_loss_is_measured_about_the_taught_approach():
    chosen, taught = torch.tensor([[0.0, 1.0, 0.0]]), F.normalize(torch.tensor([[1.0, 0.0, 1.0]]), dim=-1)
    bin_index = 1  # 22.5 deg about the taught approach; about the chosen one the same line is at 45
    jaw_line = _jaw_line(taught, closing_bin_angles(12)[bin_index].item())  # the candidate: about the taught approach
    targets = {"approach": taught[:, None], "closing": jaw_line[:, None], "valid": torch.ones(1, 1, dtype=bool)}
    targets.update({name: torch.zeros(1, 1) for name in ("width", "depth", "score")})
    outputs = {
        "approach_logits": torch.zeros(1, 1, 300),
        "approach": chosen[None],
        "closing_about": taught[None],
        "closing_logits": _confident(12, bin_index)[None],
        "closing": jaw_line[None],
        **{name: torch.zeros(1, 1) for name in ("width", "depth", "score")},
    }
    mask = torch.ones(1, 1, dtype=bool)
    taught_terms = grasp_pose_loss(outputs, targets, mask, LossConfig(closing_teacher=True))
    untaught = {name: value for name, value in outputs.items() if name != "closing_about"}
    assert taught_terms["rot_closing_bins"].item() < 1e-6
    assert grasp_pose_loss(untaught, targets, mask, LossConfig())["rot_closing_bins"].item() > 1.0


def test_decoded_rows_weighted_as_points_estimate_the_per_point_mean():
    """Half of the decoded rows are drawn from object points; their weights undo that, so a
    weighted mean over the rows estimates the mean over the cloud (here: the object share)."""
    from model.training.dataset import decoding_rows

    instance = np.zeros(20000, np.int64)
    instance[:1000] = 1  # 5 % object points
    rng = np.random.default_rng(0)
    shares, plain = [], []
    for _ in range(50):
        rows, weights = decoding_rows(instance, 1024, rng)
        shares.append(np.sum(weights * (instance[rows] > 0)) / np.sum(weights))
        plain.append(np.mean(instance[rows] > 0))
    assert np.mean(plain) > 0.5  # the rows over-represent objects ...
    assert abs(np.mean(shares) - 0.05) < 0.005  # ... and the weights correct it
    rows, weights = decoding_rows(np.zeros(500, np.int64), 64, rng)
    assert len(rows) == 64 and np.all(weights == 1.0)  # no object: uniform rows, equal weights


def test_semantic_loss_as_a_per_point_mean_weighs_each_row():
    outputs, batch = _fake_batch_and_outputs()
    batch["row_weights"] = torch.zeros(1, 50)
    batch["row_weights"][0, 3] = 1.0
    terms = sscl_loss(outputs, batch, LossConfig(semantic_per_point=True))
    expected = F.cross_entropy(outputs["semantic_logits"][0, 3:4], batch["semantic"][0, 3:4])
    assert terms["sem"].item() == pytest.approx(expected.item(), rel=1e-6)
    assert sscl_loss(outputs, batch, LossConfig())["sem"].item() == pytest.approx(
        F.cross_entropy(outputs["semantic_logits"][0], batch["semantic"][0]).item(), rel=1e-6
    )


def test_off_support_background_weight_scales_only_the_background_off_the_support():
    outputs, batch = _fake_batch_and_outputs()
    batch["semantic"][0, 10:40] = 0
    semantic = batch["semantic"][0]
    batch["off_support"] = torch.zeros(1, 50, dtype=torch.bool)
    batch["off_support"][0, :25] = True  # objects and background both, half of the rows
    per_row = F.cross_entropy(outputs["semantic_logits"][0], semantic, reduction="none")
    weights = torch.where(batch["off_support"][0] & (semantic == 0), 4.0, 1.0)
    terms = sscl_loss(outputs, batch, LossConfig(off_support_background_weight=4.0))
    assert terms["sem"].item() == pytest.approx(((per_row * weights).sum() / weights.sum()).item(), rel=1e-6)
    assert bool((batch["off_support"][0] & (semantic == 0)).any()) and bool((batch["off_support"][0] & (semantic > 0)).any())
    assert terms["sem"].item() != pytest.approx(sscl_loss(outputs, batch, LossConfig())["sem"].item(), rel=1e-4)
    with pytest.raises(ValueError, match="off_support_background_weight"):
        LossConfig(off_support_background_weight=0.0)
