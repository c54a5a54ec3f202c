//! Controllers: any of the eight laws with its own copy of the model, stepped into the caller's buffers.

use std::ffi::{c_char, CStr};

use taskspace_controllers::{ControlError, DynamicsTerms, Gains, Law, StepInput, StepReport, Task, TaskController};

use crate::gains::{copy_into, from_c, view, TaskspaceGains};
use crate::model::TaskspaceModel;
use crate::status::{
    guard, handle, handle_mut, input, null, output, string, with_handle, write_out, Failure, Poisonable, TaskspaceStatus,
};

/// The task is the world position of a point on a frame (m = 3; `x` is `[x, y, z]`).
pub const TASKSPACE_TASK_POSITION: i32 = 0;
/// The task is the pose of a frame (m = 6; `x` is `[x, y, z, w, qx, qy, qz]`, velocities `[v; ω]`).
pub const TASKSPACE_TASK_POSE: i32 = 1;

/// What the controller controls.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct TaskspaceTask {
    /// `TASKSPACE_TASK_POSITION` or `TASKSPACE_TASK_POSE`.
    pub kind: i32,
    /// The frame (URDF link) name, NUL-terminated UTF-8; read during the call only.
    pub frame: *const c_char,
    /// The point in the frame's coordinates (m), position tasks only (must be zero for a pose).
    pub offset: [f64; 3],
}

/// One sampling instant's input, each buffer with its length (checked against the controller's sizes:
/// `q`, `qdot`: n; `x_d`: 3, or 7 for a pose (position, quaternion `[w, x, y, z]`); `xdot_d`, `xddot_d`: m = 3
/// or 6). `feedback_x`, `feedback_xdot` are both NULL (the law uses the kinematics of `q`) or both a measured
/// task position and velocity (layouts of `x_d`, `xdot_d`).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct TaskspaceStepInput {
    /// Measured joint positions.
    pub q: *const f64,
    /// Length of `q`.
    pub q_len: usize,
    /// Measured joint velocities.
    pub qdot: *const f64,
    /// Length of `qdot`.
    pub qdot_len: usize,
    /// Desired task position.
    pub x_d: *const f64,
    /// Length of `x_d`.
    pub x_d_len: usize,
    /// Desired task velocity.
    pub xdot_d: *const f64,
    /// Length of `xdot_d`.
    pub xdot_d_len: usize,
    /// Desired task acceleration (read but not used by the velocity-based laws 1 and 2).
    pub xddot_d: *const f64,
    /// Length of `xddot_d`.
    pub xddot_d_len: usize,
    /// The sampling period (s), finite and positive.
    pub dt: f64,
    /// Measured task position, or NULL.
    pub feedback_x: *const f64,
    /// Length of `feedback_x`.
    pub feedback_x_len: usize,
    /// Measured task velocity, or NULL.
    pub feedback_xdot: *const f64,
    /// Length of `feedback_xdot`.
    pub feedback_xdot_len: usize,
}

/// The dynamics and task kinematics the caller already has for the measured state (from MuJoCo's `mj_fullM`,
/// `qfrc_bias` and `mj_jacSite`, or a robot's own model), for [`taskspace_controller_step_with_terms`]: with them
/// a law computes no dynamics or kinematics of its own model. Matrices are row-major (C order, as MuJoCo's);
/// `x`, `jacobian`, `jdot_qdot` and `jdot` belong to the controller's task (its frame and point), in world axes:
/// rows 0..3 the point's linear velocity, 3..6 (a pose) the angular velocity.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct TaskspaceDynamicsTerms {
    /// The joint-space inertia `M(q)`, n x n.
    pub mass_matrix: *const f64,
    /// Length of `mass_matrix` (n²).
    pub mass_matrix_len: usize,
    /// The bias forces `C(q, q̇) q̇ + g(q)` (MuJoCo's `qfrc_bias`), n.
    pub bias: *const f64,
    /// Length of `bias`.
    pub bias_len: usize,
    /// The task position: 3, or 7 for a pose (position, quaternion `[w, x, y, z]`).
    pub x: *const f64,
    /// Length of `x`.
    pub x_len: usize,
    /// The task Jacobian `J`, m x n.
    pub jacobian: *const f64,
    /// Length of `jacobian`.
    pub jacobian_len: usize,
    /// The task bias acceleration `J̇ q̇` (the point's classical acceleration at `q̈ = 0`), m.
    pub jdot_qdot: *const f64,
    /// Length of `jdot_qdot`.
    pub jdot_qdot_len: usize,
    /// `J̇` itself (m x n), or NULL: needed by law 3 (hsu) with the analytic `J̇†` only.
    pub jdot: *const f64,
    /// Length of `jdot`.
    pub jdot_len: usize,
}

