//! The actuator on the bench and against a record: one joint's torque step response and closed-loop torque
//! frequency response under a condition's actuator (Rust `taskspace_sim::characterise`; the Python layer
//! `taskspace/actuator.py` turns the result into numpy arrays, `taskspace.analysis.bode_figure` plots it), and
//! the torque a condition's actuator delivers under a log's commands and joint motion (Rust
//! `taskspace_sim::replay_actuator`; `taskspace.twin.identify_hydraulic` fits the servo with it).

use numpy::{PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use taskspace_sim::{characterise as bench_characterise, replay_actuator as replay, BenchConfig, Condition, Load, RecordedRun};

use crate::arrays::{fixed_array, float64_array};
use crate::errors::guard;
use crate::model::PyModel;
use crate::sim::{parse, sim_error, to_json, PyRobot};

/// Measures joint `joint` of `robot` at the posture `q` with the plant of `condition` (JSON of a `Condition`),
/// the load `load` (JSON of a `Load`: `{"kind": "blocked"}`, `{"kind": "inertia", "inertia": null}` for the
/// arm's own `M(q)_ii`, `{"kind": "driven", "speed": rad/s}`) and the bench settings `bench` (JSON of a
/// `BenchConfig`); GIL released. Returns the JSON of a `Characterisation`. The joint index and the posture's
/// length are checked by the bench.
#[pyfunction]
pub fn characterise(
    py: Python<'_>,
    robot: &Bound<'_, PyRobot>,
    condition: &str,
    joint: usize,
    load: &str,
    bench: &str,
    q: Vec<f64>,
) -> PyResult<String> {
    let condition: Condition = parse("characterise", "condition", condition)?;
    let load: Load = parse("characterise", "load", load)?;
    let bench: BenchConfig = parse("characterise", "bench", bench)?;
    let model = &robot.get().robot.model;
    let result = py
        .detach(|| guard("characterise", || bench_characterise(model, &condition.plant, &q, joint, load, &bench)))?
        .map_err(|e| sim_error("characterise", &e))?;
    to_json("characterisation", &result)
}

/// The torque the actuator of `condition`'s plant (JSON of a `Condition`) delivers to `model`'s joints under
/// the commands `tau_cmd` while they move as `q`, `v` say (float64 arrays of shape `(N, nv)`, one row per
/// `period` seconds, each command held until the next row), starting from its steady state delivering
/// `start_torque` (`(nv,)`); GIL released. Returns the `(N, nv)` delivered torque.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn replay_actuator<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyModel>,
    condition: &str,
    period: f64,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    tau_cmd: &Bound<'py, PyAny>,
    start_torque: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    const FUNC: &str = "replay_actuator";
    let condition: Condition = parse(FUNC, "condition", condition)?;
    let model = &model.get().model;
    let n = model.nv();
    let rows = float64_array(FUNC, "q", q, &format!("(N, {n})"))?.shape().first().copied().unwrap_or(0);
    let shape = [rows, n];
    let (q, v, command) = (fixed_array(FUNC, "q", q, &shape)?, fixed_array(FUNC, "v", v, &shape)?, fixed_array(FUNC, "tau_cmd", tau_cmd, &shape)?);
    let start_torque = fixed_array(FUNC, "start_torque", start_torque, &[n])?;
    let run = RecordedRun { period, q: &q, v: &v, command: &command, start_torque: &start_torque };
    let delivered = py.detach(|| guard(FUNC, || replay(model, &condition.plant, &run)))?.map_err(|e| sim_error(FUNC, &e))?;
    Ok(numpy::PyArray1::from_vec(py, delivered).reshape([rows, n])?)
}

/// Registers the functions of this module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(characterise, m)?)?;
    m.add_function(wrap_pyfunction!(replay_actuator, m)?)?;
    Ok(())
}
