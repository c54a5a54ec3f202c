//! Everything one control step needs from the dynamics, from one kinematics pass: Pinocchio's
//! `computeAllTerms`, narrowed to one task frame.
//!
//! | term | computed as | equals (to round-off) |
//! |---|---|---|
//! | joint placements `liMi`, `oMi` | once, for `q` | [`crate::forward_kinematics`] |
//! | body velocities `v_i` and accelerations at `q̈ = 0` without gravity | one forward pass over the placements | the velocity pass of [`crate::frame_classical_acceleration`] |
//! | `nle = C(q, v) v + g(q)` | body forces from those motions with gravity added per body, one backward pass | [`crate::nle`] |
//! | `M(q)` | the CRBA backward pass over the same placements | [`crate::crba`] |
//! | the frame's world-aligned `J` (6 x n) | from the world placements of its support | [`crate::frame_jacobian`] |
//! | the frame's `J̇ q̇` (classical) | from the body motions of the forward pass | [`crate::frame_classical_acceleration`] |
//!
//! Unlike `computeAllTerms` it computes no centre of mass, energies or Jacobians of the other joints, and it
//! returns the frame's `J` and `J̇ q̇` instead of every joint's `J` and `J̇`.

use nalgebra::{DMatrix, DVector};

use crate::crba::crba_pass;
use crate::data::Data;
use crate::error::{check_vector, Result};
use crate::fk::{joint_transforms, velocity_pass, world_transforms};
use crate::jacobian::fill_frame_jacobian;
use crate::jdot::classical_acceleration_of_point;
use crate::model::{FrameId, Model};
use crate::rnea::backward_pass;
use crate::spatial::{Motion, Transform};

/// What [`all_terms`] computed, borrowed from the [`Data`] it was computed into.
#[derive(Clone, Copy, Debug)]
pub struct AllTerms<'d> {
    /// The joint-space inertia matrix `M(q)`, full and symmetric.
    pub mass_matrix: &'d DMatrix<f64>,
    /// The nonlinear effects `C(q, v) v + g(q)`.
    pub nonlinear_effects: &'d DVector<f64>,
    /// The frame's 6 x n Jacobian, world-aligned (rows 0..3 the origin's velocity, 3..6 the angular velocity).
    pub jacobian: &'d DMatrix<f64>,
    /// The frame origin's classical acceleration at `q̈ = 0`, `J̇ q̇`, world axes.
    pub bias_acceleration: Motion,
    /// The frame's world placement.
    pub placement: Transform,
}

/// `M`, `nle`, and the frame's placement, `J` and `J̇ q̇` at the state `(q, v)`, from one kinematics pass (see the
/// module documentation for what is computed how). The joint placements stay in `data` for
/// [`Data::joint_placements`] and for the next algorithm called at the same `q`.
pub fn all_terms<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], frame: FrameId) -> Result<AllTerms<'d>> {
    let n = model.nv();
    check_vector("q", q, n)?;
    check_vector("v", v, n)?;
    joint_transforms(model, data, q);
    world_transforms(model, data);
    velocity_pass(model, data, v);
    let placement = data.frame_placement(model, frame);
    let f = model.frame(frame);
    let bias_acceleration = match f.joint {
        Some(body) => classical_acceleration_of_point(data, body, &f.placement.trans),
        None => Motion::ZERO,
    };
    // nle: f_i = I_i (a_i + a_g,i) + v_i ×* I_i v_i, where gravity enters as the base acceleration -g, which
    // reaches body i as the pure linear motion R_iᵀ (-g).
    for (i, joint) in model.joints.iter().enumerate() {
        let gravity = Motion::new(data.world_from_joint[i].rot.tr_mul(&-model.gravity), nalgebra::Vector3::zeros());
        let (vi, inertia) = (&data.velocity[i], &joint.inertia);
        data.force[i] = inertia.mul_motion(&(data.acceleration[i] + gravity)) + vi.cross_force(&inertia.mul_motion(vi));
    }
    backward_pass(model, data);
    crba_pass(model, data);
    fill_frame_jacobian(model, data, frame, &placement.trans);
    Ok(AllTerms {
        mass_matrix: &data.mass_matrix,
        nonlinear_effects: &data.tau,
        jacobian: &data.jacobian,
        bias_acceleration,
        placement,
    })
}
