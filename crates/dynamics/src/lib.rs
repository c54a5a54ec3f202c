//! Rigid-body dynamics of fixed-base kinematic trees loaded from URDF.
//!
//! A [`Model`] is built once from a URDF ([`Model::from_urdf_file`], [`Model::from_urdf_str`]) and never changes;
//! a [`Data`] made from it holds every buffer the algorithms write, so that after `Data::new` no algorithm
//! allocates. Each algorithm is a free function of the same shape, `algo(&model, &mut data, q, v, ...)`,
//! returning a reference into `data` (Pinocchio's design), and lives in a file of its own:
//!
//! | algorithm | function | computes |
//! |---|---|---|
//! | forward kinematics | [`forward_kinematics`], [`frame_placement`] | joint and frame placements |
//! | Jacobians | [`joint_jacobians`], [`frame_jacobian`], [`point_jacobian`] | `J` (6 x n world-aligned or local, 3 x n) |
//! | `J̇ q̇`, `J̇` | [`frame_classical_acceleration`], [`frame_jacobian_time_variation`] | task bias acceleration |
//! | RNEA | [`rnea`], [`nle`] | `τ = M a + C v + g`, `C v + g` |
//! | gravity | [`gravity`] | `g(q)` |
//! | Coriolis | [`coriolis_matrix`] | `C(q, v)` with `Ṁ - 2C` skew |
//! | CRBA | [`crba`] | `M(q)` |
//! | forward dynamics | [`aba`], [`forward_dynamics`] | `q̈ = M⁻¹(τ - C v - g)` |
//! | inverse inertia | [`minverse`] | `M(q)⁻¹` |
//! | energy | [`kinetic_energy`], [`potential_energy`] | `T`, `U` |
//! | all terms of a control step | [`all_terms`] | `M`, `nle`, a frame's placement, `J`, `J̇ q̇` from one kinematics pass |
//!
//! A [`Data`] remembers the configuration its joint placements belong to, so algorithms called one after the
//! other at the same `q` (forward kinematics, RNEA, CRBA, ... in a control step) compute the placements once.
//!
//! # Conventions
//!
//! | symbol | meaning |
//! |---|---|
//! | `n` | number of movable joints; `q`, `v = q̇`, `a = q̈`, `τ` have n entries (`nq == nv`) |
//! | joint order | depth-first from the root link, child joints in file order (see [`Model`]) |
//! | world | the root link's frame; fixed base; gravity `(0, 0, -9.81)` m/s² unless [`Model::with_gravity`] |
//! | spatial vectors | `[linear; angular]`: motions `(v, ω)`, forces `(f, n)` ([`spatial`]) |
//! | placements | `R` maps frame coordinates to world: `p_world = R p_frame + p` |
//! | joint frame | = the child link's frame = the URDF joint `<origin>` |
//! | `g(q)` | the torque that holds the arm still (same sign as τ); `U = -Σ m_i gᵀ c_i` |
//! | `J` | world-aligned (`LOCAL_WORLD_ALIGNED`): rows 0..3 the frame origin's velocity in world axes |
//! | `J̇ q̇` | the *classical* acceleration of the frame origin at `q̈ = 0` (not the spatial one) |
//! | fixed joints | merged: mass, COM and inertia lumped into the movable parent; the link stays a frame |
//! | `<dynamics>` | damping and friction are kept as data ([`Joint::damping`]) and not used here |
//!
//! Every algorithm also has an allocating twin on [`Model`] (`model.rnea(q, v, a)`, `model.mass_matrix(q)`,
//! `model.jacobian(q, frame, reference)`, ...) that makes its own `Data`: convenient in scripts, not for loops.
//!
//! Inputs are checked: a wrong length gives [`Error::DimensionMismatch`], a NaN or infinity
//! [`Error::NonFinite`]; nothing panics on user input.

#![warn(missing_docs)]

mod aba;
mod allocating;
mod cholesky;
mod coriolis;
mod crba;
mod data;
mod energy;
mod error;
mod fk;
mod forward_dynamics;
mod gravity;
mod jacobian;
mod jdot;
mod joint;
mod minverse;
mod model;
mod regressor;
mod rnea;
pub mod spatial;
mod terms;
mod urdf;

pub use aba::aba;
pub use cholesky::solve_mass_matrix;
pub use coriolis::coriolis_matrix;
pub use crba::crba;
pub use data::Data;
pub use energy::{kinetic_energy, potential_energy};
pub use error::{Error, Result};
pub use fk::{forward_kinematics, frame_placement};
pub use forward_dynamics::forward_dynamics;
pub use gravity::gravity;
pub use jacobian::{frame_jacobian, joint_jacobians, point_jacobian, ReferenceFrame};
pub use jdot::{
    frame_classical_acceleration, frame_jacobian_time_variation, point_classical_acceleration,
    point_jacobian_time_variation,
};
pub use minverse::minverse;
pub use model::{Frame, FrameId, Joint, JointKind, JointLimits, Model, STANDARD_GRAVITY};
pub use regressor::{
    inertia_from_parameters, inertia_parameters, model_parameters, regressor, regressor_with_friction, PARAMETERS_PER_BODY,
};
pub use rnea::{nle, rnea};
pub use spatial::{Force, Inertia, Motion, Transform};
pub use terms::{all_terms, AllTerms};
