//! Law 3, `hsu`: see [`Hsu`].

use nalgebra::DMatrix;
use taskspace_dynamics::Model;

use crate::controller::{workspace_accessors, StepInput, TaskController};
use crate::error::ControlError;
use crate::gains::{Gains, PinvRate};
use crate::law::Law;
use crate::linalg::mul;
use crate::posture::posture_gradient_rate;
use crate::task::Task;
use crate::workspace::{inverse_dynamics, BackwardDifference, Kinematics, Level, Workspace};

/// Law 3, `hsu`: Hsu's acceleration-based control (Hsu, Hauser & Sastry 1989), paper Section III-B.1,
/// eqs. (20)-(31), in the paper's rearranged form (26)-(29) with `h = ξ₁ = -α ∇g`:
///
/// ```text
/// ẍ_r = ẍ_d + K_d ė + K_p e                                        (21)
/// ξ₂  = J̇† J (q̇ - ξ₁) + ξ̇₁ - K_N (I - J†J)(q̇ - ξ₁),  ξ̇₁ = -α K_w q̇   (29), (30)
/// q̈_r = J† (ẍ_r - J̇ q̇) + (I - J†J) ξ₂                             (27), (28)
/// τ   = M q̈_r + C + g                                               (26), (20)
/// ```
///
/// Errata (controllers.md): the printed (20) has a double-dot `J` where (27) has `J̇ q̇`; the printed (30) lost the
/// time derivative of `ξ₁` (its "+ (∇g)" is `- α K_w q̇`). `J̇†` is analytic by default or, as the paper did, a
/// backward difference of `J†` ([`PinvRate`]); the numerical variant is stateful (the previous `J†`) and
/// gives `J̇† = 0` on the first step after construction or a reset. With an exact model, `ẍ = ẍ_r` (24).
#[derive(Clone, Debug)]
pub struct Hsu {
    ws: Workspace,
    /// `J†` of this step (numerical `J̇†` only), n x m.
    pinv: DMatrix<f64>,
    /// `d/dt J†` by backward difference, n x m, column-major like `pinv`.
    pinv_rate: DMatrix<f64>,
    difference: BackwardDifference,
}

impl Hsu {
    /// Law 3 for `model` (the controller's model of the robot), `task` and `gains`
    /// (`gains.hsu_pinv_rate` chooses how `J̇†` is obtained).
    pub fn new(model: Model, task: Task, gains: Gains) -> Result<Self, ControlError> {
        let (n, m) = (model.nv(), task.dim());
        Ok(Hsu {
            ws: Workspace::new(model, task, gains)?,
            pinv: DMatrix::zeros(n, m),
            pinv_rate: DMatrix::zeros(n, m),
            difference: BackwardDifference::new(n * m),
        })
    }
}

impl TaskController for Hsu {
    fn law(&self) -> Law {
        Law::Hsu
    }

    workspace_accessors!();

    fn reset(&mut self) {
        self.ws.reset();
        self.difference.reset();
    }

    fn set_gains(&mut self, gains: &Gains) -> Result<(), ControlError> {
        let numerical_before = self.ws.gains.hsu_pinv_rate == PinvRate::Numerical;
        self.ws.set_gains(gains)?;
        // a difference of J† starts afresh when it starts: the stored J† is from an older step
        if !numerical_before {
            self.difference.reset();
        }
        Ok(())
    }

    fn set_task(&mut self, task: &Task) -> Result<(), ControlError> {
        if self.ws.set_task(task)? {
            self.difference.reset();
        }
        Ok(())
    }

    fn step(&mut self, input: &StepInput<'_>, tau: &mut [f64]) -> Result<(), ControlError> {
        let ws = &mut self.ws;
        // J̇ itself only for the analytic J̇† (the numerical one differences J†)
        let kinematics = if ws.gains.hsu_pinv_rate == PinvRate::Analytic { Kinematics::Rate } else { Kinematics::Bias };
        ws.begin(input, tau, kinematics)?;
        ws.acceleration_reference(input.xddot_d); // (21)
        ws.factor_pinv()?;
        // w = q̇ - ξ₁ = q̇ + α ∇g into n2, and u = J w into m1
        let alpha = ws.gains.alpha;
        for i in 0..ws.n2.len() {
            ws.n2[i] = input.qdot[i] + alpha * ws.grad[i];
        }
        mul(&ws.jac, ws.n2.as_slice(), ws.m1.as_mut_slice());
        // n3 = J̇† J w
        match ws.gains.hsu_pinv_rate {
            PinvRate::Analytic => ws.pinv.rate_apply(&ws.jac, &ws.jdot, ws.m1.as_slice(), ws.n3.as_mut_slice()),
            PinvRate::Numerical => {
                ws.pinv.matrix_into(&ws.jac, &mut self.pinv);
                self.difference.update(self.pinv.as_slice(), input.dt, self.pinv_rate.as_mut_slice());
                mul(&self.pinv_rate, ws.m1.as_slice(), ws.n3.as_mut_slice());
            }
        }
        // n1 = N w, then ξ₂ = J̇† J w + ξ̇₁ - K_N N w into n3 (29), (30)
        ws.pinv.project(&ws.jac, ws.n2.as_slice(), ws.n1.as_mut_slice());
        posture_gradient_rate(input.qdot, &ws.gains.kw, ws.n2.as_mut_slice());
        for i in 0..ws.n3.len() {
            ws.n3[i] += -alpha * ws.n2[i] - ws.gains.kn[i] * ws.n1[i];
        }
        // (27)-(28) q̈_r = J† (ẍ_r - J̇ q̇) + N ξ₂ into n1
        ws.redundancy_resolution(Level::Acceleration);
        // (26) τ = M q̈_r + C + g
        ws.tau.copy_from(
            inverse_dynamics((&ws.model, &mut ws.data), input.terms.as_ref(), (input.q, input.qdot, ws.n1.as_slice()), &mut ws.inverse_dynamics)?,
        );
        ws.finish(tau)
    }
}
