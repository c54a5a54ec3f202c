"""The Markdown of the fair comparison: Table I with each law at its own tuned gains, the other arms, the regime
maps, and the answer they give. Numbers come only from the study (``study["tuned"]``, ``study["maps"]``)."""

from __future__ import annotations

import math
from typing import Optional

from ..sim import LAWS
from ..tune import EFFORT_BOUND, GAIN_MARGIN
from .claims import NUMBER, TUNED, cell, law_scores, paper_scores, ranking, rho_text, spearman
from .document import _SPEEDS, _list, _mm
from .maps import VISION_NOISE, tick_label
from .study import FULL, PAPER_TABLE_I

__all__ = ["arms_section", "maps_section", "tuned_answer", "tuned_section"]

_HEADER = "| gains, speed | " + " | ".join(f"{NUMBER[l]}) {l}" for l in LAWS) + " |\n|---|" + "---|" * len(LAWS) + "\n"


def _cell_text(records: Optional[list], digits: int = 2) -> str:
    if records is None:
        return "no feasible gains"
    c = cell(records)
    if c["median"] is None:
        return f"diverged ({c['diverged']}/{c['runs']})"
    text = _mm(c["median"], digits)
    if c["runs"] > 1:
        text += f" [{_mm(c['min'], digits)}–{_mm(c['max'], digits)}]"
    if c["diverged"]:
        text += f", {c['diverged']}/{c['runs']} diverged"
    return text


def _order(scores: dict) -> str:
    return ", ".join(str(NUMBER[law]) for law in ranking(scores))


def _table(setup: dict, periods, paper: bool) -> str:
    """Default and tuned gains on the held-out seeds, per speed (and the paper's Table I above them)."""
    rows = ""
    if paper:
        rows += "".join(f"| paper, {_SPEEDS.get(p, f'{p:g} s')} | " + " | ".join(f"{1e3 * v:.1f}" for v in PAPER_TABLE_I[p]) + " |\n" for p in periods if p in PAPER_TABLE_I)
    for kind in ("default", "tuned"):
        for p in periods:
            cells = setup[kind]["cells"]
            rows += f"| {kind}, {_SPEEDS.get(p, f'{p:g} s')} | " + " | ".join(_cell_text(None if cells[l] is None else cells[l][str(p)]) for l in LAWS) + " |\n"
    return _HEADER + rows


def _rankings(setup: dict, periods) -> str:
    paper = paper_scores(periods)
    parts = []
    for kind in ("default", "tuned"):
        scores = law_scores(setup[kind])
        parts.append(f"{kind} gains {_order(scores)} (Spearman with the paper's {rho_text(spearman(scores, paper))})")
    return (
        "Ranked by the mean over the speeds of the medians (a law without a score, tied last), best first: "
        + "; ".join(parts) + f"; the paper's {_order(paper)}."
    )


def _gains_table(setup: dict) -> str:
    """The tuned point of each law, what bound it, and its training score against the default gains'."""
    head = "| law | K_p | K_d / 2√K_p | joint scale | α | K_N | training score (mm): tuned / default | binding constraint | on the range's edge |\n|---|---|---|---|---|---|---|---|---|\n"
    rows = ""
    for law in LAWS:
        t = setup["tuning"][law]
        default = _mm(t["default_train_score"], 3) + ("" if t["default_feasible"] else " (infeasible)")
        if t["gains"] is None:
            broken = ", ".join(t["broken"])
            rows += f"| {NUMBER[law]}) {law} | — | — | — | — | — | none feasible / {default} | every trial broke one; the least violating {broken} | — |\n"
            continue
        p = t["params"]
        fmt = lambda k: "—" if k not in p else f"{p[k]:.3g}"  # noqa: E731
        binding = ", ".join(f"{k} ({v})" for k, v in t["binding"].items()) or "none"
        edge = ", ".join(f"{k} {v}" for k, v in t["on_edge"].items()) or "—"
        rows += (
            f"| {NUMBER[law]}) {law} | {fmt('kp')} | {fmt('kd_ratio')} | {fmt('joint_scale')} | {fmt('alpha')} | {fmt('kn')} | "
            f"{_mm(t['train_score'], 3)} / {default} | {binding} | {edge} |\n"
        )
    return head + rows


