"""Each law at its own best gains: one tuning procedure for every law, robot and condition.

A comparison of the eight laws at one shared gain set compares gain sets as much as laws (the same ``K_p`` is a
first-order loop at ``K_p`` rad/s in laws 1-2 and ``ω_n = √K_p`` in laws 3-8). :func:`tune` gives each law the
gains that minimise one tracking score under constraints that are the same for every law, the way an
experimenter tunes a law on a real arm until it is as good as it gets without going unstable or chattering:

- **score**: the median over the training seeds of the mean, over the figure-8's speeds (default the paper's
  8, 4 and 2 s per cycle), of the RMS task error (m); a diverged run counts as the task error at which the
  simulator stopped it, :func:`diverged_error` (2.5 x the trajectory's size, at least 0.1 x the arm's reach:
  0.5 m on the default 0.2 m figure-8), so that the optimiser sees a number that follows the run's own limit;
- **no divergence**: no training run diverges (any seed, any speed);
- **gain margin**: the same runs with every feedback gain of the law multiplied by :data:`GAIN_MARGIN` (1.5:
  ``K_p``, ``K_d``, ``K_qd``, ``K_qp``, ``K_N``, ``α``) do not diverge either. These runs are made only where
  they can change the result: for the default gains (trial 0, whose feasibility the summary reports) and for
  every trial that meets the other constraints and scores better than the best feasible trial so far. Every
  trial that scores better than the final optimum and meets the other constraints is one of those (the best
  so far is never better than the final one), so the optimum is exactly that of checking every trial, at about
  half the runs; the other trials' ``margin_diverged`` is ``None`` (not measured), Optuna is told their margin
  holds, and the binding constraints (below) count a better trial's gain margin only where it met the others;
- **effort budget**: in every training run, every joint's RMS of the commanded torque above 20 Hz (second-order
  Butterworth high-pass), relative to its effort limit, stays below :data:`EFFORT_BOUND`: the Rust metric
  ``high_frequency_effort`` of every run (``taskspace_sim::metrics::high_frequency_effort``).

The search space of a law is only the gains it uses (:func:`search_space`, ranges in :data:`PARAMETERS`):
``K_p`` on a log scale, ``K_d`` as a ratio to the critically damped ``2√K_p``, one scale on the robot's joint
gains ``K_qd`` (and ``K_qp`` for law 1), ``α``, and ``K_N`` for Hsu's law. The optimiser is Optuna's TPE with
its constraint handling (``pip install optuna``, version 5 or later); the first trial is always the robot's default gains (clipped
into the ranges), so that the tuned gains are never worse on the training seeds than the defaults when those
are feasible. Each trial's runs go through :func:`taskspace.sweep` with the given ``executor``, so a tuning job
spreads over a Dask cluster unchanged; trials are asked one after another (TPE learns from each).

The result (:class:`TuneResult`) says which constraint binds (the constraints that the trials *better* than the
optimum broke), whether the optimum lies on the edge of the search range, and how the tuned and the default
gains do on **held-out seeds** that the tuner never saw (disjoint from the training seeds, checked). When no
trial meets the constraints, the result says so and reports the least violating trial, and ``gains`` is
``None``: it is never returned as tuned.

Seeded and reproducible: the same arguments and ``seed`` give the same trials and the same result. With a
``journal`` file, every finished trial is appended to it as it ends; a rerun with the same file (and the same
setup, checked) replays the trials found there without running them and goes on from the first missing one,
so an interrupted tuning job keeps its finished trials and ends exactly where an uninterrupted one would.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import threading
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Union

from . import _native
from .sim import LAWS, PAPER_PERIODS, Robot, _condition, _robot_arg, default_gains, experiment_config

__all__ = [
    "EFFORT_BOUND",
    "GAIN_MARGIN",
    "HELDOUT_SEEDS",
    "PARAMETERS",
    "TRAIN_SEEDS",
    "Parameter",
    "TrialResult",
    "TuneResult",
    "diverged_error",
    "gains_from_params",
    "scaled_gains",
    "search_space",
    "tune",
]



def diverged_error(robot: Robot, trajectory: Mapping[str, Any]) -> float:
    """The task error a diverged run counts with in the score (m): the simulator's divergence limit of that run,
    2.5 x the trajectory's size, at least 0.1 x the arm's reach (``taskspace_sim::DivergenceLimits``); 0.5 m on
    the default 0.2 m figure-8."""
    return _native.divergence_task_error(robot, json.dumps(dict(trajectory), allow_nan=False))

_WARNINGS_LOCK = threading.Lock()

#: Every feedback gain is multiplied by this in the gain-margin runs.
GAIN_MARGIN = 1.5
#: The effort budget: the largest per-joint RMS of the commanded torque above 20 Hz, relative to the joint's
#: effort limit, allowed in any training run.
EFFORT_BOUND = 0.01
#: The default training seeds, and the default held-out seeds (disjoint) on which tuned gains are reported.
TRAIN_SEEDS = (1, 2, 3)
HELDOUT_SEEDS = (101, 102, 103)

# The feedback gains of a law (scaled together by the gain margin).
_FEEDBACK = ("kp", "kd", "kp_orientation", "kd_orientation", "alpha")
_FEEDBACK_VECTORS = ("kqd", "kqp", "kn")


@dataclass(frozen=True)
class Parameter:
    """One dimension of a law's search space: ``name`` in ``[low, high]``, sampled on a log scale if ``log``."""

    name: str
    low: float
    high: float
    log: bool
    meaning: str

    def position(self, value: float) -> float:
        """Where ``value`` lies in the range, 0 at ``low`` and 1 at ``high`` (on the log scale if ``log``)."""
        if self.log:
            return (math.log(value) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (value - self.low) / (self.high - self.low)

    def clip(self, value: float) -> float:
        return min(max(float(value), self.low), self.high)


#: Every parameter of the search spaces, with its documented range.
PARAMETERS = {
    "kp_velocity": Parameter("kp", 3.0, 3000.0, True, "K_p (1/s) of laws 1-2: the pole of the first-order task loop"),
    "kp": Parameter("kp", 10.0, 10000.0, True, "K_p (1/s^2) of laws 3-8: omega_n = sqrt(K_p) from 3.2 to 100 rad/s"),
    "kd_ratio": Parameter("kd_ratio", 0.25, 4.0, True, "K_d / (2 sqrt(K_p)): the task loop's damping ratio (laws 3-8)"),
    "joint_scale": Parameter(
        "joint_scale", 0.1, 10.0, True, "a scale on the robot's default joint gains K_qd (and K_qp of law 1)"
    ),
    "alpha": Parameter("alpha", 0.1, 100.0, True, "alpha, the step along the posture gradient"),
    "kn": Parameter("kn", 1.0, 300.0, True, "K_N (1/s), Hsu's null-space velocity gain, all joints alike"),
}


def search_space(law: str) -> tuple:
    """The :class:`Parameter` s that ``law`` (short name or paper number) is tuned over: only the gains it uses."""
    name = _native.law_name(str(law))
    p = PARAMETERS
    if name in ("vel-int", "vel"):
        return (p["kp_velocity"], p["joint_scale"], p["alpha"])
    if name == "hsu":
        return (p["kp"], p["kd_ratio"], p["kn"], p["alpha"])
    return (p["kp"], p["kd_ratio"], p["joint_scale"], p["alpha"])


def gains_from_params(law: str, params: Mapping[str, float], base: Mapping[str, Any]) -> dict:
    """The complete gains of ``law`` for a point ``params`` of its search space, on top of ``base`` (the robot's
    default gains): ``K_p`` (orientation rows ``2 K_p``), ``K_d = ratio 2√K_p``, ``K_qd`` (and law 1's ``K_qp``)
    = scale x base, ``α``, ``K_N`` on every joint."""
    name = _native.law_name(str(law))
    expected = {p.name for p in search_space(name)}
    if set(params) != expected:
        raise _native.TaskspaceError(f"gains_from_params: {name} takes {sorted(expected)}, got {sorted(params)}")
    g = json.loads(json.dumps(dict(base)))
    kp = float(params["kp"])
    g["kp"] = kp
    g["kp_orientation"] = 2.0 * kp
    if "kd_ratio" in params:
        kd = float(params["kd_ratio"]) * 2.0 * math.sqrt(kp)
        g["kd"] = kd
        g["kd_orientation"] = kd
    if "joint_scale" in params:
        s = float(params["joint_scale"])
        g["kqd"] = [s * k for k in base["kqd"]]
        if name == "vel-int":
            g["kqp"] = [s * k for k in base["kqp"]]
    if "alpha" in params:
        g["alpha"] = float(params["alpha"])
    if "kn" in params:
        g["kn"] = [float(params["kn"])] * len(base["kn"])
    return g


def scaled_gains(gains: Mapping[str, Any], factor: float) -> dict:
    """``gains`` with every feedback gain (``K_p``, ``K_d``, both orientation gains, ``α``, ``K_qd``, ``K_qp``,
    ``K_N``) multiplied by ``factor``: the gain-margin runs."""
    g = json.loads(json.dumps(dict(gains)))
    for k in _FEEDBACK:
        g[k] = factor * g[k]
    for k in _FEEDBACK_VECTORS:
        g[k] = [factor * x for x in g[k]]
    return g


def _params_of(law: str, gains: Mapping[str, Any], base: Mapping[str, Any]) -> dict:
    """The point of the search space nearest to ``gains`` (clipped into the ranges): the first trial."""
    out = {}
    for p in search_space(law):
        if p.name == "kp":
            v = gains["kp"]
        elif p.name == "kd_ratio":
            v = gains["kd"] / (2.0 * math.sqrt(gains["kp"])) if gains["kp"] > 0 else 1.0
        elif p.name == "joint_scale":
            v = 1.0 if gains["kqd"] == base["kqd"] else statistics.fmean(a / b for a, b in zip(gains["kqd"], base["kqd"]) if b > 0)
        elif p.name == "kn":
            v = statistics.fmean(gains["kn"])
        else:
            v = gains["alpha"]
        out[p.name] = p.clip(v)
    return out


@dataclass(frozen=True)
class TrialResult:
    """One trial: the point of the search space, its gains, score and constraint values."""

    number: int
    params: dict
    gains: dict = field(repr=False)
    #: The score (m): median over seeds of the mean over speeds of the RMS error.
    score: float
    #: Diverged training runs (of seeds x speeds).
    diverged: int
    #: Diverged gain-margin runs; ``None`` where they were not run (a trial that could not become the optimum,
    #: see the module documentation).
    margin_diverged: Optional[int]
    #: The largest ``high_frequency_effort`` of the training runs that did not diverge (``None`` if all did).
    effort: Optional[float]
    #: Whether every constraint holds (``False`` when the gain margin was not measured).
    feasible: bool
    #: The RMS error (m) of every training run, ``None`` where it diverged: ``{seed: {period: rms}}``.
    rms: dict = field(repr=False)

    def violations(self, runs: int, effort_bound: float) -> dict:
        """How much each constraint is broken (0 when it holds): divergence and gain margin as the fraction of
        the runs that diverged (0 where the margin runs were not made), effort as the excess over the bound
        relative to the bound."""
        effort = math.inf if self.effort is None else max(0.0, self.effort - effort_bound) / effort_bound
        margin = 0.0 if self.margin_diverged is None else self.margin_diverged / runs
        return {"divergence": self.diverged / runs, "gain_margin": margin, "effort": effort}

    def to_dict(self) -> dict:
        return {
            "number": self.number,
            "params": self.params,
            "score": self.score,
            "diverged": self.diverged,
            "margin_diverged": self.margin_diverged,
            "effort": self.effort,
            "feasible": self.feasible,
        }


@dataclass(frozen=True)
class TuneResult:
    """What :func:`tune` found for one law."""

    law: str
    #: The tuned gains (complete), or ``None`` when no trial met the constraints.
    gains: Optional[dict]
    #: The best feasible trial, or ``None``.
    best: Optional[TrialResult]
    #: When no trial is feasible: the one that violates the constraints least (never returned as tuned).
    least_violating: Optional[TrialResult]
    #: The constraints that trials scoring better than ``best`` broke, with how many of them broke each
    #: (``{}``: none did, the optimum is bounded by the score itself or the search range).
    binding: dict
    #: Parameters of ``best`` within 2 % of an end of their range: ``{"kp": "upper"}``.
    on_edge: dict
    #: Held-out evaluation of the tuned gains and of the default gains: score, RMS per speed (median over the
    #: held-out seeds), divergences and the largest effort (see :func:`tune`); ``None`` without held-out runs.
    heldout: Optional[dict]
    heldout_default: Optional[dict]
    #: The default gains' own trial (trial 0) on the training seeds.
    default: TrialResult
    #: Every trial, in order.
    trials: list = field(repr=False)
    #: The setup: condition, seeds, speeds, trials, seed, bounds, search space.
    setup: dict = field(repr=False)

    @property
    def feasible(self) -> bool:
        return self.best is not None

    def summary(self) -> str:
        """A few lines for people: score, binding constraint, edges, held-out."""
        mm = lambda v: "diverged" if v is None else f"{1e3 * v:.3f} mm"  # noqa: E731
        if self.best is None:
            lv = self.least_violating
            return (
                f"{self.law}: no trial meets the constraints in {len(self.trials)} trials; least violating is trial "
                f"{lv.number} {lv.params} (score {mm(lv.score)}, {lv.diverged} diverged, "
                f"{'not run' if lv.margin_diverged is None else lv.margin_diverged} diverged at "
                f"x{self.setup['gain_margin']}, effort {lv.effort}); not returned as tuned"
            )
        b = self.best
        binds = ", ".join(f"{k} ({v} better trials broke it)" for k, v in self.binding.items()) or "none"
        edge = ", ".join(f"{k} at its {v} bound" for k, v in self.on_edge.items()) or "none"
        default = mm(self.default.score)
        if not self.default.feasible:
            # a lower default score from gains that break a constraint is no benchmark for the tuned ones
            default += f", infeasible: {self._broken(self.default)}"
        if self.heldout is None:
            held = "held-out seeds not run; "
        else:
            held_default = mm(self.heldout_default["score"])
            if self.heldout_default["diverged"]:
                runs = len(self.heldout_default["seeds"]) * len(self.setup["periods"])
                held_default += f", {self.heldout_default['diverged']} of {runs} runs diverged"
            held = f"held-out score {mm(self.heldout['score'])} (default {held_default}); "
        return (
            f"{self.law}: trial {b.number} {_fmt(b.params)}: training score {mm(b.score)} (default {default}); "
            f"{held}"
            f"effort {b.effort:.4f} of bound {self.setup['effort_bound']}; binding: {binds}; on the range's edge: {edge}"
        )

    def _broken(self, trial: TrialResult) -> str:
        """The constraints ``trial`` breaks, with their values."""
        runs = len(self.setup["train_seeds"]) * len(self.setup["periods"])
        bound = self.setup["effort_bound"]
        broken = []
        if trial.diverged:
            broken.append(f"{trial.diverged} of {runs} runs diverged")
        if trial.margin_diverged:
            broken.append(f"{trial.margin_diverged} of {runs} runs diverged at x{self.setup['gain_margin']} gains")
        if trial.effort is not None and trial.effort > bound:
            broken.append(f"effort {trial.effort:.4f} over the bound {bound}")
        return ", ".join(broken)

    def to_dict(self) -> dict:
        """The law's entry of a gains file (see :mod:`taskspace.gains_file`)."""
        return {
            "gains": self.gains,
            "params": None if self.best is None else self.best.params,
            "score": None if self.best is None else self.best.score,
            "constraints": None if self.best is None else {
                "diverged": self.best.diverged,
                "margin_diverged": self.best.margin_diverged,
                "high_frequency_effort": self.best.effort,
            },
            "binding": self.binding,
            "on_edge": self.on_edge,
            "heldout": self.heldout,
            "heldout_default": self.heldout_default,
            "default_score": self.default.score,
            "least_violating": None if self.least_violating is None else self.least_violating.to_dict(),
        }


def _fmt(params: Mapping[str, float]) -> str:
    return "{" + ", ".join(f"{k}={v:.4g}" for k, v in params.items()) + "}"


def _seeds(what: str, seeds: Iterable[int]) -> tuple:
    out = tuple(seeds)
    if not out:
        raise _native.TaskspaceError(f"tune: {what} must not be empty")
    for s in out:
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise _native.TaskspaceError(f"tune: {what} must be non-negative integers, got {s!r}")
    if len(set(out)) != len(out):
        raise _native.TaskspaceError(f"tune: {what} has repeated seeds {list(out)}")
    return out


def _optuna():
    try:
        import optuna
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("taskspace.tune needs Optuna: pip install optuna (or pip install 'taskspace[tune]')") from e
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


class _Journal:
    """The finished trials of one tuning job, one JSON line each after a header line with the setup."""

    def __init__(self, path: Union[str, "os.PathLike[str]"], setup: Mapping[str, Any]):
        self.path = Path(path)
        self.trials: list = []
        header = json.dumps({"setup": setup}, sort_keys=True, allow_nan=False)
        if self.path.exists() and self.path.stat().st_size > 0:
            lines = self.path.read_text().split("\n")
            if json.loads(lines[0]) != json.loads(header):
                raise _native.TaskspaceError(
                    f"tune: the journal {self.path} holds the trials of another tuning setup; use another file or delete it"
                )
            complete = [line for line in lines[1:-1]]  # the last piece is '' or a line cut by an interruption
            self.trials = [json.loads(line) for line in complete if line]
            text = "\n".join([lines[0], *complete]) + "\n"
            if text != self.path.read_text():
                self.path.write_text(text)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.path.write_text(header + "\n")

    def append(self, entry: Mapping[str, Any]) -> None:
        with open(self.path, "a") as f:
            f.write(json.dumps(entry, sort_keys=True, allow_nan=False) + "\n")
            f.flush()
            os.fsync(f.fileno())


def _run_trial(
    law: str,
    gains: dict,
    *,
    robot,
    condition: dict,
    seeds: Sequence[int],
    periods: Sequence[float],
    trajectory: Optional[Mapping[str, Any]],
    kind: str,
    factor: float,
    executor,
    max_workers: Optional[int],
) -> list:
    """The records of the runs of one set of gains scaled by ``factor`` (see :func:`scaled_gains`), every seed x
    period, labelled ``kind`` (``"nominal"`` or ``"margin"``)."""
    from .sweeps import sweep

    scaled = scaled_gains(gains, factor)
    configs, keys = [], []
    for seed in seeds:
        for period in periods:
            configs.append(
                experiment_config(law, robot=robot, condition=condition, period=period, trajectory=trajectory, gains=scaled, seed=seed)
            )
            keys.append((kind, seed, period))
    records = sweep(configs, executor, robot=robot, max_workers=max_workers, dataframe=False)
    return [
        {
            "kind": kind,
            "seed": seed,
            "period": period,
            "rms_error": r["rms_error"],
            "diverged_at": r["diverged_at"],
            "high_frequency_effort": r["high_frequency_effort"],
        }
        for (kind, seed, period), r in zip(keys, records)
    ]


def _evaluate(number: int, params: dict, gains: dict, runs: list, seeds, periods, effort_bound: float, diverged_as: float) -> TrialResult:
    nominal = [r for r in runs if r["kind"] == "nominal"]
    rms = {s: {p: None for p in periods} for s in seeds}
    for r in nominal:
        rms[r["seed"]][r["period"]] = None if r["diverged_at"] is not None else r["rms_error"]
    per_seed = [statistics.fmean(diverged_as if rms[s][p] is None else rms[s][p] for p in periods) for s in seeds]
    diverged = sum(r["diverged_at"] is not None for r in nominal)
    margin_runs = [r for r in runs if r["kind"] == "margin"]
    margin = sum(r["diverged_at"] is not None for r in margin_runs) if margin_runs else None
    efforts = [r["high_frequency_effort"] for r in nominal if r["diverged_at"] is None and r["high_frequency_effort"] is not None]
    effort = max(efforts) if efforts else None
    feasible = diverged == 0 and margin == 0 and effort is not None and effort <= effort_bound
    return TrialResult(number, dict(params), gains, statistics.median(per_seed), diverged, margin, effort, feasible, rms)


def _heldout(trial_runs: list, seeds, periods, diverged_as: float) -> dict:
    """Score, median RMS per speed, divergences and largest effort of nominal runs on the held-out seeds."""
    nominal = [r for r in trial_runs if r["kind"] == "nominal"]
    by = {(r["seed"], r["period"]): r for r in nominal}
    per_seed = []
    for s in seeds:
        per_seed.append(statistics.fmean(diverged_as if by[(s, p)]["diverged_at"] is not None else by[(s, p)]["rms_error"] for p in periods))
    rms_by_period = {}
    for p in periods:
        values = [by[(s, p)]["rms_error"] for s in seeds if by[(s, p)]["diverged_at"] is None]
        rms_by_period[str(p)] = statistics.median(values) if len(values) == len(seeds) else None
    efforts = [r["high_frequency_effort"] for r in nominal if r["high_frequency_effort"] is not None]
    return {
        "seeds": list(seeds),
        "score": statistics.median(per_seed),
        "rms_by_period": rms_by_period,
        "diverged": sum(r["diverged_at"] is not None for r in nominal),
        "high_frequency_effort": max(efforts) if efforts else None,
    }


def tune(
    law: str,
    *,
    condition: Union[str, Mapping[str, Any]] = "hydraulic",
    robot=None,
    trials: int = 60,
    train_seeds: Iterable[int] = TRAIN_SEEDS,
    heldout_seeds: Iterable[int] = HELDOUT_SEEDS,
    periods: Sequence[float] = PAPER_PERIODS,
    trajectory: Optional[Mapping[str, Any]] = None,
    seed: int = 0,
    effort_bound: float = EFFORT_BOUND,
    gain_margin: float = GAIN_MARGIN,
    base_gains: Optional[Mapping[str, Any]] = None,
    warm_start: Iterable[Mapping[str, Any]] = (),
    heldout_runs: bool = True,
    executor=None,
    max_workers: Optional[int] = None,
    journal: Optional[Union[str, "os.PathLike[str]"]] = None,
    progress: Optional[Callable[[int, int, Optional[TrialResult]], None]] = None,
) -> TuneResult:
    """Tunes ``law`` on ``robot`` (default the bundled arm) under ``condition`` (see the module documentation).

    ``trials``: the budget (at least 1; the first trial is the default gains). ``train_seeds`` and
    ``heldout_seeds``: disjoint, non-empty. ``periods``: the figure-8's seconds per cycle; ``trajectory``:
    overrides of the figure-8 (``cycles``, ``half_width``, ...). ``seed``: the optimiser's seed.
    ``effort_bound``, ``gain_margin``: the constraints (see :data:`EFFORT_BOUND`, :data:`GAIN_MARGIN`).
    ``base_gains``: the gains the search starts from and that are not tuned (default the robot's defaults).
    ``warm_start``: further gains of this law (for example those tuned for a neighbouring condition) tried right
    after the default gains, each as the nearest point of the search space (a point already queued is not queued
    again); they take trials from the budget. ``heldout_runs``: ``False`` skips the held-out runs (``heldout``
    and ``heldout_default`` are then ``None``), for a caller that evaluates the held-out seeds itself.
    ``executor``, ``max_workers``: as for :func:`taskspace.sweep`. ``journal``: a file that keeps the finished
    trials (resumable). ``progress(done, trials, best)``: called after each trial.

    Every input is checked before any run: an unknown law, a budget below 1, seeds that overlap, a condition or
    trajectory that does not validate.
    """
    name = _native.law_name(str(law))
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise _native.TaskspaceError(f"tune: trials must be a positive integer, got {trials!r}")
    train = _seeds("train_seeds", train_seeds)
    held = _seeds("heldout_seeds", heldout_seeds)
    overlap = sorted(set(train) & set(held))
    if overlap:
        raise _native.TaskspaceError(f"tune: training and held-out seeds must be disjoint; both have {overlap}")
    periods = tuple(float(p) for p in periods)
    if not periods or any(not (math.isfinite(p) and p > 0) for p in periods):
        raise _native.TaskspaceError(f"tune: periods must be positive seconds per cycle, got {list(periods)}")
    if not (math.isfinite(effort_bound) and effort_bound > 0):
        raise _native.TaskspaceError(f"tune: effort_bound must be positive, got {effort_bound!r}")
    if not (math.isfinite(gain_margin) and gain_margin >= 1):
        raise _native.TaskspaceError(f"tune: gain_margin must be at least 1, got {gain_margin!r}")
    robot = _robot_arg("tune", robot)
    cond = _condition(condition, {})
    base = dict(base_gains) if base_gains is not None else default_gains(robot)
    # Checks the condition, the trajectory and the base gains for this robot (raises before any run).
    for p in periods:
        checked = experiment_config(name, robot=robot, condition=cond, period=p, trajectory=trajectory, gains=base, seed=train[0])
    # Within the arm's reach (a figure-8 outside the workspace fails every run), checked before any run.
    _native.check_trajectory(robot, json.dumps(checked["trajectory"], allow_nan=False))
    # The trajectory's size, so its divergence limit, is the same at every period.
    diverged_as = diverged_error(robot, checked["trajectory"])
    _native.Controller(name, robot.model, robot.task_frame, base)
    space = search_space(name)
    starts = []
    for g in warm_start:
        params = _params_of(name, dict(g), base)
        if params not in starts and params != _params_of(name, base, base):
            starts.append(params)
    optuna = _optuna()

    setup = {
        "law": name,
        "robot": robot.description(),
        "condition": cond,
        "base_gains": base,
        "trials": trials,
        "train_seeds": list(train),
        "heldout_seeds": list(held),
        "periods": list(periods),
        "trajectory": dict(trajectory or {}),
        "seed": seed,
        "effort_bound": effort_bound,
        "gain_margin": gain_margin,
        "search_space": [{"name": p.name, "low": p.low, "high": p.high, "log": p.log} for p in space],
        "warm_start": starts,
        "optuna": optuna.__version__,
    }
    store = _Journal(journal, setup) if journal is not None else None
    run = dict(robot=robot, condition=cond, periods=periods, trajectory=trajectory, executor=executor, max_workers=max_workers)

    # catch_warnings swaps the process's filter list, so tunings in several threads take turns here.
    with _WARNINGS_LOCK, warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)  # multivariate TPE is "experimental"
        sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=max(1, min(10, trials // 3)), multivariate=True)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    study.enqueue_trial(_params_of(name, base, base))
    for params in starts:
        study.enqueue_trial(params)
    distributions = {p.name: optuna.distributions.FloatDistribution(p.low, p.high, log=p.log) for p in space}
    results: list = []
    best: Optional[TrialResult] = None
    n_runs = len(train) * len(periods)
    for number in range(trials):
        trial = study.ask(distributions)
        params = {p.name: trial.params[p.name] for p in space}
        gains = gains_from_params(name, params, base)
        stored = store.trials[number] if store is not None and number < len(store.trials) else None
        if stored is not None:
            if stored["params"] != params:
                raise _native.TaskspaceError(
                    f"tune: the journal {store.path} has trial {number} at {stored['params']}, but this run asks "
                    f"{params} (another Optuna version?); use another file or delete it"
                )
            runs = stored["runs"]
        else:
            runs = _run_trial(name, gains, seeds=train, kind="nominal", factor=1.0, **run)
        result = _evaluate(number, params, gains, runs, train, periods, effort_bound, diverged_as)
        # The gain-margin runs, where they can change the result (module documentation).
        nominal_ok = result.diverged == 0 and result.effort is not None and result.effort <= effort_bound
        wanted = number == 0 or (nominal_ok and (best is None or result.score < best.score))
        if wanted and result.margin_diverged is None:
            runs = runs + _run_trial(name, gains, seeds=train, kind="margin", factor=gain_margin, **run)
            result = _evaluate(number, params, gains, runs, train, periods, effort_bound, diverged_as)
        if store is not None and stored is None:
            store.append({"number": number, "params": params, "runs": runs})
        results.append(result)
        v = result.violations(n_runs, effort_bound)
        for key, value in v.items():
            trial.set_constraint(key, min(value, 1e6))  # feasible when every value is <= 0
        study.tell(trial, result.score)
        if result.feasible and (best is None or result.score < best.score):
            best = result
        if progress is not None:
            progress(number + 1, trials, best)

    default = results[0]
    least = None
    binding: dict = {}
    on_edge: dict = {}
    if best is None:
        least = min(results, key=lambda r: (sum(r.violations(n_runs, effort_bound).values()), r.score))
    else:
        for r in results:
            if r.score < best.score:
                for k, v in r.violations(n_runs, effort_bound).items():
                    if v > 0:
                        binding[k] = binding.get(k, 0) + 1
        binding = dict(sorted(binding.items(), key=lambda kv: -kv[1]))
        for p in space:
            pos = p.position(best.params[p.name])
            if pos <= 0.02:
                on_edge[p.name] = "lower"
            elif pos >= 0.98:
                on_edge[p.name] = "upper"
    # Held-out: the default gains always, the tuned gains when there are any (no gain-margin runs).
    held_run = dict(run, kind="nominal", factor=1.0)
    heldout_default, heldout = None, None
    if heldout_runs:
        heldout_default = _heldout(_run_trial(name, default.gains, seeds=held, **held_run), held, periods, diverged_as)
        if best is not None:
            heldout = _heldout(_run_trial(name, best.gains, seeds=held, **held_run), held, periods, diverged_as)
    return TuneResult(
        law=name,
        gains=None if best is None else best.gains,
        best=best,
        least_violating=least,
        binding=binding,
        on_edge=on_edge,
        heldout=heldout,
        heldout_default=heldout_default,
        default=default,
        trials=results,
        setup=setup,
    )


def laws_arg(laws: Union[str, Iterable[str]]) -> list:
    """``"all"`` or law names/numbers as short names, in the paper's order of the input."""
    if isinstance(laws, str):
        return list(LAWS) if laws == "all" else [_native.law_name(laws)]
    out = []
    for law in laws:
        out.extend(LAWS if law == "all" else [_native.law_name(str(law))])
    return list(dict.fromkeys(out))
