//! The actuators: what turns the held torque command into the torque a joint receives. One file per model,
//! behind one interface (`Actuator`) that both plants ([`crate::NativePlant`], [`crate::RapierPlant`]) drive
//! the same way, so the experiment loop never learns which one it runs:
//!
//! | model | file | selected by |
//! |---|---|---|
//! | ideal torque source, `τ = sat(τ_cmd)` | `ideal.rs` | `actuator: valve` with `valve_time_constant = 0` |
//! | first-order valve, `τ̇ = (sat(τ_cmd) - τ) / T_v` | `valve.rs` | `actuator: valve` with `valve_time_constant > 0` (the default) |
//! | electro-hydraulic servo: spool, orifices, chamber pressures, local torque servo | `hydraulic.rs` | `actuator: {kind: hydraulic, ...}` |
//!
//! Friction, the limit spring and the saturation of the command are the joint's, not the actuator's
//! (`joints.rs`): every actuator's torque passes through them.
//!
//! How a plant step uses the seam: the command is saturated once per control period (`Joints::saturate`);
//! before an RK4 step the hydraulic servo predicts its torque over the step (`Actuator::begin_step`);
//! in every stage of the rigid-body integrator the joint receives `Actuator::stage`'s torque (and its torque
//! rate, for RK4 to integrate: the valve's lag, or the hydraulic prediction); after the step, `Actuator::finish_step` advances whatever the actuator
//! integrates itself (the valve's exact exponential outside RK4, the hydraulic states over the joint motion of
//! the step) and writes the delivered torque.
//!
//! `replay.rs` drives the same seam with a recorded joint motion in place of the rigid body, to identify an
//! actuator from a log ([`replay_actuator`]).

mod hydraulic;
mod ideal;
mod joints;
mod replay;
mod valve;

pub use hydraulic::{HydraulicConfig, HydraulicSignals, JointHydraulics, ServoDesign};
pub(crate) use hydraulic::HydraulicServo;
pub use replay::{replay_actuator, RecordedRun};
pub(crate) use ideal::IdealTorqueSource;
pub(crate) use joints::Joints;
pub(crate) use valve::FirstOrderValve;

use serde::{Deserialize, Serialize};
use taskspace_dynamics::Model;

use crate::error::SimError;
use crate::plant::PlantConfig;

/// Which actuator model drives the joints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ActuatorConfig {
    /// The first-order valve of [`PlantConfig::valve_time_constant`], or an ideal torque source when that is 0.
    /// The default: the presets `ideal`, `hydraulic`, `identified-*` and `contact` use it. (A struct variant
    /// without fields, `{"kind": "valve"}`, so that a misspelt field next to the kind is refused: serde ignores
    /// the other fields of a unit variant.)
    Valve {},
    /// The electro-hydraulic servo of [`HydraulicConfig`] (the preset `sarcos`). It has its own dynamics, so
    /// `valve_time_constant` must be 0 with it.
    Hydraulic(HydraulicConfig),
}

impl Default for ActuatorConfig {
    fn default() -> Self {
        ActuatorConfig::Valve {}
    }
}

impl ActuatorConfig {
    /// Checks every number (the parts that need the robot are checked when the plant is built).
    pub fn validate(&self, plant: &PlantConfig) -> Result<(), SimError> {
        match self {
            ActuatorConfig::Valve {} => Ok(()),
            ActuatorConfig::Hydraulic(h) => {
                if plant.valve_time_constant != 0.0 {
                    return Err(SimError::InvalidConfig(format!(
                        "plant.valve_time_constant must be 0 with plant.actuator kind 'hydraulic' (the servo-valve \
                         has its own dynamics), got {}",
                        plant.valve_time_constant
                    )));
                }
                h.validate(plant.rate_hz)
            }
        }
    }
}

/// The actuators of all joints of one plant.
#[derive(Clone, Debug)]
pub(crate) enum Actuator {
    Ideal(IdealTorqueSource),
    Valve(FirstOrderValve),
    Hydraulic(Box<HydraulicServo>),
}

