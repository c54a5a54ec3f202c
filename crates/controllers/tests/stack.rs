//! The task stack and the metric law (`stack/`): strict priorities (a lower task never changes a higher task's
//! acceleration, damped or not), the one-task stacks and the Gauss-principle metrics reproduce the paper's laws
//! to round-off, and bad input gives a clear error.

mod common;

use common::*;
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use taskspace_controllers::{
    ControlError, Gains, Law, Metric, MetricLaw, Nominal, Regularization, StackInput, StackLevel, StackTask, StepInput,
    Task, TaskReference, TaskStack,
};
use taskspace_dynamics::{crba, forward_dynamics, nle, Data, Model};

const STATES: usize = 25;

fn frame(task: &Task) -> String {
    task.frame().to_string()
}

/// The position task of `task`'s frame (and offset).
fn position_of(task: &Task) -> Task {
    match task {
        Task::Position { .. } => task.clone(),
        Task::Pose { frame } => Task::position(frame.clone()),
    }
}

/// Hand position over hand orientation over posture, with the paper's gains.
fn three_tasks(task: &Task, gains: &Gains) -> Vec<StackTask> {
    vec![
        StackTask::from_task(&position_of(task), gains),
        StackTask::Orientation { frame: frame(task), kp: gains.kp_orientation, kd: gains.kd_orientation },
        StackTask::paper_posture(gains),
    ]
}

/// The references of [`three_tasks`]: the sample's position, an orientation 0.3 rad off the current one, rest.
fn references<'a>(s: &'a Sample, quat: &'a [f64], zeros: &'a [f64], q_rest: &'a [f64]) -> [TaskReference<'a>; 3] {
    [
        TaskReference::Frame { x_d: &s.x_d[..3], xdot_d: &s.xdot_d[..3], xddot_d: &s.xddot_d[..3] },
        TaskReference::Frame { x_d: quat, xdot_d: &zeros[..3], xddot_d: &zeros[..3] },
        TaskReference::Posture { q_d: q_rest, qdot_d: zeros, qddot_d: zeros },
    ]
}

