//! Inertial parameter identification from simulated noisy data: the paper's Section IV
//! (`shared/notes/identification.md`).
//!
//! The pipeline of [`identify`], deterministic given the seed ([`identified_model`] caches its result, [`cache`]):
//!
//! | stage | module | what |
//! |---|---|---|
//! | nominal model | [`crate::perturb_model`] | the lab's prior ("CAD") model: the truth with `nominal_error` inertial errors |
//! | base parameters | [`least_squares::BaseParameters`] | QR with column pivoting of the noise-free regressor at random states |
//! | excitation | [`excitation`] | Fourier-series trajectories in the limits, the best conditioned of `candidates` |
//! | data | [`data`] | the hydraulic plant tracking it, noisy sensors and torques, zero-phase filtering, `q̈` by differences |
//! | least squares | [`least_squares`] | OLS on the base parameters, mapped to a full set with the nominal dependent part |
//! | consistent | [`consistent`] | log-Cholesky per body, Levenberg-Marquardt, small prior towards the nominal model |
//! | evaluation | [`evaluation`] | held-out torque error, parameter errors, pseudo-inertias, `M(q)` along the figure-8 |
//!
//! The full parameter vector has `12 n` entries: ten per body ([`taskspace_dynamics::inertia_parameters`]),
//! then `n` viscous and `n` Coulomb friction coefficients. Models built from it keep the truth's kinematics;
//! the identified friction is reported, not put into the model (the controllers use none).

pub mod cache;
pub mod consistent;
pub mod data;
pub mod evaluation;
pub mod excitation;
pub mod least_squares;

use serde::{Deserialize, Serialize};
use taskspace_dynamics::{inertia_from_parameters, model_parameters, Model};

use crate::error::SimError;
use crate::model_error::perturb_model;
pub use consistent::{consistent_estimate, consistent_estimate_from, ConsistentConfig};
pub use data::{collect, DataConfig, Dataset};
pub use evaluation::{evaluate, figure8_configurations, summarize, Evaluation, Summary};
pub use excitation::{design_excitation, design_excitation_of, Excitation, ExcitationConfig, ExcitedJoints, FourierTrajectory};
pub use least_squares::{least_squares, BaseParameters, NormalEquations};

/// Which estimate a controller gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Estimator {
    /// Ordinary least squares on the base parameters (possibly physically inconsistent).
    LeastSquares,
    /// The log-Cholesky estimate (every body consistent).
    Consistent,
}

/// Everything that defines an identification. Every field has a default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IdentificationConfig {
    /// Relative inertial error of the nominal (prior) model, default 0.2 (see [`crate::perturb_model`]).
    pub nominal_error: f64,
    /// The excitation.
    pub excitation: ExcitationConfig,
    /// Data collection and processing (noise levels, duration, plant).
    pub data: DataConfig,
    /// The consistent estimator.
    pub consistent: ConsistentConfig,
    /// Seed of the nominal model, the candidates and the noise, default 1.
    pub seed: u64,
}

impl Default for IdentificationConfig {
    fn default() -> Self {
        IdentificationConfig {
            nominal_error: 0.2,
            excitation: ExcitationConfig::default(),
            data: DataConfig::default(),
            consistent: ConsistentConfig::default(),
            seed: 1,
        }
    }
}

impl IdentificationConfig {
    /// Checks every part.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(0.0..1.0).contains(&self.nominal_error) {
            return Err(SimError::InvalidConfig(format!("nominal_error must be in [0, 1), got {}", self.nominal_error)));
        }
        self.excitation.validate()?;
        self.data.validate()
    }
}

/// One estimate: its full parameter vector and the model built from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// `12 n` parameters (10 per body, then viscous, then Coulomb friction).
    pub parameters: Vec<f64>,
    /// The truth's kinematics with these inertias (built without the consistency check if needed).
    pub model: Model,
}

