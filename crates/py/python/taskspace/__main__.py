"""The command line: ``python -m taskspace table|simulate|animate|figure8|report|tune|recommend|excite ...`` (``--help`` on each).

The options follow the Rust ``figure8`` example's: the robot (``--robot`` for a bundled arm, or ``--urdf``
with ``--frame``), the condition preset and its overrides, the gains, the seed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Optional, Sequence

from . import _native
from .sim import CONDITIONS, LAWS, PAPER_PERIODS, Robot, _default_robot, condition, simulate, table

_LAWS_HELP = "laws by short name or paper number: " + ", ".join(f"{i + 1} {name}" for i, name in enumerate(LAWS))


def _floats(what: str, count: Optional[int] = None):
    """An argparse type: comma-separated finite numbers (``0.1,0,-0.2``), ``count`` of them if given."""

    def parse(text: str) -> list:
        try:
            values = [float(x) for x in text.split(",")]
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be comma-separated numbers, got {text!r}") from None
        if not all(v == v and abs(v) != float("inf") for v in values):
            raise argparse.ArgumentTypeError(f"{what} must be finite numbers, got {text!r}")
        if count is not None and len(values) != count:
            raise argparse.ArgumentTypeError(f"{what} takes {count} numbers, got {len(values)} ({text!r})")
        return values

    return parse


def _robot_options(p: argparse.ArgumentParser) -> None:
    robot = p.add_argument_group("robot (default: the bundled default arm, sarcos)")
    robot.add_argument("--robot", default=None, metavar="NAME",
                       help="a bundled robot with its task frame and rest posture: " + ", ".join(Robot.bundled_names()))
    robot.add_argument("--urdf", default=None, metavar="FILE", help="a robot from a URDF file (needs --frame)")
    robot.add_argument("--frame", default=None, metavar="NAME", help="the task frame, whose origin (plus --offset) tracks the figure-8")
    robot.add_argument("--offset", default=None, type=_floats("--offset", 3), metavar="X,Y,Z",
                       help="the task point in the task frame (m, default 0,0,0)")
    robot.add_argument("--rest", default=None, type=_floats("--rest"), metavar="Q1,...",
                       help="the rest posture (rad, one per joint): the start of every run and the posture cost's q_rest")


def _common(p: argparse.ArgumentParser, default_condition: str = "ideal", why: str = "") -> None:
    _robot_options(p)
    cond = p.add_argument_group("condition")
    cond.add_argument("--condition", default=default_condition, choices=CONDITIONS, metavar="PRESET",
                      help=f"condition preset: {', '.join(CONDITIONS)} (default {default_condition}{why})")
    cond.add_argument("--seed", type=int, default=1, help="seed of the model error and the sensor noise (default 1)")
    cond.add_argument("--model-error", type=float, default=None,
                      help="relative inertial model error of the controller in [0, 1), replacing the condition's")
    cond.add_argument("--controller-urdf", default=None, metavar="FILE",
                      help="the controller's model from a second URDF (same joints) instead of the condition's")
    cond.add_argument("--engine", default=None, choices=("native", "rapier"),
                      help="physics engine: native (this project's ABA and RK4) or rapier; default the condition's")
    cond.add_argument("--control-rate", type=float, default=None, metavar="HZ", help="control rate (a divisor of the plant rate)")
    cond.add_argument("--valve-lag", type=float, default=None, metavar="SECONDS", help="valve time constant (0: no lag)")
    cond.add_argument("--friction", type=float, default=None, metavar="SCALE", help="multiplier of the joint friction (the URDF's, or the floor where it has less; 0: none)")
    cond.add_argument("--q-noise", type=float, default=None, metavar="RAD", help="joint position noise (standard deviation)")
    cond.add_argument("--v-noise", type=float, default=None, metavar="RAD_S", help="joint velocity noise (standard deviation)")
    cond.add_argument("--velocity-from-differences", action="store_true",
                      help="measure joint velocities by differences of the noisy positions instead of a velocity sensor")
    cond.add_argument("--vision", type=float, default=None, metavar="HZ",
                      help="task-space feedback from a slow position sensor at this rate (e.g. 60 for vision)")
    cond.add_argument("--vision-delay", type=float, default=0.0, metavar="SECONDS", help="latency of the task-space sensor (default 0)")
    cond.add_argument("--vision-noise", type=float, default=0.0, metavar="M", help="position noise of the task-space sensor (default 0)")

    gains = p.add_argument_group("gains (default: the robot's defaults)")
    gains.add_argument("--kp", type=float, default=None, help="task stiffness K_p; K_d follows as 2 sqrt(K_p) unless given")
    gains.add_argument("--kd", type=float, default=None, help="task damping K_d")
    gains.add_argument("--alpha", type=float, default=None, help="posture gradient step alpha")


def _gains(args) -> Optional[dict]:
    """The gain overrides of the options, as the Rust example's (``Gains::with_task_stiffness``, then K_d, alpha)."""
    g = {}
    if args.kp is not None:
        kd = 2.0 * max(args.kp, 0.0) ** 0.5
        g.update(kp=args.kp, kd=kd, kp_orientation=2.0 * args.kp, kd_orientation=kd)
    if args.kd is not None:
        g["kd"] = args.kd
    if args.alpha is not None:
        g["alpha"] = args.alpha
    return g or None


