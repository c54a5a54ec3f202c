//! Joint limits as constraints on the joint acceleration of one control step: [`Limits`].

use taskspace_dynamics::Model;

use crate::error::{check_len, ControlError};

/// The limits a [`crate::Constrained`] law respects, one entry per joint (`f64::INFINITY` or
/// `f64::NEG_INFINITY`: none).
///
/// * torque: `|τ_i| ≤ torque_i` (N m);
/// * velocity: `|q̇_i| ≤ velocity_i` (rad/s), at the end of the step: `(-velocity_i - q̇_i)/Δt ≤ q̈_i ≤ (velocity_i - q̇_i)/Δt`;
/// * position: `lower_i ≤ q_i ≤ upper_i` (rad), kept *viable*: after the step the joint must still be able to stop
///   before the limit with the deceleration `braking_i` (rad/s²). With `d = upper - q - Δt q̇` (the distance left
///   after a step without acceleration) and `v⁺ = q̇ + Δt q̈`, `q⁺ = q + Δt q̇ + ½ Δt² q̈`, the condition
///   `v⁺² ≤ 2 braking (upper - q⁺)` for `v⁺ ≥ 0` is `v⁺² + braking Δt v⁺ - braking (2 d + Δt q̇) ≤ 0`, i.e.
///   `q̈ ≤ (v_viable - q̇) / Δt` with `v_viable = ½ (-braking Δt + √(braking² Δt² + 4 braking (2 d + Δt q̇)))`
///   (the discrete-time bound of Del Prete, "Joint position and velocity bounds in discrete-time
///   acceleration/torque control of robot manipulators", IEEE RA-L 3(1), 2018). Where the square root's
///   argument is negative (the joint is already past the point of stopping) the bound is the one-step
///   `q̈ ≤ 2 d / Δt²` that returns the joint to the limit in one step. The lower limit is the mirror image.
///
/// `braking` must be a deceleration the torque limits can produce (with gravity), or the bounds can conflict
/// with the torque limits near a position limit: the constrained law then reports [`ControlError::LimitQp`].
#[derive(Clone, Debug, PartialEq)]
pub struct Limits {
    /// `|τ_i| ≤ torque_i` (N m), > 0.
    pub torque: Vec<f64>,
    /// `|q̇_i| ≤ velocity_i` (rad/s), > 0.
    pub velocity: Vec<f64>,
    /// Lower position limits (rad).
    pub lower: Vec<f64>,
    /// Upper position limits (rad), > lower.
    pub upper: Vec<f64>,
    /// The deceleration (rad/s²) kept in reserve to stop before a position limit, > 0.
    pub braking: Vec<f64>,
}

impl Limits {
    /// The URDF limits of `model` (effort, velocity, lower, upper), with the same `braking` deceleration for
    /// every joint.
    pub fn from_model(model: &Model, braking: f64) -> Self {
        let joints = model.joints();
        Limits {
            torque: joints.iter().map(|j| j.limits.effort).collect(),
            velocity: joints.iter().map(|j| j.limits.velocity).collect(),
            lower: joints.iter().map(|j| j.limits.lower).collect(),
            upper: joints.iter().map(|j| j.limits.upper).collect(),
            braking: vec![braking; model.nv()],
        }
    }

    /// Checks the lengths (n each) and the values: torque, velocity, braking positive (or infinite),
    /// `lower < upper`, none NaN.
    pub fn validate(&self, n: usize) -> Result<(), ControlError> {
        for (name, v) in [
            ("limits.torque", &self.torque),
            ("limits.velocity", &self.velocity),
            ("limits.lower", &self.lower),
            ("limits.upper", &self.upper),
            ("limits.braking", &self.braking),
        ] {
            check_len(name, v.len(), n)?;
        }
        let bad = |name, joint, value, reason| Err(ControlError::InvalidLimit { name, joint, value, reason });
        for i in 0..n {
            for (name, value) in [("limits.torque", self.torque[i]), ("limits.velocity", self.velocity[i]), ("limits.braking", self.braking[i])] {
                if !(value > 0.0) {
                    return bad(name, i, value, "must be > 0 (infinity: no limit)");
                }
            }
            if self.lower[i].is_nan() || self.upper[i].is_nan() || !(self.lower[i] < self.upper[i]) {
                return bad("limits.lower", i, self.lower[i], "must be below limits.upper");
            }
            if self.braking[i].is_infinite() && (self.lower[i].is_finite() || self.upper[i].is_finite()) {
                return bad("limits.braking", i, self.braking[i], "must be finite for a joint with position limits");
            }
        }
        Ok(())
    }

