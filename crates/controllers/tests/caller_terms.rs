//! A law given the caller's dynamics terms (`StepInput::with_terms`: M, the bias forces, J, J̇q̇, x, and J̇ for
//! law 3) computes the torque it computes from its own model when the terms are its model's, uses them when they
//! differ, refuses what it cannot use, and checks them like every other input.

mod common;

use common::*;
use nalgebra::{DMatrix, Vector3};
use taskspace_controllers::{
    Constrained, ControlError, DynamicsTerms, Gains, Law, Limits, Metric, MetricLaw, Nominal, PinvRate, StepInput, Task, TaskController,
};
use taskspace_dynamics::{crba, frame_jacobian_time_variation, nle, point_jacobian_time_variation, Data, Model};

/// The terms of `model` for `task` at `(q, v)`, row-major, as a caller with its own copy of the model has them.
struct Owned {
    mass: Vec<f64>,
    bias: Vec<f64>,
    x: Vec<f64>,
    jac: Vec<f64>,
    jdot_v: Vec<f64>,
    jdot: Vec<f64>,
}

fn rows(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

fn terms_of(model: &Model, task: &Task, q: &[f64], v: &[f64]) -> Owned {
    let mut data = Data::new(model);
    let k = kinematics(model, task, q, v);
    let frame = model.frame_id(task.frame()).unwrap();
    let jdot = match task {
        Task::Position { offset, .. } => point_jacobian_time_variation(model, &mut data, q, v, frame, &Vector3::from(*offset)).unwrap().clone(),
        Task::Pose { .. } => frame_jacobian_time_variation(model, &mut data, q, v, frame).unwrap().clone(),
    };
    Owned {
        mass: rows(crba(model, &mut data, q).unwrap()),
        bias: nle(model, &mut data, q, v).unwrap().as_slice().to_vec(),
        x: k.x,
        jac: rows(&k.jac),
        jdot_v: k.jdot_v,
        jdot: rows(&jdot),
    }
}

/// The terms of a heavier arm than `model`: its M and bias forces x 1.3, the task kinematics as they are.
fn heavier_terms(model: &Model, task: &Task, q: &[f64], v: &[f64]) -> Owned {
    let mut terms = terms_of(model, task, q, v);
    terms.mass.iter_mut().chain(terms.bias.iter_mut()).for_each(|x| *x *= 1.3);
    terms
}

impl Owned {
    fn view(&self) -> DynamicsTerms<'_> {
        DynamicsTerms { mass_matrix: &self.mass, bias: &self.bias, x: &self.x, jacobian: &self.jac, jdot_qdot: &self.jdot_v, jdot: Some(&self.jdot) }
    }
}

fn build(law: Law, model: &Model, task: &Task, gains: &Gains) -> Box<dyn TaskController + Send> {
    law.build(model.clone(), task.clone(), gains.clone()).unwrap()
}

fn assert_close(what: &str, a: &[f64], b: &[f64]) {
    assert_within(what, a, b, 1e-10);
}

fn assert_within(what: &str, a: &[f64], b: &[f64], relative: f64) {
    let scale = 1.0 + b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(err <= relative * scale, "{what}: max difference {err:e} (scale {scale:e})\n {a:?}\n {b:?}");
}

#[test]
fn the_models_own_terms_give_the_models_torques_for_every_law_but_law_1() {
    let numerical = Gains { hsu_pinv_rate: PinvRate::Numerical, ..Gains::default() };
    for (name, model, task, gains) in cases() {
        let inputs = samples(&model, &task, 31, 12);
        let mut setups: Vec<(Law, Gains)> = Law::all().into_iter().filter(|l| *l != Law::VelInt).map(|l| (l, gains.clone())).collect();
        setups.push((Law::Hsu, Gains { q_rest: gains.q_rest.clone(), ..numerical.clone() }));
        for (law, g) in setups {
            // the same sequence of steps through both controllers: the stateful laws (2, 3 numerical) stay in step
            let (mut own, mut given) = (build(law, &model, &task, &g), build(law, &model, &task, &g));
            let (mut a, mut b) = (vec![0.0; model.nv()], vec![0.0; model.nv()]);
            for (k, s) in inputs.iter().enumerate() {
                let input = StepInput::new(&s.q, &s.v, &s.x_d, &s.xdot_d, &s.xddot_d, 0.002);
                let terms = terms_of(&model, &task, &s.q, &s.v);
                own.step(&input, &mut a).unwrap();
                given.step(&input.with_terms(terms.view()), &mut b).unwrap();
                assert_close(&format!("{name}, {law:?} ({:?}), step {k}", g.hsu_pinv_rate), &b, &a);
                assert_close(&format!("{name}, {law:?}: task error"), given.task_error(), own.task_error());
            }
        }
    }
}

