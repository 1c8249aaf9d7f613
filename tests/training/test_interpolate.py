import pytest
import torch
from safetensors.torch import load_file

from model.net.checkpoint import read_metadata, save_weights
from model.net.network import NetworkConfig, SSCLNet
from model.training.interpolate import IncompatibleWeights, interpolate_states, main


def _weights(path, seed, config=None, metadata=None):
    torch.manual_seed(seed)
    network = SSCLNet(config or NetworkConfig()).eval()
    for module in network.modules():  # distinct batch-norm statistics too, so that they are checked
        if isinstance(module, torch.nn.BatchNorm1d):
            module.running_mean.uniform_(-1, 1)
            module.num_batches_tracked.fill_(seed + 1)
    save_weights(path, network, metadata or {"version": f"seed {seed}"})
    return path


def test_the_ends_and_the_midpoint(tmp_path):
    start, end = _weights(tmp_path / "a.safetensors", 0), _weights(tmp_path / "b.safetensors", 1, metadata={"operating_point": {"x": 1}})
    for alpha in (0.0, 0.5, 1.0):
        out = tmp_path / f"mid{alpha}.safetensors"
        assert main(["--start", str(start), "--end", str(end), "--alpha", str(alpha), "--out", str(out)]) == 0
        a, b, mixed = load_file(str(start)), load_file(str(end)), load_file(str(out))
        for name, tensor in mixed.items():
            if tensor.is_floating_point():
                torch.testing.assert_close(tensor, (1 - alpha) * a[name] + alpha * b[name])
            else:  # step counters are the end's
                assert torch.equal(tensor, b[name])
        metadata = read_metadata(out)
        assert metadata["operating_point"] == {"x": 1}
        assert metadata["interpolation"] == {"start": str(start), "end": str(end), "alpha": alpha}
    midpoint = load_file(str(tmp_path / "mid0.5.safetensors"))
    differing = [name for name in a if a[name].is_floating_point() and not torch.equal(a[name], b[name])]
    assert {name.rsplit(".", 1)[-1] for name in differing} >= {"weight", "running_mean"}
    assert all(not torch.equal(midpoint[name], a[name]) and not torch.equal(midpoint[name], b[name]) for name in differing)


def test_other_architectures_are_refused_by_name(tmp_path, capsys):
    start = _weights(tmp_path / "a.safetensors", 0)
    end = _weights(tmp_path / "b.safetensors", 1, config=NetworkConfig(normals=True))
    with pytest.raises(SystemExit):
        main(["--start", str(start), "--end", str(end), "--alpha", "0.5", "--out", str(tmp_path / "c.safetensors")])
    assert "network_config differs in ['normals']" in capsys.readouterr().err
    assert not (tmp_path / "c.safetensors").exists()


def test_shapes_and_alpha_are_checked():
    with pytest.raises(IncompatibleWeights, match="w: shape"):
        interpolate_states({"w": torch.zeros(2)}, {"w": torch.zeros(3)}, 0.5)
    with pytest.raises(IncompatibleWeights, match="tensor names differ"):
        interpolate_states({"w": torch.zeros(2)}, {"v": torch.zeros(2)}, 0.5)
    with pytest.raises(ValueError, match="alpha: 1.5 is outside"):
        interpolate_states({"w": torch.zeros(2)}, {"w": torch.zeros(2)}, 1.5)
