//! The first-order valve: the delivered torque lags the saturated command with time constant `T_v`,
//!
//! ```text
//! τ̇ = (c - τ) / T_v,       c = sat(τ_cmd) held over the control period
//! τ(t + h) = c + (τ(t) - c) e^{-h/T_v}      (exact for the held command)
//! ```
//!
//! the default plant's actuator and the `hydraulic` preset's (5 ms, see `shared/notes/sarcos-master-arm.md`).
//! Under RK4 the plant integrates `τ` in its stages (RK4's stability bound on this linear ODE is
//! `h / T_v < 2.78`; [`crate::PlantConfig::validate`] refuses `T_v` below the step); semi-implicit Euler and
//! rapier advance it by the exact exponential.

/// A first-order lag on every joint.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FirstOrderValve {
    /// `T_v` (s), > 0.
    time_constant: f64,
}

impl FirstOrderValve {
    pub(crate) fn new(time_constant: f64) -> Self {
        FirstOrderValve { time_constant }
    }

    /// The delivered torque is the valve state `tau`; its rate is `(c - τ) / T_v`.
    #[inline]
    pub(crate) fn stage(&self, command: f64, tau: f64) -> (f64, f64) {
        (tau, (command - tau) / self.time_constant)
    }

    /// `τ(t + h) = c + (τ - c) e^{-h/T_v}` for the held command c.
    pub(crate) fn advance_exactly(&self, h: f64, command: &[f64], tau: &mut [f64]) {
        let decay = (-h / self.time_constant).exp();
        for i in 0..tau.len() {
            tau[i] = command[i] + (tau[i] - command[i]) * decay;
        }
    }
}
