//! Physically consistent estimates: the log-Cholesky parameterisation (Rucker & Wensing, RA-L 2022) fitted by
//! Levenberg-Marquardt.
//!
//! Each body's ten parameters come from ten unconstrained numbers `θ = (α, d1, d2, d3, s12, s23, s13, t1, t2,
//! t3)` (Pinocchio's order) through
//!
//! ```text
//! U = e^α [[e^d1, s12, s13, t1], [0, e^d2, s23, t2], [0, 0, e^d3, t3], [0, 0, 0, 1]],   J = U Uᵀ = [[Σ, h], [hᵀ, m]]
//! m = J_44,  h = J_{1:3,4},  Ī = tr(Σ) I₃ - Σ
//! ```
//!
//! so every `θ` is a body whose pseudo-inertia `J ⪰ 0` (Wensing, Kim & Slotine 2017): positive mass, positive
//! inertia, triangle inequalities. Friction parameters stay linear (unconstrained).
//!
//! The cost is the data misfit plus a small prior towards the nominal model `π_nom`,
//!
//! ```text
//! f(θ) = ‖W π(θ) - τ‖² + λ ‖D (π(θ) - π_nom)‖²
//! ```
//!
//! with `D` per body `1/m`, `1/(m ρ)`, `1/(m ρ²)` for mass, first moment and inertia (`m`, `ρ = √(tr I_c / m)`
//! the nominal body's mass and radius of gyration) and `1` for friction, and `λ = prior_weight · tr(D⁻¹ WᵀW
//! D⁻¹) / p`: the prior weighs `prior_weight` (default 1e-4) of the average information the data carry per
//! normalised parameter, so it fixes the directions the data leave free (the non-base combinations) and barely
//! moves the rest. Levenberg-Marquardt works on the normal equations (`WᵀW` is formed once) with the Jacobian
//! `∂π/∂θ` by central differences of the 10-parameter map; it starts from the nominal model.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix4, Vector3};
use serde::{Deserialize, Serialize};

use super::least_squares::NormalEquations;
use crate::error::SimError;

/// Settings of the consistent estimator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConsistentConfig {
    /// Relative weight of the prior towards the nominal model, default 1e-4.
    pub prior_weight: f64,
    /// Levenberg-Marquardt iterations at most, default 200.
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction, default 1e-12.
    pub tolerance: f64,
}

impl Default for ConsistentConfig {
    fn default() -> Self {
        ConsistentConfig { prior_weight: 1e-4, max_iterations: 200, tolerance: 1e-12 }
    }
}

/// The pseudo-inertia `J = [[Σ, h], [hᵀ, m]]`, `Σ = ½ tr(Ī) I₃ - Ī`, of ten parameters.
pub fn pseudo_inertia(p: &[f64; 10]) -> Matrix4<f64> {
    let i = Matrix3::new(p[4], p[5], p[6], p[5], p[7], p[8], p[6], p[8], p[9]);
    let sigma = Matrix3::identity() * (0.5 * i.trace()) - i;
    let mut j = Matrix4::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&sigma);
    for k in 0..3 {
        j[(k, 3)] = p[1 + k];
        j[(3, k)] = p[1 + k];
    }
    j[(3, 3)] = p[0];
    j
}

/// The smallest eigenvalue of the pseudo-inertia (`>= 0` for a physically consistent body).
pub fn pseudo_inertia_min_eigenvalue(p: &[f64; 10]) -> f64 {
    pseudo_inertia(p).symmetric_eigenvalues().min()
}

/// The ten parameters of log-Cholesky coordinates `θ`.
pub fn parameters_from_log_cholesky(theta: &[f64; 10]) -> [f64; 10] {
    let [alpha, d1, d2, d3, s12, s23, s13, t1, t2, t3] = *theta;
    let u = Matrix4::new(d1.exp(), s12, s13, t1, 0.0, d2.exp(), s23, t2, 0.0, 0.0, d3.exp(), t3, 0.0, 0.0, 0.0, 1.0)
        * alpha.exp();
    let j = u * u.transpose();
    let sigma: Matrix3<f64> = j.fixed_view::<3, 3>(0, 0).into_owned();
    let i = Matrix3::identity() * sigma.trace() - sigma;
    let h = Vector3::new(j[(0, 3)], j[(1, 3)], j[(2, 3)]);
    [j[(3, 3)], h.x, h.y, h.z, i[(0, 0)], i[(0, 1)], i[(0, 2)], i[(1, 1)], i[(1, 2)], i[(2, 2)]]
}

