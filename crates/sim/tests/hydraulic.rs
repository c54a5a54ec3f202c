//! The hydraulic actuator in whole runs: the `sarcos` preset, its logs, and the limit in which the hydraulic
//! plant is the ideal torque plant.

use taskspace_controllers::Law;
use taskspace_sim::config::from_value;
use taskspace_sim::{
    run_experiment, ActuatorConfig, Condition, ExperimentConfig, HydraulicConfig, NativePlant, Robot, TrajectoryConfig,
};

/// `law` on `robot` along the fast figure-8 under `condition`, with the robot's default gains and seed 3.
fn config(robot: &Robot, law: Law, condition: Condition) -> ExperimentConfig {
    ExperimentConfig { seed: 3, ..ExperimentConfig::new(robot, law, TrajectoryConfig::figure8(2.0), condition).unwrap() }
}

#[test]
fn with_a_very_fast_servo_the_hydraulic_plant_is_the_ideal_torque_plant() {
    // Spool at 15 kHz, a 3 kHz PI torque loop sampled at 40 kHz, a stiff oil column, no leakage: the figure-8
    // errors of the ideal plant (at the same plant rate) within 1 % (measured 0.2 % and 0.04 %). The spool
    // and the loop settle within a few plant steps, so the substeps resolve them for the torque predicted
    // inside each step. The integral matters: the default P servo keeps a steady error of the load flow that
    // the compensation misses, and law 1 then errs 3.9 % more than on the ideal plant.
    let robot = Robot::default_arm();
    let rate = 40_000.0;
    let mut ideal = Condition::ideal();
    ideal.plant.rate_hz = rate;
    let mut fast = ideal.clone();
    fast.plant.actuator = ActuatorConfig::Hydraulic(HydraulicConfig {
        spool_frequency_hz: 15_000.0,
        servo_rate_hz: rate,
        torque_bandwidth_hz: 3000.0,
        integral_ratio: 0.1,
        bulk_modulus: 1e11,
        leakage_fraction: 0.0,
        flow_margin: 4.0,
        substeps: 16,
        ..HydraulicConfig::default()
    });
    for law in [Law::VelInt, Law::Khatib] {
        let a = run_experiment(&robot, &config(&robot, law, ideal.clone()), None).unwrap().metrics;
        let b = run_experiment(&robot, &config(&robot, law, fast.clone()), None).unwrap().metrics;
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
    let mut c = config(&robot, Law::Khatib, sarcos);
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
    let ideal = run_experiment(&robot, &config(&robot, Law::Khatib, Condition::ideal()), None).unwrap();
    assert!(ideal.series.pressure_a.is_empty() && ideal.series.spool.is_empty());
    // And the same seed gives the same run.
    let again = run_experiment(&robot, &c, None).unwrap();
    assert_eq!(again.series.pressure_a, result.series.pressure_a);
}

#[test]
fn the_sarcos_preset_sizes_its_pistons_from_each_robots_effort_limits_and_runs_on_the_panda_and_the_iiwa() {
    let sarcos = Condition::preset("sarcos").unwrap();
    let ActuatorConfig::Hydraulic(h) = &sarcos.plant.actuator else { panic!("sarcos is hydraulic") };
    let span = h.supply_pressure - h.return_pressure;
    for name in ["sarcos", "panda", "iiwa"] {
        let robot = Robot::bundled(name).unwrap();
        // Each joint's stall torque D (p_s - p_r) is the margin times its own effort limit, and its valve passes
        // the margin times its own speed limit.
        let plant = NativePlant::new(robot.model.clone(), sarcos.plant.clone()).unwrap();
        for (joint, sized) in robot.model.joints().iter().zip(plant.hydraulic_sizing().unwrap()) {
            let stall = sized.displacement * span;
            assert!((stall / (h.stall_torque_margin * joint.limits.effort) - 1.0).abs() < 1e-12, "{name} {}: {stall} N m", joint.name);
            let open_flow = sized.valve_coefficient * (0.5 * span).sqrt();
            let needed = h.flow_margin * sized.displacement * joint.limits.velocity;
            assert!((open_flow / needed - 1.0).abs() < 1e-12, "{name} {}", joint.name);
        }
        // A run on a small figure-8 with the robot's own gains: no divergence, pressures within [return, supply],
        // and the hand follows (law 1 measured 0.2, 3.8 and 0.2 mm; on the Panda a chamber reaches the supply
        // pressure).
        let mut c = config(&robot, Law::VelInt, sarcos.clone());
        c.trajectory = TrajectoryConfig::Figure8 { half_width: 0.05, half_height: 0.025, period: 4.0, cycles: 1, plane: Default::default() };
        let r = run_experiment(&robot, &c, None).unwrap();
        let rms = r.metrics.rms_error.unwrap_or_else(|| panic!("{name} diverged: {:?}", r.metrics.divergence));
        assert!(rms < 1e-2, "{name}: RMS {:.2} mm", 1e3 * rms);
        assert_eq!(r.series.pressure_a.len(), r.series.len() * robot.model.nv());
        assert!(r.series.pressure_a.iter().chain(&r.series.pressure_b).all(|p| (h.return_pressure..=h.supply_pressure).contains(p)));
    }
}

#[test]
fn a_misspelt_actuator_field_is_refused_with_its_path() {
    for condition in [Condition::preset("sarcos").unwrap(), Condition::hydraulic()] {
        let mut json = serde_json::to_value(&condition).unwrap();
        json["plant"]["actuator"]["supply_presure"] = serde_json::json!(1e7);
        let err = from_value::<Condition>("condition", json).unwrap_err().to_string();
        // Inside the tagged enum serde buffers the value, so the path stops at the enum's field.
        assert!(err.contains("condition.plant.actuator.supply_presure: unknown field; known: "), "{}: {err}", condition.name);
    }
}