#[test]
fn the_metric_law_and_the_constrained_laws_use_the_models_terms_like_their_model() {
    for (name, model, task, gains) in cases() {
        let inputs = samples(&model, &task, 37, 6);
        for metric in [Metric::InverseInertia, Metric::InverseInertiaSquared, Metric::Identity] {
            for nominal in [Nominal::Torque, Nominal::CompensatedTorque, Nominal::CompensatedAcceleration] {
                let new = || MetricLaw::new(model.clone(), task.clone(), gains.clone(), metric, nominal).unwrap();
                let (mut own, mut given) = (new(), new());
                let (mut a, mut b) = (vec![0.0; model.nv()], vec![0.0; model.nv()]);
                for (k, s) in inputs.iter().enumerate() {
                    let input = StepInput::new(&s.q, &s.v, &s.x_d, &s.xdot_d, &s.xddot_d, 0.002);
                    let terms = terms_of(&model, &task, &s.q, &s.v);
                    own.step(&input, &mut a).unwrap();
                    given.step(&input.with_terms(terms.view()), &mut b).unwrap();
                    assert_close(&format!("{name}, metric {metric:?}, {nominal:?}, step {k}"), &b, &a);
                }
            }
        }
        // limits tight enough that the QP decides some of the steps: its M and bias are the caller's too
        let mut tight = Limits::from_model(&model, 20.0);
        tight.torque.iter_mut().for_each(|t| *t *= 0.2);
        for law in [Law::Acc1, Law::Khatib, Law::Dyn2] {
            let new = || Constrained::new(law, model.clone(), task.clone(), gains.clone(), tight.clone()).unwrap();
            let (mut own, mut given) = (new(), new());
            let (mut a, mut b) = (vec![0.0; model.nv()], vec![0.0; model.nv()]);
            for (k, s) in inputs.iter().enumerate() {
                let input = StepInput::new(&s.q, &s.v, &s.x_d, &s.xdot_d, &s.xddot_d, 0.002);
                let terms = terms_of(&model, &task, &s.q, &s.v);
                let (r_own, r_given) = (own.step(&input, &mut a), given.step(&input.with_terms(terms.view()), &mut b));
                assert_eq!(r_own.is_ok(), r_given.is_ok(), "{name}, constrained {law:?}, step {k}: {r_own:?} vs {r_given:?}");
                assert_eq!(own.was_constrained(), given.was_constrained(), "{name}, constrained {law:?}, step {k}");
                if r_own.is_ok() {
                    // The QP's interior-point solution is exact to its stopping tolerance (qp.rs, 1e-7 on the
                    // gap and feasibility), not to round-off: the round-off between the two M's moves it within
                    // that (measured up to 2e-8 relative); checked at ten times the tolerance.
                    assert_within(&format!("{name}, constrained {law:?}, step {k}"), &b, &a, 1e-6);
                }
            }
        }
    }
}

#[test]
fn terms_that_differ_from_the_model_are_the_ones_used() {
    let (model, task) = (sarcos(), Task::default());
    let s = &samples(&model, &task, 7, 1)[0];
    let input = StepInput::new(&s.q, &s.v, &s.x_d, &s.xdot_d, &s.xddot_d, 0.002);
    for law in Law::all().into_iter().filter(|l| *l != Law::VelInt) {
        let mut c = build(law, &model, &task, &Gains::default());
        let mut own = vec![0.0; 7];
        c.step(&input, &mut own).unwrap();
        // a heavier arm: every law's torque follows it
        let heavier = heavier_terms(&model, &task, &s.q, &s.v);
        c.reset();
        let mut tau = vec![0.0; 7];
        c.step(&input.with_terms(heavier.view()), &mut tau).unwrap();
        let change = tau.iter().zip(&own).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(change > 1e-3, "{law:?} ignored the caller's M and bias (changed by {change:e})");
        // a task point 1 cm off: the task error follows the caller's x
        let mut moved = terms_of(&model, &task, &s.q, &s.v);
        moved.x[0] += 0.01;
        c.reset();
        c.step(&input.with_terms(moved.view()), &mut tau).unwrap();
        let want = s.x_d[0] - moved.x[0];
        assert!((c.task_error()[0] - want).abs() < 1e-12, "{law:?} did not take x from the terms");
    }
}

