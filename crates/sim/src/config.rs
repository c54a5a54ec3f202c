//! Reading configurations strictly: every configuration struct of this crate rejects unknown fields
//! (`#[serde(deny_unknown_fields)]`), and [`from_json`] reports any error at the field's path in the
//! configuration, e.g. `condition.plant.valve_lag: unknown field; known: integrator, rate_hz, ...`, instead of a
//! line and column of JSON text the user never wrote.
//!
//! Inside an internally tagged enum (`{"kind": "figure8", ...}`, `{"kind": "perturbed", ...}`) serde buffers the
//! value, so the path stops at the enum's field and the unknown field's name is appended to it
//! (`trajectory.half_widht`); a field nested deeper inside such a variant is reported at that enum's path.

use serde::de::DeserializeOwned;

use crate::error::SimError;

/// Parses `text` (JSON) as a `T`; errors are [`SimError::InvalidConfig`] with the field's path, prefixed by
/// `root` (for example `condition` when `text` is a condition alone; empty for a whole experiment).
pub fn from_json<T: DeserializeOwned>(root: &str, text: &str) -> Result<T, SimError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        SimError::InvalidConfig(describe(root, &path, e.inner()))
    })?;
    Ok(value)
}

/// Parses a `serde_json::Value` as a `T`, like [`from_json`].
pub fn from_value<T: DeserializeOwned>(root: &str, value: serde_json::Value) -> Result<T, SimError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        SimError::InvalidConfig(describe(root, &path, e.inner()))
    })
}

/// `root.path: message`, with serde's unknown-field message rewritten as `unknown field; known: a, b` and the
/// position in the JSON text dropped.
fn describe(root: &str, path: &str, err: &serde_json::Error) -> String {
    let mut message = err.to_string();
    if err.line() > 0 {
        if let Some(at) = message.rfind(" at line ") {
            message.truncate(at);
        }
    }
    let mut segments: Vec<String> = Vec::new();
    if !root.is_empty() {
        segments.push(root.to_string());
    }
    if !matches!(path, "" | "." | "?") {
        segments.push(path.to_string());
    }
    if let Some(rest) = message.strip_prefix("unknown field `") {
        if let Some((field, expected)) = rest.split_once('`') {
            if !path.ends_with(field) {
                segments.push(field.to_string());
            }
            let known: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
            let known = if known.is_empty() { "none".to_string() } else { known.join(", ") };
            return format!("{}: unknown field; known: {known}", segments.join("."));
        }
    }
    if let Some(rest) = message.strip_prefix("unknown variant `") {
        if let Some((variant, expected)) = rest.split_once('`') {
            let known: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
            return format!("{}: unknown variant '{variant}'; known: {}", join_path(&segments), known.join(", "));
        }
    }
    format!("{}: {message}", join_path(&segments))
}

fn join_path(segments: &[String]) -> String {
    if segments.is_empty() {
        "(top level)".to_string()
    } else {
        segments.join(".")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Condition, ExperimentConfig, PlantConfig, TrajectoryConfig};

    #[test]
    fn unknown_fields_are_reported_at_their_path() {
        let mut condition = serde_json::to_value(Condition::hydraulic()).unwrap();
        condition["plant"]["valve_lag"] = 0.01.into();
        let err = from_value::<Condition>("condition", condition).unwrap_err().to_string();
        assert!(err.contains("condition.plant.valve_lag: unknown field; known: integrator, rate_hz"), "{err}");

        let mut traj = serde_json::to_value(TrajectoryConfig::figure8(2.0)).unwrap();
        traj["half_widht"] = 0.2.into();
        let err = from_value::<TrajectoryConfig>("trajectory", traj).unwrap_err().to_string();
        assert!(err.contains("trajectory.half_widht: unknown field; known: "), "{err}");
        assert!(err.contains("half_width"), "{err}");
    }

    #[test]
    fn a_field_next_to_a_kind_without_fields_is_unknown() {
        // serde ignores the other fields of a unit variant; the kinds without fields are empty struct variants.
        let mut condition = serde_json::to_value(Condition::ideal()).unwrap();
        condition["controller_model"] = serde_json::json!({"kind": "exact", "magnitude": 0.1});
        let err = from_value::<Condition>("condition", condition).unwrap_err().to_string();
        assert!(err.contains("condition.controller_model.magnitude: unknown field"), "{err}");
        let err = from_json::<crate::Load>("load", r#"{"kind": "blocked", "speed": 1.0}"#).unwrap_err().to_string();
        assert!(err.contains("load.speed: unknown field"), "{err}");
        let err = from_json::<crate::ActuatorConfig>("actuator", r#"{"kind": "valve", "bulk_modulus": 1e9}"#).unwrap_err().to_string();
        assert!(err.contains("actuator.bulk_modulus: unknown field"), "{err}");
        assert_eq!(from_json::<crate::Load>("load", r#"{"kind": "blocked"}"#).unwrap(), crate::Load::Blocked {});
    }

    #[test]
    fn type_errors_name_the_path_and_not_a_json_position() {
        let text = r#"{"rate_hz": "fast"}"#;
        let err = from_json::<PlantConfig>("condition.plant", text).unwrap_err().to_string();
        assert!(err.contains("condition.plant.rate_hz: invalid type: string \"fast\""), "{err}");
        assert!(!err.contains("line"), "{err}");
        let err = from_json::<ExperimentConfig>("", "{").unwrap_err().to_string();
        assert!(err.contains("(top level): EOF"), "{err}");
    }
}