def _start(setup: dict) -> str:
    return "" if setup["warm_start"] is None else f"Started from `{setup['warm_start']}`.\n\n"


def _procedure(study: dict) -> str:
    s = study["settings"]
    return (
        f"Every law is tuned by the same procedure (`taskspace.tune`): {s['tune_trials']} trials of Optuna's TPE "
        f"(seed {s['tune_seed']}) over only the gains it uses, the first trial its default gains, the second its gains "
        "in the bundled gains file named under each setup (the same procedure with 60 trials, `models/gains/`), so "
        "that this budget refines a converged point; the score is the "
        f"median over the training seeds {_list(s['tune_train_seeds'])} of the mean over the speeds "
        f"{_list(s['tune_periods'])} s of the RMS error, under the same constraints for every law: no training run "
        f"diverges, none diverges with every feedback gain x{GAIN_MARGIN:g} (gain margin), and no joint's commanded "
        f"torque above 20 Hz exceeds {EFFORT_BOUND:g} of its effort limit (RMS; the effort budget, which stops chatter "
        f"from amplified noise). The tables are the runs on the held-out seeds {_list(s['tune_heldout_seeds'])}, "
        "which the tuner never saw, at the tuned and at the default gains: median [min–max] over the seeds, RMS task "
        "error in mm. Under an identified condition the model is identified once, with the condition's own "
        "identification seed, for tuning and held-out runs alike (as on a real arm); the seeds draw the noise.\n\n"
    )


def tuned_section(study: dict, tuned_claims: list) -> str:
    """``## Table I at tuned gains``: the default arm's setups, what bound each law, the conclusions re-checked."""
    tuned = study["tuned"]
    out = ["## Table I at tuned gains\n\n", _procedure(study)]
    for name in TUNED:
        if name not in tuned:
            continue
        setup = tuned[name]
        out.append(f"### `{name}`\n\n" + _start(setup))
        out.append(_table(setup, study["settings"]["tune_periods"], paper=True))
        out.append("\n" + _rankings(setup, study["settings"]["tune_periods"]) + "\n\n")
        out.append(_gains_table(setup) + "\n")
    out.append("### The paper's conclusions at tuned gains\n\n")
    for c in tuned_claims:
        out.append(f"- **{c['title']}**: {c['verdict']}. {c['measured']}\n")
    out.append("\n")
    return "".join(out)


def arms_section(study: dict) -> str:
    """``## Other arms``: the tuned Table I of every setup off the default arm, and whether the ranking moves."""
    tuned = study["tuned"]
    others = [k for k in tuned if "/" in k]
    if not others:
        return ""
    out = ["## Other arms\n\n", "The same tuning and held-out scoring on the bundled Panda and iiwa (each with its own derived default gains, rest posture and figure-8 plane).\n\n"]
    reference = law_scores(tuned["hydraulic"]["tuned"]) if "hydraulic" in tuned else None
    for key in others:
        setup = tuned[key]
        out.append(f"### {setup['robot_name']}, `{setup['condition']['name']}`\n\n" + _start(setup))
        out.append(_table(setup, study["settings"]["tune_periods"], paper=False))
        out.append("\n" + _rankings(setup, study["settings"]["tune_periods"]))
        if reference is not None and setup["condition"]["name"] == "hydraulic":
            rho = spearman(law_scores(setup["tuned"]), reference)
            out.append(f" Spearman of its tuned ranking with the default arm's under `hydraulic`: {rho_text(rho)}.")
        out.append("\n\n" + _gains_table(setup) + "\n")
    return "".join(out)