/// Log-Cholesky coordinates of a body whose pseudo-inertia is positive definite (`None` otherwise): the
/// factor `J = U Uᵀ` with `U` upper triangular is the flipped Cholesky factor of the flipped `J`.
pub fn log_cholesky_from_parameters(p: &[f64; 10]) -> Option<[f64; 10]> {
    let j = pseudo_inertia(p);
    let flip = |m: &Matrix4<f64>| Matrix4::from_fn(|r, c| m[(3 - r, 3 - c)]);
    let l = flip(&j).cholesky()?.l();
    let u = flip(&l);
    let e = u[(3, 3)];
    let alpha = e.ln();
    let d = |k: usize| (u[(k, k)] / e).ln();
    Some([alpha, d(0), d(1), d(2), u[(0, 1)] / e, u[(1, 2)] / e, u[(0, 2)] / e, u[(0, 3)] / e, u[(1, 3)] / e, u[(2, 3)] / e])
}

/// Log-Cholesky coordinates of a consistent body, also at the edge of the consistent set: a body whose
/// pseudo-inertia is only semidefinite (a planar body, whose largest principal moment is the sum of the other
/// two, or a point mass) is first moved just inside, its second moment `Σ` growing by `δ I₃` (each diagonal
/// inertia by `2 δ`) with `δ = ε max(tr Σ, 10⁻⁶ m)` for the smallest `ε` of 10⁻¹², 10⁻¹¹, ..., 10⁻³ that
/// works. `None` for a body that is not consistent (negative mass, inertia outside the triangle inequality).
pub fn log_cholesky_from_consistent(p: &[f64; 10]) -> Option<[f64; 10]> {
    if let Some(theta) = log_cholesky_from_parameters(p) {
        return Some(theta);
    }
    if !(p[0] > 0.0) || pseudo_inertia_min_eigenvalue(p) < -1e-12 * p[0].max(1.0) {
        return None;
    }
    let scale = (0.5 * (p[4] + p[7] + p[9])).max(1e-6 * p[0]);
    (3..=12).rev().find_map(|k| {
        let delta = 10f64.powi(-k) * scale;
        let mut inside = *p;
        for i in [4, 7, 9] {
            inside[i] += 2.0 * delta;
        }
        log_cholesky_from_parameters(&inside)
    })
}

/// Parameter scales of `D` (see the module documentation) from the nominal full parameter vector.
pub fn prior_scales(nominal: &[f64], bodies: usize) -> Vec<f64> {
    let mut d = vec![1.0; nominal.len()];
    for b in 0..bodies {
        let p: [f64; 10] = nominal[10 * b..10 * b + 10].try_into().unwrap_or([0.0; 10]);
        let m = p[0].max(1e-3);
        let inertia = taskspace_dynamics::inertia_from_parameters(&p);
        let rho = (inertia.inertia_about_com().trace().max(1e-9) / m).sqrt();
        d[10 * b] = 1.0 / m;
        for k in 1..4 {
            d[10 * b + k] = 1.0 / (m * rho);
        }
        for k in 4..10 {
            d[10 * b + k] = 1.0 / (m * rho * rho);
        }
    }
    d
}

/// The consistent estimate: a full parameter vector (10 per body, then viscous and Coulomb friction) with
/// every body's pseudo-inertia ⪰ 0. `nominal` (same layout) is the prior and the starting point; its bodies
/// must be consistent (one at the edge of the consistent set starts just inside it:
/// [`log_cholesky_from_consistent`]).
pub fn consistent_estimate(normal: &NormalEquations, nominal: &[f64], bodies: usize, config: &ConsistentConfig) -> Result<Vec<f64>, SimError> {
    consistent_estimate_from(normal, nominal, nominal, bodies, config)
}

