//! Task spaces: the 3-D position of a point on a frame (the paper's task) and the 6-D pose of a frame with the
//! quaternion orientation error of the journal version (Nakanishi et al., IJRR 27(6), 2008).
//!
//! | task | `m` (velocity rows) | coordinates of `x` | `ẋ`, `ẍ` |
//! |---|---|---|---|
//! | [`Task::Position`] | 3 | `[x, y, z]` (m, world) | linear velocity, acceleration of the point |
//! | [`Task::Pose`] | 6 | `[x, y, z, w, qx, qy, qz]`: position and unit quaternion, **scalar first** | `[v; ω]`, `[a; ω̇]`, world axes |
//!
//! The Jacobian is the world-aligned one (rows: the point's velocity, then for a pose the angular velocity) and
//! `J̇ q̇` the classical acceleration at `q̈ = 0` (conventions.md).

use nalgebra::{DMatrix, DVector, Quaternion, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use taskspace_dynamics::{Data, FrameId, JointKind, Model};

use crate::error::{check_vector, ControlError};

/// What the controller controls: a description by frame name, serialisable with the results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Task {
    /// The world position of the point at `offset` (frame coordinates, m) on `frame`: the paper's task, m = 3.
    Position {
        /// A frame (URDF link) name.
        frame: String,
        /// The point in the frame's coordinates.
        #[serde(default)]
        offset: [f64; 3],
    },
    /// The position and orientation of the origin of `frame`, m = 6. The orientation error is the quaternion
    /// error of the journal version, see [`orientation_error`].
    Pose {
        /// A frame (URDF link) name.
        frame: String,
    },
}

impl Default for Task {
    /// The paper's task on the default robot: the position of the origin of `hand`.
    fn default() -> Self {
        Task::position("hand")
    }
}

impl Task {
    /// The position of the origin of `frame`.
    pub fn position(frame: impl Into<String>) -> Self {
        Task::Position { frame: frame.into(), offset: [0.0; 3] }
    }

    /// The pose of `frame`.
    pub fn pose(frame: impl Into<String>) -> Self {
        Task::Pose { frame: frame.into() }
    }

    /// The frame name.
    pub fn frame(&self) -> &str {
        match self {
            Task::Position { frame, .. } | Task::Pose { frame } => frame,
        }
    }

    /// `m`, the number of task velocity (and acceleration) rows: 3 or 6.
    pub fn dim(&self) -> usize {
        match self {
            Task::Position { .. } => 3,
            Task::Pose { .. } => 6,
        }
    }

    /// `"position"` or `"pose"`, as in the serialised form's `kind`.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Task::Position { .. } => "position",
            Task::Pose { .. } => "pose",
        }
    }

    /// The number of coordinates of a task position `x`: 3, or 7 for a pose (position and quaternion).
    pub fn coordinates(&self) -> usize {
        match self {
            Task::Position { .. } => 3,
            Task::Pose { .. } => 7,
        }
    }
}

/// The orientation error `e_o` of a pose task, "desired minus actual" like `e = x_d - x`:
///
/// `e_o = η ε_d - η_d ε - S(ε_d) ε`
///
/// for the actual orientation `(η, ε)` and the desired `(η_d, ε_d)`. It is the vector part of `Q_d Q⁻¹`, i.e. of
/// the rotation (in world axes) that takes the actual orientation to the desired one, so for small errors
/// `e_o ≈ θ / 2` with `θ` that rotation vector. The journal version writes its negative,
/// `η_d ε - η ε_d + S(ε_d) ε` (the vector part of `Q Q_d⁻¹`), and subtracts it. The sign of `Q_d` is chosen so
/// that `Q_d · Q ≥ 0` (the short way round).
pub fn orientation_error(desired: &UnitQuaternion<f64>, actual: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (q, mut qd) = (actual.quaternion(), *desired.quaternion());
    if q.coords.dot(&qd.coords) < 0.0 {
        qd = -qd;
    }
    let (eta, eps) = (q.w, q.imag());
    let (eta_d, eps_d) = (qd.w, qd.imag());
    eps_d * eta - eps * eta_d - eps_d.cross(&eps)
}

/// A unit quaternion from `[w, x, y, z]`, normalised; `None` for the zero quaternion.
pub(crate) fn quaternion_from_slice(wxyz: &[f64]) -> Option<UnitQuaternion<f64>> {
    let q = Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
    let norm = q.norm();
    (norm > 0.0 && norm.is_finite()).then(|| UnitQuaternion::new_unchecked(q / norm))
}

/// A task resolved against a model: the frame handle, the body carrying it and the point.
#[derive(Clone, Debug)]
pub(crate) struct TaskFrame {
    pub(crate) frame: FrameId,
    /// The joints that move the frame, root first.
    support: Vec<usize>,
    pub(crate) offset: Vector3<f64>,
    pub(crate) pose: bool,
}

/// The task position of the last kinematics evaluation.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TaskPlacement {
    /// The task point in world coordinates.
    pub(crate) position: Vector3<f64>,
    /// The frame's orientation (identity for a position task).
    pub(crate) rotation: UnitQuaternion<f64>,
}

