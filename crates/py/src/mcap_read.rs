//! Reading an MCAP log (as `taskspace_sim::mcap_log` writes it) back into numpy arrays.
//!
//! Every JSON channel becomes a table of columns, one row per message: a number becomes an (N,) array, an
//! array of k numbers an (N, k) array, a nested object's fields `parent.child` columns, and a string a list
//! of N strings. Messages on `/tf` (`foxglove.FrameTransform`, one per link per instant) are grouped by
//! `child_frame_id` instead, one table per frame. Messages of `foxglove.SceneUpdate` channels (`/scene/*`: the
//! 3-D scene's geometry, not time series) are skipped. Metadata records come back as dicts of strings.

use std::collections::BTreeMap;
use std::path::PathBuf;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;

use crate::errors::{guard, read_file, TaskspaceError};

/// One column under construction.
enum Column {
    Numbers { values: Vec<f64>, width: Option<usize> },
    Strings(Vec<String>),
    /// Arrays of strings (joint names): one list per message.
    Lists(Vec<Vec<String>>),
}

/// The columns of one topic (or one frame of `/tf`).
#[derive(Default)]
struct Columns {
    rows: usize,
    columns: BTreeMap<String, Column>,
}

impl Columns {
    /// Appends one message's fields (flattened with `prefix`).
    fn push(&mut self, message: &serde_json::Map<String, Value>) -> Result<(), String> {
        let row = self.rows;
        self.push_object("", message, row)?;
        self.rows += 1;
        // A field missing from this message but present before: the table would be ragged.
        for (name, column) in &self.columns {
            let len = match column {
                Column::Numbers { values, width } => values.len() / width.unwrap_or(1).max(1),
                Column::Strings(s) => s.len(),
                Column::Lists(l) => l.len(),
            };
            if len != self.rows {
                return Err(format!("field '{name}' is missing from message {row}"));
            }
        }
        Ok(())
    }

    fn push_object(&mut self, prefix: &str, object: &serde_json::Map<String, Value>, row: usize) -> Result<(), String> {
        for (key, value) in object {
            let name = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
            match value {
                Value::Object(inner) => self.push_object(&name, inner, row)?,
                Value::Number(x) => self.push_numbers(&name, &[x.as_f64().unwrap_or(f64::NAN)], None, row)?,
                Value::Array(items) if items.iter().all(Value::is_number) => {
                    let v: Vec<f64> = items.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect();
                    self.push_numbers(&name, &v, Some(v.len()), row)?
                }
                Value::String(s) => match self.columns.entry(name.clone()).or_insert_with(|| Column::Strings(Vec::new())) {
                    Column::Strings(v) if v.len() == row => v.push(s.clone()),
                    _ => return Err(format!("field '{name}' changes type or appears twice in message {row}")),
                },
                // Arrays of strings (joint names) or of mixed values, as text.
                Value::Array(items) => {
                    let text: Vec<String> =
                        items.iter().map(|x| x.as_str().map(str::to_string).unwrap_or_else(|| x.to_string())).collect();
                    match self.columns.entry(name.clone()).or_insert_with(|| Column::Lists(Vec::new())) {
                        Column::Lists(v) if v.len() == row => v.push(text),
                        _ => return Err(format!("field '{name}' changes type or appears twice in message {row}")),
                    }
                }
                Value::Bool(b) => self.push_numbers(&name, &[f64::from(u8::from(*b))], None, row)?,
                Value::Null => self.push_numbers(&name, &[f64::NAN], None, row)?,
            }
        }
        Ok(())
    }

    fn push_numbers(&mut self, name: &str, v: &[f64], width: Option<usize>, row: usize) -> Result<(), String> {
        let column = self.columns.entry(name.to_string()).or_insert_with(|| Column::Numbers { values: Vec::new(), width });
        match column {
            Column::Numbers { values, width: w } if *w == width && values.len() == row * width.unwrap_or(1) => {
                values.extend_from_slice(v);
                Ok(())
            }
            Column::Numbers { width: w, .. } if *w != width => Err(format!(
                "field '{name}' has {} numbers in message {row} but {} before",
                width.map_or(1, |x| x),
                w.map_or(1, |x| x)
            )),
            _ => Err(format!("field '{name}' changes type or appears twice in message {row}")),
        }
    }

