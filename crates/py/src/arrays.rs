//! Checked numpy inputs and outputs, and the loop that evaluates one Rust kernel on one sample or on a batch.
//!
//! Every array argument must be a float64 numpy array (any memory layout, native byte order). A joint-space
//! argument has shape `(n,)` for one sample or `(N, n)` for a batch of N; in one call all arguments are single
//! samples or all are batches of the same N. A wrong type, dtype or shape raises a `ValueError` that names the
//! function, the argument, what was expected and what was given.
//!
//! Single samples are copied (a few dozen numbers) and computed with the GIL held: their work is well under a
//! microsecond, about what releasing and retaking the GIL costs. Batches that are C-contiguous are read in place
//! through a read-only borrow and computed with the GIL released ([`Python::detach`]); from 4096 samples on, on
//! all cores, with the serial loop's results and errors. Every kernel runs inside [`crate::errors::guard`], so a
//! panic becomes a `RuntimeError` instead of unwinding into Python.

use std::os::raw::c_int;

use numpy::npyffi::NPY_TYPES;
use numpy::{
    IxDyn, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyFloat;
use taskspace_dynamics::{Data, Error, Model};

use crate::errors::{dynamics_error, guard};
use crate::model::PyModel;

/// The most array arguments one kernel takes (`aba(q, v, tau)` takes three).
const MAX_ARGS: usize = 4;

/// One array argument: its name in the Python signature, the object passed, and the length of one sample.
pub(crate) struct Arg<'a, 'py> {
    pub(crate) name: &'static str,
    pub(crate) obj: &'a Bound<'py, PyAny>,
    pub(crate) len: usize,
}

impl<'a, 'py> Arg<'a, 'py> {
    pub(crate) fn new(name: &'static str, obj: &'a Bound<'py, PyAny>, len: usize) -> Self {
        Arg { name, obj, len }
    }
}

/// The numbers of one argument: copied, or borrowed in place from a C-contiguous array.
enum Values<'py> {
    Owned(Vec<f64>),
    Borrowed(PyReadonlyArrayDyn<'py, f64>),
}

impl Values<'_> {
    fn as_slice(&self) -> &[f64] {
        match self {
            Values::Owned(v) => v,
            // `borrowed` only ever holds C-contiguous arrays, for which `as_slice` cannot fail.
            Values::Borrowed(a) => a.as_slice().unwrap_or(&[]),
        }
    }
}

/// The Python type name of `obj`, for error messages.
fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "an unknown type".to_string())
}

/// `(7,)`, `(N, 7)`, `(2, 7)`.
pub(crate) fn shape_text(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// `obj` as a float64 numpy array, or a `ValueError` saying what was expected (`expected` is a shape text).
pub(crate) fn float64_array<'a, 'py>(
    func: &str,
    name: &str,
    obj: &'a Bound<'py, PyAny>,
    expected: &dyn std::fmt::Display,
) -> PyResult<&'a Bound<'py, PyArrayDyn<f64>>> {
    let Ok(array) = obj.cast::<PyUntypedArray>() else {
        return Err(PyValueError::new_err(format!(
            "{func}: {name} must be a float64 numpy array of shape {expected}, got an object of type '{}' \
             (convert it with np.asarray({name}, dtype=np.float64))",
            type_name(obj)
        )));
    };
    let dtype = array.dtype();
    let is_f64 = dtype.num() == NPY_TYPES::NPY_DOUBLE as c_int && dtype.is_native_byteorder() != Some(false);
    if !is_f64 {
        let dtype_text = dtype.str().map(|s| s.to_string()).unwrap_or_else(|_| "unknown".to_string());
        return Err(PyValueError::new_err(format!(
            "{func}: {name} must have dtype float64 (native byte order), got dtype {dtype_text} with shape {} \
             (convert it with {name}.astype(np.float64))",
            shape_text(array.shape())
        )));
    }
    // SAFETY: the dtype was checked just above: the array holds native-order f64.
    Ok(unsafe { obj.cast_unchecked::<PyArrayDyn<f64>>() })
}

/// A fixed-size float64 vector argument that is not batched (e.g. a point offset), copied.
pub(crate) fn fixed_vector(func: &str, name: &str, obj: &Bound<'_, PyAny>, len: usize) -> PyResult<Vec<f64>> {
    fixed_array(func, name, obj, &[len])
}

/// A float64 array argument of exactly `shape`, copied in row-major order.
pub(crate) fn fixed_array(func: &str, name: &str, obj: &Bound<'_, PyAny>, shape: &[usize]) -> PyResult<Vec<f64>> {
    let expected = shape_text(shape);
    let array = float64_array(func, name, obj, &expected)?;
    if array.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "{func}: {name} must have shape {expected}, got shape {}",
            shape_text(array.shape())
        )));
    }
    Ok(copy_values(array))
}

