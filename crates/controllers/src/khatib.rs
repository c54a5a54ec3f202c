//! Law 6, `khatib`: see [`Khatib`].

use taskspace_dynamics::Model;

use crate::controller::{workspace_accessors, workspace_setters, StepInput, TaskController};
use crate::error::ControlError;
use crate::gains::Gains;
use crate::law::Law;
use crate::linalg::mul_tr_add;
use crate::task::Task;
use crate::workspace::{bias_forces, Kinematics, Workspace};

/// Law 6, `khatib`: Khatib's operational space control (Khatib 1987), paper Section III-C.1, eqs. (43)-(54):
///
/// ```text
/// M̄ = (J M⁻¹ Jᵀ)⁻¹,  C̄ = M̄ (J M⁻¹ C - J̇ q̇),  ḡ = M̄ J M⁻¹ g         (44)-(46)
/// ẍ_r = ẍ_d + K_d (ẋ_d - ẋ) + K_p (x_d - x)                          (48), erratum: K_d, not K_p
/// τ = Jᵀ (M̄ ẍ_r + C̄ + ḡ) + (I - Jᵀ J̄ᵀ) τ_null                        (50), (51)
///   = Jᵀ M̄ [ẍ_r - J̇ q̇ + J M⁻¹ (C + g)] + (I - Jᵀ J̄ᵀ) τ_null            (52), (53)
/// τ_null = -K_qd q̇ - α ∇g
/// ```
///
/// computed as `τ = τ_null + Jᵀ M̄ [ẍ_r - J̇ q̇ + J M⁻¹ (C + g - τ_null)]`, with `M` and `M̄` ridge-regularised
/// ([`crate::InertiaWeightedPinv`]). `C` and `g` are compensated in task space only: the null space gets no
/// gravity compensation (controllers.md). With an exact model, `ẍ = ẍ_r` (49), and a null-space torque gives
/// no task acceleration.
#[derive(Clone, Debug)]
pub struct Khatib {
    ws: Workspace,
}

impl Khatib {
    /// Law 6 for `model` (the controller's model of the robot), `task` and `gains`.
    pub fn new(model: Model, task: Task, gains: Gains) -> Result<Self, ControlError> {
        Ok(Khatib { ws: Workspace::new(model, task, gains)? })
    }
}

impl TaskController for Khatib {
    fn law(&self) -> Law {
        Law::Khatib
    }

    workspace_accessors!();
    workspace_setters!();

    fn reset(&mut self) {
        self.ws.reset();
    }

    fn step(&mut self, input: &StepInput<'_>, tau: &mut [f64]) -> Result<(), ControlError> {
        let ws = &mut self.ws;
        ws.begin(input, tau, Kinematics::Bias)?;
        ws.acceleration_reference(input.xddot_d); // (48)
        ws.factor_inertia(input.q, input.terms.as_ref())?;
        // τ_null into n3; C + g - τ_null into n2
        ws.damped_posture_term(input.qdot);
        let bias = bias_forces((&ws.model, &mut ws.data), input.terms.as_ref(), (input.q, input.qdot), &mut ws.inverse_dynamics)?;
        for i in 0..ws.n2.len() {
            ws.n2[i] = bias[i] - ws.n3[i];
        }
        // a = ẍ_r - J̇ q̇ + J M⁻¹ (C + g - τ_null); F = M̄ a
        ws.jbar.task_acceleration(ws.n2.as_slice(), ws.m1.as_mut_slice());
        for i in 0..ws.m1.len() {
            ws.m1[i] += ws.task_ref[i] - ws.jdot_v[i];
        }
        ws.jbar.task_force_in_place(ws.m1.as_mut_slice());
        // τ = τ_null + Jᵀ F
        ws.tau.copy_from_slice(ws.n3.as_slice());
        mul_tr_add(&ws.jac, ws.m1.as_slice(), ws.tau.as_mut_slice());
        ws.finish(tau)
    }
}