/// What the regularisation did in the last step, and the posture cost (the Rust `StepReport`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TaskspaceStepReport {
    /// `λ²` of the damped least-squares `J†` (laws 1-5).
    pub dls_damping: f64,
    /// The largest eigenvalue raise of the spectral floor on `M` (kg m², laws 6-8; 0 for a well-conditioned `M`).
    pub inertia_ridge: f64,
    /// The ridge on `J M_λ⁻¹ Jᵀ` (laws 6-8).
    pub task_inertia_ridge: f64,
    /// The posture cost (9) at the measured `q`.
    pub posture_cost: f64,
}

/// The sizes of a controller's buffers.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TaskspaceDimensions {
    /// Joints n: `q`, `qdot`, `tau`.
    pub nv: usize,
    /// Task rows m (3 or 6): `xdot_d`, `xddot_d`, the task error.
    pub task_dim: usize,
    /// Task coordinates (3 or 7): `x_d`.
    pub task_coordinates: usize,
}

/// A controller: one of the eight laws with its own copy of the model, its gains, task and state. Opaque; made
/// by [`taskspace_controller_new`] or [`taskspace_controller_new_with_gains`], freed by
/// [`taskspace_controller_free`]. One thread at a time per controller (a step updates its state); controllers
/// are independent of each other, so one per thread runs in parallel.
pub struct TaskspaceController {
    inner: Box<dyn TaskController + Send>,
    /// Where `taskspace_controller_set_gains` converts the C struct without allocating.
    scratch: Gains,
    /// Where `taskspace_controller_set_task` converts the C struct without allocating.
    scratch_task: Task,
    poisoned: bool,
}

impl Poisonable for TaskspaceController {
    fn poisoned(&mut self) -> &mut bool {
        &mut self.poisoned
    }
}

/// The law's short name as a C string.
fn law_name(law: Law) -> &'static CStr {
    match law {
        Law::VelInt => c"vel-int",
        Law::Vel => c"vel",
        Law::Hsu => c"hsu",
        Law::Acc1 => c"acc1",
        Law::Acc2 => c"acc2",
        Law::Khatib => c"khatib",
        Law::Dyn1 => c"dyn1",
        Law::Dyn2 => c"dyn2",
    }
}

/// The short name of law `index` (0-7, the paper's order: `vel-int`, `vel`, `hsu`, `acc1`, `acc2`, `khatib`,
/// `dyn1`, `dyn2`), into `*name` (a static string).
///
/// Thread-safety: safe from any thread.
///
/// # Safety
/// `name` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_law_name(index: usize, name: *mut *const c_char) -> TaskspaceStatus {
    guard("taskspace_law_name", || {
        let law = Law::all().get(index).copied().ok_or_else(|| Failure::invalid(format!("index = {index} is not a law index (0 to 7)")))?;
        unsafe { write_out("name", name, law_name(law).as_ptr()) }
    })
}

/// The task from its C description (allocates the frame name: construction only).
///
/// # Safety
/// `task` is NULL or points to a readable struct whose `frame` is NULL or NUL-terminated.
unsafe fn task_from_c(task: *const TaskspaceTask) -> Result<Task, Failure> {
    let mut t = Task::position("");
    unsafe { task_into(task, &mut t) }?;
    Ok(t)
}

