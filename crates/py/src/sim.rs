//! The simulator (Rust crate `taskspace_sim`): `Robot`, one experiment, the Table I runner.
//!
//! Configurations cross the boundary as JSON text: the Rust structs are serde types with the same field names
//! in Rust, on the command line, in Python dicts and in saved results, so nothing here restates their fields.
//! The Python layer (`taskspace/sim.py`) builds the dicts and turns the results into numpy-backed objects.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use taskspace_controllers::{Gains, Law};
use taskspace_sim::identification::{summarize, IdentificationConfig};
use taskspace_sim::robot::{mid_range, RobotDescription, BUNDLED_PREFIX, BUNDLED_ROBOTS};
use taskspace_sim::{Condition, ExperimentConfig, Robot, SimError, Table, TrajectoryConfig};

use crate::arrays::fixed_vector;
use crate::errors::{control_error, dynamics_error, guard, TaskspaceError};
use crate::model::PyModel;

/// A simulator error as a Python exception: file errors are `OSError`, everything else `TaskspaceError`.
pub(crate) fn sim_error(context: &str, err: &SimError) -> PyErr {
    match err {
        SimError::Dynamics(e) => dynamics_error(context, e),
        SimError::Control(e) => control_error(context, e),
        SimError::Io { .. } => PyOSError::new_err(format!("{context}: {err}")),
        _ => TaskspaceError::new_err(format!("{context}: {err}")),
    }
}

/// Parses JSON text into a serde type, naming what it was for.
pub(crate) fn from_json<T: serde::de::DeserializeOwned>(what: &str, text: &str) -> PyResult<T> {
    serde_json::from_str(text).map_err(|e| TaskspaceError::new_err(format!("invalid {what}: {e}")))
}

/// Parses a configuration strictly: an unknown field or a wrong type is a `TaskspaceError` naming the field's
/// path under `root` (`condition.plant.valve_lag: unknown field; known: ...`), see `taskspace_sim::config`.
pub(crate) fn parse<T: serde::de::DeserializeOwned>(context: &str, root: &str, text: &str) -> PyResult<T> {
    taskspace_sim::config::from_json(root, text).map_err(|e| sim_error(context, &e))
}

/// Serialises a serde type to JSON text.
pub(crate) fn to_json<T: serde::Serialize>(what: &str, value: &T) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| TaskspaceError::new_err(format!("cannot write the {what} as JSON: {e}")))
}

/// A configuration argument as JSON text: a `str` is taken as JSON, anything else (a dict) goes through
/// Python's `json.dumps`.
pub(crate) fn json_arg(what: &str, obj: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = obj.cast::<pyo3::types::PyString>() {
        return Ok(s.to_cow()?.into_owned());
    }
    let dumps = obj.py().import("json")?.getattr("dumps")?;
    let kwargs = PyDict::new(obj.py());
    kwargs.set_item("allow_nan", false)?;
    match dumps.call((obj,), Some(&kwargs)) {
        Ok(text) => text.extract(),
        Err(e) => Err(TaskspaceError::new_err(format!("{what} must be a dict of JSON values (finite numbers): {e}"))),
    }
}

/// JSON text as Python objects (`json.loads`).
pub(crate) fn json_value<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.getattr("loads")?.call1((text,))
}

/// A law by short name or paper number.
pub(crate) fn law_arg(func: &str, name: &str) -> PyResult<Law> {
    name.parse::<Law>().map_err(|e| control_error(func, &e))
}

/// A robot ready for experiments: its true model (the plant), the frame whose origin (moved by `task_offset`)
/// is the task point, and the rest posture (start of every run, and `q_rest` of the posture cost). Its
/// `description` is the data that every configuration and result records.
#[pyclass(frozen, name = "Robot", module = "taskspace")]
pub struct PyRobot {
    pub(crate) robot: Robot,
    model: Py<PyModel>,
}

impl PyRobot {
    /// A Python robot from a Rust one (its model wrapped with the URDF text).
    pub(crate) fn from_robot(py: Python<'_>, robot: Robot) -> PyResult<Self> {
        let path = (!robot.urdf_source.is_empty() && !robot.urdf_source.starts_with(BUNDLED_PREFIX))
            .then(|| PathBuf::from(&robot.urdf_source));
        let model = PyModel::from_parts(robot.model.clone(), Arc::from(robot.urdf_text()), path)?;
        Ok(PyRobot { robot, model: Py::new(py, model)? })
    }
}

