//! MCAP logs of a run, readable by Foxglove and by the official `mcap` readers.
//!
//! Channels (JSON messages, each with a JSON schema):
//! - `/joint_state` (`taskspace.JointState`): `t`, `name[]`, `q[]`, `v[]` (true plant state), `q_measured[]`,
//!   `v_measured[]` (what the sensors gave the controller: noise, quantisation, velocity estimate, delay);
//! - `/task` (`taskspace.TaskState`): `t`, `x_d[3]`, `x[3]`, `e[3]`, `error_norm`;
//! - `/torque` (`taskspace.Torque`): `t`, `commanded[]`, `applied[]` (the torque the actuators deliver);
//! - `/hydraulic` (`taskspace.Hydraulic`), with the hydraulic actuator only: `t`, `pressure_a[]`,
//!   `pressure_b[]` (Pa), `spool[]` (1 = fully open towards A);
//! - `/tf` (`foxglove.FrameTransform`): one message per link, its world placement relative to the root link
//!   (at most 100 Hz);
//! - `/scene/robot`, `/scene/skeleton`, `/scene/task` (`foxglove.SceneUpdate`): the links' URDF visuals (meshes
//!   by reference), capsules between the joints for an arm whose meshes do not load, the desired and actual
//!   task-point paths and the contact scenario's obstacle ([`crate::scene`]), so the 3-D panel shows the arm,
//!   its paths and what it touches. `docs/foxglove-layout.json` opens that panel beside the error and torque
//!   plots.
//!
//! The `foxglove.*` channels carry Foxglove's published JSON schemas (`schemas/foxglove/`), against which the
//! Python tests validate every message.
//!
//! Every numeric field is plottable by path in Foxglove (`/joint_state.q[3]`, `/task.error_norm`). The writer
//! finishes the file (summary and footer) when [`McapLog::finish`] is called and also when it is dropped, so a
//! run that diverges or stops with an error still leaves a complete, readable file.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use serde_json::json;
use taskspace_dynamics::Transform;

use crate::error::SimError;
use crate::robot::Robot;
use crate::scene::{quaternion, time, ObstacleScene, RobotScene, TaskScene};

/// One logged instant.
#[derive(Clone, Copy, Debug)]
pub struct LogSample<'a> {
    /// Time (s).
    pub t: f64,
    /// True joint positions.
    pub q: &'a [f64],
    /// True joint velocities.
    pub v: &'a [f64],
    /// The joint positions the sensors gave the controller.
    pub q_measured: &'a [f64],
    /// The joint velocities the sensors gave the controller.
    pub v_measured: &'a [f64],
    /// Commanded torques.
    pub tau_cmd: &'a [f64],
    /// Applied torques (after valve and saturation).
    pub tau: &'a [f64],
    /// Desired task position.
    pub x_d: &'a Vector3<f64>,
    /// Actual task position.
    pub x: &'a Vector3<f64>,
    /// Chamber pressures and spool positions of a hydraulic actuator.
    pub hydraulic: Option<crate::actuator::HydraulicSignals<'a>>,
}

struct Channels {
    joint_state: u16,
    task: u16,
    torque: u16,
    tf: u16,
    scene_robot: u16,
    scene_skeleton: u16,
    scene_task: u16,
    /// Added at the first sample with hydraulic signals.
    hydraulic: Option<u16>,
}

/// An open MCAP log.
pub struct McapLog {
    writer: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    channels: Channels,
    sequence: u32,
    joint_names: Vec<String>,
    root_frame: String,
    last_tf_time: f64,
    /// The robot's scene, written at the first sample (then `None`).
    robot_scene: Option<RobotScene>,
    task_scene: TaskScene,
    /// The time of the last sample, and whether the last path points have been written.
    last_time: f64,
    scene_finished: bool,
}

