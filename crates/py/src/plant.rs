//! `taskspace.Plant`: the simulated robot of a condition (Rust `taskspace_sim`), stepped by a controller written
//! in Python.
//!
//! It is what `run_experiment` drives the eight laws with, piece for piece: the condition's engine
//! (`experiment::build_plant`: the native RK4 or semi-implicit Euler plant with valve lag, saturation, friction
//! and joint limits, or rapier with the obstacle and the push), its sensors (`Sensors`, seeded as in a run by
//! `experiment::sensor_seed`) and its controller model (`experiment::controller_model`: exact, perturbed with the
//! run's seed, identified, or a second URDF). A Python loop of `measure`, control, `advance` at the control rate
//! is therefore the experiment's loop, and reproduces it (`tests/test_plant.py`).

use std::sync::{Mutex, OnceLock};

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyString;
use taskspace_dynamics::{frame_placement, gravity, Data, FrameId};
use taskspace_sim::experiment::{build_plant, controller_model, sensor_seed};
use taskspace_sim::{Condition, Plant, Sensors};

use crate::arrays::fixed_vector;
use crate::errors::{guard, TaskspaceError};
use crate::model::PyModel;
use crate::sim::{json_arg, json_value, sim_error, to_json, PyRobot};

/// The mutable part: the plant, the sensors and the time of their last read.
struct State {
    plant: Box<dyn Plant>,
    sensors: Sensors,
    /// Forward kinematics of the true model (the task position the task sensor sees).
    truth: Data,
    /// Plant time of the last joint read, and whether a read happened since the last reset.
    last_read: Option<f64>,
}

/// The simulated robot of a condition, for a controller of your own: `reset`, then at every control period
/// `q, v = plant.measure()`, compute `tau`, `plant.advance(tau)`.
///
/// `condition` is a preset name (`ideal`, `hydraulic`, ...: `taskspace.CONDITIONS`) or a condition dict
/// (`taskspace.condition("hydraulic", plant={...})`); `robot` defaults to the bundled default arm; `seed` seeds
/// the sensor noise and the controller model's error exactly as a run of `taskspace.simulate` with that seed.
/// A new plant is at rest at the robot's rest posture with the valves holding it against gravity, the start
/// of every experiment. Arrays are float64 numpy arrays of shape `(n,)`; a wrong shape raises `ValueError`.
/// `advance` releases the GIL. A plant may be used from one thread at a time.
#[pyclass(frozen, name = "Plant", module = "taskspace")]
pub struct PyPlant {
    state: Mutex<State>,
    robot: Py<PyRobot>,
    condition: Condition,
    seed: u64,
    n: usize,
    frame: FrameId,
    controller_model: OnceLock<Py<PyModel>>,
}

impl PyPlant {
    fn with<R>(&self, what: &str, f: impl FnOnce(&mut State) -> PyResult<R>) -> PyResult<R> {
        let mut state = match self.state.try_lock() {
            Ok(s) => s,
            Err(std::sync::TryLockError::Poisoned(p)) => p.into_inner(),
            Err(std::sync::TryLockError::WouldBlock) => {
                return Err(TaskspaceError::new_err(format!(
                    "Plant.{what}: the plant is being advanced by another thread (use one plant per thread)"
                )))
            }
        };
        f(&mut state)
    }

    fn vector(&self, what: &str, name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<f64>>> {
        let Some(obj) = obj else { return Ok(None) };
        let v = fixed_vector(what, name, obj, self.n)?;
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(TaskspaceError::new_err(format!("{what}: {name}[{i}] is not finite ({})", v[i])));
        }
        Ok(Some(v))
    }
}

/// The condition argument: a preset name, or a dict (or JSON text starting with `{`) of a whole condition.
fn condition_arg(obj: &Bound<'_, PyAny>) -> PyResult<Condition> {
    if let Ok(name) = obj.cast::<PyString>() {
        let name = name.to_cow()?;
        if !name.trim_start().starts_with('{') {
            return Condition::preset(&name).map_err(|e| sim_error("Plant", &e));
        }
    }
    crate::sim::parse("Plant", "condition", &json_arg("condition", obj)?)
}