def _map_table(regime: dict) -> str:
    x, y = regime["x"], regime["y"]
    head = f"| {y['label']} \\ {x['label']} | " + " | ".join(tick_label(v, x["name"]) for v in x["values"]) + " |\n|---|" + "---|" * len(x["values"]) + "\n"
    rows = ""
    for j in reversed(range(len(y["values"]))):
        cells = []
        for i in range(len(x["values"])):
            c = regime["cells"][i][j]
            if c["winner"] is None:
                cells.append("no law met the constraints")
                continue
            text = f"{NUMBER[c['winner']]} ({_mm(c['laws'][c['winner']]['score'])}"
            text += ")" if c["margin"] is None else f", x{c['margin']:.2f} over {NUMBER[c['runner_up']]})"
            mb = c["model_based"]
            if mb["winner"] is not None and mb["winner"] != c["winner"]:
                text += f"; 3-8: {NUMBER[mb['winner']]} ({_mm(c['laws'][mb['winner']]['score'])})"
            cells.append(text)
        rows += f"| {tick_label(y['values'][j], y['name'])} | " + " | ".join(cells) + " |\n"
    return head + rows


def _model_based_cells(regime: dict) -> list:
    """The cells won by one of laws 3-8, as ``(x value, y value, winner)``."""
    out = []
    for i, column in enumerate(regime["cells"]):
        for j, c in enumerate(column):
            if c["winner"] is not None and c["winner"] not in LAWS[:2]:
                out.append((regime["x"]["values"][i], regime["y"]["values"][j], c["winner"]))
    return out


def _map_reading(regime: dict) -> str:
    """Which way the winner moves along each axis: the winners of the first and last row and column."""
    x, y, grid = regime["x"], regime["y"], regime["cells"]
    def winners_along(cells) -> str:
        names = [("none" if c["winner"] is None else str(NUMBER[c["winner"]])) for c in cells]
        return " → ".join(names)
    parts = []
    for j in (0, len(y["values"]) - 1):
        parts.append(f"at {y['label']} {tick_label(y['values'][j], y['name'])}, along {x['label']}: {winners_along([grid[i][j] for i in range(len(x['values']))])}")
    for i in (0, len(x["values"]) - 1):
        parts.append(f"at {x['label']} {tick_label(x['values'][i], x['name'])}, along {y['label']}: {winners_along(grid[i])}")
    moved = _model_based_cells(regime)
    if moved:
        where = ", ".join(f"({tick_label(a, x['name'])}, {tick_label(b, y['name'])}): {NUMBER[w]}" for a, b, w in moved)
        tail = f" A model-based law wins in {len(moved)} of {len(x['values']) * len(y['values'])} cells: {where}."
    elif any(c["winner"] is not None for column in grid for c in column):
        tail = " The velocity laws 1-2 win every cell where a law met the constraints."
    else:
        tail = " No law met the constraints in any cell."
    return "Winners (law numbers) " + "; ".join(parts) + "." + tail


#: How each imperfection of a map's axes acts on the two families of laws: the mechanism a reading names when
#: the data say that axis moves the boundary.
MECHANISMS = {
    "model_error": "laws 3-8 compute their torque from the model (M and h; laws 6-8 also M̄ = (J M⁻¹ Jᵀ)⁻¹), so its "
    "error is a torque error that only their task gains correct, while laws 1-2 use the kinematics only",
    "velocity_noise": "laws 1-2 put the measured q̇ through their joint servo K_qd at every step, so the effort budget "
    "(the commanded torque above 20 Hz) caps their gains as the noise grows, while laws 3-8 see it through K_d in task "
    "space",
    "friction": "the friction that no law models is a torque error at every joint: laws 1-2 reject it with their stiff "
    "joint servo, laws 3-8 only through their task gains",
    "valve_lag": "the valve delays every commanded torque, which takes phase margin from the stiffest loops first, so "
    "the stiff task loops of laws 3-8 must give up gain (which constraint stops them is in the binding list above)",
    "control_rate": "a slower controller holds each command longer, a delay of about half a period in every loop, which "
    "takes phase margin from every loop",
    "vision_rate": "a camera delivers the task position late and slowly (and its velocity from differences of frames), "
    "which delays the task feedback of every law; laws 1-2 keep their fast joint servo, laws 3-8 have no other loop",
}


def _best_of(c: dict, laws) -> Optional[float]:
    scores = [c["laws"][law]["score"] for law in laws if c["laws"][law]["score"] is not None]
    return min(scores) if scores else None


