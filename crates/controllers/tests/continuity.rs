//! τ is continuous across every regularisation threshold: sweeps through a singularity (the damping of `J†`,
//! the ridge on `J M_λ⁻¹ Jᵀ`) and through an inertia matrix that turns indefinite (the floor on `M`) show no
//! jump, for the eight laws, the task stack and the metric law, on the default arm and the Panda (the eight laws
//! through a singularity on the iiwa too). The test is by
//! refinement: for a continuous τ(p) the largest step-to-step change of a sweep shrinks in proportion to the
//! step, while a jump keeps its size at every resolution.

mod common;

use common::*;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use taskspace_controllers::{
    Gains, Law, Metric, MetricLaw, Nominal, StackInput, StackLevel, StackTask, StepInput, StepReport, Task, TaskReference,
    TaskStack,
};
use taskspace_dynamics::{crba, Data, Inertia, Model};

/// τ of one step of a fresh controller (stateless: the stateful laws start from no history) at `q` for the
/// sweep's fixed velocity and reference, with its report.
fn torque(law: Law, model: &Model, task: &Task, gains: &Gains, q: &[f64], x_d: &[f64]) -> (Vec<f64>, StepReport) {
    let n = model.nv();
    let v = vec![0.2; n];
    let m = task.dim();
    let mut c = build(law, model, task, gains);
    let mut tau = vec![0.0; n];
    let (xdot_d, xddot_d) = (vec![0.1; m], vec![0.5; m]);
    let input = taskspace_controllers::StepInput::new(q, &v, x_d, &xdot_d, &xddot_d, 0.002);
    c.step(&input, &mut tau).unwrap_or_else(|e| panic!("{law}: {e}"));
    (tau, c.report())
}

/// The largest `|τ(p_{k+1}) - τ(p_k)|` over `points + 1` equally spaced `p` in `[-1, 1]` (0 is one of them for
/// an even `points`), relative to the largest `|τ|`, and the reports.
fn largest_step<R>(points: usize, mut tau_at: impl FnMut(f64) -> (Vec<f64>, R)) -> (f64, Vec<R>) {
    let (mut largest, mut scale, mut previous, mut reports) = (0.0_f64, 0.0_f64, None::<Vec<f64>>, Vec::new());
    for k in 0..=points {
        let p = -1.0 + 2.0 * k as f64 / points as f64;
        let (tau, report) = tau_at(p);
        scale = scale.max(tau.iter().fold(0.0, |a: f64, t| a.max(t.abs())));
        if let Some(prev) = &previous {
            largest = largest.max(max_abs_diff(&tau, prev));
        }
        previous = Some(tau);
        reports.push(report);
    }
    (largest / scale, reports)
}

/// Refining a sweep of `points` steps 8 times must shrink its largest step at least 4 times (8 for a smooth τ;
/// a jump does not shrink at all). Returns the coarse sweep's reports.
fn assert_continuous<R>(what: &str, points: usize, mut tau_at: impl FnMut(f64) -> (Vec<f64>, R)) -> Vec<R> {
    let (coarse, reports) = largest_step(points, &mut tau_at);
    let (fine, _) = largest_step(8 * points, &mut tau_at);
    eprintln!("{what}: largest relative step {coarse:.2e} ({points} steps), {fine:.2e} ({} steps)", 8 * points);
    assert!(fine < coarse / 4.0, "{what}: τ jumps: the largest step is {coarse:.2e} of |τ| at {points} steps, {fine:.2e} at 8x");
    reports
}

