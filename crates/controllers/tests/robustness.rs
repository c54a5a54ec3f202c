//! Finite torques, never a NaN and never a panic: at and near the stretched-arm singularity, with a model whose
//! inertia matrix is singular (massless links) or indefinite (an inconsistent body, as identified base
//! parameters can give), and for arbitrary finite inputs.

mod common;

use common::*;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use proptest::prelude::*;
use taskspace_controllers::{Gains, Law, StepInput, StepReport, Task};
use taskspace_dynamics::{crba, Data, Inertia, Model};

/// Steps every law once (after a first step, so the stateful laws differentiate) and returns, per law, the
/// report and the largest torque; panics if a torque is not finite.
fn step_all(model: &Model, task: &Task, gains: &Gains, q: &[f64], v: &[f64], x_d: &[f64]) -> Vec<(Law, StepReport, f64)> {
    let m = task.dim();
    let (xdot_d, xddot_d) = (vec![0.3; m], vec![2.0; m]);
    Law::all()
        .into_iter()
        .map(|law| {
            let mut c = build(law, model, task, gains);
            let mut tau = vec![0.0; model.nv()];
            for _ in 0..2 {
                c.step(&StepInput::new(q, v, x_d, &xdot_d, &xddot_d, 0.002), &mut tau)
                    .unwrap_or_else(|e| panic!("{law}: {e}"));
                assert!(tau.iter().all(|t| t.is_finite()), "{law}: τ = {tau:?}");
            }
            (law, c.report(), tau.iter().fold(0.0, |a: f64, t| a.max(t.abs())))
        })
        .collect()
}

/// A reference 1 m away from the task position (and rotated for a pose), to make the singular direction matter.
fn far_reference(task: &Task, x: &[f64]) -> Vec<f64> {
    let mut x_d = vec![x[0] + 0.6, x[1] + 0.5, x[2] + 0.6];
    if task.dim() == 6 {
        x_d.extend_from_slice(&[0.0, 1.0, 0.0, 0.0]);
    }
    x_d
}

#[test]
fn finite_torques_at_and_near_the_stretched_arm_singularity() {
    // The default arm straight down (q = 0; its small offsets leave σ_min(J) = 8 mm) and slightly bent; the
    // Panda straight up (q = 0; joints 1, 3, 5, 7 aligned: exactly singular) and slightly bent.
    let sarcos_q: Vec<Vec<f64>> = [0.0, 1e-12, 1e-6, 1e-3, 0.05].iter().map(|&eb| vec![0.0, 0.0, 0.0, eb, 0.0, 0.0, 0.0]).collect();
    let panda_q: Vec<Vec<f64>> = [0.0, 1e-12, 1e-6, 1e-3, 0.05].iter().map(|&d| vec![0.0, 0.0, 0.0, -d, 0.0, d, 0.0]).collect();
    let cases = [
        ("sarcos position", sarcos(), Task::default(), Gains::default(), &sarcos_q),
        ("sarcos pose", sarcos(), Task::pose("hand"), Gains::default(), &sarcos_q),
        ("panda position", panda(), Task::position("panda_hand_tcp"), panda_gains(), &panda_q),
        ("panda pose", panda(), Task::pose("panda_hand_tcp"), panda_gains(), &panda_q),
    ];
    let mut exactly_singular = 0;
    for (name, model, task, gains, configurations) in cases {
        for q in configurations {
            for v in [vec![0.0; 7], vec![0.5, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5]] {
                let k = kinematics(&model, &task, q, &v);
                let sigma_min = k.jac.clone().svd(false, false).singular_values.min();
                exactly_singular += (sigma_min < 1e-9) as usize;
                for (law, report, max_tau) in step_all(&model, &task, &gains, q, &v, &far_reference(&task, &k.x)) {
                    // The reference is ~1 m away: the velocity laws demand ẋ_r = K_p e ≈ 100 m/s, which damped
                    // least squares turns into up to 1/(2λ) · 100 = 1000 rad/s. The bound catches a blow-up.
                    assert!(max_tau < 1e6, "{law} {name} {q:?}: |τ| = {max_tau:.3e}");
                    // σ_min below dls_sigma always engages the damping of J†; an exact singularity the ridge
                    // on the task-space inertia.
                    let regularised = match law {
                        Law::Khatib | Law::Dyn1 | Law::Dyn2 => sigma_min > 1e-9 || report.task_inertia_ridge > 0.0,
                        _ => sigma_min > Gains::default().regularization.dls_sigma || report.dls_damping > 0.0,
                    };
                    assert!(regularised, "{law} {name} {q:?} (σ_min {sigma_min:.1e}): not regularised: {report:?}");
                }
            }
        }
    }
    assert!(exactly_singular >= 4, "only {exactly_singular} exactly singular configurations");
}

/// The default arm with the bodies of `joints` made massless.
fn with_massless(joints: &[usize]) -> Model {
    joints.iter().fold(sarcos(), |m, &j| m.with_body_inertia(j, Inertia::ZERO).unwrap())
}

fn min_eigenvalue_of_m(model: &Model, q: &[f64]) -> f64 {
    SymmetricEigen::new(crba(model, &mut Data::new(model), q).unwrap().clone()).eigenvalues.min()
}

