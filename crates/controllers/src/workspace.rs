//! The per-step computations the laws share, each done once per step into preallocated buffers: input checks,
//! task kinematics (`x`, `J`, `ẋ = J q̇`, `J̇ q̇` or `J̇`, from one forward kinematics), task errors, the
//! references `ẋ_r` (10) and `ẍ_r` (21), the posture gradient, and the factorisations (`J Jᵀ`, `M`,
//! `J M⁻¹ Jᵀ`).
//!
//! Every law owns one [`Workspace`] holding its own model of the robot. The expensive dynamics are called by the
//! law itself, once: `τ = M q̈_r + C + g` is one RNEA call `rnea(q, q̇, q̈_r)` (laws 1-5, 8), so `M` is only formed
//! (CRBA) by the laws that must invert it (6-8).

use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};
use taskspace_dynamics::{crba, forward_kinematics, nle, rnea, Data, Model};

use crate::controller::{DynamicsTerms, StepInput, StepReport};
use crate::error::{check_len, check_vector, ControlError};
use crate::gains::Gains;
use crate::inertia_pinv::InertiaWeightedPinv;
use crate::linalg::mul;
use crate::pinv::DampedPinv;
use crate::posture::posture_cost_and_gradient;
use crate::task::{orientation_error, quaternion_from_slice, Rates, Task, TaskFrame, TaskPlacement};

/// The level of a redundancy resolution: joint velocities (5) or accelerations (6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Level {
    /// `q̇ = J† ẋ_r + N ξ₁`.
    Velocity,
    /// `q̈ = J† (ẍ_r - J̇ q̇) + N ξ₂`.
    Acceleration,
}

/// Which task kinematics a law needs besides `x` and `J`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kinematics {
    /// `x`, `J` only (laws 1, 2).
    Position,
    /// Also `J̇ q̇` (laws 4-8).
    Bias,
    /// Also `J̇` itself, and `J̇ q̇` from it (law 3).
    Rate,
}

/// Preallocated buffers and the controller's model; see the module documentation.
#[derive(Clone, Debug)]
pub(crate) struct Workspace {
    pub(crate) model: Model,
    pub(crate) data: Data,
    pub(crate) task: Task,
    pub(crate) frame: TaskFrame,
    pub(crate) gains: Gains,
    /// `J` (m x n), world-aligned.
    pub(crate) jac: DMatrix<f64>,
    /// `J̇` (m x n), [`Kinematics::Rate`] only.
    pub(crate) jdot: DMatrix<f64>,
    /// `J̇ q̇` (m).
    pub(crate) jdot_v: DVector<f64>,
    /// `e = x_d - x` (m).
    pub(crate) e: DVector<f64>,
    /// `ė = ẋ_d - ẋ` (m).
    pub(crate) edot: DVector<f64>,
    /// The task velocity of the model, `J q̇` (m), whatever the feedback.
    pub(crate) xdot: DVector<f64>,
    /// The task reference: `ẋ_r` (10) or `ẍ_r` (21) (m).
    pub(crate) task_ref: DVector<f64>,
    /// `∇g = K_w (q - q_rest)` (n).
    pub(crate) grad: DVector<f64>,
    /// `J†`, `N`, `J̇†`.
    pub(crate) pinv: DampedPinv,
    /// `J̄`, `M̄`, `I - Jᵀ J̄ᵀ`.
    pub(crate) jbar: InertiaWeightedPinv,
    /// Scratch joint-space vectors (n).
    pub(crate) n1: DVector<f64>,
    pub(crate) n2: DVector<f64>,
    pub(crate) n3: DVector<f64>,
    /// Scratch task-space vector (m).
    pub(crate) m1: DVector<f64>,
    /// The torque of this step (n), copied to the caller's buffer only when it is complete and finite.
    pub(crate) tau: DVector<f64>,
    /// `M` (n x n) from the caller's [`DynamicsTerms`], and `M a + C + g` from them or from RNEA (n).
    pub(crate) terms_mass: DMatrix<f64>,
    pub(crate) inverse_dynamics: DVector<f64>,
    pub(crate) report: StepReport,
}