/// The values of `array` in C (row-major) order, whatever its strides.
fn copy_values(array: &Bound<'_, PyArrayDyn<f64>>) -> Vec<f64> {
    let mut v = Vec::with_capacity(array.len());
    append_values(array, &mut v);
    v
}

/// Appends the values of `array` to `out` in C (row-major) order, whatever its strides.
fn append_values(array: &Bound<'_, PyArrayDyn<f64>>, out: &mut Vec<f64>) {
    // SAFETY: the GIL is held and the copy is made before anything else can run; no Rust reference into the
    // array outlives this function. `as_slice` also accepts Fortran order, whose memory order is not the logical
    // (row-major) one, hence the C-contiguity test.
    unsafe {
        match array.as_slice() {
            Ok(s) if array.is_c_contiguous() => out.extend_from_slice(s),
            _ => out.extend(array.as_array().iter().copied()),
        }
    }
}

/// `(7,) or (N, 7)`.
fn joint_shape_text(len: usize) -> String {
    format!("({len},) or (N, {len})")
}

/// Checks the type, dtype and shape of every argument. Returns the arrays and `None` for single samples,
/// `Some(N)` for batches of N. Nothing is formatted unless there is an error: this runs on every call.
fn check_args<'a, 'py>(
    func: &str,
    args: &[Arg<'a, 'py>],
) -> PyResult<([Option<&'a Bound<'py, PyArrayDyn<f64>>>; MAX_ARGS], Option<usize>)> {
    if args.len() > MAX_ARGS {
        return Err(PyValueError::new_err(format!("{func}: more than {MAX_ARGS} array arguments")));
    }
    let mut arrays = [None; MAX_ARGS];
    let mut batch = None;
    for (i, arg) in args.iter().enumerate() {
        let array = float64_array(func, arg.name, arg.obj, &LazyShape(arg.len))?;
        let shape = array.shape();
        let this = match *shape {
            [l] if l == arg.len => None,
            [rows, l] if l == arg.len => Some(rows),
            _ => {
                return Err(PyValueError::new_err(format!(
                    "{func}: {} must have shape {}, got shape {}",
                    arg.name,
                    joint_shape_text(arg.len),
                    shape_text(shape)
                )))
            }
        };
        if i == 0 {
            batch = this;
        } else if this != batch {
            let want = match batch {
                None => shape_text(&[arg.len]),
                Some(rows) => shape_text(&[rows, arg.len]),
            };
            return Err(PyValueError::new_err(format!(
                "{func}: {} must have shape {want} like {} (all arguments one sample, or all batches of the \
                 same N), got shape {}",
                arg.name,
                args[0].name,
                shape_text(shape)
            )));
        }
        arrays[i] = Some(array);
    }
    Ok((arrays, batch))
}

/// A shape text formatted only when an error message needs it.
pub(crate) struct LazyShape(pub(crate) usize);

impl std::fmt::Display for LazyShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", joint_shape_text(self.0))
    }
}