#[pymethods]
impl PyRobot {
    /// A robot from a model, the task frame (name), the rest posture (n,) and the task point's offset (3,) in
    /// the frame; without `rest`, the middle of each joint's range (0 where unlimited). The rest posture is
    /// refused (`TaskspaceError`) outside or near the joint limits, or where the task is singular.
    #[new]
    #[pyo3(signature = (model, task_frame, rest = None, task_offset = None))]
    fn new(model: Py<PyModel>, task_frame: &str, rest: Option<&Bound<'_, PyAny>>, task_offset: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let m = model.get();
        let n = m.model.nv();
        m.model.frame_id(task_frame).map_err(|e| dynamics_error("Robot", &e))?;
        let rest = match rest {
            Some(r) => fixed_vector("Robot", "rest", r, n)?,
            None => mid_range(&m.model),
        };
        let offset = match task_offset {
            Some(o) => {
                let o = fixed_vector("Robot", "task_offset", o, 3)?;
                [o[0], o[1], o[2]]
            }
            None => [0.0; 3],
        };
        let source = m.path.as_ref().map(|p| p.display().to_string()).unwrap_or_default();
        let robot = Robot::new(m.model.clone(), m.urdf.clone(), &source, task_frame, offset, rest)
            .map_err(|e| sim_error("Robot", &e))?;
        Ok(PyRobot { robot, model })
    }

    /// The bundled default arm (`models/sarcos_master_arm.urdf`, the paper's Sarcos Master Arm stand-in), task
    /// point at the origin of `hand`, SL's rest posture.
    #[staticmethod]
    pub(crate) fn default_arm(py: Python<'_>) -> PyResult<Self> {
        let robot = guard("Robot.default_arm", Robot::default_arm)?;
        PyRobot::from_robot(py, robot)
    }

    /// A bundled robot by name (`sarcos`, `panda`, `iiwa`: [`Robot::bundled_names`]) with its task frame, task
    /// offset and documented rest posture; the URDF is compiled into the package, so this works from any
    /// directory.
    #[staticmethod]
    fn bundled(py: Python<'_>, name: &str) -> PyResult<Self> {
        let robot = guard("Robot.bundled", || Robot::bundled(name))?.map_err(|e| sim_error("Robot.bundled", &e))?;
        PyRobot::from_robot(py, robot)
    }

    /// The names of the bundled robots, for [`Robot::bundled`].
    #[staticmethod]
    fn bundled_names() -> Vec<&'static str> {
        BUNDLED_ROBOTS.to_vec()
    }

    /// The robot of a description (a dict, or its JSON), as every configuration and result records it: the
    /// URDF from `urdf_text`, the bundled robot or the file `urdf`, checked against `urdf_sha256`.
    #[staticmethod]
    fn from_description(py: Python<'_>, description: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text = json_arg("Robot.from_description", description)?;
        let d: RobotDescription = parse("Robot.from_description", "robot", &text)?;
        let robot = py.detach(|| Robot::from_description(&d)).map_err(|e| sim_error("Robot.from_description", &e))?;
        PyRobot::from_robot(py, robot)
    }

    /// The plant's model.
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<PyModel> {
        self.model.clone_ref(py)
    }

    /// The robot's name (the URDF's `<robot name>`).
    #[getter]
    fn name(&self) -> &str {
        &self.robot.name
    }

    /// The frame whose origin, moved by `task_offset`, is the task point.
    #[getter]
    fn task_frame(&self) -> &str {
        &self.robot.task_frame
    }

    /// The task point in the task frame's coordinates (3,), m.
    #[getter]
    fn task_offset<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.robot.task_offset)
    }

    /// The rest posture (n,).
    #[getter]
    fn rest<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.robot.rest)
    }

    /// SHA-256 of the URDF text (hex): what identifies the robot in a record.
    #[getter]
    fn urdf_sha256(&self) -> &str {
        self.robot.urdf_sha256()
    }

    /// The robot as data (a dict: `name`, `urdf`, `urdf_sha256`, `task_frame`, `task_offset`, `rest`), as every
    /// configuration records it; with `include_urdf`, also the URDF text (`urdf_text`), so that the record alone
    /// rebuilds the robot on another machine.
    #[pyo3(signature = (include_urdf = false))]
    fn description<'py>(&self, py: Python<'py>, include_urdf: bool) -> PyResult<Bound<'py, PyAny>> {
        let d = if include_urdf { self.robot.description_with_urdf() } else { self.robot.description() };
        json_value(py, &to_json("robot description", &d)?)
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot('{}', task_frame='{}', nv={}, sha256={})",
            self.robot.name,
            self.robot.task_frame,
            self.robot.model.nv(),
            &self.robot.urdf_sha256()[..12]
        )
    }

    /// Pickling: the model (pickled by its URDF), the task frame, the rest posture and the offset.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Py<PyModel>, String, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>))> {
        let py = slf.py();
        let this = slf.get();
        let cls = py.get_type::<PyRobot>().into_any();
        let rest = PyArray1::from_slice(py, &this.robot.rest);
        let offset = PyArray1::from_slice(py, &this.robot.task_offset);
        Ok((cls, (this.model.clone_ref(py), this.robot.task_frame.clone(), rest, offset)))
    }
}

