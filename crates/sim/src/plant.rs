//! The plant: the true robot's forward dynamics, integrated at the plant rate, driven through its actuators
//! ([`crate::actuator`]: an ideal torque source, the first-order valve, or the electro-hydraulic servo), with
//! torque saturation, joint friction the controller does not know, and joint limits.
//!
//! State `(q, v, τ)` and the actuator's own states: joint positions, velocities and the torque the actuators
//! deliver. Between two control updates the command `τ_cmd` is held (zero-order hold) and the plant takes
//! `rate / control rate` steps of
//!
//! ```text
//! q̇ = v
//! v̇ = M(q)⁻¹ (τ - τ_friction(v) + τ_limit(q, v) - C(q, v) v - g(q))     (forward dynamics of the true model)
//! τ̇ = (sat(τ_cmd) - τ) / T_v                                           (the first-order valve, the default;
//!                                                                       τ = sat(τ_cmd) if T_v = 0)
//! ```
//!
//! With the hydraulic servo, RK4 carries the servo's torque predicted from the step's start through its
//! stages, and the servo's states (spool, chamber pressures) advance after the rigid-body step over the joint
//! motion of that step, their torque replacing the prediction (see [`crate::actuator`]).
//!
//! Forward dynamics is the articulated body algorithm. On the 7-DOF arms it is 5 to 8 % faster than CRBA with
//! the sparse Cholesky solve (Panda: 1015 against 1099 ns in one run of `scripts/bench-vs-pinocchio.sh`; default
//! arm: 1.50 against 1.59 µs in `cargo bench -p taskspace-dynamics`), and the two agree to round-off.
//!
//! Friction is viscous plus Coulomb, `b v + f_c tanh(v / v_s)`, the tanh a smooth sign with width `v_s` that
//! keeps the ODE smooth enough for RK4: `friction_scale` x the URDF's `<dynamics damping friction>`, or x a
//! [`FrictionFloor`] derived from the joint's limits where the URDF gives less ([`PlantConfig::joint_friction`]).
//! Joint limits act as a stiff spring-damper beyond the URDF limits.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};
use taskspace_dynamics::{aba, Data, Model};

use crate::actuator::{whole_steps, Actuator, ActuatorConfig, HydraulicSignals, Joints};
use crate::error::SimError;

/// The numerical integrator of the plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Classical 4-stage Runge-Kutta: 4 forward-dynamics evaluations a step, error O(h⁴). The default (see the
    /// convergence study in the crate documentation).
    Rk4,
    /// Semi-implicit (symplectic) Euler, as MuJoCo and rapier: `v += h v̇(q, v)`, then `q += h v`. One evaluation a
    /// step, error O(h).
    SemiImplicitEuler,
}

/// What happens at a joint limit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum JointLimitMode {
    /// A spring-damper `τ = -k (q - q_lim) - d v` acting only beyond the limit (and only against motion into it
    /// for the damping part).
    Spring {
        /// Stiffness k (N m/rad).
        stiffness: f64,
        /// Damping d (N m s/rad).
        damping: f64,
    },
    /// Stop the run with [`SimError::JointLimit`] as soon as a joint leaves its range.
    Error,
    /// No limits (for energy tests and unlimited studies).
    Off,
}

