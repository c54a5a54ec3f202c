//! Beyond the eight laws (Rust module `taskspace_controllers::stack`): any law within joint limits
//! (`ConstrainedController`), the Gauss-principle law with a metric (`MetricLaw`) and strict task priorities
//! (`TaskStack`).
//!
//! The first two step like `Controller` (same arguments, same checks); the stack takes one reference per task.
//! Every argument is checked before the GIL is released; a bad one raises a `ValueError` (a wrong array shape or
//! dtype) or a `TaskspaceError` (an unknown frame, task kind, metric or key, a bad limit or gain) naming it.

use std::sync::{Mutex, MutexGuard, TryLockError};

use nalgebra::DMatrix;
use numpy::{PyArray1, PyUntypedArray};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use taskspace_controllers::{
    Constrained, Gains, Limits, Metric, MetricLaw, Nominal, Regularization, StackInput, StackLevel, StackTask,
    StepInput, Task, TaskController, TaskReference, TaskStack,
};
use taskspace_dynamics::Model;

use crate::arrays::{fixed_array, fixed_vector};
use crate::controllers::OwnedTerms;
use crate::errors::{control_error, guard, TaskspaceError};
use crate::model::PyModel;
use crate::sim::{json_arg, json_value, law_arg, parse, to_json};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyConstrained>()?;
    m.add_class::<PyMetricLaw>()?;
    m.add_class::<PyTaskStack>()?;
    Ok(())
}

/// The braking deceleration (rad/s²) of the default limits: what the Rust tests and `stack_timing` use.
const DEFAULT_BRAKING: f64 = 20.0;

/// Locks a stepped object; another thread's concurrent use is an error, not a wait.
fn lock<'a, T>(m: &'a Mutex<T>, class: &str, what: &str) -> PyResult<MutexGuard<'a, T>> {
    match m.try_lock() {
        Ok(g) => Ok(g),
        Err(TryLockError::Poisoned(p)) => Ok(p.into_inner()),
        Err(TryLockError::WouldBlock) => Err(TaskspaceError::new_err(format!(
            "{class}.{what}: the controller is being stepped by another thread (a controller has state: use one per \
             thread)"
        ))),
    }
}

/// The task of `Controller`'s `frame`, `pose`, `offset` arguments.
fn task_arg(f: &str, frame: &str, pose: bool, offset: Option<&Bound<'_, PyAny>>) -> PyResult<Task> {
    if pose {
        if offset.is_some() {
            return Err(TaskspaceError::new_err(format!("{f}: offset applies to a position task, not to pose=True")));
        }
        return Ok(Task::pose(frame));
    }
    let offset = match offset {
        Some(o) => {
            let v = fixed_vector(f, "offset", o, 3)?;
            [v[0], v[1], v[2]]
        }
        None => [0.0; 3],
    };
    Ok(Task::Position { frame: frame.to_string(), offset })
}

fn gains_arg(f: &str, gains: Option<&Bound<'_, PyAny>>) -> PyResult<Gains> {
    match gains {
        Some(g) => parse(f, "gains", &json_arg("gains", g)?),
        None => Ok(Gains::default()),
    }
}

/// A vector inside a dict (limits, a task): a float64 array of shape (len,), or a sequence of len numbers.
fn dict_vector(f: &str, name: &str, obj: &Bound<'_, PyAny>, len: usize) -> PyResult<Vec<f64>> {
    if obj.cast::<PyUntypedArray>().is_ok() {
        return fixed_vector(f, name, obj, len);
    }
    let v: Vec<f64> = obj.extract().map_err(|_| {
        TaskspaceError::new_err(format!("{f}: {name} must be a float64 array of shape ({len},) or a list of {len} numbers"))
    })?;
    if v.len() != len {
        return Err(TaskspaceError::new_err(format!("{f}: {name} must have {len} numbers, got {}", v.len())));
    }
    Ok(v)
}

/// A per-joint value: one number for every joint, or a vector of n.
fn per_joint(f: &str, name: &str, obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    if obj.cast::<PyUntypedArray>().is_err() {
        if let Ok(x) = obj.extract::<f64>() {
            return Ok(vec![x; n]);
        }
    }
    dict_vector(f, name, obj, n)
}

fn check_keys(f: &str, what: &str, d: &Bound<'_, PyDict>, keys: &[&str]) -> PyResult<()> {
    for key in d.keys() {
        let key: String = key.extract().map_err(|_| TaskspaceError::new_err(format!("{f}: {what} keys must be strings")))?;
        if !keys.contains(&key.as_str()) {
            return Err(TaskspaceError::new_err(format!("{f}: {what} has an unknown key '{key}' (keys: {})", keys.join(", "))));
        }
    }
    Ok(())
}

