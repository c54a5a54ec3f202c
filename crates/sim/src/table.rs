//! The paper's Table I: every law at every speed under one condition, run in parallel (rayon), and printed as
//! Markdown, CSV and JSON. Each run's seed is the table's seed, whatever the thread that runs it, so the table
//! is the same for any number of threads, and all laws face the same model error and the same noise.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use taskspace_controllers::{Gains, Law};

use rayon::prelude::*;

use crate::condition::Condition;
use crate::error::SimError;
use crate::experiment::{controller_model, run_with_controller_model, ExperimentConfig};
use crate::metrics::Metrics;
use crate::robot::{Robot, RobotDescription};
use crate::trajectory::TrajectoryConfig;

/// The paper's speeds: 8, 4 and 2 s per figure-8 cycle.
pub const PAPER_PERIODS: [f64; 3] = [8.0, 4.0, 2.0];

/// One cell of the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableEntry {
    /// The law.
    pub law: Law,
    /// Seconds per cycle.
    pub period: f64,
    /// Its metrics.
    pub metrics: Metrics,
}

/// A table of runs under one condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// The robot (absent in tables written before it was recorded: the default arm).
    #[serde(default = "RobotDescription::default_arm")]
    pub robot: RobotDescription,
    /// The condition (with every number).
    pub condition: Condition,
    /// The gains.
    pub gains: Gains,
    /// The laws that ran with gains of their own (tuned gains, from a gains file), with those gains; the
    /// others ran with `gains`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub gains_by_law: BTreeMap<Law, Gains>,
    /// The seed.
    pub seed: u64,
    /// Cells, law-major in the order of the laws, then the periods.
    pub entries: Vec<TableEntry>,
}

