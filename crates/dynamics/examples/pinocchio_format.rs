//! Times taskspace-dynamics the way the Pinocchio kit (`shared/anchors/pinocchio-bench`) times Pinocchio, and
//! prints the kit's lines with `taskspace` in place of `pinocchio`, so that the two can be put side by side
//! (`scripts/bench-vs-pinocchio.sh` does it in one go).
//!
//! ```text
//! cargo run --release -p taskspace-dynamics --example pinocchio_format -- URDF FRAME [N]
//! ```
//!
//! The method is the kit's (`bench.cpp`): N samples (default 100000) drawn once with the kit's generator, seed
//! and ranges (`benches/common`: bit-identical inputs on 1-DoF-joint models); each algorithm is warmed up on
//! min(N, 2000) samples, then run over all N samples in PASSES passes (default 9, at least 7; env
//! `TASKSPACE_BENCH_PASSES`, else `PINOCCHIO_BENCH_PASSES` like the kit); a pass gives its mean ns per call;
//! the min and the median over the passes are printed with one decimal. Every call adds one entry of its
//! result to a checksum (as the kit does) and passes the result through `black_box`.
//!
//! stdout, in the kit's order (its `khatib_step` is the example `khatib_step` of taskspace-controllers), then
//! one line more:
//! ```text
//! taskspace rnea          rnea(q, v, a)
//! taskspace crba          crba(q)                (full symmetric M; Pinocchio fills the upper triangle)
//! taskspace jacobians     joint_jacobians(q)     (includes forward kinematics)
//! taskspace frame_jacobian frame_jacobian(q, FRAME, LocalWorldAligned)
//! taskspace aba           aba(q, v, tau)
//! taskspace minverse      minverse(q)            (full symmetric M⁻¹)
//! taskspace fk            forward_kinematics(q)  (placements only)
//! taskspace nle           nle(q, v)
//! taskspace gravity       gravity(q)
//! taskspace all_terms     all_terms(q, v, FRAME)  (M, nle, the frame's placement, J and J̇ q̇; the kit's
//!                         computeAllTerms computes every joint's J, the CoM and the energies instead of J̇ q̇)
//! taskspace forward_dynamics forward_dynamics(q, v, tau)   (RNEA + CRBA + sparse LᵀL; not in the kit)
//! ```
//! stderr gets the model summary, the checksum and a self-check (`M aba + nle = tau`, and aba = forward_dynamics,
//! on sample 0); the exit code is 1 if it fails, 2 on bad arguments.

#[path = "../benches/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use taskspace_dynamics::{
    aba, all_terms, crba, forward_dynamics, forward_kinematics, frame_jacobian, gravity, joint_jacobians, minverse, nle, rnea,
    Data, Model, ReferenceFrame,
};

/// Runs `f(i)` over all samples `passes` times; prints `taskspace <name> <min> <median>` (ns per call).
fn bench(name: &str, n: usize, passes: usize, mut f: impl FnMut(usize)) {
    for i in 0..n.min(2000) {
        f(i); // warm-up
    }
    let mut means = Vec::with_capacity(passes);
    for _ in 0..passes {
        let t0 = Instant::now();
        for i in 0..n {
            f(i);
        }
        means.push(t0.elapsed().as_secs_f64() * 1e9 / n as f64);
    }
    means.sort_by(f64::total_cmp);
    let m = means.len();
    let median = if m % 2 == 1 { means[m / 2] } else { 0.5 * (means[m / 2 - 1] + means[m / 2]) };
    println!("taskspace {name} {:.1} {:.1}", means[0], median);
}

