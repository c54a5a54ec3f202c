//! Identification data from the simulated hydraulic arm, processed as on a real robot.
//!
//! The native plant (valve lag, friction, saturation) tracks an excitation trajectory under a joint-space
//! computed-torque law with the *nominal* model (what a real lab has before identification), from noisy sensors:
//!
//! ```text
//! τ_cmd = RNEA_nom(q_m, q̇_m, q̈_d + K_p (q_d - q_m) + K_d (q̇_d - q̇_m))
//! ```
//!
//! At every control step it records the measured `q_m`, `q̇_m` (the [`crate::Sensors`] noise) and the measured
//! torque: the torque the valves deliver (after lag and saturation, what a load cell sees) plus Gaussian noise
//! `torque_noise_std`. Then, offline: `q`, `q̇` and `τ` pass through the same zero-phase low-pass filter (a
//! second-order Butterworth run forwards and backwards, cut-off `filter_cutoff_hz`), `q̈` is the central
//! difference of the filtered `q̇`, and `trim` seconds at each end (the filter's edge transients) are dropped.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use taskspace_dynamics::{rnea, Data, Model};

use super::excitation::FourierTrajectory;
use crate::error::SimError;
use crate::plant::{NativePlant, Plant, PlantConfig};
use crate::sensor::{SensorConfig, Sensors};

/// How identification data are collected and processed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DataConfig {
    /// Length of the recording (s), default 20 (two periods of the default excitation).
    pub duration: f64,
    /// Control and sampling rate (Hz), default 500.
    pub control_rate_hz: f64,
    /// The plant, default [`PlantConfig::default`]: RK4 at 2 kHz, 5 ms valve lag, the URDF friction.
    pub plant: PlantConfig,
    /// Joint position noise (rad), default 1e-4 (the `hydraulic` condition's).
    pub q_noise_std: f64,
    /// Joint velocity noise (rad/s), default 0.01 (the `hydraulic` condition's).
    pub v_noise_std: f64,
    /// Torque measurement noise (N m), default 0.5 (0.5 % of the shoulder's 100 N m range).
    pub torque_noise_std: f64,
    /// Cut-off of the zero-phase low-pass filter (Hz), default 5.
    pub filter_cutoff_hz: f64,
    /// Seconds dropped at each end after filtering, default 0.5.
    pub trim: f64,
    /// Joint-space stiffness `K_p` of the data-collection law (1/s²), default 100.
    pub kp: f64,
    /// Joint-space damping `K_d` (1/s), default 20.
    pub kd: f64,
}

impl Default for DataConfig {
    fn default() -> Self {
        DataConfig {
            duration: 20.0,
            control_rate_hz: 500.0,
            plant: PlantConfig::default(),
            q_noise_std: 1e-4,
            v_noise_std: 0.01,
            torque_noise_std: 0.5,
            filter_cutoff_hz: 5.0,
            trim: 0.5,
            kp: 100.0,
            kd: 20.0,
        }
    }
}

impl DataConfig {
    /// Checks every number.
    pub fn validate(&self) -> Result<(), SimError> {
        self.plant.validate()?;
        let pos = |x: f64| x.is_finite() && x > 0.0;
        let nonneg = |x: f64| x.is_finite() && x >= 0.0;
        let ok = pos(self.duration)
            && pos(self.control_rate_hz)
            && nonneg(self.q_noise_std)
            && nonneg(self.v_noise_std)
            && nonneg(self.torque_noise_std)
            && pos(self.filter_cutoff_hz)
            && self.filter_cutoff_hz < 0.5 * self.control_rate_hz
            && nonneg(self.trim)
            && 2.0 * self.trim < self.duration
            && nonneg(self.kp)
            && nonneg(self.kd);
        if ok {
            Ok(())
        } else {
            Err(SimError::InvalidConfig(format!("invalid identification data configuration {self:?}")))
        }
    }
}