/// [`consistent_estimate`] with the prior `nominal` but Levenberg-Marquardt started from `start` (same layout,
/// consistent bodies): a bootstrap replicate starts from the estimate on the whole data set, a few steps from its
/// own, instead of from the prior.
pub fn consistent_estimate_from(
    normal: &NormalEquations,
    nominal: &[f64],
    start: &[f64],
    bodies: usize,
    config: &ConsistentConfig,
) -> Result<Vec<f64>, SimError> {
    let p = nominal.len();
    if normal.rhs.len() != p || p < 10 * bodies {
        return Err(SimError::DimensionMismatch { what: "nominal parameters", expected: normal.rhs.len(), got: p });
    }
    if start.len() != p {
        return Err(SimError::DimensionMismatch { what: "starting parameters", expected: p, got: start.len() });
    }
    // θ: log-Cholesky per body, then the friction parameters themselves.
    let mut theta = start.to_vec();
    for b in 0..bodies {
        let pb: [f64; 10] = start[10 * b..10 * b + 10].try_into().unwrap_or([0.0; 10]);
        let which = if start == nominal { "nominal" } else { "starting" };
        let t = log_cholesky_from_consistent(&pb).ok_or_else(|| {
            SimError::InvalidConfig(format!(
                "the {which} body {b} is not physically consistent (smallest pseudo-inertia eigenvalue {:e})",
                pseudo_inertia_min_eigenvalue(&pb)
            ))
        })?;
        theta[10 * b..10 * b + 10].copy_from_slice(&t);
    }
    let to_pi = |theta: &[f64]| -> DVector<f64> {
        let mut pi = DVector::from_column_slice(theta);
        for b in 0..bodies {
            let t: [f64; 10] = theta[10 * b..10 * b + 10].try_into().unwrap_or([0.0; 10]);
            pi.rows_mut(10 * b, 10).copy_from_slice(&parameters_from_log_cholesky(&t));
        }
        pi
    };
    // H = WᵀW + λ DᵀD,  c = Wᵀτ + λ DᵀD π_nom,  f(π) = πᵀ H π - 2 cᵀ π (+ const)
    let d = prior_scales(nominal, bodies);
    let info: f64 = (0..p).map(|k| normal.gram[(k, k)] / (d[k] * d[k])).sum::<f64>() / p as f64;
    let lambda = config.prior_weight * info;
    let mut h = normal.gram.clone();
    let mut c = normal.rhs.clone();
    for k in 0..p {
        let w = lambda * d[k] * d[k];
        h[(k, k)] += w;
        c[k] += w * nominal[k];
    }
    let cost = |pi: &DVector<f64>| pi.dot(&(&h * pi)) - 2.0 * c.dot(pi);
    let mut pi = to_pi(&theta);
    let mut f = cost(&pi);
    let mut mu = 1e-3;
    let mut jac = DMatrix::zeros(p, p);
    for _ in 0..config.max_iterations {
        // ∂π/∂θ: block diagonal, 10 x 10 per body by central differences; identity for friction.
        jac.fill(0.0);
        for b in 0..bodies {
            let t0: [f64; 10] = theta[10 * b..10 * b + 10].try_into().unwrap_or([0.0; 10]);
            for k in 0..10 {
                let step = 1e-6 * (1.0 + t0[k].abs());
                let (mut tp, mut tm) = (t0, t0);
                tp[k] += step;
                tm[k] -= step;
                let (pp, pm) = (parameters_from_log_cholesky(&tp), parameters_from_log_cholesky(&tm));
                for r in 0..10 {
                    jac[(10 * b + r, 10 * b + k)] = (pp[r] - pm[r]) / (2.0 * step);
                }
            }
        }
        for k in 10 * bodies..p {
            jac[(k, k)] = 1.0;
        }
        // (Jᵀ H J + μ diag) δ = -Jᵀ (H π - c)
        let grad = jac.tr_mul(&(&h * &pi - &c));
        let gn = jac.tr_mul(&(&h * &jac));
        let mut improved = false;
        for _ in 0..30 {
            let mut a = gn.clone();
            for k in 0..p {
                a[(k, k)] += mu * gn[(k, k)].max(1e-12);
            }
            let Some(chol) = a.cholesky() else {
                mu *= 10.0;
                continue;
            };
            let delta = chol.solve(&(-&grad));
            let candidate: Vec<f64> = theta.iter().zip(delta.iter()).map(|(t, d)| t + d).collect();
            let pi_new = to_pi(&candidate);
            let f_new = cost(&pi_new);
            if f_new.is_finite() && f_new < f {
                let decrease = (f - f_new) / (f.abs() + normal.tau_squared).max(f64::MIN_POSITIVE);
                theta = candidate;
                pi = pi_new;
                f = f_new;
                mu = (mu / 3.0).max(1e-12);
                improved = decrease > config.tolerance;
                break;
            }
            mu *= 4.0;
        }
        if !improved {
            break;
        }
    }
    Ok(pi.as_slice().to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_cholesky_round_trips_and_is_always_consistent() {
        let body = taskspace_dynamics::Inertia::from_com(
            2.0,
            Vector3::new(0.05, -0.02, 0.1),
            Matrix3::new(0.02, 0.001, 0.0, 0.001, 0.03, -0.002, 0.0, -0.002, 0.025),
        );
        let p = taskspace_dynamics::inertia_parameters(&body);
        let theta = log_cholesky_from_parameters(&p).unwrap();
        let back = parameters_from_log_cholesky(&theta);
        assert!(p.iter().zip(&back).all(|(a, b)| (a - b).abs() < 1e-12), "{p:?} vs {back:?}");
        // Arbitrary θ: a consistent body.
        for s in 0..20 {
            let theta: [f64; 10] = std::array::from_fn(|k| ((s * 10 + k) as f64 * 0.7).sin() * 2.0);
            let p = parameters_from_log_cholesky(&theta);
            assert!(pseudo_inertia_min_eigenvalue(&p) >= -1e-12 * p[0].abs().max(1.0));
            assert!(p[0] > 0.0);
        }
        // A negative mass has no coordinates.
        let mut bad = p;
        bad[0] = -1.0;
        assert!(log_cholesky_from_parameters(&bad).is_none());
        assert!(log_cholesky_from_consistent(&bad).is_none());
    }

    #[test]
    fn a_start_other_than_the_prior_reaches_the_same_estimate() {
        // Clean torques of the truth at random states; the prior is a perturbed model, the other start the truth.
        use rand::{Rng, SeedableRng};
        let truth = taskspace_dynamics::Model::from_urdf_str(crate::robot::DEFAULT_ARM_URDF).unwrap();
        let nominal = crate::perturb_model(&truth, 0.2, 3).unwrap();
        let n = truth.nv();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut data = super::super::Dataset { joints: n, coulomb_width: 0.05, ..Default::default() };
        let mut work = taskspace_dynamics::Data::new(&truth);
        for k in 0..400 {
            let mut r = |s: f64| (0..n).map(|_| rng.gen_range(-s..s)).collect::<Vec<f64>>();
            let (q, v, a) = (r(1.0), r(2.0), r(5.0));
            let tau = taskspace_dynamics::rnea(&truth, &mut work, &q, &v, &a).unwrap().as_slice().to_vec();
            data.t.push(k as f64);
            data.q.extend(q);
            data.v.extend(v);
            data.a.extend(a);
            data.tau.extend(tau);
        }
        let normal = NormalEquations::from_dataset(&truth, &data).unwrap();
        let with_friction = |m: &taskspace_dynamics::Model| {
            let mut p = taskspace_dynamics::model_parameters(m);
            p.extend(std::iter::repeat(0.0).take(2 * n));
            p
        };
        let (prior, start) = (with_friction(&nominal), with_friction(&truth));
        let config = ConsistentConfig::default();
        let from_prior = consistent_estimate(&normal, &prior, n, &config).unwrap();
        let from_start = consistent_estimate_from(&normal, &prior, &start, n, &config).unwrap();
        let cost = |p: &[f64]| normal.residual(&DVector::from_column_slice(p));
        let (a, b) = (cost(&from_prior), cost(&from_start));
        assert!((a - b).abs() <= 1e-6 * normal.tau_squared, "{a} vs {b} of {}", normal.tau_squared);
        // Started at its own answer (a warm start, as a bootstrap replicate's), it goes no further than round-off
        // of that answer and never back up.
        let again = consistent_estimate_from(&normal, &prior, &from_prior, n, &config).unwrap();
        let c = cost(&again);
        assert!(c <= a + 1e-12 * normal.tau_squared && a - c <= 1e-6 * normal.tau_squared, "{c} vs {a}");
        // A start of the wrong length is an error that says so.
        let err = consistent_estimate_from(&normal, &prior, &start[1..], n, &config).unwrap_err();
        assert!(err.to_string().contains("starting parameters"), "{err}");
    }

    #[test]
    fn a_body_at_the_edge_of_the_consistent_set_starts_just_inside_it() {
        // A thin plate (I_zz = I_xx + I_yy: Σ is singular) and a point mass off the origin.
        let plate = taskspace_dynamics::Inertia::from_com(1.5, Vector3::new(0.0, 0.1, 0.0), Matrix3::from_diagonal(&Vector3::new(0.01, 0.02, 0.03)));
        let point = taskspace_dynamics::Inertia::from_com(0.5, Vector3::new(0.2, 0.0, 0.0), Matrix3::zeros());
        for body in [plate, point] {
            let p = taskspace_dynamics::inertia_parameters(&body);
            assert!(log_cholesky_from_parameters(&p).is_none(), "the test body must be on the edge");
            let back = parameters_from_log_cholesky(&log_cholesky_from_consistent(&p).unwrap());
            let size = p.iter().map(|x| x.abs()).fold(0.0, f64::max);
            assert!(p.iter().zip(&back).all(|(a, b)| (a - b).abs() <= 1e-6 * size), "{p:?} vs {back:?}");
            assert!(log_cholesky_from_parameters(&back).is_some());
        }
        // Outside the triangle inequality: no start.
        let mut bad = taskspace_dynamics::inertia_parameters(&plate);
        bad[9] *= 1.5;
        assert!(log_cholesky_from_consistent(&bad).is_none());
    }
}
