//! Whole runs: tracking under `ideal`, determinism, divergence reporting, the table and MCAP logs.

use taskspace_controllers::{Gains, Law};
use taskspace_sim::{
    run_experiment, run_table, Condition, ControllerModel, DivergenceLimits, ExperimentConfig, Robot, RobotDescription, TrajectoryConfig,
    VisionConfig, DIVERGENCE_SPEED_FACTOR,
};

fn config(law: Law, period: f64, condition: Condition) -> ExperimentConfig {
    ExperimentConfig { robot: RobotDescription::default_arm(), law, trajectory: TrajectoryConfig::figure8(period), condition, gains: Gains::default(), seed: 3 }
}

/// RMS error (m) of `law` on the fast figure-8 under `ideal`, with `gains`.
fn ideal_fast_rms(robot: &Robot, law: Law, gains: Gains) -> f64 {
    let c = ExperimentConfig { gains, ..config(law, 2.0, Condition::ideal()) };
    let m = run_experiment(robot, &c, None).unwrap().metrics;
    assert!(m.diverged_at.is_none(), "{law} diverged: {:?}", m.divergence);
    m.rms_error.unwrap()
}

/// Under `ideal` every law but acc2 tracks the fast figure-8 far within a millimetre: the bounds are 1.25 x the
/// errors measured on 2026-12-15 (RMS, m), not the paper's 1 mm.
#[test]
fn every_law_but_acc2_tracks_the_fast_figure8_within_its_measured_error_under_ideal() {
    let robot = Robot::default_arm();
    let measured = [
        (Law::VelInt, 3.23e-5),
        (Law::Vel, 1.70e-5),
        (Law::Hsu, 6.20e-5),
        (Law::Acc1, 6.17e-5),
        (Law::Khatib, 7.67e-5),
        (Law::Dyn1, 6.27e-5),
        (Law::Dyn2, 6.57e-5),
    ];
    for (law, expected) in measured {
        let rms = ideal_fast_rms(&robot, law, Gains::default());
        assert!(rms <= 1.25 * expected, "{law}: RMS {:.4e} m under ideal conditions, measured {expected:.2e}", rms);
    }
}

/// Law 5 is the one law whose null-space term acts on the task even with an exact model: the interference term
/// `J M⁻¹ N (-K_qd q̇ - α ∇g)` of (42). Under the shared gains it leaves about 1.5 mm on the fast figure-8; with
/// the posture terms switched off (`K_qd = 0`, `α = 0`: nothing left in the null space) the same law tracks
/// like the others, which shows that the excess is that term and nothing else.
#[test]
fn acc2_misses_a_millimetre_under_ideal_only_through_its_interference_term() {
    let robot = Robot::default_arm();
    let shared = ideal_fast_rms(&robot, Law::Acc2, Gains::default());
    assert!(shared > 1e-3, "acc2 RMS {:.3} mm: the interference term no longer shows", shared * 1e3);
    let mut no_null_space = Gains::default();
    no_null_space.kqd = vec![0.0; 7];
    no_null_space.alpha = 0.0;
    let without = ideal_fast_rms(&robot, Law::Acc2, no_null_space);
    assert!(without <= 1e-3, "acc2 without null-space terms: RMS {:.3} mm", without * 1e3);
}

#[test]
fn slow_late_task_feedback_degrades_tracking_and_destabilises_the_velocity_laws() {
    // 60 Hz vision with 30 ms latency replaces forward kinematics in e and ė (J, J̇q̇ and M still use q).
    let robot = Robot::default_arm();
    let mut fed = Condition::ideal();
    fed.sensors.vision = Some(VisionConfig { rate_hz: 60.0, delay: 0.03, noise_std: 0.0 });
    let run = |law, condition| run_experiment(&robot, &config(law, 4.0, condition), None).unwrap().metrics;
    for law in [Law::Acc2, Law::Khatib, Law::Dyn2] {
        let (exact, vision) = (run(law, Condition::ideal()), run(law, fed.clone()));
        let (e, v) = (exact.rms_error.unwrap(), vision.rms_error.expect("the acceleration and torque laws hold"));
        assert!(v > 2.0 * e, "{law}: vision RMS {v} against {e} with exact feedback");
    }
    // In laws 1 and 2 K_p = 100 is a task-space loop gain of 100/s on feedback about 40 ms old (latency plus
    // half a frame): beyond the phase margin, so they diverge, and the run says when.
    for law in [Law::VelInt, Law::Vel] {
        let m = run(law, fed.clone());
        let t = m.diverged_at.unwrap_or_else(|| panic!("{law} held with 60 Hz delayed feedback: {m:?}"));
        assert!(t > 0.1 && m.rms_error.is_none(), "{law}: {m:?}");
    }
}

