//! One set of gains for all eight laws, so that the comparison is fair, and the numerical regularisation.
//!
//! Wherever two laws share a symbol of the paper they read the same field here (controllers.md, "What makes
//! the comparison fair"). The paper gives no numbers; the defaults are chosen for the default robot (the
//! Sarcos Master Arm stand-in) tracking the 0.2 m x 0.1 m figure-8 of its URDF at 2 s per cycle with 500 Hz to
//! 1 kHz control, and the joint gains are the SL joint PD gains of that arm (sarcos-master-arm.md):
//!
//! | field | symbol | default | unit (by law) | why |
//! |---|---|---|---|---|
//! | `kp` | `K_p` | 100 | 1/s² (laws 3-8), 1/s (laws 1, 2) | `ω_n = 10` rad/s; a 20 % model error of ~2 m/s² gives ~2 cm, the size of Table I |
//! | `kd` | `K_d` | 20 | 1/s | `2√K_p`: critically damped `ë + K_d ė + K_p e = 0` |
//! | `kp_orientation`, `kd_orientation` | `K_p`, `K_d` of a pose task | 200, 20 | as above | the quaternion error is `e_o ≈ θ/2`, so `2 K_p` gives the rotation angle the same critically damped `θ̈ + K_d θ̇ + K_p θ = 0` as the position |
//! | `kqd` | `K_{q,d}` | SL D gains [6, 4, 2, 2, 0.5, 0.4, 0.35] | N m s/rad (laws 1, 2, 5, 6, 7), 1/s (laws 4, 8) | the lab's joint damping for this arm |
//! | `kqp` | `K_{q,p}` | SL P gains [40, 40, 30, 30, 20, 10, 8] | N m/rad | law 1's joint PD around `q_r` |
//! | `alpha` | `α` | 5 | scales `∇g` | with `K_w = I`: 5 N m/rad posture stiffness at torque level (about critically damped with the SL D gains), 5 1/s at velocity level, 5 1/s² at acceleration level |
//! | `kw` | `K_w` | `I` | - | the posture cost (9) weighs every joint alike |
//! | `q_rest` | `q_rest` | [0, -0.3, 0, 1.57, 0, 0, 0] | rad | the SL rest posture of the arm |
//! | `kn` | `K_N` | 10 | 1/s | Hsu's null-space velocity gain (22)-(23) |
//!
//! The same number means different things in different laws: `K_{q,d}` is a torque gain where the law adds
//! `-K_{q,d} q̇` to τ (laws 1, 2, 5, 6, 7) and an acceleration gain where it adds it to `q̈_r` (laws 4, 8); the paper
//! uses one symbol for both, and so does this struct. The vectors have one entry per joint: [`Gains::default`]
//! has the default arm's 7.
//!
//! # Gains for any robot
//! [`Gains::for_robot`] gives any robot, with any number of joints, gains of the same meaning, derived from its
//! joint inertias `m_i = M_ii(q_rest)` (the diagonal of the inertia matrix at the rest posture, kg m²), its effort
//! limits `τ_i` (N m) and velocity limits `v_i` (rad/s):
//!
//! | field | formula | why |
//! |---|---|---|
//! | `alpha` | 20 | posture stiffness of 20 N m/rad at torque level: the torque laws compensate gravity in task space only, and the null-space share of gravity at rest (13 N m on the Panda, 8 N m on the iiwa, 6 N m on the default arm) must not sag the posture into a joint limit (with 5, Khatib's law drives the Panda's and the iiwa's posture into their limits on the figure-8) |
//! | `kqd` | `max(2 ω_q m_i, 2 √(α m_i))`, at most `τ_i / v_i` | critically damped joint motion at `ω_q` = 10 rad/s (the task's `√K_p`), and at least critically damped posture stiffness `α` on every joint; a damping torque that saturates only at the velocity limit |
//! | `kqp` | `ω_q² m_i`, at most `τ_i / 0.5 rad` | law 1's joint PD critically damped at `ω_q` with `kqd`; a 0.5 rad error saturates no joint |
//! | `q_rest` | the rest posture given | |
//! | `kw`, `kn`, `kp`, `kd`, orientation gains, regularisation | as the defaults above | task gains in 1/s and 1/s² and weights that do not depend on the arm |
//!
//! On the default arm the formula would give `kqd` [10.2, 8.2, 3.6, 3.4, 0.44, 0.66, 0.63] and `kqp` [51, 41, 18,
//! 17, 0.24, 0.55, 0.49]; the default arm keeps its measured SL gains (`taskspace_sim::Robot::default_gains`).

use serde::{Deserialize, Serialize};

use taskspace_dynamics::{crba, Data, Model};

use crate::error::{check_len, ControlError};

