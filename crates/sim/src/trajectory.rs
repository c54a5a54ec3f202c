//! Task-space reference trajectories with analytic position, velocity and acceleration: the paper's figure-8,
//! a circle and a minimum-jerk point-to-point move.
//!
//! The periodic ones start smoothly from rest at their start point: the phase rate ramps from 0 to `2π/T` over
//! the first period with a quintic smoothstep, so `x_d`, `ẋ_d` and `ẍ_d` are continuous and start at
//! `(x_0, 0, 0)`. The ramp covers half a cycle; after it the motion is exactly periodic.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use crate::error::SimError;

/// The reference at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskSample {
    /// Desired position x_d (m).
    pub x: Vector3<f64>,
    /// Desired velocity ẋ_d (m/s).
    pub xd: Vector3<f64>,
    /// Desired acceleration ẍ_d (m/s²).
    pub xdd: Vector3<f64>,
}

/// The plane of a planar trajectory: two orthonormal directions in the world frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plane {
    /// The figure's horizontal axis (the figure-8's long side).
    pub horizontal: [f64; 3],
    /// The figure's vertical axis.
    pub vertical: [f64; 3],
}

impl Plane {
    /// The vertical plane facing along the horizontal direction `normal` (world frame; its z part is ignored):
    /// vertical axis world z, horizontal axis `n × z` with `n` the unit horizontal normal. Seen from the side
    /// `n` points away from (the robot's base, for [`crate::Robot::default_plane`]), the horizontal axis points
    /// to the right and the vertical one up; `horizontal × vertical = -n` points back at the viewer. `None`
    /// when `normal` has no horizontal part (below 1e-12 of its length), so no vertical plane faces it.
    ///
    /// The default arm's frontal plane (x, z) is the plane facing its base frame's forward axis y:
    /// `y × z = x`.
    pub fn facing(normal: [f64; 3]) -> Option<Plane> {
        let full = Vector3::from(normal).norm();
        let n = Vector3::new(normal[0], normal[1], 0.0);
        if !(n.norm() > 1e-12 * full) {
            return None;
        }
        let n = n / n.norm();
        let h = n.cross(&Vector3::z());
        Some(Plane { horizontal: [h.x, h.y, h.z], vertical: [0.0, 0.0, 1.0] })
    }

    /// The plane's right-handed frame as the columns of a rotation: horizontal, depth `vertical × horizontal`
    /// (away from the viewer, i.e. from the base for a plane facing it), vertical. The default arm's frontal
    /// plane gives the identity (x, y, z); the Panda's and the iiwa's default plane (-y, x, z). A contact
    /// obstacle is placed along these axes ([`crate::contact::Obstacle`]).
    pub fn frame(&self) -> Matrix3<f64> {
        let (h, v) = (Vector3::from(self.horizontal), Vector3::from(self.vertical));
        Matrix3::from_columns(&[h, v.cross(&h), v])
    }
}

/// Which trajectory, with its size and timing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TrajectoryConfig {
    /// A Lissajous figure-8 `p = x_0 + a sin θ h + b sin 2θ v`: 2a wide and 2b tall, through its start point at
    /// its centre. The paper runs it at 8, 4 and 2 s per cycle and gives no size: the default is 0.2 m x 0.1 m
    /// (a = 0.1, b = 0.05) in the vertical plane facing the robot's base ([`crate::Robot::default_plane`]; the
    /// default arm's frontal plane), which the default arm reaches with every joint at least 0.38 rad from its
    /// limits (see `models/sarcos_master_arm.urdf`).
    Figure8 {
        /// Half-width a (m).
        half_width: f64,
        /// Half-height b (m).
        half_height: f64,
        /// Period T (s per cycle).
        period: f64,
        /// Whole cycles after the start-up ramp.
        cycles: u32,
        /// The figure's plane; `None` (the default, absent in JSON) is the robot's
        /// [`crate::Robot::default_plane`], which every experiment writes into the configuration it records.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        plane: Option<Plane>,
    },
    /// A circle of radius r through its start point, `p = x_0 + r ((cos θ - 1) h + sin θ v)`.
    Circle {
        /// Radius r (m).
        radius: f64,
        /// Period T (s per cycle).
        period: f64,
        /// Whole cycles after the start-up ramp.
        cycles: u32,
        /// The circle's plane; `None` as for the figure-8.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        plane: Option<Plane>,
    },
    /// A minimum-jerk move `p = x_0 + d (10 s³ - 15 s⁴ + 6 s⁵)`, `s = t / T`, then a hold of the same length.
    MinimumJerk {
        /// Displacement d (m), world axes.
        displacement: [f64; 3],
        /// Move duration T (s).
        duration: f64,
    },
}

