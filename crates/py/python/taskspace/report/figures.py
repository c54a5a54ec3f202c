"""The report's figures, saved as PNG under ``figures/``. The figure-8 and error plots are those of
:mod:`taskspace.analysis`; the figures here are the report's own: Table I against the paper, the sensitivity
curves, and the posture over time.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..analysis import _figure_class, _GROUP_TITLES, error_figure, figure8_figure
from ..sim import LAW_GROUPS, LAWS, PAPER_PERIODS
from .claims import NUMBER, cell, sweep_cell
from .maps import tick_label
from .study import PAPER_TABLE_I, TABLE_CONDITIONS

__all__ = ["draw_figures"]

_DPI = 110


def _save(fig, path: Path) -> str:
    fig.savefig(path, dpi=_DPI)
    return path.name


def _table_figure(study: dict, path: Path) -> str:
    """Table I as bars on a log scale: per law the paper's measurement and each condition's median over seeds,
    one panel per speed."""
    fig = _figure_class()(figsize=(13.0, 8.5), layout="constrained")
    axes = fig.subplots(len(PAPER_PERIODS), 1, sharex=True)
    series = [("paper (measured)", None)] + [(name, name) for name in TABLE_CONDITIONS]
    width = 0.8 / len(series)
    for ax, period in zip(axes, PAPER_PERIODS):
        for j, (label, name) in enumerate(series):
            xs = np.arange(len(LAWS)) + (j - (len(series) - 1) / 2) * width
            if name is None:
                heights = [1e3 * v for v in PAPER_TABLE_I[period]]
                ax.bar(xs, heights, width=width * 0.95, color="black", label=label)
                continue
            cells = [cell(study["tables"][name]["cells"][law][str(period)]) for law in LAWS]
            heights = [math.nan if c["median"] is None else 1e3 * c["median"] for c in cells]
            lower = [0 if c["median"] is None else 1e3 * (c["median"] - c["min"]) for c in cells]
            upper = [0 if c["median"] is None else 1e3 * (c["max"] - c["median"]) for c in cells]
            ax.bar(xs, heights, width=width * 0.95, color=f"C{j - 1}", label=label, yerr=[lower, upper], capsize=2, error_kw={"linewidth": 0.7})
        ax.set_yscale("log")
        ax.set_ylabel("RMS error (mm)")
        ax.set_title(f"{period:g} s per cycle", fontsize="medium")
        ax.grid(True, axis="y", which="both", linewidth=0.3)
    axes[-1].set_xticks(range(len(LAWS)), [f"{NUMBER[l]}) {l}" for l in LAWS])
    fig.legend(*axes[0].get_legend_handles_labels(), ncols=len(series), fontsize="small", loc="outside lower center")
    seeds = len(study["settings"]["table_seeds"])
    fig.suptitle(f"Table I: the paper's measurement and the simulation (median over {seeds} seed(s), bars: min to max)")
    return _save(fig, path)


def _sweep_figure(study: dict, path: Path) -> str:
    """RMS error against each swept setting: per law the median over seeds, shaded from min to max; a point
    where a run diverged is marked with an x at the top."""
    sweeps = study["sweeps"]
    columns = 3
    rows = -(-(len(sweeps) + 1) // columns)
    fig = _figure_class()(figsize=(16.0, 4.6 * rows), layout="constrained")
    axes = fig.subplots(rows, columns).ravel()
    for ax, (name, sweep) in zip(axes, sweeps.items()):
        scale = 1e3 if name == "valve_lag" else 1.0
        xs = np.array(sweep["values"], dtype=float) * scale
        top = max((r["rms_error"] for r in sweep["records"] if r["rms_error"] is not None), default=1.0) * 1e3 * 2.0
        for law in LAWS:
            stats = [sweep_cell(sweep, law, v) for v in sweep["values"]]
            med = np.array([math.nan if s["median"] is None else 1e3 * s["median"] for s in stats])
            lo = np.array([math.nan if s["min"] is None else 1e3 * s["min"] for s in stats])
            hi = np.array([math.nan if s["max"] is None else 1e3 * s["max"] for s in stats])
            color = f"C{LAWS.index(law)}"
            ax.plot(xs, med, marker="o", markersize=3, color=color, label=f"{NUMBER[law]}) {law}")
            ax.fill_between(xs, lo, hi, color=color, alpha=0.15, linewidth=0)
            div = [x for x, s in zip(xs, stats) if s["diverged"]]
            if div:
                ax.plot(div, [top] * len(div), linestyle="none", marker="x", color=color, markersize=8)
        ax.set_yscale("log")
        if name == "control_rate":
            ax.set_xscale("log")
        ax.set_xlabel(sweep["label"])
        ax.set_ylabel("RMS error (mm)")
        ax.grid(True, which="both", linewidth=0.3)
    legend = axes[len(sweeps)]
    legend.axis("off")
    legend.legend(*axes[0].get_legend_handles_labels(), loc="center", title="law")
    for ax in axes[len(sweeps) + 1 :]:
        ax.axis("off")
    s = study["settings"]
    fig.suptitle(
        f"Sensitivity: one setting of `{s['sweep_base']}` varied at a time, {s['sweep_period']:g} s figure-8, "
        f"{len(s['sweep_seeds'])} seeds (line: median, band: min to max, x: a run diverged)"
    )
    return _save(fig, path)


def _posture_figure(results: list, path: Path, title: str) -> str:
    """``|q - q_rest|`` over time, one panel per group of laws: null-space motion."""
    by_law = {r.law: r for r in results}
    fig = _figure_class()(figsize=(15.0, 3.8), layout="constrained")
    axes = fig.subplots(1, 3, sharey=True)
    for ax, group_title, group in zip(axes, _GROUP_TITLES, LAW_GROUPS):
        for law in group:
            r = by_law[law]
            ax.plot(r.t, r.posture_error, color=f"C{LAWS.index(law)}", linewidth=1.0, label=f"{NUMBER[law]}) {law}")
        ax.set_title(group_title)
        ax.set_xlabel("time (s)")
        ax.grid(True, linewidth=0.3)
        ax.legend(fontsize="small")
    axes[0].set_ylabel("|q - q_rest| (rad)")
    fig.suptitle(title)
    return _save(fig, path)


def _map_figure(regime: dict, path: Path) -> str:
    """A regime map: per cell the law with the lowest held-out score (colour, number) and its margin over the
    runner-up (the runner-up's score over the winner's), among all laws (left) and among laws 3-8 (right)."""
    from matplotlib.colors import ListedColormap

    x, y, grid = regime["x"], regime["y"], regime["cells"]
    fig = _figure_class()(figsize=(12.0, 5.2), layout="constrained")
    axes = fig.subplots(1, 2)
    colours = ListedColormap([f"C{i}" for i in range(len(LAWS))])
    for ax, key, title in ((axes[0], None, "winner among all eight laws"), (axes[1], "model_based", "winner among laws 3-8")):
        index = np.full((len(y["values"]), len(x["values"])), np.nan)
        for i, column in enumerate(grid):
            for j, c in enumerate(column):
                w = c if key is None else c[key]
                if w["winner"] is not None:
                    index[j, i] = LAWS.index(w["winner"])
                margin = "" if w["margin"] is None else f"\nx{w['margin']:.2f}"
                label = "none" if w["winner"] is None else f"{NUMBER[w['winner']]}) {w['winner']}{margin}"
                ax.text(i, j, label, ha="center", va="center", fontsize="small", color="white" if w["winner"] is not None else "black")
        ax.imshow(index, origin="lower", cmap=colours, vmin=-0.5, vmax=len(LAWS) - 0.5, aspect="auto")
        ax.set_xticks(range(len(x["values"])), [tick_label(v, x["name"]) for v in x["values"]])
        ax.set_yticks(range(len(y["values"])), [tick_label(v, y["name"]) for v in y["values"]])
        ax.set_xlabel(x["label"])
        ax.set_ylabel(y["label"])
        ax.set_title(title, fontsize="medium")
    fig.suptitle(f"Regime map: {regime['title']} (each law re-tuned per cell; x: runner-up's score over the winner's)")
    return _save(fig, path)


def animated_laws(study: dict) -> list:
    """What the report's animations show: per group of the paper's panels, the group's law with the smallest RMS
    error at 2 s per cycle under the first figure condition (seed 1; a diverged run counts as infinite), as
    ``[(group title, law, condition)]``."""
    condition = study["settings"]["figure_conditions"][0]
    fast = study["figures"][condition]["2.0"]

    def rms(law):
        value = fast[law]["rms_error"]
        return math.inf if value is None else value

    return [(title, min(group, key=rms), condition) for title, group in zip(_GROUP_TITLES, LAW_GROUPS)]


def draw_figures(study: dict, runs: dict, directory: Path) -> dict:
    """Draws every figure into ``directory``; returns their file names by key."""
    directory.mkdir(parents=True, exist_ok=True)
    names = {"table": _table_figure(study, directory / "table_i.png"), "sweeps": _sweep_figure(study, directory / "sensitivity.png")}
    for name in study["settings"]["figure_conditions"]:
        for period, fig_no in ((8.0, 2), (2.0, 3)):
            results = runs[("figure", name, period)]
            file = directory / f"fig{fig_no}_{name}.png"
            figure8_figure(results, None, title=f"Fig. {fig_no}: figure-8 at {period:g} s per cycle, condition '{name}', seed 1").savefig(file, dpi=_DPI)
            names[f"fig{fig_no}_{name}"] = file.name
        fast = directory / f"error_{name}_fast.png"
        error_figure(runs[("figure", name, 2.0)], None, title=f"Task error at 2 s per cycle, condition '{name}', seed 1").savefig(fast, dpi=_DPI)
        names[f"error_{name}"] = fast.name
        names[f"posture_{name}"] = _posture_figure(
            runs[("figure", name, 8.0)], directory / f"posture_{name}.png", f"Null-space motion: |q - q_rest| at 8 s per cycle, condition '{name}', seed 1"
        )
    for scenario in ("obstacle", "push"):
        file = directory / f"contact_{scenario}.png"
        error_figure(runs[("contact", scenario)], None, title=f"Task error, {scenario} scenario ({study['settings']['contact_period']:g} s figure-8)").savefig(file, dpi=_DPI)
        names[f"contact_{scenario}"] = file.name
    for name, regime in study.get("maps", {}).items():
        names[f"map_{name}"] = _map_figure(regime, directory / f"map_{name}.png")
    from ..animation import animate

    for k, (_title, law, condition) in enumerate(animated_laws(study), 1):
        result = next(r for r in runs[("figure", condition, 2.0)] if r.law == law)
        names[f"animation_{k}"] = animate(result, directory / f"animation_{law}_{condition}.gif", fps=10, dpi=60).name
    return names
