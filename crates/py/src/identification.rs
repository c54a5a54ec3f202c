//! The inertial-parameter estimators of `taskspace_sim::identification` on arrays of samples: ordinary least
//! squares on the base parameters and the physically consistent (log-Cholesky) estimate, fitted jointly with
//! each joint's viscous and Coulomb friction. The Python layer (`taskspace/inertia.py`) smooths a log into the
//! arrays, chooses the bootstrap blocks and turns the result into estimates with uncertainties.

use nalgebra::{DMatrix, DVector};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use taskspace_dynamics::{model_parameters, Model};
use taskspace_sim::identification::{
    consistent::prior_scales, consistent_estimate, consistent_estimate_from, least_squares, model_from_parameters, BaseParameters,
    ConsistentConfig, Dataset, NormalEquations,
};
use taskspace_sim::SimError;

use crate::arrays::{fixed_array, fixed_vector, float64_array, shape_text};
use crate::errors::{guard, TaskspaceError};
use crate::model::PyModel;
use crate::sim::sim_error;

const FUNC: &str = "identify_inertial_parameters";

/// Everything computed with the GIL released.
struct Fit {
    base: BaseParameters,
    least_squares: Result<Vec<f64>, SimError>,
    consistent: Vec<f64>,
    least_squares_replicates: Vec<f64>,
    consistent_replicates: Vec<f64>,
    gram: Vec<f64>,
}

/// An (N, n) float64 array argument, copied row-major, with every entry finite; the error names the array, the
/// sample and the joint.
fn samples(name: &str, obj: &Bound<'_, PyAny>, rows: usize, n: usize) -> PyResult<Vec<f64>> {
    let values = fixed_array(FUNC, name, obj, &[rows, n])?;
    if let Some(k) = values.iter().position(|x| !x.is_finite()) {
        return Err(TaskspaceError::new_err(format!(
            "{FUNC}: {name}[{}, {}] is not finite ({}): every sample must be finite",
            k / n,
            k % n,
            values[k]
        )));
    }
    Ok(values)
}

/// The normal equations of the samples of each block (`blocks[k]` is sample k's), over the full `12 n` columns.
fn block_normal_equations(model: &Model, data: &Dataset, blocks: &[usize], count: usize) -> Result<Vec<NormalEquations>, SimError> {
    let n = data.joints;
    let mut parts: Vec<Dataset> = (0..count).map(|_| Dataset { joints: n, coulomb_width: data.coulomb_width, ..Dataset::default() }).collect();
    for (k, &b) in blocks.iter().enumerate() {
        let (q, v, a, tau) = data.sample(k);
        let part = &mut parts[b];
        part.t.push(data.t[k]);
        part.q.extend_from_slice(q);
        part.v.extend_from_slice(v);
        part.a.extend_from_slice(a);
        part.tau.extend_from_slice(tau);
    }
    parts.iter().map(|part| NormalEquations::from_dataset(model, part)).collect()
}

/// `Σ_b w_b N_b`: the normal equations of a bootstrap replicate that draws block b `w_b` times.
fn weighted(parts: &[NormalEquations], weights: &[f64]) -> NormalEquations {
    let p = parts.first().map_or(0, |part| part.rhs.len());
    let mut sum = NormalEquations { gram: DMatrix::zeros(p, p), rhs: DVector::zeros(p), tau_squared: 0.0, rows: 0 };
    for (part, &w) in parts.iter().zip(weights) {
        if w != 0.0 {
            sum.gram += &part.gram * w;
            sum.rhs += &part.rhs * w;
            sum.tau_squared += part.tau_squared * w;
            sum.rows += (w.round() as usize) * part.rows;
        }
    }
    sum
}

#[allow(clippy::too_many_arguments)]
fn fit(
    model: &Model,
    data: &Dataset,
    blocks: &[usize],
    count: usize,
    draws: &[f64],
    prior: &[f64],
    config: &ConsistentConfig,
    seed: u64,
) -> Result<Fit, SimError> {
    let n = model.nv();
    let p = 12 * n;
    let base = BaseParameters::find(model, seed)?;
    let parts = block_normal_equations(model, data, blocks, count)?;
    let all = weighted(&parts, &vec![1.0; count]);
    let ls = least_squares(&all, &base, prior).map(|(_, full)| full);
    let consistent = consistent_estimate(&all, prior, n, config)?;
    let replicates = draws.len() / count.max(1);
    let (mut ls_replicates, mut consistent_replicates) = (Vec::with_capacity(replicates * p), Vec::with_capacity(replicates * p));
    for r in 0..replicates {
        let normal = weighted(&parts, &draws[r * count..(r + 1) * count]);
        match least_squares(&normal, &base, prior) {
            Ok((_, full)) => ls_replicates.extend(full),
            Err(_) => ls_replicates.extend(std::iter::repeat(f64::NAN).take(p)),
        }
        consistent_replicates.extend(consistent_estimate_from(&normal, prior, &consistent, n, config)?);
    }
    let mut gram = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..p {
            gram[i * p + j] = all.gram[(i, j)];
        }
    }
    Ok(Fit { base, least_squares: ls, consistent, least_squares_replicates: ls_replicates, consistent_replicates, gram })
}