/// The task from its C description into `t`, reusing the storage of its frame name when the kind is the same
/// (no allocation unless the name is longer than any before).
///
/// # Safety
/// As [`task_from_c`].
unsafe fn task_into(task: *const TaskspaceTask, t: &mut Task) -> Result<(), Failure> {
    let c = unsafe { handle("task", task) }?;
    let name = unsafe { string("task.frame", c.frame) }?;
    match c.kind {
        TASKSPACE_TASK_POSITION => {
            if !matches!(t, Task::Position { .. }) {
                *t = Task::position("");
            }
            if let Task::Position { frame, offset } = t {
                frame.clear();
                frame.push_str(name);
                *offset = c.offset;
            }
            Ok(())
        }
        TASKSPACE_TASK_POSE if c.offset == [0.0; 3] => {
            if !matches!(t, Task::Pose { .. }) {
                *t = Task::pose("");
            }
            if let Task::Pose { frame } = t {
                frame.clear();
                frame.push_str(name);
            }
            Ok(())
        }
        TASKSPACE_TASK_POSE => Err(Failure::invalid("task.offset must be zero for a pose task (it applies to a point)")),
        other => Err(Failure::invalid(format!(
            "task.kind = {other} (expected TASKSPACE_TASK_POSITION = 0 or TASKSPACE_TASK_POSE = 1)"
        ))),
    }
}

fn build(model: &TaskspaceModel, law: &str, task: Task, gains: Gains) -> Result<*mut TaskspaceController, Failure> {
    let law: Law = law.parse()?;
    let inner = law.build(model.model.clone(), task.clone(), gains.clone())?;
    Ok(Box::into_raw(Box::new(TaskspaceController { inner, scratch: gains, scratch_task: task, poisoned: false })))
}

/// Builds law `law` (a short name such as `"khatib"`, case-insensitive, or the paper's number `"1"` to `"8"`)
/// with a copy of `model`, the task `task` and the gains `gains_json` (a JSON object of the Rust `Gains` fields,
/// e.g. `{"kp": 200, "kd": 28.3}`; missing fields take the 7-joint defaults, unknown fields are an error; NULL
/// for all defaults), into `*out`. Free it with [`taskspace_controller_free`].
///
/// Thread-safety: safe, also concurrently on the same model.
///
/// # Safety
/// `model` is NULL or a live model; `law`, `gains_json` NULL or NUL-terminated; `task` NULL or readable; `out`
/// NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_new(
    model: *const TaskspaceModel,
    law: *const c_char,
    task: *const TaskspaceTask,
    gains_json: *const c_char,
    out: *mut *mut TaskspaceController,
) -> TaskspaceStatus {
    guard("taskspace_controller_new", || {
        let model = unsafe { handle("model", model) }?;
        let law = unsafe { string("law", law) }?;
        let task = unsafe { task_from_c(task) }?;
        let gains = if gains_json.is_null() { Gains::default() } else { parse_gains(unsafe { string("gains_json", gains_json) }?)? };
        if out.is_null() {
            return Err(null("out"));
        }
        unsafe { write_out("out", out, build(model, law, task, gains)?) }
    })
}

fn parse_gains(json: &str) -> Result<Gains, Failure> {
    serde_json::from_str(json).map_err(|e| Failure::invalid(format!("gains_json: {e}")))
}

/// Builds law `law` as [`taskspace_controller_new`], with the gains from the struct `gains` (`gains->n` must be
/// the model's number of joints).
///
/// Thread-safety: safe, also concurrently on the same model.
///
/// # Safety
/// As [`taskspace_controller_new`]; `gains` NULL or readable, its vectors NULL or `gains->n` readable doubles.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_new_with_gains(
    model: *const TaskspaceModel,
    law: *const c_char,
    task: *const TaskspaceTask,
    gains: *const TaskspaceGains,
    out: *mut *mut TaskspaceController,
) -> TaskspaceStatus {
    guard("taskspace_controller_new_with_gains", || {
        let model = unsafe { handle("model", model) }?;
        let law = unsafe { string("law", law) }?;
        let task = unsafe { task_from_c(task) }?;
        let gains = unsafe { from_c(handle("gains", gains)?, model.model.nv()) }?;
        if out.is_null() {
            return Err(null("out"));
        }
        unsafe { write_out("out", out, build(model, law, task, gains)?) }
    })
}

/// Frees a controller (NULL is a no-op).
///
/// Thread-safety: not while any other call uses this controller.
///
/// # Safety
/// `controller` is NULL or a controller from this library not yet freed.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_free(controller: *mut TaskspaceController) {
    if !controller.is_null() {
        // SAFETY: made by Box::into_raw in this module and not yet freed, by the caller's contract.
        let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| drop(unsafe { Box::from_raw(controller) })));
    }
}

