"""The experiments of the report: everything is run here and returned as plain, JSON-ready data (the report's
``data/study.json``); nothing here draws or writes text.

:class:`StudySettings` holds every choice the report makes beyond the library's defaults (seeds, the swept
values, the contact scenarios, the tuning budgets and the maps); :data:`SCALES` names them: ``committed`` (the
committed report's, :data:`COMMITTED`, within 30 minutes on 2 cores), ``quick`` (the test suite's, :data:`QUICK`) and
``full`` (finer grids, more seeds and trials, :data:`FULL`: for a cluster).
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import os
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np

from .. import _native
from ..dynamics import crba
from ..sim import LAWS, PAPER_PERIODS, _default_robot, condition, default_gains, figure8, simulate, table
from ..sweeps import sweep
from .maps import MapAxis, RegimeMap

__all__ = ["COMMITTED", "FULL", "QUICK", "SCALES", "PAPER_TABLE_I", "SweepAxis", "StudySettings", "run_study"]

#: The paper's Table I: RMS task error (m) measured on the Sarcos Master Arm, per law (paper order) at the
#: slow (8 s), medium (4 s) and fast (2 s) figure-8.
PAPER_TABLE_I: dict = {
    8.0: (0.0198, 0.0250, 0.0562, 0.0338, 0.0101, 0.0191, 0.0270, 0.0292),
    4.0: (0.0176, 0.0229, 0.0560, 0.0303, 0.0111, 0.0190, 0.0269, 0.0289),
    2.0: (0.0182, 0.0214, 0.0560, 0.0250, 0.0177, 0.0197, 0.0288, 0.0284),
}

#: The conditions of the report's Table I, in order.
TABLE_CONDITIONS = ("ideal", "hydraulic", "identified-ls", "identified-consistent")


@dataclass(frozen=True)
class SweepAxis:
    """One sensitivity sweep: ``values`` of one setting of the ``base`` condition, everything else fixed."""

    #: Short name (``model_error``, ``valve_lag``, ``sensor_noise``, ``control_rate``, ``friction``).
    name: str
    #: Axis label of the plot, with its unit.
    label: str
    values: tuple

    def parameters(self, base: str, value: float) -> dict:
        """The :func:`~taskspace.experiment_config` keywords of one point of the sweep: ``condition`` (and
        ``model_error`` for the model-error sweep)."""
        if self.name == "model_error":
            return {"condition": base, "model_error": value}
        c = condition(base)
        if self.name == "valve_lag":
            c["plant"]["valve_time_constant"] = value
        elif self.name == "sensor_noise":
            # A multiple of the base condition's noise on q and on q-dot together.
            c["sensors"]["q_noise_std"] *= value
            c["sensors"]["v_noise_std"] *= value
        elif self.name == "control_rate":
            c["control_rate_hz"] = value
        elif self.name == "friction":
            c["plant"]["friction_scale"] = value
        else:
            raise _native.TaskspaceError(f"report: unknown sweep {self.name!r}")
        return {"condition": c}


def _sweep_axes(model_error, valve_lag, sensor_noise, control_rate, friction) -> tuple:
    return (
        SweepAxis("model_error", "inertial model error (relative)", tuple(model_error)),
        SweepAxis("valve_lag", "valve time constant (ms)", tuple(valve_lag)),
        SweepAxis("sensor_noise", "sensor noise (x the hydraulic condition's)", tuple(sensor_noise)),
        SweepAxis("control_rate", "control rate (Hz)", tuple(control_rate)),
        SweepAxis("friction", "joint friction (x the URDF's, unknown to the controllers)", tuple(friction)),
    )


def _regime_maps(model_error, velocity_noise, friction, valve_lag, control_rate, vision_rate) -> tuple:
    return (
        RegimeMap(
            "model_noise", "inertial model error x joint velocity noise",
            MapAxis("model_error", "inertial model error (relative)", tuple(model_error)),
            MapAxis("velocity_noise", "joint velocity noise (rad/s)", tuple(velocity_noise)),
        ),
        RegimeMap(
            "friction_valve", "unmodelled friction x valve time constant",
            MapAxis("friction", "joint friction (x the URDF's, unknown to the controllers)", tuple(friction)),
            MapAxis("valve_lag", "valve time constant (s)", tuple(valve_lag)),
        ),
        RegimeMap(
            "rates", "control rate x task-feedback rate",
            MapAxis("control_rate", "control rate (Hz)", tuple(control_rate)),
            MapAxis("vision_rate", "task feedback (Hz of the camera; 0: joint encoders)", tuple(vision_rate)),
        ),
    )


@dataclass(frozen=True)
class StudySettings:
    """Every choice of the report beyond the library's defaults. The defaults are the committed report's."""

    #: Seeds of each Table I condition (model error, identification and sensor noise all follow the seed).
    table_seeds: tuple = (1, 2, 3, 4, 5)
    #: Seeds of every point of the sensitivity sweeps.
    sweep_seeds: tuple = (1, 2, 3, 4, 5)
    #: The condition the sweeps vary one setting of, and the figure-8 period they run at (s).
    sweep_base: str = "hydraulic"
    sweep_period: float = 2.0
    #: The swept values. Valve lag in seconds; sensor noise and friction as multiples of the base condition's.
    sweeps: tuple = field(
        default_factory=lambda: _sweep_axes(
            model_error=(0.0, 0.05, 0.1, 0.2, 0.3, 0.4),
            valve_lag=(0.0, 0.0025, 0.005, 0.01, 0.02, 0.04),
            sensor_noise=(0.0, 1.0, 3.0, 10.0, 30.0),
            control_rate=(100.0, 200.0, 250.0, 500.0, 1000.0, 2000.0),
            friction=(0.0, 0.5, 1.0, 2.0),
        )
    )
    #: Conditions of the figure-8 plots (Figs. 2 and 3 are the slow and fast pattern), seed 1.
    figure_conditions: tuple = ("hydraulic", "identified-consistent")
    #: Seconds per cycle of the contact runs (the obstacle's schedule is laid out for 4).
    contact_period: float = 4.0
    #: The push scenario: a force on a link for a while, no obstacle (the ``contact`` condition otherwise).
    push: dict = field(default_factory=lambda: {"link": "R_EB_link", "force": [0.0, 0.0, -60.0], "start": 5.5, "duration": 0.1})
    #: Overrides of the identification of the identified conditions (none: the library's defaults).
    identification: dict = field(default_factory=dict)
    #: Threads of the local pool that runs the sweeps, the tunings and the maps (``None``: one per CPU).
    workers: Optional[int] = None
    #: Table I at tuned gains (:mod:`.tuned`): the (robot, condition) setups, the tuner's budget per law, its
    #: training seeds, the held-out seeds the tables are scored on, the speeds, the optimiser's seed.
    tuned_setups: tuple = (
        ("sarcos", "hydraulic"),
        ("sarcos", "identified-consistent"),
        ("sarcos", "sarcos"),
        ("panda", "hydraulic"),
        ("iiwa", "hydraulic"),
    )
    tune_trials: int = 20
    #: Per setup key, the bundled gains file every law's tuning also starts from (trial 1): the tuner's 60-trial
    #: optimum of the same procedure on that robot (under ``sarcos``, the nearest bundled condition,
    #: ``identified-consistent``), so that the report's smaller budget refines a converged point instead of
    #: searching afresh (the velocity laws' feasible region is narrow; 20 trials from the defaults miss it).
    tune_warm_start: tuple = (
        ("hydraulic", "bundled:sarcos-hydraulic"),
        ("identified-consistent", "bundled:sarcos-identified-consistent"),
        ("sarcos", "bundled:sarcos-identified-consistent"),
        ("panda/hydraulic", "bundled:panda-hydraulic"),
        ("iiwa/hydraulic", "bundled:iiwa-hydraulic"),
    )
    tune_train_seeds: tuple = (1, 2, 3)
    tune_heldout_seeds: tuple = (101, 102, 103)
    tune_periods: tuple = PAPER_PERIODS
    tune_seed: int = 0
    #: The regime maps (:mod:`.maps`), the budget per law and cell, their seeds and speed.
    maps: tuple = field(default_factory=lambda: _regime_maps(
        model_error=(0.0, 0.1, 0.2, 0.4), velocity_noise=(0.0, 0.01, 0.03, 0.1),
        friction=(0.0, 1.0, 2.0, 4.0), valve_lag=(0.0, 0.005, 0.01, 0.02),
        control_rate=(250.0, 500.0, 1000.0, 2000.0), vision_rate=(0.0, 240.0, 120.0, 60.0),
    ))
    map_trials: int = 8
    map_train_seeds: tuple = (1, 2)
    map_heldout_seeds: tuple = (101, 102)
    map_period: float = 2.0

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["sweeps"] = [dataclasses.asdict(s) for s in self.sweeps]
        d["maps"] = [dataclasses.asdict(m) for m in self.maps]
        return d


#: The committed report's settings.
COMMITTED = StudySettings()

#: The test suite's reduced study: one seed, two or three points per sweep, a shorter identification. It runs
#: every stage of the full one.
QUICK = StudySettings(
    table_seeds=(1,),
    sweep_seeds=(1, 2),
    sweeps=_sweep_axes(model_error=(0.0, 0.2), valve_lag=(0.0, 0.02), sensor_noise=(1.0, 30.0), control_rate=(250.0, 1000.0), friction=(0.0, 1.0)),
    figure_conditions=("hydraulic",),
    identification={"data": {"duration": 10.0}, "excitation": {"candidates": 4}},
    tune_trials=2,
    tune_train_seeds=(1,),
    tune_heldout_seeds=(101,),
    tune_periods=(2.0,),
    maps=_regime_maps(
        model_error=(0.0, 0.4), velocity_noise=(0.01, 0.1), friction=(0.0, 4.0), valve_lag=(0.0, 0.02),
        control_rate=(250.0, 1000.0), vision_rate=(0.0, 60.0),
    ),
    map_trials=2,
    map_train_seeds=(1,),
    map_heldout_seeds=(101,),
)

#: The study at cluster scale (``--scale full``): more seeds, finer sweeps and maps, the tuner's full budget.
FULL = StudySettings(
    table_seeds=tuple(range(1, 11)),
    sweep_seeds=tuple(range(1, 11)),
    tune_trials=60,
    tune_train_seeds=(1, 2, 3, 4, 5),
    tune_heldout_seeds=tuple(range(101, 111)),
    maps=_regime_maps(
        model_error=(0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5),
        velocity_noise=(0.0, 0.003, 0.01, 0.02, 0.03, 0.05, 0.1, 0.2),
        friction=(0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0),
        valve_lag=(0.0, 0.0025, 0.005, 0.0075, 0.01, 0.015, 0.02, 0.03),
        control_rate=(200.0, 250.0, 400.0, 500.0, 1000.0, 2000.0),
        vision_rate=(0.0, 500.0, 240.0, 120.0, 60.0, 30.0),
    ),
    map_trials=16,
    map_train_seeds=(1, 2, 3),
    map_heldout_seeds=(101, 102, 103),
)

#: The settings by ``--scale`` name.
SCALES = {"committed": COMMITTED, "quick": QUICK, "full": FULL}


#: The metrics the report keeps of every run.
LIMIT_KEYS = tuple(f"{kind}_limit_{what}" for kind in ("position", "velocity", "torque") for what in ("time", "excess"))
METRIC_KEYS = ("rms_error", "max_error", "null_space_drift", "posture_error", "torque_rms", "diverged_at", "divergence", *LIMIT_KEYS)


def _metrics_record(m: Any) -> dict:
    """The :data:`METRIC_KEYS` of a run (from a :class:`~taskspace.Metrics`, a table entry or a sweep record);
    the limits flat, as in the sweep records (``velocity_limit_time``, ...)."""
    d = m if isinstance(m, dict) else m.to_dict()
    limits = d.get("limits")
    if isinstance(limits, dict):
        d = {**d, **{f"{kind}_limit_{what}": limits[kind][what] for kind in ("position", "velocity", "torque") for what in ("time", "excess")}}
    return {k: d.get(k) for k in METRIC_KEYS}


def _table_condition(name: str, seed: int, settings: StudySettings) -> dict:
    """A Table I condition for one seed: identified conditions also identify with that seed."""
    c = condition(name)
    if c["controller_model"]["kind"] == "identified":
        c = condition(c, controller_model={"identification": {**settings.identification, "seed": seed}})
    return c


def _tables(settings: StudySettings, robot, _runs: dict) -> dict:
    """Table I under each condition and seed: ``{condition: {"seeds", "conditions", "cells"}}``, where
    ``cells[law][str(period)]`` lists one metrics record per seed."""
    out = {}
    for name in TABLE_CONDITIONS:
        cells = {law: {str(p): [] for p in PAPER_PERIODS} for law in LAWS}
        conditions = []
        for seed in settings.table_seeds:
            cond = _table_condition(name, seed, settings)
            conditions.append(cond)
            result = table(cond, seed=seed, robot=robot)
            for e in result.entries:
                cells[e["law"]][str(e["period"])].append(_metrics_record(e))
        out[name] = {"seeds": list(settings.table_seeds), "conditions": conditions, "cells": cells}
    return out


def _sweeps(settings: StudySettings, robot, _runs: dict) -> dict:
    """Every sensitivity sweep: ``{name: {"label", "values", "records"}}``, one record per law, value and seed."""
    points = []
    for axis in settings.sweeps:
        for value in axis.values:
            params = axis.parameters(settings.sweep_base, value)
            for law in LAWS:
                for seed in settings.sweep_seeds:
                    points.append((axis.name, value, {"law": law, **params, "period": settings.sweep_period, "seed": seed}))
    records = sweep([p[2] for p in points], robot=robot, max_workers=settings.workers, dataframe=False)
    out = {a.name: {"label": a.label, "values": list(a.values), "records": []} for a in settings.sweeps}
    for (name, value, _params), r in zip(points, records):
        out[name]["records"].append({"value": value, "law": r["law"], "seed": r["seed"], **_metrics_record(r)})
    return out


def _figure_runs(settings: StudySettings, robot, runs: dict) -> dict:
    """The runs of the figure-8 plots at 8 s and 2 s per cycle, seed 1: their metrics
    (``{condition: {str(period): {law: metrics}}}``); the results go into ``runs[("figure", condition, period)]``."""
    out = {}
    for name in settings.figure_conditions:
        cond = _table_condition(name, 1, settings)
        out[name] = {}
        for period in (8.0, 2.0):
            results = [simulate(law, robot=robot, condition=cond, period=period, seed=1) for law in LAWS]
            runs[("figure", name, period)] = results
            out[name][str(period)] = {r.law: {**_metrics_record(r.metrics), "posture_rms": _posture_rms(r), "distortion": _distortion(r)} for r in results}
    return out


def _distortion(result) -> Optional[dict]:
    """How the path is distorted: the affine map ``actual ≈ A desired + b`` that best fits the measured cycles
    (least squares, both paths in the trajectory's plane, ``result.plane``), decomposed. ``offset``: the distance
    between the centroids of the actual and the desired path (m), ``b`` once both are centred. The polar
    decomposition ``A = R(θ) P`` (``A = U S Vᵀ``, ``R = U Vᵀ``, ``P = V S Vᵀ`` symmetric positive definite):
    ``rotation`` θ (rad, signed, counter-clockwise in the plane's horizontal-vertical axes), ``scale`` the
    stretches ``[P_11, P_22]`` along the plane's two axes and ``shear`` ``P_12`` (dimensionless). A mirrored
    path (``det A < 0``: ``R`` a reflection) has ``reflection`` true and no ``rotation`` (``None``). ``None``
    if the run diverged."""
    if result.metrics.diverged or result.period is None:
        return None
    keep = result.t >= result.period - 1e-9
    actual = result.x[keep] @ result.plane.T
    desired = result.x_d[keep] @ result.plane.T
    offset = actual.mean(axis=0) - desired.mean(axis=0)
    a_transposed, *_ = np.linalg.lstsq(desired - desired.mean(axis=0), actual - actual.mean(axis=0), rcond=None)
    u, stretches, vt = np.linalg.svd(a_transposed.T)
    r = u @ vt
    p = vt.T @ np.diag(stretches) @ vt
    reflection = bool(np.linalg.det(r) < 0.0)
    return {
        "offset": float(np.linalg.norm(offset)),
        "rotation": None if reflection else float(np.arctan2(r[1, 0], r[0, 0])),
        "scale": [float(p[0, 0]), float(p[1, 1])],
        "shear": float(p[0, 1]),
        "reflection": reflection,
    }


def _posture_rms(result) -> Optional[float]:
    """RMS of ``|q - q_rest|`` over the run (rad); ``None`` if it diverged."""
    if result.metrics.diverged:
        return None
    return float(np.sqrt(np.mean(np.square(result.posture_error))))


def _contact(settings: StudySettings, robot, runs: dict) -> dict:
    """The obstacle (the ``contact`` condition) and the push scenario, every law, seed 1; the results go into
    ``runs[("contact", scenario)]``."""
    push = {**condition("contact", obstacle=None, push=settings.push), "name": "push"}
    scenarios = {"obstacle": condition("contact"), "push": push}
    out = {}
    for name, cond in scenarios.items():
        results = [simulate(law, robot=robot, condition=cond, period=settings.contact_period, seed=1) for law in LAWS]
        runs[("contact", name)] = results
        out[name] = {"condition": cond, "runs": {r.law: {**_metrics_record(r.metrics), "contact": r.metrics.contact} for r in results}}
    return out


#: Runs that test a mechanism the discussion names, seed 1: (law, condition, overrides of the condition,
#: seconds per cycle, further :func:`~taskspace.simulate` keywords (``gains`` may be a function of the default
#: gains), what the variant is).
MECHANISMS = (
    ("hsu", "identified-ls", {}, 8.0, {}, "Hsu's law as configured"),
    ("hsu", "identified-ls", {}, 8.0, {"gains": {"alpha": 0.0}}, "without the posture gradient (α = 0)"),
    ("hsu", "identified-ls", {}, 8.0, {"gains": {"kn": [0.0] * 7}}, "without the null-space damping (K_N = 0)"),
    ("acc2", "ideal", {}, 2.0, {}, "law 5 as configured"),
    ("acc2", "ideal", {}, 2.0, {"gains": {"alpha": 0.0, "kqd": [0.0] * 7}}, "without its null-space torque (α = 0, K_qd = 0)"),
    ("khatib", "hydraulic", {}, 8.0, {}, "Khatib's law under `hydraulic`"),
    ("khatib", "hydraulic", {}, 8.0, {"model_error": 0.0}, "with the exact model"),
    ("khatib", "hydraulic", {"plant": {"friction_scale": 0.0}}, 8.0, {}, "without friction"),
    ("vel", "hydraulic", {}, 2.0, {}, "law 2 with the default joint gains"),
    ("vel", "hydraulic", {}, 2.0, {"gains": lambda g: _scaled_joint_gains(g, 0.3)}, "with K_qd and K_qp x 0.3"),
    ("vel", "hydraulic", {}, 2.0, {"gains": lambda g: _scaled_joint_gains(g, 0.1)}, "with K_qd and K_qp x 0.1"),
)


def _scaled_joint_gains(gains: dict, factor: float) -> dict:
    return {"kqd": [factor * k for k in gains["kqd"]], "kqp": [factor * k for k in gains["kqp"]]}


def _mechanisms(settings: StudySettings, robot, _runs: dict) -> list:
    """The runs of :data:`MECHANISMS`: their settings and metrics (with the path's distortion)."""
    out = []
    for law, name, overrides, period, options, label in MECHANISMS:
        if callable(options.get("gains")):
            options = {**options, "gains": options["gains"](default_gains())}
        cond = condition(_table_condition(name, 1, settings), **overrides)
        res = simulate(law, robot=robot, condition=cond, period=period, seed=1, **options)
        out.append({"law": law, "condition": name, "overrides": overrides, "period": period, **options, "label": label, "distortion": _distortion(res), **_metrics_record(res.metrics)})
    return out


def _identification(settings: StudySettings, robot, _runs: dict) -> dict:
    """The identification of the identified conditions (seed 1) and how good each estimate is."""
    ident = _table_condition("identified-consistent", 1, settings)["controller_model"]["identification"]
    return json.loads(_native.identification_summary(robot, json.dumps(ident, allow_nan=False), 4.0))


def _run_stages(stages, settings, robot, runs: dict, study: dict, say) -> None:
    for key, what, stage in stages:
        say(what)
        t0 = time.perf_counter()
        study[key] = stage(settings, robot, runs)
        study["timing"][key] = time.perf_counter() - t0


def run_study(settings: StudySettings = COMMITTED, *, progress=None, work=None, executor=None) -> tuple:
    """Runs every experiment of the report (on the default arm; the tuned setups also on the Panda and the iiwa).
    Returns ``(study, runs)``: the results as plain
    data (JSON-ready), and the :class:`~taskspace.SimResult` objects of the plotted runs keyed by
    ``("figure", condition, period)`` and ``("contact", scenario)``. ``progress(stage)`` is called before each
    stage. ``work``: a directory for the tuning journals and the held-out runs, from which an interrupted study
    resumes (``None``: nothing kept). ``executor``: where the runs of the tuner and the maps go (any
    ``concurrent.futures.Executor``, e.g. a Dask client's; default a local thread pool of ``settings.workers``)."""
    from .maps import run_maps
    from .tuned import run_setups

    robot = _default_robot()
    say = progress or (lambda _stage: None)
    started = time.perf_counter()
    work = None if work is None else Path(work)
    stages = [
        ("tables", "Table I under each condition and seed", _tables),
        ("sweeps", "sensitivity sweeps", _sweeps),
        ("figures", "figure-8 runs for the plots", _figure_runs),
        ("contact", "obstacle and push", _contact),
        ("identification", "identification", _identification),
        ("mechanisms", "runs with single terms switched off", _mechanisms),
        ("tuned", "Table I at tuned gains", lambda st, _r, _runs: run_setups(st, work=work, executor=executor, say=say)),
        ("maps", "regime maps", lambda st, _r, _runs: run_maps(st, work=work, executor=executor, say=say, tuned=study["tuned"])),
    ]
    study: dict = {"settings": settings.to_dict(), "timing": {}}
    runs: dict = {}
    own_executor = executor is None
    if own_executor:
        executor = cf.ThreadPoolExecutor(max_workers=settings.workers or os.cpu_count() or 1)
    try:
        _run_stages(stages, settings, robot, runs, study, say)
    finally:
        if own_executor:
            executor.shutdown(wait=True, cancel_futures=True)
    study["timing"]["total"] = time.perf_counter() - started
    model = robot.model
    study["setup"] = {
        "robot": {"name": model.name, "dof": model.nv, "moving_mass": model.moving_mass, "task_frame": robot.task_frame, "rest": robot.rest.tolist()},
        "gains": default_gains(),
        "trajectory": figure8(2.0),
        "periods": list(PAPER_PERIODS),
        "mass_matrix_diagonal_at_rest": np.diag(crba(model, robot.rest)).tolist(),
        "conditions": {name: _table_condition(name, 1, settings) for name in TABLE_CONDITIONS},
    }
    study["machine"] = {"cpus": os.cpu_count(), "python": platform.python_version(), "taskspace": _native.__version__, "numpy": np.__version__}
    return study, runs
