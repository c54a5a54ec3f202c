//! Forward kinematics: joint and frame placements.

use crate::data::Data;
use crate::error::{check_vector, Result};
use crate::model::{FrameId, Model};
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

/// `placement · X_J(q)` without forming the identity parts of `X_J`.
#[inline]
fn joint_placement_in_parent(placement: &Transform, kind: &crate::model::JointKind, q: f64) -> Transform {
    match kind {
        crate::model::JointKind::Revolute { .. } => {
            Transform { rot: placement.rot * kind.transform(q).rot, trans: placement.trans }
        }
        crate::model::JointKind::Prismatic { axis } => {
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
