"""Per-call time of taskspace's Python bindings next to Pinocchio's (pin 4.1.0), in the same process, and the
batch rnea throughput next to native Rust and next to itself on one core (RAYON_NUM_THREADS=1).

    python crates/py/bench/bench_python.py [--native-rnea NS] [--calls N] [--passes P]

Both libraries get the same inputs: K = 1000 random states (q uniform within the URDF limits, v ~ U(-2, 2),
a ~ U(-5, 5), seed 42) as separate contiguous float64 arrays, cycled through in the timed loop; each pass
times N calls and gives a mean; the min over P passes is reported. scripts/bench-python.sh runs this with the
native per-call rnea time of taskspace-dynamics (its `pinocchio_format` example) for the batch comparison.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]


def per_call(f, args_list, calls, passes):
    """Min over passes of the mean ns per call of f(*args), cycling through args_list."""
    k = len(args_list)
    best = float("inf")
    for _ in range(passes):
        t0 = time.perf_counter_ns()
        for i in range(calls):
            f(*args_list[i % k])
        best = min(best, (time.perf_counter_ns() - t0) / calls)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--urdf", default=str(ROOT / "models" / "panda_arm7.urdf"))
    ap.add_argument("--frame", default="panda_hand_tcp")
    ap.add_argument("--calls", type=int, default=100_000)
    ap.add_argument("--passes", type=int, default=7)
    ap.add_argument("--batch", type=int, default=100_000)
    ap.add_argument("--native-rnea", type=float, default=None, help="native Rust rnea, ns per call (same machine, same run)")
    ap.add_argument("--batch-only", type=int, default=None, help="print only the batch rnea's ns per sample over this many")
    args = ap.parse_args()

    import taskspace as ts

    if args.batch_only:
        print(batch_rnea_ns(ts, ts.Model.from_urdf(args.urdf), args.batch_only, args.passes))
        return

    import pinocchio as pin

    model = ts.Model.from_urdf(args.urdf)
    pmodel = pin.buildModelFromUrdf(args.urdf)
    pdata = pmodel.createData()
    assert pmodel.nv == model.nv and [pmodel.names[i] for i in range(1, pmodel.njoints)] == model.joint_names

    rng = np.random.default_rng(42)
    k = 1000
    q = rng.uniform(model.lower_limits, model.upper_limits, (k, model.nv))
    v = rng.uniform(-2, 2, (k, model.nv))
    a = rng.uniform(-5, 5, (k, model.nv))
    rows = [(np.ascontiguousarray(q[i]), np.ascontiguousarray(v[i]), np.ascontiguousarray(a[i])) for i in range(k)]
    fid = model.frame_id(args.frame)
    pfid = pmodel.getFrameId(args.frame)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    # Same numbers first: a benchmark of different computations would mean nothing.
    for qi, vi, ai in rows[:20]:
        np.testing.assert_allclose(ts.rnea(model, qi, vi, ai), pin.rnea(pmodel, pdata, qi, vi, ai), atol=1e-9)
        m = pin.crba(pmodel, pdata, qi)
        m = np.triu(m) + np.triu(m, 1).T
        np.testing.assert_allclose(ts.crba(model, qi), m, atol=1e-9)
        np.testing.assert_allclose(
            ts.frame_jacobian(model, qi, fid), pin.computeFrameJacobian(pmodel, pdata, qi, pfid, lwa), atol=1e-9
        )

    cases = [
        ("rnea", lambda qi, vi, ai: ts.rnea(model, qi, vi, ai), lambda qi, vi, ai: pin.rnea(pmodel, pdata, qi, vi, ai)),
        ("crba", lambda qi, vi, ai: ts.crba(model, qi), lambda qi, vi, ai: pin.crba(pmodel, pdata, qi)),
        (
            "frame_jacobian",
            lambda qi, vi, ai: ts.frame_jacobian(model, qi, fid),
            lambda qi, vi, ai: pin.computeFrameJacobian(pmodel, pdata, qi, pfid, lwa),
        ),
    ]
    print(f"== {Path(args.urdf).name}, frame {args.frame}: ns per Python call, min of {args.passes} passes of {args.calls} calls")
    print(f"{'algorithm':<16} {'pinocchio':>10} {'taskspace':>10} {'ratio':>7}")
    for name, ours, theirs in cases:
        # Alternate to spread the machine's drift over both sides.
        p1 = per_call(theirs, rows, args.calls, args.passes)
        t1 = per_call(ours, rows, args.calls, args.passes)
        p2 = per_call(theirs, rows, args.calls, args.passes)
        t2 = per_call(ours, rows, args.calls, args.passes)
        p, t = min(p1, p2), min(t1, t2)
        print(f"{name:<16} {p:>10.0f} {t:>10.0f} {t / p:>6.2f}x")

    n = args.batch
    best = batch_rnea_ns(ts, model, n, args.passes)
    print(f"== batch rnea over {n} samples (one call, (N, n) arrays, {os.cpu_count()} cpus): {best:.1f} ns per sample")
    if args.native_rnea:
        print(f"   native Rust rnea {args.native_rnea:.1f} ns per call: batch throughput = {args.native_rnea / best:.2f} x native")
    # The same batch on one core: rayon's pool is sized once per process, so a child process with one thread.
    single = subprocess.run(
        [sys.executable, __file__, "--urdf", args.urdf, "--batch-only", str(n), "--passes", str(args.passes)],
        env={**os.environ, "RAYON_NUM_THREADS": "1"}, capture_output=True, text=True, check=True,
    )
    one = float(single.stdout.split()[0])
    print(f"   on one core: {one:.1f} ns per sample; all cores give {one / best:.2f}x the single-core throughput")


def batch_rnea_ns(ts, model, n, passes):
    """Min over passes of the ns per sample of one batch rnea call over n random states (seed 7)."""
    rng = np.random.default_rng(7)
    Q = rng.uniform(model.lower_limits, model.upper_limits, (n, model.nv))
    V = rng.uniform(-2, 2, (n, model.nv))
    A = rng.uniform(-5, 5, (n, model.nv))
    best = float("inf")
    for _ in range(passes):
        t0 = time.perf_counter_ns()
        ts.rnea(model, Q, V, A)
        best = min(best, (time.perf_counter_ns() - t0) / n)
    return best


if __name__ == "__main__":
    main()
