//! Fixed-size spatial algebra: motions, forces, rigid transforms and rigid-body inertias.
//!
//! Every 6-D quantity is stored as a pair of 3-vectors, **linear part first** (`[linear; angular]`, the order of
//! Pinocchio and of the golden data; Featherstone's book uses `[angular; linear]`). A motion (twist) is
//! `(v, ω)`: the velocity of the body point at the frame origin and the angular velocity. A force (wrench) is
//! `(f, n)`: the force and the moment about the frame origin. Formulas follow Featherstone, *Rigid Body Dynamics
//! Algorithms* (2008), chapter 2, rewritten for this order.

use nalgebra::{Matrix3, Vector3};

/// Skew-symmetric matrix `[u]×` such that `[u]× w = u × w`.
#[inline]
pub fn skew(u: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -u.z, u.y, u.z, 0.0, -u.x, -u.y, u.x, 0.0)
}

/// A spatial motion vector (twist or spatial acceleration): `lin` is the velocity (or acceleration) of the body
/// point at the frame origin, `ang` the angular part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Linear part (m/s or m/s²).
    pub lin: Vector3<f64>,
    /// Angular part (rad/s or rad/s²).
    pub ang: Vector3<f64>,
}

/// A spatial force vector (wrench): `lin` is the force, `ang` the moment about the frame origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Force {
    /// Force (N).
    pub lin: Vector3<f64>,
    /// Moment about the frame origin (N m).
    pub ang: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    pub const ZERO: Motion = Motion { lin: Vector3::new(0.0, 0.0, 0.0), ang: Vector3::new(0.0, 0.0, 0.0) };

    /// A motion from its linear and angular parts.
    #[inline]
    pub fn new(lin: Vector3<f64>, ang: Vector3<f64>) -> Self {
        Motion { lin, ang }
    }

    /// Motion cross product `self × m` (Featherstone eq. 2.31): `[ω × m_lin + v × m_ang; ω × m_ang]`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion { lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang), ang: self.ang.cross(&m.ang) }
    }

    /// Force cross product `self ×* f` (Featherstone eq. 2.32): `[ω × f; ω × n + v × f]`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force { lin: self.ang.cross(&f.lin), ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin) }
    }

    /// The power `self · f` of a force on this motion.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.lin.dot(&f.lin) + self.ang.dot(&f.ang)
    }

    /// `self * s`.
    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion { lin: self.lin * s, ang: self.ang * s }
    }

    /// The same motion referred to a point displaced by `r` from the frame origin (axes unchanged):
    /// `[v + ω × r; ω]`.
    #[inline]
    pub fn at_point(&self, r: &Vector3<f64>) -> Motion {
        Motion { lin: self.lin + self.ang.cross(r), ang: self.ang }
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion { lin: self.lin + o.lin, ang: self.ang + o.ang }
    }
}

impl std::ops::AddAssign for Motion {
    #[inline]
    fn add_assign(&mut self, o: Motion) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}

impl std::ops::Sub for Motion {
    type Output = Motion;
    #[inline]
    fn sub(self, o: Motion) -> Motion {
        Motion { lin: self.lin - o.lin, ang: self.ang - o.ang }
    }
}

impl Force {
    /// The zero force.
    pub const ZERO: Force = Force { lin: Vector3::new(0.0, 0.0, 0.0), ang: Vector3::new(0.0, 0.0, 0.0) };

    /// A force from its linear part (force) and angular part (moment).
    #[inline]
    pub fn new(lin: Vector3<f64>, ang: Vector3<f64>) -> Self {
        Force { lin, ang }
    }

    /// `self * s`.
    #[inline]
    pub fn scale(&self, s: f64) -> Force {
        Force { lin: self.lin * s, ang: self.ang * s }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force { lin: self.lin + o.lin, ang: self.ang + o.ang }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}

impl std::ops::Sub for Force {
    type Output = Force;
    #[inline]
    fn sub(self, o: Force) -> Force {
        Force { lin: self.lin - o.lin, ang: self.ang - o.ang }
    }
}

/// A rigid transform `A ← B`: the placement of frame B in frame A. `rot` maps B coordinates to A coordinates and
/// `trans` is B's origin in A, so `p_A = rot · p_B + trans`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Rotation from B axes to A axes.
    pub rot: Matrix3<f64>,
    /// Origin of B expressed in A.
    pub trans: Vector3<f64>,
}

