"""The paper's conclusions, each checked against the study's numbers: every verdict of the report's discussion
is computed here from the data, so a rerun with other settings cannot leave a stale sentence behind.

Summaries of a Table I cell are over the seeds: the median RMS of the runs that did not diverge, and how many
diverged. A law's score under a condition is the mean over the table's speeds of its cells' medians (a cell with a
diverged run, or a law without gains that met the tuner's constraints, scores infinity), and laws are ranked by
score, best first; laws with equal scores share their average rank in the Spearman correlation.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np

from ..sim import LAWS, PAPER_PERIODS
from .study import PAPER_TABLE_I

__all__ = ["Claim", "cell", "check_claims", "check_tuned_claims", "tuned_tables", "law_scores", "paper_order", "paper_scores", "ranking", "rho_text", "shape_distortion", "spearman", "sweep_cell"]

#: The laws that premultiply the null-space term by M (the paper's 3, 4 and 8), and the pairs that differ only
#: in that (4 vs 5, 8 vs 7).
M_PREMULTIPLIED = ("hsu", "acc1", "dyn2")
M_PAIRS = (("acc1", "acc2"), ("dyn2", "dyn1"))
#: The paper's groups: velocity based (1-2), acceleration based (3-5), torque based (6-8).
GROUPS = {"velocity": ("vel-int", "vel"), "acceleration": ("hsu", "acc1", "acc2"), "torque": ("khatib", "dyn1", "dyn2")}
#: Law numbers as the paper writes them.
NUMBER = {law: i + 1 for i, law in enumerate(LAWS)}


class Claim(dict):
    """One checked conclusion: ``title``, ``paper`` (what the paper says), ``measured`` (what the study
    measured, in words with the numbers), ``verdict`` (``reproduced``, ``partly reproduced`` or
    ``not reproduced``)."""


def cell(records: Sequence[dict], key: str = "rms_error") -> dict:
    """Median, min and max of ``key`` over the runs of a cell that did not diverge, and the diverged count."""
    values = [r[key] for r in records if r.get("diverged_at") is None and r.get(key) is not None]
    diverged = sum(1 for r in records if r.get("diverged_at") is not None)
    if not values:
        return {"median": None, "min": None, "max": None, "diverged": diverged, "runs": len(records)}
    return {"median": float(np.median(values)), "min": float(min(values)), "max": float(max(values)), "diverged": diverged, "runs": len(records)}


def sweep_cell(sweep: dict, law: str, value: float, key: str = "rms_error") -> dict:
    """:func:`cell` of the runs of ``law`` at ``value`` of a sweep (over its seeds)."""
    return cell([r for r in sweep["records"] if r["law"] == law and r["value"] == value], key)


def law_scores(table: dict, key: str = "rms_error") -> dict:
    """Each law's mean over the table's speeds of its cells' medians (infinity if any run diverged, or if the law
    has no cells: no gains met the tuner's constraints)."""
    scores = {}
    for law in LAWS:
        if table["cells"][law] is None:
            scores[law] = math.inf
            continue
        cells = [cell(records, key) for records in table["cells"][law].values()]
        scores[law] = math.inf if any(c["diverged"] or c["median"] is None for c in cells) else float(np.mean([c["median"] for c in cells]))
    return scores


def paper_scores(periods: Sequence[float] = PAPER_PERIODS) -> dict:
    """The paper's Table I as law scores: the mean over ``periods`` (default all three speeds, m)."""
    return {law: float(np.mean([PAPER_TABLE_I[float(p)][i] for p in periods])) for i, law in enumerate(LAWS)}


def paper_order() -> str:
    """The paper's laws by number, best (smallest mean RMS over the speeds) first."""
    return ", ".join(str(NUMBER[law]) for law in ranking(paper_scores()))


def ranking(scores: dict, laws: Sequence[str] = LAWS) -> list:
    """``laws`` ordered best (smallest score) first."""
    return sorted(laws, key=lambda law: (scores[law], NUMBER[law]))


def average_ranks(scores: dict) -> dict:
    """Each law's rank by score (0 the best); laws with equal scores (for example several without a score,
    infinity) share the mean of their places."""
    order = ranking(scores)
    ranks, i = {}, 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and scores[order[j + 1]] == scores[order[i]]:
            j += 1
        for law in order[i : j + 1]:
            ranks[law] = (i + j) / 2.0
        i = j + 1
    return ranks


