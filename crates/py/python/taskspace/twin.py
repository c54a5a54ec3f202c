"""The twin of an arm from its own log: joint friction, the actuator's lag, the sensors' noise and the sensing
delay, each with its own estimator and uncertainty, and the rigid-body inertias (:mod:`taskspace.inertia`) (issue
19, item 2).

Every estimator takes a :class:`taskspace.logs.JointLog` and the arm's nominal model (a :class:`taskspace.Robot`
or :class:`taskspace.Model`); :func:`identify_twin` runs them all and returns a :class:`TwinEstimate`, which turns
into the simulator's configuration (:meth:`TwinEstimate.condition_overrides`, the field names of the condition's
``plant`` and ``sensors`` JSON, and :meth:`TwinEstimate.joint_friction` per joint)::

    import taskspace as ts
    from taskspace.logs import read_log
    from taskspace.twin import identify_twin

    arm = ts.Robot.bundled("panda")
    twin = identify_twin(read_log("arm.mcap", robot=arm), arm)
    twin.actuator.time_constant          # Estimate(value=..., std_error=..., determined=True, reason='')
    ts.condition("hydraulic", **twin.condition_overrides())

What the simulator models, and what each estimator fits (crates/sim/src: ``plant.rs``, ``actuator/``, ``sensor/``):

========================  ===============================================================  ==========================
part                      model                                                            estimator
========================  ===============================================================  ==========================
friction (per joint)      ``τ - RNEA(q, q̇, q̈) = b q̇ + f_c tanh(q̇ / v_s)``                 :func:`identify_friction`
actuator                  ``τ[k+1] = c[k] + (τ[k] - c[k]) e^{-dt/T_v}``, ``c = sat(τ_cmd)``  :func:`identify_actuator`
hydraulic actuator        the servo of ``sarcos`` (spool, pressures, torque loop of design     :func:`identify_hydraulic`
                          bandwidth ``f_b``), replayed against the logged command and motion
sensors                   ``q_m = q + n_q`` (``n_q ~ N(0, σ_q²)``), quantised by an ADC;     :func:`identify_sensors`
                          ``v_m = q̇ + n_v``, or filtered differences of ``q_m``
delay                     the logged ``q`` is the measurement ``delay_periods`` samples old  :func:`identify_delay`
========================  ===============================================================  ==========================

Conventions shared by the estimators:

- The log must be sampled uniformly (the smoother, the actuator's recursion and the delay count samples); its
  sample period is the control period, so a delay is in control periods (``sensors.delay_periods``).
- Derivatives of ``q`` come from a Savitzky-Golay smoother (a local polynomial fit over a sliding window,
  zero-phase), which drops half a window at each end of the log.
- **Uncertainties are standard errors from a bootstrap over contiguous blocks of the log** (Künsch's moving-block
  idea with non-overlapping blocks): the log is cut into blocks longer than the smoother's window, blocks are
  drawn with replacement and the estimate recomputed, ``replicates`` times with a fixed ``seed``. The residuals of
  smoothed signals are correlated over a window, which the least-squares covariance would ignore (it would
  understate the errors); the bootstrap keeps that correlation inside each block.
- A parameter the log cannot determine (a joint that barely moves, a velocity that never changes sign, a command
  that never changes, an arm too still to see a delay) is an :class:`Estimate` with ``determined=False``, an
  infinite ``std_error``, the ``reason``, and a :class:`TwinWarning`; never a confident number. A signal the log
  lacks is an error from :meth:`JointLog.require` that names what cannot be done.
- The log's ``q`` and ``v`` must be what the sensors delivered (as a real arm's controller logs them), not a
  simulation's truth: :meth:`JointLog.from_run` and taskspace's MCAP logs give the measured ones
  (``q_measured``, ``v_measured`` of a run), as does a loop that logs :meth:`taskspace.Plant.measure`.
- :func:`identify_twin` identifies the inertias (:func:`taskspace.inertia.identify_inertia`, every body jointly with
  each joint's friction, the log aligned by the delay, and the delay on the identified model) and then the friction
  on the residual of the identified model, so that an inertial error of the nominal model does not end up in the
  friction. :func:`identify_friction` by itself fits the residual of whatever model it is given (the nominal one,
  if that is what it gets).
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping, Optional, Sequence

import numpy as np

from . import _native
from .logs import JointLog
from .sim import _condition

if TYPE_CHECKING:
    from .inertia import InertiaEstimate

__all__ = [
    "ActuatorEstimate",
    "DelayEstimate",
    "Estimate",
    "FrictionEstimate",
    "HydraulicEstimate",
    "JointFrictionEstimate",
    "SensorEstimate",
    "TwinEstimate",
    "TwinWarning",
    "identify_actuator",
    "identify_delay",
    "identify_friction",
    "identify_hydraulic",
    "identify_sensors",
    "identify_twin",
]

#: The plant's default width ``v_s`` of the smooth Coulomb sign ``tanh(v / v_s)`` (rad/s), ``PlantConfig``'s.
DEFAULT_COULOMB_SMOOTHING = 0.05
#: A joint "moves" at a sample where its speed is above this many ``v_s`` (``tanh(2) = 0.96``: Coulomb friction is
#: then nearly its full value, so the sample separates it from the viscous part).
MOVING_SPEED_IN_SMOOTHING_WIDTHS = 2.0
#: A joint that moves at fewer samples than this fraction of the log (or 20 samples) barely moves: no friction.
MIN_MOVING_FRACTION = 0.05
#: A velocity that goes either way at fewer samples than this fraction (or 10 samples) never changes sign: the
#: Coulomb term is then a constant on the log, not separable from a constant torque (a gravity or sensor offset).
MIN_EACH_DIRECTION_FRACTION = 0.02
#: Above this relative one-step misfit the actuator is not a first-order lag (the simulator's own valve leaves 1e-12,
#: the hydraulic servo of ``sarcos`` 0.8): its T_v is only an equivalent, with a warning.
MAX_FIRST_ORDER_MISFIT = 0.05
#: The design bandwidths (Hz, ``HydraulicConfig.torque_bandwidth_hz``) among which :func:`identify_hydraulic` searches,
#: log-spaced 8 % apart; a bandwidth the servo's design refuses (beyond what its spool and sampling allow) drops out.
HYDRAULIC_BANDWIDTHS_HZ = tuple(float(f) for f in np.geomspace(5.0, 150.0, 45))
#: The smoothing windows (s) of the logged motion among which :func:`identify_hydraulic` keeps the one that replays best.
HYDRAULIC_SMOOTHING_WINDOWS = (0.04, 0.08, 0.16, 0.32)
#: Above this replay misfit (the RMS of the replayed minus the logged torque over the RMS of the command minus the
#: logged torque, what an ideal torque source leaves) the twin's actuator does not reproduce its log. The
#: simulator's own servo, replayed from its noisy, delayed, smoothed log at its bandwidth, leaves 0.05-0.06.
MAX_REPLAY_MISFIT = 0.2
#: The delay is determined when at least this fraction of the bootstrap replicates pick the same lag.
MIN_DELAY_AGREEMENT = 0.9
#: Residual of the filtered-difference equation of the velocity, relative to the velocity's changes, below which the
#: logged velocity is taken to be differenced from the logged positions (round-off of the simulator's own is 1e-12).
DIFFERENCED_VELOCITY_TOLERANCE = 1e-6
#: A sample lies on an ADC's lattice when it is within this fraction of the quantum of a level.
ADC_LATTICE_TOLERANCE = 1e-4


class TwinWarning(UserWarning):
    """A parameter of the twin that the log could not determine (see :attr:`Estimate.reason`)."""


@dataclass(frozen=True)
class Estimate:
    """One identified number: ``value`` with its bootstrap ``std_error``; ``determined=False`` (with ``reason`` and
    an infinite ``std_error``) when the log cannot determine it, and ``value`` is then only the fit's number."""

    value: float
    std_error: float
    determined: bool = True
    reason: str = ""

    @staticmethod
    def undetermined(value: float, reason: str) -> "Estimate":
        """The fit's ``value`` of a parameter the log cannot determine, for ``reason``."""
        return Estimate(float(value), math.inf, False, reason)


