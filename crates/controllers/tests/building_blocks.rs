//! The shared pieces against independent computations: the regularised Cholesky factor, damped least squares
//! and `J̇†`, the inertia-weighted pseudoinverse, the orientation error, the posture cost.

mod common;

use common::*;
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taskspace_controllers::{
    floored_eigenvalue, orientation_error, posture_cost_and_gradient, posture_gradient_rate, DampedPinv, Damping,
    InertiaWeightedPinv, Regularization, SpdFactor, SpectralFloor,
};
use taskspace_dynamics::{crba, point_jacobian, Data};

fn random_spd(k: usize, min_eig: f64, rng: &mut impl Rng) -> DMatrix<f64> {
    let b = DMatrix::from_fn(k, k, |_, _| rng.gen_range(-1.0..1.0));
    &b * b.transpose() + DMatrix::identity(k, k) * min_eig
}

fn solve(f: &SpdFactor, b: &DVector<f64>) -> DVector<f64> {
    let mut x = b.clone();
    f.solve_in_place(x.as_mut_slice());
    x
}

#[test]
fn a_well_conditioned_matrix_is_factorised_exactly() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for k in [1, 3, 6, 7] {
        let a = random_spd(k, 0.1, &mut rng);
        let mut f = SpdFactor::new(k);
        assert_eq!(f.factor_damped(&a, a.trace() / k as f64, 1e-3, 1.0, "A").unwrap(), 0.0);
        assert_eq!(f.damping(), Damping::Exact);
        let b = DVector::from_fn(k, |_, _| rng.gen_range(-1.0..1.0));
        let x = solve(&f, &b);
        assert!((&a * &x - &b).amax() < 1e-12);
    }
}

#[test]
fn a_nearly_singular_matrix_gets_the_continuous_ridge() {
    // A = c diag(1, s) with the scale tr(A)/2 = c (1 + s)/2: 1/tr(A⁻¹) = c s / (1 + s),
    // ridge = max_ridge · scale · (1 - that / (threshold · scale)), and max_ridge · scale at s = 0 (continuous).
    let (threshold, max_ridge) = (1e-2, 1e-1);
    let mut f = SpdFactor::new(2);
    for c in [1.0, 1e-4, 1e3] {
        let mut previous = 0.0;
        for s in [5e-2, 2e-2, 1e-2, 5e-3, 1e-3, 1e-6, 1e-12, 0.0] {
            let a = DMatrix::from_diagonal(&DVector::from_vec(vec![c, c * s]));
            let ridge = f.factor_damped(&a, c * (1.0 + s) / 2.0, threshold, max_ridge, "A").unwrap();
            let mean = c * (1.0 + s) / 2.0;
            let est = c * s / (1.0 + s);
            let expected = if est >= threshold * mean { 0.0 } else { max_ridge * mean * (1.0 - est / (threshold * mean)) };
            assert!((ridge - expected).abs() < 1e-12 * c, "c = {c}, s = {s}: ridge {ridge}, expected {expected}");
            assert!(ridge >= previous, "the ridge grows as A becomes singular");
            previous = ridge;
            let b = DVector::from_vec(vec![1.0, 1.0]);
            let shifted = &a + DMatrix::identity(2, 2) * ridge;
            assert!((&shifted * solve(&f, &b) - &b).amax() < 1e-9 * shifted.amax().max(1.0) * (1.0 / c).max(1.0));
        }
        assert_eq!(f.damping(), Damping::Saturated, "singular: the limit of the schedule");
    }
}

#[test]
fn a_matrix_that_is_not_positive_semidefinite_gets_the_last_resort_shift() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for k in [3, 7] {
        for negative in [-1e-4, -0.1, -10.0] {
            let mut a = random_spd(k, 0.01, &mut rng);
            let lambda_min = a.symmetric_eigenvalues().min();
            a -= DMatrix::identity(k, k) * (lambda_min - negative); // now λ_min = negative
            let mut f = SpdFactor::new(k);
            let ridge = f.factor_damped(&a, 1.0, 1e-3, 1e-4, "A").unwrap();
            let shifted = &a + DMatrix::identity(k, k) * ridge;
            assert!(shifted.symmetric_eigenvalues().min() > 0.0, "k = {k}, λ_min {negative}: ridge {ridge}");
            let b = DVector::from_fn(k, |_, _| rng.gen_range(-1.0..1.0));
            assert!((&shifted * solve(&f, &b) - &b).amax() < 1e-9 * shifted.amax());
        }
    }
    // a matrix of zeros, and one that is not finite
    let mut f = SpdFactor::new(3);
    assert!(f.factor_damped(&DMatrix::zeros(3, 3), 0.0, 1e-3, 1e-2, "A").unwrap() > 0.0);
    assert_eq!(f.damping(), Damping::LastResort);
    assert!(f.factor_damped(&DMatrix::from_element(3, 3, f64::NAN), f64::NAN, 1e-3, 1e-2, "A").is_err());
}

