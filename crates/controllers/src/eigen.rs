//! The eigendecomposition `G = V Λ Vᵀ` of a small symmetric matrix by cyclic Jacobi rotations (Golub & Van Loan,
//! Matrix Computations, 4th ed., Sec. 8.5), in preallocated storage, accurate to round-off in every eigenvalue.
//! Two users: the rank-revealing step of the task stack, where `G = (J Z)ᵀ (J Z)` is at most 7 x 7 and its
//! structural zero eigenvalues must come out as zeros (to round-off) so that the null space handed to the lower
//! tasks is exact, and the spectral floor of the inertia matrix ([`crate::SpectralFloor`]).

use nalgebra::{DMatrix, DVector};

/// The largest number of Jacobi sweeps (a 7 x 7 matrix converges in 5 to 8).
const MAX_SWEEPS: usize = 60;

/// Storage for the eigendecomposition of `k x k` symmetric matrices, `k ≤ capacity`.
#[derive(Clone, Debug)]
pub(crate) struct SymmetricEigen {
    /// The matrix on entry (top-left `k x k`, both triangles), overwritten by the rotations.
    pub(crate) a: DMatrix<f64>,
    /// The eigenvectors, column `i` for `values[i]` (top-left `k x k`).
    pub(crate) vectors: DMatrix<f64>,
    /// The eigenvalues (first `k`), in no particular order.
    pub(crate) values: DVector<f64>,
}

impl SymmetricEigen {
    pub(crate) fn new(capacity: usize) -> Self {
        SymmetricEigen {
            a: DMatrix::zeros(capacity, capacity),
            vectors: DMatrix::zeros(capacity, capacity),
            values: DVector::zeros(capacity),
        }
    }

    /// Decomposes the top-left `k x k` of `a` (symmetric; both triangles are read): afterwards
    /// `a_in = V diag(values) Vᵀ` to round-off, `V` orthogonal.
    pub(crate) fn decompose(&mut self, k: usize) {
        let (a, v) = (&mut self.a, &mut self.vectors);
        for i in 0..k {
            for j in 0..k {
                v[(i, j)] = if i == j { 1.0 } else { 0.0 };
            }
        }
        for _ in 0..MAX_SWEEPS {
            let (mut off, mut diag) = (0.0, 0.0);
            for p in 0..k {
                diag += a[(p, p)] * a[(p, p)];
                for q in p + 1..k {
                    off += a[(p, q)] * a[(p, q)];
                }
            }
            if off <= 1e-32 * diag || off == 0.0 {
                break;
            }
            for p in 0..k {
                for q in p + 1..k {
                    let apq = a[(p, q)];
                    if apq.abs() <= f64::MIN_POSITIVE {
                        continue;
                    }
                    // the rotation G (c at pp and qq, s at pq, -s at qp) with (Gᵀ A G)_pq = 0, smaller angle
                    let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let s = t * c;
                    for r in 0..k {
                        let (arp, arq) = (a[(r, p)], a[(r, q)]);
                        a[(r, p)] = c * arp - s * arq;
                        a[(r, q)] = s * arp + c * arq;
                    }
                    for r in 0..k {
                        let (apr, aqr) = (a[(p, r)], a[(q, r)]);
                        a[(p, r)] = c * apr - s * aqr;
                        a[(q, r)] = s * apr + c * aqr;
                    }
                    for r in 0..k {
                        let (vrp, vrq) = (v[(r, p)], v[(r, q)]);
                        v[(r, p)] = c * vrp - s * vrq;
                        v[(r, q)] = s * vrp + c * vrq;
                    }
                }
            }
        }
        for i in 0..k {
            self.values[i] = a[(i, i)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `V Λ Vᵀ = G`, `Vᵀ V = I`, and a rank-deficient `G = Bᵀ B` (B: 3 x 6) has three zero eigenvalues to round-off.
    #[test]
    fn reconstructs_and_reveals_the_rank() {
        let b = DMatrix::from_fn(3, 6, |i, j| ((i * 6 + j) as f64 * 0.7).sin() + if i == j { 1.0 } else { 0.0 });
        let g = b.transpose() * &b;
        let mut eig = SymmetricEigen::new(7);
        eig.a.view_mut((0, 0), (6, 6)).copy_from(&g);
        eig.decompose(6);
        let v = eig.vectors.view((0, 0), (6, 6)).into_owned();
        let lambda = DMatrix::from_diagonal(&eig.values.rows(0, 6).into_owned());
        assert!((&v * lambda * v.transpose() - &g).amax() < 1e-13 * g.amax());
        assert!((v.transpose() * &v - DMatrix::identity(6, 6)).amax() < 1e-14);
        let mut sorted: Vec<f64> = eig.values.iter().take(6).copied().collect();
        sorted.sort_by(f64::total_cmp);
        assert!(sorted[..3].iter().all(|x| x.abs() < 1e-14 * sorted[5]), "{sorted:?}");
        assert!(sorted[3] > 1e-3, "{sorted:?}");
    }
}
