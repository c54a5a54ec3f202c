//! Times one step of law 6 (`Khatib`) the way the Pinocchio kit times its `khatib_step` (Khatib's law written on
//! Pinocchio: `shared/anchors/pinocchio-bench`), and prints the kit's line with `taskspace` in place of
//! `pinocchio`; `scripts/bench-vs-pinocchio.sh` puts the two side by side.
//!
//! ```text
//! cargo run --release -p taskspace-controllers --example khatib_step -- URDF FRAME [N]
//! ```
//!
//! The same task and gains as the kit: the 3-D position of FRAME, `x_d = (0.4, 0.1, 0.5)` at rest
//! (`ẋ_d = ẍ_d = 0`), `K_p = 100`, `K_d = 20`, `K_{q,d} = 2`, `α = 5`, `K_w = 1`, `q_rest = 0`; the law's default
//! regularisation. The same states: N samples (default 100000) of the kit's generator, seed and ranges
//! (`taskspace-dynamics/benches/common`); a warm-up on min(N, 2000) samples, then PASSES passes (default 9, env
//! `TASKSPACE_BENCH_PASSES` or `PINOCCHIO_BENCH_PASSES`, at least 7), min and median of the passes' mean ns per
//! step. The law's step does everything the kit's does (`M`, `nle`, `J`, `J̇ q̇`, the two factorisations) and
//! also checks its inputs and its torque for finiteness, as every step of the library does.

#[path = "../../dynamics/benches/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use taskspace_controllers::{Gains, Khatib, StepInput, Task, TaskController};
use taskspace_dynamics::Model;

fn usage(msg: &str) -> ExitCode {
    eprintln!("khatib_step: {msg}");
    eprintln!("usage: khatib_step URDF_PATH FRAME_NAME [N]   (N = samples per pass, default 100000)");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if !(2..=3).contains(&args.len()) {
        return usage("expected 2 or 3 arguments");
    }
    let (urdf, frame) = (&args[0], &args[1]);
    let n: usize = match args.get(2).map(|s| s.parse::<usize>()) {
        None => 100_000,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => return usage(&format!("N must be a positive integer, got '{}'", args[2])),
    };
    let passes_var = std::env::var("TASKSPACE_BENCH_PASSES").or_else(|_| std::env::var("PINOCCHIO_BENCH_PASSES"));
    let passes: usize = match passes_var {
        Err(_) => 9,
        Ok(s) => match s.parse::<usize>() {
            Ok(p) if p >= 7 => p,
            _ => return usage(&format!("the number of passes must be an integer >= 7, got '{s}'")),
        },
    };
    let model = match Model::from_urdf_file(urdf) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("khatib_step: {e}");
            return ExitCode::from(1);
        }
    };
    let nv = model.nv();
    let samples = common::make_samples(&model, n, common::KIT_SEED);
    let gains = Gains { kp: 100.0, kd: 20.0, kqd: vec![2.0; nv], alpha: 5.0, kw: vec![1.0; nv], ..Gains::uniform(nv) };
    let mut law = match Khatib::new(model, Task::position(frame.as_str()), gains) {
        Ok(law) => law,
        Err(e) => {
            eprintln!("khatib_step: {e}");
            return ExitCode::from(1);
        }
    };
    let (x_d, zero) = ([0.4, 0.1, 0.5], [0.0; 3]);
    let mut tau = vec![0.0; nv];
    let mut checksum = 0.0;
    let mut step = |i: usize, checksum: &mut f64| {
        let input = StepInput {
            q: black_box(samples.q(i)),
            qdot: black_box(samples.v(i)),
            x_d: &x_d,
            xdot_d: &zero,
            xddot_d: &zero,
            dt: 1e-3,
            feedback: None,
            terms: None,
        };
        law.step(&input, &mut tau).expect("step");
        *checksum += black_box(&tau)[0];
    };
    for i in 0..n.min(2000) {
        step(i, &mut checksum);
    }
    let mut means = Vec::with_capacity(passes);
    for _ in 0..passes {
        let t0 = Instant::now();
        for i in 0..n {
            step(i, &mut checksum);
        }
        means.push(t0.elapsed().as_secs_f64() * 1e9 / n as f64);
    }
    means.sort_by(f64::total_cmp);
    let m = means.len();
    let median = if m % 2 == 1 { means[m / 2] } else { 0.5 * (means[m / 2 - 1] + means[m / 2]) };
    println!("taskspace khatib_step {:.1} {:.1}", means[0], median);
    eprintln!("[taskspace-bench] khatib_step on {urdf} frame {frame}: N={n} passes={passes} checksum {checksum:.5e}");
    ExitCode::SUCCESS
}