def _robot(args) -> Optional[Robot]:
    """The robot of the options, or None for the default arm. ``--frame``, ``--offset`` and ``--rest`` also
    modify a bundled robot."""
    if args.robot is not None and args.urdf is not None:
        raise _native.TaskspaceError("give --robot or --urdf, not both")
    if args.urdf is not None:
        from ._native import Model

        model = Model.from_urdf(args.urdf)
        if args.frame is None:
            raise _native.TaskspaceError(f"--urdf needs --frame, the task frame; the frames of {args.urdf}: {', '.join(model.frame_names)}")
        return Robot(model, args.frame, _array(args.rest), _array(args.offset))
    if args.robot is None and args.frame is None and args.offset is None and args.rest is None:
        return None
    base = Robot.bundled(args.robot or "sarcos")
    if args.frame is None and args.offset is None and args.rest is None:
        return base
    return Robot(
        base.model,
        args.frame or base.task_frame,
        base.rest if args.rest is None else _array(args.rest),
        base.task_offset if args.offset is None else _array(args.offset),
    )


def _array(values: Optional[list]):
    import numpy as np

    return None if values is None else np.array(values, dtype=np.float64)


def _condition(args) -> dict:
    """The condition preset with the options' overrides, as the Rust example's."""
    if args.controller_urdf is not None and args.model_error is not None:
        raise _native.TaskspaceError("give --model-error or --controller-urdf, not both")
    if args.vision is None and (args.vision_delay or args.vision_noise):
        raise _native.TaskspaceError("--vision-delay and --vision-noise need --vision RATE")
    overrides: dict = {"plant": {}, "sensors": {}}
    for option, key in (("engine", "engine"), ("control_rate", "control_rate_hz")):
        if getattr(args, option) is not None:
            overrides[key] = getattr(args, option)
    for option, key in (("valve_lag", "valve_time_constant"), ("friction", "friction_scale")):
        if getattr(args, option) is not None:
            overrides["plant"][key] = getattr(args, option)
    for option, key in (("q_noise", "q_noise_std"), ("v_noise", "v_noise_std")):
        if getattr(args, option) is not None:
            overrides["sensors"][key] = getattr(args, option)
    if args.velocity_from_differences:
        overrides["sensors"]["velocity_from_differences"] = True
    if args.vision is not None:
        overrides["sensors"]["vision"] = {"rate_hz": args.vision, "delay": args.vision_delay, "noise_std": args.vision_noise}
    if args.controller_urdf is not None:
        overrides["controller_model"] = {"kind": "urdf", "path": args.controller_urdf}
    return condition(args.condition, **overrides)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m taskspace", description="Task-space control experiments of Nakanishi et al. (2005).")
    sub = parser.add_subparsers(dest="command", required=True)

    t = sub.add_parser("table", help="Table I: every law at every speed under one condition")
    _common(t)
    t.add_argument("--laws", nargs="+", default=None, help=_LAWS_HELP + " (default all)")
    t.add_argument("--periods", nargs="+", type=float, default=list(PAPER_PERIODS), help="seconds per cycle (default 8 4 2)")
    t.add_argument("--format", choices=("markdown", "csv", "json"), default="markdown", help="what to print (default markdown)")
    t.add_argument("--output", default=None, help="write the table there instead of printing it")
    t.add_argument("--plot", default=None, help="save a bar chart of the table (PNG, SVG, PDF by extension)")

    s = sub.add_parser("simulate", help="one law on the figure-8; prints its metrics (errors in mm)")
    s.add_argument("law", help=_LAWS_HELP)
    _common(s)
    s.add_argument("--period", type=float, default=2.0, help="seconds per figure-8 cycle (default 2)")
    s.add_argument("--mcap", default=None, help="write an MCAP log of the run (Foxglove)")
    s.add_argument("--plot", default=None, help="save the figure-8 plot")
    s.add_argument("--error-plot", default=None, help="save the task error over time")

    a = sub.add_parser("animate", help="a run, or an MCAP log of one, as a 3-D animation of the arm (GIF, or MP4 with ffmpeg)")
    a.add_argument("--law", default="khatib", help=_LAWS_HELP + " (default khatib)")
    _common(a, "hydraulic")
    a.add_argument("--period", type=float, default=2.0, help="seconds per figure-8 cycle (default 2)")
    a.add_argument("--mcap", default=None, metavar="LOG", help="animate this log (written by --mcap: its own robot, law and condition) instead of a new run")
    a.add_argument("--out", required=True, help="the animation: .gif, or .mp4 when ffmpeg is on the PATH")
    a.add_argument("--fps", type=int, default=20, help="frames per second (default 20)")
    a.add_argument("--speed", type=float, default=1.0, help="playback speed, multiple of real time (default 1)")

    f = sub.add_parser("figure8", help="all eight laws at one speed, plotted like the paper's Figs. 2 and 3")
    _common(f, "hydraulic", ": the paper's figures are measurements on the real arm; under ideal every curve lies on the desired path")
    f.add_argument("--period", type=float, default=8.0, help="seconds per cycle (default 8, Fig. 2; 2 gives Fig. 3)")
    f.add_argument("--plot", required=True, help="save the figure-8 plot here")
    f.add_argument("--error-plot", default=None, help="also save the task error over time")

    u = sub.add_parser("tune", help="tune laws to their own best gains under one condition; writes a gains file")
    u.add_argument("--law", nargs="+", default=["all"], help=_LAWS_HELP + ", or all (default all)")
    u.add_argument("--condition", default="hydraulic", help="condition preset (default hydraulic)")
    _robot_options(u)
    u.add_argument("--trials", type=int, default=60, help="trials per law (default 60; the first is the default gains)")
    u.add_argument("--train-seeds", nargs="+", type=int, default=[1, 2, 3], help="training seeds (default 1 2 3)")
    u.add_argument("--heldout-seeds", nargs="+", type=int, default=[101, 102, 103], help="held-out seeds (default 101 102 103)")
    u.add_argument("--periods", nargs="+", type=float, default=list(PAPER_PERIODS), help="seconds per cycle (default 8 4 2)")
    u.add_argument("--cycles", type=int, default=None, help="measured figure-8 cycles per run (default 2)")
    u.add_argument("--seed", type=int, default=0, help="the optimiser's seed (default 0)")
    u.add_argument("--effort-bound", type=float, default=None, help="the effort budget (default taskspace.tune.EFFORT_BOUND)")
    u.add_argument("--gain-margin", type=float, default=None, help="the gain margin factor (default 1.5)")
    u.add_argument("--out", required=True, help="the gains file to write (JSON)")
    u.add_argument("--journal", default=None, help="folder of the resumable trial journals (default OUT.trials)")
    u.add_argument("--executor", choices=("threads", "dask"), default="threads", help="where runs go (default a local thread pool)")
    u.add_argument("--scheduler", default=None, help="address of a Dask scheduler (implies --executor dask)")
    u.add_argument("--workers", type=int, default=None, help="threads of the local pool (default: one per CPU)")

    c = sub.add_parser("recommend", help="from an arm's log: identify its twin, tune every law on it, recommend one (writes a report)")
    c.add_argument("log", help="the arm's joint log: .mcap, .csv or .parquet (see taskspace.logs for the layout)")
    _robot_options(c)
    c.add_argument("--out", required=True, metavar="DIR", help="directory of the twin, gains files, report and resumable work")
    c.add_argument("--condition", default="hydraulic", metavar="PRESET|FILE",
                   help="the base condition whose other parameters the twin keeps: a preset with the valve actuator or a condition JSON file (default hydraulic)")
    c.add_argument("--laws", "--law", nargs="+", default=["all"], help=_LAWS_HELP + ", or all (default all)")
    c.add_argument("--trials", type=int, default=60, help="trials per law (default 60; the first is the default gains)")
    c.add_argument("--train-seeds", nargs="+", type=int, default=[1, 2, 3], help="training seeds (default 1 2 3)")
    c.add_argument("--heldout-draws", type=int, default=10, help="held-out twins drawn over the identification's uncertainty (default 10; seeds from 101)")
    c.add_argument("--periods", nargs="+", type=float, default=list(PAPER_PERIODS), help="seconds per cycle (default 8 4 2)")
    c.add_argument("--cycles", type=int, default=None, help="measured figure-8 cycles per run (default 2)")
    c.add_argument("--seed", type=int, default=0, help="the optimiser's seed (default 0)")
    c.add_argument("--effort-bound", type=float, default=None, help="the effort budget (default taskspace.tune.EFFORT_BOUND)")
    c.add_argument("--gain-margin", type=float, default=None, help="the gain margin factor (default 1.5)")
    c.add_argument("--replicates", type=int, default=200, help="bootstrap replicates of the identification (default 200)")
    c.add_argument("--executor", choices=("threads", "dask"), default="threads", help="where runs go (default a local thread pool)")
    c.add_argument("--scheduler", default=None, help="address of a Dask scheduler (implies --executor dask)")
    c.add_argument("--workers", type=int, default=None, help="threads of the local pool (default: one per CPU)")

    e = sub.add_parser("excite", help="design a Fourier excitation for an arm's joints, to run on it and log (writes JSON and CSV)")
    _robot_options(e)
    e.add_argument("--joints", nargs="+", default=None, metavar="JOINT", help="the joints to move (default all); the others are held at --rest")
    e.add_argument("--out", required=True, metavar="DIR", help="directory of excitation.json (the coefficients) and excitation.csv (the samples)")
    e.add_argument("--rate", type=float, default=1000.0, metavar="HZ", help="sample rate of the CSV (default 1000)")
    e.add_argument("--periods", type=int, default=2, help="whole periods in the CSV (default 2)")
    e.add_argument("--fundamental-hz", type=float, default=None, metavar="HZ", help="fundamental frequency: the period is its inverse (default 0.1)")
    e.add_argument("--harmonics", type=int, default=None, help="harmonics per joint (default 5)")
    e.add_argument("--candidates", type=int, default=None, help="random candidates compared by condition number (default 16)")
    e.add_argument("--seed", type=int, default=1, help="seed of the candidates (default 1)")

    r = sub.add_parser("report", help="rerun the paper's study and write the report (Markdown, figures, data)")
    r.add_argument("--out", default="docs/report", help="directory of the report (default docs/report)")
    r.add_argument(
        "--scale",
        choices=("quick", "committed", "full"),
        default=None,
        help="the study's size: committed (default; the committed report, within 30 minutes on 2 cores), quick (the "
        "test suite's reduced study), full (finer maps, more seeds and trials: for a Dask cluster, see --scheduler)",
    )
    r.add_argument("--quick", action="store_true", help="the same as --scale quick")
    r.add_argument("--workers", type=int, default=None, help="threads of the local pool (default: one per CPU)")
    r.add_argument("--executor", choices=("threads", "dask"), default="threads", help="where the tuning and map runs go (default a local thread pool)")
    r.add_argument("--scheduler", default=None, help="address of a Dask scheduler (implies --executor dask)")
    return parser


