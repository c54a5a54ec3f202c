#!/usr/bin/env bash
# usage: nice -n 10 bash scripts/bench-tune.sh [CONDITION [ROBOT [OUT]]]
#        (defaults: hydraulic, sarcos (the default arm), models/gains/ROBOT-CONDITION.json)
#
# The tuner's benchmark (issue 14; not a timed test): all eight laws, 60 trials each, training seeds 1-3, the
# paper's three speeds (8, 4, 2 s per cycle), held-out seeds 101-103, on a local pool of one thread per CPU.
# Prints the wall time and the trials per second; the budget is 10 minutes on 2 cores. The gains file it writes
# is what models/gains/ bundles (see models/gains/README.md). The trial journal goes to a fresh temporary folder,
# so a rerun times every trial again instead of replaying them.
# Needs the package with Optuna in .venv (bash scripts/test.sh creates it; or pip install '.[tune]' into it).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
CONDITION=${1:-hydraulic}
ROBOT=${2:-sarcos}
OUT=${3:-models/gains/$ROBOT-$CONDITION.json}
TRIALS=60
LAWS=8
JOURNAL=$(mktemp -d)
trap 'rm -rf "$JOURNAL"' EXIT

echo "== uptime before (the time is worthless if other jobs hold the cores); $(nproc) CPUs"
uptime
START=$(date +%s.%N)
.venv/bin/python -m taskspace tune --law all --condition "$CONDITION" --robot "$ROBOT" --trials "$TRIALS" \
  --train-seeds 1 2 3 --heldout-seeds 101 102 103 --periods 8 4 2 --seed 0 --journal "$JOURNAL" --out "$OUT"
END=$(date +%s.%N)
echo "== uptime after"
uptime
awk -v s="$START" -v e="$END" -v n=$((TRIALS * LAWS)) \
  'BEGIN { t = e - s; printf "tuned %d laws x %d trials = %d trials in %.0f s (%.1f min): %.2f trials/s\n", n / '"$TRIALS"', '"$TRIALS"', n, t, t / 60, n / t }'
