//! The robot of an experiment, as data and ready to run.
//!
//! [`RobotDescription`] is the robot as plain data: the URDF (where it came from and the SHA-256 of its text,
//! optionally the text itself), the task frame, the task point's offset on it and the rest posture. It is a
//! field of every [`crate::ExperimentConfig`], so every result, table file, sweep record and MCAP log says which
//! robot produced it, and a result can be rerun from its own record: the hash identifies the robot, and a URDF
//! whose text has another hash is refused with both hashes in the message.
//!
//! [`Robot`] is the description with its [`Model`] built, once per table or sweep worker, not per run or step.
//!
//! # Bundled robots
//! [`Robot::bundled`] knows three arms by name; their URDFs are compiled in, so they need no file:
//!
//! | name | URDF | task point | rest posture (rad) | why this rest |
//! |---|---|---|---|---|
//! | `sarcos` | `models/sarcos_master_arm.urdf` | origin of `hand` | `[0, -0.3, 0, 1.57, 0, 0, 0]` | SL's rest posture of the arm (the default arm) |
//! | `panda` | `models/panda_arm7.urdf` | origin of `panda_hand_tcp` (10.34 cm beyond the flange) | `[0, -π/4, 0, -3π/4, 0, π/2, π/4]` | Franka's "ready" pose: elbow bent, hand in front of the base, 0.31 m out and 0.49 m up |
//! | `iiwa` | `models/iiwa.urdf` | 10 cm beyond the flange `lbr_iiwa_link_7` along its axis, a tool like the Panda's | `[0, π/6, 0, -π/2, 0, π/3, 0]` | shoulder forward 30°, elbow bent 90°, tool pointing down in front of the base, 0.56 m out and 0.34 m up; all zeros (the mid-range) is straight up and singular |
//!
//! The iiwa's task point is a tool point and not the flange itself: the flange's origin lies on joint 7's axis
//! and nearly on joint 6's, so the wrist barely moves it, and law 8 (whose null-space damping is an acceleration
//! gain) then lets the wrist drift into joint 6's limit on the figure-8 (15 mm RMS error under `ideal`).
//!
//! # The default plane of a figure-8 (or circle)
//! [`Robot::default_plane`] is the vertical plane facing the base ([`Plane::facing`]): its normal is the
//! horizontal direction from the base (the world origin, where the URDF's root link sits) to the task point at
//! rest, its vertical axis world z, its horizontal axis `normal × z` (to the right seen from the base). On the
//! Panda and the iiwa, whose hands rest straight in front of the base along x, that is the y-z plane with the
//! horizontal axis -y. A task point at rest less than [`FACING_MIN_DISTANCE`] x the reach from the vertical
//! through the base faces no direction: refused, with the advice to give `trajectory.plane`.
//!
//! The default arm keeps its frontal x-z plane, the plane facing its torso's forward axis y (`y × z = x`), in
//! which its study was run: its base is the torso and its (right) hand rests at (0.40, 0.44) m, to the side of the
//! midline, so the direction to the hand would turn the figure by 47° and change every default-arm result.
//! Every experiment writes the plane it used into the configuration it records; a plane the user gives wins.
//!
//! # Checks of the rest posture
//! Every run starts at rest at the rest posture and the posture cost (9) pulls towards it, so a bad rest posture
//! spoils every run. [`Robot::check_rest`] (called when a robot is built and before every run) **refuses** (an
//! error, not a warning) a rest posture that is
//! - outside a joint's limits or closer to one than [`REST_LIMIT_MARGIN`] (or a tenth of the joint's range if
//!   that is smaller), since the posture cost would hold the arm against the limit spring;
//! - singular for the task: the smallest singular value of the task point's 3 x n position Jacobian below
//!   [`REST_SINGULAR_MARGIN`], where the damped least squares of the laws (default `dls_sigma` 0.05 m) is
//!   already active before the arm moves.

use std::sync::Arc;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use taskspace_controllers::Gains;
use taskspace_dynamics::{frame_placement, point_jacobian, Data, Model};

use crate::error::SimError;
use crate::trajectory::{Plane, Trajectory, TrajectoryConfig};

