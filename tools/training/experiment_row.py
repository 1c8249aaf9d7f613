"""Append one training run's row to docs/training/experiments.csv (the experiment log).

python tools/training/experiment_row.py --run runs/proxy_multi --name multi --budget-minutes 10 --command "..."
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
from pathlib import Path

LOG = Path("docs/training/experiments.csv")
FIGURES = (
    "approach_error_nearest_median_deg",
    "closing_error_nearest_median_deg",
    "approach_error_median_deg",
    "closing_error_median_deg",
    "graspable_precision_at_recall_0.5",
    "collision_accuracy",
    "instance_ari",
    "width_error_mean_mm",
    "baseline_approach_error_nearest_median_deg",
    "baseline_closing_error_nearest_median_deg",
)
COLUMNS = ("name", "commit", "command", "budget_minutes", "steps", "seconds_per_step", "wall_minutes", *FIGURES)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, required=True)
    parser.add_argument("--name", required=True)
    parser.add_argument("--budget-minutes", type=float, required=True)
    parser.add_argument("--command", required=True)
    args = parser.parse_args()
    summary = json.loads((args.run / "summary.json").read_text())
    validation = list(csv.DictReader(open(args.run / "validation.csv")))[-1]
    seconds = [float(row["seconds"]) for row in csv.DictReader(open(args.run / "losses.csv"))]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True).stdout.strip()
    row = {
        "name": args.name,
        "commit": commit + ("+dirty" if dirty else ""),
        "command": args.command,
        "budget_minutes": args.budget_minutes,
        "steps": summary["steps"],
        "seconds_per_step": round(sorted(seconds)[len(seconds) // 2], 3),
        "wall_minutes": round(summary["wall_seconds"] / 60, 1),
        **{name: round(float(validation[name]), 3) for name in FIGURES},
    }
    LOG.parent.mkdir(parents=True, exist_ok=True)
    new = not LOG.exists()
    with open(LOG, "a", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=COLUMNS)
        if new:
            writer.writeheader()
        writer.writerow(row)
    print(json.dumps(row, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
