//! The excitation designer (Rust `taskspace_sim::identification::excitation`): a finite Fourier series per
//! joint, chosen among seeded random candidates for the smallest condition number of the base-parameter regressor,
//! for some of the joints (the others held at a posture), starting at rest if asked. The Python layer
//! (`taskspace/excitation.py`) builds the arguments, samples the series and writes it out.

use pyo3::prelude::*;
use taskspace_sim::identification::{design_excitation_of, BaseParameters, ExcitationConfig, ExcitedJoints};
use taskspace_sim::SimError;

use crate::errors::guard;
use crate::model::PyModel;
use crate::sim::{parse, sim_error, to_json};

/// Designs an excitation for `model`: the joints where `moving` is true move, the others stay at `hold` (rad, one
/// per joint); `start_at_rest` makes the moving joints start (and end each period) with no speed or
/// acceleration. `config` is the JSON of an `ExcitationConfig` (`{}` for the defaults), `coulomb_width` the
/// `v_s` of the Coulomb basis `tanh(q̇ / v_s)`, `seed` the candidates' seed; GIL released. Returns the JSON of
/// `{"excitation": Excitation, "base_parameters": r}` (`r`: how many base parameters such motions excite).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn design_excitation(
    py: Python<'_>,
    model: &Bound<'_, PyModel>,
    moving: Vec<bool>,
    hold: Vec<f64>,
    start_at_rest: bool,
    config: &str,
    coulomb_width: f64,
    seed: u64,
) -> PyResult<String> {
    let config: ExcitationConfig = parse("design_excitation", "config", config)?;
    let model = &model.get().model;
    let joints = ExcitedJoints { moving, hold, start_at_rest };
    let (excitation, rank) = py
        .detach(|| {
            guard("design_excitation", || {
                joints.validate(model, &config)?;
                let base = BaseParameters::find_moving(model, seed, &joints.moving, &joints.hold)?;
                Ok::<_, SimError>((design_excitation_of(model, &base, &config, coulomb_width, seed, &joints)?, base.rank()))
            })
        })?
        .map_err(|e| sim_error("design_excitation", &e))?;
    to_json("excitation", &serde_json::json!({ "excitation": excitation, "base_parameters": rank }))
}

/// Registers the functions of this module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(design_excitation, m)?)?;
    Ok(())
}