/// The bundled default arm (`models/sarcos_master_arm.urdf`), a stand-in for the paper's Sarcos Master Arm.
pub const DEFAULT_ARM_URDF: &str = include_str!("../../../models/sarcos_master_arm.urdf");
/// The bundled Franka Panda, fingers locked (`models/panda_arm7.urdf`).
pub const PANDA_URDF: &str = include_str!("../../../models/panda_arm7.urdf");
/// The bundled KUKA LBR iiwa (`models/iiwa.urdf`).
pub const IIWA_URDF: &str = include_str!("../../../models/iiwa.urdf");

/// A rest posture closer than this to a joint limit (rad), or than a tenth of the joint's range if smaller,
/// is refused.
pub const REST_LIMIT_MARGIN: f64 = 0.05;
/// A rest posture where the smallest singular value of the task point's position Jacobian is below this (m)
/// is refused as singular for the task.
pub const REST_SINGULAR_MARGIN: f64 = 0.05;

/// A task point at rest closer than this fraction of the arm's reach ([`Robot::reach`]) to the vertical through
/// the base has no facing direction for [`Robot::default_plane`].
pub const FACING_MIN_DISTANCE: f64 = 0.05;

/// The default arm's frontal plane (x, z): [`Plane::facing`] its torso's forward axis y.
pub const DEFAULT_ARM_PLANE: Plane = Plane { horizontal: [1.0, 0.0, 0.0], vertical: [0.0, 0.0, 1.0] };

/// The prefix of [`RobotDescription::urdf`] for a bundled robot (`bundled:panda`).
pub const BUNDLED_PREFIX: &str = "bundled:";

/// A bundled robot: name, URDF text, task frame, rest posture (see the [module documentation](self)).
struct Bundled {
    name: &'static str,
    urdf: &'static str,
    task_frame: &'static str,
    task_offset: [f64; 3],
    rest: [f64; 7],
}

const BUNDLED: [Bundled; 3] = {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_3, FRAC_PI_4, FRAC_PI_6};
    [
        Bundled {
            name: "sarcos",
            urdf: DEFAULT_ARM_URDF,
            task_frame: "hand",
            task_offset: [0.0; 3],
            rest: [0.0, -0.3, 0.0, 1.57, 0.0, 0.0, 0.0],
        },
        Bundled {
            name: "panda",
            urdf: PANDA_URDF,
            task_frame: "panda_hand_tcp",
            task_offset: [0.0; 3],
            rest: [0.0, -FRAC_PI_4, 0.0, -3.0 * FRAC_PI_4, 0.0, FRAC_PI_2, FRAC_PI_4],
        },
        Bundled {
            name: "iiwa",
            urdf: IIWA_URDF,
            task_frame: "lbr_iiwa_link_7",
            task_offset: [0.0, 0.0, 0.1],
            rest: [0.0, FRAC_PI_6, 0.0, -FRAC_PI_2, 0.0, FRAC_PI_3, 0.0],
        },
    ]
};

/// The names of the bundled robots.
pub const BUNDLED_ROBOTS: [&str; 3] = ["sarcos", "panda", "iiwa"];

/// The robot of an experiment as plain data (see the [module documentation](self)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotDescription {
    /// The robot's name (the URDF's `<robot name>`), for tables and sweep records.
    pub name: String,
    /// Where the URDF comes from: a file path, `bundled:NAME` for a bundled robot, or empty when
    /// `urdf_text` holds it.
    pub urdf: String,
    /// SHA-256 of the URDF text (lower-case hex): what identifies the robot. Empty in a hand-written
    /// description means "not checked": building the robot fills it in.
    #[serde(default)]
    pub urdf_sha256: String,
    /// The URDF text itself, so that the record alone reruns the run on another machine (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf_text: Option<String>,
    /// The frame (URDF link) carrying the task point.
    pub task_frame: String,
    /// The task point in the frame's coordinates (m).
    #[serde(default)]
    pub task_offset: [f64; 3],
    /// The rest posture: the start of every run and the default `q_rest` of the posture cost (9) (rad).
    pub rest: Vec<f64>,
}

impl RobotDescription {
    /// The description of the default arm ([`Robot::default_arm`]).
    pub fn default_arm() -> Self {
        Robot::default_arm().description()
    }

