"""Bundle a training run: copy its weights into the package and write the model card.

    python -m model.training.card --run runs/cpu [--val data/seen --val-views 80] [--out model/weights/candidates/NAME]
    python -m model.training.card --weights runs/mid/sscl.safetensors --val data/val_varied --val-views 44

Writes ``model/weights/sscl.safetensors`` (with the operating point calibrated here in its
metadata), ``model/weights/loss_curve.png`` (``--run`` only) and ``model/weights/MODEL_CARD.md``: figures measured
by this command on held-out views at 20,000 and 4,096 points into ``validation.json`` (its table
is on docs/RESULTS.md, not restated in the card). ``model/weights/CARD_NOTES.md`` (hand-written) is
appended.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from torch.utils.data import DataLoader  # noqa: E402

from model.data.views import view_paths  # noqa: E402
from model.geometry.gripper import gripper_from_metadata  # noqa: E402
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network, read_metadata, save_weights  # noqa: E402
from model.net.network import SSCLNet, parameter_count  # noqa: E402
from model.storage import atomic_save_json, atomic_write_bytes  # noqa: E402
from model.training.dataset import ViewDataset  # noqa: E402
from model.training.metrics import validation_table  # noqa: E402
from model.training.train import validate  # noqa: E402

DENSITIES = (20000, 4096)
OPERATING_RECALL = 0.9  # of the planner's graspable threshold, on the validation views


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
        (axes[0] if name == "total" else axes[1]).plot(steps[window - 1 :], smooth, label=name)
    axes[0].set_yscale("log")
    for axis, title in zip(axes, ("total loss", "terms")):
        axis.set_xlabel("step")
        axis.set_title(f"{title} (moving mean over {window} steps)")
        axis.legend()
    figure.tight_layout()
    figure.savefig(out, dpi=90)


def bundle(weights: Path, network: SSCLNet, operating_point: dict, target: Path = BUNDLED_WEIGHTS) -> None:
    """Copy ``weights`` (loaded as ``network``, its decoding included) to ``target`` (the package's
    bundled weights by default) with the calibrated operating point in its metadata."""
    metadata = read_metadata(weights)
    metadata.pop("network_config")
    gripper = gripper_from_metadata(metadata).as_dict()
    save_weights(target, network, {**metadata, "gripper": gripper, "operating_point": operating_point})


def measure(network: SSCLNet, paths: list[Path], baseline_width: float) -> dict[int, dict[str, float]]:
    """The validation figures of ``network`` on the views ``paths`` at each of ``DENSITIES``."""
    return {
        density: validate(
            network,
            DataLoader(
                ViewDataset(
                    paths,
                    density,
                    normals=network.config.normals,
                    height=network.config.height,
                    grid_normals=float(network.config.grid_normals),
                ),
                batch_size=1,
            ),
            torch.device("cpu"),
            baseline_width,
        )
        for density in DENSITIES
    }


def calibrate(figures: dict[int, dict[str, float]], foreground_threshold: float | None = None) -> dict:
    """The operating point: the graspable threshold that keeps 90 % of the graspable points (at
    20,000 points), collision-free probability 0.5 (the classifier's own boundary), and the most
    accurate foreground threshold (the semantic head's training prior corrected). Recall 0.5 (where
    the card's precision target is set) left 1-18 grasps a view, too few for the AP's top 50."""
    dense = figures[DENSITIES[0]]
    point = {"graspable_threshold": round(dense[f"graspable_threshold_at_recall_{OPERATING_RECALL}"], 4), "collision_threshold": 0.5}
    if foreground_threshold is not None:  # chosen by validation AP, given to the card
        point["foreground_threshold"] = foreground_threshold
    elif "foreground_threshold_most_accurate" in dense:
        point["foreground_threshold"] = dense["foreground_threshold_most_accurate"]
    return point


def operating_point_line(point: dict, foreground_chosen_by_ap: bool = False) -> str:
    foreground = point.get("foreground_threshold")
    why = "chosen by validation AP, given to this command" if foreground_chosen_by_ap else "the most accurate foreground on these views"
    return (
        f"- Operating point (stored in the weights, used by the planner): graspable probability >= "
        f"{point['graspable_threshold']} (recall {OPERATING_RECALL} on these views), collision-free probability >= 0.5"
        + ("." if foreground is None else f", object probability > {foreground} ({why}).")
    )


def write_figures(folder: Path, figures: dict[int, dict[str, float]]) -> None:
    """``validation.json`` beside the weights, keyed by density."""
    atomic_save_json(folder / "validation.json", {str(k): v for k, v in figures.items()})


def recalibrate(weights: Path, val: Path, val_views: int, foreground_threshold: float | None = None) -> int:
    """Measure committed weights again on the validation views and store the operating point
    calibrated from those figures (the tensors unchanged): for a decoding knob added after the
    weights were bundled. Rewrites the weights' metadata, the ``validation.json`` beside them and
    the operating-point line of their ``MODEL_CARD.md``, which records the command."""
    metadata = read_metadata(weights)
    network = load_network(weights)
    figures = measure(network, view_paths(val)[:val_views], metadata.get("train_width_mean_m") or 0.05)
    point = calibrate(figures, foreground_threshold)
    stored = {key: value for key, value in metadata.items() if key != "network_config"}
    save_weights(weights, network, {**stored, "operating_point": point})
    write_figures(weights.parent, figures)
    card = weights.parent / "MODEL_CARD.md"
    if card.exists():
        command = f"python -m model.training.card --recalibrate {weights} --val {val} --val-views {val_views}" + (
            "" if foreground_threshold is None else f" --foreground-threshold {foreground_threshold:g}"
        )
        lines = [
            f"{operating_point_line(point, foreground_chosen_by_ap=foreground_threshold is not None)} Recalibrated by `{command}`."
            if line.startswith("- Operating point")
            else line
            for line in card.read_text().splitlines()
        ]
        atomic_write_bytes(card, ("\n".join(lines) + "\n").encode())
    print(f"{weights}: operating point {point}")
    print("\n".join(validation_table(figures)))
    return 0


def made_by_lines(metadata: dict, card_command: str, weights: Path, train_command: str | None) -> list[str]:
    """The card's lines on how ``weights`` were made: a training run's command (``train_command``)
    and length, or, without a run, the interpolation recorded in their metadata (the end's training
    recipe above it)."""
    config = metadata.get("train_config", {})
    if train_command is not None:
        return [
            f"- Command: `{train_command}`, then `{card_command}`"
            + (f" (started from `{config['init_weights']}` as it was then)" if config.get("init_weights") else "")
            + ".",
            f"- Steps {metadata.get('steps')} of {metadata.get('planned_steps')} planned, "
            f"wall time {metadata.get('wall_seconds', 0) / 60:.0f} min on 2 CPU cores.",
        ]
    mix = metadata.get("interpolation")
    if mix is None:
        return [f"- Command: `{card_command}` (the weights file's origin is not recorded in its metadata)."]
    return [
        f"- Made without training: {mix['alpha']:g} of the way from `{mix['start']}` (as it was then) to `{mix['end']}` "
        f"(that run's recipe above: {metadata.get('steps')} steps from `{config.get('init_weights')}`, "
        f"{metadata.get('wall_seconds', 0) / 60:.0f} min on 2 CPU cores), every tensor on the straight line between them.",
        f"- Command: `python -m model.training.interpolate --start {mix['start']} --end {mix['end']} --alpha {mix['alpha']:g} "
        f"--out {weights}`, then `{card_command}`.",
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m model.training.card", description=__doc__.splitlines()[0])
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--run", type=Path, help="the training run to bundle (its weights, losses and validation history)")
    source.add_argument(
        "--weights",
        type=Path,
        help="instead: bundle a weights file made without a run of its own (python -m model.training.interpolate's); "
        "its card says how it was made, from its metadata",
    )
    source.add_argument(
        "--recalibrate", type=Path, metavar="WEIGHTS", help="instead: measure committed weights again and store their operating point"
    )
    parser.add_argument("--val", type=Path, default=Path("data/seen"))
    parser.add_argument("--val-views", type=int, default=80)
    parser.add_argument(
        "--out",
        type=Path,
        default=BUNDLED_WEIGHTS.parent,
        help="where the weights and their card go: the package's bundle by default, a folder under model/weights/candidates/ for a candidate",
    )
    parser.add_argument(
        "--train-command",
        default="python -m model.training.train --config model/config/train_cpu.yaml",
        help="the training command of the run, for the card",
    )
    parser.add_argument(
        "--choice-radius-deg",
        type=float,
        default=None,
        help="pick approach and jaw-line bins by the probability within this angle (network.choice_radius_deg); default: as trained",
    )
    parser.add_argument(
        "--normal-prior",
        type=float,
        default=None,
        help="weigh approach bins towards the surface by this much (network.normal_prior); default: as trained",
    )
    parser.add_argument(
        "--refine-approach",
        action="store_true",
        help="v_A as the mean direction of the chosen bin's neighbourhood (network.refine_approach)",
    )
    parser.add_argument(
        "--foreground-threshold",
        type=float,
        default=None,
        help="the object-probability threshold to store, chosen by validation AP (python -m model.evaluation.refine_sweep); "
        "default: the most accurate per point on the --val views",
    )
    args = parser.parse_args(argv)
    if args.foreground_threshold is not None and not 0.0 < args.foreground_threshold < 1.0:
        parser.error(f"--foreground-threshold must lie in (0, 1), got {args.foreground_threshold}")
    torch.set_num_threads(2)
    if args.recalibrate is not None:
        return recalibrate(args.recalibrate, args.val, args.val_views, args.foreground_threshold)
    if args.run is None and args.weights is None:
        parser.error("one of --run, --weights or --recalibrate is required")
    from_run = args.run is not None
    weights = args.run / "weights.safetensors" if from_run else args.weights
    if not weights.is_file():
        parser.error(f"{'--run' if from_run else '--weights'}: {weights} is not a file")
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    metadata = read_metadata(weights)
    # (network field, command-line flag, value given): one list for the network and the card's command
    given = [
        (name, flag, value)
        for name, flag, value in (
            ("choice_radius_deg", "--choice-radius-deg", args.choice_radius_deg),
            ("normal_prior", "--normal-prior", args.normal_prior),
            ("refine_approach", "--refine-approach", args.refine_approach or None),
        )
        if value is not None
    ]
    decoding = {name: value for name, _, value in given}
    network = load_network(weights, decoding=decoding)
    paths = view_paths(args.val)[: args.val_views]
    baseline_width = metadata.get("train_width_mean_m") or 0.05
    figures = measure(network, paths, baseline_width)
    operating_point = calibrate(figures, args.foreground_threshold)
    bundle(weights, network, operating_point, out / BUNDLED_WEIGHTS.name)
    if from_run:
        plot_losses(args.run / "losses.csv", out / "loss_curve.png")
    else:  # no losses of its own: a curve left from the weights bundled before would describe others
        (out / "loss_curve.png").unlink(missing_ok=True)
    history_csv = args.run / "validation.csv" if from_run else None
    history = list(csv.DictReader(open(history_csv))) if history_csv is not None and history_csv.exists() else []
    config = metadata.get("train_config", {})
    card_command = "python -m model.training.card " + (
        (f"--run {args.run}" if from_run else f"--weights {args.weights}")
        + f" --val {args.val} --val-views {args.val_views}"
        + ("" if out == BUNDLED_WEIGHTS.parent else f" --out {out}")
        + "".join(f" {flag}" if value is True else f" {flag} {value:g}" for _, flag, value in given)
        + ("" if args.foreground_threshold is None else f" --foreground-threshold {args.foreground_threshold:g}")
    )
    lines = [
        "# Model card: SSCL (sscl-grasp bundled weights)"
        if out == BUNDLED_WEIGHTS.parent
        else f"# Model card: SSCL, candidate `{out.name}` (not bundled)",
        "",
        f"- Architecture: the SSCL paper's Table I, {parameter_count(network):,} parameters, pure PyTorch.",
        f"- Training data: `{', '.join(config.get('train', []))}` (synthetic scenes of pybullet_data meshes, docs/DATA.md), seed {config.get('seed')}.",
        f"- Recipe (docs/TRAINING.md): {config.get('num_points')} points per view, batch {config.get('batch_size')}, "
        f"decoding {config.get('decode_points') or 'every'} points per view, labels `{config.get('loss', {}).get('labels', 'multi')}`, "
        f"Adam lr {config.get('lr')} (warm-up {config.get('warmup_steps')} steps, flat, cosine from {config.get('decay_start')} of the plan to {config.get('min_lr')}).",
        *made_by_lines(metadata, card_command, weights, args.train_command if from_run else None),
        operating_point_line(operating_point, foreground_chosen_by_ap=args.foreground_threshold is not None),
        "",
        f"## Validation: {len(paths)} held-out views of `{args.val}`",
        "",
        f"Measured by the `model.training.card` command above at {' and '.join(f'{d:,}' for d in DENSITIES)} points, each figure",
        f"beside the trivial predictor's (its width: the training mean, {baseline_width * 1000:.1f} mm) and the normal rule's, into",
        "`validation.json`. The table is on the results page, docs/RESULTS.md, written from that file",
        "(`python -m model.evaluation.results`).",
    ]
    if history:
        lines += [
            "",
            "## Validation during training (40 views, 20,000 points)",
            "",
            "| step | precision at recall 0.5 | v_A nearest | v_C nearest | collision acc. | ARI |",
            "|---|---|---|---|---|---|",
        ]
        for row in history:
            lines.append(
                f"| {row['step']} | {float(row['graspable_precision_at_recall_0.5']):.3f} | {float(row.get('approach_error_nearest_median_deg', 'nan')):.1f} | "
                f"{float(row.get('closing_error_nearest_median_deg', 'nan')):.1f} | {float(row['collision_accuracy']):.3f} | {float(row['instance_ari']):.3f} |"
            )
    lines += ["", "![loss curve](loss_curve.png)", ""] if from_run else [""]
    notes = out / "CARD_NOTES.md"
    if notes.exists():
        lines += [notes.read_text()]
    atomic_write_bytes(out / "MODEL_CARD.md", "\n".join(lines).encode())
    write_figures(out, figures)
    print("\n".join(validation_table(figures)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