def _report(args) -> None:
    import dataclasses
    import time

    from .report import SCALES, build_report

    if args.quick and args.scale not in (None, "quick"):
        raise _native.TaskspaceError(f"--quick is --scale quick; it contradicts --scale {args.scale}")
    scale = "quick" if args.quick else (args.scale or "committed")
    settings = SCALES[scale]
    if args.workers is not None:
        if args.workers < 1:
            raise _native.TaskspaceError(f"--workers must be at least 1, got {args.workers}")
        settings = dataclasses.replace(settings, workers=args.workers)
    started = time.perf_counter()
    say = lambda stage: print(f"[{time.perf_counter() - started:6.1f} s] {stage}", file=sys.stderr, flush=True)  # noqa: E731
    executor, client = _executor(args)
    try:
        path = build_report(args.out, settings, scale=scale, executor=executor, progress=say)
    finally:
        if client is not None:
            client.close()
    print(f"report written to {path} in {time.perf_counter() - started:.0f} s", file=sys.stderr)


def _executor(args) -> tuple:
    """``(executor, client)`` of ``--executor``/``--scheduler``: a Dask client's executor (a local cluster without
    ``--scheduler``), or ``(None, None)`` for the local thread pool."""
    if args.scheduler is None and args.executor != "dask":
        return None, None
    from dask.distributed import Client

    client = Client(args.scheduler) if args.scheduler is not None else Client(processes=False)
    return client.get_executor(), client


