"""The command line: ``python -m taskspace table|simulate|figure8|report ...`` (``--help`` on each)."""

from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from . import _native
from .sim import LAWS, PAPER_PERIODS, simulate, table

_LAWS_HELP = "laws by short name or paper number: " + ", ".join(f"{i + 1} {name}" for i, name in enumerate(LAWS))


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--condition", default="ideal", help="condition preset: ideal or hydraulic (default ideal)")
    p.add_argument("--seed", type=int, default=1, help="seed of the model error and the sensor noise (default 1)")
    p.add_argument("--model-error", type=float, default=None, help="relative inertial model error, replacing the condition's")
    p.add_argument("--kp", type=float, default=None, help="task stiffness K_p (K_d follows as 2 sqrt(K_p))")


def _gains(args) -> Optional[dict]:
    if args.kp is None:
        return None
    return {"kp": args.kp, "kd": 2.0 * args.kp ** 0.5, "kp_orientation": 2.0 * args.kp, "kd_orientation": 2.0 * args.kp ** 0.5}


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

    s = sub.add_parser("simulate", help="one law on the figure-8; prints its metrics")
    s.add_argument("law", help=_LAWS_HELP)
    _common(s)
    s.add_argument("--period", type=float, default=2.0, help="seconds per figure-8 cycle (default 2)")
    s.add_argument("--mcap", default=None, help="write an MCAP log of the run (Foxglove)")
    s.add_argument("--plot", default=None, help="save the figure-8 plot")
    s.add_argument("--error-plot", default=None, help="save the task error over time")

    f = sub.add_parser("figure8", help="all eight laws at one speed, plotted like the paper's Figs. 2 and 3")
    _common(f)
    f.add_argument("--period", type=float, default=8.0, help="seconds per cycle (default 8, Fig. 2; 2 gives Fig. 3)")
    f.add_argument("--plot", required=True, help="save the figure-8 plot here")
    f.add_argument("--error-plot", default=None, help="also save the task error over time")

    r = sub.add_parser("report", help="rerun the paper's study and write the report (Markdown, figures, data)")
    r.add_argument("--out", default="docs/report", help="directory of the report (default docs/report)")
    r.add_argument("--quick", action="store_true", help="the reduced study of the test suite (one seed, two points per sweep)")
    r.add_argument("--workers", type=int, default=None, help="threads of the sweeps (default: one per CPU)")
    return parser


def _report(args) -> None:
    import dataclasses
    import time

    from .report import FULL, QUICK, build_report

    settings = QUICK if args.quick else FULL
    if args.workers is not None:
        if args.workers < 1:
            raise _native.TaskspaceError(f"--workers must be at least 1, got {args.workers}")
        settings = dataclasses.replace(settings, workers=args.workers)
    started = time.perf_counter()
    say = lambda stage: print(f"[{time.perf_counter() - started:6.1f} s] {stage}", file=sys.stderr, flush=True)  # noqa: E731
    path = build_report(args.out, settings, quick=args.quick, progress=say)
    print(f"report written to {path} in {time.perf_counter() - started:.0f} s", file=sys.stderr)


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "table":
            result = table(args.condition, laws=args.laws, periods=args.periods, gains=_gains(args), seed=args.seed, model_error=args.model_error)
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
        elif args.command == "report":
            _report(args)
        elif args.command == "simulate":
            r = simulate(args.law, condition=args.condition, period=args.period, gains=_gains(args), seed=args.seed, model_error=args.model_error, mcap=args.mcap)
            for key, value in r.metrics.to_dict().items():
                print(f"{key}: {value}")
            if args.plot or args.error_plot:
                from .analysis import error_figure, figure8_figure

                if args.plot:
                    figure8_figure([r], args.plot)
                if args.error_plot:
                    error_figure([r], args.error_plot)
        else:
            results = [
                simulate(law, condition=args.condition, period=args.period, gains=_gains(args), seed=args.seed, model_error=args.model_error)
                for law in LAWS
            ]
            from .analysis import error_figure, figure8_figure

            figure8_figure(results, args.plot)
            if args.error_plot:
                error_figure(results, args.error_plot)
            for r in results:
                rms = "diverged" if r.metrics.rms_error is None else f"{1e3 * r.metrics.rms_error:.3f} mm"
                print(f"{r.law}: {rms}")
    except (_native.TaskspaceError, OSError, ImportError) as e:
        print(f"python -m taskspace {args.command}: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