impl TaskFrame {
    pub(crate) fn new(model: &Model, task: &Task) -> Result<Self, ControlError> {
        // room for the longest support chain, so that `reassign` never allocates
        let mut frame = TaskFrame { frame: model.frame_id(task.frame())?, support: Vec::with_capacity(model.nv()), offset: Vector3::zeros(), pose: false };
        frame.reassign(model, task)?;
        Ok(frame)
    }

    /// Resolves `task` into `self`, reusing the support chain's storage; on an error `self` is unchanged.
    pub(crate) fn reassign(&mut self, model: &Model, task: &Task) -> Result<(), ControlError> {
        let frame = model.frame_id(task.frame())?;
        let (offset, pose) = match task {
            Task::Position { offset, .. } => {
                check_vector("task.offset", offset, 3)?;
                (Vector3::from(*offset), false)
            }
            Task::Pose { .. } => (Vector3::zeros(), true),
        };
        self.support.clear();
        let mut j = model.frame(frame).joint;
        while let Some(jj) = j {
            self.support.push(jj);
            j = model.joints()[jj].parent;
        }
        self.support.reverse();
        (self.frame, self.offset, self.pose) = (frame, offset, pose);
        Ok(())
    }

    /// The task kinematics from the joint placements of the last kinematics call in `data` (at `q`) and the joint
    /// velocities `v`, in one pass along the support chain, root first: the task placement (returned), `J`,
    /// `ẋ = J q̇` and, as `rates` asks, `J̇ q̇` and `J̇`.
    ///
    /// Column `j` of `J` is `[a_j × (p - p_j); a_j]` (revolute, world axis `a_j` through `p_j`) or `[a_j; 0]`
    /// (prismatic), the angular rows only for a pose. The same pass gives each body's angular velocity and the
    /// velocity of its joint origin (fixed on the parent body): `ω_j = ω_λ + a_j q̇_j`,
    /// `ṗ_j = ṗ_λ + ω_λ × (p_j - p_λ)` (`+ a_j q̇_j` if prismatic). With `ȧ_j = ω_j × a_j`, column `j` of `J̇` is
    /// `[ȧ_j × (p - p_j) + a_j × (ṗ - ṗ_j); ȧ_j]` (revolute) or `[ȧ_j; 0]` (prismatic), and `J̇ q̇ = Σ_j q̇_j J̇_j`,
    /// whose `a_j × ṗ` terms sum to `ω × ṗ`: the classical acceleration of the point at `q̈ = 0`, as the dynamics
    /// library's `J̇` (jdot.rs), without its second kinematics and velocity pass.
    pub(crate) fn kinematics(
        &self,
        model: &Model,
        data: &Data,
        v: &[f64],
        (jac, xdot): (&mut DMatrix<f64>, &mut DVector<f64>),
        mut rates: Rates<'_>,
    ) -> TaskPlacement {
        let joints = model.joints();
        let placement = data.frame_placement(model, self.frame);
        let p = placement.act_point(&self.offset);
        let want_rates = !matches!(rates, Rates::None);
        jac.fill(0.0);
        if let Rates::Full(jdot, _) = &mut rates {
            jdot.fill(0.0);
        }
        let zero = Vector3::zeros();
        let (mut p_dot, mut omega, mut origin, mut origin_dot) = (zero, zero, zero, zero);
        // Σ q̇_j J̇_j without the a_j × ṗ terms (linear), and Σ q̇_j ȧ_j (angular)
        let (mut bias_lin, mut bias_ang) = (zero, zero);
        for &j in &self.support {
            let x = data.joint_placement(j);
            let axis = joints[j].kind.rotated_axis(&x.rot);
            // ṗ_j = ṗ_λ + ω_λ × (p_j - p_λ)
            origin_dot += omega.cross(&(x.trans - origin));
            origin = x.trans;
            let revolute = matches!(joints[j].kind, JointKind::Revolute { .. });
            let (col_lin, col_ang) = if revolute { (axis.cross(&(p - origin)), axis) } else { (axis, zero) };
            let mut col = jac.column_mut(j);
            col.fixed_rows_mut::<3>(0).copy_from(&col_lin);
            if self.pose {
                col.fixed_rows_mut::<3>(3).copy_from(&col_ang);
            }
            p_dot += col_lin * v[j];
            omega += col_ang * v[j];
            if want_rates {
                let axis_dot = omega.cross(&axis);
                let (rate_lin, rate_ang) =
                    if revolute { (axis_dot.cross(&(p - origin)) - axis.cross(&origin_dot), axis_dot) } else { (axis_dot, zero) };
                bias_lin += rate_lin * v[j];
                bias_ang += rate_ang * v[j];
                if let Rates::Full(jdot, _) = &mut rates {
                    let mut col = jdot.column_mut(j);
                    col.fixed_rows_mut::<3>(0).copy_from(&rate_lin);
                    if self.pose {
                        col.fixed_rows_mut::<3>(3).copy_from(&rate_ang);
                    }
                }
            }
            if !revolute {
                origin_dot += axis * v[j];
            }
        }
        xdot.fixed_rows_mut::<3>(0).copy_from(&p_dot);
        if self.pose {
            xdot.fixed_rows_mut::<3>(3).copy_from(&omega);
        }
        match &mut rates {
            Rates::None => {}
            Rates::Bias(jdot_v) | Rates::Full(_, jdot_v) => {
                jdot_v.fixed_rows_mut::<3>(0).copy_from(&(bias_lin + omega.cross(&p_dot)));
                if self.pose {
                    jdot_v.fixed_rows_mut::<3>(3).copy_from(&bias_ang);
                }
            }
        }
        if let Rates::Full(jdot, _) = rates {
            // the a_j × ṗ term of each revolute column
            for &j in &self.support {
                if let JointKind::Revolute { axis } = joints[j].kind {
                    let a_cross = (data.joint_placement(j).rot * axis).cross(&p_dot);
                    let mut col = jdot.fixed_view_mut::<3, 1>(0, j);
                    col += a_cross;
                }
            }
        }
        let rotation = if self.pose {
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(placement.rot))
        } else {
            UnitQuaternion::identity()
        };
        TaskPlacement { position: p, rotation }
    }
}

