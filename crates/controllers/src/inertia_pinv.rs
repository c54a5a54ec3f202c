//! The inertia-weighted (dynamically consistent) pseudoinverse `J̄ = M⁻¹ Jᵀ (J M⁻¹ Jᵀ)⁻¹` (paper eq. (54)), the
//! task-space inertia `M̄ = (J M⁻¹ Jᵀ)⁻¹` (44) and the torque null-space projector `I - Jᵀ J̄ᵀ` (50), all
//! through the Cholesky factor `M_λ = L D Lᵀ`, regularised as the paper needed: `M_λ` is `M` with its
//! eigenvalues below a threshold raised smoothly onto a floor ([`crate::SpectralFloor`]), and
//! `M̄ = (J M_λ⁻¹ Jᵀ + λ_x I)⁻¹` with the damping schedule of [`crate::SpdFactor::factor_damped`] (both zero for
//! a well-conditioned, positive definite `M`; see [`crate::Regularization`]).
//!
//! With `M_λ = L D Lᵀ` and `W = L⁻¹ Jᵀ`: `J M_λ⁻¹ Jᵀ = Wᵀ D⁻¹ W` and `J M_λ⁻¹ z = Wᵀ D⁻¹ (L⁻¹ z)`, so only
//! forward substitutions are needed.

use nalgebra::{DMatrix, DVector};

use crate::cholesky::SpdFactor;
use crate::error::ControlError;
use crate::gains::Regularization;
use crate::linalg::mul_tr;
use crate::pinv::{position_mean, position_row_mean};
use crate::spectral_floor::RegularizedInertia;

/// The factors of `M_λ` and of `J M_λ⁻¹ Jᵀ + λ_x I` for one state, and the products the torque laws need.
#[derive(Clone, Debug)]
pub struct InertiaWeightedPinv {
    mass: RegularizedInertia,
    w: DMatrix<f64>,
    task_inverse_inertia: DMatrix<f64>,
    task: SpdFactor,
    zn: DVector<f64>,
    zm: DVector<f64>,
}

impl InertiaWeightedPinv {
    /// Storage for an `m x n` Jacobian and an `n x n` inertia matrix.
    pub fn new(m: usize, n: usize) -> Self {
        InertiaWeightedPinv {
            mass: RegularizedInertia::new(n),
            w: DMatrix::zeros(n, m),
            task_inverse_inertia: DMatrix::zeros(m, m),
            task: SpdFactor::new(m),
            zn: DVector::zeros(n),
            zm: DVector::zeros(m),
        }
    }

    /// Factorises `M_λ` and `J M_λ⁻¹ Jᵀ + λ_x I`. Returns `(λ_M, λ_x)`: the largest eigenvalue raise of the
    /// floor on `M` and the ridge on `J M_λ⁻¹ Jᵀ`.
    ///
    /// With `t = inertia_threshold · tr(M)/n`: if `M` is positive definite with `1/tr(M⁻¹) ≥ t`, every eigenvalue
    /// is at least `t` and `M` itself is factorised (no eigen-decomposition); otherwise `M`'s eigenvalues below
    /// `t` are raised onto the floor `inertia_ridge · tr(M)/n`. `M` with a trace that is not positive (a model
    /// without mass) gets the last-resort shift of [`crate::SpdFactor`].
    pub fn factor(
        &mut self,
        mass: &DMatrix<f64>,
        jac: &DMatrix<f64>,
        reg: &Regularization,
    ) -> Result<(f64, f64), ControlError> {
        let ridge_m = self.mass.factor(mass, reg)?;
        let mean = self.mass.mean();
        // W = L⁻¹ Jᵀ: the task rows of J as columns, substituted together
        let (m, n) = (jac.nrows(), jac.ncols());
        let w = self.w.as_mut_slice();
        for (j, column) in jac.as_slice().chunks_exact(m).enumerate() {
            for (i, &x) in column.iter().enumerate() {
                w[i * n + j] = x;
            }
        }
        self.mass.factor_of().solve_unit_lower_columns_in_place(self.w.as_mut_slice(), m);
        // J M_λ⁻¹ Jᵀ = Wᵀ D⁻¹ W (lower triangle)
        let inv_pivot = self.mass.factor_of().inverse_pivots();
        for c in 0..m {
            let wc = &self.w.as_slice()[c * n..(c + 1) * n];
            for r in c..m {
                let wr = &self.w.as_slice()[r * n..(r + 1) * n];
                self.task_inverse_inertia[(r, c)] = wr.iter().zip(wc).zip(inv_pivot).map(|((a, b), p)| a * b * p).sum();
            }
        }
        // the scale σ̄² / (tr(M)/n) of J M⁻¹ Jᵀ (1/kg): from M, not M_λ, whose floored directions would inflate it
        let scale = if mean > 0.0 { position_row_mean(jac) / mean } else { position_mean(&self.task_inverse_inertia) };
        let ridge_x = self.task.factor_damped(
            &self.task_inverse_inertia,
            scale,
            reg.task_inertia_threshold,
            reg.task_inertia_ridge,
            "J M⁻¹ Jᵀ",
        )?;
        Ok((ridge_m, ridge_x))
    }

    /// `out = J M_λ⁻¹ z`: the task acceleration that the torque `z` causes (`z`: n, `out`: m).
    pub fn task_acceleration(&mut self, z: &[f64], out: &mut [f64]) {
        self.half_solve(z);
        mul_tr(&self.w, self.zn.as_slice(), out);
    }

    /// `zn = D⁻¹ L⁻¹ z`.
    fn half_solve(&mut self, z: &[f64]) {
        let zn = self.zn.as_mut_slice();
        zn.copy_from_slice(z);
        let factor = self.mass.factor_of();
        factor.solve_unit_lower_in_place(zn);
        for (x, &p) in zn.iter_mut().zip(factor.inverse_pivots()) {
            *x *= p;
        }
    }

    /// `a ← M̄ a = (J M_λ⁻¹ Jᵀ + λ_x I)⁻¹ a`: the task force for the task acceleration `a` (m).
    pub fn task_force_in_place(&self, a: &mut [f64]) {
        self.task.solve_in_place(a);
    }

    /// `out = (I - Jᵀ J̄ᵀ) z = z - Jᵀ M̄ J M_λ⁻¹ z`: the part of the torque `z` that produces no task
    /// acceleration (for λ_M = λ_x = 0, `J M⁻¹ (I - Jᵀ J̄ᵀ) = 0`).
    pub fn project_torque(&mut self, jac: &DMatrix<f64>, z: &[f64], out: &mut [f64]) {
        // zm = M̄ J M_λ⁻¹ z = M̄ Wᵀ D⁻¹ L⁻¹ z
        self.half_solve(z);
        mul_tr(&self.w, self.zn.as_slice(), self.zm.as_mut_slice());
        self.task.solve_in_place(self.zm.as_mut_slice());
        mul_tr(jac, self.zm.as_slice(), out);
        for (o, &zi) in out.iter_mut().zip(z) {
            *o = zi - *o;
        }
    }

    /// `(λ_M, λ_x)` of the last [`InertiaWeightedPinv::factor`].
    pub fn ridges(&self) -> (f64, f64) {
        (self.mass.raise(), self.task.ridge())
    }
}
