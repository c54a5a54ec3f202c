//! Contact scenarios and their metrics: a rigid obstacle that blocks the end-effector for part of the run and
//! then moves away, and an external push on a link for a time window (paper, introduction: a controller must cope
//! with unforeseen impacts and contact without integrator windup). Only the rapier plant
//! ([`crate::RapierPlant`]) simulates them.
//!
//! Metrics of a run ([`ContactMetrics::compute`]):
//! - peak contact force: the largest contact force between the end-effector sphere and the obstacle (N);
//! - peak joint torque: the largest `|τ_cmd,i|` the controller asked for (N m; the valves saturate it);
//! - recovery time: from the end of the disturbance (obstacle starts to retreat, or push ends) until `|e|` falls
//!   below [`RECOVERY_THRESHOLD`] and stays there to the end of the run (s; `None` if it never does);
//! - windup: the largest `|q_r - q|` of law 1's integrated reference posture (rad; `None` for the other laws,
//!   which integrate nothing).

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::metrics::TimeSeries;

/// Task error (m) below which tracking counts as recovered.
pub const RECOVERY_THRESHOLD: f64 = 0.005;

/// A box that blocks the end-effector: placed at `offset` from the task point at the rest posture (where every
/// trajectory starts), along the axes of the trajectory's plane ([`crate::Plane::frame`]: horizontal, depth away
/// from the base, vertical; the base axes x, y, z on the default arm and for a trajectory without a plane), so
/// it blocks the same part of the path on any arm; static until `release_time`, then retreating by `retreat`
/// over `retreat_duration` (quintic smoothstep), a kinematic body whose motion the arm cannot change.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Centre of the box at the start relative to the task point at the rest posture, along the plane's axes
    /// (horizontal, depth, vertical; m).
    pub offset: [f64; 3],
    /// Half extents of the box along the plane's axes (m).
    pub half_extents: [f64; 3],
    /// Time at which it starts to move away (s).
    pub release_time: f64,
    /// Displacement of the retreat along the plane's axes (m).
    pub retreat: [f64; 3],
    /// Duration of the retreat (s).
    pub retreat_duration: f64,
    /// Radius of the sphere around the task point that collides with it (m).
    pub contact_radius: f64,
}

impl Obstacle {
    /// The centre of the box at time `t` (base frame, m), for a task point at `rest_point` at the rest posture
    /// and the plane's axes `axes` (the columns of [`crate::Plane::frame`]).
    pub fn center_at(&self, rest_point: &[f64; 3], axes: &Matrix3<f64>, t: f64) -> [f64; 3] {
        let s = ((t - self.release_time) / self.retreat_duration).clamp(0.0, 1.0);
        let r = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        let c = Vector3::from(*rest_point) + axes * (Vector3::from(self.offset) + Vector3::from(self.retreat) * r);
        [c.x, c.y, c.z]
    }

    /// When the disturbance ends: the obstacle starts to move away.
    pub fn end(&self) -> f64 {
        self.release_time
    }

    /// Checks every number.
    pub fn validate(&self) -> Result<(), SimError> {
        let finite = self.offset.iter().chain(&self.retreat).all(|x| x.is_finite()) && self.release_time.is_finite();
        let positive = self.half_extents.iter().all(|&h| h.is_finite() && h > 0.0)
            && self.retreat_duration.is_finite()
            && self.retreat_duration > 0.0
            && self.contact_radius.is_finite()
            && self.contact_radius > 0.0;
        if finite && positive {
            Ok(())
        } else {
            Err(SimError::InvalidConfig(format!("obstacle needs finite numbers, positive sizes and durations: {self:?}")))
        }
    }
}

/// A constant force on a link during `[start, start + duration)`, applied at the body's centre of mass.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// A link (frame) of the robot carried by a moving body, e.g. `R_EB_link` (the forearm).
    pub link: String,
    /// The force in the base frame (N).
    pub force: [f64; 3],
    /// Start (s).
    pub start: f64,
    /// Duration (s).
    pub duration: f64,
}

impl Push {
    /// Whether the push acts at time `t`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.start + self.duration
    }

    /// When the disturbance ends.
    pub fn end(&self) -> f64 {
        self.start + self.duration
    }

    /// Checks every number.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.force.iter().all(|f| f.is_finite()) && self.start.is_finite() && self.duration.is_finite() && self.duration > 0.0 {
            Ok(())
        } else {
            Err(SimError::InvalidConfig(format!("push needs a finite force and start and a positive duration: {self:?}")))
        }
    }
}

fn yes() -> bool {
    true
}

/// The four contact metrics of a run (see the [module documentation](self)), and whether contact happened.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactMetrics {
    /// Whether the disturbance acted at all: the obstacle touched the end-effector (some contact force above
    /// zero), or the push started before the run ended. `false` says "no contact happened" (an obstacle out of
    /// the hand's reach): the other metrics are then those of an undisturbed run, not a success.
    #[serde(default = "yes")]
    pub disturbed: bool,
    /// Largest contact force on the end-effector (N).
    pub peak_contact_force: f64,
    /// Largest commanded joint torque `|τ_cmd,i|` (N m).
    pub peak_torque: f64,
    /// Time from the end of the disturbance until `|e|` stays below [`RECOVERY_THRESHOLD`] (s).
    pub recovery_time: Option<f64>,
    /// Largest `|q_r - q|` of law 1 (rad), `None` for the laws without an integrated reference.
    pub windup: Option<f64>,
}

impl ContactMetrics {
    /// The metrics of `series` for a disturbance that ended at `disturbance_end` (s); `push_start` is the start
    /// of a push, if there is one. A run that stopped early (diverged) has no recovery time.
    pub fn compute(series: &TimeSeries, disturbance_end: f64, push_start: Option<f64>, diverged: bool) -> ContactMetrics {
        let peak_contact_force = series.contact_force.iter().fold(0.0, |m: f64, f| m.max(*f));
        let pushed = push_start.is_some_and(|start| series.t.last().is_some_and(|&end| start <= end));
        let disturbed = peak_contact_force > 0.0 || pushed;
        let peak_torque = series.tau_cmd.iter().fold(0.0, |m: f64, t| m.max(t.abs()));
        let err = |k: usize| series.e[3 * k..3 * k + 3].iter().map(|e| e * e).sum::<f64>().sqrt();
        let recovery_time = if diverged || series.is_empty() {
            None
        } else {
            // The last sample above the threshold; recovered just after it.
            match (0..series.len()).rev().find(|&k| err(k) > RECOVERY_THRESHOLD) {
                None => Some(0.0),
                Some(k) if k + 1 < series.len() => Some((series.t[k + 1] - disturbance_end).max(0.0)),
                Some(_) => None,
            }
        };
        let windup = if series.windup.is_empty() { None } else { Some(series.windup.iter().fold(0.0, |m: f64, w| m.max(*w))) };
        ContactMetrics { disturbed, peak_contact_force, peak_torque, recovery_time, windup }
    }
}
