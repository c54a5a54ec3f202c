"""Plots of results with matplotlib: the figure-8 like the paper's Figs. 2 and 3, the task error over time,
Table I as bars, and an actuator's Bode diagram from the bench (:func:`taskspace.characterise`).

Every function returns a ``matplotlib.figure.Figure`` and, given ``path``, also saves it there. Figures are made
with the object-oriented API (no ``pyplot``), so nothing here selects a backend or opens a window: saving works
headless, and ``fig`` displays inline in Jupyter.
"""

from __future__ import annotations

import os
from typing import Iterable, Optional, Sequence, Union

import numpy as np

from .actuator import Characterisation
from .sim import LAW_GROUPS, LAWS, SimResult, Table

__all__ = ["bode_figure", "error_figure", "figure8_figure", "plot_error", "plot_figure8", "table_figure"]

_PathLike = Union[str, "os.PathLike[str]"]
_GROUP_TITLES = ("velocity based", "acceleration based", "torque based (inertia-weighted)")


def _figure_class():
    try:
        from matplotlib.figure import Figure
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("taskspace.analysis needs matplotlib: pip install matplotlib") from e
    return Figure


def _results(results: Union[SimResult, Iterable[SimResult]]) -> list:
    if isinstance(results, SimResult):
        return [results]
    out = list(results)
    for r in out:
        if not isinstance(r, SimResult):
            raise TypeError(f"expected SimResult objects (from taskspace.simulate), got {type(r).__name__}")
    if not out:
        raise ValueError("nothing to plot: no results given")
    return out


def _label(result: SimResult) -> str:
    number = LAWS.index(result.law) + 1
    text = f"{number}) {result.law}"
    if result.metrics.diverged:
        text += f" (diverged at {result.metrics.diverged_at:.2f} s)"
    return text


def _color(law: str) -> str:
    return f"C{LAWS.index(law)}"


def _save(fig, path: Optional[_PathLike]):
    if path is not None:
        fig.savefig(os.fspath(path), dpi=120)
    return fig


def plot_figure8(ax, results: Union[SimResult, Iterable[SimResult]], *, desired: bool = True) -> None:
    """Draws actual task paths (and the desired one, thin black) on ``ax``, in the trajectory's plane (m)."""
    results = _results(results)
    plane = results[0].plane
    if desired:
        xd = results[0].x_d @ plane.T
        ax.plot(xd[:, 0], xd[:, 1], color="black", linewidth=0.8, label="desired")
    for r in results:
        x = r.x @ r.plane.T
        ax.plot(x[:, 0], x[:, 1], color=_color(r.law), linewidth=1.2, label=_label(r))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("horizontal (m)")
    ax.set_ylabel("vertical (m)")
    ax.grid(True, linewidth=0.3)
    ax.legend(fontsize="small", loc="best")


def figure8_figure(
    results: Iterable[SimResult], path: Optional[_PathLike] = None, *, title: Optional[str] = None
):
    """The paper's Figs. 2 and 3: desired vs actual end-point paths, the three groups of laws side by side
    (left 1-2 velocity based, centre 3-5 acceleration based, right 6-8 torque based). Groups with no result
    are left out. The panels share their axis limits, so that they can be compared: those that hold the desired
    path and every run that did not diverge (a diverged run may leave them)."""
    results = _results(results)
    by_law = {r.law: r for r in results}
    groups = [(t, [by_law[l] for l in g if l in by_law]) for t, g in zip(_GROUP_TITLES, LAW_GROUPS)]
    groups = [(t, g) for t, g in groups if g]
    fig = _figure_class()(figsize=(5.0 * len(groups), 4.6), layout="constrained")
    axes = fig.subplots(1, len(groups), squeeze=False)[0]
    for ax, (group_title, group) in zip(axes, groups):
        plot_figure8(ax, group)
        ax.set_title(group_title)
    kept = [r for r in results if not r.metrics.diverged] or results
    points = np.vstack([r.x @ r.plane.T for r in kept] + [r.x_d @ r.plane.T for r in results])
    points = points[np.isfinite(points).all(axis=1)]
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = 0.05 * max((hi - lo).max(), 1e-3)
    for ax in axes:
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    first = results[0]
    if title is None:
        period = f"{first.period:g} s per cycle" if first.period else "trajectory"
        title = f"Figure-8 tracking, {period}, condition '{first.condition_name}'"
    fig.suptitle(title)
    return _save(fig, path)


def plot_error(ax, results: Union[SimResult, Iterable[SimResult]], *, millimetres: bool = True) -> None:
    """Draws ``|x_d - x|`` over time for each result on ``ax``."""
    scale = 1e3 if millimetres else 1.0
    for r in _results(results):
        ax.plot(r.t, scale * r.error_norm, color=_color(r.law), linewidth=1.0, label=_label(r))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("task error |x_d - x| (mm)" if millimetres else "task error |x_d - x| (m)")
    ax.grid(True, linewidth=0.3)
    ax.legend(fontsize="small", loc="best")


