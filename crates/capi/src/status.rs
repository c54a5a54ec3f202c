//! Status codes, the thread-local error message, the panic guard around every function, and the checked
//! conversions of the caller's pointers.

use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::fmt::Display;
use std::panic::{catch_unwind, AssertUnwindSafe};

use taskspace_controllers::ControlError;

/// The result of every fallible function. On anything but `TASKSPACE_STATUS_OK`, [`taskspace_last_error`]
/// gives a message that names the function and the argument.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskspaceStatus {
    /// Success.
    Ok = 0,
    /// A required pointer argument (handle, buffer, string, out-parameter) is NULL.
    NullPointer = 1,
    /// A buffer's length does not match what the model or task needs (the message gives both).
    DimensionMismatch = 2,
    /// An input holds NaN or an infinity (the message gives the argument and the index).
    NonFinite = 3,
    /// Any other invalid argument: an unknown frame, a negative gain, a bad period, invalid UTF-8 or JSON, a
    /// kind constant out of range, a misaligned buffer.
    InvalidArgument = 4,
    /// A law name that is neither a short name (`vel-int`, ..., `dyn2`) nor a paper number (1-8).
    UnknownLaw = 5,
    /// A URDF that cannot be read, parsed or accepted as a model (the message names the file, link or joint).
    Model = 6,
    /// A numerical failure: a factorisation that failed even regularised, a mass matrix that is not positive
    /// definite, a non-finite result (only possible with an inconsistent or overflowing model).
    Numerical = 7,
    /// An internal error (a bug in taskspace, caught at the boundary). A handle that was in use is poisoned:
    /// every later call with it returns this status; free it.
    Panic = 8,
}

/// A failed call: the status and what went wrong (without the function's name, which [`guard`] prefixes).
#[derive(Debug)]
pub(crate) struct Failure {
    pub(crate) status: TaskspaceStatus,
    pub(crate) message: String,
}

impl Failure {
    pub(crate) fn new(status: TaskspaceStatus, message: impl Display) -> Self {
        Failure { status, message: message.to_string() }
    }

    pub(crate) fn invalid(message: impl Display) -> Self {
        Failure::new(TaskspaceStatus::InvalidArgument, message)
    }
}

impl From<ControlError> for Failure {
    fn from(e: ControlError) -> Self {
        let status = match &e {
            ControlError::DimensionMismatch { .. } => TaskspaceStatus::DimensionMismatch,
            ControlError::NonFinite { what: "tau", .. } => TaskspaceStatus::Numerical,
            ControlError::NonFinite { .. } => TaskspaceStatus::NonFinite,
            ControlError::InvalidPeriod(_)
            | ControlError::ZeroQuaternion { .. }
            | ControlError::InvalidGain { .. }
            | ControlError::TaskKindChanged { .. }
            | ControlError::TermsUnsupported { .. } => TaskspaceStatus::InvalidArgument,
            ControlError::EmptyStack | ControlError::StackReference { .. } | ControlError::InvalidLimit { .. } => {
                TaskspaceStatus::InvalidArgument
            }
            ControlError::UnknownLaw { .. } => TaskspaceStatus::UnknownLaw,
            ControlError::Factorization { .. } | ControlError::LimitQp { .. } => TaskspaceStatus::Numerical,
            // the status of what is wrong inside the stack task, the message of the whole
            ControlError::InStackTask { source, .. } => Failure::from((**source).clone()).status,
            ControlError::Dynamics(d) => return Failure::from(d.clone()),
        };
        Failure::new(status, e)
    }
}

