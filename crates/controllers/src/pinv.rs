//! The damped least-squares pseudoinverse `J† = Jᵀ (J Jᵀ + λ² I)⁻¹` (paper eq. (5); λ = 0 away from
//! singularities, see [`crate::Regularization`]), the null-space projector `N = I - J†J` and the time derivative
//! `J̇†` of Hsu's law, including the rate of the damping. `J†` is never formed unless asked for: every product
//! goes through the `m x m` factor.

use nalgebra::{DMatrix, DVector};

use crate::cholesky::{Damping, SpdFactor};
use crate::error::ControlError;
use crate::gains::Regularization;
use crate::linalg::{gram_lower, mul, mul_tr};

/// The factorised `A = J Jᵀ + λ² I` of one Jacobian, and the products with `J†`, `N` and `J̇†`.
#[derive(Clone, Debug)]
pub struct DampedPinv {
    gram: DMatrix<f64>,
    factor: SpdFactor,
    /// `dls_sigma²` and `dls_lambda²` of the last factorisation.
    sigma2: f64,
    lambda2: f64,
    ym: DVector<f64>,
    zm: DVector<f64>,
    zn: DVector<f64>,
}

impl DampedPinv {
    /// Storage for an `m x n` Jacobian.
    pub fn new(m: usize, n: usize) -> Self {
        DampedPinv {
            gram: DMatrix::zeros(m, m),
            factor: SpdFactor::new(m),
            sigma2: 0.0,
            lambda2: 0.0,
            ym: DVector::zeros(m),
            zm: DVector::zeros(m),
            zn: DVector::zeros(n),
        }
    }

    /// Factorises `J Jᵀ + λ² I` with the schedule of [`SpdFactor::factor_damped`]: with `σ̄² = tr(J_p J_pᵀ)/3`,
    /// the mean squared singular value of the position rows `J_p` (a length² that follows the arm's size),
    /// `λ² = 0` while `1/tr((JJᵀ)⁻¹) ≥ dls_sigma² σ̄²`, rising continuously to `dls_lambda² σ̄²` at a
    /// singularity. Returns `λ²`.
    pub fn factor(&mut self, jac: &DMatrix<f64>, reg: &Regularization) -> Result<f64, ControlError> {
        gram_lower(jac, &mut self.gram);
        (self.sigma2, self.lambda2) = (reg.dls_sigma.powi(2), reg.dls_lambda.powi(2));
        let scale = position_mean(&self.gram);
        self.factor.factor_damped(&self.gram, scale, self.sigma2, self.lambda2, "J Jᵀ")
    }

    /// `λ²` of the last [`DampedPinv::factor`].
    pub fn damping(&self) -> f64 {
        self.factor.ridge()
    }

    /// `out = J† b = Jᵀ A⁻¹ b` (`b`: m, `out`: n).
    pub fn apply(&mut self, jac: &DMatrix<f64>, b: &[f64], out: &mut [f64]) {
        self.ym.as_mut_slice().copy_from_slice(b);
        self.factor.solve_in_place(self.ym.as_mut_slice());
        mul_tr(jac, self.ym.as_slice(), out);
    }

    /// `out = N w = w - J†(J w)` (`w`, `out`: n). For λ = 0, `J N = 0`.
    pub fn project(&mut self, jac: &DMatrix<f64>, w: &[f64], out: &mut [f64]) {
        mul(jac, w, self.zm.as_mut_slice());
        self.factor.solve_in_place(self.zm.as_mut_slice());
        mul_tr(jac, self.zm.as_slice(), out);
        for (o, &wi) in out.iter_mut().zip(w) {
            *o = wi - *o;
        }
    }

    /// `J†` itself, `n x m`: row `j` is `A⁻¹` times column `j` of `J`.
    pub fn matrix_into(&mut self, jac: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        for j in 0..jac.ncols() {
            self.ym.copy_from(&jac.column(j));
            self.factor.solve_in_place(self.ym.as_mut_slice());
            for i in 0..jac.nrows() {
                out[(j, i)] = self.ym[i];
            }
        }
    }

