//! Law 1, `vel-int`: see [`VelInt`].

use nalgebra::DVector;
use taskspace_dynamics::{rnea, Model};

use crate::controller::{workspace_accessors, workspace_setters, StepInput, TaskController};
use crate::error::ControlError;
use crate::gains::Gains;
use crate::law::Law;
use crate::task::Task;
use crate::workspace::{BackwardDifference, Kinematics, Level, Workspace};

/// Law 1, `vel-int`: velocity-based control with joint velocity integration, paper Section III-A.1,
/// eqs. (10)-(14).
///
/// ```text
/// ẋ_r = ẋ_d + K_p (x_d - x)                                  (10)
/// q̇_r = J† ẋ_r - (I - J†J) α ∇g                              (11)
/// q̈_r = (q̇_r(t) - q̇_r(t - Δt)) / Δt                         (12)
/// q_r  = q_r(t - Δt) + q̇_r(t) Δt                              (13)
/// τ    = M(q_r) q̈_r + C(q_r, q̇_r) + g(q_r) + K_qd (q̇_r - q̇) + K_qp (q_r - q)   (14)
/// ```
///
/// `x`, `J` and `∇g` are those of the measured `q` (so a blocked arm winds up `q_r`, the drawback the paper
/// names); the first three terms of (14) are one RNEA call at the reference state. State: `q_r` and the
/// previous `q̇_r`. After construction or a reset, the first step starts the integration at the measured `q`
/// (`q_r(t₀ - Δt) = q(t₀)`), after [`TaskController::reset_to`] at the posture given, and has `q̈_r = 0` (no
/// history to differentiate).
#[derive(Clone, Debug)]
pub struct VelInt {
    ws: Workspace,
    /// `q_r`, the integrated reference posture (13).
    q_r: DVector<f64>,
    integrating: bool,
    /// The differentiation (12) of `q̇_r`.
    difference: BackwardDifference,
}

impl VelInt {
    /// Law 1 for `model` (the controller's model of the robot), `task` and `gains`.
    pub fn new(model: Model, task: Task, gains: Gains) -> Result<Self, ControlError> {
        let n = model.nv();
        Ok(VelInt {
            ws: Workspace::new(model, task, gains)?,
            q_r: DVector::zeros(n),
            integrating: false,
            difference: BackwardDifference::new(n),
        })
    }
}

impl TaskController for VelInt {
    fn law(&self) -> Law {
        Law::VelInt
    }

    workspace_accessors!();
    workspace_setters!();

    fn reference_posture(&self) -> Option<&[f64]> {
        Some(self.q_r.as_slice())
    }

    fn reset(&mut self) {
        self.ws.reset();
        self.q_r.fill(0.0);
        self.integrating = false;
        self.difference.reset();
    }

    fn reset_to(&mut self, q: &[f64]) -> Result<(), ControlError> {
        crate::error::check_vector("q", q, self.ws.model.nv())?;
        self.reset();
        self.q_r.as_mut_slice().copy_from_slice(q);
        self.integrating = true;
        Ok(())
    }

    fn step(&mut self, input: &StepInput<'_>, tau: &mut [f64]) -> Result<(), ControlError> {
        if input.terms.is_some() {
            return Err(ControlError::TermsUnsupported {
                law: "vel-int",
                reason: "its feedforward (14) is the inverse dynamics at the integrated posture q_r, not at the measured q",
            });
        }
        let ws = &mut self.ws;
        ws.begin(input, tau, Kinematics::Position)?;
        ws.velocity_reference(input.xdot_d); // (10)
        ws.factor_pinv()?;
        // (11) q̇_r = J† ẋ_r + N ξ₁ with ξ₁ = -α ∇g, into n1
        ws.posture_velocity();
        ws.redundancy_resolution(Level::Velocity);
        // (12) q̈_r by backward difference, (13) q_r by Euler integration
        self.difference.update(ws.n1.as_slice(), input.dt, ws.n2.as_mut_slice());
        if !self.integrating {
            self.q_r.as_mut_slice().copy_from_slice(input.q);
            self.integrating = true;
        }
        self.q_r.axpy(input.dt, &ws.n1, 1.0);
        // (14): M(q_r) q̈_r + C(q_r, q̇_r) + g(q_r) = rnea(q_r, q̇_r, q̈_r), plus the joint PD
        let t = rnea(&ws.model, &mut ws.data, self.q_r.as_slice(), ws.n1.as_slice(), ws.n2.as_slice())?;
        let g = &ws.gains;
        for i in 0..ws.tau.len() {
            ws.tau[i] = t[i] + g.kqd[i] * (ws.n1[i] - input.qdot[i]) + g.kqp[i] * (self.q_r[i] - input.q[i]);
        }
        ws.finish(tau)
    }
}