#[test]
fn torques_are_continuous_through_a_singularity() {
    // The Panda's hand pose through q = 0, straight up and exactly singular (joints 1, 3, 5, 7 aligned), and the
    // default arm's hand position through its stretched elbow (σ_min(J) = 8 mm at q_4 = 0), and the iiwa's flange
    // pose through its straight-up q = 0 (joints 1, 3, 5, 7 aligned, like the Panda's): the damping of J†
    // (laws 1-5) and the ridge on J M⁻¹ Jᵀ (laws 6-8) switch on and off along each sweep.
    let sarcos_q = |p: f64| vec![0.0, 0.0, 0.0, 1.2 * p, 0.0, 0.0, 0.0];
    let panda_q = |p: f64| vec![0.0, 0.0, 0.0, -0.3 * p, 0.0, 0.3 * p, 0.0];
    let iiwa_q = |p: f64| vec![0.0, 0.0, 0.0, -1.2 * p, 0.0, 1.2 * p, 0.0];
    type Posture<'a> = &'a dyn Fn(f64) -> Vec<f64>;
    // Steps of the coarse sweep: the iiwa's ridge (laws 6-8) engages steeply but continuously, so 160 steps do
    // not resolve it (Khatib: largest step 3.45e-2 of |τ| at 160, 9.1e-3 at 1280: 3.8x); 640 do (1.44e-2, then
    // 2.50e-3 at 5120 and 3.14e-4 at 40960: 8x, smooth).
    let cases: [(&str, Model, Task, Gains, Posture, usize); 3] = [
        ("sarcos", sarcos(), Task::default(), Gains::default(), &sarcos_q, 160),
        ("panda", panda(), Task::pose("panda_hand_tcp"), panda_gains(), &panda_q, 160),
        ("iiwa", iiwa(), Task::pose("lbr_iiwa_link_7"), iiwa_gains(), &iiwa_q, 640),
    ];
    for (name, model, task, gains, q_of, points) in cases {
        let x0 = kinematics(&model, &task, &q_of(0.0), &[0.0; 7]).x;
        let mut x_d = x0.clone();
        x_d[0] += 0.02;
        x_d[1] -= 0.01;
        x_d[2] -= 0.03;
        for law in Law::all() {
            let reports = assert_continuous(&format!("{law} {name}"), points, |p| torque(law, &model, &task, &gains, &q_of(p), &x_d));
            let regularised = |r: &StepReport| if law.paper_number() >= 6 { r.task_inertia_ridge > 0.0 } else { r.dls_damping > 0.0 };
            assert!(reports.iter().any(regularised), "{law} {name}: the sweep never crossed the threshold");
            assert!(!reports.iter().all(regularised), "{law} {name}: the sweep never left the regularised region");
        }
    }
}

/// The controller's model with the hand's inertia moved continuously from the true body (p = -1) a quarter of
/// the way (p = 1) to `bad`, a body with zero mass and a large first moment (as least-squares identification can
/// give), and the posture at which `M` turns indefinite along it.
struct IndefiniteSweep {
    name: &'static str,
    truth: Model,
    bad: Inertia,
    q: Vec<f64>,
    task: Task,
    gains: Gains,
}

impl IndefiniteSweep {
    fn cases() -> [IndefiniteSweep; 2] {
        let bad = |c: [f64; 3], i: f64| Inertia { mass: 0.0, first_moment: Vector3::from(c), rotational: Matrix3::identity() * i };
        [
            IndefiniteSweep {
                name: "sarcos",
                truth: sarcos(),
                bad: bad([0.4, 0.3, 0.0], 1e-3),
                q: Gains::default().q_rest,
                task: Task::default(),
                gains: Gains::default(),
            },
            IndefiniteSweep {
                name: "panda",
                truth: panda(),
                // the Panda's hand is twice as heavy: the same body turns M indefinite only with 4x the moment
                bad: bad([1.6, 1.2, 0.0], 1e-3),
                q: panda_gains().q_rest,
                task: Task::position("panda_hand_tcp"),
                gains: panda_gains(),
            },
        ]
    }

    fn model_at(&self, p: f64) -> Model {
        let hand = self.truth.joints()[6].inertia;
        let w = 0.125 * (p + 1.0);
        let body = Inertia {
            mass: (1.0 - w) * hand.mass + w * self.bad.mass,
            first_moment: hand.first_moment * (1.0 - w) + self.bad.first_moment * w,
            rotational: hand.rotational * (1.0 - w) + self.bad.rotational * w,
        };
        self.truth.clone().with_body_inertia_unchecked(6, body).unwrap()
    }

