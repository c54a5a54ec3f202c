//! Forward kinematics: joint and frame placements.

use nalgebra::Matrix3;

use crate::data::Data;
use crate::error::{check_vector, Result};
use crate::model::{FrameId, JointKind, Model};
use crate::spatial::{Motion, Transform};

/// Fills `liMi = placement_i · X_J(q_i)` for every joint (placements relative to the parent only), unless
/// `data` already holds them for this model and this `q` bit for bit (see [`Data`]).
#[inline]
pub(crate) fn joint_transforms(model: &Model, data: &mut Data, q: &[f64]) {
    let same_q = data.placements_q.iter().zip(q).all(|(a, b)| a.to_bits() == b.to_bits());
    if same_q && data.placements_of == Some(model.kinematics_id) {
        return;
    }
    for (i, joint) in model.joints.iter().enumerate() {
        data.parent_from_joint[i] = joint_placement_in_parent(&joint.placement, &joint.kind, q[i]);
    }
    data.placements_q.copy_from_slice(q);
    data.placements_of = Some(model.kinematics_id);
    data.world_current = false;
}

/// `placement · X_J(q)` without forming the identity parts of `X_J`. A revolute joint about a coordinate axis
/// (most URDFs) rotates two columns of the placement's rotation and scales the third: 12 products instead of
/// Rodrigues' formula and a full 3 x 3 product, with the same entries as [`JointKind::transform`] to round-off.
#[inline]
fn joint_placement_in_parent(placement: &Transform, kind: &JointKind, q: f64) -> Transform {
    match kind {
        JointKind::Revolute { axis: a } => {
            let p = &placement.rot;
            let (s, c) = q.sin_cos();
            let (c0, c1, c2) = (p.column(0).into_owned(), p.column(1).into_owned(), p.column(2).into_owned());
            // Rodrigues with two zero components of the axis a: the rotation's entries on the axis' own row and
            // column are c + (1 - c) a_k² (≈ 1) and 0.
            let on_axis = |ak: f64| c + (1.0 - c) * ak * ak;
            let rot = if a.y == 0.0 && a.z == 0.0 {
                let sx = s * a.x;
                Matrix3::from_columns(&[c0 * on_axis(a.x), c1 * c + c2 * sx, c2 * c - c1 * sx])
            } else if a.x == 0.0 && a.z == 0.0 {
                let sy = s * a.y;
                Matrix3::from_columns(&[c0 * c - c2 * sy, c1 * on_axis(a.y), c2 * c + c0 * sy])
            } else if a.x == 0.0 && a.y == 0.0 {
                let sz = s * a.z;
                Matrix3::from_columns(&[c0 * c + c1 * sz, c1 * c - c0 * sz, c2 * on_axis(a.z)])
            } else {
                p * kind.transform(q).rot
            };
            Transform { rot, trans: placement.trans }
        }
        JointKind::Prismatic { axis } => {
            Transform { rot: placement.rot, trans: placement.trans + placement.rot * (axis * q) }
        }
    }
}

/// Fills `oMi = oMλ(i) · liMi` from the parent placements already in `data`, unless it was done since they were
/// last computed.
#[inline]
pub(crate) fn world_transforms(model: &Model, data: &mut Data) {
    if data.world_current {
        return;
    }
    for (i, joint) in model.joints.iter().enumerate() {
        data.world_from_joint[i] = match joint.parent {
            Some(p) => data.world_from_joint[p].compose(&data.parent_from_joint[i]),
            None => data.parent_from_joint[i],
        };
    }
    data.world_current = true;
}

/// Forward kinematics: the placement of every joint frame in the world, for the configuration `q`.
/// Read them with [`Data::joint_placements`] and [`Data::frame_placement`].
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
    check_vector("q", q, model.nv())?;
    joint_transforms(model, data, q);
    world_transforms(model, data);
    Ok(())
}

/// The world placement of one frame at configuration `q` (runs forward kinematics).
pub fn frame_placement(model: &Model, data: &mut Data, q: &[f64], frame: FrameId) -> Result<Transform> {
    forward_kinematics(model, data, q)?;
    Ok(data.frame_placement(model, frame))
}