/// Runs `laws` x `periods` figure-8 experiments; `on_done` is called after each run (for a progress bar).
pub fn run_table(
    robot: &Robot,
    condition: &Condition,
    gains: &Gains,
    seed: u64,
    laws: &[Law],
    periods: &[f64],
    on_done: &(dyn Fn() + Sync),
) -> Result<Table, SimError> {
    let cells: Vec<(f64, ExperimentConfig)> = laws
        .iter()
        .flat_map(|&law| {
            periods.iter().map(move |&period| {
                let config = ExperimentConfig {
                    robot: robot.description(),
                    law,
                    trajectory: TrajectoryConfig::figure8(period),
                    condition: condition.clone(),
                    gains: gains.clone(),
                    seed,
                };
                (period, config)
            })
        })
        .collect();
    // Every run has the same condition and seed, so the same controller's model: build (perturb or identify) it once.
    condition.validate()?;
    let model = controller_model(&robot.model, &condition.controller_model, seed)?;
    let entries = cells
        .par_iter()
        .map(|(period, config)| {
            let result = run_with_controller_model(robot, config, model.clone(), None);
            on_done();
            result.map(|r| TableEntry { law: config.law, period: *period, metrics: r.metrics })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Table { robot: robot.description(), condition: condition.clone(), gains: gains.clone(), gains_by_law: BTreeMap::new(), seed, entries })
}

fn speed_name(period: f64) -> String {
    match period {
        p if p == 8.0 => "slow (8 s)".into(),
        p if p == 4.0 => "medium (4 s)".into(),
        p if p == 2.0 => "fast (2 s)".into(),
        p => format!("{p} s"),
    }
}

/// A cell's text: the RMS error in metres, or where the run diverged.
fn cell(m: &Metrics) -> String {
    match (m.rms_error, m.diverged_at) {
        (Some(rms), _) => format!("{:.3}", rms * 1e3),
        (None, Some(t)) => format!("diverged at {t:.2} s"),
        (None, None) => "no data".into(),
    }
}

/// A cell's posture error `|q - q_rest|` (RMS over the measured cycles, rad).
fn posture_cell(m: &Metrics) -> String {
    match (m.posture_error, m.diverged_at) {
        (Some(p), _) => format!("{p:.3}"),
        (None, Some(_)) => "diverged".into(),
        (None, None) => "no data".into(),
    }
}

/// A cell's limit excursions: "within" a run that stayed inside every joint limit, else for each limit it
/// went beyond, the time beyond it and the worst excess with its joint.
fn limits_cell(m: &Metrics) -> String {
    let l = &m.limits;
    let parts: Vec<String> = [("position", &l.position, "rad"), ("velocity", &l.velocity, "rad/s"), ("torque", &l.torque, "N m")]
        .into_iter()
        .filter(|(_, e, _)| e.time > 0.0 || e.excess > 0.0)
        .map(|(what, e, unit)| format!("{what} {:.2} s, {:.3} {unit} ({})", e.time, e.excess, e.joint.as_deref().unwrap_or("?")))
        .collect();
    if parts.is_empty() {
        "within".into()
    } else {
        parts.join("; ")
    }
}

impl Table {
    fn laws(&self) -> Vec<Law> {
        let mut laws: Vec<Law> = Vec::new();
        for e in &self.entries {
            if !laws.contains(&e.law) {
                laws.push(e.law);
            }
        }
        laws
    }

    fn periods(&self) -> Vec<f64> {
        let mut periods: Vec<f64> = Vec::new();
        for e in &self.entries {
            if !periods.contains(&e.period) {
                periods.push(e.period);
            }
        }
        periods
    }

    /// The entry of `law` at `period`.
    pub fn get(&self, law: Law, period: f64) -> Option<&TableEntry> {
        self.entries.iter().find(|e| e.law == law && e.period == period)
    }

    /// RMS tracking error [mm] like the paper's Table I (which gives metres): a row per speed, a column per law;
    /// then in the same layout the posture error `|q - q_rest|` (rad) and the joint-limit excursions (time beyond
    /// and worst excess over the position, velocity and effort limits, [`crate::limits`]).
    pub fn to_markdown(&self) -> String {
        let mut out = format!(
            "RMS task error [mm], condition `{}`, robot `{}`, seed {}\n\n",
            self.condition.name,
            self.robot.label(),
            self.seed
        );
        out += &self.grid(cell);
        out += "\nPosture error |q - q_rest| [rad], RMS over the measured cycles\n\n";
        out += &self.grid(posture_cell);
        out += "\nJoint limits over the whole run: time beyond, worst excess (joint); \"within\" if inside every limit\n\n";
        out += &self.grid(limits_cell);
        out
    }

    /// A Markdown table of `text` of each cell's metrics: a row per speed, a column per law.
    fn grid(&self, text: fn(&Metrics) -> String) -> String {
        let laws = self.laws();
        let mut out = String::from("| speed |");
        for law in &laws {
            out += &format!(" {}) {} |", law.paper_number(), law);
        }
        out += "\n|---|";
        out += &"---|".repeat(laws.len());
        out += "\n";
        for period in self.periods() {
            out += &format!("| {} |", speed_name(period));
            for &law in &laws {
                out += &format!(" {} |", self.get(law, period).map_or("-".into(), |e| text(&e.metrics)));
            }
            out += "\n";
        }
        out
    }

    /// One row per run: law, paper number, period and every metric (empty where a metric has no value), the
    /// time beyond and worst excess over the joint position, velocity and effort limits, the seed and the robot.
    pub fn to_csv(&self) -> String {
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6e}"));
        let mut out = String::from(
            "condition,law,paper_number,period_s,rms_error_m,max_error_m,null_space_drift_rad,posture_error_rad,torque_rms_nm,diverged_at_s,seed,\
             position_limit_time_s,position_limit_excess_rad,velocity_limit_time_s,velocity_limit_excess_rad_s,\
             torque_limit_time_s,torque_limit_excess_nm,robot\n",
        );
        for e in &self.entries {
            let m = &e.metrics;
            let l = &m.limits;
            out += &format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                self.condition.name,
                e.law,
                e.law.paper_number(),
                e.period,
                opt(m.rms_error),
                opt(m.max_error),
                opt(m.null_space_drift),
                opt(m.posture_error),
                opt(m.torque_rms),
                opt(m.diverged_at),
                self.seed,
                opt(Some(l.position.time)),
                opt(Some(l.position.excess)),
                opt(Some(l.velocity.time)),
                opt(Some(l.velocity.excess)),
                opt(Some(l.torque.time)),
                opt(Some(l.torque.excess)),
                self.robot.label()
            );
        }
        out
    }

    /// The whole table with its configuration, as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}