    /// A short label for tables and sweep records: the name and the first 12 hex digits of the hash.
    pub fn label(&self) -> String {
        format!("{}@{}", self.name, &self.urdf_sha256[..self.urdf_sha256.len().min(12)])
    }
}

/// SHA-256 of `text` in lower-case hex.
pub fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
}

/// A robot ready for experiments: its description and the true model (the plant) built from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// The true model (the plant).
    pub model: Model,
    /// The frame whose origin, moved by `task_offset`, is the task point.
    pub task_frame: String,
    /// The task point in the task frame's coordinates (m).
    pub task_offset: [f64; 3],
    /// Rest posture: the start of every run and the `q_rest` of the posture cost (9).
    pub rest: Vec<f64>,
    /// The robot's name (the URDF's `<robot name>`).
    pub name: String,
    /// Where the URDF came from (see [`RobotDescription::urdf`]).
    pub urdf_source: String,
    urdf_text: Arc<str>,
    urdf_sha256: String,
}

impl Robot {
    /// A robot from its model and the URDF text it was built from: `source` says where the text came from (a
    /// path, `bundled:NAME`, or empty). The task frame must exist and the rest posture pass
    /// [`Robot::check_rest`]. The model must be the URDF's own: every record names the robot by its URDF's
    /// hash, so a model changed after loading (another gravity, rotor inertias from `Model::with_armature`, an
    /// edited body) would run under the name of a robot it is not; it is refused, saying what differs.
    pub fn new(
        model: Model,
        urdf_text: impl Into<Arc<str>>,
        source: &str,
        task_frame: &str,
        task_offset: [f64; 3],
        rest: Vec<f64>,
    ) -> Result<Self, SimError> {
        let text: Arc<str> = urdf_text.into();
        let parsed = Model::from_urdf_str(&text)
            .map_err(|e| SimError::InvalidConfig(format!("robot: the URDF text given with the model does not load ({e})")))?;
        if parsed != model {
            let what = if parsed.gravity() != model.gravity() {
                format!("its gravity is {:?}, the URDF's {:?}", model.gravity().as_slice(), parsed.gravity().as_slice())
            } else if parsed.armature() != model.armature() {
                format!("it has rotor inertias {:?}, which a URDF cannot state", model.armature())
            } else {
                "its joints, bodies or frames differ".to_string()
            };
            return Err(SimError::InvalidConfig(format!(
                "robot '{}': the model is not its URDF's ({what}); every result names a robot by its URDF, so the \
                 experiments take a model loaded from a URDF unchanged",
                model.name()
            )));
        }
        Robot::assemble(model, text, source, task_frame, task_offset, rest)
    }

    /// [`Robot::new`] for a model just loaded from `text`.
    fn assemble(model: Model, text: Arc<str>, source: &str, task_frame: &str, task_offset: [f64; 3], rest: Vec<f64>) -> Result<Self, SimError> {
        let robot = Robot {
            name: model.name().to_string(),
            model,
            task_frame: task_frame.to_string(),
            task_offset,
            rest,
            urdf_source: source.to_string(),
            urdf_sha256: sha256_hex(&text),
            urdf_text: text,
        };
        robot.check_rest()?;
        Ok(robot)
    }

    /// A robot from URDF text (see [`Robot::new`]).
    pub fn from_urdf_text(
        text: impl Into<Arc<str>>,
        source: &str,
        task_frame: &str,
        task_offset: [f64; 3],
        rest: Vec<f64>,
    ) -> Result<Self, SimError> {
        let text: Arc<str> = text.into();
        let model = Model::from_urdf_str(&text).map_err(|e| match source {
            "" => SimError::Dynamics(e),
            path => SimError::InvalidConfig(format!("robot URDF {path}: {e}")),
        })?;
        Robot::assemble(model, text, source, task_frame, task_offset, rest)
    }

    /// A bundled robot by name (`sarcos`, `panda`, `iiwa`: [`BUNDLED_ROBOTS`]) with its task frame and
    /// documented rest posture (see the [module documentation](self)).
    pub fn bundled(name: &str) -> Result<Self, SimError> {
        let b = BUNDLED.iter().find(|b| b.name == name).ok_or_else(|| {
            SimError::InvalidConfig(format!("unknown bundled robot '{name}' (known: {})", BUNDLED_ROBOTS.join(", ")))
        })?;
        Robot::from_urdf_text(b.urdf, &format!("{BUNDLED_PREFIX}{}", b.name), b.task_frame, b.task_offset, b.rest.to_vec())
    }