    /// `d(λ²)/dt` along `J̇` for the factor in place. With `T = σ̄² = tr(J_p J_pᵀ)/3`, `Ṫ = 2 tr(J̇_p J_pᵀ)/3`: where the
    /// schedule is active `λ² = c_λ² T - (c_λ²/c_σ²) s`, `s = 1/tr(G⁻¹)`, `G = J Jᵀ`, so
    /// `d(λ²)/dt = c_λ² Ṫ - (c_λ²/c_σ²) ṡ` with `ṡ = s² tr(G⁻¹ Ġ G⁻¹) = 2 s² Σ_k (G⁻¹ J)_k · (G⁻¹ J̇)_k`
    /// (columns k); at a singularity `λ² = c_λ² T`; 0 where there is no damping (and for the last-resort shift).
    fn damping_rate(&mut self, jac: &DMatrix<f64>, jdot: &DMatrix<f64>) -> f64 {
        let p = jac.nrows().min(3);
        let mean_rate = 2.0 * (0..jac.ncols()).map(|j| (0..p).map(|i| jac[(i, j)] * jdot[(i, j)]).sum::<f64>()).sum::<f64>() / p as f64;
        match self.factor.damping() {
            Damping::Exact | Damping::LastResort => 0.0,
            Damping::Saturated => self.lambda2 * mean_rate,
            Damping::Scheduled { s } => {
                let g_inv = self.factor.undamped_inverse();
                let k = jac.nrows();
                let mut acc = 0.0;
                for (jc, dc) in jac.as_slice().chunks_exact(k).zip(jdot.as_slice().chunks_exact(k)) {
                    // (G⁻¹ J)_c · (G⁻¹ J̇)_c
                    self.ym.fill(0.0);
                    self.zm.fill(0.0);
                    for (col, (&a, &b)) in g_inv.chunks_exact(k).zip(jc.iter().zip(dc)) {
                        for ((y, z), &g) in self.ym.iter_mut().zip(self.zm.iter_mut()).zip(col) {
                            *y += g * a;
                            *z += g * b;
                        }
                    }
                    acc += self.ym.dot(&self.zm);
                }
                let s_rate = 2.0 * s * s * acc;
                self.lambda2 * mean_rate - self.lambda2 / self.sigma2 * s_rate
            }
        }
    }

    /// `out = J̇† u`, the analytic derivative of the damped `J† = Jᵀ A⁻¹`, `A = J Jᵀ + λ² I`: with `y = A⁻¹ u`,
    /// `J̇† u = J̇ᵀ y - Jᵀ A⁻¹ (J̇ Jᵀ y + J J̇ᵀ y + d(λ²)/dt y)` (`u`: m, `out`: n).
    pub fn rate_apply(&mut self, jac: &DMatrix<f64>, jdot: &DMatrix<f64>, u: &[f64], out: &mut [f64]) {
        let damping_rate = self.damping_rate(jac, jdot);
        self.ym.as_mut_slice().copy_from_slice(u);
        self.factor.solve_in_place(self.ym.as_mut_slice());
        // zm = J̇ (Jᵀ y) + J (J̇ᵀ y) + d(λ²)/dt y
        mul_tr(jac, self.ym.as_slice(), self.zn.as_mut_slice());
        mul(jdot, self.zn.as_slice(), self.zm.as_mut_slice());
        self.zm.axpy(damping_rate, &self.ym, 1.0);
        mul_tr(jdot, self.ym.as_slice(), out);
        mul(jac, out, self.ym.as_mut_slice()); // ym is free again: J J̇ᵀ y
        for (z, &y) in self.zm.iter_mut().zip(self.ym.iter()) {
            *z += y;
        }
        self.factor.solve_in_place(self.zm.as_mut_slice());
        // out = J̇ᵀ y - Jᵀ A⁻¹ zm (J̇ᵀ y is still in out)
        mul_tr(jac, self.zm.as_slice(), self.zn.as_mut_slice());
        for (o, &z) in out.iter_mut().zip(self.zn.iter()) {
            *o -= z;
        }
    }
}

/// The mean of the first three diagonal entries of a Gram matrix, those of the position rows: the scale of the
/// damping thresholds ([`crate::Regularization`]).
pub(crate) fn position_mean(gram: &DMatrix<f64>) -> f64 {
    let p = gram.nrows().min(3);
    (0..p).map(|i| gram[(i, i)]).sum::<f64>() / p as f64
}

/// `σ̄² = tr(J_p J_pᵀ)/3`, the mean squared singular value of the position rows `J_p` of `jac` (its first three
/// rows, or all of fewer): [`position_mean`] of `J Jᵀ` without forming it.
pub(crate) fn position_row_mean(jac: &DMatrix<f64>) -> f64 {
    let p = jac.nrows().min(3);
    (0..jac.ncols()).map(|j| (0..p).map(|i| jac[(i, j)].powi(2)).sum::<f64>()).sum::<f64>() / p as f64
}
