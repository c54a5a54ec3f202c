//! Sensing: joint encoders (white noise, optionally an ADC's quantisation over the joint range), joint
//! velocity from a noisy velocity sensor or by filtered differentiation of the measured angle, the controller's
//! computation and transport delay, and an optional task-space position sensor at a slow rate with a delay (the
//! paper's "60 Hz vision"). One file per sensor:
//!
//! | sensor | file |
//! |---|---|
//! | encoders: noise, quantisation | `encoder.rs` |
//! | velocity by filtered differences | `velocity.rs` |
//! | task-space vision | `vision.rs` |
//! | computation and transport delay | `delay.rs` |
//!
//! Every read draws from one seeded stream, in a fixed order (joint angles, then velocities, then vision), so
//! a seed gives the same run.

mod delay;
mod encoder;
mod velocity;
mod vision;

pub use vision::VisionConfig;

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use taskspace_dynamics::Model;

use crate::error::SimError;
use delay::Delay;
use encoder::Encoders;
use velocity::DifferencedVelocity;
use vision::Vision;

/// Sensor noise, resolution, filtering, delay and rates. The default is perfect joint sensing without delay and
/// no vision.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    /// Standard deviation of the joint position noise (rad).
    pub q_noise_std: f64,
    /// Standard deviation of the joint velocity noise (rad/s), when velocities are measured.
    pub v_noise_std: f64,
    /// Measure velocities by backward differences of the measured positions instead of a velocity sensor.
    pub velocity_from_differences: bool,
    /// Cut-off (Hz) of the first-order low-pass on the differenced velocity; 0 (the default) for none. Only
    /// with `velocity_from_differences`.
    pub velocity_filter_hz: f64,
    /// Resolution of the joint-angle ADC in bits over each joint's range (`Δ = range / 2^bits`); 0 (the
    /// default) for no quantisation. Needs finite joint limits.
    pub adc_bits: u32,
    /// Control periods between taking the joint measurement and the law using it (computation and transport
    /// delay); default 0.
    pub delay_periods: usize,
    /// Task-space feedback from a slow sensor instead of forward kinematics of the measured q.
    pub vision: Option<VisionConfig>,
}

impl SensorConfig {
    /// Checks every number.
    pub fn validate(&self) -> Result<(), SimError> {
        let nonneg = |what: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(SimError::InvalidConfig(format!("sensor {what} must be finite and >= 0, got {v}")))
            }
        };
        nonneg("q_noise_std", self.q_noise_std)?;
        nonneg("v_noise_std", self.v_noise_std)?;
        nonneg("velocity_filter_hz", self.velocity_filter_hz)?;
        if self.velocity_filter_hz > 0.0 && !self.velocity_from_differences {
            return Err(SimError::InvalidConfig(
                "sensor velocity_filter_hz filters differenced velocities: it needs velocity_from_differences".into(),
            ));
        }
        if !(1..=32).contains(&self.adc_bits) && self.adc_bits != 0 {
            return Err(SimError::InvalidConfig(format!("sensor adc_bits must be 0 (none) or 1-32, got {}", self.adc_bits)));
        }
        if let Some(v) = &self.vision {
            nonneg("vision delay", v.delay)?;
            nonneg("vision noise_std", v.noise_std)?;
            if !(v.rate_hz.is_finite() && v.rate_hz > 0.0) {
                return Err(SimError::InvalidConfig(format!("vision rate must be positive, got {}", v.rate_hz)));
            }
        }
        Ok(())
    }
}

/// One task-space measurement delivered to the controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskMeasurement {
    /// Measured position (m).
    pub x: Vector3<f64>,
    /// Measured velocity (m/s).
    pub xd: Vector3<f64>,
}

/// The sensors of one run, with their own seeded noise.
#[derive(Clone, Debug)]
pub struct Sensors {
    config: SensorConfig,
    rng: ChaCha8Rng,
    encoders: Encoders,
    differences: DifferencedVelocity,
    delay: Delay,
    vision: Vision,
    q: Vec<f64>,
    v: Vec<f64>,
}

pub(crate) fn gaussian(rng: &mut ChaCha8Rng, std: f64) -> f64 {
    if std == 0.0 {
        0.0
    } else {
        Normal::new(0.0, std).map(|d| d.sample(rng)).unwrap_or(0.0)
    }
}

impl Sensors {
    /// Sensors for `n` joints, seeded; without quantisation (`adc_bits = 0`, else see [`Sensors::for_model`]).
    pub fn new(config: SensorConfig, n: usize, seed: u64) -> Result<Self, SimError> {
        if config.adc_bits != 0 {
            return Err(SimError::InvalidConfig(
                "sensor adc_bits quantises over the joint ranges: build the sensors with Sensors::for_model".into(),
            ));
        }
        Self::build(config, &vec![(0.0, 0.0); n], seed)
    }

