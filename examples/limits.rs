//! Joint limits as constraints: each law plain (its command saturated by the plant after the fact) and
//! constrained (`Condition::constrained`: its command made the closest one, in the law's metric, that respects
//! the torque, velocity and position limits, by a QP), on two scenarios that reach the limits:
//!
//! - `figure8`: the paper's figure-8 made `--scale` times larger (default 2.5: 0.5 m x 0.25 m) at `--period`
//!   seconds a cycle (default 4) under `ideal`, which drives a joint into its position limit (on the default
//!   arm the shoulder adduction R_SAA past its upper limit, and the elbow), at speeds within the velocity
//!   limits. A larger figure-8 rather than a rest posture near a limit: the rest posture's check refuses one
//!   near a limit, and the posture cost would hold the arm there, while the larger figure-8 meets the limit
//!   partway through each cycle and leaves it again, as a task pushed beyond the arm's range does.
//! - `contact`: the `contact` condition (rapier): a box blocks the hand on the right lobe of the medium (4 s)
//!   figure-8 until 7 s; the law's torque grows against it.
//!
//! For each law and variant the table gives the RMS task error over the measured cycles, the time beyond the
//! joint position and velocity limits with the worst excess (and its joint), the torque saturation time (the
//! fraction of the control periods in which the plant clipped the command) and the outcome: a divergence, or a
//! step whose limits the QP could not satisfy ("QP infeasible"), ends the run and is shown as such.
//!
//! ```text
//! cargo run --release --example limits
//! cargo run --release --example limits -- --laws all --robot panda
//! ```

use std::process::ExitCode;

use clap::Parser;

#[path = "common/robot_args.rs"]
mod robot_args;
use taskspace::controllers::Law;
use taskspace::sim::{run_experiment, Condition, ExperimentConfig, LimitConstraints, LimitExcess, Metrics, Robot, TrajectoryConfig};

/// Plain laws (saturated by the plant) against their constrained variants, on a figure-8 into a joint limit
/// and against an obstacle.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    /// Laws by short name (vel-int, vel, hsu, acc1, acc2, khatib, dyn1, dyn2) or paper number,
    /// comma-separated, or `all`. The default is one velocity-level (vel), one acceleration-level (acc2) and
    /// one dynamics-level law (khatib).
    #[arg(long, default_value = "vel,acc2,khatib")]
    laws: String,
    /// Scenarios, comma-separated: figure8 (a larger figure-8 into a joint limit), contact (the obstacle).
    #[arg(long, default_value = "figure8,contact")]
    scenarios: String,
    /// Size of the figure8 scenario's figure-8 as a multiple of the paper's 0.2 m x 0.1 m.
    #[arg(long, default_value_t = 3.3)]
    scale: f64,
    /// Seconds per cycle of the figure8 scenario's figure-8 (the contact scenario's is 4, its obstacle's).
    #[arg(long, default_value_t = 4.0)]
    period: f64,
    /// The braking deceleration the constrained laws keep in reserve before a position limit, rad/s².
    #[arg(long, default_value_t = LimitConstraints::DEFAULT_BRAKING)]
    braking: f64,
    /// The plant's torque saturation as multiples of the URDF effort limits, comma-separated: each scenario runs
    /// at each (both variants; the constrained law's torque limits are these). The default 0.3 makes the plain
    /// laws saturate.
    #[arg(long, value_delimiter = ',', default_value = "1,0.3")]
    torque_scale: Vec<f64>,
    #[command(flatten)]
    robot: robot_args::RobotArgs,
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// One row of the table: which run, and its metrics (or why it could not run).
struct Row {
    scenario: &'static str,
    torque_scale: f64,
    law: Law,
    constrained: bool,
    metrics: Result<Metrics, String>,
}

fn scenario(name: &str, args: &Args) -> Result<(&'static str, TrajectoryConfig, Condition), String> {
    match name {
        "figure8" => {
            let trajectory = TrajectoryConfig::Figure8 {
                half_width: 0.1 * args.scale,
                half_height: 0.05 * args.scale,
                period: args.period,
                cycles: 2,
                plane: None,
            };
            Ok(("figure8", trajectory, Condition::ideal()))
        }
        "contact" => Ok(("contact", TrajectoryConfig::figure8(4.0), Condition::contact())),
        other => Err(format!("unknown scenario '{other}' (figure8 or contact)")),
    }
}

fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let laws: Vec<Law> = if args.laws == "all" {
        Law::all().to_vec()
    } else {
        args.laws.split(',').map(|l| l.trim().parse::<Law>()).collect::<Result<_, _>>()?
    };
    let robot = args.robot.robot()?;
    let mut runs = Vec::new();
    for name in args.scenarios.split(',') {
        let (scenario, trajectory, base) = scenario(name.trim(), &args)?;
        for &torque_scale in &args.torque_scale {
            for &law in &laws {
                for constrained in [false, true] {
                    let mut condition = base.clone();
                    condition.plant.torque_limit_scale = torque_scale;
                    condition.constrained = constrained.then_some(LimitConstraints { braking: args.braking });
                    condition.validate()?;
                    let config = ExperimentConfig::new(&robot, law, trajectory.clone(), condition)?;
                    runs.push((scenario, torque_scale, law, constrained, config));
                }
            }
        }
    }
    // Two runs at a time (each is independent and seeded), in the order of the table.
    let mut rows: Vec<Row> = Vec::new();
    for chunk in runs.chunks(2) {
        let done: Vec<Row> = std::thread::scope(|scope| {
            let handles: Vec<_> = chunk
                .iter()
                .map(|(scenario, torque_scale, law, constrained, config)| {
                    let robot: &Robot = &robot;
                    scope.spawn(move || Row {
                        scenario,
                        torque_scale: *torque_scale,
                        law: *law,
                        constrained: *constrained,
                        metrics: run_experiment(robot, config, None).map(|r| r.metrics).map_err(|e| e.to_string()),
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().expect("a run panicked")).collect()
        });
        rows.extend(done);
    }

    println!(
        "Robot `{}`; figure8: {:.2} m x {:.2} m at {} s/cycle (ideal); contact: the `contact` condition (rapier), 4 s/cycle; \
         torque saturation (τ_max) at the given multiple of the URDF efforts; constrained braking {} rad/s²\n",
        robot.urdf_source,
        0.2 * args.scale,
        0.1 * args.scale,
        args.period,
        args.braking
    );
    println!("| scenario | τ_max | law | variant | RMS error [mm] | beyond position limits | beyond velocity limits | torque saturation | outcome |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for row in &rows {
        let variant = if row.constrained { "constrained" } else { "plain" };
        let law = format!("{}) {}", row.law.paper_number(), row.law);
        match &row.metrics {
            Ok(m) => println!(
                "| {} | {} x effort | {law} | {variant} | {} | {} | {} | {:.1} % | {} |",
                row.scenario,
                row.torque_scale,
                m.rms_error.map_or("-".into(), |e| format!("{:.2}", 1e3 * e)),
                excess(&m.limits.position, "rad"),
                excess(&m.limits.velocity, "rad/s"),
                100.0 * m.torque_saturation,
                outcome(m),
            ),
            Err(e) => println!("| {} | {} x effort | {law} | {variant} | | | | | error: {e} |", row.scenario, row.torque_scale),
        }
    }
    Ok(())
}

/// `time s, worst unit (joint)`, or `within`.
fn excess(e: &LimitExcess, unit: &str) -> String {
    match &e.joint {
        None => "within".into(),
        Some(joint) => format!("{:.2} s, {:.1e} {unit} ({joint})", e.time, e.excess),
    }
}

/// `ok`, `QP infeasible at t s` (a constrained step found no command within the limits) or `diverged at t s`.
fn outcome(m: &Metrics) -> String {
    match (m.diverged_at, &m.divergence) {
        (None, _) => "ok".into(),
        (Some(t), Some(why)) if why.starts_with("controller: no command respects the limits") => {
            format!("QP infeasible at {t:.2} s: {}", why.trim_start_matches("controller: no command respects the limits: "))
        }
        (Some(t), why) => format!("diverged at {t:.2} s: {}", why.as_deref().unwrap_or("?")),
    }
}
