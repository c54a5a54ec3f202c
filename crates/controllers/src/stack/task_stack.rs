//! Several tasks with strict priorities: [`TaskStack`].

use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};
use taskspace_dynamics::{crba, forward_kinematics, nle, rnea, Data, Model};

use crate::error::{check_len, check_vector, ControlError};
use crate::gains::Regularization;
use crate::pinv::position_row_mean;
use crate::spectral_floor::RegularizedInertia;
use crate::stack::priority::{PriorityResolution, TaskResolution, TaskWeight};
use crate::stack::task::{StackTask, TaskReference};
use crate::task::{orientation_error, quaternion_from_slice, Rates, Task, TaskFrame};

/// The level at which a [`TaskStack`] resolves its priorities, i.e. the metric of its least squares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StackLevel {
    /// Joint accelerations in the Euclidean metric (Siciliano & Slotine 1991): the projectors are the
    /// orthogonal `I - J†J` of laws 3-5; `τ = M q̈ + C + g`.
    Acceleration,
    /// Joint torques in the metric `M⁻¹` (accelerations in `M`, the kinetic energy): the projectors are the
    /// dynamically consistent `I - J̄ J` (torques: `I - Jᵀ J̄ᵀ`) of Khatib 1987 and laws 6-8.
    Torque,
}

/// Per-step input of a [`TaskStack`]: the measured joint state, one [`TaskReference`] per task in the stack's
/// order, and optionally the command the stack starts from (its lowest priority).
#[derive(Clone, Copy, Debug)]
pub struct StackInput<'a> {
    /// Measured `q` (n).
    pub q: &'a [f64],
    /// Measured `q̇` (n).
    pub qdot: &'a [f64],
    /// One reference per task, highest priority first.
    pub references: &'a [TaskReference<'a>],
    /// The preferred command `u₀` (n) that the freedom left by all tasks keeps: a joint acceleration `q̈₀` at
    /// [`StackLevel::Acceleration`], a joint torque `τ₀` at [`StackLevel::Torque`] (it then acts on the arm
    /// through the dynamically consistent null space, uncompensated, as Khatib's `τ_null`). `None`: `q̈₀ = 0`,
    /// i.e. `τ₀ = C + g` at torque level.
    pub preference: Option<&'a [f64]>,
}

/// Strict task priorities by recursive null-space projection (module [`crate::stack`]): task 1 is achieved as
/// well as the arm allows, task 2 as well as it can be within task 1's null space, and so on; the freedom left
/// over keeps the preferred command.
///
/// ```text
/// q̈₀ = u₀ (acceleration level) or M⁻¹ (τ₀ - C - g) (torque level)
/// q̈_k = q̈_{k-1} + Z_{k-1} (J_k Z_{k-1})†_λ (ẍ_{r,k} - J̇_k q̇ - J_k q̈_{k-1})
/// τ = M q̈_K + C + g
/// ```
///
/// with `Z_{k-1}` the exact (`W`-orthonormal) null-space basis of tasks `1..k-1` ([`StackLevel`] gives `W`).
/// A posture task at torque level measures its error in the metric `M` (its task-space inertia, `(I M⁻¹ I)⁻¹`),
/// so that as the last task it is the dynamically consistent projection of its reference, `(I - J̄ J) q̈_post`.
///
/// Special cases, to round-off away from singularities (tested): one frame task and the
/// [`StackTask::paper_posture`] is law 4 (`acc1`) at acceleration level and law 8 (`dyn2`) at torque level;
/// one frame task with `τ₀ = -K_qd q̇ - α ∇g` is law 6 (`khatib`), with `τ₀ = C + g - K_qd q̇ - α ∇g` law 7
/// (`dyn1`). A step allocates nothing.
#[derive(Clone, Debug)]
pub struct TaskStack {
    model: Model,
    data: Data,
    level: StackLevel,
    regularization: Regularization,
    tasks: Vec<StackTask>,
    slots: Vec<Slot>,
    resolution: PriorityResolution,
    /// `M` (torque level) and `M_λ`, its spectral floor.
    mass: DMatrix<f64>,
    inertia: RegularizedInertia,
    qddot: DVector<f64>,
    scratch: DVector<f64>,
    /// The torque of this step, copied to the caller's buffer only when it is complete and finite.
    tau: DVector<f64>,
    resolutions: Vec<TaskResolution>,
    inertia_ridge: f64,
}

