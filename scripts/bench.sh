#!/usr/bin/env bash
# usage: scripts/bench.sh            (about 3 minutes on 2 idle cores; the first run sets up the kits, minutes more)
#
# Every speed comparison of the project in one run, then one table of issue 16's rows: the figure now, its target
# and goal, and whether it meets them. Each comparison is a ratio measured in the same run against its anchor:
#   1. scripts/bench-vs-pinocchio.sh   the algorithms, all_terms and one Khatib step against native Pinocchio
#                                      (Panda, frame panda_hand_tcp)
#   2. law_ratios                      each law's step on the default arm as a multiple of one RNEA call
#   3. scripts/bench-vs-mujoco.sh      the plant's RK4 and Euler steps against mj_step (Panda)
#   4. scripts/bench-python.sh         Python per call against Pinocchio's bindings, and the batch throughput
# Their full outputs are kept in BENCH_OUT (default target/bench/) next to summary.txt.
# Environment: BENCH_OUT; the four scripts' own settings pass through (BENCH_TABLE=0 is set for the MuJoCo one:
# the wall time of the 24-run table is not a row here). Compare ratios only: absolute times drift on shared VMs.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
OUT=${BENCH_OUT:-${CARGO_TARGET_DIR:-$ROOT/target}/bench}
mkdir -p "$OUT"

echo "== uptime (numbers are worthless if other jobs hold the cores)"
uptime | tee "$OUT/uptime.txt"
# A comparison that fails (a kit that cannot be set up, say) leaves its rows MISSING in the summary; the others run.
echo "== 1/4 Pinocchio" >&2
bash scripts/bench-vs-pinocchio.sh | tee "$OUT/pinocchio.txt" || echo "== bench-vs-pinocchio.sh failed" >&2
echo "== 2/4 law steps against RNEA" >&2
cargo run --release --quiet -p taskspace-controllers --example law_ratios | tee "$OUT/laws.txt" || echo "== law_ratios failed" >&2
echo "== 3/4 MuJoCo" >&2
BENCH_TABLE=0 bash scripts/bench-vs-mujoco.sh | tee "$OUT/mujoco.txt" || echo "== bench-vs-mujoco.sh failed" >&2
echo "== 4/4 Python" >&2
bash scripts/bench-python.sh | tee "$OUT/python.txt" || echo "== bench-python.sh failed" >&2
uptime | tee -a "$OUT/uptime.txt"

python3 - "$OUT" <<'PY' | tee "$OUT/summary.txt"
import re, sys
from pathlib import Path

out = Path(sys.argv[1])
def rows(name, pattern):
    """{first column: ratio} from the lines of a comparison's table whose ratio column matches `pattern`."""
    found = {}
    for line in (out / name).read_text().splitlines():
        m = re.match(pattern, line)
        if m:
            found[m.group(1)] = float(m.group(2))
    return found

ratio = r"^(\S+)\s+[\d.]+\s+[\d.]+\s+([\d.]+)x"
pin = rows("pinocchio.txt", ratio)
mj = rows("mujoco.txt", ratio)
py = rows("python.txt", ratio)
laws = rows("laws.txt", r"^\d+\s+(\S+)\s+\d+\s+\d+\s+([\d.]+)$")
# the batch's throughput on all cores over one core: a speed-up (above 1 is better), shown as the inverse ratio
speedup = rows("python.txt", r"^\s+(on) one core: .* give ([\d.]+)x the single-core throughput")
batch = [1.0 / speedup["on"]] if "on" in speedup else [None]

# (row, the ratios it covers, target, goal): the row passes when its worst ratio is at or below the target.
ROWS = [
    ("crba vs Pinocchio", [pin.get("crba")], 0.8, 0.6),
    ("fk", [pin.get("fk")], 0.7, 0.5),
    ("jacobians / frame_jacobian", [pin.get("jacobians"), pin.get("frame_jacobian")], 0.7, 0.5),
    ("minverse", [pin.get("minverse")], 0.6, 0.5),
    ("rnea, nle, aba, gravity (keep)", [pin.get(k) for k in ("rnea", "nle", "aba", "gravity")], 0.6, 0.45),
    ("law step / RNEA, every law (default arm)", list(laws.values()) or [None], 2.0, 1.5),
    ("Khatib step vs the kit's khatib_step", [pin.get("khatib_step")], 0.35, 0.25),
    ("all_terms vs computeAllTerms", [pin.get("all_terms")], 0.6, 0.4),
    ("plant step RK4 / Euler vs mj_step", [mj.get("step_rk4"), mj.get("step_euler")], 0.5, 0.4),
    ("Python per call crba / frame Jacobian vs pin", [py.get("crba"), py.get("frame_jacobian")], 0.9, 0.8),
    ("Python batch rnea, time on all cores / one core", batch, 1 / 1.8, 1 / 1.8),
]
loads = [line.split("load average:")[-1].strip() for line in (out / "uptime.txt").read_text().splitlines() if "load average" in line]
print(f"== summary (ratios; below 1 is faster than the anchor); load average before: {loads[0]}, after: {loads[-1]}")
print(f"{'what':<46} {'now':>14} {'target':>7} {'goal':>6}  verdict")
for what, values, target, goal in ROWS:
    if any(v is None for v in values):
        print(f"{what:<46} {'not measured':>14} {target:>6.2f}x {goal:>5.2f}x  MISSING (see the outputs in {out})")
        continue
    now = " / ".join(f"{v:.2f}" for v in values) if len(values) <= 4 else f"{min(values):.2f}-{max(values):.2f}"
    worst = max(values)
    verdict = "goal" if worst <= goal else "pass" if worst <= target else "miss"
    print(f"{what:<46} {now:>14} {target:>6.2f}x {goal:>5.2f}x  {verdict}")
PY