impl From<taskspace_dynamics::Error> for Failure {
    fn from(e: taskspace_dynamics::Error) -> Self {
        use taskspace_dynamics::Error as E;
        let status = match &e {
            E::DimensionMismatch { .. } => TaskspaceStatus::DimensionMismatch,
            E::NonFinite { .. } => TaskspaceStatus::NonFinite,
            E::UnknownFrame(_) | E::UnknownJoint(_) | E::InvalidArmature { .. } => TaskspaceStatus::InvalidArgument,
            E::NotPositiveDefinite { .. } => TaskspaceStatus::Numerical,
            _ => TaskspaceStatus::Model,
        };
        Failure::new(status, e)
    }
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// The message of the last call on **this thread** that did not return `TASKSPACE_STATUS_OK`, e.g.
/// `"taskspace_controller_step: input.q has 6 elements, expected 7"`; `""` if there was none. Successful calls
/// leave it unchanged (like `errno`). The pointer stays valid until the next failing call on this thread; copy
/// the text to keep it.
///
/// Thread-safety: safe from any thread (each thread has its own message).
#[no_mangle]
pub extern "C" fn taskspace_last_error() -> *const c_char {
    // A thread being torn down has no message left to give.
    LAST_ERROR.try_with(|m| m.borrow().as_ptr()).unwrap_or(c"".as_ptr())
}

fn record(function: &str, failure: Failure) -> TaskspaceStatus {
    let text = format!("{function}: {}", failure.message).replace('\0', "\\0");
    let text = CString::new(text).unwrap_or_default();
    // Ignored if the thread is being torn down: the status still tells the caller.
    let _ = LAST_ERROR.try_with(|m| *m.borrow_mut() = text);
    failure.status
}

/// Runs the body of the C function `function`: its error becomes the status and the thread's message; a panic
/// is caught (it must never unwind into C) and reported as [`TaskspaceStatus::Panic`]. The success path neither
/// allocates nor touches the thread-local message.
pub(crate) fn guard(function: &'static str, body: impl FnOnce() -> Result<(), Failure>) -> TaskspaceStatus {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => TaskspaceStatus::Ok,
        Ok(Err(failure)) => record(function, failure),
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            record(function, Failure::new(TaskspaceStatus::Panic, format!("internal error (a bug in taskspace, please report): {what}")))
        }
    }
}

/// A handle that remembers whether a panic interrupted a call with it (its state may then be half updated).
pub(crate) trait Poisonable {
    fn poisoned(&mut self) -> &mut bool;
}

/// Runs `body` on the handle, poisoning it for good if `body` panics.
pub(crate) fn with_handle<H: Poisonable, R>(
    handle: &mut H,
    body: impl FnOnce(&mut H) -> Result<R, Failure>,
) -> Result<R, Failure> {
    if *handle.poisoned() {
        return Err(Failure::new(TaskspaceStatus::Panic, "the handle was poisoned by an earlier internal error; free it"));
    }
    *handle.poisoned() = true;
    let result = body(handle);
    *handle.poisoned() = false;
    result
}

/// A shared reference from a handle pointer.
///
/// # Safety
/// `ptr` is NULL or points to a live object of type `T` that nothing mutates meanwhile.
pub(crate) unsafe fn handle<'a, T>(what: &str, ptr: *const T) -> Result<&'a T, Failure> {
    // SAFETY: by the caller's contract.
    unsafe { ptr.as_ref() }.ok_or_else(|| null(what))
}

/// A mutable reference from a handle or out-parameter pointer.
///
/// # Safety
/// `ptr` is NULL or points to a live object of type `T` that nothing else uses meanwhile.
pub(crate) unsafe fn handle_mut<'a, T>(what: &str, ptr: *mut T) -> Result<&'a mut T, Failure> {
    // SAFETY: by the caller's contract.
    unsafe { ptr.as_mut() }.ok_or_else(|| null(what))
}

pub(crate) fn null(what: &str) -> Failure {
    Failure::new(TaskspaceStatus::NullPointer, format!("{what} is NULL"))
}

fn check_buffer(what: &str, ptr: *const f64, len: usize) -> Result<(), Failure> {
    if ptr.is_null() {
        return Err(null(what));
    }
    if !(ptr as usize).is_multiple_of(std::mem::align_of::<f64>()) {
        return Err(Failure::invalid(format!("{what} is not aligned to {} bytes", std::mem::align_of::<f64>())));
    }
    if len > isize::MAX as usize / std::mem::size_of::<f64>() {
        return Err(Failure::new(TaskspaceStatus::DimensionMismatch, format!("{what}: length {len} is impossibly large")));
    }
    Ok(())
}