    /// The reference: 2-3 cm from the hand at the sweep's posture.
    fn x_d(&self) -> Vec<f64> {
        let x0 = kinematics(&self.truth, &self.task, &self.q, &[0.0; 7]).x;
        vec![x0[0] + 0.02, x0[1] - 0.01, x0[2] - 0.03]
    }

    /// Checks that `M(q)` goes from positive definite to indefinite along the sweep (λ_min relative to tr(M)/n).
    fn check_crosses(&self) {
        let relative_min = |m: &Model| {
            let mass = crba(m, &mut Data::new(m), &self.q).unwrap().clone();
            mass.clone().symmetric_eigenvalues().min() / (mass.trace() / 7.0)
        };
        let (first, last) = (relative_min(&self.model_at(-1.0)), relative_min(&self.model_at(1.0)));
        eprintln!("{}: λ_min(M) / (tr(M)/n) from {first:.2e} to {last:.2e}", self.name);
        assert!(first > 1e-3 && last < -5e-3, "{}: the sweep crosses λ_min = 0 ({first:e} to {last:e})", self.name);
    }
}

#[test]
fn torques_are_continuous_as_the_inertia_matrix_turns_indefinite() {
    // M(q_rest) goes from positive definite through the floor's threshold to indefinite, and laws 6-8, which
    // invert M, must follow without a jump.
    for sweep in IndefiniteSweep::cases() {
        sweep.check_crosses();
        let x_d = sweep.x_d();
        for law in [Law::Khatib, Law::Dyn1, Law::Dyn2] {
            // M turns nearly singular over about 5 % of the sweep (the exact J̄ is steep there, before the floor
            // starts): the sweep resolves it.
            let what = format!("{law} {}", sweep.name);
            let reports = assert_continuous(&what, 400, |p| torque(law, &sweep.model_at(p), &sweep.task, &sweep.gains, &sweep.q, &x_d));
            assert!(reports.first().unwrap().inertia_ridge == 0.0, "{what}: the true M needs no floor");
            assert!(reports.last().unwrap().inertia_ridge > 0.0, "{what}: the indefinite M is floored");
        }
    }
}

/// Position over orientation over the paper's posture, for `task`'s frame.
fn three_tasks(task: &Task, gains: &Gains) -> Vec<StackTask> {
    vec![
        StackTask::from_task(&Task::position(task.frame().to_string()), gains),
        StackTask::Orientation { frame: task.frame().to_string(), kp: gains.kp_orientation, kd: gains.kd_orientation },
        StackTask::paper_posture(gains),
    ]
}

/// τ of one step of `stack` (a frame task, then orientation `quat` if given, then posture) at `q` (the sweep's
/// velocity) towards `x_d` (3 or 7) and rest, with the frame task's damping and the inertia floor.
fn stack_torque(stack: &mut TaskStack, gains: &Gains, q: &[f64], x_d: &[f64], quat: Option<&[f64; 4]>) -> (Vec<f64>, (f64, f64)) {
    let n = q.len();
    let (v, zeros) = (vec![0.2; n], vec![0.0; n]);
    let m = if x_d.len() == 7 { 6 } else { 3 };
    let mut refs = vec![TaskReference::Frame { x_d, xdot_d: &[0.1; 6][..m], xddot_d: &[0.5; 6][..m] }];
    if let Some(quat) = quat {
        refs.push(TaskReference::Frame { x_d: quat, xdot_d: &zeros[..3], xddot_d: &zeros[..3] });
    }
    refs.push(TaskReference::Posture { q_d: &gains.q_rest, qdot_d: &zeros, qddot_d: &zeros });
    let mut tau = vec![0.0; n];
    stack.step(&StackInput { q, qdot: &v, references: &refs, preference: None }, &mut tau).unwrap();
    (tau, (stack.resolutions()[0].damping, stack.inertia_ridge()))
}