def _binding_text(c: dict, laws) -> str:
    """What bound each of ``laws`` in a cell (the constraints that better training trials broke)."""
    parts = []
    for law in laws:
        e = c["laws"][law]
        if e["gains"] is None:
            parts.append(f"{NUMBER[law]} no feasible gains")
        else:
            parts.append(f"{NUMBER[law]} " + (", ".join(e["binding"]) or "no constraint") + (" (K_p at its top)" if e["on_edge"].get("kp") == "upper" else ""))
    return "; ".join(parts)


def map_mechanism(regime: dict) -> str:
    """Which axis moves the boundary between the velocity laws and laws 3-8, from the cells: along each axis (the
    other at its first value), how the best velocity law's score and the best model-based law's change; the axis
    whose ends change their ratio most is named, with what bound the laws at its far end (their binding
    constraints) and how that imperfection acts on the two families (:data:`MECHANISMS`, a reading of the laws'
    equations that the map does not test by itself)."""
    x, y, grid = regime["x"], regime["y"], regime["cells"]
    changes = {}
    for axis, first, last in ((x, grid[0][0], grid[-1][0]), (y, grid[0][0], grid[0][-1])):
        ends = [(_best_of(c, LAWS[:2]), _best_of(c, LAWS[2:])) for c in (first, last)]
        if len(axis["values"]) < 2 or any(v is None for pair in ends for v in pair):
            continue
        ratio_first, ratio_last = ends[0][0] / ends[0][1], ends[1][0] / ends[1][1]
        changes[axis["name"]] = (axis, ends, ratio_last / ratio_first, last)
    if not changes:
        return "At the ends of both axes a family has no law with a score, so the map does not single out an axis."
    name, (axis, ends, factor, far) = max(changes.items(), key=lambda kv: abs(math.log(kv[1][2])))
    (v0, m0), (v1, m1) = ends
    a, b = tick_label(axis["values"][0], name), tick_label(axis["values"][-1], name)
    which = "of the two axes, this one changes it more" if len(changes) == 2 else "the other axis has an end where a family has no score"
    return (
        f"From {a} to {b} of {axis['label']} (the other axis at its first value) the best velocity law goes from {_mm(v0)} "
        f"to {_mm(v1)} mm and the best of laws 3-8 from {_mm(m0)} to {_mm(m1)} mm: their ratio changes x{factor:.2f}, "
        f"{'against' if factor > 1 else 'for'} the velocity laws ({which}). At {b}, what bound each law: "
        f"{_binding_text(far, LAWS)}. How this imperfection acts on the two families, from their equations: {MECHANISMS[name]}."
    )


def maps_section(study: dict, figures: dict) -> str:
    """``## Which law where: regime maps``: per map the figure, the table of winners and its reading."""
    s = study["settings"]
    out = [
        "## Which law where: regime maps\n\n",
        "Each map varies two imperfections of its base condition (named under each map). In every cell every law is "
        f"tuned again, with {s['map_trials']} trials on the training seeds {_list(s['map_train_seeds'])} at the "
        f"{s['map_period']:g} s figure-8, warm-started from the law's tuned gains of Table I under the base condition "
        "and from the gains tuned in the cells to its left and below (the constraints as above), and scored on the held-out seeds "
        f"{_list(s['map_heldout_seeds'])}. A cell shows the winner (lowest held-out score), its score in mm and its "
        "margin: the runner-up's score over the winner's; where the winner is a velocity law, also the best of laws 3-8. "
        "A law without gains that meet the constraints in a cell, or whose tuned gains diverge on a held-out seed "
        "there, has no score and cannot win it. The task-feedback axis replaces the "
        "task position computed from the joint encoders by a camera at that rate, delivering each frame one frame "
        f"later with {1e3 * VISION_NOISE:g} mm noise per axis. With {s['map_trials']} trials per law and cell, a cell's "
        "tuning can stop short of that cell's optimum, so a cell that differs from its neighbours by more than its "
        "imperfections explain (a faster camera scoring worse than a slower one, say) is more likely the budget than the "
        "law; the winners of whole rows and columns are the robust reading. `--scale full` tunes each cell with "
        f"{FULL.map_trials} trials on {len(FULL.map_train_seeds)} training seeds.\n\n",
    ]
    for name, regime in study["maps"].items():
        out.append(f"### {regime['title']}\n\nOver `{regime['base']}`.\n\n![Regime map {name}](figures/{figures['map_' + name]})\n\n")
        out.append(_map_table(regime) + "\n")
        out.append(_map_reading(regime) + " " + map_mechanism(regime) + "\n\n")
    return "".join(out)