/// Runs `body` on the controller behind `ptr` (poisoned for good if `body` panics).
fn with_controller(
    function: &'static str,
    ptr: *mut TaskspaceController,
    body: impl FnOnce(&mut TaskspaceController) -> Result<(), Failure>,
) -> TaskspaceStatus {
    guard(function, || {
        let c = unsafe { handle_mut("controller", ptr) }?;
        with_handle(c, body)
    })
}

/// Computes the joint torques of one sampling instant into `tau` (`tau_len` = n). Allocates nothing, never
/// panics across the boundary, never returns a non-finite torque. `tau` is written only on success: on any
/// error it holds what it held before (as the Rust `TaskController::step`), so a loop that keeps its last good
/// command in `tau` still holds it; check the status, and hold that command or stop.
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// `controller` NULL or live; `input` NULL or readable, its buffers NULL or readable for their lengths; `tau`
/// NULL or `tau_len` writable doubles that overlap none of the input's buffers.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_step(
    controller: *mut TaskspaceController,
    input: *const TaskspaceStepInput,
    tau: *mut f64,
    tau_len: usize,
) -> TaskspaceStatus {
    with_controller("taskspace_controller_step", controller, |c| {
        let i = unsafe { handle("input", input) }?;
        let step = unsafe { step_input(i) }?;
        let tau = unsafe { output("tau", tau, tau_len) }?;
        c.inner.step(&step, tau).map_err(|e| Failure::from(in_step_input(e)))
    })
}

/// As [`taskspace_controller_step`], with the caller's dynamics terms for this state instead of the controller's
/// model (see [`TaskspaceDynamicsTerms`]). Every law but law 1 (vel-int) takes them; law 1 gives
/// `TASKSPACE_STATUS_INVALID_ARGUMENT` (its feedforward is the inverse dynamics at its integrated posture `q_r`,
/// which the terms at the measured `q` cannot give), and so does law 3 (hsu) with the analytic `J̇†` when
/// `terms->jdot` is NULL. A buffer of the wrong length or with a NaN is named (`terms.bias`, ...). Allocates
/// nothing; `tau` is written only on success.
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// As [`taskspace_controller_step`]; `terms` NULL or readable, its buffers NULL (only `jdot` may be) or readable
/// for their lengths, none overlapping `tau`.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_step_with_terms(
    controller: *mut TaskspaceController,
    input: *const TaskspaceStepInput,
    terms: *const TaskspaceDynamicsTerms,
    tau: *mut f64,
    tau_len: usize,
) -> TaskspaceStatus {
    with_controller("taskspace_controller_step_with_terms", controller, |c| {
        let i = unsafe { handle("input", input) }?;
        let t = unsafe { handle("terms", terms) }?;
        let step = unsafe { step_input(i) }?.with_terms(unsafe { dynamics_terms(t) }?);
        let tau = unsafe { output("tau", tau, tau_len) }?;
        c.inner.step(&step, tau).map_err(|e| Failure::from(in_step_input(e)))
    })
}

/// The Rust terms from the C ones (the field names are the same: `terms.bias` names `terms->bias`).
///
/// # Safety
/// The buffers of `t` are NULL or readable for their lengths.
unsafe fn dynamics_terms(t: &TaskspaceDynamicsTerms) -> Result<DynamicsTerms<'_>, Failure> {
    unsafe {
        Ok(DynamicsTerms {
            mass_matrix: input("terms.mass_matrix", t.mass_matrix, t.mass_matrix_len)?,
            bias: input("terms.bias", t.bias, t.bias_len)?,
            x: input("terms.x", t.x, t.x_len)?,
            jacobian: input("terms.jacobian", t.jacobian, t.jacobian_len)?,
            jdot_qdot: input("terms.jdot_qdot", t.jdot_qdot, t.jdot_qdot_len)?,
            jdot: if t.jdot.is_null() { None } else { Some(input("terms.jdot", t.jdot, t.jdot_len)?) },
        })
    }
}

