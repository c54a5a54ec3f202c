//! The constrained laws (`stack/constrained.rs`): equal to the law while no limit is active, never a command
//! that breaks a limit they were given (property test on random states, references, laws and limits), the task
//! gives way when the limits bind, and conflicting limits give an error naming them.

mod common;

use common::*;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taskspace_controllers::{Constrained, ControlError, Gains, Law, Limits, StepInput, Task, TaskController};
use taskspace_dynamics::{forward_dynamics, Data, Model};

const DT: f64 = 0.002;

fn case(k: usize) -> (&'static str, Model, Task, Gains) {
    cases().swap_remove(k % 4)
}

struct Sample {
    q: Vec<f64>,
    v: Vec<f64>,
    x_d: Vec<f64>,
    xdot_d: Vec<f64>,
    xddot_d: Vec<f64>,
}

/// q inside the limits, q̇ within 90 % of the velocity limits, a reference up to `reach` away.
fn sample(model: &Model, task: &Task, rng: &mut impl Rng, reach: f64) -> Sample {
    let q: Vec<f64> = model.joints().iter().map(|j| rng.gen_range(j.limits.lower..j.limits.upper)).collect();
    let v: Vec<f64> = model.joints().iter().map(|j| rng.gen_range(-0.9..0.9) * j.limits.velocity.min(3.0)).collect();
    let k = kinematics(model, task, &q, &v);
    let (mut x_d, xdot_d, xddot_d) = random_reference(task, &k.x, rng);
    if reach > 0.0 {
        for x in x_d.iter_mut().take(3) {
            *x += rng.gen_range(-reach..reach);
        }
    }
    Sample { q, v, x_d, xdot_d, xddot_d }
}

fn input(s: &Sample) -> StepInput<'_> {
    StepInput::new(&s.q, &s.v, &s.x_d, &s.xdot_d, &s.xddot_d, DT)
}

/// Every limit holds for `tau` on the controller's own (exact) model: |τ| ≤ τ_max exactly; after the step
/// `|q̇⁺| ≤ v_max` and `q⁺` within the position limits (to round-off of the forward dynamics).
fn assert_within(model: &Model, limits: &Limits, s: &Sample, tau: &[f64], what: &str) {
    let a = forward_dynamics(model, &mut Data::new(model), &s.q, &s.v, tau).unwrap().clone();
    for i in 0..tau.len() {
        assert!(tau[i].abs() <= limits.torque[i], "{what}: |τ_{i}| = {} > {}", tau[i].abs(), limits.torque[i]);
        let v_next = s.v[i] + DT * a[i];
        let q_next = s.q[i] + DT * s.v[i] + 0.5 * DT * DT * a[i];
        let tol = 1e-9 * (1.0 + a[i].abs()) * DT;
        assert!(v_next.abs() <= limits.velocity[i] + tol, "{what}: |q̇⁺_{i}| = {} > {}", v_next.abs(), limits.velocity[i]);
        assert!(q_next <= limits.upper[i] + tol * DT && q_next >= limits.lower[i] - tol * DT, "{what}: q⁺_{i} = {q_next}");
    }
}

fn law_torque(law: Law, model: &Model, task: &Task, gains: &Gains, s: &Sample) -> Vec<f64> {
    let mut c = build(law, model, task, gains);
    let mut tau = vec![0.0; s.q.len()];
    c.step(&input(s), &mut tau).unwrap();
    tau
}

