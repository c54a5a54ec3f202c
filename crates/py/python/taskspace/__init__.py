"""taskspace: task-space control of redundant robot arms, from Python.

The numerics are Rust (the ``taskspace`` crates); this package is a thin layer over them with float64 numpy
arrays in and out::

    import numpy as np
    import taskspace as ts

    model = ts.Model.from_urdf("models/panda_arm7.urdf")
    q = np.zeros(model.nv)
    tau = ts.rnea(model, q, q, q)                         # (7,)
    J = ts.frame_jacobian(model, q, "panda_hand_tcp")     # (6, 7), world-aligned
    Q = np.random.default_rng(0).uniform(-1, 1, (1000, model.nv))
    M = ts.crba(model, Q)                                 # (1000, 7, 7), one loop in Rust

    result = ts.simulate("khatib", condition="hydraulic", period=2.0)    # the default arm on the figure-8
    result.metrics.rms_error, result.t, result.x, result.x_d             # numpy time series
    print(ts.table("hydraulic").to_markdown())                           # the paper's Table I
    frame = ts.sweep(ts.grid(law=ts.LAWS, seed=range(4)), out="sweep.parquet")

    plant = ts.Plant("hydraulic")                     # your own controller against the simulated arm
    ref = ts.Trajectory.for_robot(plant.robot, ts.figure8(2.0))
    q, v = plant.measure()                            # the condition's sensors
    x_d, xd_d, xdd_d = ref.sample(plant.time)
    plant.advance(tau)                                # one control period: valve lag, friction, saturation

Modules: :mod:`taskspace.dynamics` (the algorithms, also at top level), :mod:`taskspace.sim` (experiments),
:mod:`taskspace.actuator` (the actuator bench: ``ts.characterise(3, "blocked", condition="sarcos")``),
:mod:`taskspace.sweeps`, :mod:`taskspace.mcap_log`, :mod:`taskspace.logs` (joint logs of any arm from MCAP, CSV
or Parquet, for identification), :mod:`taskspace.twin` (an arm's friction, actuator lag, sensor noise and delay
identified from such a log: ``ts.identify_twin(log, robot)``), :mod:`taskspace.inertia` (its rigid bodies' inertias
from the same log, and the URDF with them), :mod:`taskspace.excitation` (excitation trajectories to run on an arm
and log), :mod:`taskspace.analysis` (matplotlib plots) and
:mod:`taskspace.animation` (a run as a 3-D GIF; both imported on first use), and :mod:`taskspace.report` (the paper's whole study, ``import taskspace.report``). The command
line: ``python -m taskspace table --condition hydraulic --plot table.png``, ``python -m taskspace report``.

Errors: ``ValueError`` for an argument of the wrong type, dtype or shape; :class:`TaskspaceError` (a
``ValueError``) for inputs the Rust crates reject (NaN, unknown frame or law, invalid configuration);
:class:`UrdfError` (a ``TaskspaceError``) for an invalid robot; ``FileNotFoundError`` for a missing file.
"""

from . import actuator, dynamics, excitation, gains_file, inertia, logs, mcap_log, sim, sweeps, twin
from ._native import (
    ConstrainedController,
    Controller,
    Frame,
    Joint,
    MetricLaw,
    Model,
    Plant,
    Robot,
    TaskStack,
    TaskspaceError,
    Trajectory,
    UrdfError,
    __version__,
)
from .dynamics import *  # noqa: F401,F403  (the algorithms, also at top level like Pinocchio's)
from .dynamics import __all__ as _dynamics_all
from .actuator import Characterisation, characterise
from .mcap_log import McapLog, read_mcap
from .sim import (
    CONDITIONS,
    LAW_GROUPS,
    LAWS,
    PAPER_PERIODS,
    Metrics,
    SimResult,
    Table,
    closed_loop_gains,
    condition,
    default_gains,
    experiment_config,
    figure8,
    simulate,
    table,
)
from .sweeps import grid, sweep
from .twin import identify_twin

__all__ = [
    "CONDITIONS",
    "Characterisation",
    "ConstrainedController",
    "Controller",
    "Frame",
    "Joint",
    "LAW_GROUPS",
    "LAWS",
    "McapLog",
    "MetricLaw",
    "Metrics",
    "Model",
    "PAPER_PERIODS",
    "Plant",
    "Robot",
    "SimResult",
    "Table",
    "TaskStack",
    "TaskspaceError",
    "Trajectory",
    "UrdfError",
    "__version__",
    "actuator",
    "characterise",
    "closed_loop_gains",
    "condition",
    "default_gains",
    "dynamics",
    "excitation",
    "experiment_config",
    "figure8",
    "gains_file",
    "logs",
    "grid",
    "identify_twin",
    "inertia",
    "mcap_log",
    "read_mcap",
    "sim",
    "simulate",
    "sweep",
    "sweeps",
    "table",
    "twin",
    *_dynamics_all,
]


def __getattr__(name):
    # matplotlib is optional: the plotting and animation modules load on first use.
    if name in ("analysis", "animation"):
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'taskspace' has no attribute {name!r}")
