//! Actuator characterisation on the bench: one joint's torque step response and its closed-loop torque
//! bandwidth by a chirp, with the joint blocked and moving against the arm's inertia about it (the other joints
//! locked at the rest posture), under a condition's actuator (default `sarcos`, the hydraulic servo).
//!
//! ```text
//! cargo run --release --example actuator -- --joint 3
//! cargo run --release --example actuator -- --joint all --condition hydraulic
//! cargo run --release --example actuator -- --joint 0 --speed 0.5 --json joint0.json
//! cargo run --release --example actuator -- --robot panda     # the actuators sized for another arm
//! ```
//!
//! `--json` writes the Bode data (frequency, magnitude, phase) and the step responses for plotting. From
//! Python, `ts.characterise(3, "blocked", condition="sarcos")` runs the same bench and
//! `taskspace.analysis.bode_figure` draws the Bode diagram. Under a hydraulic actuator the header states the
//! servo's design (`HydraulicConfig::servo_design`: the linear blocked loop's bandwidth, overshoot and peak).

use std::process::ExitCode;

use clap::Parser;
use taskspace::sim::{characterise, ActuatorConfig, BenchConfig, Characterisation, Condition, Load};

#[path = "common/robot_args.rs"]
mod robot_args;

/// Torque step response and closed-loop torque bandwidth of a joint actuator of the default arm (or any robot).
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    /// The joint: its index (0 = the first), its name, or `all`.
    #[arg(long, default_value = "all")]
    joint: String,
    /// Condition preset whose plant (actuator, rate, saturation) is measured.
    #[arg(long, default_value = "sarcos")]
    condition: String,
    /// Step and chirp amplitude as a fraction of the joint's effort limit.
    #[arg(long, default_value_t = 0.1)]
    amplitude: f64,
    /// Also measure the joint driven through its range at this fraction of its velocity limit.
    #[arg(long)]
    speed: Option<f64>,
    /// Write the measurements (step responses and Bode data) as JSON.
    #[arg(long)]
    json: Option<std::path::PathBuf>,
    #[command(flatten)]
    robot: robot_args::RobotArgs,
}

fn hz(c: &Characterisation) -> String {
    match c.bandwidth_hz {
        Some(f) => format!("{f:.1}"),
        None if c.magnitude[0] < std::f64::consts::FRAC_1_SQRT_2 => format!("< {:.1}", c.frequency_hz[0]),
        None => format!("> {:.0}", c.frequency_hz[c.frequency_hz.len() - 1]),
    }
}

fn run(args: &Args) -> Result<(), String> {
    let robot = args.robot.robot().map_err(|e| e.to_string())?;
    let condition = Condition::preset(&args.condition).map_err(|e| e.to_string())?;
    let n = robot.model.nv();
    let joints: Vec<usize> = if args.joint == "all" {
        (0..n).collect()
    } else if let Ok(i) = args.joint.parse::<usize>() {
        vec![i]
    } else {
        vec![robot.model.joint_index(&args.joint).map_err(|e| e.to_string())?]
    };
    let bench = BenchConfig { amplitude: args.amplitude, ..BenchConfig::default() };
    println!(
        "Torque loop of the `{}` actuator on {}, amplitude {} of the effort limit, chirp {}-{} Hz over {} s",
        args.condition, robot.name, args.amplitude, bench.start_hz, bench.end_hz, bench.duration
    );
    if let ActuatorConfig::Hydraulic(h) = &condition.plant.actuator {
        let d = h.servo_design().map_err(|e| e.to_string())?;
        println!(
            "servo design for {} Hz (spool {} Hz, servo {} Hz): loop gain {:.3} x 2π f_b, model bandwidth {:.1} Hz, overshoot {:.1} %, peak {:.3}",
            h.torque_bandwidth_hz,
            h.spool_frequency_hz,
            h.servo_rate_hz,
            d.loop_gain / (2.0 * std::f64::consts::PI * h.torque_bandwidth_hz),
            d.bandwidth_hz,
            100.0 * d.overshoot,
            d.peak_magnitude
        );
    }
    println!();
    let speed_column = args.speed.map(|s| format!(" driven at {s} q̇_max: bandwidth (Hz) |")).unwrap_or_default();
    println!(
        "| joint | blocked: rise time 10-90 % (ms) | overshoot (%) | bandwidth (Hz) | moving against J = M_ii (kg m²) | bandwidth (Hz) |{speed_column}"
    );
    println!("|---|---|---|---|---|---|{}", if args.speed.is_some() { "---|" } else { "" });
    let mut all: Vec<(String, Characterisation)> = Vec::new();
    for &i in &joints {
        let measure = |load| characterise(&robot.model, &condition.plant, &robot.rest, i, load, &bench).map_err(|e| e.to_string());
        let blocked = measure(Load::Blocked {})?;
        let moving = measure(Load::Inertia { inertia: None })?;
        let driven = match args.speed {
            Some(s) => Some(measure(Load::Driven { speed: s * robot.model.joints()[i].limits.velocity })?),
            None => None,
        };
        let driven_cell = driven.as_ref().map(|d| format!(" {} |", hz(d))).unwrap_or_default();
        println!(
            "| {} | {} | {:.1} | {} | {:.4} | {} |{driven_cell}",
            blocked.joint,
            blocked.rise_time.map_or("-".into(), |r| format!("{:.2}", 1e3 * r)),
            100.0 * blocked.overshoot,
            hz(&blocked),
            moving.inertia,
            hz(&moving),
        );
        all.push(("blocked".into(), blocked));
        all.push(("moving".into(), moving));
        if let Some(d) = driven {
            all.push(("driven".into(), d));
        }
    }
    if let Some(path) = &args.json {
        let json = serde_json::to_string(&all).map_err(|e| e.to_string())?;
        std::fs::write(path, json).map_err(|e| format!("{}: {e}", path.display()))?;
        println!("\nsaved {}", path.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