/// With limits far away (torque and velocity limits x 1000, no position limits), the constrained law is the
/// law, to the bit.
#[test]
fn without_an_active_limit_the_constrained_law_is_the_law() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for k in 0..4 {
        let (name, model, task, gains) = case(k);
        let mut wide = Limits::from_model(&model, 50.0);
        wide.torque.iter_mut().for_each(|t| *t *= 1e3);
        wide.velocity.iter_mut().for_each(|v| *v *= 1e3);
        wide.lower.fill(f64::NEG_INFINITY);
        wide.upper.fill(f64::INFINITY);
        for law in Law::all() {
            let mut c = Constrained::new(law, model.clone(), task.clone(), gains.clone(), wide.clone()).unwrap();
            for _ in 0..5 {
                let s = sample(&model, &task, &mut rng, 0.0);
                let mut tau = vec![0.0; 7];
                c.reset();
                c.step(&input(&s), &mut tau).unwrap();
                assert!(!c.was_constrained(), "{law} {name}");
                assert_eq!(tau, law_torque(law, &model, &task, &gains, &s), "{law} {name}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Random robot/task, law, state, reference (up to 0.5 m away) and torque limits (5 % to 100 % of the URDF
    /// efforts): the command respects every limit; where the law's own command did, it is returned unchanged;
    /// the only error is [`ControlError::LimitQp`] (conflicting limits).
    #[test]
    fn the_qp_never_returns_a_command_that_breaks_a_limit(seed in 0u64..1_000_000, k in 0usize..4, law in 0usize..8, scale in 0.05f64..1.0) {
        let (name, model, task, gains) = case(k);
        let law = Law::all()[law];
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut limits = Limits::from_model(&model, 20.0);
        limits.torque.iter_mut().for_each(|t| *t *= scale);
        let mut c = Constrained::new(law, model.clone(), task.clone(), gains.clone(), limits.clone()).unwrap();
        let s = sample(&model, &task, &mut rng, 0.5);
        let mut tau = vec![0.0; 7];
        match c.step(&input(&s), &mut tau) {
            Ok(()) => {
                assert_within(&model, &limits, &s, &tau, &format!("{law} {name}"));
                if !c.was_constrained() {
                    prop_assert_eq!(tau, law_torque(law, &model, &task, &gains, &s));
                }
            }
            Err(ControlError::LimitQp { status }) => prop_assert!(!status.is_empty()),
            Err(e) => prop_assert!(false, "{law} {name}: unexpected error {e}"),
        }
    }
}

/// Most random draws of the property test are feasible and many are constrained (the test is not vacuous).
#[test]
fn limits_bind_often_and_rarely_conflict() {
    let (mut constrained, mut conflicting, total) = (0, 0, 64);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for draw in 0..total {
        let (_, model, task, gains) = case(draw);
        let mut limits = Limits::from_model(&model, 20.0);
        limits.torque.iter_mut().for_each(|t| *t *= 0.2);
        let mut c = Constrained::new(Law::all()[draw % 8], model.clone(), task.clone(), gains, limits.clone()).unwrap();
        let s = sample(&model, &task, &mut rng, 0.5);
        let mut tau = vec![0.0; 7];
        match c.step(&input(&s), &mut tau) {
            Ok(()) => {
                assert_within(&model, &limits, &s, &tau, "draw");
                constrained += usize::from(c.was_constrained());
            }
            Err(_) => conflicting += 1,
        }
    }
    assert!(constrained > total / 3, "only {constrained} of {total} draws were constrained");
    assert!(conflicting < total / 8, "{conflicting} of {total} draws had conflicting limits");
}

/// Joints with an upper position limit only and no velocity limit: their acceleration is bounded on one side
/// only, and the QP solves with the other side missing (a stand-in bound far away, 1e9 rad/s², made Clarabel
/// report the problem dual infeasible in every constrained step).
#[test]
fn a_bound_on_one_side_only_is_kept() {
    let model = sarcos();
    let (task, gains) = (Task::default(), Gains::default());
    let mut limits = Limits::from_model(&model, 20.0);
    limits.torque.iter_mut().for_each(|t| *t *= 0.2);
    limits.velocity.fill(f64::INFINITY);
    limits.lower.fill(f64::NEG_INFINITY);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut constrained = 0;
    for law in [Law::Acc1, Law::Khatib] {
        let mut c = Constrained::new(law, model.clone(), task.clone(), gains.clone(), limits.clone()).unwrap();
        for _ in 0..8 {
            let q: Vec<f64> = gains.q_rest.iter().map(|r| r + rng.gen_range(-0.2..0.2)).collect();
            let v: Vec<f64> = (0..7).map(|_| rng.gen_range(-0.5..0.5)).collect();
            let x = kinematics(&model, &task, &q, &v).x;
            let s = Sample { x_d: vec![x[0] + 0.4, x[1] - 0.3, x[2]], xdot_d: vec![0.0; 3], xddot_d: vec![0.0; 3], q, v };
            let mut tau = vec![0.0; 7];
            c.step(&input(&s), &mut tau).unwrap();
            assert_within(&model, &limits, &s, &tau, &law.to_string());
            constrained += usize::from(c.was_constrained());
        }
    }
    assert!(constrained >= 8, "only {constrained} of 16 steps were constrained");
}

/// The shoulder at 99.99 % of its velocity limit, either way, with torque limits at 20 % of the efforts: the
/// command keeps every limit, and in one direction (the law's damping brakes the other) its acceleration bound
/// binds together with the torque limits (the QP's full problem, solved directly: the law's command breaks the
/// bound).
#[test]
fn a_velocity_bound_binds_with_the_torque_limits() {
    let model = sarcos();
    let (task, gains) = (Task::default(), Gains::default());
    let mut limits = Limits::from_model(&model, 20.0);
    limits.torque.iter_mut().for_each(|t| *t *= 0.2);
    let q = gains.q_rest.clone();
    let x = kinematics(&model, &task, &q, &[0.0; 7]).x;
    let joint = 0;
    for law in [Law::Acc1, Law::Khatib] {
        let mut c = Constrained::new(law, model.clone(), task.clone(), gains.clone(), limits.clone()).unwrap();
        let mut bound = 0;
        for sign in [1.0, -1.0] {
            let mut v = vec![0.0; 7];
            v[joint] = sign * 0.9999 * limits.velocity[joint];
            let s = Sample { x_d: vec![x[0] + 0.4, x[1] - 0.3, x[2]], xdot_d: vec![0.0; 3], xddot_d: vec![0.0; 3], q: q.clone(), v };
            let mut tau = vec![0.0; 7];
            c.step(&input(&s), &mut tau).unwrap();
            assert!(c.was_constrained(), "{law} joint {joint}");
            assert_within(&model, &limits, &s, &tau, &format!("{law} joint {joint}"));
            let a = forward_dynamics(&model, &mut Data::new(&model), &s.q, &s.v, &tau).unwrap()[joint];
            let (lo, hi) = c.acceleration_bounds();
            let at = |b: f64| (a - b).abs() <= 1e-4 * (1.0 + b.abs());
            bound += usize::from(at(if sign > 0.0 { hi[joint] } else { lo[joint] }));
        }
        assert_eq!(bound, 1, "{law} joint {joint}: the velocity bound binds in one direction");
    }
}

/// A joint at rest at a position limit on the side the torque limits alone would accelerate it to, while the
/// law's own command accelerates it away (no other velocity or position limit): the law's command keeps the
/// acceleration bound (0 there), the torque-limited solution does not, and the command keeps every limit with
/// the joint held at the limit (the QP's torque-only first stage, checked and followed by the full problem;
/// law 4, whose torque-limited command turns a joint round here).
#[test]
fn a_bound_the_torque_limited_solution_breaks_binds() {
    let model = sarcos();
    let (task, gains) = (Task::default(), Gains::default());
    let q = gains.q_rest.clone();
    let x = kinematics(&model, &task, &q, &[0.0; 7]).x;
    let s = Sample { x_d: vec![x[0] + 0.4, x[1] - 0.3, x[2]], xdot_d: vec![0.0; 3], xddot_d: vec![0.0; 3], q, v: vec![0.0; 7] };
    let mut limits = Limits::from_model(&model, 20.0);
    limits.torque.iter_mut().for_each(|t| *t *= 0.1);
    limits.velocity.fill(f64::INFINITY);
    limits.lower.fill(f64::NEG_INFINITY);
    limits.upper.fill(f64::INFINITY);
    let acceleration = |tau: &[f64]| forward_dynamics(&model, &mut Data::new(&model), &s.q, &s.v, tau).unwrap().clone();
    let law = Law::Acc1;
    let free = acceleration(&law_torque(law, &model, &task, &gains, &s));
    let mut tau = vec![0.0; 7];
    let mut c = Constrained::new(law, model.clone(), task.clone(), gains.clone(), limits.clone()).unwrap();
    c.step(&input(&s), &mut tau).unwrap();
    assert!(c.was_constrained(), "{law}");
    let torque_limited = acceleration(&tau);
    // a joint that the torque limits turn round (by at least 1 rad/s² each way)
    let joint = (0..7).find(|&i| free[i] * torque_limited[i] < 0.0 && free[i].abs().min(torque_limited[i].abs()) > 1.0);
    let joint = joint.unwrap_or_else(|| panic!("{law}: the torque limits turn no joint round ({free:?} -> {torque_limited:?})"));
    let mut bounded = limits.clone();
    if torque_limited[joint] > 0.0 {
        bounded.upper[joint] = s.q[joint];
    } else {
        bounded.lower[joint] = s.q[joint];
    }
    let mut c = Constrained::new(law, model.clone(), task.clone(), gains.clone(), bounded.clone()).unwrap();
    c.step(&input(&s), &mut tau).unwrap();
    assert_within(&model, &bounded, &s, &tau, &format!("{law} joint {joint}"));
    let a = acceleration(&tau)[joint];
    assert!(a.abs() <= 1e-4, "{law} joint {joint}: q̈ = {a}, the joint is not held at its limit");
}

/// Holding the hand 0.5 m from where it is with every torque limit at half the law's largest torque: the law's
/// command breaks them, the constrained command uses the torque it is allowed on some joint, and its task
/// acceleration is smaller (the task gives way, the limits do not).
#[test]
fn the_task_gives_way_not_the_limits() {
    let model = sarcos();
    let task = Task::default();
    let gains = Gains::default();
    let q = gains.q_rest.clone();
    let v = vec![0.0; 7];
    let x = kinematics(&model, &task, &q, &v).x;
    let s = Sample { x_d: vec![x[0] + 0.5, x[1], x[2] - 0.3], xdot_d: vec![0.0; 3], xddot_d: vec![0.0; 3], q, v };
    for law in [Law::Acc1, Law::Acc2, Law::Khatib, Law::Dyn2] {
        let unconstrained = law_torque(law, &model, &task, &gains, &s);
        let largest = unconstrained.iter().fold(0.0_f64, |m, t| m.max(t.abs()));
        let mut limits = Limits::from_model(&model, 20.0);
        limits.torque.fill(0.5 * largest);
        let mut c = Constrained::new(law, model.clone(), task.clone(), gains.clone(), limits.clone()).unwrap();
        let mut tau = vec![0.0; 7];
        c.step(&input(&s), &mut tau).unwrap();
        assert!(c.was_constrained());
        assert_within(&model, &limits, &s, &tau, &law.to_string());
        let at_limit = tau.iter().zip(&limits.torque).filter(|(t, l)| t.abs() > 0.999 * **l).count();
        assert!(at_limit >= 1, "{law}: the QP uses the torque it is allowed");
        let ddx = |t: &[f64]| -> f64 { task_acceleration(&model, &task, &s.q, &s.v, t).iter().map(|a| a * a).sum::<f64>().sqrt() };
        assert!(ddx(&tau) < ddx(&unconstrained), "{law}: the task gives way");
        assert!(ddx(&tau) > 0.05 * ddx(&unconstrained), "{law}: but is not dropped");
    }
}

/// A joint past its upper position limit and moving further out at its velocity limit: the position bound
/// asks for more deceleration than the velocity bound allows, and the step says which joint; a joint 1 cm before
/// its limit at its velocity limit: the bounds agree but the torque limits cannot brake that hard, and the QP
/// is infeasible; torque limits too weak to hold the arm against gravity at its velocity limits: infeasible too.
/// No torque any time, and the caller's buffer untouched.
#[test]
fn conflicting_limits_are_an_error_not_a_command() {
    let model = sarcos();
    let task = Task::default();
    let gains = Gains::default();
    let limits = Limits::from_model(&model, 5.0);
    let mut c = Constrained::new(Law::Acc1, model.clone(), task.clone(), gains.clone(), limits.clone()).unwrap();
    let mut q = gains.q_rest.clone();
    let mut v = vec![0.0; 7];
    q[3] = limits.upper[3] + 0.05;
    v[3] = limits.velocity[3];
    let x = kinematics(&model, &task, &q, &v).x;
    // the caller's buffer keeps what it held (the law's unconstrained τ is computed first, but not written)
    let previous = vec![7.0, -6.0, 5.0, -4.0, 3.0, -2.0, 1.0];
    let mut tau = previous.clone();
    let zero = [0.0; 3];
    let err = c.step(&StepInput::new(&q, &v, &x, &zero, &zero, DT), &mut tau).unwrap_err().to_string();
    assert!(err.contains("joint 3") && err.contains("cannot keep its velocity and position limits"), "{err}");
    assert_eq!(tau, previous, "the failed step wrote {tau:?}");
    q[3] = limits.upper[3] - 0.01;
    let err = c.step(&StepInput::new(&q, &v, &x, &zero, &zero, DT), &mut tau).unwrap_err();
    assert!(matches!(&err, ControlError::LimitQp { status } if status.contains("Infeasible")), "{err}");
    assert_eq!(tau, previous, "the failed step wrote {tau:?}");

    let mut weak = limits.clone();
    weak.torque.iter_mut().for_each(|t| *t = 1e-3);
    let mut c = Constrained::new(Law::Khatib, model.clone(), task.clone(), gains.clone(), weak).unwrap();
    let q = gains.q_rest.clone();
    // every joint at 99.99 % of its velocity limit in the direction gravity accelerates it
    let g = taskspace_dynamics::gravity(&model, &mut Data::new(&model), &q).unwrap().clone();
    let v: Vec<f64> = (0..7).map(|i| -g[i].signum() * 0.9999 * limits.velocity[i]).collect();
    let x = kinematics(&model, &task, &q, &v).x;
    let err = c.step(&StepInput::new(&q, &v, &x, &zero, &zero, DT), &mut tau).unwrap_err();
    assert!(matches!(&err, ControlError::LimitQp { status } if status.contains("Infeasible")), "{err}");
    assert_eq!(tau, previous, "the failed step wrote {tau:?}");
}

#[test]
fn bad_limits_are_named() {
    let model = panda();
    let make = |l: Limits| Constrained::new(Law::Acc2, model.clone(), Task::pose("panda_hand_tcp"), panda_gains(), l).unwrap_err().to_string();
    let base = Limits::from_model(&model, 10.0);
    let mut l = base.clone();
    l.torque.pop();
    assert_eq!(make(l), "limits.torque has 6 elements, expected 7");
    let mut l = base.clone();
    l.velocity[2] = 0.0;
    assert_eq!(make(l), "invalid limit limits.velocity[2] = 0: must be > 0 (infinity: no limit)");
    let mut l = base.clone();
    l.lower[4] = l.upper[4];
    assert!(make(l).starts_with("invalid limit limits.lower[4]"));
    let mut l = base;
    l.braking[0] = f64::NAN;
    assert!(make(l).starts_with("invalid limit limits.braking[0] = NaN"));
}