fn step(stack: &mut TaskStack, s: &Sample, refs: &[TaskReference<'_>], preference: Option<&[f64]>) -> Vec<f64> {
    let mut tau = vec![0.0; s.q.len()];
    stack.step(&StackInput { q: &s.q, qdot: &s.v, references: refs, preference }, &mut tau).unwrap();
    tau
}

/// The joint acceleration `tau` causes on the exact model (independent of the stack's internals).
fn accel(model: &Model, s: &Sample, tau: &[f64]) -> DVector<f64> {
    forward_dynamics(model, &mut Data::new(model), &s.q, &s.v, tau).unwrap().clone()
}

/// J₁ (q̈ of the stack [1, 2, 3] - q̈ of the stack [1]) = 0 and J₂ (q̈[1, 2, 3] - q̈[1, 2]) = 0, at both levels, with
/// the default regularisation and with every task damped (dls_sigma and the task-inertia threshold far above
/// the arm's): the lower tasks' damped corrections stay in the exact null space of the higher ones.
#[test]
fn a_lower_task_never_moves_a_higher_task() {
    let heavy = Regularization { dls_sigma: 2.0, task_inertia_threshold: 100.0, ..Regularization::default() };
    let mut worst = [0.0_f64; 2];
    for (seed, (name, model, task, gains)) in cases().into_iter().enumerate() {
        let n = model.nv();
        let zeros = vec![0.0; n];
        let tasks = three_tasks(&task, &gains);
        let position_task = position_of(&task);
        for level in [StackLevel::Acceleration, StackLevel::Torque] {
            for (damped, reg) in [(false, Regularization::default()), (true, heavy.clone())] {
                let mut stacks: Vec<TaskStack> =
                    (1..=3).map(|k| TaskStack::new(model.clone(), tasks[..k].to_vec(), level, reg.clone()).unwrap()).collect();
                let mut lower_damped = 0;
                for s in samples(&model, &task, seed as u64, STATES) {
                    let hand = kinematics(&model, &Task::pose(frame(&task)), &s.q, &s.v);
                    let r = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(hand.x[3], hand.x[4], hand.x[5], hand.x[6]));
                    let rd = nalgebra::UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(0.3, -0.2, 0.1)) * r;
                    let quat = [rd.w, rd.i, rd.j, rd.k];
                    let refs = references(&s, &quat, &zeros, &gains.q_rest);
                    let qdd: Vec<DVector<f64>> =
                        stacks.iter_mut().enumerate().map(|(k, st)| accel(&model, &s, &step(st, &s, &refs[..=k], None))).collect();
                    let report = stacks[2].resolutions().to_vec();
                    if damped {
                        assert!(report[0].damping > 0.0, "{name} {level:?}: the heavy regularisation damps task 1");
                    } else if report[0].damping > 0.0 {
                        continue; // near a singularity of the hand position: not the claim
                    }
                    lower_damped += usize::from(report[1].damping > 0.0);
                    assert_eq!(report[0].rank, 3, "{name}: the position task uses 3 directions");
                    assert_eq!(report[2].freedom_left, 0, "{name}: the posture task takes the rest");
                    let j1 = kinematics(&model, &position_task, &s.q, &s.v).jac;
                    let j2 = kinematics(&model, &Task::pose(frame(&task)), &s.q, &s.v).jac.rows(3, 3).into_owned();
                    let scale = qdd[0].amax().max(1.0);
                    let e1 = (&j1 * (&qdd[2] - &qdd[0])).amax() / scale;
                    let e2 = (&j2 * (&qdd[2] - &qdd[1])).amax() / scale;
                    worst[0] = worst[0].max(e1);
                    worst[1] = worst[1].max(e2);
                    assert!(e1 < 1e-10, "{name} {level:?} damped={damped}: J₁ Δq̈ = {e1:e}");
                    assert!(e2 < 1e-10, "{name} {level:?} damped={damped}: J₂ Δq̈ = {e2:e}");
                    assert!((&qdd[2] - &qdd[0]).amax() > 1e-6, "the lower tasks do something");
                }
                if damped {
                    assert!(lower_damped > STATES / 2, "{name} {level:?}: task 2 damped in {lower_damped} states");
                }
            }
        }
    }
    eprintln!("max |J₁ Δq̈| / |q̈| = {:.1e}, max |J₂ Δq̈| / |q̈| = {:.1e}", worst[0], worst[1]);
}

/// The paper's law `law` and a stack (or metric law) at the same sample: max |Δτ| / max(|τ|, 1).
fn relative(a: &[f64], b: &[f64]) -> f64 {
    max_abs_diff(a, b) / b.iter().fold(1.0_f64, |m, x| m.max(x.abs()))
}

fn law_torque(law: Law, model: &Model, task: &Task, gains: &Gains, s: &Sample) -> Option<Vec<f64>> {
    let mut c = build(law, model, task, gains);
    let mut tau = vec![0.0; s.q.len()];
    c.step(&StepInput::new(&s.q, &s.v, &s.x_d, &s.xdot_d, &s.xddot_d, 0.002), &mut tau).unwrap();
    c.report().is_exact().then_some(tau)
}

/// `-K_qd q̇ - α ∇g` (the paper's null-space term) and `C + g`.
fn null_term(gains: &Gains, s: &Sample) -> DVector<f64> {
    DVector::from_fn(s.q.len(), |i, _| -gains.kqd[i] * s.v[i] - gains.alpha * gains.kw[i] * (s.q[i] - gains.q_rest[i]))
}

