"""Weights on disk. Nothing here unpickles arbitrary objects.

* Bundled weights: safetensors, with the network configuration and provenance as JSON metadata.
* Training state (for resuming): ``torch.save`` of tensors and plain values, read back with
  ``torch.load(weights_only=True)``.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
from safetensors.torch import load_file, safe_open, save_file

from model.net.network import NetworkConfig, SSCLNet
from model.storage import atomic_target

BUNDLED_WEIGHTS = Path(__file__).resolve().parents[1] / "weights" / "sscl.safetensors"


def save_weights(path: str | Path, network: SSCLNet, metadata: dict | None = None) -> None:
    """Write inference weights (state dict incl. batch-norm statistics) and JSON metadata."""
    state = {name: tensor.detach().cpu().contiguous() for name, tensor in network.state_dict().items()}
    header = {"network_config": json.dumps(network.config.as_dict()), "metadata": json.dumps(metadata or {})}
    with atomic_target(path) as temporary:
        save_file(state, temporary, metadata=header)


def read_metadata(path: str | Path) -> dict:
    with safe_open(str(path), framework="pt") as stored:
        header = stored.metadata() or {}
    return {"network_config": json.loads(header.get("network_config", "{}")), **json.loads(header.get("metadata", "{}"))}


def load_network(path: str | Path = BUNDLED_WEIGHTS, device: str | torch.device = "cpu", decoding: dict | None = None) -> SSCLNet:
    """The network stored at ``path``, in eval mode on ``device``. ``decoding`` overrides network
    configuration fields that change how outputs are read, not the weights (``choice_radius_deg``)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"weights file {path} does not exist")
    network = SSCLNet(NetworkConfig.from_dict({**read_metadata(path)["network_config"], **(decoding or {})}))
    network.load_state_dict(load_file(str(path), device="cpu"))
    return network.to(device).eval()


def save_training_state(path: str | Path, state: dict) -> None:
    with atomic_target(path) as temporary:
        torch.save(state, temporary)


def load_training_state(path: str | Path) -> dict:
    return torch.load(path, map_location="cpu", weights_only=True)