const JOINT_STATE_SCHEMA: &str = r#"{"type":"object","title":"taskspace.JointState","properties":{"t":{"type":"number","description":"time (s)"},"name":{"type":"array","items":{"type":"string"}},"q":{"type":"array","items":{"type":"number"},"description":"joint positions (rad)"},"v":{"type":"array","items":{"type":"number"},"description":"joint velocities (rad/s)"},"q_measured":{"type":"array","items":{"type":"number"},"description":"measured joint positions, as the controller got them (rad)"},"v_measured":{"type":"array","items":{"type":"number"},"description":"measured joint velocities, as the controller got them (rad/s)"}}}"#;
const TASK_SCHEMA: &str = r#"{"type":"object","title":"taskspace.TaskState","properties":{"t":{"type":"number"},"x_d":{"type":"array","items":{"type":"number"},"description":"desired position (m)"},"x":{"type":"array","items":{"type":"number"},"description":"actual position (m)"},"e":{"type":"array","items":{"type":"number"},"description":"x_d - x (m)"},"error_norm":{"type":"number","description":"|x_d - x| (m)"}}}"#;
const TORQUE_SCHEMA: &str = r#"{"type":"object","title":"taskspace.Torque","properties":{"t":{"type":"number"},"commanded":{"type":"array","items":{"type":"number"},"description":"controller output (N m)"},"applied":{"type":"array","items":{"type":"number"},"description":"delivered by the valves (N m)"}}}"#;
const HYDRAULIC_SCHEMA: &str = r#"{"type":"object","title":"taskspace.Hydraulic","properties":{"t":{"type":"number"},"pressure_a":{"type":"array","items":{"type":"number"},"description":"chamber A pressure (Pa)"},"pressure_b":{"type":"array","items":{"type":"number"},"description":"chamber B pressure (Pa)"},"spool":{"type":"array","items":{"type":"number"},"description":"spool position (1 = fully open towards A)"}}}"#;
/// Foxglove's published schemas (see `schemas/foxglove/README.md`).
const FRAME_TRANSFORM_SCHEMA: &str = include_str!("../schemas/foxglove/FrameTransform.json");
const SCENE_UPDATE_SCHEMA: &str = include_str!("../schemas/foxglove/SceneUpdate.json");

fn io_error(path: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Io { path: path.display().to_string(), reason: e.to_string() }
}

impl McapLog {
    /// Creates the file at `path` and its channels for `robot` (with `obstacle`, the contact scenario's, in the
    /// scene); `metadata` (the run's configuration, say) is stored as an MCAP metadata record named
    /// `taskspace.run`.
    pub fn create(
        path: impl AsRef<Path>,
        robot: &Robot,
        obstacle: Option<ObstacleScene>,
        metadata: &BTreeMap<String, String>,
    ) -> Result<Self, SimError> {
        let path = path.as_ref().to_path_buf();
        let model = &robot.model;
        let robot_scene = RobotScene::new(robot)?;
        let file = File::create(&path).map_err(|e| io_error(&path, e))?;
        let mut writer = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .create(BufWriter::new(file))
            .map_err(|e| io_error(&path, e))?;
        let mut channel = |schema_name: &str, schema: &str, topic: &str| -> Result<u16, SimError> {
            let id = writer.add_schema(schema_name, "jsonschema", schema.as_bytes()).map_err(|e| io_error(&path, e))?;
            writer.add_channel(id, topic, "json", &BTreeMap::new()).map_err(|e| io_error(&path, e))
        };
        let channels = Channels {
            joint_state: channel("taskspace.JointState", JOINT_STATE_SCHEMA, "/joint_state")?,
            task: channel("taskspace.TaskState", TASK_SCHEMA, "/task")?,
            torque: channel("taskspace.Torque", TORQUE_SCHEMA, "/torque")?,
            tf: channel("foxglove.FrameTransform", FRAME_TRANSFORM_SCHEMA, "/tf")?,
            scene_robot: channel("foxglove.SceneUpdate", SCENE_UPDATE_SCHEMA, "/scene/robot")?,
            scene_skeleton: channel("foxglove.SceneUpdate", SCENE_UPDATE_SCHEMA, "/scene/skeleton")?,
            scene_task: channel("foxglove.SceneUpdate", SCENE_UPDATE_SCHEMA, "/scene/task")?,
            hydraulic: None,
        };
        writer
            .write_metadata(&mcap::records::Metadata { name: "taskspace.run".into(), metadata: metadata.clone() })
            .map_err(|e| io_error(&path, e))?;
        Ok(McapLog {
            writer,
            path,
            channels,
            sequence: 0,
            joint_names: model.joint_names().into_iter().map(String::from).collect(),
            root_frame: model.frames()[0].name.clone(),
            last_tf_time: f64::NEG_INFINITY,
            robot_scene: Some(robot_scene),
            task_scene: TaskScene::new(&model.frames()[0].name, obstacle),
            last_time: 0.0,
            scene_finished: false,
        })
    }