/// τ of one step of a fresh metric law, as [`torque`] for the paper's laws.
fn metric_torque(metric: Metric, model: &Model, task: &Task, gains: &Gains, q: &[f64], x_d: &[f64]) -> (Vec<f64>, StepReport) {
    let n = model.nv();
    let mut law = MetricLaw::new(model.clone(), task.clone(), gains.clone(), metric, Nominal::CompensatedAcceleration).unwrap();
    let (v, mut tau) = (vec![0.2; n], vec![0.0; n]);
    let (xdot_d, xddot_d) = (vec![0.1; task.dim()], vec![0.5; task.dim()]);
    law.step(&StepInput::new(q, &v, x_d, &xdot_d, &xddot_d, 0.002), &mut tau).unwrap_or_else(|e| panic!("{metric:?}: {e}"));
    (tau, law.report())
}

/// An orientation 0.3 rad off the hand's at `q`.
fn turned(model: &Model, task: &Task, q: &[f64]) -> [f64; 4] {
    let x = kinematics(model, &Task::pose(task.frame().to_string()), q, &[0.0; 7]).x;
    let r = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(x[3], x[4], x[5], x[6]));
    let rd = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.1)) * r;
    [rd.w, rd.i, rd.j, rd.k]
}

#[test]
fn stacks_and_metric_laws_are_continuous_through_a_singularity() {
    // The default arm's stretched elbow (σ_min(J) = 8 mm, as for the laws): τ of the stack of the hand position
    // over the posture at both levels and of the metric law with each metric has no jump. (Not the three-task
    // stack: at q_4 = 0 the hand pose loses a direction, an exact algorithmic singularity of the orientation
    // task below the position task, where the stack hands that direction to the posture task; see below.)
    let (model, task, gains) = (sarcos(), Task::default(), Gains::default());
    let q_of = |p: f64| vec![0.0, 0.0, 0.0, 1.2 * p, 0.0, 0.0, 0.0];
    let x0 = kinematics(&model, &task, &q_of(0.0), &[0.0; 7]).x;
    let x_d = [x0[0] + 0.02, x0[1] - 0.01, x0[2] - 0.03];
    for level in [StackLevel::Acceleration, StackLevel::Torque] {
        let tasks = vec![StackTask::from_task(&task, &gains), StackTask::paper_posture(&gains)];
        let mut stack = TaskStack::new(model.clone(), tasks, level, gains.regularization.clone()).unwrap();
        let reports = assert_continuous(&format!("stack {level:?} sarcos"), 160, |p| stack_torque(&mut stack, &gains, &q_of(p), &x_d, None));
        assert!(reports.iter().any(|r| r.0 > 0.0) && !reports.iter().all(|r| r.0 > 0.0), "stack {level:?}: the sweep crosses the threshold");
    }
    for metric in [Metric::InverseInertia, Metric::InverseInertiaSquared, Metric::Identity] {
        let reports = assert_continuous(&format!("{metric:?} sarcos"), 160, |p| metric_torque(metric, &model, &task, &gains, &q_of(p), &x_d));
        assert!(reports.iter().any(|r| r.task_inertia_ridge > 0.0), "{metric:?}: the sweep crosses the threshold");
        assert!(!reports.iter().all(|r| r.task_inertia_ridge > 0.0), "{metric:?}: the sweep leaves the damped region");
    }

    // The Panda straight up at p = 0, exactly singular for the hand pose (joints 1, 3, 5, 7 aligned, as for the
    // laws). The metric law factorises J M_λ⁻¹ Jᵀ whole, like the laws, and its τ has no jump. The stack of the
    // hand pose over the posture hands the lost direction to the posture task at p = 0 (the one discontinuity of
    // exact priorities, see stack/priority.rs), so its τ jumps there, but its damping λ² is continuous: the
    // schedule's limit at the singularity, not the λ² of the five directions left.
    let (model, gains) = (panda(), panda_gains());
    let task = Task::pose("panda_hand_tcp");
    let q_of = |p: f64| vec![0.0, 0.0, 0.0, -0.3 * p, 0.0, 0.3 * p, 0.0];
    let mut x_d = kinematics(&model, &task, &q_of(0.0), &[0.0; 7]).x;
    x_d[0] += 0.02;
    x_d[1] -= 0.01;
    x_d[2] -= 0.03;
    for metric in [Metric::InverseInertia, Metric::InverseInertiaSquared, Metric::Identity] {
        // W = I squares M⁻¹ in J M⁻² Jᵀ, whose damping then starts only within 1 % of the sweep of the singularity:
        // τ is steep there (33 N m at p = 0.01, back to 1.5 at p = 0), and the sweep resolves it
        let reports = assert_continuous(&format!("{metric:?} panda"), 400, |p| metric_torque(metric, &model, &task, &gains, &q_of(p), &x_d));
        assert!(reports.iter().any(|r| r.task_inertia_ridge > 0.0), "{metric:?} panda: the sweep crosses the threshold");
        assert!(!reports.iter().all(|r| r.task_inertia_ridge > 0.0), "{metric:?} panda: the sweep leaves the damped region");
    }
    for level in [StackLevel::Acceleration, StackLevel::Torque] {
        let tasks = vec![StackTask::from_task(&task, &gains), StackTask::paper_posture(&gains)];
        let mut stack = TaskStack::new(model.clone(), tasks, level, gains.regularization.clone()).unwrap();
        let (_, singular) = stack_torque(&mut stack, &gains, &q_of(0.0), &x_d, None);
        let rank = stack.resolutions()[0].rank;
        assert!(rank < 6, "{level:?}: straight up, the hand pose loses a direction (rank {rank})");
        let mut damping = |p: f64| (vec![stack_torque(&mut stack, &gains, &q_of(p), &x_d, None).1 .0], ());
        let (coarse, _) = largest_step(160, &mut damping);
        let (fine, _) = largest_step(8 * 160, &mut damping);
        eprintln!("stack {level:?} panda: rank {rank} and λ² {:.2e} at the singularity, λ²'s largest relative step {coarse:.2e}, {fine:.2e} at 8x", singular.0);
        assert!(singular.0 > 0.0 && fine < coarse / 4.0, "{level:?}: λ² jumps at the singularity ({coarse:e}, {fine:e})");
    }
}

