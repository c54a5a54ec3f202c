//! Excitation trajectories: finite Fourier series per joint (Swevers et al. 1997), chosen among seeded random
//! candidates for the smallest condition number of the base-parameter regressor.
//!
//! ```text
//! q_i(t) = q_i0 + Σ_{l=1..N} [ a_il/(ω_f l) sin(ω_f l t) - b_il/(ω_f l) cos(ω_f l t) ]
//! ```
//!
//! Each candidate draws `a_il, b_il` uniformly in `[-1, 1] / l`, then is centred and scaled per joint so that
//! over one period it stays `limit_margin` inside the joint limits, below `velocity_fraction` of the velocity
//! limit, and (with the nominal model) below `torque_fraction` of the effort limit. The candidate with the
//! smallest condition number `σ_max / σ_min` of the stacked base regressor (noise-free, at `samples` points of
//! one period) wins; the runner-up is kept for held-out validation data.
//!
//! [`design_excitation_of`] designs one for some of the joints ([`ExcitedJoints`]): the others are held at a
//! posture (no coefficients), the base parameters are those such motions excite
//! ([`BaseParameters::find_moving`]), and the series may be made to start at rest, `q̇(0) = q̈(0) = 0` (a real arm
//! then starts it from standstill at `q(0)`, and is at rest there again after each period): each candidate's
//! `a_i` lose their mean (`Σ_l a_il = 0`) and its `b_i` their component along `l` (`Σ_l l b_il = 0`) before the
//! scaling, which keeps both.
//!
//! What a design guarantees, checked on a grid of 400 points of one period: each moving joint's position stays
//! `limit_margin` inside its limits (a joint without finite limits stays in `[-1, 1]` rad; a range narrower than
//! `2 limit_margin` is used to within 1 mrad of its centre) and its speed below `velocity_fraction` of a finite
//! velocity limit. The torque bound is best effort: the whole motion shrinks by 0.9 up to 20 times, then is kept
//! as it is (a held posture whose gravity torque alone exceeds the bound cannot meet it). Accelerations are not
//! bounded (URDFs have no acceleration limits) and collisions are not checked.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use taskspace_dynamics::{regressor_with_friction, rnea, Data, Model};

use super::least_squares::BaseParameters;
use crate::error::SimError;

/// How excitation trajectories are drawn and chosen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExcitationConfig {
    /// Fundamental frequency `ω_f / 2π` (Hz), default 0.1 (a 10 s period).
    pub fundamental_hz: f64,
    /// Harmonics `N` per joint, default 5.
    pub harmonics: usize,
    /// Random candidates compared by condition number, default 16.
    pub candidates: usize,
    /// Distance kept from each joint limit (rad), default 0.1.
    pub limit_margin: f64,
    /// Largest joint speed as a fraction of the URDF velocity limit, default 0.6.
    pub velocity_fraction: f64,
    /// Largest nominal-model torque as a fraction of the URDF effort limit, default 0.6.
    pub torque_fraction: f64,
    /// Points of one period at which the condition number is evaluated, default 200.
    pub samples: usize,
}

impl Default for ExcitationConfig {
    fn default() -> Self {
        ExcitationConfig {
            fundamental_hz: 0.1,
            harmonics: 5,
            candidates: 16,
            limit_margin: 0.1,
            velocity_fraction: 0.6,
            torque_fraction: 0.6,
            samples: 200,
        }
    }
}

impl ExcitationConfig {
    /// Checks every number.
    pub fn validate(&self) -> Result<(), SimError> {
        let ok = self.fundamental_hz.is_finite()
            && self.fundamental_hz > 0.0
            && self.harmonics > 0
            && self.candidates > 1
            && self.samples > 1
            && self.limit_margin.is_finite()
            && self.limit_margin >= 0.0
            && self.velocity_fraction > 0.0
            && self.velocity_fraction.is_finite()
            && self.torque_fraction > 0.0
            && self.torque_fraction.is_finite();
        if ok {
            Ok(())
        } else {
            Err(SimError::InvalidConfig(format!("invalid excitation configuration {self:?} (at least 2 candidates)")))
        }
    }
}

