"""The actuator bench: one joint's torque step response and closed-loop torque bandwidth, as a lab measures
them, under any condition's actuator (the ideal torque source, the first-order valve, the hydraulic servo of
``sarcos``). The same bench as ``cargo run --release --example actuator`` (Rust ``taskspace_sim::characterise``)::

    import taskspace as ts
    from taskspace.analysis import bode_figure

    blocked = ts.characterise(3, "blocked", condition="sarcos")       # joint 3 of the default arm, blocked
    moving = ts.characterise(3, "moving", condition="sarcos")         # against the arm's M(q)_ii about it
    driven = ts.characterise(3, {"kind": "driven", "speed": 1.0})     # moved through its range at 1 rad/s
    blocked.bandwidth_hz, blocked.overshoot, blocked.rise_time
    bode_figure([blocked, moving, driven], "bode.png")

The chirp, the analysis and the loads are documented in the Rust module ``taskspace_sim::characterisation``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from .sim import _condition, _robot_arg

__all__ = ["Characterisation", "characterise"]

_LOADS = {"blocked": {"kind": "blocked"}, "moving": {"kind": "inertia", "inertia": None}}


@dataclass(frozen=True)
class Characterisation:
    """What the bench measured on one joint (fields as in Rust ``Characterisation``; arrays are numpy)."""

    joint: str
    """The joint's name."""
    load: dict
    """The load, as given to the bench (``{"kind": "blocked"}``, ``{"kind": "inertia", ...}``, ``{"kind": "driven", ...}``)."""
    condition: str
    """The condition's name."""
    inertia: float
    """The load inertia (kg m²; 0 blocked or driven)."""
    step_t: np.ndarray
    """Step response time (s), empty for a free inertia."""
    step_torque: np.ndarray
    """Delivered torque after a step of the bench's amplitude at t = 0 (N m)."""
    rise_time: Optional[float]
    """10-90 % rise time of the step (s), ``None`` if it never gets there."""
    overshoot: float
    """Largest overshoot beyond the step, as a fraction of it."""
    frequency_hz: np.ndarray
    """Analysis frequencies of the chirp (Hz)."""
    magnitude: np.ndarray
    """``|τ / τ_cmd|`` at each frequency."""
    phase_deg: np.ndarray
    """Phase of ``τ / τ_cmd`` (degrees, unwrapped)."""
    bandwidth_hz: Optional[float]
    """-3 dB bandwidth (Hz), ``None`` if the magnitude does not cross ``1/√2`` inside the analysed band."""

    def __repr__(self) -> str:
        band = f"{self.bandwidth_hz:.1f} Hz" if self.bandwidth_hz is not None else "not crossed in the band"
        return (
            f"Characterisation(joint={self.joint!r}, load={self.load['kind']!r}, condition={self.condition!r}, "
            f"bandwidth {band}, overshoot {100 * self.overshoot:.1f} %)"
        )


def characterise(
    joint: Union[int, str],
    load: Union[str, Mapping[str, Any]] = "blocked",
    *,
    condition: Union[str, Mapping[str, Any]] = "sarcos",
    robot: Any = None,
    q: Optional[Sequence[float]] = None,
    amplitude: float = 0.1,
    bench: Optional[Mapping[str, Any]] = None,
) -> Characterisation:
    """Measures one joint's actuator on the bench (see the module documentation).

    ``joint`` is an index or a joint name of ``robot`` (default the bundled arm); ``load`` is ``"blocked"``,
    ``"moving"`` (a free inertia equal to the arm's ``M(q)_ii``, the other joints locked) or a dict of the Rust
    ``Load`` (``{"kind": "inertia", "inertia": 0.5}``, ``{"kind": "driven", "speed": 1.0}`` in rad/s);
    ``condition`` a preset name or dict whose plant (actuator, rate, saturation) is measured; ``q`` the posture
    (default the robot's rest); ``amplitude`` the step and chirp amplitude as a fraction of the joint's effort
    limit; ``bench`` further settings of the Rust ``BenchConfig`` (``start_hz``, ``end_hz``, ``duration``, ...).
    An unknown load, joint or field is a :class:`TaskspaceError` naming it."""
    robot = _robot_arg("characterise", robot)
    model = robot.model
    if isinstance(joint, str):
        index = model.joint_index(joint)
    elif isinstance(joint, (int, np.integer)) and not isinstance(joint, bool):
        index = int(joint)
        if index < 0:  # the bench checks the upper end
            raise _native.TaskspaceError(f"characterise: joint index {index} is out of range: the robot has {model.nv} joints")
    else:
        raise _native.TaskspaceError(f"characterise: joint must be an index or a joint name, got {joint!r}")
    if isinstance(load, str):
        if load not in _LOADS:
            raise _native.TaskspaceError(f"characterise: unknown load {load!r}; known: 'blocked', 'moving', or a dict of the Rust Load")
        load = _LOADS[load]
    load = dict(load)
    settings = {"amplitude": float(amplitude), **dict(bench or {})}
    cond = _condition(condition, {})
    posture = [float(x) for x in (robot.rest if q is None else q)]
    text = _native.characterise(
        robot,
        json.dumps(cond, allow_nan=False),
        index,
        json.dumps(load, allow_nan=False),
        json.dumps(settings, allow_nan=False),
        posture,
    )
    r = json.loads(text)
    arrays = {k: np.asarray(r[k], dtype=np.float64) for k in ("step_t", "step_torque", "frequency_hz", "magnitude", "phase_deg")}
    return Characterisation(
        joint=r["joint"],
        load=load,
        condition=cond["name"],
        inertia=r["inertia"],
        rise_time=r["rise_time"],
        overshoot=r["overshoot"],
        bandwidth_hz=r["bandwidth_hz"],
        **arrays,
    )
