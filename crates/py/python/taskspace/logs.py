"""Joint-space logs of an arm, read from MCAP, CSV or Parquet: the input of identifying an arm from its own data.

A :class:`JointLog` holds what identification needs, per sample: the time ``t`` (s, strictly increasing), the
joint positions ``q`` and, where the log has them, the measured joint velocities ``v``, the commanded torques
``tau_cmd`` and the measured (delivered) torques ``tau``, with the joint names. :func:`read_log` reads one from

- **MCAP** (``.mcap``): taskspace's own logs (``figure8 --mcap``, ``simulate(..., mcap=...)``), and any log in the
  same layout, which is the documented one for logs of other arms. JSON messages, each with its time ``t`` (s):

  - ``/joint_state`` (required): ``t``, ``name`` (the joint names, the same in every message), ``q``, and ``v``
    (measured velocities) if measured. taskspace's own logs also hold the simulated truth: there ``q`` and ``v``
    are the plant's true state and ``q_measured``, ``v_measured`` what the sensors gave the controller (noise,
    quantisation, velocity estimate, delay); a log is what the arm's controller saw, so where ``q_measured`` is
    present it is read as ``q`` (and ``v_measured`` as ``v``), as a real arm's log records them;
  - ``/torque`` (optional): ``t``, ``commanded`` and/or ``applied`` (measured), one message per joint-state
    message, at the same times.

- **CSV or Parquet** (``.csv``, ``.parquet``, or a Parquet dataset directory): one row per sample, a time column
  ``t`` and one column per joint and signal named ``q.<joint>``, ``v.<joint>``, ``tau_cmd.<joint>`` and
  ``tau.<joint>`` (``q`` required for every joint; each of the others all or nothing).

Every problem is an error that names it: a missing file or column, a signal given for some joints only,
non-increasing time (with the first offending sample), a NaN or infinity (with its signal, joint and sample),
torque messages that do not pair with the joint states, and, with ``robot``, joint names that are not the robot's
(the columns are then reordered to the robot's joint order). :meth:`JointLog.require` turns a missing signal into
an error that says what cannot be done without it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Union

import numpy as np

#: The signals of a log beside ``q``, with what each is called in messages and CSV columns.
SIGNALS = {"v": "measured joint velocity", "tau_cmd": "commanded torque", "tau": "measured torque"}


@dataclass(frozen=True)
class JointLog:
    """A joint-space log (see the module documentation); arrays are ``(N,)`` for ``t`` and ``(N, n)`` else."""

    joint_names: tuple
    t: np.ndarray = field(repr=False)
    q: np.ndarray = field(repr=False)
    v: Optional[np.ndarray] = field(default=None, repr=False)
    tau_cmd: Optional[np.ndarray] = field(default=None, repr=False)
    tau: Optional[np.ndarray] = field(default=None, repr=False)
    source: str = ""

    def __repr__(self) -> str:
        have = ", ".join(["q"] + [s for s in SIGNALS if getattr(self, s) is not None])
        span = f"{self.t[0]:.3f}-{self.t[-1]:.3f} s"
        return f"JointLog({self.source!r}: {len(self.t)} samples over {span}, {len(self.joint_names)} joints, {have})"

    @staticmethod
    def from_run(run, source: str = "") -> "JointLog":
        """The joint log of a :class:`taskspace.SimResult`, as the arm's controller saw the run: its ``t``, the
        measured ``q_measured`` and ``v_measured`` as ``q`` and ``v`` (what a real arm's log records; the run's true
        ``q`` and ``v`` are what no log of a real arm has), ``tau_cmd`` and ``tau``."""
        names = tuple(_robot_of(run.config).model.joint_names)
        recorded = {"t": "t", "q": "q_measured", "v": "v_measured", "tau_cmd": "tau_cmd", "tau": "tau"}
        columns = {name: np.asarray(getattr(run, field_name), float) for name, field_name in recorded.items()}
        return _checked(source or f"the run of {run.config['law']}", names, columns)

    def to_dataframe(self):
        """The log as a pandas DataFrame in the CSV/Parquet layout (``t``, ``q.<joint>``, ...)."""
        import pandas as pd

        columns = {"t": self.t}
        for signal in ("q", *SIGNALS):
            values = getattr(self, signal)
            if values is not None:
                columns.update({f"{signal}.{name}": values[:, j] for j, name in enumerate(self.joint_names)})
        return pd.DataFrame(columns)

    def require(self, signal: str, purpose: str) -> np.ndarray:
        """The signal (``"v"``, ``"tau_cmd"`` or ``"tau"``), or an error saying that ``purpose`` needs it, e.g.
        ``log.require("tau_cmd", "the actuator cannot be identified")``."""
        if signal not in SIGNALS:
            raise ValueError(f"unknown signal {signal!r}; the signals are {', '.join(SIGNALS)}")
        value = getattr(self, signal)
        if value is None:
            raise ValueError(f"{self.source}: no {SIGNALS[signal]}: {purpose}")
        return value


def read_log(path: Union[str, "os.PathLike[str]"], robot=None) -> JointLog:
    """The joint log in ``path`` (MCAP, CSV or Parquet by its suffix; a directory is a Parquet dataset). With
    ``robot`` (a :class:`taskspace.Robot` or :class:`taskspace.Model`) the joints must be the robot's, and the
    columns come in its joint order."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"read_log: no such log: {path}")
    suffix = path.suffix.lower()
    if suffix == ".mcap":
        names, columns = _from_mcap(path)
    elif suffix in (".csv", ".parquet") or path.is_dir():
        names, columns = _from_table(path, suffix)
    else:
        raise ValueError(f"read_log: {path}: expected an .mcap, .csv or .parquet log (or a Parquet dataset directory)")
    log = _checked(str(path), names, columns)
    return log if robot is None else _in_robot_order(log, robot)