/// The measured state, the reference and the optional task measurement and terms of one step, checked and copied.
struct StepArgs {
    q: Vec<f64>,
    qdot: Vec<f64>,
    x_d: Vec<f64>,
    xdot_d: Vec<f64>,
    xddot_d: Vec<f64>,
    dt: f64,
    feedback: Option<(Vec<f64>, Vec<f64>)>,
    terms: Option<OwnedTerms>,
}

impl StepArgs {
    #[allow(clippy::too_many_arguments)]
    fn new(
        f: &str,
        (n, m, c): (usize, usize, usize),
        q: &Bound<'_, PyAny>,
        qdot: &Bound<'_, PyAny>,
        x_d: &Bound<'_, PyAny>,
        xdot_d: &Bound<'_, PyAny>,
        xddot_d: &Bound<'_, PyAny>,
        dt: f64,
        x: Option<&Bound<'_, PyAny>>,
        xdot: Option<&Bound<'_, PyAny>>,
        terms: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let feedback = match (x, xdot) {
            (Some(x), Some(xdot)) => Some((fixed_vector(f, "x", x, c)?, fixed_vector(f, "xdot", xdot, m)?)),
            (None, None) => None,
            _ => return Err(TaskspaceError::new_err(format!("{f}: give both x and xdot (a task measurement), or neither"))),
        };
        Ok(StepArgs {
            q: fixed_vector(f, "q", q, n)?,
            qdot: fixed_vector(f, "qdot", qdot, n)?,
            x_d: fixed_vector(f, "x_d", x_d, c)?,
            xdot_d: fixed_vector(f, "xdot_d", xdot_d, m)?,
            xddot_d: fixed_vector(f, "xddot_d", xddot_d, m)?,
            dt,
            feedback,
            terms: terms.map(|d| OwnedTerms::from_dict(f, d, n, m, c)).transpose()?,
        })
    }

    fn input(&self) -> StepInput<'_> {
        let mut input = StepInput::new(&self.q, &self.qdot, &self.x_d, &self.xdot_d, &self.xddot_d, self.dt);
        if let Some((x, xdot)) = &self.feedback {
            input = input.with_feedback(x, xdot);
        }
        if let Some(t) = &self.terms {
            input = input.with_terms(t.view());
        }
        input
    }
}

/// Runs one step with the GIL released and returns the torques.
fn run_step<'py>(
    py: Python<'py>,
    f: &str,
    n: usize,
    step: impl FnOnce(&mut [f64]) -> PyResult<Result<(), taskspace_controllers::ControlError>> + Send,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let mut tau = vec![0.0; n];
    let result = py.detach(|| guard(f, || step(&mut tau)))??;
    result.map_err(|e| control_error(f, &e))?;
    Ok(PyArray1::from_vec(py, tau))
}

// ---------------------------------------------------------------------------------------------------------------
// ConstrainedController

/// Two (n,) arrays: `(lo, hi)`.
type ArrayPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

const LIMIT_KEYS: [&str; 5] = ["torque", "velocity", "lower", "upper", "braking"];

/// The limits of `ConstrainedController`: the model's URDF limits with `braking` 20 rad/s², each field replaced
/// by the dict's entry or the keyword's array.
fn limits_arg(f: &str, model: &Model, dict: Option<&Bound<'_, PyAny>>, kw: [Option<&Bound<'_, PyAny>>; 5]) -> PyResult<Limits> {
    let n = model.nv();
    let mut limits = Limits::from_model(model, DEFAULT_BRAKING);
    let mut given: Vec<(String, Bound<'_, PyAny>)> = Vec::new();
    if let Some(d) = dict {
        if kw.iter().any(Option::is_some) {
            return Err(TaskspaceError::new_err(format!(
                "{f}: give the limits as a dict (limits=) or as keyword arrays (torque=, velocity=, ...), not both"
            )));
        }
        let d = d.cast::<PyDict>().map_err(|_| {
            TaskspaceError::new_err(format!("{f}: limits must be a dict with keys among {}", LIMIT_KEYS.join(", ")))
        })?;
        check_keys(f, "limits", d, &LIMIT_KEYS)?;
        for (k, v) in d.iter() {
            given.push((format!("limits['{}']", k.extract::<String>()?), v));
        }
    } else {
        for (key, v) in LIMIT_KEYS.iter().zip(kw) {
            if let Some(v) = v {
                given.push((key.to_string(), v.clone()));
            }
        }
    }
    for (name, v) in &given {
        let field = name.trim_start_matches("limits['").trim_end_matches("']");
        let target = match field {
            "torque" => &mut limits.torque,
            "velocity" => &mut limits.velocity,
            "lower" => &mut limits.lower,
            "upper" => &mut limits.upper,
            _ => &mut limits.braking,
        };
        *target = if field == "braking" { per_joint(f, name, v, n)? } else { dict_vector(f, name, v, n)? };
    }
    limits.validate(n).map_err(|e| control_error(f, &e))?;
    Ok(limits)
}

fn limits_dict<'py>(py: Python<'py>, l: &Limits) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in LIMIT_KEYS.iter().zip([&l.torque, &l.velocity, &l.lower, &l.upper, &l.braking]) {
        d.set_item(k, PyArray1::from_slice(py, v))?;
    }
    Ok(d)
}