def spearman(a: dict, b: dict) -> Optional[float]:
    """Spearman's rank correlation of two law scores (1: same order, -1: reversed), ties at their average rank;
    ``None`` when one of them ranks every law alike (nothing to correlate)."""
    ra, rb = average_ranks(a), average_ranks(b)
    x = np.array([ra[law] for law in LAWS])
    y = np.array([rb[law] for law in LAWS])
    x, y = x - x.mean(), y - y.mean()
    denominator = math.sqrt(float(x @ x) * float(y @ y))
    return None if denominator == 0.0 else float(x @ y) / denominator


def rho_text(rho: Optional[float]) -> str:
    """A Spearman correlation as the report writes it."""
    return "undefined (every law tied)" if rho is None else f"{rho:+.2f}"


def _ratio(a: float, b: float) -> Optional[float]:
    """``a / b``, or ``None`` when it is not a finite number."""
    r = a / b if b > 0 else math.nan
    return r if math.isfinite(r) else None


def _mm(x: Optional[float]) -> str:
    return "diverged" if x is None or math.isinf(x) else f"{1e3 * x:.2f} mm"


def _score(table: dict, scores: dict, law: str) -> str:
    """A law's score in words: in mm, or why it has none (a diverged run, or no gains that met the tuner's
    constraints)."""
    if table["cells"][law] is None:
        return "no score: no gains met the tuner's constraints"
    return _mm(scores[law])


def _name(law: str) -> str:
    return f"law {NUMBER[law]} ({law})"


def _exact_model(study: dict) -> Claim:
    table = study["tables"]["ideal"]
    worst = {}
    above = []
    for p in PAPER_PERIODS:
        cells = {law: cell(table["cells"][law][str(p)]) for law in LAWS}
        law = max(LAWS, key=lambda l: math.inf if cells[l]["median"] is None else cells[l]["median"])
        worst[p] = (law, cells[law]["median"])
        above += [(l, p, c["median"]) for l, c in cells.items() if c["median"] is None or c["median"] > 1e-3]
    others = [l for l in LAWS if l not in {a[0] for a in above}]
    other_max = max(cell(table["cells"][l][str(p)])["median"] for l in others for p in PAPER_PERIODS) if others else None
    hydraulic_best = min(v for v in law_scores(study["tables"]["hydraulic"]).values())
    measured = (
        f"With the exact model (condition `ideal`) the largest RMS error is {_mm(worst[8.0][1])} at the slow speed, "
        f"by {_name(worst[8.0][0])}, and {_mm(worst[2.0][1])} at the fast speed, by {_name(worst[2.0][0])}; "
    )
    if above:
        cells_text = ", ".join(f"{_name(l)} at {p:g} s ({_mm(v)})" for l, p, v in above)
        measured += f"the runs above 1 mm are {cells_text}, and the other laws stay below {_mm(other_max)}. "
    else:
        measured += "every law stays below 1 mm at every speed. "
    measured += (
        f"For scale, the best law under `hydraulic` scores {_mm(hydraulic_best)} and the paper measured 10 to 56 mm."
    )
    if not above:
        verdict = "reproduced"
    elif len({a[0] for a in above}) == 1:
        verdict = "reproduced, with one exception"
    else:
        verdict = "partly reproduced"
    return Claim(
        key="exact_model",
        title="With an exact model all laws work equally well",
        paper='"In numerical simulations, all the controllers worked equally well" (Sec. V).',
        measured=measured,
        verdict=verdict,
        exceptions=[a[0] for a in above],
    )


#: The imperfect conditions of the default-gain Table I, and the conditions of the tuned Table I on the default arm.
IMPERFECT = ("hydraulic", "identified-ls", "identified-consistent")
TUNED = ("hydraulic", "identified-consistent", "sarcos")


