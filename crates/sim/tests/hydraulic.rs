//! The hydraulic actuator in whole runs: the `sarcos` preset, its logs, and the limit in which the hydraulic
//! plant is the ideal torque plant.

use taskspace_controllers::{Gains, Law};
use taskspace_sim::{
    run_experiment, ActuatorConfig, Condition, ExperimentConfig, HydraulicConfig, Robot, TrajectoryConfig,
};

fn config(law: Law, condition: Condition) -> ExperimentConfig {
    ExperimentConfig { law, trajectory: TrajectoryConfig::figure8(2.0), condition, gains: Gains::default(), seed: 3 }
}

#[test]
fn with_a_very_fast_servo_the_hydraulic_plant_is_the_ideal_torque_plant() {
    // Spool at 15 kHz, a 3 kHz torque loop sampled at 40 kHz, a stiff oil column, no leakage: the figure-8
    // errors of the ideal plant (at the same plant rate) within 1 %.
    let robot = Robot::default_arm();
    let rate = 40_000.0;
    let mut ideal = Condition::ideal();
    ideal.plant.rate_hz = rate;
    let mut fast = ideal.clone();
    fast.plant.actuator = ActuatorConfig::Hydraulic(HydraulicConfig {
        spool_frequency_hz: 15_000.0,
        servo_rate_hz: rate,
        torque_bandwidth_hz: 3000.0,
        bulk_modulus: 1e11,
        leakage_fraction: 0.0,
        flow_margin: 4.0,
        substeps: 1,
        ..HydraulicConfig::default()
    });
    for law in [Law::VelInt, Law::Khatib] {
        let a = run_experiment(&robot, &config(law, ideal.clone()), None).unwrap().metrics;
        let b = run_experiment(&robot, &config(law, fast.clone()), None).unwrap().metrics;
        let (a, b) = (a.rms_error.unwrap(), b.rms_error.unwrap());
        assert!((b / a - 1.0).abs() < 0.01, "{law}: hydraulic {b:.6e} m vs ideal {a:.6e} m");
    }
}

#[test]
fn the_sarcos_preset_runs_and_logs_its_pressures_spools_and_torques() {
    let robot = Robot::default_arm();
    let sarcos = Condition::preset("sarcos").unwrap();
    let dir = std::env::temp_dir().join(format!("taskspace-hydraulic-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sarcos.mcap");
    let mut c = config(Law::Khatib, sarcos);
    c.trajectory = TrajectoryConfig::Figure8 { half_width: 0.1, half_height: 0.05, period: 2.0, cycles: 1, plane: Default::default() };
    let result = run_experiment(&robot, &c, Some(path.clone())).unwrap();
    assert!(result.metrics.diverged_at.is_none(), "{:?}", result.metrics.divergence);
    let (rows, n) = (result.series.len(), 7);
    for series in [&result.series.pressure_a, &result.series.pressure_b, &result.series.spool] {
        assert_eq!(series.len(), rows * n);
        assert!(series.iter().all(|x| x.is_finite()));
    }
    let supply = HydraulicConfig::default().supply_pressure;
    assert!(result.series.pressure_a.iter().chain(&result.series.pressure_b).all(|p| (0.0..=supply).contains(p)));
    assert!(result.series.spool.iter().any(|x| x.abs() > 1e-3), "the valves move");
    let bytes = std::fs::read(&path).unwrap();
    let hydraulic = mcap::MessageStream::new(&bytes).unwrap().filter(|m| m.as_ref().unwrap().channel.topic == "/hydraulic").count();
    assert_eq!(hydraulic, rows);
    std::fs::remove_dir_all(&dir).unwrap();
    // The other presets log no hydraulic signals.
    let ideal = run_experiment(&robot, &config(Law::Khatib, Condition::ideal()), None).unwrap();
    assert!(ideal.series.pressure_a.is_empty() && ideal.series.spool.is_empty());
    // And the same seed gives the same run.
    let again = run_experiment(&robot, &c, None).unwrap();
    assert_eq!(again.series.pressure_a, result.series.pressure_a);
}

#[test]
fn the_sarcos_preset_runs_on_other_arms_and_refuses_what_it_cannot_size() {
    let sarcos = Condition::preset("sarcos").unwrap();
    // The Panda: its pistons and valves sized from its own effort and velocity limits.
    let panda = Robot::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/panda_arm7.urdf"), "panda_hand_tcp", None).unwrap();
    let mut c = config(Law::Khatib, sarcos.clone());
    c.trajectory = TrajectoryConfig::Figure8 { half_width: 0.05, half_height: 0.025, period: 4.0, cycles: 1, plane: Default::default() };
    let r = run_experiment(&panda, &c, None).unwrap();
    assert_eq!(r.series.pressure_a.len(), r.series.len() * 7);
    assert!(r.series.pressure_a.iter().all(|p| p.is_finite()));
    // A misspelt actuator field in a condition's JSON names itself.
    let mut json = serde_json::to_value(&sarcos).unwrap();
    json["plant"]["actuator"]["supply_presure"] = serde_json::json!(1e7);
    let err = serde_json::from_value::<Condition>(json).unwrap_err().to_string();
    assert!(err.contains("supply_presure"), "{err}");
}
