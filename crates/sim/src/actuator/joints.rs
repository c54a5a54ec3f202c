//! What every joint adds to its actuator's torque, whatever the actuator and whatever integrates the rigid-body
//! dynamics: torque saturation of the command, joint friction and the joint-limit spring of [`PlantConfig`].
//!
//! ```text
//! c       = clamp(τ_cmd, -τ_max, τ_max)                          (saturation of the held command)
//! τ_net   = τ - (b v + f_c tanh(v / v_s)) + τ_limit(q, v)        (what the joint receives from torque τ)
//! ```
//!
//! The native plant ([`crate::NativePlant`]) evaluates `τ_net` at every RK4 stage; the rapier plant
//! ([`crate::RapierPlant`]) once per step. Both get the same numbers from here.

use taskspace_dynamics::Model;

use crate::error::SimError;
use crate::plant::{JointLimitMode, PlantConfig};

/// Per-joint constants of friction, saturation and limits, taken from the true model and the configuration.
#[derive(Clone, Debug)]
pub(crate) struct Joints {
    /// Viscous friction b (N m s/rad) ([`PlantConfig::joint_friction`]).
    viscous: Vec<f64>,
    /// Coulomb friction f_c (N m) ([`PlantConfig::joint_friction`]).
    coulomb: Vec<f64>,
    /// Saturation τ_max (N m), the URDF effort times `torque_limit_scale`.
    effort: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl Joints {
    /// The constants of `model`'s joints under `config`.
    pub(crate) fn new(model: &Model, config: &PlantConfig) -> Self {
        let friction = config.joint_friction(model);
        Joints {
            viscous: friction.iter().map(|f| f.viscous).collect(),
            coulomb: friction.iter().map(|f| f.coulomb).collect(),
            effort: model.joints().iter().map(|j| j.limits.effort * config.torque_limit_scale).collect(),
            lower: model.joints().iter().map(|j| j.limits.lower).collect(),
            upper: model.joints().iter().map(|j| j.limits.upper).collect(),
        }
    }

    /// `command = clamp(tau_cmd, -τ_max, τ_max)` (the caller has checked the length and finiteness).
    pub(crate) fn saturate(&self, tau_cmd: &[f64], command: &mut [f64]) {
        for (i, &t) in tau_cmd.iter().enumerate() {
            let limit = self.effort[i];
            command[i] = t.clamp(-limit, limit);
        }
    }

    /// The torque joint `i` receives at `(q, v)` when its valve delivers `delivered`: minus friction, plus the
    /// limit spring; with [`JointLimitMode::Error`], an error if the joint is out of range.
    #[inline]
    pub(crate) fn net_torque(
        &self,
        config: &PlantConfig,
        model: &Model,
        i: usize,
        q: f64,
        v: f64,
        delivered: f64,
        time: f64,
    ) -> Result<f64, SimError> {
        // tanh is the costliest term of a plant step: skip it where there is no Coulomb friction.
        let coulomb = self.coulomb[i];
        let friction =
            self.viscous[i] * v + if coulomb == 0.0 { 0.0 } else { coulomb * (v / config.coulomb_smoothing).tanh() };
        let limit = match config.joint_limits {
            JointLimitMode::Spring { stiffness, damping } => {
                if q > self.upper[i] {
                    -stiffness * (q - self.upper[i]) - damping * v.max(0.0)
                } else if q < self.lower[i] {
                    -stiffness * (q - self.lower[i]) - damping * v.min(0.0)
                } else {
                    0.0
                }
            }
            JointLimitMode::Error => {
                if q > self.upper[i] || q < self.lower[i] {
                    return Err(SimError::JointLimit { joint: model.joints()[i].name.clone(), position: q, time });
                }
                0.0
            }
            JointLimitMode::Off => 0.0,
        };
        Ok(delivered - friction + limit)
    }
}