/// Processed samples: filtered `q`, `q̇`, `q̈` and filtered measured `τ`, row-major (sample-major, n per row).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Dataset {
    /// Joints per sample.
    pub joints: usize,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub v: Vec<f64>,
    /// Joint accelerations.
    pub a: Vec<f64>,
    /// Measured joint torques.
    pub tau: Vec<f64>,
    /// The width `v_s` (rad/s) of the plant's smooth Coulomb sign `tanh(q̇ / v_s)`: the regressor fits this data
    /// with the same basis (0: `sign(q̇)`).
    pub coulomb_width: f64,
}

impl Dataset {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// `true` without samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// `(q, q̇, q̈, τ)` of sample `k`.
    pub fn sample(&self, k: usize) -> (&[f64], &[f64], &[f64], &[f64]) {
        let r = k * self.joints..(k + 1) * self.joints;
        (&self.q[r.clone()], &self.v[r.clone()], &self.a[r.clone()], &self.tau[r])
    }
}

/// Runs the plant of `truth` along `trajectory` under the nominal computed-torque law and returns the processed
/// data. Deterministic given `seed` (sensor and torque noise).
pub fn collect(
    truth: &Model,
    nominal: &Model,
    trajectory: &FourierTrajectory,
    config: &DataConfig,
    seed: u64,
) -> Result<Dataset, SimError> {
    config.validate()?;
    let n = truth.nv();
    let dt = 1.0 / config.control_rate_hz;
    let steps = (config.duration / dt).round() as usize;
    let mut plant = NativePlant::new(truth.clone(), config.plant.clone())?;
    let sensor_config = SensorConfig { q_noise_std: config.q_noise_std, v_noise_std: config.v_noise_std, ..SensorConfig::default() };
    let mut sensors = Sensors::new(sensor_config, n, seed.wrapping_add(0x1d_5e45))?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(0x7a_0015e));
    let torque_noise = Normal::new(0.0, config.torque_noise_std.max(f64::MIN_POSITIVE))
        .map_err(|e| SimError::InvalidConfig(format!("torque noise: {e}")))?;
    let mut work = Data::new(nominal);
    let (mut qd, mut vd, mut ad) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    trajectory.sample(0.0, &mut qd, &mut vd, &mut ad);
    let hold = rnea(nominal, &mut work, &qd, &vd, &ad)?.as_slice().to_vec();
    plant.reset(&qd, &vd, &hold)?;
    let mut raw = Dataset { joints: n, coulomb_width: config.plant.coulomb_smoothing, ..Dataset::default() };
    let mut reference = vec![0.0; n];
    let mut tau_cmd = vec![0.0; n];
    for k in 0..=steps {
        let t = k as f64 * dt;
        trajectory.sample(t, &mut qd, &mut vd, &mut ad);
        sensors.read_joints(plant.q(), plant.v(), dt);
        let (qm, vm) = (sensors.q(), sensors.v());
        raw.t.push(t);
        raw.q.extend_from_slice(qm);
        raw.v.extend_from_slice(vm);
        for &tau in plant.applied_torque() {
            let noise = if config.torque_noise_std > 0.0 { torque_noise.sample(&mut rng) } else { 0.0 };
            raw.tau.push(tau + noise);
        }
        if k == steps {
            break;
        }
        // q̈_ref = q̈_d + K_p (q_d - q_m) + K_d (q̇_d - q̇_m) ;  τ = RNEA_nom(q_m, q̇_m, q̈_ref)
        for i in 0..n {
            reference[i] = ad[i] + config.kp * (qd[i] - qm[i]) + config.kd * (vd[i] - vm[i]);
        }
        tau_cmd.copy_from_slice(rnea(nominal, &mut work, qm, vm, &reference)?.as_slice());
        plant.advance(&tau_cmd, dt)?;
    }
    Ok(process(raw, config))
}

