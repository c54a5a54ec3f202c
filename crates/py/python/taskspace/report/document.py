"""The report's Markdown, written from the study's data and the checked claims. Numbers come only from the
study; the paper's Table I is the one table typed in (``study.PAPER_TABLE_I``)."""

from __future__ import annotations

import math
import shlex
from typing import Optional

from ..sim import LAWS, PAPER_PERIODS
from .claims import NUMBER, cell, law_scores, paper_order, ranking, shape_distortion, sweep_cell
from .figures import animated_laws
from .study import PAPER_TABLE_I, TABLE_CONDITIONS

__all__ = ["render"]



def _command(out: str, scale: str) -> str:
    """The command that writes a report into ``out`` (as given to it) at ``scale`` (``--quick`` for the reduced
    study, ``--scale full`` at cluster scale, nothing for the committed report's)."""
    option = {"quick": " --quick", "full": " --scale full"}.get(scale, "")
    return f"python -m taskspace report --out {shlex.quote(out)}{option}"

_SPEEDS = {8.0: "slow (8 s)", 4.0: "medium (4 s)", 2.0: "fast (2 s)"}
_HEADER = "| speed | " + " | ".join(f"{NUMBER[l]}) {l}" for l in LAWS) + " |\n|---|" + "---|" * len(LAWS) + "\n"

def _distortion_text(d: dict) -> str:
    """A path's distortion (``study._distortion``) in words."""
    rotation = "mirrored" if d["rotation"] is None else f"rotation {math.degrees(d['rotation']):+.2f}°"
    return f"offset {_mm(d['offset'], 1)} mm, {rotation}, scales {d['scale'][0]:.3f} and {d['scale'][1]:.3f}, shear {d['shear']:+.3f}"


def _mechanism(study: dict, law: str, condition: str, *, skew: bool = False) -> str:
    """The mechanism runs of ``law`` under ``condition`` as a sentence: their RMS errors (and their paths'
    distortions)."""
    runs = [m for m in study["mechanisms"] if m["law"] == law and m["condition"] == condition]
    parts = []
    for m in runs:
        if m["diverged_at"] is not None:
            parts.append(f"{m['label']} diverged")
        else:
            shape = shape_distortion(m["distortion"])
            extra = f" ({_distortion_text(m['distortion'])}: shape distortion {'—' if shape is None else f'{shape:.3f}'})" if skew else ""
            parts.append(f"{m['label']} {_mm(m['rms_error'])} mm" + extra)
    return f"RMS error under `{condition}` at {runs[0]['period']:g} s per cycle, seed 1: " + ", ".join(parts) + "."


def _distortion_table(study: dict) -> str:
    """Each law's path distortion at the slow speed, per figure condition (seed 1)."""
    head = "| law | offset (mm) | rotation (°) | scale horizontal | scale vertical | shear | shape distortion |\n|---|---|---|---|---|---|---|\n"
    out = []
    for name, runs in study["figures"].items():
        if "8.0" not in runs:
            continue
        rows = ""
        for law in LAWS:
            d = runs["8.0"][law]["distortion"]
            if d is None:
                rows += f"| {NUMBER[law]}) {law} | diverged | | | | | |\n"
                continue
            rotation = "mirrored" if d["rotation"] is None else f"{math.degrees(d['rotation']):+.2f}"
            shape = shape_distortion(d)
            rows += (
                f"| {NUMBER[law]}) {law} | {_mm(d['offset'], 1)} | {rotation} | {d['scale'][0]:.3f} | {d['scale'][1]:.3f} | "
                f"{d['shear']:+.3f} | {'—' if shape is None else f'{shape:.3f}'} |\n"
            )
        out.append(f"Distortion of the slow figure-8 under `{name}`, seed 1 (shape distortion: |shear| + |rotation| in rad):\n\n" + head + rows)
    return "\n".join(out)


def _scores_range(study: dict, condition: str, laws) -> str:
    scores = [v for law, v in law_scores(study["tables"][condition]).items() if law in laws and math.isfinite(v)]
    return f"{_mm(min(scores), 1)} to {_mm(max(scores), 1)} mm" if scores else "no finite score"


def _sweep_range(study: dict, sweep: str, value: float, laws) -> Optional[str]:
    """The range of the medians of ``laws`` at one point of a sweep, or ``None`` if the sweep lacks it."""
    if sweep not in study["sweeps"] or value not in study["sweeps"][sweep]["values"]:
        return None
    medians = [sweep_cell(study["sweeps"][sweep], law, value)["median"] for law in laws]
    medians = [m for m in medians if m is not None]
    return f"{_mm(min(medians), 1)} to {_mm(max(medians), 1)} mm" if medians else None


def _gain_ratio(study: dict) -> str:
    """The range of K_qd,i / M_ii over the joints (1/s)."""
    kqd = study["setup"]["gains"]["kqd"]
    ratios = [k / m for k, m in zip(kqd, study["setup"]["mass_matrix_diagonal_at_rest"])]
    return f"{min(ratios):.0f} to {max(ratios):.0f}"


