//! The paper's experiment: a law (or all eight) tracks the figure-8 on the default arm (or any robot) at 8, 4 and
//! 2 s per cycle under a condition, and prints the RMS task error like the paper's Table I.
//!
//! ```text
//! cargo run --release --example figure8 -- khatib
//! cargo run --release --example figure8 -- all --condition hydraulic
//! cargo run --release --example figure8 -- all --robot panda
//! cargo run --release --example figure8 -- all --urdf models/iiwa.urdf --frame lbr_iiwa_link_7 --offset 0,0,0.1 --rest 0,0.5236,0,-1.5708,0,1.0472,0
//! cargo run --release --example figure8 -- acc2 --speed fast --mcap acc2.mcap
//! cargo run --release --example figure8 -- all --condition hydraulic --gains gains.json
//! cargo run --release --example figure8 -- all --engine rapier
//! cargo run --release --example figure8 -- --help
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;

#[path = "common/robot_args.rs"]
mod robot_args;
use indicatif::{ProgressBar, ProgressStyle};
use taskspace::controllers::{Gains, Law};
use taskspace::sim::{
    gains_file::GainsFile, robot::BUNDLED_PREFIX, run_experiment, run_table, Condition, ControllerModel, Engine, ExperimentConfig,
    Robot, Table, TableEntry, TrajectoryConfig, VisionConfig, PAPER_PERIODS,
};

const LAWS_HELP: &str = "The law: a short name or the paper's number, or `all` for the whole table.
  1 vel-int  velocity based, with joint velocity integration (14)
  2 vel      velocity based, without integration (19)
  3 hsu      Hsu's acceleration based control (20)
  4 acc1     simplified acceleration based, M premultiplies the null space (32)
  5 acc2     simplified acceleration based, no M on the null space (38)
  6 khatib   Khatib's operational space control (53)
  7 dyn1     dynamical decoupling, no M on the null space (55)
  8 dyn2     dynamical decoupling, M premultiplies the null space (61)";

/// Figure-8 tracking on the default arm (or any robot) with the eight laws of Nakanishi et al. (2005).
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    #[arg(help = LAWS_HELP, long_help = LAWS_HELP)]
    law: String,
    /// Speed: slow (8 s/cycle), medium (4 s), fast (2 s), all, or a period in seconds.
    #[arg(long, default_value = "all")]
    speed: String,
    /// Condition preset: ideal, hydraulic, identified-ls, identified-consistent, contact or sarcos.
    #[arg(long, default_value = "ideal")]
    condition: String,
    /// Physics engine: native (this project's ABA and RK4) or rapier (semi-implicit Euler); default: the
    /// condition's (native, except for `contact`).
    #[arg(long)]
    engine: Option<String>,
    /// Seed of the model error and the sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write an MCAP log of the run (one speed only).
    #[arg(long)]
    mcap: Option<PathBuf>,
    /// Task stiffness K_p; K_d follows as 2 sqrt(K_p) unless given.
    #[arg(long, conflicts_with = "gains")]
    kp: Option<f64>,
    /// Task damping K_d.
    #[arg(long, conflicts_with = "gains")]
    kd: Option<f64>,
    /// Posture gradient step alpha.
    #[arg(long, conflicts_with = "gains")]
    alpha: Option<f64>,
    /// Tuned gains from a gains file (`python -m taskspace tune`) or a bundled one (`bundled:sarcos-hydraulic`):
    /// one holding every law run, or one per law (repeat the option). Each file must be tuned for this robot,
    /// and each must hold a law that runs.
    #[arg(long, value_name = "FILE")]
    gains: Vec<PathBuf>,
    /// Control rate in Hz (a divisor of the plant rate).
    #[arg(long)]
    control_rate: Option<f64>,
    /// Valve time constant in seconds (0: no lag).
    #[arg(long)]
    valve_lag: Option<f64>,
    /// Relative model error of the controller's inertial parameters, in [0, 1).
    #[arg(long)]
    model_error: Option<f64>,
    /// Joint position noise (rad, standard deviation).
    #[arg(long)]
    q_noise: Option<f64>,
    /// Joint velocity noise (rad/s, standard deviation).
    #[arg(long)]
    v_noise: Option<f64>,
    /// Multiplier of the joint friction (the URDF's, or the condition's floor where the URDF has less; 0: none).
    #[arg(long)]
    friction: Option<f64>,
    /// Measure joint velocities by differences of the noisy positions instead of a velocity sensor.
    #[arg(long)]
    velocity_from_differences: bool,
    /// Task-space feedback from a slow position sensor at this rate (Hz, e.g. 60 for vision).
    #[arg(long)]
    vision: Option<f64>,
    /// Latency of the task-space sensor (s).
    #[arg(long, default_value_t = 0.0, requires = "vision")]
    vision_delay: f64,
    /// Position noise of the task-space sensor (m, standard deviation).
    #[arg(long, default_value_t = 0.0, requires = "vision")]
    vision_noise: f64,
    /// The controller's model from a second URDF (same joints) instead of the condition's.
    #[arg(long, conflicts_with = "model_error")]
    controller_urdf: Option<String>,
    /// Folder where `all` saves the table as Markdown, CSV and JSON.
    #[arg(long, default_value = "results")]
    out: PathBuf,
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

