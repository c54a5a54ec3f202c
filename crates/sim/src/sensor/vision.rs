//! A slow task-space position sensor (the paper's "60 Hz vision"): it captures the true task position plus
//! noise every `1 / rate_hz` s and delivers each capture `delay` s later; the velocity it reports is the
//! difference of its last two captures.

use std::collections::VecDeque;

use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{gaussian, TaskMeasurement};

/// A slow task-space position sensor: it captures the true task position plus noise every `1 / rate_hz` s and
/// delivers each capture `delay` s later. The velocity it reports is the difference of its last two captures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VisionConfig {
    /// Capture rate (Hz), e.g. 60.
    pub rate_hz: f64,
    /// Latency from capture to delivery (s).
    pub delay: f64,
    /// Standard deviation of the position noise per axis (m).
    pub noise_std: f64,
}

/// The task sensor's captures in flight and its last delivery.
#[derive(Clone, Debug, Default)]
pub(crate) struct Vision {
    captures: VecDeque<(f64, Vector3<f64>)>,
    next_capture: f64,
    delivered: Option<(f64, Vector3<f64>)>,
    task: Option<TaskMeasurement>,
}

impl Vision {
    /// Lets the task sensor see the true task position at time `t`; returns what it delivers now (`None`
    /// without a task sensor, or before its first delivery).
    pub(crate) fn read(&mut self, vision: &VisionConfig, rng: &mut ChaCha8Rng, t: f64, x_true: &Vector3<f64>) -> Option<TaskMeasurement> {
        let period = 1.0 / vision.rate_hz;
        // Capture on the sensor's own clock (a small tolerance keeps t = k / rate on the grid).
        if t + 1e-9 >= self.next_capture {
            let noise = Vector3::from_fn(|_, _| gaussian(rng, vision.noise_std));
            self.captures.push_back((t, x_true + noise));
            self.next_capture += period;
        }
        while let Some(&(captured, x)) = self.captures.front() {
            if captured + vision.delay > t + 1e-9 {
                break;
            }
            self.captures.pop_front();
            let xd = match self.delivered {
                Some((t_prev, x_prev)) if captured > t_prev => (x - x_prev) / (captured - t_prev),
                _ => Vector3::zeros(),
            };
            self.delivered = Some((captured, x));
            self.task = Some(TaskMeasurement { x, xd });
        }
        self.task
    }

}
