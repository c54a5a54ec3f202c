//! The computation and transport delay of a real controller: the joint measurements reach the control law
//! `periods` control periods after they were taken (with the zero-order hold of the torque, a delay of
//! `periods` to `periods + 1` periods from measurement to the torque taking effect). Until `periods` readings
//! exist, the oldest one is delivered (the controller starts from the first measurement).

use std::collections::VecDeque;

/// A delay line of joint readings `(q, v)`.
#[derive(Clone, Debug)]
pub(crate) struct Delay {
    periods: usize,
    line: VecDeque<(Vec<f64>, Vec<f64>)>,
}

impl Delay {
    pub(crate) fn new(periods: usize) -> Self {
        Delay { periods, line: VecDeque::with_capacity(periods + 1) }
    }

    /// Pushes the reading taken now into the line and writes the delivered one into `(q, v)` (unchanged
    /// without delay). Allocation-free once the line is full.
    pub(crate) fn deliver(&mut self, q: &mut [f64], v: &mut [f64]) {
        if self.periods == 0 {
            return;
        }
        let slot = if self.line.len() > self.periods {
            let mut oldest = self.line.pop_front().expect("the line is full");
            oldest.0.copy_from_slice(q);
            oldest.1.copy_from_slice(v);
            oldest
        } else {
            (q.to_vec(), v.to_vec())
        };
        self.line.push_back(slot);
        let (dq, dv) = self.line.front().expect("the line holds the reading just pushed");
        q.copy_from_slice(dq);
        v.copy_from_slice(dv);
    }
}
