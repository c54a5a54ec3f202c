//! Base parameters and ordinary least squares on them.
//!
//! **Base parameters.** Only some combinations of the `12 n` parameters (10 inertial per body, viscous and
//! Coulomb friction per joint) change the torques. They are found numerically (Gautier 1990): stack the
//! noise-free regressor at `BASE_SAMPLES` random states `(q, q̇, q̈)` (uniform in the joint limits, speeds
//! and accelerations in `[-2, 2]`), factor `W P = Q R` by QR with column pivoting, and keep the columns whose
//! `|R_kk| > BASE_TOLERANCE · |R_11|`: their number is the rank `r`, and they are the *independent* columns
//! `W_1`. The others, `W_2`, are combinations `W_2 = W_1 K` with `K = R_11⁻¹ R_12`, so
//!
//! ```text
//! τ = W_1 π_1 + W_2 π_2 = W_1 (π_1 + K π_2) = W_1 π_b        (π_b: the r base parameters)
//! ```
//!
//! On the default arm this finds 59 of 84: 45 inertial combinations and the 14 friction parameters (see the
//! tests).
//!
//! **Least squares.** `π_b = argmin ‖W_1 π_b - τ‖²` from the normal equations (Cholesky of `W_1ᵀ W_1`). To
//! give controllers a full parameter set, the dependent parameters are set to the nominal model's, `π_2 =
//! π_2,nom`, and `π_1 = π_b - K π_2,nom`: any choice gives the same torques, hence the same `M(q)`, `C`, `g`, but
//! this one keeps the unidentifiable parts of each body where the nominal model has them. Nothing makes the
//! result physically consistent.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use taskspace_dynamics::{regressor_with_friction, Data, Model};

use super::data::Dataset;
use crate::error::SimError;

/// Random states stacked to find the base parameters.
pub const BASE_SAMPLES: usize = 100;
/// Relative threshold on `|R_kk|` for a column to count as independent.
pub const BASE_TOLERANCE: f64 = 1e-8;

/// The base parameters of a model: which columns of the full regressor are independent, and how the others
/// depend on them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BaseParameters {
    /// Number of columns of the full regressor (`12 n`).
    pub columns: usize,
    /// Indices of the independent columns (`W_1`), in pivot order.
    pub independent: Vec<usize>,
    /// Indices of the dependent columns (`W_2`).
    pub dependent: Vec<usize>,
    /// `K` (r x (12 n - r)) with `W_2 = W_1 K`; row-major.
    pub combination: Vec<f64>,
}

impl BaseParameters {
    /// Finds the base parameters of `model`'s structure (joint axes and placements; inertias do not matter).
    pub fn find(model: &Model, seed: u64) -> Result<Self, SimError> {
        let n = model.nv();
        Self::find_moving(model, seed, &vec![true; n], &vec![0.0; n])
    }

