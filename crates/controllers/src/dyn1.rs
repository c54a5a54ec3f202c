//! Law 7, `dyn1`: see [`Dyn1`].

use taskspace_dynamics::Model;

use crate::controller::{workspace_accessors, workspace_setters, StepInput, TaskController};
use crate::error::ControlError;
use crate::gains::Gains;
use crate::law::Law;
use crate::linalg::mul_tr_add;
use crate::task::Task;
use crate::workspace::{bias_forces, Kinematics, Workspace};

/// Law 7, `dyn1`: dynamical decoupling control, variation 1 (no inertia matrix on the null space term, `C` and
/// `g` compensated in joint space), paper Section III-C.2, eqs. (55)-(59):
///
/// ```text
/// τ = C + g + Jᵀ F + (I - Jᵀ J̄ᵀ) τ_null                  (55)
/// F = (J M⁻¹ Jᵀ)⁻¹ (ẍ_r - J̇ q̇)                           (56)
/// τ_null = -K_qd q̇ - α ∇g                                 (57)
/// ```
///
/// computed as `τ = C + g + τ_null + Jᵀ M̄ [ẍ_r - J̇ q̇ - J M⁻¹ τ_null]`, with `M` and `M̄` ridge-regularised
/// ([`crate::InertiaWeightedPinv`]). With an exact model, `ẍ = ẍ_r` (58), and a null-space torque gives no
/// task acceleration.
#[derive(Clone, Debug)]
pub struct Dyn1 {
    ws: Workspace,
}

impl Dyn1 {
    /// Law 7 for `model` (the controller's model of the robot), `task` and `gains`.
    pub fn new(model: Model, task: Task, gains: Gains) -> Result<Self, ControlError> {
        Ok(Dyn1 { ws: Workspace::new(model, task, gains)? })
    }
}

impl TaskController for Dyn1 {
    fn law(&self) -> Law {
        Law::Dyn1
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
        // (55) τ = C + g + τ_null + Jᵀ F, with τ_null (57) in n3
        ws.damped_posture_term(input.qdot);
        let bias = bias_forces((&ws.model, &mut ws.data), input.terms.as_ref(), (input.q, input.qdot), &mut ws.inverse_dynamics)?;
        for i in 0..ws.tau.len() {
            ws.tau[i] = bias[i] + ws.n3[i];
        }
        // (56) with the projector: F = M̄ [ẍ_r - J̇ q̇ - J M⁻¹ τ_null]
        ws.jbar.task_acceleration(ws.n3.as_slice(), ws.m1.as_mut_slice());
        for i in 0..ws.m1.len() {
            ws.m1[i] = ws.task_ref[i] - ws.jdot_v[i] - ws.m1[i];
        }
        ws.jbar.task_force_in_place(ws.m1.as_mut_slice());
        mul_tr_add(&ws.jac, ws.m1.as_slice(), ws.tau.as_mut_slice());
        ws.finish(tau)
    }
}