def _friction_sentence(study: dict) -> str:
    exact = _sweep_range(study, "model_error", 0.0, LAWS[2:])
    frictionless = _sweep_range(study, "friction", 0.0, LAWS[2:])
    parts = []
    if exact:
        parts.append(f"with the exact model (model error 0) laws 3-8 still score {exact}")
    if frictionless:
        parts.append(f"without friction (friction 0, 20 % model error) {frictionless}")
    if not parts:
        return ""
    return " In the sweeps at the fast speed, " + "; ".join(parts) + ": the joint friction that no law models is a torque error of this kind too."


def _rate_sentence(study: dict) -> str:
    """The velocity laws at the slowest swept control rate against the base condition's."""
    if "control_rate" not in study["sweeps"]:
        return ""
    rates = study["sweeps"]["control_rate"]["values"]
    base = study["setup"]["conditions"][study["settings"]["sweep_base"]]["control_rate_hz"]
    slow, at_base = _sweep_range(study, "control_rate", min(rates), LAWS[:2]), _sweep_range(study, "control_rate", base, LAWS[:2])
    if slow is None or at_base is None or min(rates) == base:
        return ""
    return (
        f" A slow servo hurts them too, through the numerical differentiation of q̇_r in (12): at {min(rates):g} Hz "
        f"laws 1-2 score {slow}, at {base:g} Hz {at_base} (control-rate sweep)."
    )


def _noise_sentence(study: dict) -> str:
    """The velocity and the model-based laws at the condition's noise and at the largest swept multiple."""
    sweep = study["sweeps"].get("sensor_noise")
    if sweep is None or 1.0 not in sweep["values"] or max(sweep["values"]) <= 1.0:
        return ""
    hi = max(sweep["values"])
    ranges = [_sweep_range(study, "sensor_noise", v, laws) for laws in (LAWS[:2], LAWS[2:]) for v in (1.0, hi)]
    if None in ranges:
        return ""
    return (
        f" In the sensor-noise sweep laws 1-2 score {ranges[0]} at the condition's noise and {ranges[1]} at {hi:g} "
        f"times it, laws 3-8 {ranges[2]} and {ranges[3]}: how far the noise limits the velocity laws is how close "
        "their error comes to the others', not only how fast it grows."
    )


def _skew_cause(study: dict) -> str:
    """What the Khatib mechanism runs say about the cause of the skew: whether the exact model removes the shape
    distortion, and which run removes the offset."""
    runs = {m["label"]: m for m in study["mechanisms"] if m["law"] == "khatib"}
    base, exact = runs.get("Khatib's law under `hydraulic`"), runs.get("with the exact model")
    base_shape, exact_shape = (shape_distortion(m["distortion"]) if m else None for m in (base, exact))
    if base_shape is None or exact_shape is None:
        return ""
    if exact_shape < 0.5 * base_shape:
        text = "The shape distortion goes with the model error, as the paper presumed."
    else:
        text = "The exact model does not remove the shape distortion, so this simulation does not support the paper's explanation."
    offset = base["distortion"]["offset"]
    variants = [m for label, m in runs.items() if m is not base and m["distortion"] is not None]
    shrinks = [m for m in variants if m["distortion"]["offset"] < 0.5 * offset]
    if shrinks:
        text += " The offset of the path shrinks " + " and ".join(f"{m['label']} ({_mm(offset, 1)} to {_mm(m['distortion']['offset'], 1)} mm)" for m in shrinks) + "."
    elif variants:
        text += " No variant halves the offset of the path."
    return text


