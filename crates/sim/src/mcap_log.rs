//! MCAP logs of a run, readable by Foxglove and by the official `mcap` readers.
//!
//! Channels (JSON messages, each with a JSON schema):
//! - `/joint_state` (`taskspace.JointState`): `t`, `name[]`, `q[]`, `v[]` (true plant state);
//! - `/task` (`taskspace.TaskState`): `t`, `x_d[3]`, `x[3]`, `e[3]`, `error_norm`;
//! - `/torque` (`taskspace.Torque`): `t`, `commanded[]`, `applied[]` (the torque the actuators deliver);
//! - `/hydraulic` (`taskspace.Hydraulic`), with the hydraulic actuator only: `t`, `pressure_a[]`,
//!   `pressure_b[]` (Pa), `spool[]` (1 = fully open towards A);
//! - `/tf` (`foxglove.FrameTransform`): one message per link, its world placement relative to the root link,
//!   so the arm shows in Foxglove's 3-D panel (at most 100 Hz).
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
use taskspace_dynamics::{Model, Transform};

use crate::error::SimError;

/// One logged instant.
#[derive(Clone, Copy, Debug)]
pub struct LogSample<'a> {
    /// Time (s).
    pub t: f64,
    /// True joint positions.
    pub q: &'a [f64],
    /// True joint velocities.
    pub v: &'a [f64],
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
}

const JOINT_STATE_SCHEMA: &str = r#"{"type":"object","title":"taskspace.JointState","properties":{"t":{"type":"number","description":"time (s)"},"name":{"type":"array","items":{"type":"string"}},"q":{"type":"array","items":{"type":"number"},"description":"joint positions (rad)"},"v":{"type":"array","items":{"type":"number"},"description":"joint velocities (rad/s)"}}}"#;
const TASK_SCHEMA: &str = r#"{"type":"object","title":"taskspace.TaskState","properties":{"t":{"type":"number"},"x_d":{"type":"array","items":{"type":"number"},"description":"desired position (m)"},"x":{"type":"array","items":{"type":"number"},"description":"actual position (m)"},"e":{"type":"array","items":{"type":"number"},"description":"x_d - x (m)"},"error_norm":{"type":"number","description":"|x_d - x| (m)"}}}"#;
const TORQUE_SCHEMA: &str = r#"{"type":"object","title":"taskspace.Torque","properties":{"t":{"type":"number"},"commanded":{"type":"array","items":{"type":"number"},"description":"controller output (N m)"},"applied":{"type":"array","items":{"type":"number"},"description":"delivered by the valves (N m)"}}}"#;
const HYDRAULIC_SCHEMA: &str = r#"{"type":"object","title":"taskspace.Hydraulic","properties":{"t":{"type":"number"},"pressure_a":{"type":"array","items":{"type":"number"},"description":"chamber A pressure (Pa)"},"pressure_b":{"type":"array","items":{"type":"number"},"description":"chamber B pressure (Pa)"},"spool":{"type":"array","items":{"type":"number"},"description":"spool position (1 = fully open towards A)"}}}"#;
const FRAME_TRANSFORM_SCHEMA: &str = r#"{"title":"foxglove.FrameTransform","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"rotation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}}"#;

fn io_error(path: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Io { path: path.display().to_string(), reason: e.to_string() }
}

impl McapLog {
    /// Creates the file at `path` and its channels for `model`; `metadata` (the run's configuration, say) is
    /// stored as an MCAP metadata record named `taskspace.run`.
    pub fn create(path: impl AsRef<Path>, model: &Model, metadata: &BTreeMap<String, String>) -> Result<Self, SimError> {
        let path = path.as_ref().to_path_buf();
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
        self.write(self.channels.joint_state, s.t, &json!({"t": s.t, "name": self.joint_names, "q": s.q, "v": s.v}))?;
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
            let sec = s.t.max(0.0).floor();
            let nsec = ((s.t.max(0.0) - sec) * 1e9).round().min(999_999_999.0);
            for (name, x) in frame_names.iter().zip(frames) {
                let r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(x.rot));
                let message = json!({
                    "timestamp": {"sec": sec as u64, "nsec": nsec as u64},
                    "parent_frame_id": self.root_frame,
                    "child_frame_id": name,
                    "translation": {"x": x.trans.x, "y": x.trans.y, "z": x.trans.z},
                    "rotation": {"x": r.i, "y": r.j, "z": r.k, "w": r.w},
                });
                self.write(self.channels.tf, s.t, &message)?;
            }
        }
        Ok(())
    }

    /// Writes the summary and footer and closes the file.
    pub fn finish(mut self) -> Result<(), SimError> {
        self.writer.finish().map_err(|e| io_error(&self.path, e))?;
        Ok(())
    }
}
