import csv
import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

import model.net.network as network_module
from model import SAMPLE_VIEWS
from model.net.checkpoint import load_network, save_weights
from model.net.network import (
    NetworkConfig,
    SSCLNet,
    choose_bin,
    closing_bin_angles,
    closing_reference,
    fuse_for_inference,
    native_bfloat16,
    parameter_count,
    resolve_precision,
    set_precision,
)
from model.net.pointnet2 import ball_query, farthest_point_sample, gather, interpolate, three_nn
from model.training.train import TrainConfig, added_inputs, initialize_from, train

ROOT = Path(__file__).resolve().parents[2]


def _cloud(points=3000, seed=0):
    generator = torch.Generator().manual_seed(seed)
    return torch.rand(2, points, 3, generator=generator) * torch.tensor([0.5, 0.4, 0.2]) + torch.tensor([0, 0, 0.6])


def _reference_fps(xyz, count):
    chosen, nearest, current = [], torch.full((xyz.shape[0],), float("inf")), 0
    for _ in range(count):
        chosen.append(current)
        nearest = torch.minimum(nearest, ((xyz - xyz[current]) ** 2).sum(-1))
        current = int(nearest.argmax())
    return torch.tensor(chosen)


def test_farthest_point_sampling_covers_the_cloud_as_well_as_the_reference_loop():
    """The CPU path (fpsample's bucket sampler) starts elsewhere than the loop, so its points differ;
    what sampling is for is coverage: the farthest any point lies from its nearest sample."""
    xyz = _cloud()
    sampled = farthest_point_sample(xyz, 128)
    for batch in range(2):
        chosen = sampled[batch]
        assert len(torch.unique(chosen)) == 128 and torch.equal(chosen, torch.sort(chosen).values)
        coverage = torch.cdist(xyz[batch], xyz[batch, chosen]).min(dim=1).values.max()
        reference = torch.cdist(xyz[batch], xyz[batch, _reference_fps(xyz[batch], 128)]).min(dim=1).values.max()
        random = torch.cdist(xyz[batch], xyz[batch, torch.randperm(xyz.shape[1])[:128]]).min(dim=1).values.max()
        assert coverage <= 1.1 * reference < random, (coverage, reference, random)


def test_ball_query_returns_the_first_k_points_inside_the_radius():
    xyz = _cloud()
    centres = xyz[:, :200]
    groups = ball_query(xyz, centres, 0.05, 16, chunk=256)
    inside = torch.cdist(centres, xyz) < 0.05
    for batch in range(2):
        for centre in range(0, 200, 13):
            expected = torch.nonzero(inside[batch, centre]).flatten()[:16]
            got = groups[batch, centre]
            assert torch.equal(got[: len(expected)], expected)
            assert torch.all(got[len(expected) :] == expected[0])  # padded with the first


def test_interpolation_as_a_sparse_product_matches_a_gather():
    generator = torch.Generator().manual_seed(3)
    sparse = torch.randn(50, 8, generator=generator, requires_grad=True)
    index = torch.randint(0, 50, (200, 3), generator=generator)
    weight = torch.rand(200, 3, generator=generator)
    expected = (sparse[index] * weight[..., None]).sum(1)
    torch.testing.assert_close(interpolate(sparse, index, weight), expected)
    interpolate(sparse, index, weight).sum().backward()
    assert sparse.grad is not None and torch.isfinite(sparse.grad).all()


def _concatenated_set_abstraction(layer, geometry, depth, features):
    """SetAbstraction as the MLP of the concatenated relative positions and gathered features."""
    group, centres = geometry.groups[depth], geometry.xyz[depth + 1]
    if group is None:
        grouped = torch.cat([geometry.xyz[depth] - centres, features], dim=-1).unsqueeze(1)
    else:
        grouped = torch.cat([gather(geometry.xyz[depth], group) - centres.unsqueeze(2), gather(features, group)], dim=-1)
    return layer.mlp(grouped).max(dim=2).values


