//! Evaluation of an estimate: held-out torque prediction, parameter errors against the truth, physical
//! consistency of each body, and the smallest eigenvalue of `M(q)` along the figure-8.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use taskspace_controllers::Law;
use taskspace_dynamics::{crba, regressor_with_friction, Data, Model};

use super::consistent::pseudo_inertia_min_eigenvalue;
use super::data::Dataset;
use super::least_squares::BaseParameters;
use super::{identify, true_parameters, IdentificationConfig};
use crate::condition::Condition;
use crate::error::SimError;
use crate::experiment::{run_experiment, ExperimentConfig};
use crate::robot::Robot;
use crate::trajectory::TrajectoryConfig;

/// How good one estimate is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Which estimate (`nominal`, `least-squares`, `consistent`).
    pub name: String,
    /// RMS of `τ_measured - Y π` on the held-out data, all joints (N m).
    pub torque_rms: f64,
    /// The same per joint (N m).
    pub torque_rms_per_joint: Vec<f64>,
    /// `‖π_b - π_b,true‖ / ‖π_b,true‖` over the base parameters (the identifiable part).
    pub base_parameter_error: f64,
    /// `‖π - π_true‖ / ‖π_true‖` over all `10 n` inertial parameters (includes the unidentifiable part).
    pub inertial_parameter_error: f64,
    /// Per body, the smallest eigenvalue of the pseudo-inertia (negative: physically inconsistent).
    pub pseudo_inertia_min_eigenvalues: Vec<f64>,
    /// Smallest eigenvalue of `M(q)` over the figure-8 configurations.
    pub mass_matrix_min_eigenvalue: f64,
    /// Fraction of the figure-8 configurations where `M(q)` is not positive definite.
    pub non_positive_definite_fraction: f64,
}

impl Evaluation {
    /// Bodies whose pseudo-inertia is not positive semidefinite (up to a relative 1e-12).
    pub fn inconsistent_bodies(&self) -> usize {
        self.pseudo_inertia_min_eigenvalues.iter().filter(|&&e| e < -1e-12).count()
    }
}

/// An identification and the evaluation of its estimates: what `examples/identify.rs` prints and the report
/// tabulates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The configuration that produced it.
    pub config: IdentificationConfig,
    /// Number of base parameters.
    pub base_parameters: usize,
    /// Number of parameters in all (`12 n`).
    pub parameters: usize,
    /// Condition number of the training excitation.
    pub condition_number: f64,
    /// Condition number of the held-out (validation) excitation.
    pub validation_condition_number: f64,
    /// Condition number of every excitation candidate.
    pub candidate_condition_numbers: Vec<f64>,
    /// Samples of training data.
    pub training_samples: usize,
    /// Samples of held-out data.
    pub held_out_samples: usize,
    /// Period of the figure-8 along which `M(q)` is checked (s).
    pub figure8_period: f64,
    /// The truth, the nominal (prior) model, least squares and the consistent estimate, in that order.
    pub evaluations: Vec<Evaluation>,
    /// [`Evaluation::inconsistent_bodies`] of each evaluation, in the same order.
    pub inconsistent_bodies: Vec<usize>,
}

/// Runs [`identify`] on `robot` and evaluates the truth and the three estimates, checking `M(q)` along the
/// figure-8 at `figure8_period` s per cycle.
pub fn summarize(robot: &Robot, config: &IdentificationConfig, figure8_period: f64) -> Result<Summary, SimError> {
    let truth = &robot.model;
    let id = identify(truth, config)?;
    let figure8 = figure8_configurations(robot, figure8_period)?;
    let truth_parameters = true_parameters(truth, config.data.plant.friction_scale);
    let mut evaluations =
        vec![evaluate("truth", truth, &id.base, &truth_parameters, &truth_parameters, truth, &id.held_out, &figure8)?];
    for (name, estimate) in [("nominal", &id.nominal), ("least-squares", &id.least_squares), ("consistent", &id.consistent)] {
        evaluations.push(evaluate(name, truth, &id.base, &truth_parameters, &estimate.parameters, &estimate.model, &id.held_out, &figure8)?);
    }
    Ok(Summary {
        config: config.clone(),
        base_parameters: id.base.rank(),
        parameters: id.base.columns,
        condition_number: id.excitation.condition_number,
        validation_condition_number: id.excitation.validation_condition_number,
        candidate_condition_numbers: id.excitation.candidate_condition_numbers.clone(),
        training_samples: id.training.len(),
        held_out_samples: id.held_out.len(),
        figure8_period,
        inconsistent_bodies: evaluations.iter().map(Evaluation::inconsistent_bodies).collect(),
        evaluations,
    })
}

