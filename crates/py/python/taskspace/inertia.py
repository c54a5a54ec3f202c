"""The rigid-body inertias of an arm's twin from its own log (issue 19, item 2): every body's inertial parameters,
fitted jointly with each joint's friction by the estimators of ``crates/sim/src/identification`` (least squares on
the base parameters, and the physically consistent log-Cholesky estimate with the nominal model as its prior),
with block-bootstrap standard errors; and the twin's URDF with them (:func:`inertia_urdf`)::

    import taskspace as ts
    from taskspace.inertia import identify_inertia, inertia_urdf

    arm = ts.Robot.bundled("panda")
    est = identify_inertia(log, arm)
    est.bodies[3].mass                              # Estimate(value=..., std_error=..., determined=..., reason=...)
    twin_model = est.model(arm)                     # the nominal kinematics with the identified bodies
    urdf = inertia_urdf(arm.model.urdf, twin_model)  # Model.from_urdf_string(urdf) is twin_model to round-off

**The fit.** The joints receive ``τ = Y(q, q̇, q̈) π`` (``crates/dynamics/src/regressor.rs``): ``π`` is ten
parameters per body (``m``, ``m c``, the inertia about the joint frame's origin; a body is the link a movable joint
moves with every link fixed to it), then each joint's viscous ``b`` and Coulomb ``f_c`` in the plant's basis
``tanh(q̇ / v_s)``. The log goes through the conventions of :mod:`taskspace.twin`: ``q̇``, ``q̈`` and the delivered
torque from one Savitzky-Golay smoother (so both sides of the equation see the same filter), the positions taken as
measurements ``delay_samples`` old, samples where some joint is beyond the model's limits (where the plant's limit
spring acts) left out, and standard errors from a bootstrap over contiguous blocks of the log (each block's normal
equations are formed once; every replicate re-solves both estimators on its weighted sum, the consistent one started
from the whole log's estimate). The friction coefficients fitted with the inertias are smoothed over the inertial
fit's longer window, which biases the nonlinear Coulomb term (on 12 s of the default arm, 3-9 % low):
:func:`taskspace.twin.identify_twin` refits the friction at its own window on the identified model's residual.

**Which estimate the twin uses: the consistent one.** Every body it gives has a positive semidefinite pseudo-inertia
(positive mass, inertia, triangle inequalities), so the twin's ``M(q)`` is positive definite and its URDF loads.
Least squares fits the same base parameters without that constraint and may give a body that no URDF (and no
simulator) accepts; it is reported next to it (:attr:`InertiaEstimate.least_squares`). The consistent estimate is
pulled towards the prior (the nominal model) only along what the log leaves free.

**What the log determines.** Joint torques determine only the *base parameters*, combinations of the ``π`` that
``BaseParameters::find`` (QR with column pivoting of the regressor at random states) finds for the arm's
kinematics; the rest of each body (the first joint's mass, say) changes no torque on any log, and the consistent
estimate takes it from the prior. So:

- :attr:`InertiaEstimate.base`: each inertial base parameter's least-squares value and standard error (the friction
  coefficients it is fitted with are in :attr:`InertiaEstimate.parameters`; the twin's friction, with its own
  checks of what the log determines, is :func:`taskspace.twin.identify_friction`'s). It is determined when its
  standard error is under :data:`MAX_RELATIVE_STD_ERROR` of its natural size (the prior's: per body ``m``, ``m ρ``
  for a first moment, ``m ρ²`` for an inertia, ``ρ`` the nominal body's radius of gyration; for a combination the
  root sum of squares of its coefficients times those); a log that does not excite it (the arm too still, a joint
  that does not move) leaves it undetermined, with a :class:`~taskspace.twin.TwinWarning`.
- :attr:`InertiaEstimate.bodies`: each body's mass, centre of mass and inertia about it, of the consistent
  estimate, with its bootstrap standard errors. A number is determined only when every parameter it is made of is
  a base parameter by itself (enters the torques in no combination) and is determined; the others are the
  consistent estimate's split of the base parameters, which leans on the prior: the twin's numbers, not
  measurements, marked ``determined=False`` with the reason. On a serial arm that is most of them (the first
  body's mass changes no joint torque, and the others' enter combined with their neighbours'), whatever the log: a
  property of the arm, so it gets no warning of its own; what a log fails to excite is in the base parameters'.
- :attr:`InertiaEstimate.residual_rms`: the RMS torque the nominal model (without friction), the least-squares and
  the consistent estimate leave on the log: what the identification improved.

**With the delay.** :func:`identify_inertia_and_delay` finds the delay and the inertias each on the other (what
:func:`taskspace.twin.identify_twin` runs); a log :func:`too_short` for the smoother and the bootstrap keeps the
nominal inertias. On 8 s of the bundled arms with bodies 10-25 % off the nominal ones (``crates/py/tests/
test_inertia.py``) the consistent estimate's M(q) is within 0.1 % (default arm), 0.07 % (Panda) and 0.7 % (iiwa) of
the truth's where the log went, against the nominal model's 15 %, 14 % and 11 %.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import _native
from .logs import JointLog
from .twin import (
    DEFAULT_COULOMB_SMOOTHING,
    Estimate,
    TwinWarning,
    _blocks,
    _bootstrap_counts,
    _check_smoothing,
    _checked_log,
    _model_of,
    _sample_period,
    _savitzky_golay,
    _window_samples,
    identify_delay,
)

__all__ = [
    "BodyInertiaEstimate",
    "InertiaEstimate",
    "MAX_RELATIVE_STD_ERROR",
    "identify_inertia",
    "identify_inertia_and_delay",
    "inertia_urdf",
    "too_short",
    "with_inertial_uncertainty",
]

#: A base parameter is determined when its bootstrap standard error is below this fraction of its natural size.
MAX_RELATIVE_STD_ERROR = 0.1
#: The smoother's window of the inertial fit (s), see :func:`identify_inertia`.
DEFAULT_WINDOW = 0.12
#: At most this many rounds of delay-then-inertias in :func:`identify_inertia_and_delay`.
MAX_ALIGNMENT_ROUNDS = 4
#: The names of a body's ten parameters, in the regressor's order.
PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")
#: The components of the inertia about the centre of mass in :attr:`BodyInertiaEstimate.inertia`.
INERTIA_COMPONENTS = ("xx", "xy", "xz", "yy", "yz", "zz")


@dataclass(frozen=True)
class BodyInertiaEstimate:
    """One body of the consistent estimate: the one ``joint`` moves, carried by the URDF ``link`` (the joint's child,
    into which the links fixed to it are merged). ``mass`` (kg), ``com`` the centre of mass (3 estimates, m, in the
    link's frame) and ``inertia`` about it (6 estimates, kg m², link axes, in :data:`INERTIA_COMPONENTS` order)."""

    joint: str
    link: str
    mass: Estimate
    com: tuple
    inertia: tuple


@dataclass(frozen=True)
class InertiaEstimate:
    """What :func:`identify_inertia` identified (module documentation). ``parameters`` (12 n) is the consistent
    estimate (ten per body, then the viscous and the Coulomb coefficients it was fitted with), ``least_squares`` the
    least-squares one (``None`` when the log does not excite every base parameter), ``friction_std_error`` (2 n) the
    bootstrap standard errors of its friction coefficients (which the inertias' uncertainty is in); ``base_names``
    name the inertial base parameters by their leading column (``"<joint> Izz + ..."`` for a combination) in the
    order of ``base``."""

    joint_names: tuple
    parameters: tuple
    least_squares: Optional[tuple]
    bodies: tuple
    base_names: tuple
    base: tuple
    friction_std_error: tuple
    residual_rms: dict
    coulomb_smoothing: float
    delay_samples: int
    samples: int

    @property
    def excited(self) -> int:
        """How many inertial base parameters the log determines."""
        return sum(e.determined for e in self.base)

    def model(self, robot, estimator: str = "consistent"):
        """The :class:`taskspace.Model` of ``robot`` (the nominal one the estimate was made with) with the bodies of
        the ``"consistent"`` (default) or the ``"least-squares"`` estimate: a computed model (no URDF text; write
        one with :func:`inertia_urdf`)."""
        if estimator == "consistent":
            parameters = self.parameters
        elif estimator == "least-squares":
            if self.least_squares is None:
                raise _native.TaskspaceError("InertiaEstimate.model: the log gave no least-squares estimate")
            parameters = self.least_squares
        else:
            raise _native.TaskspaceError(f"InertiaEstimate.model: estimator must be 'consistent' or 'least-squares', got {estimator!r}")
        model = _model_of(robot)
        if tuple(model.joint_names) != self.joint_names:
            raise _native.TaskspaceError(
                f"InertiaEstimate.model: the estimate is of the joints {list(self.joint_names)}, the robot's are {model.joint_names}"
            )
        return _native.model_with_inertial_parameters(model, np.array(parameters, float))


def identify_inertia(
    log: JointLog,
    robot,
    *,
    delay_samples: int = 0,
    coulomb_smoothing: float = DEFAULT_COULOMB_SMOOTHING,
    window: float = DEFAULT_WINDOW,
    prior_weight: float = 1e-4,
    replicates: int = 200,
    seed: int = 0,
) -> InertiaEstimate:
    """Every body's inertial parameters with each joint's friction from ``log`` (its delivered torque ``tau``), with
    ``robot``'s nominal model (a :class:`taskspace.Robot` or :class:`taskspace.Model`) as the kinematics and the
    consistent estimate's prior (weight ``prior_weight``, ``ConsistentConfig``'s). ``delay_samples``: the positions
    are measurements that many samples old (:func:`taskspace.twin.identify_delay`); ``window``: the smoother's
    length (s), longer than friction's 0.04 s because the accelerations carry the sensors' noise into every
    inertial column (on a log of the default arm under the ``hydraulic`` sensors, 0.04 s leave its M(q) 6 % off the
    truth, 0.08 s 0.3 %, 0.12 s 0.2 %; the excitation's 2.5 Hz pass the quartic's 0.12 s unharmed);
    ``coulomb_smoothing``: the plant's ``v_s`` (rad/s). See the module documentation for what is
    reported and when it is determined."""
    model = _model_of(robot)
    _checked_log(log, model)
    log.require("tau", "the inertias cannot be identified (they are fitted to the delivered torque)")
    _check_smoothing(coulomb_smoothing)
    dt = _sample_period(log)
    width = _window_samples(window, dt, order=4)
    q, v, a = (_savitzky_golay(log.q, width, 4, k, dt) for k in (0, 1, 2))
    tau = _savitzky_golay(log.tau, width, 4, 0, dt)
    d = int(delay_samples)
    if abs(d) >= len(q) // 2:
        raise ValueError(f"identify_inertia: delay_samples {d} leaves too little of the {len(log.t)}-sample log")
    rows = np.arange(max(d, 0), len(q) - max(-d, 0))
    q, v, a, tau = q[rows], v[rows], a[rows], tau[rows - d]
    lower, upper = np.asarray(model.lower_limits), np.asarray(model.upper_limits)
    inside = np.all((q >= lower) & (q <= upper), axis=1)
    q, v, a, tau = (np.ascontiguousarray(x[inside]) for x in (q, v, a, tau))
    blocks = _blocks(len(q), width)
    draws = _bootstrap_counts(int(blocks.max()) + 1, replicates, seed)
    fit = _native.identify_inertial_parameters(
        model, q, v, a, tau, coulomb_width=coulomb_smoothing, prior_weight=prior_weight, blocks=blocks, draws=draws, seed=seed
    )
    n = model.nv
    names = [f"{joint} {p}" for joint in model.joint_names for p in PARAMETER_NAMES]
    names += [f"{joint} viscous" for joint in model.joint_names] + [f"{joint} Coulomb" for joint in model.joint_names]
    base_names, base, determined_alone = _base_estimates(fit, names)
    bodies = tuple(_body(model, b, fit, determined_alone) for b in range(n))

    def rms(parameters, inertial_model):
        if parameters is None:
            return None
        p = np.asarray(parameters)
        predicted = _native.rnea(inertial_model, q, v, a) + p[10 * n : 11 * n] * v + p[11 * n :] * np.tanh(v / coulomb_smoothing)
        return float(np.sqrt(np.mean((tau - predicted) ** 2)))

    residual_rms = {
        "nominal": float(np.sqrt(np.mean((tau - _native.rnea(model, q, v, a)) ** 2))),
        "least_squares": rms(fit["least_squares"], fit["least_squares_model"]),
        "consistent": rms(fit["consistent"], fit["consistent_model"]),
    }
    undetermined_base = [name for name, e in zip(base_names, base) if not e.determined]
    if undetermined_base:
        listed = ", ".join(undetermined_base[:4]) + (", ..." if len(undetermined_base) > 4 else "")
        warnings.warn(
            f"{log.source}: inertia: the log does not determine {len(undetermined_base)} of the {len(base)} base "
            f"parameters ({listed}; {base[base_names.index(undetermined_base[0])].reason}): the twin keeps the "
            "prior's (the nominal model's) values along what the log does not excite",
            TwinWarning,
            stacklevel=2,
        )
    tupled = lambda x: None if x is None else tuple(float(y) for y in x)  # noqa: E731
    return InertiaEstimate(
        joint_names=tuple(model.joint_names),
        parameters=tupled(fit["consistent"]),
        least_squares=tupled(fit["least_squares"]),
        bodies=bodies,
        base_names=tuple(base_names),
        base=tuple(base),
        friction_std_error=tuple(float(x) for x in np.std(np.asarray(fit["consistent_replicates"])[:, 10 * n :], axis=0, ddof=1)),
        residual_rms=residual_rms,
        coulomb_smoothing=float(coulomb_smoothing),
        delay_samples=d,
        samples=int(len(q)),
    )


def identify_inertia_and_delay(
    log: JointLog,
    robot,
    *,
    max_lag: int = 10,
    coulomb_smoothing: float = DEFAULT_COULOMB_SMOOTHING,
    replicates: int = 200,
    seed: int = 0,
) -> tuple:
    """``(InertiaEstimate, DelayEstimate)``, each found on the other (``(None, the delay on the nominal model)`` for a
    log :func:`too_short` for the inertias): the delay (:func:`taskspace.twin.identify_delay`)
    compares the torque the motion needs with the one delivered, so an inertial error of the model shifts it (on
    the default arm with bodies 10-25 % off, the nominal model's lag is 3 samples where the true one is 2, chosen
    by half the replicates), and the inertias need the motion aligned with the torques. So: the delay on the nominal
    model; the inertias at its lag; the delay on the identified model; again until the lag stays (at most
    :data:`MAX_ALIGNMENT_ROUNDS` rounds). The inertias returned are fitted at the delay's lag when it is determined
    and at 0 otherwise, as :func:`taskspace.twin.identify_friction` is by :func:`taskspace.twin.identify_twin`; only
    the last delay's and inertias' warnings are issued."""
    model = _model_of(robot)
    _checked_log(log, model)
    options = dict(coulomb_smoothing=coulomb_smoothing, seed=seed)
    if too_short(log, max_lag):
        return None, identify_delay(log, model, max_lag=max_lag, replicates=replicates, **options)

    def quietly(f, *args, **kwargs):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", TwinWarning)
            result = f(*args, **kwargs)
        return result, [w for w in caught if issubclass(w.category, TwinWarning)]

    delay, delay_warnings = quietly(identify_delay, log, model, max_lag=max_lag, replicates=replicates, **options)
    lag = None
    for _ in range(MAX_ALIGNMENT_ROUNDS):
        if delay.samples == lag:
            break
        lag = delay.samples
        # The bootstrap of the intermediate fits is not needed: only their model is.
        aligned, _ = quietly(identify_inertia, log, model, delay_samples=lag, replicates=2, **options)
        delay, delay_warnings = quietly(identify_delay, log, aligned.model(model), max_lag=max_lag, replicates=replicates, **options)
    final = delay.samples if delay.determined else 0
    inertia, inertia_warnings = quietly(identify_inertia, log, model, delay_samples=final, replicates=replicates, **options)
    for w in delay_warnings + inertia_warnings:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return inertia, delay


def too_short(log: JointLog, max_lag: int = 0, window: float = DEFAULT_WINDOW) -> str:
    """Why ``log`` is too short for :func:`identify_inertia` with delays up to ``max_lag`` samples (its smoother over
    ``window`` s, and the bootstrap's 8 blocks of two windows), or ``""``."""
    width = _window_samples(window, _sample_period(log), order=4)
    needed = 17 * width + int(max_lag)
    if len(log.t) >= needed:
        return ""
    return (
        f"{log.source}: inertia: the log's {len(log.t)} samples are too few for the inertias (at least {needed}: "
        f"{window:g} s smoothing windows and 8 bootstrap blocks of two): the twin keeps the nominal inertias"
    )


def with_inertial_uncertainty(friction, inertia: InertiaEstimate):
    """``friction`` (a :class:`taskspace.twin.FrictionEstimate` fitted on the residual of ``inertia``'s model) with
    each determined coefficient's standard error at least the joint fit's (:attr:`InertiaEstimate.friction_std_error`):
    the fit on a fixed model leaves out the uncertainty of the inertias it subtracts, the joint fit's bootstrap has
    it (on 12 s of the default arm, 1.5-4 times larger)."""
    n = len(friction.joints)
    joints = []
    for i, j in enumerate(friction.joints):
        widened = {}
        for attr, se in (("viscous", inertia.friction_std_error[i]), ("coulomb", inertia.friction_std_error[n + i])):
            e = getattr(j, attr)
            widened[attr] = dataclasses.replace(e, std_error=max(e.std_error, se)) if e.determined else e
        joints.append(dataclasses.replace(j, **widened))
    return dataclasses.replace(friction, joints=tuple(joints))


def _base_estimates(fit: dict, names: list):
    """The inertial base parameters' names and least-squares estimates, and for each of the 12 n parameters whether
    it is a determined base parameter by itself (``None``) or why not (the reason)."""
    independent, dependent = fit["base_independent"], fit["base_dependent"]
    k = np.asarray(fit["base_combination"])
    p = len(independent) + len(dependent)
    # Base parameter j is the linear functional c_j · π: 1 at its independent column, K[j] at the dependent ones.
    functionals = np.zeros((len(independent), p))
    functionals[np.arange(len(independent)), independent] = 1.0
    functionals[:, dependent] = k
    sizes = np.sqrt(((functionals * np.asarray(fit["scales"])) ** 2).sum(axis=1))
    ls, replicates = fit["least_squares"], fit["least_squares_replicates"]
    failed = int(np.count_nonzero(np.any(~np.isfinite(replicates), axis=1)))
    base_names, base = [], []
    why_not = ["not a base parameter"] * p
    inertial = 10 * (p // 12)
    for j, column in enumerate(independent):
        if column >= inertial:
            continue  # a friction coefficient
        combined = np.any(k[j] != 0.0)
        name = names[column] + (" + ..." if combined else "")
        if ls is None:
            why = f"the log does not excite every base parameter ({fit['least_squares_error']})"
            estimate = Estimate.undetermined(math.nan, why)
        elif failed:
            why = f"least squares fails on {failed} of {len(replicates)} bootstrap replicates: the excitation is too local"
            estimate = Estimate.undetermined(functionals[j] @ ls, why)
        else:
            value = float(functionals[j] @ ls)
            se = float(np.std(replicates @ functionals[j], ddof=1))
            if se <= MAX_RELATIVE_STD_ERROR * sizes[j]:
                estimate = Estimate(value, se)
            else:
                why = f"the log does not excite {name}: its standard error {se:.3g} is {se / sizes[j]:.0%} of its size {sizes[j]:.3g}"
                estimate = Estimate.undetermined(value, why)
        base_names.append(name)
        base.append(estimate)
        if combined:
            why_not[column] = f"{names[column]} enters the torques only in a combination with other parameters"
        else:
            why_not[column] = None if estimate.determined else estimate.reason
    for column in dependent:
        why_not[column] = f"{names[column]} enters the torques only in a combination with other parameters"
    return base_names, base, why_not


def _body_numbers(p: np.ndarray):
    """Mass, centre of mass (3) and the inertia about it (6, :data:`INERTIA_COMPONENTS`) of ten parameters (rows)."""
    m, h = p[..., 0], p[..., 1:4]
    c = h / m[..., None]
    hh = (h * h).sum(axis=-1)
    # I_c = Ī - (|h|² I₃ - h hᵀ) / m
    shift = lambda i, j: ((hh if i == j else 0.0) - h[..., i] * h[..., j]) / m  # noqa: E731
    pairs = ((0, 0, 4), (0, 1, 5), (0, 2, 6), (1, 1, 7), (1, 2, 8), (2, 2, 9))
    inertia = np.stack([p[..., col] - shift(i, j) for i, j, col in pairs], axis=-1)
    return m, c, inertia


def _body(model, b: int, fit: dict, why_not: list) -> BodyInertiaEstimate:
    """Body ``b`` of the consistent estimate with bootstrap standard errors; a number is determined when every
    parameter it is made of is a determined base parameter by itself (``why_not`` is ``None`` for it)."""
    joint = model.joints[b]
    cols = slice(10 * b, 10 * b + 10)
    value = _body_numbers(np.asarray(fit["consistent"])[cols])
    spread = [np.std(x, axis=0, ddof=1) for x in _body_numbers(np.asarray(fit["consistent_replicates"])[:, cols])]
    reasons = why_not[10 * b : 10 * b + 10]

    def estimate(v, se, made_of):
        why = next((reasons[i] for i in made_of if reasons[i] is not None), None)
        return Estimate(float(v), float(se)) if why is None else Estimate.undetermined(v, f"{joint.name}: {why}")

    # c = h / m ; I_c,ij = Ī_ij - (|h|² δ_ij - h_i h_j) / m
    mass = estimate(value[0], spread[0], (0,))
    com = tuple(estimate(value[1][i], spread[1][i], (0, 1 + i)) for i in range(3))
    inertia = tuple(estimate(value[2][k], spread[2][k], (0, 1, 2, 3, col)) for k, col in enumerate(range(4, 10)))
    return BodyInertiaEstimate(joint.name, joint.child_link, mass, com, inertia)


def inertia_urdf(urdf: str, model) -> str:
    """The URDF text ``urdf`` with the bodies of ``model`` (the same robot, e.g. :meth:`InertiaEstimate.model`):
    each movable joint's child link gets its body's ``<inertial>`` (mass, centre of mass, inertia about it in the
    link's axes, written with ``repr`` so they read back exactly), and the links fixed to a moving body lose theirs
    (the model merged them into the body, so the body's inertial already holds them). Links on the fixed base,
    visuals, collisions, joints and everything else are kept, so ``Model.from_urdf_string`` of the result has
    ``model``'s ``M(q)`` and inverse dynamics to round-off. Composes with :func:`taskspace.recommend.friction_urdf`."""
    nominal = _native.Model.from_urdf_string(urdf)
    if list(nominal.joint_names) != list(model.joint_names) or list(nominal.frame_names) != list(model.frame_names):
        raise _native.TaskspaceError(
            f"inertia_urdf: the model's joints {list(model.joint_names)} and links are not the URDF's "
            f"({list(nominal.joint_names)}): the bodies belong to another robot"
        )
    root = ET.fromstring(urdf, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True)))
    links = {link.get("name"): link for link in root.findall("link")}
    carriers = {j.child_link for j in model.joints}
    for frame in model.frames:
        link = links[frame.name]
        old = link.find("inertial")
        if frame.joint is None:
            continue
        if frame.name not in carriers:
            if old is not None:
                link.remove(old)
            continue
        joint = model.joints[frame.joint]
        inertial = ET.Element("inertial")
        inertial.text, inertial.tail = (old.text, old.tail) if old is not None else (None, None)
        ET.SubElement(inertial, "origin", xyz=" ".join(repr(float(x)) for x in joint.com), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=repr(float(joint.mass)))
        i = np.asarray(joint.inertia)
        ET.SubElement(
            inertial,
            "inertia",
            **{f"i{a}{b}": repr(float(i[r, c])) for a, b, r, c in (("x", "x", 0, 0), ("x", "y", 0, 1), ("x", "z", 0, 2), ("y", "y", 1, 1), ("y", "z", 1, 2), ("z", "z", 2, 2))},
        )
        if old is not None:
            link.insert(list(link).index(old), inertial)
            link.remove(old)
        else:
            link.insert(0, inertial)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"
