//! Gains files: the tuned gains of one or more laws with their provenance, as JSON (written by the Python tuner,
//! `python -m taskspace tune`; read by `figure8 --gains FILE` and by Python's `simulate(..., gains=FILE)`).
//!
//! Every struct rejects unknown fields, so a misspelt or foreign file is an error naming the field, and
//! [`GainsFile::gains_for`] refuses a file tuned for another robot (another URDF hash, task frame, task offset or
//! rest posture) or a law without tuned gains (its tuning found no trial that met the constraints).
//!
//! # Bundled gains files
//! [`GainsFile::bundled`] knows the tuned gains of `models/gains/` by name (`ROBOT-CONDITION`, [`BUNDLED_GAINS`]);
//! they are compiled in like the bundled robots' URDFs, so they need no file, and a path `bundled:NAME`
//! ([`crate::robot::BUNDLED_PREFIX`]) names one wherever a gains file is read (`figure8 --gains
//! bundled:sarcos-hydraulic`, Python's `gains="bundled:sarcos-hydraulic"`). `models/gains/README.md` gives the
//! command that produced each.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use taskspace_controllers::{Gains, Law};

use crate::condition::Condition;
use crate::error::SimError;
use crate::robot::{RobotDescription, BUNDLED_PREFIX};

/// The format tag of a gains file.
pub const FORMAT: &str = "taskspace-gains/1";

/// The names of the bundled gains files, `ROBOT-CONDITION` (see the [module documentation](self)).
pub const BUNDLED_GAINS: [&str; 4] = ["sarcos-hydraulic", "sarcos-identified-consistent", "panda-hydraulic", "iiwa-hydraulic"];

/// The text of the bundled gains file `name`, in the order of [`BUNDLED_GAINS`].
const BUNDLED_TEXT: [&str; 4] = [
    include_str!("../../../models/gains/sarcos-hydraulic.json"),
    include_str!("../../../models/gains/sarcos-identified-consistent.json"),
    include_str!("../../../models/gains/panda-hydraulic.json"),
    include_str!("../../../models/gains/iiwa-hydraulic.json"),
];

/// A gains file (see the [module documentation](self)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsFile {
    /// [`FORMAT`].
    pub format: String,
    /// The version of taskspace that tuned the gains.
    pub library_version: String,
    /// The robot the gains were tuned for.
    pub robot: TunedRobot,
    /// The condition they were tuned under.
    pub condition: Condition,
    /// The seeds the tuner saw.
    pub train_seeds: Vec<u64>,
    /// The seeds the results are reported on (disjoint from the training seeds).
    pub heldout_seeds: Vec<u64>,
    /// The figure-8's seconds per cycle of the score.
    pub periods: Vec<f64>,
    /// Overrides of the figure-8 (`cycles`, ...), as given to the tuner.
    pub trajectory: BTreeMap<String, serde_json::Value>,
    /// Trials per law.
    pub trials: u32,
    /// The optimiser's seed.
    pub seed: u64,
    /// The effort budget (largest per-joint RMS of `τ_cmd` above 20 Hz relative to the effort limit).
    pub effort_bound: f64,
    /// The factor on every feedback gain of the gain-margin runs.
    pub gain_margin: f64,
    /// The tuned laws.
    pub laws: BTreeMap<Law, TunedLaw>,
}

/// The robot of a gains file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TunedRobot {
    /// The URDF's robot name.
    pub name: String,
    /// Where the URDF came from (a path, or empty).
    pub urdf: String,
    /// SHA-256 of the URDF text (lower-case hex).
    pub urdf_sha256: String,
    /// The task frame.
    pub task_frame: String,
    /// The task point in the frame's coordinates (m).
    pub task_offset: [f64; 3],
    /// The rest posture.
    pub rest: Vec<f64>,
}

/// One law's entry of a gains file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TunedLaw {
    /// The tuned gains; `None` when no trial met the constraints.
    pub gains: Option<Gains>,
    /// The tuned point of the law's search space.
    pub params: Option<BTreeMap<String, f64>>,
    /// Its training score (m).
    pub score: Option<f64>,
    /// Its constraint values.
    pub constraints: Option<ConstraintValues>,
    /// The constraints that better-scoring trials broke, with how many broke each.
    pub binding: BTreeMap<String, u32>,
    /// Parameters at an end of their range (`"lower"`, `"upper"`).
    pub on_edge: BTreeMap<String, String>,
    /// The tuned gains on the held-out seeds.
    pub heldout: Option<HeldOut>,
    /// The default gains on the held-out seeds.
    pub heldout_default: HeldOut,
    /// The default gains' training score (m).
    pub default_score: f64,
    /// When no trial met the constraints: the least violating one.
    pub least_violating: Option<TrialRecord>,
}