/// The plant's settings. Every field has a documented default ([`PlantConfig::default`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantConfig {
    /// Integrator, default RK4.
    pub integrator: Integrator,
    /// Plant integration rate in Hz, default 2000 (a multiple of the control rate is required).
    pub rate_hz: f64,
    /// The actuator model, default the first-order valve of `valve_time_constant` (see [`crate::actuator`]).
    pub actuator: ActuatorConfig,
    /// Valve time constant `T_v` in seconds, default 0.005 (5 ms; the closed torque loop of the hydraulic arm
    /// is slower than the 0.6 ms of a 250 Hz valve, see `shared/notes/sarcos-master-arm.md`). 0 means no lag.
    /// With RK4 it must be 0 or at least the plant step `1 / rate_hz` (RK4 on the lag is unstable from
    /// `h / T_v = 2.78` and already 2 % off the exponential at 1; raise the rate for a shorter lag).
    pub valve_time_constant: f64,
    /// Multiplies the URDF `<dynamics damping friction>` of every joint (or the floor, where it applies),
    /// default 1; 0 removes friction.
    pub friction_scale: f64,
    /// A floor under the URDF's friction for URDFs that give none ([`FrictionFloor`]); default none (the
    /// URDF's friction as it is). The `hydraulic` preset sets [`FrictionFloor::HYDRAULIC`].
    pub friction_floor: Option<FrictionFloor>,
    /// Width `v_s` of the smooth Coulomb sign `tanh(v / v_s)` in rad/s, default 0.05.
    pub coulomb_smoothing: f64,
    /// Torque saturation as a multiple of the URDF effort limit, default 1; `f64::INFINITY` disables it.
    pub torque_limit_scale: f64,
    /// Joint limit behaviour, default a spring of 500 N m/rad with 5 N m s/rad damping.
    pub joint_limits: JointLimitMode,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            integrator: Integrator::Rk4,
            rate_hz: 2000.0,
            actuator: ActuatorConfig::Valve {},
            valve_time_constant: 0.005,
            friction_scale: 1.0,
            friction_floor: None,
            coulomb_smoothing: 0.05,
            torque_limit_scale: 1.0,
            joint_limits: JointLimitMode::Spring { stiffness: 500.0, damping: 5.0 },
        }
    }
}

/// A floor under each joint's friction, from the joint's limits, for URDFs without friction: the Panda's gives
/// Coulomb 0 and viscous 0.003 N m s/rad, the iiwa's Coulomb 0, where a hydraulic (or geared) joint has some.
/// Joint i's Coulomb friction is at least `coulomb` x its effort limit, its viscous friction at least `viscous`
/// x effort / velocity limit (the viscous torque at the speed limit is then that fraction of the effort limit);
/// a joint without a finite positive limit gets no floor for it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionFloor {
    /// Coulomb friction floor as a fraction of the effort limit.
    pub coulomb: f64,
    /// Viscous friction floor as a fraction of effort limit / velocity limit.
    pub viscous: f64,
}

impl FrictionFloor {
    /// The `hydraulic` preset's floor: Coulomb 0.2 % of the effort limit, viscous 1 % of effort / velocity.
    /// Chosen from the default arm's URDF, whose smallest ratios are 0.25 % (Coulomb, wrist: 0.05 N m of 20) and
    /// 1.5 % (viscous, shoulder: 0.5 N m s/rad of 100 N m / 3 rad/s): below both, so the default arm's friction
    /// is its URDF's on every joint. On the Panda: Coulomb 0.174 N m (joints 1-4) and 0.024 N m (5-7), viscous
    /// 0.40 and 0.046 N m s/rad; on the iiwa Coulomb 0.6 N m, viscous its URDF's 0.5 (above the floor's 0.3).
    pub const HYDRAULIC: FrictionFloor = FrictionFloor { coulomb: 0.002, viscous: 0.01 };
}

/// One joint's friction under a [`PlantConfig`] and where it comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointFriction {
    /// Viscous friction b (N m s/rad).
    pub viscous: f64,
    /// Coulomb friction f_c (N m).
    pub coulomb: f64,
    /// Whether the viscous part is the floor's (the URDF's damping was below it).
    pub viscous_from_floor: bool,
    /// Whether the Coulomb part is the floor's (the URDF's friction was below it).
    pub coulomb_from_floor: bool,
}