def _law5_best(tables: dict, names: Sequence[str]) -> Claim:
    parts, ranks = [], {}
    for name in names:
        scores = law_scores(tables[name])
        overall = ranking(scores)
        model_based = ranking(scores, LAWS[2:])
        # A law without a score is not ranked (it is tied last with every other law without one).
        ranks[name] = (None, None) if math.isinf(scores["acc2"]) else (overall.index("acc2") + 1, model_based.index("acc2") + 1)
        rank = "no rank" if ranks[name][0] is None else f"rank {ranks[name][0]} of 8 and {ranks[name][1]} of the 6 model-based laws 3-8"
        parts.append(
            f"`{name}`: law 5 scores {_score(tables[name], scores, 'acc2')}, {rank}; the best is {_name(overall[0])} with "
            f"{_score(tables[name], scores, overall[0])}"
        )
    if all(r[0] == 1 for r in ranks.values()):
        verdict = "reproduced"
    elif all(r[1] == 1 for r in ranks.values()):
        verdict = "partly reproduced: best of the model-based laws, not overall"
    elif any(r[1] == 1 for r in ranks.values()):
        verdict = "partly reproduced: best of the model-based laws under some conditions"
    else:
        verdict = "not reproduced"
    return Claim(
        key="law5_best",
        title="Law 5 (simplified acceleration control without M) is best under model error",
        paper="Law 5 has the smallest RMS error at every speed (10.1, 11.1, 17.7 mm) and was the most promising (Sec. V).",
        measured="; ".join(parts) + ".",
        verdict=verdict,
        ranks={k: list(v) for k, v in ranks.items()},
    )


def _worst(scores: dict) -> list:
    """The laws with the largest score (several when they tie, e.g. without a score)."""
    top = max(scores.values())
    return [law for law in LAWS if scores[law] == top]


def _hsu_hardest(tables: dict, names: Sequence[str]) -> Claim:
    parts, ranks = [], {}
    for name in names:
        scores = law_scores(tables[name])
        order = ranking(scores)
        worst = _worst(scores)
        ranks[name] = ("worst" if worst == ["hsu"] else "tied worst") if "hsu" in worst else order.index("hsu") + 1
        where = ranks[name] if isinstance(ranks[name], str) else f"rank {ranks[name]} of 8"
        parts.append(
            f"`{name}`: Hsu's law scores {_score(tables[name], scores, 'hsu')}, {where}; the worst: "
            + ", ".join(f"{_name(l)} ({_score(tables[name], scores, l)})" for l in worst)
        )
    alone = [n for n, r in ranks.items() if r == "worst"]
    tied = [n for n, r in ranks.items() if r == "tied worst"]
    if len(alone) == len(ranks):
        verdict = "reproduced"
    elif alone or tied:
        verdict = "partly reproduced: worst " + ("only" if alone else "(tied)") + " under " + ", ".join(f"`{n}`" for n in alone + tied)
    else:
        verdict = "not reproduced"
    return Claim(
        key="hsu_hardest",
        title="Hsu's law is the hardest to make work",
        paper="Hsu's law has the largest RMS error at every speed (56 mm) and its null-space term was hard to tune (Sec. V).",
        measured="; ".join(parts) + ".",
        verdict=verdict,
        ranks=ranks,
    )


def _null_space(study: dict) -> Claim:
    """Null-space drift (|Δq| over the measured cycles) of the laws that premultiply by M against their pairs."""
    parts, ratios = [], {}
    for name in ("ideal", "hydraulic", "identified-consistent"):
        table = study["tables"][name]
        drift = {law: float(np.median([cell(table["cells"][law][str(p)], "null_space_drift")["median"] or math.nan for p in PAPER_PERIODS])) for law in LAWS}
        ratios[name] = {f"{a}/{b}": _ratio(drift[a], drift[b]) for a, b in M_PAIRS}
        with_m = ", ".join(f"{_name(l)} {drift[l]:.3f}" for l in M_PREMULTIPLIED)
        without = ", ".join(f"{_name(l)} {drift[l]:.3f}" for l in ("acc2", "dyn1", "khatib"))
        parts.append(f"`{name}`: with M {with_m}; without {without} rad")
    erroneous = [ratios[n] for n in ("hydraulic", "identified-consistent")]
    larger = all(r is not None and r > 3.0 for rs in erroneous for r in rs.values())
    grows = all(None not in (ratios["hydraulic"][k], ratios["ideal"][k]) and ratios["hydraulic"][k] > ratios["ideal"][k] for k in ratios["ideal"])
    if larger and grows:
        verdict = "reproduced"
    elif larger:
        verdict = "reproduced, but present with the exact model too"
    else:
        verdict = "not reproduced"
    return Claim(
        key="null_space",
        title="Premultiplying the null-space term by M gives strange null-space motion",
        paper="Laws 3, 4 and 8 showed strange null-space movement, most likely from an inaccurate M (Sec. V).",
        measured="Median null-space drift |q(end) - q(start)| over the measured cycles (median over speeds): " + "; ".join(parts) + ".",
        verdict=verdict,
        ratios=ratios,
    )