@dataclass(frozen=True)
class JointFrictionEstimate:
    """One joint's friction ``b q̇ + f_c tanh(q̇ / v_s)``: ``viscous`` b (N m s/rad), ``coulomb`` f_c (N m), from
    ``samples`` samples, and the RMS of what the fit leaves of the residual torque (N m)."""

    joint: str
    viscous: Estimate
    coulomb: Estimate
    samples: int
    rms_misfit: float


@dataclass(frozen=True)
class FrictionEstimate:
    """Every joint's friction (:func:`identify_friction`), with the ``coulomb_smoothing`` v_s it assumed and the
    ``delay_samples`` by which it aligned the logged motion with the torques."""

    joints: tuple
    coulomb_smoothing: float
    delay_samples: int

    @property
    def viscous(self) -> np.ndarray:
        """The viscous coefficients (n,), N m s/rad."""
        return np.array([j.viscous.value for j in self.joints])

    @property
    def coulomb(self) -> np.ndarray:
        """The Coulomb coefficients (n,), N m."""
        return np.array([j.coulomb.value for j in self.joints])


@dataclass(frozen=True)
class ActuatorEstimate:
    """The actuator as the plant's first-order valve (:func:`identify_actuator`): ``time_constant`` T_v (s; 0 is an
    ideal torque source) and each joint's steady ``gain`` (delivered over commanded torque; 1 for the valve). For
    any other actuator (the hydraulic servo of ``sarcos``) it is the *equivalent* first-order lag, and
    ``relative_misfit`` (the RMS one-step prediction error over the RMS change of the delivered torque per sample;
    0 for an exact first-order lag) says how far from first order it is."""

    time_constant: Estimate
    gain: tuple
    relative_misfit: float
    samples: int

    @property
    def bandwidth_hz(self) -> float:
        """The -3 dB bandwidth of the first-order lag, ``1 / (2π T_v)`` (Hz; infinite for an ideal source)."""
        t = self.time_constant.value
        return math.inf if t <= 0.0 else 1.0 / (2.0 * math.pi * t)


@dataclass(frozen=True)
class HydraulicEstimate:
    """The actuator as the simulator's electro-hydraulic servo (:func:`identify_hydraulic`): its design bandwidth
    ``bandwidth_hz`` (``HydraulicConfig.torque_bandwidth_hz``, the blocked joint's -3 dB frequency), fitted with
    every other number of ``config`` (the ``plant.actuator`` JSON, the identified bandwidth in it) as assumed.
    ``replay_misfit`` is what the servo at that bandwidth leaves of the log's torque when replayed against the
    logged commands and motion, and ``first_order_replay_misfit`` what the identified first-order valve leaves
    in the same replay (both relative to the RMS of command minus delivered torque, what an ideal torque source
    leaves); the twin takes the servo when it leaves less. ``window`` is the smoothing window of the motion that
    replayed best (s), ``samples`` the rows replayed."""

    bandwidth_hz: Estimate
    config: dict
    replay_misfit: float
    first_order_replay_misfit: float
    window: float
    samples: int


@dataclass(frozen=True)
class SensorEstimate:
    """What the joint sensors add (:func:`identify_sensors`).

    ``q_noise_std`` is the position noise σ_q (rad) over all joints (the simulator has one), ``q_noise_std_per_joint``
    each joint's; ``adc_bits`` the resolution of an ADC over each joint's range on whose levels every logged
    position lies (0: not quantised). ``velocity`` says what the logged velocity is: ``"none"`` (not logged),
    ``"differences"`` (backward differences of the logged positions through a first-order low-pass of
    ``velocity_filter_hz``, 0 for none) or ``"sensor"`` (a velocity sensor with noise ``v_noise_std``, rad/s)."""

    q_noise_std: Estimate
    q_noise_std_per_joint: tuple
    adc_bits: int
    velocity: str
    velocity_filter_hz: Optional[float]
    v_noise_std: Optional[Estimate]


@dataclass(frozen=True)
class DelayEstimate:
    """The delay of the logged motion behind the torques (:func:`identify_delay`): ``samples`` (positive: the
    positions are measurements that old, the simulator's ``delay_periods``), ``seconds``, the ``resolution`` (one
    sample period: a delay below it cannot be seen), and ``agreement``, the fraction of bootstrap replicates that
    chose the same lag. ``determined=False`` with ``reason`` when the log cannot show it."""

    samples: int
    seconds: float
    resolution: float
    agreement: float
    std_error: float
    determined: bool = True
    reason: str = ""


@dataclass(frozen=True)
class TwinEstimate:
    """Everything :func:`identify_twin` identified. A part whose signals the log lacks is ``None``, with why in
    ``not_identified``; ``warnings`` repeats every :class:`TwinWarning` issued. ``inertia`` is the rigid bodies'
    estimate (:class:`taskspace.inertia.InertiaEstimate`; the twin's model is ``inertia.model(robot)``)."""

    joint_names: tuple
    sample_period: float
    friction: Optional[FrictionEstimate]
    actuator: Optional[ActuatorEstimate]
    sensors: SensorEstimate
    delay: Optional[DelayEstimate]
    not_identified: dict
    warnings: tuple
    inertia: Optional["InertiaEstimate"] = None
    hydraulic: Optional[HydraulicEstimate] = None

    @property
    def actuator_kind(self) -> str:
        """The twin's actuator: ``"hydraulic"`` (the servo of :attr:`hydraulic`) when its bandwidth is determined
        and its replay leaves less of the log's torque than the first-order valve's, else ``"valve"`` (the
        first-order valve of :attr:`actuator`, or the base's actuator when that is not identified either)."""
        h = self.hydraulic
        if h is not None and h.bandwidth_hz.determined and not h.replay_misfit >= h.first_order_replay_misfit:
            return "hydraulic"
        return "valve"

    def condition_overrides(self) -> dict:
        """The identified numbers in the field names of the simulator's condition JSON (``control_rate_hz``,
        ``plant.valve_time_constant``, ``plant.coulomb_smoothing``, ``sensors.q_noise_std``, ``v_noise_std``,
        ``velocity_from_differences``, ``velocity_filter_hz``, ``adc_bits``, ``delay_periods``), for
        ``taskspace.condition(base, **overrides)``. Only what was determined is in it, so the base keeps the rest.
        Friction is per joint in :meth:`joint_friction`: the plant's configuration has only one ``friction_scale``
        of the URDF's ``<dynamics damping friction>``. The twin's actuator is the first-order valve, so the base must
        be a condition with it (``ideal``, ``hydraulic``): the simulator refuses a valve lag with the hydraulic
        servo of ``sarcos``. When :attr:`actuator_kind` is ``"hydraulic"``, ``plant.actuator`` is the servo's JSON
        with the identified bandwidth and ``valve_time_constant`` 0 instead (the whole ``actuator`` replaces the
        base's: set it, do not merge it)."""
        plant: dict = {}
        if self.actuator_kind == "hydraulic":
            plant.update(actuator=dict(self.hydraulic.config), valve_time_constant=0.0)
        elif self.actuator is not None and self.actuator.time_constant.determined:
            plant.update(actuator={"kind": "valve"}, valve_time_constant=self.actuator.time_constant.value)
        if self.friction is not None:
            plant["coulomb_smoothing"] = self.friction.coulomb_smoothing
        s = self.sensors
        sensors: dict = {"adc_bits": s.adc_bits}
        if s.q_noise_std.determined:
            sensors["q_noise_std"] = s.q_noise_std.value
        if s.velocity == "differences":
            sensors.update(velocity_from_differences=True, velocity_filter_hz=s.velocity_filter_hz, v_noise_std=0.0)
        elif s.velocity == "sensor":
            sensors["velocity_from_differences"] = False
            if s.v_noise_std.determined:
                sensors["v_noise_std"] = s.v_noise_std.value
        if self.delay is not None and self.delay.determined and self.delay.samples >= 0:
            sensors["delay_periods"] = self.delay.samples
        return {"control_rate_hz": 1.0 / self.sample_period, "plant": plant, "sensors": sensors}

    def joint_friction(self) -> dict:
        """Each joint's determined friction in the URDF's ``<dynamics>`` attribute names: ``{joint: {"damping": b,
        "friction": f_c}}`` (a joint or coefficient the log could not determine is left out)."""
        if self.friction is None:
            return {}
        out = {}
        for j in self.friction.joints:
            entry = {}
            if j.viscous.determined:
                entry["damping"] = j.viscous.value
            if j.coulomb.determined:
                entry["friction"] = j.coulomb.value
            if entry:
                out[j.joint] = entry
        return out


