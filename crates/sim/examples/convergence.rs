//! Convergence study of the plant integrators: the passive default arm (no torque, friction or limits) falls
//! from its rest posture for 1 s; each integrator at each rate is compared with RK4 at 20 kHz. Prints the
//! largest joint-position error at t = 1 s, the relative energy drift and the cost in dynamics evaluations.
//!
//! Second study: the plant with the electro-hydraulic servo of the `sarcos` preset (RK4 for the arm with the
//! servo's predicted torque in its stages, exact spool and ROS2 pressures after each step), the arm held
//! against gravity from its rest posture and driven open loop by 10 % of each joint's effort at 3 Hz for 0.5 s;
//! every plant rate and pressure substep count against the same plant at 64 kHz with 4 substeps: the
//! joint-position and delivered-torque errors at 0.1 s (before any limit) and at 0.5 s. The servo samples at
//! its 2 kHz in every run, so only the integration differs. The same drive of the first-order valve plant
//! (`hydraulic`) and of both plants without the joint-limit springs separate the actuator's error from the
//! limit springs' (whose kink costs RK4 its order in any plant).
//!
//! Third study: what a user sees, the closed loop. Three laws on the fast figure-8 under `sarcos` at plant
//! rates 2-16 kHz (the servo at 2 kHz, the controller at 500 Hz): the RMS task error.
//!
//! ```text
//! cargo run --release -p taskspace-sim --example convergence
//! ```

use taskspace_controllers::Law;
use taskspace_sim::{
    run_experiment, ActuatorConfig, Condition, ExperimentConfig, HydraulicConfig, Integrator, JointLimitMode, NativePlant,
    Plant, PlantConfig, Robot, TrajectoryConfig,
};

/// The plant of `actuator` at `rate_hz` (URDF friction, and the limit springs when `limits`), driven open loop
/// from rest: `(q, τ)` at 0.1 s and at 0.5 s.
fn simulate_driven(robot: &Robot, actuator: &ActuatorConfig, rate_hz: f64, limits: bool) -> Result<[(Vec<f64>, Vec<f64>); 2], taskspace_sim::SimError> {
    let valve_time_constant = if matches!(actuator, ActuatorConfig::Valve {}) { 0.005 } else { 0.0 };
    let joint_limits = if limits { PlantConfig::default().joint_limits } else { JointLimitMode::Off };
    let config = PlantConfig { actuator: actuator.clone(), rate_hz, valve_time_constant, joint_limits, ..PlantConfig::default() };
    let n = robot.model.nv();
    let mut plant = NativePlant::new(robot.model.clone(), config)?;
    let mut data = taskspace_dynamics::Data::new(&robot.model);
    let hold = taskspace_dynamics::gravity(&robot.model, &mut data, &robot.rest)?.as_slice().to_vec();
    plant.reset(&robot.rest, &vec![0.0; n], &hold)?;
    let effort: Vec<f64> = robot.model.joints().iter().map(|j| j.limits.effort).collect();
    let mut command = vec![0.0; n];
    let mut early = (Vec::new(), Vec::new());
    // 2 ms control periods: every rate lands on the same instants.
    for k in 0..250 {
        let t = k as f64 * 0.002;
        for i in 0..n {
            command[i] = hold[i] + 0.1 * effort[i] * (2.0 * std::f64::consts::PI * 3.0 * t).sin();
        }
        plant.advance(&command, 0.002)?;
        if k == 49 {
            early = (plant.q().to_vec(), plant.applied_torque().to_vec());
        }
    }
    Ok([early, (plant.q().to_vec(), plant.applied_torque().to_vec())])
}