impl Workspace {
    /// Validates the gains against the model and resolves the task frame.
    pub(crate) fn new(model: Model, task: Task, gains: Gains) -> Result<Self, ControlError> {
        let n = model.nv();
        gains.validate(n)?;
        let frame = TaskFrame::new(&model, &task)?;
        let m = task.dim();
        Ok(Workspace {
            data: Data::new(&model),
            model,
            task,
            frame,
            gains,
            jac: DMatrix::zeros(m, n),
            jdot: DMatrix::zeros(m, n),
            jdot_v: DVector::zeros(m),
            e: DVector::zeros(m),
            edot: DVector::zeros(m),
            xdot: DVector::zeros(m),
            task_ref: DVector::zeros(m),
            grad: DVector::zeros(n),
            pinv: DampedPinv::new(m, n),
            jbar: InertiaWeightedPinv::new(m, n),
            n1: DVector::zeros(n),
            n2: DVector::zeros(n),
            n3: DVector::zeros(n),
            m1: DVector::zeros(m),
            tau: DVector::zeros(n),
            terms_mass: DMatrix::zeros(n, n),
            inverse_dynamics: DVector::zeros(n),
            report: StepReport::default(),
        })
    }

    /// Forgets the outputs of the last step.
    pub(crate) fn reset(&mut self) {
        self.e.fill(0.0);
        self.edot.fill(0.0);
        self.report = StepReport::default();
    }

    /// The common start of every step: checks the input and the output buffer, evaluates the task kinematics at
    /// the measured state, the task errors (from feedback if given) and the posture gradient.
    pub(crate) fn begin(&mut self, input: &StepInput<'_>, tau: &[f64], kinematics: Kinematics) -> Result<(), ControlError> {
        self.check(input, tau)?;
        let (q, v) = (input.q, input.qdot);
        let placement = match &input.terms {
            Some(terms) => self.caller_kinematics(terms, v, kinematics)?,
            None => {
                // x, J, ẋ = J q̇ and J̇ q̇ (or J̇) from the joint placements of one forward kinematics
                forward_kinematics(&self.model, &mut self.data, q)?;
                let rates = match kinematics {
                    Kinematics::Position => Rates::None,
                    Kinematics::Bias => Rates::Bias(&mut self.jdot_v),
                    Kinematics::Rate => Rates::Full(&mut self.jdot, &mut self.jdot_v),
                };
                self.frame.kinematics(&self.model, &self.data, v, (&mut self.jac, &mut self.xdot), rates)
            }
        };
        // ẋ = J q̇ unless measured; e = x_d - x, ė = ẋ_d - ẋ
        let xdot = match input.feedback {
            Some(f) => f.xdot,
            None => self.xdot.as_slice(),
        };
        for ((ed, &xd), &x) in self.edot.iter_mut().zip(input.xdot_d).zip(xdot) {
            *ed = xd - x;
        }
        let (position, rotation) = match input.feedback {
            Some(f) => (
                nalgebra::Vector3::new(f.x[0], f.x[1], f.x[2]),
                if self.frame.pose { quaternion_from_slice(&f.x[3..7]) } else { None },
            ),
            None => (placement.position, Some(placement.rotation)),
        };
        for i in 0..3 {
            self.e[i] = input.x_d[i] - position[i];
        }
        if self.frame.pose {
            // Both quaternions were checked to be non-zero.
            let desired = quaternion_from_slice(&input.x_d[3..7]).ok_or(ControlError::ZeroQuaternion { what: "x_d" })?;
            let actual = rotation.ok_or(ControlError::ZeroQuaternion { what: "feedback.x" })?;
            self.e.fixed_rows_mut::<3>(3).copy_from(&orientation_error(&desired, &actual));
        }
        let g = &self.gains;
        self.report = StepReport {
            posture_cost: posture_cost_and_gradient(q, &g.q_rest, &g.kw, self.grad.as_mut_slice()),
            ..StepReport::default()
        };
        Ok(())
    }

    fn check(&self, input: &StepInput<'_>, tau: &[f64]) -> Result<(), ControlError> {
        let (n, m, c) = (self.model.nv(), self.task.dim(), self.task.coordinates());
        check_vector("q", input.q, n)?;
        check_vector("qdot", input.qdot, n)?;
        check_vector("x_d", input.x_d, c)?;
        check_vector("xdot_d", input.xdot_d, m)?;
        check_vector("xddot_d", input.xddot_d, m)?;
        check_len("tau", tau.len(), n)?;
        if !(input.dt.is_finite() && input.dt > 0.0) {
            return Err(ControlError::InvalidPeriod(input.dt));
        }
        if self.frame.pose && quaternion_from_slice(&input.x_d[3..7]).is_none() {
            return Err(ControlError::ZeroQuaternion { what: "x_d" });
        }
        if let Some(t) = input.terms {
            check_vector("terms.mass_matrix", t.mass_matrix, n * n)?;
            check_vector("terms.bias", t.bias, n)?;
            check_vector("terms.x", t.x, c)?;
            check_vector("terms.jacobian", t.jacobian, m * n)?;
            check_vector("terms.jdot_qdot", t.jdot_qdot, m)?;
            if let Some(jdot) = t.jdot {
                check_vector("terms.jdot", jdot, m * n)?;
            }
            if self.frame.pose && quaternion_from_slice(&t.x[3..7]).is_none() {
                return Err(ControlError::ZeroQuaternion { what: "terms.x" });
            }
        }
        if let Some(f) = input.feedback {
            check_vector("feedback.x", f.x, c)?;
            check_vector("feedback.xdot", f.xdot, m)?;
            if self.frame.pose && quaternion_from_slice(&f.x[3..7]).is_none() {
                return Err(ControlError::ZeroQuaternion { what: "feedback.x" });
            }
        }
        Ok(())
    }

