//! One control step of every law allocates nothing, nor do `reset`, `reset_to`, `set_gains` and `set_task` (a
//! counting global allocator, counting on this thread only). Also the stack, the metric law and the constrained
//! laws (whose QP steps allocate only inside Clarabel).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use taskspace_controllers::{DynamicsTerms, Gains, Law, PinvRate, StepInput, Task};
use taskspace_dynamics::{crba, nle, Data};

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    // per thread too, so that tests running in parallel do not count each other's allocations
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.with(|a| a.set(a.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.with(|a| a.set(a.get() + 1));
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn counted<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = ALLOCATIONS.with(|a| a.get());
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (r, ALLOCATIONS.with(|a| a.get()) - before)
}

#[test]
fn a_step_allocates_nothing() {
    let numerical = Gains { hsu_pinv_rate: PinvRate::Numerical, ..Gains::default() };
    let (_, probe) = counted(|| vec![0u8; 16]);
    assert_eq!(probe, 1, "the counter counts");
    for (name, model, task, gains) in cases() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let inputs: Vec<_> = (0..20)
            .map(|_| {
                let (q, v) = random_state(&model, &mut rng);
                let k = kinematics(&model, &task, &q, &v);
                let (x_d, xdot_d, xddot_d) = random_reference(&task, &k.x, &mut rng);
                (q, v, x_d, xdot_d, xddot_d, k.x, k.xdot)
            })
            .collect();
        let mut laws: Vec<_> = Law::all().into_iter().map(|l| build(l, &model, &task, &gains)).collect();
        laws.push(build(Law::Hsu, &model, &task, &Gains { q_rest: gains.q_rest.clone(), ..numerical.clone() }));
        let mut tau = vec![0.0; 7];
        for c in &mut laws {
            for (i, (q, v, x_d, xdot_d, xddot_d, x, xdot)) in inputs.iter().enumerate() {
                let mut input = StepInput::new(q, v, x_d, xdot_d, xddot_d, 0.002);
                if i % 2 == 1 {
                    input = input.with_feedback(x, xdot);
                }
                let (result, allocations) = counted(|| c.step(&input, &mut tau));
                result.unwrap();
                assert_eq!(allocations, 0, "{} {name}: step {i} allocated {allocations} times", c.law());
            }
            let (_, allocations) = counted(|| c.reset());
            assert_eq!(allocations, 0, "{} {name}: reset allocated", c.law());
            // retuning between steps: gains and task built beforehand, copied in place
            let new_gains = Gains { kp: c.gains().kp * 1.5, ..c.gains().clone() };
            let new_task = match &task {
                Task::Position { frame, offset } => Task::Position { frame: frame.clone(), offset: [offset[0] + 0.01, 0.02, 0.0] },
                pose => pose.clone(),
            };
            let (result, allocations) = counted(|| (c.set_gains(&new_gains), c.set_task(&new_task), c.reset_to(&inputs[0].0)));
            assert!(result.0.is_ok() && result.1.is_ok() && result.2.is_ok(), "{} {name}", c.law());
            assert_eq!(allocations, 0, "{} {name}: set_gains, set_task or reset_to allocated", c.law());
        }
    }
}

/// A step of a three-task stack (both levels, with and without a preferred command) and of the metric law
/// (every metric) allocates nothing.
#[test]
fn a_step_with_the_callers_terms_allocates_nothing() {
    for (name, model, task, gains) in cases() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let mut data = Data::new(&model);
        let (q, v) = random_state(&model, &mut rng);
        let k = kinematics(&model, &task, &q, &v);
        let (x_d, xdot_d, xddot_d) = random_reference(&task, &k.x, &mut rng);
        let mass: Vec<f64> = crba(&model, &mut data, &q).unwrap().transpose().as_slice().to_vec();
        let bias = nle(&model, &mut data, &q, &v).unwrap().as_slice().to_vec();
        let jac: Vec<f64> = k.jac.transpose().as_slice().to_vec();
        let terms = DynamicsTerms { mass_matrix: &mass, bias: &bias, x: &k.x, jacobian: &jac, jdot_qdot: &k.jdot_v, jdot: Some(&jac) };
        let input = StepInput::new(&q, &v, &x_d, &xdot_d, &xddot_d, 0.002).with_terms(terms);
        let mut tau = vec![0.0; 7];
        for law in Law::all().into_iter().filter(|l| *l != Law::VelInt) {
            let mut c = build(law, &model, &task, &gains);
            for step in 0..3 {
                let (result, allocations) = counted(|| c.step(&input, &mut tau));
                result.unwrap();
                assert_eq!(allocations, 0, "{law:?} {name}: step {step} with terms allocated {allocations} times");
            }
        }
    }
}