fn simulate(robot: &Robot, integrator: Integrator, rate_hz: f64) -> Result<(Vec<f64>, f64), taskspace_sim::SimError> {
    let config = PlantConfig {
        integrator,
        rate_hz,
        valve_time_constant: 0.0,
        friction_scale: 0.0,
        joint_limits: JointLimitMode::Off,
        ..PlantConfig::default()
    };
    let n = robot.model.nv();
    let mut plant = NativePlant::new(robot.model.clone(), config)?;
    plant.reset(&robot.rest, &vec![0.0; n], &vec![0.0; n])?;
    let e0 = plant.energy()?;
    let mut drift: f64 = 0.0;
    // Advance in 10 ms slices so every rate lands on the same instants.
    for _ in 0..100 {
        plant.advance(&vec![0.0; n], 0.01)?;
        drift = drift.max((plant.energy()? - e0).abs() / e0.abs());
    }
    Ok((plant.q().to_vec(), drift))
}

fn main() -> Result<(), taskspace_sim::SimError> {
    let robot = Robot::default_arm();
    let (reference, _) = simulate(&robot, Integrator::Rk4, 20_000.0)?;
    println!("| integrator | rate (Hz) | max |q - q_ref| at 1 s (rad) | max relative energy drift | evaluations / s |");
    println!("|---|---|---|---|---|");
    for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
        for rate in [500.0, 1000.0, 2000.0, 5000.0, 10_000.0, 20_000.0] {
            if integrator == Integrator::Rk4 && rate == 20_000.0 {
                continue;
            }
            let (q, drift) = simulate(&robot, integrator, rate)?;
            let err = q.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            let evals = rate * if integrator == Integrator::Rk4 { 4.0 } else { 1.0 };
            println!("| {integrator:?} | {rate} | {err:.3e} | {drift:.3e} | {evals} |");
        }
    }
    let max = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let hydraulic = |substeps| ActuatorConfig::Hydraulic(HydraulicConfig { substeps, ..HydraulicConfig::default() });
    println!("\nDriven open loop (hydraulic servo of sarcos, and the first-order valve), against 64 kHz:\n");
    println!("| actuator | limit springs | plant rate (Hz) | pressure substeps | max |q - q_ref| at 0.1 s (rad) | at 0.5 s (rad) | max |τ - τ_ref| at 0.5 s (N m) |");
    println!("|---|---|---|---|---|---|---|");
    for limits in [true, false] {
        let reference = simulate_driven(&robot, &hydraulic(4), 64_000.0, limits)?;
        for (rate, substeps) in [(2000.0, 1), (2000.0, 2), (2000.0, 4), (4000.0, 2), (8000.0, 2), (16_000.0, 2), (32_000.0, 2)] {
            let [early, late] = simulate_driven(&robot, &hydraulic(substeps), rate, limits)?;
            println!(
                "| hydraulic | {limits} | {rate} | {substeps} | {:.2e} | {:.2e} | {:.2e} |",
                max(&early.0, &reference[0].0),
                max(&late.0, &reference[1].0),
                max(&late.1, &reference[1].1)
            );
        }
        let reference = simulate_driven(&robot, &ActuatorConfig::Valve {}, 64_000.0, limits)?;
        for rate in [2000.0, 8000.0] {
            let [early, late] = simulate_driven(&robot, &ActuatorConfig::Valve {}, rate, limits)?;
            println!(
                "| valve 5 ms | {limits} | {rate} | - | {:.2e} | {:.2e} | {:.2e} |",
                max(&early.0, &reference[0].0),
                max(&late.0, &reference[1].0),
                max(&late.1, &reference[1].1)
            );
        }
    }
    println!("\nClosed loop under sarcos, fast figure-8, seed 1: RMS task error (mm) by plant rate\n");
    println!("| law | 2000 Hz | 4000 Hz | 8000 Hz | 16000 Hz |");
    println!("|---|---|---|---|---|");
    for law in [Law::VelInt, Law::Acc1, Law::Khatib] {
        let mut row = format!("| {law} |");
        for rate in [2000.0, 4000.0, 8000.0, 16_000.0] {
            let mut condition = Condition::sarcos();
            condition.plant.rate_hz = rate;
            let config = ExperimentConfig::new(&robot, law, TrajectoryConfig::figure8(2.0), condition)?;
            let rms = run_experiment(&robot, &config, None)?.metrics.rms_error;
            row += &rms.map_or(" diverged |".to_string(), |e| format!(" {:.4} |", 1e3 * e));
        }
        println!("{row}");
    }
    Ok(())
}
