"""Weights on the straight line between two trained networks of one architecture.

    python -m model.training.interpolate --start model/weights/sscl.safetensors \
        --end runs/more_scenes_1200/weights.safetensors --alpha 0.5 --out runs/mid/sscl.safetensors

Each floating-point tensor (batch-norm statistics included) is ``(1 - alpha) * start + alpha * end``;
integer buffers (batch-norm step counters) are the end's. A fine-tuned network moved part of the
way back towards the one it started from keeps much of what the fine-tuning gained on its own
world and loses less elsewhere (robust fine-tuning by weight-space ensembling); the held-out
``wild`` split decides whether it does here. The result carries the end's metadata with the
interpolation recorded in it; its operating point is the end's until
``python -m model.training.card --recalibrate`` measures it again.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch
from safetensors.torch import load_file

from model.net.checkpoint import load_network, read_metadata, save_weights


class IncompatibleWeights(ValueError):
    """The two weights files do not describe the same architecture."""


def interpolate_states(start: dict[str, torch.Tensor], end: dict[str, torch.Tensor], alpha: float) -> dict[str, torch.Tensor]:
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha: {alpha} is outside [0, 1]")
    if start.keys() != end.keys():
        missing = sorted(start.keys() ^ end.keys())
        raise IncompatibleWeights(f"tensor names differ between the two weights files, e.g. {missing[:3]}")
    mixed = {}
    for name, end_tensor in end.items():
        start_tensor = start[name]
        if start_tensor.shape != end_tensor.shape:
            raise IncompatibleWeights(f"{name}: shape {tuple(start_tensor.shape)} at the start, {tuple(end_tensor.shape)} at the end")
        if end_tensor.is_floating_point():
            mixed[name] = torch.lerp(start_tensor.to(end_tensor.dtype), end_tensor, alpha)
        else:
            mixed[name] = end_tensor.clone()
    return mixed


def interpolate_weights(start: Path, end: Path, alpha: float, out: Path) -> None:
    start_config = read_metadata(start)["network_config"]
    end_metadata = read_metadata(end)
    if start_config != end_metadata["network_config"]:
        differing = sorted(
            key
            for key in start_config.keys() | end_metadata["network_config"].keys()
            if start_config.get(key) != end_metadata["network_config"].get(key)
        )
        raise IncompatibleWeights(f"network_config differs in {differing}")
    network = load_network(end)  # the end's tensors, read once: they are the interpolation's end state
    network.load_state_dict(interpolate_states(load_file(str(start)), network.state_dict(), alpha))
    metadata = {key: value for key, value in end_metadata.items() if key != "network_config"}
    metadata["interpolation"] = {"start": str(start), "end": str(end), "alpha": alpha}
    out.parent.mkdir(parents=True, exist_ok=True)
    save_weights(out, network, metadata)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m model.training.interpolate", description=__doc__.splitlines()[0])
    parser.add_argument("--start", type=Path, required=True, help="the weights at alpha 0 (e.g. the bundled ones)")
    parser.add_argument("--end", type=Path, required=True, help="the weights at alpha 1 (e.g. a run fine-tuned from the start)")
    parser.add_argument("--alpha", type=float, required=True, help="how far from start to end, in [0, 1]")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    for name in ("start", "end"):
        if not getattr(args, name).is_file():
            parser.error(f"--{name}: {getattr(args, name)} is not a file")
    try:
        interpolate_weights(args.start, args.end, args.alpha, args.out)
    except ValueError as error:  # IncompatibleWeights too
        parser.error(str(error))
    print(f"wrote {args.out} ({args.alpha:g} of the way from {args.start} to {args.end})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
