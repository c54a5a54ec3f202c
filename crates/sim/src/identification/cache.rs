//! The identified models of [`super::identified_model`], cached by (identification configuration, robot) so that
//! a sweep identifies each robot once per configuration instead of once per run (an identification takes about
//! 15 times as long as the run it serves).
//!
//! - **In memory**, for the life of the process: the key is the configuration's JSON and the truth model's full
//!   `Debug` text (every joint, frame and inertia, floats printed exactly), compared in full, so two robots or
//!   two configurations never share an entry. Each key has its own lock: concurrent runs that need the same
//!   model wait for one identification instead of starting their own.
//! - **On disk**, if the environment variable `TASKSPACE_IDENTIFICATION_CACHE` names a directory (for sweeps
//!   whose runs live in separate processes): `identified-<hash>.json` holds the key in full and the two
//!   estimates' parameter vectors as exact `f64` bit patterns; a file whose key differs, or that cannot be read,
//!   is ignored and rewritten. The models are rebuilt from the parameters exactly as [`super::identify`] builds
//!   them, so a cached model equals a fresh one bit for bit.
//!
//! The identification is deterministic given its configuration (its seed included), so caching changes no
//! result, only the time.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use serde::{Deserialize, Serialize};
use taskspace_dynamics::Model;

use super::{identify, model_from_parameters, Estimator, IdentificationConfig};
use crate::error::SimError;

/// The environment variable naming the on-disk cache directory.
pub const CACHE_DIR_VARIABLE: &str = "TASKSPACE_IDENTIFICATION_CACHE";

/// What identifies an identification: the configuration and the true robot.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
struct Key {
    config: String,
    robot: String,
}

/// The two estimates' full parameter vectors.
#[derive(Clone, Debug, PartialEq)]
struct Estimates {
    least_squares: Vec<f64>,
    consistent: Vec<f64>,
}

/// The on-disk record: the key in full (checked on reading) and the parameters as `f64::to_bits`.
#[derive(Serialize, Deserialize)]
struct Record {
    key: Key,
    least_squares: Vec<u64>,
    consistent: Vec<u64>,
}

type Slot = Arc<Mutex<Option<Arc<Estimates>>>>;

fn memory() -> &'static Mutex<HashMap<Key, Slot>> {
    static MEMORY: OnceLock<Mutex<HashMap<Key, Slot>>> = OnceLock::new();
    MEMORY.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The controller model of the `identified` conditions, identified at most once per (configuration, robot).
pub(super) fn cached_identified_model(
    truth: &Model,
    estimator: Estimator,
    config: &IdentificationConfig,
) -> Result<Model, SimError> {
    config.validate()?;
    let key = Key {
        config: serde_json::to_string(config).map_err(|e| SimError::InvalidConfig(format!("identification: {e}")))?,
        robot: format!("{truth:?}"),
    };
    let slot = memory().lock().unwrap_or_else(PoisonError::into_inner).entry(key.clone()).or_default().clone();
    // Held while identifying: a second run with the same key waits here, then finds the estimates.
    let mut entry = slot.lock().unwrap_or_else(PoisonError::into_inner);
    let estimates = match &*entry {
        Some(estimates) => estimates.clone(),
        None => {
            let dir = disk_dir();
            let estimates = match dir.as_ref().and_then(|d| read_disk(d, &key)) {
                Some(estimates) => estimates,
                None => {
                    let id = identify(truth, config)?;
                    let estimates =
                        Estimates { least_squares: id.least_squares.parameters, consistent: id.consistent.parameters };
                    if let Some(d) = &dir {
                        write_disk(d, &key, &estimates);
                    }
                    estimates
                }
            };
            let estimates = Arc::new(estimates);
            *entry = Some(estimates.clone());
            estimates
        }
    };
    let parameters = match estimator {
        Estimator::LeastSquares => &estimates.least_squares,
        Estimator::Consistent => &estimates.consistent,
    };
    model_from_parameters(truth, parameters)
}

/// The on-disk cache directory, if enabled.
fn disk_dir() -> Option<PathBuf> {
    std::env::var_os(CACHE_DIR_VARIABLE).filter(|d| !d.is_empty()).map(PathBuf::from)
}

/// The cache file of `key` in `dir`.
fn disk_path(dir: &Path, key: &Key) -> PathBuf {
    dir.join(format!("identified-{:016x}.json", fnv1a(key)))
}