impl TrajectoryConfig {
    /// The paper's figure-8 with the default size and plane, at `period` seconds per cycle, two measured cycles.
    pub fn figure8(period: f64) -> Self {
        TrajectoryConfig::Figure8 { half_width: 0.1, half_height: 0.05, period, cycles: 2, plane: None }
    }

    /// Gives a planar trajectory without a plane the plane `default()` (called only then): what an experiment
    /// does with [`crate::Robot::default_plane`] before it runs and records the configuration.
    pub fn resolve_plane(&mut self, default: impl FnOnce() -> Result<Plane, SimError>) -> Result<(), SimError> {
        if let TrajectoryConfig::Figure8 { plane: plane @ None, .. } | TrajectoryConfig::Circle { plane: plane @ None, .. } = self {
            *plane = Some(default()?);
        }
        Ok(())
    }

    /// The frame its scene is placed in ([`Plane::frame`]; the base axes for the minimum-jerk move).
    pub fn scene_frame(&self) -> Matrix3<f64> {
        match self {
            TrajectoryConfig::Figure8 { plane: Some(p), .. } | TrajectoryConfig::Circle { plane: Some(p), .. } => p.frame(),
            _ => Matrix3::identity(),
        }
    }

    /// Whether this is a planar trajectory without its plane (see [`TrajectoryConfig::resolve_plane`]).
    pub fn needs_plane(&self) -> bool {
        matches!(self, TrajectoryConfig::Figure8 { plane: None, .. } | TrajectoryConfig::Circle { plane: None, .. })
    }

    /// The size of the reference's path (m): the larger side of the figure-8 (`2 max(a, b)`), the circle's
    /// diameter, the minimum-jerk move's length.
    pub fn size(&self) -> f64 {
        match self {
            TrajectoryConfig::Figure8 { half_width, half_height, .. } => 2.0 * half_width.max(*half_height),
            TrajectoryConfig::Circle { radius, .. } => 2.0 * radius,
            TrajectoryConfig::MinimumJerk { displacement, .. } => Vector3::from(*displacement).norm(),
        }
    }

    /// Checks sizes and times.
    pub fn validate(&self) -> Result<(), SimError> {
        let positive = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimError::InvalidConfig(format!("trajectory {what} must be positive and finite, got {v}")))
            }
        };
        let plane_ok = |p: &Option<Plane>| {
            let Some(p) = p else { return Ok(()) };
            let (h, v) = (Vector3::from(p.horizontal), Vector3::from(p.vertical));
            if (h.norm() - 1.0).abs() < 1e-9 && (v.norm() - 1.0).abs() < 1e-9 && h.dot(&v).abs() < 1e-9 {
                Ok(())
            } else {
                Err(SimError::InvalidConfig(format!("trajectory plane axes {h:?}, {v:?} must be orthonormal")))
            }
        };
        match self {
            TrajectoryConfig::Figure8 { half_width, half_height, period, cycles, plane } => {
                positive("half_width", *half_width)?;
                positive("half_height", *half_height)?;
                positive("period", *period)?;
                positive("cycles", f64::from(*cycles))?;
                plane_ok(plane)
            }
            TrajectoryConfig::Circle { radius, period, cycles, plane } => {
                positive("radius", *radius)?;
                positive("period", *period)?;
                positive("cycles", f64::from(*cycles))?;
                plane_ok(plane)
            }
            TrajectoryConfig::MinimumJerk { displacement, duration } => {
                positive("duration", *duration)?;
                if displacement.iter().all(|d| d.is_finite()) {
                    Ok(())
                } else {
                    Err(SimError::InvalidConfig("minimum-jerk displacement must be finite".into()))
                }
            }
        }
    }
}