    /// `ẍ_r = ẍ_d + K_d ė + K_p e` (21), (48) with the erratum `K_d`, into `task_ref`.
    pub(crate) fn acceleration_reference(&mut self, xddot_d: &[f64]) {
        let g = &self.gains;
        for (i, (r, &a)) in self.task_ref.iter_mut().zip(xddot_d).enumerate() {
            let (kp, kd) = if i < 3 { (g.kp, g.kd) } else { (g.kp_orientation, g.kd_orientation) };
            *r = a + kd * self.edot[i] + kp * self.e[i];
        }
    }

    /// `ẋ_r = ẋ_d + K_p e` (10), (15), into `task_ref`.
    pub(crate) fn velocity_reference(&mut self, xdot_d: &[f64]) {
        let g = &self.gains;
        for (i, (r, &v)) in self.task_ref.iter_mut().zip(xdot_d).enumerate() {
            let kp = if i < 3 { g.kp } else { g.kp_orientation };
            *r = v + kp * self.e[i];
        }
    }

    /// Factorises `J Jᵀ (+ λ² I)` for `J†` and `N`.
    pub(crate) fn factor_pinv(&mut self) -> Result<(), ControlError> {
        self.report.dls_damping = self.pinv.factor(&self.jac, &self.gains.regularization)?;
        Ok(())
    }

    /// `x`, `J`, `ẋ = J q̇` and `J̇ q̇` (and `J̇` for [`Kinematics::Rate`]) from the caller's terms (checked by
    /// [`Workspace::check`]), instead of the model's kinematics.
    fn caller_kinematics(&mut self, terms: &DynamicsTerms<'_>, v: &[f64], kinematics: Kinematics) -> Result<TaskPlacement, ControlError> {
        copy_rows(terms.jacobian, &mut self.jac);
        if kinematics == Kinematics::Rate {
            let jdot = terms.jdot.ok_or(ControlError::TermsUnsupported {
                law: "hsu",
                reason: "the analytic J̇† needs terms.jdot (J̇, m x n); give it, or use gains.hsu_pinv_rate = numerical",
            })?;
            copy_rows(jdot, &mut self.jdot);
        }
        self.jdot_v.copy_from_slice(terms.jdot_qdot);
        crate::linalg::mul(&self.jac, v, self.xdot.as_mut_slice());
        let x = terms.x;
        let rotation = if self.frame.pose {
            quaternion_from_slice(&x[3..7]).ok_or(ControlError::ZeroQuaternion { what: "terms.x" })?
        } else {
            UnitQuaternion::identity()
        };
        Ok(TaskPlacement { position: Vector3::new(x[0], x[1], x[2]), rotation })
    }

    /// `M(q)` (the caller's, or CRBA) and the factors of `M_λ` and `J M_λ⁻¹ Jᵀ (+ λ_x I)` for `J̄`, `M̄`.
    pub(crate) fn factor_inertia(&mut self, q: &[f64], terms: Option<&DynamicsTerms<'_>>) -> Result<(), ControlError> {
        let mass = match terms {
            Some(t) => {
                copy_rows(t.mass_matrix, &mut self.terms_mass);
                &self.terms_mass
            }
            None => crba(&self.model, &mut self.data, q)?,
        };
        let (ridge_m, ridge_x) = self.jbar.factor(mass, &self.jac, &self.gains.regularization)?;
        self.report.inertia_ridge = ridge_m;
        self.report.task_inertia_ridge = ridge_x;
        Ok(())
    }

    /// The redundancy resolution (5)/(6) with the null-space vector `ξ` in `n3`: into `n1`,
    /// `J† r + (I - J†J) ξ = ξ + J† (r - J ξ)` with `r = ẋ_r` (`Velocity`) or `r = ẍ_r - J̇ q̇` (`Acceleration`)
    /// from `task_ref`. One solve with the factor of [`Workspace::factor_pinv`]; uses `m1`.
    pub(crate) fn redundancy_resolution(&mut self, level: Level) {
        mul(&self.jac, self.n3.as_slice(), self.m1.as_mut_slice());
        for i in 0..self.m1.len() {
            let bias = if level == Level::Acceleration { self.jdot_v[i] } else { 0.0 };
            self.m1[i] = self.task_ref[i] - bias - self.m1[i];
        }
        self.pinv.apply(&self.jac, self.m1.as_slice(), self.n1.as_mut_slice());
        self.n1 += &self.n3;
    }