fn usage(msg: &str) -> ExitCode {
    eprintln!("pinocchio_format: {msg}");
    eprintln!("usage: pinocchio_format URDF_PATH FRAME_NAME [N]   (N = samples per pass, default 100000)");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if !(2..=3).contains(&args.len()) {
        return usage("expected 2 or 3 arguments");
    }
    let (urdf, frame_name) = (&args[0], &args[1]);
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
            eprintln!("pinocchio_format: {e}");
            return ExitCode::from(1);
        }
    };
    let fid = match model.frame_id(frame_name) {
        Ok(f) => f,
        Err(e) => {
            let names: Vec<&str> = model.frames().iter().map(|f| f.name.as_str()).collect();
            eprintln!("pinocchio_format: {e}; frames: {}", names.join(" "));
            return ExitCode::from(1);
        }
    };
    let nv = model.nv();
    if nv == 0 {
        eprintln!("pinocchio_format: {urdf} has no movable joint (nv = 0), nothing to time");
        return ExitCode::from(1);
    }
    if !common::generator_is_standard() {
        eprintln!("pinocchio_format: the sampling generator is not std::mt19937_64");
        return ExitCode::from(1);
    }
    let mut data = Data::new(&model);
    let s = common::make_samples(&model, n, common::KIT_SEED);
    eprintln!(
        "[taskspace-bench] model {}: nv={nv} frames={} frame={frame_name} N={n} passes={passes}",
        model.name(),
        model.frames().len()
    );

    let mut checksum = 0.0f64;
    let last = nv - 1;
    let d = &mut data;
    let m = &model;
    bench("rnea", n, passes, |i| {
        let r = rnea(m, d, black_box(s.q(i)), black_box(s.v(i)), black_box(s.a(i))).unwrap();
        checksum += black_box(r)[0];
    });
    bench("crba", n, passes, |i| {
        let r = crba(m, d, black_box(s.q(i))).unwrap();
        checksum += black_box(r)[(0, 0)];
    });
    bench("jacobians", n, passes, |i| {
        let r = joint_jacobians(m, d, black_box(s.q(i))).unwrap();
        checksum += black_box(r)[0].lin.x;
    });
    bench("frame_jacobian", n, passes, |i| {
        let r = frame_jacobian(m, d, black_box(s.q(i)), fid, ReferenceFrame::LocalWorldAligned).unwrap();
        checksum += black_box(r)[(0, 0)];
    });
    bench("aba", n, passes, |i| {
        let r = aba(m, d, black_box(s.q(i)), black_box(s.v(i)), black_box(s.tau(i))).unwrap();
        checksum += black_box(r)[0];
    });
    bench("minverse", n, passes, |i| {
        let r = minverse(m, d, black_box(s.q(i))).unwrap();
        checksum += black_box(r)[(0, 0)];
    });
    bench("fk", n, passes, |i| {
        forward_kinematics(m, d, black_box(s.q(i))).unwrap();
        checksum += black_box(d.joint_placements())[last].trans.x;
    });
    bench("nle", n, passes, |i| {
        let r = nle(m, d, black_box(s.q(i)), black_box(s.v(i))).unwrap();
        checksum += black_box(r)[0];
    });
    bench("gravity", n, passes, |i| {
        let r = gravity(m, d, black_box(s.q(i))).unwrap();
        checksum += black_box(r)[0];
    });
    // The kit's checksum covers these nine algorithms; on the same inputs it must agree to round-off.
    let kit_checksum = checksum;
    bench("all_terms", n, passes, |i| {
        let r = all_terms(m, d, black_box(s.q(i)), black_box(s.v(i)), fid).unwrap();
        checksum += black_box(r.mass_matrix)[(0, 0)] + black_box(r.nonlinear_effects)[0];
    });
    bench("forward_dynamics", n, passes, |i| {
        let r = forward_dynamics(m, d, black_box(s.q(i)), black_box(s.v(i)), black_box(s.tau(i))).unwrap();
        checksum += black_box(r)[0];
    });

    // Self-check on sample 0, as the kit does: M(q) aba(q, v, tau) + nle(q, v) = tau, and aba = forward_dynamics.
    let (q, v, tau) = (s.q(0), s.v(0), s.tau(0));
    let mass = crba(&model, &mut data, q).unwrap().clone();
    let ddq = aba(&model, &mut data, q, v, tau).unwrap().clone();
    let ddq_fd = forward_dynamics(&model, &mut data, q, v, tau).unwrap().clone();
    let bias = nle(&model, &mut data, q, v).unwrap().clone();
    let tau_v = nalgebra::DVector::from_column_slice(tau);
    let resid = (&mass * &ddq + &bias - &tau_v).amax();
    let fd_gap = (&ddq - &ddq_fd).amax();
    eprintln!(
        "[taskspace-bench] self-check max|M aba(q,v,tau) + nle - tau| = {resid:.1e}, max|aba - forward_dynamics| = \
         {fd_gap:.1e} on sample 0; checksum {kit_checksum:.5e} (kit's nine), {checksum:.5e} (all)"
    );
    let scale = 1.0 + tau_v.amax();
    if !(resid < 1e-6 * scale && fd_gap < 1e-6 * (1.0 + ddq.amax())) {
        eprintln!("pinocchio_format: self-check FAILED, the timings above are not trustworthy");
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}
