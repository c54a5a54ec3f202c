//! Experimental conditions: everything about a run except the law and the trajectory, with presets.
//!
//! - `ideal`: the controller knows the plant exactly; no valve lag, no friction, no noise, control at 500 Hz.
//!   The paper: "in numerical simulations, all the controllers worked equally well".
//! - `hydraulic`: what made the laws differ on the real arm: a controller model with 20 % inertial errors, a
//!   5 ms valve lag, joint friction unknown to the controller (the URDF's, with a floor of Coulomb 0.2 % of the
//!   effort limit and viscous 1 % of effort / velocity limit for URDFs without friction:
//!   [`FrictionFloor::HYDRAULIC`], recorded in the condition; the default arm's URDF friction lies above it),
//!   and encoder noise.
//!
//! - `contact`: `ideal` simulated by rapier, with a rigid box that blocks the right lobe of the medium (4 s)
//!   figure-8 on the default arm (passes at 2-3.6 s and 6.1-7.9 s) until 7 s, while the hand presses on it
//!   in the second pass, then moves 0.3 m away in 0.2 s. See [`crate::contact`].
//!
//! - `identified-ls`, `identified-consistent`: `hydraulic` with the controller model identified from simulated
//!   noisy data (least squares or log-Cholesky) instead of random 20 % errors; see [`crate::identification`].
//!
//! - `sarcos`: the arm as the paper ran it, as far as it is modelled: the electro-hydraulic servo of
//!   [`crate::HydraulicConfig::default`] on every joint (100 Hz spool, 20.7 MPa supply, 689 MPa effective bulk
//!   modulus, pistons sized from the URDF effort limits, a 2 kHz local torque servo whose design with the
//!   spool gives the blocked joint 30 Hz, full load-velocity compensation), the URDF friction, the controller
//!   model `identified-consistent` identifies, control at 500 Hz, and realistic sensing: a 16-bit ADC over
//!   each joint range (27-46 µrad on the default arm) after 1e-4 rad of noise, the velocity by differences of
//!   the measured angle through a 50 Hz first-order low-pass (no velocity sensor), and one control period of
//!   computation and transport delay.
//!
//! Any condition can run the laws constrained ([`Condition::constrained`], off in every preset): the command of
//! the law made the closest one that respects the joint limits, instead of saturated by the plant.
//!
//! Every number is a field with the value written below, and each can be overridden (CLI flags, Python
//! keyword arguments, or the JSON of a saved result).

use serde::{Deserialize, Serialize};

use crate::actuator::{ActuatorConfig, HydraulicConfig};
use crate::contact::{Obstacle, Push};
use crate::error::SimError;
use crate::plant::{FrictionFloor, Integrator, JointLimitMode, PlantConfig};
use crate::sensor::SensorConfig;

/// Where the controller's model comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ControllerModel {
    /// The plant's own model (a struct variant without fields, `{"kind": "exact"}`, so that a misspelt field
    /// next to the kind is refused: serde ignores the other fields of a unit variant).
    Exact {},
    /// The plant's model with every body perturbed by up to `magnitude` (see [`crate::perturb_model`]), drawn
    /// from the run's seed.
    Perturbed {
        /// Relative magnitude in [0, 1).
        magnitude: f64,
    },
    /// A second URDF with the same joints.
    Urdf {
        /// Path of the URDF file.
        path: String,
    },
    /// Identified from simulated noisy data of the plant (see [`crate::identification`]): least squares
    /// (possibly inconsistent, `M(q)` maybe not positive definite) or the consistent log-Cholesky estimate.
    /// Deterministic given `identification.seed` (not the run's seed, so every law gets the same model).
    Identified {
        /// Which estimate.
        estimator: crate::identification::Estimator,
        /// Excitation, noise levels, duration, seed.
        #[serde(default)]
        identification: crate::identification::IdentificationConfig,
    },
}

/// The physics engine that simulates the plant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Engine {
    /// This project's forward dynamics ([`crate::NativePlant`]), the default; no contact.
    #[default]
    Native,
    /// Rapier's reduced-coordinate multibody ([`crate::RapierPlant`]): semi-implicit Euler, with contact.
    Rapier,
}

impl Engine {
    /// An engine by name: `native` or `rapier`.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        match name {
            "native" => Ok(Engine::Native),
            "rapier" => Ok(Engine::Rapier),
            _ => Err(SimError::InvalidConfig(format!("unknown engine '{name}' (known: native, rapier)"))),
        }
    }
}

