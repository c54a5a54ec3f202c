//! A law given the caller's dynamics terms (`StepInput::with_terms`: M, the bias forces, J, J̇q̇, x, and J̇ for
//! law 3) computes the torque it computes from its own model when the terms are its model's, uses them when they
//! differ, refuses what it cannot use, and checks them like every other input.

mod common;

use common::*;
use nalgebra::{DMatrix, Vector3};
use taskspace_controllers::{ControlError, DynamicsTerms, Gains, Law, PinvRate, StepInput, Task, TaskController};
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

impl Owned {
    fn view(&self) -> DynamicsTerms<'_> {
        DynamicsTerms { mass_matrix: &self.mass, bias: &self.bias, x: &self.x, jacobian: &self.jac, jdot_qdot: &self.jdot_v, jdot: Some(&self.jdot) }
    }
}

fn build(law: Law, model: &Model, task: &Task, gains: &Gains) -> Box<dyn TaskController + Send> {
    law.build(model.clone(), task.clone(), gains.clone()).unwrap()
}

fn assert_close(what: &str, a: &[f64], b: &[f64]) {
    let scale = 1.0 + b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(err <= 1e-10 * scale, "{what}: max difference {err:e} (scale {scale:e})\n {a:?}\n {b:?}");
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
fn terms_that_differ_from_the_model_are_the_ones_used() {
    let (model, task) = (sarcos(), Task::default());
    let s = &samples(&model, &task, 7, 1)[0];
    let input = StepInput::new(&s.q, &s.v, &s.x_d, &s.xdot_d, &s.xddot_d, 0.002);
    for law in Law::all().into_iter().filter(|l| *l != Law::VelInt) {
        let mut c = build(law, &model, &task, &Gains::default());
        let mut own = vec![0.0; 7];
        c.step(&input, &mut own).unwrap();
        // a heavier arm (M and the bias forces x 1.3): every law's torque follows it
        let mut heavier = terms_of(&model, &task, &s.q, &s.v);
        heavier.mass.iter_mut().chain(heavier.bias.iter_mut()).for_each(|x| *x *= 1.3);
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
