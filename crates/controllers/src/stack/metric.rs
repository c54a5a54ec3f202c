//! The unified view of the paper's ref. \[16\] (Peters, Mistry, Udwadia, Cory, Nakanishi & Schaal 2005): a
//! task-space law parameterised by the metric of Gauss' principle, [`MetricLaw`].

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use taskspace_dynamics::Model;

use crate::cholesky::SpdFactor;
use crate::controller::{StepInput, StepReport};
use crate::error::ControlError;
use crate::gains::Gains;
use crate::linalg::mul;
use crate::pinv::{position_mean, position_row_mean};
use crate::spectral_floor::RegularizedInertia;
use crate::task::Task;
use crate::workspace::{bias_forces, copy_rows, Kinematics, Workspace};

/// The metric `W` of the cost `‖u - u₁‖²_W = (u - u₁)ᵀ W (u - u₁)`, in terms of the controller's inertia matrix
/// `M_λ` (`M` with the spectral floor of laws 6-8, [`crate::Regularization`]; `M` itself on a consistent model).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// `W = M⁻¹` (the kinetic-energy metric of Gauss' principle): operational space control, laws 6-8.
    InverseInertia,
    /// `W = M⁻²`, i.e. the Euclidean norm of the joint acceleration `M⁻¹ (u - u₁)`: resolved-acceleration
    /// control, laws 3 and 4.
    InverseInertiaSquared,
    /// `W = I`: the smallest torque change, a metric the derivation names but no law of the paper uses.
    Identity,
}

/// The nominal command `u₁` the law stays closest to; `τ_null = -K_qd q̇ - α ∇g` and `q̈₀ = -K_qd q̇ - α ∇g`
/// are the paper's null-space terms ((34), (51), (57), (63)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Nominal {
    /// `u₁ = τ_null`: no compensation of `C + g` outside the task (law 6).
    Torque,
    /// `u₁ = C + g + τ_null` (law 7).
    CompensatedTorque,
    /// `u₁ = C + g + M q̈₀` (laws 4, 8).
    CompensatedAcceleration,
}

/// A law from Gauss' principle with metric `W` (Udwadia 2003; Peters et al. 2005, the paper's ref. \[16\]).
///
/// With the rigid-body dynamics `M q̈ = u + F`, `F = -(C + g)`, and the task written as a constraint on the
/// joint acceleration, `A q̈ = b` with `A = J`, `b = ẍ_r - J̇ q̇` (`ẍ_r` of (21)), the command is
///
/// ```text
/// u = argmin_u ‖u - u₁‖²_W   subject to   J M⁻¹ (u + F) = ẍ_r - J̇ q̇
///   = u₁ + W^-½ (J M⁻¹ W^-½)† (ẍ_r - J̇ q̇ - J M⁻¹ (u₁ + F))
///   = u₁ + W⁻¹ K (Kᵀ W⁻¹ K)⁻¹ (ẍ_r - J̇ q̇ - Kᵀ (u₁ - C - g)),      K = M⁻¹ Jᵀ
/// ```
///
/// (the Lagrange conditions `W (u - u₁) = Kλ`, `Kᵀ u = b + Kᵀ (C + g)`; for full row rank `J` the third line is
/// the second). By metric:
///
/// | `W` | `W⁻¹ K` | `Kᵀ W⁻¹ K` | with `u₁` | is |
/// |---|---|---|---|---|
/// | `M⁻¹` | `Jᵀ` | `J M⁻¹ Jᵀ = M̄⁻¹` | `τ_null` / `C + g + τ_null` / `C + g + M q̈₀` | law 6 (53) / law 7 (55) / law 8 (61) |
/// | `M⁻²` | `M Jᵀ` | `J Jᵀ` | `C + g + M q̈₀` | law 4 (32): `τ = M (J† (ẍ_r - J̇ q̇) + N q̈₀) + C + g` |
/// | `I` | `M⁻¹ Jᵀ` | `J M⁻² Jᵀ` | any | the smallest torque change; no paper law |
///
/// Law 3 (Hsu) is the `M⁻²` row with its own `q̈₀ = ξ₂` of (29); laws 1 and 2 are velocity-level, and law 5
/// is none: its null-space torque `N ξ₂` breaks the task constraint (the interference term of (42)), which no
/// minimiser subject to it can. The inverse `(Kᵀ W⁻¹ K)⁻¹` is damped like the laws' ([`crate::Regularization`]),
/// relative to the arm: `Kᵀ W⁻¹ K` is `J M_λ⁻¹ Jᵀ`, `J Jᵀ`, `J M_λ⁻² Jᵀ` for `M⁻¹`, `M⁻²`, `I`, measured against
/// `σ̄² / μ`, `σ̄²`, `σ̄² / μ²` (`σ̄² = tr(J_p J_pᵀ)/3`, `μ = tr(M)/n`: what each would be for `M = μ I`) with
/// `task_inertia_*`, `dls_*` (squared, as in `J Jᵀ`) and `task_inertia_*` again, so that the first two are laws
/// 6-8's and laws 3-4's schedules. A step allocates nothing.
#[derive(Clone, Debug)]
pub struct MetricLaw {
    ws: Workspace,
    metric: Metric,
    nominal: Nominal,
    /// `M` (CRBA), and `M_λ` with its factor.
    mass: DMatrix<f64>,
    mass_factor: RegularizedInertia,
    /// `K = M_λ⁻¹ Jᵀ` and `W⁻¹ K` (n x m).
    k: DMatrix<f64>,
    wk: DMatrix<f64>,
    /// `Kᵀ W⁻¹ K` (m x m) and its factor.
    gram: DMatrix<f64>,
    gram_factor: SpdFactor,
    u1: DVector<f64>,
}

