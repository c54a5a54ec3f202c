#!/usr/bin/env bash
# usage: scripts/bench-vs-pinocchio.sh [URDF [FRAME [N]]]     (default models/panda_arm7.urdf panda_hand_tcp 100000)
#
# Times taskspace-dynamics (the `pinocchio_format` example) and one step of law 6 (the `khatib_step` example of
# taskspace-controllers, against the kit's `khatib_step`) and native Pinocchio 4.1.0 (the shared kit,
# ../shared/anchors/pinocchio-bench/run.sh) back to back on the same URDF, frame, samples and method, and prints a
# table of the per-call mins and medians and the ratio taskspace / pinocchio of the mins (< 1: we are faster).
# Ours runs before and after the kit, so that the drift of the shared machine shows; the ratio uses the run
# before, and the `after` columns repeat it with the run after. Compare ratios only: absolute times drift.
#
# Environment:
#   PINOCCHIO_BENCH_KIT     the kit's run.sh (default ../shared/anchors/pinocchio-bench/run.sh, from the repo root)
#   PINOCCHIO_BENCH_PASSES  passes per algorithm, >= 7 (default 9), used by both sides
#   BENCH_AFTER=0           skip our second run (after the kit)
#   CARGO_TARGET_DIR        honoured if set (default: the repository's target/)
# The kit's own settings (PINOCCHIO_BENCH_VENV, ...) pass through.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"

die() { echo "bench-vs-pinocchio: $*" >&2; exit 2; }

URDF=${1:-models/panda_arm7.urdf}
FRAME=${2:-panda_hand_tcp}
N=${3:-100000}
KIT=${PINOCCHIO_BENCH_KIT:-../shared/anchors/pinocchio-bench/run.sh}
AFTER=${BENCH_AFTER:-1}
[ -f "$URDF" ] || die "no such URDF file: $URDF"
[ -f "$KIT" ] || die "no Pinocchio kit at $KIT (set PINOCCHIO_BENCH_KIT)"
[[ $N =~ ^[1-9][0-9]*$ ]] || die "N must be a positive integer, got '$N'"
URDF=$(cd "$(dirname "$URDF")" && pwd)/$(basename "$URDF")

echo "== uptime (numbers are worthless if other jobs hold the cores)"
uptime

echo "== building the runner (release)" >&2
cargo build --release --quiet -p taskspace-dynamics --example pinocchio_format -p taskspace-controllers --example khatib_step
BIN=${CARGO_TARGET_DIR:-$ROOT/target}/release/examples/pinocchio_format
LAW=${CARGO_TARGET_DIR:-$ROOT/target}/release/examples/khatib_step
[ -x "$BIN" ] && [ -x "$LAW" ] || die "the runners were not built at $BIN and $LAW"
# Ours: the algorithms, then one step of law 6 (the kit's khatib_step, same task, gains and states).
ours() { "$BIN" "$URDF" "$FRAME" "$N" && "$LAW" "$URDF" "$FRAME" "$N"; }

TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

echo "== taskspace (before the kit)" >&2
ours >"$TMP/ours1"
echo "== pinocchio kit" >&2
bash "$KIT" "$URDF" "$FRAME" "$N" >"$TMP/pin"
if [ "$AFTER" != 0 ]; then
  echo "== taskspace (after the kit)" >&2
  ours >"$TMP/ours2"
else
  : >"$TMP/ours2"
fi

echo "== $(basename "$URDF") frame $FRAME, N=$N, ns per call; ratio = taskspace min / pinocchio min"
awk -v after="$AFTER" '
  FILENAME ~ /pin$/   { pmin[$2] = $3; pmed[$2] = $4; next }
  FILENAME ~ /ours1$/ { order[++k] = $2; tmin[$2] = $3; tmed[$2] = $4; next }
  FILENAME ~ /ours2$/ { amin[$2] = $3; next }
  END {
    hdr = sprintf("%-26s %10s %10s %7s %10s %10s", "algorithm", "pin_min", "ts_min", "ratio", "pin_med", "ts_med")
    if (after != 0) hdr = hdr sprintf(" %10s %7s", "ts_min_aft", "ratio_aft")
    print hdr
    for (i = 1; i <= k; i++) {
      a = order[i]; ref = a; label = a
      if (!(a in pmin) && a == "forward_dynamics") { ref = "aba"; label = a " (vs aba)" }
      if (!(ref in pmin)) { printf "%-26s %10s %10.1f %7s %10s %10.1f\n", label, "-", tmin[a], "-", "-", tmed[a]; continue }
      line = sprintf("%-26s %10.1f %10.1f %6.2fx %10.1f %10.1f", label, pmin[ref], tmin[a], tmin[a] / pmin[ref], pmed[ref], tmed[a])
      if (after != 0) line = line sprintf(" %10.1f %6.2fx", amin[a], amin[a] / pmin[ref])
      print line
    }
  }' "$TMP/pin" "$TMP/ours1" "$TMP/ours2"
