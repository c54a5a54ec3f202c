//! Python exceptions of the package and the guard that keeps every panic on the Rust side.
//!
//! | Python exception | raised for |
//! |---|---|
//! | `TaskspaceError(ValueError)` | any invalid input the Rust crates reject: a wrong length, NaN, an unknown frame |
//! | `UrdfError(TaskspaceError)` | a URDF that cannot be parsed or does not describe a valid tree |
//! | `FileNotFoundError` | a URDF path that does not exist |
//! | `ValueError` | an argument that is not a float64 numpy array of the expected shape |
//! | `RuntimeError` | a panic inside Rust (a bug): caught here, never unwound into Python |

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use taskspace_controllers::ControlError;
use taskspace_dynamics::Error;

pyo3::create_exception!(
    taskspace,
    TaskspaceError,
    PyValueError,
    "An input that taskspace rejects: a wrong size, a NaN or infinity, an unknown frame, joint or law. A ValueError."
);
pyo3::create_exception!(
    taskspace,
    UrdfError,
    TaskspaceError,
    "A URDF that cannot be parsed or does not describe a valid kinematic tree (the message names the file, link or joint)."
);

/// A dynamics error as a Python exception: model-building errors become `UrdfError`, the rest `TaskspaceError`.
/// `context` (the function, and the sample of a batch) goes first in the message.
pub(crate) fn dynamics_error(context: &str, err: &Error) -> PyErr {
    let msg = if context.is_empty() { err.to_string() } else { format!("{context}: {err}") };
    match err {
        Error::DimensionMismatch { .. }
        | Error::NonFinite { .. }
        | Error::UnknownFrame(_)
        | Error::UnknownJoint(_)
        | Error::InvalidArmature { .. }
        | Error::NotPositiveDefinite { .. } => TaskspaceError::new_err(msg),
        _ => UrdfError::new_err(msg),
    }
}

/// A controller error as a Python exception (`TaskspaceError`, or `UrdfError` for a model-building error).
pub(crate) fn control_error(context: &str, err: &ControlError) -> PyErr {
    match err {
        ControlError::Dynamics(e) => dynamics_error(context, e),
        _ => TaskspaceError::new_err(if context.is_empty() { err.to_string() } else { format!("{context}: {err}") }),
    }
}

/// Reads a whole file, with Python's exceptions: `FileNotFoundError` for a missing one, `OSError` otherwise;
/// the message names what the file was for (`"URDF"`, `"MCAP"`) and the path.
pub(crate) fn read_file(what: &str, path: &std::path::Path) -> PyResult<Vec<u8>> {
    std::fs::read(path).map_err(|e| {
        let msg = format!("cannot read {what} file {}: {e}", path.display());
        if e.kind() == std::io::ErrorKind::NotFound {
            PyFileNotFoundError::new_err(msg)
        } else {
            PyOSError::new_err(msg)
        }
    })
}

/// Runs `f`, turning a panic into an `Err` that names the function; a panic never crosses into Python.
pub(crate) fn guard<T>(what: &str, f: impl FnOnce() -> T) -> Result<T, Panic> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        let reason = if let Some(s) = payload.downcast_ref::<&str>() {
            (*s).to_string()
        } else if let Some(s) = payload.downcast_ref::<String>() {
            s.clone()
        } else {
            "unknown panic payload".to_string()
        };
        Panic(format!("internal error in taskspace.{what} (a bug in taskspace, please report it): {reason}"))
    })
}

/// A caught panic's message.
#[derive(Debug)]
pub(crate) struct Panic(pub(crate) String);

impl From<Panic> for PyErr {
    fn from(p: Panic) -> PyErr {
        PyRuntimeError::new_err(p.0)
    }
}
