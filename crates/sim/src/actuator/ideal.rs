//! The ideal torque source: the joint receives the saturated command itself, `τ = sat(τ_cmd)`, with no lag.
//! The `ideal` and `contact` presets; the limit every richer actuator must reduce to.

/// An actuator without dynamics.
#[derive(Clone, Copy, Debug)]
pub(crate) struct IdealTorqueSource;

impl IdealTorqueSource {
    /// The delivered torque is the held command; nothing to integrate.
    #[inline]
    pub(crate) fn stage(&self, command: f64) -> (f64, f64) {
        (command, 0.0)
    }
}