    /// The base parameters of the motions that move only the joints where `moving` is true, the others held at
    /// `hold` (at rest): the random states of [`BaseParameters::find`] with each held joint at its `hold` and no
    /// speed or acceleration, so a column only a held joint's motion would excite is dependent (zero). With every
    /// joint moving it is [`BaseParameters::find`].
    pub fn find_moving(model: &Model, seed: u64, moving: &[bool], hold: &[f64]) -> Result<Self, SimError> {
        let n = model.nv();
        for (what, got) in [("moving", moving.len()), ("hold", hold.len())] {
            if got != n {
                return Err(SimError::DimensionMismatch { what, expected: n, got });
            }
        }
        let columns = 12 * n;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xba5e);
        let mut w = DMatrix::zeros(BASE_SAMPLES * n, columns);
        let mut y = DMatrix::zeros(n, columns);
        let mut data = Data::new(model);
        for k in 0..BASE_SAMPLES {
            let mut q: Vec<f64> = model
                .joints()
                .iter()
                .map(|j| {
                    let l = j.limits;
                    if l.lower.is_finite() && l.upper.is_finite() { rng.gen_range(l.lower..=l.upper) } else { rng.gen_range(-3.0..3.0) }
                })
                .collect();
            let mut v: Vec<f64> = (0..n).map(|_| rng.gen_range(-2.0..2.0)).collect();
            let mut a: Vec<f64> = (0..n).map(|_| rng.gen_range(-2.0..2.0)).collect();
            // Drawn for every joint, then held, so that with every joint moving the states are `find`'s.
            for i in (0..n).filter(|&i| !moving[i]) {
                (q[i], v[i], a[i]) = (hold[i], 0.0, 0.0);
            }
            // the structure, not the fit: any Coulomb basis gives the same independent columns
            regressor_with_friction(model, &mut data, &q, &v, &a, 0.0, &mut y)?;
            w.view_mut((k * n, 0), (n, columns)).copy_from(&y);
        }
        let qr = w.col_piv_qr();
        let r = qr.r();
        // The pivot order: permute the row of column indices the way the factorisation permuted W's columns.
        let mut order = DMatrix::from_fn(1, columns, |_, j| j as f64);
        qr.p().permute_columns(&mut order);
        let order: Vec<usize> = order.iter().map(|&x| x as usize).collect();
        let r00 = r[(0, 0)].abs();
        let rank = (0..columns.min(r.nrows())).take_while(|&k| r[(k, k)].abs() > BASE_TOLERANCE * r00).count();
        let r11 = r.view((0, 0), (rank, rank)).into_owned();
        let r12 = r.view((0, rank), (rank, columns - rank)).into_owned();
        let k = r11
            .solve_upper_triangular(&r12)
            .ok_or_else(|| SimError::InvalidConfig("base parameters: singular R11".into()))?;
        // Clean round-off: the structural combinations are geometric constants; entries below 1e-10 are zero.
        let k = k.map(|x| if x.abs() < 1e-10 { 0.0 } else { x });
        Ok(BaseParameters {
            columns,
            independent: order[..rank].to_vec(),
            dependent: order[rank..].to_vec(),
            combination: k.transpose().as_slice().to_vec(),
        })
    }

    /// Number of base parameters `r`.
    pub fn rank(&self) -> usize {
        self.independent.len()
    }

    /// `K` as a matrix (r x (12 n - r)).
    pub fn k(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.rank(), self.dependent.len(), &self.combination)
    }

    /// The base parameters `π_b = π_1 + K π_2` of a full parameter vector.
    pub fn base_of(&self, full: &[f64]) -> DVector<f64> {
        let p1 = DVector::from_iterator(self.rank(), self.independent.iter().map(|&j| full[j]));
        let p2 = DVector::from_iterator(self.dependent.len(), self.dependent.iter().map(|&j| full[j]));
        p1 + self.k() * p2
    }

    /// A full parameter vector with base parameters `base` whose dependent parameters are those of `reference`:
    /// `π_2 = π_2,ref`, `π_1 = π_b - K π_2,ref`.
    pub fn full_from_base(&self, base: &DVector<f64>, reference: &[f64]) -> Vec<f64> {
        let p2 = DVector::from_iterator(self.dependent.len(), self.dependent.iter().map(|&j| reference[j]));
        let p1 = base - self.k() * p2;
        let mut full = reference.to_vec();
        for (c, &j) in self.independent.iter().enumerate() {
            full[j] = p1[c];
        }
        full
    }
}

/// The normal equations `WᵀW π = Wᵀτ` of a data set over the full `12 n` columns, and `τᵀτ`.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalEquations {
    /// `WᵀW` (12 n x 12 n).
    pub gram: DMatrix<f64>,
    /// `Wᵀτ`.
    pub rhs: DVector<f64>,
    /// `τᵀτ`.
    pub tau_squared: f64,
    /// Number of rows of `W` (samples x joints).
    pub rows: usize,
}

