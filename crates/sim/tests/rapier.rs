//! The rapier plant against the native one (same torques, same motion), gravity compensation, energy, the shared
//! actuators, and the contact scenarios.

use taskspace_controllers::{Gains, Law};
use taskspace_dynamics::{gravity, Data};
use taskspace_sim::{RobotDescription, 
    run_experiment, Condition, Engine, ExperimentConfig, Integrator, JointLimitMode, NativePlant, Obstacle, Plant,
    PlantConfig, Push, RapierPlant, Robot, TrajectoryConfig,
};

const REST: [f64; 7] = [0.0, -0.3, 0.0, 1.57, 0.0, 0.0, 0.0];

/// Frictionless, lag-free, limit-free: the rigid body alone.
fn rigid(integrator: Integrator) -> PlantConfig {
    PlantConfig { integrator, valve_time_constant: 0.0, friction_scale: 0.0, joint_limits: JointLimitMode::Off, ..PlantConfig::default() }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Amplitude (rad) of the reference swing whose inverse dynamics is the test's torque sequence.
const AMP: f64 = 0.1;

/// Joint frequencies (rad/s) of the swing, 0.5 to 2 Hz.
fn omega(i: usize) -> f64 {
    2.0 * std::f64::consts::PI * (0.5 + 0.25 * i as f64)
}

/// A smooth torque sequence: the inverse dynamics of `q_ref = q_rest + 0.1 sin(ω_i t)`.
fn smooth_torque(model: &taskspace_dynamics::Model, data: &mut Data, t: f64) -> Vec<f64> {
    let q: Vec<f64> = (0..7).map(|i| REST[i] + AMP * (omega(i) * t).sin()).collect();
    let v: Vec<f64> = (0..7).map(|i| AMP * omega(i) * (omega(i) * t).cos()).collect();
    let a: Vec<f64> = (0..7).map(|i| -AMP * omega(i).powi(2) * (omega(i) * t).sin()).collect();
    taskspace_dynamics::rnea(model, data, &q, &v, &a).unwrap().as_slice().to_vec()
}

/// The same torque sequence (1 ms zero-order hold) drives native RK4 at 2 kHz (the reference), rapier at 2 kHz
/// (semi-implicit Euler over 4 substeps, i.e. 8 kHz) and native semi-implicit Euler at the matched 8 kHz.
///
/// Measured: max |q_rapier - q_rk4| = 6.6e-4 rad over the first 0.5 s and 0.17 rad over 1 s; native Euler at
/// 8 kHz: 1.2e-3 and 1.5 rad. The open-loop swing about the rest posture is unstable (errors
/// double about every 50 ms after 0.4 s), so any O(h) difference grows: rapier stays closer to RK4 than this
/// project's own Euler at the same step, which is the agreement one can ask of a first-order engine.
#[test]
fn the_same_torques_give_the_native_joint_trajectory_as_closely_as_euler_at_the_same_step() {
    let robot = Robot::default_arm();
    let mut data = Data::new(&robot.model);
    let mut rk4 = NativePlant::new(robot.model.clone(), rigid(Integrator::Rk4)).unwrap();
    let mut euler = NativePlant::new(robot.model.clone(), PlantConfig { rate_hz: 8000.0, ..rigid(Integrator::SemiImplicitEuler) }).unwrap();
    let mut rapier = RapierPlant::new(robot.model.clone(), rigid(Integrator::Rk4)).unwrap();
    let v0: Vec<f64> = (0..7).map(|i| AMP * omega(i)).collect();
    rk4.reset(&REST, &v0, &[0.0; 7]).unwrap();
    euler.reset(&REST, &v0, &[0.0; 7]).unwrap();
    rapier.reset(&REST, &v0, &[0.0; 7]).unwrap();
    let (mut rapier_half, mut rapier_1s, mut euler_half, mut euler_1s, mut travel) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 0..1000 {
        let tau = smooth_torque(&robot.model, &mut data, (k as f64 + 0.5) * 1e-3);
        for plant in [&mut rk4 as &mut dyn Plant, &mut euler, &mut rapier] {
            plant.advance(&tau, 1e-3).unwrap();
        }
        let (r, e) = (max_abs_diff(rk4.q(), rapier.q()), max_abs_diff(rk4.q(), euler.q()));
        if k < 500 {
            rapier_half = rapier_half.max(r);
            euler_half = euler_half.max(e);
        }
        rapier_1s = rapier_1s.max(r);
        euler_1s = euler_1s.max(e);
        travel = travel.max(max_abs_diff(rk4.q(), &REST));
    }
    assert_eq!(rapier.time(), rk4.time());
    eprintln!("max |q - q_rk4|: rapier {rapier_half:.2e} (0.5 s) {rapier_1s:.2e} (1 s); native Euler 8 kHz {euler_half:.2e} {euler_1s:.2e}; travel {travel:.3} rad");
    assert!(travel > 0.1, "the arm swung: {travel} rad");
    assert!(rapier_half < 2e-3, "rapier joint error {rapier_half:.2e} rad over 0.5 s");
    assert!(rapier_1s < 0.3, "rapier joint error {rapier_1s:.2e} rad over 1 s");
    assert!(rapier_1s <= 0.5 * euler_1s && rapier_half <= 1.5 * euler_half, "rapier is further from RK4 than Euler");
}

#[test]
fn gravity_compensation_holds_the_rapier_arm_still() {
    let robot = Robot::default_arm();
    let hold = gravity(&robot.model, &mut Data::new(&robot.model), &REST).unwrap().as_slice().to_vec();
    let mut plant = RapierPlant::new(robot.model.clone(), rigid(Integrator::SemiImplicitEuler)).unwrap();
    plant.reset(&REST, &[0.0; 7], &hold).unwrap();
    let mut drift = 0.0f64;
    for _ in 0..500 {
        plant.advance(&hold, 2e-3).unwrap();
        drift = drift.max(max_abs_diff(plant.q(), &REST));
    }
    eprintln!("gravity compensation: max |q - q_rest| over 1 s = {drift:.3e} rad");
    assert!(drift < 1e-6, "drift {drift:.3e} rad");
    // Without it, the arm falls.
    plant.reset(&REST, &[0.0; 7], &[0.0; 7]).unwrap();
    plant.advance(&[0.0; 7], 0.1).unwrap();
    assert!(max_abs_diff(plant.q(), &REST) > 1e-2);
}

#[test]
fn energy_is_nearly_conserved_without_friction_and_dissipated_with_it() {
    let robot = Robot::default_arm();
    let run = |friction_scale: f64| {
        let config = PlantConfig { friction_scale, ..rigid(Integrator::SemiImplicitEuler) };
        let mut plant = RapierPlant::new(robot.model.clone(), config).unwrap();
        plant.reset(&REST, &[1.0, -0.5, 0.5, -1.0, 1.0, 1.0, 1.0], &[0.0; 7]).unwrap();
        let e0 = plant.energy().unwrap();
        let mut energies = vec![e0];
        for _ in 0..1000 {
            plant.advance(&[0.0; 7], 1e-3).unwrap();
            energies.push(plant.energy().unwrap());
        }
        energies
    };
    // Measured: 1.4e-2 (the wrist whips at tens of rad/s; semi-implicit Euler keeps the error bounded, not zero).
    let passive = run(0.0);
    let scale = passive[0].abs().max(1.0);
    let drift = passive.iter().map(|e| (e - passive[0]).abs()).fold(0.0, f64::max) / scale;
    eprintln!("passive swing over 1 s: max relative energy error {drift:.3e}");
    assert!(drift < 3e-2, "relative energy drift {drift:.3e}");
    let damped = run(1.0);
    let (first, last) = (damped[0], *damped.last().unwrap());
    assert!(last < first - 10.0 * drift * scale, "friction dissipates: {first} -> {last}");
    let rise = damped.windows(2).map(|w| w[1] - w[0]).fold(f64::MIN, f64::max);
    assert!(rise < drift * scale, "energy rises by {rise} J in a step despite friction");
}

#[test]
fn the_rapier_plant_shares_valve_lag_and_saturation_with_the_native_one() {
    let robot = Robot::default_arm();
    let config = PlantConfig { integrator: Integrator::SemiImplicitEuler, ..PlantConfig::default() };
    let mut native = NativePlant::new(robot.model.clone(), config.clone()).unwrap();
    let mut rapier = RapierPlant::new(robot.model.clone(), config).unwrap();
    native.reset(&REST, &[0.0; 7], &[0.0; 7]).unwrap();
    rapier.reset(&REST, &[0.0; 7], &[0.0; 7]).unwrap();
    let step = [1e6, -2.0, 1.0, 4.0, 0.5, -0.5, -1e6];
    for _ in 0..20 {
        native.advance(&step, 5e-4).unwrap();
        rapier.advance(&step, 5e-4).unwrap();
        assert!(max_abs_diff(native.applied_torque(), rapier.applied_torque()) < 1e-12);
    }
    let effort = robot.model.joints()[0].limits.effort;
    assert!((rapier.applied_torque()[0] - effort * (1.0 - (-0.01f64 / 0.005).exp())).abs() < 1e-9);
}

fn contact_run(law: Law, condition: Condition, period: f64) -> taskspace_sim::RunResult {
    let config = ExperimentConfig { robot: RobotDescription::default_arm(), law, trajectory: TrajectoryConfig::figure8(period), condition, gains: Gains::default(), seed: 1 };
    run_experiment(&Robot::default_arm(), &config, None).unwrap()
}

/// The preset's obstacle on the fast figure-8 (2 s a cycle): blocks the right lobe (passes at 1-1.8 s and
/// 3.05-3.95 s), released at 3.5 s in the middle of the second blocked pass.
fn fast_obstacle() -> Condition {
    let mut c = Condition::contact();
    c.obstacle.as_mut().unwrap().release_time = 3.5;
    c
}

#[test]
fn the_obstacle_blocks_the_hand_then_tracking_recovers_and_law_1_winds_up() {
    let condition = fast_obstacle();
    let o: Obstacle = condition.obstacle.clone().unwrap();
    let rest_point: [f64; 3] = Robot::default_arm().rest_task_position().unwrap().into();
    let face = o.center_at(&rest_point, &nalgebra::Matrix3::identity(), 0.0)[0] - o.half_extents[0] - o.contact_radius;
    for law in [Law::VelInt, Law::Khatib] {
        let r = contact_run(law, condition.clone(), 2.0);
        let s = &r.series;
        let c = r.contact.clone().expect("contact metrics");
        if law == Law::VelInt {
            // Blocked, law 1 integrates q_r away from the stuck q without bound: the PD on q_r - q saturates the
            // joints, presses the hand into the box with a large force, and the wrist whips (the run stops).
            assert!(c.windup.unwrap() > 1.0 && c.peak_contact_force > 100.0, "{c:?}");
            continue;
        }
        assert!(r.metrics.diverged_at.is_none(), "{law}: {:?}", r.metrics.divergence);
        let blocked: Vec<usize> = (0..s.len()).filter(|&k| s.t[k] < o.release_time).collect();
        let deepest = blocked.iter().map(|&k| s.x[3 * k] - face).fold(f64::MIN, f64::max);
        assert!(deepest < 0.005, "{law}: the hand went {deepest} m past the face");
        assert!(c.peak_contact_force > 0.5, "{law}: {c:?}");
        let recovery = c.recovery_time.unwrap_or_else(|| panic!("{law} did not recover: {c:?}"));
        assert!(recovery > 0.0 && recovery < 1.0, "{law}: {c:?}");
        assert!(c.windup.is_none());
    }
}

#[test]
fn a_push_on_the_forearm_moves_the_hand_and_tracking_recovers() {
    let mut condition = Condition::ideal();
    condition.engine = Engine::Rapier;
    condition.push = Some(Push { link: "R_EB_link".into(), force: [0.0, 0.0, -60.0], start: 2.2, duration: 0.1 });
    let r = contact_run(Law::Khatib, condition, 2.0);
    let s = &r.series;
    let err = |k: usize| s.e[3 * k..3 * k + 3].iter().map(|e| e * e).sum::<f64>().sqrt();
    let during = (0..s.len()).filter(|&k| s.t[k] > 2.2 && s.t[k] < 2.5).map(err).fold(0.0, f64::max);
    let before = (0..s.len()).filter(|&k| s.t[k] > 2.0 && s.t[k] < 2.2).map(err).fold(0.0, f64::max);
    assert!(during > 5.0 * before && during > 2e-3, "push error {during} m against {before} m before");
    let c = r.contact.unwrap();
    assert_eq!(c.peak_contact_force, 0.0);
    assert!(c.disturbed, "{c:?}");
    assert!(c.recovery_time.unwrap() < 1.0, "{c:?}");
}

#[test]
fn contact_with_the_native_engine_is_a_clear_error() {
    let mut condition = Condition::contact();
    condition.engine = Engine::Native;
    let config = ExperimentConfig { robot: RobotDescription::default_arm(), law: Law::Khatib, trajectory: TrajectoryConfig::figure8(4.0), condition, gains: Gains::default(), seed: 1 };
    let err = run_experiment(&Robot::default_arm(), &config, None).unwrap_err().to_string();
    assert!(err.contains("native engine") && err.contains("rapier"), "{err}");
    assert_eq!(Condition::preset("contact").unwrap().engine, Engine::Rapier);
    // Old result files without an engine read as native.
    let mut json = serde_json::to_value(Condition::ideal()).unwrap();
    json.as_object_mut().unwrap().retain(|k, _| !matches!(k.as_str(), "engine" | "obstacle" | "push"));
    assert_eq!(serde_json::from_value::<Condition>(json).unwrap().engine, Engine::Native);
}