impl PlantConfig {
    /// Each joint's friction: `friction_scale` x the larger of the URDF's value and the floor's, with which of
    /// the two applied.
    pub fn joint_friction(&self, model: &Model) -> Vec<JointFriction> {
        let per = |fraction: f64, limit: f64| if limit.is_finite() && limit > 0.0 { fraction * limit } else { 0.0 };
        model
            .joints()
            .iter()
            .map(|j| {
                let (effort, speed) = (j.limits.effort, j.limits.velocity);
                let floor = self.friction_floor.map_or((0.0, 0.0), |f| {
                    (per(f.viscous, if speed.is_finite() && speed > 0.0 { effort / speed } else { f64::NAN }), per(f.coulomb, effort))
                });
                let (viscous_from_floor, coulomb_from_floor) = (floor.0 > j.damping, floor.1 > j.friction);
                JointFriction {
                    viscous: self.friction_scale * if viscous_from_floor { floor.0 } else { j.damping },
                    coulomb: self.friction_scale * if coulomb_from_floor { floor.1 } else { j.friction },
                    viscous_from_floor,
                    coulomb_from_floor,
                }
            })
            .collect()
    }

    /// Checks that every number is usable.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: &str, v: f64| SimError::InvalidConfig(format!("plant {what} must be positive, got {v}"));
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(bad("rate_hz", self.rate_hz));
        }
        if !(self.valve_time_constant.is_finite() && self.valve_time_constant >= 0.0) {
            return Err(bad("valve_time_constant", self.valve_time_constant));
        }
        let h = 1.0 / self.rate_hz;
        if self.integrator == Integrator::Rk4 && self.valve_time_constant > 0.0 && self.valve_time_constant < h * (1.0 - 1e-9) {
            return Err(SimError::InvalidConfig(format!(
                "plant valve_time_constant {} s is below the RK4 plant step {h} s, where RK4 is inaccurate (and unstable \
                 from h / T_v = 2.78): raise plant rate_hz to at least {} Hz, or use 0 for no lag",
                self.valve_time_constant,
                1.0 / self.valve_time_constant
            )));
        }
        if !(self.friction_scale.is_finite() && self.friction_scale >= 0.0) {
            return Err(bad("friction_scale", self.friction_scale));
        }
        if let Some(f) = self.friction_floor {
            if !(f.coulomb.is_finite() && f.coulomb >= 0.0 && f.viscous.is_finite() && f.viscous >= 0.0) {
                return Err(SimError::InvalidConfig(format!(
                    "plant friction_floor needs finite non-negative fractions, got coulomb {} and viscous {}",
                    f.coulomb, f.viscous
                )));
            }
        }
        if !(self.coulomb_smoothing.is_finite() && self.coulomb_smoothing > 0.0) {
            return Err(bad("coulomb_smoothing", self.coulomb_smoothing));
        }
        if !(self.torque_limit_scale > 0.0) {
            return Err(bad("torque_limit_scale", self.torque_limit_scale));
        }
        if let JointLimitMode::Spring { stiffness, damping } = self.joint_limits {
            if !(stiffness.is_finite() && stiffness > 0.0 && damping.is_finite() && damping >= 0.0) {
                return Err(SimError::InvalidConfig(format!(
                    "joint limit spring needs stiffness > 0 and damping >= 0, got {stiffness} and {damping}"
                )));
            }
        }
        self.actuator.validate(self)
    }
}

/// A simulated robot driven by joint torque commands. The native integrator implements it; another engine can.
pub trait Plant: Send {
    /// Number of joints.
    fn nv(&self) -> usize;
    /// Puts the robot in the state `(q, v)` with the valves delivering (and commanded) `tau`; time restarts at 0.
    fn reset(&mut self, q: &[f64], v: &[f64], tau: &[f64]) -> Result<(), SimError>;
    /// Holds the command `tau_cmd` for `duration` seconds, integrating at the plant rate.
    fn advance(&mut self, tau_cmd: &[f64], duration: f64) -> Result<(), SimError>;
    /// Simulated time since the last reset (s).
    fn time(&self) -> f64;
    /// Joint positions.
    fn q(&self) -> &[f64];
    /// Joint velocities.
    fn v(&self) -> &[f64];
    /// Torques the actuators deliver now (after saturation and valve lag, before friction).
    fn applied_torque(&self) -> &[f64];
    /// Magnitude of the contact force on the robot over the last plant step (N); 0 for a plant without contact.
    fn contact_force(&self) -> f64 {
        0.0
    }
    /// The chamber pressures and spool positions of a hydraulic actuator; `None` for the other actuators.
    fn hydraulic(&self) -> Option<HydraulicSignals<'_>> {
        None
    }
}