#[test]
fn one_task_stacks_are_the_paper_laws() {
    let mut worst = [0.0_f64; 4];
    for (seed, (name, model, task, gains)) in cases().into_iter().enumerate() {
        let n = model.nv();
        let zeros = vec![0.0; n];
        let frame_task = StackTask::from_task(&task, &gains);
        let with_posture = vec![frame_task.clone(), StackTask::paper_posture(&gains)];
        let reg = gains.regularization.clone();
        let mut acc = TaskStack::new(model.clone(), with_posture.clone(), StackLevel::Acceleration, reg.clone()).unwrap();
        let mut torque = TaskStack::new(model.clone(), with_posture, StackLevel::Torque, reg.clone()).unwrap();
        let mut single = TaskStack::new(model.clone(), vec![frame_task], StackLevel::Torque, reg).unwrap();
        let mut compared = 0;
        for s in samples(&model, &task, 100 + seed as u64, STATES) {
            let frame_ref = TaskReference::Frame { x_d: &s.x_d, xdot_d: &s.xdot_d, xddot_d: &s.xddot_d };
            let refs = [frame_ref, TaskReference::Posture { q_d: &gains.q_rest, qdot_d: &zeros, qddot_d: &zeros }];
            let tau_null = null_term(&gains, &s);
            let bias = nle(&model, &mut Data::new(&model), &s.q, &s.v).unwrap().clone();
            let compensated = &bias + &tau_null;
            let cases = [
                (Law::Acc1, step(&mut acc, &s, &refs, None)),
                (Law::Dyn2, step(&mut torque, &s, &refs, None)),
                (Law::Khatib, step(&mut single, &s, &refs[..1], Some(tau_null.as_slice()))),
                (Law::Dyn1, step(&mut single, &s, &refs[..1], Some(compensated.as_slice()))),
            ];
            for (k, (law, tau)) in cases.iter().enumerate() {
                if let Some(expected) = law_torque(*law, &model, &task, &gains, &s) {
                    let err = relative(tau, &expected);
                    worst[k] = worst[k].max(err);
                    assert!(err < 1e-11, "{name}: stack vs {law}: {err:e}");
                    compared += 1;
                }
            }
        }
        assert!(compared >= 4 * STATES / 2, "{name}: only {compared} exact comparisons");
    }
    eprintln!("one-task stacks vs laws acc1, dyn2, khatib, dyn1: max |Δτ|/|τ| = {:?}", worst.map(|x| format!("{x:.1e}")));
}

/// `W^p` for a symmetric positive definite `W` (by nalgebra's eigendecomposition).
fn spd_power(w: &DMatrix<f64>, p: f64) -> DMatrix<f64> {
    let e = SymmetricEigen::new(w.clone());
    &e.eigenvectors * DMatrix::from_diagonal(&e.eigenvalues.map(|l| l.powf(p))) * e.eigenvectors.transpose()
}

