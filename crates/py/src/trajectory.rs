//! `taskspace.Trajectory`: the task-space references of `taskspace_sim::trajectory` (figure-8, circle,
//! minimum-jerk move) with their analytic `x_d(t)`, `ẋ_d(t)`, `ẍ_d(t)`, for controllers written in Python.

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use taskspace_sim::{TaskSample, Trajectory, TrajectoryConfig};

use crate::arrays::{float64_array, fixed_vector};
use crate::errors::TaskspaceError;
use crate::sim::{json_arg, json_value, sim_error, to_json, PyRobot};

/// A reference trajectory placed at its start point: `x_d, xdot_d, xddot_d = trajectory.sample(t)`.
///
/// `config` is a trajectory dict (`taskspace.figure8(period)`, or `{"kind": "circle", ...}`, the `trajectory`
/// of an experiment configuration); `start` the point (3,) where it starts, in the world frame.
/// `Trajectory.for_robot(robot, config)` places it where an experiment does: at the task point of the robot's
/// rest posture, in the robot's default plane unless `config` gives one (`Trajectory(config, start)` needs a
/// figure-8's or circle's `plane`). The periodic ones start from rest with a one-period ramp (see `taskspace_sim::trajectory`).
#[pyclass(frozen, name = "Trajectory", module = "taskspace")]
pub struct PyTrajectory {
    trajectory: Trajectory,
}

fn sample_arrays<'py>(py: Python<'py>, s: &TaskSample) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
    (PyArray1::from_slice(py, s.x.as_slice()), PyArray1::from_slice(py, s.xd.as_slice()), PyArray1::from_slice(py, s.xdd.as_slice()))
}

fn build(config: &Bound<'_, PyAny>, start: [f64; 3]) -> PyResult<PyTrajectory> {
    let config: TrajectoryConfig = crate::sim::parse("Trajectory", "trajectory", &json_arg("trajectory", config)?)?;
    if let Some(i) = start.iter().position(|x| !x.is_finite()) {
        return Err(TaskspaceError::new_err(format!("Trajectory: start[{i}] is not finite ({})", start[i])));
    }
    let trajectory = Trajectory::new(config, nalgebra::Vector3::from(start)).map_err(|e| sim_error("Trajectory", &e))?;
    Ok(PyTrajectory { trajectory })
}

#[pymethods]
impl PyTrajectory {
    #[new]
    fn new(config: &Bound<'_, PyAny>, start: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = fixed_vector("Trajectory", "start", start, 3)?;
        build(config, [s[0], s[1], s[2]])
    }

    /// The trajectory `config` placed where an experiment on `robot` places it: starting at the robot's task
    /// point (its task frame's origin moved by the task offset) at the rest posture, in the robot's default
    /// plane (the vertical plane facing the base) unless `config` gives its plane.
    #[staticmethod]
    fn for_robot(robot: &Bound<'_, PyRobot>, config: &Bound<'_, PyAny>) -> PyResult<Self> {
        let config: TrajectoryConfig = crate::sim::parse("Trajectory.for_robot", "trajectory", &json_arg("trajectory", config)?)?;
        let trajectory = robot.get().robot.trajectory(config).map_err(|e| sim_error("Trajectory.for_robot", &e))?;
        Ok(PyTrajectory { trajectory })
    }

    /// The reference at time `t` (s): `(x_d, xdot_d, xddot_d)`, each (3,); for an array `t` of shape (N,), each
    /// (N, 3).
    #[allow(clippy::type_complexity)]
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let f = "Trajectory.sample";
        if let Ok(t) = t.extract::<f64>() {
            if !t.is_finite() {
                return Err(TaskspaceError::new_err(format!("{f}: t is not finite ({t})")));
            }
            let (x, xd, xdd) = sample_arrays(py, &self.trajectory.sample(t));
            return Ok((x.into_any(), xd.into_any(), xdd.into_any()));
        }
        let array = float64_array(f, "t", t, &"() or (N,)")?;
        if array.ndim() != 1 {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "{f}: t must be a number or a float64 array of shape (N,), got shape {}",
                crate::arrays::shape_text(array.shape())
            )));
        }
        let times: Vec<f64> = array.to_vec().map_err(|e| TaskspaceError::new_err(format!("{f}: {e}")))?;
        if let Some(i) = times.iter().position(|x| !x.is_finite()) {
            return Err(TaskspaceError::new_err(format!("{f}: t[{i}] is not finite ({})", times[i])));
        }
        let rows = times.len();
        let (mut x, mut xd, mut xdd) = (Vec::with_capacity(3 * rows), Vec::with_capacity(3 * rows), Vec::with_capacity(3 * rows));
        for &ti in &times {
            let s = self.trajectory.sample(ti);
            x.extend_from_slice(s.x.as_slice());
            xd.extend_from_slice(s.xd.as_slice());
            xdd.extend_from_slice(s.xdd.as_slice());
        }
        let matrix = |v: Vec<f64>| -> PyResult<Bound<'py, PyAny>> {
            Ok(PyArray1::from_vec(py, v).reshape([rows, 3])?.into_any())
        };
        Ok((matrix(x)?, matrix(xd)?, matrix(xdd)?))
    }

    /// The length of a run (s): the start-up ramp plus the measured cycles (or the move plus its hold).
    #[getter]
    fn duration(&self) -> f64 {
        self.trajectory.duration()
    }

    /// The interval `(start, end)` over which tracking is measured (s).
    #[getter]
    fn measurement_window(&self) -> (f64, f64) {
        self.trajectory.measurement_window()
    }

    /// The period of a periodic trajectory (s), None for a move.
    #[getter]
    fn period(&self) -> Option<f64> {
        self.trajectory.period()
    }

    /// The start point (3,).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.trajectory.sample(0.0).x.as_slice())
    }

    /// The configuration, as a dict.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_value(py, &to_json("trajectory", self.trajectory.config())?)
    }

    fn __repr__(&self) -> String {
        let kind = serde_json::to_value(self.trajectory.config())
            .ok()
            .and_then(|v| v.get("kind").and_then(|k| k.as_str()).map(str::to_string))
            .unwrap_or_default();
        let s = self.trajectory.sample(0.0).x;
        format!("Trajectory('{kind}', duration={} s, start=[{:.4}, {:.4}, {:.4}])", self.trajectory.duration(), s.x, s.y, s.z)
    }
}