/// The constraint values of a trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintValues {
    /// Diverged training runs.
    pub diverged: u32,
    /// Diverged gain-margin runs.
    pub margin_diverged: u32,
    /// The largest `high_frequency_effort` of the training runs.
    pub high_frequency_effort: Option<f64>,
}

/// A held-out evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeldOut {
    /// The held-out seeds.
    pub seeds: Vec<u64>,
    /// Median over the seeds of the mean RMS error over the speeds (m).
    pub score: f64,
    /// Median RMS error per speed (m; `None` where a run diverged), keyed by the period.
    pub rms_by_period: BTreeMap<String, Option<f64>>,
    /// Diverged runs.
    pub diverged: u32,
    /// The largest `high_frequency_effort`.
    pub high_frequency_effort: Option<f64>,
}

/// A trial of the tuner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialRecord {
    /// Its number (0 is the default gains).
    pub number: u32,
    /// Its point of the search space.
    pub params: BTreeMap<String, f64>,
    /// Its score (m).
    pub score: f64,
    /// Diverged training runs.
    pub diverged: u32,
    /// Diverged gain-margin runs; `None` where they were not run (the tuner runs them only where they can
    /// change its result, so the least violating trial of an infeasible law may have none).
    pub margin_diverged: Option<u32>,
    /// The largest `high_frequency_effort`.
    pub effort: Option<f64>,
    /// Whether it met every constraint.
    pub feasible: bool,
}

impl GainsFile {
    /// Parses and checks a gains file's text; `source` names it in errors.
    pub fn from_json(text: &str, source: &str) -> Result<Self, SimError> {
        let file: GainsFile =
            serde_json::from_str(text).map_err(|e| SimError::InvalidConfig(format!("gains file {source}: {e}")))?;
        if file.format != FORMAT {
            return Err(SimError::InvalidConfig(format!("gains file {source}: format '{}', expected '{FORMAT}'", file.format)));
        }
        for (law, entry) in &file.laws {
            if let Some(g) = &entry.gains {
                g.validate(g.kqd.len())
                    .map_err(|e| SimError::InvalidConfig(format!("gains file {source}: laws.{law}.gains: {e}")))?;
            }
        }
        Ok(file)
    }

    /// The bundled gains file `name` ([`BUNDLED_GAINS`]; with or without the `bundled:` prefix).
    pub fn bundled(name: &str) -> Result<Self, SimError> {
        Self::from_json(Self::bundled_text(name)?, &format!("{BUNDLED_PREFIX}{}", name.strip_prefix(BUNDLED_PREFIX).unwrap_or(name)))
    }