/// The metric law against (a) Peters et al.'s closed form `u = u₁ + W^-½ (A M⁻¹ W^-½)† (b - A M⁻¹ (F + u₁))`
/// computed here with nalgebra's SVD pseudoinverse, for the three metrics and the three nominal commands, and
/// (b) the paper's laws it contains: M⁻¹ with τ_null, C+g+τ_null, C+g+M q̈₀ = laws 6, 7, 8; M⁻² with C+g+M q̈₀
/// = law 4.
#[test]
fn the_metric_law_is_gauss_principle_and_contains_the_paper_laws() {
    let mut worst_closed_form = 0.0_f64;
    let mut worst_law = [0.0_f64; 4];
    for (seed, (name, model, task, gains)) in cases().into_iter().enumerate() {
        let m = task.dim();
        for metric in [Metric::InverseInertia, Metric::InverseInertiaSquared, Metric::Identity] {
            for nominal in [Nominal::Torque, Nominal::CompensatedTorque, Nominal::CompensatedAcceleration] {
                let mut law = MetricLaw::new(model.clone(), task.clone(), gains.clone(), metric, nominal).unwrap();
                let paper = match (metric, nominal) {
                    (Metric::InverseInertia, Nominal::Torque) => Some((0, Law::Khatib)),
                    (Metric::InverseInertia, Nominal::CompensatedTorque) => Some((1, Law::Dyn1)),
                    (Metric::InverseInertia, Nominal::CompensatedAcceleration) => Some((2, Law::Dyn2)),
                    (Metric::InverseInertiaSquared, Nominal::CompensatedAcceleration) => Some((3, Law::Acc1)),
                    _ => None,
                };
                for s in samples(&model, &task, 200 + seed as u64, STATES).iter().take(8) {
                    let mut tau = vec![0.0; s.q.len()];
                    law.step(&StepInput::new(&s.q, &s.v, &s.x_d, &s.xdot_d, &s.xddot_d, 0.002), &mut tau).unwrap();
                    if !law.report().is_exact() {
                        continue;
                    }
                    // closed form
                    let mass = crba(&model, &mut Data::new(&model), &s.q).unwrap().clone();
                    let minv = mass.clone().try_inverse().unwrap();
                    let bias = nle(&model, &mut Data::new(&model), &s.q, &s.v).unwrap().clone();
                    let k = kinematics(&model, &task, &s.q, &s.v);
                    let e = task_error(&task, &s.x_d, &k.x);
                    let b = DVector::from_fn(m, |i, _| {
                        let (kp, kd) = if i < 3 { (gains.kp, gains.kd) } else { (gains.kp_orientation, gains.kd_orientation) };
                        s.xddot_d[i] + kd * (s.xdot_d[i] - k.xdot[i]) + kp * e[i] - k.jdot_v[i]
                    });
                    let w = match metric {
                        Metric::InverseInertia => minv.clone(),
                        Metric::InverseInertiaSquared => &minv * &minv,
                        Metric::Identity => DMatrix::identity(7, 7),
                    };
                    let w_inv_half = spd_power(&w, -0.5);
                    let tau_null = null_term(&gains, s);
                    let u1 = match nominal {
                        Nominal::Torque => tau_null.clone(),
                        Nominal::CompensatedTorque => &bias + &tau_null,
                        Nominal::CompensatedAcceleration => &bias + &mass * &tau_null,
                    };
                    let a = &k.jac * &minv;
                    let pinv = (&a * &w_inv_half).pseudo_inverse(1e-12).unwrap();
                    let expected = &u1 + &w_inv_half * pinv * (b - &a * (&u1 - &bias));
                    let err = relative(&tau, expected.as_slice());
                    worst_closed_form = worst_closed_form.max(err);
                    assert!(err < 1e-9, "{name} {metric:?} {nominal:?}: vs the closed form {err:e}");
                    if let Some((slot, paper_law)) = paper {
                        if let Some(expected) = law_torque(paper_law, &model, &task, &gains, s) {
                            let err = relative(&tau, &expected);
                            worst_law[slot] = worst_law[slot].max(err);
                            assert!(err < 1e-11, "{name} {metric:?} {nominal:?} vs {paper_law}: {err:e}");
                        }
                    }
                }
            }
        }
    }
    eprintln!(
        "metric law: vs Peters' closed form max |Δτ|/|τ| = {worst_closed_form:.1e}; vs khatib, dyn1, dyn2 (M⁻¹), acc1 (M⁻²): {:?}",
        worst_law.map(|x| format!("{x:.1e}"))
    );
}