/// The error of a step with the argument named as the C caller knows it: the field of `TaskspaceStepInput`
/// (`input.q`, `input.feedback_x`, ...) rather than the Rust `StepInput`'s (`q`, `feedback.x`). `tau` is an
/// argument of its own and keeps its name.
fn in_step_input(e: ControlError) -> ControlError {
    let field = |what: &'static str| match what {
        "q" => "input.q",
        "qdot" => "input.qdot",
        "x_d" => "input.x_d",
        "xdot_d" => "input.xdot_d",
        "xddot_d" => "input.xddot_d",
        "feedback.x" => "input.feedback_x",
        "feedback.xdot" => "input.feedback_xdot",
        other => other,
    };
    match e {
        ControlError::DimensionMismatch { what, expected, got } => ControlError::DimensionMismatch { what: field(what), expected, got },
        ControlError::NonFinite { what, index, value } => ControlError::NonFinite { what: field(what), index, value },
        ControlError::ZeroQuaternion { what } => ControlError::ZeroQuaternion { what: field(what) },
        other => other,
    }
}

/// The Rust step input from the C one.
///
/// # Safety
/// The buffers of `i` are NULL or readable for their lengths.
unsafe fn step_input(i: &TaskspaceStepInput) -> Result<StepInput<'_>, Failure> {
    let step = unsafe {
        StepInput::new(
            input("input.q", i.q, i.q_len)?,
            input("input.qdot", i.qdot, i.qdot_len)?,
            input("input.x_d", i.x_d, i.x_d_len)?,
            input("input.xdot_d", i.xdot_d, i.xdot_d_len)?,
            input("input.xddot_d", i.xddot_d, i.xddot_d_len)?,
            i.dt,
        )
    };
    match (i.feedback_x.is_null(), i.feedback_xdot.is_null()) {
        (true, true) => Ok(step),
        (false, false) => unsafe {
            Ok(step.with_feedback(
                input("input.feedback_x", i.feedback_x, i.feedback_x_len)?,
                input("input.feedback_xdot", i.feedback_xdot, i.feedback_xdot_len)?,
            ))
        },
        (true, false) => Err(Failure::new(TaskspaceStatus::NullPointer, "input.feedback_x is NULL but input.feedback_xdot is not (give both or neither)")),
        (false, true) => Err(Failure::new(TaskspaceStatus::NullPointer, "input.feedback_xdot is NULL but input.feedback_x is not (give both or neither)")),
    }
}

/// Forgets all state of previous steps: the next step behaves like the first of a new controller.
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// `controller` NULL or live.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_reset(controller: *mut TaskspaceController) -> TaskspaceStatus {
    with_controller("taskspace_controller_reset", controller, |c| {
        c.inner.reset();
        Ok(())
    })
}

/// Forgets all state like [`taskspace_controller_reset`] and starts from posture `q` (n): law 1 integrates its
/// reference posture from `q` instead of from the next measured one (the other laws keep no posture). Allocates
/// nothing.
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// `controller` NULL or live; `q` NULL or `q_len` readable doubles.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_reset_to(controller: *mut TaskspaceController, q: *const f64, q_len: usize) -> TaskspaceStatus {
    with_controller("taskspace_controller_reset_to", controller, |c| {
        let q = unsafe { input("q", q, q_len) }?;
        Ok(c.inner.reset_to(q)?)
    })
}

/// Replaces the gains between steps without rebuilding (law 1 keeps its `q_r`, the differences their history).
/// Validated first; on an error the old gains stay. Allocates nothing.
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// `controller` NULL or live; `gains` NULL or readable, its vectors NULL or `gains->n` readable doubles.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_set_gains(controller: *mut TaskspaceController, gains: *const TaskspaceGains) -> TaskspaceStatus {
    with_controller("taskspace_controller_set_gains", controller, |c| {
        let g = unsafe { handle("gains", gains) }?;
        unsafe { copy_into(g, &mut c.scratch) }?;
        Ok(c.inner.set_gains(&c.scratch)?)
    })
}

/// Replaces the gains with those of `gains_json` (as in [`taskspace_controller_new`]: missing fields take the
/// defaults, not the current values) without rebuilding. Parsing allocates: not for the real-time path.
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// `controller` NULL or live; `gains_json` NULL or NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_set_gains_json(controller: *mut TaskspaceController, gains_json: *const c_char) -> TaskspaceStatus {
    with_controller("taskspace_controller_set_gains_json", controller, |c| {
        let gains = parse_gains(unsafe { string("gains_json", gains_json) }?)?;
        Ok(c.inner.set_gains(&gains)?)
    })
}