impl Transform {
    /// The identity placement.
    pub const IDENTITY: Transform = Transform {
        rot: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        trans: Vector3::new(0.0, 0.0, 0.0),
    };

    /// A transform from a rotation and a translation.
    #[inline]
    pub fn new(rot: Matrix3<f64>, trans: Vector3<f64>) -> Self {
        Transform { rot, trans }
    }

    /// A URDF `<origin xyz rpy>`: fixed-axis roll-pitch-yaw, `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let rot = nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner();
        Transform { rot, trans: Vector3::from(xyz) }
    }

    /// Composition `self * other`: if `self` is `A ← B` and `other` is `B ← C`, the result is `A ← C`.
    #[inline]
    pub fn compose(&self, other: &Transform) -> Transform {
        Transform { rot: self.rot * other.rot, trans: self.rot * other.trans + self.trans }
    }

    /// The inverse placement `B ← A`.
    #[inline]
    pub fn inverse(&self) -> Transform {
        let rt = self.rot.transpose();
        Transform { rot: rt, trans: -(rt * self.trans) }
    }

    /// A point given in B, expressed in A.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }

    /// A motion given in B, expressed in A: `ω_A = R ω`, `v_A = R v + t × ω_A`.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let ang = self.rot * m.ang;
        Motion { lin: self.rot * m.lin + self.trans.cross(&ang), ang }
    }

    /// A motion given in A, expressed in B: `ω_B = Rᵀ ω`, `v_B = Rᵀ (v - t × ω)`.
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))),
            ang: self.rot.tr_mul(&m.ang),
        }
    }

    /// A force given in B, expressed in A: `f_A = R f`, `n_A = R n + t × f_A`.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rot * f.lin;
        Force { lin, ang: self.rot * f.ang + self.trans.cross(&lin) }
    }

    /// A force given in A, expressed in B: `f_B = Rᵀ f`, `n_B = Rᵀ (n - t × f)`.
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        Force {
            lin: self.rot.tr_mul(&f.lin),
            ang: self.rot.tr_mul(&(f.ang - self.trans.cross(&f.lin))),
        }
    }

    /// A rigid-body inertia given in B, expressed in A (see [`Inertia`] for the representation):
    /// `h_A = R h + m t`, `Ī_A = R Ī Rᵀ - ([Rh]×[t]× + [t]×[Rh]×) - m [t]×²`.
    #[inline]
    pub fn act_inertia(&self, i: &Inertia) -> Inertia {
        let rh = self.rot * i.first_moment;
        let t = &self.trans;
        // With a = R h: [a]×[t]× + [t]×[a]× = a tᵀ + t aᵀ - 2 (a·t) I, and -m [t]×² = m (|t|² I - t tᵀ). The result
        // is symmetric: only the upper triangle is computed, then mirrored.
        let r_inertia = self.rot * i.rotational;
        let diag = 2.0 * rh.dot(t) + i.mass * t.norm_squared();
        let mut rotational = Matrix3::zeros();
        for c in 0..3 {
            for r in 0..=c {
                let rot_part = r_inertia.row(r).dot(&self.rot.row(c));
                let value = rot_part - (rh[r] * t[c] + t[r] * rh[c]) - i.mass * t[r] * t[c];
                rotational[(r, c)] = if r == c { value + diag } else { value };
                rotational[(c, r)] = rotational[(r, c)];
            }
        }
        Inertia { mass: i.mass, first_moment: rh + t * i.mass, rotational }
    }
}

/// A rigid-body spatial inertia in a frame, stored as mass `m`, first mass moment `h = m c` (c the centre of
/// mass) and the rotational inertia `Ī` **about the frame origin** (not about the centre of mass). This
/// representation makes the sum of two inertias the sum of their parts, and the product with a motion cheap:
/// `I (v, ω) = (m v + ω × h, Ī ω + h × v)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// First mass moment `m c` (kg m).
    pub first_moment: Vector3<f64>,
    /// Rotational inertia about the frame origin (kg m²), symmetric.
    pub rotational: Matrix3<f64>,
}

impl Inertia {
    /// No mass at all.
    pub const ZERO: Inertia = Inertia {
        mass: 0.0,
        first_moment: Vector3::new(0.0, 0.0, 0.0),
        rotational: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// A body of mass `mass` whose centre of mass is at `com` and whose rotational inertia about the centre of
    /// mass is `inertia_com` (parallel-axis theorem: `Ī = I_c - m [c]×²`).
    pub fn from_com(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        let c = skew(&com);
        Inertia { mass, first_moment: com * mass, rotational: inertia_com - c * c * mass }
    }

    /// Centre of mass; the origin for a massless body.
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 {
            self.first_moment / self.mass
        } else {
            Vector3::zeros()
        }
    }