def shape_distortion(distortion: Optional[dict]) -> Optional[float]:
    """The part of a path's distortion (``study._distortion``) that is neither an offset nor a stretch along the
    plane's axes: the shear ``|P_12|`` plus the rotation ``|θ|`` (rad). ``None`` for a diverged run or a mirrored
    path."""
    if distortion is None or distortion["rotation"] is None:
        return None
    return abs(distortion["shear"]) + abs(distortion["rotation"])


#: The shape distortion (:func:`shape_distortion`) below which a path counts as undistorted: a shear of 1 % or a
#: rotation of 0.6 degrees.
VISIBLE_DISTORTION = 0.01


def _torque_skews(groups: dict) -> bool:
    """Whether the torque-based group's figure-8 is visibly distorted, and more than the other groups'."""
    torque = groups["torque"]
    return torque is not None and torque > VISIBLE_DISTORTION and all(groups[o] is None or torque > groups[o] for o in ("velocity", "acceleration"))


def _group_means(values: dict) -> dict:
    """Per group of laws (:data:`GROUPS`), the mean of its laws' values; ``None`` if one of them has none."""
    return {g: (None if any(values[l] is None for l in laws) else float(np.mean([values[l] for l in laws]))) for g, laws in GROUPS.items()}


def _groups_text(name: str, groups: dict) -> str:
    return f"`{name}`: " + ", ".join(f"{g} {'—' if v is None else f'{v:.3f}'}" for g, v in groups.items())


def _skewed_figure8(study: dict) -> Optional[Claim]:
    """The shape distortion of the figure-8 (:func:`shape_distortion`) of each group at the slow speed under the
    figure conditions."""
    parts, groups_by_condition = [], {}
    for name, runs in study["figures"].items():
        if name == "ideal" or "8.0" not in runs:
            continue
        skew = {law: shape_distortion(runs["8.0"][law]["distortion"]) for law in LAWS}
        groups = _group_means(skew)
        groups_by_condition[name] = groups
        parts.append(_groups_text(name, groups))
    if not parts:
        return None
    wins = [_torque_skews(g) for g in groups_by_condition.values()]
    verdict = "reproduced" if all(wins) else ("partly reproduced" if any(wins) else "not reproduced")
    return Claim(
        key="skew",
        title="The torque-based laws skew the figure-8",
        paper='"In torque based control (controllers 6-8), we observed a slightly skewed figure 8 pattern (e.g., see Figure 2 right)" (Sec. V).',
        measured=(
            "Shape distortion of the slow figure-8 (seed 1), mean per group: " + "; ".join(parts) + ". The affine map that best "
            "takes the desired path onto the actual one in the trajectory's plane is split into the offset of the centroids and "
            "A = R(θ) P (a rotation times a symmetric stretch); the shape distortion is the shear |P_12| plus the rotation |θ| "
            "(rad), without the offset and the stretches P_11, P_22 along the plane's axes (each law's parts are below). "
            f"The torque laws count as skewing where their group's distortion is above {VISIBLE_DISTORTION:g} and the other groups'."
        ),
        verdict=verdict,
        groups=groups_by_condition,
    )


def _model_sensitivity(study: dict) -> Optional[Claim]:
    """The paper's conclusion that laws using more of the model are more sensitive to its errors, from the
    model-error sweep: each group's mean growth of the RMS error from the smallest to the largest error."""
    sweep = study["sweeps"].get("model_error")
    if sweep is None or len(sweep["values"]) < 2:
        return None
    lo, hi = sweep["values"][0], sweep["values"][-1]
    growth = {}
    for law in LAWS:
        a, b = sweep_cell(sweep, law, lo)["median"], sweep_cell(sweep, law, hi)["median"]
        growth[law] = None if a is None or b is None else b - a
    groups = {g: math.inf if any(growth[l] is None for l in laws) else float(np.mean([growth[l] for l in laws])) for g, laws in GROUPS.items()}
    text = ", ".join(f"{g} {_mm(v)}" for g, v in groups.items())
    ordered = groups["velocity"] < groups["acceleration"] < groups["torque"]
    verdict = "reproduced" if ordered else ("partly reproduced" if groups["velocity"] < min(groups["acceleration"], groups["torque"]) else "not reproduced")
    return Claim(
        key="model_sensitivity",
        title="Laws that use more of the model are more sensitive to its errors",
        paper='"algorithms that make sophisticated use of the robot model are in general more sensitive to errors in the robot model than simpler algorithms" (Sec. VI).',
        measured=f"Mean growth of the RMS error from model error {lo:g} to {hi:g} (fast figure-8, `{study['settings']['sweep_base']}` otherwise), by group: {text}.",
        verdict=verdict,
        growth=growth,
        groups={g: (None if math.isinf(v) else v) for g, v in groups.items()},
    )