/// The laws: (short name, paper number, description, equation) in the paper's order.
#[pyfunction]
pub fn laws() -> Vec<(&'static str, u8, &'static str, &'static str)> {
    Law::all().iter().map(|l| (l.short_name(), l.paper_number(), l.description(), l.equation())).collect()
}

/// The short name of a law given by short name (any case) or paper number; raises `TaskspaceError` listing
/// the valid names otherwise.
#[pyfunction]
pub fn law_name(name: &str) -> PyResult<&'static str> {
    Ok(law_arg("law", name)?.short_name())
}

/// The JSON of a condition preset (`ideal`, `hydraulic`).
#[pyfunction]
pub fn condition_json(name: &str) -> PyResult<String> {
    let condition = Condition::preset(name).map_err(|e| sim_error("condition", &e))?;
    to_json("condition", &condition)
}

/// Checks a condition (JSON) strictly (unknown fields are errors naming their path) and returns it normalised.
#[pyfunction]
pub fn normalize_condition(condition: &str) -> PyResult<String> {
    let condition: Condition = parse("condition", "condition", condition)?;
    condition.validate().map_err(|e| sim_error("condition", &e))?;
    to_json("condition", &condition)
}

/// The names of the condition presets.
#[pyfunction]
pub fn condition_presets() -> Vec<&'static str> {
    Condition::PRESETS.to_vec()
}

/// The JSON of the default gains of `robot` (`Robot::default_gains`: the SL gains on the default arm, derived
/// from the robot on any other; `q_rest` its rest posture); without a robot, the default arm's.
#[pyfunction]
#[pyo3(signature = (robot = None))]
pub fn gains_json(robot: Option<&Bound<'_, PyRobot>>) -> PyResult<String> {
    let gains = match robot {
        Some(r) => r.get().robot.default_gains().map_err(|e| sim_error("default_gains", &e))?,
        None => Gains::default(),
    };
    to_json("gains", &gains)
}

/// The JSON of the paper's figure-8 reference at `period` seconds per cycle.
#[pyfunction]
pub fn figure8_json(period: f64) -> PyResult<String> {
    to_json("trajectory", &TrajectoryConfig::figure8(period))
}

/// The task error (m) beyond which a run of `trajectory` (JSON) on `robot` is stopped as diverged
/// (`taskspace_sim::DivergenceLimits`: 2.5 x the trajectory's size, at least 0.1 x the arm's reach).
#[pyfunction]
pub fn divergence_task_error(robot: &Bound<'_, PyRobot>, trajectory: &str) -> PyResult<f64> {
    let trajectory: TrajectoryConfig = parse("divergence_task_error", "trajectory", trajectory)?;
    let limits = taskspace_sim::DivergenceLimits::new(&robot.get().robot, &trajectory).map_err(|e| sim_error("divergence_task_error", &e))?;
    Ok(limits.task_error)
}

/// Checks that `trajectory` (JSON), placed on `robot` as an experiment places it, stays within the arm's reach
/// (`Robot::check_reach`): the check every run makes, for callers that want it before starting any.
#[pyfunction]
pub fn check_trajectory(robot: &Bound<'_, PyRobot>, trajectory: &str) -> PyResult<()> {
    let trajectory: TrajectoryConfig = parse("check_trajectory", "trajectory", trajectory)?;
    let robot = &robot.get().robot;
    robot.trajectory(trajectory).and_then(|t| robot.check_reach(&t)).map_err(|e| sim_error("check_trajectory", &e))
}