/// A trajectory placed at its start point `x_0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    config: TrajectoryConfig,
    start: Vector3<f64>,
    /// The plane's horizontal and vertical axes (zero for the minimum-jerk move).
    axes: (Vector3<f64>, Vector3<f64>),
}

/// Phase θ, its rate and acceleration under the start-up ramp: `θ̇ = ω r(t/T)` for `t < T`, with the
/// smoothstep `r(s) = 10 s³ - 15 s⁴ + 6 s⁵`; `θ = ω T (2.5 s⁴ - 3 s⁵ + s⁶)` during the ramp, `θ(T) = π`.
fn ramped_phase(t: f64, period: f64) -> (f64, f64, f64) {
    let omega = 2.0 * PI / period;
    if t <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if t < period {
        let s = t / period;
        let (s2, s3) = (s * s, s * s * s);
        let theta = omega * period * (2.5 * s2 * s2 - 3.0 * s2 * s3 + s3 * s3);
        let rate = omega * (10.0 * s3 - 15.0 * s2 * s2 + 6.0 * s2 * s3);
        let acc = omega / period * (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2);
        (theta, rate, acc)
    } else {
        (PI + omega * (t - period), omega, 0.0)
    }
}

impl Trajectory {
    /// The trajectory `config` starting at `start` (world frame). A planar one needs its plane: without one,
    /// [`crate::Robot::trajectory`] gives it the robot's default.
    pub fn new(config: TrajectoryConfig, start: Vector3<f64>) -> Result<Self, SimError> {
        config.validate()?;
        let axes = match &config {
            TrajectoryConfig::Figure8 { plane, .. } | TrajectoryConfig::Circle { plane, .. } => {
                let p = plane.ok_or_else(|| {
                    SimError::InvalidConfig(
                        "trajectory.plane is not given: its default is the robot's (Robot::trajectory, Python \
                         Trajectory.for_robot), or give one"
                            .into(),
                    )
                })?;
                (Vector3::from(p.horizontal), Vector3::from(p.vertical))
            }
            TrajectoryConfig::MinimumJerk { .. } => (Vector3::zeros(), Vector3::zeros()),
        };
        Ok(Trajectory { config, start, axes })
    }

    /// The configuration.
    pub fn config(&self) -> &TrajectoryConfig {
        &self.config
    }

    /// Total duration of a run: the start-up ramp plus the measured cycles (or the move plus its hold).
    pub fn duration(&self) -> f64 {
        let (start, end) = self.measurement_window();
        end.max(start)
    }

    /// The interval over which tracking is measured: whole cycles after the one-period start-up ramp (or the
    /// whole move and hold).
    pub fn measurement_window(&self) -> (f64, f64) {
        match &self.config {
            TrajectoryConfig::Figure8 { period, cycles, .. } | TrajectoryConfig::Circle { period, cycles, .. } => {
                (*period, *period * (1.0 + f64::from(*cycles)))
            }
            TrajectoryConfig::MinimumJerk { duration, .. } => (0.0, 2.0 * duration),
        }
    }

    /// The period of a periodic trajectory.
    pub fn period(&self) -> Option<f64> {
        match &self.config {
            TrajectoryConfig::Figure8 { period, .. } | TrajectoryConfig::Circle { period, .. } => Some(*period),
            TrajectoryConfig::MinimumJerk { .. } => None,
        }
    }