/// FNV-1a over the key's two strings: a file name that is stable across processes and Rust versions.
fn fnv1a(key: &Key) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in key.config.bytes().chain([0]).chain(key.robot.bytes()) {
        h = (h ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn read_disk(dir: &Path, key: &Key) -> Option<Estimates> {
    let text = std::fs::read_to_string(disk_path(dir, key)).ok()?;
    let record: Record = serde_json::from_str(&text).ok()?;
    let floats = |bits: Vec<u64>| bits.into_iter().map(f64::from_bits).collect();
    (record.key == *key)
        .then(|| Estimates { least_squares: floats(record.least_squares), consistent: floats(record.consistent) })
}

/// Best effort: a cache that cannot be written costs time, not correctness (the next process identifies again).
fn write_disk(dir: &Path, key: &Key, estimates: &Estimates) {
    let path = disk_path(dir, key);
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect();
    let record = Record { key: key.clone(), least_squares: bits(&estimates.least_squares), consistent: bits(&estimates.consistent) };
    let Ok(text) = serde_json::to_string(&record) else { return };
    // Write then rename, so that a concurrent reader never sees half a file.
    let tmp = path.with_extension(format!("json.{}.tmp", std::process::id()));
    if std::fs::create_dir_all(dir).is_ok() && std::fs::write(&tmp, text).is_ok() {
        let _ = std::fs::rename(&tmp, &path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Robot;

    fn quick(seed: u64) -> IdentificationConfig {
        let mut c = IdentificationConfig::default();
        c.data.duration = 10.0;
        c.excitation.candidates = 4;
        c.seed = seed;
        c
    }

    /// A cached model equals a fresh identification bit for bit, for both estimators, and other keys (another
    /// seed, another robot) are other entries; a disk record with another key is ignored.
    #[test]
    fn cached_models_equal_fresh_ones_and_keys_do_not_mix() {
        let truth = Robot::default_arm().model;
        let config = quick(11);
        let fresh = identify(&truth, &config).unwrap();
        for (estimator, estimate) in [(Estimator::LeastSquares, &fresh.least_squares), (Estimator::Consistent, &fresh.consistent)] {
            let first = cached_identified_model(&truth, estimator, &config).unwrap();
            let again = cached_identified_model(&truth, estimator, &config).unwrap();
            assert_eq!(first, estimate.model);
            assert_eq!(again, estimate.model);
        }
        let other = cached_identified_model(&truth, Estimator::Consistent, &quick(12)).unwrap();
        assert_eq!(other, identify(&truth, &quick(12)).unwrap().consistent.model);
        assert_ne!(other, fresh.consistent.model);
        let heavier = truth.clone().with_gravity(nalgebra::Vector3::new(0.0, 0.0, -9.0));
        assert_ne!(
            cached_identified_model(&heavier, Estimator::Consistent, &config).unwrap(),
            fresh.consistent.model
        );
        // On disk: the parameters come back bit for bit; a record under the same name with another key, or
        // a broken file, is not used.
        let key = Key { config: serde_json::to_string(&config).unwrap(), robot: format!("{truth:?}") };
        // The robot parsed again (as every run of a sweep does) has the same key: one identification serves all.
        assert_eq!(format!("{:?}", Robot::default_arm().model), key.robot);
        let dir = std::env::temp_dir().join(format!("taskspace-identification-cache-test-{}", std::process::id()));
        let estimates = Estimates { least_squares: fresh.least_squares.parameters.clone(), consistent: vec![0.1 + 0.2, -0.0, 1e-300] };
        assert_eq!(read_disk(&dir, &key), None);
        write_disk(&dir, &key, &estimates);
        let back = read_disk(&dir, &key).unwrap();
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.least_squares), bits(&estimates.least_squares));
        assert_eq!(bits(&back.consistent), bits(&estimates.consistent));
        let wrong = Record { key: Key { robot: "another robot".into(), ..key.clone() }, least_squares: vec![], consistent: vec![] };
        std::fs::write(disk_path(&dir, &key), serde_json::to_string(&wrong).unwrap()).unwrap();
        assert_eq!(read_disk(&dir, &key), None);
        std::fs::write(disk_path(&dir, &key), "{ not json").unwrap();
        assert_eq!(read_disk(&dir, &key), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