/// Joint configurations along the figure-8 (one every 10 control steps), tracked by Khatib's law with the exact
/// model in the `ideal` condition at `period` s per cycle.
pub fn figure8_configurations(robot: &Robot, period: f64) -> Result<Vec<Vec<f64>>, SimError> {
    let config = ExperimentConfig {
        seed: 0,
        ..ExperimentConfig::new(robot, Law::Khatib, TrajectoryConfig::figure8(period), Condition::ideal())?
    };
    let run = run_experiment(robot, &config, None)?;
    let n = robot.model.nv();
    Ok(run.series.q.chunks(n).step_by(10).map(|q| q.to_vec()).collect())
}

/// Evaluates the full parameter vector `estimate` (and the model built from it) against `truth` (full vector).
pub fn evaluate(
    name: &str,
    structure: &Model,
    base: &BaseParameters,
    truth: &[f64],
    estimate: &[f64],
    model: &Model,
    held_out: &Dataset,
    configurations: &[Vec<f64>],
) -> Result<Evaluation, SimError> {
    let n = structure.nv();
    let pi = DVector::from_column_slice(estimate);
    let mut y = DMatrix::zeros(n, 12 * n);
    let mut work = Data::new(structure);
    let mut sq = vec![0.0; n];
    for k in 0..held_out.len() {
        let (q, v, a, tau) = held_out.sample(k);
        regressor_with_friction(structure, &mut work, q, v, a, held_out.coulomb_width, &mut y)?;
        let predicted = &y * &pi;
        for i in 0..n {
            sq[i] += (tau[i] - predicted[i]).powi(2);
        }
    }
    let samples = held_out.len().max(1) as f64;
    let torque_rms_per_joint: Vec<f64> = sq.iter().map(|s| (s / samples).sqrt()).collect();
    let torque_rms = (sq.iter().sum::<f64>() / (samples * n as f64)).sqrt();
    let (bt, be) = (base.base_of(truth), base.base_of(estimate));
    let base_parameter_error = (&be - &bt).norm() / bt.norm();
    let inertial = 10 * n;
    let diff: f64 = (0..inertial).map(|k| (estimate[k] - truth[k]).powi(2)).sum::<f64>().sqrt();
    let inertial_parameter_error = diff / truth[..inertial].iter().map(|x| x * x).sum::<f64>().sqrt();
    let pseudo_inertia_min_eigenvalues = (0..n)
        .map(|b| pseudo_inertia_min_eigenvalue(&estimate[10 * b..10 * b + 10].try_into().unwrap_or([0.0; 10])))
        .collect();
    let mut data = Data::new(model);
    let (mut min_eig, mut bad) = (f64::INFINITY, 0usize);
    for q in configurations {
        let m = crba(model, &mut data, q)?.clone();
        let e = m.symmetric_eigenvalues().min();
        min_eig = min_eig.min(e);
        bad += usize::from(e <= 0.0);
    }
    Ok(Evaluation {
        name: name.to_string(),
        torque_rms,
        torque_rms_per_joint,
        base_parameter_error,
        inertial_parameter_error,
        pseudo_inertia_min_eigenvalues,
        mass_matrix_min_eigenvalue: min_eig,
        non_positive_definite_fraction: bad as f64 / configurations.len().max(1) as f64,
    })
}
