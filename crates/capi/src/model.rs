//! Models: a robot loaded and validated from a URDF, immutable, with its joint and frame names.

use std::ffi::{c_char, CString};

use taskspace_dynamics::{FrameId, Model};

use crate::status::{guard, handle, input, output, string, write_out, Failure, TaskspaceStatus};

/// A robot model loaded from a URDF (fixed base, revolute and prismatic joints; fixed joints merged). Opaque;
/// made by [`taskspace_model_from_urdf_file`] or [`taskspace_model_from_urdf_string`], freed by
/// [`taskspace_model_free`]. Immutable: every function taking a `const TaskspaceModel *` may run on several
/// threads at once with the same model.
pub struct TaskspaceModel {
    pub(crate) model: Model,
    /// Joint names, NUL-terminated for C, in q order.
    joint_names: Vec<CString>,
    /// Frame (link) names, NUL-terminated for C, in frame-index order.
    frame_names: Vec<CString>,
    /// The frame handles by frame index.
    pub(crate) frames: Vec<FrameId>,
}

impl TaskspaceModel {
    pub(crate) fn new(model: Model) -> Self {
        let c = |s: &str| CString::new(s).unwrap_or_default(); // URDF names hold no NUL: XML forbids it
        let joint_names = model.joints().iter().map(|j| c(&j.name)).collect();
        let frame_names = model.frames().iter().map(|f| c(&f.name)).collect();
        // Link names are unique (the URDF loader checks), so the lookup by name finds each frame itself.
        let frames = model.frames().iter().filter_map(|f| model.frame_id(&f.name).ok()).collect();
        TaskspaceModel { model, joint_names, frame_names, frames }
    }

    /// The frame handle of `index`, checked.
    pub(crate) fn frame(&self, what: &str, index: usize) -> Result<FrameId, Failure> {
        self.frames.get(index).copied().ok_or_else(|| {
            Failure::invalid(format!("{what} = {index} is not a frame index (the model has {} frames)", self.frames.len()))
        })
    }
}

/// Loads a model from the URDF file at `path` (UTF-8). On success `*out` owns a new model; free it with
/// [`taskspace_model_free`]. A missing file, malformed XML or an invalid model (a missing link, a negative mass,
/// a joint without limits, ...) gives `TASKSPACE_STATUS_MODEL` and a message naming the file and what is wrong.
///
/// Thread-safety: safe from any thread.
///
/// # Safety
/// `path` is NULL or a NUL-terminated string; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_model_from_urdf_file(path: *const c_char, out: *mut *mut TaskspaceModel) -> TaskspaceStatus {
    guard("taskspace_model_from_urdf_file", || {
        let path = unsafe { string("path", path) }?;
        if out.is_null() {
            return Err(crate::status::null("out"));
        }
        let model = Model::from_urdf_file(path)?;
        unsafe { write_out("out", out, Box::into_raw(Box::new(TaskspaceModel::new(model)))) }
    })
}

/// Loads a model from URDF text (UTF-8 XML). As [`taskspace_model_from_urdf_file`] otherwise.
///
/// Thread-safety: safe from any thread.
///
/// # Safety
/// `urdf` is NULL or a NUL-terminated string; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_model_from_urdf_string(urdf: *const c_char, out: *mut *mut TaskspaceModel) -> TaskspaceStatus {
    guard("taskspace_model_from_urdf_string", || {
        let text = unsafe { string("urdf", urdf) }?;
        if out.is_null() {
            return Err(crate::status::null("out"));
        }
        let model = Model::from_urdf_str(text)?;
        unsafe { write_out("out", out, Box::into_raw(Box::new(TaskspaceModel::new(model)))) }
    })
}

/// Frees a model (NULL is a no-op). Controllers and dynamics workspaces made from it hold their own copy and
/// stay valid.
///
/// Thread-safety: not while any other call uses this model.
///
/// # Safety
/// `model` is NULL or a model from this library not yet freed.
#[no_mangle]
pub unsafe extern "C" fn taskspace_model_free(model: *mut TaskspaceModel) {
    if !model.is_null() {
        // SAFETY: made by Box::into_raw in this module and not yet freed, by the caller's contract.
        let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| drop(unsafe { Box::from_raw(model) })));
    }
}

/// The number of joints n (the length of q, q̇, τ), into `*nv`.
///
/// Thread-safety: safe, also concurrently on the same model.
///
/// # Safety
/// `model` is NULL or a live model; `nv` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_model_nv(model: *const TaskspaceModel, nv: *mut usize) -> TaskspaceStatus {
    guard("taskspace_model_nv", || {
        let model = unsafe { handle("model", model) }?;
        unsafe { write_out("nv", nv, model.model.nv()) }
    })
}

/// The name of joint `index` (q order: depth-first from the root link, child joints in file order), into
/// `*name`; the string lives as long as the model.
///
/// Thread-safety: safe, also concurrently on the same model.
///
/// # Safety
/// `model` is NULL or a live model; `name` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_model_joint_name(model: *const TaskspaceModel, index: usize, name: *mut *const c_char) -> TaskspaceStatus {
    guard("taskspace_model_joint_name", || {
        let model = unsafe { handle("model", model) }?;
        let joint = model.joint_names.get(index).ok_or_else(|| {
            Failure::invalid(format!("index = {index} is not a joint index (the model has {} joints)", model.joint_names.len()))
        })?;
        unsafe { write_out("name", name, joint.as_ptr()) }
    })
}

