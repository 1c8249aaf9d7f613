"""Tables and plots from the evaluation's CSV files (computed only from those files, as VGN does)."""

from __future__ import annotations

import statistics
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from model.evaluation.ap.benchmark import PREDICTION_COLUMNS, SCORE_COLUMNS, TIMING_COLUMNS, load_precisions  # noqa: E402
from model.evaluation.ap.precision import summarize  # noqa: E402
from model.evaluation.records import CsvLog  # noqa: E402
from model.evaluation.robot.simulation import ATTEMPT_COLUMNS, summarize_attempts  # noqa: E402
from model.storage import atomic_target  # noqa: E402

# The paper's numbers (GraspNet-1Billion, RealSense; Tables I-IV of Li et al. 2021): a different benchmark.
PAPER_AP = {  # method: {split: (AP, AP0.8, AP0.4)}
    "SSCL (paper)": {"seen": (36.55, 47.22, 19.24), "similar": (28.36, 36.11, 10.85), "novel": (14.01, 16.56, 4.82)},
    "GPD (paper)": {"seen": (22.87, 28.53, 12.84), "similar": (21.33, 27.83, 9.64), "novel": (8.24, 8.89, 2.67)},
}
PAPER_ABLATION_SEEN_AP = {"pose": 25.57, "pose+seg": 26.62, "pose+coll": 34.58, "full": 36.55, "quaternion": 34.96}
PAPER_ROBOT = {"SSCL (paper, real Jaco2)": (76.0, 82.6), "GPD 3-channel (paper)": (61.5, 69.6)}


def _median_seconds(out: Path) -> tuple[dict[tuple[str, str], float], str]:
    """Median seconds per view per (method, split), from the timing stage if it ran, and where from."""
    for name, columns, source in (
        ("timing.csv", TIMING_COLUMNS, "the timing stage (`timing.csv`: a few views per split, nothing else running)"),
        ("predictions.csv", PREDICTION_COLUMNS, "the prediction stage (`predictions.csv`, under whatever else ran then)"),
    ):
        if (out / name).exists():
            times: dict[tuple[str, str], list[float]] = {}
            for row in CsvLog(out / name, columns).rows():
                times.setdefault((row["method"], row["split"]), []).append(float(row["seconds"]))
            if times:
                return {key: statistics.median(values) for key, values in times.items()}, source
    return {}, "nowhere"


def ap_table(out: Path, scorer: str, methods: list[str], splits: list[str], seconds: dict[tuple[str, str], float]) -> list[dict]:
    rows = []
    for method in methods:
        for split in splits:
            summary = summarize(load_precisions(out, scorer, method, split))
            rows.append({"method": method, "split": split, **summary, "seconds": seconds.get((method, split), float("nan"))})
    return rows


def scorer_agreement(out: Path) -> dict:
    """Fraction of graspnetAPI-labelled grasps that the fast scorer labels alike (from scores_graspnet.csv)."""
    path = out / "scores_graspnet.csv"
    rows = CsvLog(path, SCORE_COLUMNS).rows() if path.exists() else []
    grasps = sum(int(r["evaluated"]) for r in rows)

    def fraction(column: str) -> float:
        return sum(int(r[column]) for r in rows) / grasps if grasps else float("nan")

    return {"grasps": grasps, "views": len(rows), "same_label": fraction("same_label"), "same_success": fraction("same_success")}


def plot_precision(out: Path, scorer: str, methods: list[str], splits: list[str], target: Path) -> None:
    figure, axes = plt.subplots(1, len(splits), figsize=(4.2 * len(splits), 3.4), squeeze=False)
    for axis, split in zip(axes[0], splits):
        for method in methods:
            precisions = load_precisions(out, scorer, method, split)
            if precisions:
                curve = 100 * np.stack(precisions).mean(axis=(0, 2))
                axis.plot(np.arange(1, len(curve) + 1), curve, label=method)
        axis.set(title=f"{split} ({scorer} scorer)", xlabel="k", ylabel="Precision@k (%), mean over mu")
        axis.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    figure.tight_layout()
    _save_figure(figure, target)


def plot_success(table: dict, target: Path) -> None:
    methods = sorted({method for method, _ in table})
    counts = sorted({count for _, count in table})
    figure, axis = plt.subplots(figsize=(5.5, 3.4))
    width = 0.8 / max(len(methods), 1)
    for index, method in enumerate(methods):
        values = [100 * table.get((method, count), {}).get("success_rate", np.nan) for count in counts]
        axis.bar(np.arange(len(counts)) + index * width, values, width, label=method)
    axis.set_xticks(np.arange(len(counts)) + width * (len(methods) - 1) / 2, [f"{c} objects" for c in counts])
    axis.set(ylabel="success rate (%)", title="Simulated grasping (PyBullet)")
    axis.legend(fontsize=8)
    figure.tight_layout()
    _save_figure(figure, target)


def _save_figure(figure, target: Path) -> None:
    with atomic_target(target) as temporary:
        figure.savefig(temporary, format="png", dpi=110)
    plt.close(figure)