#[test]
fn bad_stacks_and_references_are_named() {
    let model = sarcos();
    let gains = Gains::default();
    let reg = Regularization::default;
    assert_eq!(TaskStack::new(model.clone(), vec![], StackLevel::Torque, reg()).unwrap_err(), ControlError::EmptyStack);
    let unknown = TaskStack::new(model.clone(), vec![StackTask::from_task(&Task::position("hnad"), &gains)], StackLevel::Torque, reg());
    let message = unknown.unwrap_err().to_string();
    assert!(message.contains("stack task 0 (position)") && message.contains("hnad"), "{message}");
    let short = StackTask::Posture { kp: vec![1.0; 6], kd: vec![1.0; 7] };
    let message = TaskStack::new(model.clone(), vec![short], StackLevel::Acceleration, reg()).unwrap_err().to_string();
    assert!(message.contains("stack task 0 (posture)") && message.contains("kp has 6 elements, expected 7"), "{message}");
    let negative = StackTask::Orientation { frame: "hand".into(), kp: -1.0, kd: 1.0 };
    let message = TaskStack::new(model.clone(), vec![negative], StackLevel::Acceleration, reg()).unwrap_err().to_string();
    assert!(message.contains("invalid gain kp = -1"), "{message}");

    let tasks = vec![StackTask::from_task(&Task::default(), &gains), StackTask::paper_posture(&gains)];
    let mut stack = TaskStack::new(model, tasks, StackLevel::Torque, reg()).unwrap();
    let (q, z) = (gains.q_rest.clone(), vec![0.0; 7]);
    let x = [0.4, 0.4, 0.0];
    let mut tau = vec![0.0; 7];
    let posture = TaskReference::Posture { q_d: &q, qdot_d: &z, qddot_d: &z };
    let frame_ref = TaskReference::Frame { x_d: &x, xdot_d: &z[..3], xddot_d: &z[..3] };
    let mut run = |refs: &[TaskReference<'_>], pref: Option<&[f64]>, tau: &mut [f64]| {
        stack.step(&StackInput { q: &q, qdot: &z, references: refs, preference: pref }, tau).map_err(|e| e.to_string())
    };
    assert!(run(&[frame_ref, posture], None, &mut tau).is_ok());
    assert!(tau.iter().all(|t| t.is_finite()));
    let e = run(&[frame_ref], None, &mut tau).unwrap_err();
    assert_eq!(e, "references has 1 elements, expected 2");
    let e = run(&[posture, frame_ref], None, &mut tau).unwrap_err();
    assert_eq!(e, "stack task 0 is a position task but was given a posture reference");
    let bad_x = [0.4, f64::NAN, 0.0];
    let e = run(&[TaskReference::Frame { x_d: &bad_x, xdot_d: &z[..3], xddot_d: &z[..3] }, posture], None, &mut tau).unwrap_err();
    assert_eq!(e, "stack task 0 (position): x_d[1] is not finite (NaN)");
    let e = run(&[frame_ref, TaskReference::Posture { q_d: &q[..6], qdot_d: &z, qddot_d: &z }], None, &mut tau).unwrap_err();
    assert_eq!(e, "stack task 1 (posture): q_d has 6 elements, expected 7");
    let e = run(&[frame_ref, posture], Some(&z[..3]), &mut tau).unwrap_err();
    assert_eq!(e, "preference has 3 elements, expected 7");
    let e = run(&[frame_ref, posture], None, &mut tau[..6]).unwrap_err();
    assert_eq!(e, "tau has 6 elements, expected 7");
}

/// An orientation task given a zero quaternion, a user task given a Jacobian of the wrong shape.
#[test]
fn bad_orientation_and_user_references_are_named() {
    let model = panda();
    let n = model.nv();
    let tasks = vec![StackTask::Orientation { frame: "panda_hand_tcp".into(), kp: 1.0, kd: 1.0 }, StackTask::User { dim: 2 }];
    let mut stack = TaskStack::new(model, tasks, StackLevel::Acceleration, Regularization::default()).unwrap();
    let (q, z) = (panda_gains().q_rest, vec![0.0; n]);
    let (good, zero) = ([1.0, 0.0, 0.0, 0.0], [0.0; 4]);
    let jac = DMatrix::from_fn(2, n, |i, j| if i == j { 1.0 } else { 0.0 });
    let wrong = DMatrix::zeros(3, n);
    let mut tau = vec![0.0; n];
    let mut run = |quat: &[f64], jac: &DMatrix<f64>| {
        let refs = [
            TaskReference::Frame { x_d: quat, xdot_d: &z[..3], xddot_d: &z[..3] },
            TaskReference::User { jac, jdot_v: &z[..2], xddot_r: &[1.0, -1.0] },
        ];
        stack.step(&StackInput { q: &q, qdot: &z, references: &refs, preference: None }, &mut tau).map_err(|e| e.to_string())
    };
    run(&good, &jac).unwrap();
    assert!(run(&zero, &jac).unwrap_err().contains("stack task 0 (orientation): x_d holds a zero quaternion"));
    assert_eq!(run(&good, &wrong).unwrap_err(), "stack task 1 (user): jac has 21 elements, expected 14");
}
