//! The immutable robot model: a fixed-base kinematic tree of 1-DOF joints.

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};
use crate::spatial::{Inertia, Transform};

/// The kind of a movable joint. Fixed URDF joints do not appear: they are merged into their movable parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// Rotation about a unit axis given in the joint frame (URDF `revolute` or `continuous`).
    Revolute {
        /// Unit rotation axis in the joint frame.
        axis: Vector3<f64>,
    },
    /// Translation along a unit axis given in the joint frame (URDF `prismatic`).
    Prismatic {
        /// Unit translation axis in the joint frame.
        axis: Vector3<f64>,
    },
}

impl JointKind {
    /// The joint's unit axis in its own frame.
    pub fn axis(&self) -> &Vector3<f64> {
        match self {
            JointKind::Revolute { axis } | JointKind::Prismatic { axis } => axis,
        }
    }

    /// The joint transform `X_J(q)`: the placement of the moving (child) frame in the joint frame at `q = 0`.
    /// Revolute: Rodrigues' formula `R = cos q I + sin q [a]× + (1 - cos q) a aᵀ`; prismatic: a translation `a q`.
    #[inline]
    pub fn transform(&self, q: f64) -> Transform {
        match self {
            JointKind::Revolute { axis: a } => {
                let (s, c) = q.sin_cos();
                let t = 1.0 - c;
                let (x, y, z) = (a.x, a.y, a.z);
                let rot = Matrix3::new(
                    c + t * x * x,
                    t * x * y - s * z,
                    t * x * z + s * y,
                    t * x * y + s * z,
                    c + t * y * y,
                    t * y * z - s * x,
                    t * x * z - s * y,
                    t * y * z + s * x,
                    c + t * z * z,
                );
                Transform { rot, trans: Vector3::zeros() }
            }
            JointKind::Prismatic { axis } => Transform { rot: Matrix3::identity(), trans: axis * q },
        }
    }
}

/// Position, velocity and effort limits of a joint, as written in the URDF (`±∞` for a continuous joint's
/// position; `∞` where URDF 1.2 omits a limit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Velocity limit (rad/s or m/s).
    pub velocity: f64,
    /// Effort limit (N m or N).
    pub effort: f64,
}

/// A movable joint together with the rigid body it moves (the child link and every link fixed to it).
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The URDF joint name.
    pub name: String,
    /// Revolute or prismatic, with the axis.
    pub kind: JointKind,
    /// `true` for a URDF `continuous` joint (a revolute joint without position limits).
    pub continuous: bool,
    /// Index of the parent movable joint, `None` if the body hangs from the fixed base.
    pub parent: Option<usize>,
    /// Placement of this joint's frame in the parent joint's frame (or in the root link's frame), at q = 0:
    /// the URDF `<origin>` composed with any fixed joints in between.
    pub placement: Transform,
    /// Inertia of the body, lumped over every link attached by fixed joints, in this joint's frame.
    pub inertia: Inertia,
    /// Limits from the URDF `<limit>`.
    pub limits: JointLimits,
    /// Viscous damping from the URDF `<dynamics damping>` (N m s/rad); data only, not used by RNEA/CRBA.
    pub damping: f64,
    /// Coulomb friction from the URDF `<dynamics friction>` (N m); data only, not used by RNEA/CRBA.
    pub friction: f64,
    /// The rotor inertia reflected through the joint's transmission (N m s²/rad, or kg for a prismatic joint),
    /// Pinocchio's `model.armature` and MuJoCo's joint `armature`: it adds `armature` to `M`'s diagonal (CRBA),
    /// `armature q̈` to the torque (RNEA) and `armature` to the joint's articulated inertia `D` (ABA), and
    /// `½ armature q̇²` to the kinetic energy. A URDF has no such field: zero unless [`Model::with_armature`]
    /// sets it.
    pub armature: f64,
    /// The URDF child link of this joint.
    pub child_link: String,
}

/// A frame of the robot: each URDF link is one. Its placement is fixed on a body (or on the base).
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The link name.
    pub name: String,
    /// The movable joint whose body carries the frame, `None` for frames on the fixed base.
    pub joint: Option<usize>,
    /// Placement of the frame in that joint's frame (or in the root link's frame).
    pub placement: Transform,
}

/// A handle to a frame of a [`Model`], obtained from [`Model::frame_id`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FrameId(pub(crate) usize);

impl FrameId {
    /// The frame's index in [`Model::frames`].
    pub fn index(self) -> usize {
        self.0
    }
}

/// A fixed-base robot: a tree of movable 1-DOF joints, each moving one rigid body.
///
/// Joints are numbered in the depth-first order of the URDF tree from the root link, visiting the child joints
/// of a link in the order the file lists them. Every joint's parent has a smaller index, so forward passes run
/// `0..n` and backward passes `n..0`. `q` and `v` have one entry per joint in that order (`nq == nv`: a
/// continuous joint's angle is stored as a plain angle, not as Pinocchio's `(cos, sin)` pair).
///
/// The model is immutable and `Send + Sync`; all per-call buffers live in a [`crate::Data`].
#[derive(Clone)]
pub struct Model {
    /// Identifies this tree's kinematics (joint kinds, placements, parents) for the placements a [`crate::Data`]
    /// remembers; a clone keeps it, a model parsed again gets a new one. Not part of the model's value.
    pub(crate) kinematics_id: KinematicsId,
    pub(crate) name: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) gravity: Vector3<f64>,
    /// Mass attached to the fixed base (not part of the dynamics, reported by `total_mass`).
    pub(crate) base_mass: f64,
}