/// One of the eight laws with its command kept within joint limits (Rust `Constrained`): while the law's own
/// torque respects every limit it is returned unchanged; otherwise the command is the closest one (in the law's
/// metric) that respects `|tau| <= torque`, the velocity limits at the end of the step and the position limits
/// with `braking` deceleration kept in reserve; the task gives way, the limits never do.
///
/// `law`, `model`, `frame`, `gains`, `pose`, `offset` are those of `Controller`. The limits default to the model's
/// URDF limits (effort, velocity, lower, upper) with `braking` 20 rad/s² for every joint; replace any of them with
/// `limits={"torque": ..., ...}` or with the keyword arrays (n,) `torque`, `velocity`, `lower`, `upper` (`inf`: no
/// limit) and `braking` (n,) or one number. When the limits conflict (a joint past the point where braking can
/// stop it, torque too weak for the braking) `step` raises `TaskspaceError` ("no command respects the limits")
/// and returns no torque. `was_constrained` tells whether the last step needed the QP.
#[pyclass(frozen, name = "ConstrainedController", module = "taskspace")]
pub struct PyConstrained {
    inner: Mutex<Constrained>,
    law: &'static str,
    n: usize,
    m: usize,
    coordinates: usize,
}

#[pymethods]
impl PyConstrained {
    #[new]
    #[pyo3(signature = (law, model, frame, gains = None, pose = false, offset = None, limits = None, *, torque = None,
                        velocity = None, lower = None, upper = None, braking = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        law: &str,
        model: &Bound<'_, PyModel>,
        frame: &str,
        gains: Option<&Bound<'_, PyAny>>,
        pose: bool,
        offset: Option<&Bound<'_, PyAny>>,
        limits: Option<&Bound<'_, PyAny>>,
        torque: Option<&Bound<'_, PyAny>>,
        velocity: Option<&Bound<'_, PyAny>>,
        lower: Option<&Bound<'_, PyAny>>,
        upper: Option<&Bound<'_, PyAny>>,
        braking: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let f = "ConstrainedController";
        let law = law_arg(f, law)?;
        let gains = gains_arg(f, gains)?;
        let task = task_arg(f, frame, pose, offset)?;
        let rust_model = model.get().model.clone();
        let limits = limits_arg(f, &rust_model, limits, [torque, velocity, lower, upper, braking])?;
        let (n, m, coordinates) = (rust_model.nv(), task.dim(), task.coordinates());
        let inner = py
            .detach(|| guard(f, || Constrained::new(law, rust_model, task, gains, limits)))?
            .map_err(|e| control_error(f, &e))?;
        Ok(PyConstrained { inner: Mutex::new(inner), law: law.short_name(), n, m, coordinates })
    }

    /// Joint torques (n,) within the limits; the arguments are those of `Controller.step`. Raises
    /// `TaskspaceError` when no command respects the limits.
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
        let f = "ConstrainedController.step";
        let args = StepArgs::new(f, (self.n, self.m, self.coordinates), q, qdot, x_d, xdot_d, xddot_d, dt, x, xdot, terms)?;
        run_step(py, f, self.n, |tau| Ok(lock(&self.inner, "ConstrainedController", "step")?.step(&args.input(), tau)))
    }

    /// Forgets the state of previous steps.
    fn reset(&self) -> PyResult<()> {
        lock(&self.inner, "ConstrainedController", "reset")?.reset();
        Ok(())
    }

    /// Whether the last step had to solve the QP (the law's own command would have broken a limit).
    #[getter]
    fn was_constrained(&self) -> PyResult<bool> {
        Ok(lock(&self.inner, "ConstrainedController", "was_constrained")?.was_constrained())
    }

    /// The joint acceleration bounds `(lo, hi)` (n,) of the last step, from the velocity and position limits.
    #[getter]
    fn acceleration_bounds<'py>(&self, py: Python<'py>) -> PyResult<ArrayPair<'py>> {
        let c = lock(&self.inner, "ConstrainedController", "acceleration_bounds")?;
        let (lo, hi) = c.acceleration_bounds();
        Ok((PyArray1::from_slice(py, lo), PyArray1::from_slice(py, hi)))
    }

    /// The limits in use: a dict of (n,) arrays `torque`, `velocity`, `lower`, `upper`, `braking`.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        limits_dict(py, lock(&self.inner, "ConstrainedController", "limits")?.limits())
    }

    /// The law's short name.
    #[getter]
    fn law(&self) -> &'static str {
        self.law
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
        let gains = lock(&self.inner, "ConstrainedController", "gains")?.gains().clone();
        json_value(py, &to_json("gains", &gains)?)
    }

    /// The task error `x_d - x` (m,) of the last step.
    #[getter]
    fn task_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, lock(&self.inner, "ConstrainedController", "task_error")?.task_error()))
    }

    /// The law's regularisation report of the last step, as a dict.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let report = lock(&self.inner, "ConstrainedController", "report")?.report();
        json_value(py, &to_json("report", &report)?)
    }

    fn __repr__(&self) -> String {
        format!("ConstrainedController('{}', nv={}, task_dim={})", self.law, self.n, self.m)
    }
}