def identify_twin(
    log: JointLog,
    robot,
    *,
    coulomb_smoothing: float = DEFAULT_COULOMB_SMOOTHING,
    max_delay_samples: int = 10,
    torque_limit_scale: float = 1.0,
    base_plant_rate_hz: float = 2000.0,
    hydraulic: Optional[Mapping[str, Any]] = None,
    replicates: int = 200,
    seed: int = 0,
) -> TwinEstimate:
    """Runs every estimator on ``log`` with ``robot``'s nominal model (a :class:`Robot` or :class:`Model`): the
    sensors, the delay and the inertias, each on the other (:func:`taskspace.inertia.identify_inertia_and_delay`:
    the inertias fitted jointly with friction, the motion aligned by the delay, none when the delay is not
    determined; a log too short for them keeps the nominal ones, :func:`taskspace.inertia.too_short`), the friction
    on the residual of the identified model (its per-joint checks, at its shorter smoothing window, which the
    nonlinear Coulomb term needs; its standard errors at least the joint fit's, which has the inertias' uncertainty
    in it: :func:`taskspace.inertia.with_inertial_uncertainty`), the actuator (its command saturated at
    ``torque_limit_scale`` x the effort limits, the plant's) as the first-order valve and, when that is no
    first-order lag (misfit above :data:`MAX_FIRST_ORDER_MISFIT`), as the hydraulic servo
    (:func:`identify_hydraulic`, with ``hydraulic``'s other numbers, default the ``sarcos`` preset's, replayed at
    the :func:`plant_rate` the twin will run at from ``base_plant_rate_hz``, the base condition's; the twin takes
    the one that reproduces the log better, :attr:`TwinEstimate.actuator_kind`). A part whose signal the log lacks
    (no ``tau``: no inertias, no friction and no delay; no ``tau_cmd``: no actuator) is ``None`` with the reason in
    ``not_identified`` and a :class:`TwinWarning`; any other problem with the log is an error."""
    from .inertia import identify_inertia_and_delay, with_inertial_uncertainty
    from .inertia import too_short as inertia_too_short

    model = _model_of(robot)
    _checked_log(log, model)
    issued: list = []
    not_identified: dict = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", TwinWarning)
        options = dict(replicates=replicates, seed=seed)
        sensors = identify_sensors(log, model, **options)
        delay = friction = actuator = inertia = servo = None
        lag = 0
        if log.tau is None:
            why = f"{log.source}: no measured torque: the inertias, friction and the delay cannot be identified"
            not_identified.update(inertia=why, friction=why, delay=why)
        else:
            inertia, delay = identify_inertia_and_delay(log, model, max_lag=max_delay_samples, coulomb_smoothing=coulomb_smoothing, **options)
            lag = delay.samples if delay.determined else 0
            if inertia is None:
                not_identified["inertia"] = inertia_too_short(log, max_delay_samples)
                friction = identify_friction(log, model, delay_samples=lag, coulomb_smoothing=coulomb_smoothing, **options)
            else:
                friction = identify_friction(log, inertia.model(model), delay_samples=lag, coulomb_smoothing=coulomb_smoothing, **options)
                friction = with_inertial_uncertainty(friction, inertia)
        if log.tau_cmd is None or log.tau is None:
            missing = "commanded" if log.tau_cmd is None else "measured"
            not_identified["actuator"] = f"{log.source}: no {missing} torque: the actuator cannot be identified"
        else:
            actuator = identify_actuator(log, model, torque_limit_scale=torque_limit_scale, **options)
            if actuator.relative_misfit > MAX_FIRST_ORDER_MISFIT:
                servo_rate = (hydraulic or {}).get("servo_rate_hz", _condition("sarcos", {})["plant"]["actuator"]["servo_rate_hz"])
                servo = identify_hydraulic(
                    log,
                    model,
                    first_order=actuator,
                    hydraulic=hydraulic,
                    plant_rate_hz=plant_rate(base_plant_rate_hz, snapped_rate(1.0 / _sample_period(log)), servo_rate),
                    torque_limit_scale=torque_limit_scale,
                    delay_samples=max(0, lag),
                    **options,
                )
        for why in dict.fromkeys(not_identified.values()):
            warnings.warn(why, TwinWarning, stacklevel=2)
    for w in caught:
        if issubclass(w.category, TwinWarning):
            issued.append(str(w.message))
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return TwinEstimate(
        joint_names=tuple(log.joint_names),
        sample_period=_sample_period(log),
        friction=friction,
        actuator=actuator,
        sensors=sensors,
        delay=delay,
        not_identified=not_identified,
        warnings=tuple(issued),
        hydraulic=servo,
        inertia=inertia,
    )