#[test]
fn finite_torques_with_massless_links() {
    let q = Gains::default().q_rest;
    let v = vec![0.3; 7];
    for (what, model) in [("massless wrist", with_massless(&[4, 5, 6])), ("all massless", with_massless(&[0, 1, 2, 3, 4, 5, 6]))] {
        assert!(min_eigenvalue_of_m(&model, &q).abs() < 1e-12, "{what}: M is singular");
        for task in [Task::default(), Task::pose("hand")] {
            let x_d = far_reference(&task, &kinematics(&model, &task, &q, &v).x);
            for (law, report, _) in step_all(&model, &task, &Gains::default(), &q, &v, &x_d) {
                if matches!(law, Law::Khatib | Law::Dyn1 | Law::Dyn2) {
                    assert!(report.inertia_ridge > 0.0, "{law} {what}: M was inverted without a ridge");
                }
            }
        }
    }
}

/// A hand with zero mass but a non-zero first moment of mass: an indefinite spatial inertia, as least-squares
/// identified base parameters can give (the paper's identified M was not positive definite everywhere).
fn inconsistent_model() -> Model {
    let body = Inertia { mass: 0.0, first_moment: Vector3::new(0.4, 0.3, 0.0), rotational: Matrix3::identity() * 1e-3 };
    sarcos().with_body_inertia_unchecked(6, body).unwrap()
}

#[test]
fn finite_torques_with_an_indefinite_inertia_matrix() {
    let model = inconsistent_model();
    let q = Gains::default().q_rest;
    assert!(min_eigenvalue_of_m(&model, &q) < -1e-3, "M is indefinite: {}", min_eigenvalue_of_m(&model, &q));
    for v in [vec![0.0; 7], vec![1.0; 7]] {
        for task in [Task::default(), Task::pose("hand")] {
            let x_d = far_reference(&task, &kinematics(&model, &task, &q, &v).x);
            for (law, report, _) in step_all(&model, &task, &Gains::default(), &q, &v, &x_d) {
                if matches!(law, Law::Khatib | Law::Dyn1 | Law::Dyn2) {
                    assert!(report.inertia_ridge > 1e-3, "{law}: ridge {} on an indefinite M", report.inertia_ridge);
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Arbitrary finite inputs (far outside the joint limits, fast, targets metres away) give finite torques.
    #[test]
    fn arbitrary_finite_inputs_give_finite_torques(
        q in prop::collection::vec(-10.0..10.0f64, 7),
        v in prop::collection::vec(-50.0..50.0f64, 7),
        x_d in prop::collection::vec(-3.0..3.0f64, 7),
        xdot_d in prop::collection::vec(-10.0..10.0f64, 6),
        xddot_d in prop::collection::vec(-100.0..100.0f64, 6),
        dt in 1e-5..0.1f64,
        pose in any::<bool>(),
    ) {
        let model = sarcos();
        let task = if pose { Task::pose("hand") } else { Task::default() };
        let (c, m) = (task.coordinates(), task.dim());
        for law in Law::all() {
            let mut ctrl = build(law, &model, &task, &Gains::default());
            let mut tau = vec![0.0; 7];
            for _ in 0..2 {
                ctrl.step(&StepInput::new(&q, &v, &x_d[..c], &xdot_d[..m], &xddot_d[..m], dt), &mut tau).unwrap();
                prop_assert!(tau.iter().all(|t| t.is_finite()), "{} gave {:?}", law, tau);
            }
        }
    }
}

/// A step that fails writes nothing: the caller's buffer keeps what it held (here the last torque applied), never
/// NaN or a half-written τ. A hand of 1e308 kg makes every law's dynamics overflow after its input checks passed.
#[test]
fn a_failed_step_leaves_the_torque_buffer_as_it_was() {
    let body = Inertia { mass: 1e308, first_moment: Vector3::new(1e307, 0.0, 0.0), rotational: Matrix3::identity() * 1e308 };
    let overflowing = sarcos().with_body_inertia_unchecked(6, body).unwrap();
    let q = Gains::default().q_rest;
    let v = vec![0.5; 7];
    let task = Task::default();
    let x_d = far_reference(&task, &kinematics(&sarcos(), &task, &q, &v).x);
    let previous = vec![7.0, -6.0, 5.0, -4.0, 3.0, -2.0, 1.0];
    for law in Law::all() {
        let mut c = build(law, &overflowing, &task, &Gains::default());
        let mut tau = previous.clone();
        let err = c.step(&StepInput::new(&q, &v, &x_d, &[0.3; 3], &[2.0; 3], 0.002), &mut tau);
        assert!(err.is_err(), "{law}: τ = {tau:?} from an overflowing model");
        assert_eq!(tau, previous, "{law}: the failed step wrote {tau:?}");
        // and bad input, rejected before any work
        let mut bad_q = q.clone();
        bad_q[2] = f64::NAN;
        assert!(c.step(&StepInput::new(&bad_q, &v, &x_d, &[0.3; 3], &[2.0; 3], 0.002), &mut tau).is_err());
        assert_eq!(tau, previous, "{law}: the rejected step wrote {tau:?}");
    }
}
