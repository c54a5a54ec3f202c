//! Simulation of a hydraulic arm under task-space control: the experiment of Nakanishi et al. (2005).
//!
//! The paper's finding is that laws which look equal on paper, and in an ideal simulation, behave differently
//! on a hydraulic arm with an imperfect model. This crate reproduces those conditions, each configurable and
//! seeded:
//!
//! | piece | module | what it models |
//! |---|---|---|
//! | plant | [`plant`] | true forward dynamics, RK4 or semi-implicit Euler, saturation, friction, limits |
//! | actuators | [`actuator`] | ideal torque source, first-order valve, electro-hydraulic servo with its torque loop |
//! | second engine | [`rapier_plant`] | the same plant in rapier (reduced-coordinate multibody), with contact |
//! | contact | [`contact`] | an obstacle that blocks the end-effector, a push on a link, their metrics |
//! | model error | [`model_error`] | a controller model with perturbed, still consistent inertias (or a second URDF) |
//! | sensors | [`sensor`] | encoder noise, velocity by differences, slow delayed task-space feedback (60 Hz vision) |
//! | reference | [`trajectory`] | figure-8, circle, minimum-jerk move, analytic `x_d, ẋ_d, ẍ_d`, smooth start |
//! | identification | [`identification`] | excitation, noisy data, least squares and consistent estimates |
//! | robot | [`robot`] | the robot as data (URDF and its hash, task frame, rest posture), bundled arms, rest checks |
//! | strict configurations | [`config`] | unknown fields are errors that name the field's path |
//! | conditions | [`condition`] | the presets `ideal`, `hydraulic`, `identified-ls`, `identified-consistent`, `contact`, `sarcos` |
//! | actuator bench | [`characterisation`] | one joint's torque step response and chirp frequency response, blocked, moving or driven |
//! | experiment | [`experiment`] | the loop sense -> control -> log -> actuate and integrate; metrics |
//! | limits | [`limits`] | time beyond and worst excess over the joint position, velocity and effort limits |
//! | table | [`table`] | all laws x the paper's three speeds in parallel, as Table I |
//! | gains files | [`gains_file`] | tuned gains with their provenance (robot hash, condition, seeds, scores) |
//! | logs | [`mcap_log`] | MCAP files for Foxglove |
//!
//! # Timing
//! The controller runs at the condition's control rate (default 500 Hz: SL ran this arm's task servo at 540 Hz)
//! and its torque command is held (zero-order hold) over the plant steps in between (default 2 kHz).
//!
//! # Choice of integrator
//! RK4 is the default. The convergence study (`cargo run --release -p taskspace-sim --example convergence`)
//! integrates the passive default arm falling from its rest posture for 1 s, with every step size, and compares
//! with an RK4 solution at 20 kHz. Its figures are in the README of this crate's folder
//! (`crates/sim/README.md`): RK4 at 2 kHz is more accurate than semi-implicit Euler at 20 kHz, for less than
//! half the evaluations of the dynamics.

#![warn(missing_docs)]

pub mod actuator;
pub mod characterisation;
pub mod condition;
pub mod config;
pub mod contact;
mod error;
pub mod experiment;
pub mod gains_file;
pub mod identification;
pub mod limits;
pub mod mcap_log;
pub mod metrics;
pub mod model_error;
pub mod plant;
pub mod rapier_plant;
pub mod robot;
pub mod scene;
pub mod sensor;
pub mod table;
pub mod trajectory;

pub use actuator::{replay_actuator, ActuatorConfig, HydraulicConfig, HydraulicSignals, RecordedRun, ServoDesign};
pub use characterisation::{characterise, BenchConfig, Characterisation, Load};
pub use condition::{Condition, ControllerModel, Engine, LimitConstraints};
pub use contact::{ContactMetrics, Obstacle, Push};
pub use error::SimError;
pub use experiment::{
    run_experiment, saturation_limits, DivergenceLimits, ExperimentConfig, RunResult, DIVERGENCE_ERROR_FACTOR, DIVERGENCE_MIN_SIZE, DIVERGENCE_SPEED,
    DIVERGENCE_SPEED_FACTOR,
};
pub use limits::{LimitExcess, LimitMetrics};
pub use metrics::{Metrics, TimeSeries};
pub use model_error::perturb_model;
pub use plant::{FrictionFloor, Integrator, JointFriction, JointLimitMode, NativePlant, Plant, PlantConfig};
pub use rapier_plant::RapierPlant;
pub use robot::{Robot, RobotDescription};
pub use scene::ObstacleScene;
pub use sensor::{SensorConfig, Sensors, TaskMeasurement, VisionConfig};
pub use table::{run_table, Table, TableEntry, PAPER_PERIODS};
pub use trajectory::{Plane, TaskSample, Trajectory, TrajectoryConfig};
