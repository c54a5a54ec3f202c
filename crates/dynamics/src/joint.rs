//! What each algorithm needs of a joint: its transform, its motion subspace `S` and the projection `Sᵀ f`.

use nalgebra::{Matrix3, Vector3, Vector6};

use crate::model::JointKind;
use crate::spatial::{Force, Inertia, Motion};

impl JointKind {
    /// The joint's motion `S q̇` for a joint rate `qd`, in the joint frame.
    #[inline]
    pub fn motion(&self, qd: f64) -> Motion {
        match self {
            JointKind::Revolute { axis } => Motion { lin: nalgebra::Vector3::zeros(), ang: axis * qd },
            JointKind::Prismatic { axis } => Motion { lin: axis * qd, ang: nalgebra::Vector3::zeros() },
        }
    }

    /// The joint's generalised force `Sᵀ f` from a body force in the joint frame.
    #[inline]
    pub fn project(&self, f: &Force) -> f64 {
        match self {
            JointKind::Revolute { axis } => axis.dot(&f.ang),
            JointKind::Prismatic { axis } => axis.dot(&f.lin),
        }
    }

    /// `R a`: the joint's axis in the axes of a frame rotated by `R` from the joint frame; for a coordinate axis
    /// (most URDFs) a column of `R`, without the products by the axis' zero components.
    #[inline]
    pub fn rotated_axis(&self, rot: &Matrix3<f64>) -> Vector3<f64> {
        let a = self.axis();
        if a.y == 0.0 && a.z == 0.0 {
            rot.column(0) * a.x
        } else if a.x == 0.0 && a.z == 0.0 {
            rot.column(1) * a.y
        } else if a.x == 0.0 && a.y == 0.0 {
            rot.column(2) * a.z
        } else {
            rot * a
        }
    }

    /// `I S`: the momentum of a body of inertia `inertia` moving with this joint at unit rate (CRBA's `F`),
    /// without the products by the zero half of `S`.
    #[inline]
    pub fn inertia_times_subspace(&self, inertia: &Inertia) -> Force {
        match self {
            JointKind::Revolute { axis } => Force { lin: axis.cross(&inertia.first_moment), ang: inertia.rotational * axis },
            JointKind::Prismatic { axis } => Force { lin: axis * inertia.mass, ang: inertia.first_moment.cross(axis) },
        }
    }

    /// The motion subspace `S` as a `[lin; ang]` 6-vector.
    #[inline]
    pub fn subspace(&self) -> Vector6<f64> {
        let m = self.motion(1.0);
        Vector6::new(m.lin.x, m.lin.y, m.lin.z, m.ang.x, m.ang.y, m.ang.z)
    }
}