/// A finite Fourier series per joint, with analytic position, velocity and acceleration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FourierTrajectory {
    /// Fundamental angular frequency `ω_f` (rad/s).
    pub omega: f64,
    /// Offsets `q_i0`.
    pub offset: Vec<f64>,
    /// Sine coefficients `a_il` (joint-major: `a[i][l-1]`).
    pub a: Vec<Vec<f64>>,
    /// Cosine coefficients `b_il`.
    pub b: Vec<Vec<f64>>,
}

impl FourierTrajectory {
    /// The period `2π / ω_f` (s).
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }

    /// Position, velocity and acceleration of every joint at time `t`.
    pub fn sample(&self, t: f64, q: &mut [f64], v: &mut [f64], a: &mut [f64]) {
        for i in 0..self.offset.len() {
            let (mut p, mut d, mut dd) = (self.offset[i], 0.0, 0.0);
            for (k, (ai, bi)) in self.a[i].iter().zip(&self.b[i]).enumerate() {
                let w = self.omega * (k + 1) as f64;
                let (s, c) = (w * t).sin_cos();
                // q += a/w sin - b/w cos ;  q̇ += a cos + b sin ;  q̈ += w (-a sin + b cos)
                p += ai / w * s - bi / w * c;
                d += ai * c + bi * s;
                dd += w * (-ai * s + bi * c);
            }
            q[i] = p;
            v[i] = d;
            a[i] = dd;
        }
    }
}

/// The chosen excitation and what the choice was based on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Excitation {
    /// The best-conditioned candidate (for training data).
    pub trajectory: FourierTrajectory,
    /// Its condition number.
    pub condition_number: f64,
    /// The runner-up (for held-out data).
    pub validation: FourierTrajectory,
    /// The runner-up's condition number.
    pub validation_condition_number: f64,
    /// Every candidate's condition number, in drawing order.
    pub candidate_condition_numbers: Vec<f64>,
}

/// Which joints an excitation moves ([`design_excitation_of`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ExcitedJoints {
    /// Per joint: whether the excitation moves it.
    pub moving: Vec<bool>,
    /// Per joint: where a joint that does not move is held (rad; ignored for the moving ones).
    pub hold: Vec<f64>,
    /// Whether the moving joints start at rest, `q̇(0) = q̈(0) = 0` (needs at least 2 harmonics).
    pub start_at_rest: bool,
}

impl ExcitedJoints {
    /// Every one of `n` joints moves, from wherever the series starts ([`design_excitation`]'s).
    pub fn all(n: usize) -> Self {
        ExcitedJoints { moving: vec![true; n], hold: vec![0.0; n], start_at_rest: false }
    }

    /// Checks the selection against `model` and `config`: one entry per joint, some joint moving, every held
    /// joint within its limits, and 2 harmonics at least to start at rest.
    pub fn validate(&self, model: &Model, config: &ExcitationConfig) -> Result<(), SimError> {
        let n = model.nv();
        for (what, got) in [("moving", self.moving.len()), ("hold", self.hold.len())] {
            if got != n {
                return Err(SimError::DimensionMismatch { what, expected: n, got });
            }
        }
        if !self.moving.contains(&true) {
            return Err(SimError::InvalidConfig("excitation: no joint to move".into()));
        }
        for (i, joint) in model.joints().iter().enumerate().filter(|(i, _)| !self.moving[*i]) {
            let (h, l) = (self.hold[i], joint.limits);
            if !h.is_finite() || h < l.lower || h > l.upper {
                return Err(SimError::InvalidConfig(format!(
                    "excitation: joint {} is held at {h}, outside its limits [{}, {}]",
                    joint.name, l.lower, l.upper
                )));
            }
        }
        if self.start_at_rest && config.harmonics < 2 {
            return Err(SimError::InvalidConfig(format!(
                "excitation: starting at rest needs at least 2 harmonics (one harmonic at rest is no motion), got {}",
                config.harmonics
            )));
        }
        Ok(())
    }
}