/// One task's kinematics and references, preallocated.
#[derive(Clone, Debug)]
struct Slot {
    frame: Option<TaskFrame>,
    jac: DMatrix<f64>,
    jdot_v: DVector<f64>,
    xdot: DVector<f64>,
    /// The 6-row kinematics of an orientation task, whose angular rows are kept.
    jac6: DMatrix<f64>,
    jdot_v6: DVector<f64>,
    xdot6: DVector<f64>,
    e: DVector<f64>,
    /// `ẍ_r - J̇ q̇`.
    b: DVector<f64>,
}

impl TaskStack {
    /// A stack of `tasks`, highest priority first, for the controller's `model`, resolved at `level` with the
    /// damping and floor of `regularization` (acceleration level: `dls_sigma`, `dls_lambda` on each task's
    /// `J Z`; torque level: `inertia_*` on `M`, the laws' spectral floor, and `task_inertia_*` on each task's
    /// `J Z Zᵀ Jᵀ`, which for the first task is `J M_λ⁻¹ Jᵀ`). As in the laws the thresholds are relative to
    /// each task's size: `tr(J_p J_pᵀ)/3` (position rows `J_p` of a pose task, every row of the others), divided
    /// by `tr(M)/n` at torque level, where a posture task's `G` is `I` in the full space and its scale 1; for the
    /// first frame task these are exactly the laws' scales.
    pub fn new(model: Model, tasks: Vec<StackTask>, level: StackLevel, regularization: Regularization) -> Result<Self, ControlError> {
        let n = model.nv();
        regularization.validate()?;
        if tasks.is_empty() {
            return Err(ControlError::EmptyStack);
        }
        let mut slots = Vec::with_capacity(tasks.len());
        for (index, task) in tasks.iter().enumerate() {
            let in_task = |source| ControlError::InStackTask { index, kind: task.kind(), source: Box::new(source) };
            task.validate(n).map_err(in_task)?;
            let frame = match task {
                StackTask::Position { frame, offset, .. } => Some(Task::Position { frame: frame.clone(), offset: *offset }),
                StackTask::Pose { frame, .. } | StackTask::Orientation { frame, .. } => Some(Task::pose(frame.clone())),
                StackTask::Posture { .. } | StackTask::User { .. } => None,
            }
            .map(|t| TaskFrame::new(&model, &t))
            .transpose()
            .map_err(in_task)?;
            let m = task.dim(n);
            slots.push(Slot {
                frame,
                jac: DMatrix::zeros(m, n),
                jdot_v: DVector::zeros(m),
                xdot: DVector::zeros(m),
                jac6: DMatrix::zeros(6, n),
                jdot_v6: DVector::zeros(6),
                xdot6: DVector::zeros(6),
                e: DVector::zeros(m),
                b: DVector::zeros(m),
            });
        }
        let max_m = tasks.iter().map(|t| t.dim(n)).max().unwrap_or(0);
        Ok(TaskStack {
            data: Data::new(&model),
            resolution: PriorityResolution::new(n, max_m),
            mass: DMatrix::zeros(n, n),
            inertia: RegularizedInertia::new(n),
            qddot: DVector::zeros(n),
            scratch: DVector::zeros(n),
            tau: DVector::zeros(n),
            resolutions: vec![TaskResolution::default(); tasks.len()],
            inertia_ridge: 0.0,
            model,
            level,
            regularization,
            tasks,
            slots,
        })
    }

    /// The controller's model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The tasks, highest priority first.
    pub fn tasks(&self) -> &[StackTask] {
        &self.tasks
    }

    /// The level.
    pub fn level(&self) -> StackLevel {
        self.level
    }

    /// Each task's rank, freedom left and damping in the last step.
    pub fn resolutions(&self) -> &[TaskResolution] {
        &self.resolutions
    }

    /// Task `k`'s error `e` in the last step (`x_d - x`; orientation rows [`crate::orientation_error`]; posture
    /// `q_d - q`; zeros for a user task, whose error the user computes).
    pub fn task_error(&self, k: usize) -> &[f64] {
        self.slots[k].e.as_slice()
    }

    /// The joint acceleration `q̈` the last step's torque asks for (in the controller's model).
    pub fn acceleration(&self) -> &[f64] {
        self.qddot.as_slice()
    }

    /// `λ_M`, the largest eigenvalue raise of the spectral floor on `M` in the last step (torque level; 0 for a
    /// well-conditioned `M`).
    pub fn inertia_ridge(&self) -> f64 {
        self.inertia_ridge
    }