// ---------------------------------------------------------------------------------------------------------------
// MetricLaw

const METRICS: [(&str, Metric); 3] = [
    ("inverse_inertia", Metric::InverseInertia),
    ("inverse_inertia_squared", Metric::InverseInertiaSquared),
    ("identity", Metric::Identity),
];
const NOMINALS: [(&str, Nominal); 3] = [
    ("torque", Nominal::Torque),
    ("compensated_torque", Nominal::CompensatedTorque),
    ("compensated_acceleration", Nominal::CompensatedAcceleration),
];

fn named<T: Copy + PartialEq>(f: &str, what: &str, table: &[(&'static str, T)], name: &str) -> PyResult<T> {
    table.iter().find(|(n, _)| *n == name).map(|(_, v)| *v).ok_or_else(|| {
        let names: Vec<&str> = table.iter().map(|(n, _)| *n).collect();
        TaskspaceError::new_err(format!("{f}: unknown {what} '{name}' (one of: {})", names.join(", ")))
    })
}

fn name_of<T: Copy + PartialEq>(table: &[(&'static str, T)], value: T) -> &'static str {
    table.iter().find(|(_, v)| *v == value).map_or("?", |(n, _)| n)
}

/// The task-space law from Gauss' principle with metric `W` (Peters et al. 2005, the paper's ref. [16]; Rust
/// `MetricLaw`): `u = argmin ||u - u1||²_W` subject to the task acceleration. `metric` is `inverse_inertia`
/// (`W = M⁻¹`, operational space control), `inverse_inertia_squared` (`W = M⁻²`, resolved acceleration) or
/// `identity` (`W = I`, the smallest torque change); `nominal` is the command `u1` it stays closest to: `torque`
/// (`tau_null`), `compensated_torque` (`C + g + tau_null`) or `compensated_acceleration` (`C + g + M qdd0`).
/// `inverse_inertia` with `torque`, `compensated_torque`, `compensated_acceleration` is law 6 (`khatib`), 7
/// (`dyn1`), 8 (`dyn2`); `inverse_inertia_squared` with `compensated_acceleration` is law 4 (`acc1`). The other
/// arguments and `step` are those of `Controller`.
#[pyclass(frozen, name = "MetricLaw", module = "taskspace")]
pub struct PyMetricLaw {
    inner: Mutex<MetricLaw>,
    gains: Gains,
    n: usize,
    m: usize,
    coordinates: usize,
}

#[pymethods]
impl PyMetricLaw {
    #[new]
    #[pyo3(signature = (metric, model, frame, nominal = "compensated_acceleration", gains = None, pose = false, offset = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        metric: &str,
        model: &Bound<'_, PyModel>,
        frame: &str,
        nominal: &str,
        gains: Option<&Bound<'_, PyAny>>,
        pose: bool,
        offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let f = "MetricLaw";
        let metric = named(f, "metric", &METRICS, metric)?;
        let nominal = named(f, "nominal", &NOMINALS, nominal)?;
        let gains = gains_arg(f, gains)?;
        let task = task_arg(f, frame, pose, offset)?;
        let rust_model = model.get().model.clone();
        let (n, m, coordinates) = (rust_model.nv(), task.dim(), task.coordinates());
        let g = gains.clone();
        let inner = py
            .detach(|| guard(f, || MetricLaw::new(rust_model, task, g, metric, nominal)))?
            .map_err(|e| control_error(f, &e))?;
        Ok(PyMetricLaw { inner: Mutex::new(inner), gains, n, m, coordinates })
    }

    /// Joint torques (n,); the arguments are those of `Controller.step`.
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
        let f = "MetricLaw.step";
        let args = StepArgs::new(f, (self.n, self.m, self.coordinates), q, qdot, x_d, xdot_d, xddot_d, dt, x, xdot, terms)?;
        run_step(py, f, self.n, |tau| Ok(lock(&self.inner, "MetricLaw", "step")?.step(&args.input(), tau)))
    }

    /// The metric's name.
    #[getter]
    fn metric(&self) -> PyResult<&'static str> {
        Ok(name_of(&METRICS, lock(&self.inner, "MetricLaw", "metric")?.metric()))
    }

    /// The nominal command's name.
    #[getter]
    fn nominal(&self) -> PyResult<&'static str> {
        Ok(name_of(&NOMINALS, lock(&self.inner, "MetricLaw", "nominal")?.nominal()))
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
        json_value(py, &to_json("gains", &self.gains)?)
    }

    /// The task error `x_d - x` (m,) of the last step.
    #[getter]
    fn task_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, lock(&self.inner, "MetricLaw", "task_error")?.task_error()))
    }

    /// The regularisation of the last step (`inertia_ridge` on `M`, `task_inertia_ridge` on `Kᵀ W⁻¹ K`), a dict.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let report = lock(&self.inner, "MetricLaw", "report")?.report();
        json_value(py, &to_json("report", &report)?)
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!("MetricLaw('{}', nominal='{}', nv={}, task_dim={})", self.metric()?, self.nominal()?, self.n, self.m))
    }
}