/// `func`, or `func, sample k` in a batch.
fn context(func: &str, batch: Option<usize>, k: usize) -> String {
    match batch {
        None => func.to_string(),
        Some(_) => format!("{func}, sample {k}"),
    }
}

/// Batches of at least twice this many samples run on all cores (rayon's pool), in chunks of this many, each chunk
/// with a `Data` of its own: the allocation is one `Data` per chunk, and the results are those of the serial
/// loop bit for bit (every sample is computed by the same code from the same inputs).
const PARALLEL_CHUNK: usize = 2048;

/// Runs `kernel` on `count` samples (a batch with the GIL released): sample k of argument i is
/// `inputs[i][k * lens[i]..(k + 1) * lens[i]]` and writes `out[k * per_sample..(k + 1) * per_sample]`. A failing
/// sample is reported as the first failing sample in order, whether the batch ran serially or in parallel.
#[allow(clippy::too_many_arguments)]
fn run_kernel<K>(
    py: Python<'_>,
    model: &PyModel,
    func: &'static str,
    batch: Option<usize>,
    inputs: &[&[f64]],
    lens: &[usize],
    out: &mut [f64],
    per_sample: usize,
    kernel: &K,
) -> PyResult<()>
where
    K: Fn(&Model, &mut Data, &[&[f64]], &mut [f64]) -> Result<(), Error> + Sync,
{
    let count = batch.unwrap_or(1);
    // Samples first..first + samples into `out` (their rows only), with `data`.
    let run = |data: &mut Data, first: usize, samples: usize, out: &mut [f64]| -> Result<(), (usize, Error)> {
        let mut views: [&[f64]; MAX_ARGS] = [&[]; MAX_ARGS];
        for j in 0..samples {
            let k = first + j;
            for (i, s) in inputs.iter().enumerate() {
                views[i] = &s[k * lens[i]..(k + 1) * lens[i]];
            }
            let out_k = &mut out[j * per_sample..(j + 1) * per_sample];
            kernel(&model.model, data, &views[..inputs.len()], out_k).map_err(|e| (k, e))?;
        }
        Ok(())
    };
    let parallel = count >= 2 * PARALLEL_CHUNK && per_sample > 0 && rayon::current_num_threads() > 1;
    let mut work = || {
        guard(func, || {
            if parallel {
                use rayon::prelude::*;
                let chunks: Vec<Result<(), (usize, Error)>> = out
                    .par_chunks_mut(PARALLEL_CHUNK * per_sample)
                    .enumerate()
                    .map(|(c, out_c)| run(&mut Data::new(&model.model), c * PARALLEL_CHUNK, out_c.len() / per_sample, out_c))
                    .collect();
                // In chunk order: the first error is that of the first failing sample, as in the serial loop.
                chunks.into_iter().collect::<Result<(), _>>()
            } else {
                model.with_data(|data| run(data, 0, count, out))
            }
        })
    };
    // A batch runs with the GIL released; one sample (well under a microsecond of work) keeps it, since releasing
    // and taking it back would cost about as much as the work.
    let result = if batch.is_some() { py.detach(work) } else { work() };
    match result {
        Err(panic) => Err(panic.into()),
        Ok(Err((k, e))) => Err(dynamics_error(&context(func, batch, k), &e)),
        Ok(Ok(())) => Ok(()),
    }
}