#[test]
fn velocities_from_differences_of_noisy_positions_are_noisier_than_measured_ones() {
    let robot = Robot::default_arm();
    let mut measured = Condition::ideal();
    measured.sensors.q_noise_std = 1e-4;
    let mut differenced = measured.clone();
    differenced.sensors.velocity_from_differences = true;
    let torque = |c: Condition| run_experiment(&robot, &config(Law::Acc2, 4.0, c), None).unwrap().metrics.torque_rms.unwrap();
    assert!(torque(differenced) > torque(measured));
}

#[test]
fn a_second_urdf_can_be_the_controller_model() {
    let robot = Robot::default_arm();
    let mut c = config(Law::Acc2, 4.0, Condition::ideal());
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/sarcos_master_arm.urdf").to_string();
    c.condition.controller_model = ControllerModel::Urdf { path };
    let from_file = run_experiment(&robot, &c, None).unwrap();
    let exact = run_experiment(&robot, &config(Law::Acc2, 4.0, Condition::ideal()), None).unwrap();
    assert_eq!(from_file.series.q, exact.series.q);
    c.condition.controller_model =
        ControllerModel::Urdf { path: concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/panda_arm7.urdf").into() };
    let err = run_experiment(&robot, &c, None).unwrap_err().to_string();
    assert!(err.contains("has joints"), "{err}");
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_seed_another() {
    let robot = Robot::default_arm();
    let c = config(Law::Acc2, 2.0, Condition::hydraulic());
    let (a, b) = (run_experiment(&robot, &c, None).unwrap(), run_experiment(&robot, &c, None).unwrap());
    assert_eq!(a, b);
    let other = run_experiment(&robot, &ExperimentConfig { seed: 4, ..c }, None).unwrap();
    assert_ne!(a.series.q, other.series.q);
}

#[test]
fn a_divergent_run_reports_when_and_never_nan() {
    let robot = Robot::default_arm();
    // A task stiffness far beyond what 500 Hz control and a 5 ms valve lag can hold.
    let mut c = config(Law::Khatib, 2.0, Condition::hydraulic());
    c.gains = Gains::default().with_task_stiffness(4.0e5);
    let r = run_experiment(&robot, &c, None).unwrap();
    let m = &r.metrics;
    assert!(m.diverged_at.is_some(), "expected divergence, got {m:?}");
    assert!(m.rms_error.is_none() && m.max_error.is_none());
    assert!(r.series.e.iter().all(|e| e.is_finite()) && r.series.q.iter().all(|q| q.is_finite()));
}

#[test]
fn the_table_does_not_depend_on_the_number_of_threads() {
    let robot = Robot::default_arm();
    let laws = [Law::Vel, Law::Acc2, Law::Dyn1];
    let run = |threads| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            run_table(&robot, &Condition::hydraulic(), &Gains::default(), 9, &laws, &[2.0], &|| {}).unwrap()
        })
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one, two);
    assert_eq!(one.entries.len(), 3);
    // The table builds the controller's model once; each cell is still the run of its own configuration.
    let config = ExperimentConfig {
        robot: RobotDescription::default_arm(),
        law: Law::Acc2,
        trajectory: TrajectoryConfig::figure8(2.0),
        condition: Condition::hydraulic(),
        gains: Gains::default(),
        seed: 9,
    };
    assert_eq!(one.entries[1].metrics, run_experiment(&robot, &config, None).unwrap().metrics);
    let md = one.to_markdown();
    assert!(md.contains("| fast (2 s) |") && md.contains("5) acc2"), "{md}");
    let csv = one.to_csv();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    let json: serde_json::Value = serde_json::from_str(&one.to_json()).unwrap();
    assert_eq!(json["entries"].as_array().unwrap().len(), 3);
}