impl NormalEquations {
    /// Accumulates the regressor of every sample of `data` (filtered q, q̇, q̈; measured τ), with the Coulomb basis
    /// of the plant that produced it ([`Dataset::coulomb_width`]).
    pub fn from_dataset(model: &Model, data: &Dataset) -> Result<Self, SimError> {
        let n = model.nv();
        let p = 12 * n;
        let mut gram = DMatrix::zeros(p, p);
        let mut rhs = DVector::zeros(p);
        let mut y = DMatrix::zeros(n, p);
        let mut work = Data::new(model);
        let mut tau_squared = 0.0;
        for k in 0..data.len() {
            let (q, v, a, tau) = data.sample(k);
            regressor_with_friction(model, &mut work, q, v, a, data.coulomb_width, &mut y)?;
            // WᵀW += Yᵀ Y ;  Wᵀτ += Yᵀ τ
            gram.gemm_tr(1.0, &y, &y, 1.0);
            let tau = nalgebra::DVectorView::from_slice(tau, n);
            rhs.gemv_tr(1.0, &y, &tau, 1.0);
            tau_squared += tau.norm_squared();
        }
        Ok(NormalEquations { gram, rhs, tau_squared, rows: data.len() * n })
    }

    /// The residual `‖W π - τ‖²` of a full parameter vector.
    pub fn residual(&self, full: &DVector<f64>) -> f64 {
        (full.dot(&(&self.gram * full)) - 2.0 * full.dot(&self.rhs) + self.tau_squared).max(0.0)
    }
}

/// Ordinary least squares on the base parameters: the base estimate and the full vector (dependent parameters
/// from `reference`, see the module documentation).
pub fn least_squares(normal: &NormalEquations, base: &BaseParameters, reference: &[f64]) -> Result<(DVector<f64>, Vec<f64>), SimError> {
    let r = base.rank();
    let g = DMatrix::from_fn(r, r, |i, j| normal.gram[(base.independent[i], base.independent[j])]);
    let b = DVector::from_fn(r, |i, _| normal.rhs[base.independent[i]]);
    let chol = g
        .cholesky()
        .ok_or_else(|| SimError::InvalidConfig("least squares: the excitation does not excite every base parameter".into()))?;
    let pi_b = chol.solve(&b);
    let full = base.full_from_base(&pi_b, reference);
    Ok((pi_b, full))
}

#[cfg(test)]
mod tests {
    use super::*;
    use taskspace_dynamics::model_parameters;

    fn arm() -> Model {
        Model::from_urdf_str(crate::robot::DEFAULT_ARM_URDF).unwrap()
    }

    fn full_parameters(model: &Model) -> Vec<f64> {
        let mut p = model_parameters(model);
        p.extend(model.joints().iter().map(|j| j.damping));
        p.extend(model.joints().iter().map(|j| j.friction));
        p
    }

    #[test]
    fn base_parameters_reproduce_the_torques_and_count() {
        let model = arm();
        let base = BaseParameters::find(&model, 0).unwrap();
        let n = model.nv();
        assert_eq!(base.rank() + base.dependent.len(), 12 * n);
        // Every friction column is independent.
        assert!((10 * n..12 * n).all(|j| base.independent.contains(&j)));
        assert_eq!(base.rank(), 59, "rank of the default arm's regressor: 45 inertial + 14 friction");
        // Any full vector and the one rebuilt from its base parameters (other dependent part) give the same τ.
        let full = full_parameters(&model);
        let other: Vec<f64> = full.iter().enumerate().map(|(i, x)| x + 0.1 * (i as f64).sin()).collect();
        let rebuilt = base.full_from_base(&base.base_of(&full), &other);
        let mut data = Data::new(&model);
        let mut y = DMatrix::zeros(n, 12 * n);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..10 {
            let mut r = || (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect::<Vec<f64>>();
            let (q, v, a) = (r(), r(), r());
            regressor_with_friction(&model, &mut data, &q, &v, &a, 0.05, &mut y).unwrap();
            let t0 = &y * DVector::from_vec(full.clone());
            let t1 = &y * DVector::from_vec(rebuilt.clone());
            assert!((t0 - t1).amax() < 1e-9);
        }
    }
}
