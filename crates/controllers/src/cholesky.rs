//! A dense square-root-free Cholesky factorisation `A = L D Lᵀ` of a small symmetric matrix in preallocated
//! storage, with the continuous damping schedule of [`crate::Regularization`] for the positive semidefinite
//! Gram matrices `J Jᵀ` and `J M_λ⁻¹ Jᵀ` (nalgebra's `cholesky()` consumes its input and allocates; the square
//! roots of `L Lᵀ` would lengthen every dependency chain of these 3 x 3 to 7 x 7 matrices).

use nalgebra::DMatrix;

use crate::error::ControlError;

/// Which branch of [`SpdFactor::factor_damped`] chose the ridge of the last factorisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Damping {
    /// `A` itself (`s ≥ threshold`, or no ridge allowed): the exact inverse.
    Exact,
    /// `ridge = max_ridge · (1 - s / threshold)` for `0 < s < threshold`, `s = 1/tr(A⁻¹)` of the undamped `A`.
    Scheduled {
        /// `s = 1/tr(A⁻¹)`.
        s: f64,
    },
    /// `A` is singular to working precision: `ridge = max_ridge`, the limit of the schedule as `s → 0`.
    Saturated,
    /// `A` is not positive semidefinite (or `max_ridge = 0` at a singularity): the Gershgorin shift that
    /// guarantees a factor. Not continuous; only reached for matrices the laws never form from a finite model.
    LastResort,
}

/// The factors `L` (unit lower triangular) and `D` (diagonal, positive) of `A + ridge I = L D Lᵀ`, and the ridge
/// that made it well conditioned.
///
/// Only the lower triangle of `A` is read. `L` is stored by rows and `D` by its inverse, so that every inner loop
/// is a contiguous dot product and no substitution divides. Nothing allocates after [`SpdFactor::new`].
#[derive(Clone, Debug)]
pub struct SpdFactor {
    k: usize,
    /// `L`, row-major: `L_ij` at `i k + j`, `j < i` (the unit diagonal is not stored).
    l: Vec<f64>,
    /// `1 / d_i`.
    inv_pivot: Vec<f64>,
    /// `L_ij d_j` of the row being factorised, then scratch.
    scratch: Vec<f64>,
    /// `A⁻¹` of the undamped `A`, column-major, when the last factorisation was [`Damping::Scheduled`].
    undamped_inverse: Vec<f64>,
    ridge: f64,
    damping: Damping,
}

impl SpdFactor {
    /// Storage for `k x k` matrices.
    pub fn new(k: usize) -> Self {
        SpdFactor {
            k,
            l: vec![0.0; k * k],
            inv_pivot: vec![0.0; k],
            scratch: vec![0.0; k],
            undamped_inverse: vec![0.0; k * k],
            ridge: 0.0,
            damping: Damping::Exact,
        }
    }

    /// `k`.
    pub fn dim(&self) -> usize {
        self.k
    }

    /// The ridge of the last factorisation (0 if `A` itself was factorised).
    pub fn ridge(&self) -> f64 {
        self.ridge
    }

    /// How the ridge of the last factorisation was chosen.
    pub fn damping(&self) -> Damping {
        self.damping
    }

    /// `A⁻¹` of the undamped `A` (column-major, `k x k`) after a [`Damping::Scheduled`] factorisation.
    pub(crate) fn undamped_inverse(&self) -> &[f64] {
        &self.undamped_inverse
    }

    /// Factorises `A + ridge I` for a positive semidefinite `A` with the continuous damping schedule of
    /// [`crate::Regularization`]. `threshold` and `max_ridge` are relative to `scale`, a size of `A` continuous
    /// in `A` (the callers pass the mean diagonal of its position block), so that the schedule follows the
    /// robot: with `s = 1/tr(A⁻¹)` (`λ_min / k ≤ s ≤ λ_min`, smooth in `A`) and `t = threshold · scale`, the
    /// ridge is 0 for `s ≥ t`, `max_ridge · scale · (1 - s/t)` below, and `max_ridge · scale` where `A` is
    /// singular (the limit `s → 0`): continuous in `A`. Returns the ridge.
    pub fn factor_damped(
        &mut self,
        a: &DMatrix<f64>,
        scale: f64,
        threshold: f64,
        max_ridge: f64,
        what: &'static str,
    ) -> Result<f64, ControlError> {
        let (t, r) = (threshold * scale, max_ridge * scale);
        self.ridge = 0.0;
        self.damping = Damping::Exact;
        if self.try_factor(a, 0.0) {
            if !(t > 0.0 && r > 0.0) {
                return Ok(0.0);
            }
            let s = 1.0 / self.inverse_trace();
            if s >= t {
                return Ok(0.0);
            }
            self.store_inverse();
            let ridge = r * (1.0 - s / t);
            if self.try_factor(a, ridge) {
                self.ridge = ridge;
                self.damping = Damping::Scheduled { s };
                return Ok(ridge);
            }
        } else if r > 0.0 && self.try_factor(a, r) {
            self.ridge = r;
            self.damping = Damping::Saturated;
            return Ok(r);
        }
        self.factor_last_resort(a, r.max(t), what)
    }

