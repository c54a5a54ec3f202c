//! The spectral floor of a symmetric matrix: `M_λ = M + Σ_{λ_i < t} (f(λ_i) - λ_i) v_i v_iᵀ`, which raises the
//! eigenvalues of `M` below a threshold `t` smoothly onto a floor `φ` and leaves the others (and their
//! eigenvectors) as they are. It is the inertia regularisation of [`crate::Regularization`]: continuous in `M`
//! (a spectral function of a continuous `f`), unlike a ridge that jumps when it is doubled, and it changes an
//! indefinite `M` (a least-squares identified model) only in its bad directions.
//!
//! The eigen-decomposition is the cyclic Jacobi method of the crate's `eigen.rs` on preallocated storage: for
//! the 7 x 7 inertia matrix a handful of sweeps, accurate to round-off in every eigenvalue, and nothing
//! allocates after [`SpectralFloor::new`]. [`RegularizedInertia`] is `M_λ` with its factor, as every law and
//! stack that inverts `M` uses it.

use nalgebra::DMatrix;

use crate::cholesky::SpdFactor;
use crate::eigen::SymmetricEigen;
use crate::error::ControlError;
use crate::gains::Regularization;

/// `f(λ) = λ` for `λ ≥ t`, `φ + (t - φ) exp((λ - t) / (t - φ))` below (`φ < t`): continuous with its first
/// derivative at `t`, increasing, and `f(λ) → φ` as `λ → -∞`; `max(λ, t)` when `φ = t`.
pub fn floored_eigenvalue(lambda: f64, threshold: f64, floor: f64) -> f64 {
    if lambda >= threshold {
        lambda
    } else if floor >= threshold {
        threshold
    } else {
        let width = threshold - floor;
        floor + width * ((lambda - threshold) / width).exp()
    }
}

/// Storage for the eigen-decomposition of an `n x n` symmetric matrix and its floored copy.
#[derive(Clone, Debug)]
pub struct SpectralFloor {
    n: usize,
    eig: SymmetricEigen,
    /// `M_λ`.
    floored: DMatrix<f64>,
}

impl SpectralFloor {
    /// Storage for `n x n` matrices.
    pub fn new(n: usize) -> Self {
        SpectralFloor { n, eig: SymmetricEigen::new(n), floored: DMatrix::zeros(n, n) }
    }

    /// `M_λ` of the last [`SpectralFloor::apply`].
    pub fn floored(&self) -> &DMatrix<f64> {
        &self.floored
    }

    /// The eigenvalues of the last [`SpectralFloor::apply`]'s `M` (unordered).
    pub fn eigenvalues(&self) -> impl Iterator<Item = f64> + '_ {
        self.eig.values.iter().take(self.n).copied()
    }

    /// Builds `M_λ` from the lower triangle of `m` with threshold `t` and floor `φ` ([`floored_eigenvalue`]);
    /// returns the largest raise `max_i (f(λ_i) - λ_i)`, 0 if every eigenvalue is at least `t` (then `M_λ = M`).
    pub fn apply(&mut self, m: &DMatrix<f64>, threshold: f64, floor: f64) -> f64 {
        let n = self.n;
        for j in 0..n {
            for i in j..n {
                self.eig.a[(i, j)] = m[(i, j)];
                self.eig.a[(j, i)] = m[(i, j)];
            }
        }
        self.floored.copy_from(&self.eig.a);
        self.eig.decompose(n);
        let mut largest = 0.0_f64;
        for p in 0..n {
            let lambda = self.eig.values[p];
            let raise = floored_eigenvalue(lambda, threshold, floor) - lambda;
            if raise > 0.0 {
                largest = largest.max(raise);
                // M_λ += raise v_p v_pᵀ
                let v = &self.eig.vectors;
                for j in 0..n {
                    let vj = raise * v[(j, p)];
                    for i in 0..n {
                        self.floored[(i, j)] += v[(i, p)] * vj;
                    }
                }
            }
        }
        largest
    }
}

/// Which `M_λ` the last [`RegularizedInertia::factor`] chose.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Choice {
    /// `M` itself.
    Exact,
    /// The spectral floor of `M`.
    Floored,
    /// `M + δ I`, the last-resort shift (`M` without mass, or a floor of 0 on an indefinite `M`).
    Shifted(f64),
}