def _noise_sensitivity(study: dict) -> Optional[Claim]:
    """The paper's remark that velocity noise limited the velocity laws, from the sensor-noise sweep: whether at
    the largest swept multiple of the condition's noise some model-based law beats the best velocity law (the
    noise has limited them), and each group's mean factor of growth of the RMS error from the condition's noise
    to that multiple. Reproduced only if both; partly if the velocity laws grow fastest but still win."""
    sweep = study["sweeps"].get("sensor_noise")
    if sweep is None or 1.0 not in sweep["values"] or max(sweep["values"]) <= 1.0:
        return None
    hi = max(sweep["values"])
    factor = {}
    for law in LAWS:
        a, b = sweep_cell(sweep, law, 1.0), sweep_cell(sweep, law, hi)
        factor[law] = None if a["median"] is None else (math.inf if b["median"] is None or b["diverged"] else b["median"] / a["median"])
    groups = {g: math.inf if any(factor[l] is None or math.isinf(factor[l]) for l in laws) else float(np.mean([factor[l] for l in laws])) for g, laws in GROUPS.items()}
    text = ", ".join(f"{g} x{v:.2f}" if math.isfinite(v) else f"{g}: a run diverged" for g, v in groups.items())
    most = max(groups, key=groups.get)
    at_hi = {}
    for law in LAWS:
        c = sweep_cell(sweep, law, hi)
        at_hi[law] = math.inf if c["median"] is None or c["diverged"] else c["median"]
    best_velocity = min(GROUPS["velocity"], key=lambda l: (at_hi[l], NUMBER[l]))
    best_model = min(LAWS[2:], key=lambda l: (at_hi[l], NUMBER[l]))
    beaten = at_hi[best_model] < at_hi[best_velocity]
    all_diverged = math.isinf(at_hi[best_model]) and math.isinf(at_hi[best_velocity])
    if all_diverged:
        verdict = "not measured: every law diverged at the largest noise"
    elif most == "velocity" and beaten:
        verdict = "reproduced"
    elif most == "velocity":
        verdict = f"partly reproduced: the velocity laws grow fastest with noise but remain the best at {hi:g}x"
    else:
        verdict = "not reproduced"
    return Claim(
        key="noise_sensitivity",
        title="Sensor noise limits the velocity laws",
        paper='The velocity laws could not take a higher task gain "due to too high velocity gains and also noise in the velocity measurements" (Sec. V).',
        measured=(
            f"Mean growth factor of the RMS error from the condition's noise to {hi:g} times it (same gains, fast figure-8), by group: {text}. "
            f"At {hi:g} times the noise the best velocity law, {_name(best_velocity)}, scores {_mm(at_hi[best_velocity])} (median over the seeds) "
            f"and the best model-based law, {_name(best_model)}, {_mm(at_hi[best_model])}: "
            + ("every law diverged there." if all_diverged else "the velocity laws " + ("are no longer the best." if beaten else "are still the best."))
        ),
        verdict=verdict,
        factor={k: (None if v is None or math.isinf(v) else v) for k, v in factor.items()},
        at_largest_noise={"noise": hi, "best_velocity": [best_velocity, _finite(at_hi[best_velocity])], "best_model_based": [best_model, _finite(at_hi[best_model])]},
    )


def _finite(x: float) -> Optional[float]:
    return x if math.isfinite(x) else None