/// The state derivative buffers of one RK4 stage.
#[derive(Clone, Debug)]
struct Stage {
    dq: DVector<f64>,
    dv: DVector<f64>,
    dtau: DVector<f64>,
}

impl Stage {
    fn new(n: usize) -> Self {
        Stage { dq: DVector::zeros(n), dv: DVector::zeros(n), dtau: DVector::zeros(n) }
    }
}

/// The native plant: this project's forward dynamics of the true model.
#[derive(Clone, Debug)]
pub struct NativePlant {
    model: Model,
    data: Data,
    config: PlantConfig,
    joints: Joints,
    pub(crate) actuator: Actuator,
    time: f64,
    q: DVector<f64>,
    v: DVector<f64>,
    tau: DVector<f64>,
    /// Saturated command being held.
    command: DVector<f64>,
    /// Net torque passed to forward dynamics (scratch).
    net: DVector<f64>,
    /// Intermediate state of RK4 (scratch).
    q_mid: DVector<f64>,
    v_mid: DVector<f64>,
    tau_mid: DVector<f64>,
    stages: [Stage; 4],
    /// The joint state at the start of the step, for an actuator that integrates over the joint's motion.
    q_start: DVector<f64>,
    v_start: DVector<f64>,
}

impl NativePlant {
    /// A plant of the true `model` at rest at `q = 0` (call [`Plant::reset`] to place it).
    pub fn new(model: Model, config: PlantConfig) -> Result<Self, SimError> {
        config.validate()?;
        let n = model.nv();
        let joints = Joints::new(&model, &config);
        let actuator = Actuator::new(&model, &config)?;
        let data = Data::new(&model);
        Ok(NativePlant {
            model,
            data,
            config,
            joints,
            actuator,
            time: 0.0,
            q: DVector::zeros(n),
            v: DVector::zeros(n),
            tau: DVector::zeros(n),
            command: DVector::zeros(n),
            net: DVector::zeros(n),
            q_mid: DVector::zeros(n),
            v_mid: DVector::zeros(n),
            tau_mid: DVector::zeros(n),
            stages: [Stage::new(n), Stage::new(n), Stage::new(n), Stage::new(n)],
            q_start: DVector::zeros(n),
            v_start: DVector::zeros(n),
        })
    }

    /// The true model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }

    /// The plant step `h = 1 / rate`.
    pub fn step_size(&self) -> f64 {
        1.0 / self.config.rate_hz
    }

    /// Total mechanical energy `T + U` of the true model (for tests and diagnostics).
    pub fn energy(&mut self) -> Result<f64, SimError> {
        let t = taskspace_dynamics::kinetic_energy(&self.model, &mut self.data, self.q.as_slice(), self.v.as_slice())?;
        let u = taskspace_dynamics::potential_energy(&self.model, &mut self.data, self.q.as_slice())?;
        Ok(t + u)
    }