    /// Whether joint `i`'s acceleration is bounded above and below by [`Limits::acceleration_bounds`] (a finite
    /// velocity limit bounds both sides, a finite upper or lower position limit one each).
    pub(crate) fn bounds_acceleration(&self, i: usize) -> (bool, bool) {
        let v = self.velocity[i].is_finite();
        (v || self.lower[i].is_finite(), v || self.upper[i].is_finite())
    }

    /// The bounds `(lo, hi)` on `q̈_i` that keep joint `i`'s velocity and position limits at `(q, q̇)` over
    /// a step `dt` (see the type's documentation); `±∞` where there is none.
    pub(crate) fn acceleration_bounds(&self, i: usize, q: f64, qdot: f64, dt: f64) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let v_max = self.velocity[i];
        if v_max.is_finite() {
            hi = hi.min((v_max - qdot) / dt);
            lo = lo.max((-v_max - qdot) / dt);
        }
        let b = self.braking[i];
        if self.upper[i].is_finite() {
            hi = hi.min(viable_acceleration(self.upper[i] - q, qdot, b, dt));
        }
        if self.lower[i].is_finite() {
            // the mirror image: distance q - lower, velocity towards the limit -q̇
            lo = lo.max(-viable_acceleration(q - self.lower[i], -qdot, b, dt));
        }
        (lo, hi)
    }
}

/// The largest acceleration towards a limit at `distance` ahead, approached at `speed`, after which the joint can
/// still stop with `braking` (see [`Limits`]).
fn viable_acceleration(distance: f64, speed: f64, braking: f64, dt: f64) -> f64 {
    let d = distance - dt * speed;
    let disc = braking * braking * dt * dt + 4.0 * braking * (2.0 * d + dt * speed);
    if disc >= 0.0 {
        let v_viable = 0.5 * (-braking * dt + disc.sqrt());
        (v_viable - speed) / dt
    } else {
        2.0 * d / (dt * dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Braking from the bound's largest acceleration, the joint stops before the limit (simulated exactly in
    /// discrete time with the bound reapplied each step), and the bound is the velocity one far from the limit.
    #[test]
    fn the_position_bound_stops_the_joint_before_the_limit() {
        let limits = Limits { torque: vec![10.0], velocity: vec![2.0], lower: vec![-1.0], upper: vec![1.0], braking: vec![20.0] };
        let dt = 0.002;
        for (q0, v0) in [(0.0_f64, 2.0_f64), (0.9, 1.9), (0.99, 0.5), (-0.5, -2.0)] {
            let (mut q, mut v) = (q0, v0);
            let mut peak: f64 = q0.abs();
            for _ in 0..2000 {
                // always push into the limit as hard as the bounds allow
                let (lo, hi) = limits.acceleration_bounds(0, q, v, dt);
                assert!(lo <= hi + 1e-9, "viable at q = {q}, v = {v}: [{lo}, {hi}]");
                let a = if v0 > 0.0 { hi.min(50.0) } else { lo.max(-50.0) };
                q += dt * v + 0.5 * dt * dt * a;
                v += dt * a;
                peak = peak.max(q.abs());
                assert!(v.abs() <= 2.0 + 1e-9, "velocity limit: {v}");
            }
            assert!(peak <= 1.0 + 1e-12, "start ({q0}, {v0}): reached {peak}");
            assert!(peak > 0.999, "start ({q0}, {v0}): got to {peak} only, the bound is not needlessly tight");
        }
        let (lo, hi) = limits.acceleration_bounds(0, 0.0, 0.0, dt);
        assert_eq!((lo, hi), (-1000.0, 1000.0));
    }
}