#[pymethods]
impl PyPlant {
    #[new]
    #[pyo3(signature = (condition = None, robot = None, seed = 1))]
    fn new(py: Python<'_>, condition: Option<&Bound<'_, PyAny>>, robot: Option<Py<PyRobot>>, seed: u64) -> PyResult<Self> {
        let condition = match condition {
            Some(c) => condition_arg(c)?,
            None => Condition::ideal(),
        };
        condition.validate().map_err(|e| sim_error("Plant", &e))?;
        let robot = match robot {
            Some(r) => r,
            None => Py::new(py, PyRobot::default_arm(py)?)?,
        };
        let r = &robot.get().robot;
        let n = r.model.nv();
        let frame = r.model.frame_id(&r.task_frame).map_err(|e| crate::errors::dynamics_error("Plant", &e))?;
        // An obstacle is placed along the axes of the robot's default plane, as for its default figure-8.
        let axes = match condition.obstacle {
            Some(_) => r.default_plane().map_err(|e| sim_error("Plant", &e))?.frame(),
            None => nalgebra::Matrix3::identity(),
        };
        let plant = build_plant(r, &condition, &axes).map_err(|e| sim_error("Plant", &e))?;
        let sensors = Sensors::for_model(condition.sensors.clone(), &r.model, sensor_seed(seed)).map_err(|e| sim_error("Plant", &e))?;
        let state = State { plant, sensors, truth: Data::new(&r.model), last_read: None };
        let this = PyPlant { state: Mutex::new(state), robot, condition, seed, n, frame, controller_model: OnceLock::new() };
        this.reset(py, None, None, None)?;
        Ok(this)
    }

    /// Puts the robot at `q` (default the rest posture) with velocities `v` (default 0) and the valves delivering
    /// `tau` (default the gravity torque at `q`, which holds the arm still); time restarts at 0 and the sensors
    /// start over (the same noise as a run with this seed).
    #[pyo3(signature = (q = None, v = None, tau = None))]
    fn reset(&self, py: Python<'_>, q: Option<&Bound<'_, PyAny>>, v: Option<&Bound<'_, PyAny>>, tau: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let f = "Plant.reset";
        let robot = &self.robot.get().robot;
        let q = self.vector(f, "q", q)?.unwrap_or_else(|| robot.rest.clone());
        let v = self.vector(f, "v", v)?.unwrap_or_else(|| vec![0.0; self.n]);
        let tau = self.vector(f, "tau", tau)?;
        let sensors = Sensors::for_model(self.condition.sensors.clone(), &robot.model, sensor_seed(self.seed)).map_err(|e| sim_error(f, &e))?;
        self.with("reset", |s| {
            let tau = match tau {
                Some(t) => t,
                None => gravity(&robot.model, &mut s.truth, &q).map_err(|e| crate::errors::dynamics_error(f, &e))?.as_slice().to_vec(),
            };
            py.detach(|| guard(f, || s.plant.reset(&q, &v, &tau)))?.map_err(|e| sim_error(f, &e))?;
            s.sensors = sensors;
            s.last_read = None;
            Ok(())
        })
    }

