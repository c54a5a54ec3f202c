//! Law 4, `acc1`: see [`Acc1`].

use taskspace_dynamics::Model;

use crate::controller::{workspace_accessors, workspace_setters, StepInput, TaskController};
use crate::error::ControlError;
use crate::gains::Gains;
use crate::law::Law;
use crate::task::Task;
use crate::workspace::{inverse_dynamics, Kinematics, Level, Workspace};

/// Law 4, `acc1`: simplified acceleration-based control, variation 1 (the inertia matrix premultiplies the null
/// space term), paper Section III-B.2, eqs. (32)-(36):
///
/// ```text
/// ẍ_r = ẍ_d + K_d ė + K_p e
/// ξ₂  = -K_qd q̇ - α ∇g                            (34)
/// q̈_r = J† (ẍ_r - J̇ q̇) + (I - J†J) ξ₂             (33)
/// τ   = M q̈_r + C + g                              (32)
/// ```
///
/// `M q̈_r + C + g` is one RNEA call. With an exact model, `ẍ = ẍ_r` (35).
#[derive(Clone, Debug)]
pub struct Acc1 {
    ws: Workspace,
}

impl Acc1 {
    /// Law 4 for `model` (the controller's model of the robot), `task` and `gains`.
    pub fn new(model: Model, task: Task, gains: Gains) -> Result<Self, ControlError> {
        Ok(Acc1 { ws: Workspace::new(model, task, gains)? })
    }
}

impl TaskController for Acc1 {
    fn law(&self) -> Law {
        Law::Acc1
    }

    workspace_accessors!();
    workspace_setters!();

    fn reset(&mut self) {
        self.ws.reset();
    }

    fn step(&mut self, input: &StepInput<'_>, tau: &mut [f64]) -> Result<(), ControlError> {
        let ws = &mut self.ws;
        ws.begin(input, tau, Kinematics::Bias)?;
        ws.acceleration_reference(input.xddot_d);
        ws.factor_pinv()?;
        // (34) ξ₂ into n3, (33) q̈_r into n1
        ws.damped_posture_term(input.qdot);
        ws.redundancy_resolution(Level::Acceleration);
        // (32) τ = M q̈_r + C + g
        ws.tau.copy_from(
            inverse_dynamics((&ws.model, &mut ws.data), input.terms.as_ref(), (input.q, input.qdot, ws.n1.as_slice()), &mut ws.inverse_dynamics)?,
        );
        ws.finish(tau)
    }
}
