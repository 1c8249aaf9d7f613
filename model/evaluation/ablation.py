"""The paper's ablations as configurations of one training script (Tables II and III).

Each variant is the CPU training config plus overrides, trained from scratch on the same views for
the same number of steps (the budget), into ``<out>/<variant>/``. Training resumes where a variant
stopped, and a finished variant is not trained again.
"""

from __future__ import annotations

import copy
from pathlib import Path

from model.net.checkpoint import load_training_state
from model.training.train import TrainConfig, train

BASE_CONFIG = Path(__file__).resolve().parents[1] / "config" / "train_cpu.yaml"
NO_SEGMENTATION = {"segmentation": False}
NO_COLLISION = {"collision": False}
VARIANTS = {
    # Table II: which decoders are trained alongside the grasp decoder.
    "pose": {"network": {**NO_SEGMENTATION, **NO_COLLISION}},
    "pose+seg": {"network": NO_COLLISION},
    "pose+coll": {"network": NO_SEGMENTATION},
    "full": {},
    # Table III: the quaternion-angle rotation loss in place of the decomposed one (full network).
    "quaternion": {"loss": {"rotation": "quaternion"}},
}


def variant_config(name: str, out: Path, steps: int, base: Path = BASE_CONFIG, train_dirs: list[str] | None = None) -> TrainConfig:
    if name not in VARIANTS:
        raise ValueError(f"unknown ablation variant {name!r}; choose from {list(VARIANTS)}")
    config = TrainConfig.from_yaml(base, {"out": str(out / name), "val": [], "train": train_dirs})
    for section, values in VARIANTS[name].items():
        merged = copy.deepcopy(getattr(config, section))
        merged.update(values)
        setattr(config, section, merged)
    done = steps_done(out / name)
    config.max_steps = max(steps - done, 0)
    return config


def steps_done(run: Path) -> int:
    checkpoint = run / "last.pt"
    return int(load_training_state(checkpoint)["step"]) if checkpoint.exists() else 0


def train_variants(
    out: Path, steps: int, names: list[str] | None = None, train_dirs: list[str] | None = None, base: Path = BASE_CONFIG
) -> dict[str, Path]:
    """Train every variant to ``steps`` steps; returns each one's weights file."""
    weights = {}
    for name in names or list(VARIANTS):
        config = variant_config(name, out, steps, base, train_dirs)
        if config.max_steps > 0:
            train(config)
        weights[name] = out / name / "weights.safetensors"
    return weights
