//! The recursive null-space resolution of strict task priorities (Nakamura, Hanafusa & Yoshikawa 1987, the
//! paper's ref. \[2\]; Siciliano & Slotine 1991, at acceleration level), in a metric `W` on joint accelerations
//! (`W = I` for the acceleration-level stack, `W = M` for the torque-level one, where it makes the projectors the
//! dynamically consistent ones of Khatib 1987), on preallocated storage: [`PriorityResolution`].
//!
//! The freedom left by the tasks above task `k` is kept as a `W`-orthonormal basis `Z` (`n x r`, `Zᵀ W Z = I`) of
//! the null space of their stacked Jacobians, so `Z Zᵀ W` is that null space's `W`-orthogonal projector (the
//! augmented projector of Siciliano & Slotine, `I - J̄_A J_A` for `W = M`). Task `k` with Jacobian `J` (m x n),
//! target `J q̈ = b` and task-space weight `S` (m x m, `I` unless stated) then corrects the joint acceleration
//! within that null space only:
//!
//! ```text
//! A = S^½ J Z                         (m x r)
//! G = Aᵀ A = V diag(σᵢ²) Vᵀ            (r x r, Jacobi; σᵢ² > tol: the task's directions, rank ρ)
//! y = Σ_{σᵢ² > tol} vᵢ vᵢᵀ Aᵀ S^½ (b - J q̈) / (σᵢ² + λ²)
//! q̈ ← q̈ + Z y
//! Z ← Z [vᵢ : σᵢ² ≤ tol]              (n x (r - ρ), still W-orthonormal)
//! ```
//!
//! `y` is the damped least-squares solution `(J Z)†_λ (b - J q̈)`; with `λ = 0` it is the exact one, and `Z (J Z)†`
//! equals `(J N_A)†` for the augmented projector `N_A = Z Zᵀ W`. Because every correction lies in the range of
//! `Z`, and `Z` is the exact null space of the tasks above (not a damped one), **a lower task never changes a
//! higher task's acceleration `J_i q̈`, however strongly it is damped**: the damping only shortens its own
//! correction. The tolerance `tol = 1e-10 ‖S^½ J Z₀‖²_F` (relative to the task's size in the full joint space)
//! decides which directions a task keeps; directions whose `σ²` is below it (an exact singularity of the task in
//! the remaining space) are left to the lower tasks.
//!
//! The damping `λ²` follows [`crate::Regularization`]'s continuous schedule ([`crate::SpdFactor::factor_damped`])
//! on the estimate `s = 1 / Σᵢ σᵢ⁻²` over the task's directions (the `1/tr(A⁻¹)` of the laws' damped least
//! squares), with the thresholds of the task's own size (the caller's `scale`, see [`crate::TaskStack`]):
//! `λ² = 0` while `s ≥ t`, `λ² = λ²_max (1 - s / t)` below, and `λ²_max` where the task has fewer directions
//! than `min(m, r)` (its dimension and the freedom left to it), i.e. at an exact singularity of `J Z`, where the
//! schedule's limit `s → 0` holds. So `λ²` is continuous in `q` also where a direction falls below `tol` and is
//! handed to the lower tasks. (That hand-over itself changes the null space the lower tasks get, the one
//! discontinuity of exact strict priorities; it happens only within `√tol` relative of an exact singularity.)
//! For the first task, `G`'s nonzero eigenvalues are those of `J Jᵀ` (`W = I`) or `J M⁻¹ Jᵀ` (`W = M`), so
//! with the laws' scales the thresholds of the paper's laws apply with the same meaning. A task that is
//! structurally deficient in the remaining space (a pose task below a position task of the same frame) is at
//! such a singularity everywhere and is damped with `λ²_max` throughout: give it only the rows the higher
//! tasks leave (an orientation task).

use nalgebra::{DMatrix, DVector};

use crate::eigen::SymmetricEigen;

/// The relative rank tolerance of a task's `G` (see the module documentation).
const RANK_TOLERANCE: f64 = 1e-10;

/// What one task's correction did: its rank in the remaining space and its damping.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TaskResolution {
    /// The number of directions the task used, `ρ` (at most its dimension and the freedom left to it).
    pub rank: usize,
    /// The freedom left to the tasks below it, `r - ρ`.
    pub freedom_left: usize,
    /// The damping `λ²` of its least squares (0 away from its singularities).
    pub damping: f64,
}