def identify_friction(
    log: JointLog,
    robot,
    *,
    delay_samples: int = 0,
    coulomb_smoothing: float = DEFAULT_COULOMB_SMOOTHING,
    window: float = 0.04,
    replicates: int = 200,
    seed: int = 0,
) -> FrictionEstimate:
    """Each joint's viscous b and Coulomb f_c, in the plant's basis: the joint receives ``τ - (b q̇ + f_c tanh(q̇ /
    v_s))`` (crates/sim/src/actuator/joints.rs), so the residual ``τ - RNEA(q, q̇, q̈)`` of ``robot``'s model (the
    nominal one, or the identified one :func:`identify_twin` gives it) is ``b q̇ + f_c tanh(q̇ / v_s)``, fitted by
    least squares per joint.

    ``q̇`` and ``q̈`` come from a Savitzky-Golay smoother of ``q`` (quartic over ``window`` seconds), and the
    delivered torque ``tau`` goes through the same smoother so that both sides of the equation see the same
    filter. With ``delay_samples`` d the positions are taken as measurements d samples old (:func:`identify_delay`)
    and paired with the torques d samples earlier. Samples where a joint is beyond the model's limits (where the
    plant's limit spring acts) are left out of that joint's fit. Standard errors: block bootstrap (module
    documentation). A joint that barely moves gets neither coefficient, a velocity that never changes sign no
    Coulomb coefficient (it is a constant on the log), each with a :class:`TwinWarning`."""
    model = _model_of(robot)
    _checked_log(log, model)
    log.require("tau", "friction cannot be identified (it is the residual of the delivered torque)")
    _check_smoothing(coulomb_smoothing)
    d = int(delay_samples)
    q, v, inverse_dynamics, tau, width = _smoothed_motion_and_torque(log, model, window)
    if abs(d) >= len(q) // 2:
        raise ValueError(f"identify_friction: delay_samples {d} leaves too little of the {len(log.t)}-sample log")
    rows = np.arange(max(d, 0), len(q) - max(-d, 0))
    q, v, residual = q[rows], v[rows], tau[rows - d] - inverse_dynamics[rows]
    blocks = _blocks(len(rows), width)
    draws = _bootstrap_counts(blocks.max() + 1, replicates, seed)
    moving_speed = MOVING_SPEED_IN_SMOOTHING_WIDTHS * coulomb_smoothing
    lower, upper = np.asarray(model.lower_limits), np.asarray(model.upper_limits)
    joints, undetermined = [], []
    for j, name in enumerate(log.joint_names):
        inside = (q[:, j] >= lower[j]) & (q[:, j] <= upper[j])
        speed = v[inside, j]
        columns = _friction_columns(speed, coulomb_smoothing)
        r = residual[inside, j]
        theta, replicates_theta = _bootstrap_least_squares(columns, r, blocks[inside], draws)
        spread = np.std(replicates_theta, axis=0, ddof=1)
        misfit = float(np.sqrt(np.mean((r - columns @ theta) ** 2))) if len(r) else math.inf
        moving = int(np.count_nonzero(np.abs(speed) > moving_speed))
        each_way = min(int(np.count_nonzero(speed > moving_speed)), int(np.count_nonzero(speed < -moving_speed)))
        if moving < max(20, MIN_MOVING_FRACTION * len(rows)):
            why = f"joint {name} barely moves: {moving} of {len(rows)} samples faster than {moving_speed:g} rad/s"
            viscous, coulomb = Estimate.undetermined(theta[0], why), Estimate.undetermined(theta[1], why)
            undetermined.append(why)
        else:
            viscous = Estimate(float(theta[0]), float(spread[0]))
            if each_way < max(10, MIN_EACH_DIRECTION_FRACTION * len(rows)):
                why = (
                    f"joint {name}'s velocity never changes sign ({each_way} samples faster than {moving_speed:g} "
                    "rad/s the other way): its Coulomb friction is a constant on this log, not separable from a "
                    "constant torque"
                )
                coulomb = Estimate.undetermined(theta[1], why)
                undetermined.append(why)
            else:
                coulomb = Estimate(float(theta[1]), float(spread[1]))
        joints.append(JointFrictionEstimate(name, viscous, coulomb, int(len(r)), misfit))
    for why in undetermined:
        warnings.warn(f"{log.source}: friction: {why}", TwinWarning, stacklevel=2)
    return FrictionEstimate(tuple(joints), float(coulomb_smoothing), d)


def identify_actuator(log: JointLog, robot, *, torque_limit_scale: float = 1.0, replicates: int = 200, seed: int = 0) -> ActuatorEstimate:
    """The valve time constant T_v from the commanded and the delivered torque.

    The plant's valve is ``τ̇ = (c - τ) / T_v`` under the command ``c = sat(τ_cmd)`` (clamped at the effort limits)
    held over each sample period (zero-order hold), so exactly ``τ[k+1] = a τ[k] + (1 - a) c[k]`` with ``a =
    e^{-dt/T_v}`` (crates/sim/src/actuator/valve.rs). Fitted by least squares as ``τ_j[k+1] = a τ_j[k] + β_j
    c_j[k]`` over every joint j and sample, with one ``a`` for the arm (the plant has one T_v) and a gain ``g_j =
    β_j / (1 - a)`` per joint (1 for the valve, below 1 for an actuator that delivers less than commanded);
    ``T_v = -dt / ln a`` (0 for ``a <= 0``: an ideal torque source). The saturation is the model's effort limits
    times ``torque_limit_scale`` (the plant's, default 1). Standard error: block bootstrap (module documentation).

    For another actuator the fit is the *equivalent* first-order lag over the log's band, which is mostly the
    band of the arm's motion, and ``relative_misfit`` says how far from first order the actuator is; above
    ``MAX_FIRST_ORDER_MISFIT`` a :class:`TwinWarning` says so. The hydraulic servo of ``sarcos`` is such a case: on
    the moving arm in closed loop its torque follows the command with a slow low-gain mode (its leakage) and a
    spool that needs about a sample to respond, so its equivalent lag is several times its blocked 29 Hz
    (``taskspace.characterise``) and its misfit large. A command that never changes cannot show a lag:
    ``determined=False`` and a :class:`TwinWarning`."""
    model = _model_of(robot)
    _checked_log(log, model)
    command = log.require("tau_cmd", "the actuator cannot be identified")
    tau = log.require("tau", "the actuator cannot be identified (it needs the delivered torque)")
    dt = _sample_period(log)
    if not torque_limit_scale > 0.0:
        raise ValueError(f"identify_actuator: torque_limit_scale must be positive (infinite: no saturation), got {torque_limit_scale!r}")
    effort = np.asarray(model.effort_limits) * torque_limit_scale
    held = np.clip(command, -effort, effort)[:-1]
    n_rows, n = held.shape
    # One row per sample and joint: τ_j[k+1] on [τ_j[k], c_j[k] in the joint's own column].
    columns = np.zeros((n_rows * n, 1 + n))
    columns[:, 0] = tau[:-1].ravel()
    columns[np.arange(n_rows * n), 1 + np.tile(np.arange(n), n_rows)] = held.ravel()
    target = tau[1:].ravel()
    blocks = np.repeat(_blocks(n_rows, 1), n)
    draws = _bootstrap_counts(blocks.max() + 1, replicates, seed)
    theta, replicates_theta = _bootstrap_least_squares(columns, target, blocks, draws)
    replicate_t = np.array([_time_constant(a, dt) for a in replicates_theta[:, 0]])
    time_constant = _time_constant(float(theta[0]), dt)
    change = float(np.sqrt(np.sum((tau[1:] - tau[:-1]) ** 2)))
    left = float(np.sqrt(np.sum((target - columns @ theta) ** 2)))
    misfit = left / change if change > 0.0 else math.inf
    why = ""
    if not np.any(np.diff(command, axis=0) != 0.0):
        why = f"{log.source}: actuator: the commanded torque never changes, so no lag can show"
    elif not math.isfinite(time_constant):
        why = f"{log.source}: actuator: the delivered torque does not settle towards the command (decay {theta[0]:.6f} >= 1)"
    if why:
        warnings.warn(why, TwinWarning, stacklevel=2)
        estimate = Estimate.undetermined(time_constant, why)
    else:
        spread = float(np.std(replicate_t, ddof=1)) if np.all(np.isfinite(replicate_t)) else math.inf
        estimate = Estimate(time_constant, spread)
        if misfit > MAX_FIRST_ORDER_MISFIT:
            warnings.warn(
                f"{log.source}: actuator: the delivered torque is not a first-order lag of the command (the fit leaves "
                f"{misfit:.0%} of its changes): T_v {time_constant * 1e3:.2f} ms is only the equivalent over the log's band",
                TwinWarning,
                stacklevel=2,
            )
    gain = theta[1:] / (1.0 - theta[0]) if theta[0] < 1.0 else np.full(n, math.inf)
    return ActuatorEstimate(estimate, tuple(float(g) for g in gain), misfit, len(target))


