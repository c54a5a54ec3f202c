//! One experiment: one law, one trajectory, one set of conditions, one seed. The loop is a pipeline of named
//! stages run at the control rate: sense -> control -> log -> actuate and integrate.

use std::collections::BTreeMap;
use std::path::PathBuf;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use taskspace_controllers::{Constrained, Gains, Law, Limits, StepInput, Task, TaskController};
use taskspace_dynamics::{frame_placement, gravity, Data, FrameId, Model, Transform};

use crate::condition::{Condition, ControllerModel, Engine};
use crate::contact::ContactMetrics;
use crate::error::SimError;
use crate::limits::LimitMetrics;
use crate::scene::ObstacleScene;
use crate::mcap_log::{LogSample, McapLog};
use crate::metrics::{Metrics, TimeSeries};
use crate::model_error::perturb_model;
use crate::plant::{NativePlant, Plant};
use crate::rapier_plant::RapierPlant;
use crate::robot::{Robot, RobotDescription};
use crate::sensor::Sensors;
use crate::trajectory::{Trajectory, TrajectoryConfig};

/// A task error beyond this multiple of the trajectory's size ([`TrajectoryConfig::size`], at least
/// [`DIVERGENCE_MIN_SIZE`] of the arm's reach) counts as divergence: the arm has left the task. 2.5 x the
/// default 0.2 m figure-8 is the 0.5 m this criterion was before it followed the trajectory.
pub const DIVERGENCE_ERROR_FACTOR: f64 = 2.5;
/// The smallest trajectory size the task-error limit assumes, as a fraction of the arm's reach
/// ([`Robot::reach`]), so that a hold or a millimetre move does not diverge at once.
pub const DIVERGENCE_MIN_SIZE: f64 = 0.1;
/// A joint speed beyond this multiple of the joint's URDF velocity limit counts as divergence (10 x the default
/// arm's 3-5 rad/s is about the 50 rad/s this criterion was before it followed the URDF).
pub const DIVERGENCE_SPEED_FACTOR: f64 = 10.0;
/// The divergence speed (rad/s or m/s) of a joint whose URDF gives no velocity limit.
pub const DIVERGENCE_SPEED: f64 = 50.0;

/// The limits beyond which a run counts as diverged, relative to the trajectory and the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct DivergenceLimits {
    /// Task error (m): [`DIVERGENCE_ERROR_FACTOR`] x the trajectory's size (at least [`DIVERGENCE_MIN_SIZE`] x
    /// the reach).
    pub task_error: f64,
    /// Per joint speed (rad/s or m/s): [`DIVERGENCE_SPEED_FACTOR`] x the URDF velocity limit, or
    /// [`DIVERGENCE_SPEED`] where the URDF gives none.
    pub joint_speed: Vec<f64>,
}

impl DivergenceLimits {
    /// The limits of `trajectory` on `robot`.
    pub fn new(robot: &Robot, trajectory: &TrajectoryConfig) -> Result<Self, SimError> {
        let (_, reach) = robot.reach()?;
        let joint_speed = robot
            .model
            .joints()
            .iter()
            .map(|j| {
                let v = j.limits.velocity;
                if v.is_finite() && v > 0.0 { DIVERGENCE_SPEED_FACTOR * v } else { DIVERGENCE_SPEED }
            })
            .collect();
        Ok(DivergenceLimits { task_error: DIVERGENCE_ERROR_FACTOR * trajectory.size().max(DIVERGENCE_MIN_SIZE * reach), joint_speed })
    }
}

/// Everything that defines a run. Saved with every result, so a result file says what produced it, and reruns
/// it: [`Robot::from_description`] rebuilds the robot from `robot`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentConfig {
    /// The robot (URDF and its hash, task frame and offset, rest posture); the default arm when absent.
    #[serde(default = "RobotDescription::default_arm")]
    pub robot: RobotDescription,
    /// The control law.
    pub law: Law,
    /// The reference.
    pub trajectory: TrajectoryConfig,
    /// The conditions.
    pub condition: Condition,
    /// Gains, shared by all laws.
    pub gains: Gains,
    /// Seed of the model error and the sensor noise (the same seed gives the same run).
    pub seed: u64,
}