    /// One plant step of size `h` under the held command.
    fn step(&mut self, h: f64) -> Result<(), SimError> {
        if self.actuator.needs_step_start() {
            self.q_start.copy_from(&self.q);
            self.v_start.copy_from(&self.v);
        }
        match self.config.integrator {
            Integrator::SemiImplicitEuler => {
                self.derivative(0, State::Current)?;
                let s = &self.stages[0];
                // v += h v̇ ;  q += h v(new) ;  τ: the actuator advances itself (the valve by its exponential)
                self.v.axpy(h, &s.dv, 1.0);
                self.q.axpy(h, &self.v, 1.0);
                self.finish_actuator_step(h, false);
            }
            Integrator::Rk4 => {
                self.actuator.begin_step(h, self.command.as_slice(), self.q.as_slice(), self.v.as_slice());
                self.derivative(0, State::Current)?;
                self.midpoint(0, 0.5 * h);
                self.derivative(1, State::Mid)?;
                self.midpoint(1, 0.5 * h);
                self.derivative(2, State::Mid)?;
                self.midpoint(2, h);
                self.derivative(3, State::Mid)?;
                let [k1, k2, k3, k4] = &self.stages;
                let w = h / 6.0;
                for i in 0..self.q.len() {
                    self.q[i] += w * (k1.dq[i] + 2.0 * k2.dq[i] + 2.0 * k3.dq[i] + k4.dq[i]);
                    self.v[i] += w * (k1.dv[i] + 2.0 * k2.dv[i] + 2.0 * k3.dv[i] + k4.dv[i]);
                    self.tau[i] += w * (k1.dtau[i] + 2.0 * k2.dtau[i] + 2.0 * k3.dtau[i] + k4.dtau[i]);
                }
                self.finish_actuator_step(h, true);
            }
        }
        self.time += h;
        if let Some(i) = self.q.iter().chain(self.v.iter()).position(|x| !x.is_finite()) {
            return Err(SimError::Diverged { time: self.time, reason: format!("state entry {i} is not finite") });
        }
        Ok(())
    }

    /// The actuator's part of the step (see [`Actuator::finish_step`]).
    fn finish_actuator_step(&mut self, h: f64, integrated_in_stages: bool) {
        let NativePlant { actuator, command, q, v, tau, q_start, v_start, .. } = self;
        actuator.finish_step(
            h,
            integrated_in_stages,
            command.as_slice(),
            (q_start.as_slice(), v_start.as_slice()),
            (q.as_slice(), v.as_slice()),
            tau.as_mut_slice(),
        );
    }

    /// Energy drawn from the hydraulic supply since the reset (J); `None` for the other actuators.
    pub fn hydraulic_supply_energy(&self) -> Option<f64> {
        self.actuator.hydraulic().map(|h| h.supply_energy())
    }

    /// Energy stored in the hydraulic actuators' compressed oil now (J); `None` for the other actuators.
    pub fn hydraulic_stored_energy(&self) -> Option<f64> {
        self.actuator.hydraulic().map(|h| h.stored_energy(self.q.as_slice()))
    }

    /// The sizes and servo gains of the hydraulic actuators, per joint; `None` for the other actuators.
    pub fn hydraulic_sizing(&self) -> Option<&[crate::actuator::JointHydraulics]> {
        self.actuator.hydraulic().map(|h| h.joints())
    }

    /// How often the hydraulic relief or anti-cavitation valves clamped a pressure since the reset.
    pub fn hydraulic_relief_events(&self) -> Option<u64> {
        self.actuator.hydraulic().map(|h| h.relief_events())
    }

    /// The RK4 intermediate state `x + h k_stage` into the `_mid` buffers.
    fn midpoint(&mut self, stage: usize, h: f64) {
        let k = &self.stages[stage];
        for i in 0..self.q.len() {
            self.q_mid[i] = self.q[i] + h * k.dq[i];
            self.v_mid[i] = self.v[i] + h * k.dv[i];
            self.tau_mid[i] = self.tau[i] + h * k.dtau[i];
        }
    }

    /// The state derivative at the current or the intermediate state into `stages[stage]`.
    fn derivative(&mut self, stage: usize, at: State) -> Result<(), SimError> {
        let NativePlant { model, data, config, joints: j, actuator, time, q, v, tau, command, net, q_mid, v_mid, tau_mid, stages, .. } =
            self;
        let (q, v, tau) = match at {
            State::Current => (&*q, &*v, &*tau),
            State::Mid => (&*q_mid, &*v_mid, &*tau_mid),
        };
        let s = &mut stages[stage];
        for i in 0..q.len() {
            let (delivered, rate) = actuator.stage(i, command[i], tau[i], v[i]);
            net[i] = j.net_torque(config, model, i, q[i], v[i], delivered, *time)?;
            s.dtau[i] = rate;
        }
        let acc = aba(model, data, q.as_slice(), v.as_slice(), net.as_slice())
            .map_err(|e| SimError::Diverged { time: *time, reason: e.to_string() })?;
        s.dv.copy_from(acc);
        s.dq.copy_from(v);
        Ok(())
    }
}