def error_figure(results: Iterable[SimResult], path: Optional[_PathLike] = None, *, title: Optional[str] = None):
    """The task error over time, one panel per group of laws (as in :func:`figure8_figure`)."""
    results = _results(results)
    by_law = {r.law: r for r in results}
    groups = [(t, [by_law[l] for l in g if l in by_law]) for t, g in zip(_GROUP_TITLES, LAW_GROUPS)]
    groups = [(t, g) for t, g in groups if g]
    fig = _figure_class()(figsize=(5.0 * len(groups), 3.8), layout="constrained")
    axes = fig.subplots(1, len(groups), squeeze=False, sharey=True)[0]
    for ax, (group_title, group) in zip(axes, groups):
        plot_error(ax, group)
        ax.set_title(group_title)
    fig.suptitle(title or f"Task error, condition '{results[0].condition_name}'")
    return _save(fig, path)


def table_figure(table: Table, path: Optional[_PathLike] = None, *, title: Optional[str] = None):
    """Table I as grouped bars: RMS task error (mm) per law, one bar per speed; a diverged run is an empty bar
    marked with an x at the top of the axis."""
    entries = table.entries
    laws = [l for l in LAWS if any(e["law"] == l for e in entries)]
    periods: list = []
    for e in entries:
        if e["period"] not in periods:
            periods.append(e["period"])
    fig = _figure_class()(figsize=(max(6.0, 1.1 * len(laws) + 2), 4.2), layout="constrained")
    ax = fig.subplots()
    width = 0.8 / max(len(periods), 1)
    finite = [e["rms_error"] for e in entries if e["rms_error"] is not None]
    top = 1e3 * max(finite) * 1.15 if finite else 1.0
    for j, period in enumerate(periods):
        xs, heights, diverged = [], [], []
        for i, law in enumerate(laws):
            e = next((e for e in entries if e["law"] == law and e["period"] == period), None)
            if e is None:
                continue
            x = i + (j - (len(periods) - 1) / 2) * width
            if e["rms_error"] is None:
                diverged.append(x)
            else:
                xs.append(x)
                heights.append(1e3 * e["rms_error"])
        ax.bar(xs, heights, width=width * 0.95, label=f"{period:g} s per cycle", color=f"C{j}")
        if diverged:
            ax.plot(diverged, [top] * len(diverged), linestyle="none", marker="x", color=f"C{j}", markersize=9)
    ax.set_xticks(range(len(laws)), [f"{LAWS.index(l) + 1}) {l}" for l in laws], rotation=30, ha="right")
    ax.set_ylabel("RMS task error (mm)")
    ax.set_ylim(0, top * 1.08)
    ax.grid(True, axis="y", linewidth=0.3)
    ax.legend(fontsize="small", title="x: diverged" if any(e["rms_error"] is None for e in entries) else None)
    ax.set_title(title or f"Table I, condition '{table.condition['name']}', seed {table.seed}")
    return _save(fig, path)


def bode_figure(
    characterisations: Union[Characterisation, Iterable[Characterisation]],
    path: Optional[_PathLike] = None,
    *,
    title: Optional[str] = None,
):
    """The Bode diagram of ``τ / τ_cmd`` from the actuator bench: magnitude (dB, with the -3 dB line and each
    curve's bandwidth marked) over phase (degrees), one curve per measurement."""
    items = [characterisations] if isinstance(characterisations, Characterisation) else list(characterisations)
    for c in items:
        if not isinstance(c, Characterisation):
            raise TypeError(f"expected Characterisation objects (from taskspace.characterise), got {type(c).__name__}")
    if not items:
        raise ValueError("nothing to plot: no measurements given")
    fig = _figure_class()(figsize=(6.4, 5.6), layout="constrained")
    magnitude, phase = fig.subplots(2, 1, sharex=True)
    for k, c in enumerate(items):
        band = f"{c.bandwidth_hz:.1f} Hz" if c.bandwidth_hz is not None else "no -3 dB crossing"
        label = f"{c.joint}, {c.load['kind']}: {band}"
        magnitude.semilogx(c.frequency_hz, 20 * np.log10(c.magnitude), color=f"C{k}", label=label)
        phase.semilogx(c.frequency_hz, c.phase_deg, color=f"C{k}")
        if c.bandwidth_hz is not None:
            magnitude.axvline(c.bandwidth_hz, color=f"C{k}", linewidth=0.6, linestyle=":")
    magnitude.axhline(-3.0103, color="0.4", linewidth=0.8, linestyle="--")
    magnitude.set_ylabel("|τ / τ_cmd| (dB)")
    magnitude.legend(fontsize="small", loc="lower left")
    phase.set_ylabel("phase (deg)")
    phase.set_xlabel("frequency (Hz)")
    for ax in (magnitude, phase):
        ax.grid(True, which="both", linewidth=0.3)
    conditions = sorted({c.condition for c in items})
    fig.suptitle(title or f"Torque loop, condition {', '.join(repr(n) for n in conditions)}")
    return _save(fig, path)