impl ExperimentConfig {
    /// A run of `law` on `robot` along `trajectory` under `condition` with the robot's default gains
    /// ([`Robot::default_gains`]) and seed 1.
    /// A planar trajectory without its plane gets the robot's [`Robot::default_plane`].
    pub fn new(robot: &Robot, law: Law, mut trajectory: TrajectoryConfig, condition: Condition) -> Result<Self, SimError> {
        trajectory.resolve_plane(|| robot.default_plane())?;
        Ok(ExperimentConfig { robot: robot.description(), law, trajectory, condition, gains: robot.default_gains()?, seed: 1 })
    }
}

/// What a run produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The configuration that produced it.
    pub config: ExperimentConfig,
    /// The summary.
    pub metrics: Metrics,
    /// The time series.
    pub series: TimeSeries,
    /// The contact metrics, for a condition with an obstacle or a push.
    #[serde(default)]
    pub contact: Option<ContactMetrics>,
}

/// Runs one experiment on `robot`, which `config.robot` must describe (the same URDF hash, task frame and
/// offset, rest posture); with `mcap`, also writes a log there (complete even if the run diverges).
///
/// A divergence (non-finite state, task error or joint speed beyond the [`DivergenceLimits`] of the trajectory
/// and the robot, a controller that cannot produce a torque) ends the run early and is reported in the
/// metrics with its time; it is not an error. Errors are for configurations that cannot run at all.
pub fn run_experiment(robot: &Robot, config: &ExperimentConfig, mcap: Option<PathBuf>) -> Result<RunResult, SimError> {
    config.condition.validate()?;
    let model = controller_model(&robot.model, &config.condition.controller_model, config.seed)?;
    run_with_controller_model(robot, config, model, mcap)
}