/// The paper's speeds: seconds per figure-8 cycle (8, 4, 2).
#[pyfunction]
pub fn paper_periods() -> Vec<f64> {
    taskspace_sim::PAPER_PERIODS.to_vec()
}

/// Checks an experiment configuration (JSON) strictly (unknown fields are errors naming their path) and
/// returns it normalised (every field written out; a robot without `urdf_sha256` gets it, a planar trajectory
/// without its plane the robot's default plane, `Robot::default_plane`).
#[pyfunction]
pub fn normalize_config(py: Python<'_>, config: &str) -> PyResult<String> {
    let context = "experiment configuration";
    let mut config: ExperimentConfig = parse(context, "", config)?;
    config.condition.validate().map_err(|e| sim_error(context, &e))?;
    config.trajectory.validate().map_err(|e| sim_error(context, &e))?;
    config.gains.validate(config.robot.rest.len()).map_err(|e| crate::errors::control_error(context, &e))?;
    if config.robot.urdf_sha256.is_empty() || config.trajectory.needs_plane() {
        let robot = py.detach(|| Robot::from_description(&config.robot)).map_err(|e| sim_error(context, &e))?;
        config.robot.urdf_sha256 = robot.urdf_sha256().to_string();
        config.robot.name = robot.name.clone();
        config.trajectory.resolve_plane(|| robot.default_plane()).map_err(|e| sim_error(context, &e))?;
    }
    to_json(context, &config)
}

fn series_dict<'py>(py: Python<'py>, series: taskspace_sim::TimeSeries) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let rows = series.t.len();
    let n = series.joints;
    let matrix = |v: Vec<f64>, cols: usize| -> PyResult<Bound<'py, PyAny>> {
        Ok(PyArray1::from_vec(py, v).reshape([rows, cols])?.into_any())
    };
    d.set_item("t", PyArray1::from_vec(py, series.t))?;
    d.set_item("q", matrix(series.q, n)?)?;
    d.set_item("v", matrix(series.v, n)?)?;
    d.set_item("q_measured", matrix(series.q_measured, n)?)?;
    d.set_item("v_measured", matrix(series.v_measured, n)?)?;
    d.set_item("tau_cmd", matrix(series.tau_cmd, n)?)?;
    d.set_item("tau", matrix(series.tau, n)?)?;
    d.set_item("x", matrix(series.x, 3)?)?;
    d.set_item("x_d", matrix(series.x_d, 3)?)?;
    d.set_item("e", matrix(series.e, 3)?)?;
    d.set_item("posture_error", PyArray1::from_vec(py, series.posture_error))?;
    // The hydraulic actuator's signals, (N, n); (N, 0) for the other actuators.
    let cols = if series.spool.is_empty() { 0 } else { n };
    d.set_item("pressure_a", matrix(series.pressure_a, cols)?)?;
    d.set_item("pressure_b", matrix(series.pressure_b, cols)?)?;
    d.set_item("spool", matrix(series.spool, cols)?)?;
    Ok(d)
}

/// Runs one experiment (`config` is the JSON of an `ExperimentConfig`) on `robot` with the GIL released;
/// with `mcap`, also writes a log there. Returns `(config_json, metrics_json, series)` where `series` maps
/// `t` (N,), `q`, `v`, `q_measured`, `v_measured`, `tau_cmd`, `tau` (N, n), `x`, `x_d`, `e` (N, 3), `posture_error` (N,) and the hydraulic
/// `pressure_a`, `pressure_b`, `spool` ((N, n), or (N, 0) without the hydraulic actuator) to arrays.
#[pyfunction]
#[pyo3(signature = (robot, config, mcap = None))]
pub fn run_experiment<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyRobot>,
    config: &str,
    mcap: Option<PathBuf>,
) -> PyResult<(String, String, Bound<'py, PyDict>)> {
    let config: ExperimentConfig = parse("simulate", "", config)?;
    let robot = &robot.get().robot;
    let result = py
        .detach(|| guard("simulate", || taskspace_sim::run_experiment(robot, &config, mcap)))?
        .map_err(|e| sim_error("simulate", &e))?;
    let config = to_json("experiment configuration", &result.config)?;
    let metrics = to_json("metrics", &MetricsWithContact { metrics: &result.metrics, contact: &result.contact })?;
    Ok((config, metrics, series_dict(py, result.series)?))
}