    /// The text of the bundled gains file `name` (see [`GainsFile::bundled`]).
    pub fn bundled_text(name: &str) -> Result<&'static str, SimError> {
        let bare = name.strip_prefix(BUNDLED_PREFIX).unwrap_or(name);
        BUNDLED_GAINS.iter().position(|n| *n == bare).map(|i| BUNDLED_TEXT[i]).ok_or_else(|| {
            SimError::InvalidConfig(format!("unknown bundled gains file '{bare}' (known: {})", BUNDLED_GAINS.join(", ")))
        })
    }

    /// The tuned gains of `law`, after checking that the file was tuned for `robot`: the same URDF text
    /// (SHA-256), task frame, task offset and rest posture.
    pub fn gains_for(&self, law: Law, robot: &RobotDescription) -> Result<Gains, SimError> {
        let r = &self.robot;
        let differs = [
            ("urdf_sha256", r.urdf_sha256 != robot.urdf_sha256),
            ("task_frame", r.task_frame != robot.task_frame),
            ("task_offset", r.task_offset != robot.task_offset),
            ("rest", r.rest != robot.rest),
        ];
        if let Some((field, _)) = differs.iter().find(|(_, d)| *d) {
            return Err(SimError::InvalidConfig(format!(
                "the gains file was tuned for another robot (robot.{field} differs): '{}' ({}, URDF SHA-256 {}, frame {}, offset {:?}, \
                 rest {:?}); this one is '{}' with URDF SHA-256 {}, frame {}, offset {:?}, rest {:?}",
                r.name, r.urdf, r.urdf_sha256, r.task_frame, r.task_offset, r.rest, robot.name, robot.urdf_sha256, robot.task_frame,
                robot.task_offset, robot.rest
            )));
        }
        let known = self.laws.keys().map(|l| l.short_name()).collect::<Vec<_>>().join(", ");
        let entry = self.laws.get(&law).ok_or_else(|| SimError::InvalidConfig(format!("the gains file has no gains for {law}; it has {known}")))?;
        entry.gains.clone().ok_or_else(|| {
            SimError::InvalidConfig(format!("the gains file has no tuned gains for {law}: no trial met the constraints"))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file() -> GainsFile {
        let held = HeldOut { seeds: vec![101], score: 0.01, rms_by_period: BTreeMap::new(), diverged: 0, high_frequency_effort: Some(0.001) };
        let entry = TunedLaw {
            gains: Some(Gains::default()),
            params: None,
            score: Some(0.001),
            constraints: None,
            binding: BTreeMap::new(),
            on_edge: BTreeMap::new(),
            heldout: Some(held.clone()),
            heldout_default: held,
            default_score: 0.01,
            least_violating: None,
        };
        GainsFile {
            format: FORMAT.into(),
            library_version: "0.1.0".into(),
            robot: TunedRobot {
                name: "arm".into(),
                urdf: "".into(),
                urdf_sha256: "ab".into(),
                task_frame: "hand".into(),
                task_offset: [0.0, 0.0, 0.1],
                rest: vec![0.0; 7],
            },
            condition: Condition::hydraulic(),
            train_seeds: vec![1],
            heldout_seeds: vec![101],
            periods: vec![2.0],
            trajectory: BTreeMap::new(),
            trials: 1,
            seed: 0,
            effort_bound: 0.01,
            gain_margin: 1.5,
            laws: [(Law::Acc2, entry)].into_iter().collect(),
        }
    }

    #[test]
    fn every_bundled_gains_file_fits_its_robot_and_its_condition_preset() {
        for name in BUNDLED_GAINS {
            let file = GainsFile::bundled(name).unwrap();
            let (robot, condition) = name.split_once('-').unwrap();
            let robot = crate::Robot::bundled(robot).unwrap().description();
            // tuned under the preset as it is today: a preset that changed makes the file stale
            assert_eq!(file.condition, Condition::preset(condition).unwrap(), "{name}");
            assert_eq!(file.laws.keys().copied().collect::<Vec<_>>(), Law::all().to_vec(), "{name}");
            for (&law, entry) in &file.laws {
                // a law without tuned gains keeps its least violating trial
                match &entry.gains {
                    Some(g) => assert_eq!(&file.gains_for(law, &robot).unwrap(), g, "{name} {law}"),
                    None => assert!(entry.least_violating.is_some(), "{name} {law}"),
                }
            }
            assert!(file.heldout_seeds.iter().all(|s| !file.train_seeds.contains(s)), "{name}");
        }
        assert!(GainsFile::bundled("bundled:sarcos-hydraulic").is_ok());
        let unknown = GainsFile::bundled("sarcos-ideal").unwrap_err().to_string();
        assert!(unknown.contains("unknown bundled gains file 'sarcos-ideal' (known: sarcos-hydraulic"), "{unknown}");
    }

    #[test]
    fn a_gains_file_gives_its_gains_for_its_robot_only() {
        let text = serde_json::to_string(&file()).unwrap();
        let f = GainsFile::from_json(&text, "g.json").unwrap();
        let robot = |sha: &str, offset: [f64; 3]| RobotDescription {
            name: "arm".into(),
            urdf: "".into(),
            urdf_sha256: sha.into(),
            urdf_text: None,
            task_frame: "hand".into(),
            task_offset: offset,
            rest: vec![0.0; 7],
        };
        assert_eq!(f.gains_for(Law::Acc2, &robot("ab", [0.0, 0.0, 0.1])).unwrap(), Gains::default());
        let other = f.gains_for(Law::Acc2, &robot("cd", [0.0, 0.0, 0.1])).unwrap_err().to_string();
        assert!(other.contains("tuned for another robot (robot.urdf_sha256 differs)") && other.contains("cd"), "{other}");
        let moved = f.gains_for(Law::Acc2, &robot("ab", [0.0; 3])).unwrap_err().to_string();
        assert!(moved.contains("(robot.task_offset differs)") && moved.contains("offset [0.0, 0.0, 0.0]"), "{moved}");
        let missing = f.gains_for(Law::Khatib, &robot("ab", [0.0, 0.0, 0.1])).unwrap_err().to_string();
        assert!(missing.contains("no gains for khatib; it has acc2"), "{missing}");
        let unknown = text.replacen("\"trials\"", "\"trails\"", 1);
        let err = GainsFile::from_json(&unknown, "g.json").unwrap_err().to_string();
        assert!(err.contains("g.json") && err.contains("trails"), "{err}");
    }
}