/// [`run_experiment`] with the controller's model already built by [`controller_model`] for `config` (its
/// condition validated): [`crate::run_table`] builds it once for all its runs, which share condition and seed,
/// instead of perturbing or identifying it again for every run.
pub(crate) fn run_with_controller_model(
    robot: &Robot,
    config: &ExperimentConfig,
    controller_model: Model,
    mcap: Option<PathBuf>,
) -> Result<RunResult, SimError> {
    let n = robot.model.nv();
    // The plane a planar trajectory runs in is part of the record: the robot's default unless given.
    let mut config = config.clone();
    config.trajectory.resolve_plane(|| robot.default_plane())?;
    let config = &config;
    robot.matches(&config.robot).map_err(|diff| SimError::InvalidConfig(format!("the configuration's robot is not the robot given: {diff}")))?;
    robot.check_rest()?;
    let frame = robot.model.frame_id(&robot.task_frame)?;
    let offset = Vector3::from(robot.task_offset);
    let task = Task::Position { frame: robot.task_frame.clone(), offset: robot.task_offset };
    let mut controller = build_controller(robot, config, controller_model, task)?;

    let dt = 1.0 / config.condition.control_rate_hz;
    let mut plant = build_plant(robot, &config.condition, &config.trajectory.scene_frame())?;
    let mut truth = Data::new(&robot.model);
    // Start at rest at the rest posture, the valves already holding the arm against gravity.
    let hold = gravity(&robot.model, &mut truth, &robot.rest)?.as_slice().to_vec();
    plant.reset(&robot.rest, &vec![0.0; n], &hold)?;
    let start = task_position(&robot.model, &mut truth, &robot.rest, frame, &offset)?;
    let limits = DivergenceLimits::new(robot, &config.trajectory)?;
    let trajectory = Trajectory::new(config.trajectory.clone(), start)?;
    robot.check_reach(&trajectory)?;
    let mut sensors = Sensors::for_model(config.condition.sensors.clone(), &robot.model, sensor_seed(config.seed))?;
    controller.reset();

    let mut log = match &mcap {
        Some(path) => {
            let mut meta = BTreeMap::new();
            meta.insert("config".to_string(), serde_json::to_string(config).unwrap_or_default());
            let obstacle = match &config.condition.obstacle {
                Some(o) => Some(ObstacleScene {
                    obstacle: o.clone(),
                    rest_point: robot.rest_task_position()?.into(),
                    axes: config.trajectory.scene_frame(),
                }),
                None => None,
            };
            Some(McapLog::create(path, robot, obstacle, &meta)?)
        }
        None => None,
    };
    let frame_names: Vec<String> = robot.model.frames().iter().map(|f| f.name.clone()).collect();
    let mut frame_placements: Vec<Transform> = vec![Transform::IDENTITY; frame_names.len()];

    let steps = (trajectory.duration() / dt).round() as usize;
    let mut series = TimeSeries { joints: n, ..TimeSeries::default() };
    let mut tau_cmd = vec![0.0; n];
    let mut diverged: Option<(f64, String)> = None;
    for k in 0..=steps {
        let t = k as f64 * dt;
        // sense
        let reference = trajectory.sample(t);
        let x = task_position(&robot.model, &mut truth, plant.q(), frame, &offset)?;
        sensors.read_joints(plant.q(), plant.v(), dt);
        let measured_task = sensors.read_task(t, &x);
        // control
        let mut input =
            StepInput::new(sensors.q(), sensors.v(), reference.x.as_slice(), reference.xd.as_slice(), reference.xdd.as_slice(), dt);
        if let Some(m) = &measured_task {
            input = input.with_feedback(m.x.as_slice(), m.xd.as_slice());
        }
        if let Err(e) = controller.step(&input, &mut tau_cmd) {
            diverged = Some((t, format!("controller: {e}")));
            break;
        }
        // log
        let e = reference.x - x;
        record(&mut series, t, plant.as_ref(), (sensors.q(), sensors.v()), &tau_cmd, &x, &reference.x, &robot.rest);
        if let Some(q_r) = controller.reference_posture() {
            series.windup.push(q_r.iter().zip(plant.q()).map(|(r, q)| (r - q).powi(2)).sum::<f64>().sqrt());
        }
        if let Some(log) = log.as_mut() {
            for (i, f) in robot.model.frames().iter().enumerate() {
                frame_placements[i] = match f.joint {
                    Some(j) => truth.joint_placement(j).compose(&f.placement),
                    None => f.placement,
                };
            }
            let sample = LogSample {
                t,
                q: plant.q(),
                v: plant.v(),
                q_measured: sensors.q(),
                v_measured: sensors.v(),
                tau_cmd: &tau_cmd,
                tau: plant.applied_torque(),
                x_d: &reference.x,
                x: &x,
                hydraulic: plant.hydraulic(),
            };
            log.write_sample(&sample, &frame_names, &frame_placements)?;
        }
        if e.norm() > limits.task_error {
            let why = format!("task error {:.3} m exceeds {:.3} m ({DIVERGENCE_ERROR_FACTOR} x the trajectory's size)", e.norm(), limits.task_error);
            diverged = Some((t, why));
            break;
        }
        if let Some(i) = plant.v().iter().zip(&limits.joint_speed).position(|(v, limit)| v.abs() > *limit) {
            let why = format!(
                "joint {i} speed {:.1} rad/s exceeds {:.1} rad/s ({DIVERGENCE_SPEED_FACTOR} x the URDF velocity limit, or {DIVERGENCE_SPEED} without one)",
                plant.v()[i],
                limits.joint_speed[i]
            );
            diverged = Some((t, why));
            break;
        }
        if k == steps {
            break;
        }
        // actuate and integrate
        if let Err(err) = plant.advance(&tau_cmd, dt) {
            match err {
                SimError::Diverged { time, reason } => diverged = Some((time, reason)),
                SimError::JointLimit { .. } => diverged = Some((plant.time(), err.to_string())),
                other => return Err(other),
            }
            break;
        }
    }
    if let Some(log) = log {
        log.finish()?;
    }
    let push_start = config.condition.push.as_ref().map(|p| p.start);
    let contact =
        config.condition.disturbance_end().map(|end| ContactMetrics::compute(&series, end, push_start, diverged.is_some()));
    let mut metrics = Metrics::compute(&series, trajectory.measurement_window(), diverged);
    metrics.limits = LimitMetrics::compute(&series, &robot.model);
    metrics.torque_saturation = crate::metrics::torque_saturation(&series, &saturation_limits(robot, &config.condition));
    if metrics.diverged_at.is_none() {
        let effort: Vec<f64> = robot.model.joints().iter().map(|j| j.limits.effort).collect();
        metrics.high_frequency_effort = crate::metrics::high_frequency_effort(&series, &effort, trajectory.measurement_window());
    }
    Ok(RunResult { config: config.clone(), metrics, series, contact })
}
/// The law of `config`, or its constrained variant ([`Constrained`]) under a condition with
/// [`crate::condition::Condition::constrained`]: the robot's URDF position and velocity limits, the torque limits
/// at which the plant saturates ([`saturation_limits`]) and the condition's braking deceleration.
fn build_controller(robot: &Robot, config: &ExperimentConfig, model: Model, task: Task) -> Result<Box<dyn TaskController + Send>, SimError> {
    Ok(match &config.condition.constrained {
        None => config.law.build(model, task, config.gains.clone())?,
        Some(c) => {
            let mut limits = Limits::from_model(&robot.model, c.braking);
            limits.torque = saturation_limits(robot, &config.condition);
            Box::new(Constrained::new(config.law, model, task, config.gains.clone(), limits)?)
        }
    })
}