def _why(key: str, study: dict) -> str:
    """Why a conclusion comes out as it does here: the mechanism, with the runs that test it."""
    if key == "exact_model":
        return (
            "With the exact model, laws 3, 4, 6, 7 and 8 make the task acceleration equal its reference exactly "
            "(the controllers crate tests this to 1e-12), and laws 1 and 2 servo the joints around an exact inverse "
            "kinematics; what remains is the discretisation of the 500 Hz controller. Law 5 differs by "
            "construction: its null-space torque (I - J†J)(-K_qd q̇ - α∇g) is not dynamically consistent and "
            "reaches the task through J M⁻¹ (I - J†J) ξ₂, the interference term of (42), which grows with the "
            "joint velocities and so with the speed. Switching that torque off removes the error: "
            + _mechanism(study, "acc2", "ideal")
            + " The paper expected this interference and found it insignificant on the real robot, where errors of "
            "centimetres hide it."
        )
    if key == "law5_best":
        return (
            "The model-based laws 3-8 see the inertial error through M and h, scaled by the task gains (K_p = 100, "
            "K_d = 20 for every law): a torque error d leaves a task error of about J M⁻¹ d / K_p. Laws 4 and 5 use "
            "M in the task term M J†(ẍ_r - J̇q̇) only (law 4 also in its null-space term); laws 6-8 invert M in "
            "M̄ = (J M⁻¹ Jᵀ)⁻¹ and J̄, so its error changes both the task force and the decoupling. The velocity "
            "laws close the loop differently. Law 2's stiffness against a torque error is about K_p K_qd, against "
            "K_p M for laws 3-8, and with SL's joint gains K_qd / M_ii is " + _gain_ratio(study) + " 1/s on this arm "
            "(M at the rest posture). " + _mechanism(study, "vel", "hydraulic") + " Law 1 also integrates: q_r "
            "moves until K_qp (q_r - q) cancels a steady torque error, the same integration that winds it up "
            "against the obstacle (Contact and windup)."
            + _friction_sentence(study)
            + " On the real arm "
            "the velocity laws were limited by how high the task gain could go before velocity noise and the "
            "hydraulics made them unstable (Sec. V); the sensitivity sweeps show how much of that the simulated "
            "noise, valve and control rate reproduce."
        )
    if key == "hsu_hardest":
        return (
            "Hsu's law premultiplies its null-space acceleration by M and needs J̇† (analytic here; the paper "
            "differentiated numerically and suffered the noise). With the least-squares model, whose M is not "
            "positive definite along the figure-8 (see Identification), the null-space term is what breaks it: "
            + _mechanism(study, "hsu", "identified-ls")
            + " With a consistent or a perturbed model, M stays positive definite and the law is one model-based law among others."
        )
    if key == "skew":
        return (
            "In theory, laws 6-8 compute the task force with the model's task-space inertia M̄ = (J M⁻¹ Jᵀ)⁻¹, and "
            "the true hand accelerates by J M_true⁻¹ Jᵀ M̄ times what was asked: not the identity when M is wrong, "
            "so a force meant for one direction of the plane also moves the hand along the other. That is the "
            "paper's presumed cause (\"due to inaccuracies of the estimated inertia matrix\"). Switching the "
            "imperfections off one at a time tests it: "
            + _mechanism(study, "khatib", "hydraulic", skew=True)
            + " "
            + _skew_cause(study)
            + "\n\n"
            + _distortion_table(study)
        )
    if key == "null_space":
        return (
            "Laws 3, 4 and 8 command their null-space behaviour through M: M (I - J†J) ξ in the acceleration laws, "
            "M N ξ in law 8. An error in M, in particular in its off-diagonal coupling, turns the posture gradient "
            "and the joint damping into motion of other joints, and since the task does not see the null space "
            "nothing corrects it: the posture wanders from cycle to cycle. Laws 5 and 7 apply the same null-space "
            "terms without M, and Khatib's law projects a torque. The posture plots show the motion over time."
        )
    if key == "noise_sensitivity":
        return (
            "The velocity laws put the measured q and q̇ straight into a stiff joint servo, K_qp (q_r - q) + "
            "K_qd (q̇_r - q̇) (law 2 has the damping only), and (12) differentiates q̇_r, computed from the noisy "
            "measured position, numerically: the noise is amplified by 1/Δt. The model-based laws see the noise "
            "through the task gains and M." + _noise_sentence(study) + _rate_sentence(study)
        )
    if key == "model_sensitivity":
        return (
            "The sweep varies only the controller's inertial model error; the hydraulic plant, friction and noise "
            "stay. The curves per law are in the sensitivity figure."
        )
    if key == "ordering":
        return (
            "Under `hydraulic` the model-based laws 3-8 score "
            + _scores_range(study, "hydraulic", LAWS[2:])
            + ", the size of the paper's errors (10 to 56 mm), but the order differs. The simulator reproduces "
            "the imperfections it models (inertial errors, a first-order valve, friction, white sensor noise, a "
            "discrete controller) and not the ones it does not (the real pressure dynamics, valve nonlinearity, "
            "stiction, sensor offsets, and the gains the paper does not report). Under the modelled imperfections "
            "the velocity laws score " + _scores_range(study, "hydraulic", LAWS[:2]) + ", which the paper did not "
            "find on its robot. The gains are one set for all laws (`Gains::default`), not tuned for any of them."
        )
    raise KeyError(key)


def _mm(x: Optional[float], digits: int = 2) -> str:
    return "—" if x is None else f"{1e3 * x:.{digits}f}"


def _cell_text(c: dict, digits: int = 2) -> str:
    if c["median"] is None:
        return f"diverged ({c['diverged']}/{c['runs']})"
    text = _mm(c["median"], digits)
    if c["runs"] > 1 and c["max"] - c["min"] > 0.5 * 10 ** -(digits + 3):
        text += f" [{_mm(c['min'], digits)}–{_mm(c['max'], digits)}]"
    if c["diverged"]:
        text += f", {c['diverged']}/{c['runs']} diverged"
    return text


def _paper_table() -> str:
    rows = "".join(f"| {_SPEEDS[p]} | " + " | ".join(f"{1e3 * v:.1f}" for v in PAPER_TABLE_I[p]) + " |\n" for p in PAPER_PERIODS)
    return _HEADER + rows


def _condition_table(table: dict, digits: int) -> str:
    rows = ""
    for p in PAPER_PERIODS:
        rows += f"| {_SPEEDS[p]} | " + " | ".join(_cell_text(cell(table["cells"][law][str(p)]), digits) for law in LAWS) + " |\n"
    return _HEADER + rows


def _ranking_line(name: str, table: dict) -> str:
    scores = law_scores(table)
    order = ranking(scores)
    return f"Ranking under `{name}` (mean over the speeds of the medians), best first: " + ", ".join(f"{NUMBER[l]}" for l in order) + "."


_LIMIT_UNITS = {"position": "rad", "velocity": "rad/s", "torque": "N m"}