// ---------------------------------------------------------------------------------------------------------------
// TaskStack

const KINDS: [&str; 5] = ["position", "pose", "orientation", "posture", "user"];

/// One task of the `tasks` list: its Rust task and, for a posture, the default target `q`.
fn stack_task(f: &str, k: usize, obj: &Bound<'_, PyAny>, n: usize) -> PyResult<(StackTask, Option<Vec<f64>>)> {
    let what = format!("tasks[{k}]");
    let d = obj.cast::<PyDict>().map_err(|_| {
        TaskspaceError::new_err(format!("{f}: {what} must be a dict with a 'kind' ({})", KINDS.join(", ")))
    })?;
    let kind: String = match d.get_item("kind")? {
        Some(kind) => kind.extract().map_err(|_| TaskspaceError::new_err(format!("{f}: {what}['kind'] must be a string")))?,
        None => return Err(TaskspaceError::new_err(format!("{f}: {what} has no 'kind' ({})", KINDS.join(", ")))),
    };
    let g = if n == 7 { Gains::default() } else { Gains::uniform(n) };
    let number = |key: &str, default: f64| -> PyResult<f64> {
        match d.get_item(key)? {
            Some(v) => v.extract::<f64>().map_err(|_| TaskspaceError::new_err(format!("{f}: {what}['{key}'] must be a number"))),
            None => Ok(default),
        }
    };
    let frame = || -> PyResult<String> {
        match d.get_item("frame")? {
            Some(v) => v.extract().map_err(|_| TaskspaceError::new_err(format!("{f}: {what}['frame'] must be a frame name"))),
            None => Err(TaskspaceError::new_err(format!("{f}: {what} (a {kind} task) has no 'frame'"))),
        }
    };
    let keys: &[&str] = match kind.as_str() {
        "position" => &["kind", "frame", "offset", "kp", "kd"],
        "pose" => &["kind", "frame", "kp", "kd", "kp_orientation", "kd_orientation"],
        "orientation" => &["kind", "frame", "kp", "kd"],
        "posture" => &["kind", "q", "kp", "kd"],
        "user" => &["kind", "dim"],
        _ => {
            return Err(TaskspaceError::new_err(format!("{f}: {what} has an unknown kind '{kind}' (kinds: {})", KINDS.join(", "))))
        }
    };
    check_keys(f, &format!("{what} (a {kind} task)"), d, keys)?;
    let task = match kind.as_str() {
        "position" => {
            let offset = match d.get_item("offset")? {
                Some(o) => {
                    let v = dict_vector(f, &format!("{what}['offset']"), &o, 3)?;
                    [v[0], v[1], v[2]]
                }
                None => [0.0; 3],
            };
            StackTask::Position { frame: frame()?, offset, kp: number("kp", g.kp)?, kd: number("kd", g.kd)? }
        }
        "pose" => StackTask::Pose {
            frame: frame()?,
            kp: number("kp", g.kp)?,
            kd: number("kd", g.kd)?,
            kp_orientation: number("kp_orientation", g.kp_orientation)?,
            kd_orientation: number("kd_orientation", g.kd_orientation)?,
        },
        "orientation" => StackTask::Orientation {
            frame: frame()?,
            kp: number("kp", g.kp_orientation)?,
            kd: number("kd", g.kd_orientation)?,
        },
        "posture" => {
            let (kp, kd) = match StackTask::paper_posture(&g) {
                StackTask::Posture { kp, kd } => (kp, kd),
                _ => unreachable!("paper_posture is a posture task"),
            };
            let vector = |key: &str, default: Vec<f64>| -> PyResult<Vec<f64>> {
                match d.get_item(key)? {
                    Some(v) => per_joint(f, &format!("{what}['{key}']"), &v, n),
                    None => Ok(default),
                }
            };
            let task = StackTask::Posture { kp: vector("kp", kp)?, kd: vector("kd", kd)? };
            let q = d.get_item("q")?.map(|q| dict_vector(f, &format!("{what}['q']"), &q, n)).transpose()?;
            return Ok((task, q));
        }
        _ => {
            let dim = match d.get_item("dim")? {
                Some(v) => v.extract::<usize>().map_err(|_| {
                    TaskspaceError::new_err(format!("{f}: {what}['dim'] must be a positive integer (the task's rows)"))
                })?,
                None => return Err(TaskspaceError::new_err(format!("{f}: {what} (a user task) has no 'dim'"))),
            };
            StackTask::User { dim }
        }
    };
    Ok((task, None))
}