/// The caller's input buffer `ptr[0..len]`.
///
/// # Safety
/// `ptr` is NULL or points to `len` readable doubles that nothing writes meanwhile.
pub(crate) unsafe fn input<'a>(what: &str, ptr: *const f64, len: usize) -> Result<&'a [f64], Failure> {
    check_buffer(what, ptr, len)?;
    // SAFETY: non-NULL, aligned, of a valid size; readable by the caller's contract.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// The caller's output buffer `ptr[0..len]`.
///
/// # Safety
/// `ptr` is NULL or points to `len` writable doubles that nothing else uses meanwhile.
pub(crate) unsafe fn output<'a>(what: &str, ptr: *mut f64, len: usize) -> Result<&'a mut [f64], Failure> {
    check_buffer(what, ptr, len)?;
    // SAFETY: non-NULL, aligned, of a valid size; writable by the caller's contract.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, len) })
}

/// The caller's NUL-terminated UTF-8 string.
///
/// # Safety
/// `ptr` is NULL or points to a NUL-terminated string that stays valid for the call.
pub(crate) unsafe fn string<'a>(what: &str, ptr: *const c_char) -> Result<&'a str, Failure> {
    if ptr.is_null() {
        return Err(null(what));
    }
    // SAFETY: non-NULL and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(ptr) }.to_str().map_err(|e| Failure::invalid(format!("{what} is not valid UTF-8 ({e})")))
}

/// Writes `value` through the out-parameter `ptr`.
///
/// # Safety
/// `ptr` is NULL or points to writable storage for a `T`.
pub(crate) unsafe fn write_out<T>(what: &str, ptr: *mut T, value: T) -> Result<(), Failure> {
    if ptr.is_null() {
        return Err(null(what));
    }
    // SAFETY: non-NULL and writable by the caller's contract; `write` does not drop the uninitialised old value.
    unsafe { ptr.write(value) };
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Handle {
        poisoned: bool,
    }

    impl Poisonable for Handle {
        fn poisoned(&mut self) -> &mut bool {
            &mut self.poisoned
        }
    }

    fn message() -> String {
        // SAFETY: taskspace_last_error returns a valid NUL-terminated string.
        unsafe { CStr::from_ptr(taskspace_last_error()) }.to_str().unwrap().to_string()
    }

    #[test]
    fn a_panic_becomes_a_status_with_a_message_and_poisons_the_handle() {
        let mut handle = Handle { poisoned: false };
        let status = guard("taskspace_test", || with_handle(&mut handle, |_| -> Result<(), Failure> { panic!("boom") }));
        assert_eq!(status, TaskspaceStatus::Panic);
        assert!(message().starts_with("taskspace_test: internal error") && message().ends_with("boom"), "{}", message());
        assert!(handle.poisoned);
        let status = guard("taskspace_again", || with_handle(&mut handle, |_| Ok(())));
        assert_eq!(status, TaskspaceStatus::Panic);
        assert!(message().contains("poisoned"), "{}", message());
    }

    #[test]
    fn errors_leave_the_handle_usable_and_success_leaves_the_message() {
        let mut handle = Handle { poisoned: false };
        let status = guard("taskspace_test", || with_handle(&mut handle, |_| Err(Failure::invalid("bad x"))));
        assert_eq!((status, message().as_str()), (TaskspaceStatus::InvalidArgument, "taskspace_test: bad x"));
        assert!(!handle.poisoned);
        assert_eq!(guard("taskspace_test", || with_handle(&mut handle, |_| Ok(()))), TaskspaceStatus::Ok);
        assert_eq!(message(), "taskspace_test: bad x", "errno-like: success does not clear the message");
        // messages are per thread
        std::thread::spawn(|| assert_eq!(message(), "")).join().unwrap();
    }
}