/// Draws `config.candidates` trajectories for `nominal` (limits from its URDF, torques from its inertias) and
/// keeps the two best conditioned ones for the base parameters `base`, with the Coulomb basis
/// `tanh(q̇ / coulomb_width)` of the plant the data will come from. Every joint moves.
pub fn design_excitation(
    nominal: &Model,
    base: &BaseParameters,
    config: &ExcitationConfig,
    coulomb_width: f64,
    seed: u64,
) -> Result<Excitation, SimError> {
    design_excitation_of(nominal, base, config, coulomb_width, seed, &ExcitedJoints::all(nominal.nv()))
}

/// [`design_excitation`] for the joints of `joints` (module documentation): `base` should be the base parameters
/// of their motions ([`BaseParameters::find_moving`]), or the condition numbers are infinite.
pub fn design_excitation_of(
    nominal: &Model,
    base: &BaseParameters,
    config: &ExcitationConfig,
    coulomb_width: f64,
    seed: u64,
    joints: &ExcitedJoints,
) -> Result<Excitation, SimError> {
    config.validate()?;
    joints.validate(nominal, config)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xe4c1_7a7e);
    let mut scored = Vec::with_capacity(config.candidates);
    for _ in 0..config.candidates {
        let candidate = fit_to_limits(nominal, random_candidate(nominal.nv(), config, joints, &mut rng), config, joints)?;
        let cond = condition_number(nominal, base, &candidate, config.samples, coulomb_width)?;
        scored.push((cond, candidate));
    }
    let conds: Vec<f64> = scored.iter().map(|(c, _)| *c).collect();
    let mut order: Vec<usize> = (0..scored.len()).collect();
    order.sort_by(|&x, &y| conds[x].total_cmp(&conds[y]));
    Ok(Excitation {
        trajectory: scored[order[0]].1.clone(),
        condition_number: conds[order[0]],
        validation: scored[order[1]].1.clone(),
        validation_condition_number: conds[order[1]],
        candidate_condition_numbers: conds,
    })
}

/// One candidate's coefficients: drawn for every joint (so that the draws do not depend on the selection), zero
/// for the held joints, and projected to start at rest if asked.
fn random_candidate(n: usize, config: &ExcitationConfig, joints: &ExcitedJoints, rng: &mut ChaCha8Rng) -> FourierTrajectory {
    let mut draw = || -> Vec<Vec<f64>> {
        (0..n).map(|_| (1..=config.harmonics).map(|l| rng.gen_range(-1.0..=1.0) / l as f64).collect()).collect()
    };
    let (mut a, mut b) = (draw(), draw());
    for i in 0..n {
        if !joints.moving[i] {
            a[i].iter_mut().chain(b[i].iter_mut()).for_each(|c| *c = 0.0);
        } else if joints.start_at_rest {
            // q̇(0) = Σ_l a_il = 0: remove the mean; q̈(0) = ω Σ_l l b_il = 0: remove the component along l.
            let mean = a[i].iter().sum::<f64>() / config.harmonics as f64;
            a[i].iter_mut().for_each(|c| *c -= mean);
            let l = |k: usize| (k + 1) as f64;
            let along = b[i].iter().enumerate().map(|(k, c)| l(k) * c).sum::<f64>() / (1..=config.harmonics).map(|k| (k * k) as f64).sum::<f64>();
            b[i].iter_mut().enumerate().for_each(|(k, c)| *c -= along * l(k));
        }
    }
    FourierTrajectory { omega: 2.0 * std::f64::consts::PI * config.fundamental_hz, offset: vec![0.0; n], a, b }
}