#[test]
fn stacks_and_metric_laws_are_continuous_as_the_inertia_matrix_turns_indefinite() {
    for sweep in IndefiniteSweep::cases() {
        let x_d = sweep.x_d();
        let quat = turned(&sweep.truth, &sweep.task, &sweep.q);
        let what = format!("torque-level stack {}", sweep.name);
        let reports = assert_continuous(&what, 400, |p| {
            let tasks = three_tasks(&sweep.task, &sweep.gains);
            let mut stack = TaskStack::new(sweep.model_at(p), tasks, StackLevel::Torque, sweep.gains.regularization.clone()).unwrap();
            stack_torque(&mut stack, &sweep.gains, &sweep.q, &x_d, Some(&quat))
        });
        assert!(reports.first().unwrap().1 == 0.0 && reports.last().unwrap().1 > 0.0, "{what}: the floor switches on");
        for metric in [Metric::InverseInertia, Metric::InverseInertiaSquared, Metric::Identity] {
            let what = format!("{metric:?} {}", sweep.name);
            let reports = assert_continuous(&what, 400, |p| metric_torque(metric, &sweep.model_at(p), &sweep.task, &sweep.gains, &sweep.q, &x_d));
            assert!(reports.first().unwrap().inertia_ridge == 0.0 && reports.last().unwrap().inertia_ridge > 0.0, "{what}: the floor switches on");
        }
    }
}