def _concatenated_propagation(layer, interpolation, sparse, skip, rows):
    """FeaturePropagation as the MLP of the interpolated sparse features beside the skip ones."""
    batch, count = skip.shape[:2]
    if interpolation is None:
        dense = sparse.reshape(batch, -1)[rows // count]
    else:
        dense = interpolate(sparse.reshape(-1, sparse.shape[-1]), interpolation[0][rows], interpolation[1][rows])
    return layer.mlp(torch.cat([dense, skip.reshape(batch * count, -1)[rows]], dim=-1))


def test_the_first_layer_before_the_gather_and_the_interpolation_equals_the_mlp_of_the_concatenation():
    """SetAbstraction and FeaturePropagation apply their first linear layer before gathering or
    interpolating (PointMLP.split_first): the outputs and first-layer gradients of the MLP of the
    concatenated features, training (batch norm on batch statistics) and folded (a bias)."""
    torch.manual_seed(0)
    network = SSCLNet(NetworkConfig())
    geometry, encoded = network.encode(_cloud(points=2048), torch.rand(2, 2048, 6))
    encoded = [features.detach() for features in encoded]
    rows = torch.randperm(2 * 2048)[:700]  # the last step only, as the planner decodes foreground points
    for folded in (False, True):
        if folded:
            fuse_for_inference(network)
        cases = [
            (layer, lambda f, layer=layer, depth=depth: f(layer, geometry, depth, encoded[depth]))
            for depth, layer in enumerate(network.encoder)
        ]
        for step, layer in enumerate(network.segmentation_decoder.layers):
            dense_level = len(encoded) - 2 - step
            sparse = torch.randn(*encoded[dense_level + 1].shape[:2], layer.mlp[0].in_features - encoded[dense_level].shape[-1])
            interpolation, at = (
                geometry.interpolation[dense_level],
                rows if dense_level == 0 else torch.arange(encoded[dense_level].shape[:2].numel()),
            )
            cases.append((layer, lambda f, layer=layer, args=(interpolation, sparse, encoded[dense_level], at): f(layer, *args)))
        for layer, call in cases:
            first = layer.mlp[0].weight
            split = call(lambda module, *args: module(*args))
            split_gradient = torch.autograd.grad(split.square().sum(), first)[0] if not folded else None
            whole = call(_concatenated_set_abstraction if hasattr(layer, "level") else _concatenated_propagation)
            torch.testing.assert_close(split, whole, atol=2e-5, rtol=1e-4)
            if not folded:  # as a whole: a max-pool's winner may change at a near tie
                whole_gradient = torch.autograd.grad(whole.square().sum(), first)[0]
                assert (split_gradient - whole_gradient).norm() < 1e-3 * whole_gradient.norm()


def test_three_nn_weights_interpolate_exactly_at_sparse_points():
    xyz = _cloud()
    sparse = xyz[:, :100]
    index, weight = three_nn(xyz, sparse)
    distance = torch.cdist(xyz, sparse)
    np.testing.assert_allclose(index.numpy(), distance.topk(3, largest=False).indices.numpy())
    np.testing.assert_allclose(weight.sum(-1).numpy(), 1.0, atol=1e-5)
    assert torch.all(index[:, :100, 0] == torch.arange(100)) and torch.all(weight[:, :100, 0] > 0.999)


def test_network_outputs_and_ablation_variants():
    xyz = _cloud(2048)
    features = torch.rand(2, 2048, 6)
    full = SSCLNet().eval()
    with torch.no_grad():
        outputs = full(xyz, features)
    assert outputs["graspable_logits"].shape == (2, 2048, 2)
    assert outputs["embedding"].shape == (2, 2048, 16)
    assert outputs["approach"].shape == outputs["closing"].shape == (2, 2048, 3)
    assert outputs["collision_free_logits"].shape == (2, 2048, 2)
    # grasp outputs at chosen points only equal the full forward at those points
    with torch.no_grad():
        geometry, encoded = full.encode(xyz, features)
        rows = torch.tensor([0, 17, 2048 + 5, 4095])
        partial = full.grasp_at(geometry, encoded, rows)
    for name, value in partial.items():
        torch.testing.assert_close(value, outputs[name].reshape(4096, *outputs[name].shape[2:])[rows])
    assert all(torch.isfinite(v).all() for v in outputs.values())
    pose_only = SSCLNet(NetworkConfig(segmentation=False, collision=False)).eval()
    with torch.no_grad():
        assert "embedding" not in pose_only(xyz, features) and "collision_free_logits" not in pose_only(xyz, features)
    assert parameter_count(pose_only) < parameter_count(full)


def test_the_planners_forward_equals_the_full_forward_at_foreground_points():
    """run_network decodes grasps, collisions and embeddings at predicted foreground points only:
    there they equal the full forward's values; elsewhere they are 0."""
    from model.geometry.pointcloud import Cloud
    from model.pipeline.planner import run_network

    torch.manual_seed(0)
    network = SSCLNet().eval()
    with torch.no_grad():  # a semantic bias that makes about half of the points foreground
        network.semantic_head[-1].bias.copy_(torch.tensor([0.0, 0.0]))
    xyz, features = _cloud(2048)[:1], torch.rand(1, 2048, 6)
    with torch.no_grad():
        full = network(xyz, features)
    cloud = Cloud(xyz[0].numpy(), np.zeros((2048, 3), np.uint8), np.full(2048, -1))
    output = run_network(network, [cloud], [features[0].numpy()], torch.device("cpu"))[0]
    foreground = full["semantic_logits"][0].argmax(-1).numpy() == 1
    assert 0 < foreground.sum() < 2048
    np.testing.assert_array_equal(output.foreground, foreground)
    np.testing.assert_allclose(output.embedding[foreground], full["embedding"][0][foreground].numpy(), atol=1e-5)
    np.testing.assert_allclose(output.width[foreground], full["width"][0][foreground].numpy(), atol=1e-5)
    collision_free = torch.softmax(full["collision_free_logits"][0], -1)[:, 1].numpy()
    np.testing.assert_allclose(output.collision_free[foreground], collision_free[foreground], atol=1e-5)
    assert not output.embedding[~foreground].any() and not output.width[~foreground].any()


def test_weights_round_trip_through_safetensors(tmp_path):
    network = SSCLNet(NetworkConfig(collision=False)).eval()
    save_weights(tmp_path / "w.safetensors", network, {"note": "test"})
    loaded = load_network(tmp_path / "w.safetensors")
    assert loaded.config == network.config
    for (name, a), b in zip(network.state_dict().items(), loaded.state_dict().values()):
        assert torch.equal(a, b), name
    with pytest.raises(FileNotFoundError):
        load_network(tmp_path / "missing.safetensors")


def test_smoke_training_on_the_sample_lowers_the_loss_and_resumes(tmp_path):
    config = TrainConfig.from_yaml(ROOT / "model" / "config" / "smoke_train.yaml", {"out": str(tmp_path), "max_steps": 12})
    config.train = [str(SAMPLE_VIEWS)]
    config.grad_norm_every = 5
    summary = train(config)
    assert summary["steps"] == 12
    norms = list(csv.DictReader(open(tmp_path / "grad_norms.csv")))
    assert [row["step"] for row in norms] == ["0", "5", "10"] and all(float(row["grasp"]) > 0 for row in norms)
    losses = [float(row["total"]) for row in csv.DictReader(open(tmp_path / "losses.csv"))]
    assert np.mean(losses[-3:]) < 0.5 * np.mean(losses[:3])
    # a second chunk continues from last.pt rather than starting again
    config.max_steps = 2
    assert train(config)["steps"] == 14
    assert load_network(tmp_path / "weights.safetensors") is not None


def test_training_can_start_from_a_weights_file_and_refuses_another_network(tmp_path, weights):
    config = TrainConfig.from_yaml(
        ROOT / "model" / "config" / "smoke_train.yaml", {"out": str(tmp_path / "run"), "max_steps": 1, "lr": 1e-12}
    )
    config.train = [str(SAMPLE_VIEWS)]
    config.init_weights = str(weights)
    train(config)
    started, trained = load_network(weights).state_dict(), load_network(tmp_path / "run" / "weights.safetensors").state_dict()
    for name in ("encoder.0.mlp.0.weight", "grasp_decoder.layers.3.mlp.0.weight", "rotation_head.6.weight"):
        assert torch.allclose(started[name], trained[name], atol=1e-6), name  # one step at lr 1e-12 barely moves them
    config.out, config.network = str(tmp_path / "bins"), {"approach_bins": 60}
    train(config)  # a new rotation head starts fresh; the encoder and decoders come from the weights
    binned = load_network(tmp_path / "bins" / "weights.safetensors").state_dict()
    assert torch.allclose(started["encoder.0.mlp.0.weight"], binned["encoder.0.mlp.0.weight"], atol=1e-6)
    assert "approach_head.6.weight" in binned and "rotation_head.6.weight" not in binned
    config.out, config.network = str(tmp_path / "other"), {"approach_bins": 30}
    config.init_weights = str(tmp_path / "bins" / "weights.safetensors")
    with pytest.raises(ValueError, match="init_weights"):
        train(config)


def test_normal_features_added_to_trained_weights_start_ignored(weights):
    trained = load_network(weights)
    widened = SSCLNet(dataclasses.replace(trained.config, normals=True))
    with pytest.raises(ValueError, match="differ in shape"):
        initialize_from(widened, trained.state_dict(), "trained")
    assert initialize_from(widened, trained.state_dict(), "trained", added_inputs(widened.config, trained.config)) == []
    widened.eval()
    xyz = _cloud(2048)
    features = torch.rand(2, 2048, 6)
    before = trained(xyz, features)
    after = widened(xyz, torch.cat([features, torch.randn(2, 2048, 3)], dim=-1))
    for name in ("graspable_logits", "approach", "collision_free_logits", "embedding"):
        if name in before:
            torch.testing.assert_close(after[name], before[name], atol=1e-4, rtol=1e-4, msg=name)
    assert widened.encoder[0].mlp[0].weight.shape[1] == trained.encoder[0].mlp[0].weight.shape[1] + 3
    # The height above the support, one more column after the normals, starts ignored the same way.
    tallest = SSCLNet(dataclasses.replace(trained.config, normals=True, height=True))
    assert added_inputs(tallest.config, trained.config) == 4 and added_inputs(tallest.config, widened.config) == 1
    assert initialize_from(tallest, widened.state_dict(), "widened", 1) == []
    tallest.eval()
    higher = tallest(xyz, torch.cat([features, torch.randn(2, 2048, 3), torch.rand(2, 2048, 1)], dim=-1))
    torch.testing.assert_close(higher["graspable_logits"], before["graspable_logits"], atol=1e-4, rtol=1e-4)
    with pytest.raises(ValueError, match="fewer input features"):
        added_inputs(trained.config, tallest.config)


def test_the_height_input_is_read_in_height_units():
    """A network with height_unit u given a height h in metres answers as the same weights with
    unit 1 given h / u: the unit is a fixed input scale, recorded with the network."""
    torch.manual_seed(0)
    metres = SSCLNet(NetworkConfig(height=True)).eval()
    scaled = SSCLNet(NetworkConfig(height=True, height_unit=0.05)).eval()
    scaled.load_state_dict(metres.state_dict())
    xyz = torch.rand(1, 1024, 3) * 0.3 + torch.tensor([0.0, 0.0, 0.6])
    features, height = torch.rand(1, 1024, 6), torch.rand(1, 1024, 1) * 0.2
    expected = metres(xyz, torch.cat([features, height / 0.05], -1))["graspable_logits"]
    torch.testing.assert_close(scaled(xyz, torch.cat([features, height], -1))["graspable_logits"], expected)
    assert not torch.allclose(metres(xyz, torch.cat([features, height], -1))["graspable_logits"], expected)
    with pytest.raises(ValueError, match="height_unit"):
        NetworkConfig(height=True, height_unit=-1.0)


def test_approach_bins_choose_one_of_the_fixed_directions_and_condition_the_closing():
    torch.manual_seed(0)
    network = SSCLNet(NetworkConfig(approach_bins=50)).eval()
    xyz = torch.rand(1, 512, 3) * 0.3 + torch.tensor([0.0, 0.0, 0.6])
    outputs = network(xyz, torch.rand(1, 512, 6))
    assert outputs["approach_logits"].shape == (1, 512, 50)
    chosen = network.approach_directions[outputs["approach_logits"].argmax(-1)]
    assert torch.equal(outputs["approach"], chosen)
    features = network.grasp_decoder(*network.encode(xyz, torch.rand(1, 512, 6))[:2])
    other = torch.roll(network.approach_directions, 1, 0)[outputs["approach_logits"].argmax(-1)]
    assert not torch.allclose(
        network.closing_head(torch.cat([features, chosen], -1)), network.closing_head(torch.cat([features, other], -1))
    )


def test_closing_bins_give_a_unit_jaw_line_normal_to_the_chosen_approach():
    torch.manual_seed(0)
    network = SSCLNet(NetworkConfig(approach_bins=50, closing_bins=12)).eval()
    xyz = torch.rand(1, 512, 3) * 0.3 + torch.tensor([0.0, 0.0, 0.6])
    outputs = network(xyz, torch.rand(1, 512, 6))
    approach, closing = outputs["approach"], outputs["closing"]
    assert outputs["closing_logits"].shape == (1, 512, 12)
    assert torch.allclose((approach * closing).sum(-1), torch.zeros(1, 512), atol=1e-5)
    assert torch.allclose(closing.norm(dim=-1), torch.ones(1, 512), atol=1e-5)
    u, w = closing_reference(approach)
    angle = torch.remainder(torch.atan2((closing * w).sum(-1), (closing * u).sum(-1)), math.pi)
    assert torch.allclose(angle, closing_bin_angles(12)[outputs["closing_logits"].argmax(-1)], atol=1e-4)
    with pytest.raises(ValueError, match="approach_bins"):
        NetworkConfig(closing_bins=12)


def test_a_bin_is_chosen_by_the_probability_around_it():
    # a lone peak at bin 0 (0.3) beside a broad mode over bins 2-4 (0.23 each)
    logits = torch.log(torch.tensor([[0.30, 0.01, 0.23, 0.23, 0.23]]))
    bins = torch.arange(5.0)
    neighbours = (bins[:, None] - bins[None]).abs() <= 1
    assert choose_bin(logits, None).item() == 0
    assert choose_bin(logits, neighbours.float()).item() == 3


def test_choice_radius_sets_each_bins_neighbourhood_and_picks_from_it():
    torch.manual_seed(0)
    network = SSCLNet(NetworkConfig(approach_bins=300, closing_bins=12, choice_radius_deg=20.0)).eval()
    approach_neighbours, closing_neighbours = network.approach_neighbours, network.closing_neighbours
    angles = torch.rad2deg(torch.arccos((network.approach_directions @ network.approach_directions.T).clamp(-1, 1)))
    assert torch.equal(approach_neighbours.bool(), angles <= 20.0 + 1e-4)
    assert 4 <= approach_neighbours.sum(1).median() <= 12  # 300 bins are about 12 deg apart
    # jaw-line bins 15 deg apart over a periodic 180 deg: each bin, its two neighbours, 0 beside 11
    assert closing_neighbours[0].nonzero().flatten().tolist() == [0, 1, 11]
    assert torch.equal(closing_neighbours.sum(1), torch.full((12,), 3.0))
    xyz = torch.rand(1, 512, 3) * 0.3 + torch.tensor([0.0, 0.0, 0.6])
    outputs = network(xyz, torch.rand(1, 512, 6))
    chosen = choose_bin(outputs["approach_logits"], approach_neighbours)
    assert torch.equal(outputs["approach"], network.approach_directions[chosen])
    u, w = closing_reference(outputs["approach"])
    closing = outputs["closing"]
    angle = torch.remainder(torch.atan2((closing * w).sum(-1), (closing * u).sum(-1)), math.pi)
    picked = closing_bin_angles(12)[choose_bin(outputs["closing_logits"], closing_neighbours)]
    assert torch.allclose(angle, picked, atol=1e-4)


def test_the_sparse_neighbourhood_sums_and_table_equal_the_dense_matrix():
    from model.net.network import neighbour_table, neighbourhood_sums

    network = SSCLNet(NetworkConfig(approach_bins=300, closing_bins=12, choice_radius_deg=20.0))
    neighbours = network.approach_neighbours
    probabilities = torch.softmax(torch.randn(2, 700, 300) * 3, -1)
    torch.testing.assert_close(neighbourhood_sums(probabilities, neighbours), probabilities @ neighbours)
    index, inside = neighbour_table(neighbours)
    rebuilt = torch.zeros_like(neighbours).scatter_add_(1, index, inside)
    assert torch.equal(rebuilt, neighbours)  # every neighbour once, the padding weighs nothing
    assert torch.all(index[inside == 0] == torch.arange(300)[:, None].expand_as(index)[inside == 0])


def test_a_refined_approach_is_the_mean_of_the_chosen_neighbourhood():
    torch.manual_seed(0)
    config = NetworkConfig(approach_bins=300, closing_bins=12, choice_radius_deg=20.0)
    network = SSCLNet(config).eval()
    refined = SSCLNet(dataclasses.replace(config, refine_approach=True))
    refined.load_state_dict(network.state_dict())
    xyz = torch.rand(1, 512, 3) * 0.3 + torch.tensor([0.0, 0.0, 0.6])
    features = torch.rand(1, 512, 6)
    binned, outputs = network(xyz, features), refined.eval()(xyz, features)
    approach = outputs["approach"]
    torch.testing.assert_close(approach.norm(dim=-1), torch.ones(1, 512))
    assert not torch.allclose(approach, binned["approach"])  # not a bin any more
    assert torch.all((approach * binned["approach"]).sum(-1) >= math.cos(math.radians(20.0)))  # inside the chosen neighbourhood
    chosen = choose_bin(binned["approach_logits"], network.approach_neighbours)
    mass = binned["approach_logits"].softmax(-1) * network.approach_neighbours[chosen]
    torch.testing.assert_close(approach, torch.nn.functional.normalize(mass @ network.approach_directions, dim=-1))
    assert torch.allclose((outputs["closing"] * approach).sum(-1), torch.zeros(1, 512), atol=1e-5)  # the jaw line stays normal to it


def test_the_normal_prior_weighs_approach_bins_towards_the_surface():
    torch.manual_seed(0)
    config = NetworkConfig(approach_bins=300, closing_bins=12, normals=True)
    network = SSCLNet(config).eval()
    xyz = torch.rand(1, 512, 3) * 0.3 + torch.tensor([0.0, 0.0, 0.6])
    normals = torch.nn.functional.normalize(torch.randn(1, 512, 3), dim=-1)
    features = torch.cat([torch.rand(1, 512, 6), normals], dim=-1)
    plain = network(xyz, features)
    assert not torch.equal(plain["approach"], network.approach_directions[(-normals @ network.approach_directions.T).argmax(-1)])
    for prior, rows in ((1e4, None), (1e4, torch.arange(0, 512, 5)[None])):
        weighed = SSCLNet(dataclasses.replace(config, normal_prior=prior))
        weighed.load_state_dict(network.state_dict())
        outputs = weighed.eval()(xyz, features, rows)
        inward = -normals if rows is None else -normals[:, rows[0]]
        nearest = network.approach_directions[(inward @ network.approach_directions.T).argmax(-1)]
        assert torch.equal(outputs["approach"], nearest)  # a strong prior is the normal rule, snapped to a bin
        torch.testing.assert_close(
            outputs["approach_logits"], plain["approach_logits"] if rows is None else plain["approach_logits"][:, rows[0]]
        )
    with pytest.raises(ValueError, match="normal_prior"):
        NetworkConfig(approach_bins=300, normal_prior=1.0)


@pytest.mark.slow
def test_distributed_training_keeps_replicas_identical(tmp_path):
    environment = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
    command = [
        sys.executable,
        "-m",
        "torch.distributed.run",
        "--nproc_per_node=2",
        "--master_port=29533",
        "-m",
        "model.training.train",
        "--config",
        str(ROOT / "model" / "config" / "smoke_train.yaml"),
        "--out",
        str(tmp_path),
        "--max-steps",
        "3",
    ]
    result = subprocess.run(command, cwd=ROOT, env=environment, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["world_size"] == 2 and summary["steps"] == 3
    first, second = summary["replica_checksums"]
    assert first == second


def test_the_interleaved_benchmark_swaps_a_commits_layer_code_in_and_out():
    """tools.bench.forward_against times another commit's network code in this process: with
    ``use(True)`` the layers run c57ea19's methods (before PointMLP.split_first: the same outputs
    up to float rounding), with ``use(False)`` this tree's own again."""
    from tools.bench.forward_against import switcher

    if subprocess.run(["git", "cat-file", "-e", "c57ea19"], cwd=ROOT, capture_output=True).returncode != 0:
        pytest.skip("needs the repository's history (c57ea19)")
    from model.net.pointnet2 import SetAbstraction

    own = SetAbstraction.forward
    use = switcher("c57ea19")
    torch.manual_seed(0)
    network, xyz, features = SSCLNet(NetworkConfig()).eval(), _cloud(points=1024), torch.rand(2, 1024, 6)
    with torch.no_grad():
        mine = network(xyz, features)
        use(True)
        try:
            assert SetAbstraction.forward.__code__.co_filename == "c57ea19:model/net/pointnet2.py"
            theirs = network(xyz, features)
        finally:
            use(False)
    assert SetAbstraction.forward is own
    for name, value in mine.items():
        torch.testing.assert_close(theirs[name], value, atol=1e-4, rtol=1e-4)


def test_native_bfloat16_reads_the_cpu_flags_and_says_no_when_it_cannot(tmp_path):
    with_flags = tmp_path / "with"
    with_flags.write_text("processor\t: 0\nflags\t\t: fpu sse2 avx512f avx512_bf16 avx512_vnni\n")
    without = tmp_path / "without"
    without.write_text("processor\t: 0\nflags\t\t: fpu sse2 avx512f avx512bw\n")
    assert native_bfloat16(with_flags) and not native_bfloat16(without)
    assert not native_bfloat16(tmp_path / "missing")


def test_precision_names_are_checked_and_auto_follows_the_hardware(monkeypatch):
    with pytest.raises(ValueError, match="precision must be one of auto, float32, bfloat16, got 'fp16'"):
        resolve_precision("fp16", torch.device("cpu"))
    assert resolve_precision("float32", torch.device("cpu")) == torch.float32
    assert resolve_precision("bfloat16", torch.device("cpu")) == torch.bfloat16
    for native, expected in ((True, torch.bfloat16), (False, torch.float32)):
        monkeypatch.setattr(network_module, "native_bfloat16", lambda native=native: native)
        assert resolve_precision("auto", torch.device("cpu")) == expected
    assert resolve_precision("auto", torch.device("meta")) == torch.float32  # auto casts on the CPU only


def test_set_precision_casts_the_shared_mlps_only_and_the_outputs_stay_float32():
    torch.manual_seed(0)
    network = set_precision(fuse_for_inference(SSCLNet(NetworkConfig(approach_bins=60, closing_bins=12))), torch.bfloat16)
    assert all(parameter.dtype == torch.bfloat16 for parameter in network.parameters())
    assert network.approach_directions.dtype == torch.float32  # buffers: the bins' directions keep their precision
    with torch.no_grad():
        outputs = network(_cloud(points=1024), torch.rand(2, 1024, 6))
    assert {value.dtype for value in outputs.values() if value.is_floating_point()} == {torch.float32}