/// The null-space basis and the scratch of the recursion; see the module documentation.
#[derive(Clone, Debug)]
pub(crate) struct PriorityResolution {
    n: usize,
    /// `Z₀`, a `W`-orthonormal basis of the joint space (`n x n`).
    z0: DMatrix<f64>,
    /// `Z`, first `r` columns.
    z: DMatrix<f64>,
    r: usize,
    /// Scratch `n x n` for `Z V`.
    z_next: DMatrix<f64>,
    /// `J Z` (rows up to the largest task, `max_m x n`), then `S J Z` in `sjz`.
    jz: DMatrix<f64>,
    sjz: DMatrix<f64>,
    eig: SymmetricEigen,
    /// `b - J q̈` (max_m), `Aᵀ S^½ (b - J q̈)` (n), `y` (n).
    residual: DVector<f64>,
    rhs: DVector<f64>,
    y: DVector<f64>,
}

/// The task-space weight `S` of a task's least squares.
#[derive(Clone, Copy, Debug)]
pub(crate) enum TaskWeight<'a> {
    /// `S = I`.
    Identity,
    /// `S` given (m x m, symmetric positive definite), e.g. `M` for a joint task at torque level.
    Matrix(&'a DMatrix<f64>),
}

impl PriorityResolution {
    /// Storage for `n` joints and tasks of up to `max_m` rows.
    pub(crate) fn new(n: usize, max_m: usize) -> Self {
        PriorityResolution {
            n,
            z0: DMatrix::identity(n, n),
            z: DMatrix::identity(n, n),
            r: n,
            z_next: DMatrix::zeros(n, n),
            jz: DMatrix::zeros(max_m, n),
            sjz: DMatrix::zeros(max_m, n),
            eig: SymmetricEigen::new(n),
            residual: DVector::zeros(max_m),
            rhs: DVector::zeros(n),
            y: DVector::zeros(n),
        }
    }

    /// Starts a resolution in the Euclidean metric `W = I`: `Z = I`, the whole joint space free.
    pub(crate) fn begin_euclidean(&mut self) {
        self.z0.fill_with_identity();
        self.z.copy_from(&self.z0);
        self.r = self.n;
    }

    /// Starts a resolution in the metric `W = mass` (symmetric positive definite, e.g. `M + λ_M I`): `Z₀` by
    /// modified Gram-Schmidt of the unit vectors in the `W` inner product, twice ("twice is enough"), so that
    /// `Z₀ᵀ W Z₀ = I` and `Z₀ Z₀ᵀ = W⁻¹` to round-off.
    pub(crate) fn begin_weighted(&mut self, mass: &DMatrix<f64>) {
        let n = self.n;
        self.z0.fill_with_identity();
        // z_next holds W z_i of the finished columns
        for _pass in 0..2 {
            for j in 0..n {
                for i in 0..j {
                    let dot: f64 = (0..n).map(|a| self.z_next[(a, i)] * self.z0[(a, j)]).sum();
                    for a in 0..n {
                        self.z0[(a, j)] -= dot * self.z0[(a, i)];
                    }
                }
                for a in 0..n {
                    self.z_next[(a, j)] = (0..n).map(|b| mass[(a, b)] * self.z0[(b, j)]).sum();
                }
                let norm2: f64 = (0..n).map(|a| self.z0[(a, j)] * self.z_next[(a, j)]).sum();
                let inv = 1.0 / norm2.sqrt();
                for a in 0..n {
                    self.z0[(a, j)] *= inv;
                    self.z_next[(a, j)] *= inv;
                }
            }
        }
        self.z.copy_from(&self.z0);
        self.r = n;
    }

    /// `Z₀`: `Z₀ Z₀ᵀ = W⁻¹`.
    pub(crate) fn full_basis(&self) -> &DMatrix<f64> {
        &self.z0
    }