def write_log(log: JointLog, path: Union[str, "os.PathLike[str]"]) -> Path:
    """Writes ``log`` to ``path`` in the CSV or Parquet layout (by the suffix); floats round-trip exactly."""
    path = Path(path)
    frame = log.to_dataframe()
    if path.suffix.lower() == ".csv":
        frame.to_csv(path, index=False, float_format="%.17g")
    elif path.suffix.lower() == ".parquet":
        frame.to_parquet(path, index=False)
    else:
        raise ValueError(f"write_log: {path} must end in .csv or .parquet")
    return path


def _robot_of(config: dict):
    from ._native import Robot

    return Robot.from_description(config["robot"])


def _from_mcap(path: Path):
    from .mcap_log import read_mcap

    mcap = read_mcap(path)
    joint_state = mcap.topics.get("/joint_state")
    if joint_state is None:
        raise ValueError(f"{path}: no /joint_state topic (topics: {sorted(mcap.topics) or 'none'}); see taskspace.logs for the layout")
    for required in ("t", "name", "q"):
        if required not in joint_state:
            raise ValueError(f"{path}: /joint_state has no field '{required}' (fields: {sorted(joint_state)})")
    # The reader gives the names once when every message has the same, else one list per message.
    listed = joint_state["name"]
    if listed and not isinstance(listed[0], str):
        k = next(k for k, row in enumerate(listed) if row != listed[0])
        raise ValueError(f"{path}: /joint_state message {k} names the joints {list(listed[k])}, message 0 {list(listed[0])}")
    names = tuple(listed)
    # taskspace's own logs: the measurement, not the simulated truth (see the module documentation)
    q_field, v_field = ("q_measured", "v_measured") if "q_measured" in joint_state else ("q", "v")
    columns = {"t": np.asarray(joint_state["t"], float), "q": np.asarray(joint_state[q_field], float)}
    if v_field in joint_state:
        columns["v"] = np.asarray(joint_state[v_field], float)
    torque = mcap.topics.get("/torque")
    if torque is not None:
        if "t" not in torque or len(torque["t"]) != len(columns["t"]) or not np.array_equal(torque["t"], columns["t"]):
            raise ValueError(f"{path}: the /torque messages are not at the times of the /joint_state messages (one each)")
        for field_name, signal in (("commanded", "tau_cmd"), ("applied", "tau")):
            if field_name in torque:
                columns[signal] = np.asarray(torque[field_name], float)
    return names, columns


def _from_table(path: Path, suffix: str):
    import pandas as pd

    frame = pd.read_csv(path) if suffix == ".csv" else pd.read_parquet(path)
    if "t" not in frame.columns:
        raise ValueError(f"{path}: no time column 't' (columns: {list(frame.columns)})")
    names = tuple(c[2:] for c in frame.columns if str(c).startswith("q."))
    if not names:
        raise ValueError(f"{path}: no joint position columns 'q.<joint>' (columns: {list(frame.columns)})")
    columns = {"t": frame["t"].to_numpy(float), "q": frame[[f"q.{n}" for n in names]].to_numpy(float)}
    for signal in SIGNALS:
        present = [n for n in names if f"{signal}.{n}" in frame.columns]
        if present and len(present) != len(names):
            missing = [f"{signal}.{n}" for n in names if n not in present]
            raise ValueError(f"{path}: {SIGNALS[signal]} for some joints only: no column {', '.join(missing)}")
        if present:
            columns[signal] = frame[[f"{signal}.{n}" for n in names]].to_numpy(float)
    known = {"t"} | {f"{s}.{n}" for s in ("q", *SIGNALS) for n in names}
    unknown = [c for c in frame.columns if c not in known]
    if unknown:
        raise ValueError(f"{path}: columns that are not part of the layout (t, q.<joint>, v.<joint>, tau_cmd.<joint>, tau.<joint>): {unknown}")
    return names, columns


def _checked(source: str, names: tuple, columns: dict) -> JointLog:
    t, q = columns["t"], columns["q"]
    n = len(names)
    if t.ndim != 1 or len(t) < 2:
        raise ValueError(f"{source}: {len(t)} samples; a log needs at least 2")
    for signal, values in columns.items():
        want = (len(t),) if signal == "t" else (len(t), n)
        if values.shape != want:
            raise ValueError(f"{source}: {signal} has shape {values.shape}, expected {want} ({len(t)} samples, {n} joints)")
        bad = np.argwhere(~np.isfinite(values))
        if len(bad):
            k = int(bad[0][0])
            where = "" if signal == "t" else f" of joint {names[int(bad[0][1])]}"
            raise ValueError(f"{source}: {signal}{where} is not finite at sample {k} (t = {t[k]!r}): {values[tuple(bad[0])]!r}")
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0)) + 1
        raise ValueError(f"{source}: time does not increase at sample {k}: t = {t[k - 1]!r}, then {t[k]!r}")
    return JointLog(joint_names=names, source=source, **columns)


def _in_robot_order(log: JointLog, robot) -> JointLog:
    model = getattr(robot, "model", robot)
    want = tuple(model.joint_names)
    if set(log.joint_names) != set(want) or len(log.joint_names) != len(want):
        missing = [j for j in want if j not in log.joint_names]
        extra = [j for j in log.joint_names if j not in want]
        raise ValueError(
            f"{log.source}: the log's joints are not the robot's ({model.name}): missing {missing or 'none'}, "
            f"not in the robot {extra or 'none'}"
        )
    order = [log.joint_names.index(j) for j in want]
    pick = lambda a: None if a is None else a[:, order]  # noqa: E731
    return JointLog(want, log.t, log.q[:, order], pick(log.v), pick(log.tau_cmd), pick(log.tau), log.source)