/// One task's reference of one step, copied.
enum OwnedReference {
    Frame([Vec<f64>; 3]),
    Posture([Vec<f64>; 3]),
    User(DMatrix<f64>, Vec<f64>, Vec<f64>),
}

impl OwnedReference {
    fn view(&self) -> TaskReference<'_> {
        match self {
            OwnedReference::Frame([x_d, xdot_d, xddot_d]) => TaskReference::Frame { x_d, xdot_d, xddot_d },
            OwnedReference::Posture([q_d, qdot_d, qddot_d]) => TaskReference::Posture { q_d, qdot_d, qddot_d },
            OwnedReference::User(jac, jdot_v, xddot_r) => TaskReference::User { jac, jdot_v, xddot_r },
        }
    }
}

/// Strict priorities among several tasks (Rust `TaskStack`): task 0 is achieved as well as the arm allows, task 1
/// as well as it can be without disturbing task 0, and so on; the freedom left keeps the preferred command.
///
/// `tasks` is a list of dicts, highest priority first:
///
/// | kind | keys (defaults) | reference in `step` |
/// |---|---|---|
/// | `position` | `frame`, `offset` (0), `kp` (100), `kd` (20) | `x_d` (3,), or `(x_d, xdot_d, xddot_d)` |
/// | `pose` | `frame`, `kp`, `kd`, `kp_orientation` (200), `kd_orientation` (20) | `x_d` (7,) `[x, y, z, w, qx, qy, qz]`, or a triple with (6,) rates |
/// | `orientation` | `frame`, `kp` (200), `kd` (20) | `x_d` (4,) `[w, qx, qy, qz]`, or a triple with (3,) rates |
/// | `posture` | `q` (none), `kp` (`alpha K_w`), `kd` (`K_qd`): numbers or (n,) | `q_d` (n,), a triple, or None for its `q` |
/// | `user` | `dim` | `(J (dim, n), jdot_qdot (dim,), xddot_r (dim,))` |
///
/// `level` is `acceleration` (Euclidean least squares on `qdd`, the projectors of laws 3-5) or `torque` (the
/// dynamically consistent projectors of Khatib and laws 6-8); `regularization` a dict of `Regularization` fields.
/// A rate left out of a reference is zero.
#[pyclass(frozen, name = "TaskStack", module = "taskspace")]
pub struct PyTaskStack {
    inner: Mutex<TaskStack>,
    /// Each task's kind, rows, reference coordinates and default posture target.
    kinds: Vec<&'static str>,
    dims: Vec<usize>,
    targets: Vec<Option<Vec<f64>>>,
    n: usize,
}

