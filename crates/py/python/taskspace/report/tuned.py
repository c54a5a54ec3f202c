"""Each law at its own tuned gains: the report's fair Table I (issue 15), on any robot and condition.

For every setup (robot, condition) of :attr:`StudySettings.tuned_setups`, every law is tuned by
:func:`taskspace.tune.tune` with the same budget, training seeds and constraints, starting (after its default
gains) from its gains in the bundled gains file of :attr:`StudySettings.tune_warm_start`, and the tuned and the default
gains are then run on the held-out seeds, which the tuner never saw: those runs are the tables (the same
records as the default-gain Table I, so the same summaries and rankings apply). The tuning journals and the
held-out runs are kept in the report's work directory while the report runs, so an interrupted report resumes
from its finished trials and runs (:mod:`taskspace.report`).

Under an identified condition the tuner and the held-out runs use the condition's own identification (its
preset's identification seed): the model is identified once, as on a real arm, and the seeds draw the sensor
noise; the default-gain Table I instead identifies again for every seed.
"""

from __future__ import annotations

import concurrent.futures as cf
from pathlib import Path
from typing import Callable, Optional

from ..gains_file import read_gains_file
from ..sim import LAWS, Robot, condition, default_gains, experiment_config, simulate
from ..sweeps import sweep
from ..tune import tune
from .study import _distortion, _metrics_record

__all__ = ["run_setups", "setup_key"]


def setup_key(robot: str, condition_name: str) -> str:
    """The key of a setup in ``study["tuned"]``: ``condition`` on the default arm, ``robot/condition`` else."""
    return condition_name if robot == "sarcos" else f"{robot}/{condition_name}"


def _tune_law(law: str, robot, cond: dict, settings, journal: Optional[Path], executor, warm_start=()) -> dict:
    """Tunes one law and returns what the report keeps of it (JSON-ready)."""
    r = tune(
        law,
        condition=cond,
        robot=robot,
        trials=settings.tune_trials,
        train_seeds=settings.tune_train_seeds,
        heldout_seeds=settings.tune_heldout_seeds,
        periods=settings.tune_periods,
        seed=settings.tune_seed,
        executor=executor,
        journal=journal,
        warm_start=warm_start,
        heldout_runs=False,  # the report runs the held-out seeds itself, with every metric (_heldout_table)
    )
    return {
        "gains": r.gains,
        "params": None if r.best is None else r.best.params,
        "train_score": None if r.best is None else r.best.score,
        "effort": None if r.best is None else r.best.effort,
        "binding": r.binding,
        "higher_kp": None if r.best is None else _higher_kp(r),
        "on_edge": r.on_edge,
        # What the least violating trial broke, when no trial met the constraints.
        "broken": None if r.least_violating is None else _broken(r),
        "default_feasible": r.default.feasible,
        "default_train_score": r.default.score,
        "trials": len(r.trials),
        "train_seeds": r.setup["train_seeds"],
        "heldout_seeds": r.setup["heldout_seeds"],
        "summary": r.summary(),
    }


def _higher_kp(r) -> dict:
    """The trials that scored better than the optimum with a higher K_p: how many, and how many of them broke
    each constraint (what stops the law's task gain from going higher)."""
    runs = len(r.setup["train_seeds"]) * len(r.setup["periods"])
    better = [t for t in r.trials if t.score < r.best.score and t.params["kp"] > r.best.params["kp"]]
    broke: dict = {}
    for t in better:
        for k, v in t.violations(runs, r.setup["effort_bound"]).items():
            if v > 0:
                broke[k] = broke.get(k, 0) + 1
    return {"trials": len(better), "broke": broke}


def _broken(r) -> list:
    """The constraints the least violating trial of an infeasible tuning breaks."""
    runs = len(r.setup["train_seeds"]) * len(r.setup["periods"])
    return [k for k, v in r.least_violating.violations(runs, r.setup["effort_bound"]).items() if v > 0]


