//! Joint encoders: the measured angle is the true angle plus white noise, read through an ADC of `bits` over
//! the joint's range (a potentiometer or resolver into an ADC, as on hydraulic arms):
//!
//! ```text
//! q_m = q_lower + Δ round((q + n_q - q_lower) / Δ),   Δ = (q_upper - q_lower) / 2^bits,   n_q ~ N(0, σ_q²)
//! ```
//!
//! With `bits = 0` there is no quantisation (`q_m = q + n_q`), as before this sensor had an ADC.

use rand_chacha::ChaCha8Rng;

use super::gaussian;

/// The encoders of all joints.
#[derive(Clone, Debug)]
pub(crate) struct Encoders {
    noise_std: f64,
    /// Per joint `(q_lower, Δ)`; empty without quantisation.
    quanta: Vec<(f64, f64)>,
}

impl Encoders {
    /// Encoders with noise `noise_std` (rad), quantised over `ranges` (empty: not quantised).
    pub(crate) fn new(noise_std: f64, bits: u32, ranges: &[(f64, f64)]) -> Self {
        let levels = 2f64.powi(bits as i32);
        let quanta = if bits == 0 { Vec::new() } else { ranges.iter().map(|&(lo, hi)| (lo, (hi - lo) / levels)).collect() };
        Encoders { noise_std, quanta }
    }

    /// The quantum `Δ` of each joint (rad); empty without quantisation.
    pub(crate) fn resolution(&self) -> impl Iterator<Item = f64> + '_ {
        self.quanta.iter().map(|q| q.1)
    }

    /// Reads the true angles into `measured`.
    pub(crate) fn read(&self, rng: &mut ChaCha8Rng, q_true: &[f64], measured: &mut [f64]) {
        for i in 0..measured.len() {
            let analogue = q_true[i] + gaussian(rng, self.noise_std);
            measured[i] = match self.quanta.get(i) {
                Some(&(lower, step)) => lower + step * ((analogue - lower) / step).round(),
                None => analogue,
            };
        }
    }
}