def _mm(value: Optional[float]) -> str:
    return "-" if value is None else f"{1e3 * value:.3f} mm"


def _print_metrics(metrics) -> None:
    """A run's metrics, lengths in mm like the tables."""
    m = metrics
    print(f"rms_error: {_mm(m.rms_error)}")
    print(f"max_error: {_mm(m.max_error)}")
    print(f"null_space_drift: {'-' if m.null_space_drift is None else f'{m.null_space_drift:.4f} rad'}")
    print(f"posture_error: {'-' if m.posture_error is None else f'{m.posture_error:.4f} rad'}")
    print(f"torque_rms: {'-' if m.torque_rms is None else f'{m.torque_rms:.3f} N m'}")
    if m.diverged:
        print(f"diverged_at: {m.diverged_at:.3f} s ({m.divergence})")
    for key, value in (m.contact or {}).items():
        print(f"{key}: {'-' if value is None else value}")


def _tune(args) -> None:
    import time

    from . import tune as tuning
    from .gains_file import write_gains_file

    laws = tuning.laws_arg(args.law)
    if args.trials < 1:
        raise _native.TaskspaceError(f"--trials must be at least 1, got {args.trials}")
    robot = _robot(args) or _default_robot()
    trajectory = None if args.cycles is None else {"cycles": args.cycles}
    options = {}
    if args.effort_bound is not None:
        options["effort_bound"] = args.effort_bound
    if args.gain_margin is not None:
        options["gain_margin"] = args.gain_margin
    journal = Path(args.journal if args.journal is not None else args.out + ".trials")
    executor, client = _executor(args)
    results = []
    started = time.perf_counter()
    try:
        for law in laws:
            def bar(done, total, best, law=law):
                width = 30
                filled = width * done // total
                best_text = "no feasible trial yet" if best is None else f"best {1e3 * best.score:.3f} mm"
                end = "\n" if done == total else ""
                print(f"\r{law:8s} [{'#' * filled}{'.' * (width - filled)}] {done}/{total} {best_text}   ", end=end, file=sys.stderr, flush=True)

            result = tuning.tune(
                law,
                condition=args.condition,
                robot=robot,
                trials=args.trials,
                train_seeds=args.train_seeds,
                heldout_seeds=args.heldout_seeds,
                periods=args.periods,
                trajectory=trajectory,
                seed=args.seed,
                executor=executor,
                max_workers=args.workers,
                journal=journal / f"{law}.jsonl",
                progress=bar,
                **options,
            )
            results.append(result)
            print(result.summary())
            write_gains_file(args.out, results, robot, urdf=_robot_source(args))
    finally:
        if client is not None:
            client.close()
    elapsed = time.perf_counter() - started
    print(f"gains written to {args.out} ({len(laws)} laws, {elapsed:.0f} s)", file=sys.stderr)


