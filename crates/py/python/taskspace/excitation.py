"""Excitation trajectories to run on an arm and log, for what a log could not identify (issue 19, item 2).

:func:`design_excitation` designs the Fourier excitation of the simulated identification
(crates/sim/src/identification/excitation.rs, Swevers et al. 1997) for any arm, for all its joints or some of them
(the others held at a posture)::

    import taskspace as ts
    from taskspace.excitation import design_excitation

    e = design_excitation(ts.Robot.bundled("panda"), ["panda_joint6", "panda_joint7"])
    e.condition_number, e.period, e.start     # how well it excites, its length, where the arm starts it
    q, qd, qdd = e.sample(t)                  # (n,) each, or (N, n) for N times
    e.write_csv("excitation.csv", rate_hz=1000, periods=2)
    e.write_json("excitation.json")

Each moving joint ``i`` follows a finite Fourier series of ``H`` harmonics of ``ω_f = 2π f_0``::

    q_i(t) = q_i0 + Σ_{l=1..H} [ a_il/(ω_f l) sin(ω_f l t) - b_il/(ω_f l) cos(ω_f l t) ]

chosen among ``candidates`` seeded random ones for the smallest condition number ``σ_max / σ_min`` of the
regressor of the base parameters (the inertial combinations and each joint's viscous and Coulomb friction that
such motions excite) stacked over one period: the smaller, the better every one of them is determined from a
log of it. What the design guarantees, on a grid of 400 points of a period: each moving joint stays
``limit_margin`` inside its limits and below ``velocity_fraction`` of its velocity limit. The nominal torque
bound (``torque_fraction`` of the effort limits) is best effort: :attr:`Excitation.peaks` says what the design
reached on a finer grid, and an :class:`ExcitationWarning` says when the torque bound is not met. Accelerations
are not bounded (URDFs have none) and collisions are not checked: the moving joints are centred in their ranges,
which the arm's surroundings and its other links may not allow.

By default the series starts at rest (``q̇(0) = q̈(0) = 0``) at :attr:`Excitation.start` and is back there, at
rest, after every period: move the arm to ``start``, then play whole periods. A log of the arm running it (with
the torques) goes back to ``python -m taskspace recommend`` or :func:`taskspace.twin.identify_twin`.

:func:`not_excited` says what a twin's log could not excite and which joints an excitation should move for it;
``python -m taskspace excite`` is :func:`design_excitation` on the command line, and :func:`excite_command` its
command line for a robot and joints.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shlex
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence, Union

import numpy as np

from . import _native
from .twin import DEFAULT_COULOMB_SMOOTHING, TwinEstimate

__all__ = ["Excitation", "ExcitationWarning", "NotExcited", "design_excitation", "excite_command", "not_excited"]

#: The designer's settings (``ExcitationConfig``) with their defaults: fundamental frequency ``f_0`` (Hz; the
#: period is ``1 / f_0``), harmonics ``H``, random candidates compared, margin kept from each joint limit (rad),
#: largest speed as a fraction of the velocity limit, largest nominal torque as a fraction of the effort limit,
#: points of a period at which the condition number is evaluated.
DEFAULTS = dict(fundamental_hz=0.1, harmonics=5, candidates=16, limit_margin=0.1, velocity_fraction=0.6, torque_fraction=0.6, samples=200)
#: Points of one period at which :attr:`Excitation.peaks` are measured (ten times the design's own grid).
PEAK_SAMPLES = 4000
#: A CSV must sample the highest harmonic at least this many times per its cycle.
MIN_SAMPLES_PER_CYCLE = 20


class ExcitationWarning(UserWarning):
    """A bound the excitation does not meet (its nominal torque)."""


@dataclass(frozen=True)
class Excitation:
    """A designed excitation (:func:`design_excitation`): the Fourier series of every joint of ``joint_names``
    (``a``, ``b``: (n, H), zero for a joint that does not move; ``offset``: (n,), a held joint's posture), of which
    the joints ``moving`` move, and what the design found: the ``condition_number`` of the regressor of the
    ``base_parameters`` such motions excite, and the ``peaks`` the motion reaches (``position_margin``: the
    smallest distance of a moving joint to a limit, rad; ``speed_fraction``: the largest speed over the velocity
    limit; ``torque_fraction``: the largest nominal torque, no friction, over the effort limit, every joint).
    ``settings``: the designer's settings, the seed, the Coulomb width and whether it starts at rest."""

    joint_names: tuple
    moving: tuple
    omega: float
    offset: np.ndarray = field(repr=False)
    a: np.ndarray = field(repr=False)
    b: np.ndarray = field(repr=False)
    condition_number: float
    base_parameters: int
    peaks: dict
    settings: dict

    @property
    def period(self) -> float:
        """The period ``2π / ω_f`` (s)."""
        return 2.0 * math.pi / self.omega

    @property
    def start(self) -> np.ndarray:
        """Where the arm is at ``t = 0`` (and after every period), (n,)."""
        return self.sample(0.0)[0]

    def sample(self, t: Union[float, Sequence[float], np.ndarray]) -> tuple:
        """``(q, q̇, q̈)`` at time ``t`` (s): (n,) each for one time, (N, n) for N times."""
        times = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(times)):
            raise ValueError(f"Excitation.sample: t must be finite, got {t!r}")
        w = self.omega * np.arange(1, self.a.shape[1] + 1)  # (H,)
        phase = times.reshape(-1, 1) * w  # (N, H)
        s, c = np.sin(phase), np.cos(phase)
        # q += a/w sin - b/w cos ;  q̇ += a cos + b sin ;  q̈ += w (-a sin + b cos)
        q = self.offset + s @ (self.a / w).T - c @ (self.b / w).T
        qd = c @ self.a.T + s @ self.b.T
        qdd = -s @ (self.a * w).T + c @ (self.b * w).T
        if times.ndim == 0:
            return q[0], qd[0], qdd[0]
        return q, qd, qdd

    def to_dict(self, command: Optional[str] = None) -> dict:
        """The excitation as JSON-ready data: the formula, the coefficients (joint-major, ``a[i][l-1]``), the
        design's numbers and settings, and ``command``, the command line that designs it, if given."""
        data = {
            "formula": "q_i(t) = offset_i + sum_{l=1..H} [a_il/(omega l) sin(omega l t) - b_il/(omega l) cos(omega l t)]",
            "joint_names": list(self.joint_names),
            "moving": list(self.moving),
            "omega": self.omega,
            "period": self.period,
            "offset": self.offset.tolist(),
            "a": self.a.tolist(),
            "b": self.b.tolist(),
            "start": self.start.tolist(),
            "condition_number": self.condition_number if math.isfinite(self.condition_number) else None,
            "base_parameters": self.base_parameters,
            "peaks": self.peaks,
            "settings": self.settings,
        }
        if command is not None:
            data["command"] = command
        return data

    def write_json(self, path: Union[str, "os.PathLike[str]"], command: Optional[str] = None) -> Path:
        """Writes :meth:`to_dict` to ``path`` (JSON); returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(command), indent=1, allow_nan=False) + "\n")
        return path

    def write_csv(self, path: Union[str, "os.PathLike[str]"], rate_hz: float, periods: int = 1) -> Path:
        """Writes the trajectory sampled at ``rate_hz`` over ``periods`` whole periods, from ``t = 0`` to the end
        of the last period, to ``path``: a column ``t`` (s), then ``q.<joint>`` (rad), ``qd.<joint>`` (rad/s) and
        ``qdd.<joint>`` (rad/s²) for every joint (a held joint's are constant), in the model's joint order (the
        column names of :mod:`taskspace.logs`). Returns the path."""
        if isinstance(rate_hz, bool) or not isinstance(rate_hz, (int, float)) or not math.isfinite(rate_hz) or rate_hz <= 0:
            raise ValueError(f"Excitation.write_csv: rate_hz must be a positive number (Hz), got {rate_hz!r}")
        highest = self.omega * self.a.shape[1] / (2.0 * math.pi)
        if rate_hz < MIN_SAMPLES_PER_CYCLE * highest:
            raise ValueError(
                f"Excitation.write_csv: rate_hz {rate_hz:g} Hz is too slow for the highest harmonic ({highest:g} Hz): "
                f"it needs at least {MIN_SAMPLES_PER_CYCLE * highest:g} Hz ({MIN_SAMPLES_PER_CYCLE} samples per its cycle)"
            )
        if isinstance(periods, bool) or not isinstance(periods, int) or periods < 1:
            raise ValueError(f"Excitation.write_csv: periods must be a positive whole number, got {periods!r}")
        count = int(math.floor(periods * self.period * rate_hz + 1e-9))
        t = np.arange(count + 1) / rate_hz
        q, qd, qdd = self.sample(t)
        header = ["t"] + [f"{kind}.{name}" for kind in ("q", "qd", "qdd") for name in self.joint_names]
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savetxt(path, np.column_stack([t, q, qd, qdd]), delimiter=",", header=",".join(header), comments="", fmt="%.17g")
        return path


def design_excitation(
    robot,
    joints: Optional[Sequence[str]] = None,
    *,
    posture: Optional[Sequence[float]] = None,
    start_at_rest: bool = True,
    coulomb_smoothing: float = DEFAULT_COULOMB_SMOOTHING,
    seed: int = 1,
    **settings: float,
) -> Excitation:
    """The excitation of ``joints`` (joint names; default every joint) of ``robot`` (a :class:`taskspace.Robot`
    or :class:`taskspace.Model`), the others held at ``posture`` (one angle per joint; default the robot's rest
    posture, or each joint's mid-range for a model), starting at rest unless ``start_at_rest`` is false. The
    Coulomb basis of the regressor is ``tanh(q̇ / coulomb_smoothing)`` (the plant's and the twin's, 0.05 rad/s).
    ``settings`` override :data:`DEFAULTS` (``fundamental_hz``, ``harmonics``, ``candidates``, ``limit_margin``,
    ``velocity_fraction``, ``torque_fraction``, ``samples``). Seeded: the same arguments give the same excitation.
    Errors name what is wrong (an unknown joint, a posture outside the limits, a setting)."""
    model = getattr(robot, "model", robot)
    if not isinstance(model, _native.Model):
        raise ValueError(f"design_excitation: robot must be a taskspace.Robot or taskspace.Model, got {type(robot).__name__}")
    names = tuple(model.joint_names)
    if isinstance(joints, str):
        raise ValueError(f"design_excitation: joints must be a list of joint names, got the string {joints!r}")
    chosen = names if joints is None else tuple(joints)
    if not chosen:
        raise ValueError(f"design_excitation: no joint to move; the joints of {model.name}: {', '.join(names)}")
    for j in chosen:
        if j not in names:
            raise ValueError(f"design_excitation: {model.name} has no joint {j!r}; its joints: {', '.join(names)}")
    repeated = sorted({j for j in chosen if chosen.count(j) > 1})
    if repeated:
        raise ValueError(f"design_excitation: joint {repeated[0]!r} is given twice")
    unknown = sorted(set(settings) - set(DEFAULTS))
    if unknown:
        raise ValueError(f"design_excitation: unknown setting {unknown[0]!r}; the settings: {', '.join(DEFAULTS)}")
    if not (isinstance(coulomb_smoothing, (int, float)) and math.isfinite(coulomb_smoothing) and coulomb_smoothing > 0):
        raise ValueError(f"design_excitation: coulomb_smoothing must be a positive number (rad/s), got {coulomb_smoothing!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"design_excitation: seed must be a non-negative integer, got {seed!r}")
    hold = _posture(robot, model, posture)
    config = {**DEFAULTS, **settings}
    moving = [n in chosen for n in names]
    text = _native.design_excitation(model, moving, hold.tolist(), bool(start_at_rest), json.dumps(config), float(coulomb_smoothing), seed)
    result = json.loads(text)
    best = result["excitation"]
    traj = best["trajectory"]
    condition_number = best["condition_number"]
    excitation = Excitation(
        joint_names=names,
        moving=tuple(n for n in names if n in chosen),
        omega=float(traj["omega"]),
        offset=np.array(traj["offset"], dtype=float),
        a=np.array(traj["a"], dtype=float),
        b=np.array(traj["b"], dtype=float),
        condition_number=math.inf if condition_number is None else float(condition_number),
        base_parameters=int(result["base_parameters"]),
        peaks={},
        settings={**config, "seed": seed, "coulomb_smoothing": float(coulomb_smoothing), "start_at_rest": bool(start_at_rest)},
    )
    peaks = _peaks(excitation, model)
    if peaks["torque_fraction"] > config["torque_fraction"]:
        warnings.warn(
            f"design_excitation: the nominal torque reaches {peaks['torque_fraction']:.2f} of the effort limit "
            f"(bound {config['torque_fraction']:g}); the design shrinks the motion by 0.9 at most 20 times",
            ExcitationWarning,
            stacklevel=2,
        )
    return dataclasses.replace(excitation, peaks=peaks)


def _posture(robot, model, posture) -> np.ndarray:
    """The held joints' posture: ``posture``, else the robot's rest, else each joint's mid-range (0 without
    finite limits)."""
    if posture is None:
        rest = getattr(robot, "rest", None)
        if rest is not None:
            return np.asarray(rest, dtype=float)
        lower, upper = np.asarray(model.lower_limits), np.asarray(model.upper_limits)
        finite = np.isfinite(lower) & np.isfinite(upper)
        middle = np.zeros(model.nv)
        middle[finite] = 0.5 * (lower[finite] + upper[finite])
        return middle
    hold = np.asarray(posture, dtype=float)
    if hold.shape != (model.nv,):
        raise ValueError(f"design_excitation: posture must have one angle per joint, shape ({model.nv},), got shape {hold.shape}")
    return hold


def _peaks(e: Excitation, model) -> dict:
    """What the motion reaches on :data:`PEAK_SAMPLES` points of a period (:attr:`Excitation.peaks`)."""
    q, qd, qdd = e.sample(e.period * np.arange(PEAK_SAMPLES) / PEAK_SAMPLES)
    moving = np.array([n in e.moving for n in e.joint_names])
    lower, upper = np.asarray(model.lower_limits), np.asarray(model.upper_limits)
    margin = np.minimum(q - lower, upper - q)[:, moving]
    speed = np.abs(qd) / np.asarray(model.velocity_limits)
    torque = np.abs(_native.rnea(model, np.ascontiguousarray(q), np.ascontiguousarray(qd), np.ascontiguousarray(qdd))) / np.asarray(model.effort_limits)
    return {
        "position_margin": float(margin.min()),
        "speed_fraction": float(speed[:, moving].max()),
        "torque_fraction": float(torque.max()),
    }


@dataclass(frozen=True)
class NotExcited:
    """What a twin's log could not excite (:func:`not_excited`): ``parameters``, each ``(name, reason)``, and the
    ``joints`` an excitation should move for them (empty when nothing is missing)."""

    parameters: tuple
    joints: tuple

    def __bool__(self) -> bool:
        return bool(self.parameters)


def not_excited(twin: TwinEstimate) -> NotExcited:
    """The undetermined parameters of ``twin`` for want of motion, with their reasons: each joint's friction (a
    joint that barely moves, a velocity that never changes sign), the inertial base parameters the log does not
    excite (named by their leading column, ``"<joint> Iyz"``, whose joint is to move), the valve time constant (a command that never
    changes), the hydraulic servo's bandwidth (no joint moves, a command that never changes) and the delay (an
    arm too still). The joints to excite are those whose friction or inertial base parameters were not determined;
    when every joint's was but the actuator or the delay was not, every joint. A signal missing from the log
    (:attr:`TwinEstimate.not_identified`) is not here: no motion gives it."""
    parameters, joints = [], []
    if twin.friction is not None:
        for j in twin.friction.joints:
            for kind, e in (("viscous", j.viscous), ("Coulomb", j.coulomb)):
                if not e.determined:
                    parameters.append((f"{j.joint} {kind} friction", e.reason))
                    if j.joint not in joints:
                        joints.append(j.joint)
    inertia = getattr(twin, "inertia", None)
    if inertia is not None:
        for name, e in zip(inertia.base_names, inertia.base):
            if not e.determined:
                parameters.append((f"inertial base parameter {name}", e.reason))
                joint = name.split(" ", 1)[0]
                if joint in twin.joint_names and joint not in joints:
                    joints.append(joint)
    others = []
    if twin.actuator is not None and not twin.actuator.time_constant.determined:
        others.append(("valve time constant", twin.actuator.time_constant.reason))
    if twin.hydraulic is not None and not twin.hydraulic.bandwidth_hz.determined:
        others.append(("hydraulic servo bandwidth", twin.hydraulic.bandwidth_hz.reason))
    if twin.delay is not None and not twin.delay.determined:
        others.append(("delay", twin.delay.reason))
    parameters += others
    if others and not joints:
        joints = list(twin.joint_names)
    return NotExcited(tuple(parameters), tuple(joints))


def excite_command(robot, joints: Sequence[str], out: Union[str, "os.PathLike[str]"], *, rate_hz: Optional[float] = None, seed: int = 1) -> str:
    """The ``python -m taskspace excite`` command line that designs :func:`design_excitation` of ``joints`` of
    ``robot`` (held at its rest posture) into ``out``, its CSV at ``rate_hz`` (default the command's): ``--robot NAME`` for a bundled robot, ``--urdf FILE
    --frame NAME`` for one from a file, and ``--rest`` when its rest posture is not the one the command would give
    it. The robot's URDF is its description's, or its model's file, or the bundled robot with the same URDF."""
    urdf = robot.description()["urdf"] or robot.model.path or ""
    if not urdf:
        same = [n for n in _native.Robot.bundled_names() if _native.Robot.bundled(n).urdf_sha256 == robot.urdf_sha256]
        urdf = f"bundled:{same[0]}" if same else ""
    if urdf.startswith("bundled:"):
        name = urdf.removeprefix("bundled:")
        words = ["--robot", name]
        default_rest = _native.Robot.bundled(name).rest
        if robot.task_frame != _native.Robot.bundled(name).task_frame:
            words += ["--frame", robot.task_frame]
    elif urdf:
        words = ["--urdf", urdf, "--frame", robot.task_frame]
        default_rest = _native.Robot(robot.model, robot.task_frame).rest
    else:
        raise ValueError(f"excite_command: robot {robot.name!r} comes from no file and is no bundled robot (a URDF string); write its URDF to a file first")
    if not np.array_equal(np.asarray(robot.rest), np.asarray(default_rest)):
        words += ["--rest", ",".join(repr(float(x)) for x in robot.rest)]
    words += ["--joints", *joints]
    if rate_hz is not None:
        words += ["--rate", f"{rate_hz:g}"]
    if seed != 1:
        words += ["--seed", str(seed)]
    words += ["--out", os.fspath(out)]
    return shlex.join(["python", "-m", "taskspace", "excite", *words])