    /// Task `J q̈ = b` (`jac`: m x n with `m = b.len()`), corrected within the current null space (module
    /// documentation), with the damping schedule `(t, λ²_max)` (absolute: the relative thresholds times the task's
    /// scale). Updates `qddot` and the null space.
    pub(crate) fn add_task(
        &mut self,
        jac: &DMatrix<f64>,
        b: &[f64],
        weight: TaskWeight<'_>,
        (threshold, max_ridge): (f64, f64),
        qddot: &mut [f64],
    ) -> TaskResolution {
        let (n, m, r) = (self.n, b.len(), self.r);
        // the task's size in the full space, for the rank tolerance: ‖S^½ J Z₀‖²_F = tr(Z₀ᵀ Jᵀ S J Z₀)
        self.product(jac, m, n, true, weight);
        let size: f64 = (0..n).map(|c| (0..m).map(|i| self.jz[(i, c)] * self.sjz[(i, c)]).sum::<f64>()).sum();
        // J Z, S J Z over the free columns
        self.product(jac, m, r, false, weight);
        // residual b - J q̈
        for i in 0..m {
            let jq: f64 = (0..n).map(|j| jac[(i, j)] * qddot[j]).sum();
            self.residual[i] = b[i] - jq;
        }
        // G = (J Z)ᵀ S (J Z), rhs = (S J Z)ᵀ (b - J q̈)
        for c in 0..r {
            for d in 0..r {
                self.eig.a[(c, d)] = (0..m).map(|i| self.jz[(i, c)] * self.sjz[(i, d)]).sum();
            }
            self.rhs[c] = (0..m).map(|i| self.sjz[(i, c)] * self.residual[i]).sum();
        }
        for c in 0..r {
            for d in 0..c {
                let mean = 0.5 * (self.eig.a[(c, d)] + self.eig.a[(d, c)]);
                self.eig.a[(c, d)] = mean;
                self.eig.a[(d, c)] = mean;
            }
        }
        self.eig.decompose(r);
        let tol = RANK_TOLERANCE * size;
        let (mut rank, mut inverse_sum) = (0, 0.0);
        for i in 0..r {
            if self.eig.values[i] > tol {
                rank += 1;
                inverse_sum += 1.0 / self.eig.values[i];
            }
        }
        // s = 1/tr(G⁻¹) over the task's directions; 0 (the schedule's limit) if it has lost one
        let s = if rank < m.min(r) { 0.0 } else { 1.0 / inverse_sum };
        let damping = if rank > 0 && threshold > 0.0 && s < threshold { max_ridge * (1.0 - s / threshold) } else { 0.0 };
        // y = Σ vᵢ (vᵢᵀ rhs) / (σᵢ² + λ²); q̈ += Z y
        self.y.fill(0.0);
        for i in 0..r {
            let sigma2 = self.eig.values[i];
            if sigma2 > tol {
                let coefficient = (0..r).map(|c| self.eig.vectors[(c, i)] * self.rhs[c]).sum::<f64>() / (sigma2 + damping);
                for c in 0..r {
                    self.y[c] += coefficient * self.eig.vectors[(c, i)];
                }
            }
        }
        for (a, q) in qddot.iter_mut().enumerate() {
            *q += (0..r).map(|c| self.z[(a, c)] * self.y[c]).sum::<f64>();
        }
        // Z ← Z V_null
        let mut kept = 0;
        for i in 0..r {
            if self.eig.values[i] <= tol {
                for a in 0..n {
                    self.z_next[(a, kept)] = (0..r).map(|c| self.z[(a, c)] * self.eig.vectors[(c, i)]).sum();
                }
                kept += 1;
            }
        }
        std::mem::swap(&mut self.z, &mut self.z_next);
        self.r = kept;
        TaskResolution { rank, freedom_left: kept, damping }
    }

    /// `jz = J Z` and `sjz = S J Z` over `r` columns of `Z` (of `Z₀` if `full`).
    fn product(&mut self, jac: &DMatrix<f64>, m: usize, r: usize, full: bool, weight: TaskWeight<'_>) {
        let z = if full { &self.z0 } else { &self.z };
        for c in 0..r {
            for i in 0..m {
                self.jz[(i, c)] = (0..self.n).map(|a| jac[(i, a)] * z[(a, c)]).sum();
            }
            for i in 0..m {
                self.sjz[(i, c)] = match weight {
                    TaskWeight::Identity => self.jz[(i, c)],
                    TaskWeight::Matrix(s) => (0..m).map(|k| s[(i, k)] * self.jz[(k, c)]).sum(),
                };
            }
        }
    }
}
