"""Experiments: one law on the figure-8 under a condition (:func:`simulate`), and the paper's Table I (:func:`table`).

A run is described by plain data, the JSON of the Rust ``ExperimentConfig`` as a dict (``robot``, ``law``,
``trajectory``, ``condition``, ``gains``, ``seed``): the same fields as on the command line and in every saved
result. Unknown fields anywhere are errors that name the field's path (``condition.plant.valve_lag: unknown
field; known: ...``). ``robot`` is the robot's description (:meth:`Robot.description`: URDF path and SHA-256,
task frame and offset, rest posture), so a result reruns from its own ``config``.
:func:`experiment_config` builds one from a preset and overrides; :func:`simulate` runs it in Rust with the GIL
released and returns numpy time series and the metrics.
"""

from __future__ import annotations

import copy
import json
import os
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import Robot

__all__ = [
    "CONDITIONS",
    "LAWS",
    "LAW_GROUPS",
    "PAPER_PERIODS",
    "Metrics",
    "SimResult",
    "Table",
    "closed_loop_gains",
    "condition",
    "default_gains",
    "experiment_config",
    "figure8",
    "robot_from_description",
    "simulate",
    "table",
]

#: The eight laws' short names in the paper's order (``vel-int`` is 1, ``dyn2`` is 8).
LAWS: tuple = tuple(name for name, _number, _description, _equation in _native.laws())
#: The paper's three groups of laws (the panels of its Figs. 2 and 3): velocity based, acceleration based,
#: torque based with the inertia-weighted pseudoinverse.
LAW_GROUPS: tuple = (("vel-int", "vel"), ("hsu", "acc1", "acc2"), ("khatib", "dyn1", "dyn2"))
#: The names of the condition presets (``ideal``, ``hydraulic``, ...).
CONDITIONS: tuple = tuple(_native.condition_presets())
#: The paper's speeds: seconds per figure-8 cycle (slow, medium, fast).
PAPER_PERIODS: tuple = tuple(_native.paper_periods())

_Overrides = Optional[Mapping[str, Any]]


def _merge(base: dict, overrides: Mapping[str, Any]) -> dict:
    """``base`` with ``overrides`` merged in: dicts recursively, anything else replaced. A dict that names another
    ``kind`` than the one it overrides (``controller_model={"kind": "exact"}`` over a perturbed model) is another
    variant and replaces it whole, so that no field of the old variant is left behind."""
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        old = out.get(key)
        other_kind = isinstance(value, Mapping) and isinstance(old, dict) and "kind" in value and value["kind"] != old.get("kind")
        if isinstance(value, Mapping) and isinstance(old, dict) and not other_kind:
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def default_gains(robot: Optional[Robot] = None) -> dict:
    """The default gains of all eight laws for ``robot`` (default: the bundled arm) as a dict, with one entry per
    joint and ``q_rest`` the robot's rest posture: the SL gains on the default arm, gains derived from the
    robot's inertia at rest and effort limits on any other (``Gains::for_robot``)."""
    return json.loads(_native.gains_json(robot))


def closed_loop_gains(law: str, *, robot: Optional[Robot] = None, base: _Overrides = None, **spec: float) -> dict:
    """Gains by meaning: the gains of ``law`` that realise a closed-loop specification on ``robot`` (default the
    bundled arm), with the inertia at the rest posture (``taskspace_controllers::ClosedLoopSpec``). ``spec``
    overrides the default specification: ``task_bandwidth`` (rad/s), ``task_damping``, ``null_bandwidth``,
    ``null_damping``, ``joint_bandwidth``, ``joint_damping``; ``base`` overrides of the default gains for what
    the specification does not set. Returns ``{"law", "gains", "realised", "posture_stiffness"}``: ``gains``
    goes to :func:`simulate` or :func:`table` as ``gains=``."""
    robot = _robot_arg("closed_loop_gains", robot)
    full = _merge(json.loads(_native.closed_loop_spec_json()), spec)
    base_gains = _merge(default_gains(robot), base or {})
    text = _native.closed_loop_gains(str(law), robot.model, json.dumps(full, allow_nan=False), json.dumps(base_gains, allow_nan=False))
    return json.loads(text)