def _heldout_table(robot, cond: dict, gains_of: dict, settings, store: Optional[Path], executor) -> dict:
    """Each law with its gains (``gains_of[law]``, ``None``: no feasible gains, no runs) on the held-out seeds
    at every speed: ``{"seeds", "cells"}``, ``cells[law][str(period)]`` one metrics record per seed (``None``
    for a law without gains)."""
    items, keys = [], []
    for law in LAWS:
        if gains_of[law] is None:
            continue
        for period in settings.tune_periods:
            for seed in settings.tune_heldout_seeds:
                items.append(experiment_config(law, robot=robot, condition=cond, period=period, gains=gains_of[law], seed=seed))
                keys.append((law, period))
    records = sweep(items, executor, out=store, format="csv", robot=robot, dataframe=False, quiet=True) if items else []
    cells = {law: (None if gains_of[law] is None else {str(p): [] for p in settings.tune_periods}) for law in LAWS}
    for (law, period), r in zip(keys, records):
        cells[law][str(period)].append(_metrics_record(r))
    return {"seeds": list(settings.tune_heldout_seeds), "cells": cells}


def _path_runs(robot, cond: dict, gains_of: dict, settings) -> dict:
    """The slowest figure-8 with each law's gains (``None``: no run) on the first held-out seed: the path's
    distortion (``study._distortion``; ``None`` if it diverged)."""
    seed = settings.tune_heldout_seeds[0]
    out = {}
    for law in LAWS:
        if gains_of[law] is None:
            out[law] = None
            continue
        res = simulate(law, robot=robot, condition=cond, period=max(settings.tune_periods), gains=gains_of[law], seed=seed)
        out[law] = {"distortion": _distortion(res)}
    return out


def run_setups(settings, *, work: Optional[Path], executor, say: Callable[[str], None]) -> dict:
    """Every setup of ``settings.tuned_setups``: ``{key: {"robot", "robot_name", "condition", "tuning": {law: ...},
    "tuned": table, "default": table, "paths": {law: ...}, "paths_default": {law: ...}}}`` (tables as
    :func:`_heldout_table`, paths as :func:`_path_runs`), the default-gain tables and paths on the same held-out
    seeds and condition as the tuned ones."""
    out = {}
    for robot_name, condition_name in settings.tuned_setups:
        key = setup_key(robot_name, condition_name)
        robot = Robot.bundled(robot_name)
        cond = condition(condition_name)
        folder = None if work is None else work / "tune" / key.replace("/", "-")
        say(f"tuning the eight laws under {key} ({settings.tune_trials} trials each)")
        start = dict(settings.tune_warm_start).get(key)
        laws = {} if start is None else read_gains_file(start, robot)["laws"]
        started = {law: [] if laws.get(law, {}).get("gains") is None else [laws[law]["gains"]] for law in LAWS}
        with cf.ThreadPoolExecutor(max_workers=len(LAWS)) as jobs:
            futures = {
                law: jobs.submit(_tune_law, law, robot, cond, settings, None if folder is None else folder / f"{law}.jsonl", executor, started[law])
                for law in LAWS
            }
            tuning = {law: f.result() for law, f in futures.items()}
        tuned_gains = {law: tuning[law]["gains"] for law in LAWS}
        defaults = {law: default_gains(robot) for law in LAWS}
        store = lambda name: None if folder is None else folder / f"heldout-{name}.csv"  # noqa: E731
        out[key] = {
            "robot": robot.description(),
            "robot_name": robot_name,
            "warm_start": start,
            "condition": cond,
            "tuning": tuning,
            "tuned": _heldout_table(robot, cond, tuned_gains, settings, store("tuned"), executor),
            "default": _heldout_table(robot, cond, defaults, settings, store("default"), executor),
            "paths": _path_runs(robot, cond, tuned_gains, settings),
            "paths_default": _path_runs(robot, cond, defaults, settings),
        }
    return out

