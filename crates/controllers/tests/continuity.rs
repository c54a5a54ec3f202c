//! τ is continuous across every regularisation threshold: sweeps through a singularity (the damping of `J†`,
//! the ridge on `J M_λ⁻¹ Jᵀ`) and through an inertia matrix that turns indefinite (the floor on `M`) show no
//! jump. The test is by refinement: for a continuous τ(p) the largest step-to-step change of a sweep shrinks in
//! proportion to the step, while a jump keeps its size at every resolution.

mod common;

use common::*;
use nalgebra::{Matrix3, Vector3};
use taskspace_controllers::{Gains, Law, StepReport, Task};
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
fn largest_step(points: usize, mut tau_at: impl FnMut(f64) -> (Vec<f64>, StepReport)) -> (f64, Vec<StepReport>) {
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
fn assert_continuous(what: &str, points: usize, mut tau_at: impl FnMut(f64) -> (Vec<f64>, StepReport)) -> Vec<StepReport> {
    let (coarse, reports) = largest_step(points, &mut tau_at);
    let (fine, _) = largest_step(8 * points, &mut tau_at);
    eprintln!("{what}: largest relative step {coarse:.2e} ({points} steps), {fine:.2e} ({} steps)", 8 * points);
    assert!(fine < coarse / 4.0, "{what}: τ jumps: the largest step is {coarse:.2e} of |τ| at {points} steps, {fine:.2e} at 8x");
    reports
}

#[test]
fn torques_are_continuous_through_a_singularity() {
    // The Panda's hand pose through q = 0, straight up and exactly singular (joints 1, 3, 5, 7 aligned), and the
    // default arm's hand position through its stretched elbow (σ_min(J) = 8 mm at q_4 = 0): the damping of J†
    // (laws 1-5) and the ridge on J M⁻¹ Jᵀ (laws 6-8) switch on and off along each sweep.
    let sarcos_q = |p: f64| vec![0.0, 0.0, 0.0, 1.2 * p, 0.0, 0.0, 0.0];
    let panda_q = |p: f64| vec![0.0, 0.0, 0.0, -0.3 * p, 0.0, 0.3 * p, 0.0];
    type Posture<'a> = &'a dyn Fn(f64) -> Vec<f64>;
    let cases: [(&str, Model, Task, Gains, Posture); 2] = [
        ("sarcos", sarcos(), Task::default(), Gains::default(), &sarcos_q),
        ("panda", panda(), Task::pose("panda_hand_tcp"), panda_gains(), &panda_q),
    ];
    for (name, model, task, gains, q_of) in cases {
        let x0 = kinematics(&model, &task, &q_of(0.0), &[0.0; 7]).x;
        let mut x_d = x0.clone();
        x_d[0] += 0.02;
        x_d[1] -= 0.01;
        x_d[2] -= 0.03;
        for law in Law::all() {
            let reports = assert_continuous(&format!("{law} {name}"), 160, |p| torque(law, &model, &task, &gains, &q_of(p), &x_d));
            let regularised = |r: &StepReport| if law.paper_number() >= 6 { r.task_inertia_ridge > 0.0 } else { r.dls_damping > 0.0 };
            assert!(reports.iter().any(regularised), "{law} {name}: the sweep never crossed the threshold");
            assert!(!reports.iter().all(regularised), "{law} {name}: the sweep never left the regularised region");
        }
    }
}

#[test]
fn torques_are_continuous_as_the_inertia_matrix_turns_indefinite() {
    // The hand's inertia moved continuously from the true body (p = -1) a quarter of the way to a body with zero
    // mass and a large first moment (as least-squares identification can give): M(q_rest) goes from positive
    // definite through the floor's threshold to indefinite, and laws 6-8, which invert M, must follow without a
    // jump.
    let truth = sarcos();
    let q = Gains::default().q_rest;
    let hand = truth.joints()[6].inertia;
    let bad = Inertia { mass: 0.0, first_moment: Vector3::new(0.4, 0.3, 0.0), rotational: Matrix3::identity() * 1e-3 };
    let model_at = |p: f64| {
        let w = 0.125 * (p + 1.0);
        let body = Inertia {
            mass: (1.0 - w) * hand.mass + w * bad.mass,
            first_moment: hand.first_moment * (1.0 - w) + bad.first_moment * w,
            rotational: hand.rotational * (1.0 - w) + bad.rotational * w,
        };
        truth.clone().with_body_inertia_unchecked(6, body).unwrap()
    };
    let min_eigenvalue = |m: &Model| crba(m, &mut Data::new(m), &q).unwrap().clone().symmetric_eigenvalues().min();
    assert!(min_eigenvalue(&model_at(-1.0)) > 1e-4 && min_eigenvalue(&model_at(1.0)) < -1e-3, "the sweep crosses λ_min = 0");
    let task = Task::default();
    let x0 = kinematics(&truth, &task, &q, &[0.0; 7]).x;
    let x_d = [x0[0] + 0.02, x0[1] - 0.01, x0[2] - 0.03];
    for law in [Law::Khatib, Law::Dyn1, Law::Dyn2] {
        // M turns nearly singular over about 5 % of the sweep (the exact J̄ is steep there, before the floor
        // starts): the sweep resolves it.
        let reports = assert_continuous(&format!("{law}"), 400, |p| torque(law, &model_at(p), &task, &Gains::default(), &q, &x_d));
        assert!(reports.first().unwrap().inertia_ridge == 0.0, "{law}: the true M needs no floor");
        assert!(reports.last().unwrap().inertia_ridge > 1e-3, "{law}: the indefinite M is floored");
    }
}