/// The joint bandwidth `ω_q` (rad/s) of [`Gains::for_robot`]: the task's `√K_p`.
pub const JOINT_BANDWIDTH: f64 = 10.0;
/// The joint error (rad) at which [`Gains::for_robot`]'s `kqp` reaches the effort limit.
pub const KQP_SATURATION_ERROR: f64 = 0.5;
/// The posture gradient step `α` of [`Gains::for_robot`].
pub const DERIVED_ALPHA: f64 = 20.0;

/// The gains of all eight laws (see the module documentation for the defaults and their reasons).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Gains {
    /// `K_p`, task position stiffness (isotropic): `ẍ_r = ẍ_d + K_d ė + K_p e` (21), `ẋ_r = ẋ_d + K_p e` (10).
    pub kp: f64,
    /// `K_d`, task velocity gain (isotropic), laws 3-8.
    pub kd: f64,
    /// `K_p` of the orientation rows of a [`crate::Task::Pose`] task.
    pub kp_orientation: f64,
    /// `K_d` of the orientation rows of a [`crate::Task::Pose`] task.
    pub kd_orientation: f64,
    /// `K_{q,d}`, joint damping (diagonal): laws 1, 2 (14), (17), null-space damping of laws 4-8 (34), (38), (57), (63).
    pub kqd: Vec<f64>,
    /// `K_{q,p}`, joint stiffness around the integrated reference `q_r` (diagonal), law 1 only (14).
    pub kqp: Vec<f64>,
    /// `α`, the step along the posture gradient: `ξ₁ = -α ∇g` (11), `-α ∇g` in (34), (38), (57), (63).
    pub alpha: f64,
    /// `K_w`, the diagonal weights of the posture cost (9).
    pub kw: Vec<f64>,
    /// `q_rest`, the rest posture of the cost (9).
    pub q_rest: Vec<f64>,
    /// `K_N`, Hsu's null-space gain (diagonal), law 3 (22), (29).
    pub kn: Vec<f64>,
    /// How law 3 obtains `J̇†`.
    pub hsu_pinv_rate: PinvRate,
    /// Damped least squares and ridge regularisation, shared by all laws.
    pub regularization: Regularization,
}

impl Default for Gains {
    fn default() -> Self {
        Gains {
            kp: 100.0,
            kd: 20.0,
            kp_orientation: 200.0,
            kd_orientation: 20.0,
            kqd: vec![6.0, 4.0, 2.0, 2.0, 0.5, 0.4, 0.35],
            kqp: vec![40.0, 40.0, 30.0, 30.0, 20.0, 10.0, 8.0],
            alpha: 5.0,
            kw: vec![1.0; 7],
            q_rest: vec![0.0, -0.3, 0.0, 1.57, 0.0, 0.0, 0.0],
            kn: vec![10.0; 7],
            hsu_pinv_rate: PinvRate::Analytic,
            regularization: Regularization::default(),
        }
    }
}

impl Gains {
    /// Gains for a robot with `n` joints: the scalar defaults, and every per-joint vector filled with the mean
    /// of its 7-joint default (`K_{q,d}` 2.18, `K_{q,p}` 25.4, `K_w` 1, `K_N` 10) with `q_rest = 0`. Set `q_rest`
    /// to a posture inside the robot's joint limits before use.
    pub fn uniform(n: usize) -> Self {
        let d = Gains::default();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        Gains {
            kqd: vec![mean(&d.kqd); n],
            kqp: vec![mean(&d.kqp); n],
            kw: vec![mean(&d.kw); n],
            kn: vec![mean(&d.kn); n],
            q_rest: vec![0.0; n],
            ..d
        }
    }

    /// Gains for `model` resting at `q_rest`, derived from its inertia at rest and its effort and velocity
    /// limits (see [Gains for any robot](self#gains-for-any-robot)); the other gains are the defaults.
    pub fn for_robot(model: &Model, q_rest: &[f64]) -> Result<Self, ControlError> {
        let n = model.nv();
        check_len("q_rest", q_rest.len(), n)?;
        let mut data = Data::new(model);
        let mass = crba(model, &mut data, q_rest)?;
        let d = Gains { alpha: DERIVED_ALPHA, ..Gains::default() };
        let w = JOINT_BANDWIDTH;
        let (mut kqd, mut kqp) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for (i, joint) in model.joints().iter().enumerate() {
            let m = mass[(i, i)];
            let (effort, speed) = (joint.limits.effort, joint.limits.velocity);
            let mut damping = (2.0 * w * m).max(2.0 * (d.alpha * m).sqrt());
            if effort.is_finite() && effort > 0.0 && speed.is_finite() && speed > 0.0 {
                damping = damping.min(effort / speed);
            }
            let mut stiffness = w * w * m;
            if effort.is_finite() && effort > 0.0 {
                stiffness = stiffness.min(effort / KQP_SATURATION_ERROR);
            }
            kqd.push(damping);
            kqp.push(stiffness);
        }
        Ok(Gains { kqd, kqp, kw: vec![1.0; n], kn: vec![d.kn[0]; n], q_rest: q_rest.to_vec(), ..d })
    }