/// Body velocities and the body accelerations at `q̈ = 0` without gravity, local frames, from the placements
/// `liMi` in `data`: [`motion_pass`] with `a = 0` and a fixed base at rest.
#[inline]
pub(crate) fn velocity_pass(model: &Model, data: &mut Data, v: &[f64]) {
    motion_pass(model, data, v, None, &Motion::ZERO);
}

/// The forward pass of RNEA (Featherstone, Table 5.1), local frames, from the placements `liMi` in `data`:
/// `v_i = iXλ v_λ + S q̇_i`, `a_i = iXλ a_λ + v_i × S q̇_i + S q̈_i`, with `a_0 = base` (`-g` for gravity) and
/// `q̈ = 0` when `a` is `None`.
#[inline]
pub(crate) fn motion_pass(model: &Model, data: &mut Data, v: &[f64], a: Option<&[f64]>, base: &Motion) {
    for (i, joint) in model.joints.iter().enumerate() {
        let x = &data.parent_from_joint[i];
        let (v_parent, a_parent) = match joint.parent {
            Some(p) => (x.inv_act_motion(&data.velocity[p]), x.inv_act_motion(&data.acceleration[p])),
            None => (Motion::ZERO, x.inv_act_motion(base)),
        };
        let vj = joint.kind.motion(v[i]);
        let vi = v_parent + vj;
        let mut ai = a_parent + vi.cross_motion(&vj);
        if let Some(a) = a {
            ai += joint.kind.motion(a[i]);
        }
        data.velocity[i] = vi;
        data.acceleration[i] = ai;
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Rotation3, Vector3};

    use super::*;

    /// A `Data` reuses its placements for the same tree at the same `q` (a marker planted in them shows through)
    /// and recomputes them for another `q` or another parse of the same URDF.
    #[test]
    fn placements_are_reused_for_the_same_tree_and_configuration_only() {
        let urdf = include_str!("../../../models/iiwa.urdf");
        let model = Model::from_urdf_str(urdf).unwrap();
        let mut data = Data::new(&model);
        let q = [0.1, -0.2, 0.3, -1.0, 0.2, 0.5, -0.1];
        forward_kinematics(&model, &mut data, &q).unwrap();
        let honest = data.world_from_joint[6];
        let plant_marker = |data: &mut Data| {
            data.parent_from_joint[6].trans.x += 1.0;
            data.world_current = false;
        };
        plant_marker(&mut data);
        forward_kinematics(&model, &mut data, &q).unwrap();
        assert!((data.world_from_joint[6].trans - honest.trans).norm() > 0.5, "the placements were recomputed at the same q");
        let mut other = q;
        other[0] += 1e-3;
        forward_kinematics(&model, &mut data, &other).unwrap();
        forward_kinematics(&model, &mut data, &q).unwrap();
        assert_eq!(data.world_from_joint[6], honest, "another q did not recompute");
        plant_marker(&mut data);
        forward_kinematics(&model.clone(), &mut data, &q).unwrap();
        assert!((data.world_from_joint[6].trans - honest.trans).norm() > 0.5, "a clone is the same tree");
        forward_kinematics(&Model::from_urdf_str(urdf).unwrap(), &mut data, &q).unwrap();
        assert_eq!(data.world_from_joint[6], honest, "another parse did not recompute");
    }

    /// The coordinate-axis shortcuts give `placement · X_J(q)` of Rodrigues' formula, for each axis and sign.
    #[test]
    fn coordinate_axis_rotations_equal_rodrigues() {
        let placement = Transform { rot: *Rotation3::from_euler_angles(0.3, -0.7, 1.1).matrix(), trans: Vector3::new(0.1, 0.2, 0.3) };
        for axis in [Vector3::x(), Vector3::y(), Vector3::z(), -Vector3::x(), -Vector3::y(), -Vector3::z()] {
            let kind = JointKind::Revolute { axis };
            for q in [-2.9, -0.4, 0.0, 0.8, 3.1] {
                let got = joint_placement_in_parent(&placement, &kind, q);
                let want = placement.compose(&kind.transform(q));
                assert!((got.rot - want.rot).amax() < 1e-15, "axis {axis:?}, q {q}: {} vs {}", got.rot, want.rot);
                assert_eq!(got.trans, want.trans);
            }
        }
    }
}