/// The current gains into `*gains`; its vectors point into the controller and stay valid until it is freed
/// (later `set_gains` calls update them in place).
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// `controller` NULL or live; `gains` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_gains(controller: *mut TaskspaceController, gains: *mut TaskspaceGains) -> TaskspaceStatus {
    with_controller("taskspace_controller_gains", controller, |c| unsafe { write_out("gains", gains, view(c.inner.gains())) })
}

/// Replaces the task by another frame or point of the same kind between steps, without rebuilding. On an error
/// (an unknown frame, another kind) the old task stays. Allocates nothing unless the frame's name is longer
/// than any before.
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// `controller` NULL or live; `task` NULL or readable, its `frame` NULL or NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_set_task(controller: *mut TaskspaceController, task: *const TaskspaceTask) -> TaskspaceStatus {
    with_controller("taskspace_controller_set_task", controller, |c| {
        unsafe { task_into(task, &mut c.scratch_task) }?;
        Ok(c.inner.set_task(&c.scratch_task)?)
    })
}

/// The sizes of the controller's buffers into `*dimensions`.
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// `controller` NULL or live; `dimensions` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_dimensions(
    controller: *mut TaskspaceController,
    dimensions: *mut TaskspaceDimensions,
) -> TaskspaceStatus {
    with_controller("taskspace_controller_dimensions", controller, |c| {
        let d = TaskspaceDimensions { nv: c.inner.nv(), task_dim: c.inner.task_dim(), task_coordinates: c.inner.task().coordinates() };
        unsafe { write_out("dimensions", dimensions, d) }
    })
}

/// The law's short name (a static string) into `*name`.
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// `controller` NULL or live; `name` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_law(controller: *mut TaskspaceController, name: *mut *const c_char) -> TaskspaceStatus {
    with_controller("taskspace_controller_law", controller, |c| unsafe { write_out("name", name, law_name(c.inner.law()).as_ptr()) })
}

/// The task error `e = x_d - x` of the last step (m; orientation rows: the quaternion error), into `e`.
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// `controller` NULL or live; `e` NULL or `e_len` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_task_error(controller: *mut TaskspaceController, e: *mut f64, e_len: usize) -> TaskspaceStatus {
    with_controller("taskspace_controller_task_error", controller, |c| copy_out("e", c.inner.task_error(), e, e_len))
}

fn copy_out(what: &str, from: &[f64], to: *mut f64, len: usize) -> Result<(), Failure> {
    let to = unsafe { output(what, to, len) }?;
    if to.len() != from.len() {
        return Err(Failure::new(TaskspaceStatus::DimensionMismatch, format!("{what} has {len} elements, expected {}", from.len())));
    }
    to.copy_from_slice(from);
    Ok(())
}

/// The diagnostics of the last step into `*report`.
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// `controller` NULL or live; `report` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_report(controller: *mut TaskspaceController, report: *mut TaskspaceStepReport) -> TaskspaceStatus {
    with_controller("taskspace_controller_report", controller, |c| {
        let StepReport { dls_damping, inertia_ridge, task_inertia_ridge, posture_cost } = c.inner.report();
        unsafe { write_out("report", report, TaskspaceStepReport { dls_damping, inertia_ridge, task_inertia_ridge, posture_cost }) }
    })
}

/// Law 1's integrated reference posture `q_r` (13) after the last step, into `q_r` (n); for the other laws,
/// which keep none, `TASKSPACE_STATUS_INVALID_ARGUMENT`.
///
/// Thread-safety: one thread at a time per controller.
///
/// # Safety
/// `controller` NULL or live; `q_r` NULL or `q_r_len` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn taskspace_controller_reference_posture(
    controller: *mut TaskspaceController,
    q_r: *mut f64,
    q_r_len: usize,
) -> TaskspaceStatus {
    with_controller("taskspace_controller_reference_posture", controller, |c| {
        let law = c.inner.law();
        let posture = c.inner.reference_posture().ok_or_else(|| Failure::invalid(format!("law {law} keeps no reference posture (only vel-int does)")))?;
        copy_out("q_r", posture, q_r, q_r_len)
    })
}