#[derive(Clone, Copy)]
enum State {
    Current,
    Mid,
}

impl Plant for NativePlant {
    fn nv(&self) -> usize {
        self.model.nv()
    }

    fn reset(&mut self, q: &[f64], v: &[f64], tau: &[f64]) -> Result<(), SimError> {
        let n = self.model.nv();
        for (what, x) in [("q", q), ("v", v), ("tau", tau)] {
            crate::error::check_input(what, x, n)?;
        }
        self.q.copy_from_slice(q);
        self.v.copy_from_slice(v);
        self.tau.copy_from_slice(tau);
        self.command.copy_from_slice(tau);
        self.actuator.reset(q, v, self.tau.as_mut_slice());
        self.time = 0.0;
        Ok(())
    }

    fn advance(&mut self, tau_cmd: &[f64], duration: f64) -> Result<(), SimError> {
        crate::error::check_input("tau_cmd", tau_cmd, self.model.nv())?;
        self.joints.saturate(tau_cmd, self.command.as_mut_slice());
        let h = self.step_size();
        for _ in 0..whole_steps(duration, h)? {
            self.step(h)?;
        }
        Ok(())
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn q(&self) -> &[f64] {
        self.q.as_slice()
    }

    fn v(&self) -> &[f64] {
        self.v.as_slice()
    }

    fn applied_torque(&self) -> &[f64] {
        self.tau.as_slice()
    }

    fn hydraulic(&self) -> Option<HydraulicSignals<'_>> {
        self.actuator.hydraulic().map(|h| h.signals())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> Model {
        Model::from_urdf_str(include_str!("../../../models/sarcos_master_arm.urdf")).unwrap()
    }

    const REST: [f64; 7] = [0.0, -0.3, 0.0, 1.57, 0.0, 0.0, 0.0];

    fn passive(integrator: Integrator, rate_hz: f64) -> NativePlant {
        passive_from(integrator, rate_hz, &REST, &[0.0; 7])
    }

    fn passive_from(integrator: Integrator, rate_hz: f64, q: &[f64], v: &[f64]) -> NativePlant {
        let config = PlantConfig {
            integrator,
            rate_hz,
            valve_time_constant: 0.0,
            friction_scale: 0.0,
            joint_limits: JointLimitMode::Off,
            ..PlantConfig::default()
        };
        let mut plant = NativePlant::new(arm(), config).unwrap();
        plant.reset(q, v, &[0.0; 7]).unwrap();
        plant
    }

    /// Runs the passive plant for 10 s in 1 ms control periods: the worst relative energy drift
    /// `|E(t) - E(0)| / |E(0)|` and the fastest joint speed seen.
    fn energy_drift_over_10s(plant: &mut NativePlant) -> (f64, f64) {
        let e0 = plant.energy().unwrap();
        let (mut worst, mut fastest): (f64, f64) = (0.0, 0.0);
        for _ in 0..10_000 {
            plant.advance(&[0.0; 7], 0.001).unwrap();
            worst = worst.max((plant.energy().unwrap() - e0).abs() / e0.abs());
            fastest = plant.v().iter().fold(fastest, |m, v| m.max(v.abs()));
        }
        (worst, fastest)
    }

    #[test]
    fn rk4_at_1khz_conserves_the_energy_of_a_swinging_arm_over_10s() {
        // The arm hanging straight down, set swinging in every joint.
        let mut plant = passive_from(Integrator::Rk4, 1000.0, &[0.0; 7], &[1.5, 1.0, 1.0, 1.5, 1.0, 1.0, 1.0]);
        let (drift, fastest) = energy_drift_over_10s(&mut plant);
        assert!(fastest > 10.0, "the swing is real: fastest joint {fastest} rad/s");
        assert!(drift <= 1e-6, "relative energy drift {drift:.3e}");
    }

    #[test]
    fn rk4_at_the_default_rate_conserves_energy_when_the_arm_falls_from_rest() {
        // Released at its rest posture, the free chain whips its light wrist to about 100 rad/s; RK4 needs the
        // default 2 kHz for 1e-6 there (at 1 kHz the drift is 3.5e-6, see the crate README).
        let mut plant = passive(Integrator::Rk4, PlantConfig::default().rate_hz);
        let (drift, fastest) = energy_drift_over_10s(&mut plant);
        assert!(fastest > 50.0, "fastest joint {fastest} rad/s");
        assert!(drift <= 1e-6, "relative energy drift {drift:.3e}");
    }

    #[test]
    fn the_valve_step_response_is_its_exponential() {
        let t_v = 0.005;
        let config = PlantConfig { valve_time_constant: t_v, friction_scale: 0.0, ..PlantConfig::default() };
        for integrator in [Integrator::Rk4, Integrator::SemiImplicitEuler] {
            let mut plant = NativePlant::new(arm(), PlantConfig { integrator, ..config.clone() }).unwrap();
            plant.reset(&REST, &[0.0; 7], &[0.0; 7]).unwrap();
            let step = [3.0, -2.0, 1.0, 4.0, 0.5, -0.5, 0.25];
            for k in 1..=40 {
                plant.advance(&step, 0.0005).unwrap();
                let t = k as f64 * 0.0005;
                for (applied, c) in plant.applied_torque().iter().zip(step) {
                    let exact = c * (1.0 - (-t / t_v).exp());
                    // Semi-implicit Euler advances the valve by its exact exponential; RK4's local error on
                    // the linear valve ODE is (h / T_v)^5 / 120 = 8e-8 a step here.
                    let tol = match integrator {
                        Integrator::Rk4 => 2e-6,
                        Integrator::SemiImplicitEuler => 1e-12,
                    };
                    assert!((applied - exact).abs() <= tol * c.abs(), "{integrator:?} t = {t}: {applied} vs {exact}");
                }
            }
        }
    }

    #[test]
    fn saturation_clamps_the_command_to_the_effort_limits() {
        let mut plant = passive(Integrator::Rk4, 2000.0);
        plant.advance(&[1e6, -1e6, 0.0, 0.0, 0.0, 0.0, 1e6], 0.002).unwrap();
        let limits: Vec<f64> = plant.model().joints().iter().map(|j| j.limits.effort).collect();
        assert_eq!(plant.applied_torque()[0], limits[0]);
        assert_eq!(plant.applied_torque()[1], -limits[1]);
        assert_eq!(plant.applied_torque()[6], limits[6]);
    }

    /// Gravity compensation of the true arm plus 20 N m on the elbow, which drives it into its upper limit.
    fn push_elbow(plant: &NativePlant, data: &mut Data) -> Vec<f64> {
        let mut tau = taskspace_dynamics::gravity(plant.model(), data, plant.q()).unwrap().as_slice().to_vec();
        tau[3] += 20.0;
        tau
    }

    #[test]
    fn joint_limits_hold_or_report() {
        let spring = PlantConfig { friction_scale: 0.0, valve_time_constant: 0.0, ..PlantConfig::default() };
        let mut plant = NativePlant::new(arm(), spring.clone()).unwrap();
        let mut data = Data::new(plant.model());
        plant.reset(&REST, &[0.0; 7], &[0.0; 7]).unwrap();
        for _ in 0..1000 {
            let tau = push_elbow(&plant, &mut data);
            plant.advance(&tau, 0.002).unwrap();
        }
        // 20 N m against a 500 N m/rad spring: 0.04 rad past the limit, at rest.
        let upper = plant.model().joints()[3].limits.upper;
        assert!((plant.q()[3] - (upper + 0.04)).abs() < 2e-3, "elbow at {}, limit {upper}", plant.q()[3]);

        let strict = PlantConfig { joint_limits: JointLimitMode::Error, ..spring };
        let mut plant = NativePlant::new(arm(), strict).unwrap();
        plant.reset(&REST, &[0.0; 7], &[0.0; 7]).unwrap();
        let err = (0..1000)
            .find_map(|_| {
                let tau = push_elbow(&plant, &mut data);
                plant.advance(&tau, 0.002).err()
            })
            .expect("the limit is reported");
        // The push also swings the light wrist through coupling: whichever joint leaves its range first is named,
        // with a position that is indeed outside it.
        let SimError::JointLimit { joint, position, .. } = err else { panic!("not a joint-limit error: {err:?}") };
        let limits = plant.model().joints()[plant.model().joint_index(&joint).unwrap()].limits;
        assert!(position > limits.upper || position < limits.lower, "{joint} at {position} is within {limits:?}");
    }

    #[test]
    fn bad_inputs_are_errors() {
        let mut plant = passive(Integrator::Rk4, 2000.0);
        assert!(matches!(plant.advance(&[0.0; 6], 0.002), Err(SimError::DimensionMismatch { .. })));
        assert!(matches!(plant.advance(&[f64::NAN; 7], 0.002), Err(SimError::NonFinite { .. })));
        assert!(matches!(plant.advance(&[0.0; 7], 0.0007), Err(SimError::InvalidConfig(_))));
        assert!(NativePlant::new(arm(), PlantConfig { rate_hz: -1.0, ..PlantConfig::default() }).is_err());
    }

    #[test]
    fn a_valve_lag_below_the_rk4_step_is_refused_not_blown_up() {
        // RK4 at 2 kHz on T_v = 1e-4 s (h / T_v = 5) used to give joint speeds of 1e12 rad/s.
        let short = PlantConfig { valve_time_constant: 1e-4, ..PlantConfig::default() };
        let err = NativePlant::new(arm(), short.clone()).unwrap_err().to_string();
        assert!(err.contains("valve_time_constant 0.0001 s is below the RK4 plant step") && err.contains("10000 Hz"), "{err}");
        // At the rate the message asks for, or with the exact exponential of semi-implicit Euler, it runs and
        // delivers the lag.
        for config in [
            PlantConfig { rate_hz: 10_000.0, ..short.clone() },
            PlantConfig { integrator: Integrator::SemiImplicitEuler, ..short },
        ] {
            let mut plant = NativePlant::new(arm(), config).unwrap();
            plant.reset(&REST, &[0.0; 7], &[0.0; 7]).unwrap();
            plant.advance(&[1.0; 7], 0.001).unwrap();
            assert!(plant.v().iter().all(|v| v.abs() < 10.0));
            assert!((plant.applied_torque()[3] - (1.0 - (-10.0f64).exp())).abs() < 1e-3, "{:?}", plant.applied_torque());
        }
    }

    #[test]
    fn semi_implicit_euler_converges_to_rk4_at_first_order() {
        let reference = {
            let mut p = passive(Integrator::Rk4, 20_000.0);
            p.advance(&[0.0; 7], 0.2).unwrap();
            p.q().to_vec()
        };
        let error = |integrator, rate| {
            let mut p = passive(integrator, rate);
            p.advance(&[0.0; 7], 0.2).unwrap();
            p.q().iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
        };
        let (e1, e2) = (error(Integrator::SemiImplicitEuler, 1000.0), error(Integrator::SemiImplicitEuler, 2000.0));
        assert!((e1 / e2 - 2.0).abs() < 0.3, "Euler error ratio {}", e1 / e2);
        let (r1, r2) = (error(Integrator::Rk4, 1000.0), error(Integrator::Rk4, 2000.0));
        assert!(r1 / r2 > 12.0, "RK4 error ratio {}", r1 / r2);
        assert!(r1 < e2 / 100.0);
    }
}
