//! Time series of a run and the metrics computed from them.

use serde::{Deserialize, Serialize};

use crate::limits::LimitMetrics;

/// What a run recorded, one row per control step. Multi-column series are flattened row-major
/// (`q[k * n + i]` is joint i at step k), so they convert to `(steps, n)` arrays without copying.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TimeSeries {
    /// Number of joints n.
    pub joints: usize,
    /// Time (s).
    pub t: Vec<f64>,
    /// True joint positions (n per row).
    pub q: Vec<f64>,
    /// True joint velocities (n per row).
    pub v: Vec<f64>,
    /// The joint positions the sensors gave the controller (n per row): the true ones through the condition's
    /// noise, quantisation and delay, what a real arm's log records.
    #[serde(default)]
    pub q_measured: Vec<f64>,
    /// The joint velocities the sensors gave the controller (n per row): measured with noise, or the filtered
    /// differences of the measured positions, delayed like them.
    #[serde(default)]
    pub v_measured: Vec<f64>,
    /// Commanded torques (n per row).
    pub tau_cmd: Vec<f64>,
    /// Applied torques (n per row).
    pub tau: Vec<f64>,
    /// Actual task position (3 per row).
    pub x: Vec<f64>,
    /// Desired task position (3 per row).
    pub x_d: Vec<f64>,
    /// Task error `x_d - x` (3 per row).
    pub e: Vec<f64>,
    /// Posture error `|q - q_rest|` (rad), the distance the posture cost (9) penalises.
    pub posture_error: Vec<f64>,
    /// Contact force on the robot (N), one per row (0 without contact).
    #[serde(default)]
    pub contact_force: Vec<f64>,
    /// Integrator windup `|q_r - q|` (rad) of a law with an integrated reference posture (law 1), one per row;
    /// empty for the other laws.
    #[serde(default)]
    pub windup: Vec<f64>,
    /// Chamber A pressure of each joint's hydraulic actuator (Pa, n per row); empty for the other actuators.
    #[serde(default)]
    pub pressure_a: Vec<f64>,
    /// Chamber B pressure (Pa, n per row); empty for the other actuators.
    #[serde(default)]
    pub pressure_b: Vec<f64>,
    /// Spool position of each joint's servo-valve (1 = fully open towards A, n per row); empty for the other
    /// actuators.
    #[serde(default)]
    pub spool: Vec<f64>,
}

impl TimeSeries {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Summary of a run. Quantities that a diverged run cannot provide are `None`, never NaN.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// RMS of `|e|` over the measurement window (m): whole cycles after the start-up.
    pub rms_error: Option<f64>,
    /// Largest `|e|` in the window (m).
    pub max_error: Option<f64>,
    /// Null-space drift: `|q(t_end) - q(t_start)|` over the window (rad). The task is periodic and the window
    /// is whole cycles, so a posture that settles into the same motion every cycle gives 0, and so does one that
    /// stays pinned away from rest (at a joint limit): see `posture_error`.
    pub null_space_drift: Option<f64>,
    /// RMS over the window of the posture error `|q - q_rest|` (rad), the distance the posture cost (9) penalises.
    #[serde(default)]
    pub posture_error: Option<f64>,
    /// RMS of the commanded torque over the window and the joints (N m).
    pub torque_rms: Option<f64>,
    /// The chatter of the command: per joint, the RMS over the window of `τ_cmd` after a
    /// [`HIGH_PASS_HZ`] high-pass, relative to the joint's effort limit; the largest over the joints (see
    /// [`high_frequency_effort`]). `None` for a diverged run or a robot without effort limits.
    #[serde(default)]
    pub high_frequency_effort: Option<f64>,
    /// Simulated time at which the run diverged, if it did.
    pub diverged_at: Option<f64>,
    /// Why it diverged.
    pub divergence: Option<String>,
    /// Time beyond and worst excess over the joint position, velocity and effort limits, over the whole run
    /// (see [`crate::limits`]); absent in results written before it was recorded.
    #[serde(default)]
    pub limits: LimitMetrics,
    /// Torque saturation: the fraction of the control periods, over the whole run like `limits`, in which the
    /// plant clipped the command (some joint's `|τ_cmd|` beyond the URDF effort x the plant's
    /// `torque_limit_scale`; see [`torque_saturation`]). 0 for a run that never saturated, and for results
    /// written before it was recorded.
    #[serde(default)]
    pub torque_saturation: f64,
}