    /// Computes the joint torques `tau` (n) for one sampling instant; `tau` is written only when the step
    /// succeeds (see [`crate::TaskController::step`] for what to apply after an error).
    pub fn step(&mut self, input: &StackInput<'_>, tau: &mut [f64]) -> Result<(), ControlError> {
        let n = self.model.nv();
        check_vector("q", input.q, n)?;
        check_vector("qdot", input.qdot, n)?;
        check_len("tau", tau.len(), n)?;
        check_len("references", input.references.len(), self.tasks.len())?;
        if let Some(u0) = input.preference {
            check_vector("preference", u0, n)?;
        }
        forward_kinematics(&self.model, &mut self.data, input.q)?;
        for index in 0..self.tasks.len() {
            self.task_kinematics(index, input).map_err(|source| match source {
                ControlError::StackReference { .. } => source,
                _ => ControlError::InStackTask { index, kind: self.tasks[index].kind(), source: Box::new(source) },
            })?;
        }
        let reg = &self.regularization;
        let (threshold, max_ridge) = match self.level {
            StackLevel::Acceleration => {
                self.resolution.begin_euclidean();
                self.inertia_ridge = 0.0;
                match input.preference {
                    Some(u0) => self.qddot.as_mut_slice().copy_from_slice(u0),
                    None => self.qddot.fill(0.0),
                }
                (reg.dls_sigma.powi(2), reg.dls_lambda.powi(2))
            }
            StackLevel::Torque => {
                self.mass.copy_from(crba(&self.model, &mut self.data, input.q)?);
                self.inertia_ridge = self.inertia.factor(&self.mass, reg)?;
                self.resolution.begin_weighted(self.inertia.matrix(&self.mass));
                self.qddot.fill(0.0);
                if let Some(tau0) = input.preference {
                    // q̈₀ = M⁻¹ (τ₀ - C - g) = Z₀ Z₀ᵀ (τ₀ - C - g)
                    let bias = nle(&self.model, &mut self.data, input.q, input.qdot)?;
                    let z0 = self.resolution.full_basis();
                    for c in 0..n {
                        self.scratch[c] = (0..n).map(|a| z0[(a, c)] * (tau0[a] - bias[a])).sum();
                    }
                    for a in 0..n {
                        self.qddot[a] = (0..n).map(|c| z0[(a, c)] * self.scratch[c]).sum();
                    }
                }
                (reg.task_inertia_threshold, reg.task_inertia_ridge)
            }
        };
        let mu = self.inertia.mean();
        for (k, slot) in self.slots.iter().enumerate() {
            let (jac, b) = match input.references[k] {
                TaskReference::User { jac, .. } => (jac, &slot.b),
                _ => (&slot.jac, &slot.b),
            };
            let (weight, scale) = match (&self.tasks[k], self.level) {
                (StackTask::Posture { .. }, StackLevel::Torque) => (TaskWeight::Matrix(self.inertia.matrix(&self.mass)), 1.0),
                (task, level) => {
                    let size = match task {
                        StackTask::Pose { .. } => position_row_mean(jac),
                        _ => jac.iter().map(|x| x * x).sum::<f64>() / jac.nrows() as f64,
                    };
                    let torque = level == StackLevel::Torque && mu > 0.0;
                    (TaskWeight::Identity, if torque { size / mu } else { size })
                }
            };
            let schedule = (threshold * scale, max_ridge * scale);
            self.resolutions[k] = self.resolution.add_task(jac, b.as_slice(), weight, schedule, self.qddot.as_mut_slice());
        }
        // τ = M q̈ + C + g
        self.tau.copy_from(rnea(&self.model, &mut self.data, input.q, input.qdot, self.qddot.as_slice())?);
        if let Some(index) = self.tau.iter().position(|t| !t.is_finite()) {
            return Err(ControlError::NonFinite { what: "tau", index, value: self.tau[index] });
        }
        tau.copy_from_slice(self.tau.as_slice());
        Ok(())
    }

