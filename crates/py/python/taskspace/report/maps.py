"""Regime maps: over a two-dimensional grid of imperfections, which law wins when every law is re-tuned in
every cell (issue 15).

Each cell is a condition: the map's base condition with the two axes' settings applied (:func:`apply`). In each
cell every law is tuned by :func:`taskspace.tune.tune` with the map's small budget, on the map's training seeds
at one speed, warm-started from the gains tuned with the full budget under the base condition (the tuned Table
I) and from those tuned in the cells to its left and below (so the grid is swept in waves of cells with the same
``i + j``, each wave's tunings side by side), and scored on the map's held-out seeds (the median over
those seeds of the RMS error). A law that finds no gains meeting the tuner's constraints in a cell, or whose
tuned gains diverge on a held-out seed there, has no score there and cannot win it. :func:`winners` reads a cell: the winner, the
runner-up and the margin (the runner-up's score over the winner's), and the same among laws 3-8.
"""

from __future__ import annotations

import concurrent.futures as cf
import copy
import json
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional, Sequence

from .. import _native
from ..sim import LAWS, condition, experiment_config
from ..sweeps import sweep
from ..tune import tune

__all__ = ["MapAxis", "RegimeMap", "apply", "run_maps", "tick_label", "winners"]

#: The task sensor of the task-feedback axis: a camera that delivers each frame one frame period after it is
#: captured, with this position noise per axis (m).
VISION_NOISE = 0.0002


@dataclass(frozen=True)
class MapAxis:
    """One axis of a map: ``values`` of one setting (:func:`apply` says how each is applied)."""

    #: ``model_error`` (relative), ``velocity_noise`` (rad/s, standard deviation of the measured q̇),
    #: ``friction`` (x the URDF's), ``valve_lag`` (s), ``control_rate`` (Hz), ``vision_rate`` (Hz of the task
    #: feedback; 0: the task position from the joint encoders through the kinematics, no camera).
    name: str
    label: str
    values: tuple


@dataclass(frozen=True)
class RegimeMap:
    """A map: ``x`` by ``y`` over the ``base`` condition; ``title`` names the question it answers."""

    name: str
    title: str
    x: MapAxis
    y: MapAxis
    base: str = "hydraulic"


def apply(cond: dict, axis: str, value: float) -> dict:
    """``cond`` with one axis's setting at ``value`` (a new dict; see :class:`MapAxis` for the units)."""
    c = copy.deepcopy(cond)
    if axis == "model_error":
        c["controller_model"] = {"kind": "exact"} if value == 0.0 else {"kind": "perturbed", "magnitude": float(value)}
    elif axis == "velocity_noise":
        c["sensors"]["v_noise_std"] = float(value)
    elif axis == "friction":
        c["plant"]["friction_scale"] = float(value)
    elif axis == "valve_lag":
        c["plant"]["valve_time_constant"] = float(value)
    elif axis == "control_rate":
        c["control_rate_hz"] = float(value)
    elif axis == "vision_rate":
        c["sensors"]["vision"] = None if value == 0.0 else {"rate_hz": float(value), "delay": 1.0 / value, "noise_std": VISION_NOISE}
    else:
        raise _native.TaskspaceError(f"report: unknown map axis {axis!r}")
    return json.loads(_native.normalize_condition(json.dumps(c, allow_nan=False)))


def tick_label(value: float, axis: str) -> str:
    """A value of an axis as the tables and figures write it."""
    if axis == "vision_rate" and value == 0.0:
        return "encoders"
    if axis == "valve_lag":
        return f"{1e3 * value:g} ms"
    return f"{value:g}"


def cell_condition(m: RegimeMap, i: int, j: int) -> dict:
    """The condition of cell ``(i, j)``: ``x.values[i]``, ``y.values[j]``."""
    return apply(apply(condition(m.base), m.x.name, m.x.values[i]), m.y.name, m.y.values[j])


def winners(scores: dict, laws: Sequence[str] = LAWS) -> dict:
    """The best and second-best of ``laws`` by score (``None``: no feasible gains), and the margin (the
    runner-up's score over the winner's; ``None`` without a runner-up)."""
    ranked = sorted((law for law in laws if scores.get(law) is not None), key=lambda law: (scores[law], LAWS.index(law)))
    winner = ranked[0] if ranked else None
    runner = ranked[1] if len(ranked) > 1 else None
    margin = None if runner is None or scores[winner] <= 0 else scores[runner] / scores[winner]
    return {"winner": winner, "runner_up": runner, "margin": margin}


