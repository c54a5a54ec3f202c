//! The exact-model identities of controllers.md: with the controller's model equal to the plant,
//! laws 3, 4, 6, 7, 8 give `ẍ = ẍ_r` (so `ë + K_d ė + K_p e = 0`), law 5 gives exactly the interference term of
//! (42), and the null-space terms of laws 3, 4, 6, 7, 8 produce no task acceleration.

mod common;

use common::*;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taskspace_controllers::{
    DampedPinv, Gains, InertiaWeightedPinv, Law, PinvRate, Regularization, StepInput, Task, TaskController,
};
use taskspace_dynamics::{crba, minverse, Data, Model};

const STATES: usize = 150;
const TOL: f64 = 1e-9;

/// `ẍ_r = ẍ_d + K_d ė + K_p e`, computed here from the dynamics library's kinematics.
fn reference_acceleration(task: &Task, gains: &Gains, k: &Kin, x_d: &[f64], xdot_d: &[f64], xddot_d: &[f64]) -> Vec<f64> {
    let e = task_error(task, x_d, &k.x);
    (0..task.dim())
        .map(|i| {
            let (kp, kd) = if i < 3 { (gains.kp, gains.kd) } else { (gains.kp_orientation, gains.kd_orientation) };
            xddot_d[i] + kd * (xdot_d[i] - k.xdot[i]) + kp * e[i]
        })
        .collect()
}

/// Steps a fresh controller once at the sample; returns τ and whether no regularisation was active.
fn torque(c: &mut dyn TaskController, s: &Sample) -> (Vec<f64>, bool) {
    let mut tau = vec![0.0; s.q.len()];
    c.reset();
    c.step(&StepInput::new(&s.q, &s.v, &s.x_d, &s.xdot_d, &s.xddot_d, 0.002), &mut tau).unwrap();
    (tau, c.report().is_exact())
}

/// Runs `check` on every sample where the law used the exact `J†` / `J̄`, and asserts that most samples were.
fn for_exact_samples(law: Law, gains: &Gains, mut check: impl FnMut(&str, &Model, &Task, &Gains, &Sample, &[f64])) {
    for (seed, (name, model, task, base)) in cases().into_iter().enumerate() {
        let gains = Gains { q_rest: base.q_rest.clone(), ..gains.clone() };
        let mut c = build(law, &model, &task, &gains);
        let mut exact = 0;
        for s in samples(&model, &task, seed as u64, STATES) {
            let (tau, is_exact) = torque(c.as_mut(), &s);
            assert!(tau.iter().all(|t| t.is_finite()));
            if is_exact {
                exact += 1;
                check(name, &model, &task, &gains, &s, &tau);
            }
        }
        // About 40 % of uniformly random Panda poses are within σ_min(J) < 0.1 σ̄ (6 cm for the Panda) of a
        // wrist singularity, where the damped least squares is rightly active; the default arm is almost never
        // damped.
        assert!(exact >= STATES * 55 / 100, "{law} {name}: only {exact} of {STATES} states without regularisation");
    }
}

#[test]
fn laws_3_4_6_7_8_give_the_reference_task_acceleration() {
    let hsu_numerical = Gains { hsu_pinv_rate: PinvRate::Numerical, ..Gains::default() };
    for (law, gains) in [
        (Law::Hsu, Gains::default()),
        (Law::Hsu, hsu_numerical),
        (Law::Acc1, Gains::default()),
        (Law::Khatib, Gains::default()),
        (Law::Dyn1, Gains::default()),
        (Law::Dyn2, Gains::default()),
    ] {
        let mut worst = 0.0_f64;
        for_exact_samples(law, &gains, |name, model, task, g, s, tau| {
            let xdd_r = reference_acceleration(task, g, &s.kin, &s.x_d, &s.xdot_d, &s.xddot_d);
            let xdd = task_acceleration(model, task, &s.q, &s.v, tau);
            let err = max_abs_diff(&xdd, &xdd_r);
            worst = worst.max(err);
            assert!(err < TOL, "{law} {name}: ẍ - ẍ_r = {err:e}");
        });
        eprintln!("{law}: max |ẍ - ẍ_r| = {worst:.2e}");
    }
}

/// `J† = Jᵀ (J Jᵀ)⁻¹` and `N = I - J†J`, by nalgebra.
fn exact_projector(jac: &DMatrix<f64>) -> DMatrix<f64> {
    let pinv = jac.transpose() * (jac * jac.transpose()).try_inverse().unwrap();
    DMatrix::identity(jac.ncols(), jac.ncols()) - pinv * jac
}