def _ordering(tables: dict, names: Sequence[str], periods: Sequence[float] = PAPER_PERIODS) -> Claim:
    """The Spearman correlation of each table's law scores with the paper's at the same ``periods``."""
    paper = paper_scores(periods)
    rhos = {name: spearman(law_scores(tables[name]), paper) for name in names}
    text = ", ".join(f"`{n}` {rho_text(rho)}" for n, rho in rhos.items())
    vel_text = "; ".join(
        f"`{n}` " + ", ".join(f"{NUMBER[l]}) {_score(tables[n], law_scores(tables[n]), l)}" for l in GROUPS["velocity"]) for n in names
    )
    measured_rhos = [r for r in rhos.values() if r is not None]
    if not measured_rhos:
        verdict = "not measured"
    elif len(measured_rhos) == len(rhos) and min(measured_rhos) > 0.7:
        verdict = "reproduced"
    else:
        verdict = "partly reproduced" if max(measured_rhos) > 0.3 else "not reproduced"
    return Claim(
        key="ordering",
        title="The order of the laws in Table I",
        paper=f"Best to worst (mean over the speeds): {paper_order()}; the velocity laws 1-2 measured 18-25 mm.",
        measured=f"Spearman rank correlation of the law scores with the paper's: {text}. The velocity laws score {vel_text}.",
        verdict=verdict,
        rho=rhos,
    )


def _tuned_names(setups: dict) -> list:
    """The setups of the default arm (:data:`TUNED`) that ``setups`` has, in that order."""
    return [n for n in TUNED if n in setups]


def _velocity_gain(study: dict) -> Optional[Claim]:
    """Whether the velocity laws' task gain is what a constraint stops at their tuned optimum (on the default
    arm): the trials that scored better with a higher K_p broke a constraint (the effort budget: chatter from
    amplified noise; the gain margin or divergence: stability), where laws 3-8 are stopped by the end of the K_p
    range or by no constraint."""
    tuned = study.get("tuned", {})
    names = _tuned_names(tuned)
    if not names:
        return None
    parts, velocity, others = [], [], []
    for name in names:
        tuning = tuned[name]["tuning"]
        text = []
        for law in LAWS:
            t = tuning[law]
            if t["gains"] is None:
                text.append(f"{NUMBER[law]} no gains met the constraints")
                continue
            higher = t["higher_kp"]
            stopped = bool(higher["broke"]) and t["on_edge"].get("kp") != "upper"
            (velocity if law in GROUPS["velocity"] else others).append(stopped)
            if t["on_edge"].get("kp") == "upper":
                why = "K_p at the top of its range"
            elif higher["broke"]:
                why = f"{higher['trials']} better trials at a higher K_p broke " + ", ".join(f"{k} ({v})" for k, v in higher["broke"].items())
            else:
                why = "no better trial at a higher K_p broke a constraint"
            text.append(f"{NUMBER[law]} K_p {t['params']['kp']:.3g}: {why}")
        parts.append(f"`{name}`: " + "; ".join(text))
    if not velocity:
        verdict = "not measured: the velocity laws have no tuned gains"
    elif all(velocity) and not any(others):
        verdict = "reproduced"
    elif any(velocity):
        verdict = "partly reproduced" + ("" if not any(others) else ": some model-based laws are stopped by a constraint too")
    else:
        verdict = "not reproduced"
    return Claim(
        key="velocity_gain",
        title="The velocity laws are limited by how high their gain can go",
        paper='"the velocity based controllers could not realize a higher task gain due to too high velocity gains and also noise in the velocity measurements" (Sec. V).',
        measured="At each law's tuned optimum, what stops a higher task gain K_p: " + ". ".join(parts) + ".",
        verdict=verdict,
    )


