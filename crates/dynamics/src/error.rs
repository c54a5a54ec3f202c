//! Typed errors of model building and of the algorithms.

use std::path::PathBuf;

/// Everything that can go wrong when building a [`crate::Model`] or calling an algorithm on it.
///
/// Each variant names what is wrong: the file, the link or joint, the input vector and its index.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum Error {
    /// The URDF file could not be read.
    #[error("cannot read URDF file {path}: {reason}")]
    FileUnreadable {
        /// The path given by the user.
        path: PathBuf,
        /// The operating system's reason.
        reason: String,
    },
    /// A model-building error, with the file it came from.
    #[error("in URDF file {path}: {source}")]
    InFile {
        /// The path given by the user.
        path: PathBuf,
        /// The error found in the file's contents.
        source: Box<Error>,
    },
    /// The XML could not be parsed as URDF.
    #[error("malformed URDF: {0}")]
    Malformed(String),
    /// The root element is not `<robot>`.
    #[error("the root element is <{0}>, not <robot>")]
    NotARobot(String),
    /// A robot without links.
    #[error("the robot has no links")]
    EmptyRobot,
    /// Two links share a name.
    #[error("duplicate link name '{0}'")]
    DuplicateLink(String),
    /// Two joints share a name.
    #[error("duplicate joint name '{0}'")]
    DuplicateJoint(String),
    /// A joint names a parent or child link that does not exist.
    #[error("joint '{joint}' refers to {role} link '{link}', which does not exist")]
    MissingLink {
        /// The joint.
        joint: String,
        /// "parent" or "child".
        role: &'static str,
        /// The missing link's name.
        link: String,
    },
    /// A link is the child of several joints.
    #[error("link '{link}' is the child of several joints ('{first}' and '{second}')")]
    SeveralParents {
        /// The link.
        link: String,
        /// The first joint naming it as child.
        first: String,
        /// The second joint naming it as child.
        second: String,
    },
    /// More than one link has no parent joint.
    #[error("the robot has several root links: {0:?} (a URDF must be a single tree)")]
    SeveralRoots(Vec<String>),
    /// The joints form a cycle.
    #[error("the joints form a cycle through link '{0}' (a URDF must be a tree)")]
    Cycle(String),
    /// A floating, planar or spherical joint, or any other unsupported kind.
    #[error("joint '{joint}' has unsupported joint type '{kind}' (supported: revolute, continuous, prismatic, fixed)")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A joint axis that is zero or not finite.
    #[error("joint '{joint}' has an invalid axis {axis:?} (must be finite and non-zero)")]
    InvalidAxis {
        /// The joint.
        joint: String,
        /// The axis as written.
        axis: [f64; 3],
    },
    /// A revolute or prismatic joint without a `<limit>` element.
    #[error("{kind} joint '{joint}' has no <limit> (lower, upper, effort and velocity are required)")]
    MissingLimit {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A limit that is not a number, negative where it must be positive, or lower > upper.
    #[error("joint '{joint}' has an invalid limit: {reason}")]
    InvalidLimit {
        /// The joint.
        joint: String,
        /// What is wrong.
        reason: String,
    },
    /// A joint origin (xyz or rpy) that is not finite.
    #[error("joint '{0}' has a non-finite <origin>")]
    InvalidOrigin(String),
    /// A mass that is negative or not finite.
    #[error("link '{link}' has an invalid mass {mass} (must be finite and >= 0)")]
    InvalidMass {
        /// The link.
        link: String,
        /// The mass as written.
        mass: f64,
    },
    /// An inertia tensor that is not physically consistent.
    #[error("link '{link}' has an invalid inertia: {reason}")]
    InvalidInertia {
        /// The link.
        link: String,
        /// What is wrong.
        reason: String,
    },
    /// A rotor inertia that is negative or not finite ([`crate::Model::with_armature`]).
    #[error("joint '{joint}' has an invalid armature {value} (must be finite and >= 0)")]
    InvalidArmature {
        /// The joint.
        joint: String,
        /// The value given.
        value: f64,
    },
    /// No frame of that name.
    #[error("no frame named '{0}' (every link is a frame)")]
    UnknownFrame(String),
    /// No joint of that name.
    #[error("no movable joint named '{0}'")]
    UnknownJoint(String),
    /// An input vector or matrix of the wrong size.
    #[error("{what} has {got} elements, expected {expected}")]
    DimensionMismatch {
        /// The argument.
        what: &'static str,
        /// Its expected length.
        expected: usize,
        /// Its length.
        got: usize,
    },
    /// An input that contains NaN or an infinity.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// The argument.
        what: &'static str,
        /// The first offending index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The mass matrix is not positive definite (only possible with an inconsistent model).
    #[error("the mass matrix is not positive definite (pivot {index} is {pivot})")]
    NotPositiveDefinite {
        /// The joint index where the factorisation failed.
        index: usize,
        /// The offending pivot.
        pivot: f64,
    },
}

/// The result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `x` has `expected` finite elements.
#[inline]
pub(crate) fn check_vector(what: &'static str, x: &[f64], expected: usize) -> Result<()> {
    if x.len() != expected {
        return Err(Error::DimensionMismatch { what, expected, got: x.len() });
    }
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(Error::NonFinite { what, index, value: x[index] }),
        None => Ok(()),
    }
}
