//! The inverse-dynamics regressor: `τ = Y(q, q̇, q̈) π`, linear in the inertial parameters (and friction).
//!
//! Each body `j` has ten parameters in its own (joint) frame, in the order of Pinocchio and of
//! `shared/notes/identification.md`:
//!
//! ```text
//! π_j = (m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz)      (Ī about the frame origin)
//! ```
//!
//! stacked body after body (columns `10 j .. 10 j + 10`). [`regressor_with_friction`] appends, per joint, a
//! viscous column `q̇_i` (columns `10 n + i`) and a Coulomb column `tanh(q̇_i / w)` (columns `11 n + i`), so that
//! `τ = Y π` with `π = (π_0, ..., π_{n-1}, b_0, ..., b_{n-1}, f_0, ..., f_{n-1})`.
//!
//! `Y π` is the rigid bodies' torque: a model with rotor inertias ([`crate::Joint::armature`]) has
//! `rnea(q, q̇, q̈) = Y π + armature ∘ q̈`.
//!
//! The pass is RNEA's (Featherstone Table 5.1) with the body force split into parameter columns: the body
//! force `f_j = I_j a_j + v_j ×* I_j v_j` is linear in `π_j`, `f_j = A_j π_j` with `A_j` 6 x 10, and
//! `τ_i = S_iᵀ Σ_{j ∈ subtree(i)} iX*_j f_j`. So block `(i, j)` of `Y` is `S_iᵀ iX*_j A_j` for every ancestor
//! `i` of `j` (including `j`) and zero otherwise. Only the first `n` block rows of the chain are visited, so the
//! cost is `O(10 n d)` for depth `d`; nothing is allocated.

use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::data::Data;
use crate::error::{check_vector, Error, Result};
use crate::fk::{joint_transforms, motion_pass};
use crate::model::Model;
use crate::spatial::{Force, Inertia, Motion};

/// Inertial parameters per body.
pub const PARAMETERS_PER_BODY: usize = 10;

/// The ten parameters `(m, h_x, h_y, h_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz)` of an inertia (`h = m c`, `Ī`
/// about the frame origin).
pub fn inertia_parameters(inertia: &Inertia) -> [f64; 10] {
    let (h, i) = (&inertia.first_moment, &inertia.rotational);
    [inertia.mass, h.x, h.y, h.z, i[(0, 0)], i[(0, 1)], i[(0, 2)], i[(1, 1)], i[(1, 2)], i[(2, 2)]]
}

/// The inertia with these ten parameters (inverse of [`inertia_parameters`]); not checked for consistency.
pub fn inertia_from_parameters(p: &[f64; 10]) -> Inertia {
    Inertia {
        mass: p[0],
        first_moment: Vector3::new(p[1], p[2], p[3]),
        rotational: Matrix3::new(p[4], p[5], p[6], p[5], p[7], p[8], p[6], p[8], p[9]),
    }
}

/// The model's inertial parameters, `10 n` numbers in the order of [`regressor`].
pub fn model_parameters(model: &Model) -> Vec<f64> {
    model.joints.iter().flat_map(|j| inertia_parameters(&j.inertia)).collect()
}

/// The columns of `A_j`: the body force of a unit parameter `p` at motion `v`, acceleration `a`,
/// `f = I_p a + v ×* I_p v`, with `I_p` the inertia whose parameter `p` is 1 and all others 0.
#[inline]
fn body_force_columns(v: &Motion, a: &Motion, out: &mut [Force; 10]) {
    for (p, col) in out.iter_mut().enumerate() {
        let mut unit = [0.0; 10];
        unit[p] = 1.0;
        let inertia = inertia_from_parameters(&unit);
        *col = inertia.mul_motion(a) + v.cross_force(&inertia.mul_motion(v));
    }
}

/// Fills `y` (n x 10 n, preallocated) with the rigid-body regressor at `(q, v, a)`: `rnea(q, v, a) = Y π` for
/// `π` = [`model_parameters`]. Gravity enters as in RNEA (a base acceleration `-g`).
pub fn regressor(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64], y: &mut DMatrix<f64>) -> Result<()> {
    let n = model.nv();
    check_shape(y, n, PARAMETERS_PER_BODY * n)?;
    rigid_body_columns(model, data, q, v, a, y)
}

/// Fills `y` (n x 12 n, preallocated) with the regressor of the rigid bodies followed by the friction columns:
/// viscous `q̇_i` at column `10 n + i` and Coulomb `tanh(q̇_i / w)` at column `11 n + i`, the smooth sign of
/// width `coulomb_width` = `w` (rad/s) that a simulated plant applies; `w ≤ 0` gives `sign(q̇_i)` (0 at
/// `q̇_i = 0`). A regressor whose Coulomb basis differs from the plant's misfits every sample near zero
/// velocity.
pub fn regressor_with_friction(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    coulomb_width: f64,
    y: &mut DMatrix<f64>,
) -> Result<()> {
    check_vector("coulomb_width", &[coulomb_width], 1)?;
    let n = model.nv();
    check_shape(y, n, (PARAMETERS_PER_BODY + 2) * n)?;
    rigid_body_columns(model, data, q, v, a, y)?;
    for i in 0..n {
        y[(i, 10 * n + i)] = v[i];
        y[(i, 11 * n + i)] = if coulomb_width > 0.0 {
            (v[i] / coulomb_width).tanh()
        } else if v[i] > 0.0 {
            1.0
        } else if v[i] < 0.0 {
            -1.0
        } else {
            0.0
        };
    }
    Ok(())
}

fn check_shape(y: &DMatrix<f64>, rows: usize, cols: usize) -> Result<()> {
    if y.nrows() != rows {
        return Err(Error::DimensionMismatch { what: "regressor rows", expected: rows, got: y.nrows() });
    }
    if y.ncols() != cols {
        return Err(Error::DimensionMismatch { what: "regressor columns", expected: cols, got: y.ncols() });
    }
    Ok(())
}