def _limits_text(tables: dict) -> str:
    """Which Table I runs went beyond a joint limit: per condition, law and speed the longest time beyond each
    limit and the worst excess over the seeds (``taskspace_sim::limits``)."""
    parts = []
    for name in TABLE_CONDITIONS:
        cells = tables[name]["cells"]
        found = []
        recorded = True
        for law in LAWS:
            for period in PAPER_PERIODS:
                records = cells[law][str(period)]
                if any(r.get("position_limit_time") is None for r in records):
                    recorded = False
                    continue
                over = []
                for kind, unit in _LIMIT_UNITS.items():
                    time = max(r[f"{kind}_limit_time"] for r in records)
                    excess = max(r[f"{kind}_limit_excess"] for r in records)
                    if time > 0.0 or excess > 0.0:
                        over.append(f"{kind} {time:.2f} s, {excess:.3g} {unit}")
                if over:
                    found.append(f"{NUMBER[law]}) {law} at {_SPEEDS[period]}: " + ", ".join(over))
        if not recorded:
            parts.append(f"`{name}`: not recorded in this study's data")
        elif found:
            parts.append(f"`{name}`: " + "; ".join(found))
        else:
            parts.append(f"`{name}`: every run within the position, velocity and effort limits")
    return ("Joint limits over the whole run (longest time beyond, worst excess, over the seeds): "
            + ". ".join(parts) + ".\n")


def _friction_text(p: dict) -> str:
    """The plant's friction: the scale of the URDF's, and the floor from the joint limits if there is one."""
    floor = p.get("friction_floor")
    if p["friction_scale"] == 0.0 or floor is None:
        return f"{p['friction_scale']:g} x URDF"
    return (f"{p['friction_scale']:g} x URDF, at least Coulomb {100 * floor['coulomb']:g} % of the effort limit and viscous "
            f"{100 * floor['viscous']:g} % of effort / velocity limit")


def _settings_rows(c: dict) -> list:
    model = c["controller_model"]
    if model["kind"] == "perturbed":
        model_text = f"perturbed by up to {100 * model['magnitude']:g} % (mass, COM, inertia; consistent)"
    elif model["kind"] == "identified":
        model_text = f"identified, {model['estimator']} (nominal error {100 * model['identification']['nominal_error']:g} %, {model['identification']['data']['duration']:g} s of data)"
    else:
        model_text = model["kind"]
    p, s = c["plant"], c["sensors"]
    return [
        model_text,
        f"{1e3 * p['valve_time_constant']:g} ms",
        _friction_text(p),
        f"{s['q_noise_std']:g} rad, {s['v_noise_std']:g} rad/s",
        f"{c['control_rate_hz']:g} Hz",
        f"{p['integrator']} at {p['rate_hz']:g} Hz",
        c["engine"],
    ]


def _settings_table(conditions: dict) -> str:
    head = "| condition | controller's model | valve lag | friction | noise q, q̇ | control | plant | engine |\n|---|---|---|---|---|---|---|---|\n"
    return head + "".join(f"| `{name}` | " + " | ".join(_settings_rows(c)) + " |\n" for name, c in conditions.items())


def _sweep_table(sweep: dict, name: str) -> str:
    scale, unit = (1e3, " ms") if name == "valve_lag" else (1.0, "")
    head = "| value | " + " | ".join(f"{NUMBER[l]}) {l}" for l in LAWS) + " |\n|---|" + "---|" * len(LAWS) + "\n"
    rows = ""
    for v in sweep["values"]:
        cells = [sweep_cell(sweep, law, v) for law in LAWS]
        rows += f"| {v * scale:g}{unit} | " + " | ".join(_cell_text(c) for c in cells) + " |\n"
    return head + rows


def _first_divergences(study: dict) -> list:
    """Per sweep and law, the first swept value at which a run diverged."""
    out = []
    for name, sweep in study["sweeps"].items():
        for law in LAWS:
            for v in sweep["values"]:
                c = sweep_cell(sweep, law, v)
                if c["diverged"]:
                    out.append((name, law, v, c["diverged"], c["runs"]))
                    break
    return out


def _null_space_table(study: dict) -> str:
    names = [n for n in TABLE_CONDITIONS]
    head = "| law | " + " | ".join(f"drift `{n}` (rad)" for n in names) + " |\n|---|" + "---|" * len(names) + "\n"
    rows = ""
    for law in LAWS:
        vals = []
        for n in names:
            c = cell(study["tables"][n]["cells"][law]["4.0"], "null_space_drift")
            vals.append("diverged" if c["median"] is None else f"{c['median']:.4f}")
        rows += f"| {NUMBER[law]}) {law} | " + " | ".join(vals) + " |\n"
    return head + rows


def _posture_table(study: dict) -> str:
    names = list(study["figures"])
    head = "| law | " + " | ".join(f"RMS |q - q_rest| `{n}`, 8 s (rad)" for n in names) + " |\n|---|" + "---|" * len(names) + "\n"
    rows = ""
    for law in LAWS:
        vals = [study["figures"][n]["8.0"][law]["posture_rms"] for n in names]
        rows += f"| {NUMBER[law]}) {law} | " + " | ".join("diverged" if v is None else f"{v:.3f}" for v in vals) + " |\n"
    return head + rows