/// What [`TaskFrame::kinematics`] computes besides `x`, `J` and `ẋ`.
pub(crate) enum Rates<'a> {
    /// Nothing more (laws 1, 2).
    None,
    /// `J̇ q̇` (laws 4-8).
    Bias(&'a mut DVector<f64>),
    /// `J̇` and `J̇ q̇` (law 3).
    Full(&'a mut DMatrix<f64>, &'a mut DVector<f64>),
}

#[cfg(test)]
mod tests {
    use super::*;
    use taskspace_dynamics::{
        forward_kinematics, frame_classical_acceleration, frame_jacobian, frame_jacobian_time_variation,
        point_classical_acceleration, point_jacobian, point_jacobian_time_variation, ReferenceFrame,
    };

    /// `J`, `J̇` and `J̇ q̇` of [`TaskFrame::kinematics`] against the dynamics library's, on both bundled arms, for a point at an
    /// offset and for a pose.
    #[test]
    fn jacobian_and_its_rates_match_the_dynamics_library() {
        for (file, frame) in [("sarcos_master_arm.urdf", "hand"), ("panda_arm7.urdf", "panda_hand_tcp")] {
            let model = Model::from_urdf_file(format!("{}/../../models/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
            let id = model.frame_id(frame).unwrap();
            let mut data = Data::new(&model);
            for (k, task) in [Task::Position { frame: frame.into(), offset: [0.03, -0.02, 0.05] }, Task::pose(frame)].iter().enumerate() {
                let tf = TaskFrame::new(&model, task).unwrap();
                let m = task.dim();
                for s in 0..10 {
                    let q: Vec<f64> = (0..7).map(|i| ((i * 7 + s * 3 + k) as f64 * 0.37).sin()).collect();
                    let v: Vec<f64> = (0..7).map(|i| ((i * 5 + s) as f64 * 0.91).cos() * 2.0).collect();
                    forward_kinematics(&model, &mut data, &q).unwrap();
                    let (mut jac, mut jdot, mut jdot_v) = (DMatrix::zeros(m, 7), DMatrix::zeros(m, 7), DVector::zeros(m));
                    let (mut xdot, mut bias_only) = (DVector::zeros(m), DVector::zeros(m));
                    tf.kinematics(&model, &data, &v, (&mut jac, &mut xdot), Rates::Full(&mut jdot, &mut jdot_v));
                    tf.kinematics(&model, &data, &v, (&mut jac, &mut xdot), Rates::Bias(&mut bias_only));
                    assert_eq!(bias_only, jdot_v);
                    assert!((&xdot - &jac * DVector::from_column_slice(&v)).amax() < 1e-14, "ẋ = J q̇");
                    let (jac_ref, jdot_ref, a_ref) = if tf.pose {
                        let j = frame_jacobian(&model, &mut data, &q, id, ReferenceFrame::LocalWorldAligned).unwrap().clone();
                        let jd = frame_jacobian_time_variation(&model, &mut data, &q, &v, id).unwrap().clone();
                        let a = frame_classical_acceleration(&model, &mut data, &q, &v, id).unwrap();
                        (j, jd, DVector::from_iterator(6, a.lin.iter().chain(a.ang.iter()).copied()))
                    } else {
                        let j = point_jacobian(&model, &mut data, &q, id, &tf.offset).unwrap().clone();
                        let jd = point_jacobian_time_variation(&model, &mut data, &q, &v, id, &tf.offset).unwrap().clone();
                        let a = point_classical_acceleration(&model, &mut data, &q, &v, id, &tf.offset).unwrap();
                        (j, jd, DVector::from_column_slice(a.as_slice()))
                    };
                    assert!((&jac - jac_ref).amax() < 1e-14, "{file} {task:?}: J");
                    assert!((&jdot - jdot_ref).amax() < 1e-12, "{file} {task:?}: J̇");
                    assert!((&jdot_v - a_ref).amax() < 1e-12, "{file} {task:?}: J̇ q̇");
                }
            }
        }
    }
}
