//! The interface every law implements: [`TaskController`], its per-step input [`StepInput`] and the
//! diagnostics of the last step, [`StepReport`].

use serde::{Deserialize, Serialize};
use taskspace_dynamics::Model;

use crate::error::ControlError;
use crate::gains::Gains;
use crate::law::Law;
use crate::task::Task;

/// What a real controller sees at one sampling instant: the measured joint state, the task reference and the
/// sampling period, and optionally a direct measurement of the task position (e.g. 60 Hz vision).
///
/// Sizes: `q`, `qdot`: n; `x_d`: [`Task::coordinates`] (3, or 7 for a pose: position and quaternion
/// `[w, x, y, z]`); `xdot_d`, `xddot_d`: [`Task::dim`] m (3, or 6: linear then angular).
#[derive(Clone, Copy, Debug)]
pub struct StepInput<'a> {
    /// Measured joint positions `q`.
    pub q: &'a [f64],
    /// Measured joint velocities `q̇`.
    pub qdot: &'a [f64],
    /// Desired task position `x_d`.
    pub x_d: &'a [f64],
    /// Desired task velocity `ẋ_d`.
    pub xdot_d: &'a [f64],
    /// Desired task acceleration `ẍ_d` (ignored by the velocity-based laws 1 and 2, as in the paper).
    pub xddot_d: &'a [f64],
    /// The sampling period Δt (s), used by the numerical differentiation (12), integration (13) and the
    /// numerical `J̇†` of law 3.
    pub dt: f64,
    /// A measured task position and velocity; when present the law uses it for `e` and `ė` instead of the
    /// forward kinematics of `q` (`J`, `J̇ q̇` and the dynamics still use `q`, `q̇`).
    pub feedback: Option<TaskFeedback<'a>>,
    /// The dynamics and task kinematics the caller already has for this state; when present the law uses them
    /// instead of its own model (see [`DynamicsTerms`]).
    pub terms: Option<DynamicsTerms<'a>>,
}

/// The terms of a step that a caller may already have for the measured state, from MuJoCo (`mj_fullM`,
/// `qfrc_bias`, `mj_jacSite`) or from a robot's own model: with them a law computes no dynamics or kinematics
/// of its own model. Matrices are row-major; `J`, `J̇ q̇` and `x` are those of the law's task (its frame and
/// offset), in world axes like the law's own: rows 0..3 the task point's linear velocity, 3..6 (a pose task)
/// the angular velocity.
///
/// Every law but law 1 uses them: its feedforward (14) is the inverse dynamics at its integrated posture
/// `q_r`, which a caller's terms at the measured `q` cannot give, so it refuses them
/// ([`ControlError::TermsUnsupported`]). Law 3 with the analytic `J̇†` (the default) needs `jdot` as well.
#[derive(Clone, Copy, Debug)]
pub struct DynamicsTerms<'a> {
    /// The joint-space inertia `M(q)`, n x n.
    pub mass_matrix: &'a [f64],
    /// The bias forces `C(q, q̇) q̇ + g(q)` (MuJoCo's `qfrc_bias`), n.
    pub bias: &'a [f64],
    /// The task position `x`: [`Task::coordinates`] numbers (3, or 7 for a pose: position and quaternion
    /// `[w, x, y, z]`).
    pub x: &'a [f64],
    /// The task Jacobian `J`, m x n.
    pub jacobian: &'a [f64],
    /// The task bias acceleration `J̇ q̇` (the classical acceleration of the task point at `q̈ = 0`), m.
    pub jdot_qdot: &'a [f64],
    /// `J̇` itself, m x n: law 3 with [`crate::PinvRate::Analytic`] only.
    pub jdot: Option<&'a [f64]>,
}

/// A direct measurement of the task position `x` and velocity `ẋ` (same layouts as `x_d`, `xdot_d`).
#[derive(Clone, Copy, Debug)]
pub struct TaskFeedback<'a> {
    /// Measured task position.
    pub x: &'a [f64],
    /// Measured task velocity.
    pub xdot: &'a [f64],
}

impl<'a> StepInput<'a> {
    /// An input without task feedback.
    pub fn new(q: &'a [f64], qdot: &'a [f64], x_d: &'a [f64], xdot_d: &'a [f64], xddot_d: &'a [f64], dt: f64) -> Self {
        StepInput { q, qdot, x_d, xdot_d, xddot_d, dt, feedback: None, terms: None }
    }

    /// The same input with the caller's dynamics and task kinematics for this state (see [`DynamicsTerms`]).
    #[must_use]
    pub fn with_terms(mut self, terms: DynamicsTerms<'a>) -> Self {
        self.terms = Some(terms);
        self
    }

    /// The same input with a measured task position and velocity.
    #[must_use]
    pub fn with_feedback(mut self, x: &'a [f64], xdot: &'a [f64]) -> Self {
        self.feedback = Some(TaskFeedback { x, xdot });
        self
    }
}

/// What the regularisation did in the last step, and the posture cost: for logging next to the results.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// `λ²` of the damped least-squares `J†` (laws 1-5; 0 away from singularities and for laws 6-8).
    pub dls_damping: f64,
    /// `λ_M`, the largest eigenvalue raise of the spectral floor on `M` (kg m²; laws 6-8; 0 for a
    /// well-conditioned `M` and for laws 1-5).
    pub inertia_ridge: f64,
    /// The ridge `λ_x` on `J M_λ⁻¹ Jᵀ` (laws 6-8).
    pub task_inertia_ridge: f64,
    /// The posture cost (9) at the measured `q`.
    pub posture_cost: f64,
}