def _contact_table(scenario: dict) -> str:
    """The contact metrics of a scenario's runs (``taskspace_sim::contact``), and under the table what a word in
    it means. Without an obstacle (the push) there is no contact-force column: the push acts at the link's centre
    of mass, not through a contact, and the contact force is the hand's against the obstacle only. A run the
    disturbance never reached reads "no contact" where a number would describe a disturbance, and a recovery of
    zero (the error already below 5 mm when the disturbance ended, and staying there) "none needed"."""
    obstacle = scenario["condition"].get("obstacle") is not None
    columns = ["RMS error (mm)", *(["peak contact force (N)"] if obstacle else []), "peak torque (N m)", "recovery (s)", "windup max abs(q_r - q) (rad)", "diverged"]
    head = "| law | " + " | ".join(columns) + " |\n|---|" + "---|" * len(columns) + "\n"
    rows = ""
    notes = set()
    for law in LAWS:
        r = scenario["runs"][law]
        c = r.get("contact") or {}
        fmt = lambda v, f: "—" if v is None else format(v, f)  # noqa: E731
        diverged = "—" if r["diverged_at"] is None else f"at {r['diverged_at']:.2f} s: {r['divergence']}"
        untouched = bool(c) and not c.get("disturbed", True)
        recovery = c.get("recovery_time")
        if untouched:
            recovery_text = "no contact"
        elif recovery is None:
            recovery_text = "never" if r["diverged_at"] is not None or c else "—"
        elif recovery == 0.0:
            recovery_text = "none needed"
            notes.add("none needed")
        else:
            recovery_text = f"{recovery:.3f}"
        cells = [_mm(r["rms_error"])]
        if obstacle:
            cells.append("no contact" if untouched else fmt(c.get("peak_contact_force"), ".1f"))
        cells += [fmt(c.get("peak_torque"), ".1f"), recovery_text, fmt(c.get("windup"), ".3f"), diverged]
        notes.update(["no contact"] if untouched else [])
        rows += f"| {NUMBER[law]}) {law} | " + " | ".join(cells) + " |\n"
    text = []
    if not obstacle:
        push = scenario["condition"]["push"]
        text.append(
            f"No obstacle here: the push is a force on the centre of mass of `{push['link']}`, not a contact, so there "
            f"is no contact force to show; the recovery counts from the end of the push ({push['start'] + push['duration']:g} s)."
        )
    if "no contact" in notes:
        text.append(
            "No contact: the hand never touched the obstacle, so the run was not disturbed and has no contact force "
            "or recovery; its other numbers are those of an undisturbed run."
        )
    if "none needed" in notes:
        text.append("None needed: the error was already below 5 mm when the disturbance ended, and stayed there.")
    return head + rows + ("\n" + " ".join(text) + "\n" if text else "")


def _contact_text(study: dict) -> str:
    obstacle = study["contact"]["obstacle"]
    o = obstacle["condition"]["obstacle"]
    diverged = [l for l in LAWS if obstacle["runs"][l]["diverged_at"] is not None]
    touched = [l for l in LAWS if l not in diverged and obstacle["runs"][l].get("contact", {}).get("disturbed", True)]
    untouched = [l for l in LAWS if l not in diverged and l not in touched]
    recovered = [obstacle["runs"][l]["contact"]["recovery_time"] for l in touched if obstacle["runs"][l].get("contact")]
    recovered = [r for r in recovered if r is not None]
    text = (
        f"A rigid box (half extents {o['half_extents']} m, centre {o['offset']} m from the hand's rest position) blocks "
        f"the hand on the right lobe of "
        f"the {study['settings']['contact_period']:g} s figure-8 until {o['release_time']:g} s, then moves away "
        f"(`contact` condition: exact model, no noise, rapier for the contact). "
    )
    if diverged:
        text += "Diverged: " + ", ".join(f"{NUMBER[l]}) {l} at {obstacle['runs'][l]['diverged_at']:.2f} s" for l in diverged) + ". "
    if "vel-int" in diverged:
        w = obstacle["runs"]["vel-int"]["contact"]["windup"]
        text += (
            f"Law 1 integrates its reference posture q_r from the commanded velocity while the arm cannot move, so q_r "
            f"runs away from q (windup {w:.2f} rad) and the stiff joint servo K_qp (q_r - q) pushes ever harder: "
            "the drawback the paper names for joint velocity integration. "
        )
    if untouched:
        text += "Never touched the obstacle: " + ", ".join(f"{NUMBER[l]}) {l}" for l in untouched) + ". "
    if recovered:
        text += f"The other laws press with a bounded force and recover tracking within {min(recovered):.2f}-{max(recovered):.2f} s of the release. "
    p = study["settings"]["push"]
    text += f"The push scenario applies {p['force']} N to `{p['link']}` for {p['duration']:g} s at {p['start']:g} s, with no obstacle."
    return text


