//! The task-space bias acceleration `J̇ q̇` (classical acceleration of a frame origin at `q̈ = 0`) and the
//! Jacobian's time derivative `J̇` itself (Hsu's law, paper eq. (30), needs it for `J̇†`).

use nalgebra::{DMatrix, Vector3};

use crate::data::Data;
use crate::error::{check_vector, Result};
use crate::fk::{joint_transforms, velocity_pass, world_transforms};
use crate::model::{FrameId, JointKind, Model};
use crate::spatial::Motion;

/// `J̇ q̇` of a frame origin in world axes: `lin` is the classical (not spatial) linear acceleration of the origin
/// at `q̈ = 0`, `ang` the angular acceleration. This is the `J̇ q̇` of the paper's eqs. (4), (6) and (20)-(62).
pub fn frame_classical_acceleration(model: &Model, data: &mut Data, q: &[f64], v: &[f64], frame: FrameId) -> Result<Motion> {
    point_bias_acceleration(model, data, q, v, frame, &Vector3::zeros())
}

/// The classical acceleration at `q̈ = 0` of the point at `offset` (frame coordinates) on `frame`, world axes:
/// the `J̇ q̇` of a point task.
pub fn point_classical_acceleration(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    frame: FrameId,
    offset: &Vector3<f64>,
) -> Result<Vector3<f64>> {
    Ok(point_bias_acceleration(model, data, q, v, frame, offset)?.lin)
}

fn point_bias_acceleration(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    frame: FrameId,
    offset: &Vector3<f64>,
) -> Result<Motion> {
    let n = model.nv();
    check_vector("q", q, n)?;
    check_vector("v", v, n)?;
    check_vector("offset", offset.as_slice(), 3)?;
    joint_transforms(model, data, q);
    let f = model.frame(frame);
    let Some(body) = f.joint else { return Ok(Motion::ZERO) };
    world_transforms(model, data);
    velocity_pass(model, data, v);
    Ok(classical_acceleration_of_point(data, body, &f.placement.act_point(offset)))
}

/// Classical acceleration `a_r + ω × v_r` at the point `r` (body coordinates) of `body`, rotated to world axes,
/// from the velocity pass in `data`.
#[inline]
pub(crate) fn classical_acceleration_of_point(data: &Data, body: usize, r: &Vector3<f64>) -> Motion {
    let vel = data.velocity[body].at_point(r);
    let acc = data.acceleration[body].at_point(r);
    let rot = &data.world_from_joint[body].rot;
    Motion::new(rot * (acc.lin + vel.ang.cross(&vel.lin)), rot * acc.ang)
}

/// `J̇` of a frame origin, world-aligned, 6 x n: `d/dt J_lwa(q)` along the velocity `v`.
pub fn frame_jacobian_time_variation<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    frame: FrameId,
) -> Result<&'d DMatrix<f64>> {
    jacobian_time_variation(model, data, q, v, frame, &Vector3::zeros(), false)?;
    Ok(&data.jacobian)
}

/// `J̇` of the point at `offset` (frame coordinates) on `frame`, world axes, 3 x n.
pub fn point_jacobian_time_variation<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    frame: FrameId,
    offset: &Vector3<f64>,
) -> Result<&'d DMatrix<f64>> {
    jacobian_time_variation(model, data, q, v, frame, offset, true)?;
    Ok(&data.point_jacobian)
}

/// Column j of `J̇` for a revolute joint with world axis `a` through `p_j`, both moving with body j:
/// `ȧ = ω_j × a`, `d/dt [a × (p - p_j); a] = [ȧ × (p - p_j) + a × (ṗ - ṗ_j); ȧ]`; prismatic: `[ȧ; 0]`.
fn jacobian_time_variation(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    frame: FrameId,
    offset: &Vector3<f64>,
    point_only: bool,
) -> Result<()> {
    let n = model.nv();
    check_vector("q", q, n)?;
    check_vector("v", v, n)?;
    check_vector("offset", offset.as_slice(), 3)?;
    joint_transforms(model, data, q);
    world_transforms(model, data);
    velocity_pass(model, data, v);
    data.jacobian.fill(0.0);
    data.point_jacobian.fill(0.0);
    let f = model.frame(frame);
    let Some(body) = f.joint else { return Ok(()) };
    let r = f.placement.act_point(offset);
    let x_body = &data.world_from_joint[body];
    let p = x_body.act_point(&r);
    let p_dot = x_body.rot * data.velocity[body].at_point(&r).lin;
    let mut j = Some(body);
    while let Some(jj) = j {
        let x = &data.world_from_joint[jj];
        let omega = x.rot * data.velocity[jj].ang;
        let pj_dot = x.rot * data.velocity[jj].lin;
        let axis = model.joints[jj].kind.rotated_axis(&x.rot);
        let axis_dot = omega.cross(&axis);
        let col = match model.joints[jj].kind {
            JointKind::Revolute { .. } => Motion::new(
                axis_dot.cross(&(p - x.trans)) + axis.cross(&(p_dot - pj_dot)),
                axis_dot,
            ),
            JointKind::Prismatic { .. } => Motion::new(axis_dot, Vector3::zeros()),
        };
        if point_only {
            data.point_jacobian.column_mut(jj).copy_from(&col.lin);
        } else {
            let mut c = data.jacobian.column_mut(jj);
            c.fixed_rows_mut::<3>(0).copy_from(&col.lin);
            c.fixed_rows_mut::<3>(3).copy_from(&col.ang);
        }
        j = model.joints[jj].parent;
    }
    Ok(())
}
