//! Any arm, and nothing silently wrong (issue 12): the robot is part of every configuration and result, every
//! configuration is strict, defaults and checks follow the robot, and runs report their limit excursions.

use taskspace_controllers::{Gains, Law};
use taskspace_sim::config::from_value;
use taskspace_sim::identification::IdentificationConfig;
use taskspace_sim::{
    run_experiment, run_table, Condition, ControllerModel, ExperimentConfig, Obstacle, PlantConfig, Push, Robot,
    RobotDescription, SensorConfig, TrajectoryConfig, VisionConfig,
};

fn fast_once() -> TrajectoryConfig {
    TrajectoryConfig::Figure8 { half_width: 0.1, half_height: 0.05, period: 2.0, cycles: 1, plane: None }
}

#[test]
fn every_result_records_its_robot_and_reruns_from_that_record() {
    let panda = Robot::bundled("panda").unwrap();
    let config = ExperimentConfig::new(&panda, Law::Khatib, fast_once(), Condition::hydraulic()).unwrap();
    let result = run_experiment(&panda, &config, None).unwrap();
    assert_eq!(result.config.robot.urdf_sha256, panda.urdf_sha256());
    assert_eq!(result.config.robot.urdf, "bundled:panda");
    // The record alone, as JSON, rebuilds the robot and reruns the run to the same numbers.
    let record = serde_json::to_string(&result.config).unwrap();
    let again: ExperimentConfig = taskspace_sim::config::from_json("", &record).unwrap();
    let robot = Robot::from_description(&again.robot).unwrap();
    assert_eq!(run_experiment(&robot, &again, None).unwrap().metrics, result.metrics);
    // The default arm's runs say so too.
    let arm = Robot::default_arm();
    let table = run_table(&arm, &Condition::ideal(), &arm.default_gains().unwrap(), 1, &[Law::Vel], &[8.0], &|| {}).unwrap();
    assert_eq!(table.robot, arm.description());
    assert!(table.to_csv().lines().nth(1).unwrap().ends_with(&arm.description().label()), "{}", table.to_csv());
    assert!(table.to_markdown().contains(&format!("robot `sarcos_master_arm@{}`", &arm.urdf_sha256()[..12])));
}

#[test]
fn another_robot_than_the_configuration_describes_is_refused() {
    let (arm, panda) = (Robot::default_arm(), Robot::bundled("panda").unwrap());
    let config = ExperimentConfig::new(&arm, Law::Acc2, fast_once(), Condition::ideal()).unwrap();
    let err = run_experiment(&panda, &config, None).unwrap_err().to_string();
    assert!(err.contains(arm.urdf_sha256()) && err.contains(panda.urdf_sha256()), "{err}");
    let mut moved = arm.clone();
    moved.rest[3] = 1.5;
    let err = run_experiment(&moved, &config, None).unwrap_err().to_string();
    assert!(err.contains("robot.rest"), "{err}");
}

#[test]
fn a_model_that_is_not_its_urdfs_is_refused_as_the_robot() {
    let panda = Robot::bundled("panda").unwrap();
    let build = |model| Robot::new(model, panda.urdf_text(), "", &panda.task_frame, panda.task_offset, panda.rest.clone());
    assert_eq!(build(panda.model.clone()).unwrap().urdf_sha256(), panda.urdf_sha256());
    let geared = panda.model.clone().with_armature(&[0.1; 7]).unwrap();
    let err = build(geared).unwrap_err().to_string();
    assert!(err.contains("rotor inertias") && err.contains("not its URDF's"), "{err}");
    let moon = panda.model.clone().with_gravity(nalgebra::Vector3::new(0.0, 0.0, -1.62));
    assert!(build(moon).unwrap_err().to_string().contains("gravity"));
    let other = Robot::default_arm().model;
    assert!(build(other).unwrap_err().to_string().contains("joints, bodies or frames differ"));
}