#[pymethods]
impl PyTaskStack {
    #[new]
    #[pyo3(signature = (model, tasks, level = "acceleration", regularization = None))]
    fn new(
        py: Python<'_>,
        model: &Bound<'_, PyModel>,
        tasks: &Bound<'_, PyAny>,
        level: &str,
        regularization: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let f = "TaskStack";
        let level = match level {
            "acceleration" => StackLevel::Acceleration,
            "torque" => StackLevel::Torque,
            _ => {
                return Err(TaskspaceError::new_err(format!("{f}: unknown level '{level}' (one of: acceleration, torque)")))
            }
        };
        let regularization: Regularization = match regularization {
            Some(r) => parse(f, "regularization", &json_arg("regularization", r)?)?,
            None => Regularization::default(),
        };
        let list = tasks
            .cast::<PyList>()
            .map(|l| l.iter().collect::<Vec<_>>())
            .or_else(|_| tasks.cast::<PyTuple>().map(|t| t.iter().collect::<Vec<_>>()))
            .map_err(|_| TaskspaceError::new_err(format!("{f}: tasks must be a list of dicts, highest priority first")))?;
        let rust_model = model.get().model.clone();
        let n = rust_model.nv();
        let mut stack_tasks = Vec::with_capacity(list.len());
        let mut targets = Vec::with_capacity(list.len());
        for (k, t) in list.iter().enumerate() {
            let (task, target) = stack_task(f, k, t, n)?;
            stack_tasks.push(task);
            targets.push(target);
        }
        let kinds = stack_tasks.iter().map(StackTask::kind).collect();
        let dims = stack_tasks.iter().map(|t| t.dim(n)).collect();
        let inner = py
            .detach(|| guard(f, || TaskStack::new(rust_model, stack_tasks, level, regularization)))?
            .map_err(|e| control_error(f, &e))?;
        Ok(PyTaskStack { inner: Mutex::new(inner), kinds, dims, targets, n })
    }

    /// Joint torques (n,) for the measured `q`, `qdot` (n,) and one reference per task (`references`, a list in
    /// the stack's order; see the class). `preference` (n,): the command the freedom left by all tasks keeps, a
    /// joint acceleration at acceleration level, a torque at torque level (default: zero acceleration, i.e.
    /// `tau = C + g` at torque level).
    #[pyo3(signature = (q, qdot, references, preference = None))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qdot: &Bound<'py, PyAny>,
        references: &Bound<'py, PyAny>,
        preference: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let f = "TaskStack.step";
        let n = self.n;
        let q = fixed_vector(f, "q", q, n)?;
        let qdot = fixed_vector(f, "qdot", qdot, n)?;
        let preference = preference.map(|p| fixed_vector(f, "preference", p, n)).transpose()?;
        let refs: Vec<Bound<'py, PyAny>> = references
            .cast::<PyList>()
            .map(|l| l.iter().collect())
            .or_else(|_| references.cast::<PyTuple>().map(|t| t.iter().collect()))
            .map_err(|_| TaskspaceError::new_err(format!("{f}: references must be a list with one reference per task")))?;
        if refs.len() != self.kinds.len() {
            return Err(TaskspaceError::new_err(format!(
                "{f}: references has {} entries, the stack has {} tasks ({})",
                refs.len(),
                self.kinds.len(),
                self.kinds.join(", ")
            )));
        }
        let owned = refs.iter().enumerate().map(|(k, r)| self.reference(f, k, r)).collect::<PyResult<Vec<_>>>()?;
        run_step(py, f, n, |tau| {
            let views: Vec<TaskReference<'_>> = owned.iter().map(OwnedReference::view).collect();
            let input = StackInput { q: &q, qdot: &qdot, references: &views, preference: preference.as_deref() };
            Ok(lock(&self.inner, "TaskStack", "step")?.step(&input, tau))
        })
    }

    /// Each task's error of the last step (a list of arrays: `x_d - x`; orientation rows the quaternion error;
    /// posture `q_d - q`; zeros for a user task).
    #[getter]
    fn task_errors<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
        let s = lock(&self.inner, "TaskStack", "task_errors")?;
        Ok((0..self.kinds.len()).map(|k| PyArray1::from_slice(py, s.task_error(k))).collect())
    }

    /// The joint acceleration (n,) the last step's torque asks for (in the stack's model).
    #[getter]
    fn acceleration<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, lock(&self.inner, "TaskStack", "acceleration")?.acceleration()))
    }

    /// Each task's resolution in the last step: a list of dicts `rank` (directions it used), `freedom_left` (for
    /// the tasks below it) and `damping` (its least squares' λ², 0 away from singularities).
    #[getter]
    fn resolutions<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let s = lock(&self.inner, "TaskStack", "resolutions")?;
        s.resolutions()
            .iter()
            .map(|r| {
                let d = PyDict::new(py);
                d.set_item("rank", r.rank)?;
                d.set_item("freedom_left", r.freedom_left)?;
                d.set_item("damping", r.damping)?;
                Ok(d)
            })
            .collect()
    }

    /// The largest eigenvalue raise of the spectral floor on `M` in the last step (torque level).
    #[getter]
    fn inertia_ridge(&self) -> PyResult<f64> {
        Ok(lock(&self.inner, "TaskStack", "inertia_ridge")?.inertia_ridge())
    }

    /// The tasks, highest priority first, with every gain (a list of dicts).
    #[getter]
    fn tasks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let tasks = lock(&self.inner, "TaskStack", "tasks")?.tasks().to_vec();
        json_value(py, &to_json("tasks", &tasks)?)
    }

    /// `acceleration` or `torque`.
    #[getter]
    fn level(&self) -> PyResult<&'static str> {
        Ok(match lock(&self.inner, "TaskStack", "level")?.level() {
            StackLevel::Acceleration => "acceleration",
            StackLevel::Torque => "torque",
        })
    }

    /// Each task's number of rows.
    #[getter]
    fn task_dims(&self) -> Vec<usize> {
        self.dims.clone()
    }

    /// The number of joints n.
    #[getter]
    fn nv(&self) -> usize {
        self.n
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!("TaskStack([{}], level='{}', nv={})", self.kinds.join(", "), self.level()?, self.n))
    }
}

