//! Convergence study of the plant integrators: the passive default arm (no torque, friction or limits) falls
//! from its rest posture for 1 s; each integrator at each rate is compared with RK4 at 20 kHz. Prints the
//! largest joint-position error at t = 1 s, the relative energy drift and the cost in dynamics evaluations.
//!
//! Second study: the plant with the electro-hydraulic servo of the `sarcos` preset (RK4 for the arm, the
//! staggered exact-spool / linearly implicit pressure scheme for the actuator), the arm held against gravity
//! from its rest posture and driven by 10 % of each joint's effort at 3 Hz for 0.5 s; every plant rate and
//! pressure substep count against the same plant at 64 kHz with 8 substeps: the joint-position error and the
//! delivered-torque error at 0.5 s (the servo samples at its 2 kHz in every run, so only the integration differs).
//!
//! ```text
//! cargo run --release -p taskspace-sim --example convergence
//! ```

use taskspace_sim::{ActuatorConfig, HydraulicConfig, Integrator, JointLimitMode, NativePlant, Plant, PlantConfig, Robot};

/// The hydraulic plant at `rate_hz` with `substeps` pressure substeps: `(q, τ)` at 0.5 s.
fn simulate_hydraulic(robot: &Robot, rate_hz: f64, substeps: usize) -> Result<(Vec<f64>, Vec<f64>), taskspace_sim::SimError> {
    let actuator = HydraulicConfig { substeps, ..HydraulicConfig::default() };
    let config = PlantConfig {
        actuator: ActuatorConfig::Hydraulic(actuator),
        rate_hz,
        valve_time_constant: 0.0,
        ..PlantConfig::default()
    };
    let n = robot.model.nv();
    let mut plant = NativePlant::new(robot.model.clone(), config)?;
    let mut data = taskspace_dynamics::Data::new(&robot.model);
    let hold = taskspace_dynamics::gravity(&robot.model, &mut data, &robot.rest)?.as_slice().to_vec();
    plant.reset(&robot.rest, &vec![0.0; n], &hold)?;
    let effort: Vec<f64> = robot.model.joints().iter().map(|j| j.limits.effort).collect();
    let mut command = vec![0.0; n];
    // 2 ms control periods: every rate lands on the same instants.
    for k in 0..250 {
        let t = k as f64 * 0.002;
        for i in 0..n {
            command[i] = hold[i] + 0.1 * effort[i] * (2.0 * std::f64::consts::PI * 3.0 * t).sin();
        }
        plant.advance(&command, 0.002)?;
    }
    Ok((plant.q().to_vec(), plant.applied_torque().to_vec()))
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
    let (q_ref, tau_ref) = simulate_hydraulic(&robot, 64_000.0, 8)?;
    println!("\nHydraulic servo (sarcos actuator), against 64 kHz with 8 substeps:\n");
    println!("| plant rate (Hz) | pressure substeps | max |q - q_ref| at 0.5 s (rad) | max |τ - τ_ref| at 0.5 s (N m) |");
    println!("|---|---|---|---|");
    for (rate, substeps) in [(2000.0, 1), (2000.0, 4), (4000.0, 4), (8000.0, 4), (16_000.0, 4), (32_000.0, 4)] {
        let (q, tau) = simulate_hydraulic(&robot, rate, substeps)?;
        let max = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        println!("| {rate} | {substeps} | {:.3e} | {:.3e} |", max(&q, &q_ref), max(&tau, &tau_ref));
    }
    Ok(())
}