#[test]
fn a_urdf_with_another_hash_is_another_robot() {
    let dir = std::env::temp_dir().join(format!("taskspace-any-arm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("arm.urdf");
    std::fs::write(&path, taskspace_sim::robot::DEFAULT_ARM_URDF).unwrap();
    let robot = Robot::from_urdf_file(path.to_str().unwrap(), "hand", Some(Robot::default_arm().rest)).unwrap();
    let description = robot.description();
    assert_eq!(description.urdf_sha256, Robot::default_arm().urdf_sha256());
    assert_eq!(Robot::from_description(&description).unwrap(), robot);
    // The file changes under the record: refused, with both hashes.
    std::fs::write(&path, taskspace_sim::robot::DEFAULT_ARM_URDF.replace("effort=\"100\"", "effort=\"90\"")).unwrap();
    let err = Robot::from_description(&description).unwrap_err().to_string();
    let now = taskspace_sim::robot::sha256_hex(&std::fs::read_to_string(&path).unwrap());
    assert!(err.contains(&description.urdf_sha256) && err.contains(&now), "{err}");
    // With the text in the record, the file is not needed at all.
    let with_text = Robot::default_arm().description_with_urdf();
    assert!(Robot::from_description(&RobotDescription { urdf: String::new(), ..with_text }).is_ok());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// One misspelt field per configuration struct: each is an error that names the field's path.
#[test]
fn every_configuration_struct_rejects_unknown_fields_with_their_path() {
    fn misspelt<T: serde::Serialize + serde::de::DeserializeOwned>(value: &T, root: &str, at: &[&str], path: &str) {
        let mut json = serde_json::to_value(value).unwrap();
        let mut node = &mut json;
        for key in at {
            node = &mut node[*key];
        }
        node.as_object_mut().unwrap().insert("misspelt".into(), 1.into());
        let err = from_value::<T>(root, json).err().unwrap_or_else(|| panic!("{path}.misspelt accepted")).to_string();
        let at = if path.is_empty() { "misspelt".to_string() } else { format!("{path}.misspelt") };
        assert!(err.contains(&format!("{at}: unknown field; known: ")), "{path}: {err}");
    }
    let identified = Condition::identified(taskspace_sim::identification::Estimator::Consistent);
    let mut contact = Condition::contact();
    contact.push = Some(Push { link: "R_EB_link".into(), force: [0.0, 0.0, -60.0], start: 5.5, duration: 0.1 });
    let mut vision = Condition::ideal();
    vision.sensors.vision = Some(VisionConfig { rate_hz: 60.0, delay: 0.03, noise_std: 0.0 });
    let config = ExperimentConfig::new(&Robot::default_arm(), Law::Acc2, fast_once(), Condition::hydraulic()).unwrap();
    misspelt(&config, "", &[], "");
    misspelt(&config, "", &["robot"], "robot");
    misspelt(&config, "", &["condition"], "condition");
    misspelt(&config, "", &["condition", "plant"], "condition.plant");
    misspelt(&config, "", &["condition", "sensors"], "condition.sensors");
    misspelt(&config, "", &["condition", "controller_model"], "condition.controller_model");
    misspelt(&config, "", &["trajectory"], "trajectory");
    misspelt(&config, "", &["gains"], "gains");
    misspelt(&config, "", &["gains", "regularization"], "gains.regularization");
    misspelt(&vision, "condition", &["sensors", "vision"], "condition.sensors.vision");
    misspelt(&contact, "condition", &["obstacle"], "condition.obstacle");
    misspelt(&contact, "condition", &["push"], "condition.push");
    misspelt(&Condition::ideal(), "condition", &["plant", "joint_limits", "spring"], "condition.plant.joint_limits.spring");
    misspelt(&PlantConfig::default(), "plant", &[], "plant");
    misspelt(&Condition::hydraulic(), "condition", &["plant", "friction_floor"], "condition.plant.friction_floor");
    misspelt(&SensorConfig::default(), "sensors", &[], "sensors");
    misspelt(&Obstacle::clone(contact.obstacle.as_ref().unwrap()), "obstacle", &[], "obstacle");
    misspelt(&IdentificationConfig::default(), "identification", &[], "identification");
    for nested in ["excitation", "data", "consistent"] {
        misspelt(&IdentificationConfig::default(), "identification", &[nested], &format!("identification.{nested}"));
    }
    // Inside a tagged variant serde buffers the value: the path stops at the enum's field.
    misspelt(&identified, "condition", &["controller_model"], "condition.controller_model");
    misspelt(&ControllerModel::Perturbed { magnitude: 0.2 }, "controller_model", &[], "controller_model");
    for trajectory in [
        TrajectoryConfig::figure8(2.0),
        TrajectoryConfig::Circle { radius: 0.05, period: 2.0, cycles: 1, plane: None },
        TrajectoryConfig::MinimumJerk { displacement: [0.1, 0.0, 0.0], duration: 1.0 },
    ] {
        misspelt(&trajectory, "trajectory", &[], "trajectory");
    }
    misspelt(&taskspace_sim::robot::DEFAULT_ARM_PLANE, "plane", &[], "plane");
    misspelt(&Gains::default(), "gains", &[], "gains");
}

#[test]
fn a_rest_posture_that_is_singular_or_at_a_limit_is_refused_before_any_run() {
    let iiwa = taskspace_sim::robot::IIWA_URDF;
    // The iiwa's mid-range is all zeros: straight up, singular.
    let err = Robot::from_urdf_text(iiwa, "", "lbr_iiwa_link_7", [0.0; 3], vec![0.0; 7]).unwrap_err().to_string();
    assert!(err.contains("singular") && err.contains("lbr_iiwa_link_7"), "{err}");
    let mut rest = Robot::bundled("iiwa").unwrap().rest;
    rest[1] = 2.2; // beyond lbr_iiwa_joint_2's 2.094
    let err = Robot::from_urdf_text(iiwa, "", "lbr_iiwa_link_7", [0.0; 3], rest.clone()).unwrap_err().to_string();
    assert!(err.contains("lbr_iiwa_joint_2") && err.contains("outside its limits"), "{err}");
    rest[1] = 2.07; // inside, but within the 0.05 rad margin
    assert!(Robot::from_urdf_text(iiwa, "", "lbr_iiwa_link_7", [0.0; 3], rest).is_err());
    for name in taskspace_sim::robot::BUNDLED_ROBOTS {
        Robot::bundled(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    assert!(Robot::bundled("ur5").unwrap_err().to_string().contains("sarcos, panda, iiwa"));
}

#[test]
fn default_gains_follow_the_robot() {
    // The default arm keeps its SL gains exactly, so its results do not change.
    assert_eq!(Robot::default_arm().default_gains().unwrap(), Gains::default());
    for name in ["panda", "iiwa"] {
        let robot = Robot::bundled(name).unwrap();
        let gains = robot.default_gains().unwrap();
        gains.validate(robot.model.nv()).unwrap();
        assert_eq!(gains.q_rest, robot.rest);
        // The formula of the gains table, joint by joint.
        let mut data = taskspace_dynamics::Data::new(&robot.model);
        let m = taskspace_dynamics::crba(&robot.model, &mut data, &robot.rest).unwrap();
        for (i, j) in robot.model.joints().iter().enumerate() {
            let kqd = (20.0 * m[(i, i)]).max(2.0 * (20.0 * m[(i, i)]).sqrt()).min(j.limits.effort / j.limits.velocity);
            assert!((gains.kqd[i] - kqd).abs() < 1e-12 && (gains.kqp[i] - (100.0 * m[(i, i)]).min(2.0 * j.limits.effort)).abs() < 1e-12);
        }
    }
    // Any number of joints: a 6-joint arm (the Panda with its last joint fixed).
    let six = taskspace_sim::robot::PANDA_URDF.replacen("name=\"panda_joint7\" type=\"revolute\"", "name=\"panda_joint7\" type=\"fixed\"", 1);
    let model = taskspace_dynamics::Model::from_urdf_str(&six).unwrap();
    assert_eq!(model.nv(), 6);
    let gains = Gains::for_robot(&model, &[0.0, -0.785, 0.0, -2.356, 0.0, 1.571]).unwrap();
    gains.validate(6).unwrap();
}

/// Table I under `ideal` on the Panda and the iiwa with their defaults, at the fast speed for one cycle in the
/// plane facing the base: no law diverges, no joint leaves its limits, and every law tracks within 0.1 mm except
/// law 5, whose interference term (42) leaves a few (see `experiments.rs`). The bounds are 1.25 x the RMS errors
/// (m) measured on 2026-12-15, in the order of `Law::all()`.
#[test]
fn panda_and_iiwa_track_with_their_defaults_under_ideal() {
    let measured = [
        ("panda", [2.86e-5, 1.58e-5, 8.07e-5, 7.31e-5, 2.13e-3, 7.19e-5, 7.75e-5, 8.13e-5]),
        ("iiwa", [3.26e-5, 1.69e-5, 6.51e-5, 5.43e-5, 3.77e-3, 5.44e-5, 5.87e-5, 4.76e-5]),
    ];
    for (name, expected) in measured {
        let robot = Robot::bundled(name).unwrap();
        for (law, expected) in Law::all().into_iter().zip(expected) {
            let config = ExperimentConfig::new(&robot, law, fast_once(), Condition::ideal()).unwrap();
            let m = run_experiment(&robot, &config, None).unwrap().metrics;
            let rms = m.rms_error.unwrap_or_else(|| panic!("{name} {law} diverged: {:?}", m.divergence));
            assert!(rms <= 1.25 * expected, "{name} {law}: RMS {:.4e} m, measured {expected:.2e}", rms);
            assert_eq!(m.limits.position.time, 0.0, "{name} {law}: {:?}", m.limits);
        }
    }
}

#[test]
fn limit_excursions_are_reported() {
    // The default arm stays within its limits on the paper's figure-8 ...
    let arm = Robot::default_arm();
    let config = ExperimentConfig::new(&arm, Law::Khatib, fast_once(), Condition::ideal()).unwrap();
    let m = run_experiment(&arm, &config, None).unwrap().metrics;
    assert_eq!((m.limits.position.time, m.limits.velocity.time, m.limits.torque.time), (0.0, 0.0, 0.0), "{:?}", m.limits);
    // ... and a figure-8 three times as large at 1 s a cycle drives joints past their velocity and position
    // limits: both are reported with their joint.
    let within = m.clone();
    let big = TrajectoryConfig::Figure8 { half_width: 0.3, half_height: 0.15, period: 1.0, cycles: 1, plane: None };
    let m = run_experiment(&arm, &ExperimentConfig { trajectory: big, ..config }, None).unwrap().metrics;
    assert!(m.limits.velocity.time > 0.0 && m.limits.velocity.excess > 0.0 && m.limits.velocity.joint.is_some(), "{:?}", m.limits);
    assert!(m.limits.position.time > 0.0 && m.limits.position.joint.is_some(), "{:?}", m.limits);
    // The Markdown table shows them (and the posture error) next to the RMS error, not only the CSV.
    let entry = |period: f64, metrics: &taskspace_sim::Metrics| taskspace_sim::TableEntry { law: Law::Khatib, period, metrics: metrics.clone() };
    let table = taskspace_sim::Table {
        robot: arm.description(),
        condition: Condition::ideal(),
        gains: arm.default_gains().unwrap(),
        gains_by_law: Default::default(),
        seed: 1,
        entries: vec![entry(2.0, &within), entry(1.0, &m)],
    };
    let md = table.to_markdown();
    let row = |title: &str, speed: &str| {
        let section = md.split(title).nth(1).unwrap_or_else(|| panic!("no '{title}' in {md}"));
        section.lines().find(|l| l.starts_with(&format!("| {speed} |"))).unwrap_or_else(|| panic!("{md}")).to_string()
    };
    assert_eq!(row("Joint limits", "fast (2 s)"), "| fast (2 s) | within |", "{md}");
    let over = row("Joint limits", "1 s");
    let v = &m.limits.velocity;
    assert!(over.contains(&format!("velocity {:.2} s, {:.3} rad/s ({})", v.time, v.excess, v.joint.as_deref().unwrap())), "{over}");
    assert!(over.contains("position "), "{over}");
    assert_eq!(over.contains("torque "), m.limits.torque.time > 0.0, "{over}");
    assert_eq!(row("Posture error", "fast (2 s)"), format!("| fast (2 s) | {:.3} |", within.posture_error.unwrap()), "{md}");
}


#[test]
fn the_contact_obstacle_blocks_the_hand_of_any_arm() {
    // Placed relative to the task point at rest, the preset's box blocks the right lobes on the Panda and the
    // iiwa too (it sat at the default arm's absolute coordinates before, where the Panda's hand never went).
    for name in ["panda", "iiwa"] {
        let robot = Robot::bundled(name).unwrap();
        let config = ExperimentConfig::new(&robot, Law::Khatib, fast_once(), Condition::contact()).unwrap();
        let contact = run_experiment(&robot, &config, None).unwrap().contact.unwrap();
        assert!(contact.disturbed && contact.peak_contact_force > 0.5, "{name}: {contact:?}");
    }
}

#[test]
fn an_obstacle_that_never_touches_the_hand_says_so() {
    let panda = Robot::bundled("panda").unwrap();
    let mut condition = Condition::contact();
    condition.obstacle.as_mut().unwrap().offset = [0.5, 0.0, 0.0];
    let config = ExperimentConfig::new(&panda, Law::Khatib, fast_once(), condition).unwrap();
    let contact = run_experiment(&panda, &config, None).unwrap().contact.unwrap();
    assert!(!contact.disturbed && contact.peak_contact_force == 0.0, "{contact:?}");
}

#[test]
fn a_trajectory_beyond_the_arms_reach_is_refused_before_the_run() {
    let arm = Robot::default_arm();
    let (_, reach) = arm.reach().unwrap();
    assert!(reach > 0.5 && reach < 1.5, "{reach}");
    let far = TrajectoryConfig::Figure8 { half_width: 2.0, half_height: 0.05, period: 2.0, cycles: 1, plane: None };
    let config = ExperimentConfig::new(&arm, Law::Acc2, far, Condition::ideal()).unwrap();
    let err = run_experiment(&arm, &config, None).unwrap_err().to_string();
    assert!(err.contains("beyond its reach"), "{err}");
}

/// The figure-8's default plane faces each arm's base and every result records it (issue 12 item 4): the
/// default arm keeps its frontal x-z plane; the Panda's and the iiwa's hands rest straight in front of their
/// bases along x, so theirs is the y-z plane with the horizontal axis -y (to the right seen from the base). On
/// main the plane was x-z on every arm and the record said nothing.
#[test]
fn the_figure8_faces_the_base_of_each_arm_and_the_record_says_in_which_plane() {
    use taskspace_sim::robot::DEFAULT_ARM_PLANE;
    let plane_of = |c: &TrajectoryConfig| match c {
        TrajectoryConfig::Figure8 { plane, .. } => *plane,
        other => panic!("{other:?}"),
    };
    let bare = fast_once();
    assert_eq!(plane_of(&bare), None);
    let arm = Robot::default_arm();
    let config = ExperimentConfig { trajectory: bare.clone(), ..ExperimentConfig::new(&arm, Law::Vel, fast_once(), Condition::ideal()).unwrap() };
    assert_eq!(plane_of(&run_experiment(&arm, &config, None).unwrap().config.trajectory), Some(DEFAULT_ARM_PLANE));
    for name in ["panda", "iiwa"] {
        let robot = Robot::bundled(name).unwrap();
        let plane = robot.default_plane().unwrap();
        assert!((plane.horizontal[0].abs() + (plane.horizontal[1] + 1.0).abs() + plane.horizontal[2].abs()) < 1e-12, "{name}: {plane:?}");
        assert_eq!(plane.vertical, [0.0, 0.0, 1.0]);
        let config = ExperimentConfig::new(&robot, Law::Acc2, bare.clone(), Condition::ideal()).unwrap();
        assert_eq!(plane_of(&config.trajectory), Some(plane), "{name}: ExperimentConfig::new records the plane");
        // A configuration without it (hand-written, or from JSON) runs in the same plane and records it; the
        // figure passes the reach check and spans 0.2 m along y and nothing along x.
        let result = run_experiment(&robot, &ExperimentConfig { trajectory: bare.clone(), ..config.clone() }, None).unwrap();
        assert_eq!(plane_of(&result.config.trajectory), Some(plane));
        assert!(result.metrics.diverged_at.is_none(), "{name}: {:?}", result.metrics.divergence);
        let column = |axis: usize| result.series.x_d.iter().skip(axis).step_by(3).copied();
        let span = |axis: usize| column(axis).fold(f64::MIN, f64::max) - column(axis).fold(f64::MAX, f64::min);
        assert!(span(0) < 1e-12 && (span(1) - 0.2).abs() < 1e-3 && (span(2) - 0.1).abs() < 1e-3, "{name}: {} {} {}", span(0), span(1), span(2));
        // A plane the user gives wins.
        let given = TrajectoryConfig::Figure8 { half_width: 0.1, half_height: 0.05, period: 2.0, cycles: 1, plane: Some(DEFAULT_ARM_PLANE) };
        let result = run_experiment(&robot, &ExperimentConfig { trajectory: given, ..config }, None).unwrap();
        assert_eq!(plane_of(&result.config.trajectory), Some(DEFAULT_ARM_PLANE));
    }
    // A task point at rest right above the base (the Panda's, moved back over the base by its offset in the
    // hand frame, whose x is world x at rest): no plane faces the base, refused before the run, with advice.
    let panda = Robot::bundled("panda").unwrap();
    let over = Robot::from_urdf_text(
        taskspace_sim::robot::PANDA_URDF,
        "",
        &panda.task_frame,
        [-panda.rest_task_position().unwrap().x, 0.0, 0.0],
        panda.rest.clone(),
    )
    .unwrap();
    assert!(over.rest_task_position().unwrap().xy().norm() < 1e-12);
    let err = over.default_plane().unwrap_err().to_string();
    assert!(err.contains("no vertical plane faces the base") && err.contains("give trajectory.plane"), "{err}");
    let err = ExperimentConfig::new(&over, Law::Acc2, fast_once(), Condition::ideal()).unwrap_err().to_string();
    assert!(err.contains("no vertical plane faces the base"), "{err}");
}

/// `hydraulic`'s friction on a URDF without friction (issue 12 item 4): the floor from the joint limits applies
/// where the URDF gives less, and only there. On main the Panda's friction under `hydraulic` was its URDF's
/// Coulomb 0 and viscous 0.003 N m s/rad.
#[test]
fn hydraulic_friction_has_a_floor_from_the_joint_limits_where_the_urdf_has_none() {
    use taskspace_sim::FrictionFloor;
    let plant = Condition::hydraulic().plant;
    assert_eq!(plant.friction_floor, Some(FrictionFloor::HYDRAULIC));
    // The default arm: its URDF's friction on every joint, unchanged.
    let arm = Robot::default_arm();
    for (f, j) in plant.joint_friction(&arm.model).iter().zip(arm.model.joints()) {
        assert_eq!((f.viscous, f.coulomb, f.viscous_from_floor, f.coulomb_from_floor), (j.damping, j.friction, false, false), "{}", j.name);
    }
    // The Panda: the floor on every joint (Coulomb 0.2 % of the effort limit, viscous 1 % of effort / velocity).
    let panda = Robot::bundled("panda").unwrap();
    for (f, j) in plant.joint_friction(&panda.model).iter().zip(panda.model.joints()) {
        assert!(f.coulomb_from_floor && f.viscous_from_floor, "{}: {f:?}", j.name);
        assert!((f.coulomb - 0.002 * j.limits.effort).abs() < 1e-15, "{}: {f:?}", j.name);
        assert!((f.viscous - 0.01 * j.limits.effort / j.limits.velocity).abs() < 1e-15, "{}: {f:?}", j.name);
    }
    assert!((plant.joint_friction(&panda.model)[0].coulomb - 0.174).abs() < 1e-12);
    // The iiwa: the floor's Coulomb 0.6 N m, its URDF's viscous 0.5 (above the floor's 0.3).
    let iiwa = Robot::bundled("iiwa").unwrap();
    for f in plant.joint_friction(&iiwa.model) {
        assert!(f.coulomb_from_floor && !f.viscous_from_floor && (f.coulomb - 0.6).abs() < 1e-12 && f.viscous == 0.5, "{f:?}");
    }
    // friction_scale scales the floor too, and 0 still removes all friction.
    let none = taskspace_sim::PlantConfig { friction_scale: 0.0, ..plant.clone() };
    assert!(none.joint_friction(&panda.model).iter().all(|f| f.viscous == 0.0 && f.coulomb == 0.0));
    // It acts on the Panda: the same run without the floor tracks differently.
    let config = ExperimentConfig::new(&panda, Law::Khatib, fast_once(), Condition::hydraulic()).unwrap();
    let with = run_experiment(&panda, &config, None).unwrap().metrics.rms_error.unwrap();
    let mut bare = config.clone();
    bare.condition.plant.friction_floor = None;
    let without = run_experiment(&panda, &bare, None).unwrap().metrics.rms_error.unwrap();
    assert!((with - without).abs() > 1e-5, "RMS with the floor {:.4} mm, without {:.4} mm", with * 1e3, without * 1e3);
}