def condition(name: Union[str, Mapping[str, Any]] = "ideal", **overrides: Any) -> dict:
    """A condition as a dict: the preset ``name`` (``ideal``, ``hydraulic``, ...: ``CONDITIONS``) with ``overrides`` merged in,
    e.g. ``condition("hydraulic", plant={"valve_time_constant": 0.01})``. A dict ``name`` is taken as overrides
    of the preset named by its ``name`` field (``ideal`` when that is not a preset). An unknown field is an
    error naming its path (``condition.plant.valve_lag: unknown field; known: ...``)."""
    return _condition(name, overrides)


def _condition(name: Union[str, Mapping[str, Any]], overrides: Mapping[str, Any]) -> dict:
    if isinstance(name, Mapping):
        preset = name.get("name", "ideal")
        base = json.loads(_native.condition_json(preset if preset in _native.condition_presets() else "ideal"))
        merged = _merge(_merge(base, name), overrides)
    else:
        merged = _merge(json.loads(_native.condition_json(str(name))), overrides)
    return json.loads(_native.normalize_condition(json.dumps(merged, allow_nan=False)))


def figure8(period: float = 2.0, **overrides: Any) -> dict:
    """The paper's figure-8 reference at ``period`` seconds per cycle (0.2 m x 0.1 m, two measured cycles), with
    ``overrides`` merged in (``half_width``, ``half_height``, ``cycles``, ``plane``). Without a ``plane`` it runs
    in the robot's default plane, the vertical plane facing the base (the default arm's frontal x-z plane; see
    ``taskspace_sim::robot``), which :func:`experiment_config` writes into the configuration."""
    return _merge(json.loads(_native.figure8_json(float(period))), overrides)


def experiment_config(
    law: str = "acc2",
    *,
    robot: Union[None, Robot, Mapping[str, Any]] = None,
    condition: Union[str, Mapping[str, Any]] = "ideal",
    period: Optional[float] = None,
    trajectory: _Overrides = None,
    gains: _Overrides = None,
    seed: int = 1,
    model_error: Optional[float] = None,
) -> dict:
    """A complete, checked experiment configuration (a dict of the Rust ``ExperimentConfig``).

    ``law`` is a short name or the paper's number; ``robot`` a :class:`Robot` or its description (default: the
    bundled arm); ``condition`` a preset name or a dict (see :func:`condition`); ``period`` the figure-8's
    seconds per cycle (default 2, the paper's fast pattern), or ``trajectory`` a whole trajectory dict
    (``{"kind": "circle", ...}``) or overrides of the figure-8; ``gains`` overrides of the robot's
    :func:`default_gains`; ``model_error`` the relative magnitude of the controller's
    inertial model error (0 gives the exact model), in place of the condition's own; ``seed`` seeds the model
    error and the sensor noise.
    """
    cond = _condition(condition, {})
    if model_error is not None:
        magnitude = float(model_error)
        cond["controller_model"] = {"kind": "exact"} if magnitude == 0.0 else {"kind": "perturbed", "magnitude": magnitude}
    if trajectory is not None and "kind" in trajectory:
        if period is not None:
            raise _native.TaskspaceError("experiment_config: give period or a whole trajectory, not both")
        traj = dict(trajectory)
    else:
        traj = figure8(2.0 if period is None else period, **(trajectory or {}))
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise _native.TaskspaceError(f"experiment_config: seed must be a non-negative integer, got {seed!r}")
    robot_obj = _robot_arg("experiment_config", robot)
    config = {
        "robot": robot_obj.description(),
        "law": _native.law_name(str(law)),
        "trajectory": traj,
        "condition": cond,
        "gains": _merge(default_gains(robot_obj), gains or {}),
        "seed": int(seed),
    }
    return json.loads(_native.normalize_config(json.dumps(config, allow_nan=False)))


def _robot_arg(func: str, robot: Union[None, Robot, Mapping[str, Any]]) -> Robot:
    """A robot argument as a :class:`Robot`: ``None`` is the bundled arm, a dict a description."""
    if robot is None:
        return _default_robot()
    if isinstance(robot, Robot):
        return robot
    if isinstance(robot, Mapping):
        return robot_from_description(robot)
    raise _native.TaskspaceError(f"{func}: robot must be a taskspace.Robot or its description (a dict), got {type(robot).__name__}")


_ROBOTS: dict = {}