impl std::fmt::Debug for Model {
    /// Every field of the robot, floats exact, and not the [`KinematicsId`]: two parses of one URDF print the same
    /// text (the identification cache keys on it).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("name", &self.name)
            .field("joints", &self.joints)
            .field("frames", &self.frames)
            .field("gravity", &self.gravity)
            .field("base_mass", &self.base_mass)
            .finish()
    }
}

impl PartialEq for Model {
    /// Equal robots, whatever their [`KinematicsId`]s.
    fn eq(&self, other: &Self) -> bool {
        (&self.name, &self.joints, &self.frames, &self.gravity, &self.base_mass)
            == (&other.name, &other.joints, &other.frames, &other.gravity, &other.base_mass)
    }
}

/// A process-unique number given to every kinematic tree when it is built (see [`crate::Data`]): the joint
/// placements a `Data` holds are reused only for the tree and the configuration they were computed for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct KinematicsId(u64);

impl KinematicsId {
    /// A number no other tree of this process has.
    pub(crate) fn fresh() -> Self {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        KinematicsId(NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed))
    }
}

/// The standard gravity vector of the golden data, `(0, 0, -9.81)` m/s² in the root link's frame.
pub const STANDARD_GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

impl Model {
    /// The robot name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of degrees of freedom (`nq == nv`).
    pub fn nv(&self) -> usize {
        self.joints.len()
    }

    /// The movable joints, in q/v order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The frames (one per URDF link), in URDF depth-first order.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// The frame with this handle.
    pub fn frame(&self, id: FrameId) -> &Frame {
        &self.frames[id.0]
    }

    /// Gravity in the root link's frame (default [`STANDARD_GRAVITY`]).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The same model under another gravity vector.
    pub fn with_gravity(mut self, gravity: Vector3<f64>) -> Self {
        self.gravity = gravity;
        self
    }

    /// Total mass of all links, including those fixed to the base.
    pub fn total_mass(&self) -> f64 {
        self.base_mass + self.moving_mass()
    }

    /// Mass of the links that the joints move (Pinocchio's `computeTotalMass` of a fixed-base model).
    pub fn moving_mass(&self) -> f64 {
        self.joints.iter().map(|j| j.inertia.mass).sum()
    }

    /// The handle of the frame called `name` (a link name).
    pub fn frame_id(&self, name: &str) -> Result<FrameId> {
        self.frames
            .iter()
            .position(|f| f.name == name)
            .map(FrameId)
            .ok_or_else(|| Error::UnknownFrame(name.to_string()))
    }

    /// The index of the movable joint called `name` in q/v order.
    pub fn joint_index(&self, name: &str) -> Result<usize> {
        self.joints.iter().position(|j| j.name == name).ok_or_else(|| Error::UnknownJoint(name.to_string()))
    }

    /// The joint names in q/v order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// The same model with the rotor inertias `armature` (one per joint, q/v order, each finite and `>= 0`; see
    /// [`Joint::armature`]). The placements a [`crate::Data`] remembers stay valid: the kinematics do not change.
    pub fn with_armature(mut self, armature: &[f64]) -> Result<Self> {
        if armature.len() != self.joints.len() {
            return Err(Error::DimensionMismatch { what: "armature", expected: self.joints.len(), got: armature.len() });
        }
        if let Some((joint, &value)) = self.joints.iter().zip(armature).find(|(_, a)| !(a.is_finite() && **a >= 0.0)) {
            return Err(Error::InvalidArmature { joint: joint.name.clone(), value });
        }
        for (joint, &a) in self.joints.iter_mut().zip(armature) {
            joint.armature = a;
        }
        Ok(self)
    }

    /// The rotor inertias, one per joint in q/v order (zero for a model from a URDF).
    pub fn armature(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.armature).collect()
    }

    /// The same model with the body of joint `index` given another inertia (for model-error studies and
    /// identified models). The inertia is checked for physical consistency like a URDF's.
    pub fn with_body_inertia(mut self, index: usize, inertia: Inertia) -> Result<Self> {
        let joint = self.joints.get(index).ok_or(Error::DimensionMismatch {
            what: "joint index",
            expected: self.joints.len(),
            got: index,
        })?;
        crate::urdf::check_inertia(&joint.child_link, inertia.mass, &inertia.inertia_about_com())?;
        // A massless body cannot have a first mass moment (its centre of mass would be at infinity).
        if inertia.mass == 0.0 && inertia.first_moment != nalgebra::Vector3::zeros() {
            return Err(Error::InvalidInertia {
                link: joint.child_link.clone(),
                reason: format!("it has no mass but a first mass moment {:?}", inertia.first_moment.as_slice()),
            });
        }
        self.joints[index].inertia = inertia;
        Ok(self)
    }

    /// The same model with the body of joint `index` given an inertia that is **not** checked for physical
    /// consistency (negative mass, an indefinite inertia, broken triangle inequalities are all accepted; only
    /// the index and finiteness are checked). This exists for studies of inconsistent models, such as a
    /// least-squares identified model whose `M(q)` may not be positive definite everywhere: the algorithms run
    /// on it, but CRBA/ABA results are then those of a non-physical body. Prefer [`Model::with_body_inertia`].
    pub fn with_body_inertia_unchecked(mut self, index: usize, inertia: Inertia) -> Result<Self> {
        if index >= self.joints.len() {
            return Err(Error::DimensionMismatch { what: "joint index", expected: self.joints.len(), got: index });
        }
        let finite = inertia.mass.is_finite()
            && inertia.first_moment.iter().all(|x| x.is_finite())
            && inertia.rotational.iter().all(|x| x.is_finite());
        if !finite {
            return Err(Error::InvalidInertia {
                link: self.joints[index].child_link.clone(),
                reason: "it has non-finite entries".into(),
            });
        }
        self.joints[index].inertia = inertia;
        Ok(self)
    }
}
