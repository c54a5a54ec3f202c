//! Articulated body algorithm: forward dynamics in O(n) (Featherstone, *Rigid Body Dynamics Algorithms*,
//! Table 7.1), written for `[lin; ang]` spatial vectors and local body frames.

use nalgebra::{DVector, Matrix3, Matrix6, Vector6};

use crate::data::Data;
use crate::error::{check_vector, Result};
use crate::fk::joint_transforms;
use crate::model::Model;
use crate::spatial::{skew, Force, Inertia, Motion, Transform};

/// Joint accelerations `q̈` at state `(q, v)` under joint torques `tau`. Fails with
/// [`crate::Error::NotPositiveDefinite`] if `M(q)` is singular (a joint that moves no mass), like
/// [`crate::forward_dynamics`].
pub fn aba<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], tau: &[f64]) -> Result<&'d DVector<f64>> {
    let n = model.nv();
    check_vector("q", q, n)?;
    check_vector("v", v, n)?;
    check_vector("tau", tau, n)?;
    joint_transforms(model, data, q);

    // Pass 1, root to leaves: v_i = iXλ v_λ + S q̇_i ;  c_i = v_i × S q̇_i (stored in `acceleration`) ;
    // I^A_i = I_i ;  p^A_i = v_i ×* I_i v_i
    for (i, joint) in model.joints.iter().enumerate() {
        let v_parent = match joint.parent {
            Some(p) => data.parent_from_joint[i].inv_act_motion(&data.velocity[p]),
            None => Motion::ZERO,
        };
        let vj = joint.kind.motion(v[i]);
        let vi = v_parent + vj;
        data.velocity[i] = vi;
        data.acceleration[i] = vi.cross_motion(&vj);
        data.articulated[i] = inertia_matrix(&joint.inertia);
        data.bias[i] = vi.cross_force(&joint.inertia.mul_motion(&vi));
    }

    // Pass 2, leaves to root: U_i = I^A_i S ;  D_i = Sᵀ U_i ;  u_i = τ_i - Sᵀ p^A_i ;
    // I^a = I^A_i - U_i U_iᵀ / D_i ;  p^a = p^A_i + I^a c_i + U_i u_i / D_i ;
    // I^A_λ += λX*_i I^a iX_λ ;  p^A_λ += λX*_i p^a
    for i in (0..n).rev() {
        let joint = &model.joints[i];
        let s = joint.kind.subspace();
        let u_col = data.articulated[i] * s;
        // the rotor adds its inertia to the joint's own: D_i = Sᵀ I^A_i S + armature_i
        let d = s.dot(&u_col) + joint.armature;
        // D = 0 (a massless subtree on this joint) means M is singular: say so rather than return NaN.
        if d.is_nan() || d <= 0.0 {
            return Err(crate::error::Error::NotPositiveDefinite { index: i, pivot: d });
        }
        let d_inv = 1.0 / d;
        let u = tau[i] - joint.kind.project(&data.bias[i]);
        data.u_column[i] = u_col;
        data.d_inverse[i] = d_inv;
        data.u_bias[i] = u;
        if let Some(p) = joint.parent {
            let ia = data.articulated[i] - u_col * u_col.transpose() * d_inv;
            let c = motion_vector(&data.acceleration[i]);
            let pa = force_vector(&data.bias[i]) + ia * c + u_col * (u * d_inv);
            let x = &data.parent_from_joint[i];
            data.articulated[p] += transform_articulated(x, &ia);
            let f = x.act_force(&Force::new(pa.fixed_rows::<3>(0).into(), pa.fixed_rows::<3>(3).into()));
            data.bias[p] += f;
        }
    }

    // Pass 3, root to leaves: a' = iXλ a_λ + c_i ;  q̈_i = (u_i - U_iᵀ a') / D_i ;  a_i = a' + S q̈_i
    let base = Motion::new(-model.gravity, nalgebra::Vector3::zeros());
    for (i, joint) in model.joints.iter().enumerate() {
        let x = &data.parent_from_joint[i];
        let a_parent = match joint.parent {
            Some(p) => x.inv_act_motion(&data.acceleration[p]),
            None => x.inv_act_motion(&base),
        };
        let a_prime = a_parent + data.acceleration[i];
        let qdd = (data.u_bias[i] - data.u_column[i].dot(&motion_vector(&a_prime))) * data.d_inverse[i];
        data.ddq[i] = qdd;
        data.acceleration[i] = a_prime + joint.kind.motion(qdd);
    }
    Ok(&data.ddq)
}

fn motion_vector(m: &Motion) -> Vector6<f64> {
    Vector6::new(m.lin.x, m.lin.y, m.lin.z, m.ang.x, m.ang.y, m.ang.z)
}

fn force_vector(f: &Force) -> Vector6<f64> {
    Vector6::new(f.lin.x, f.lin.y, f.lin.z, f.ang.x, f.ang.y, f.ang.z)
}

/// The 6 x 6 matrix of a rigid-body inertia in `[lin; ang]` order: `[[m 1, -[h]×], [[h]×, Ī]]`.
fn inertia_matrix(i: &Inertia) -> Matrix6<f64> {
    let h = skew(&i.first_moment);
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * i.mass));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-h));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&h);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&i.rotational);
    m
}

/// An articulated inertia given in the child frame, expressed in the parent frame: `X* I^a X⁻¹`.
///
/// With `X⁻¹ = [[Rᵀ, -Rᵀ[t]×], [0, Rᵀ]]` (motions, parent to child) and `X* = (X⁻¹)ᵀ`, rotate the blocks first
/// (`B = R I^a Rᵀ` block-wise) and then shift by `T = [[1, -[t]×], [0, 1]]`: `Tᵀ B T`.
fn transform_articulated(x: &Transform, ia: &Matrix6<f64>) -> Matrix6<f64> {
    let r = &x.rot;
    let rt = r.transpose();
    let b11 = r * ia.fixed_view::<3, 3>(0, 0) * rt;
    let b12 = r * ia.fixed_view::<3, 3>(0, 3) * rt;
    let b22 = r * ia.fixed_view::<3, 3>(3, 3) * rt;
    let t = skew(&x.trans);
    // Tᵀ B T = [[B11, B12 - B11 [t]×], [[t]× B11 + B21, B22 + [t]× B12 - ([t]× B11 + B21) [t]×]]
    let n12 = b12 - b11 * t;
    let n21 = n12.transpose();
    let n22 = b22 + t * b12 - (t * b11 + b12.transpose()) * t;
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&b11);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&n12);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&n21);
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&n22);
    out
}
