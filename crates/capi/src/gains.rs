//! The gains of the eight laws as a C struct (the per-joint vectors by pointer), and their conversions.

use taskspace_controllers::{Gains, PinvRate, Regularization};

use crate::status::{input, write_out, Failure, TaskspaceStatus};

/// Law 3 differentiates `J†` analytically (the default).
pub const TASKSPACE_PINV_RATE_ANALYTIC: i32 = 0;
/// Law 3 differentiates `J†` by a backward difference, as the paper did.
pub const TASKSPACE_PINV_RATE_NUMERICAL: i32 = 1;

/// The regularisation shared by all laws (see the Rust `Regularization` for the meaning and defaults). Every
/// value is relative to the arm: to `σ̄² = tr(J_p J_pᵀ)/3` (the position rows' mean squared singular value, m²),
/// to `tr(M)/n` (kg m²), or to their ratio; each changes τ continuously as it switches on.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskspaceRegularization {
    /// Damped least squares starts where `1/tr((J Jᵀ)⁻¹)` falls below `(dls_sigma σ̄)²` (0.1).
    pub dls_sigma: f64,
    /// The damping factor at a singularity, `λ = dls_lambda σ̄` (0.1).
    pub dls_lambda: f64,
    /// The floor on `M` raises the eigenvalues below `inertia_threshold · tr(M)/n` (1e-4).
    pub inertia_threshold: f64,
    /// The floor `inertia_ridge · tr(M)/n` that eigenvalues far below the threshold are raised to (5e-5; at most
    /// `inertia_threshold`).
    pub inertia_ridge: f64,
    /// The ridge on `J M_λ⁻¹ Jᵀ` starts where its `1/tr(A⁻¹)` falls below this times `σ̄² n / tr(M)` (7e-3).
    pub task_inertia_threshold: f64,
    /// The ridge on `J M_λ⁻¹ Jᵀ` at a singularity, relative to the same scale (7e-3).
    pub task_inertia_ridge: f64,
}

/// The gains of all eight laws (the Rust `Gains`; its documentation gives each symbol, unit and default). The
/// per-joint vectors are `n` doubles each, read during the call only.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct TaskspaceGains {
    /// `K_p`, task position stiffness.
    pub kp: f64,
    /// `K_d`, task velocity gain (laws 3-8).
    pub kd: f64,
    /// `K_p` of the orientation rows of a pose task.
    pub kp_orientation: f64,
    /// `K_d` of the orientation rows of a pose task.
    pub kd_orientation: f64,
    /// `α`, the step along the posture gradient.
    pub alpha: f64,
    /// The length of each per-joint vector below: the model's number of joints.
    pub n: usize,
    /// `K_{q,d}`, joint damping (n).
    pub kqd: *const f64,
    /// `K_{q,p}`, law 1's joint stiffness around `q_r` (n).
    pub kqp: *const f64,
    /// `K_w`, the posture cost's weights (n).
    pub kw: *const f64,
    /// `q_rest`, the posture cost's rest posture (n).
    pub q_rest: *const f64,
    /// `K_N`, Hsu's null-space gain (n).
    pub kn: *const f64,
    /// `TASKSPACE_PINV_RATE_ANALYTIC` or `TASKSPACE_PINV_RATE_NUMERICAL` (law 3).
    pub hsu_pinv_rate: i32,
    /// The regularisation.
    pub regularization: TaskspaceRegularization,
}

// The 7-joint defaults, for `taskspace_gains_default` to point at.
static DEFAULTS: std::sync::LazyLock<Gains> = std::sync::LazyLock::new(Gains::default);

/// The default gains (those of the Rust `Gains::default()`, for the 7-joint default arm) into `*gains`; its
/// vectors point to static storage (n = 7). Change what you need, and point the vectors at your own arrays for
/// another arm.
///
/// Thread-safety: safe from any thread.
///
/// # Safety
/// `gains` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_gains_default(gains: *mut TaskspaceGains) -> TaskspaceStatus {
    crate::status::guard("taskspace_gains_default", || unsafe { write_out("gains", gains, view(&DEFAULTS)) })
}

/// Gains for `model` resting at `q_rest` (`n` doubles, the model's joint count): the Rust `Gains::for_robot`,
/// derived from the arm's inertia at `q_rest` and its effort and velocity limits, `q_rest` the posture cost's rest
/// posture; the other gains are the defaults. Use these, not [`taskspace_gains_default`] (the default arm's SL
/// gains), for any other arm. The five per-joint vectors are written to `storage` (`storage_len` at least `5 n`
/// doubles: `kqd`, `kqp`, `kw`, `q_rest`, `kn`, `n` each) and `*gains` points into it, so it stays valid as long
/// as `storage` does; `q_rest` may point into `storage` (the `q_rest` of an earlier call). Nothing is written on
/// an error (a wrong length, a non-finite `q_rest`, a `q_rest` at which the inertia is not positive definite).
///
/// Thread-safety: safe from any thread, also concurrently on the same model.
///
/// # Safety
/// `model` is NULL or a live model; `q_rest` NULL or `n` readable doubles; `storage` NULL or `storage_len`
/// writable doubles; `gains` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn taskspace_gains_for_robot(
    model: *const crate::model::TaskspaceModel,
    q_rest: *const f64,
    n: usize,
    storage: *mut f64,
    storage_len: usize,
    gains: *mut TaskspaceGains,
) -> TaskspaceStatus {
    crate::status::guard("taskspace_gains_for_robot", || {
        let m = unsafe { crate::status::handle("model", model) }?;
        let joints = m.model.nv();
        if n != joints {
            return Err(Failure::new(TaskspaceStatus::DimensionMismatch, format!("n = {n}, expected the model's {joints} joints")));
        }
        let rest = unsafe { input("q_rest", q_rest, n) }?;
        if gains.is_null() {
            return Err(crate::status::null("gains"));
        }
        if storage_len < 5 * n {
            return Err(Failure::new(
                TaskspaceStatus::DimensionMismatch,
                format!("storage_len = {storage_len}, expected at least 5 n = {} doubles", 5 * n),
            ));
        }
        // Derived before `storage` is borrowed for writing: `q_rest` may point into it.
        let derived = Gains::for_robot(&m.model, rest)?;
        let storage = unsafe { crate::status::output("storage", storage, 5 * n) }?;
        for (k, v) in [&derived.kqd, &derived.kqp, &derived.kw, &derived.q_rest, &derived.kn].into_iter().enumerate() {
            storage[k * n..(k + 1) * n].copy_from_slice(v);
        }
        let mut c = view(&derived);
        let base = storage.as_ptr();
        // SAFETY: the five blocks lie inside `storage` (5 n doubles, checked above).
        (c.kqd, c.kqp, c.kw, c.q_rest, c.kn) = unsafe { (base, base.add(n), base.add(2 * n), base.add(3 * n), base.add(4 * n)) };
        unsafe { write_out("gains", gains, c) }
    })
}