/// Evaluates `kernel` on every sample of `args` (a batch with the GIL released), each sample writing `out_shape`
/// numbers (row-major). Returns an array of shape `out_shape` for one sample (a float if `out_shape` is empty),
/// or `(N, *out_shape)` for a batch.
pub(crate) fn evaluate<'py, K>(
    py: Python<'py>,
    model: &PyModel,
    func: &'static str,
    args: &[Arg<'_, 'py>],
    out_shape: &[usize],
    kernel: K,
) -> PyResult<Bound<'py, PyAny>>
where
    K: Fn(&Model, &mut Data, &[&[f64]], &mut [f64]) -> Result<(), Error> + Sync,
{
    let (arrays, batch) = check_args(func, args)?;
    let arrays = &arrays[..args.len()];
    let mut lens = [0usize; MAX_ARGS];
    for (l, a) in lens.iter_mut().zip(args) {
        *l = a.len;
    }
    let lens = &lens[..args.len()];
    let per_sample: usize = out_shape.iter().product();

    // The output: a fresh C-order array, or a float for a scalar result of one sample.
    let mut scalar = [0.0f64];
    let out_array = if out_shape.is_empty() && batch.is_none() {
        None
    } else {
        let mut shape = [0usize; 8];
        let rank = out_shape.len() + usize::from(batch.is_some());
        if rank > shape.len() {
            return Err(PyValueError::new_err(format!("{func}: output rank {rank} is too large")));
        }
        let offset = match batch {
            Some(rows) => {
                shape[0] = rows;
                1
            }
            None => 0,
        };
        shape[offset..rank].copy_from_slice(out_shape);
        Some(PyArrayDyn::<f64>::zeros(py, IxDyn(&shape[..rank]), false))
    };
    let out: &mut [f64] = match &out_array {
        // SAFETY: the array was created just above and Python has not seen it: this is the only reference.
        Some(a) => unsafe { a.as_slice_mut() }
            .map_err(|e| PyValueError::new_err(format!("{func}: cannot write the output array: {e}")))?,
        None => &mut scalar,
    };

    match batch {
        None => {
            // One sample: copy the few inputs (one allocation) into the contiguous row-major layout the kernel reads.
            let total: usize = lens.iter().sum();
            let mut flat = Vec::with_capacity(total);
            for a in arrays.iter().flatten() {
                append_values(a, &mut flat);
            }
            let mut inputs: [&[f64]; MAX_ARGS] = [&[]; MAX_ARGS];
            let mut start = 0;
            for (slot, &l) in inputs.iter_mut().zip(lens) {
                *slot = &flat[start..start + l];
                start += l;
            }
            run_kernel(py, model, func, batch, &inputs[..args.len()], lens, out, per_sample, &kernel)?;
        }
        Some(_) => {
            // A batch: read C-contiguous arrays in place through a read-only borrow, copy the others.
            let values: Vec<Values<'py>> = arrays
                .iter()
                .flatten()
                .map(|a| match a.is_c_contiguous().then(|| a.try_readonly()) {
                    Some(Ok(ro)) => Values::Borrowed(ro),
                    _ => Values::Owned(copy_values(a)),
                })
                .collect();
            let inputs: Vec<&[f64]> = values.iter().map(Values::as_slice).collect();
            run_kernel(py, model, func, batch, &inputs, lens, out, per_sample, &kernel)?;
        }
    }
    match out_array {
        Some(a) => Ok(a.into_any()),
        None => Ok(PyFloat::new(py, scalar[0]).into_any()),
    }
}

/// Writes a matrix row-major into `out` (nalgebra stores column-major).
#[inline]
pub(crate) fn write_matrix(m: &nalgebra::DMatrix<f64>, out: &mut [f64]) {
    let cols = m.ncols();
    for (j, col) in m.column_iter().enumerate() {
        for (i, x) in col.iter().enumerate() {
            out[i * cols + j] = *x;
        }
    }
}

/// Writes a placement as a 4 x 4 homogeneous matrix `[[R, p], [0, 1]]`, row-major.
#[inline]
pub(crate) fn write_transform(t: &taskspace_dynamics::Transform, out: &mut [f64]) {
    for i in 0..3 {
        for j in 0..3 {
            out[i * 4 + j] = t.rot[(i, j)];
        }
        out[i * 4 + 3] = t.trans[i];
    }
    out[12] = 0.0;
    out[13] = 0.0;
    out[14] = 0.0;
    out[15] = 1.0;
}
