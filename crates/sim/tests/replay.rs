//! The actuator replayed against a run's own record (`replay_actuator`): it gives back the delivered torque of
//! the first-order valve exactly and of the hydraulic servo up to the motion's interpolation inside a period.

use taskspace_controllers::Law;
use taskspace_sim::{replay_actuator, run_experiment, Condition, ExperimentConfig, RecordedRun, Robot, SimError, TimeSeries, TrajectoryConfig};

/// `law` on `robot` along the 2 s figure-8 under `condition`, its time series.
fn run(robot: &Robot, law: Law, condition: Condition) -> TimeSeries {
    let config = ExperimentConfig { seed: 3, ..ExperimentConfig::new(robot, law, TrajectoryConfig::figure8(2.0), condition).unwrap() };
    let result = run_experiment(robot, &config, None).unwrap();
    assert!(result.metrics.diverged_at.is_none(), "{:?}", result.metrics.divergence);
    result.series
}

/// The replayed torque of `series` under `condition`'s plant, and its RMS error relative to the RMS change of the
/// recorded torque from one sample to the next.
fn replay(robot: &Robot, condition: &Condition, series: &TimeSeries) -> (Vec<f64>, f64) {
    let n = series.joints;
    let period = 1.0 / condition.control_rate_hz;
    let run = RecordedRun { period, q: &series.q, v: &series.v, command: &series.tau_cmd, start_torque: &series.tau[..n] };
    let replayed = replay_actuator(&robot.model, &condition.plant, &run).unwrap();
    assert_eq!(replayed.len(), series.tau.len());
    let error: f64 = replayed.iter().zip(&series.tau).map(|(a, b)| (a - b).powi(2)).sum();
    let change: f64 = series.tau[n..].iter().zip(&series.tau).map(|(a, b)| (a - b).powi(2)).sum();
    (replayed, (error / change).sqrt())
}

#[test]
fn the_first_order_valve_replays_its_run_to_round_off() {
    // The valve's torque depends on the commands only, and the plant advances it by the same exact
    // exponential under the Euler integrator (under RK4 it is integrated with the arm, to RK4's accuracy).
    let robot = Robot::default_arm();
    let mut hydraulic = Condition::preset("hydraulic").unwrap();
    hydraulic.plant.integrator = taskspace_sim::Integrator::SemiImplicitEuler;
    let series = run(&robot, Law::Khatib, hydraulic.clone());
    let (replayed, relative) = replay(&robot, &hydraulic, &series);
    assert!(relative < 1e-9, "relative error {relative:e}");
    // and it is the closed form τ[k+1] = c[k] + (τ[k] - c[k]) e^{-T/T_v}, c the saturated command
    let (n, decay) = (7, (-1.0 / (hydraulic.control_rate_hz * hydraulic.plant.valve_time_constant)).exp());
    let effort: Vec<f64> = robot.model.joints().iter().map(|j| j.limits.effort * hydraulic.plant.torque_limit_scale).collect();
    for k in 0..series.t.len() - 1 {
        for i in 0..n {
            let c = series.tau_cmd[k * n + i].clamp(-effort[i], effort[i]);
            let expected = c + (replayed[k * n + i] - c) * decay;
            assert!((replayed[(k + 1) * n + i] - expected).abs() < 1e-9 * (1.0 + expected.abs()));
        }
    }
}

#[test]
fn the_hydraulic_servo_replays_its_run_on_the_default_arm_and_the_panda() {
    // Under RK4 the plant's joint motion inside a control period is not the replay's linear interpolation, and
    // the servo follows its own load flow: what is left is that difference, measured 0.75 % and 0.15 % of
    // the torque's changes per sample (default arm, Panda); a 15 Hz servo replays the same run to 273 % and 114 %.
    let sarcos = Condition::preset("sarcos").unwrap();
    for name in ["sarcos", "panda"] {
        let robot = Robot::bundled(name).unwrap();
        let series = run(&robot, Law::Khatib, sarcos.clone());
        let (_, relative) = replay(&robot, &sarcos, &series);
        assert!(relative < 0.02, "{name}: relative error {relative:.4}");
        // the same replay with another bandwidth does not reproduce the run: the fit can tell them apart
        let mut other = sarcos.clone();
        if let taskspace_sim::ActuatorConfig::Hydraulic(h) = &mut other.plant.actuator {
            h.torque_bandwidth_hz = 15.0;
        }
        let (_, wrong) = replay(&robot, &other, &series);
        assert!(wrong > 0.5 && wrong > 20.0 * relative, "{name}: 15 Hz replays to {wrong:.4}, 30 Hz to {relative:.4}");
    }
}

#[test]
fn bad_records_are_clear_errors() {
    let robot = Robot::default_arm();
    let sarcos = Condition::preset("sarcos").unwrap();
    let zeros = vec![0.0; 14];
    let record = |q: &[f64], period: f64| {
        replay_actuator(&robot.model, &sarcos.plant, &RecordedRun { period, q, v: &zeros, command: &zeros, start_torque: &zeros[..7] })
    };
    let message = |r: Result<Vec<f64>, SimError>| r.unwrap_err().to_string();
    assert!(message(record(&zeros[..13], 0.002)).contains("whole rows of the model's 7 joints"));
    assert!(message(record(&zeros, 0.0012)).contains("not a whole number of plant steps"));
    assert!(message(record(&zeros, f64::NAN)).contains("period must be finite"));
    let mut nan = zeros.clone();
    nan[9] = f64::NAN;
    assert!(message(record(&nan, 0.002)).contains("q[9] is not finite"));
    let short = RecordedRun { period: 0.002, q: &zeros, v: &zeros[..7], command: &zeros, start_torque: &zeros[..7] };
    assert!(replay_actuator(&robot.model, &sarcos.plant, &short).unwrap_err().to_string().contains("v has 7 elements, expected 14"));
}
