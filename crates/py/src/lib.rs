//! `taskspace._native`: the Rust side of the `taskspace` Python package.
//!
//! Thin bindings named after the Rust modules: [`model`] (`Model`, `Joint`, `Frame`), [`dynamics`] (one
//! function per algorithm of `taskspace_dynamics`, same names), [`controllers`] (`Controller`), [`stack`]
//! (`ConstrainedController`, `MetricLaw`, `TaskStack`: limits, the metric law, strict task priorities), [`sim`]
//! (`Robot`, one experiment, the Table I runner), [`plant`] (`Plant`: the simulated robot for a controller written in
//! Python), [`trajectory`] (`Trajectory`: the references' `x_d, ẋ_d, ẍ_d`), [`gains`] (checking gains, gains by
//! meaning), [`characterisation`] (the actuator bench and its replay against a log), [`excitation`] (the Fourier
//! excitation designer), [`identification`] (the inertial-parameter estimators on arrays) and [`mcap_read`] (MCAP
//! logs back into arrays). The checks and the GIL handling shared by all of them live in [`arrays`]; the exceptions
//! and the panic guard in [`errors`]. The pure-Python part of the package (`python/taskspace/`) imports from here.

mod arrays;
mod characterisation;
mod controllers;
mod dynamics;
mod errors;
mod excitation;
mod gains;
mod identification;
mod mcap_read;
mod model;
mod plant;
mod sim;
mod stack;
mod trajectory;

use pyo3::prelude::*;

/// The compiled core of taskspace: robot models and rigid-body dynamics.
#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("TaskspaceError", py.get_type::<errors::TaskspaceError>())?;
    m.add("UrdfError", py.get_type::<errors::UrdfError>())?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<model::PyJoint>()?;
    m.add_class::<model::PyFrame>()?;
    m.add_class::<controllers::PyController>()?;
    m.add_class::<plant::PyPlant>()?;
    m.add_class::<trajectory::PyTrajectory>()?;
    dynamics::register(m)?;
    sim::register(m)?;
    stack::register(m)?;
    gains::register(m)?;
    characterisation::register(m)?;
    excitation::register(m)?;
    identification::register(m)?;
    m.add_function(wrap_pyfunction!(mcap_read::read_mcap, m)?)?;
    Ok(())
}
