//! Gains as data: checking a gains dict, and gains by meaning ([`ClosedLoopSpec`] converted per law).

use pyo3::prelude::*;
use taskspace_controllers::{ClosedLoopSpec, Gains};

use crate::errors::control_error;
use crate::model::PyModel;
use crate::sim::{from_json, law_arg, to_json};

/// Checks gains (JSON of `Gains`: every field known, finite, non-negative, per-joint vectors of one length) and
/// returns them normalised (every field written out).
#[pyfunction]
pub fn normalize_gains(gains: &str) -> PyResult<String> {
    let gains: Gains = from_json("gains", gains)?;
    gains.validate(gains.kqd.len()).map_err(|e| control_error("gains", &e))?;
    to_json("gains", &gains)
}

/// The gains of `law` that realise the closed-loop specification `spec` (JSON of `ClosedLoopSpec`) on `model`
/// (the controller's model) with the inertia at `base`'s `q_rest`, on top of `base` (JSON of `Gains`). Returns
/// the JSON of the `Conversion`: `law`, `gains`, `realised`, `posture_stiffness`.
#[pyfunction]
pub fn closed_loop_gains(py: Python<'_>, law: &str, model: &Bound<'_, PyModel>, spec: &str, base: &str) -> PyResult<String> {
    let law = law_arg("closed_loop_gains", law)?;
    let spec: ClosedLoopSpec = from_json("closed-loop specification", spec)?;
    let base: Gains = from_json("gains", base)?;
    let model = model.get().model.clone();
    let conversion = py.detach(|| spec.convert(law, &model, &base)).map_err(|e| control_error("closed_loop_gains", &e))?;
    to_json("closed-loop conversion", &conversion)
}

/// Checks the text of a gains file (`taskspace_sim::gains_file::GainsFile`: every field known, the gains
/// valid); `source` names it in the error.
#[pyfunction]
pub fn check_gains_file(text: &str, source: &str) -> PyResult<()> {
    taskspace_sim::gains_file::GainsFile::from_json(text, source).map(|_| ()).map_err(|e| crate::sim::sim_error("gains file", &e))
}

/// The text of the bundled gains file `name` (`sarcos-hydraulic`, with or without `bundled:`), compiled in like
/// the bundled URDFs (`taskspace_sim::gains_file::GainsFile::bundled`).
#[pyfunction]
pub fn bundled_gains(name: &str) -> PyResult<&'static str> {
    taskspace_sim::gains_file::GainsFile::bundled_text(name).map_err(|e| crate::sim::sim_error("bundled gains", &e))
}

/// The names of the bundled gains files, `ROBOT-CONDITION`.
#[pyfunction]
pub fn bundled_gains_names() -> Vec<&'static str> {
    taskspace_sim::gains_file::BUNDLED_GAINS.to_vec()
}

/// The default closed-loop specification as JSON.
#[pyfunction]
pub fn closed_loop_spec_json() -> PyResult<String> {
    to_json("closed-loop specification", &ClosedLoopSpec::default())
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(normalize_gains, m)?)?;
    m.add_function(wrap_pyfunction!(closed_loop_gains, m)?)?;
    m.add_function(wrap_pyfunction!(closed_loop_spec_json, m)?)?;
    m.add_function(wrap_pyfunction!(check_gains_file, m)?)?;
    m.add_function(wrap_pyfunction!(bundled_gains, m)?)?;
    m.add_function(wrap_pyfunction!(bundled_gains_names, m)?)?;
    Ok(())
}
