//! Limits as constraints: any of the eight laws with its command made the closest one (in the law's own metric)
//! that respects torque, velocity and position limits, [`Constrained`].

use nalgebra::{DMatrix, DVector};
use taskspace_dynamics::{crba, nle, Data, Model};

use crate::controller::{StepInput, StepReport, TaskController};
use crate::error::{check_len, ControlError};
use crate::gains::Gains;
use crate::law::Law;
use crate::spectral_floor::RegularizedInertia;
use crate::stack::limits::Limits;
use crate::stack::metric::Metric;
use crate::stack::qp::LimitQp;
use crate::task::Task;

/// A law whose command respects [`Limits`]: the unconstrained law's torque `τ₀` gives the joint acceleration
/// `q̈₀ = M_λ⁻¹ (τ₀ - C - g)` it asks for; if `τ₀` and `q̈₀` already respect every limit, `τ₀` is returned
/// unchanged (so the constrained law *is* the law while no limit is active); otherwise the command is
///
/// ```text
/// q̈* = argmin ½ (q̈ - q̈₀)ᵀ P (q̈ - q̈₀)  s.t.  |M_λ q̈ + C + g| ≤ τ_max,  lo(q, q̇, Δt) ≤ q̈ ≤ hi(q, q̇, Δt)
/// τ  = M_λ q̈* + C + g
/// ```
///
/// with the law's own metric: `P = I` for laws 1-5, which resolve the redundancy with the Euclidean `J†`
/// (the torque metric `W = M⁻²` of [`crate::Metric::InverseInertiaSquared`]), and `P = M_λ` for laws 6-8, which
/// use the inertia-weighted `J̄` (`W = M⁻¹`, the kinetic energy of the torque change). The bounds `lo`, `hi`
/// keep the velocity limits at the end of the step and the position limits viable with the braking
/// deceleration of [`Limits`]. `M`, `C + g` are the controller's own model; `M_λ` is `M` with the laws'
/// spectral floor ([`crate::Regularization`]), `M` itself on a consistent model, so that the QP stays convex
/// and `τ ↔ q̈` stays one map when the model is an indefinite identified one.
///
/// **When no command satisfies the limits** the task is what gives way: the QP has no task constraint, only the
/// distance to the task's command, so the task is relaxed as far as the limits require and the limits never are.
/// If the limits themselves conflict (a joint past the point where its braking deceleration can stop it, or
/// torque limits too weak for the braking the position bounds need), the step returns
/// [`ControlError::LimitQp`] and no torque: a command that breaks a limit is never returned. The result is
/// also checked against the untightened limits before it is returned.
///
/// Allocation: the unconstrained path (no limit active) allocates nothing; a step that solves the QP allocates
/// inside Clarabel's `solve` (its timers and iteration state; counted by `tests/alloc.rs`).
pub struct Constrained {
    inner: Box<dyn TaskController + Send>,
    limits: Limits,
    qp: LimitQp,
    data: Data,
    model: Model,
    mass: DMatrix<f64>,
    mass_factor: RegularizedInertia,
    bias: DVector<f64>,
    /// The law's torque, then the constrained one: the caller's buffer is written only on success.
    tau: DVector<f64>,
    /// The law's `u₀ = τ₀ - C - g` and `q̈₀ = M_λ⁻¹ u₀`.
    offset0: DVector<f64>,
    qddot0: DVector<f64>,
    qddot: DVector<f64>,
    lo: DVector<f64>,
    hi: DVector<f64>,
    active: bool,
}

impl std::fmt::Debug for Constrained {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Constrained").field("law", &self.inner.law()).field("limits", &self.limits).finish_non_exhaustive()
    }
}

impl Constrained {
    /// `law` for `model`, `task` and `gains`, constrained by `limits`.
    pub fn new(law: Law, model: Model, task: Task, gains: Gains, limits: Limits) -> Result<Self, ControlError> {
        let n = model.nv();
        limits.validate(n)?;
        let inner = law.build(model.clone(), task, gains)?;
        Ok(Constrained {
            qp: LimitQp::new(n, &limits)?,
            limits,
            inner,
            data: Data::new(&model),
            model,
            mass: DMatrix::zeros(n, n),
            mass_factor: RegularizedInertia::new(n),
            bias: DVector::zeros(n),
            tau: DVector::zeros(n),
            offset0: DVector::zeros(n),
            qddot0: DVector::zeros(n),
            qddot: DVector::zeros(n),
            lo: DVector::zeros(n),
            hi: DVector::zeros(n),
            active: false,
        })
    }