def identify_hydraulic(
    log: JointLog,
    robot,
    *,
    first_order: Optional[ActuatorEstimate] = None,
    hydraulic: Optional[Mapping[str, Any]] = None,
    plant_rate_hz: float = 2000.0,
    torque_limit_scale: float = 1.0,
    delay_samples: int = 0,
    windows: Sequence[float] = HYDRAULIC_SMOOTHING_WINDOWS,
    replicates: int = 200,
    seed: int = 0,
) -> HydraulicEstimate:
    """The design bandwidth of the simulator's electro-hydraulic servo (crates/sim/src/actuator/hydraulic.rs) that
    reproduces the log's delivered torque.

    The servo's torque is no closed-form function of the command: its spool, its chamber pressures and their
    volumes follow the joint's motion, and the oil column turns the load flow ``D q̇`` into torque. So the fit
    *replays* the servo against the log (Rust ``replay_actuator``): the logged commands, saturated at
    ``torque_limit_scale`` x the effort limits and held over each period, drive it while the joints move as the
    log says, at the plant rate ``plant_rate_hz`` (a whole multiple of the log's), from its steady state
    delivering the first logged torque. The motion is the Savitzky-Golay smoother's ``q``, ``q̇`` (quartic),
    aligned by ``delay_samples``. The position matters as much as the speed: the oil column turns a position
    error δ into a torque error of its stiffness times δ, so the smoother must average the sensor noise away, and
    how long a window that takes depends on the motion (on a 2 s excitation with the ``sarcos`` sensors 20 ms
    leaves 0.13-0.22 of the torque and 80 ms 0.05; on the default arm's 4 s figure-8, 80 ms leaves 0.24 and
    160 ms 0.15). So every window of ``windows`` the log is long enough for (17 windows) is fitted and the one
    whose replay leaves the least is kept (``window`` of the result).

    The cost of a bandwidth is the sum over the joints that move (faster than ``MOVING_SPEED_IN_SMOOTHING_WIDTHS``
    Coulomb widths at ``MIN_MOVING_FRACTION`` of the samples, as for friction: a still joint shows the servo only
    through noise) of the squared replay residual divided by the joint's command-minus-delivered mean square (so
    light joints count as much as heavy ones; ``replay_misfit`` is its root mean); its minimum over :data:`HYDRAULIC_BANDWIDTHS_HZ` is refined by a parabola in ``log f`` through its
    neighbours. Uncertainty: the minimum chosen again on each block-bootstrap replicate of the per-block costs
    (module documentation), at the kept window.

    Every other number of the servo is ``hydraulic``'s (the ``plant.actuator`` JSON of a hydraulic condition;
    default the ``sarcos`` preset's): commanded and delivered torque show the closed loop's bandwidth, not the
    spool, the supply pressure or the bulk modulus apart. ``first_order``, the identified valve
    (:func:`identify_actuator`), is replayed on the same rows for ``first_order_replay_misfit``.

    Undetermined, with a :class:`TwinWarning`, when the command never changes, when the best bandwidth is at an
    end of the searched range or when the servo's design refuses every bandwidth; an error when the plant rate is
    no whole multiple of the log's."""
    model = _model_of(robot)
    _checked_log(log, model)
    command = log.require("tau_cmd", "the actuator cannot be identified")
    tau = log.require("tau", "the actuator cannot be identified (it needs the delivered torque)")
    dt = _sample_period(log)
    steps = round(plant_rate_hz * dt)
    if not (steps >= 1 and abs(plant_rate_hz * dt - steps) <= 1e-3 * steps):
        raise ValueError(
            f"identify_hydraulic: the plant rate {plant_rate_hz!r} Hz must be a whole multiple of the log's "
            f"{1.0 / dt:.6g} Hz (the replay steps a whole number of times per sample)"
        )
    delay = int(delay_samples)
    if delay < 0:
        raise ValueError(f"identify_hydraulic: delay_samples must be >= 0, got {delay_samples!r}")
    if not windows or not all(w > 0.0 for w in windows):
        raise ValueError(f"identify_hydraulic: windows must be positive durations (s), got {windows!r}")
    assumed = dict(_condition("sarcos", {})["plant"]["actuator"])
    assumed.update(hydraulic or {})
    assumed["kind"] = "hydraulic"
    period = steps / plant_rate_hz
    effort = np.asarray(model.effort_limits) * torque_limit_scale
    grid = np.log(HYDRAULIC_BANDWIDTHS_HZ)

    def fit(window: float) -> dict:
        """The replays at every bandwidth with the motion smoothed over ``window``: the per-block costs and the
        rows' commands, logged torque and scale."""
        width = _window_samples(window, dt, order=4)
        half = width // 2
        q, v = (_savitzky_golay(log.q, width, 4, k, dt)[delay:] for k in (0, 1))
        rows = len(q)
        held = np.ascontiguousarray(np.clip(command, -effort, effort)[half : half + rows])
        logged = tau[half : half + rows]
        # a joint counts where it moves (as for friction): a still joint's torque shows the servo only through noise
        moving_speed = MOVING_SPEED_IN_SMOOTHING_WIDTHS * DEFAULT_COULOMB_SMOOTHING
        moving = np.count_nonzero(np.abs(v) > moving_speed, axis=0) >= max(20, MIN_MOVING_FRACTION * rows)
        gap = np.mean((logged - held) ** 2, axis=0)
        scale = np.where(moving & (gap > 0.0), gap, np.inf)

        def replay(bandwidth: float) -> Optional[np.ndarray]:
            actuator = {**assumed, "torque_bandwidth_hz": bandwidth}
            plant = {"rate_hz": plant_rate_hz, "torque_limit_scale": torque_limit_scale, "valve_time_constant": 0.0, "actuator": actuator}
            condition = _condition({"name": "replay", "control_rate_hz": 1.0 / period, "plant": plant}, {})
            try:
                return _native.replay_actuator(model, json.dumps(condition), period, q, v, held, logged[0].copy())
            except _native.TaskspaceError as e:
                if "is beyond what the" in str(e):
                    return None
                raise

        blocks = _blocks(rows, width)
        cost = np.full((blocks.max() + 1, len(grid)), np.inf)
        for i, f in enumerate(HYDRAULIC_BANDWIDTHS_HZ):
            replayed = replay(f)
            if replayed is not None:
                cost[:, i] = np.bincount(blocks, np.sum((replayed - logged) ** 2 / scale, axis=1), len(cost))
        total = cost.sum(axis=0)
        best, inside = _parabola_minimum(grid, total)
        at_best = replay(math.exp(best)) if math.isfinite(best) else None
        misfit = math.inf if at_best is None or not moving.any() else float(np.sqrt(np.mean(((at_best - logged) ** 2 / scale)[:, moving])))
        return dict(window=window, cost=cost, best=best, inside=inside, misfit=misfit, held=held, logged=logged, scale=scale, moving=moving)

    # a window the log is too short for (the bootstrap's 8 blocks of 2 windows) is left out, unless it is the shortest
    windows = sorted(float(w) for w in windows)
    usable = [w for w in windows if len(log.t) - delay >= 17 * _window_samples(w, dt, order=4)] or windows[:1]
    fits = [fit(w) for w in usable]
    kept = min(fits, key=lambda f: f["misfit"])
    best, cost = kept["best"], kept["cost"]
    bandwidth = math.exp(best) if math.isfinite(best) else math.nan
    why = ""
    if not kept["moving"].any():
        why = f"no joint moves faster than {MOVING_SPEED_IN_SMOOTHING_WIDTHS * DEFAULT_COULOMB_SMOOTHING:g} rad/s at {MIN_MOVING_FRACTION:.0%} of the samples"
    elif not np.any(np.isfinite(cost)):
        why = f"the servo's design refuses every bandwidth of {HYDRAULIC_BANDWIDTHS_HZ[0]:g}-{HYDRAULIC_BANDWIDTHS_HZ[-1]:g} Hz"
    elif not np.any(np.diff(command, axis=0) != 0.0):
        why = "the commanded torque never changes, so no bandwidth can show"
    elif not kept["inside"]:
        why = f"the best bandwidth, {bandwidth:.3g} Hz, is at an end of the searched or designable range"
    if why:
        warnings.warn(f"{log.source}: hydraulic actuator: {why}", TwinWarning, stacklevel=2)
        estimate = Estimate.undetermined(bandwidth, why)
    else:
        draws = _bootstrap_counts(len(cost), replicates, seed) @ np.where(np.isfinite(cost), cost, 0.0)
        draws[:, ~np.all(np.isfinite(cost), axis=0)] = np.inf
        estimate = Estimate(bandwidth, float(np.std([math.exp(_parabola_minimum(grid, d)[0]) for d in draws], ddof=1)))
    first = math.nan
    if first_order is not None and first_order.time_constant.determined:
        replayed = _first_order_replay(kept["held"], kept["logged"][0], first_order.time_constant.value, dt)
        first = float(np.sqrt(np.mean(((replayed - kept["logged"]) ** 2 / kept["scale"])[:, kept["moving"]]))) if kept["moving"].any() else math.inf
    return HydraulicEstimate(
        estimate, {**assumed, "torque_bandwidth_hz": bandwidth}, kept["misfit"], first, kept["window"], len(kept["logged"])
    )