def robot_from_description(description: Mapping[str, Any]) -> Robot:
    """The :class:`Robot` of a description (as in every result's ``config["robot"]``), built once per
    description in this process (:meth:`Robot.from_description` checks the URDF's hash)."""
    key = json.dumps({k: v for k, v in description.items() if k != "urdf_text"}, sort_keys=True, allow_nan=False)
    if key not in _ROBOTS:
        default = _default_robot()
        if _same_robot(description, default.description()):
            _ROBOTS[key] = default
        else:
            _ROBOTS[key] = Robot.from_description(dict(description))
    return _ROBOTS[key]


def _same_robot(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    """Whether two descriptions are the same robot: URDF hash, task frame and offset, rest posture."""
    return (
        a.get("urdf_sha256") == b["urdf_sha256"]
        and a.get("task_frame") == b["task_frame"]
        and list(a.get("task_offset", [0.0, 0.0, 0.0])) == list(b["task_offset"])
        and list(a.get("rest", [])) == list(b["rest"])
    )


@dataclass(frozen=True)
class Metrics:
    """The summary of a run (``taskspace_sim::Metrics``). A diverged run has ``None`` for the error metrics."""

    #: RMS of ``|e|`` over the measurement window (m).
    rms_error: Optional[float]
    #: Largest ``|e|`` in the window (m).
    max_error: Optional[float]
    #: ``|q(t_end) - q(t_start)|`` over the window (rad); 0 also for a posture pinned away from rest (see
    #: ``posture_error``).
    null_space_drift: Optional[float]
    #: RMS of the commanded torque over the window and the joints (N m).
    torque_rms: Optional[float]
    #: Simulated time at which the run diverged, if it did (s).
    diverged_at: Optional[float]
    #: Why it diverged.
    divergence: Optional[str]
    #: RMS of the posture error ``|q - q_rest|`` over the window (rad).
    posture_error: Optional[float] = None
    #: The chatter of the command: the largest over the joints of the RMS of ``tau_cmd`` above 20 Hz relative to
    #: the joint's effort limit (``taskspace_sim::metrics::high_frequency_effort``); ``None`` if diverged.
    high_frequency_effort: Optional[float] = None
    #: With an obstacle or a push (the ``contact`` condition): ``disturbed`` (False: no contact happened, the
    #: obstacle never touched the hand, and the rest describes an undisturbed run), ``peak_contact_force`` (N), ``peak_torque`` (N m),
    #: ``recovery_time`` (s, ``None`` if tracking never recovered) and ``windup`` (law 1's largest
    #: ``|q_r - q|``, rad; ``None`` for the other laws). ``None`` without a disturbance.
    contact: Optional[dict] = None
    #: Over the whole run, for the joint ``position`` (rad), ``velocity`` (rad/s) and ``torque`` (the command
    #: against the effort limit, N m) limits: ``{"time": s beyond, "excess": worst amount beyond, "joint": its
    #: joint or None}``. 0 s and 0 excess for a run inside every limit.
    limits: Optional[dict] = None

    @property
    def diverged(self) -> bool:
        return self.diverged_at is not None

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Metrics":
        return cls(**{k: d.get(k) for k in cls.__dataclass_fields__})

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class SimResult:
    """A run's configuration, metrics and time series (one row per control step; ``n`` joints)."""

    config: dict
    metrics: Metrics
    #: Time (N,), s.
    t: np.ndarray = field(repr=False)
    #: True joint positions and velocities (N, n).
    q: np.ndarray = field(repr=False)
    v: np.ndarray = field(repr=False)
    #: The joint positions and velocities the sensors gave the controller (N, n): the true ones through the
    #: condition's noise, quantisation, velocity estimate and delay (what a real arm's log records).
    q_measured: np.ndarray = field(repr=False)
    v_measured: np.ndarray = field(repr=False)
    #: Commanded and applied (after valve lag and saturation) torques (N, n).
    tau_cmd: np.ndarray = field(repr=False)
    tau: np.ndarray = field(repr=False)
    #: Actual and desired task position, and the error ``x_d - x`` (N, 3).
    x: np.ndarray = field(repr=False)
    x_d: np.ndarray = field(repr=False)
    e: np.ndarray = field(repr=False)
    #: ``|q - q_rest|`` (N,), rad.
    posture_error: np.ndarray = field(repr=False)
    #: The hydraulic actuator's chamber pressures (Pa) and spool positions (1 = fully open towards chamber A),
    #: (N, n); (N, 0) under the other actuators (``tau`` is the torque it delivers).
    pressure_a: np.ndarray = field(repr=False)
    pressure_b: np.ndarray = field(repr=False)
    spool: np.ndarray = field(repr=False)

    @property
    def law(self) -> str:
        return self.config["law"]

    @property
    def period(self) -> Optional[float]:
        return self.config["trajectory"].get("period")

    @property
    def condition_name(self) -> str:
        return self.config["condition"]["name"]

    @property
    def robot(self) -> dict:
        """The robot's description (``config["robot"]``)."""
        return self.config["robot"]

    @property
    def error_norm(self) -> np.ndarray:
        """``|x_d - x|`` (N,), m."""
        return np.linalg.norm(self.e, axis=1)

    def __repr__(self) -> str:
        rows, joints = self.q.shape if self.q.ndim == 2 else (len(self.t), 0)
        period = f", period={self.period!r}" if self.period is not None else ""
        m = self.metrics
        outcome = f"diverged at {m.diverged_at:.3f} s" if m.diverged else f"rms_error={1e3 * m.rms_error:.3f} mm"
        return (
            f"SimResult(law={self.law!r}, condition={self.condition_name!r}{period}, seed={self.config['seed']}, "
            f"{rows} steps x {joints} joints, {outcome})"
        )

    @property
    def plane(self) -> np.ndarray:
        """The trajectory's plane axes (2, 3): horizontal, vertical (every result records them; a record from
        before planes followed the robot has none and ran in world x and z)."""
        plane = self.config["trajectory"].get("plane", {"horizontal": [1, 0, 0], "vertical": [0, 0, 1]})
        return np.array([plane["horizontal"], plane["vertical"]], dtype=np.float64)


def simulate(
    law: str = "acc2",
    *,
    robot: Optional[Robot] = None,
    config: _Overrides = None,
    mcap: Optional[str] = None,
    **options: Any,
) -> SimResult:
    """Runs one experiment in Rust (GIL released) and returns its :class:`SimResult`.

    Either a complete ``config`` (from :func:`experiment_config`, or a result's ``config``, which reruns that
    result on the robot it records), or ``law`` and the keyword ``options`` of :func:`experiment_config`
    (``condition``, ``period``, ``trajectory``, ``gains``, ``seed``, ``model_error``). ``robot`` defaults to the
    bundled arm (with ``config``: the robot the config describes; a different one is an error); ``mcap`` writes
    a log for Foxglove. ``gains`` may also be a gains file (a path, or ``"bundled:sarcos-hydraulic"``:
    :mod:`taskspace.gains_file`), whose tuned gains of ``law`` are used after checking that the file was tuned
    for the robot.
    """
    if isinstance(options.get("gains"), (str, os.PathLike)):
        from .gains_file import gains_for

        options["gains"] = gains_for(options["gains"], law, _robot_arg("simulate", robot))
    if config is not None:
        if options:
            raise _native.TaskspaceError(f"simulate: give config or options, not both (got {sorted(options)})")
        config = dict(config)
        if "robot" not in config and robot is not None:
            config["robot"] = robot.description()
        normalized = json.loads(_native.normalize_config(json.dumps(config, allow_nan=False)))
        robot = robot if robot is not None else robot_from_description(normalized["robot"])
    else:
        normalized = experiment_config(law, robot=robot, **options)
        robot = _robot_arg("simulate", robot)
    text = json.dumps(normalized, allow_nan=False)
    config_text, metrics_text, series = _native.run_experiment(robot, text, None if mcap is None else str(mcap))
    return SimResult(config=json.loads(config_text), metrics=Metrics.from_dict(json.loads(metrics_text)), **series)


def robot_label(description: Mapping[str, Any]) -> str:
    """A robot's short label for tables and sweep records: its name and the first 12 hex digits of its URDF's
    SHA-256 (``sarcos_master_arm@1f2e...``)."""
    return f"{description.get('name', '')}@{description.get('urdf_sha256', '')[:12]}"


_DEFAULT_ROBOT: list = []


def _default_robot() -> Robot:
    if not _DEFAULT_ROBOT:
        _DEFAULT_ROBOT.append(Robot.default_arm())
    return _DEFAULT_ROBOT[0]


class Table:
    """The paper's Table I: every law at every speed under one condition (``taskspace_sim::Table``)."""

    def __init__(self, data: Union[str, Mapping[str, Any]]):
        self._json = data if isinstance(data, str) else json.dumps(data, allow_nan=False)
        self._data = json.loads(self._json)

    @property
    def condition(self) -> dict:
        return self._data["condition"]

    @property
    def gains(self) -> dict:
        return self._data["gains"]

    @property
    def robot(self) -> dict:
        """The robot's description."""
        return self._data["robot"]

    @property
    def seed(self) -> int:
        return self._data["seed"]

    @property
    def entries(self) -> list:
        """One dict per run: ``law``, ``paper_number``, ``period`` and the metrics."""
        numbers = {name: number for name, number, _d, _e in _native.laws()}
        return [
            {"law": e["law"], "paper_number": numbers[e["law"]], "period": e["period"], **e["metrics"]}
            for e in self._data["entries"]
        ]

    def get(self, law: str, period: float) -> Metrics:
        """The metrics of ``law`` at ``period``."""
        name = _native.law_name(str(law))
        for e in self._data["entries"]:
            if e["law"] == name and e["period"] == period:
                return Metrics.from_dict(e["metrics"])
        raise KeyError(f"no entry for law {name!r} at period {period!r} in this table")

    def to_markdown(self) -> str:
        """RMS task error [mm] like the paper's Table I (a row per speed, a column per law), then in the same
        layout the posture error |q - q_rest| [rad] and the joint-limit excursions (time beyond, worst excess)."""
        return _native.table_markdown(self._json)

    def to_csv(self) -> str:
        """One row per run with every metric."""
        return _native.table_csv(self._json)

    def to_json(self) -> str:
        """The whole table with its configuration."""
        return _native.table_json(self._json)

    def to_dataframe(self):
        """The entries as a pandas DataFrame (one row per run), with the condition and seed as columns."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Table.to_dataframe needs pandas: pip install pandas") from e
        frame = pd.DataFrame(self.entries)
        frame.insert(0, "condition", self.condition["name"])
        frame.insert(1, "robot", robot_label(self.robot))
        frame["seed"] = self.seed
        return frame

    def __repr__(self) -> str:
        return self.to_markdown()

    def __reduce__(self):
        return (Table, (self._json,))


def table(
    condition: Union[str, Mapping[str, Any]] = "ideal",
    *,
    laws: Optional[Iterable[str]] = None,
    periods: Sequence[float] = PAPER_PERIODS,
    gains: Union[None, Mapping[str, Any], str, "os.PathLike[str]"] = None,
    seed: int = 1,
    model_error: Optional[float] = None,
    robot: Optional[Robot] = None,
) -> Table:
    """Runs Table I in Rust (all runs in parallel, GIL released): ``laws`` (default all eight) x ``periods``
    (default 8, 4, 2 s) on the figure-8 under one condition, all runs with the same seed, on ``robot`` (default
    the bundled arm) with its :func:`default_gains` overridden by ``gains``.

    ``gains``: overrides of the default gains for every law, or a gains file (a path or ``"bundled:NAME"``, see
    :mod:`taskspace.gains_file`, checked against ``robot``) whose tuned gains each law then runs with; every law
    asked for must be in it. The table records them (``gains_by_law``)."""
    robot = _robot_arg("table", robot)
    names = [_native.law_name(str(law)) for law in (LAWS if laws is None else laws)]
    per_law = None
    if isinstance(gains, (str, os.PathLike)):
        from .gains_file import gains_for, read_gains_file

        content = read_gains_file(gains, robot)
        per_law = {name: gains_for(content, name, robot) for name in names}
        gains = None
    cfg = experiment_config("acc2", robot=robot, condition=condition, gains=gains, seed=seed, model_error=model_error)

    def run(gains_dict: Mapping[str, Any], laws_run: Sequence[str]) -> dict:
        text = _native.run_table(
            robot,
            json.dumps(cfg["condition"], allow_nan=False),
            json.dumps(gains_dict, allow_nan=False),
            int(seed),
            list(laws_run),
            [float(p) for p in periods],
        )
        return json.loads(text)

    if per_law is None:
        return Table(run(cfg["gains"], names))
    data = None
    for name in names:
        part = run(per_law[name], [name])
        if data is None:
            data = {**part, "gains": cfg["gains"], "entries": [], "gains_by_law": {}}
        data["entries"].extend(part["entries"])
        data["gains_by_law"][name] = part["gains"]
    return Table(data)
