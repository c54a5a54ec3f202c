//! Inertial parameter identification of the default arm from simulated noisy data (the paper's Section IV):
//! least squares on the base parameters against the physically consistent log-Cholesky estimate.
//!
//! ```text
//! cargo run --release --example identify
//! cargo run --release --example identify -- 7 0.5     # seed, torque noise (N m)
//! ```

use taskspace::sim::identification::{summarize, IdentificationConfig};
use taskspace::sim::Robot;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mut config = IdentificationConfig::default();
    if let Some(seed) = args.next() {
        config.seed = seed.parse()?;
    }
    if let Some(noise) = args.next() {
        config.data.torque_noise_std = noise.parse()?;
    }
    let robot = Robot::default_arm();
    let d = &config.data;
    println!(
        "noise: q {} rad, q̇ {} rad/s, τ {} N m; valve lag {} s; {} s at {} Hz, filter {} Hz; seed {}",
        d.q_noise_std, d.v_noise_std, d.torque_noise_std, d.plant.valve_time_constant, d.duration, d.control_rate_hz,
        d.filter_cutoff_hz, config.seed
    );
    let summary = summarize(&robot, &config, 4.0)?;
    println!("base parameters: {} of {}", summary.base_parameters, summary.parameters);
    let mut conds = summary.candidate_condition_numbers.clone();
    conds.sort_by(f64::total_cmp);
    println!(
        "excitation: condition number {:.1} (training), {:.1} (held-out); {} candidates from {:.1} to {:.1}",
        summary.condition_number,
        summary.validation_condition_number,
        conds.len(),
        conds[0],
        conds[conds.len() - 1]
    );
    println!("samples: {} training, {} held-out", summary.training_samples, summary.held_out_samples);
    println!();
    println!("| estimate | held-out τ RMS (N m) | base param. error | inertial param. error | inconsistent bodies | min eig M along figure-8 | non-PD fraction |");
    println!("|---|---|---|---|---|---|---|");
    for (e, inconsistent) in summary.evaluations.iter().zip(&summary.inconsistent_bodies) {
        println!(
            "| {} | {:.4} | {:.4} | {:.4} | {inconsistent} | {:.3e} | {:.3} |",
            e.name, e.torque_rms, e.base_parameter_error, e.inertial_parameter_error, e.mass_matrix_min_eigenvalue,
            e.non_positive_definite_fraction
        );
    }
    Ok(())
}