    /// The default arm, task point at the origin of `hand`, SL's rest posture (SAA = -0.3, EB = 1.57).
    pub fn default_arm() -> Self {
        Robot::bundled("sarcos").expect("the bundled default arm is valid")
    }

    /// Whether this is the bundled default arm's URDF (whatever its rest posture).
    pub fn is_default_arm(&self) -> bool {
        static HASH: std::sync::OnceLock<String> = std::sync::OnceLock::new();
        self.urdf_sha256 == *HASH.get_or_init(|| sha256_hex(DEFAULT_ARM_URDF))
    }

    /// A robot from a URDF file; without a rest posture, the middle of each joint's range (0 if unlimited),
    /// which must then pass the checks like any other (the iiwa's mid-range is singular: give one).
    pub fn from_urdf_file(path: &str, task_frame: &str, rest: Option<Vec<f64>>) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::Io { path: path.to_string(), reason: e.to_string() })?;
        let model = Model::from_urdf_str(&text).map_err(|e| SimError::InvalidConfig(format!("robot URDF {path}: {e}")))?;
        let rest = rest.unwrap_or_else(|| mid_range(&model));
        Robot::from_urdf_text(text, path, task_frame, [0.0; 3], rest)
    }

    /// The robot of a description. The URDF is `urdf_text` if given, else the bundled robot or the file named by
    /// `urdf`; its hash must be `urdf_sha256` (unless that is empty): another text is another robot, and the
    /// error names both hashes.
    pub fn from_description(d: &RobotDescription) -> Result<Self, SimError> {
        let (text, source): (Arc<str>, &str) = match (&d.urdf_text, d.urdf.strip_prefix(BUNDLED_PREFIX)) {
            (Some(text), _) => (Arc::from(text.as_str()), d.urdf.as_str()),
            (None, Some(name)) => {
                let b = BUNDLED.iter().find(|b| b.name == name).ok_or_else(|| {
                    SimError::InvalidConfig(format!("robot.urdf: unknown bundled robot '{name}' (known: {})", BUNDLED_ROBOTS.join(", ")))
                })?;
                (Arc::from(b.urdf), d.urdf.as_str())
            }
            (None, None) if d.urdf.is_empty() => {
                return Err(SimError::InvalidConfig("robot: neither urdf (a path or bundled:NAME) nor urdf_text is given".into()))
            }
            (None, None) => {
                let text = std::fs::read_to_string(&d.urdf)
                    .map_err(|e| SimError::Io { path: d.urdf.clone(), reason: format!("robot.urdf: {e}") })?;
                (Arc::from(text), d.urdf.as_str())
            }
        };
        let actual = sha256_hex(&text);
        if !d.urdf_sha256.is_empty() && actual != d.urdf_sha256 {
            let from = if d.urdf_text.is_some() { "robot.urdf_text".to_string() } else { format!("robot.urdf {}", d.urdf) };
            return Err(SimError::InvalidConfig(format!(
                "{from} has sha256 {actual}, but the description records robot.urdf_sha256 {}: not the same robot",
                d.urdf_sha256
            )));
        }
        let robot = Robot::from_urdf_text(text, source, &d.task_frame, d.task_offset, d.rest.clone())?;
        if !d.name.is_empty() && d.name != robot.name {
            return Err(SimError::InvalidConfig(format!("robot.name is '{}', but the URDF's robot is '{}'", d.name, robot.name)));
        }
        Ok(robot)
    }

    /// The robot as data, without the URDF text (the hash identifies it; see [`Robot::description_with_urdf`]).
    pub fn description(&self) -> RobotDescription {
        RobotDescription {
            name: self.name.clone(),
            urdf: self.urdf_source.clone(),
            urdf_sha256: self.urdf_sha256.clone(),
            // Without a source, the text is the only way back to the robot.
            urdf_text: self.urdf_source.is_empty().then(|| self.urdf_text.to_string()),
            task_frame: self.task_frame.clone(),
            task_offset: self.task_offset,
            rest: self.rest.clone(),
        }
    }

    /// The robot as data with the URDF text, so that the record alone rebuilds it anywhere.
    pub fn description_with_urdf(&self) -> RobotDescription {
        RobotDescription { urdf_text: Some(self.urdf_text.to_string()), ..self.description() }
    }

    /// The URDF text.
    pub fn urdf_text(&self) -> &str {
        &self.urdf_text
    }

    /// SHA-256 of the URDF text.
    pub fn urdf_sha256(&self) -> &str {
        &self.urdf_sha256
    }

    /// Whether `d` describes this robot: the same URDF hash, task frame, offset and rest posture (the path and
    /// the presence of the text do not matter). Returns what differs.
    pub fn matches(&self, d: &RobotDescription) -> Result<(), String> {
        if !d.urdf_sha256.is_empty() && d.urdf_sha256 != self.urdf_sha256 {
            return Err(format!("robot.urdf_sha256 is {}, the robot's URDF has {}", d.urdf_sha256, self.urdf_sha256));
        }
        if d.task_frame != self.task_frame {
            return Err(format!("robot.task_frame is '{}', the robot's is '{}'", d.task_frame, self.task_frame));
        }
        if d.task_offset != self.task_offset {
            return Err(format!("robot.task_offset is {:?}, the robot's is {:?}", d.task_offset, self.task_offset));
        }
        if d.rest != self.rest {
            return Err(format!("robot.rest is {:?}, the robot's is {:?}", d.rest, self.rest));
        }
        Ok(())
    }

    /// The default gains of this robot: the SL gains ([`Gains::default`]) on the default arm, whose lab they come
    /// from, and [`Gains::for_robot`] (derived from the inertia at rest and the effort limits) on any other;
    /// `q_rest` is the rest posture on both.
    pub fn default_gains(&self) -> Result<Gains, SimError> {
        if self.is_default_arm() {
            Ok(Gains { q_rest: self.rest.clone(), ..Gains::default() })
        } else {
            Ok(Gains::for_robot(&self.model, &self.rest)?)
        }
    }

    /// The shoulder (the origin of the first joint, world frame) and the arm's reach (m): the length of the
    /// chain of joint origins at rest plus the task point's distance from the last one. No posture puts the
    /// task point farther than the reach from the shoulder (the triangle inequality along the chain), so a
    /// trajectory beyond it cannot be tracked.
    pub fn reach(&self) -> Result<(Vector3<f64>, f64), SimError> {
        let mut data = Data::new(&self.model);
        let tip = self.rest_task_position()?;
        taskspace_dynamics::forward_kinematics(&self.model, &mut data, &self.rest)?;
        let origins: Vec<Vector3<f64>> = (0..self.model.nv()).map(|j| data.joint_placement(j).trans).collect();
        let Some(&shoulder) = origins.first() else {
            return Ok((tip, 0.0));
        };
        // Along the kinematic tree: each joint's distance from its parent joint.
        let mut reach = 0.0;
        for (j, joint) in self.model.joints().iter().enumerate() {
            if let Some(parent) = joint.parent {
                reach += (origins[j] - origins[parent]).norm();
            }
        }
        let frame = self.model.frame_id(&self.task_frame)?;
        let carrier = self.model.frame(frame).joint.unwrap_or(0);
        Ok((shoulder, reach + (tip - origins[carrier]).norm()))
    }

    /// The default plane of a planar trajectory on this robot: the vertical plane facing the base, or the
    /// default arm's frontal plane (see the [module documentation](self)). An error when the task point at rest
    /// is (nearly) above or below the base.
    pub fn default_plane(&self) -> Result<Plane, SimError> {
        if self.is_default_arm() {
            return Ok(DEFAULT_ARM_PLANE);
        }
        let tip = self.rest_task_position()?;
        let (_, reach) = self.reach()?;
        let distance = tip.x.hypot(tip.y);
        let refused = || {
            SimError::InvalidConfig(format!(
                "trajectory.plane: the task point of '{}' at rest is {distance:.3} m from the vertical through the base, \
                 less than {FACING_MIN_DISTANCE} x its reach of {reach:.3} m, so no vertical plane faces the base: give trajectory.plane",
                self.name
            ))
        };
        if !(distance >= FACING_MIN_DISTANCE * reach) {
            return Err(refused());
        }
        Plane::facing([tip.x, tip.y, 0.0]).ok_or_else(refused)
    }

    /// `config` placed where an experiment on this robot places it: starting at the task point at rest, in the
    /// robot's [`Robot::default_plane`] unless `config` gives its plane.
    pub fn trajectory(&self, mut config: TrajectoryConfig) -> Result<Trajectory, SimError> {
        config.resolve_plane(|| self.default_plane())?;
        Trajectory::new(config, self.rest_task_position()?)
    }

    /// Refuses a trajectory that leaves the arm's reachable workspace ([`Robot::reach`]), sampled every 1 % of
    /// its duration: no controller can track it, and a run would only report a large error. Every experiment
    /// checks its trajectory before the run; `Robot::trajectory` places a configuration as an experiment does.
    pub fn check_reach(&self, trajectory: &Trajectory) -> Result<(), SimError> {
        let (shoulder, reach) = self.reach()?;
        for k in 0..=100 {
            let t = trajectory.duration() * k as f64 / 100.0;
            let distance = (trajectory.sample(t).x - shoulder).norm();
            if distance > reach {
                return Err(SimError::InvalidConfig(format!(
                    "trajectory: x_d(t = {t:.2} s) is {distance:.3} m from the shoulder of '{}', beyond its reach of {reach:.3} m \
                     (make the trajectory smaller or move the rest posture)",
                    self.name
                )));
            }
        }
        Ok(())
    }

    /// The task point at the rest posture (world frame, m).
    pub fn rest_task_position(&self) -> Result<Vector3<f64>, SimError> {
        let frame = self.model.frame_id(&self.task_frame)?;
        let mut data = Data::new(&self.model);
        let placement = frame_placement(&self.model, &mut data, &self.rest, frame)?;
        Ok(placement.act_point(&Vector3::from(self.task_offset)))
    }

    /// Refuses a rest posture of the wrong length, non-finite, outside or near the joint limits, or singular
    /// for the task (see the [module documentation](self)).
    pub fn check_rest(&self) -> Result<(), SimError> {
        let frame = self.model.frame_id(&self.task_frame)?;
        if let Some(i) = self.task_offset.iter().position(|x| !x.is_finite()) {
            return Err(SimError::InvalidConfig(format!("robot.task_offset[{i}] is not finite")));
        }
        crate::error::check_input("rest posture", &self.rest, self.model.nv())?;
        for (j, &q) in self.model.joints().iter().zip(&self.rest) {
            let (lo, hi) = (j.limits.lower, j.limits.upper);
            if !(lo.is_finite() && hi.is_finite()) || j.continuous {
                continue;
            }
            let margin = REST_LIMIT_MARGIN.min(0.1 * (hi - lo));
            if q < lo + margin || q > hi - margin {
                return Err(SimError::InvalidConfig(format!(
                    "robot.rest: joint '{}' at {q:.4} rad is outside its limits [{lo:.4}, {hi:.4}] or within {margin:.3} rad of them",
                    j.name
                )));
            }
        }
        let mut data = Data::new(&self.model);
        let jac = point_jacobian(&self.model, &mut data, &self.rest, frame, &Vector3::from(self.task_offset))?;
        let sigma_min = jac.clone().svd(false, false).singular_values.min();
        if !(sigma_min >= REST_SINGULAR_MARGIN) {
            return Err(SimError::InvalidConfig(format!(
                "robot.rest is singular for the task point on '{}': the smallest singular value of its Jacobian is {sigma_min:.4} m, \
                 below {REST_SINGULAR_MARGIN} m (give a rest posture with the elbow bent)",
                self.task_frame
            )));
        }
        Ok(())
    }
}

/// The middle of each joint's range (0 where unlimited).
pub fn mid_range(model: &Model) -> Vec<f64> {
    model
        .joints()
        .iter()
        .map(|j| {
            let l = j.limits;
            if l.lower.is_finite() && l.upper.is_finite() {
                0.5 * (l.lower + l.upper)
            } else {
                0.0
            }
        })
        .collect()
}
