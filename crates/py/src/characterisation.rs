//! The actuator bench (Rust `taskspace_sim::characterise`): one joint's torque step response and closed-loop
//! torque frequency response under a condition's actuator. The Python layer (`taskspace/actuator.py`) builds the
//! arguments and turns the result into numpy arrays; `taskspace.analysis.bode_figure` plots it.

use pyo3::prelude::*;
use taskspace_sim::{characterise as bench_characterise, BenchConfig, Condition, Load};

use crate::errors::guard;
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

/// Registers the functions of this module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(characterise, m)?)?;
    Ok(())
}