/// A run's metrics with its contact metrics (`null` outside the contact and push scenarios), as one JSON object.
#[derive(serde::Serialize)]
struct MetricsWithContact<'a> {
    #[serde(flatten)]
    metrics: &'a taskspace_sim::Metrics,
    contact: &'a Option<taskspace_sim::contact::ContactMetrics>,
}

/// Table I: every law in `laws` at every period in `periods` under one condition (JSON), in parallel
/// (rayon) with the GIL released. Returns the table's JSON.
#[pyfunction]
pub fn run_table(
    py: Python<'_>,
    robot: &Bound<'_, PyRobot>,
    condition: &str,
    gains: &str,
    seed: u64,
    laws: Vec<String>,
    periods: Vec<f64>,
) -> PyResult<String> {
    let condition: Condition = parse("table", "condition", condition)?;
    let gains: Gains = parse("table", "gains", gains)?;
    let laws = laws.iter().map(|l| law_arg("table", l)).collect::<PyResult<Vec<Law>>>()?;
    if let Some(p) = periods.iter().find(|p| !(p.is_finite() && **p > 0.0)) {
        return Err(TaskspaceError::new_err(format!("table: every period must be finite and positive, got {p}")));
    }
    let robot = &robot.get().robot;
    let table = py
        .detach(|| {
            guard("table", || taskspace_sim::run_table(robot, &condition, &gains, seed, &laws, &periods, &|| {}))
        })?
        .map_err(|e| sim_error("table", &e))?;
    to_json("table", &table)
}

/// Identifies the inertial parameters of `robot` (`config`: the JSON of an `IdentificationConfig`) and
/// evaluates the truth, the nominal model, least squares and the consistent estimate, checking `M(q)` along the
/// figure-8 at `figure8_period` s per cycle; GIL released. Returns the JSON of `identification::Summary`.
#[pyfunction]
pub fn identification_summary(py: Python<'_>, robot: &Bound<'_, PyRobot>, config: &str, figure8_period: f64) -> PyResult<String> {
    let config: IdentificationConfig = parse("identification", "identification", config)?;
    if !(figure8_period.is_finite() && figure8_period > 0.0) {
        return Err(TaskspaceError::new_err(format!("identification: figure8_period must be finite and positive, got {figure8_period}")));
    }
    let robot = &robot.get().robot;
    let summary = py
        .detach(|| guard("identification", || summarize(robot, &config, figure8_period)))?
        .map_err(|e| sim_error("identification", &e))?;
    to_json("identification summary", &summary)
}

/// The table (JSON) as Markdown: RMS task error in mm, a row per speed, a column per law.
#[pyfunction]
pub fn table_markdown(table: &str) -> PyResult<String> {
    Ok(from_json::<Table>("table", table)?.to_markdown())
}

/// The table (JSON) as CSV: one row per run with every metric.
#[pyfunction]
pub fn table_csv(table: &str) -> PyResult<String> {
    Ok(from_json::<Table>("table", table)?.to_csv())
}

/// The table (JSON) pretty-printed as Rust writes it.
#[pyfunction]
pub fn table_json(table: &str) -> PyResult<String> {
    Ok(from_json::<Table>("table", table)?.to_json())
}

/// Registers the functions and classes of this module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRobot>()?;
    m.add_function(wrap_pyfunction!(laws, m)?)?;
    m.add_function(wrap_pyfunction!(law_name, m)?)?;
    m.add_function(wrap_pyfunction!(condition_json, m)?)?;
    m.add_function(wrap_pyfunction!(condition_presets, m)?)?;
    m.add_function(wrap_pyfunction!(normalize_condition, m)?)?;
    m.add_function(wrap_pyfunction!(gains_json, m)?)?;
    m.add_function(wrap_pyfunction!(figure8_json, m)?)?;
    m.add_function(wrap_pyfunction!(divergence_task_error, m)?)?;
    m.add_function(wrap_pyfunction!(check_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(paper_periods, m)?)?;
    m.add_function(wrap_pyfunction!(normalize_config, m)?)?;
    m.add_function(wrap_pyfunction!(run_experiment, m)?)?;
    m.add_function(wrap_pyfunction!(run_table, m)?)?;
    m.add_function(wrap_pyfunction!(identification_summary, m)?)?;
    m.add_function(wrap_pyfunction!(table_markdown, m)?)?;
    m.add_function(wrap_pyfunction!(table_csv, m)?)?;
    m.add_function(wrap_pyfunction!(table_json, m)?)?;
    Ok(())
}
