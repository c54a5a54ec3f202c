//! Recursive Newton-Euler inverse dynamics, `τ = M(q) a + C(q, v) v + g(q)`, and the nonlinear effects
//! `nle = C(q, v) v + g(q)` (Featherstone, *Rigid Body Dynamics Algorithms*, Table 5.1). `M` includes the
//! rotor inertias ([`crate::Joint::armature`]), which are constant and so add nothing to `nle`.

use nalgebra::DVector;

use crate::data::Data;
use crate::error::{check_vector, Result};
use crate::fk::{joint_transforms, motion_pass};
use crate::model::Model;
use crate::spatial::Motion;

/// Inverse dynamics: the joint torques that give the accelerations `a` at state `(q, v)`.
pub fn rnea<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], a: &[f64]) -> Result<&'d DVector<f64>> {
    let n = model.nv();
    check_vector("q", q, n)?;
    check_vector("v", v, n)?;
    check_vector("a", a, n)?;
    joint_transforms(model, data, q);
    rnea_passes(model, data, v, Some(a));
    // the rotors: τ_i += armature_i a_i (they add to M's diagonal only, so nle is unchanged)
    for ((tau, joint), a) in data.tau.iter_mut().zip(&model.joints).zip(a) {
        *tau += joint.armature * a;
    }
    Ok(&data.tau)
}

/// Nonlinear effects `nle = C(q, v) v + g(q)`: RNEA with `a = 0`.
pub fn nle<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d DVector<f64>> {
    let n = model.nv();
    check_vector("q", q, n)?;
    check_vector("v", v, n)?;
    joint_transforms(model, data, q);
    rnea_passes(model, data, v, None);
    Ok(&data.tau)
}

/// The two RNEA passes into `data.tau`, from the placements `liMi` already in `data`; `a = None` means zero.
pub(crate) fn rnea_passes(model: &Model, data: &mut Data, v: &[f64], a: Option<&[f64]>) {
    // Gravity enters as a fictitious base acceleration: a_0 = -g.
    motion_pass(model, data, v, a, &Motion::new(-model.gravity, nalgebra::Vector3::zeros()));
    for (i, joint) in model.joints.iter().enumerate() {
        // f_i = I_i a_i + v_i ×* I_i v_i
        let (vi, inertia) = (&data.velocity[i], &joint.inertia);
        data.force[i] = inertia.mul_motion(&data.acceleration[i]) + vi.cross_force(&inertia.mul_motion(vi));
    }
    backward_pass(model, data);
}

/// The backward pass of RNEA into `data.tau`, from the body forces in `data`: `τ_i = Sᵀ f_i`,
/// `f_λ += λX*_i f_i`.
pub(crate) fn backward_pass(model: &Model, data: &mut Data) {
    for i in (0..model.nv()).rev() {
        let joint = &model.joints[i];
        data.tau[i] = joint.kind.project(&data.force[i]);
        if let Some(p) = joint.parent {
            let f = data.parent_from_joint[i].act_force(&data.force[i]);
            data.force[p] += f;
        }
    }
}