    /// Factorises `A + δ I` with `δ` beyond the Gershgorin excess `max_i (Σ_{j≠i} |a_ij| - a_ii)`, which makes
    /// any finite symmetric `A` positive definite, plus `margin` (at least `1e-12 max(max_i |a_ii|, 1)`).
    /// An error only if `A` is not finite.
    pub(crate) fn factor_last_resort(&mut self, a: &DMatrix<f64>, margin: f64, what: &'static str) -> Result<f64, ControlError> {
        let k = self.k;
        let mut excess = f64::NEG_INFINITY;
        let mut scale = 0.0_f64;
        for i in 0..k {
            let off: f64 = (0..k).filter(|&j| j != i).map(|j| lower(a, i, j).abs()).sum();
            excess = excess.max(off - a[(i, i)]);
            scale = scale.max(a[(i, i)].abs());
        }
        let mut ridge = excess.max(0.0) + margin.max(1e-12 * scale.max(1.0));
        // round-off can leave a pivot of a barely dominant matrix at zero: a few doublings cover it
        for _ in 0..4 {
            if !ridge.is_finite() {
                break;
            }
            if self.try_factor(a, ridge) {
                self.ridge = ridge;
                self.damping = Damping::LastResort;
                return Ok(ridge);
            }
            ridge *= 2.0;
        }
        Err(ControlError::Factorization { what })
    }

    /// Factorises `A` itself (ridge 0); `false` if it is not positive definite to working precision.
    pub(crate) fn factor_exact(&mut self, a: &DMatrix<f64>) -> bool {
        self.ridge = 0.0;
        self.damping = Damping::Exact;
        self.try_factor(a, 0.0)
    }

    /// `A⁻¹` column by column from the factor in place, into `undamped_inverse`.
    fn store_inverse(&mut self) {
        let k = self.k;
        let mut inverse = std::mem::take(&mut self.undamped_inverse);
        for (c, col) in inverse.chunks_exact_mut(k).enumerate() {
            col.fill(0.0);
            col[c] = 1.0;
            self.solve_in_place(col);
        }
        self.undamped_inverse = inverse;
    }

    /// Factorises `A + shift I = L D Lᵀ` in place, row by row: with `u_j = L_ij d_j`,
    /// `u_j = A_ij - Σ_{p<j} u_p L_jp`, `L_ij = u_j / d_j`, `d_i = A_ii + shift - Σ_{j<i} L_ij u_j`;
    /// `false` if a pivot is not positive (or not a number).
    fn try_factor(&mut self, a: &DMatrix<f64>, shift: f64) -> bool {
        let k = self.k;
        let a = a.as_slice(); // column-major: A_ij at j k + i; the lower triangle is A_ij, i ≥ j
        let u = &mut self.scratch;
        for i in 0..k {
            let (above, row) = self.l.split_at_mut(i * k);
            let mut d = a[i * k + i] + shift;
            for j in 0..i {
                let uj = a[j * k + i] - dot(&u[..j], &above[j * k..j * k + j]);
                u[j] = uj;
                let lij = uj * self.inv_pivot[j];
                row[j] = lij;
                d -= lij * uj;
            }
            if d.is_nan() || d <= 0.0 {
                return false;
            }
            self.inv_pivot[i] = 1.0 / d;
        }
        true
    }

    /// `tr(A⁻¹) = Σ_i (1/d_i) Σ_c (L⁻¹)²_ic`, column by column of `L⁻¹` (`L y = e_c`, rows `c..`).
    pub(crate) fn inverse_trace(&mut self) -> f64 {
        let k = self.k;
        let y = &mut self.scratch;
        let mut t = 0.0;
        for c in 0..k {
            y[c] = 1.0;
            t += self.inv_pivot[c];
            for i in c + 1..k {
                y[i] = -dot(&self.l[i * k + c..i * k + i], &y[c..i]);
                t += y[i] * y[i] * self.inv_pivot[i];
            }
        }
        t
    }

    /// `1 / d_i`.
    pub(crate) fn inverse_pivots(&self) -> &[f64] {
        &self.inv_pivot
    }

    /// Solves `L y = b` in place (unit `L`; `x` holds `b` on entry).
    pub(crate) fn solve_unit_lower_in_place(&self, x: &mut [f64]) {
        let k = self.k;
        for i in 1..k {
            x[i] -= dot(&self.l[i * k..i * k + i], &x[..i]);
        }
    }

    /// Solves `L Y = B` in place for the `r` columns of `b` (column-major, `k x r`), all columns row by row
    /// so that their independent substitutions overlap.
    pub(crate) fn solve_unit_lower_columns_in_place(&self, b: &mut [f64], r: usize) {
        let k = self.k;
        for i in 1..k {
            let li = &self.l[i * k..i * k + i];
            for col in b[..k * r].chunks_exact_mut(k) {
                col[i] -= dot(li, &col[..i]);
            }
        }
    }

    /// Solves `(A + ridge I) x = b` in place: `L y = b`, `z = D⁻¹ y`, `Lᵀ x = z`.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        let k = self.k;
        self.solve_unit_lower_in_place(x);
        for (xi, &p) in x.iter_mut().zip(&self.inv_pivot) {
            *xi *= p;
        }
        // row i of L is column i of Lᵀ: an update of x_{<i}
        for i in (1..k).rev() {
            let xi = x[i];
            for (xp, &lip) in x[..i].iter_mut().zip(&self.l[i * k..i * k + i]) {
                *xp -= lip * xi;
            }
        }
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `a_ij` read from the lower triangle.
#[inline]
fn lower(a: &DMatrix<f64>, i: usize, j: usize) -> f64 {
    if i >= j {
        a[(i, j)]
    } else {
        a[(j, i)]
    }
}