def _fmt(value: float) -> str:
    return "n/a" if value != value else f"{value:.2f}"


def write_report(out: Path, methods: list[str], splits: list[str], ablations: list[str], meta: dict) -> Path:
    """``out/report.md`` with every table and plot; returns its path."""
    lines = [
        f"# Evaluation report: {meta['title']}",
        "",
        "Made by these commands, in this order, into one output folder "
        "(each stage resumes from the folder's CSV files; `invocations.jsonl`):",
        "",
        "```bash",
    ]
    lines += meta["commands"] + ["```", ""]
    lines += [f"- {key}: {value}" for key, value in meta.get("facts", {}).items()]
    median_seconds, seconds_source = _median_seconds(out)
    lines += ["", "## 1. AP (GraspNet-1Billion's definition) on the synthetic benchmark", ""]
    lines += [
        "The paper's numbers are on GraspNet-1Billion (real RealSense scenes); ours are on this project's "
        "synthetic views (`docs/DATA.md`). They are not the same benchmark.",
        "",
    ]
    for scorer in meta["scorers"]:
        lines += [
            f"**Scorer: {scorer}** ({'graspnetAPI eval_grasp, dex-net force closure' if scorer == 'graspnet' else 'the fast own scorer'})",
            "",
        ]
        lines += ["| method | " + " | ".join(f"{s} AP | {s} AP0.8 | {s} AP0.4" for s in splits) + " | views | s/view (median) |"]
        lines += ["|---" * (2 + 3 * len(splits) + 1) + "|"]
        table = ap_table(out, scorer, methods, splits, median_seconds)
        for method in methods:
            mine = [r for r in table if r["method"] == method]
            cells = " | ".join(f"{_fmt(r['AP'])} | {_fmt(r['AP0.8'])} | {_fmt(r['AP0.4'])}" for r in mine)
            views = "/".join(str(r["views"]) for r in mine)
            seconds = _fmt(statistics.median([r["seconds"] for r in mine])) if mine else "n/a"
            lines.append(f"| {method} | {cells} | {views} | {seconds} |")
        for name, values in PAPER_AP.items():
            cells = " | ".join(" | ".join(f"{v:.2f}" for v in values[s]) if s in values else "- | - | -" for s in splits)
            lines.append(f"| {name} | {cells} | GraspNet-1B | - |")
        lines += ["", f"s/view: median wall time per view on this machine, from {seconds_source}."]
        plot = f"precision_{scorer}.png"
        plot_precision(out, scorer, methods, splits, out / plot)
        lines += ["", f"![Precision@k]({plot})", ""]
    agreement = scorer_agreement(out)
    if agreement["grasps"]:
        lines += [
            f"Fast scorer vs graspnetAPI on the grasps graspnetAPI evaluated: the same per-grasp label "
            f"(friction level or failure) on {100 * agreement['same_label']:.1f}% of {agreement['grasps']} grasps "
            f"({agreement['views']} views), the same success/failure at mu = 1.2 on {100 * agreement['same_success']:.1f}%.",
            "",
        ]
    if ablations:
        lines += ["## 2. Ablations (Tables II and III)", "", meta.get("ablation_budget", ""), ""]
        lines += [
            "| variant | " + " | ".join(f"{s} AP" for s in splits) + " | paper seen AP (GraspNet-1B) |",
            "|---" * (len(splits) + 2) + "|",
        ]
        table = ap_table(out, "fast", [f"ablation:{a}" for a in ablations], splits, median_seconds)
        for variant in ablations:
            mine = [r for r in table if r["method"] == f"ablation:{variant}"]
            lines.append(f"| {variant} | " + " | ".join(_fmt(r["AP"]) for r in mine) + f" | {PAPER_ABLATION_SEEN_AP[variant]:.2f} |")
        lines += [
            "",
            "Scorer: fast own scorer. `quaternion` is the full model trained with the quaternion-angle rotation loss (Table III).",
            "",
        ]
    attempts_path = out / "attempts.csv"
    if attempts_path.exists():
        table = summarize_attempts(CsvLog(attempts_path, ATTEMPT_COLUMNS).rows())
        lines += ["## 3. Simulated robot experiment (Table IV)", "", meta.get("simulation", ""), ""]
        lines += [
            "| method | objects | scenes | objects placed | attempts | success rate | completion rate |",
            "|---|---|---|---|---|---|---|",
        ]
        for (method, count), values in table.items():
            lines.append(
                f"| {method} | {count} | {values['scenes']} | {values['placed']} | {values['attempts']} | "
                f"{100 * values['success_rate']:.1f}% | {100 * values['completion_rate']:.1f}% |"
            )
        for name, (success, completion) in PAPER_ROBOT.items():
            lines.append(f"| {name} | 5/8/10 | 9 | - | - | {success:.1f}% | {completion:.1f}% |")
        if table:
            plot_success(table, out / "success.png")
            lines += ["", "![success rates](success.png)", ""]
    report = out / "report.md"
    with atomic_target(report) as temporary:
        Path(temporary).write_text("\n".join(lines) + "\n")
    return report