    /// The limits.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// Whether the last step had to solve the QP (some limit would have been broken by the law's command).
    pub fn was_constrained(&self) -> bool {
        self.active
    }

    /// The joint acceleration bounds `(lo, hi)` of the last step (from the velocity and position limits).
    pub fn acceleration_bounds(&self) -> (&[f64], &[f64]) {
        (self.lo.as_slice(), self.hi.as_slice())
    }

    /// Whether `tau` and its acceleration `M_λ⁻¹ (τ - C - g)` (in `qddot`) respect the limits.
    fn respects_limits(&self, tau: &[f64], qddot: &[f64]) -> bool {
        (0..tau.len()).all(|i| tau[i].abs() <= self.limits.torque[i] && self.lo[i] <= qddot[i] && qddot[i] <= self.hi[i])
    }
}

impl TaskController for Constrained {
    fn law(&self) -> Law {
        self.inner.law()
    }
    fn model(&self) -> &Model {
        self.inner.model()
    }
    fn task(&self) -> &Task {
        self.inner.task()
    }
    fn gains(&self) -> &Gains {
        self.inner.gains()
    }
    fn task_error(&self) -> &[f64] {
        self.inner.task_error()
    }
    fn report(&self) -> StepReport {
        self.inner.report()
    }
    fn reference_posture(&self) -> Option<&[f64]> {
        self.inner.reference_posture()
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.active = false;
    }
    fn reset_to(&mut self, q: &[f64]) -> Result<(), ControlError> {
        self.inner.reset_to(q)?;
        self.active = false;
        Ok(())
    }
    fn set_gains(&mut self, gains: &Gains) -> Result<(), ControlError> {
        self.inner.set_gains(gains)
    }
    fn set_task(&mut self, task: &Task) -> Result<(), ControlError> {
        self.inner.set_task(task)
    }

    fn step(&mut self, input: &StepInput<'_>, tau: &mut [f64]) -> Result<(), ControlError> {
        check_len("tau", tau.len(), self.model.nv())?;
        self.inner.step(input, self.tau.as_mut_slice())?;
        let n = self.model.nv();
        let (q, v) = (input.q, input.qdot);
        // The inner law used the caller's terms if given; the limits' QP uses the same M and bias.
        match &input.terms {
            Some(t) => {
                crate::workspace::copy_rows(t.mass_matrix, &mut self.mass);
                self.bias.copy_from_slice(t.bias);
            }
            None => {
                self.mass.copy_from(crba(&self.model, &mut self.data, q)?);
                self.bias.copy_from(nle(&self.model, &mut self.data, q, v)?);
            }
        }
        let reg = &self.inner.gains().regularization;
        self.mass_factor.factor(&self.mass, reg)?;
        for i in 0..n {
            self.offset0[i] = self.tau[i] - self.bias[i];
        }
        self.qddot0.copy_from(&self.offset0);
        self.mass_factor.solve_in_place(self.qddot0.as_mut_slice());
        for i in 0..n {
            let (lo, hi) = self.limits.acceleration_bounds(i, q[i], v[i], input.dt);
            if lo > hi {
                return Err(ControlError::LimitQp {
                    status: format!(
                        "joint {i} ({}) at q = {:.4}, q̇ = {:.4} cannot keep its velocity and position limits: it needs q̈ in [{lo:.4}, {hi:.4}]",
                        self.model.joints()[i].name, q[i], v[i]
                    ),
                });
            }
            self.lo[i] = lo;
            self.hi[i] = hi;
        }
        self.active = !self.respects_limits(self.tau.as_slice(), self.qddot0.as_slice());
        if !self.active {
            tau.copy_from_slice(self.tau.as_slice());
            return Ok(());
        }
        let metric = match self.inner.law() {
            Law::Khatib | Law::Dyn1 | Law::Dyn2 => Metric::InverseInertia,
            _ => Metric::InverseInertiaSquared,
        };
        self.qp.solve(
            metric,
            self.mass_factor.factor_of(),
            self.offset0.as_slice(),
            self.bias.as_slice(),
            &self.limits,
            (self.lo.as_slice(), self.hi.as_slice()),
            self.qddot.as_mut_slice(),
        )?;
        let mass = self.mass_factor.matrix(&self.mass);
        for i in 0..n {
            self.tau[i] = self.bias[i] + (0..n).map(|j| mass[(i, j)] * self.qddot[j]).sum::<f64>();
        }
        if !self.respects_limits(self.tau.as_slice(), self.qddot.as_slice()) {
            return Err(ControlError::LimitQp { status: "the solution breaks a limit by more than the margin".into() });
        }
        tau.copy_from_slice(self.tau.as_slice());
        Ok(())
    }
}
