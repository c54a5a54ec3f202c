//! The eight control laws (Rust crate `taskspace_controllers`) by name: `taskspace.Controller`.

use std::sync::Mutex;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use taskspace_controllers::{DynamicsTerms, Gains, Law, StepInput, Task, TaskController};

use crate::arrays::{fixed_array, fixed_vector};
use crate::errors::{control_error, guard, TaskspaceError};
use crate::model::PyModel;
use crate::sim::{json_arg, json_value, law_arg, to_json};

/// One of the eight task-space laws of Nakanishi et al. (2005) with its own model of the robot, stepped at the
/// control rate: `tau = controller.step(q, qdot, x_d, xdot_d, xddot_d, dt)`.
///
/// `law` is a short name (`vel-int`, `vel`, `hsu`, `acc1`, `acc2`, `khatib`, `dyn1`, `dyn2`) or the paper's
/// number; `gains` a dict (or JSON text) of `Gains` fields, missing fields taking the defaults. The task is the position of the point
/// at `offset` on `frame` (m = 3), or with `pose=True` the pose of `frame` (m = 6; `x_d` is then
/// `[x, y, z, w, qx, qy, qz]`). Each step releases the GIL; a controller may be used from one thread at a time
/// (another thread's concurrent step raises `TaskspaceError`).
#[pyclass(frozen, name = "Controller", module = "taskspace")]
pub struct PyController {
    inner: Mutex<Box<dyn TaskController + Send>>,
    law: Law,
    n: usize,
    m: usize,
    coordinates: usize,
}

impl PyController {
    fn with<R>(&self, what: &str, f: impl FnOnce(&mut Box<dyn TaskController + Send>) -> R) -> PyResult<R> {
        let mut guard = match self.inner.try_lock() {
            Ok(g) => g,
            Err(std::sync::TryLockError::Poisoned(p)) => p.into_inner(),
            Err(std::sync::TryLockError::WouldBlock) => {
                return Err(TaskspaceError::new_err(format!(
                    "Controller.{what}: the controller is being stepped by another thread (a controller has state: \
                     use one per thread)"
                )))
            }
        };
        Ok(f(&mut guard))
    }
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (law, model, frame, gains = None, pose = false, offset = None))]
    fn new(
        py: Python<'_>,
        law: &str,
        model: &Bound<'_, PyModel>,
        frame: &str,
        gains: Option<&Bound<'_, PyAny>>,
        pose: bool,
        offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let law = law_arg("Controller", law)?;
        let gains: Gains = match gains {
            Some(g) => crate::sim::parse("Controller", "gains", &json_arg("gains", g)?)?,
            None => Gains::default(),
        };
        let task = if pose {
            if offset.is_some() {
                return Err(TaskspaceError::new_err("Controller: offset applies to a position task, not to pose=True"));
            }
            Task::pose(frame)
        } else {
            let offset = match offset {
                Some(o) => {
                    let v = fixed_vector("Controller", "offset", o, 3)?;
                    [v[0], v[1], v[2]]
                }
                None => [0.0; 3],
            };
            Task::Position { frame: frame.to_string(), offset }
        };
        let (m, coordinates) = (task.dim(), task.coordinates());
        let rust_model = model.get().model.clone();
        let n = rust_model.nv();
        let controller = py
            .detach(|| guard("Controller", || law.build(rust_model, task, gains)))?
            .map_err(|e| control_error("Controller", &e))?;
        Ok(PyController { inner: Mutex::new(controller), law, n, m, coordinates })
    }

    /// Joint torques (n,) for one sampling instant: measured `q`, `qdot` (n,), the reference `x_d` (3, or 7 for
    /// a pose), `xdot_d`, `xddot_d` (m,), the period `dt` (s); optionally a measured task position `x` and
    /// velocity `xdot` (e.g. from vision), used for the task error instead of the kinematics of `q`; optionally
    /// `terms`, the dynamics and task kinematics the caller already has for this state (from MuJoCo, or a
    /// robot's own model), used instead of the controller's model: a dict with `mass_matrix` (n, n), `bias`
    /// (n,) (C q̇ + g, MuJoCo's `qfrc_bias`), `x` (3 or 7), `jacobian` (m, n), `jdot_qdot` (m,), and `jdot`
    /// (m, n) for law 3 with the analytic J̇† (the Rust `DynamicsTerms`; law 1 refuses terms).
    #[pyo3(signature = (q, qdot, x_d, xdot_d, xddot_d, dt, x = None, xdot = None, terms = None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qdot: &Bound<'py, PyAny>,
        x_d: &Bound<'py, PyAny>,
        xdot_d: &Bound<'py, PyAny>,
        xddot_d: &Bound<'py, PyAny>,
        dt: f64,
        x: Option<&Bound<'py, PyAny>>,
        xdot: Option<&Bound<'py, PyAny>>,
        terms: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let f = "Controller.step";
        let (n, m, c) = (self.n, self.m, self.coordinates);
        let q = fixed_vector(f, "q", q, n)?;
        let qdot = fixed_vector(f, "qdot", qdot, n)?;
        let x_d = fixed_vector(f, "x_d", x_d, c)?;
        let xdot_d = fixed_vector(f, "xdot_d", xdot_d, m)?;
        let xddot_d = fixed_vector(f, "xddot_d", xddot_d, m)?;
        let feedback = match (x, xdot) {
            (Some(x), Some(xdot)) => Some((fixed_vector(f, "x", x, c)?, fixed_vector(f, "xdot", xdot, m)?)),
            (None, None) => None,
            _ => return Err(TaskspaceError::new_err(format!("{f}: give both x and xdot (a task measurement), or neither"))),
        };
        let terms = terms.map(|d| OwnedTerms::from_dict(f, d, n, m, c)).transpose()?;
        let mut tau = vec![0.0; n];
        let result = py.detach(|| {
            guard(f, || {
                self.with("step", |c| {
                    let mut input = StepInput::new(&q, &qdot, &x_d, &xdot_d, &xddot_d, dt);
                    if let Some((x, xdot)) = &feedback {
                        input = input.with_feedback(x, xdot);
                    }
                    if let Some(t) = &terms {
                        input = input.with_terms(t.view());
                    }
                    c.step(&input, &mut tau)
                })
            })
        })??;
        result.map_err(|e| control_error(f, &e))?;
        Ok(PyArray1::from_vec(py, tau))
    }

    /// Forgets the state of previous steps (laws 1, 2 and 3 with the numerical J̇† keep some).
    fn reset(&self) -> PyResult<()> {
        self.with("reset", |c| c.reset())
    }

    /// The law's short name.
    #[getter]
    fn law(&self) -> &'static str {
        self.law.short_name()
    }

    /// The law's number in the paper (1 to 8).
    #[getter]
    fn paper_number(&self) -> u8 {
        self.law.paper_number()
    }

    /// The paper's name of the law.
    #[getter]
    fn description(&self) -> &'static str {
        self.law.description()
    }

    /// The number of joints n.
    #[getter]
    fn nv(&self) -> usize {
        self.n
    }

    /// The task dimension m (3 or 6).
    #[getter]
    fn task_dim(&self) -> usize {
        self.m
    }

    /// The gains in use (a dict of every field).
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let gains = self.with("gains", |c| c.gains().clone())?;
        json_value(py, &to_json("gains", &gains)?)
    }

    /// The task error `x_d - x` (m,) of the last step.
    #[getter]
    fn task_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let e = self.with("task_error", |c| c.task_error().to_vec())?;
        Ok(PyArray1::from_vec(py, e))
    }

    /// What the regularisation did in the last step (`dls_damping`, `inertia_ridge`, `task_inertia_ridge`) and
    /// the posture cost, as a dict.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let report = self.with("report", |c| c.report())?;
        json_value(py, &to_json("report", &report)?)
    }

    /// Law 1's integrated reference posture `q_r` (n,) after the last step; None for the other laws.
    #[getter]
    fn reference_posture<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        let r = self.with("reference_posture", |c| c.reference_posture().map(<[f64]>::to_vec))?;
        Ok(r.map(|r| PyArray1::from_vec(py, r)))
    }

    fn __repr__(&self) -> String {
        format!("Controller('{}', law {}, nv={}, task_dim={})", self.law.short_name(), self.law.paper_number(), self.n, self.m)
    }
}