impl Metrics {
    /// The metrics of a run that has none (diverged, or no sample in the window).
    fn undefined(diverged_at: Option<f64>, divergence: Option<String>) -> Metrics {
        Metrics {
            rms_error: None,
            max_error: None,
            null_space_drift: None,
            posture_error: None,
            torque_rms: None,
            high_frequency_effort: None,
            diverged_at,
            divergence,
            limits: LimitMetrics::default(),
            torque_saturation: 0.0,
        }
    }

    /// The metrics of `series` over `[t_start, t_end]`; `diverged` is `(time, reason)` if the run stopped early.
    /// The limit metrics need the robot: [`LimitMetrics::compute`] fills them in.
    pub fn compute(series: &TimeSeries, window: (f64, f64), diverged: Option<(f64, String)>) -> Metrics {
        let (diverged_at, divergence) = match diverged {
            Some((t, why)) => (Some(t), Some(why)),
            None => (None, None),
        };
        if diverged_at.is_some() {
            return Metrics::undefined(diverged_at, divergence);
        }
        let tol = 1e-9;
        let rows: Vec<usize> = (0..series.len()).filter(|&k| series.t[k] >= window.0 - tol && series.t[k] <= window.1 + tol).collect();
        let (Some(&first), Some(&last)) = (rows.first(), rows.last()) else {
            return Metrics::undefined(diverged_at, divergence);
        };
        let err = |k: usize| {
            let e = &series.e[3 * k..3 * k + 3];
            (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt()
        };
        let count = rows.len() as f64;
        let rms = (rows.iter().map(|&k| err(k).powi(2)).sum::<f64>() / count).sqrt();
        let max = rows.iter().map(|&k| err(k)).fold(0.0, f64::max);
        let n = series.joints;
        let drift = (0..n).map(|i| (series.q[last * n + i] - series.q[first * n + i]).powi(2)).sum::<f64>().sqrt();
        let posture = (rows.iter().map(|&k| series.posture_error[k].powi(2)).sum::<f64>() / count).sqrt();
        let torque = (rows.iter().map(|&k| series.tau_cmd[k * n..(k + 1) * n].iter().map(|t| t * t).sum::<f64>()).sum::<f64>()
            / (count * n as f64))
            .sqrt();
        Metrics {
            rms_error: Some(rms),
            max_error: Some(max),
            null_space_drift: Some(drift),
            posture_error: Some(posture),
            torque_rms: Some(torque),
            high_frequency_effort: None,
            diverged_at,
            divergence,
            limits: LimitMetrics::default(),
            torque_saturation: 0.0,
        }
    }
}

/// The fraction of the rows of `series` (control periods, each command held for one) in which some joint's
/// commanded torque lies beyond `limits` (N m, one per joint: where the plant clips it; an infinite limit
/// never clips); 0 for an empty series.
pub fn torque_saturation(series: &TimeSeries, limits: &[f64]) -> f64 {
    let (n, rows) = (series.joints, series.len());
    if rows == 0 || n == 0 {
        return 0.0;
    }
    let clipped = series.tau_cmd.chunks_exact(n).take(rows).filter(|row| row.iter().zip(limits).any(|(t, l)| t.abs() > *l)).count();
    clipped as f64 / rows as f64
}

/// The cut-off (Hz) of the high-pass of [`high_frequency_effort`]: above the figure-8's content (its fastest
/// pattern has components at 0.5 and 1 Hz, and the arm's task loop is ~1.6 Hz at the default gains) and below
/// the band where encoder and velocity noise through high gains make a hydraulic valve chatter.
pub const HIGH_PASS_HZ: f64 = 20.0;

/// The high-frequency part of the commanded torque: for each joint with a finite, positive effort limit, the
/// RMS over `window` of `τ_cmd` through a second-order Butterworth high-pass at [`HIGH_PASS_HZ`] (bilinear
/// transform with pre-warping at the series' sampling rate; run from the first row, whose value it starts
/// from, so that a constant command gives 0), divided by the limit; the largest over the joints. A sine
/// above the cut-off passes almost whole (at 100 Hz, 99.9 %), one at 1 Hz is attenuated 400-fold. `None`
/// with fewer than three rows in the window or no joint with an effort limit.
pub fn high_frequency_effort(series: &TimeSeries, effort_limits: &[f64], window: (f64, f64)) -> Option<f64> {
    let (n, rows) = (series.joints, series.len());
    if rows < 3 || effort_limits.len() != n {
        return None;
    }
    let dt = series.t[1] - series.t[0];
    if !(dt.is_finite() && dt > 0.0) || HIGH_PASS_HZ * dt >= 0.5 {
        return None;
    }
    let k = (std::f64::consts::PI * HIGH_PASS_HZ * dt).tan();
    let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
    let (b0, b1, b2) = (norm, -2.0 * norm, norm);
    let (a1, a2) = (2.0 * (k * k - 1.0) * norm, (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm);
    let tol = 1e-9;
    let mut worst: Option<f64> = None;
    for i in (0..n).filter(|&i| effort_limits[i].is_finite() && effort_limits[i] > 0.0) {
        let x = |r: usize| series.tau_cmd[r * n + i];
        let (mut x1, mut x2, mut y1, mut y2) = (x(0), x(0), 0.0, 0.0);
        let (mut sum, mut count) = (0.0, 0usize);
        for r in 0..rows {
            let x0 = x(r);
            let y0 = b0 * x0 + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            (x2, x1, y2, y1) = (x1, x0, y1, y0);
            if series.t[r] >= window.0 - tol && series.t[r] <= window.1 + tol {
                sum += y0 * y0;
                count += 1;
            }
        }
        if count < 3 {
            return None;
        }
        let relative = (sum / count as f64).sqrt() / effort_limits[i];
        worst = Some(worst.map_or(relative, |w: f64| w.max(relative)));
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(f: impl Fn(f64) -> [f64; 2]) -> TimeSeries {
        let t: Vec<f64> = (0..=5000).map(|k| k as f64 * 0.002).collect();
        let tau_cmd = t.iter().flat_map(|&t| f(t)).collect();
        TimeSeries { joints: 2, t, tau_cmd, ..TimeSeries::default() }
    }

    #[test]
    fn torque_saturation_is_the_fraction_of_rows_with_a_clipped_joint() {
        // 2 of 4 rows beyond a limit (the second row exactly at it is not clipped); an infinite limit never clips.
        let rows = [[1.0, 0.0], [2.0, -5.0], [-2.5, 0.0], [0.0, 6.0]];
        let s = TimeSeries { joints: 2, t: vec![0.0, 0.002, 0.004, 0.006], tau_cmd: rows.concat(), ..TimeSeries::default() };
        assert_eq!(torque_saturation(&s, &[2.0, 5.0]), 0.5);
        assert_eq!(torque_saturation(&s, &[f64::INFINITY, f64::INFINITY]), 0.0);
        assert_eq!(torque_saturation(&TimeSeries::default(), &[]), 0.0);
    }

    #[test]
    fn the_high_pass_keeps_chatter_and_removes_the_motion() {
        let w = |hz: f64| 2.0 * std::f64::consts::PI * hz;
        // joint 0: gravity plus a slow motion, joint 1: a 100 Hz chatter of 2 N m on a constant
        let s = series(|t| [30.0 + 10.0 * (w(1.0) * t).sin(), 5.0 + 2.0 * (w(100.0) * t).sin()]);
        let window = (2.0, 10.0);
        let only_chatter = high_frequency_effort(&s, &[f64::INFINITY, 10.0], window).unwrap();
        let expected = 2.0 / 2f64.sqrt() / 10.0;
        // |H(100 Hz)| of the bilinear Butterworth at 500 Hz sampling is 0.9987
        assert!((only_chatter / expected - 1.0).abs() < 3e-3, "{only_chatter} vs {expected}");
        let motion = high_frequency_effort(&s, &[100.0, f64::INFINITY], window).unwrap();
        // 10 N m at 1 Hz attenuated by (1/20)² = 1/400, relative to 100 N m
        assert!(motion < 10.0 / 2f64.sqrt() / 400.0 * 1.05 / 100.0, "{motion}");
        assert_eq!(high_frequency_effort(&s, &[f64::INFINITY, 0.0], window), None);
        assert_eq!(high_frequency_effort(&series(|_| [3.0, -4.0]), &[10.0, 10.0], window), Some(0.0));
    }
}