    /// The same gains with task stiffness `kp` and the critically damped `kd = 2√kp`; the orientation rows get
    /// `2 kp` and `kd` (the quaternion error is half the rotation angle), the same error dynamics.
    #[must_use]
    pub fn with_task_stiffness(mut self, kp: f64) -> Self {
        self.kp = kp;
        self.kd = 2.0 * kp.max(0.0).sqrt();
        self.kp_orientation = 2.0 * kp;
        self.kd_orientation = self.kd;
        self
    }

    /// Checks every gain: finite and non-negative (`q_rest` only finite), per-joint vectors of length `n`.
    pub fn validate(&self, n: usize) -> Result<(), ControlError> {
        for (name, value) in [
            ("kp", self.kp),
            ("kd", self.kd),
            ("kp_orientation", self.kp_orientation),
            ("kd_orientation", self.kd_orientation),
            ("alpha", self.alpha),
        ] {
            non_negative(name, value)?;
        }
        for (name, v) in [("gains.kqd", &self.kqd), ("gains.kqp", &self.kqp), ("gains.kw", &self.kw), ("gains.kn", &self.kn)] {
            check_len(name, v.len(), n)?;
            for &x in v.iter() {
                non_negative(name, x)?;
            }
        }
        check_len("gains.q_rest", self.q_rest.len(), n)?;
        if let Some(&x) = self.q_rest.iter().find(|x| !x.is_finite()) {
            return Err(ControlError::InvalidGain { name: "gains.q_rest", value: x, reason: "must be finite" });
        }
        self.regularization.validate()
    }
}

fn non_negative(name: &'static str, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ControlError::InvalidGain { name, value, reason: "must be finite and >= 0" })
    }
}

/// How Hsu's law (3) obtains the time derivative of the pseudoinverse, `J̇† = d/dt J†`, in (29)-(30).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PinvRate {
    /// The exact derivative from `J` and `J̇`: for `J† = Jᵀ A⁻¹`, `A = J Jᵀ + λ² I`,
    /// `J̇† = J̇ᵀ A⁻¹ - J† (J̇ Jᵀ + J J̇ᵀ) A⁻¹`, which for `λ = 0` is `-J† J̇ J† + (I - J†J) J̇ᵀ (J Jᵀ)⁻¹`
    /// (controllers.md), plus `-J† d(λ²)/dt A⁻¹` where the damping is active (its schedule depends on `q`).
    #[default]
    Analytic,
    /// The backward difference `(J†(t) - J†(t - Δt)) / Δt`, as the paper did (and blamed for tracking noise).
    /// Zero on the first step after a reset.
    Numerical,
}