/// Filters, differentiates and trims raw samples (`a` is ignored and recomputed).
pub fn process(raw: Dataset, config: &DataConfig) -> Dataset {
    let n = raw.joints;
    let len = raw.len();
    let filter = Butterworth2::low_pass(config.filter_cutoff_hz, config.control_rate_hz);
    let filtered = |x: &[f64]| -> Vec<f64> {
        let mut out = vec![0.0; x.len()];
        let mut column = vec![0.0; len];
        for i in 0..n {
            for k in 0..len {
                column[k] = x[k * n + i];
            }
            filter.filtfilt(&mut column);
            for k in 0..len {
                out[k * n + i] = column[k];
            }
        }
        out
    };
    let (q, v, tau) = (filtered(&raw.q), filtered(&raw.v), filtered(&raw.tau));
    let dt = 1.0 / config.control_rate_hz;
    let skip = ((config.trim / dt).round() as usize).max(1);
    let mut out = Dataset { joints: n, coulomb_width: raw.coulomb_width, ..Dataset::default() };
    for k in skip..len.saturating_sub(skip) {
        out.t.push(raw.t[k]);
        out.q.extend_from_slice(&q[k * n..(k + 1) * n]);
        out.v.extend_from_slice(&v[k * n..(k + 1) * n]);
        out.tau.extend_from_slice(&tau[k * n..(k + 1) * n]);
        // q̈_k = (q̇_{k+1} - q̇_{k-1}) / 2Δt
        out.a.extend((0..n).map(|i| (v[(k + 1) * n + i] - v[(k - 1) * n + i]) / (2.0 * dt)));
    }
    out
}

/// A second-order Butterworth low-pass biquad (bilinear transform).
#[derive(Clone, Copy, Debug)]
struct Butterworth2 {
    b: [f64; 3],
    a: [f64; 2],
}

impl Butterworth2 {
    fn low_pass(cutoff_hz: f64, rate_hz: f64) -> Self {
        let k = (std::f64::consts::PI * cutoff_hz / rate_hz).tan();
        let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
        let b0 = k * k * norm;
        Butterworth2 { b: [b0, 2.0 * b0, b0], a: [2.0 * (k * k - 1.0) * norm, (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm] }
    }

    /// One pass in place, started in the steady state of the first sample (unit DC gain).
    fn pass(&self, x: &mut [f64]) {
        let Some(&x0) = x.first() else { return };
        let (mut x1, mut x2, mut y1, mut y2) = (x0, x0, x0, x0);
        for s in x.iter_mut() {
            let y = self.b[0] * *s + self.b[1] * x1 + self.b[2] * x2 - self.a[0] * y1 - self.a[1] * y2;
            x2 = x1;
            x1 = *s;
            y2 = y1;
            y1 = y;
            *s = y;
        }
    }

    /// Zero-phase filtering: forwards, then backwards.
    fn filtfilt(&self, x: &mut [f64]) {
        self.pass(x);
        x.reverse();
        self.pass(x);
        x.reverse();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filtering_keeps_slow_signals_and_differentiates_them() {
        // A 0.5 Hz sine through the 5 Hz zero-phase filter: no lag, q̈ = -ω² q.
        let rate = 500.0;
        let w = 2.0 * std::f64::consts::PI * 0.5;
        let t: Vec<f64> = (0..2000).map(|k| k as f64 / rate).collect();
        let raw = Dataset {
            joints: 1,
            q: t.iter().map(|t| (w * t).sin()).collect(),
            v: t.iter().map(|t| w * (w * t).cos()).collect(),
            a: vec![0.0; t.len()],
            tau: t.iter().map(|t| (w * t).sin()).collect(),
            t,
            coulomb_width: 0.05,
        };
        let out = process(raw, &DataConfig::default());
        assert_eq!(out.len(), 2000 - 2 * 250);
        for k in 0..out.len() {
            let s = (w * out.t[k]).sin();
            assert!((out.q[k] - s).abs() < 5e-3, "{} vs {s}", out.q[k]);
            assert!((out.a[k] + w * w * s).abs() < 5e-2);
        }
    }
}