#[test]
fn a_stack_or_metric_law_step_allocates_nothing() {
    use taskspace_controllers::{Metric, MetricLaw, Nominal, StackInput, StackLevel, StackTask, Task, TaskReference, TaskStack};
    for (name, model, task, gains) in cases() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let frame = task.frame().to_string();
        let tasks = vec![
            StackTask::from_task(&Task::position(frame.clone()), &gains),
            StackTask::Orientation { frame, kp: 1.0, kd: 1.0 },
            StackTask::paper_posture(&gains),
        ];
        let zeros = vec![0.0; 7];
        for level in [StackLevel::Acceleration, StackLevel::Torque] {
            let mut stack = TaskStack::new(model.clone(), tasks.clone(), level, gains.regularization.clone()).unwrap();
            for i in 0..10 {
                let (q, v) = random_state(&model, &mut rng);
                let refs = [
                    TaskReference::Frame { x_d: &[0.3, 0.2, 0.5], xdot_d: &zeros[..3], xddot_d: &zeros[..3] },
                    TaskReference::Frame { x_d: &[0.0, 1.0, 0.0, 0.0], xdot_d: &zeros[..3], xddot_d: &zeros[..3] },
                    TaskReference::Posture { q_d: &gains.q_rest, qdot_d: &zeros, qddot_d: &zeros },
                ];
                let preference = (i % 2 == 1).then_some(&v[..]);
                let mut tau = vec![0.0; 7];
                let input = StackInput { q: &q, qdot: &v, references: &refs, preference };
                let (result, allocations) = counted(|| stack.step(&input, &mut tau));
                result.unwrap();
                assert_eq!(allocations, 0, "stack {level:?} {name}: step {i} allocated {allocations} times");
            }
        }
        for metric in [Metric::InverseInertia, Metric::InverseInertiaSquared, Metric::Identity] {
            let mut law = MetricLaw::new(model.clone(), task.clone(), gains.clone(), metric, Nominal::CompensatedAcceleration).unwrap();
            for i in 0..10 {
                let (q, v) = random_state(&model, &mut rng);
                let k = kinematics(&model, &task, &q, &v);
                let (x_d, xdot_d, xddot_d) = random_reference(&task, &k.x, &mut rng);
                let mut tau = vec![0.0; 7];
                let input = StepInput::new(&q, &v, &x_d, &xdot_d, &xddot_d, 0.002);
                let (result, allocations) = counted(|| law.step(&input, &mut tau));
                result.unwrap();
                assert_eq!(allocations, 0, "metric law {metric:?} {name}: step {i} allocated {allocations} times");
            }
        }
    }
}

/// A constrained law allocates nothing while no limit is active; a step that solves the QP allocates only
/// inside Clarabel (the count is printed, and bounded here so that a change shows).
#[test]
fn a_constrained_step_allocates_only_in_the_qp() {
    use taskspace_controllers::{Constrained, Limits, TaskController};
    let (_, model, task, gains) = cases().swap_remove(0);
    let mut wide = Limits::from_model(&model, 20.0);
    wide.torque.iter_mut().for_each(|t| *t *= 1e3);
    wide.velocity.iter_mut().for_each(|v| *v *= 1e3);
    wide.lower.fill(f64::NEG_INFINITY);
    wide.upper.fill(f64::INFINITY);
    let mut tight = Limits::from_model(&model, 20.0);
    tight.torque.iter_mut().for_each(|t| *t *= 0.2);
    let zeros = [0.0; 3];
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for law in [Law::Acc1, Law::Khatib] {
        let mut free = Constrained::new(law, model.clone(), task.clone(), gains.clone(), wide.clone()).unwrap();
        let mut bound = Constrained::new(law, model.clone(), task.clone(), gains.clone(), tight.clone()).unwrap();
        let mut most = 0;
        for i in 0..10 {
            let (q, _) = random_state(&model, &mut rng);
            let v = vec![0.0; 7];
            let x = kinematics(&model, &task, &q, &v).x;
            let far = [x[0] + 0.4, x[1] - 0.3, x[2]];
            let mut tau = vec![0.0; 7];
            let input = StepInput::new(&q, &v, &far, &zeros, &zeros, 0.002);
            let (result, allocations) = counted(|| free.step(&input, &mut tau));
            result.unwrap();
            assert!(!free.was_constrained());
            assert_eq!(allocations, 0, "{law} constrained, no limit active: step {i} allocated {allocations} times");
            let (result, allocations) = counted(|| bound.step(&input, &mut tau));
            if result.is_ok() && bound.was_constrained() {
                most = most.max(allocations);
            }
        }
        eprintln!("{law} constrained, QP active: at most {most} allocations per step (inside Clarabel's solve)");
        assert!(most <= 64, "{law}: {most} allocations per QP step");
    }
}
