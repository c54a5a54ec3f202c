//! Kinetic and potential energy.

use crate::data::Data;
use crate::error::{check_vector, Result};
use crate::fk::{joint_transforms, velocity_pass, world_transforms};
use crate::model::Model;

/// Kinetic energy `T = ½ Σ_i v_iᵀ I_i v_i + ½ Σ_i armature_i q̇_i² = ½ q̇ᵀ M(q) q̇`.
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<f64> {
    let n = model.nv();
    check_vector("q", q, n)?;
    check_vector("v", v, n)?;
    joint_transforms(model, data, q);
    velocity_pass(model, data, v);
    let bodies: f64 = model.joints.iter().zip(&data.velocity).map(|(j, vi)| vi.dot(&j.inertia.mul_motion(vi))).sum();
    let rotors: f64 = model.joints.iter().zip(v).map(|(j, qd)| j.armature * qd * qd).sum();
    Ok(0.5 * (bodies + rotors))
}

/// Potential energy `U = -Σ_i m_i gᵀ c_i` with `c_i` the world centre of mass of body `i` (zero at the world
/// origin; bodies fixed to the base contribute a constant and are left out).
pub fn potential_energy(model: &Model, data: &mut Data, q: &[f64]) -> Result<f64> {
    check_vector("q", q, model.nv())?;
    joint_transforms(model, data, q);
    world_transforms(model, data);
    Ok(-model
        .joints
        .iter()
        .zip(&data.world_from_joint)
        // m c_world = R h + m t
        .map(|(j, x)| model.gravity.dot(&(x.rot * j.inertia.first_moment + x.trans * j.inertia.mass)))
        .sum::<f64>())
}