/// One set of conditions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// Name shown in tables (`ideal`, `hydraulic`, or a user's own).
    pub name: String,
    /// Control rate in Hz (the plant rate must be a multiple of it).
    pub control_rate_hz: f64,
    /// The plant.
    pub plant: PlantConfig,
    /// The controller's model.
    pub controller_model: ControllerModel,
    /// The sensors.
    pub sensors: SensorConfig,
    /// The physics engine, default native.
    #[serde(default)]
    pub engine: Engine,
    /// A rigid obstacle for the end-effector (rapier only).
    #[serde(default)]
    pub obstacle: Option<Obstacle>,
    /// An external push on a link (rapier only).
    #[serde(default)]
    pub push: Option<Push>,
    /// Run the constrained variant of the law ([`taskspace_controllers::Constrained`]): its command made the
    /// closest one, in the law's metric, that respects the joint limits. `None` (the default, and what every
    /// preset has): the plain law, whose command the plant saturates after the fact. Absent from the JSON
    /// when `None`, so the records of plain runs are those written before the option existed. A step whose limits
    /// conflict (the QP is infeasible) gives no torque: the run ends there as a divergence whose reason starts
    /// with `controller: no command respects the limits`, never as a success.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constrained: Option<LimitConstraints>,
}

/// The limits a constrained run's law respects ([`Condition::constrained`]): the robot's URDF position and
/// velocity limits, the torque limits the plant saturates at (the URDF efforts x
/// [`PlantConfig::torque_limit_scale`], so a command within them is never clipped), and the deceleration kept in
/// reserve to stop before a position limit ([`taskspace_controllers::Limits`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LimitConstraints {
    /// The braking deceleration (rad/s²) of every joint, default [`LimitConstraints::DEFAULT_BRAKING`].
    pub braking: f64,
}

impl LimitConstraints {
    /// 20 rad/s²: a joint at the default arm's 3 rad/s velocity limit stops in 0.23 rad, about a tenth of a
    /// shoulder's range, and every joint's effort limit gives it with gravity to spare (on the default arm at
    /// rest: gravity torques below 6.5 N m and inertias below 0.6 kg m², so 20 rad/s² takes about 18 N m of a
    /// shoulder's 100). A deceleration the torque limits
    /// cannot produce makes the limits conflict near a position limit: the step reports an infeasible QP.
    pub const DEFAULT_BRAKING: f64 = 20.0;

    /// Checks the braking deceleration (finite, > 0).
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.braking.is_finite() && self.braking > 0.0) {
            return Err(SimError::InvalidConfig(format!("constrained braking must be finite and > 0 rad/s², got {}", self.braking)));
        }
        Ok(())
    }
}

impl Default for LimitConstraints {
    fn default() -> Self {
        LimitConstraints { braking: Self::DEFAULT_BRAKING }
    }
}

impl Condition {
    /// The exact-model, lag-free, noise-free, friction-free condition.
    pub fn ideal() -> Self {
        Condition {
            name: "ideal".into(),
            control_rate_hz: 500.0,
            plant: PlantConfig {
                actuator: ActuatorConfig::Valve {},
                integrator: Integrator::Rk4,
                rate_hz: 2000.0,
                valve_time_constant: 0.0,
                friction_scale: 0.0,
                friction_floor: None,
                coulomb_smoothing: 0.05,
                torque_limit_scale: 1.0,
                joint_limits: JointLimitMode::Spring { stiffness: 500.0, damping: 5.0 },
            },
            controller_model: ControllerModel::Exact {},
            sensors: SensorConfig::default(),
            engine: Engine::Native,
            obstacle: None,
            push: None,
            constrained: None,
        }
    }

    /// The conditions of a hydraulic arm with an identified model: 20 % model error, 5 ms valve lag, the URDF's
    /// friction with the floor [`FrictionFloor::HYDRAULIC`] (which joints it applies to:
    /// [`PlantConfig::joint_friction`]), encoder noise of 1e-4 rad and velocity noise of 0.01 rad/s, control at
    /// 500 Hz.
    pub fn hydraulic() -> Self {
        Condition {
            name: "hydraulic".into(),
            control_rate_hz: 500.0,
            plant: PlantConfig {
                valve_time_constant: 0.005,
                friction_scale: 1.0,
                friction_floor: Some(FrictionFloor::HYDRAULIC),
                ..PlantConfig::default()
            },
            controller_model: ControllerModel::Perturbed { magnitude: 0.2 },
            sensors: SensorConfig { q_noise_std: 1e-4, v_noise_std: 0.01, ..SensorConfig::default() },
            engine: Engine::Native,
            obstacle: None,
            push: None,
            constrained: None,
        }
    }

    /// `ideal` in rapier with an obstacle: a box whose face is 4 cm beyond the hand's rest position along the
    /// figure-8's horizontal axis (+x on the default arm; the medium figure-8 reaches 10 cm), so the 2 cm sphere
    /// on the hand is blocked on every right lobe; released at 7 s, in the middle of the second blocked pass
    /// (6.1-7.9 s), and moved 0.3 m away in 0.2 s. Placed relative to the task point at rest along the axes of
    /// the figure's plane ([`crate::Plane::frame`]), it blocks the same part of the path on any arm.
    pub fn contact() -> Self {
        let (gap, radius, half) = (0.04, 0.02, [0.05, 0.15, 0.15]);
        Condition {
            name: "contact".into(),
            engine: Engine::Rapier,
            obstacle: Some(Obstacle {
                offset: [gap + radius + half[0], 0.0, 0.0],
                half_extents: half,
                release_time: 7.0,
                retreat: [0.3, 0.0, 0.0],
                retreat_duration: 0.2,
                contact_radius: radius,
            }),
            ..Condition::ideal()
        }
    }