    /// Sensors for `model`'s joints, seeded, the ADC over each joint's range.
    pub fn for_model(config: SensorConfig, model: &Model, seed: u64) -> Result<Self, SimError> {
        let ranges: Vec<(f64, f64)> = model.joints().iter().map(|j| (j.limits.lower, j.limits.upper)).collect();
        if config.adc_bits != 0 {
            if let Some(j) = model.joints().iter().find(|j| !(j.limits.lower.is_finite() && j.limits.upper.is_finite() && j.limits.upper > j.limits.lower)) {
                return Err(SimError::InvalidConfig(format!(
                    "sensor adc_bits quantises over the joint range, but joint '{}' has the range [{}, {}]",
                    j.name, j.limits.lower, j.limits.upper
                )));
            }
        }
        Self::build(config, &ranges, seed)
    }

    fn build(config: SensorConfig, ranges: &[(f64, f64)], seed: u64) -> Result<Self, SimError> {
        config.validate()?;
        let n = ranges.len();
        Ok(Sensors {
            encoders: Encoders::new(config.q_noise_std, config.adc_bits, ranges),
            differences: DifferencedVelocity::new(config.velocity_filter_hz),
            delay: Delay::new(config.delay_periods),
            vision: Vision::default(),
            config,
            rng: ChaCha8Rng::seed_from_u64(seed),
            q: vec![0.0; n],
            v: vec![0.0; n],
        })
    }

    /// The ADC quantum of each joint (rad); empty without quantisation.
    pub fn resolution(&self) -> Vec<f64> {
        self.encoders.resolution().collect()
    }

    /// Reads the joints, `dt` after the previous read: fills the measured q and q̇ the law receives (after the
    /// delay).
    pub fn read_joints(&mut self, q_true: &[f64], v_true: &[f64], dt: f64) {
        self.encoders.read(&mut self.rng, q_true, &mut self.q);
        if self.config.velocity_from_differences {
            self.differences.read(&self.q, v_true, dt, &mut self.v);
        } else {
            for i in 0..self.v.len() {
                self.v[i] = v_true[i] + gaussian(&mut self.rng, self.config.v_noise_std);
            }
        }
        self.delay.deliver(&mut self.q, &mut self.v);
    }

    /// Lets the task sensor see the true task position at time `t`; returns what it delivers now (`None`
    /// without a task sensor, or before its first delivery).
    pub fn read_task(&mut self, t: f64, x_true: &Vector3<f64>) -> Option<TaskMeasurement> {
        let vision = self.config.vision.as_ref()?;
        self.vision.read(vision, &mut self.rng, t, x_true)
    }

