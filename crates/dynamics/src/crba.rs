//! Composite rigid body algorithm: the joint-space inertia matrix `M(q)` (Featherstone, Table 6.2), with the
//! joints' rotor inertias ([`crate::Joint::armature`]) on its diagonal.

use nalgebra::DMatrix;

use crate::data::Data;
use crate::error::{check_vector, Result};
use crate::fk::joint_transforms;
use crate::model::Model;

/// The full, symmetric joint-space inertia matrix `M(q)`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>> {
    check_vector("q", q, model.nv())?;
    joint_transforms(model, data, q);
    crba_pass(model, data);
    Ok(&data.mass_matrix)
}

/// The CRBA backward pass into `data.mass_matrix`, from the placements `liMi` already in `data`.
pub(crate) fn crba_pass(model: &Model, data: &mut Data) {
    for (i, joint) in model.joints.iter().enumerate() {
        data.composite[i] = joint.inertia;
    }
    let n = model.nv();
    let mass = data.mass_matrix.as_mut_slice(); // column-major: (r, c) at c n + r
    for i in (0..n).rev() {
        let joint = &model.joints[i];
        // F = I^c_i S_i ;  M_ii = S_iᵀ F
        let mut f = joint.kind.inertia_times_subspace(&data.composite[i]);
        mass[i * n + i] = joint.kind.project(&f) + joint.armature;
        // Walk up the support: F = λX*_j F ;  M_λi = M_iλ = S_λᵀ F
        let mut j = i;
        while let Some(p) = model.joints[j].parent {
            f = data.parent_from_joint[j].act_force(&f);
            j = p;
            let m = model.joints[j].kind.project(&f);
            mass[i * n + j] = m;
            mass[j * n + i] = m;
        }
        // I^c_λ += λX*_i I^c_i iX_λ
        if let Some(p) = joint.parent {
            let ic = data.parent_from_joint[i].act_inertia(&data.composite[i]);
            data.composite[p] += ic;
        }
    }
}