/// The `terms` dict of `Controller.step`, copied (row-major) with its shapes checked.
pub(crate) struct OwnedTerms {
    mass_matrix: Vec<f64>,
    bias: Vec<f64>,
    x: Vec<f64>,
    jacobian: Vec<f64>,
    jdot_qdot: Vec<f64>,
    jdot: Option<Vec<f64>>,
}

impl OwnedTerms {
    pub(crate) fn from_dict(f: &str, d: &Bound<'_, PyDict>, n: usize, m: usize, coordinates: usize) -> PyResult<Self> {
        const KEYS: [&str; 6] = ["mass_matrix", "bias", "x", "jacobian", "jdot_qdot", "jdot"];
        for key in d.keys() {
            let key: String = key.extract()?;
            if !KEYS.contains(&key.as_str()) {
                return Err(TaskspaceError::new_err(format!("{f}: terms has an unknown key '{key}' (keys: {})", KEYS.join(", "))));
            }
        }
        let get = |key: &str, shape: &[usize]| -> PyResult<Vec<f64>> {
            let value = d
                .get_item(key)?
                .ok_or_else(|| TaskspaceError::new_err(format!("{f}: terms has no '{key}' (it needs {})", KEYS[..5].join(", "))))?;
            fixed_array(f, &format!("terms['{key}']"), &value, shape)
        };
        Ok(OwnedTerms {
            mass_matrix: get("mass_matrix", &[n, n])?,
            bias: get("bias", &[n])?,
            x: get("x", &[coordinates])?,
            jacobian: get("jacobian", &[m, n])?,
            jdot_qdot: get("jdot_qdot", &[m])?,
            jdot: if d.contains("jdot")? { Some(get("jdot", &[m, n])?) } else { None },
        })
    }

    pub(crate) fn view(&self) -> DynamicsTerms<'_> {
        DynamicsTerms {
            mass_matrix: &self.mass_matrix,
            bias: &self.bias,
            x: &self.x,
            jacobian: &self.jacobian,
            jdot_qdot: &self.jdot_qdot,
            jdot: self.jdot.as_deref(),
        }
    }
}
