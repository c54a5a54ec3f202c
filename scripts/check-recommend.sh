#!/usr/bin/env bash
# The oracle check of issue 19 at a real budget (not part of the test suite): on the default arm and on the Panda,
# each with a seeded random valve plant (`hydraulic` preset) and a seeded random hydraulic servo plant (`sarcos`
# preset, a random servo bandwidth), and on the default arm with inertial errors too (its bodies 10-25 % off, a
# hydraulic servo plant and a 12 s log: the twin identifies the inertias), a log of the true plant goes through
# `python -m taskspace recommend` (told the nominal URDF only), and the recommended law, run
# with its recommended gains on the TRUE plant, is compared with the best law tuned on the true plant itself by the
# same procedure and budget (the oracle the pipeline never sees), on seeds neither tuner saw. Prints both and
# fails when the recommended law is more than 10 % worse. About 10 minutes per case on one core.
#
#   scripts/check-recommend.sh [OUT [CASE...]]   (cases: sarcos panda sarcos-hydraulic panda-hydraulic
#                                                 sarcos-inertial, default all;
#                                                 PYTHON: the interpreter with taskspace and optuna, default python)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-${TMPDIR:-/tmp}/check-recommend}"
mkdir -p "$out"
cd "$root/crates/py/tests"
"${PYTHON:-python}" - "$out" "${@:2}" <<'PY'
import sys
import time
from pathlib import Path

import taskspace as ts
from taskspace.__main__ import main
from taskspace.logs import write_log
from test_inertia import true_robot
from test_recommend import TRUTH_SEEDS, oracle, true_hydraulic_plant, true_plant, true_scores
from test_twin import excited_log

out = Path(sys.argv[1])
BUDGET = dict(trials=20, train_seeds=(1, 2), heldout_draws=10, periods=(4.0, 2.0), trajectory={"cycles": 1}, seed=0)
# case: (arm, true plant, its seed, excitation amplitude, the base condition recommend is given, the seed of the
# true arm's inertial errors or None, the log's length in s: what the log
# cannot show, the controller's model error, is the user's to state, and a hydraulic arm's SL controller uses the
# identified model of `sarcos`; the Panda's hydraulic plant is seed 41 because seed 37 draws a delay of 3 periods,
# under which the stiff PD that makes the log, not the pipeline, saturates the Panda's joints)
CASES = {
    "sarcos": ("sarcos", true_plant, 19, 0.2, "hydraulic", None, 2.0),
    "panda": ("panda", true_plant, 23, 0.25, "hydraulic", None, 2.0),
    "sarcos-hydraulic": ("sarcos", true_hydraulic_plant, 31, 0.2, "sarcos", None, 2.0),
    "panda-hydraulic": ("panda", true_hydraulic_plant, 41, 0.2, "sarcos", None, 2.0),
    "sarcos-inertial": ("sarcos", true_hydraulic_plant, 31, 0.2, "sarcos", 5, 12.0),
}
unknown = sorted(set(sys.argv[2:]) - set(CASES))
if unknown:
    sys.exit(f"check-recommend: unknown case {unknown[0]!r} (known: {', '.join(CASES)})")
failed = False
for name in sys.argv[2:] or list(CASES):
    arm, plant, plant_seed, amplitude, base, inertial_seed, seconds = CASES[name]
    nominal = ts.Robot.bundled(arm)
    robot = nominal if inertial_seed is None else true_robot(nominal, inertial_seed)
    condition, truth = plant(plant_seed)
    log = out / f"{name}.csv"
    write_log(excited_log(robot, condition, amplitude=amplitude, seconds=seconds), log)
    started = time.perf_counter()
    b = BUDGET
    argv = ["recommend", str(log), "--robot", arm, "--condition", base, "--out", str(out / name), "--trials", str(b["trials"]),
            "--train-seeds", *map(str, b["train_seeds"]), "--heldout-draws", str(b["heldout_draws"]),
            "--periods", *map(str, b["periods"]), "--cycles", str(b["trajectory"]["cycles"]), "--workers", "1"]
    print("python -m taskspace " + " ".join(argv), flush=True)
    if main(argv) != 0:
        sys.exit(f"{name}: recommend failed")
    pipeline = time.perf_counter() - started
    import json

    result = json.loads((out / name / "recommendation.json").read_text())
    law = result["recommended"]
    gains = next(r["gains"] for r in result["rows"] if r["law"] == law)
    # the true arm runs the nominal arm's figure-8 plane and the tuner starts from its gains, as recommend's twin
    trajectory = result["settings"]["trajectory"]
    mine = true_scores(robot, condition, {law: gains}, b["periods"], trajectory)[law]
    started = time.perf_counter()
    best = oracle(robot, condition, {**b, "trajectory": trajectory}, base_gains=ts.default_gains(nominal))
    best_law = min(best, key=best.get)
    within = mine <= 1.1 * best[best_law]
    failed |= not within
    print(f"{name}: true plant {truth}")
    print(f"{name}: recommend took {pipeline:.0f} s, the oracle {time.perf_counter() - started:.0f} s")
    print(f"{name}: recommended {law}: {1e3 * mine:.3f} mm on the true plant (seeds {TRUTH_SEEDS[0]}-{TRUTH_SEEDS[-1]}); "
          f"oracle {best_law}: {1e3 * best[best_law]:.3f} mm ({'within' if within else 'NOT within'} 10 %)")
    print(f"{name}: oracle per law (mm): " + ", ".join(f"{k} {1e3 * v:.3f}" for k, v in sorted(best.items(), key=lambda kv: kv[1])), flush=True)
sys.exit(1 if failed else 0)
PY