    fn write(&mut self, channel_id: u16, t: f64, message: &serde_json::Value) -> Result<(), SimError> {
        let time = (t.max(0.0) * 1e9).round() as u64;
        let header = mcap::records::MessageHeader { channel_id, sequence: self.sequence, log_time: time, publish_time: time };
        self.sequence = self.sequence.wrapping_add(1);
        let bytes = serde_json::to_vec(message).map_err(|e| io_error(&self.path, e))?;
        self.writer.write_to_known_channel(&header, &bytes).map_err(|e| io_error(&self.path, e))
    }

    /// Logs one instant; `frames` are the world placements of the model's frames (names in `frame_names`),
    /// written to `/tf` at most every 10 ms.
    pub fn write_sample(&mut self, s: &LogSample, frame_names: &[String], frames: &[Transform]) -> Result<(), SimError> {
        self.last_time = s.t;
        if let Some(scene) = self.robot_scene.take() {
            self.write(self.channels.scene_robot, s.t, &scene.links())?;
            self.write(self.channels.scene_skeleton, s.t, &scene.skeleton())?;
        }
        self.write(self.channels.joint_state, s.t, &json!({"t": s.t, "name": self.joint_names, "q": s.q, "v": s.v, "q_measured": s.q_measured, "v_measured": s.v_measured}))?;
        let e = s.x_d - s.x;
        self.write(
            self.channels.task,
            s.t,
            &json!({"t": s.t, "x_d": s.x_d.as_slice(), "x": s.x.as_slice(), "e": e.as_slice(), "error_norm": e.norm()}),
        )?;
        self.write(self.channels.torque, s.t, &json!({"t": s.t, "commanded": s.tau_cmd, "applied": s.tau}))?;
        if let Some(h) = &s.hydraulic {
            let channel = match self.channels.hydraulic {
                Some(id) => id,
                None => {
                    let path = &self.path;
                    let schema = self
                        .writer
                        .add_schema("taskspace.Hydraulic", "jsonschema", HYDRAULIC_SCHEMA.as_bytes())
                        .map_err(|e| io_error(path, e))?;
                    let id = self.writer.add_channel(schema, "/hydraulic", "json", &BTreeMap::new()).map_err(|e| io_error(path, e))?;
                    *self.channels.hydraulic.insert(id)
                }
            };
            let message = json!({"t": s.t, "pressure_a": h.pressure_a, "pressure_b": h.pressure_b, "spool": h.spool});
            self.write(channel, s.t, &message)?;
        }
        if s.t - self.last_tf_time >= 0.01 - 1e-9 {
            self.last_tf_time = s.t;
            for (name, x) in frame_names.iter().zip(frames) {
                let r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(x.rot));
                let message = json!({
                    "timestamp": time(s.t),
                    "parent_frame_id": self.root_frame,
                    "child_frame_id": name,
                    "translation": {"x": x.trans.x, "y": x.trans.y, "z": x.trans.z},
                    "rotation": quaternion(&r),
                });
                self.write(self.channels.tf, s.t, &message)?;
            }
            if let Some(update) = self.task_scene.sample(s.t, s.x_d, s.x) {
                self.write(self.channels.scene_task, s.t, &update)?;
            }
        }
        Ok(())
    }

    /// The path points since the last chunk (once).
    fn finish_scene(&mut self) -> Result<(), SimError> {
        if !std::mem::replace(&mut self.scene_finished, true) {
            if let Some(update) = self.task_scene.finish(self.last_time) {
                self.write(self.channels.scene_task, self.last_time, &update)?;
            }
        }
        Ok(())
    }

    /// Writes the last path points, the summary and the footer, and closes the file.
    pub fn finish(mut self) -> Result<(), SimError> {
        self.finish_scene()?;
        self.writer.finish().map_err(|e| io_error(&self.path, e))?;
        Ok(())
    }
}

impl Drop for McapLog {
    /// A log dropped without [`McapLog::finish`] (a run that stopped with an error) still gets its last path
    /// points; the `mcap` writer then finishes the file itself.
    fn drop(&mut self) {
        let _ = self.finish_scene();
    }
}