    /// Task `index`'s `J`, `J̇ q̇`, error and `b = ẍ_r - J̇ q̇`, after the forward kinematics of `q`.
    fn task_kinematics(&mut self, index: usize, input: &StackInput<'_>) -> Result<(), ControlError> {
        let n = self.model.nv();
        let task = &self.tasks[index];
        let slot = &mut self.slots[index];
        let m = slot.b.len();
        let reference = input.references[index];
        let mismatch = || ControlError::StackReference { index, task: task.kind(), reference: reference.kind() };
        match (task, reference) {
            (StackTask::Position { kp, kd, .. }, TaskReference::Frame { x_d, xdot_d, xddot_d })
            | (StackTask::Orientation { kp, kd, .. }, TaskReference::Frame { x_d, xdot_d, xddot_d }) => {
                check_vector("x_d", x_d, task.coordinates())?;
                check_vector("xdot_d", xdot_d, m)?;
                check_vector("xddot_d", xddot_d, m)?;
                let frame = slot.frame.as_ref().expect("frame tasks have a frame");
                if let StackTask::Position { .. } = task {
                    let placement = frame.kinematics(
                        &self.model,
                        &self.data,
                        input.qdot,
                        (&mut slot.jac, &mut slot.xdot),
                        Rates::Bias(&mut slot.jdot_v),
                    );
                    for i in 0..3 {
                        slot.e[i] = x_d[i] - placement.position[i];
                    }
                } else {
                    let desired = quaternion_from_slice(x_d).ok_or(ControlError::ZeroQuaternion { what: "x_d" })?;
                    let placement = frame.kinematics(
                        &self.model,
                        &self.data,
                        input.qdot,
                        (&mut slot.jac6, &mut slot.xdot6),
                        Rates::Bias(&mut slot.jdot_v6),
                    );
                    slot.jac.copy_from(&slot.jac6.rows(3, 3));
                    slot.jdot_v.copy_from(&slot.jdot_v6.rows(3, 3));
                    slot.xdot.copy_from(&slot.xdot6.rows(3, 3));
                    let e: Vector3<f64> = orientation_error(&desired, &placement.rotation);
                    slot.e.copy_from(&e);
                }
                for i in 0..m {
                    slot.b[i] = xddot_d[i] + kd * (xdot_d[i] - slot.xdot[i]) + kp * slot.e[i] - slot.jdot_v[i];
                }
            }
            (StackTask::Pose { kp, kd, kp_orientation, kd_orientation, .. }, TaskReference::Frame { x_d, xdot_d, xddot_d }) => {
                check_vector("x_d", x_d, 7)?;
                check_vector("xdot_d", xdot_d, 6)?;
                check_vector("xddot_d", xddot_d, 6)?;
                let desired = quaternion_from_slice(&x_d[3..7]).ok_or(ControlError::ZeroQuaternion { what: "x_d" })?;
                let frame = slot.frame.as_ref().expect("frame tasks have a frame");
                let placement =
                    frame.kinematics(&self.model, &self.data, input.qdot, (&mut slot.jac, &mut slot.xdot), Rates::Bias(&mut slot.jdot_v));
                for i in 0..3 {
                    slot.e[i] = x_d[i] - placement.position[i];
                }
                slot.e.fixed_rows_mut::<3>(3).copy_from(&orientation_error(&desired, &placement.rotation));
                for i in 0..6 {
                    let (kp, kd) = if i < 3 { (kp, kd) } else { (kp_orientation, kd_orientation) };
                    slot.b[i] = xddot_d[i] + kd * (xdot_d[i] - slot.xdot[i]) + kp * slot.e[i] - slot.jdot_v[i];
                }
            }
            (StackTask::Posture { kp, kd }, TaskReference::Posture { q_d, qdot_d, qddot_d }) => {
                check_vector("q_d", q_d, n)?;
                check_vector("qdot_d", qdot_d, n)?;
                check_vector("qddot_d", qddot_d, n)?;
                slot.jac.fill_with_identity();
                for i in 0..n {
                    slot.e[i] = q_d[i] - input.q[i];
                    slot.b[i] = qddot_d[i] + kd[i] * (qdot_d[i] - input.qdot[i]) + kp[i] * slot.e[i];
                }
            }
            (StackTask::User { dim }, TaskReference::User { jac, jdot_v, xddot_r }) => {
                if jac.nrows() != *dim || jac.ncols() != n {
                    return Err(ControlError::DimensionMismatch { what: "jac", expected: dim * n, got: jac.nrows() * jac.ncols() });
                }
                if let Some(index) = jac.iter().position(|x| !x.is_finite()) {
                    return Err(ControlError::NonFinite { what: "jac", index, value: jac.as_slice()[index] });
                }
                check_vector("jdot_v", jdot_v, *dim)?;
                check_vector("xddot_r", xddot_r, *dim)?;
                slot.e.fill(0.0);
                for i in 0..*dim {
                    slot.b[i] = xddot_r[i] - jdot_v[i];
                }
            }
            _ => return Err(mismatch()),
        }
        Ok(())
    }
}