fn rigid_body_columns(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64], y: &mut DMatrix<f64>) -> Result<()> {
    let n = model.nv();
    check_vector("q", q, n)?;
    check_vector("v", v, n)?;
    check_vector("a", a, n)?;
    joint_transforms(model, data, q);
    y.fill(0.0);
    // Forward pass, RNEA's: a_0 = -g ; v_i = iXλ v_λ + S q̇_i ; a_i = iXλ a_λ + S q̈_i + v_i × S q̇_i
    motion_pass(model, data, v, Some(a), &Motion::new(-model.gravity, Vector3::zeros()));
    // Per body j: the columns A_j, then up the chain: Y[i, 10 j + p] = S_iᵀ (iX*_j A_j)_p, A ← λX*_i A.
    let mut columns = [Force::ZERO; 10];
    for j in 0..n {
        body_force_columns(&data.velocity[j], &data.acceleration[j], &mut columns);
        let mut i = j;
        loop {
            let joint = &model.joints[i];
            for (p, f) in columns.iter().enumerate() {
                y[(i, PARAMETERS_PER_BODY * j + p)] = joint.kind.project(f);
            }
            match joint.parent {
                Some(parent) => {
                    let x = &data.parent_from_joint[i];
                    for f in columns.iter_mut() {
                        *f = x.act_force(f);
                    }
                    i = parent;
                }
                None => break,
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rnea::rnea;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn arm() -> Model {
        Model::from_urdf_str(include_str!("../../../models/sarcos_master_arm.urdf")).unwrap()
    }

    /// A random (consistent) body inertia.
    fn random_inertia(rng: &mut ChaCha8Rng) -> Inertia {
        let m = rng.gen_range(0.1..5.0);
        let c = Vector3::new(rng.gen_range(-0.2..0.2), rng.gen_range(-0.2..0.2), rng.gen_range(-0.2..0.2));
        // I_c = tr(Σ) I₃ - Σ for a second moment Σ ⪰ 0: positive definite with the triangle inequalities.
        let l = Matrix3::from_fn(|_, _| rng.gen_range(-0.1..0.1));
        let sigma = l * l.transpose() * m + Matrix3::identity() * 1e-4;
        Inertia::from_com(m, c, Matrix3::identity() * sigma.trace() - sigma)
    }

    #[test]
    fn regressor_times_parameters_is_rnea_with_random_parameters() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut model = arm();
        for i in 0..model.nv() {
            model = model.with_body_inertia(i, random_inertia(&mut rng)).unwrap();
        }
        let n = model.nv();
        let mut data = Data::new(&model);
        let mut y = DMatrix::zeros(n, 10 * n);
        let pi = nalgebra::DVector::from_vec(model_parameters(&model));
        for _ in 0..20 {
            let mut r = || (0..n).map(|_| rng.gen_range(-2.0..2.0)).collect::<Vec<f64>>();
            let (q, v, a) = (r(), r(), r());
            regressor(&model, &mut data, &q, &v, &a, &mut y).unwrap();
            let tau = rnea(&model, &mut data, &q, &v, &a).unwrap().clone();
            let err = (&y * &pi - &tau).amax();
            assert!(err < 1e-10, "|Y π - rnea| = {err:e}");
        }
    }

    #[test]
    fn friction_columns_follow_the_rigid_body_ones() {
        let model = arm();
        let n = model.nv();
        let mut data = Data::new(&model);
        let mut y = DMatrix::zeros(n, 12 * n);
        let q = vec![0.1; n];
        let v: Vec<f64> = (0..n).map(|i| i as f64 - 3.0).collect();
        regressor_with_friction(&model, &mut data, &q, &v, &vec![0.0; n], 0.0, &mut y).unwrap();
        for i in 0..n {
            assert_eq!(y[(i, 10 * n + i)], v[i]);
            assert_eq!(y[(i, 11 * n + i)], v[i].signum() * (v[i] != 0.0) as u8 as f64);
        }
        // the plant's smooth sign tanh(v / w)
        regressor_with_friction(&model, &mut data, &q, &v, &vec![0.0; n], 0.5, &mut y).unwrap();
        for i in 0..n {
            assert_eq!(y[(i, 11 * n + i)], (v[i] / 0.5).tanh());
        }
        let mut wrong = DMatrix::zeros(n, 10 * n);
        assert!(regressor_with_friction(&model, &mut data, &q, &v, &q, 0.0, &mut wrong).is_err());
        assert!(regressor_with_friction(&model, &mut data, &q, &v, &q, f64::NAN, &mut y).is_err());
    }

    #[test]
    fn unchecked_inertias_are_accepted_only_by_the_unchecked_builder() {
        let mut p = inertia_parameters(&arm().joints()[0].inertia);
        p[0] = -1.0; // negative mass
        let bad = inertia_from_parameters(&p);
        assert!(arm().with_body_inertia(0, bad).is_err());
        assert_eq!(arm().with_body_inertia_unchecked(0, bad).unwrap().joints()[0].inertia, bad);
        p[0] = f64::NAN;
        assert!(arm().with_body_inertia_unchecked(0, inertia_from_parameters(&p)).is_err());
        assert!(arm().with_body_inertia_unchecked(99, bad).is_err());
    }

    #[test]
    fn parameters_round_trip() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let i = random_inertia(&mut rng);
        let back = inertia_from_parameters(&inertia_parameters(&i));
        assert_eq!((back.mass, back.first_moment), (i.mass, i.first_moment));
        assert!((back.rotational - i.rotational).amax() < 1e-15);
    }
}