def _parabola_minimum(grid: np.ndarray, total: np.ndarray) -> tuple:
    """The minimiser of ``total`` over the uniform ``grid`` refined by a parabola through its neighbours, and whether
    it lies inside (not at an end of the grid or next to a refused point); NaN when every point is refused."""
    if not np.any(np.isfinite(total)):
        return math.nan, False
    i = int(np.argmin(total))
    if i == 0 or i == len(grid) - 1 or not np.all(np.isfinite(total[i - 1 : i + 2])):
        return float(grid[i]), False
    a, b, c = total[i - 1 : i + 2]
    curvature = a - 2.0 * b + c
    offset = 0.5 * (a - c) / curvature if curvature > 0.0 else 0.0
    return float(grid[i] + offset * (grid[1] - grid[0])), True


def _first_order_replay(held: np.ndarray, start: np.ndarray, time_constant: float, dt: float) -> np.ndarray:
    """The twin's first-order valve (gain 1) replayed under the held commands: ``τ[k+1] = c[k] + (τ[k] - c[k])
    e^{-dt/T_v}`` from ``start`` (``T_v`` 0: the command itself)."""
    decay = math.exp(-dt / time_constant) if time_constant > 0.0 else 0.0
    out = np.empty_like(held)
    out[0] = start
    for k in range(len(held) - 1):
        out[k + 1] = held[k] + (out[k] - held[k]) * decay
    return out


def identify_sensors(log: JointLog, robot, *, replicates: int = 200, seed: int = 0) -> SensorEstimate:
    """The noise, resolution and kind of the joint sensors (crates/sim/src/sensor/).

    - ``adc_bits``: the smallest b (1-32) such that every logged position lies on the levels ``lower + k Δ``,
      ``Δ = (upper - lower) / 2^b``, of every joint's range (exact when the log holds the ADC's output).
    - ``q_noise_std``: the RMS residual of a cubic Savitzky-Golay smoother over 9 samples, divided by
      ``√(1 - h₀)`` (``h₀`` the smoother's weight of the sample itself: the residual of white noise has variance
      ``σ² (1 - h₀)``), less the quantisation's ``Δ² / 12``. The motion's own residual over 9 samples is the
      floor of what it can see: on the noiseless log of a figure-8 at 500 Hz, 1e-6 rad (and 5e-4 rad/s for the
      velocity, which the zero-order hold of the torque kinks at every sample).
    - ``velocity``: ``"differences"`` when the logged velocity satisfies the simulator's filtered backward
      difference ``v[k] - v[k-1] = α ((q[k] - q[k-1]) / dt - v[k-1])`` to round-off (``α = 1 - e^{-2π f_c dt}``
      gives ``velocity_filter_hz`` f_c), else ``"sensor"`` with ``v_noise_std`` from the same smoother as ``q``.

    Standard errors: block bootstrap (module documentation)."""
    model = _model_of(robot)
    _checked_log(log, model)
    dt = _sample_period(log)
    lower, upper = np.asarray(model.lower_limits), np.asarray(model.upper_limits)
    bits = _adc_bits(log.q, lower, upper)
    quantum = (upper - lower) / 2.0**bits if bits else np.zeros(len(lower))
    per_joint, pooled = _noise_std(log.q, quantum, replicates, seed)
    velocity, filter_hz, v_noise = "none", None, None
    if log.v is not None:
        alpha = _difference_filter(log.q, log.v, dt)
        if alpha is not None:
            velocity = "differences"
            filter_hz = 0.0 if abs(1.0 - alpha) < 1e-9 else -math.log(1.0 - alpha) / (2.0 * math.pi * dt)
        else:
            velocity = "sensor"
            _, v_noise = _noise_std(log.v, np.zeros(len(lower)), replicates, seed)
    return SensorEstimate(pooled, per_joint, bits, velocity, filter_hz, v_noise)