/// Centres each moving joint's range in its limits (a held joint's offset is its hold) and scales its
/// coefficients to respect the position, velocity and nominal torque bounds.
fn fit_to_limits(model: &Model, mut traj: FourierTrajectory, config: &ExcitationConfig, joints: &ExcitedJoints) -> Result<FourierTrajectory, SimError> {
    let n = model.nv();
    let grid = 400;
    let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut lo, mut hi, mut vmax) = (vec![f64::INFINITY; n], vec![f64::NEG_INFINITY; n], vec![0.0f64; n]);
    for k in 0..grid {
        traj.sample(traj.period() * k as f64 / grid as f64, &mut q, &mut v, &mut a);
        for i in 0..n {
            lo[i] = lo[i].min(q[i]);
            hi[i] = hi[i].max(q[i]);
            vmax[i] = vmax[i].max(v[i].abs());
        }
    }
    for (i, joint) in model.joints().iter().enumerate() {
        if !joints.moving[i] {
            traj.offset[i] = joints.hold[i];
            continue;
        }
        let l = joint.limits;
        let (lower, upper) = if l.lower.is_finite() && l.upper.is_finite() { (l.lower, l.upper) } else { (-1.0, 1.0) };
        let half_room = (0.5 * (upper - lower) - config.limit_margin).max(1e-3);
        let half_range = (0.5 * (hi[i] - lo[i])).max(1e-12);
        let mut s = half_room / half_range;
        if l.velocity.is_finite() {
            s = s.min(config.velocity_fraction * l.velocity / vmax[i].max(1e-12));
        }
        traj.a[i].iter_mut().chain(traj.b[i].iter_mut()).for_each(|c| *c *= s);
        // The series without offset spans [s lo, s hi]: centre it.
        traj.offset[i] = 0.5 * (upper + lower) - s * 0.5 * (hi[i] + lo[i]);
    }
    // Torque bound with the nominal model: shrink the whole motion about its centre until it holds.
    let mut data = Data::new(model);
    for _ in 0..20 {
        let mut worst = 0.0f64;
        for k in 0..grid {
            traj.sample(traj.period() * k as f64 / grid as f64, &mut q, &mut v, &mut a);
            let tau = rnea(model, &mut data, &q, &v, &a)?;
            for (i, joint) in model.joints().iter().enumerate() {
                worst = worst.max(tau[i].abs() / (config.torque_fraction * joint.limits.effort));
            }
        }
        if worst <= 1.0 {
            break;
        }
        traj.a.iter_mut().chain(traj.b.iter_mut()).flatten().for_each(|c| *c *= 0.9);
    }
    Ok(traj)
}