    /// `x_d(t)`, `ẋ_d(t)`, `ẍ_d(t)`.
    pub fn sample(&self, t: f64) -> TaskSample {
        match &self.config {
            TrajectoryConfig::Figure8 { half_width: a, half_height: b, period, .. } => {
                let (th, w, dw) = ramped_phase(t, *period);
                let (h, v) = self.axes;
                let (s1, c1) = th.sin_cos();
                let (s2, c2) = (2.0 * th).sin_cos();
                // d/dt sin θ = cos θ θ̇ ;  d²/dt² sin θ = -sin θ θ̇² + cos θ θ̈
                let p = h * (a * s1) + v * (b * s2);
                let dp = h * (a * c1 * w) + v * (2.0 * b * c2 * w);
                let ddp = h * (a * (-s1 * w * w + c1 * dw)) + v * (2.0 * b * (-2.0 * s2 * w * w + c2 * dw));
                TaskSample { x: self.start + p, xd: dp, xdd: ddp }
            }
            TrajectoryConfig::Circle { radius: r, period, .. } => {
                let (th, w, dw) = ramped_phase(t, *period);
                let (h, v) = self.axes;
                let (s, c) = th.sin_cos();
                let p = h * (r * (c - 1.0)) + v * (r * s);
                let dp = h * (-r * s * w) + v * (r * c * w);
                let ddp = h * (r * (-c * w * w - s * dw)) + v * (r * (-s * w * w + c * dw));
                TaskSample { x: self.start + p, xd: dp, xdd: ddp }
            }
            TrajectoryConfig::MinimumJerk { displacement, duration } => {
                let d = Vector3::from(*displacement);
                let s = (t / duration).clamp(0.0, 1.0);
                let (s2, s3) = (s * s, s * s * s);
                let moving = t > 0.0 && t < *duration;
                let pos = 10.0 * s3 - 15.0 * s2 * s2 + 6.0 * s2 * s3;
                let vel = if moving { (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / duration } else { 0.0 };
                let acc = if moving { (60.0 * s - 180.0 * s2 + 120.0 * s3) / (duration * duration) } else { 0.0 };
                TaskSample { x: self.start + d * pos, xd: d * vel, xdd: d * acc }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XZ: Option<Plane> = Some(Plane { horizontal: [1.0, 0.0, 0.0], vertical: [0.0, 0.0, 1.0] });

    fn all() -> Vec<Trajectory> {
        let start = Vector3::new(0.4, 0.44, 0.02);
        let mut figure8 = TrajectoryConfig::figure8(2.0);
        figure8.resolve_plane(|| Ok(XZ.unwrap())).unwrap();
        vec![
            Trajectory::new(figure8, start).unwrap(),
            Trajectory::new(
                TrajectoryConfig::Circle { radius: 0.08, period: 3.0, cycles: 1, plane: XZ },
                start,
            )
            .unwrap(),
            Trajectory::new(TrajectoryConfig::MinimumJerk { displacement: [0.1, -0.05, 0.2], duration: 1.5 }, start)
                .unwrap(),
        ]
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let h = 1e-5;
        for traj in all() {
            let end = traj.duration();
            // Mid-points of a grid: no sample sits on the move's end, where the jerk (not the acceleration) jumps.
            for k in 0..200 {
                let t = end * (k as f64 + 0.5) / 200.0;
                let (a, b, c) = (traj.sample(t - h), traj.sample(t), traj.sample(t + h));
                let fd_v = (c.x - a.x) / (2.0 * h);
                let fd_a = (c.xd - a.xd) / (2.0 * h);
                assert!((fd_v - b.xd).norm() < 1e-7, "{:?} velocity at t = {t}", traj.config());
                assert!((fd_a - b.xdd).norm() < 1e-5, "{:?} acceleration at t = {t}: {fd_a:?} vs {:?}", traj.config(), b.xdd);
            }
        }
    }

    #[test]
    fn starts_at_rest_at_the_start_point_and_is_continuous() {
        for traj in all() {
            let s = traj.sample(0.0);
            assert!((s.x - traj.start).norm() < 1e-15);
            assert!(s.xd.norm() < 1e-15 && s.xdd.norm() < 1e-15);
            // No jump anywhere, in particular at the end of the ramp.
            let mut prev = traj.sample(0.0);
            let dt = 1e-4;
            let mut t = dt;
            while t < traj.duration() {
                let cur = traj.sample(t);
                assert!((cur.x - prev.x).norm() < 1e-3 && (cur.xd - prev.xd).norm() < 1e-2);
                assert!((cur.xdd - prev.xdd).norm() < 0.05, "acceleration jump at t = {t}");
                prev = cur;
                t += dt;
            }
        }
    }

    #[test]
    fn figure8_is_periodic_after_the_ramp_with_the_stated_size() {
        let traj = &all()[0];
        let (t0, t1) = traj.measurement_window();
        assert_eq!((t0, t1), (2.0, 6.0));
        let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
        for k in 0..1000 {
            let t = t0 + 2.0 * k as f64 / 1000.0;
            let (a, b) = (traj.sample(t), traj.sample(t + 2.0));
            assert!((a.x - b.x).norm() < 1e-12 && (a.xd - b.xd).norm() < 1e-12);
            lo = lo.inf(&a.x);
            hi = hi.sup(&a.x);
        }
        let size = hi - lo;
        assert!((size.x - 0.2).abs() < 1e-4 && size.y.abs() < 1e-15 && (size.z - 0.1).abs() < 1e-4, "{size:?}");
    }

    #[test]
    fn bad_configurations_are_rejected() {
        let start = Vector3::zeros();
        assert!(Trajectory::new(TrajectoryConfig::figure8(0.0), start).is_err());
        assert!(Trajectory::new(TrajectoryConfig::figure8(f64::NAN), start).is_err());
        let skew = TrajectoryConfig::Figure8 {
            half_width: 0.1,
            half_height: 0.05,
            period: 2.0,
            cycles: 1,
            plane: Some(Plane { horizontal: [1.0, 0.0, 0.0], vertical: [1.0, 0.0, 0.0] }),
        };
        assert!(Trajectory::new(skew, start).is_err());
        // A planar trajectory without its plane cannot be placed on its own.
        let err = Trajectory::new(TrajectoryConfig::figure8(2.0), start).unwrap_err().to_string();
        assert!(err.contains("trajectory.plane is not given"), "{err}");
    }

    #[test]
    fn the_plane_facing_a_direction_is_vertical_with_the_stated_handedness() {
        // The default arm's frontal plane faces its forward axis y.
        assert_eq!(Plane::facing([0.0, 1.0, 0.0]), XZ);
        // Facing +x (the Panda's and the iiwa's hand at rest): horizontal -y, to the right seen from the base.
        let p = Plane::facing([0.3, 0.0, 0.5]).unwrap();
        assert_eq!(p, Plane { horizontal: [0.0, -1.0, 0.0], vertical: [0.0, 0.0, 1.0] });
        let n = Vector3::new(1.0, 1.0, 0.0).normalize();
        let p = Plane::facing([1.0, 1.0, 2.0]).unwrap();
        let (h, v) = (Vector3::from(p.horizontal), Vector3::from(p.vertical));
        assert!((h.cross(&v) + n).norm() < 1e-15 && h.dot(&n).abs() < 1e-15 && (h.norm() - 1.0).abs() < 1e-15);
        // Straight up: no vertical plane faces it.
        assert_eq!(Plane::facing([0.0, 0.0, 1.0]), None);
        assert_eq!(Plane::facing([1e-14, 0.0, 1.0]), None);
        // The scene frame: the identity on the default arm's plane, right-handed on any.
        assert_eq!(XZ.unwrap().frame(), Matrix3::identity());
        let f = p.frame();
        assert!((f.determinant() - 1.0).abs() < 1e-15 && (f.transpose() * f - Matrix3::identity()).norm() < 1e-15);
        assert!((f.column(1) - n).norm() < 1e-15, "depth = the facing direction: {f}");
    }
}