def identify_delay(
    log: JointLog,
    robot,
    *,
    max_lag: int = 10,
    coulomb_smoothing: float = DEFAULT_COULOMB_SMOOTHING,
    window: float = 0.08,
    check_windows: Sequence[float] = (0.16, 0.32),
    replicates: int = 200,
    seed: int = 0,
) -> DelayEstimate:
    """How many samples the logged motion lags the delivered torque: the lag L in ``-max_lag..max_lag`` at which
    the torque the motion needs explains the delivered torque best. For each L, the residual ``τ[k - L] -
    RNEA(q[k], q̇[k], q̈[k])`` (smoothed as in :func:`identify_friction`, over ``window`` seconds) is fitted by each
    joint's friction, and
    what the fit leaves, divided by the variance of the joint's torque so that light joints count as much as heavy
    ones, is the cost of L: the cross-correlation of the torque predicted from the motion with the one delivered,
    with friction in the prediction (on light joints it is as large as the inertial torque). A positive lag is the
    simulator's ``delay_periods`` (the law receives measurements that old); a negative one, torques that lag the
    motion, the simulator does not model.

    The window is longer than friction's because the log is closed-loop: the law feeds the position noise into the
    command, so the delivered torque follows the noise of the measurements, and the acceleration differentiated
    from them correlates with the torques *after* it; over a short window that pulls the lag negative (on the
    ``sarcos`` preset's 1e-4 rad, to -1 or 0 samples over 40 ms where 80 ms finds its 1).

    The same bias can remain over 80 ms on a slow, smooth closed-loop run: on a 12 s figure-8 of the Panda under
    ``sarcos`` (true delay 1) 40, 80, 160 and 320 ms choose -2, 0, 1 and 2 samples, the first two with full
    bootstrap agreement. So the lag is chosen again with the motion smoothed over each of ``check_windows`` the log
    is long enough for (8 windows per bootstrap block pair, as the estimators need), and a lag that moves with the
    window is not determined.

    The resolution is one sample period: a delay below it cannot be seen. Uncertainty: the lag is chosen again on
    each block-bootstrap replicate of the costs (each lag's friction fitted once, on the whole log); ``agreement``
    is the fraction of replicates that chose the same lag, ``std_error`` their spread (s). Determined when some
    joint moves and ``agreement >= MIN_DELAY_AGREEMENT``; else a :class:`TwinWarning`."""
    model = _model_of(robot)
    _checked_log(log, model)
    log.require("tau", "the delay cannot be identified (it aligns the motion with the delivered torque)")
    _check_smoothing(coulomb_smoothing)
    dt = _sample_period(log)
    max_lag = int(max_lag)
    if max_lag < 1 or 4 * max_lag >= len(log.t):
        raise ValueError(f"identify_delay: max_lag {max_lag} must be at least 1 and under a quarter of the {len(log.t)}-sample log")
    lags = np.arange(-max_lag, max_lag + 1)

    def costs(smoothing: float):
        """The per-block cost of every lag with the motion smoothed over ``smoothing`` s, and the smoothed speed."""
        q, v, inverse_dynamics, tau, width = _smoothed_motion_and_torque(log, model, smoothing)
        rows = np.arange(max_lag, len(q) - max_lag)
        v, inverse_dynamics = v[rows], inverse_dynamics[rows]
        scale = np.var(tau[rows], axis=0)
        scale = np.where(scale > 0.0, scale, 1.0)
        blocks = _blocks(len(rows), width)
        n_blocks = blocks.max() + 1
        cost = np.zeros((n_blocks, len(lags)))
        for j in range(v.shape[1]):
            columns = _friction_columns(v[:, j], coulomb_smoothing)
            for i, lag in enumerate(lags):
                residual = tau[rows - lag, j] - inverse_dynamics[:, j]
                theta = np.linalg.lstsq(columns, residual, rcond=None)[0]
                cost[:, i] += np.bincount(blocks, (residual - columns @ theta) ** 2, n_blocks) / scale[j]
        return cost, v

    cost, v = costs(window)
    n_blocks = len(cost)
    best = int(lags[np.argmin(cost.sum(axis=0))])
    long_enough = [w for w in check_windows if len(log.t) - 2 * max_lag >= 17 * _window_samples(w, dt, order=4)]
    by_window = {w: int(lags[np.argmin(costs(w)[0].sum(axis=0))]) for w in long_enough}
    chosen = lags[np.argmin(_bootstrap_counts(n_blocks, replicates, seed) @ cost, axis=1)]
    agreement = float(np.mean(chosen == best))
    spread = float(np.std(chosen, ddof=1)) * dt
    moving_speed = MOVING_SPEED_IN_SMOOTHING_WIDTHS * coulomb_smoothing
    moving = np.count_nonzero(np.abs(v) > moving_speed, axis=0)
    why = ""
    if not np.any(moving >= max(20, MIN_MOVING_FRACTION * len(v))):
        why = f"no joint moves faster than {moving_speed:g} rad/s at {MIN_MOVING_FRACTION:.0%} of the samples"
    elif agreement < MIN_DELAY_AGREEMENT:
        why = f"only {agreement:.0%} of the bootstrap replicates choose the lag of {best} samples"
    elif any(lag != best for lag in by_window.values()):
        chosen = ", ".join(f"{lag} ({1e3 * w:.0f} ms)" for w, lag in {window: best, **by_window}.items())
        why = f"the lag moves with the smoothing window: {chosen} samples"
    if why:
        warnings.warn(f"{log.source}: delay: {why}", TwinWarning, stacklevel=2)
        return DelayEstimate(best, best * dt, dt, agreement, math.inf, False, why)
    return DelayEstimate(best, best * dt, dt, agreement, spread)


#: A log's rate within this fraction of a whole number of hertz is that number (a real arm's clock drifts by ppm).
RATE_SNAP = 1e-4


def snapped_rate(rate: float) -> float:
    """``rate`` (Hz), or the whole number of hertz within :data:`RATE_SNAP` of it."""
    whole = round(rate)
    return float(whole) if whole > 0 and abs(rate - whole) <= RATE_SNAP * rate else rate


def plant_rate(base_rate: float, control_rate: float, servo_rate: Optional[float] = None) -> float:
    """The plant rate of a twin: ``base_rate`` if it is a whole multiple of ``control_rate`` (and of the hydraulic
    servo's ``servo_rate``), else the smallest such multiple above it; an error when none is within 100 control
    periods' worth of steps (a log's rate and a servo's that share no multiple)."""

    def fits(rate: float) -> bool:
        return all(abs(rate / r - round(rate / r)) <= 1e-9 * max(1.0, rate / r) for r in (control_rate, servo_rate) if r)

    if base_rate >= control_rate and fits(base_rate):
        return base_rate
    first = max(1, math.ceil(base_rate / control_rate - 1e-9))
    for steps in range(first, first + 100):
        if fits(steps * control_rate):
            return steps * control_rate
    raise ValueError(
        f"no plant rate of up to {first + 99} steps per control period is a whole multiple of both the "
        f"log's {control_rate:.6g} Hz and the hydraulic servo's {servo_rate:.6g} Hz"
    )


# --- helpers -----------------------------------------------------------------------------------------------------


def _check_smoothing(coulomb_smoothing: float) -> None:
    if not (isinstance(coulomb_smoothing, (int, float)) and math.isfinite(coulomb_smoothing) and coulomb_smoothing > 0.0):
        raise ValueError(f"taskspace.twin: coulomb_smoothing must be a positive number (rad/s), got {coulomb_smoothing!r}")


def _smoothed_motion_and_torque(log: JointLog, model, window: float):
    """Savitzky-Golay (quartic over ``window`` s) ``q``, ``q̇``, the nominal inverse dynamics ``RNEA(q, q̇, q̈)`` and
    the smoothed delivered torque, at every sample with a whole window, and the window's length in samples."""
    dt = _sample_period(log)
    width = _window_samples(window, dt, order=4)
    q, v, a = (_savitzky_golay(log.q, width, 4, k, dt) for k in (0, 1, 2))
    return q, v, _native.rnea(model, q, v, a), _savitzky_golay(log.tau, width, 4, 0, dt), width


def _friction_columns(v: np.ndarray, coulomb_smoothing: float) -> np.ndarray:
    """The plant's friction basis ``[q̇, tanh(q̇ / v_s)]`` (rows: samples)."""
    return np.column_stack([v, np.tanh(v / coulomb_smoothing)])


def _model_of(robot):
    model = getattr(robot, "model", robot)
    if not isinstance(model, _native.Model):
        raise ValueError(f"taskspace.twin: robot must be a taskspace.Robot or taskspace.Model, got {type(robot).__name__}")
    return model


def _checked_log(log: JointLog, model) -> None:
    """Refuses a log that is not a JointLog of ``model``'s joints, not finite, or not sampled uniformly."""
    if not isinstance(log, JointLog):
        raise ValueError(f"taskspace.twin: log must be a taskspace.logs.JointLog, got {type(log).__name__}")
    if tuple(log.joint_names) != tuple(model.joint_names):
        raise ValueError(
            f"{log.source}: the log's joints {list(log.joint_names)} are not the model's {model.joint_names} in its "
            "order (read it with read_log(path, robot=...) to reorder)"
        )
    for signal in ("t", "q", "v", "tau_cmd", "tau"):
        values = getattr(log, signal)
        if values is None:
            continue
        bad = np.argwhere(~np.isfinite(np.asarray(values, float)))
        if len(bad):
            k = int(bad[0][0])
            where = "" if signal == "t" else f" of joint {log.joint_names[int(bad[0][1])]}"
            raise ValueError(f"{log.source}: {signal}{where} is not finite at sample {k}")
    _sample_period(log)