def _robot_source(args) -> str:
    """Where the command's robot came from, as a gains file or a recommendation records it: the URDF given, or
    the bundled arm (the default one without --robot)."""
    return args.urdf if args.urdf is not None else f"bundled:{args.robot or 'sarcos'}"


def _recommend(args) -> None:
    import time

    from .recommend import recommend

    if args.trials < 1:
        raise _native.TaskspaceError(f"--trials must be at least 1, got {args.trials}")
    robot = _robot(args) or _default_robot()
    started = time.perf_counter()
    say = lambda stage: print(f"[{time.perf_counter() - started:6.1f} s] {stage}", file=sys.stderr, flush=True)  # noqa: E731
    executor, client = _executor(args)
    try:
        result = recommend(
            args.log,
            robot,
            args.out,
            condition=args.condition,
            laws=args.laws,
            trials=args.trials,
            train_seeds=args.train_seeds,
            heldout_draws=args.heldout_draws,
            periods=args.periods,
            trajectory=None if args.cycles is None else {"cycles": args.cycles},
            seed=args.seed,
            effort_bound=args.effort_bound,
            gain_margin=args.gain_margin,
            replicates=args.replicates,
            executor=executor,
            max_workers=args.workers,
            robot_label=_robot_source(args),
            progress=say,
        )
    finally:
        if client is not None:
            client.close()
    sys.stdout.write(result.markdown_table())
    print(result.verdict())
    print(f"twin, gains and report written to {args.out} in {time.perf_counter() - started:.0f} s", file=sys.stderr)