impl StepReport {
    /// `true` if no damping or ridge was applied: the step used the exact `J†` or `J̄` of the paper.
    pub fn is_exact(&self) -> bool {
        self.dls_damping == 0.0 && self.inertia_ridge == 0.0 && self.task_inertia_ridge == 0.0
    }
}

/// A task-space controller: computes joint torques from the measured joint state, the task reference and the
/// sampling period, using its own model of the robot (which may differ from the plant's).
///
/// A controller is built once (see [`Law::build`]) and then stepped at the control rate. One step allocates
/// nothing. Stateful laws (1, 2, and 3 with the numerical `J̇†`) remember the previous step; [`reset`]
/// forgets it, so that the next step behaves like the first step of a new controller.
///
/// [`reset`]: TaskController::reset
pub trait TaskController {
    /// Which of the eight laws this is.
    fn law(&self) -> Law;
    /// The controller's model of the robot.
    fn model(&self) -> &Model;
    /// The task.
    fn task(&self) -> &Task;
    /// The gains, validated.
    fn gains(&self) -> &Gains;
    /// Forgets all state of previous steps.
    fn reset(&mut self);
    /// Forgets all state of previous steps, like [`reset`], and starts from the posture `q` (n) instead of the
    /// next step's measured one: law 1 starts integrating its reference posture `q_r` (13) at `q`; the other
    /// laws keep no posture, so for them this is [`reset`] after checking `q`. For a bumpless start from a
    /// commanded posture, or to clear law 1's windup without a new controller. Allocates nothing.
    ///
    /// [`reset`]: TaskController::reset
    fn reset_to(&mut self, q: &[f64]) -> Result<(), ControlError> {
        crate::error::check_vector("q", q, self.nv())?;
        self.reset();
        Ok(())
    }
    /// Replaces the gains between two steps without rebuilding: the law keeps its state (law 1's `q_r`, the
    /// backward differences (12)), so the torque changes only by what the new gains change. The gains are
    /// validated as by [`Law::build`]; on an error the old ones stay. Allocates nothing.
    fn set_gains(&mut self, gains: &Gains) -> Result<(), ControlError>;
    /// Replaces the task between two steps without rebuilding: another frame or point offset of the same kind
    /// (a point for a point, a pose for a pose: the task dimension m and every buffer stay). The law keeps its
    /// state; the numerical `J̇†` of law 3 restarts (a new task point's `J†` is not a rate). On an error (an
    /// unknown frame, another kind) the old task stays. Allocates nothing unless the frame's name is longer
    /// than any it had before.
    fn set_task(&mut self, task: &Task) -> Result<(), ControlError>;
    /// Computes the joint torques `tau` (n) for one sampling instant.
    ///
    /// `tau` is written only when the step succeeds: after an error it holds what the caller left there (for
    /// example the last successful torque). An error means this step has no torque the law stands behind (bad
    /// input, or a model whose dynamics overflow); the caller should then apply a safe torque of its own, such
    /// as gravity compensation with joint damping, or hold the previous torque for at most a few periods, and
    /// [`reset`](TaskController::reset) the controller before stepping it again, since a stateful law (1, 2,
    /// and 3 with the numerical `J̇†`) may have advanced its memory in the failed step.
    fn step(&mut self, input: &StepInput<'_>, tau: &mut [f64]) -> Result<(), ControlError>;
    /// The task error `e = x_d - x` (m entries; orientation rows: [`crate::orientation_error`]) of the last
    /// step, as this controller saw it (from feedback or from the kinematics of `q`).
    fn task_error(&self) -> &[f64];
    /// Diagnostics of the last step.
    fn report(&self) -> StepReport;
    /// The integrated reference posture `q_r` (13) after the last step, for the one law that integrates one
    /// (law 1, `vel-int`); `None` for the others. Read-only: `q_r - q` is the integrator windup a blocked arm
    /// accumulates.
    fn reference_posture(&self) -> Option<&[f64]> {
        None
    }
    /// The number of joints n.
    fn nv(&self) -> usize {
        self.model().nv()
    }
    /// The task dimension m.
    fn task_dim(&self) -> usize {
        self.task().dim()
    }
}

/// The accessors every law delegates to its [`crate::workspace::Workspace`] `self.ws`.
macro_rules! workspace_accessors {
    () => {
        fn model(&self) -> &taskspace_dynamics::Model {
            &self.ws.model
        }
        fn task(&self) -> &crate::task::Task {
            &self.ws.task
        }
        fn gains(&self) -> &crate::gains::Gains {
            &self.ws.gains
        }
        fn task_error(&self) -> &[f64] {
            self.ws.e.as_slice()
        }
        fn report(&self) -> crate::controller::StepReport {
            self.ws.report
        }
    };
}
pub(crate) use workspace_accessors;

/// `set_gains` and `set_task` of every law whose only state outside its [`crate::workspace::Workspace`] `self.ws`
/// does not depend on the gains or the task (all but law 3).
macro_rules! workspace_setters {
    () => {
        fn set_gains(&mut self, gains: &crate::gains::Gains) -> Result<(), crate::error::ControlError> {
            self.ws.set_gains(gains)
        }
        fn set_task(&mut self, task: &crate::task::Task) -> Result<(), crate::error::ControlError> {
            self.ws.set_task(task).map(|_| ())
        }
    };
}
pub(crate) use workspace_setters;