/// `σ_max / σ_min` of the noise-free base regressor (Coulomb basis `tanh(q̇ / coulomb_width)`) stacked over
/// `samples` points of one period.
pub fn condition_number(
    model: &Model,
    base: &BaseParameters,
    traj: &FourierTrajectory,
    samples: usize,
    coulomb_width: f64,
) -> Result<f64, SimError> {
    let n = model.nv();
    let cols = base.independent.len();
    let mut w = DMatrix::zeros(samples * n, cols);
    let mut y = DMatrix::zeros(n, base.columns);
    let mut data = Data::new(model);
    let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for k in 0..samples {
        traj.sample(traj.period() * k as f64 / samples as f64, &mut q, &mut v, &mut a);
        regressor_with_friction(model, &mut data, &q, &v, &a, coulomb_width, &mut y)?;
        for (c, &j) in base.independent.iter().enumerate() {
            for i in 0..n {
                w[(k * n + i, c)] = y[(i, j)];
            }
        }
    }
    let sv = w.singular_values();
    let (max, min) = sv.iter().fold((0.0f64, f64::INFINITY), |(mx, mn), &s| (mx.max(s), mn.min(s)));
    Ok(if min > 0.0 { max / min } else { f64::INFINITY })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_are_consistent_with_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let traj = random_candidate(3, &ExcitationConfig::default(), &ExcitedJoints::all(3), &mut rng);
        let h = 1e-5;
        let (mut q0, mut q1, mut v, mut v0, mut v1, mut a, mut scratch) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3], vec![0.0; 3], vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
        traj.sample(1.3, &mut scratch, &mut v, &mut a);
        traj.sample(1.3 - h, &mut q0, &mut v0, &mut scratch);
        traj.sample(1.3 + h, &mut q1, &mut v1, &mut scratch);
        for i in 0..3 {
            assert!(((q1[i] - q0[i]) / (2.0 * h) - v[i]).abs() < 1e-6);
            assert!(((v1[i] - v0[i]) / (2.0 * h) - a[i]).abs() < 1e-6);
        }
        // Periodic.
        let mut qp = vec![0.0; 3];
        traj.sample(1.3 + traj.period(), &mut qp, &mut v0, &mut scratch);
        traj.sample(1.3, &mut q0, &mut v0, &mut scratch);
        assert!(qp.iter().zip(&q0).all(|(x, y)| (x - y).abs() < 1e-9));
    }

    #[test]
    fn a_design_for_some_joints_holds_the_others_starts_at_rest_and_keeps_the_limits() {
        let model = Model::from_urdf_str(crate::robot::DEFAULT_ARM_URDF).unwrap();
        let n = model.nv();
        let moving: Vec<bool> = (0..n).map(|i| i == 1 || i == 5).collect();
        let hold: Vec<f64> = model.joints().iter().map(|j| 0.5 * (j.limits.lower + j.limits.upper) + 0.05).collect();
        let joints = ExcitedJoints { moving: moving.clone(), hold: hold.clone(), start_at_rest: true };
        let base = BaseParameters::find_moving(&model, 1, &moving, &hold).unwrap();
        let all = BaseParameters::find(&model, 1).unwrap();
        assert!(base.rank() < all.rank(), "two joints excite fewer base parameters than seven");
        let config = ExcitationConfig { candidates: 4, ..ExcitationConfig::default() };
        let e = design_excitation_of(&model, &base, &config, 0.05, 3, &joints).unwrap();
        assert!(e.condition_number.is_finite() && e.condition_number <= e.validation_condition_number);
        let traj = &e.trajectory;
        let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        traj.sample(0.0, &mut q, &mut v, &mut a);
        assert!(v.iter().chain(&a).all(|x| x.abs() < 1e-12), "starts at rest: {v:?} {a:?}");
        // Finer than the design's own grid: inside the margin (to what the grid misses) and the speed bound.
        for k in 0..4000 {
            traj.sample(traj.period() * k as f64 / 4000.0, &mut q, &mut v, &mut a);
            for (i, j) in model.joints().iter().enumerate() {
                if moving[i] {
                    assert!(q[i] >= j.limits.lower + config.limit_margin - 1e-3 && q[i] <= j.limits.upper - config.limit_margin + 1e-3);
                    assert!(v[i].abs() <= config.velocity_fraction * j.limits.velocity * 1.001);
                } else {
                    assert_eq!((q[i], v[i], a[i]), (hold[i], 0.0, 0.0));
                }
            }
        }
        // Every joint: the same design as design_excitation's.
        let everything = design_excitation_of(&model, &all, &config, 0.05, 3, &ExcitedJoints::all(n)).unwrap();
        assert_eq!(everything, design_excitation(&model, &all, &config, 0.05, 3).unwrap());
    }

    #[test]
    fn a_bad_selection_is_an_error_that_names_it() {
        let model = Model::from_urdf_str(crate::robot::DEFAULT_ARM_URDF).unwrap();
        let n = model.nv();
        let base = BaseParameters::find(&model, 1).unwrap();
        let config = ExcitationConfig::default();
        let design = |joints: ExcitedJoints, config: &ExcitationConfig| design_excitation_of(&model, &base, config, 0.05, 1, &joints).unwrap_err().to_string();
        let none = ExcitedJoints { moving: vec![false; n], ..ExcitedJoints::all(n) };
        assert!(design(none, &config).contains("no joint to move"));
        let mut far = ExcitedJoints { moving: (0..n).map(|i| i > 0).collect(), ..ExcitedJoints::all(n) };
        far.hold[0] = 10.0;
        assert!(design(far, &config).contains(&format!("joint {} is held at 10", model.joints()[0].name)));
        let short = ExcitedJoints { hold: vec![0.0; 2], ..ExcitedJoints::all(n) };
        assert!(design(short, &config).contains("hold has 2 elements"));
        let one = ExcitationConfig { harmonics: 1, ..config.clone() };
        assert!(design(ExcitedJoints { start_at_rest: true, ..ExcitedJoints::all(n) }, &one).contains("at least 2 harmonics"));
    }
}
