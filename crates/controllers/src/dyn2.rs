//! Law 8, `dyn2`: see [`Dyn2`].

use taskspace_dynamics::Model;

use crate::controller::{workspace_accessors, workspace_setters, StepInput, TaskController};
use crate::error::ControlError;
use crate::gains::Gains;
use crate::law::Law;
use crate::linalg::{mul, mul_tr_add};
use crate::task::Task;
use crate::workspace::{inverse_dynamics, Kinematics, Workspace};

/// Law 8, `dyn2`: dynamical decoupling control, variation 2 (the inertia matrix premultiplies the null space
/// term, `C` and `g` compensated in joint space), paper Section III-C.3, eqs. (60)-(65):
///
/// ```text
/// τ_null = M q̈₀,  q̈₀ = -K_qd q̇ - α ∇g                      (60), (63)
/// τ = C + g + Jᵀ F + (I - Jᵀ J̄ᵀ) M q̈₀                       (61)
/// F = (J M⁻¹ Jᵀ)⁻¹ (ẍ_r - J̇ q̇)                             (62)
/// ```
///
/// computed as `τ = rnea(q, q̇, q̈₀) + Jᵀ M̄ [ẍ_r - J̇ q̇ - J q̈₀]` (using `J M⁻¹ M q̈₀ = J q̈₀`, so that the
/// null-space term stays out of the task even when `M̄` carries a ridge). With an exact model, `ẍ = ẍ_r` (64),
/// and a null-space torque gives no task acceleration.
#[derive(Clone, Debug)]
pub struct Dyn2 {
    ws: Workspace,
}

impl Dyn2 {
    /// Law 8 for `model` (the controller's model of the robot), `task` and `gains`.
    pub fn new(model: Model, task: Task, gains: Gains) -> Result<Self, ControlError> {
        Ok(Dyn2 { ws: Workspace::new(model, task, gains)? })
    }
}

impl TaskController for Dyn2 {
    fn law(&self) -> Law {
        Law::Dyn2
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
        ws.factor_inertia(input.q, input.terms.as_ref())?;
        // (63) q̈₀ into n3; (61) τ = M q̈₀ + C + g + Jᵀ F
        ws.damped_posture_term(input.qdot);
        ws.tau.copy_from(
            inverse_dynamics((&ws.model, &mut ws.data), input.terms.as_ref(), (input.q, input.qdot, ws.n3.as_slice()), &mut ws.inverse_dynamics)?,
        );
        // (62) with the projector: F = M̄ [ẍ_r - J̇ q̇ - J q̈₀]
        mul(&ws.jac, ws.n3.as_slice(), ws.m1.as_mut_slice());
        for i in 0..ws.m1.len() {
            ws.m1[i] = ws.task_ref[i] - ws.jdot_v[i] - ws.m1[i];
        }
        ws.jbar.task_force_in_place(ws.m1.as_mut_slice());
        mul_tr_add(&ws.jac, ws.m1.as_slice(), ws.tau.as_mut_slice());
        ws.finish(tau)
    }
}