/// What [`identify`] produced.
#[derive(Clone, Debug)]
pub struct Identification {
    /// The prior model.
    pub nominal: Estimate,
    /// The base parameters.
    pub base: BaseParameters,
    /// The excitation (training and held-out trajectories, condition numbers).
    pub excitation: Excitation,
    /// Training data.
    pub training: Dataset,
    /// Held-out data (the runner-up trajectory, other noise).
    pub held_out: Dataset,
    /// Least squares.
    pub least_squares: Estimate,
    /// Log-Cholesky.
    pub consistent: Estimate,
}

impl Identification {
    /// The estimate of `estimator`.
    pub fn estimate(&self, estimator: Estimator) -> &Estimate {
        match estimator {
            Estimator::LeastSquares => &self.least_squares,
            Estimator::Consistent => &self.consistent,
        }
    }
}

/// The truth's full parameter vector (friction scaled as the plant scales it).
pub fn true_parameters(truth: &Model, friction_scale: f64) -> Vec<f64> {
    let mut p = model_parameters(truth);
    p.extend(truth.joints().iter().map(|j| j.damping * friction_scale));
    p.extend(truth.joints().iter().map(|j| j.friction * friction_scale));
    p
}

/// `structure` with the inertias of `parameters`, through [`Model::with_body_inertia`]; a body that fails the
/// consistency check goes in with [`Model::with_body_inertia_unchecked`] (least squares may give one).
pub fn model_from_parameters(structure: &Model, parameters: &[f64]) -> Result<Model, SimError> {
    let mut model = structure.clone();
    for b in 0..structure.nv() {
        let p: [f64; 10] = parameters[10 * b..10 * b + 10]
            .try_into()
            .map_err(|_| SimError::DimensionMismatch { what: "parameters", expected: 12 * structure.nv(), got: parameters.len() })?;
        let inertia = inertia_from_parameters(&p);
        model = match model.clone().with_body_inertia(b, inertia) {
            Ok(m) => m,
            Err(_) => model.with_body_inertia_unchecked(b, inertia)?,
        };
    }
    Ok(model)
}

/// Runs the whole pipeline on the plant of `truth`.
pub fn identify(truth: &Model, config: &IdentificationConfig) -> Result<Identification, SimError> {
    config.validate()?;
    let n = truth.nv();
    let seed = config.seed;
    let nominal_model = perturb_model(truth, config.nominal_error, seed)?;
    // The prior knows no friction.
    let mut nominal_parameters = model_parameters(&nominal_model);
    nominal_parameters.extend(std::iter::repeat(0.0).take(2 * n));
    let base = BaseParameters::find(truth, seed)?;
    let excitation = design_excitation(&nominal_model, &base, &config.excitation, config.data.plant.coulomb_smoothing, seed)?;
    let training = collect(truth, &nominal_model, &excitation.trajectory, &config.data, seed)?;
    let held_out = collect(truth, &nominal_model, &excitation.validation, &config.data, seed.wrapping_add(1))?;
    let normal = NormalEquations::from_dataset(truth, &training)?;
    let (_, ls) = least_squares(&normal, &base, &nominal_parameters)?;
    let consistent = consistent_estimate(&normal, &nominal_parameters, n, &config.consistent)?;
    Ok(Identification {
        nominal: Estimate { model: nominal_model, parameters: nominal_parameters },
        base,
        excitation,
        training,
        held_out,
        least_squares: Estimate { model: model_from_parameters(truth, &ls)?, parameters: ls },
        consistent: Estimate { model: model_from_parameters(truth, &consistent)?, parameters: consistent },
    })
}

