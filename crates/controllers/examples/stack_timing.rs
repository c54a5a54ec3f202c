//! Times, in the same run on the default arm (7 joints), one RNEA call, a law's step, the same law constrained
//! by limits with the QP active in every sample and over a closed-loop run where the limits bind part of the
//! time (the mean step), a three-task stack (hand position > hand orientation > posture) at both levels and the
//! metric law, and prints the times, their ratio to RNEA and the machine's load average (absolute times on a
//! shared machine are noisy; the fastest of many interleaved rounds is kept).
//!
//! `cargo run --release -p taskspace-controllers --example stack_timing`

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taskspace_controllers::{
    Constrained, Gains, Law, Limits, Metric, MetricLaw, Nominal, Regularization, StackInput, StackLevel, StackTask, StepInput,
    Task, TaskController, TaskReference, TaskStack,
};
use taskspace_dynamics::{forward_dynamics, frame_placement, rnea, Data, Model};

fn input<'a>(s: &'a Sample, zeros: &'a [f64], dt: f64) -> StepInput<'a> {
    StepInput::new(&s.q, &s.qdot, &s.x_d, &zeros[..3], &zeros[..3], dt)
}

struct Sample {
    q: Vec<f64>,
    qdot: Vec<f64>,
    qddot: Vec<f64>,
    x_d: Vec<f64>,
}

/// One step's input of a closed-loop run.
struct RunStep {
    q: Vec<f64>,
    qdot: Vec<f64>,
    x_d: [f64; 3],
    xdot_d: [f64; 3],
    xddot_d: [f64; 3],
}

impl RunStep {
    fn input(&self, dt: f64) -> StepInput<'_> {
        StepInput::new(&self.q, &self.qdot, &self.x_d, &self.xdot_d, &self.xddot_d, dt)
    }
}

/// The inputs of a closed-loop run of `law` constrained by `limits` on the exact plant from `q_rest`: the hand
/// on a figure-8 (±10 cm, ±5 cm, 1 s) about its rest position for 2 s at 500 Hz; and the share of its steps
/// that were constrained.
fn closed_loop(law: &mut Constrained, model: &Model, q_rest: &[f64], dt: f64) -> (Vec<RunStep>, f64) {
    let mut data = Data::new(model);
    let hand = model.frame_id("hand").expect("hand");
    let c = frame_placement(model, &mut data, q_rest, hand).expect("fk").trans;
    let (mut q, mut qdot) = (q_rest.to_vec(), vec![0.0; 7]);
    let mut tau = [0.0; 7];
    let w = 2.0 * std::f64::consts::PI;
    let mut constrained = 0;
    let run: Vec<RunStep> = (0..1000)
        .map(|k| {
            let t = k as f64 * dt;
            let s = RunStep {
                q: q.clone(),
                qdot: qdot.clone(),
                x_d: [c[0] + 0.1 * (w * t).sin(), c[1], c[2] + 0.05 * (2.0 * w * t).sin()],
                xdot_d: [0.1 * w * (w * t).cos(), 0.0, 0.1 * w * (2.0 * w * t).cos()],
                xddot_d: [-0.1 * w * w * (w * t).sin(), 0.0, -0.2 * w * w * (2.0 * w * t).sin()],
            };
            law.step(&s.input(dt), &mut tau).expect("step");
            constrained += usize::from(law.was_constrained());
            for _ in 0..4 {
                let a = forward_dynamics(model, &mut data, &q, &qdot, &tau).expect("fd");
                for i in 0..7 {
                    qdot[i] += 0.25 * dt * a[i];
                    q[i] += 0.25 * dt * qdot[i];
                }
            }
            s
        })
        .collect();
    (run, constrained as f64 / 1000.0)
}

/// The fastest round's nanoseconds per call.
fn time<S>(rounds: &mut [f64], samples: &[S], mut f: impl FnMut(&S)) {
    let start = Instant::now();
    for s in samples {
        f(s);
    }
    let ns = start.elapsed().as_nanos() as f64 / samples.len() as f64;
    rounds[0] = rounds[0].min(ns);
}

