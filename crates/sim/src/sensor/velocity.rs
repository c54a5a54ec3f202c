//! Joint velocity by filtered differentiation of the measured angle, as the controllers of hydraulic arms
//! compute it (SL filters its differentiated signals): a backward difference at the control period `dt`,
//! then a first-order low-pass of cut-off `f_c` (exact for a held input: `α = 1 - e^{-2π f_c dt}`),
//!
//! ```text
//! d_k = (q_m,k - q_m,k-1) / dt,      v_k = v_k-1 + α (d_k - v_k-1)      (f_c = 0: no filter, v_k = d_k)
//! ```
//!
//! On the first read there is no previous angle: the differentiator is primed as if the joint had been moving
//! at its true velocity before the run (`q_m,-1 = q_m,0 - q̇ dt`, the filter at `q̇`), so a moving start reads
//! its velocity, not 0; a start at rest reads 0 as before.

/// The differentiators and filters of all joints.
#[derive(Clone, Debug)]
pub(crate) struct DifferencedVelocity {
    cutoff_hz: f64,
    /// The previous measured angles and the filter's output; `None` before the first read.
    state: Option<(Vec<f64>, Vec<f64>)>,
}

impl DifferencedVelocity {
    pub(crate) fn new(cutoff_hz: f64) -> Self {
        DifferencedVelocity { cutoff_hz, state: None }
    }

    /// The velocity from the measured angles `q_m`, read `dt` after the previous ones, into `v`; `v_true`
    /// primes the first read.
    pub(crate) fn read(&mut self, q_m: &[f64], v_true: &[f64], dt: f64, v: &mut [f64]) {
        match &mut self.state {
            Some((previous, filtered)) => {
                let alpha = if self.cutoff_hz == 0.0 { 1.0 } else { 1.0 - (-2.0 * std::f64::consts::PI * self.cutoff_hz * dt).exp() };
                for i in 0..v.len() {
                    let difference = (q_m[i] - previous[i]) / dt;
                    filtered[i] = if alpha == 1.0 { difference } else { filtered[i] + alpha * (difference - filtered[i]) };
                    previous[i] = q_m[i];
                }
                v.copy_from_slice(filtered);
            }
            None => {
                v.copy_from_slice(v_true);
                self.state = Some((q_m.to_vec(), v_true.to_vec()));
            }
        }
    }
}