fn periods(speed: &str) -> Result<Vec<f64>, String> {
    Ok(match speed {
        "all" => PAPER_PERIODS.to_vec(),
        "slow" => vec![8.0],
        "medium" => vec![4.0],
        "fast" => vec![2.0],
        other => match other.parse::<f64>() {
            Ok(p) if p.is_finite() && p > 0.0 => vec![p],
            _ => return Err(format!("unknown speed '{other}' (slow, medium, fast, all, or a period in seconds)")),
        },
    })
}

fn condition(args: &Args) -> Result<Condition, Box<dyn std::error::Error>> {
    let mut c = Condition::preset(&args.condition)?;
    if let Some(engine) = &args.engine {
        c.engine = Engine::parse(engine)?;
    }
    if let Some(rate) = args.control_rate {
        c.control_rate_hz = rate;
    }
    if let Some(lag) = args.valve_lag {
        c.plant.valve_time_constant = lag;
    }
    if let Some(magnitude) = args.model_error {
        c.controller_model = if magnitude == 0.0 { ControllerModel::Exact {} } else { ControllerModel::Perturbed { magnitude } };
    }
    if let Some(s) = args.q_noise {
        c.sensors.q_noise_std = s;
    }
    if let Some(s) = args.v_noise {
        c.sensors.v_noise_std = s;
    }
    if let Some(f) = args.friction {
        c.plant.friction_scale = f;
    }
    if args.velocity_from_differences {
        c.sensors.velocity_from_differences = true;
    }
    if let Some(rate_hz) = args.vision {
        c.sensors.vision = Some(VisionConfig { rate_hz, delay: args.vision_delay, noise_std: args.vision_noise });
    }
    if let Some(path) = &args.controller_urdf {
        c.controller_model = ControllerModel::Urdf { path: path.clone() };
    }
    c.validate()?;
    Ok(c)
}

/// The robot's default gains (the SL gains on the default arm, derived from the robot on any other) with the
/// options' overrides.
fn gains(args: &Args, robot: &Robot) -> Result<Gains, Box<dyn std::error::Error>> {
    let mut g = robot.default_gains()?;
    if let Some(kp) = args.kp {
        g = g.with_task_stiffness(kp);
    }
    if let Some(kd) = args.kd {
        g.kd = kd;
    }
    if let Some(alpha) = args.alpha {
        g.alpha = alpha;
    }
    g.validate(robot.model.nv())?;
    Ok(g)
}