/// The position limits of joint `index` (rad or m; ±infinity for a continuous joint), into `*lower`, `*upper`.
///
/// Thread-safety: safe, also concurrently on the same model.
///
/// # Safety
/// `model` is NULL or a live model; `lower`, `upper` are NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_model_joint_limits(
    model: *const TaskspaceModel,
    index: usize,
    lower: *mut f64,
    upper: *mut f64,
) -> TaskspaceStatus {
    guard("taskspace_model_joint_limits", || {
        let model = unsafe { handle("model", model) }?;
        let joint = model.model.joints().get(index).ok_or_else(|| {
            Failure::invalid(format!("index = {index} is not a joint index (the model has {} joints)", model.model.nv()))
        })?;
        if lower.is_null() || upper.is_null() {
            return Err(crate::status::null(if lower.is_null() { "lower" } else { "upper" }));
        }
        unsafe { write_out("lower", lower, joint.limits.lower) }?;
        unsafe { write_out("upper", upper, joint.limits.upper) }
    })
}

/// A new model, `model` with the rotor inertias `armature` (`len` = n, q order, each finite and >= 0; N m s²/rad,
/// or kg for a prismatic joint): they add to `M`'s diagonal as MuJoCo's joint `armature` and Pinocchio's
/// `model.armature` do, so controllers and dynamics workspaces made from the new model include them. On success
/// `*out` owns the new model (free it with [`taskspace_model_free`]); `model` is unchanged. A wrong length gives
/// `TASKSPACE_STATUS_DIMENSION_MISMATCH`, a negative or non-finite value `TASKSPACE_STATUS_INVALID_ARGUMENT`
/// naming its joint.
///
/// Thread-safety: safe, also concurrently on the same model.
///
/// # Safety
/// `model` is NULL or a live model; `armature` is NULL or `len` readable doubles; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_model_with_armature(
    model: *const TaskspaceModel,
    armature: *const f64,
    len: usize,
    out: *mut *mut TaskspaceModel,
) -> TaskspaceStatus {
    guard("taskspace_model_with_armature", || {
        let model = unsafe { handle("model", model) }?;
        // the model checks the length and the values (and names the joint)
        let armature = unsafe { input("armature", armature, len) }?;
        if out.is_null() {
            return Err(crate::status::null("out"));
        }
        let geared = model.model.clone().with_armature(armature)?;
        unsafe { write_out("out", out, Box::into_raw(Box::new(TaskspaceModel::new(geared)))) }
    })
}

/// The rotor inertias (n, q order; zero for a model from a URDF) into `armature` (`len` = n).
///
/// Thread-safety: safe, also concurrently on the same model.
///
/// # Safety
/// `model` is NULL or a live model; `armature` is NULL or `len` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn taskspace_model_armature(model: *const TaskspaceModel, armature: *mut f64, len: usize) -> TaskspaceStatus {
    guard("taskspace_model_armature", || {
        let model = unsafe { handle("model", model) }?;
        let out = unsafe { output("armature", armature, len) }?;
        if len != model.model.nv() {
            return Err(Failure::from(taskspace_dynamics::Error::DimensionMismatch { what: "armature", expected: model.model.nv(), got: len }));
        }
        for (o, joint) in out.iter_mut().zip(model.model.joints()) {
            *o = joint.armature;
        }
        Ok(())
    })
}

/// The number of frames (one per URDF link), into `*count`.
///
/// Thread-safety: safe, also concurrently on the same model.
///
/// # Safety
/// `model` is NULL or a live model; `count` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_model_frame_count(model: *const TaskspaceModel, count: *mut usize) -> TaskspaceStatus {
    guard("taskspace_model_frame_count", || {
        let model = unsafe { handle("model", model) }?;
        unsafe { write_out("count", count, model.frames.len()) }
    })
}

/// The name of frame `index`, into `*name`; the string lives as long as the model.
///
/// Thread-safety: safe, also concurrently on the same model.
///
/// # Safety
/// `model` is NULL or a live model; `name` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_model_frame_name(model: *const TaskspaceModel, index: usize, name: *mut *const c_char) -> TaskspaceStatus {
    guard("taskspace_model_frame_name", || {
        let model = unsafe { handle("model", model) }?;
        model.frame("index", index)?;
        unsafe { write_out("name", name, model.frame_names[index].as_ptr()) }
    })
}

/// The index of the frame (URDF link) named `name`, into `*index`, for the frame functions of the dynamics
/// workspace. An unknown name gives `TASKSPACE_STATUS_INVALID_ARGUMENT` and a message naming it.
///
/// Thread-safety: safe, also concurrently on the same model.
///
/// # Safety
/// `model` is NULL or a live model; `name` is NULL or a NUL-terminated string; `index` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_model_frame_index(model: *const TaskspaceModel, name: *const c_char, index: *mut usize) -> TaskspaceStatus {
    guard("taskspace_model_frame_index", || {
        let model = unsafe { handle("model", model) }?;
        let name = unsafe { string("name", name) }?;
        let id = model.model.frame_id(name)?;
        unsafe { write_out("index", index, id.index()) }
    })
}