fn main() {
    let model = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/sarcos_master_arm.urdf")).expect("bundled URDF");
    let gains = Gains::default();
    let hand = model.frame_id("hand").expect("hand");
    let mut data = Data::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    // states around rest with references 0.3 m away and torque limits at 30 % of the URDF efforts: most law
    // commands break a limit
    let samples: Vec<Sample> = (0..64)
        .map(|_| {
            let q: Vec<f64> = gains.q_rest.iter().map(|r| r + rng.gen_range(-0.3..0.3)).collect();
            let x = frame_placement(&model, &mut data, &q, hand).expect("fk").trans;
            Sample {
                qdot: (0..7).map(|_| rng.gen_range(-1.0..1.0)).collect(),
                qddot: (0..7).map(|_| rng.gen_range(-5.0..5.0)).collect(),
                x_d: vec![x[0] + 0.3, x[1] - 0.2, x[2] + 0.1],
                q,
            }
        })
        .collect();
    let mut limits = Limits::from_model(&model, 20.0);
    limits.torque.iter_mut().for_each(|t| *t *= 0.3);
    let zeros = [0.0; 7];
    let mut tau = [0.0; 7];
    let dt = 0.002;
    let mut acc1 = Law::Acc1.build(model.clone(), Task::default(), gains.clone()).expect("law");
    let mut khatib = Law::Khatib.build(model.clone(), Task::default(), gains.clone()).expect("law");
    let mut acc1_limited = Constrained::new(Law::Acc1, model.clone(), Task::default(), gains.clone(), limits.clone()).expect("law");
    let mut khatib_limited = Constrained::new(Law::Khatib, model.clone(), Task::default(), gains.clone(), limits).expect("law");
    // the closed-loop runs: torque limits at 12 % of the efforts bind in about half of the figure-8's steps
    let mut run_limits = Limits::from_model(&model, 20.0);
    run_limits.torque.iter_mut().for_each(|t| *t *= 0.12);
    let mut runs: Vec<(Constrained, Vec<RunStep>, f64)> = [Law::Acc1, Law::Khatib]
        .into_iter()
        .map(|law| {
            let mut c = Constrained::new(law, model.clone(), Task::default(), gains.clone(), run_limits.clone()).expect("law");
            let (run, share) = closed_loop(&mut c, &model, &gains.q_rest, dt);
            (c, run, share)
        })
        .collect();
    let tasks = vec![
        StackTask::from_task(&Task::default(), &gains),
        StackTask::Orientation { frame: "hand".into(), kp: gains.kp_orientation, kd: gains.kd_orientation },
        StackTask::paper_posture(&gains),
    ];
    let mut stacks: Vec<TaskStack> = [StackLevel::Acceleration, StackLevel::Torque]
        .into_iter()
        .map(|level| TaskStack::new(model.clone(), tasks.clone(), level, Regularization::default()).expect("stack"))
        .collect();
    let mut metric = MetricLaw::new(model.clone(), Task::default(), gains.clone(), Metric::InverseInertia, Nominal::Torque).expect("law");
    let names = [
        "rnea",
        "acc1 (law 4)",
        "acc1 constrained, QP active",
        "khatib (law 6)",
        "khatib constrained, QP active",
        "stack of 3, acceleration level",
        "stack of 3, torque level",
        "metric law W = M⁻¹",
        "acc1 constrained, figure-8 run",
        "khatib constrained, figure-8 run",
    ];
    // each constrained law is timed on the samples where its QP is active
    let active = |c: &mut Constrained| -> Vec<usize> {
        (0..samples.len())
            .filter(|&k| {
                let mut tau = [0.0; 7];
                c.step(&input(&samples[k], &zeros, dt), &mut tau).is_ok() && c.was_constrained()
            })
            .collect()
    };
    let (acc1_active, khatib_active) = (active(&mut acc1_limited), active(&mut khatib_limited));
    let subset = |idx: &[usize]| -> Vec<Sample> {
        idx.iter()
            .map(|&k| {
                let s = &samples[k];
                Sample { q: s.q.clone(), qdot: s.qdot.clone(), qddot: s.qddot.clone(), x_d: s.x_d.clone() }
            })
            .collect()
    };
    let (acc1_samples, khatib_samples) = (subset(&acc1_active), subset(&khatib_active));
    let mut best = vec![[f64::INFINITY]; names.len()];
    for _ in 0..200 {
        time(&mut best[0], &samples, |s| {
            std::hint::black_box(rnea(&model, &mut data, &s.q, &s.qdot, &s.qddot).expect("rnea"));
        });
        time(&mut best[1], &samples, |s| acc1.step(&input(s, &zeros, dt), &mut tau).expect("step"));
        time(&mut best[2], &acc1_samples, |s| acc1_limited.step(&input(s, &zeros, dt), &mut tau).expect("step"));
        time(&mut best[3], &samples, |s| khatib.step(&input(s, &zeros, dt), &mut tau).expect("step"));
        time(&mut best[4], &khatib_samples, |s| khatib_limited.step(&input(s, &zeros, dt), &mut tau).expect("step"));
        for (k, stack) in stacks.iter_mut().enumerate() {
            time(&mut best[5 + k], &samples, |s| {
                let refs = [
                    TaskReference::Frame { x_d: &s.x_d, xdot_d: &zeros[..3], xddot_d: &zeros[..3] },
                    TaskReference::Frame { x_d: &[1.0, 0.0, 0.0, 0.0], xdot_d: &zeros[..3], xddot_d: &zeros[..3] },
                    TaskReference::Posture { q_d: &gains.q_rest, qdot_d: &zeros, qddot_d: &zeros },
                ];
                stack.step(&StackInput { q: &s.q, qdot: &s.qdot, references: &refs, preference: None }, &mut tau).expect("step");
            });
        }
        time(&mut best[7], &samples, |s| metric.step(&input(s, &zeros, dt), &mut tau).expect("step"));
        for (k, (c, run, _)) in runs.iter_mut().enumerate() {
            c.reset();
            time(&mut best[8 + k], run, |s| c.step(&s.input(dt), &mut tau).expect("step"));
        }
        std::hint::black_box(&tau);
    }
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("default arm, 7 joints; fastest of 200 rounds of 64 samples; load average {}", load.split_whitespace().take(3).collect::<Vec<_>>().join(" "));
    println!(
        "constrained laws timed on the samples where the QP is active: acc1 {} of {}, khatib {} of {}",
        acc1_samples.len(),
        samples.len(),
        khatib_samples.len(),
        samples.len()
    );
    println!(
        "figure-8 runs (torque limits at 12 % of the efforts, 1000 steps, the mean step): constrained in {:.0} % of the steps for acc1, {:.0} % for khatib",
        100.0 * runs[0].2,
        100.0 * runs[1].2
    );
    println!("{:<32} {:>10} {:>8}", "", "µs", "/ rnea");
    for (name, [ns]) in names.iter().zip(&best) {
        println!("{name:<32} {:>10.2} {:>8.1}", ns / 1e3, ns / best[0][0]);
    }
}
