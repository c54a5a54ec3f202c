//! Law 5, `acc2`: see [`Acc2`].

use taskspace_dynamics::Model;

use crate::controller::{workspace_accessors, workspace_setters, StepInput, TaskController};
use crate::error::ControlError;
use crate::gains::Gains;
use crate::law::Law;
use crate::task::Task;
use crate::workspace::{inverse_dynamics, Kinematics, Level, Workspace};

/// Law 5, `acc2`: simplified acceleration-based control, variation 2 (no inertia matrix on the null space term),
/// paper Section III-B.3, eqs. (37)-(42). The law the paper found best on the real robot.
///
/// ```text
/// ẍ_r = ẍ_d + K_d ė + K_p e
/// q̈_r = J† (ẍ_r - J̇ q̇)                                    (39)
/// ξ₂  = -K_qd q̇ - α ∇g                                     (40)
/// τ   = M q̈_r + C + g + (I - J†J) ξ₂                       (37), (38)
/// ```
///
/// With an exact model the null-space torque leaks into the task: `ẍ - ẍ_r = J M⁻¹ (I - J†J) ξ₂`, the
/// interference term of (42) (whose printed posture term has the wrong sign; controllers.md).
#[derive(Clone, Debug)]
pub struct Acc2 {
    ws: Workspace,
}

impl Acc2 {
    /// Law 5 for `model` (the controller's model of the robot), `task` and `gains`.
    pub fn new(model: Model, task: Task, gains: Gains) -> Result<Self, ControlError> {
        Ok(Acc2 { ws: Workspace::new(model, task, gains)? })
    }
}

impl TaskController for Acc2 {
    fn law(&self) -> Law {
        Law::Acc2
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
        // (39) q̈_r = J† (ẍ_r - J̇ q̇): the resolution with ξ = 0, into n1
        ws.n3.fill(0.0);
        ws.redundancy_resolution(Level::Acceleration);
        // (40) ξ₂ into n3, N ξ₂ into n2
        ws.damped_posture_term(input.qdot);
        ws.pinv.project(&ws.jac, ws.n3.as_slice(), ws.n2.as_mut_slice());
        // (38) τ = rnea(q, q̇, q̈_r) + N ξ₂
        let t = inverse_dynamics((&ws.model, &mut ws.data), input.terms.as_ref(), (input.q, input.qdot, ws.n1.as_slice()), &mut ws.inverse_dynamics)?;
        for i in 0..ws.tau.len() {
            ws.tau[i] = t[i] + ws.n2[i];
        }
        ws.finish(tau)
    }
}