impl Actuator {
    /// The actuators `config` selects for `model`'s joints.
    pub(crate) fn new(model: &Model, config: &PlantConfig) -> Result<Self, SimError> {
        Ok(match &config.actuator {
            ActuatorConfig::Valve {} if config.valve_time_constant == 0.0 => Actuator::Ideal(IdealTorqueSource),
            ActuatorConfig::Valve {} => Actuator::Valve(FirstOrderValve::new(config.valve_time_constant)),
            ActuatorConfig::Hydraulic(h) => Actuator::Hydraulic(Box::new(HydraulicServo::new(model, config, h)?)),
        })
    }

    /// Puts the actuators in the steady state that delivers `tau` at the joint state `(q, v)`; writes back the
    /// torque they deliver there (the same, unless it is beyond what the actuator can deliver).
    pub(crate) fn reset(&mut self, q: &[f64], v: &[f64], tau: &mut [f64]) {
        if let Actuator::Hydraulic(h) = self {
            h.reset(q, v, tau);
        }
    }

    /// Before an RK4 step of size `h` from the joint state `(q, v)` under the held `command`: the hydraulic
    /// servo predicts its torque over the step for [`Actuator::stage`] (the other actuators need nothing).
    pub(crate) fn begin_step(&mut self, h: f64, command: &[f64], q: &[f64], v: &[f64]) {
        if let Actuator::Hydraulic(a) = self {
            a.begin_step(h, command, q, v);
        }
    }

    /// In an integrator stage where joint `i` moves at `v`, its torque state is `tau` and its held (saturated)
    /// command `command`: the torque the joint receives and the rate of the torque state (what RK4
    /// integrates; 0 for an actuator whose torque is not an ODE state of the rigid-body integrator).
    #[inline]
    pub(crate) fn stage(&self, i: usize, command: f64, tau: f64, v: f64) -> (f64, f64) {
        match self {
            Actuator::Ideal(a) => a.stage(command),
            Actuator::Valve(a) => a.stage(command, tau),
            // The hydraulic torque predicted from the step's start; its states advance in `finish_step`.
            Actuator::Hydraulic(h) => (tau, h.stage_rate(i, v)),
        }
    }

    /// After a rigid-body step of `h` from `(q0, v0)` to `(q1, v1)` under the held `command`: advances what the
    /// actuator integrates itself and writes the torque it delivers now into `tau`. `integrated_in_stages` says
    /// the plant's integrator already carried `tau` through its stages with `Actuator::stage`'s rates (RK4).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn finish_step(
        &mut self,
        h: f64,
        integrated_in_stages: bool,
        command: &[f64],
        (q0, v0): (&[f64], &[f64]),
        (q1, v1): (&[f64], &[f64]),
        tau: &mut [f64],
    ) {
        match self {
            Actuator::Ideal(_) => tau.copy_from_slice(command),
            Actuator::Valve(a) => {
                if !integrated_in_stages {
                    a.advance_exactly(h, command, tau);
                }
            }
            Actuator::Hydraulic(a) => a.advance(h, command, (q0, v0), (q1, v1), tau),
        }
    }

    /// Whether the actuator needs the joint state at the start of a step in `Actuator::finish_step`.
    pub(crate) fn needs_step_start(&self) -> bool {
        matches!(self, Actuator::Hydraulic(_))
    }

    /// The hydraulic servo's signals, if this is one.
    pub(crate) fn hydraulic(&self) -> Option<&HydraulicServo> {
        match self {
            Actuator::Hydraulic(h) => Some(h),
            _ => None,
        }
    }
}

/// The number of plant steps of size `h` in one control period `duration`, or an error if it is not whole.
pub(crate) fn whole_steps(duration: f64, h: f64) -> Result<usize, SimError> {
    let steps = (duration / h).round();
    if !(steps >= 1.0) || ((steps * h - duration).abs() > 1e-9 * duration.max(1.0)) {
        return Err(SimError::InvalidConfig(format!(
            "the control period {duration} s is not a whole number of plant steps of {h} s"
        )));
    }
    Ok(steps as usize)
}