def _paper_ranking(study: dict) -> dict:
    """How close the tuned tables and the map cells come to the paper's ranking: each one's Spearman correlation
    with the paper's Table I at the speeds it was scored at (``None`` when every law ties)."""
    s = study["settings"]
    tables = {key: spearman(law_scores(setup["tuned"]), paper_scores(s["tune_periods"])) for key, setup in study.get("tuned", {}).items()}
    cells = []
    paper = paper_scores((s["map_period"],))
    for regime in study.get("maps", {}).values():
        for i, column in enumerate(regime["cells"]):
            for j, c in enumerate(column):
                scores = {law: (math.inf if c["laws"][law]["score"] is None else c["laws"][law]["score"]) for law in LAWS}
                where = (
                    f"{regime['title']} at {tick_label(regime['x']['values'][i], regime['x']['name'])}, "
                    f"{tick_label(regime['y']['values'][j], regime['y']['name'])}"
                )
                cells.append((spearman(scores, paper), where))
    return {"tables": tables, "cells": cells}


def tuned_answer(study: dict) -> str:
    """The paper's question answered at tuned gains, from the data: the best law per setup, where the velocity
    laws stop winning, and how close any setting comes to the paper's ranking."""
    tuned = study.get("tuned", {})
    if not tuned:
        return ""
    best = []
    for key, setup in tuned.items():
        scores = law_scores(setup["tuned"])
        order = ranking(scores)
        first, second = order[0], order[1]
        if math.isinf(scores[first]):
            best.append(f"none under `{key}` (no law has a score)")
            continue
        margin = scores[second] / scores[first] if math.isfinite(scores[second]) and scores[first] > 0 else None
        text = f"law {NUMBER[first]} ({first}) under `{key}` ({_mm(scores[first])} mm"
        text += ")" if margin is None else f", x{margin:.2f} better than law {NUMBER[second]})"
        best.append(text)
    out = "**At tuned gains** (each law tuned by the same procedure, scored on held-out seeds), the best is " + "; ".join(best) + ". "
    parts = []
    for regime in study.get("maps", {}).values():
        n = len(regime["x"]["values"]) * len(regime["y"]["values"])
        parts.append(f"{len(_model_based_cells(regime))} of {n} cells of the map {regime['title']}")
    if parts:
        out += "A law of 3-8 wins (the velocity laws stop winning) in " + ", ".join(parts) + ". "
    check = _paper_ranking(study)
    tables = {k: r for k, r in check["tables"].items() if r is not None}
    close = [k for k, r in tables.items() if r > 0.7]
    if close:
        out += "The paper's ranking appears (Spearman above 0.7) in the tuned Table I under " + ", ".join(f"`{k}`" for k in close) + ". "
    elif tables:
        key = max(tables, key=tables.get)
        out += f"The paper's ranking appears in no tuned Table I: the closest is `{key}` (Spearman {tables[key]:+.2f}). "
    cells = [(r, w) for r, w in check["cells"] if r is not None]
    if cells:
        above = sum(r > 0.7 for r, _w in cells)
        rho, where = max(cells)
        out += (
            f"In the maps (each cell scored at one speed on {len(study['settings']['map_heldout_seeds'])} held-out seeds, "
            f"against the paper's ranking at that speed) {above} of {len(cells)} cells have a Spearman correlation above 0.7; "
            f"the highest, {rho:+.2f}, is {where}. A random order of eight laws passes 0.7 about 3 % of the time, so a "
            "few such cells are what chance alone gives.\n\n"
        )
    else:
        out += "\n\n"
    return out