#[test]
fn law_5_gives_exactly_the_interference_term_of_eq_42() {
    let gains = Gains::default();
    for_exact_samples(Law::Acc2, &gains, |name, model, task, g, s, tau| {
        let xdd_r = reference_acceleration(task, g, &s.kin, &s.x_d, &s.xdot_d, &s.xddot_d);
        let xdd = task_acceleration(model, task, &s.q, &s.v, tau);
        // ẍ - ẍ_r = J M⁻¹ N ξ₂, ξ₂ = -K_qd q̇ - α K_w (q - q_rest)
        let xi = DVector::from_fn(s.q.len(), |i, _| -g.kqd[i] * s.v[i] - g.alpha * g.kw[i] * (s.q[i] - g.q_rest[i]));
        let minv = minverse(model, &mut Data::new(model), &s.q).unwrap().clone();
        let term = &s.kin.jac * minv * exact_projector(&s.kin.jac) * xi;
        let diff: Vec<f64> = (0..task.dim()).map(|i| xdd[i] - xdd_r[i]).collect();
        let err = max_abs_diff(&diff, term.as_slice());
        assert!(err < TOL, "acc2 {name}: ẍ - ẍ_r - J M⁻¹ N ξ₂ = {err:e}");
        assert!(term.norm() > 1e-6, "the interference term is not trivially zero");
    });
}

/// Null-space gains that differ from the defaults in every respect.
fn other_null_space_gains(rng: &mut impl Rng, q_rest: &[f64]) -> Gains {
    Gains {
        kqd: (0..7).map(|_| rng.gen_range(0.0..10.0)).collect(),
        alpha: rng.gen_range(0.0..50.0),
        kw: (0..7).map(|_| rng.gen_range(0.0..3.0)).collect(),
        q_rest: q_rest.iter().map(|r| r + rng.gen_range(-1.0..1.0)).collect(),
        kn: (0..7).map(|_| rng.gen_range(0.0..30.0)).collect(),
        ..Gains::default()
    }
}

#[test]
fn null_space_terms_of_laws_3_4_6_7_8_produce_no_task_acceleration() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for law in [Law::Hsu, Law::Acc1, Law::Khatib, Law::Dyn1, Law::Dyn2] {
        for (seed, (name, model, task, gains)) in cases().into_iter().enumerate() {
            let mut reference = build(law, &model, &task, &gains);
            let mut compared = 0;
            for s in samples(&model, &task, 10 + seed as u64, STATES) {
                let other = other_null_space_gains(&mut rng, &gains.q_rest);
                let mut c = build(law, &model, &task, &other);
                let (tau_a, exact_a) = torque(reference.as_mut(), &s);
                let (tau_b, exact_b) = torque(c.as_mut(), &s);
                if !(exact_a && exact_b) {
                    continue;
                }
                compared += 1;
                assert!(max_abs_diff(&tau_a, &tau_b) > 1e-6, "{law} {name}: the null-space torque did not change");
                let (a, b) = (task_acceleration(&model, &task, &s.q, &s.v, &tau_a), task_acceleration(&model, &task, &s.q, &s.v, &tau_b));
                let err = max_abs_diff(&a, &b);
                assert!(err < TOL, "{law} {name}: null-space gains changed ẍ by {err:e}");
            }
            assert!(compared >= STATES * 6 / 10, "{law} {name}: only {compared} comparisons");
        }
    }
}

#[test]
fn the_projectors_annihilate_the_task() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let reg = Regularization::default();
    for (name, model, task, _) in cases() {
        let (m, n) = (task.dim(), model.nv());
        let mut pinv = DampedPinv::new(m, n);
        let mut jbar = InertiaWeightedPinv::new(m, n);
        let mut data = Data::new(&model);
        for s in samples(&model, &task, 3, STATES) {
            let jac = &s.kin.jac;
            let z: Vec<f64> = (0..n).map(|_| rng.gen_range(-10.0..10.0)).collect();
            let mut out = vec![0.0; n];
            // J N = 0 (laws 3, 4)
            if pinv.factor(jac, &reg).unwrap() == 0.0 {
                pinv.project(jac, &z, &mut out);
                let jn = jac * DVector::from_column_slice(&out);
                assert!(jn.amax() < TOL, "{name}: J N z = {:e}", jn.amax());
            }
            // J M⁻¹ (I - Jᵀ J̄ᵀ) = 0 (laws 6-8)
            let mass = crba(&model, &mut data, &s.q).unwrap().clone();
            if jbar.factor(&mass, jac, &reg).unwrap() == (0.0, 0.0) {
                jbar.project_torque(jac, &z, &mut out);
                let minv = minverse(&model, &mut data, &s.q).unwrap();
                let a = jac * minv * DVector::from_column_slice(&out);
                assert!(a.amax() < TOL, "{name}: J M⁻¹ (I - Jᵀ J̄ᵀ) z = {:e}", a.amax());
            }
        }
    }
}