    /// Holds the torque command `tau_cmd` (n,) for `duration` seconds (default one control period,
    /// `control_period`), integrating at the plant rate: the valves follow it with their lag, saturated at the
    /// effort limits. `duration` must be a whole number of plant steps (`step_size`). A divergence of the
    /// simulation (a non-finite state) or, with `joint_limits = "error"`, a joint leaving its range raises
    /// `TaskspaceError` with the time.
    #[pyo3(signature = (tau_cmd, duration = None))]
    fn advance(&self, py: Python<'_>, tau_cmd: &Bound<'_, PyAny>, duration: Option<f64>) -> PyResult<()> {
        let f = "Plant.advance";
        let tau = fixed_vector(f, "tau_cmd", tau_cmd, self.n)?;
        let duration = duration.unwrap_or(1.0 / self.condition.control_rate_hz);
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(TaskspaceError::new_err(format!("{f}: duration must be finite and >= 0, got {duration}")));
        }
        self.with("advance", |s| py.detach(|| guard(f, || s.plant.advance(&tau, duration)))?.map_err(|e| sim_error(f, &e)))
    }

    /// What the condition's joint sensors read now: `(q, v)`, each (n,), with the encoder noise, or the velocity
    /// from differences of the noisy positions over the time since the last read (0 at the first read, from rest).
    /// Reading twice at one instant gives the same values. Call it once per control period, before
    /// `measure_task`, as the experiment does: the noise then is that of a run with this seed.
    fn measure<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let control_period = 1.0 / self.condition.control_rate_hz;
        let (q, v) = self.with("measure", |s| {
            let now = s.plant.time();
            match s.last_read {
                Some(t) if t == now => {}
                last => {
                    let dt = last.map_or(control_period, |t| now - t);
                    s.sensors.read_joints(s.plant.q(), s.plant.v(), dt);
                    s.last_read = Some(now);
                }
            }
            Ok((s.sensors.q().to_vec(), s.sensors.v().to_vec()))
        })?;
        Ok((PyArray1::from_vec(py, q), PyArray1::from_vec(py, v)))
    }

    /// What the condition's task-space sensor (`sensors.vision`, e.g. 60 Hz vision) delivers now: `(x, xdot)`,
    /// each (3,), the latest capture that has arrived, or None (no such sensor, or nothing delivered yet). The
    /// sensor captures on its own clock when this is called at or after a capture time: call it every control
    /// period.
    #[allow(clippy::type_complexity)]
    fn measure_task<'py>(&self, py: Python<'py>) -> PyResult<Option<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)>> {
        let robot = &self.robot.get().robot;
        let measured = self.with("measure_task", |s| {
            let x = frame_placement(&robot.model, &mut s.truth, s.plant.q(), self.frame)
                .map_err(|e| crate::errors::dynamics_error("Plant.measure_task", &e))?
                .trans;
            Ok(s.sensors.read_task(s.plant.time(), &x))
        })?;
        Ok(measured.map(|m| (PyArray1::from_slice(py, m.x.as_slice()), PyArray1::from_slice(py, m.xd.as_slice()))))
    }

    /// The true task position (3,): the origin of the robot's task frame at the true `q` (what the metrics use).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let robot = &self.robot.get().robot;
        let x = self.with("x", |s| {
            Ok(frame_placement(&robot.model, &mut s.truth, s.plant.q(), self.frame)
                .map_err(|e| crate::errors::dynamics_error("Plant.x", &e))?
                .trans)
        })?;
        Ok(PyArray1::from_slice(py, x.as_slice()))
    }

    /// True joint positions (n,).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.with("q", |s| Ok(PyArray1::from_slice(py, s.plant.q())))
    }

    /// True joint velocities (n,).
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.with("v", |s| Ok(PyArray1::from_slice(py, s.plant.v())))
    }

    /// The torques the actuators deliver now (n,): after saturation and the valve lag, before friction.
    #[getter]
    fn applied_torque<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.with("applied_torque", |s| Ok(PyArray1::from_slice(py, s.plant.applied_torque())))
    }

    /// Magnitude of the contact force on the robot over the last plant step (N); 0 without contact.
    #[getter]
    fn contact_force(&self) -> PyResult<f64> {
        self.with("contact_force", |s| Ok(s.plant.contact_force()))
    }

    /// Simulated time since the last reset (s).
    #[getter]
    fn time(&self) -> PyResult<f64> {
        self.with("time", |s| Ok(s.plant.time()))
    }

    /// The number of joints n.
    #[getter]
    fn nv(&self) -> usize {
        self.n
    }

    /// The control period of the condition (s): `1 / control_rate_hz`, the default of `advance`.
    #[getter]
    fn control_period(&self) -> f64 {
        1.0 / self.condition.control_rate_hz
    }

    /// The plant's integration step (s): `1 / plant.rate_hz`.
    #[getter]
    fn step_size(&self) -> f64 {
        1.0 / self.condition.plant.rate_hz
    }

    /// The seed of the sensor noise and the model error.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// The robot.
    #[getter]
    fn robot(&self, py: Python<'_>) -> Py<PyRobot> {
        self.robot.clone_ref(py)
    }

    /// The condition, as a dict (every field).
    #[getter]
    fn condition<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_value(py, &to_json("condition", &self.condition)?)
    }

    /// The model a controller has of this robot under the condition: the true model for `exact`, perturbed with
    /// this plant's seed, identified, or another URDF, exactly as the eight laws get it in a run. Built on first
    /// use (an identified model runs the identification); it is computed, so it does not pickle.
    #[getter]
    fn controller_model(&self, py: Python<'_>) -> PyResult<Py<PyModel>> {
        if let Some(m) = self.controller_model.get() {
            return Ok(m.clone_ref(py));
        }
        let robot = &self.robot.get().robot;
        let spec = &self.condition.controller_model;
        let model = py
            .detach(|| guard("Plant.controller_model", || controller_model(&robot.model, spec, self.seed)))?
            .map_err(|e| sim_error("Plant.controller_model", &e))?;
        let what = format!("the controller model of condition '{}' (seed {})", self.condition.name, self.seed);
        let model = Py::new(py, PyModel::derived(model, what)?)?;
        Ok(self.controller_model.get_or_init(|| model).clone_ref(py))
    }

    fn __repr__(&self) -> PyResult<String> {
        let t = self.time()?;
        Ok(format!(
            "Plant(condition='{}', robot='{}', seed={}, nv={}, time={t:.4} s)",
            self.condition.name,
            self.robot.get().robot.model.name(),
            self.seed,
            self.n
        ))
    }
}
