"""Bundle a training run: copy its weights into the package and write the model card.

    python -m model.card --run runs/cpu [--val data/seen --val-views 80]

Writes ``model/weights/sscl.safetensors``, ``model/weights/loss_curve.png`` and
``model/weights/MODEL_CARD.md`` (figures measured by this command on held-out seen views).
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from torch.utils.data import DataLoader  # noqa: E402

from model.checkpoint import BUNDLED_WEIGHTS, load_network, read_metadata  # noqa: E402
from model.data.views import view_paths  # noqa: E402
from model.dataset import ViewDataset  # noqa: E402
from model.network import parameter_count  # noqa: E402
from model.train import validate  # noqa: E402

TARGETS = {
    "graspable_precision_at_recall_0.5": ">= 0.80",
    "approach_error_median_deg": "<= 15",
    "closing_error_median_deg": "<= 20",
    "collision_accuracy": ">= 0.85",
    "instance_ari": ">= 0.85",
}


def plot_losses(losses_csv: Path, out: Path) -> None:
    rows = list(csv.DictReader(open(losses_csv)))
    steps = np.array([int(r["step"]) for r in rows])
    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    window = max(1, len(rows) // 100)
    for name in ("total", "gp", "rot", "sem", "ins", "coll"):
        if name not in rows[0]:
            continue
        values = np.array([float(r[name]) if r[name] else np.nan for r in rows])
        smooth = np.convolve(np.nan_to_num(values), np.ones(window) / window, mode="valid")
        (axes[0] if name == "total" else axes[1]).plot(steps[window - 1:], smooth, label=name)
    axes[0].set_yscale("log")
    for axis, title in zip(axes, ("total loss", "terms")):
        axis.set_xlabel("step")
        axis.set_title(f"{title} (moving mean over {window} steps)")
        axis.legend()
    figure.tight_layout()
    figure.savefig(out, dpi=90)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m model.card", description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, required=True)
    parser.add_argument("--val", type=Path, default=Path("data/seen"))
    parser.add_argument("--val-views", type=int, default=80)
    args = parser.parse_args(argv)
    torch.set_num_threads(2)
    out = BUNDLED_WEIGHTS.parent
    out.mkdir(parents=True, exist_ok=True)
    shutil.copy(args.run / "weights.safetensors", BUNDLED_WEIGHTS)
    plot_losses(args.run / "losses.csv", out / "loss_curve.png")
    metadata = read_metadata(BUNDLED_WEIGHTS)
    network = load_network(BUNDLED_WEIGHTS)
    paths = view_paths(args.val)[: args.val_views]
    figures = validate(network, DataLoader(ViewDataset(paths, 20000), batch_size=1), torch.device("cpu"))
    history = list(csv.DictReader(open(args.run / "validation.csv"))) if (args.run / "validation.csv").exists() else []
    config = metadata.get("train_config", {})
    lines = [
        "# Model card: SSCL (sscl-grasp bundled weights)",
        "",
        f"- Architecture: the SSCL paper's Table I, {parameter_count(network):,} parameters, pure PyTorch.",
        f"- Training data: `{', '.join(config.get('train', []))}` (for `data/train`: "
        "`python -m model.data generate --split train --scenes 600 --views 4 --seed 0 --workers 2 --out data/train`; "
        f"synthetic scenes of pybullet_data meshes, docs/DATA.md), seed {config.get('seed')}.",
        f"- Config: `model/config/train_cpu.yaml` ({config.get('num_points')} points per view, batch {config.get('batch_size')}, "
        f"Adam lr {config.get('lr')}, halved every {config.get('lr_step_epochs')} epochs).",
        "- Command: `python -m model.train --config model/config/train_cpu.yaml"
        + (f" --time-limit-minutes {config['time_limit_minutes']:g}" if config.get("time_limit_minutes") else "")
        + f"`, then `python -m model.card --run {args.run}`.",
        f"- Steps {metadata.get('steps')}, epochs completed {metadata.get('epochs_completed')}, "
        f"wall time {metadata.get('wall_seconds', 0) / 60:.0f} min on 2 CPU cores.",
        "",
        f"## Validation: {len(paths)} held-out views of the `seen` split (new scenes, training objects), 20,000 points",
        "",
        "Measured by the `model.card` command above.",
        "",
        "| figure | value | target |",
        "|---|---|---|",
    ]
    lines += [f"| {name} | {value:.3f} | {TARGETS.get(name, '')} |" for name, value in figures.items()]
    if history:
        lines += ["", "## Per-epoch validation during training (40 views)", "", "| epoch | step | precision | recall | v_A median | v_C median | collision acc. | ARI |", "|---|---|---|---|---|---|---|---|"]
        for row in history:
            lines.append(
                f"| {row['epoch']} | {row['step']} | {float(row['graspable_precision']):.3f} | {float(row['graspable_recall']):.3f} | "
                f"{float(row['approach_error_median_deg']):.1f} | {float(row['closing_error_median_deg']):.1f} | "
                f"{float(row['collision_accuracy']):.3f} | {float(row['instance_ari']):.3f} |"
            )
    lines += ["", "![loss curve](loss_curve.png)", "", "## What it is good and bad at", "", "NOTES_PLACEHOLDER", ""]
    (out / "MODEL_CARD.md").write_text("\n".join(lines))
    (out / "validation.json").write_text(json.dumps(figures, indent=1))
    print(json.dumps(figures, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
