//! Typed errors of building a controller and of one control step.

/// Everything that can go wrong when building a controller or computing one step.
///
/// Each variant names what is wrong: the argument, its expected and actual size, the offending index.
/// A step never panics and never returns a non-finite torque: it returns one of these instead.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ControlError {
    /// A law given the caller's dynamics terms that it cannot use ([`crate::DynamicsTerms`]).
    #[error("law {law} cannot use the caller's dynamics terms: {reason}")]
    TermsUnsupported {
        /// The law's short name.
        law: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// An input or output slice, or a per-joint gain vector, of the wrong length.
    #[error("{what} has {got} elements, expected {expected}")]
    DimensionMismatch {
        /// The argument (`"q"`, `"x_d"`, `"tau"`, `"gains.kqd"`, ...).
        what: &'static str,
        /// Its expected length.
        expected: usize,
        /// Its length.
        got: usize,
    },
    /// An input containing NaN or an infinity; also reported for the output `tau` if the model overflows.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// The argument.
        what: &'static str,
        /// The first offending index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A sampling period that is not finite and positive.
    #[error("the sampling period dt = {0} must be finite and positive")]
    InvalidPeriod(f64),
    /// An orientation given as the zero quaternion.
    #[error("{what} holds a zero quaternion (an orientation is a non-zero quaternion [w, x, y, z])")]
    ZeroQuaternion {
        /// The argument.
        what: &'static str,
    },
    /// A gain or regularisation parameter that is negative or not finite.
    #[error("invalid gain {name} = {value}: {reason}")]
    InvalidGain {
        /// The field of [`crate::Gains`] or [`crate::Regularization`].
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// A law name that is neither a short name nor a paper number.
    #[error("unknown control law '{name}'; valid names: {valid}")]
    UnknownLaw {
        /// The name given.
        name: String,
        /// The valid names, with their paper numbers.
        valid: String,
    },
    /// A regularised factorisation that failed even with the guaranteed (Gershgorin) ridge: only possible when
    /// the model's matrices overflow.
    #[error("the regularised factorisation of {what} failed (the matrix is not finite)")]
    Factorization {
        /// The matrix: `"M"`, `"J Jᵀ"` or `"J M⁻¹ Jᵀ"`.
        what: &'static str,
    },
    /// A task stack without tasks.
    #[error("a task stack needs at least one task")]
    EmptyStack,
    /// An error in one task of a stack (its gains, its frame, its reference).
    #[error("stack task {index} ({kind}): {source}")]
    InStackTask {
        /// The task's index, 0 for the highest priority.
        index: usize,
        /// The task's kind (`"position"`, `"pose"`, `"orientation"`, `"posture"`, `"user"`).
        kind: &'static str,
        /// What is wrong.
        source: Box<ControlError>,
    },
    /// A stack task given the reference of another kind.
    #[error("stack task {index} is a {task} task but was given a {reference} reference")]
    StackReference {
        /// The task's index.
        index: usize,
        /// The task's kind.
        task: &'static str,
        /// The reference's kind (`"frame"`, `"posture"`, `"user"`).
        reference: &'static str,
    },
    /// A joint limit that is not usable (NaN, not positive, lower above upper).
    #[error("invalid limit {name}[{joint}] = {value}: {reason}")]
    InvalidLimit {
        /// The field of [`crate::Limits`].
        name: &'static str,
        /// The joint.
        joint: usize,
        /// The offending value.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// A constrained law found no command within its limits (they conflict), or its QP failed.
    #[error("no command respects the limits: {status}")]
    LimitQp {
        /// The solver's status or the conflicting joint.
        status: String,
    },
    /// [`crate::TaskController::set_task`] with a task of another kind (its dimension m sizes every buffer).
    #[error("set_task cannot change a {from} task into a {to} task (another task dimension): build a new controller")]
    TaskKindChanged {
        /// The current kind.
        from: &'static str,
        /// The kind given.
        to: &'static str,
    },
    /// An error of the dynamics library (unknown frame, ...).
    #[error(transparent)]
    Dynamics(#[from] taskspace_dynamics::Error),
}

/// Checks that `x` has `expected` finite elements.
#[inline]
pub(crate) fn check_vector(what: &'static str, x: &[f64], expected: usize) -> Result<(), ControlError> {
    check_len(what, x.len(), expected)?;
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(ControlError::NonFinite { what, index, value: x[index] }),
        None => Ok(()),
    }
}

/// Checks a length.
#[inline]
pub(crate) fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), ControlError> {
    if got == expected {
        Ok(())
    } else {
        Err(ControlError::DimensionMismatch { what, expected, got })
    }
}