def _identification(summary: dict) -> str:
    head = "| estimate | held-out torque RMS (N m) | base parameter error | inertial parameter error | inconsistent bodies | min eigenvalue of M on the figure-8 | share of figure-8 postures with M not PD |\n|---|---|---|---|---|---|---|\n"
    rows = ""
    for e, bad in zip(summary["evaluations"], summary["inconsistent_bodies"]):
        rows += (
            f"| {e['name']} | {e['torque_rms']:.4f} | {e['base_parameter_error']:.4f} | {e['inertial_parameter_error']:.4f} | {bad} | "
            f"{e['mass_matrix_min_eigenvalue']:.3e} | {e['non_positive_definite_fraction']:.2f} |\n"
        )
    c = summary["config"]
    text = (
        f"Seed {c['seed']}: {summary['base_parameters']} base parameters of {summary['parameters']}; the excitation "
        f"(best of {len(summary['candidate_condition_numbers'])} Fourier trajectories) has condition number "
        f"{summary['condition_number']:.1f}, the held-out one {summary['validation_condition_number']:.1f}; "
        f"{summary['training_samples']} training and {summary['held_out_samples']} held-out samples, torque noise "
        f"{c['data']['torque_noise_std']:g} N m. M is checked along the {summary['figure8_period']:g} s figure-8.\n\n"
    )
    return text + head + rows


def _list(values) -> str:
    return ", ".join(f"{v:g}" for v in values)


def _seeds(values) -> str:
    """``seed 1`` or ``seeds 1, 2``."""
    return ("seed " if len(values) == 1 else "seeds ") + _list(values)


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.1f} min"


def _best(study: dict, laws) -> dict:
    """Per imperfect condition, the law of ``laws`` with the smallest score, and the score."""
    out = {}
    for name in TABLE_CONDITIONS[1:]:
        scores = law_scores(study["tables"][name])
        law = ranking(scores, laws)[0]
        out[name] = (law, scores[law])
    return out


def _answer(study: dict) -> str:
    """The paper's question answered from the numbers: the best law per imperfect condition, whether it
    survives the obstacle, and the best model-based law."""
    def sentence(best: dict) -> str:
        laws = {law for law, _ in best.values()}
        if len(laws) == 1:
            law = laws.pop()
            return f"law {NUMBER[law]} ({law}) under all three (" + ", ".join(f"{_mm(v, 2)}" for _l, v in best.values()) + " mm)"
        return ", ".join(f"law {NUMBER[l]} ({l}) under `{n}` ({_mm(v, 2)} mm)" for n, (l, v) in best.items())

    quoted = [f"`{n}`" for n in TABLE_CONDITIONS[1:]]
    names = ", ".join(quoted[:-1]) + " and " + quoted[-1]
    text = f"**The answer in this simulation.** Under {names}, the smallest error is that of {sentence(_best(study, LAWS))}. "
    diverged = [l for l in LAWS if study["contact"]["obstacle"]["runs"][l]["diverged_at"] is not None]
    if diverged:
        survivors = [l for l in LAWS if l not in diverged]
        text += (
            "Against the obstacle " + ", ".join(f"law {NUMBER[l]} ({l})" for l in diverged) + " diverged; the best of the "
            f"laws that survive it is {sentence(_best(study, survivors))}. "
        )
    text += (
        f"Of the model-based laws 3-8, the best is {sentence(_best(study, LAWS[2:]))}. This holds for the imperfections "
        "the simulator models and one set of gains for all laws; the [Discussion](#discussion) says why, and where "
        "it departs from the paper's robot.\n\n"
    )
    return text


def _tuned_settings(s: dict) -> str:
    """The settings of the fair comparison: setups, tuning budget and seeds, the maps' values."""
    if not s.get("tuned_setups"):
        return ""
    setups = ", ".join(f"{robot} `{name}`" for robot, name in s["tuned_setups"])
    maps = "; ".join(f"{m['name']}: {m['x']['name']} {list(m['x']['values'])} x {m['y']['name']} {list(m['y']['values'])}" for m in s["maps"])
    return (
        f"- Tuned Table I: {setups}; {s['tune_trials']} trials per law (optimiser seed {s['tune_seed']}), training seeds "
        f"{_list(s['tune_train_seeds'])}, held-out seeds {_list(s['tune_heldout_seeds'])}, speeds {_list(s['tune_periods'])} s.\n"
        f"- Regime maps over `{s['maps'][0]['base'] if s['maps'] else ''}`: {maps}; {s['map_trials']} trials per law and cell, "
        f"training seeds {_list(s['map_train_seeds'])}, held-out seeds {_list(s['map_heldout_seeds'])}, {s['map_period']:g} s per cycle.\n"
    )