/// `M_λ` of [`crate::Regularization`] and its factor `M_λ = L D Lᵀ`, in preallocated storage: the inertia
/// regularisation of laws 6-8 ([`crate::InertiaWeightedPinv`]), of the metric law, of the torque-level task
/// stack and of [`crate::Constrained`].
#[derive(Clone, Debug)]
pub(crate) struct RegularizedInertia {
    factor: SpdFactor,
    floor: SpectralFloor,
    /// `M + δ I` when [`Choice::Shifted`].
    shifted: DMatrix<f64>,
    choice: Choice,
    raise: f64,
    mean: f64,
}

impl RegularizedInertia {
    /// Storage for `n x n` inertia matrices.
    pub(crate) fn new(n: usize) -> Self {
        RegularizedInertia {
            factor: SpdFactor::new(n),
            floor: SpectralFloor::new(n),
            shifted: DMatrix::zeros(n, n),
            choice: Choice::Exact,
            raise: 0.0,
            mean: 0.0,
        }
    }

    /// Factorises `M_λ` for the inertia matrix `mass` (lower triangle read). Returns `λ_M`, the largest
    /// eigenvalue raise of the floor (or the last-resort shift; 0 when `M_λ = M`).
    ///
    /// With `t = inertia_threshold · tr(M)/n`: if `M` is positive definite with `1/tr(M⁻¹) ≥ t`, every eigenvalue
    /// is at least `t` and `M` itself is factorised (no eigen-decomposition); otherwise `M`'s eigenvalues below
    /// `t` are raised onto the floor `inertia_ridge · tr(M)/n` ([`SpectralFloor`]). `M` with a trace that is not
    /// positive (a model without mass) gets the last-resort shift of [`SpdFactor`]; an error only if `M` is not
    /// finite.
    pub(crate) fn factor(&mut self, mass: &DMatrix<f64>, reg: &Regularization) -> Result<f64, ControlError> {
        let n = mass.nrows();
        self.mean = (0..n).map(|i| mass[(i, i)]).sum::<f64>() / n as f64;
        let (threshold, floor) = (reg.inertia_threshold * self.mean, reg.inertia_ridge * self.mean);
        let exact = self.factor.factor_exact(mass);
        self.choice = Choice::Exact;
        self.raise = 0.0;
        if exact && !(threshold > 0.0 && 1.0 / self.factor.inverse_trace() < threshold) {
            return Ok(0.0);
        }
        if threshold > 0.0 {
            let raise = self.floor.apply(mass, threshold, floor);
            if raise == 0.0 && exact {
                return Ok(0.0); // every eigenvalue ≥ t: the factor of M itself is in place
            }
            if self.factor.factor_exact(self.floor.floored()) {
                self.choice = Choice::Floored;
                self.raise = raise;
                return Ok(raise);
            }
        }
        let delta = self.factor.factor_last_resort(mass, threshold.max(0.0), "M")?;
        self.shifted.copy_from(mass);
        for i in 0..n {
            self.shifted[(i, i)] += delta;
        }
        self.choice = Choice::Shifted(delta);
        self.raise = delta;
        Ok(delta)
    }

    /// `λ_M` of the last [`RegularizedInertia::factor`].
    pub(crate) fn raise(&self) -> f64 {
        self.raise
    }

    /// `tr(M)/n` of the last factorised `M` (kg m²), the scale of the inertia thresholds.
    pub(crate) fn mean(&self) -> f64 {
        self.mean
    }

    /// The factor `M_λ = L D Lᵀ`.
    pub(crate) fn factor_of(&self) -> &SpdFactor {
        &self.factor
    }

    /// `M_λ` itself (symmetric, full), given the `mass` that was factorised.
    pub(crate) fn matrix<'a>(&'a self, mass: &'a DMatrix<f64>) -> &'a DMatrix<f64> {
        match self.choice {
            Choice::Exact => mass,
            Choice::Floored => self.floor.floored(),
            Choice::Shifted(_) => &self.shifted,
        }
    }

    /// Solves `M_λ x = b` in place.
    pub(crate) fn solve_in_place(&self, x: &mut [f64]) {
        self.factor.solve_in_place(x);
    }
}
