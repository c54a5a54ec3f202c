//! An actuator replayed against a recorded run: the torque the actuators of a plant configuration would have
//! delivered under a log's commands while the joints moved as the log says. This is how a log identifies an
//! actuator whose torque is no closed-form function of the command (the hydraulic servo: its pressures, spool
//! and chamber volumes follow the joint's motion; `taskspace.twin.identify_hydraulic` fits its bandwidth with
//! it): the joint motion is given, not simulated, so the replay measures the actuator alone.
//!
//! ```text
//! row k of the log:  q_k, q̇_k (the joint state at t_k = k T), c_k = sat(τ_cmd,k) held over [t_k, t_k+1)
//! inside a period:   q(t), q̇(t) linear from (q_k, q̇_k) to (q_k+1, q̇_k+1) over the plant steps h = T / m
//! start:             the actuator's steady state delivering τ_0 at (q_0, q̇_0) (`Actuator::reset`)
//! output row k:      the delivered torque at t_k (row 0: the reset's, which equals τ_0 unless out of reach)
//! ```
//!
//! Each plant step advances the actuator exactly as the plant's `finish_step` does after a rigid-body step (the
//! first-order valve by its exact exponential, the servo's spool and pressures over the step's joint motion), so
//! a run's own record, replayed, gives back its delivered torque up to the linear interpolation of the motion
//! inside a control period (tested in `crates/sim/tests/replay.rs`).

use taskspace_dynamics::Model;

use crate::actuator::{Actuator, Joints};
use crate::error::{check_input, SimError};
use crate::plant::PlantConfig;

/// A recorded run: `rows` samples, `period` seconds apart, each of `nv` values per signal, row-major.
#[derive(Clone, Copy, Debug)]
pub struct RecordedRun<'a> {
    /// The sample period `T` (s): a whole number of the plant's steps.
    pub period: f64,
    /// Joint positions, `rows x nv` (rad).
    pub q: &'a [f64],
    /// Joint velocities, `rows x nv` (rad/s).
    pub v: &'a [f64],
    /// The torque commands, `rows x nv` (N m), each held until the next sample (the last row is not used).
    pub command: &'a [f64],
    /// The delivered torque at the first sample (N m), `nv`.
    pub start_torque: &'a [f64],
}

/// The torque the actuators of `plant` deliver to `model`'s joints over `run` (module documentation), `rows x nv`
/// row-major. Errors: a configuration the plant refuses, signals of mismatched lengths or not finite, a period
/// that is not a whole number of plant steps, an actuator whose torque stops being finite.
pub fn replay_actuator(model: &Model, plant: &PlantConfig, run: &RecordedRun<'_>) -> Result<Vec<f64>, SimError> {
    plant.validate()?;
    let n = model.nv();
    if n == 0 || run.q.is_empty() || run.q.len() % n != 0 {
        return Err(SimError::InvalidConfig(format!(
            "replay_actuator: q must hold whole rows of the model's {n} joints and at least one, got {} values",
            run.q.len()
        )));
    }
    let rows = run.q.len() / n;
    check_input("q", run.q, rows * n)?;
    check_input("v", run.v, rows * n)?;
    check_input("command", run.command, rows * n)?;
    check_input("start_torque", run.start_torque, n)?;
    if !(run.period.is_finite() && run.period > 0.0) {
        return Err(SimError::InvalidConfig(format!("replay_actuator: the period must be finite and > 0, got {}", run.period)));
    }
    let h = 1.0 / plant.rate_hz;
    let steps = crate::actuator::whole_steps(run.period, h)?;
    let mut actuator = Actuator::new(model, plant)?;
    let joints = Joints::new(model, plant);
    fn row(x: &[f64], k: usize, n: usize) -> &[f64] {
        &x[k * n..(k + 1) * n]
    }
    let mut tau = run.start_torque.to_vec();
    actuator.reset(row(run.q, 0, n), row(run.v, 0, n), &mut tau);
    let mut out = Vec::with_capacity(rows * n);
    out.extend_from_slice(&tau);
    let (mut held, mut q0, mut v0, mut q1, mut v1) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for k in 0..rows - 1 {
        joints.saturate(row(run.command, k, n), &mut held);
        let (qa, qb, va, vb) = (row(run.q, k, n), row(run.q, k + 1, n), row(run.v, k, n), row(run.v, k + 1, n));
        for s in 0..steps {
            let (f0, f1) = (s as f64 / steps as f64, (s + 1) as f64 / steps as f64);
            for i in 0..n {
                q0[i] = qa[i] + f0 * (qb[i] - qa[i]);
                v0[i] = va[i] + f0 * (vb[i] - va[i]);
                q1[i] = qa[i] + f1 * (qb[i] - qa[i]);
                v1[i] = va[i] + f1 * (vb[i] - va[i]);
            }
            actuator.finish_step(h, false, &held, (&q0, &v0), (&q1, &v1), &mut tau);
        }
        if let Some(i) = tau.iter().position(|t| !t.is_finite()) {
            return Err(SimError::Diverged {
                time: (k + 1) as f64 * run.period,
                reason: format!("the replayed torque of joint '{}' is not finite", model.joints()[i].name),
            });
        }
        out.extend_from_slice(&tau);
    }
    Ok(out)
}