    /// Rotational inertia about the centre of mass, `I_c = Ī + m [c]×²`.
    pub fn inertia_about_com(&self) -> Matrix3<f64> {
        let c = skew(&self.com());
        self.rotational + c * c * self.mass
    }

    /// Momentum `I m` of a body moving with the motion `m`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            lin: m.lin * self.mass + m.ang.cross(&self.first_moment),
            ang: self.rotational * m.ang + self.first_moment.cross(&m.lin),
        }
    }
}

impl std::ops::Add for Inertia {
    type Output = Inertia;
    #[inline]
    fn add(self, o: Inertia) -> Inertia {
        Inertia {
            mass: self.mass + o.mass,
            first_moment: self.first_moment + o.first_moment,
            rotational: self.rotational + o.rotational,
        }
    }
}

impl std::ops::AddAssign for Inertia {
    #[inline]
    fn add_assign(&mut self, o: Inertia) {
        self.mass += o.mass;
        self.first_moment += o.first_moment;
        self.rotational += o.rotational;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_transform() -> Transform {
        Transform::from_xyz_rpy([0.3, -0.2, 0.5], [0.4, -1.1, 2.0])
    }

    #[test]
    fn inverse_composes_to_identity() {
        let x = sample_transform();
        let id = x.compose(&x.inverse());
        assert!((id.rot - Matrix3::identity()).norm() < 1e-14);
        assert!(id.trans.norm() < 1e-14);
    }

    #[test]
    fn motion_and_force_transforms_preserve_power() {
        let x = sample_transform();
        let m = Motion::new(Vector3::new(0.1, 0.2, -0.3), Vector3::new(-1.0, 0.5, 2.0));
        let f = Force::new(Vector3::new(3.0, -1.0, 0.2), Vector3::new(0.3, 0.7, -0.9));
        let p_b = m.dot(&f);
        let p_a = x.act_motion(&m).dot(&x.act_force(&f));
        assert!((p_a - p_b).abs() < 1e-12);
        let back = x.inv_act_motion(&x.act_motion(&m));
        assert!((back.lin - m.lin).norm() < 1e-14 && (back.ang - m.ang).norm() < 1e-14);
        let back = x.inv_act_force(&x.act_force(&f));
        assert!((back.lin - f.lin).norm() < 1e-14 && (back.ang - f.ang).norm() < 1e-14);
    }

    #[test]
    fn inertia_transform_commutes_with_momentum() {
        // (X I Xᵀ) (X m) = X* (I m): momentum is frame independent.
        let x = sample_transform();
        let i = Inertia::from_com(
            2.5,
            Vector3::new(0.1, -0.05, 0.2),
            Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.25, 0.03, -0.02, 0.03, 0.2),
        );
        let m = Motion::new(Vector3::new(0.1, 0.2, -0.3), Vector3::new(-1.0, 0.5, 2.0));
        let lhs = x.act_inertia(&i).mul_motion(&x.act_motion(&m));
        let rhs = x.act_force(&i.mul_motion(&m));
        assert!((lhs.lin - rhs.lin).norm() < 1e-13);
        assert!((lhs.ang - rhs.ang).norm() < 1e-13);
    }

    #[test]
    fn com_round_trip() {
        let ic = Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.25, 0.03, -0.02, 0.03, 0.2);
        let i = Inertia::from_com(2.5, Vector3::new(0.1, -0.05, 0.2), ic);
        assert!((i.com() - Vector3::new(0.1, -0.05, 0.2)).norm() < 1e-15);
        assert!((i.inertia_about_com() - ic).norm() < 1e-15);
    }

    #[test]
    fn cross_products_are_dual() {
        // (v × m) · f = - m · (v ×* f)
        let v = Motion::new(Vector3::new(0.3, -0.1, 0.2), Vector3::new(1.0, 2.0, -0.5));
        let m = Motion::new(Vector3::new(0.1, 0.2, -0.3), Vector3::new(-1.0, 0.5, 2.0));
        let f = Force::new(Vector3::new(3.0, -1.0, 0.2), Vector3::new(0.3, 0.7, -0.9));
        assert!((v.cross_motion(&m).dot(&f) + m.dot(&v.cross_force(&f))).abs() < 1e-12);
    }
}