impl PyTaskStack {
    /// Task k's reference: an array (the position; rates zero), a triple, or None for a posture with its `q`.
    fn reference(&self, f: &str, k: usize, r: &Bound<'_, PyAny>) -> PyResult<OwnedReference> {
        let (kind, m, n) = (self.kinds[k], self.dims[k], self.n);
        let names = if kind == "posture" { ["q_d", "qdot_d", "qddot_d"] } else { ["x_d", "xdot_d", "xddot_d"] };
        let name = |i: usize| format!("references[{k}][{i}] ({} of task {k}, {kind})", names[i]);
        if kind == "user" {
            let t = r.cast::<PyTuple>().ok().filter(|t| t.len() == 3).ok_or_else(|| {
                TaskspaceError::new_err(format!(
                    "{f}: references[{k}] (task {k}, user) must be a tuple (J ({m}, {n}), jdot_qdot ({m},), xddot_r ({m},))"
                ))
            })?;
            let jac = fixed_array(f, &format!("references[{k}][0] (J of task {k}, user)"), &t.get_item(0)?, &[m, n])?;
            let jdot_v = fixed_vector(f, &format!("references[{k}][1] (jdot_qdot of task {k}, user)"), &t.get_item(1)?, m)?;
            let xddot_r = fixed_vector(f, &format!("references[{k}][2] (xddot_r of task {k}, user)"), &t.get_item(2)?, m)?;
            return Ok(OwnedReference::User(DMatrix::from_row_slice(m, n, &jac), jdot_v, xddot_r));
        }
        let coordinates = match kind {
            "position" => 3,
            "pose" => 7,
            "orientation" => 4,
            _ => n,
        };
        let [x_d, xdot_d, xddot_d] = if r.is_none() {
            match &self.targets[k] {
                Some(q) => [q.clone(), vec![0.0; m], vec![0.0; m]],
                None => {
                    return Err(TaskspaceError::new_err(format!(
                        "{f}: references[{k}] is None, but task {k} ({kind}) has no default target (only a posture task \
                         with 'q' has)"
                    )))
                }
            }
        } else if let Ok(t) = r.cast::<PyTuple>() {
            if t.len() != 3 {
                return Err(TaskspaceError::new_err(format!(
                    "{f}: references[{k}] (task {k}, {kind}) must be an array ({coordinates},) or a tuple of 3 arrays, got a \
                     tuple of {}",
                    t.len()
                )));
            }
            [
                fixed_vector(f, &name(0), &t.get_item(0)?, coordinates)?,
                fixed_vector(f, &name(1), &t.get_item(1)?, m)?,
                fixed_vector(f, &name(2), &t.get_item(2)?, m)?,
            ]
        } else {
            let what = format!("references[{k}] ({} of task {k}, {kind})", names[0]);
            [fixed_vector(f, &what, r, coordinates)?, vec![0.0; m], vec![0.0; m]]
        };
        Ok(if kind == "posture" {
            OwnedReference::Posture([x_d, xdot_d, xddot_d])
        } else {
            OwnedReference::Frame([x_d, xdot_d, xddot_d])
        })
    }
}