#[test]
fn the_metric_law_and_the_qp_follow_terms_that_differ_from_the_model() {
    let (model, task) = (sarcos(), Task::default());
    let s = &samples(&model, &task, 7, 1)[0];
    let input = StepInput::new(&s.q, &s.v, &s.x_d, &s.xdot_d, &s.xddot_d, 0.002);
    let heavier = heavier_terms(&model, &task, &s.q, &s.v);
    let change = |own: &[f64], given: &[f64]| own.iter().zip(given).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let (mut own, mut given) = (vec![0.0; 7], vec![0.0; 7]);
    for metric in [Metric::InverseInertia, Metric::InverseInertiaSquared, Metric::Identity] {
        for nominal in [Nominal::Torque, Nominal::CompensatedTorque, Nominal::CompensatedAcceleration] {
            let new = || MetricLaw::new(model.clone(), task.clone(), Gains::default(), metric, nominal).unwrap();
            new().step(&input, &mut own).unwrap();
            new().step(&input.with_terms(heavier.view()), &mut given).unwrap();
            let by = change(&own, &given);
            assert!(by > 1e-3, "metric {metric:?}, {nominal:?} ignored the caller's M and bias (changed by {by:e})");
        }
    }
    // with torque limits the QP decides: its M and bias are the caller's
    let mut tight = Limits::from_model(&model, 20.0);
    tight.torque.iter_mut().for_each(|t| *t *= 0.2);
    for law in [Law::Acc1, Law::Khatib, Law::Dyn2] {
        let new = || Constrained::new(law, model.clone(), task.clone(), Gains::default(), tight.clone()).unwrap();
        let mut bound = 0;
        for s in &samples(&model, &task, 37, 6) {
            let input = StepInput::new(&s.q, &s.v, &s.x_d, &s.xdot_d, &s.xddot_d, 0.002);
            let heavier = heavier_terms(&model, &task, &s.q, &s.v);
            let (mut a, mut b) = (new(), new());
            a.step(&input, &mut own).unwrap();
            b.step(&input.with_terms(heavier.view()), &mut given).unwrap();
            if a.was_constrained() && b.was_constrained() {
                bound += 1;
                let by = change(&own, &given);
                assert!(by > 1e-3, "constrained {law:?} ignored the caller's M and bias (changed by {by:e})");
            }
        }
        assert!(bound > 0, "constrained {law:?}: the limits bind at none of the states");
    }
}

#[test]
fn what_a_law_cannot_use_is_refused_and_bad_terms_are_named() {
    let (model, task) = (sarcos(), Task::default());
    let s = &samples(&model, &task, 9, 1)[0];
    let input = StepInput::new(&s.q, &s.v, &s.x_d, &s.xdot_d, &s.xddot_d, 0.002);
    let terms = terms_of(&model, &task, &s.q, &s.v);
    let mut tau = vec![7.0; 7];
    let mut vel_int = build(Law::VelInt, &model, &task, &Gains::default());
    let err = vel_int.step(&input.with_terms(terms.view()), &mut tau).unwrap_err();
    assert!(matches!(err, ControlError::TermsUnsupported { law: "vel-int", .. }), "{err}");
    assert!(err.to_string().contains("q_r"), "{err}");
    let mut hsu = build(Law::Hsu, &model, &task, &Gains::default());
    let without_jdot = DynamicsTerms { jdot: None, ..terms.view() };
    let err = hsu.step(&input.with_terms(without_jdot), &mut tau).unwrap_err();
    assert!(err.to_string().contains("terms.jdot"), "{err}");
    let mut khatib = build(Law::Khatib, &model, &task, &Gains::default());
    let short = DynamicsTerms { mass_matrix: &terms.mass[..48], ..terms.view() };
    let err = khatib.step(&input.with_terms(short), &mut tau).unwrap_err();
    assert!(matches!(err, ControlError::DimensionMismatch { what: "terms.mass_matrix", expected: 49, got: 48 }), "{err}");
    let mut nan = terms_of(&model, &task, &s.q, &s.v);
    nan.bias[3] = f64::NAN;
    let err = khatib.step(&input.with_terms(nan.view()), &mut tau).unwrap_err();
    assert!(matches!(err, ControlError::NonFinite { what: "terms.bias", index: 3, .. }), "{err}");
    let pose = Task::pose("hand");
    let mut pose_law = build(Law::Dyn1, &model, &pose, &Gains::default());
    let sp = &samples(&model, &pose, 9, 1)[0];
    let mut zero_q = terms_of(&model, &pose, &sp.q, &sp.v);
    zero_q.x[3..7].fill(0.0);
    let pose_input = StepInput::new(&sp.q, &sp.v, &sp.x_d, &sp.xdot_d, &sp.xddot_d, 0.002);
    let err = pose_law.step(&pose_input.with_terms(zero_q.view()), &mut tau).unwrap_err();
    assert!(matches!(err, ControlError::ZeroQuaternion { what: "terms.x" }), "{err}");
    assert!(tau.iter().all(|&t| t == 7.0), "a refused step wrote the torque");
}