    /// When the last disturbance (obstacle or push) ends, if there is one.
    pub fn disturbance_end(&self) -> Option<f64> {
        let ends = [self.obstacle.as_ref().map(Obstacle::end), self.push.as_ref().map(Push::end)];
        ends.into_iter().flatten().reduce(f64::max)
    }

    /// `hydraulic` with a controller model identified from simulated noisy data (`identified-ls` or
    /// `identified-consistent`, with the default [`crate::identification::IdentificationConfig`]).
    pub fn identified(estimator: crate::identification::Estimator) -> Self {
        let name = match estimator {
            crate::identification::Estimator::LeastSquares => "identified-ls",
            crate::identification::Estimator::Consistent => "identified-consistent",
        };
        Condition {
            name: name.into(),
            controller_model: ControllerModel::Identified { estimator, identification: Default::default() },
            ..Condition::hydraulic()
        }
    }

    /// A preset by name.
    pub fn preset(name: &str) -> Result<Self, SimError> {
        match name {
            "ideal" => Ok(Condition::ideal()),
            "hydraulic" => Ok(Condition::hydraulic()),
            "identified-ls" => Ok(Condition::identified(crate::identification::Estimator::LeastSquares)),
            "identified-consistent" => Ok(Condition::identified(crate::identification::Estimator::Consistent)),
            "contact" => Ok(Condition::contact()),
            "sarcos" => Ok(Condition::sarcos()),
            _ => Err(SimError::InvalidConfig(format!("unknown condition '{name}' (known: {})", Self::PRESETS.join(", ")))),
        }
    }

    /// The paper's hydraulic arm as far as it is modelled (see the module documentation).
    pub fn sarcos() -> Self {
        Condition {
            name: "sarcos".into(),
            control_rate_hz: 500.0,
            plant: PlantConfig {
                actuator: ActuatorConfig::Hydraulic(HydraulicConfig::default()),
                valve_time_constant: 0.0,
                friction_scale: 1.0,
                ..PlantConfig::default()
            },
            controller_model: ControllerModel::Identified {
                estimator: crate::identification::Estimator::Consistent,
                identification: Default::default(),
            },
            sensors: SensorConfig {
                q_noise_std: 1e-4,
                adc_bits: 16,
                velocity_from_differences: true,
                velocity_filter_hz: 50.0,
                delay_periods: 1,
                ..SensorConfig::default()
            },
            engine: Engine::Native,
            obstacle: None,
            push: None,
            constrained: None,
        }
    }

    /// Names of the presets.
    pub const PRESETS: [&'static str; 6] = ["ideal", "hydraulic", "identified-ls", "identified-consistent", "contact", "sarcos"];

    /// Plant steps per control period.
    pub fn substeps(&self) -> Result<usize, SimError> {
        let ratio = self.plant.rate_hz / self.control_rate_hz;
        if !(self.control_rate_hz.is_finite() && self.control_rate_hz > 0.0) || (ratio - ratio.round()).abs() > 1e-9 || ratio < 1.0 {
            return Err(SimError::InvalidConfig(format!(
                "the plant rate {} Hz must be a whole multiple of the control rate {} Hz",
                self.plant.rate_hz, self.control_rate_hz
            )));
        }
        Ok(ratio.round() as usize)
    }

    /// Checks every part.
    pub fn validate(&self) -> Result<(), SimError> {
        self.plant.validate()?;
        self.sensors.validate()?;
        self.substeps()?;
        if self.engine == Engine::Native && (self.obstacle.is_some() || self.push.is_some()) {
            return Err(SimError::InvalidConfig(format!(
                "condition '{}': the native engine simulates no contact; an obstacle or a push needs engine rapier",
                self.name
            )));
        }
        if let Some(o) = &self.obstacle {
            o.validate()?;
        }
        if let Some(p) = &self.push {
            p.validate()?;
        }
        if let Some(c) = &self.constrained {
            c.validate()?;
        }
        if let ControllerModel::Identified { identification, .. } = &self.controller_model {
            identification.validate()?;
        }
        if let ControllerModel::Perturbed { magnitude } = self.controller_model {
            if !(0.0..1.0).contains(&magnitude) {
                return Err(SimError::InvalidConfig(format!("model error magnitude must be in [0, 1), got {magnitude}")));
            }
        }
        Ok(())
    }
}