def render(study: dict, claims: list, figures: dict, *, scale: str, out: str, tuned_claims: dict = None) -> str:
    """The whole report as Markdown (figures linked relative to the report); ``out`` is the report's directory
    as given to the command and ``scale`` the study's size (``committed``, ``quick``, ``full``), which the report
    names as the command that made it. ``tuned_claims``: the conclusions checked on the tuned setups' held-out
    runs, ``{"default": [...], "tuned": [...]}`` (:func:`.claims.check_tuned_claims`)."""
    tuned_claims = tuned_claims or {"default": [], "tuned": []}
    # Imported here: document_tuned writes its tables with this module's formatting helpers.
    from .document_tuned import arms_section, maps_section, tuned_answer, tuned_section

    quick = scale == "quick"
    s = study["settings"]
    setup = study["setup"]
    robot = setup["robot"]
    timing = study["timing"]
    g = setup["gains"]
    traj = setup["trajectory"]
    command = _command(out, scale)
    out = []
    w = out.append
    w("# Which redundancy-resolution law on an imperfect arm? Nakanishi et al. (2005) in simulation\n\n")
    w(
        f"Generated by `{command}` (taskspace {study['machine']['taskspace']}, Python "
        f"{study['machine']['python']}) in {_duration(timing['total'])} of experiments on {study['machine']['cpus']} CPUs. "
        "Every number below is computed from the runs this command makes, with the settings stated in "
        "[Settings](#settings); `data/study.json` holds them all, with every condition's complete configuration. "
        "The only typed-in numbers are the paper's Table I.\n\n"
    )
    if quick:
        w("> This is the reduced study of the test suite (one seed, two points per sweep, a shorter identification); its numbers are not the committed report's.\n\n")
    w(
        "The question is the paper's: which redundancy-resolution law should one use on a real, imperfectly modelled "
        "arm, and why? The eight laws of the paper track a figure-8 with the simulated 7-DOF hydraulic arm under "
        "conditions from ideal to identified models, and each of the paper's conclusions is checked against the numbers.\n\n"
    )
    at = {kind: {c["key"]: c["verdict"] for c in tuned_claims[kind]} for kind in ("default", "tuned")}
    verdict = lambda v: "—" if v is None else f"**{v}**"  # noqa: E731
    w(
        "## Summary\n\n| the paper's conclusion | Table I conditions, default gains | tuned setups, default gains | "
        "tuned setups, each law at its tuned gains |\n|---|---|---|---|\n"
    )
    keys = [c["key"] for c in claims] + [c["key"] for c in tuned_claims["tuned"] if c["key"] not in {d["key"] for d in claims}]
    titles = {c["key"]: c["title"] for c in [*claims, *tuned_claims["tuned"]]}
    first = {c["key"]: c["verdict"] for c in claims}
    for key in keys:
        w(f"| {titles[key]} | {verdict(first.get(key))} | {verdict(at['default'].get(key))} | {verdict(at['tuned'].get(key))} |\n")
    if tuned_claims["tuned"]:
        w(
            "\nThe first column is the default-gain Table I (seeds "
            f"{_list(s['table_seeds'])}, each identifying again); the other two are the tuned setups of the default arm "
            "(`hydraulic`, `identified-consistent`, `sarcos`) on their held-out seeds, at the default and at the tuned "
            "gains, so that the last two columns differ by the tuning alone.\n"
        )
    w("\n" + _answer(study) + tuned_answer(study))
    w("The evidence for each verdict is in the [Discussion](#discussion).\n\n")

    w("## Setup\n\n")
    w(
        f"- **Robot**: the bundled `{robot['name']}` ({robot['dof']} DOF, moving mass {robot['moving_mass']:.2f} kg), "
        f"task point `{robot['task_frame']}`, rest posture {robot['rest']} rad.\n"
        f"- **Task**: a figure-8 of {2 * traj['half_width']:g} m x {2 * traj['half_height']:g} m in the vertical plane facing the base, around "
        f"the hand's rest position at {', '.join(_SPEEDS[p] for p in setup['periods'])} per cycle. The phase rate ramps up "
        f"over the first period; the RMS error is over the {traj['cycles']} whole cycles after it.\n"
        f"- **Gains** (one set for every law, `Gains::default`): K_p = {g['kp']:g}, K_d = {g['kd']:g}, α = {g['alpha']:g}, "
        f"K_qd = {g['kqd']}, K_qp = {g['kqp']}, K_N = {g['kn']}, K_w = {g['kw']}, q_rest = {g['q_rest']}; "
        f"Hsu's J̇† {g['hsu_pinv_rate']}; regularisation {g['regularization']}.\n"
        f"- **Conditions** of Table I (seed 1 shown; every seed's is in `data/study.json`):\n\n"
    )
    w(_settings_table(setup["conditions"]))
    w(
        f"\n{_seeds(s['table_seeds']).capitalize()}: each seed draws its own model error (or, for the identified conditions, its own "
        "identification: nominal model, excitation and noise) and its own sensor noise. `ideal` depends on no seed.\n\n"
    )

    w("## Table I\n\nRMS task error in mm. The paper's, measured on the Sarcos Master Arm:\n\n")
    w(_paper_table())
    for name in TABLE_CONDITIONS:
        digits = 3 if name == "ideal" else 2
        w(f"\nSimulated, condition `{name}`: median over seeds [min–max]\n\n")
        w(_condition_table(study["tables"][name], digits))
        w("\n" + _ranking_line(name, study["tables"][name]) + "\n")
    w("\n" + _limits_text(study["tables"]))
    w(f"\nThe paper's ranking (same scoring), best first: {paper_order()}.\n\n![Table I]({'figures/' + figures['table']})\n\n")

    if study.get("tuned"):
        w(tuned_section(study, tuned_claims["tuned"]) + arms_section(study))
    if study.get("maps"):
        w(maps_section(study, figures))
    w("## Figures 2 and 3\n\n")
    w("The paper's Figs. 2 and 3 show the end-point paths of the slow and the fast figure-8 on the real robot; here the same plots from the simulation (seed 1), grouped like the paper's panels.\n\n")
    for name in s["figure_conditions"]:
        w(f"![Fig. 2, {name}](figures/{figures['fig2_' + name]})\n\n![Fig. 3, {name}](figures/{figures['fig3_' + name]})\n\n")
        w(f"![Task error, {name}](figures/{figures['error_' + name]})\n\n")
    animated = animated_laws(study)
    w(
        f"The arm itself on the fast figure-8 (2 s per cycle, condition `{animated[0][2]}`, seed 1), one animation per "
        "group, of the group's law with the smallest error in that run (`python -m taskspace animate` makes these "
        "for any run or MCAP log):\n\n"
    )
    for k, (title, law, _condition) in enumerate(animated, 1):
        w(f"![{title}: {law}](figures/{figures[f'animation_{k}']})\n\n")

    w("## Discussion\n\n")
    for c in claims:
        w(f"### {c['title']}\n\n- **Paper**: {c['paper']}\n- **Measured**: {c['measured']}\n- **Verdict**: {c['verdict']}.\n\n{_why(c['key'], study)}\n\n")
    w(
        "### What this does not show\n\n"
        "The simulator's imperfections are the ones it models, each documented and swept below. The conditions "
        "`ideal` to `identified-consistent` drive the joints through a first-order valve; `sarcos` (in the tuned "
        "Table I) through the hydraulic servo model (valve spool, chamber pressures, a P torque servo), which is "
        "still a model of that arm, not the arm. The paper does not report its gains; this section's verdicts use "
        "one shared gain set, and the tuned Table I above gives each law its own. So the simulated order of the "
        "laws is evidence about those modelled imperfections, not a prediction of the real arm.\n\n"
    )

    w("## Sensitivity\n\n")
    w(
        f"Each sweep varies one setting of `{s['sweep_base']}` at the {s['sweep_period']:g} s figure-8, over "
        f"{_seeds(s['sweep_seeds'])}: the inertial model error, the valve time constant, the sensor noise (q and q̇ noise "
        "together, as a multiple of the condition's), the control rate (the plant stays at 2 kHz), and the joint "
        "friction that no controller models (as a multiple of the URDF's). "
        "Cells: median RMS error in mm [min–max over seeds].\n\n"
    )
    w(f"![Sensitivity](figures/{figures['sweeps']})\n\n")
    for name, sweep in study["sweeps"].items():
        w(f"**{sweep['label']}**\n\n{_sweep_table(sweep, name)}\n")
    div = _first_divergences(study)
    if div:
        w("First divergences: " + "; ".join(f"{NUMBER[l]}) {l} at {name.replace('_', ' ')} {v:g} ({bad}/{n} seeds)" for name, l, v, bad, n in div) + ".\n\n")
    else:
        w("No run of the sweeps diverged.\n\n")

    w("## Null-space motion\n\nNull-space drift |q(end) - q(start)| over the measured cycles at the medium speed (median over seeds), and the RMS distance of the posture from q_rest over the slow run:\n\n")
    w(_null_space_table(study) + "\n" + _posture_table(study) + "\n")
    for name in s["figure_conditions"]:
        w(f"![Posture, {name}](figures/{figures['posture_' + name]})\n\n")

    w("## Contact and windup\n\n" + _contact_text(study) + "\n\n**Obstacle**\n\n" + _contact_table(study["contact"]["obstacle"]))
    w("\n**Push**\n\n" + _contact_table(study["contact"]["push"]) + "\n")
    w("Recovery is the time after the disturbance ends (the obstacle starts to retreat, or the push ends) until the error stays below 5 mm.\n\n")
    w(f"![Obstacle](figures/{figures['contact_obstacle']})\n\n![Push](figures/{figures['contact_push']})\n\n")

    w("## Identification\n\nThe identified conditions take their model from the simulated identification of the paper's Section IV: least squares on the base parameters, or the physically consistent log-Cholesky estimate.\n\n")
    w(_identification(study["identification"]) + "\n")

    w("## Settings\n\n")
    w(
        f"- Study: table seeds {_list(s['table_seeds'])}, sweep seeds {_list(s['sweep_seeds'])}, sweeps over `{s['sweep_base']}` at "
        f"{s['sweep_period']:g} s, figure conditions {list(s['figure_conditions'])}, contact period {s['contact_period']:g} s, "
        f"identification overrides {s['identification'] or 'none'}.\n"
        "- Swept values: " + "; ".join(f"{a['name']} {list(a['values'])}" for a in s["sweeps"]) + ".\n"
        + _tuned_settings(s)
        + "- Everything else is the library's default: the conditions above, the gains, the figure-8.\n"
        "- Files: `data/study.json` (all settings and metrics), `data/table_i.csv`, `data/sensitivity.csv` and "
        "`data/tuned_table_i.csv` (one row per run), `data/maps.csv` (one row per map cell and law).\n"
        "- Time of each stage: " + ", ".join(f"{k} {_duration(v)}" for k, v in timing.items() if k != "total") + f"; total {_duration(timing['total'])}.\n\n"
        f"Regenerate with `{command}` after `pip install '.[all]'`.\n"
    )
    return "".join(out)
