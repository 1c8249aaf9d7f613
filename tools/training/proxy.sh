#!/usr/bin/env bash
# One recipe on the fixed proxy of docs/TRAINING.md: seed 0, data/train, the first 40 views of
# data/seen at 20,000 points, a wall budget planned into steps from the measured step time.
#   tools/training/proxy.sh NAME MINUTES THREADS [--set KEY=VALUE ...]
# Appends the run's row to docs/training/experiments.csv (tools/training/experiment_row.py).
set -euo pipefail
name=$1 minutes=$2 threads=$3
shift 3
out=runs/proxy_$name
.venv/bin/python -m model.training.train --config model/config/train_cpu.yaml --out "$out" --budget-minutes "$minutes" \
  --set threads="$threads" --set val_every=1000000 --set val_views=40 "$@"
.venv/bin/python tools/training/experiment_row.py --run "$out" --name "$name" --budget-minutes "$minutes" \
  --command "tools/training/proxy.sh $name $minutes $threads $*"