def _sample_period(log: JointLog) -> float:
    """The log's uniform sample period; an error naming the first sample off it by more than 0.1 %."""
    if len(log.t) < 2:
        raise ValueError(f"{log.source}: the twin's estimators need a log of at least 2 samples, it has {len(log.t)}")
    steps = np.diff(log.t)
    typical = float(np.median(steps))
    off = np.abs(steps - typical) > 1e-3 * typical
    if not typical > 0.0 or np.any(off):
        k = int(np.argmax(off)) + 1 if typical > 0.0 else 1
        raise ValueError(
            f"{log.source}: the twin's estimators need a uniformly sampled log; the step to sample {k} is "
            f"{steps[k - 1]!r} s, the log's is {typical!r} s"
        )
    # The mean step, which a log's times k dt give to round-off (the median step carries one time's rounding).
    return float((log.t[-1] - log.t[0]) / (len(log.t) - 1))


def _window_samples(seconds: float, dt: float, order: int) -> int:
    """An odd window of about ``seconds``, at least ``order + 3`` samples."""
    width = max(int(round(seconds / dt)), order + 3)
    return width + 1 - width % 2


def _savitzky_golay_weights(width: int, order: int, derivative: int, dt: float) -> np.ndarray:
    """The weights of the ``derivative``-th derivative at the centre of a degree-``order`` least-squares polynomial
    over ``width`` samples spaced ``dt``."""
    half = width // 2
    powers = np.vander(np.arange(-half, half + 1, dtype=float), order + 1, increasing=True)
    return np.linalg.pinv(powers)[derivative] * math.factorial(derivative) / dt**derivative


def _savitzky_golay(x: np.ndarray, width: int, order: int, derivative: int, dt: float) -> np.ndarray:
    """The smoothed signal or its derivative at every sample with a whole window, (N - width + 1, n)."""
    if len(x) < 8 * width:
        raise ValueError(f"the log has {len(x)} samples; the twin's estimators need at least {8 * width} (8 smoothing windows)")
    windows = np.lib.stride_tricks.sliding_window_view(np.asarray(x, float), width, axis=0)
    return np.ascontiguousarray(windows @ _savitzky_golay_weights(width, order, derivative, dt))


def _blocks(n_rows: int, correlation: int) -> np.ndarray:
    """The bootstrap block of each of ``n_rows`` samples: blocks of 2 correlation lengths, and at least 40 blocks
    where the log allows (at least 8)."""
    length = max(2 * correlation, n_rows // 40, 1)
    if n_rows // length < 8:
        raise ValueError(f"the log has {n_rows} usable samples; the bootstrap needs at least 8 blocks of {length}")
    return np.minimum(np.arange(n_rows) // length, n_rows // length - 1)


def _bootstrap_counts(n_blocks: int, replicates: int, seed: int) -> np.ndarray:
    """How often each block is drawn in each replicate, (replicates, n_blocks)."""
    if replicates < 2:
        raise ValueError(f"replicates must be at least 2, got {replicates}")
    rng = np.random.default_rng(seed)
    return rng.multinomial(n_blocks, np.full(n_blocks, 1.0 / n_blocks), size=replicates).astype(float)


def _bootstrap_least_squares(columns: np.ndarray, target: np.ndarray, blocks: np.ndarray, draws: np.ndarray):
    """The least-squares fit of ``target`` on ``columns`` and its bootstrap replicates (replicates, p), from each
    block's normal equations."""
    n_blocks, p = draws.shape[1], columns.shape[1]
    normal = np.zeros((n_blocks, p, p))
    moment = np.zeros((n_blocks, p))
    np.add.at(normal, blocks, columns[:, :, None] * columns[:, None, :])
    np.add.at(moment, blocks, columns * target[:, None])
    theta = np.linalg.pinv(normal.sum(axis=0)) @ moment.sum(axis=0)
    replicate = np.einsum("rij,rj->ri", np.linalg.pinv(np.einsum("rb,bij->rij", draws, normal)), draws @ moment)
    return theta, replicate


def _time_constant(decay: float, dt: float) -> float:
    """``T = -dt / ln a`` of a first-order decay per sample ``a``; 0 for ``a <= 0``, infinite for ``a >= 1``."""
    if decay <= 0.0:
        return 0.0
    return math.inf if decay >= 1.0 else -dt / math.log(decay)


def _adc_bits(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> int:
    """The fewest bits of an ADC over each joint's range on whose levels every sample lies; 0 if none does."""
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(upper > lower)):
        return 0
    for bits in range(1, 33):
        levels = (q - lower) / ((upper - lower) / 2.0**bits)
        if np.all(np.abs(levels - np.round(levels)) <= ADC_LATTICE_TOLERANCE):
            return bits
    return 0


def _noise_std(x: np.ndarray, quantum: np.ndarray, replicates: int, seed: int):
    """Each column's and the pooled white-noise std from the residual of a cubic smoother over 9 samples, less
    the quantisation's ``Δ² / 12``, with bootstrap standard errors."""
    width = 9
    weights = _savitzky_golay_weights(width, 3, 0, 1.0)
    own = weights[width // 2]
    residual = x[width // 2 : len(x) - width // 2] - _savitzky_golay(x, width, 3, 0, 1.0)
    blocks = _blocks(len(residual), width)
    n_blocks = blocks.max() + 1
    squares = np.stack([np.bincount(blocks, residual[:, j] ** 2, n_blocks) for j in range(x.shape[1])], axis=1)
    counts = np.bincount(blocks, minlength=n_blocks).astype(float)
    draws = _bootstrap_counts(n_blocks, replicates, seed)

    def variance(sums, n, quanta):
        return np.maximum(sums / (n * (1.0 - own)) - quanta**2 / 12.0, 0.0)

    per_joint_all = variance(squares.sum(axis=0), counts.sum(), quantum)
    per_joint_boot = variance((draws @ squares), (draws @ counts)[:, None], quantum)
    per_joint = tuple(
        Estimate(float(np.sqrt(v)), float(np.std(np.sqrt(b), ddof=1))) for v, b in zip(per_joint_all, per_joint_boot.T)
    )
    pooled = Estimate(float(np.sqrt(per_joint_all.mean())), float(np.std(np.sqrt(per_joint_boot.mean(axis=1)), ddof=1)))
    return per_joint, pooled


def _difference_filter(q: np.ndarray, v: np.ndarray, dt: float) -> Optional[float]:
    """The filter constant α of ``v[k] - v[k-1] = α ((q[k] - q[k-1]) / dt - v[k-1])`` if ``v`` satisfies it to
    round-off, else ``None``."""
    change = v[1:] - v[:-1]
    drive = (q[1:] - q[:-1]) / dt - v[:-1]
    power = float(np.sum(drive * drive))
    if power == 0.0:
        return None
    alpha = float(np.sum(drive * change)) / power
    left = float(np.sqrt(np.sum((change - alpha * drive) ** 2)))
    return alpha if left <= DIFFERENCED_VELOCITY_TOLERANCE * float(np.sqrt(np.sum(change * change))) and alpha > 0.0 else None