impl MetricLaw {
    /// The law with `metric` and `nominal` for `model` (the controller's model), `task` and `gains` (`K_p`, `K_d`,
    /// `K_qd`, `α`, `K_w`, `q_rest` and the regularisation are read as in the paper's laws).
    pub fn new(model: Model, task: Task, gains: Gains, metric: Metric, nominal: Nominal) -> Result<Self, ControlError> {
        let ws = Workspace::new(model, task, gains)?;
        let (n, m) = (ws.model.nv(), ws.task.dim());
        Ok(MetricLaw {
            ws,
            metric,
            nominal,
            mass: DMatrix::zeros(n, n),
            mass_factor: RegularizedInertia::new(n),
            k: DMatrix::zeros(n, m),
            wk: DMatrix::zeros(n, m),
            gram: DMatrix::zeros(m, m),
            gram_factor: SpdFactor::new(m),
            u1: DVector::zeros(n),
        })
    }

    /// The metric.
    pub fn metric(&self) -> Metric {
        self.metric
    }

    /// The nominal command.
    pub fn nominal(&self) -> Nominal {
        self.nominal
    }

    /// The controller's model.
    pub fn model(&self) -> &Model {
        &self.ws.model
    }

    /// The task error `e = x_d - x` of the last step.
    pub fn task_error(&self) -> &[f64] {
        self.ws.e.as_slice()
    }

    /// Diagnostics of the last step: `inertia_ridge` is `λ_M`, `task_inertia_ridge` the ridge on `Kᵀ W⁻¹ K`.
    pub fn report(&self) -> StepReport {
        self.ws.report
    }

