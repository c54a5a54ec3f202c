"""From an arm's own log to one recommended law (issue 19, items 3 and 4): identify the arm's twin, tune every law
on it by the same procedure, score the tuned gains on twins drawn over what the identification left uncertain.

:func:`recommend` runs the pipeline and writes everything into one directory (``python -m taskspace recommend``
is this function on the command line)::

    from taskspace.recommend import recommend
    result = recommend("arm.mcap", ts.Robot.bundled("panda"), "out/")
    result.recommended, result.margin, result.significant

1. **Identify**: the log, read in the robot's joint order, goes to :func:`taskspace.twin.identify_twin`.
2. **The twin** (:func:`twin_condition`, :func:`twin_urdf`, :func:`twin_friction`, :func:`friction_urdf`): a base
   condition (default ``hydraulic``: its preset's sensors and the controller's inertial model error) with the
   identified actuator (the first-order valve's time constant, or, for a log that is no first-order lag, the
   hydraulic servo of ``sarcos`` at its identified bandwidth, whichever replays the log better:
   :attr:`TwinEstimate.actuator_kind`; it replaces the base's actuator), sensor noise, ADC, velocity filter, delay
   and control rate (:meth:`TwinEstimate.condition_overrides`), and the robot's URDF with the identified inertias
   (the consistent estimate of :mod:`taskspace.inertia`, :func:`twin_urdf`) and each joint's identified friction
   written into its ``<dynamics damping friction>``. The plant's friction is ``friction_scale x max(URDF, friction_floor)``
   per joint (``PlantConfig::joint_friction``), so the twin's condition has ``friction_scale`` 1 and no floor: the
   plant uses exactly the URDF's numbers. What the log did not determine keeps the base condition's value (a
   joint's friction: the base's ``friction_scale x max(URDF, floor)``; a body's inertia: the consistent estimate's,
   which keeps the nominal model's along what the log does not excite). The base's controller model error is then
   an error of the controller's model of the twin. Every run follows the arm's own figure-8 plane (the simulator picks a default plane by the URDF's
   hash, and the twin's URDF is another file).
3. **Tune** (:func:`taskspace.tune.tune`): every law by the same procedure, on the twin, with the same training
   seeds, budget, constraints and optimiser seed, from the nominal arm's default gains; one resumable journal per
   law.
4. **Score on held-out draws** (:func:`draw_twin`): draw ``i`` is a twin whose every determined number is drawn
   from ``N(value, std_error)`` (clipped at 0; the delay rounded to whole periods), seeded by its held-out seed
   ``FIRST_HELDOUT_SEED + i``, which also seeds its sensor noise and model error; seeds disjoint from the training
   seeds (checked). Each tuned law runs on every draw at every speed; a draw's score is the tuner's (the mean over
   the speeds of the RMS task error, a divergence counting as :func:`taskspace.tune.diverged_error`), and a law's
   expected error is the median over the draws with their range (smallest to largest).
5. **Rank and recommend**: the feasible laws by (diverged on some draw, median); a law whose tuning met no
   constraint is listed as infeasible and never ranked. The recommendation is the first, with its margin over the
   runner-up (the difference of the medians); the margin is *not significant* when the runner-up's median lies
   within the recommended law's range over the draws, and it has no significance (``None``) when the first law is
   first for diverging on no draw where the runner-up did. A twin that does not reproduce its log (an actuator
   that neither the first-order valve nor the hydraulic servo replays, :func:`twin_misfits`) makes the verdict
   *unreliable*, said first.

Resumable: the tune journals replay finished trials, the held-out runs are a :func:`taskspace.sweep` streamed to
a file that a rerun skips, and the draws are seeded, so a rerun of the same command runs only what is missing.
Executor-aware: ``executor`` and ``max_workers`` go to every tuning and to the held-out sweep.

What the directory holds (:data:`FILES`): ``twin/condition.json`` (a complete condition:
``ts.condition(json.load(f))`` and ``recommend --condition FILE`` read it), ``twin/robot.urdf``,
``twin/estimate.json`` (every identified value, standard error and flag; an infinite standard error is ``null``),
``gains/<law>.json`` (gains files of :mod:`taskspace.gains_file`, tuned for the twin's robot: they load with
``twin/robot.urdf``, not with the nominal URDF, another file; the gains themselves are in ``recommendation.json``),
``recommendation.json`` (the ranked table and the settings), ``report.md`` with ``ranking.png`` and
``twin.png``, and the work to resume from: ``journals/<law>.jsonl``, ``heldout/draw-<seed>.urdf`` and
``heldout/runs.csv``. When the log could not excite some parameters (:func:`taskspace.excitation.not_excited`: a
joint that barely moves, ...), the report lists them under "What the log could not excite" and
``excitation/excitation.json`` and ``excitation/excitation.csv`` hold an excitation of those joints to run on the
arm, with the ``python -m taskspace excite`` command line that designs it.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
import statistics
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from .logs import JointLog, read_log
from .sim import PAPER_PERIODS, Robot, _condition, _robot_arg, default_gains, experiment_config
from .inertia import inertia_urdf
from .twin import MAX_FIRST_ORDER_MISFIT, MAX_REPLAY_MISFIT, Estimate, TwinEstimate, identify_twin, plant_rate, snapped_rate

__all__ = [
    "FILES",
    "FIRST_HELDOUT_SEED",
    "HELDOUT_DRAWS",
    "LawScore",
    "Recommendation",
    "base_friction",
    "draw_twin",
    "estimate_to_dict",
    "friction_urdf",
    "recommend",
    "twin_condition",
    "twin_friction",
    "twin_urdf",
]

#: The default number of held-out draws of the twin.
HELDOUT_DRAWS = 10
#: The seed of the first held-out draw; draw ``i`` has seed ``FIRST_HELDOUT_SEED + i`` (the tuner's held-out
#: seeds start there too, and its default training seeds are 1-3).
FIRST_HELDOUT_SEED = 101
#: What :func:`recommend` writes into its directory (the excitation only when the log could not excite something).
FILES = (
    "twin/condition.json",
    "twin/robot.urdf",
    "twin/estimate.json",
    "gains/<law>.json",
    "recommendation.json",
    "report.md",
    "ranking.png",
    "twin.png",
    "excitation/excitation.json",
    "excitation/excitation.csv",
)
#: The name of the twin's condition (in its ``name`` field and in every record of a run on it).
TWIN_CONDITION_NAME = "twin"


# --- the twin ----------------------------------------------------------------------------------------------------


def twin_condition(twin: TwinEstimate, base: Union[str, Mapping[str, Any]] = "hydraulic", notes: Optional[list] = None) -> dict:
    """The twin's simulator condition: ``base`` (a preset name or a condition dict) with the identified numbers
    (:meth:`TwinEstimate.condition_overrides`; the identified actuator, the first-order valve or the hydraulic
    servo, replaces the base's whatever it is), ``friction_scale`` 1 and no ``friction_floor`` (the per-joint
    friction is in the twin's URDF, :func:`friction_urdf`), named ``twin``, and its rates made ones the simulator
    runs (:func:`simulable`; what that changed is appended to ``notes``)."""
    overrides = twin.condition_overrides()
    plant = {**overrides["plant"], "friction_scale": 1.0, "friction_floor": None}
    actuator = plant.pop("actuator", None)
    merged = _condition(base, {"control_rate_hz": overrides["control_rate_hz"], "sensors": overrides["sensors"]})
    merged["plant"].update(plant)
    if actuator is not None:
        merged["plant"]["actuator"] = actuator
    merged["name"] = TWIN_CONDITION_NAME
    merged, changed = simulable(merged)
    if notes is not None:
        notes.extend(changed)
    return _condition(merged, {})


def twin_misfits(twin: TwinEstimate) -> tuple:
    """Where the twin does not reproduce its log, so that its laws' errors need not be the arm's: a hydraulic
    twin (:attr:`TwinEstimate.actuator_kind`) whose servo, replayed against the log, leaves more than
    :data:`taskspace.twin.MAX_REPLAY_MISFIT` of the torque an ideal source would; a valve twin whose first-order
    fit leaves more than :data:`taskspace.twin.MAX_FIRST_ORDER_MISFIT` of the delivered torque's changes
    unexplained (an actuator that is neither: the valve is then only an equivalent)."""
    h, a = twin.hydraulic, twin.actuator
    if twin.actuator_kind == "hydraulic":
        if h.replay_misfit > MAX_REPLAY_MISFIT:
            return (
                f"the twin's hydraulic servo, replayed against the log, leaves {h.replay_misfit:.0%} of the torque an "
                "ideal source would, so the twin's errors need not be the arm's",
            )
        return ()
    if a is not None and a.relative_misfit > MAX_FIRST_ORDER_MISFIT:
        return (
            f"the twin's first-order actuator leaves {a.relative_misfit:.0%} of the delivered torque's changes "
            "unexplained, so the twin's errors need not be the arm's",
        )
    return ()


def simulable(cond: dict) -> tuple:
    """``(condition, notes)``: ``cond`` with what the simulator needs of an identified condition, and a note for
    each change. The control rate within :data:`RATE_SNAP` of a whole number of hertz becomes it (a log's mean
    step carries its clock's drift); the plant rate becomes the smallest whole multiple of the control rate at or
    above the base's (the plant steps a whole number of times per control period); and a valve time constant
    shorter than one plant step is 0 (RK4 refuses a lag below its step; a lag that short is an ideal torque source
    at the control rate, as a round-off decay of an ideal log gives)."""
    cond = copy.deepcopy(cond)
    notes = []
    rate = float(cond["control_rate_hz"])
    if snapped_rate(rate) != rate:
        notes.append(f"the log's rate of {rate!r} Hz is taken as {snapped_rate(rate):.0f} Hz")
        cond["control_rate_hz"] = rate = snapped_rate(rate)
    plant = cond["plant"]
    base_rate = float(plant["rate_hz"])
    servo = plant["actuator"].get("servo_rate_hz") if plant["actuator"]["kind"] == "hydraulic" else None
    rate_hz = plant_rate(base_rate, rate, servo)
    if rate_hz != base_rate:
        plant["rate_hz"] = rate_hz
        also = f" and of the servo's {servo:.6g} Hz" if servo else ""
        notes.append(
            f"the plant runs at {rate_hz:.6g} Hz, {round(rate_hz / rate)} steps per control period of the log's "
            f"{rate:.6g} Hz (the base's {base_rate:.6g} Hz is no whole multiple of it{also})"
        )
    lag = plant.get("valve_time_constant", 0.0)
    if 0.0 < lag < 1.0 / plant["rate_hz"]:
        plant["valve_time_constant"] = 0.0
        notes.append(
            f"the identified valve lag {1e3 * lag:.3g} ms is shorter than one plant step ({1e3 / plant['rate_hz']:.3g} ms): "
            "the twin's actuator is an ideal torque source"
        )
    return cond, notes


def base_friction(robot, base: Union[str, Mapping[str, Any]]) -> dict:
    """Each joint's friction under the ``base`` condition, ``{joint: {"damping": b, "friction": f_c}}``: the
    URDF's, or the floor's where it has less, times ``friction_scale`` (``PlantConfig::joint_friction``; the floor
    is a fraction of the effort limit, and of the effort over the velocity limit for the viscous part)."""
    plant = _condition(base, {})["plant"]
    scale, floor = plant["friction_scale"], plant["friction_floor"]
    out = {}
    for j in _model(robot).joints:
        b_floor = f_floor = 0.0
        if floor is not None:
            effort, speed = j.effort_limit, j.velocity_limit
            finite = math.isfinite(effort) and effort > 0.0
            if finite and math.isfinite(speed) and speed > 0.0:
                b_floor = floor["viscous"] * effort / speed
            if finite:
                f_floor = floor["coulomb"] * effort
        out[j.name] = {"damping": scale * max(j.damping, b_floor), "friction": scale * max(j.friction, f_floor)}
    return out


def twin_friction(twin: TwinEstimate, robot, base: Union[str, Mapping[str, Any]] = "hydraulic") -> dict:
    """The twin's friction per joint, ``{joint: {"damping": b, "friction": f_c}}``: the identified coefficient
    where the log determined it (:meth:`TwinEstimate.joint_friction`), the base condition's
    (:func:`base_friction`) where it did not."""
    out = base_friction(robot, base)
    for joint, identified in twin.joint_friction().items():
        out[joint].update({k: max(0.0, v) for k, v in identified.items()})
    return out


def friction_urdf(urdf: str, friction: Mapping[str, Mapping[str, float]]) -> str:
    """The URDF text ``urdf`` with ``<dynamics damping friction>`` of each joint in ``friction`` set to its numbers
    (written with ``repr``, so they read back exactly); everything else is kept."""
    root = ET.fromstring(urdf, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True)))
    joints = {j.get("name"): j for j in root.iter("joint")}
    missing = sorted(set(friction) - set(joints))
    if missing:
        raise _native.TaskspaceError(f"friction_urdf: the URDF has no joint {missing[0]!r}")
    for name, values in friction.items():
        dynamics = joints[name].find("dynamics")
        if dynamics is None:
            dynamics = ET.SubElement(joints[name], "dynamics")
        for key in ("damping", "friction"):
            dynamics.set(key, repr(float(values[key])))
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def twin_urdf(twin: TwinEstimate, robot) -> str:
    """The URDF text of ``robot`` with the twin's identified inertias (:func:`taskspace.inertia.inertia_urdf` of the
    consistent estimate), or the nominal URDF when the log gave none (no measured torque); for
    :func:`friction_urdf` to write the friction into."""
    urdf = _model(robot).urdf
    if twin.inertia is None:
        return urdf
    return inertia_urdf(urdf, twin.inertia.model(robot))


def draw_twin(twin: TwinEstimate, robot, base: Union[str, Mapping[str, Any]], seed: int) -> tuple:
    """One held-out twin, ``(condition, friction)``: the twin (:func:`twin_condition`, :func:`twin_friction`) with
    every determined number drawn from ``N(value, std_error)``, clipped at 0 (a valve lag below one plant step at
    0, as :func:`simulable` does), by a generator seeded with ``seed``:
    the valve time constant or the hydraulic servo's bandwidth (at least 1 Hz, and one its design accepts), the
    position and velocity noise, the delay (in whole periods) and each joint's
    viscous and Coulomb friction. What the log did not determine stays at the base's value; what it determines
    exactly (the control rate, the ADC, the velocity filter) stays as identified, and so do the inertias (every
    draw's URDF is :func:`twin_urdf`'s: a draw of consistent bodies over their bootstrap spread is not made)."""
    rng = np.random.default_rng(seed)
    cond = twin_condition(twin, base)
    friction = twin_friction(twin, robot, base)

    def drawn(estimate: Estimate) -> float:
        spread = estimate.std_error if math.isfinite(estimate.std_error) else 0.0
        return max(0.0, float(rng.normal(estimate.value, spread)))

    if twin.actuator_kind == "hydraulic":
        # a drawn bandwidth the servo's design refuses (beyond its spool) is drawn again, at most 100 times
        for _ in range(100):
            cond["plant"]["actuator"]["torque_bandwidth_hz"] = max(1.0, drawn(twin.hydraulic.bandwidth_hz))
            try:
                _condition(cond, {})
                break
            except _native.TaskspaceError:
                continue
    elif twin.actuator is not None and twin.actuator.time_constant.determined:
        cond["plant"]["valve_time_constant"] = drawn(twin.actuator.time_constant)
    if twin.sensors.q_noise_std.determined:
        cond["sensors"]["q_noise_std"] = drawn(twin.sensors.q_noise_std)
    if twin.sensors.velocity == "sensor" and twin.sensors.v_noise_std.determined:
        cond["sensors"]["v_noise_std"] = drawn(twin.sensors.v_noise_std)
    delay = twin.delay
    if delay is not None and delay.determined and delay.samples >= 0:
        periods = Estimate(float(delay.samples), delay.std_error / delay.resolution)
        cond["sensors"]["delay_periods"] = int(round(drawn(periods)))
    if twin.friction is not None:
        for j in twin.friction.joints:
            if j.viscous.determined:
                friction[j.joint]["damping"] = drawn(j.viscous)
            if j.coulomb.determined:
                friction[j.joint]["friction"] = drawn(j.coulomb)
    # a lag drawn below one plant step is the ideal source the twin has at such a lag
    return _condition(simulable(cond)[0], {}), friction


def estimate_to_dict(twin: TwinEstimate) -> dict:
    """The twin estimate as JSON-ready data: every field of :class:`TwinEstimate` (values, standard errors,
    ``determined`` flags, reasons, warnings), an infinite or undefined number as ``None``."""

    def plain(x):
        if isinstance(x, float):
            return x if math.isfinite(x) else None
        if isinstance(x, dict):
            return {k: plain(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [plain(v) for v in x]
        return x

    return plain(dataclasses.asdict(twin))


# --- the result --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LawScore:
    """One law's row of the ranking."""

    law: str
    #: The law's gains file (relative to the output directory).
    gains_file: str
    #: Whether the tuning found gains that meet every constraint; an infeasible law has no scores and no rank.
    feasible: bool
    #: The tuned gains (``None`` when infeasible).
    gains: Optional[dict] = field(repr=False)
    #: Each held-out draw's score (m), in the order of the draws' seeds (empty when infeasible).
    scores: tuple = ()
    #: How many held-out draws it diverged on (at some speed).
    diverged_draws: int = 0
    #: The constraints that better trials broke (:attr:`taskspace.tune.TuneResult.binding`); for an infeasible law,
    #: those its least violating trial broke, with how much (:meth:`taskspace.tune.TrialResult.violations`).
    binding: dict = field(default_factory=dict)
    #: The tuned parameters within 2 % of an end of their range.
    on_edge: dict = field(default_factory=dict)
    #: The tuner's summary line.
    summary: str = ""
    #: 1 for the recommended law; ``None`` for an infeasible one.
    rank: Optional[int] = None

    @property
    def median(self) -> Optional[float]:
        """The expected RMS task error (m): the median over the held-out draws."""
        return statistics.median(self.scores) if self.scores else None

    @property
    def low(self) -> Optional[float]:
        return min(self.scores) if self.scores else None

    @property
    def high(self) -> Optional[float]:
        return max(self.scores) if self.scores else None

    @property
    def binds(self) -> str:
        """The constraint that binds most (broken by the most better trials), or ``none``."""
        return next(iter(self.binding), "none")

    def to_dict(self) -> dict:
        return {
            "law": self.law,
            "rank": self.rank,
            "gains_file": self.gains_file,
            "feasible": self.feasible,
            "median": self.median,
            "low": self.low,
            "high": self.high,
            "scores": list(self.scores),
            "diverged_draws": self.diverged_draws,
            "binding": self.binding,
            "on_edge": self.on_edge,
            "summary": self.summary,
            "gains": self.gains,
        }


@dataclass(frozen=True)
class Recommendation:
    """What :func:`recommend` found: the twin, the ranked laws and the recommendation."""

    twin: TwinEstimate = field(repr=False)
    #: The twin's condition and the path of its URDF.
    condition: dict = field(repr=False)
    robot_urdf: Path
    #: Every law asked for, ranked first (by rank), then the infeasible ones.
    rows: tuple = field(repr=False)
    #: The held-out draws' seeds, in the order of each row's ``scores``.
    draw_seeds: tuple
    #: The recommended law (rank 1), ``None`` when no law is feasible.
    recommended: Optional[str]
    #: The rank-2 law and the margin (m, its median minus the recommended one's); ``None`` without a runner-up.
    runner_up: Optional[str]
    margin: Optional[float]
    #: Whether the runner-up's median lies outside the recommended law's range over the draws; ``None`` without a
    #: runner-up, or when the recommended law is first for diverging on no draw where the runner-up did.
    significant: Optional[bool]
    #: On how many draws the recommended law scores lower than the runner-up (the same draws for both).
    wins: Optional[int]
    #: Every setting used (budget, seeds, speeds, constraints, base condition).
    settings: dict = field(repr=False)
    #: The identification's warnings, then the pipeline's own.
    warnings: tuple = ()
    out: Path = Path(".")
    #: Why the twin does not reproduce the log where it does not (:func:`twin_misfits`); a recommendation made on
    #: such a twin is marked unreliable in its verdict, whatever its numbers.
    unreliable: tuple = ()

    def row(self, law: str) -> LawScore:
        name = _native.law_name(str(law))
        return next(r for r in self.rows if r.law == name)

    def markdown_table(self) -> str:
        """The ranked table in Markdown (errors in mm)."""
        lines = [
            "| rank | law | gains file | expected RMS error (median) | range over the draws | binding constraint |",
            "|---:|---|---|---:|---|---|",
        ]
        for r in self.rows:
            if not r.feasible:
                broken = ", ".join(self._broken(r)) or "none"
                lines.append(f"| - | {r.law} | {r.gains_file} | infeasible | - | least violating trial breaks {broken} |")
                continue
            mark = f" (diverged on {r.diverged_draws} of {len(r.scores)} draws)" if r.diverged_draws else ""
            lines.append(
                f"| {r.rank} | {r.law}{mark} | {r.gains_file} | {_mm(r.median)} | {_mm(r.low)} to {_mm(r.high)} | {r.binds} |"
            )
        return "\n".join(lines) + "\n"

    @staticmethod
    def _broken(row: LawScore) -> list:
        return [f"{k} ({v:.2g})" for k, v in row.binding.items()]

    def verdict(self) -> str:
        """One sentence: the recommended law, its margin over the runner-up and whether it is significant, marked
        ``Unreliable (why)`` first when the twin does not reproduce its log (:attr:`unreliable`)."""
        if self.recommended is None:
            return "No law met the tuning's constraints on the twin: nothing is recommended."
        if self.unreliable:
            return f"Unreliable ({'; '.join(self.unreliable)}): " + self._ranked_verdict()
        return self._ranked_verdict()

    def _ranked_verdict(self) -> str:
        best = self.row(self.recommended)
        text = f"Recommended: {self.recommended}, expected RMS task error {_mm(best.median)} ({_mm(best.low)} to {_mm(best.high)} over {len(best.scores)} draws)"
        if best.diverged_draws:
            text += f", although it diverged on {best.diverged_draws} draws (every feasible law did)"
        if self.runner_up is None:
            return text + "; no other law is feasible."
        second = self.row(self.runner_up)
        if second.diverged_draws and not best.diverged_draws:
            # Ranked by robustness, not by the medians: the margin of the medians says nothing then.
            lower = f"a median {_mm(-self.margin)} lower" if self.margin < 0 else f"a median {_mm(self.margin)} higher"
            return (
                f"{text}; ranked first as the best law that diverged on no draw: the runner-up {self.runner_up} has "
                f"{lower} but diverged on {second.diverged_draws} of {len(second.scores)} draws (better than it on "
                f"{self.wins} of {len(best.scores)} draws)."
            )
        how = "significant" if self.significant else "not significant: the runner-up's median lies within its range"
        return (
            f"{text}; {_mm(self.margin)} better than the runner-up {self.runner_up} ({how}; better on {self.wins} of "
            f"{len(best.scores)} draws)."
        )

    def to_dict(self) -> dict:
        return {
            "recommended": self.recommended,
            "runner_up": self.runner_up,
            "margin": self.margin,
            "significant": self.significant,
            "wins": self.wins,
            "draw_seeds": list(self.draw_seeds),
            "verdict": self.verdict(),
            "unreliable": list(self.unreliable),
            "rows": [r.to_dict() for r in self.rows],
            "settings": self.settings,
            "warnings": list(self.warnings),
        }


# --- the pipeline ------------------------------------------------------------------------------------------------


def recommend(
    log: Union[JointLog, str, "os.PathLike[str]"],
    robot: Optional[Robot],
    out: Union[str, "os.PathLike[str]"],
    *,
    condition: Union[str, Mapping[str, Any]] = "hydraulic",
    laws: Union[str, Iterable[str]] = "all",
    trials: int = 60,
    train_seeds: Iterable[int] = (1, 2, 3),
    heldout_draws: int = HELDOUT_DRAWS,
    periods: Sequence[float] = PAPER_PERIODS,
    trajectory: Optional[Mapping[str, Any]] = None,
    seed: int = 0,
    effort_bound: Optional[float] = None,
    gain_margin: Optional[float] = None,
    replicates: int = 200,
    executor=None,
    max_workers: Optional[int] = None,
    robot_label: Optional[str] = None,
    progress: Optional[Callable[[str], None]] = None,
) -> Recommendation:
    """Identifies the twin of ``robot`` (default the bundled arm) from ``log`` (a :class:`JointLog` or a file for
    :func:`taskspace.logs.read_log`), tunes ``laws`` on it, scores them on ``heldout_draws`` draws of the twin and
    writes everything into ``out`` (module documentation; rerunning the same call resumes).

    ``condition``: the base condition (a preset name, a condition dict, or a condition JSON file).
    ``trials``, ``train_seeds``, ``periods``, ``trajectory``, ``seed``, ``effort_bound``, ``gain_margin``: as for
    :func:`taskspace.tune.tune`, the same for every law. ``replicates``: the identification's bootstrap replicates.
    ``executor``, ``max_workers``: as for :func:`taskspace.sweep`. ``robot_label``: where the robot came from, for
    the report and the gains files (default its URDF path). ``progress(stage)``: called at each stage.
    """
    from . import tune as tuning

    say = progress or (lambda stage: None)
    robot = _robot_arg("recommend", robot)
    out = Path(out)
    base = _condition(_condition_arg(condition), {})
    names = tuning.laws_arg(laws)
    if isinstance(heldout_draws, bool) or not isinstance(heldout_draws, int) or heldout_draws < 1:
        raise _native.TaskspaceError(f"recommend: heldout_draws must be a positive integer, got {heldout_draws!r}")
    draw_seeds = tuple(range(FIRST_HELDOUT_SEED, FIRST_HELDOUT_SEED + heldout_draws))
    train = tuple(train_seeds)
    shared = sorted(set(train) & set(draw_seeds))
    if shared:
        raise _native.TaskspaceError(
            f"recommend: the training seeds {shared} are seeds of held-out draws ({draw_seeds[0]}-{draw_seeds[-1]}); "
            "the draws must be seeds the tuner never saw"
        )
    periods = tuple(float(p) for p in periods)
    constraints = {}
    if effort_bound is not None:
        constraints["effort_bound"] = effort_bound
    if gain_margin is not None:
        constraints["gain_margin"] = gain_margin

    # The simulator picks a robot's default figure-8 plane (and default gains) by its URDF's hash: on the twin's
    # URDF, another file, the default arm's frontal plane would become the plane facing the base. So every run
    # follows the arm's own plane, resolved on the nominal robot (and starts from the nominal default gains).
    plane = experiment_config(names[0], robot=robot, condition=base, period=periods[0], trajectory=trajectory)["trajectory"]["plane"]
    trajectory = {**(trajectory or {}), "plane": plane}

    say("identifying the twin")
    if not isinstance(log, JointLog):
        log = read_log(log, robot=robot)
    base_plant = base["plant"]
    twin = identify_twin(
        log,
        robot,
        torque_limit_scale=base_plant["torque_limit_scale"],
        base_plant_rate_hz=base_plant["rate_hz"],
        hydraulic=base_plant["actuator"] if base_plant["actuator"]["kind"] == "hydraulic" else None,
        replicates=replicates,
    )
    condition_notes: list = []
    cond = twin_condition(twin, base, condition_notes)
    twin_dir = out / "twin"
    twin_dir.mkdir(parents=True, exist_ok=True)
    urdf_path = (twin_dir / "robot.urdf").resolve()
    _write(urdf_path, friction_urdf(twin_urdf(twin, robot), twin_friction(twin, robot, base)))
    _write(twin_dir / "condition.json", json.dumps(cond, indent=1, allow_nan=False) + "\n")
    _write(twin_dir / "estimate.json", json.dumps(estimate_to_dict(twin), indent=1, allow_nan=False) + "\n")
    twin_robot = _robot_from(urdf_path, robot)
    nominal_gains = default_gains(robot)

    results = {}
    for law in names:
        say(f"tuning {law} on the twin ({trials} trials)")
        results[law] = tuning.tune(
            law,
            condition=cond,
            robot=twin_robot,
            trials=trials,
            train_seeds=train,
            heldout_seeds=draw_seeds,
            periods=periods,
            trajectory=trajectory,
            seed=seed,
            base_gains=nominal_gains,
            heldout_runs=False,
            executor=executor,
            max_workers=max_workers,
            journal=out / "journals" / f"{law}.jsonl",
            **constraints,
        )

    say(f"scoring the tuned laws on {heldout_draws} held-out draws of the twin")
    results, scores, diverged = _heldout(
        results,
        twin,
        robot,
        base,
        twin_robot,
        cond,
        draw_seeds,
        periods=periods,
        trajectory=trajectory,
        out=out / "heldout",
        executor=executor,
        max_workers=max_workers,
    )
    from .gains_file import write_gains_file

    (out / "gains").mkdir(exist_ok=True)
    for law, r in results.items():
        write_gains_file(out / "gains" / f"{law}.json", [r], twin_robot, urdf="twin/robot.urdf")
    rows = []
    for law, r in results.items():
        rows.append(
            LawScore(
                law=law,
                gains_file=f"gains/{law}.json",
                feasible=r.feasible,
                gains=r.gains,
                scores=tuple(scores.get(law, ())),
                diverged_draws=diverged.get(law, 0),
                binding=dict(r.binding) if r.feasible else _violations(r),
                on_edge=dict(r.on_edge),
                summary=r.summary(),
            )
        )
    ranked = sorted((r for r in rows if r.feasible), key=lambda r: (r.diverged_draws > 0, r.median))
    rows = [dataclasses.replace(r, rank=i + 1) for i, r in enumerate(ranked)] + [r for r in rows if not r.feasible]

    recommended = runner_up = margin = significant = wins = None
    if ranked:
        best = rows[0]
        recommended = best.law
        if len(ranked) > 1:
            second = rows[1]
            runner_up = second.law
            margin = second.median - best.median
            wins = sum(a < b for a, b in zip(best.scores, second.scores))
            # first for not diverging where the runner-up did: the medians' margin is no measure of it then
            by_medians = not (second.diverged_draws and not best.diverged_draws)
            significant = not (best.low <= second.median <= best.high) if by_medians else None
    own_warnings = [f"The twin's condition: {note}." for note in condition_notes]
    own_warnings += [f"{r.law}: no trial met the constraints; it is not ranked ({r.summary})" for r in rows if not r.feasible]
    own_warnings += [
        f"{r.law}: its tuned gains diverged on {r.diverged_draws} of {heldout_draws} held-out draws; ranked after "
        "every law that diverged on none"
        for r in rows
        if r.feasible and r.diverged_draws
    ]
    settings = {
        "log": log.source,
        "samples": len(log.t),
        "robot": robot_label or (_model(robot).path or robot.name),
        "task_frame": robot.task_frame,
        "base_condition": base,
        "laws": names,
        "trials": trials,
        "train_seeds": list(train),
        "heldout_draws": heldout_draws,
        "draw_seeds": list(draw_seeds),
        "periods": list(periods),
        "trajectory": trajectory,
        "seed": seed,
        "effort_bound": results[names[0]].setup["effort_bound"],
        "gain_margin": results[names[0]].setup["gain_margin"],
        "identification_replicates": replicates,
        "executor": "local threads" if executor is None else type(executor).__name__,
        "max_workers": max_workers,
    }
    recommendation = Recommendation(
        twin=twin,
        condition=cond,
        robot_urdf=urdf_path,
        rows=tuple(rows),
        draw_seeds=draw_seeds,
        recommended=recommended,
        runner_up=runner_up,
        margin=margin,
        significant=significant,
        wins=wins,
        settings=settings,
        warnings=tuple(twin.warnings) + tuple(own_warnings),
        out=out,
        unreliable=twin_misfits(twin),
    )
    _write(out / "recommendation.json", json.dumps(recommendation.to_dict(), indent=1, allow_nan=False) + "\n")
    say("writing the report")
    _write_report(recommendation, robot, base)
    return recommendation


def _heldout(results, twin, robot, base, twin_robot, cond, draw_seeds, *, periods, trajectory, out: Path, executor, max_workers):
    """The held-out runs, one sweep streamed to ``out/runs.csv`` (a rerun skips the finished runs):

    - every feasible law's tuned gains on every draw of the twin (:func:`draw_twin`) at every speed: its
      scores for the ranking, ``{law: [score per draw]}``, and ``{law: draws it diverged on}``;
    - the tuned and the default gains on the twin itself with the draws' seeds: the ``heldout`` and
      ``heldout_default`` of each law's :class:`taskspace.tune.TuneResult` (and gains file), as :func:`taskspace.tune.tune`
      reports them.

    Returns the results with their held-out entries, the scores and the divergences."""
    from . import tune as tuning
    from .sweeps import sweep

    out.mkdir(parents=True, exist_ok=True)
    draws = []
    for s in draw_seeds:
        draw_condition, friction = draw_twin(twin, robot, base, s)
        path = (out / f"draw-{s}.urdf").resolve()
        _write(path, friction_urdf(twin_urdf(twin, robot), friction))
        draws.append((s, draw_condition, _robot_from(path, robot)))
    # Complete configurations, one sweep per robot (the twin's, each draw's): a sweep item with a complete condition
    # is taken as a complete configuration, which names its robot by description only, so the Robot object goes
    # to the workers as the sweep's robot.
    batches: dict = {}

    def add(key, law, run_robot, run_condition, gains, s):
        batch = batches.setdefault(id(run_robot), (run_robot, [], []))
        for p in periods:
            batch[1].append(experiment_config(law, robot=run_robot, condition=run_condition, period=p, trajectory=trajectory, gains=gains, seed=s))
            batch[2].append((*key, s, p))

    for law, r in results.items():
        for s in draw_seeds:
            add(("twin", "default", law), law, twin_robot, cond, r.default.gains, s)
            if r.feasible:
                add(("twin", "tuned", law), law, twin_robot, cond, r.gains, s)
        if r.feasible:
            for s, draw_condition, draw_robot in draws:
                add(("draw", "tuned", law), law, draw_robot, draw_condition, r.gains, s)
    by = {}
    for run_robot, configs, keys in batches.values():
        records = sweep(configs, executor, out=out / "runs.csv", format="csv", robot=run_robot, max_workers=max_workers, dataframe=False, quiet=True)
        by.update(zip(keys, records))
    checked = experiment_config(next(iter(results)), robot=twin_robot, condition=cond, period=periods[0], trajectory=trajectory)
    diverged_as = tuning.diverged_error(twin_robot, checked["trajectory"])

    def on_twin(kind, law):
        runs = [{**by[("twin", kind, law, s, p)], "kind": "nominal", "seed": s, "period": p} for s in draw_seeds for p in periods]
        return tuning._heldout(runs, draw_seeds, periods, diverged_as)

    scores, diverged, completed = {}, {}, {}
    for law, r in results.items():
        completed[law] = dataclasses.replace(
            r, heldout=on_twin("tuned", law) if r.feasible else None, heldout_default=on_twin("default", law)
        )
        if not r.feasible:
            continue
        scores[law], diverged[law] = [], 0
        for s in draw_seeds:
            runs = [by[("draw", "tuned", law, s, p)] for p in periods]
            scores[law].append(statistics.fmean(diverged_as if x["diverged_at"] is not None else x["rms_error"] for x in runs))
            diverged[law] += any(x["diverged_at"] is not None for x in runs)
    return completed, scores, diverged


def _violations(result) -> dict:
    """The constraints the least violating trial of an infeasible tuning breaks, with how much (0 < v)."""
    runs = len(result.setup["train_seeds"]) * len(result.setup["periods"])
    v = result.least_violating.violations(runs, result.setup["effort_bound"])
    return {k: x for k, x in v.items() if x > 0}


# --- the report --------------------------------------------------------------------------------------------------


def _write_report(rec: Recommendation, robot, base: dict) -> None:
    """``report.md`` with ``ranking.png`` and ``twin.png`` in ``rec.out``."""
    _ranking_figure(rec, rec.out / "ranking.png")
    _twin_figure(rec.twin, robot, base, rec.out / "twin.png")
    s = rec.settings
    if rec.twin.inertia is None:
        bodies = "its own inertias (the log gave none: see the warnings)"
    else:
        bodies = (
            "the identified inertias, the consistent estimate, which every draw keeps; a body's mass that the log does "
            "not determine, most of them, since joint torques determine only combinations, is the estimate's split, "
            "leaning on the nominal model,"
        )
    lines = [
        "# Recommended law from the arm's log",
        "",
        rec.verdict(),
        "",
        "## Ranking",
        "",
        f"Every law tuned on the twin by `taskspace.tune.tune` with the same budget, seeds and constraints, then scored on "
        f"{s['heldout_draws']} held-out draws of the twin (seeds {s['draw_seeds'][0]}-{s['draw_seeds'][-1]}, never "
        "seen by the tuner), each drawn over the identification's uncertainty: the score of a draw is the mean over "
        "the speeds of the RMS task error; the expected error is the median over the draws, the range the smallest to "
        "the largest. The binding constraint is the one the most trials better than the optimum broke.",
        "",
        rec.markdown_table(),
        "![RMS task error on the held-out draws](ranking.png)",
        "",
        "## The identified twin",
        "",
        f"Condition `twin/condition.json` (base `{base['name']}`, `friction_scale` 1, no friction floor), robot "
        f"`twin/robot.urdf` (the nominal URDF with {bodies} and each joint's friction in `<dynamics damping "
        "friction>`), every value with its standard error in `twin/estimate.json`.",
        "",
        "| parameter | identified | standard error | determined | base condition |",
        "|---|---:|---:|---|---:|",
    ]
    lines += [f"| {name} | {value} | {se} | {det} | {at_base} |" for name, value, se, det, at_base in _parameter_rows(rec.twin, robot, base)]
    lines += [
        "",
        "![Identified parameters with their standard errors](twin.png)",
        "",
        *_not_excited_section(rec, robot),
        "## Warnings",
        "",
        *[f"- {w}" for w in rec.warnings],
        "",
        "## Settings",
        "",
        *[f"- {k}: `{json.dumps(v, allow_nan=False)}`" for k, v in s.items()],
        "",
        "Run a law on the twin with its gains (from this directory):",
        "",
        "```python",
        "import json, taskspace as ts",
        f"twin = ts.Robot(ts.Model.from_urdf('twin/robot.urdf'), {robot.task_frame!r}, {list(map(float, robot.rest))}, {list(map(float, robot.task_offset))})",
        "ts.simulate(LAW, robot=twin, condition=ts.condition(json.load(open('twin/condition.json'))), gains='gains/LAW.json',",
        f"            trajectory={json.dumps(s['trajectory'], allow_nan=False)})  # the plane the laws were tuned in",
        "```",
        "",
    ]
    _write(rec.out / "report.md", "\n".join(lines))


def _not_excited_section(rec: Recommendation, robot) -> list:
    """The report's "What the log could not excite" lines, and the excitation for it written into
    ``rec.out/excitation/`` (:func:`taskspace.excitation.design_excitation` of those joints, the others at the rest
    posture, sampled at the log's rate); nothing when the log excited everything
    (:func:`taskspace.excitation.not_excited`)."""
    from .excitation import design_excitation, excite_command, not_excited

    missing = not_excited(rec.twin)
    if not missing:
        return []
    lines = [
        "## What the log could not excite",
        "",
        "The log does not determine these: the twin keeps the base condition's value for each, and the held-out draws "
        "do not spread it, so the ranking has not seen how far the arm's own value is from it.",
        "",
        "| parameter | why |",
        "|---|---|",
        *[f"| {name} | {why} |" for name, why in missing.parameters],
        "",
    ]
    rate = float(f"{1.0 / rec.twin.sample_period:.6g}")
    folder = rec.out / "excitation"
    excitation = design_excitation(robot, missing.joints)
    try:
        command = excite_command(robot, missing.joints, folder, rate_hz=rate)
    except ValueError as e:  # a robot from a URDF string: no command line can name it
        command = None
        lines += [f"No command line designs its excitation ({e}); `taskspace.excitation.design_excitation` does.", ""]
    excitation.write_json(folder / "excitation.json", command=command)
    excitation.write_csv(folder / "excitation.csv", rate, periods=2)
    lines += [
        f"An excitation of {', '.join(missing.joints)} (the other joints held at the rest posture), the Fourier series "
        f"of {excitation.a.shape[1]} harmonics over {excitation.period:g} s best conditioned for what such motions excite "
        f"(condition number {excitation.condition_number:.4g} of {excitation.base_parameters} base parameters), is in "
        f"`excitation/excitation.json` (its coefficients) and `excitation/excitation.csv` (2 periods at the log's "
        f"{rate:g} Hz: t, q, qd, qdd of every joint). It starts at rest at its first row: move the arm there, play it, "
        "log it as this log was logged and run `python -m taskspace recommend` on the new log. The URDF knows no "
        "obstacles: check that the motion is free of collisions first.",
        "",
    ]
    if command is not None:
        lines += ["The command line that designs it again:", "", "```sh", command, "```", ""]
    return lines


def _parameter_rows(twin: TwinEstimate, robot, base: dict) -> list:
    """``(name, value, std error, determined, base value)`` of every identified number, as text."""

    def est(name, e: Optional[Estimate], at_base, unit_scale=1.0, fmt="{:.4g}"):
        base_text = fmt.format(at_base * unit_scale) if math.isfinite(at_base) else "-"
        if e is None:
            return (name, "-", "-", "not identified", base_text)
        se = fmt.format(e.std_error * unit_scale) if math.isfinite(e.std_error) else "inf"
        det = "yes" if e.determined else f"no: {e.reason}"
        return (name, fmt.format(e.value * unit_scale), se, det, base_text)

    plant, sensors = base["plant"], base["sensors"]
    at_base_bandwidth = plant["actuator"]["torque_bandwidth_hz"] if plant["actuator"]["kind"] == "hydraulic" else math.nan
    rows = [
        est("valve time constant T_v (ms)", None if twin.actuator is None else twin.actuator.time_constant, plant["valve_time_constant"], 1e3),
    ]
    if twin.hydraulic is not None:
        h = twin.hydraulic
        rows.append(est("hydraulic servo bandwidth f_b (Hz)", h.bandwidth_hz, at_base_bandwidth))
        rows.append((
            "actuator replay misfit: servo / first-order valve",
            f"{h.replay_misfit:.3g} / {h.first_order_replay_misfit:.3g}",
            "-",
            f"the twin's actuator: {twin.actuator_kind}",
            "-",
        ))
    rows += [
        est("position noise σ_q (rad)", twin.sensors.q_noise_std, sensors["q_noise_std"]),
    ]
    if twin.sensors.velocity == "sensor":
        rows.append(est("velocity noise σ_v (rad/s)", twin.sensors.v_noise_std, sensors["v_noise_std"]))
    else:
        rows.append(("velocity", twin.sensors.velocity + (f", filter {twin.sensors.velocity_filter_hz:.4g} Hz" if twin.sensors.velocity_filter_hz is not None else ""), "exact", "yes", "sensor" if not sensors["velocity_from_differences"] else "differences"))
    rows.append(("ADC bits", str(twin.sensors.adc_bits), "exact", "yes", str(sensors["adc_bits"])))
    d = twin.delay
    if d is None:
        rows.append(("delay (periods)", "-", "-", "not identified", str(sensors["delay_periods"])))
    else:
        se = f"{d.std_error / d.resolution:.3g}" if math.isfinite(d.std_error) else "inf"
        rows.append(("delay (periods)", str(d.samples), se, "yes" if d.determined else f"no: {d.reason}", str(sensors["delay_periods"])))
    rows.append(("control rate (Hz)", f"{1.0 / twin.sample_period:.6g}", "exact", "yes", f"{base['control_rate_hz']:.6g}"))
    at_base = base_friction(robot, base)
    if twin.friction is not None:
        for j in twin.friction.joints:
            rows.append(est(f"{j.joint} viscous b (N m s/rad)", j.viscous, at_base[j.joint]["damping"]))
            rows.append(est(f"{j.joint} Coulomb f_c (N m)", j.coulomb, at_base[j.joint]["friction"]))
    inertia = twin.inertia
    if inertia is not None:
        nominal = {j.name: j.mass for j in _model(robot).joints}
        for body in inertia.bodies:
            rows.append(est(f"{body.joint} body mass (kg)", body.mass, nominal[body.joint]))
        rows.append(("inertial base parameters determined", f"{inertia.excited} of {len(inertia.base)}", "-", "-", "-"))
        rms = inertia.residual_rms
        rows.append(("torque RMS the model leaves on the log (N m)", f"{rms['consistent']:.4g}", "-", "-", f"{rms['nominal']:.4g} (nominal, no friction)"))
    return rows


def _figure():
    try:
        from matplotlib.figure import Figure
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("taskspace.recommend's report needs matplotlib: pip install matplotlib") from e
    return Figure


def _ranking_figure(rec: Recommendation, path: Path) -> None:
    """The ranked laws' median RMS error with the range over the draws; infeasible laws named at the bottom."""
    ranked = [r for r in rec.rows if r.feasible]
    fig = _figure()(figsize=(7, 0.5 * max(len(rec.rows), 2) + 1.2))
    ax = fig.add_subplot()
    y = np.arange(len(ranked))[::-1]
    if ranked:
        med = np.array([1e3 * r.median for r in ranked])
        lo = med - np.array([1e3 * r.low for r in ranked])
        hi = np.array([1e3 * r.high for r in ranked]) - med
        for yi, m, l, h, r in zip(y, med, lo, hi, ranked):
            ax.errorbar([m], [yi], xerr=[[l], [h]], fmt="o", color="C3" if r.law == rec.recommended else "C0", capsize=3)
        ax.set_xscale("log")
        ax.grid(True, axis="x", which="both", alpha=0.3)
        ax.set_yticks(y, [f"{r.rank}. {r.law}" + (" (diverged)" if r.diverged_draws else "") for r in ranked])
    infeasible = [r.law for r in rec.rows if not r.feasible]
    ax.set_xlabel("RMS task error on the held-out draws (mm): median, range")
    title = "tuned on the twin, scored on its draws"
    if infeasible:
        title += f"\ninfeasible (not ranked): {', '.join(infeasible)}"
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(os.fspath(path), dpi=110)


def _twin_figure(twin: TwinEstimate, robot, base: dict, path: Path) -> None:
    """Each joint's identified friction with 2 standard errors against the base condition's, and the other
    identified numbers against the base's."""
    Figure = _figure()
    fig = Figure(figsize=(10, 3.8))
    at_base = base_friction(robot, base)
    names = list(at_base)
    x = np.arange(len(names))
    for k, (attr, key, label) in enumerate((("viscous", "damping", "viscous b (N m s/rad)"), ("coulomb", "friction", "Coulomb f_c (N m)"))):
        ax = fig.add_subplot(1, 3, k + 1)
        ax.plot(x, [at_base[n][key] for n in names], "s", color="0.6", label="base condition")
        if twin.friction is not None:
            est = [getattr(j, attr) for j in twin.friction.joints]
            ok = [e.determined for e in est]
            val = np.array([e.value for e in est])
            err = np.array([2 * e.std_error if e.determined else 0.0 for e in est])
            ax.errorbar(x[ok], val[ok], yerr=err[ok], fmt="o", color="C0", capsize=3, label="identified ± 2 SE")
            if not all(ok):
                ax.plot(x[~np.array(ok)], val[~np.array(ok)], "x", color="C3", label="undetermined")
        ax.set_xticks(x, names, rotation=60, fontsize=7)
        ax.set_title(label, fontsize=10)
        ax.legend(fontsize=7)
    ax = fig.add_subplot(1, 3, 3)
    ax.axis("off")
    text = "\n".join(f"{r[0]}: {r[1]} ± {r[2]} ({'determined' if r[3] == 'yes' else r[3][:40]})" for r in _parameter_rows(twin, robot, base)[:6])
    ax.text(0.0, 1.0, text, va="top", fontsize=7, family="monospace", wrap=True)
    fig.tight_layout()
    fig.savefig(os.fspath(path), dpi=110)


# --- helpers -----------------------------------------------------------------------------------------------------


def _mm(value: Optional[float]) -> str:
    return "-" if value is None else f"{1e3 * value:.3f} mm"


def _model(robot):
    return getattr(robot, "model", robot)


def _robot_from(urdf_path: Path, like: Robot) -> Robot:
    """``like`` with its model read from ``urdf_path`` (same task frame, rest posture and task offset)."""
    return Robot(_native.Model.from_urdf(str(urdf_path)), like.task_frame, like.rest, like.task_offset)


def _condition_arg(condition: Union[str, Mapping[str, Any], "os.PathLike[str]"]):
    """A preset name, a condition dict, or the path of a condition JSON file (``twin/condition.json``)."""
    if isinstance(condition, Mapping):
        return copy.deepcopy(dict(condition))
    text = os.fspath(condition)
    if text in _native.condition_presets():
        return text
    path = Path(text)
    if path.suffix == ".json" or path.exists():
        try:
            return json.loads(path.read_text())
        except json.JSONDecodeError as e:
            raise _native.TaskspaceError(f"{path}: not a condition JSON file: {e}") from None
    return text  # an unknown preset: the simulator's error names the presets


def _write(path: Path, text: str) -> None:
    """Writes ``text`` to ``path`` through a temporary file, so that an interrupted write leaves the old file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