    /// `ξ₁ = -α ∇g` (11) into `n3`.
    pub(crate) fn posture_velocity(&mut self) {
        let alpha = self.gains.alpha;
        for (x, &g) in self.n3.iter_mut().zip(self.grad.iter()) {
            *x = -alpha * g;
        }
    }

    /// The null-space vector shared by laws 4-8, `-K_{q,d} q̇ - α ∇g` ((34), (40), (57), (63)), into `n3`.
    pub(crate) fn damped_posture_term(&mut self, qdot: &[f64]) {
        let g = &self.gains;
        for (((o, &v), &kd), &gr) in self.n3.iter_mut().zip(qdot).zip(&g.kqd).zip(self.grad.iter()) {
            *o = -kd * v - g.alpha * gr;
        }
    }
}

impl Workspace {
    /// The common end of every step: checks that the torque computed into `self.tau` is finite (a model that
    /// overflows must give an error, never a NaN torque) and only then writes it to the caller's `tau`, so that
    /// a failed step leaves the caller's buffer as it was.
    pub(crate) fn finish(&self, tau: &mut [f64]) -> Result<(), ControlError> {
        if let Some(index) = self.tau.iter().position(|t| !t.is_finite()) {
            return Err(ControlError::NonFinite { what: "tau", index, value: self.tau[index] });
        }
        tau.copy_from_slice(self.tau.as_slice());
        Ok(())
    }
}

/// The row-major matrix `rows` into `out` (as many rows and columns as `out`).
pub(crate) fn copy_rows(rows: &[f64], out: &mut DMatrix<f64>) {
    let n = out.ncols();
    for r in 0..out.nrows() {
        for c in 0..n {
            out[(r, c)] = rows[r * n + c];
        }
    }
}

/// `τ = M(q) a + C(q, q̇) q̇ + g(q)` into `out`: RNEA of the law's model, or `M a + bias` from the caller's terms.
pub(crate) fn inverse_dynamics<'o>(
    (model, data): (&Model, &mut Data),
    terms: Option<&DynamicsTerms<'_>>,
    (q, qdot, a): (&[f64], &[f64], &[f64]),
    out: &'o mut DVector<f64>,
) -> Result<&'o DVector<f64>, ControlError> {
    match terms {
        Some(t) => {
            let n = out.len();
            for (r, o) in out.iter_mut().enumerate() {
                *o = t.bias[r] + t.mass_matrix[r * n..(r + 1) * n].iter().zip(a).map(|(m, x)| m * x).sum::<f64>();
            }
        }
        None => out.copy_from(rnea(model, data, q, qdot, a)?),
    }
    Ok(out)
}

/// The bias forces `C(q, q̇) q̇ + g(q)` into `out`: the law's model (`nle`), or the caller's terms.
pub(crate) fn bias_forces<'o>(
    (model, data): (&Model, &mut Data),
    terms: Option<&DynamicsTerms<'_>>,
    (q, qdot): (&[f64], &[f64]),
    out: &'o mut DVector<f64>,
) -> Result<&'o DVector<f64>, ControlError> {
    match terms {
        Some(t) => out.copy_from_slice(t.bias),
        None => out.copy_from(nle(model, data, q, qdot)?),
    }
    Ok(out)
}

/// The backward difference `(x(t) - x(t - Δt)) / Δt` of (12), with its one-step memory. On the first step
/// after construction or [`BackwardDifference::reset`] there is no history and the difference is zero.
#[derive(Clone, Debug)]
pub(crate) struct BackwardDifference {
    previous: DVector<f64>,
    primed: bool,
}

impl BackwardDifference {
    pub(crate) fn new(len: usize) -> Self {
        BackwardDifference { previous: DVector::zeros(len), primed: false }
    }

    pub(crate) fn reset(&mut self) {
        self.previous.fill(0.0);
        self.primed = false;
    }

    /// `out = (x - x_prev) / dt`, then remembers `x`.
    pub(crate) fn update(&mut self, x: &[f64], dt: f64, out: &mut [f64]) {
        for ((o, &xi), p) in out.iter_mut().zip(x).zip(self.previous.iter_mut()) {
            *o = if self.primed { (xi - *p) / dt } else { 0.0 };
            *p = xi;
        }
        self.primed = true;
    }
}