/// Per joint, the torque at which the condition's plant clips the command: the URDF effort x
/// [`crate::PlantConfig::torque_limit_scale`] (infinite without saturation).
pub fn saturation_limits(robot: &Robot, condition: &Condition) -> Vec<f64> {
    robot.model.joints().iter().map(|j| j.limits.effort * condition.plant.torque_limit_scale).collect()
}

/// The seed of the sensor noise of a run with `seed`: a different stream than the model error's.
pub fn sensor_seed(seed: u64) -> u64 {
    seed.wrapping_add(0x5e45_0125)
}

/// The plant of the condition's engine; an obstacle or a push needs rapier (checked by `Condition::validate`).
/// An obstacle is placed along `axes` (the trajectory's [`TrajectoryConfig::scene_frame`]).
pub fn build_plant(robot: &Robot, condition: &Condition, axes: &nalgebra::Matrix3<f64>) -> Result<Box<dyn Plant>, SimError> {
    Ok(match condition.engine {
        Engine::Native => Box::new(NativePlant::new(robot.model.clone(), condition.plant.clone())?),
        Engine::Rapier => {
            let plant = RapierPlant::new(robot.model.clone(), condition.plant.clone())?;
            if condition.obstacle.is_some() || condition.push.is_some() {
                let rest_point = robot.rest_task_position()?.into();
                let (obstacle, push) = (condition.obstacle.clone(), condition.push.clone());
                Box::new(plant.with_contact(&robot.task_frame, robot.task_offset, rest_point, *axes, obstacle, push)?)
            } else {
                Box::new(plant)
            }
        }
    })
}

/// The controller's model under the condition (for a run with `seed`).
pub fn controller_model(truth: &Model, spec: &ControllerModel, seed: u64) -> Result<Model, SimError> {
    match spec {
        ControllerModel::Exact {} => Ok(truth.clone()),
        ControllerModel::Perturbed { magnitude } => perturb_model(truth, *magnitude, seed),
        ControllerModel::Identified { estimator, identification } => {
            crate::identification::identified_model(truth, *estimator, identification)
        }
        ControllerModel::Urdf { path } => {
            let model = Model::from_urdf_file(path)?;
            if model.joint_names() != truth.joint_names() {
                return Err(SimError::InvalidConfig(format!(
                    "the controller URDF {path} has joints {:?}, the plant {:?}",
                    model.joint_names(),
                    truth.joint_names()
                )));
            }
            Ok(model)
        }
    }
}

/// The true task position (forward kinematics of the true model at the true q; also fills the joint placements).
fn task_position(model: &Model, data: &mut Data, q: &[f64], frame: FrameId, offset: &Vector3<f64>) -> Result<Vector3<f64>, SimError> {
    Ok(frame_placement(model, data, q, frame)?.act_point(offset))
}

/// One row of the time series: the true state, what the sensors gave the controller (`measured`: q, v), the
/// torques and the task.
#[allow(clippy::too_many_arguments)]
fn record(
    series: &mut TimeSeries,
    t: f64,
    plant: &dyn Plant,
    measured: (&[f64], &[f64]),
    tau_cmd: &[f64],
    x: &Vector3<f64>,
    x_d: &Vector3<f64>,
    rest: &[f64],
) {
    series.t.push(t);
    series.q.extend_from_slice(plant.q());
    series.v.extend_from_slice(plant.v());
    series.q_measured.extend_from_slice(measured.0);
    series.v_measured.extend_from_slice(measured.1);
    series.tau_cmd.extend_from_slice(tau_cmd);
    series.tau.extend_from_slice(plant.applied_torque());
    series.x.extend_from_slice(x.as_slice());
    series.x_d.extend_from_slice(x_d.as_slice());
    series.e.extend_from_slice((x_d - x).as_slice());
    series.contact_force.push(plant.contact_force());
    series.posture_error.push(plant.q().iter().zip(rest).map(|(q, r)| (q - r).powi(2)).sum::<f64>().sqrt());
    if let Some(h) = plant.hydraulic() {
        series.pressure_a.extend_from_slice(h.pressure_a);
        series.pressure_b.extend_from_slice(h.pressure_b);
        series.spool.extend_from_slice(h.spool);
    }
}
