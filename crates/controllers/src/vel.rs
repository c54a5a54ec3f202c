//! Law 2, `vel`: see [`Vel`].

use taskspace_dynamics::Model;

use crate::controller::{workspace_accessors, workspace_setters, StepInput, TaskController};
use crate::error::ControlError;
use crate::gains::Gains;
use crate::law::Law;
use crate::task::Task;
use crate::workspace::{inverse_dynamics, BackwardDifference, Kinematics, Level, Workspace};

/// Law 2, `vel`: velocity-based control without joint velocity integration, paper Section III-A.2,
/// eqs. (15)-(19).
///
/// ```text
/// ẋ_r = ẋ_d + K_p (x_d - x)                               (15)
/// q̇_r = J† ẋ_r - α (I - J†J) ∇g                           (16)
/// q̈_r = (q̇_r(t) - q̇_r(t - Δt)) / Δt                      (12)
/// τ    = M(q) q̈_r + C(q, q̇) + g(q) + K_qd (q̇_r - q̇)       (17), (18)
/// ```
///
/// The paper says `q̈_r` is obtained "as in (13)"; it means the differentiation (12) (controllers.md).
/// `M q̈_r + C + g` is one RNEA call at the measured state. State: the previous `q̇_r`; the first step after
/// construction or a reset has `q̈_r = 0`.
#[derive(Clone, Debug)]
pub struct Vel {
    ws: Workspace,
    difference: BackwardDifference,
}

impl Vel {
    /// Law 2 for `model` (the controller's model of the robot), `task` and `gains`.
    pub fn new(model: Model, task: Task, gains: Gains) -> Result<Self, ControlError> {
        let n = model.nv();
        Ok(Vel { ws: Workspace::new(model, task, gains)?, difference: BackwardDifference::new(n) })
    }
}

impl TaskController for Vel {
    fn law(&self) -> Law {
        Law::Vel
    }

    workspace_accessors!();
    workspace_setters!();

    fn reset(&mut self) {
        self.ws.reset();
        self.difference.reset();
    }

    fn step(&mut self, input: &StepInput<'_>, tau: &mut [f64]) -> Result<(), ControlError> {
        let ws = &mut self.ws;
        ws.begin(input, tau, Kinematics::Position)?;
        ws.velocity_reference(input.xdot_d); // (15)
        ws.factor_pinv()?;
        // (16) q̇_r = J† ẋ_r + N ξ₁ with ξ₁ = -α ∇g, into n1
        ws.posture_velocity();
        ws.redundancy_resolution(Level::Velocity);
        // (12) q̈_r into n2
        self.difference.update(ws.n1.as_slice(), input.dt, ws.n2.as_mut_slice());
        // (17) τ = rnea(q, q̇, q̈_r) + K_qd (q̇_r - q̇)
        let t = inverse_dynamics((&ws.model, &mut ws.data), input.terms.as_ref(), (input.q, input.qdot, ws.n2.as_slice()), &mut ws.inverse_dynamics)?;
        let kqd = &ws.gains.kqd;
        for i in 0..ws.tau.len() {
            ws.tau[i] = t[i] + kqd[i] * (ws.n1[i] - input.qdot[i]);
        }
        ws.finish(tau)
    }
}