    fn into_dict<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, column) in self.columns {
            match column {
                Column::Numbers { values, width: None } => d.set_item(name, PyArray1::from_vec(py, values))?,
                Column::Numbers { values, width: Some(k) } => {
                    d.set_item(name, PyArray1::from_vec(py, values).reshape([self.rows, k])?)?
                }
                Column::Strings(v) => d.set_item(name, v)?,
                // The same list in every message (joint names) comes back once; otherwise one list per row.
                Column::Lists(v) => match v.first() {
                    Some(first) if v.iter().all(|l| l == first) => d.set_item(name, first.clone())?,
                    _ => d.set_item(name, v)?,
                },
            }
        }
        Ok(d)
    }
}

/// What the file held, before conversion to Python objects.
struct Log {
    topics: BTreeMap<String, Columns>,
    frames: BTreeMap<String, Columns>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
}

fn read(path: &std::path::Path, bytes: &[u8]) -> Result<Log, String> {
    let mut log = Log { topics: BTreeMap::new(), frames: BTreeMap::new(), metadata: BTreeMap::new() };
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(format!("{}: not an MCAP file (it does not start with the MCAP magic bytes)", path.display()));
    }
    let stream = mcap::MessageStream::new(bytes).map_err(|e| format!("{}: not a readable MCAP file: {e}", path.display()))?;
    for (k, message) in stream.enumerate() {
        let message = message.map_err(|e| format!("{}: message {k}: {e}", path.display()))?;
        let topic = &message.channel.topic;
        if message.channel.schema.as_ref().is_some_and(|s| s.name == "foxglove.SceneUpdate") {
            continue;
        }
        if message.channel.message_encoding != "json" {
            return Err(format!(
                "{}: channel '{topic}' has message encoding '{}'; only JSON channels (as taskspace writes) can be read",
                path.display(),
                message.channel.message_encoding
            ));
        }
        let value: Value = serde_json::from_slice(&message.data)
            .map_err(|e| format!("{}: message {k} on '{topic}' is not valid JSON: {e}", path.display()))?;
        let Value::Object(object) = value else {
            return Err(format!("{}: message {k} on '{topic}' is not a JSON object", path.display()));
        };
        let table = match (topic.as_str(), object.get("child_frame_id").and_then(Value::as_str)) {
            ("/tf", Some(child)) => log.frames.entry(child.to_string()).or_default(),
            _ => log.topics.entry(topic.clone()).or_default(),
        };
        table.push(&object).map_err(|e| format!("{}: topic '{topic}': {e}", path.display()))?;
    }
    for record in mcap::read::LinearReader::new(bytes).map_err(|e| format!("{}: {e}", path.display()))? {
        if let mcap::records::Record::Metadata(m) = record.map_err(|e| format!("{}: {e}", path.display()))? {
            log.metadata.insert(m.name, m.metadata);
        }
    }
    Ok(log)
}

/// Reads an MCAP log into `(topics, frames, metadata)`: `topics` maps each topic (`/joint_state`, `/task`,
/// `/torque`, ...) to a dict of arrays, one row per message; `frames` maps each link of `/tf` to its own dict
/// (`translation.x`, ..., `rotation.w`); `metadata` maps each metadata record's name to its dict of strings.
#[pyfunction]
pub fn read_mcap<'py>(
    py: Python<'py>,
    path: PathBuf,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let bytes = read_file("MCAP", &path)?;
    let log = py.detach(|| guard("read_mcap", || read(&path, &bytes)))?.map_err(TaskspaceError::new_err)?;
    let topics = PyDict::new(py);
    for (name, columns) in log.topics {
        topics.set_item(name, columns.into_dict(py)?)?;
    }
    let frames = PyDict::new(py);
    for (name, columns) in log.frames {
        frames.set_item(name, columns.into_dict(py)?)?;
    }
    let metadata = PyDict::new(py);
    for (name, fields) in log.metadata {
        metadata.set_item(name, fields)?;
    }
    Ok((topics, frames, metadata))
}