/// The controller model of the `identified` conditions: the estimate of `estimator` from [`identify`], identified
/// once per (configuration, robot) and then taken from the cache ([`cache`]: in memory, and on disk with
/// `TASKSPACE_IDENTIFICATION_CACHE=DIR`).
pub fn identified_model(truth: &Model, estimator: Estimator, config: &IdentificationConfig) -> Result<Model, SimError> {
    cache::cached_identified_model(truth, estimator, config)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::condition::{Condition, ControllerModel};
    use crate::robot::Robot;
    use nalgebra::DVector;

    /// A shorter identification for tests (10 s of data, 4 candidates).
    fn quick() -> IdentificationConfig {
        let mut c = IdentificationConfig::default();
        c.data.duration = 10.0;
        c.excitation.candidates = 4;
        c
    }

    #[test]
    fn pipeline_is_deterministic_and_the_consistent_estimate_is_consistent() {
        let robot = Robot::default_arm();
        let truth = &robot.model;
        let config = quick();
        let id = identify(truth, &config).unwrap();
        assert!(id.excitation.condition_number <= id.excitation.validation_condition_number);
        assert!(id.excitation.candidate_condition_numbers.iter().all(|&c| c >= id.excitation.condition_number));
        let figure8 = figure8_configurations(&robot, 2.0).unwrap();
        let truth_p = true_parameters(truth, config.data.plant.friction_scale);
        let eval = |e: &Estimate| evaluate("", truth, &id.base, &truth_p, &e.parameters, &e.model, &id.held_out, &figure8).unwrap();
        let (ls, cons, nominal, exact) = (
            eval(&id.least_squares),
            eval(&id.consistent),
            eval(&id.nominal),
            evaluate("", truth, &id.base, &truth_p, &truth_p, truth, &id.held_out, &figure8).unwrap(),
        );
        // Both estimates predict held-out torques far better than the prior, close to the noise floor.
        for e in [&ls, &cons] {
            assert!(e.torque_rms < 0.5 * nominal.torque_rms, "{} vs nominal {}", e.torque_rms, nominal.torque_rms);
            assert!(e.torque_rms < 3.0 * exact.torque_rms, "{} vs truth {}", e.torque_rms, exact.torque_rms);
        }
        assert_eq!(cons.inconsistent_bodies(), 0);
        assert!(cons.mass_matrix_min_eigenvalue > 0.0);
        // The consistent model passes the model's own consistency check.
        for (b, j) in id.consistent.model.joints().iter().enumerate() {
            assert!(truth.clone().with_body_inertia(b, j.inertia).is_ok());
        }
        // Same seed, same estimates.
        let again = identify(truth, &config).unwrap();
        assert_eq!(again.least_squares.parameters, id.least_squares.parameters);
        assert_eq!(again.consistent.parameters, id.consistent.parameters);
    }

    #[test]
    fn the_summary_evaluates_truth_nominal_least_squares_and_consistent() {
        let robot = Robot::default_arm();
        let config = quick();
        let s = summarize(&robot, &config, 4.0).unwrap();
        let names: Vec<&str> = s.evaluations.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["truth", "nominal", "least-squares", "consistent"]);
        assert_eq!(s.inconsistent_bodies.len(), 4);
        assert_eq!((s.inconsistent_bodies[0], s.inconsistent_bodies[3]), (0, 0));
        assert_eq!(s.evaluations[0].base_parameter_error, 0.0);
        assert_eq!(s.parameters, 12 * robot.model.nv());
        assert!(s.training_samples > 0 && s.held_out_samples > 0);
        assert_eq!(s.candidate_condition_numbers.len(), config.excitation.candidates);
        // The truth explains the held-out torques better than the prior does.
        assert!(s.evaluations[0].torque_rms < s.evaluations[1].torque_rms);
    }

    #[test]
    fn least_squares_recovers_the_base_parameters_from_clean_data() {
        // No noise and no friction: only filtering and differentiation errors remain (measured: 4.4 %).
        let truth = Robot::default_arm().model;
        let mut config = quick();
        config.data.q_noise_std = 0.0;
        config.data.v_noise_std = 0.0;
        config.data.torque_noise_std = 0.0;
        config.data.plant.friction_scale = 0.0;
        let id = identify(&truth, &config).unwrap();
        let truth_p = true_parameters(&truth, 0.0);
        let (bt, be) = (id.base.base_of(&truth_p), id.base.base_of(&id.least_squares.parameters));
        let err = (&be - &bt).norm() / bt.norm();
        eprintln!("relative base parameter error without friction: {err:.4}");
        assert!(err < 0.1, "relative base parameter error {err}");
    }

    /// Least squares on clean data from `truth` with its URDF friction on: the relative error of the base
    /// parameters and of the Coulomb coefficients together.
    fn friction_recovery(truth: &Model) -> (f64, f64) {
        let mut config = quick();
        config.data.q_noise_std = 0.0;
        config.data.v_noise_std = 0.0;
        config.data.torque_noise_std = 0.0;
        assert!(config.data.plant.friction_scale > 0.0 && truth.joints().iter().any(|j| j.friction > 0.0));
        let id = identify(truth, &config).unwrap();
        let truth_p = true_parameters(truth, config.data.plant.friction_scale);
        let (bt, be) = (id.base.base_of(&truth_p), id.base.base_of(&id.least_squares.parameters));
        let n = truth.nv();
        let coulomb = |p: &[f64]| DVector::from_column_slice(&p[11 * n..12 * n]);
        let (f, f_hat) = (coulomb(&truth_p), coulomb(&id.least_squares.parameters));
        ((&be - &bt).norm() / bt.norm(), (&f_hat - &f).norm() / f.norm())
    }

    #[test]
    fn least_squares_recovers_the_base_parameters_with_the_plants_friction() {
        // No noise, the URDF's friction on: the regressor's Coulomb basis is the plant's tanh(q̇ / v_s), so the
        // friction adds no misfit. Measured: 4.0 % base-parameter error, 4.2 % on the Coulomb coefficients (checked
        // together: the wrist's small ones are the least excited); with a sign(q̇) basis 20 % and 31 %.
        let (err, coulomb) = friction_recovery(&Robot::default_arm().model);
        eprintln!("default arm: relative base parameter error with friction {err:.4}, Coulomb {coulomb:.4}");
        assert!(err < 0.06, "relative base parameter error {err}");
        assert!(coulomb < 0.06, "relative Coulomb error {coulomb}");
    }

    #[test]
    fn least_squares_recovers_the_panda_with_coulomb_friction() {
        // The Panda's URDF has no Coulomb friction (`friction="0.0"`, viscous 0.003 N m s/rad): the same recovery
        // with 1 N m on joints 1-4 and 0.4 N m on the wrist written into it, a non-default arm with friction on.
        // Measured: 0.63 % and 0.88 %; with a sign(q̇) basis 17 % and 26 %.
        let text = Robot::bundled("panda").unwrap().urdf_text().to_string();
        let pieces: Vec<&str> = text.split("friction=\"0.0\"").collect();
        assert_eq!(pieces.len(), 8, "one friction attribute per joint");
        let mut urdf = pieces[0].to_string();
        for (piece, f) in pieces[1..].iter().zip([1.0, 1.0, 1.0, 1.0, 0.4, 0.4, 0.4]) {
            urdf.push_str(&format!("friction=\"{f}\"{piece}"));
        }
        let truth = Model::from_urdf_str(&urdf).unwrap();
        let (err, coulomb) = friction_recovery(&truth);
        eprintln!("panda: relative base parameter error with friction {err:.4}, Coulomb {coulomb:.4}");
        assert!(err < 0.02, "relative base parameter error {err}");
        assert!(coulomb < 0.03, "relative Coulomb error {coulomb}");
    }

    #[test]
    fn identified_presets_are_hydraulic_with_an_identified_model_and_serialise() {
        for (name, estimator) in [("identified-ls", Estimator::LeastSquares), ("identified-consistent", Estimator::Consistent)] {
            assert!(Condition::PRESETS.contains(&name));
            let c = Condition::preset(name).unwrap();
            assert_eq!(c.plant, Condition::hydraulic().plant);
            assert_eq!(c.controller_model, ControllerModel::Identified { estimator, identification: IdentificationConfig::default() });
            c.validate().unwrap();
            let json = serde_json::to_string(&c).unwrap();
            assert_eq!(serde_json::from_str::<Condition>(&json).unwrap(), c);
        }
        // Defaults fill a partial configuration.
        let m: ControllerModel = serde_json::from_str(r#"{"kind": "identified", "estimator": "least-squares"}"#).unwrap();
        assert!(matches!(m, ControllerModel::Identified { estimator: Estimator::LeastSquares, .. }));
    }
}