#[test]
fn the_spectral_floor_raises_only_the_eigenvalues_below_the_threshold() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for k in [1, 2, 3, 7] {
        let mut floor = SpectralFloor::new(k);
        for shift in [0.5, 0.0, -0.05, -3.0] {
            let a = random_spd(k, 0.0, &mut rng) + DMatrix::identity(k, k) * shift;
            let exact = a.clone().symmetric_eigen();
            let (t, phi) = (0.2, 0.05);
            let raise = floor.apply(&a, t, phi);
            // the eigen-decomposition: the eigenvalues to round-off
            let mut mine: Vec<f64> = floor.eigenvalues().collect();
            let mut theirs: Vec<f64> = exact.eigenvalues.iter().copied().collect();
            mine.sort_by(f64::total_cmp);
            theirs.sort_by(f64::total_cmp);
            assert!(max_abs_diff(&mine, &theirs) < 1e-12 * a.amax(), "k = {k}: {mine:?} vs {theirs:?}");
            // M_λ = V f(Λ) Vᵀ
            let f = exact.eigenvalues.map(|l| floored_eigenvalue(l, t, phi));
            let expected = &exact.eigenvectors * DMatrix::from_diagonal(&f) * exact.eigenvectors.transpose();
            assert!((floor.floored() - &expected).amax() < 1e-12 * a.amax().max(1.0), "k = {k}, shift {shift}");
            let largest = exact.eigenvalues.iter().map(|&l| floored_eigenvalue(l, t, phi) - l).fold(0.0, f64::max);
            assert!((raise - largest).abs() < 1e-12 * a.amax().max(1.0));
            if theirs[0] >= t {
                assert_eq!(raise, 0.0);
                assert_eq!(floor.floored(), &a, "nothing below the threshold: M itself");
            }
            assert!(floor.floored().symmetric_eigenvalues().min() > phi * (1.0 - 1e-9));
        }
    }
    // f is continuous with its slope at the threshold, increasing, and tends to the floor
    let (t, phi, h) = (1e-3, 2e-4, 1e-9);
    assert!((floored_eigenvalue(t - h, t, phi) - (t - h)).abs() < 1e-15);
    assert!(((floored_eigenvalue(t - h, t, phi) - floored_eigenvalue(t - 2.0 * h, t, phi)) / h - 1.0).abs() < 1e-5);
    assert!((floored_eigenvalue(-1.0, t, phi) - phi).abs() < 1e-15);
    let samples: Vec<f64> = (0..100).map(|i| floored_eigenvalue(-2e-3 + 4e-5 * i as f64, t, phi)).collect();
    assert!(samples.windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn damped_least_squares_is_the_pseudoinverse_away_from_singularities() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for (_, model, task, _) in cases() {
        let (m, n) = (task.dim(), model.nv());
        let mut pinv = DampedPinv::new(m, n);
        let mut checked = 0;
        for _ in 0..30 {
            let (q, v) = random_state(&model, &mut rng);
            let jac = kinematics(&model, &task, &q, &v).jac;
            if pinv.factor(&jac, &Regularization::default()).unwrap() > 0.0 {
                continue;
            }
            checked += 1;
            let exact = jac.clone().pseudo_inverse(1e-12).unwrap();
            let mut matrix = DMatrix::zeros(n, m);
            pinv.matrix_into(&jac, &mut matrix);
            assert!((&matrix - &exact).amax() < 1e-10);
            let b: Vec<f64> = (0..m).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let mut out = vec![0.0; n];
            pinv.apply(&jac, &b, &mut out);
            assert!((DVector::from_vec(out.clone()) - &exact * DVector::from_vec(b)).amax() < 1e-10);
            let w: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
            pinv.project(&jac, &w, &mut out);
            let nw = (DMatrix::identity(n, n) - &exact * &jac) * DVector::from_vec(w);
            assert!((DVector::from_vec(out) - nw).amax() < 1e-10);
        }
        assert!(checked > 15);
    }
}