    /// The measured joint positions of the last read.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// The measured joint velocities of the last read.
    pub fn v(&self) -> &[f64] {
        &self.v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_sensing_passes_the_truth_through() {
        let mut s = Sensors::new(SensorConfig::default(), 2, 0).unwrap();
        s.read_joints(&[0.1, 0.2], &[0.3, 0.4], 0.002);
        assert_eq!((s.q(), s.v()), (&[0.1, 0.2][..], &[0.3, 0.4][..]));
        assert!(s.read_task(0.0, &Vector3::zeros()).is_none());
    }

    #[test]
    fn noise_has_the_configured_spread_and_is_reproducible() {
        let config = SensorConfig { q_noise_std: 0.01, v_noise_std: 0.1, ..Default::default() };
        let mut a = Sensors::new(config.clone(), 1, 42).unwrap();
        let mut b = Sensors::new(config, 1, 42).unwrap();
        let (mut sq, mut sv) = (0.0, 0.0);
        let n = 20000;
        for _ in 0..n {
            a.read_joints(&[0.0], &[0.0], 0.002);
            b.read_joints(&[0.0], &[0.0], 0.002);
            assert_eq!(a.q(), b.q());
            sq += a.q()[0] * a.q()[0];
            sv += a.v()[0] * a.v()[0];
        }
        assert!(((sq / n as f64).sqrt() - 0.01).abs() < 0.0005);
        assert!(((sv / n as f64).sqrt() - 0.1).abs() < 0.005);
    }

    #[test]
    fn velocity_from_differences_of_positions() {
        let config = SensorConfig { velocity_from_differences: true, ..Default::default() };
        let mut s = Sensors::new(config, 1, 0).unwrap();
        // A moving start reads its velocity on the first sample, not 0; a start at rest reads 0.
        s.read_joints(&[1.0], &[5.0], 0.01);
        assert_eq!(s.v(), &[5.0]);
        s.read_joints(&[1.02], &[5.0], 0.01);
        assert!((s.v()[0] - 2.0).abs() < 1e-12);
        let mut rest = Sensors::new(SensorConfig { velocity_from_differences: true, ..Default::default() }, 1, 0).unwrap();
        rest.read_joints(&[1.0], &[0.0], 0.01);
        assert_eq!(rest.v(), &[0.0]);
    }

    #[test]
    fn the_filtered_difference_is_a_first_order_low_pass_of_the_difference() {
        // A ramp of 2 rad/s after a start at rest: the filtered velocity approaches 2 as 1 - e^{-2π f_c t}.
        let (f_c, dt) = (50.0, 0.002);
        let config = SensorConfig { velocity_from_differences: true, velocity_filter_hz: f_c, ..Default::default() };
        let mut s = Sensors::new(config, 1, 0).unwrap();
        s.read_joints(&[0.0], &[0.0], dt);
        for k in 1..=20 {
            s.read_joints(&[2.0 * k as f64 * dt], &[2.0], dt);
            let expected = 2.0 * (1.0 - (-2.0 * std::f64::consts::PI * f_c * k as f64 * dt).exp());
            assert!((s.v()[0] - expected).abs() < 1e-12, "k {k}: {} vs {expected}", s.v()[0]);
        }
        // A moving start is primed at its velocity: no transient at all.
        let mut moving = Sensors::new(SensorConfig { velocity_from_differences: true, velocity_filter_hz: f_c, ..Default::default() }, 1, 0).unwrap();
        for k in 0..5 {
            moving.read_joints(&[2.0 * k as f64 * dt], &[2.0], dt);
            assert!((moving.v()[0] - 2.0).abs() < 1e-9);
        }
    }

    #[test]
    fn the_adc_quantises_over_the_joint_range() {
        let model = taskspace_dynamics::Model::from_urdf_str(include_str!("../../../../models/sarcos_master_arm.urdf")).unwrap();
        let config = SensorConfig { adc_bits: 12, ..Default::default() };
        let mut s = Sensors::for_model(config.clone(), &model, 0).unwrap();
        let lower: Vec<f64> = model.joints().iter().map(|j| j.limits.lower).collect();
        let step: Vec<f64> = model.joints().iter().map(|j| (j.limits.upper - j.limits.lower) / 4096.0).collect();
        assert_eq!(s.resolution(), step);
        let q: Vec<f64> = lower.iter().zip(&step).map(|(l, d)| l + 100.4 * d).collect();
        s.read_joints(&q, &[0.0; 7], 0.002);
        for i in 0..7 {
            assert!((s.q()[i] - (lower[i] + 100.0 * step[i])).abs() < 1e-12);
            assert!((s.q()[i] - q[i]).abs() <= 0.5 * step[i] + 1e-15);
        }
        // Without the ranges, or on a continuous joint, quantisation is an error that says so.
        assert!(Sensors::new(config.clone(), 7, 0).unwrap_err().to_string().contains("Sensors::for_model"));
        assert!(SensorConfig { adc_bits: 40, ..Default::default() }.validate().is_err());
    }

    #[test]
    fn the_delay_hands_the_law_the_measurement_of_periods_ago() {
        let config = SensorConfig { delay_periods: 2, ..Default::default() };
        let mut s = Sensors::new(config, 1, 0).unwrap();
        let delivered: Vec<f64> = (0..6)
            .map(|k| {
                s.read_joints(&[k as f64], &[10.0 * k as f64], 0.002);
                assert_eq!(s.v()[0], 10.0 * s.q()[0]);
                s.q()[0]
            })
            .collect();
        // The first measurement until two exist before it, then always two periods old.
        assert_eq!(delivered, vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0]);
    }

    #[test]
    fn vision_is_slow_and_late() {
        let vision = VisionConfig { rate_hz: 60.0, delay: 0.05, noise_std: 0.0 };
        let mut s = Sensors::new(SensorConfig { vision: Some(vision), ..Default::default() }, 1, 0).unwrap();
        let dt = 0.002;
        let mut last = None;
        let mut changes = 0;
        for k in 0..=1000 {
            let t = k as f64 * dt;
            // The true position moves at 1 m/s along x.
            let m = s.read_task(t, &Vector3::new(t, 0.0, 0.0));
            if t < 0.05 - 1e-9 {
                assert!(m.is_none(), "delivered before the delay at t = {t}");
                continue;
            }
            let m = m.unwrap();
            // What arrives is at least `delay` old and at most one capture period older.
            assert!(m.x.x <= t - 0.05 + 1e-9 && m.x.x >= t - 0.05 - 1.0 / 60.0 - dt, "t = {t}: {}", m.x.x);
            if last != Some(m.x.x) {
                changes += 1;
                last = Some(m.x.x);
            }
            if changes > 2 {
                assert!((m.xd.x - 1.0).abs() < 0.2, "vision velocity {}", m.xd.x);
            }
        }
        // 2 s of 60 Hz captures, less those still in flight.
        assert!((115..=121).contains(&changes), "{changes} deliveries");
    }
}
