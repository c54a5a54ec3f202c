//! Jacobians: the world columns of every joint, frame Jacobians (world-aligned and local, 6 x n) and the
//! 3 x n position Jacobian of a point on a frame.

use nalgebra::{DMatrix, Vector3};

use crate::data::Data;
use crate::error::{check_vector, Result};
use crate::fk::{joint_transforms, world_transforms};
use crate::model::{FrameId, JointKind, Model};
use crate::spatial::{Motion, Transform};

/// The axes in which a frame Jacobian is expressed. Both give the velocity of the frame *origin*.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// World axes (Pinocchio's `LOCAL_WORLD_ALIGNED`): rows 0..3 are the origin's velocity in the world, as
    /// task-space control needs.
    LocalWorldAligned,
    /// The frame's own axes (Pinocchio's `LOCAL`).
    Local,
}

/// The world column `S_j` of joint `j` (its motion for a unit rate, world axes, referred to the world origin).
#[inline]
pub(crate) fn world_column(kind: &JointKind, world_from_joint: &Transform) -> Motion {
    let axis = kind.rotated_axis(&world_from_joint.rot);
    match kind {
        // A rotation about the axis through p: the body point at the origin moves with p × ω.
        JointKind::Revolute { .. } => Motion::new(world_from_joint.trans.cross(&axis), axis),
        JointKind::Prismatic { .. } => Motion::new(axis, Vector3::zeros()),
    }
}

/// Forward kinematics and the world column `S_j` of every joint (Pinocchio's `computeJointJacobians`): the
/// spatial velocity of body `i` in world coordinates is `Σ_{j ∈ support(i)} S_j q̇_j`.
pub fn joint_jacobians<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [Motion]> {
    check_vector("q", q, model.nv())?;
    joint_transforms(model, data, q);
    world_transforms(model, data);
    for (j, joint) in model.joints.iter().enumerate() {
        data.world_columns[j] = world_column(&joint.kind, &data.world_from_joint[j]);
    }
    Ok(&data.world_columns)
}

/// The 6 x n Jacobian of a frame's origin velocity `[v; ω]`, in world-aligned or local axes.
pub fn frame_jacobian<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    frame: FrameId,
    reference: ReferenceFrame,
) -> Result<&'d DMatrix<f64>> {
    check_vector("q", q, model.nv())?;
    joint_transforms(model, data, q);
    world_transforms(model, data);
    let placement = data.frame_placement(model, frame);
    fill_frame_jacobian(model, data, frame, &placement.trans);
    if reference == ReferenceFrame::Local {
        // Rotate both halves of every column into the frame's axes.
        for mut col in data.jacobian.column_iter_mut() {
            let lin = placement.rot.tr_mul(&Vector3::new(col[0], col[1], col[2]));
            let ang = placement.rot.tr_mul(&Vector3::new(col[3], col[4], col[5]));
            col.fixed_rows_mut::<3>(0).copy_from(&lin);
            col.fixed_rows_mut::<3>(3).copy_from(&ang);
        }
    }
    Ok(&data.jacobian)
}

/// The 3 x n Jacobian of the world velocity of the point at `offset` (frame coordinates) on `frame`.
pub fn point_jacobian<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    frame: FrameId,
    offset: &Vector3<f64>,
) -> Result<&'d DMatrix<f64>> {
    check_vector("q", q, model.nv())?;
    check_vector("offset", offset.as_slice(), 3)?;
    joint_transforms(model, data, q);
    world_transforms(model, data);
    let point = data.frame_placement(model, frame).act_point(offset);
    fill_point_jacobian(model, data, frame, &point);
    Ok(&data.point_jacobian)
}

/// World-aligned 6 x n Jacobian of the world point `p` on the body of `frame`, from the placements in `data`:
/// column j = `[S_j.lin + S_j.ang × p; S_j.ang]` for j in the support, zero elsewhere.
pub(crate) fn fill_frame_jacobian(model: &Model, data: &mut Data, frame: FrameId, p: &Vector3<f64>) {
    data.jacobian.fill(0.0);
    let mut j = model.frame(frame).joint;
    while let Some(jj) = j {
        let s = world_column(&model.joints[jj].kind, &data.world_from_joint[jj]).at_point(p);
        let mut col = data.jacobian.column_mut(jj);
        col.fixed_rows_mut::<3>(0).copy_from(&s.lin);
        col.fixed_rows_mut::<3>(3).copy_from(&s.ang);
        j = model.joints[jj].parent;
    }
}

/// The linear rows of [`fill_frame_jacobian`] into the 3 x n buffer.
pub(crate) fn fill_point_jacobian(model: &Model, data: &mut Data, frame: FrameId, p: &Vector3<f64>) {
    data.point_jacobian.fill(0.0);
    let mut j = model.frame(frame).joint;
    while let Some(jj) = j {
        let s = world_column(&model.joints[jj].kind, &data.world_from_joint[jj]).at_point(p);
        data.point_jacobian.column_mut(jj).copy_from(&s.lin);
        j = model.joints[jj].parent;
    }
}
