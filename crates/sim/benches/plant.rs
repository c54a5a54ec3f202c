//! Criterion benchmarks of the plant step and of one whole experiment run.
//!
//! ```text
//! cargo bench -p taskspace-sim --bench plant                      # all, about 1 min
//! cargo bench -p taskspace-sim --bench plant -- panda/step_rk4    # a filter
//! ```
//!
//! - `{sarcos,panda}/step_rk4`, `{sarcos,panda}/step_euler`: one `advance(&zeros, 0.001)` of the plant configured
//!   like MuJoCo's model in the shared kit (1 kHz, no valve lag, no friction, no saturation, limits off, τ = 0),
//!   a new state every 100 steps and free motion under gravity in between, as `mj_step` is timed there. States:
//!   q uniform in the joint limits, v ~ U(-2, 2), ChaCha8 seed 0 (the `plant_bench` example's draws without a
//!   states file). For a figure to compare with MuJoCo's, use that example through `scripts/bench-vs-mujoco.sh`.
//! - `{sarcos,panda}/step_rk4_hydraulic`: one step of the plant of `Condition::hydraulic()` (RK4 at 2 kHz, so
//!   `advance(&zeros, 0.0005)`, with the 5 ms valve lag, the URDF friction, saturation and the limit springs):
//!   what those terms add to the MuJoCo-like step.
//! - `{sarcos,panda}/step_rk4_sarcos`: the same step with the plant of `Condition::sarcos()`: the electro-hydraulic
//!   servo (2 pressure substeps, the servo every step) instead of the first-order valve. The issue's budget is
//!   at most 2x `step_rk4_hydraulic`.
//! - `experiment/khatib_fast_hydraulic`: `run_experiment` of Khatib's law on the fast (2 s) figure-8 under
//!   `Condition::hydraulic()` on the default arm, seed 1: one of the 24 runs of the figure-8 table.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taskspace_controllers::Law;
use taskspace_dynamics::Model;
use taskspace_sim::{
    run_experiment, Condition, ExperimentConfig, Integrator, JointLimitMode, NativePlant, Plant, PlantConfig, Robot,
    TrajectoryConfig,
};

/// States per arm; every `ROLLOUT` steps the plant is put in the next one.
const STATES: usize = 1000;
const ROLLOUT: usize = 100;

const PANDA_URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/panda_arm7.urdf");

/// `(q, v)` pairs: q uniform within the joint limits (U(-π, π) without them), v ~ U(-2, 2).
fn states(model: &Model) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    (0..STATES)
        .map(|_| {
            let q = model
                .joints()
                .iter()
                .map(|j| {
                    let l = j.limits;
                    if l.lower.is_finite() && l.upper.is_finite() && l.upper > l.lower {
                        rng.gen_range(l.lower..l.upper)
                    } else {
                        rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI)
                    }
                })
                .collect();
            let v = (0..model.nv()).map(|_| rng.gen_range(-2.0..2.0)).collect();
            (q, v)
        })
        .collect()
}

/// The plant configured like the MuJoCo kit's model.
fn mujoco_like(integrator: Integrator) -> PlantConfig {
    PlantConfig {
        integrator,
        rate_hz: 1000.0,
        valve_time_constant: 0.0,
        friction_scale: 0.0,
        torque_limit_scale: f64::INFINITY,
        joint_limits: JointLimitMode::Off,
        ..PlantConfig::default()
    }
}

/// Benchmarks one `advance(&zeros, period)` of a plant with `config`, reloading a state every `ROLLOUT` steps.
fn bench_step(c: &mut Criterion, name: String, model: &Model, config: PlantConfig, period: f64) {
    let s = states(model);
    let zeros = vec![0.0; model.nv()];
    let mut plant = NativePlant::new(model.clone(), config).expect("a valid plant configuration");
    c.bench_function(&name, |b| {
        let mut j = 0usize;
        b.iter(|| {
            if j.is_multiple_of(ROLLOUT) {
                let (q, v) = &s[(j / ROLLOUT) % STATES];
                plant.reset(q, v, &zeros).expect("reset");
            }
            j += 1;
            plant.advance(black_box(&zeros), period).expect("advance");
            black_box(plant.q()[0])
        })
    });
}

fn plant_steps(c: &mut Criterion) {
    let sarcos = Robot::default_arm().model;
    let panda = Model::from_urdf_file(PANDA_URDF).unwrap_or_else(|e| panic!("{PANDA_URDF}: {e}"));
    for (arm, model) in [("sarcos", &sarcos), ("panda", &panda)] {
        bench_step(c, format!("{arm}/step_rk4"), model, mujoco_like(Integrator::Rk4), 0.001);
        bench_step(c, format!("{arm}/step_euler"), model, mujoco_like(Integrator::SemiImplicitEuler), 0.001);
        let hydraulic = Condition::hydraulic().plant;
        let period = 1.0 / hydraulic.rate_hz;
        bench_step(c, format!("{arm}/step_rk4_hydraulic"), model, hydraulic, period);
        let sarcos = Condition::sarcos().plant;
        bench_step(c, format!("{arm}/step_rk4_sarcos"), model, sarcos, period);
    }
}

fn experiment(c: &mut Criterion) {
    let robot = Robot::default_arm();
    let config = ExperimentConfig::new(&robot, Law::Khatib, TrajectoryConfig::figure8(2.0), Condition::hydraulic()).unwrap();
    let mut group = c.benchmark_group("experiment");
    // A run is a few hundred milliseconds: ten samples.
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    group.bench_function("khatib_fast_hydraulic", |b| {
        b.iter(|| {
            let result = run_experiment(&robot, black_box(&config), None).expect("the run");
            black_box(result.metrics.rms_error)
        })
    });
    group.finish();
}

fn config() -> Criterion {
    // Microsecond steps: 1 s of warm-up and 2 s of measurement give tight intervals; override on the command
    // line (`-- --measurement-time 5`) for more.
    Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(2))
}

criterion_group! {
    name = benches;
    config = config();
    targets = plant_steps, experiment
}
criterion_main!(benches);