/// A C view of `g` (its vectors borrowed).
pub(crate) fn view(g: &Gains) -> TaskspaceGains {
    TaskspaceGains {
        kp: g.kp,
        kd: g.kd,
        kp_orientation: g.kp_orientation,
        kd_orientation: g.kd_orientation,
        alpha: g.alpha,
        n: g.kqd.len(),
        kqd: g.kqd.as_ptr(),
        kqp: g.kqp.as_ptr(),
        kw: g.kw.as_ptr(),
        q_rest: g.q_rest.as_ptr(),
        kn: g.kn.as_ptr(),
        hsu_pinv_rate: match g.hsu_pinv_rate {
            PinvRate::Analytic => TASKSPACE_PINV_RATE_ANALYTIC,
            PinvRate::Numerical => TASKSPACE_PINV_RATE_NUMERICAL,
        },
        regularization: TaskspaceRegularization::from(&g.regularization),
    }
}

impl From<&Regularization> for TaskspaceRegularization {
    fn from(r: &Regularization) -> Self {
        // Destructured without `..`: a new field of `Regularization` must be mirrored here and below.
        let Regularization { dls_sigma, dls_lambda, inertia_threshold, inertia_ridge, task_inertia_threshold, task_inertia_ridge } = *r;
        TaskspaceRegularization { dls_sigma, dls_lambda, inertia_threshold, inertia_ridge, task_inertia_threshold, task_inertia_ridge }
    }
}

impl From<&TaskspaceRegularization> for Regularization {
    fn from(r: &TaskspaceRegularization) -> Self {
        let TaskspaceRegularization { dls_sigma, dls_lambda, inertia_threshold, inertia_ridge, task_inertia_threshold, task_inertia_ridge } = *r;
        Regularization { dls_sigma, dls_lambda, inertia_threshold, inertia_ridge, task_inertia_threshold, task_inertia_ridge }
    }
}

/// New gains of `n` joints from the C struct (allocates: for building a controller).
///
/// # Safety
/// The vectors of `c` are NULL or point to `c.n` readable doubles.
pub(crate) unsafe fn from_c(c: &TaskspaceGains, n: usize) -> Result<Gains, Failure> {
    let mut g = Gains::uniform(n);
    unsafe { copy_into(c, &mut g) }?;
    Ok(g)
}

/// Copies the C struct into `g`, whose vectors have the model's length (no allocation). The values are
/// validated later, by the controller.
///
/// # Safety
/// The vectors of `c` are NULL or point to `c.n` readable doubles.
pub(crate) unsafe fn copy_into(c: &TaskspaceGains, g: &mut Gains) -> Result<(), Failure> {
    let n = g.kqd.len();
    if c.n != n {
        return Err(Failure::new(TaskspaceStatus::DimensionMismatch, format!("gains.n = {}, expected the model's {n} joints", c.n)));
    }
    // Destructured without `..`: a new field of `Gains` must be converted here too.
    let Gains { kp, kd, kp_orientation, kd_orientation, kqd, kqp, alpha, kw, q_rest, kn, hsu_pinv_rate, regularization } = g;
    (*kp, *kd, *kp_orientation, *kd_orientation, *alpha) = (c.kp, c.kd, c.kp_orientation, c.kd_orientation, c.alpha);
    unsafe {
        kqd.copy_from_slice(input("gains.kqd", c.kqd, n)?);
        kqp.copy_from_slice(input("gains.kqp", c.kqp, n)?);
        kw.copy_from_slice(input("gains.kw", c.kw, n)?);
        q_rest.copy_from_slice(input("gains.q_rest", c.q_rest, n)?);
        kn.copy_from_slice(input("gains.kn", c.kn, n)?);
    }
    *hsu_pinv_rate = match c.hsu_pinv_rate {
        TASKSPACE_PINV_RATE_ANALYTIC => PinvRate::Analytic,
        TASKSPACE_PINV_RATE_NUMERICAL => PinvRate::Numerical,
        other => {
            return Err(Failure::invalid(format!(
                "gains.hsu_pinv_rate = {other} (expected TASKSPACE_PINV_RATE_ANALYTIC = 0 or TASKSPACE_PINV_RATE_NUMERICAL = 1)"
            )))
        }
    };
    *regularization = Regularization::from(&c.regularization);
    Ok(())
}