    /// Computes the joint torques `tau` (n) for one sampling instant (the input of [`crate::TaskController::step`]),
    /// from the caller's [`crate::DynamicsTerms`] when the input has them.
    pub fn step(&mut self, input: &StepInput<'_>, tau: &mut [f64]) -> Result<(), ControlError> {
        let ws = &mut self.ws;
        let (n, m) = (ws.model.nv(), ws.task.dim());
        ws.begin(input, tau, Kinematics::Bias)?;
        ws.acceleration_reference(input.xddot_d);
        let reg = &ws.gains.regularization;
        match &input.terms {
            Some(terms) => copy_rows(terms.mass_matrix, &mut self.mass),
            None => self.mass.copy_from(taskspace_dynamics::crba(&ws.model, &mut ws.data, input.q)?),
        }
        let ridge_m = self.mass_factor.factor(&self.mass, reg)?;
        // K = M_λ⁻¹ Jᵀ, column i from row i of J
        for i in 0..m {
            for a in 0..n {
                self.k[(a, i)] = ws.jac[(i, a)];
            }
            let column = &mut self.k.as_mut_slice()[i * n..(i + 1) * n];
            self.mass_factor.solve_in_place(column);
        }
        // W⁻¹ K with W⁻¹ = M_λ, M_λ², I
        match self.metric {
            Metric::InverseInertia => {
                for i in 0..m {
                    for a in 0..n {
                        self.wk[(a, i)] = ws.jac[(i, a)];
                    }
                }
            }
            Metric::InverseInertiaSquared => {
                let mass = self.mass_factor.matrix(&self.mass);
                for i in 0..m {
                    for a in 0..n {
                        self.wk[(a, i)] = (0..n).map(|b| mass[(a, b)] * ws.jac[(i, b)]).sum::<f64>();
                    }
                }
            }
            Metric::Identity => self.wk.copy_from(&self.k),
        }
        for r in 0..m {
            for c in 0..m {
                self.gram[(r, c)] = (0..n).map(|a| self.k[(a, r)] * self.wk[(a, c)]).sum();
            }
        }
        // the scale of Kᵀ W⁻¹ K: its value for M = μ I, from M, not M_λ (whose floored directions would inflate it)
        let (sigma2, mu) = (position_row_mean(&ws.jac), self.mass_factor.mean());
        let (mass_power, threshold, max_ridge) = match self.metric {
            Metric::InverseInertia => (1, reg.task_inertia_threshold, reg.task_inertia_ridge),
            Metric::InverseInertiaSquared => (0, reg.dls_sigma.powi(2), reg.dls_lambda.powi(2)),
            Metric::Identity => (2, reg.task_inertia_threshold, reg.task_inertia_ridge),
        };
        let scale = if mu > 0.0 { sigma2 / mu.powi(mass_power) } else { position_mean(&self.gram) };
        let ridge_x = self.gram_factor.factor_damped(&self.gram, scale, threshold, max_ridge, "Kᵀ W⁻¹ K")?;
        ws.report.inertia_ridge = ridge_m;
        ws.report.task_inertia_ridge = ridge_x;
        // the paper's null-space term into n3, C + g into n2, u₁
        ws.damped_posture_term(input.qdot);
        bias_forces((&ws.model, &mut ws.data), input.terms.as_ref(), (input.q, input.qdot), &mut ws.n2)?;
        match self.nominal {
            Nominal::Torque => self.u1.copy_from(&ws.n3),
            Nominal::CompensatedTorque => {
                self.u1.copy_from(&ws.n3);
                self.u1 += &ws.n2;
            }
            Nominal::CompensatedAcceleration => {
                mul(&self.mass, ws.n3.as_slice(), self.u1.as_mut_slice());
                self.u1 += &ws.n2;
            }
        }
        // a = ẍ_r - J̇ q̇ - Kᵀ (u₁ - C - g); u = u₁ + W⁻¹ K (Kᵀ W⁻¹ K)⁻¹ a
        for a in 0..n {
            ws.n1[a] = self.u1[a] - ws.n2[a];
        }
        for i in 0..m {
            ws.m1[i] = ws.task_ref[i] - ws.jdot_v[i] - (0..n).map(|a| self.k[(a, i)] * ws.n1[a]).sum::<f64>();
        }
        self.gram_factor.solve_in_place(ws.m1.as_mut_slice());
        for a in 0..n {
            ws.tau[a] = self.u1[a] + (0..m).map(|i| self.wk[(a, i)] * ws.m1[i]).sum::<f64>();
        }
        ws.finish(tau)
    }
}