#[test]
fn the_analytic_pinv_rate_is_the_derivative_of_the_damped_pinv() {
    // d/dt J†(q(t)) along q̇, by central differences of the damped J† at q ± h q̇, with the damping λ²(q) of each
    // (the schedule), inside and outside the damped region: with the default thresholds, where the damping
    // follows the schedule, and where J Jᵀ is far from its threshold (λ² saturated: dls_sigma = 10).
    let model = sarcos();
    let frame = model.frame_id("hand").unwrap();
    let mut data = Data::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let scheduled = Regularization { dls_sigma: 0.9, dls_lambda: 0.5, ..Regularization::default() };
    let saturated = Regularization { dls_sigma: 10.0, ..Regularization::default() };
    let mut damped_states = 0;
    for reg in [Regularization::default(), scheduled, saturated] {
        for _ in 0..10 {
            let (q, v) = random_state(&model, &mut rng);
            let k = kinematics(&model, &taskspace_controllers::Task::default(), &q, &v);
            let jdot = taskspace_dynamics::point_jacobian_time_variation(&model, &mut data, &q, &v, frame, &Vector3::zeros()).unwrap().clone();
            let mut pinv = DampedPinv::new(3, 7);
            let lambda2 = pinv.factor(&k.jac, &reg).unwrap();
            damped_states += (lambda2 > 0.0) as usize;
            let u: Vec<f64> = (0..3).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let mut rate = vec![0.0; 7];
            pinv.rate_apply(&k.jac, &jdot, &u, &mut rate);
            let mut damped = |dq: f64| {
                let qq: Vec<f64> = q.iter().zip(&v).map(|(a, b)| a + dq * b).collect();
                let j = point_jacobian(&model, &mut data, &qq, frame, &Vector3::zeros()).unwrap().clone();
                let mut p = DampedPinv::new(3, 7);
                p.factor(&j, &reg).unwrap();
                let mut matrix = DMatrix::zeros(7, 3);
                p.matrix_into(&j, &mut matrix);
                matrix
            };
            let h = 1e-6;
            let fd = (damped(h) - damped(-h)) / (2.0 * h) * DVector::from_vec(u);
            let err = (DVector::from_vec(rate) - &fd).amax();
            assert!(err < 1e-6 * fd.amax().max(1.0), "λ² = {lambda2}: J̇† u off by {err:e} (|J̇† u| {:.3e})", fd.amax());
        }
    }
    assert!(damped_states >= 15, "only {damped_states} damped states");
}

#[test]
fn the_inertia_weighted_pinv_matches_its_definition() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for (_, model, task, _) in cases() {
        let (m, n) = (task.dim(), model.nv());
        let mut jbar = InertiaWeightedPinv::new(m, n);
        let mut data = Data::new(&model);
        for _ in 0..20 {
            let (q, v) = random_state(&model, &mut rng);
            let jac = kinematics(&model, &task, &q, &v).jac;
            let mass = crba(&model, &mut data, &q).unwrap().clone();
            if jbar.factor(&mass, &jac, &Regularization::default()).unwrap() != (0.0, 0.0) {
                continue;
            }
            assert_eq!(jbar.ridges(), (0.0, 0.0));
            let minv = mass.clone().try_inverse().unwrap();
            let lambda = (&jac * &minv * jac.transpose()).try_inverse().unwrap(); // M̄ (44)
            let a: Vec<f64> = (0..m).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let mut f = a.clone();
            jbar.task_force_in_place(&mut f);
            assert!((DVector::from_vec(f) - &lambda * DVector::from_vec(a)).amax() < 1e-8 * lambda.amax());
            let z: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let mut out = vec![0.0; m];
            jbar.task_acceleration(&z, &mut out);
            assert!((DVector::from_vec(out) - &jac * &minv * DVector::from_vec(z.clone())).amax() < 1e-9);
            // (I - Jᵀ J̄ᵀ) z with J̄ = M⁻¹ Jᵀ M̄ (54)
            let jbar_t = (&minv * jac.transpose() * &lambda).transpose();
            let projected = (DMatrix::identity(n, n) - jac.transpose() * jbar_t) * DVector::from_vec(z.clone());
            let mut out = vec![0.0; n];
            jbar.project_torque(&jac, &z, &mut out);
            assert!((DVector::from_vec(out) - projected).amax() < 1e-8);
        }
    }
}

#[test]
fn the_orientation_error_is_half_the_rotation_from_actual_to_desired() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for _ in 0..50 {
        let actual = UnitQuaternion::from_scaled_axis(Vector3::new(rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0)));
        let theta = Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)) * 1e-4;
        let desired = UnitQuaternion::from_scaled_axis(theta) * actual; // rotated by θ in world axes
        let e = orientation_error(&desired, &actual);
        assert!((e - theta / 2.0).amax() < 1e-10, "e = {e:?}, θ/2 = {:?}", theta / 2.0);
        // q and -q are one rotation
        let flipped = UnitQuaternion::new_unchecked(-desired.into_inner());
        assert!((orientation_error(&flipped, &actual) - e).amax() < 1e-15);
        assert!(orientation_error(&actual, &actual).amax() < 1e-15);
        // large errors: the vector part of Q_d Q⁻¹, of norm sin(angle / 2)
        let big = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 2.5)) * actual;
        assert!((orientation_error(&big, &actual) - Vector3::new(0.0, 0.0, 1.25_f64.sin())).amax() < 1e-12);
    }
}

#[test]
fn the_posture_cost_of_eq_9() {
    let (q, rest, kw) = ([1.0, 2.0, 3.0], [0.5, 2.0, 4.0], [2.0, 1.0, 0.5]);
    let mut grad = [0.0; 3];
    let cost = posture_cost_and_gradient(&q, &rest, &kw, &mut grad);
    assert_eq!(cost, 0.5 * (2.0 * 0.25 + 0.0 + 0.5 * 1.0));
    assert_eq!(grad, [1.0, 0.0, -0.5]);
    let mut rate = [0.0; 3];
    posture_gradient_rate(&[1.0, -1.0, 2.0], &kw, &mut rate);
    assert_eq!(rate, [2.0, -1.0, 1.0]);
}
