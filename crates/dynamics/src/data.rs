//! The workspace of the algorithms: every per-call buffer, allocated once per model.

use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

use crate::model::{FrameId, KinematicsId, Model};
use crate::spatial::{Force, Inertia, Motion, Transform};

/// Preallocated buffers for one [`Model`]. Create it once with [`Data::new`] and pass it to every algorithm; no
/// algorithm allocates after that. Results are returned as references into it and stay valid until the next
/// call that writes the same buffer.
///
/// Per-joint quantities are indexed like the joints (q/v order). Body motions and forces are expressed in the
/// body's own (joint) frame unless the name says `world`.
///
/// **One kinematics pass per configuration.** `Data` remembers the model and the configuration `q` its joint
/// placements were computed for. An algorithm called again for the same model (the same parsed tree or a clone of
/// it) at the same `q`, bit for bit, reuses them instead of recomputing the joint transforms, and the world
/// placements likewise. So a control step that runs forward kinematics, then RNEA, CRBA and `nle` at the measured
/// `q` computes the placements once, with results identical to the separate calls; any other `q` or model
/// recomputes them.
#[derive(Clone, Debug)]
pub struct Data {
    /// `liMi`: placement of each joint's moving frame in its parent's frame, `placement · X_J(q_i)`.
    pub(crate) parent_from_joint: Vec<Transform>,
    /// `oMi`: placement of each joint's moving frame in the world (root link) frame.
    pub(crate) world_from_joint: Vec<Transform>,
    /// The tree and the configuration `parent_from_joint` holds the placements of (`None`: not computed yet).
    pub(crate) placements_of: Option<KinematicsId>,
    pub(crate) placements_q: Vec<f64>,
    /// Whether `world_from_joint` was composed from the current `parent_from_joint`.
    pub(crate) world_current: bool,
    /// Body spatial velocities, local frames.
    pub(crate) velocity: Vec<Motion>,
    /// Body spatial accelerations, local frames.
    pub(crate) acceleration: Vec<Motion>,
    /// Body forces (RNEA), local frames.
    pub(crate) force: Vec<Force>,
    /// Composite (subtree) inertias, local frames (CRBA).
    pub(crate) composite: Vec<Inertia>,
    /// Joint torques (RNEA, gravity, nle).
    pub(crate) tau: DVector<f64>,
    /// Joint accelerations (forward dynamics).
    pub(crate) ddq: DVector<f64>,
    /// Joint-space inertia matrix, full and symmetric (CRBA).
    pub(crate) mass_matrix: DMatrix<f64>,
    /// Featherstone's `L` with `M = Lᵀ L` (lower triangle), from [`crate::cholesky`].
    pub(crate) factor: DMatrix<f64>,
    /// `1 / L_ii`, the reciprocal diagonal of the factor.
    pub(crate) factor_inv_diagonal: Vec<f64>,
    /// `L⁻¹`, lower triangular with the sparsity of `L` (zero elsewhere, always).
    pub(crate) factor_inverse: DMatrix<f64>,
    /// Inverse inertia matrix.
    pub(crate) minv: DMatrix<f64>,
    /// Coriolis matrix `C(q, v)`.
    pub(crate) coriolis: DMatrix<f64>,
    /// Joint motion subspace columns in world coordinates, referred to the world origin.
    pub(crate) world_columns: Vec<Motion>,
    /// Time derivatives of `world_columns`.
    pub(crate) world_column_rates: Vec<Motion>,
    /// A 6 x n frame Jacobian or its time derivative.
    pub(crate) jacobian: DMatrix<f64>,
    /// A 3 x n point Jacobian or its time derivative.
    pub(crate) point_jacobian: DMatrix<f64>,
    /// ABA: articulated-body inertias (local frames, `[lin; ang]` 6 x 6).
    pub(crate) articulated: Vec<Matrix6<f64>>,
    /// ABA: articulated bias forces, local frames.
    pub(crate) bias: Vec<Force>,
    /// ABA: `U = I^A S` per joint.
    pub(crate) u_column: Vec<Vector6<f64>>,
    /// ABA: `D = Sᵀ U` per joint.
    pub(crate) d_inverse: Vec<f64>,
    /// ABA: `u = τ - Sᵀ p^A` per joint.
    pub(crate) u_bias: Vec<f64>,
    /// Coriolis matrix: world-frame composite inertias and their Coriolis factors `B`, 6 x 6.
    pub(crate) world_composite: Vec<Matrix6<f64>>,
    pub(crate) world_coriolis_factor: Vec<Matrix6<f64>>,
}

impl Data {
    /// Buffers sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.nv();
        Data {
            parent_from_joint: vec![Transform::IDENTITY; n],
            world_from_joint: vec![Transform::IDENTITY; n],
            placements_of: None,
            placements_q: vec![0.0; n],
            world_current: false,
            velocity: vec![Motion::ZERO; n],
            acceleration: vec![Motion::ZERO; n],
            force: vec![Force::ZERO; n],
            composite: vec![Inertia::ZERO; n],
            tau: DVector::zeros(n),
            ddq: DVector::zeros(n),
            mass_matrix: DMatrix::zeros(n, n),
            factor: DMatrix::zeros(n, n),
            factor_inv_diagonal: vec![0.0; n],
            factor_inverse: DMatrix::zeros(n, n),
            minv: DMatrix::zeros(n, n),
            coriolis: DMatrix::zeros(n, n),
            world_columns: vec![Motion::ZERO; n],
            world_column_rates: vec![Motion::ZERO; n],
            jacobian: DMatrix::zeros(6, n),
            point_jacobian: DMatrix::zeros(3, n),
            articulated: vec![Matrix6::zeros(); n],
            bias: vec![Force::ZERO; n],
            u_column: vec![Vector6::zeros(); n],
            d_inverse: vec![0.0; n],
            u_bias: vec![0.0; n],
            world_composite: vec![Matrix6::zeros(); n],
            world_coriolis_factor: vec![Matrix6::zeros(); n],
        }
    }

    /// World placement of joint `i`'s moving frame, as of the last kinematics call.
    pub fn joint_placement(&self, i: usize) -> &Transform {
        &self.world_from_joint[i]
    }

    /// World placements of all joints' moving frames, as of the last kinematics call.
    pub fn joint_placements(&self) -> &[Transform] {
        &self.world_from_joint
    }

    /// World placement of a frame, from the joint placements of the last kinematics call.
    pub fn frame_placement(&self, model: &Model, frame: FrameId) -> Transform {
        let f = model.frame(frame);
        match f.joint {
            Some(j) => self.world_from_joint[j].compose(&f.placement),
            None => f.placement,
        }
    }

    /// Spatial velocities of the bodies in their own frames, as of the last call that computed them
    /// (RNEA, nle, ABA, J̇q̇, kinetic energy).
    pub fn body_velocities(&self) -> &[Motion] {
        &self.velocity
    }
}