def _tune_cell_law(law, cond, settings, journal, executor, warm_start) -> dict:
    r = tune(
        law,
        condition=cond,
        trials=settings.map_trials,
        train_seeds=settings.map_train_seeds,
        heldout_seeds=settings.map_heldout_seeds,
        periods=(settings.map_period,),
        seed=settings.tune_seed,
        executor=executor,
        journal=journal,
        warm_start=warm_start,
        heldout_runs=False,  # run_map scores the held-out seeds itself
    )
    return {
        "train_score": None if r.best is None else r.best.score,
        "gains": r.gains,
        "params": None if r.best is None else r.best.params,
        "binding": r.binding,
        "on_edge": r.on_edge,
        "train_seeds": r.setup["train_seeds"],
        "heldout_seeds": r.setup["heldout_seeds"],
    }


def _score(records: list) -> dict:
    """A law's held-out score in a cell: the median RMS over the seeds, ``None`` when a run diverged (as in the
    tuned Table I, a law that diverges on a held-out seed has no score) or when it has no gains."""
    diverged = sum(r["diverged_at"] is not None for r in records)
    if not records or diverged:
        return {"score": None, "heldout_diverged": diverged}
    return {"score": statistics.median(r["rms_error"] for r in records), "heldout_diverged": 0}


def run_map(m: RegimeMap, settings, *, work: Optional[Path], executor, start: Optional[dict] = None) -> dict:
    """One map: ``{"title", "x", "y", "base", "cells"}``, ``cells[i][j]`` = ``{"laws": {law: ...}, "winner",
    "runner_up", "margin", "model_based": winners among laws 3-8}``. ``start[law]``: gains every cell also tries
    first (the law's gains tuned with the full budget under the base condition), so that a small budget starts
    from a point known to meet the constraints near the map."""
    nx, ny = len(m.x.values), len(m.y.values)
    grid: list = [[None] * ny for _ in range(nx)]
    folder = None if work is None else work / "maps" / m.name
    for wave in range(nx + ny - 1):
        cells = [(i, wave - i) for i in range(nx) if 0 <= wave - i < ny]
        conditions = {(i, j): cell_condition(m, i, j) for i, j in cells}
        with cf.ThreadPoolExecutor(max_workers=len(cells) * len(LAWS)) as jobs:
            futures = {}
            for i, j in cells:
                for law in LAWS:
                    starts = [(start or {}).get(law)] + [grid[a][b]["laws"][law]["gains"] for a, b in ((i - 1, j), (i, j - 1)) if a >= 0 and b >= 0]
                    starts = [g for g in starts if g is not None]
                    journal = None if folder is None else folder / f"{i}-{j}-{law}.jsonl"
                    futures[(i, j, law)] = jobs.submit(_tune_cell_law, law, conditions[(i, j)], settings, journal, executor, starts)
            results = {k: f.result() for k, f in futures.items()}
        # The held-out runs of the wave's tuned gains, in one sweep (kept for a resumed map).
        items, keys = [], []
        for (i, j, law), r in results.items():
            for seed in settings.map_heldout_seeds:
                if r["gains"] is not None:
                    items.append(experiment_config(law, condition=conditions[(i, j)], period=settings.map_period, gains=r["gains"], seed=seed))
                    keys.append((i, j, law))
        store = None if folder is None else folder / "heldout.csv"
        records = sweep(items, executor, out=store, format="csv", dataframe=False, quiet=True) if items else []
        by_law: dict = {k: [] for k in results}
        for key, record in zip(keys, records):
            by_law[key].append(record)
        for i, j in cells:
            laws = {law: {**_score(by_law[(i, j, law)]), **results[(i, j, law)]} for law in LAWS}
            scores = {law: laws[law]["score"] for law in LAWS}
            grid[i][j] = {"laws": laws, **winners(scores), "model_based": winners(scores, LAWS[2:])}
    return {
        "title": m.title,
        "base": m.base,
        "x": {"name": m.x.name, "label": m.x.label, "values": list(m.x.values)},
        "y": {"name": m.y.name, "label": m.y.label, "values": list(m.y.values)},
        "cells": grid,
    }


def run_maps(settings, *, work: Optional[Path], executor, say: Callable[[str], None], tuned: Optional[dict] = None) -> dict:
    """Every map of ``settings.maps``, by name. ``tuned``: the tuned Table I setups (``study["tuned"]``); a map
    whose base condition was tuned on the default arm starts every cell from those gains too (see :func:`run_map`)."""
    out = {}
    for m in settings.maps:
        say(f"regime map {m.name}: {len(m.x.values)} x {len(m.y.values)} cells, {settings.map_trials} trials per law and cell")
        base = (tuned or {}).get(m.base)
        start = None if base is None else {law: t["gains"] for law, t in base["tuning"].items()}
        out[m.name] = run_map(m, settings, work=work, executor=executor, start=start)
    return out