def _null_space_of(study: dict, kind: str) -> Optional[Claim]:
    """Null-space drift on the held-out seeds of the tuned setups (``kind``: ``tuned`` or ``default`` gains) of
    the laws that premultiply by M against their pairs."""
    tuned = study.get("tuned", {})
    names = _tuned_names(tuned)
    if not names:
        return None
    parts, ratios = [], {}
    for name in names:
        cells = tuned[name][kind]["cells"]
        drift = {}
        for law in LAWS:
            medians = [] if cells[law] is None else [cell(records, "null_space_drift")["median"] for records in cells[law].values()]
            drift[law] = float(np.median(medians)) if medians and None not in medians else None
        ratios[name] = {f"{a}/{b}": (None if None in (drift[a], drift[b]) else _ratio(drift[a], drift[b])) for a, b in M_PAIRS}
        fmt = lambda l: f"{_name(l)} " + ("—" if drift[l] is None else f"{drift[l]:.3f}")  # noqa: E731
        parts.append(f"`{name}`: with M " + ", ".join(fmt(l) for l in M_PREMULTIPLIED) + "; without " + ", ".join(fmt(l) for l in ("acc2", "dyn1", "khatib")) + " rad")
    values = [r for rs in ratios.values() for r in rs.values() if r is not None]
    if not values:
        verdict = "not measured"
    elif len(values) == 2 * len(names) and all(r > 3.0 for r in values):
        verdict = "reproduced"
    else:
        verdict = "partly reproduced" if any(r > 3.0 for r in values) else "not reproduced"
    return Claim(
        key="null_space",
        title="Premultiplying the null-space term by M gives strange null-space motion",
        paper="Laws 3, 4 and 8 showed strange null-space movement, most likely from an inaccurate M (Sec. V).",
        measured=f"Median null-space drift |q(end) - q(start)| at {kind} gains, held-out seeds (median over speeds; the claim needs "
        "laws 4 and 8 above 3 x laws 5 and 7): " + "; ".join(parts) + ".",
        verdict=verdict,
        ratios=ratios,
    )


def _skew_of(study: dict, kind: str) -> Optional[Claim]:
    """The shape distortion (:func:`shape_distortion`) of the slowest figure-8 on the first held-out seed of the
    tuned setups (``kind``: ``tuned`` or ``default`` gains), per group."""
    tuned = study.get("tuned", {})
    names = _tuned_names(tuned)
    if not names:
        return None
    parts, wins = [], []
    for name in names:
        paths = tuned[name]["paths" if kind == "tuned" else "paths_default"]
        skew = {law: None if paths[law] is None else shape_distortion(paths[law]["distortion"]) for law in LAWS}
        groups = _group_means(skew)
        if None not in groups.values():
            wins.append(_torque_skews(groups))
        parts.append(_groups_text(name, groups))
    if not wins:
        verdict = "not measured"
    elif len(wins) == len(names) and all(wins):
        verdict = "reproduced"
    else:
        verdict = "partly reproduced" if any(wins) else "not reproduced"
    return Claim(
        key="skew",
        title="The torque-based laws skew the figure-8",
        paper='"In torque based control (controllers 6-8), we observed a slightly skewed figure 8 pattern" (Sec. V).',
        measured=(
            f"Shape distortion (shear |P_12| plus rotation |θ|, as above) of the slowest figure-8 at {kind} gains, first "
            "held-out seed, mean per group (—: a law of the group has no gains, diverged or mirrored the path; such a "
            "setup does not count): " + "; ".join(parts) + f". The torque laws count as skewing where their group's "
            f"distortion is above {VISIBLE_DISTORTION:g} and the other groups'."
        ),
        verdict=verdict,
    )


def tuned_tables(study: dict, kind: str = "tuned") -> dict:
    """The Table I of each tuned setup on its held-out seeds at ``kind`` (``tuned`` or ``default``) gains."""
    return {key: setup[kind] for key, setup in study.get("tuned", {}).items()}


def check_tuned_claims(study: dict, kind: str = "tuned") -> list:
    """The paper's conclusions checked on the tuned setups of the default arm (:data:`TUNED`), held-out seeds,
    with every law at its own tuned gains (``kind="tuned"``), or at the default gains on the same seeds and
    conditions (``kind="default"``: what tuning alone changes); keys as in :func:`check_claims`, plus
    ``velocity_gain`` at tuned gains."""
    tables = tuned_tables(study, kind)
    names = _tuned_names(tables)
    if not names:
        return []
    claims = [
        _law5_best(tables, names),
        _hsu_hardest(tables, names),
        _skew_of(study, kind),
        _null_space_of(study, kind),
        _velocity_gain(study) if kind == "tuned" else None,
        _ordering(tables, names, study["settings"]["tune_periods"]),
    ]
    return [c for c in claims if c is not None]


def check_claims(study: dict) -> list:
    """Every checked conclusion, in the order the report discusses them."""
    claims = [
        _exact_model(study),
        _law5_best(study["tables"], IMPERFECT),
        _hsu_hardest(study["tables"], IMPERFECT),
        _skewed_figure8(study),
        _null_space(study),
        _model_sensitivity(study),
        _noise_sensitivity(study),
        _ordering(study["tables"], IMPERFECT),
    ]
    return [c for c in claims if c is not None]
