//! Constrained runs (`Condition::constrained`): the laws' command kept within the joint limits by their QP,
//! against the plain laws that the plant saturates after the fact; and plain runs unchanged by the option.

use taskspace_controllers::Law;
use taskspace_sim::config::from_json;
use taskspace_sim::{run_experiment, Condition, ExperimentConfig, LimitConstraints, Metrics, Robot, RunResult, TrajectoryConfig};

/// The paper's figure-8 3.3 times larger (0.66 m x 0.33 m), one cycle at 4 s: the default arm's elbow (R_EB)
/// must go past its limit to follow it, at speeds within the velocity limits (the `limits` example's figure8).
fn into_the_limit() -> TrajectoryConfig {
    TrajectoryConfig::Figure8 { half_width: 0.33, half_height: 0.165, period: 4.0, cycles: 1, plane: None }
}

fn run(robot: &Robot, law: Law, torque_scale: f64, constrained: Option<LimitConstraints>) -> RunResult {
    let mut condition = Condition::ideal();
    condition.plant.torque_limit_scale = torque_scale;
    condition.constrained = constrained;
    let config = ExperimentConfig::new(robot, law, into_the_limit(), condition).unwrap();
    run_experiment(robot, &config, None).unwrap()
}

fn ok(m: &Metrics, what: &str) {
    assert!(m.diverged_at.is_none(), "{what} diverged: {:?}", m.divergence);
}

/// With its limits as constraints every law keeps the joints within their position limits on the figure-8
/// that takes the plain law's elbow beyond its limit (up to the discretisation of the hold: 1e-6 rad), never
/// saturates (its torque limits are the plant's), and still follows the task.
#[test]
fn constrained_laws_stay_within_the_position_limits_the_plain_laws_break_and_never_saturate() {
    let robot = Robot::default_arm();
    for law in [Law::Vel, Law::Acc2, Law::Khatib] {
        // At 30 % of the efforts the plain law 2 also saturates.
        for torque_scale in [1.0, 0.3] {
            let plain = run(&robot, law, torque_scale, None).metrics;
            let limited = run(&robot, law, torque_scale, Some(LimitConstraints::default())).metrics;
            let what = format!("{law} at {torque_scale} x effort");
            ok(&plain, &what);
            ok(&limited, &what);
            let (p, c) = (&plain.limits.position, &limited.limits.position);
            assert!(p.time > 0.2 && p.excess > 5e-3 && p.joint.as_deref() == Some("R_EB"), "{what} plain: {p:?}");
            assert!(c.excess < 1e-6 && c.time < 0.1 * p.time, "{what} constrained: {c:?}, plain {p:?}");
            assert_eq!(limited.limits.velocity.time, 0.0, "{what}: {:?}", limited.limits.velocity);
            assert_eq!(limited.torque_saturation, 0.0, "{what}");
            // The limit is what gives way: a larger task error than the plain law's, but the task is followed.
            assert!(limited.rms_error.unwrap() < 0.05, "{what}: {:?}", limited.rms_error);
            if law == Law::Vel && torque_scale == 0.3 {
                assert!(plain.torque_saturation > 0.02, "{what}: the plain law saturates {}", plain.torque_saturation);
            }
        }
    }
}

/// Off by default: every preset has no `constrained`, a plain run's record has no such key, and a plain run is
/// bit for bit what it was before the option existed (values measured at commit 371f9ae, before it).
#[test]
fn off_by_default_and_plain_runs_are_bit_identical_to_before() {
    for name in Condition::PRESETS {
        assert_eq!(Condition::preset(name).unwrap().constrained, None, "{name}");
    }
    let robot = Robot::default_arm();
    let pinned = [
        (Law::Khatib, Condition::hydraulic(), [0x3fa72ff70029e9b9, 0x40111da36728869e, 0x40e107b9251e5f14, 0x3fe218fd8a208284], 1481),
        (Law::Vel, Condition::ideal(), [0x3f90070e440f2195, 0x40169b18bbe1521d, 0x40c26f6297c38983, 0x3fae7d431dbcb16b], 1420),
    ];
    for (law, condition, bits, json_len) in pinned {
        let config = ExperimentConfig::new(&robot, law, into_the_limit(), condition).unwrap();
        let r = run_experiment(&robot, &config, None).unwrap();
        let json = serde_json::to_string(&r.config).unwrap();
        assert!(!json.contains("constrained"), "{json}");
        assert_eq!(json.len(), json_len, "{law}: {json}");
        let sum: f64 = r.series.tau_cmd.iter().sum();
        let got = [r.metrics.rms_error.unwrap(), r.metrics.torque_rms.unwrap(), sum, *r.series.q.last().unwrap()].map(f64::to_bits);
        assert_eq!(got, bits, "{law}: rms, torque rms, sum of tau_cmd, last q");
        // The record reruns as a plain run.
        let back: ExperimentConfig = from_json("", &json).unwrap();
        assert_eq!(back, r.config);
    }
}

/// The option in JSON: `{}` is the default braking, a misspelt field is refused at its path, a bad braking is
/// refused before the run.
#[test]
fn the_option_reads_strictly_from_json() {
    let mut value = serde_json::to_value(Condition::ideal()).unwrap();
    value["constrained"] = serde_json::json!({});
    let c: Condition = taskspace_sim::config::from_value("condition", value.clone()).unwrap();
    assert_eq!(c.constrained, Some(LimitConstraints { braking: LimitConstraints::DEFAULT_BRAKING }));
    value["constrained"] = serde_json::json!({"braking": 10.0, "misspelt": 1});
    let err = taskspace_sim::config::from_value::<Condition>("condition", value).unwrap_err().to_string();
    assert!(err.contains("condition.constrained.misspelt: unknown field; known: braking"), "{err}");
    let mut bad = Condition::ideal();
    bad.constrained = Some(LimitConstraints { braking: 0.0 });
    assert!(bad.validate().unwrap_err().to_string().contains("braking"));
}

/// A braking deceleration far beyond what the torque limits can give: near the elbow's limit no torque within
/// them brakes as late as the bounds allow, the QP is infeasible, and the run ends there as a divergence that
/// says so, not as a success.
#[test]
fn an_infeasible_step_ends_the_run_and_says_so() {
    let robot = Robot::default_arm();
    let m = run(&robot, Law::Khatib, 0.05, Some(LimitConstraints { braking: 1e5 })).metrics;
    let why = m.divergence.as_deref().unwrap_or_else(|| panic!("no divergence: {m:?}"));
    assert!(m.diverged_at.is_some() && m.rms_error.is_none(), "{m:?}");
    assert!(why.starts_with("controller: no command respects the limits"), "{why}");
}