def _excite(args, argv: Sequence[str]) -> None:
    import shlex

    from .excitation import design_excitation

    robot = _robot(args) or _default_robot()
    settings = {k: getattr(args, k) for k in ("fundamental_hz", "harmonics", "candidates") if getattr(args, k) is not None}
    e = design_excitation(robot, args.joints, seed=args.seed, **settings)
    out = Path(args.out)
    e.write_csv(out / "excitation.csv", args.rate, args.periods)
    e.write_json(out / "excitation.json", command=shlex.join(["python", "-m", "taskspace", *argv]))
    p = e.peaks
    print(f"joints: {' '.join(e.moving)}")
    print(f"period: {e.period:g} s, {e.a.shape[1]} harmonics")
    print(f"condition number: {e.condition_number:.4g} ({e.base_parameters} base parameters)")
    print(f"peaks: {p['position_margin']:.3f} rad from a limit, {p['speed_fraction']:.0%} of a velocity limit, "
          f"{p['torque_fraction']:.0%} of an effort limit (nominal)")
    print(f"start (at rest): {','.join(f'{x:.6g}' for x in e.start)}")
    print(f"excitation written to {out / 'excitation.json'} and {out / 'excitation.csv'} ({args.periods} periods at {args.rate:g} Hz): "
          "move the arm to the start, then play it and log q, v, the commanded and the measured torque", file=sys.stderr)


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parser().parse_args(argv)
    try:
        if args.command == "excite":
            _excite(args, argv)
            return 0
        if args.command == "report":
            try:
                _report(args)
            except KeyboardInterrupt:
                print(
                    f"python -m taskspace report: interrupted; the same command resumes from the finished tuning trials "
                    f"and runs in {Path(args.out) / '.report-work'}",
                    file=sys.stderr,
                )
                return 130
            return 0
        if args.command == "tune":
            _tune(args)
            return 0
        if args.command == "recommend":
            _recommend(args)
            return 0
        if args.command == "animate" and args.mcap:
            # The log's own run: its robot, law and condition. Any run option given besides would be ignored.
            defaults = vars(_parser().parse_args(["animate", "--out", args.out]))
            own = ("command", "mcap", "out", "fps", "speed")
            given = [f"--{k.replace('_', '-')}" for k, v in vars(args).items() if k not in own and v != defaults[k]]
            if given:
                raise ValueError(f"--mcap animates the log's own run (its robot, law and condition); {', '.join(given)} do not apply")
            from .animation import animate

            print(f"animation written to {animate(args.mcap, args.out, fps=args.fps, speed=args.speed)}", file=sys.stderr)
            return 0
        options = dict(condition=_condition(args), gains=_gains(args), seed=args.seed, model_error=args.model_error, robot=_robot(args))
        if args.command == "table":
            result = table(laws=args.laws, periods=args.periods, **options)
            text = {"markdown": result.to_markdown, "csv": result.to_csv, "json": result.to_json}[args.format]()
            if args.output:
                with open(args.output, "w") as f:
                    f.write(text)
            else:
                sys.stdout.write(text if text.endswith("\n") else text + "\n")
            if args.plot:
                from .analysis import table_figure

                table_figure(result, args.plot)
                print(f"plot written to {args.plot}", file=sys.stderr)
        elif args.command == "animate":
            from .animation import animate

            run = simulate(args.law, period=args.period, **options)
            print(f"animation written to {animate(run, args.out, fps=args.fps, speed=args.speed)}", file=sys.stderr)
        elif args.command == "simulate":
            r = simulate(args.law, period=args.period, mcap=args.mcap, **options)
            _print_metrics(r.metrics)
            if args.mcap:
                print(f"log written to {args.mcap}", file=sys.stderr)
            if args.plot or args.error_plot:
                from .analysis import error_figure, figure8_figure

                if args.plot:
                    figure8_figure([r], args.plot)
                if args.error_plot:
                    error_figure([r], args.error_plot)
        else:
            results = [simulate(law, period=args.period, **options) for law in LAWS]
            from .analysis import error_figure, figure8_figure

            figure8_figure(results, args.plot)
            if args.error_plot:
                error_figure(results, args.error_plot)
            print(f"RMS task error, condition {results[0].condition_name}, {args.period:g} s per cycle:")
            for r in results:
                print(f"{r.law}: {'diverged' if r.metrics.rms_error is None else _mm(r.metrics.rms_error)}")
    except (ValueError, OSError, ImportError) as e:  # TaskspaceError is a ValueError
        print(f"python -m taskspace {args.command}: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