/// The regularisation that keeps every law finite near singularities and with an inconsistent model, and
/// changes τ continuously as it switches on.
///
/// Every threshold is relative to the arm, so the same defaults serve any arm (a Panda and the default arm
/// differ 4x in inertia and 1.2x in reach): `J Jᵀ` is measured against `σ̄² = tr(J_p J_pᵀ)/3` (m²), the mean
/// squared singular value of the position rows `J_p`; `M` against its mean eigenvalue `tr(M)/n` (kg m²); and
/// `J M_λ⁻¹ Jᵀ` against their ratio `σ̄² / (tr(M)/n)` (1/kg), not against its own trace, which a floored `M`
/// inflates. Each is smooth in `q`.
/// Where nothing is active the laws use the exact `J†` and `J̄`, and the exact-model identities of
/// controllers.md hold to round-off.
///
/// * `J Jᵀ` and `J M_λ⁻¹ Jᵀ` ([`crate::SpdFactor::factor_damped`]): with `s = 1/tr(A⁻¹)` (between `λ_min / k`
///   and `λ_min`) and `t = threshold · scale`, the ridge is 0 for `s ≥ t`, `max_ridge · scale · (1 - s / t)`
///   below and `max_ridge · scale` at a singularity: the classic damped least-squares schedule (Maciejewski &
///   Klein 1988, Chiaverini 1997) written with `s ≈ σ²_min`, continuous in `q` including at the singularity.
///   Hsu's analytic `J̇†` includes the rate of this `λ²`.
/// * `M` ([`crate::SpectralFloor`]): the eigenvalues below `t = inertia_threshold · tr(M)/n` are raised
///   smoothly onto the floor `φ = inertia_ridge · tr(M)/n` ([`crate::floored_eigenvalue`]; `f(λ) → φ` as
///   `λ → -∞`), the others kept with their eigenvectors. When `M` is positive definite with `1/tr(M⁻¹) ≥ t`
///   (always on the bundled arms with their true models) no eigen-decomposition is needed. The least-squares
///   identified model, which is what the floor is for, has an indefinite `M` along much of a trajectory: there
///   the floor changes only its bad directions, and continuously.
/// * A matrix that is not positive semidefinite (the Gram matrices can only be so when not finite) or an `M`
///   whose trace is not positive (a model without mass) gets the Gershgorin shift that guarantees a factor.
///
/// | matrix | used by | scale | threshold (default) | ridge or floor (default) | on the default arm at rest |
/// |---|---|---|---|---|---|
/// | `J Jᵀ` (`J† = Jᵀ(JJᵀ + λ²I)⁻¹`) | laws 1-5 | `σ̄²` = 0.26 m² | `dls_sigma²`, `dls_sigma` = 0.1 (starts at `σ_min ≈ 0.1 σ̄` = 5 cm) | `dls_lambda²`, `dls_lambda` = 0.1 (λ = 5 cm) | `s/σ̄²` = 0.12 |
/// | `M` (`M_λ`) | laws 6-8 | `tr(M)/n` = 0.18 kg m² | `inertia_threshold` = 1e-4 (1.8e-5 kg m²) | `inertia_ridge` = 5e-5 (floor 9e-6 kg m²) | `λ_min` = 1.3e-2, `1/tr(M⁻¹)` = 4.9e-3 of the scale |
/// | `J M_λ⁻¹ Jᵀ` (`M̄ = (J M_λ⁻¹ Jᵀ + λ_x I)⁻¹`) | laws 6-8 | `σ̄² n / tr(M)` = 1.42 1/kg | `task_inertia_threshold` = 7e-3 (0.0099 1/kg) | `task_inertia_ridge` = 7e-3 | `s` = 0.13 of the scale |
///
/// The defaults reproduce on the default arm the absolute thresholds this struct had before they became
/// relative (σ = λ = 5 cm, 1e-5 kg m², 0.01 1/kg), so none is active on its figure-8; at rest the Panda's and
/// the iiwa's matrices are as far from their thresholds (`s/σ̄²` = 0.18, 0.12; `1/tr(M⁻¹)` = 5.1e-3, 1.1e-3 of
/// `tr(M)/n`; `J M⁻¹ Jᵀ` 0.30, 0.21). For a pose task the angular rows of `J` mix radians with the metres of
/// the scale; the position block keeps the thresholds those of the task point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Regularization {
    /// Damped least squares starts where `1/tr((J Jᵀ)⁻¹)` (about `σ_min²`) falls below `(dls_sigma σ̄)²`
    /// (relative, see above).
    pub dls_sigma: f64,
    /// The damping factor at a singularity, `λ = dls_lambda σ̄` (relative).
    pub dls_lambda: f64,
    /// The floor on `M` raises the eigenvalues below `inertia_threshold · tr(M)/n` (relative).
    pub inertia_threshold: f64,
    /// The floor `inertia_ridge · tr(M)/n` that eigenvalues far below the threshold (negative ones) are raised to
    /// (relative; at most `inertia_threshold`).
    pub inertia_ridge: f64,
    /// The ridge `λ_x` on `J M_λ⁻¹ Jᵀ` starts where its `1/tr(A⁻¹)` falls below `task_inertia_threshold` times
    /// `σ̄² n / tr(M)` (relative).
    pub task_inertia_threshold: f64,
    /// `λ_x` at a singularity, relative to the same scale.
    pub task_inertia_ridge: f64,
}

impl Default for Regularization {
    fn default() -> Self {
        Regularization {
            dls_sigma: 0.1,
            dls_lambda: 0.1,
            inertia_threshold: 1e-4,
            inertia_ridge: 5e-5,
            task_inertia_threshold: 7e-3,
            task_inertia_ridge: 7e-3,
        }
    }
}

impl Regularization {
    /// Checks that every parameter is finite and non-negative, and the floor on `M` at most its threshold.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (name, value) in [
            ("regularization.dls_sigma", self.dls_sigma),
            ("regularization.dls_lambda", self.dls_lambda),
            ("regularization.inertia_threshold", self.inertia_threshold),
            ("regularization.inertia_ridge", self.inertia_ridge),
            ("regularization.task_inertia_threshold", self.task_inertia_threshold),
            ("regularization.task_inertia_ridge", self.task_inertia_ridge),
        ] {
            non_negative(name, value)?;
        }
        if self.inertia_ridge > self.inertia_threshold {
            return Err(ControlError::InvalidGain {
                name: "regularization.inertia_ridge",
                value: self.inertia_ridge,
                reason: "the floor on M must not exceed regularization.inertia_threshold",
            });
        }
        Ok(())
    }
}