#[test]
fn the_mcap_log_is_complete_and_readable() {
    let robot = Robot::default_arm();
    let dir = std::env::temp_dir().join(format!("taskspace-mcap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.mcap");
    let mut c = config(Law::Acc2, 2.0, Condition::ideal());
    c.trajectory = TrajectoryConfig::Figure8 { half_width: 0.1, half_height: 0.05, period: 2.0, cycles: 1, plane: Default::default() };
    let result = run_experiment(&robot, &c, Some(path.clone())).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section: the file was finished");
    let topics: Vec<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    for topic in ["/joint_state", "/task", "/torque", "/tf"] {
        assert!(topics.iter().any(|t| t == topic), "{topic} missing from {topics:?}");
    }
    let mut counts = std::collections::BTreeMap::<String, usize>::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        *counts.entry(message.channel.topic.clone()).or_default() += 1;
        if message.channel.topic == "/tf" {
            assert_eq!(message.channel.schema.as_ref().unwrap().name, "foxglove.FrameTransform");
        }
    }
    let rows = result.series.len();
    assert_eq!(counts["/joint_state"], rows);
    assert_eq!(counts["/task"], rows);
    assert!(counts["/tf"] >= robot.model.frames().len() * 100, "{counts:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_diverging_run_still_leaves_a_complete_log() {
    let robot = Robot::default_arm();
    let path = std::env::temp_dir().join(format!("taskspace-diverged-{}.mcap", std::process::id()));
    let mut c = config(Law::Khatib, 2.0, Condition::hydraulic());
    c.gains = Gains::default().with_task_stiffness(4.0e5);
    let r = run_experiment(&robot, &c, Some(path.clone())).unwrap();
    assert!(r.metrics.diverged_at.is_some());
    let bytes = std::fs::read(&path).unwrap();
    assert!(mcap::Summary::read(&bytes).unwrap().is_some());
    assert_eq!(mcap::MessageStream::new(&bytes).unwrap().filter(|m| m.is_ok()).count() > 0, true);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn bad_configurations_are_clear_errors() {
    let robot = Robot::default_arm();
    let mut c = config(Law::Acc2, 2.0, Condition::ideal());
    c.condition.control_rate_hz = 700.0;
    let err = run_experiment(&robot, &c, None).unwrap_err().to_string();
    assert!(err.contains("multiple of the control rate"), "{err}");
    let mut c = config(Law::Acc2, 2.0, Condition::ideal());
    c.trajectory = TrajectoryConfig::figure8(-1.0);
    assert!(run_experiment(&robot, &c, None).unwrap_err().to_string().contains("period"));
    assert!(Condition::preset("wet").unwrap_err().to_string().contains("ideal, hydraulic"));
}

#[test]
fn divergence_limits_follow_the_trajectory_and_the_urdf() {
    // The default figure-8 (0.2 m) keeps the 0.5 m of the absolute criterion; twice its size, twice the limit;
    // a hold has no size, and the floor of a tenth of the reach applies. Speeds: 10 x the URDF's limits.
    let robot = Robot::default_arm();
    let limits = DivergenceLimits::new(&robot, &TrajectoryConfig::figure8(2.0)).unwrap();
    assert!((limits.task_error - 0.5).abs() < 1e-12, "{limits:?}");
    let twice = TrajectoryConfig::Figure8 { half_width: 0.2, half_height: 0.1, period: 4.0, cycles: 2, plane: Default::default() };
    assert!((DivergenceLimits::new(&robot, &twice).unwrap().task_error - 1.0).abs() < 1e-12);
    let hold = TrajectoryConfig::MinimumJerk { displacement: [0.0; 3], duration: 1.0 };
    let floor = DivergenceLimits::new(&robot, &hold).unwrap().task_error;
    assert!(floor > 2.5 * 0.1 * 0.3 && floor < 2.5 * 0.1 * 1.5, "a tenth of a 0.3-1.5 m reach: {floor}");
    for (limit, joint) in limits.joint_speed.iter().zip(robot.model.joints()) {
        assert_eq!(*limit, DIVERGENCE_SPEED_FACTOR * joint.limits.velocity, "{}", joint.name);
    }
    let panda = Robot::bundled("panda").unwrap();
    let speeds = DivergenceLimits::new(&panda, &TrajectoryConfig::figure8(2.0)).unwrap().joint_speed;
    assert!((speeds[0] - 21.75).abs() < 1e-9 && (speeds[6] - 26.1).abs() < 1e-9, "{speeds:?}");
}

#[test]
fn a_divergence_names_the_relative_limit_it_crossed() {
    let robot = Robot::default_arm();
    let mut c = config(Law::Khatib, 2.0, Condition::hydraulic());
    c.gains = Gains::default().with_task_stiffness(4.0e5);
    let m = run_experiment(&robot, &c, None).unwrap().metrics;
    let why = m.divergence.expect("diverges");
    assert!(!why.contains("exceeds") || why.contains("x the trajectory's size") || why.contains("x the URDF velocity limit"), "{why}");
}

#[test]
fn the_posture_error_shows_what_the_drift_cannot() {
    // On the figure-8 the posture settles into the same motion every cycle, so the drift between the window's
    // ends is nearly 0 although the arm is far from its rest posture: the posture error (RMS of |q - q_rest|
    // over the window) says how far.
    let robot = Robot::default_arm();
    let r = run_experiment(&robot, &config(Law::Khatib, 2.0, Condition::ideal()), None).unwrap();
    let m = &r.metrics;
    let window = taskspace_sim::Trajectory::new(r.config.trajectory.clone(), nalgebra::Vector3::zeros()).unwrap().measurement_window();
    let rows: Vec<f64> =
        (0..r.series.len()).filter(|&k| r.series.t[k] >= window.0 - 1e-9 && r.series.t[k] <= window.1 + 1e-9).map(|k| r.series.posture_error[k]).collect();
    let rms = (rows.iter().map(|x| x * x).sum::<f64>() / rows.len() as f64).sqrt();
    assert!((m.posture_error.unwrap() - rms).abs() < 1e-12, "{m:?} vs {rms}");
    assert!(m.posture_error.unwrap() > 0.1 && m.posture_error.unwrap() > 10.0 * m.null_space_drift.unwrap(), "{m:?}");
}