/// A (rows, cols) numpy array of row-major `values`.
fn matrix<'py>(py: Python<'py>, values: &[f64], rows: usize, cols: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    Ok(PyArray1::from_slice(py, values).reshape([rows, cols])?)
}

/// The inertial parameters of `model`'s bodies, and each joint's friction, from samples `q`, `v`, `a` (the
/// joint accelerations) and `tau` (the torque the joints received), each (N, n) float64 and finite:
/// `tau = Y(q, v, a) π` with `π` ten parameters per body (`m, m c, Ī` about the joint frame's origin, the order
/// of `taskspace_dynamics::inertia_parameters`), then n viscous and n Coulomb coefficients (basis `tanh(v /
/// coulomb_width)`).
///
/// Returns a dict: `least_squares` (12 n,) ordinary least squares on the base parameters with the dependent
/// parameters taken from the prior (`None`, with the reason in `least_squares_error`, when the samples do not
/// excite every base parameter), its `least_squares_model`; `consistent` (12 n,) the log-Cholesky estimate, every
/// body physically consistent, with the prior `prior` (default the model's bodies and no friction) at relative
/// weight `prior_weight`, and its `consistent_model`; the base parameters (`base_independent`,
/// `base_dependent`, `base_combination` K with `W_2 = W_1 K`, from `seed`); `gram` WᵀW (12 n, 12 n); `prior`;
/// `scales` (12 n,) each parameter's natural size under the prior (per body `m`, `m ρ`, `m ρ²` with `ρ` the
/// prior body's radius of gyration; 1 for friction), the `1 / D` of the consistent estimator's prior.
/// With `blocks` (N,) (each sample's block, 0..B) and `draws` (R, B) (how often replicate r draws each block),
/// also `least_squares_replicates` and `consistent_replicates` (R, 12 n): both estimates on every bootstrap
/// replicate (a least-squares row of NaN where the replicate does not excite every base parameter). GIL released.
#[pyfunction]
#[pyo3(signature = (model, q, v, a, tau, *, coulomb_width = 0.05, prior = None, prior_weight = 1e-4, blocks = None, draws = None, seed = 0))]
#[allow(clippy::too_many_arguments)]
pub fn identify_inertial_parameters<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyModel>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    a: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
    coulomb_width: f64,
    prior: Option<&Bound<'py, PyAny>>,
    prior_weight: f64,
    blocks: Option<Vec<usize>>,
    draws: Option<&Bound<'py, PyAny>>,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let structure = &model.get().model;
    let n = structure.nv();
    let p = 12 * n;
    let shape = float64_array(FUNC, "q", q, &format!("(N, {n})"))?.shape().to_vec();
    let rows = match shape[..] {
        [rows, cols] if cols == n && rows > 0 => rows,
        _ => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "{FUNC}: q must have shape (N, {n}) with N >= 1 (one row per sample, one column per joint of '{}'), got shape {}",
                structure.name(),
                shape_text(&shape)
            )))
        }
    };
    if !(coulomb_width.is_finite() && coulomb_width >= 0.0) {
        return Err(TaskspaceError::new_err(format!("{FUNC}: coulomb_width must be finite and >= 0 (0: sign(v)), got {coulomb_width}")));
    }
    let data = Dataset {
        joints: n,
        t: (0..rows).map(|k| k as f64).collect(),
        q: samples("q", q, rows, n)?,
        v: samples("v", v, rows, n)?,
        a: samples("a", a, rows, n)?,
        tau: samples("tau", tau, rows, n)?,
        coulomb_width,
    };
    if !(prior_weight.is_finite() && prior_weight > 0.0) {
        return Err(TaskspaceError::new_err(format!("{FUNC}: prior_weight must be finite and positive, got {prior_weight}")));
    }
    let prior = match prior {
        Some(obj) => fixed_vector(FUNC, "prior", obj, p)?,
        None => {
            let mut nominal = model_parameters(structure);
            nominal.extend(std::iter::repeat(0.0).take(2 * n));
            nominal
        }
    };
    if let Some(k) = prior.iter().position(|x| !x.is_finite()) {
        return Err(TaskspaceError::new_err(format!("{FUNC}: prior[{k}] is not finite ({})", prior[k])));
    }
    let (blocks, count, draws) = match (blocks, draws) {
        (None, None) => (vec![0; rows], 1, Vec::new()),
        (Some(blocks), Some(draws)) => {
            if blocks.len() != rows {
                return Err(TaskspaceError::new_err(format!("{FUNC}: blocks must have one entry per sample ({rows}), got {}", blocks.len())));
            }
            let count = blocks.iter().max().map_or(0, |b| b + 1);
            let shape = float64_array(FUNC, "draws", draws, &format!("(R, {count})"))?.shape().to_vec();
            let replicates = match shape[..] {
                [r, b] if b == count => r,
                _ => {
                    return Err(pyo3::exceptions::PyValueError::new_err(format!(
                        "{FUNC}: draws must have shape (R, {count}) (one column per block of blocks), got shape {}",
                        shape_text(&shape)
                    )))
                }
            };
            let draws = fixed_array(FUNC, "draws", draws, &[replicates, count])?;
            if let Some(k) = draws.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(TaskspaceError::new_err(format!("{FUNC}: draws[{}, {}] must be a count >= 0, got {}", k / count, k % count, draws[k])));
            }
            (blocks, count, draws)
        }
        _ => return Err(TaskspaceError::new_err(format!("{FUNC}: blocks and draws go together (the bootstrap needs both)"))),
    };
    let config = ConsistentConfig { prior_weight, ..ConsistentConfig::default() };
    let result = py
        .detach(|| guard(FUNC, || fit(structure, &data, &blocks, count, &draws, &prior, &config, seed)))?
        .map_err(|e| sim_error(FUNC, &e))?;
    let identified = |parameters: &[f64], what: &str| -> PyResult<Bound<'py, PyModel>> {
        let m = model_from_parameters(structure, parameters).map_err(|e| sim_error(FUNC, &e))?;
        Bound::new(py, PyModel::derived(m, format!("the {what} model of '{}'", structure.name()))?)
    };
    let out = PyDict::new(py);
    match &result.least_squares {
        Ok(ls) => {
            out.set_item("least_squares", PyArray1::from_slice(py, ls))?;
            out.set_item("least_squares_model", identified(ls, "least-squares")?)?;
            out.set_item("least_squares_error", py.None())?;
        }
        Err(e) => {
            out.set_item("least_squares", py.None())?;
            out.set_item("least_squares_model", py.None())?;
            out.set_item("least_squares_error", e.to_string())?;
        }
    }
    out.set_item("consistent", PyArray1::from_slice(py, &result.consistent))?;
    out.set_item("consistent_model", identified(&result.consistent, "consistently identified")?)?;
    let (r, d) = (result.base.rank(), result.base.dependent.len());
    out.set_item("base_independent", result.base.independent.clone())?;
    out.set_item("base_dependent", result.base.dependent.clone())?;
    out.set_item("base_combination", matrix(py, &result.base.combination, r, d)?)?;
    out.set_item("gram", matrix(py, &result.gram, p, p)?)?;
    out.set_item("prior", PyArray1::from_slice(py, &prior))?;
    let scales: Vec<f64> = prior_scales(&prior, n).iter().map(|d| 1.0 / d).collect();
    out.set_item("scales", PyArray1::from_slice(py, &scales))?;
    if count > 0 && !draws.is_empty() {
        let replicates = draws.len() / count;
        out.set_item("least_squares_replicates", matrix(py, &result.least_squares_replicates, replicates, p)?)?;
        out.set_item("consistent_replicates", matrix(py, &result.consistent_replicates, replicates, p)?)?;
    }
    Ok(out)
}

/// `model` with the bodies of `parameters` (12 n: ten per body, then friction, which the model does not use),
/// e.g. a stored estimate of [`identify_inertial_parameters`]: a computed model (no URDF text). A body that is
/// not physically consistent goes in unchecked (a least-squares estimate may have one).
#[pyfunction]
pub fn model_with_inertial_parameters<'py>(py: Python<'py>, model: &Bound<'py, PyModel>, parameters: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyModel>> {
    const WHAT: &str = "model_with_inertial_parameters";
    let structure = &model.get().model;
    let values = fixed_vector(WHAT, "parameters", parameters, 12 * structure.nv())?;
    let m = model_from_parameters(structure, &values).map_err(|e| sim_error(WHAT, &e))?;
    Bound::new(py, PyModel::derived(m, format!("a model of '{}' with given inertial parameters", structure.name()))?)
}

/// Registers the functions of this module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(identify_inertial_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(model_with_inertial_parameters, m)?)?;
    Ok(())
}