/// The gains of each law in `laws` from the gains files `paths`, each checked against `robot`
/// ([`GainsFile::gains_for`]): every law must be in exactly one file, and every file must hold a law that runs.
/// Errors name the file and the field.
fn tuned_gains(paths: &[PathBuf], robot: &Robot, laws: &[Law]) -> Result<BTreeMap<Law, Gains>, Box<dyn std::error::Error>> {
    let description = robot.description();
    let named = |path: &Path, e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let mut files = Vec::new();
    for path in paths {
        let shown = path.display().to_string();
        let file = if shown.starts_with(BUNDLED_PREFIX) {
            GainsFile::bundled(&shown)?
        } else {
            GainsFile::from_json(&std::fs::read_to_string(path).map_err(|e| named(path, &e))?, &shown)?
        };
        files.push((path, file));
    }
    let mut out = BTreeMap::new();
    for &law in laws {
        let holding: Vec<_> = files.iter().filter(|(_, f)| f.laws.contains_key(&law)).collect();
        let (path, file) = match holding.as_slice() {
            [one] => *one,
            [] => {
                let held: Vec<_> = files.iter().map(|(p, f)| format!("{} holds {}", p.display(), short_names(f))).collect();
                return Err(format!("no gains file holds laws.{law}: {}", held.join("; ")).into());
            }
            _ => {
                let which: Vec<_> = holding.iter().map(|(p, _)| p.to_path_buf()).collect();
                return Err(format!("laws.{law} is in more than one gains file: {}", list(&which)).into());
            }
        };
        let gains = file.gains_for(law, &description).map_err(|e| named(path, &e))?;
        gains.validate(robot.model.nv()).map_err(|e| named(path, &format!("laws.{law}.gains: {e}")))?;
        eprintln!("{law}: gains from {} (tuned under `{}`, training seeds {:?})", path.display(), file.condition.name, file.train_seeds);
        out.insert(law, gains);
    }
    for (path, file) in &files {
        if !file.laws.keys().any(|law| laws.contains(law)) {
            return Err(named(path, &format!("laws: holds {} only, no law that runs", short_names(file))).into());
        }
    }
    Ok(out)
}

fn short_names(file: &GainsFile) -> String {
    file.laws.keys().map(|l| l.short_name()).collect::<Vec<_>>().join(", ")
}

fn list(paths: &[PathBuf]) -> String {
    paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
}

fn progress(len: usize) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed}").unwrap_or_else(|_| ProgressStyle::default_bar()));
    bar
}

fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let periods = periods(&args.speed)?;
    let condition = condition(&args)?;
    let robot = args.robot.robot()?;
    let gains = gains(&args, &robot)?;
    let laws: Vec<Law> = if args.law == "all" { Law::all().to_vec() } else { vec![args.law.parse::<Law>()?] };
    let tuned = if args.gains.is_empty() { BTreeMap::new() } else { tuned_gains(&args.gains, &robot, &laws)? };
    if args.mcap.is_some() && (laws.len() != 1 || periods.len() != 1) {
        return Err("--mcap logs one run: give one law and one --speed".into());
    }
    if let Some(path) = &args.mcap {
        let config = ExperimentConfig {
            robot: robot.description(),
            law: laws[0],
            trajectory: TrajectoryConfig::figure8(periods[0]),
            condition: condition.clone(),
            gains: tuned.get(&laws[0]).unwrap_or(&gains).clone(),
            seed: args.seed,
        };
        let result = run_experiment(&robot, &config, Some(path.clone()))?;
        let entries = vec![TableEntry { law: laws[0], period: periods[0], metrics: result.metrics }];
        let table = Table { robot: config.robot, condition, gains, gains_by_law: tuned, seed: args.seed, entries };
        println!("{}", table.to_markdown());
        println!("log written to {}", path.display());
        return Ok(());
    }
    let bar = progress(laws.len() * periods.len());
    let table = if tuned.is_empty() {
        run_table(&robot, &condition, &gains, args.seed, &laws, &periods, &|| bar.inc(1))?
    } else {
        // Each law with its own tuned gains, recorded in the table's `gains_by_law`.
        let mut entries = Vec::new();
        for (&law, law_gains) in &tuned {
            entries.extend(run_table(&robot, &condition, law_gains, args.seed, &[law], &periods, &|| bar.inc(1))?.entries);
        }
        Table { robot: robot.description(), condition: condition.clone(), gains, gains_by_law: tuned, seed: args.seed, entries }
    };
    bar.finish_and_clear();
    println!("{}", table.to_markdown());
    if args.law == "all" {
        std::fs::create_dir_all(&args.out)?;
        let stem = args.out.join(format!("table-{}", condition.name));
        for (ext, text) in [("md", table.to_markdown()), ("csv", table.to_csv()), ("json", table.to_json())] {
            let path = stem.with_extension(ext);
            std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        println!("saved {}.{{md,csv,json}}", stem.display());
    }
    Ok(())
}
