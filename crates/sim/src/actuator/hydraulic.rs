//! An electro-hydraulic joint actuator with its local torque servo (Merritt, "Hydraulic Control Systems",
//! 1967, ch. 5-6; Watton, "Fluid Power Systems", 1989; the structure of Hopsan's and Project Chrono's
//! valve-cylinder models; see `shared/notes/hydraulics.md`). Per joint:
//!
//! ```text
//! servo (rate f_s):  τ_m = D (p_a - p_b)                                        (load-pressure torque sensing)
//!                    u   = sat( K_p(q) (b c - τ_m) + I + k_v D q̇ / K_q(p) ),  İ = K_i(q) (c - τ_m)
//! spool:             ẍ_v = ω_v² (u - x_v) - 2 ζ_v ω_v ẋ_v,   |x_v| ≤ 1          (second order, mechanical stop)
//! opening:           a = sign(x_v) max(|x_v| - d, 0) / (1 - d)                  (dead band d of an overlapped spool)
//! orifices:          q = k a g(Δp),  g(Δp) = sign(Δp) √|Δp| above p_tr, C¹ and linear through 0 below it
//!                    (k = C_d w √(2/ρ) of the textbook q = C_d w x_v √(2 |Δp| / ρ), sized from the speed below)
//!                    a > 0: supply -> A, B -> return;  a < 0: A -> return, supply -> B (critically centred)
//! chambers:          ṗ_a = β / V_a(q) (q_a - D q̇ - C_l (p_a - p_b)),   V_a = V_0 + D (q - q_lower)
//!                    ṗ_b = β / V_b(q) (q_b + D q̇ + C_l (p_a - p_b)),   V_b = V_0 + D (q_upper - q)
//! torque:            τ = D (p_a - p_b)                                          (rotary vane, or a piston of area
//!                                                                                A on a moment arm r: D = A r)
//! ```
//!
//! Sizing, per joint, from the robot (`τ_max` the saturation limit, `q̇_max` the URDF velocity limit):
//! - displacement `D = m_τ τ_max / (p_s - p_r)`: the stall torque is `m_τ` times the effort limit
//!   (`m_τ = 1.5`: the effort limit is reached at 2/3 of the supply pressure, Merritt's maximum-power design);
//! - valve coefficient `k` such that the fully open valve, at the no-load edge drop `(p_s - p_r) / 2`, passes
//!   `m_q D q̇_max` (`m_q = 1.25`);
//! - dead volume `V_0` a fraction of the swept volume `D (q_upper - q_lower)` (hoses, ports, manifold);
//! - internal leakage `C_l` passing `leakage_fraction` of the rated flow at the full pressure difference.
//!
//! Torque servo gains, per joint, from the linearised blocked actuator (Merritt §6) with the spool and the
//! sampling ([`HydraulicConfig::servo_design`]). With the nominal flow gain `K_q = k √((p_s - p_r) / 2)`, a
//! centred spool and the joint at `q`, the blocked load torque obeys `τ̇ = K_h(q) x_v` with the oil column's
//! gain `K_h(q) = β D K_q (1/V_a(q) + 1/V_b(q))` (`4 β D K_q / V_t` at mid-stroke, a third more at the ends of
//! the range). The blocked loop's linear model is then the same for every joint once the gains are written as
//! `g = K_p K_h` (1/s) and `g_i = K_i K_h` (1/s²):
//!
//! ```text
//! x_v / u = ω_v² / (s² + 2 ζ_v ω_v s + ω_v²),   τ / x_v = K_h / s,   u held over each servo period T_s
//! u_k = K_p (b c_k - τ_k) + I_k,  I_k = I_{k-1} + K_i T_s (c_k - τ_k)          (the servo, sampled at 1/T_s)
//! ```
//!
//! discretised exactly under the zero-order hold, `b` the setpoint weight of a two-degree-of-freedom PI. The
//! design puts the PI zero at `integral_ratio` of the bandwidth (`g_i = integral_ratio 2π f_b g`) and finds the
//! smallest `g` at which the closed loop `τ / c` is at -3 dB at `f_b = torque_bandwidth_hz` (the loop must stay
//! stable on the way, or the bandwidth is refused as beyond what the spool and the servo rate allow); it states
//! the model's step overshoot and peak magnitude. The servo schedules its gains on the joint position,
//! `K_p(q) = g / K_h(q)`, `K_i(q) = g_i / K_h(q)`, so the blocked loop has its design bandwidth at every posture
//! (without the scheduling, the oil column's stiffer ends would raise it: near `f_b` the bandwidth grows about
//! as the loop gain squared). Default: `f_b = 30` Hz with the 100 Hz spool at 2 kHz and a P servo
//! (`integral_ratio` 0): `g = 0.64 · 2π f_b`, no overshoot, no peaking, a gain margin of 6.1, and a steady
//! error of 1.4-2.5 % of a slow command on the default arm (the leakage, which only an integral removes).
//! Why not a PI by default: its zero must sit low to keep overshoot down, and there it peaks where the arm
//! moves (zero at `0.05 f_b`: 6.7 % overshoot and 7 % peaking near 1.5 Hz, 2.3 % gain at 1 Hz); with a
//! setpoint weight `b < 1` the command response's gain tends to `b` above the zero, so a design bandwidth can
//! be out of reach (`b = 0.5` with the zero at `0.3 f_b` reaches 30 Hz only on the spool's resonance and not
//! 20 Hz), and on the iiwa, whose wrist pistons are large for their links, that servo let law 1 err 21 mm on a
//! 5 cm figure-8 where the P servo errs 0.17 mm. The earlier rule, `g = 2π f_b`
//! from a first-order model without the spool and a textbook PI with its zero at `0.2 f_b`, measured 64-69 Hz
//! with 21-24 % overshoot for a "30 Hz" design; the same model reproduces that (`crates/sim/README.md`). The
//! velocity feedforward `k_v D q̇ / K_q(p)` (the valve opening that passes the load flow `D q̇` at the present
//! pressures) is the load-velocity compensation of Boaventura et al. ("Model-based hydraulic impedance control
//! for dynamic robots", T-RO 2015) and Focchi et al. on HyQ: without it the piston's motion is a flow the
//! torque loop must fight, and the torque bandwidth falls with the load speed.
//!
//! Pressures are clamped to `[p_r, p_s]`: ideal anti-cavitation check valves (to return) and relief valves (to
//! supply pressure), standard on servo actuators; [`HydraulicServo::relief_events`] counts how often they act.
//!
//! Integration, per plant step `h`, in two parts, each of second order (see the convergence study in
//! `crates/sim/README.md`):
//! - *The torque the joint receives inside the step.* Before the rigid-body step a trial of the actuator's own
//!   integration (below) over the step, with the joint moving on at its present speed, gives the mean torque
//!   `τ̄` over the step; and the oil column's stiffness is `K = D² β (1/V_a + 1/V_b)` (the load flow `D q̇`
//!   enters `τ̇` as `-K q̇`). In every RK4 stage the joint receives the torque integrated from
//!   `τ̇ ≈ 2 (τ̄ - τ_0) / h - K (q̇ - q̇_0)` with the arm: a ramp with the trial's impulse `τ̄ h`, which stays
//!   right when the spool and the torque loop settle within a step (a ramp to the trial's end torque does not:
//!   7 % off the ideal plant's Khatib error in the very fast limit of `tests/hydraulic.rs`), plus the oil spring
//!   on the joint's departure from the trial's motion. Holding the torque over the step instead, as this model
//!   first did, delays the oil spring by a step: a first-order error that, where the wrists ran flow-limited
//!   into their limits at 2 kHz, grew into a torque chatter (0.18 rad at 0.5 s in the open-loop study, 1e-3
//!   rad now). Semi-implicit Euler and rapier, first order themselves, hold the torque over the step.
//! - *The actuator's own states, after the rigid-body step, over that step's joint motion.* The servo samples
//!   at the step's start when its period is due; then `substeps` substeps of `δ = h / substeps`, with the joint
//!   position and velocity linear in time over the step, advance the spool by the exact discretisation of its
//!   linear ODE under the held current (any `ω_v δ` is stable) and the two pressures by ROS2, the two-stage
//!   L-stable Rosenbrock method of order 2 (Verwer, Spee, Blom and Hundsdorfer, SIAM J. Sci. Comput. 20, 1999)
//!   with the exact 2x2 Jacobian of the flows (so the stiff laminar region near Δp = 0 and the stiff edges
//!   near the supply pressure cannot blow up). The pressures' torque then replaces the prediction.

use nalgebra::{Complex, Matrix3, Matrix4, Vector3};
use serde::{Deserialize, Serialize};
use taskspace_dynamics::Model;

use crate::error::SimError;
use crate::plant::PlantConfig;

/// The electro-hydraulic actuator's numbers; every field has its unit, default and source.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HydraulicConfig {
    /// Supply pressure `p_s` (Pa), default 20.7e6 (3000 psi, typical of robot hydraulics; HyQ's valves are rated
    /// to it).
    pub supply_pressure: f64,
    /// Return (tank) pressure `p_r` (Pa, gauge), default 0.
    pub return_pressure: f64,
    /// Effective bulk modulus `β` (Pa), default 689e6 (Merritt's design value of 100 000 psi: oil's 1.5-1.9 GPa
    /// lowered by hose compliance and entrained air).
    pub bulk_modulus: f64,
    /// Transition pressure `p_tr` below which orifice flow is laminar (linear in Δp) (Pa), default 2e5 (2 bar,
    /// Chrono's laminar region).
    pub laminar_pressure: f64,
    /// Internal (cross-piston) leakage: the fraction of the valve's rated flow that leaks at the full pressure
    /// difference `p_s - p_r`, default 0.01 (an assumption; a worn actuator leaks more).
    pub leakage_fraction: f64,
    /// Stall torque `D (p_s - p_r)` as a multiple `m_τ` of the joint's effort limit, default 1.5 (the effort
    /// limit at 2/3 of the supply pressure: Merritt's maximum-power sizing).
    pub stall_torque_margin: f64,
    /// The fully open valve's no-load flow as a multiple `m_q` of `D q̇_max` (the URDF velocity limit), default
    /// 1.25.
    pub flow_margin: f64,
    /// Dead volume of each chamber as a fraction of the swept volume `D (q_upper - q_lower)`, default 0.5 (hoses,
    /// ports and manifold; an assumption).
    pub dead_volume_fraction: f64,
    /// Spool natural frequency `ω_v / 2π` (Hz), default 100 (published servo-valves: 35-250 Hz; Moog E024 on
    /// HyQ is near 250 Hz).
    pub spool_frequency_hz: f64,
    /// Spool damping ratio `ζ_v`, default 0.7.
    pub spool_damping: f64,
    /// Dead band `d` of the spool as a fraction of its stroke (an overlapped spool), default 0 (critically
    /// centred), < 0.5.
    pub spool_dead_band: f64,
    /// Saturation of the valve current, as the spool position it commands at steady state (1 = rated current =
    /// fully open), default 1.
    pub current_limit: f64,
    /// Rate of the local torque servo in the joint electronics (Hz), default 2000; the plant rate must be a
    /// whole multiple of it (SL ran this arm's motor servo at 1080 Hz; joint electronics run at kHz).
    pub servo_rate_hz: f64,
    /// Design bandwidth `f_b` (Hz): the -3 dB frequency of the blocked joint's torque loop, spool and sampling
    /// included ([`HydraulicConfig::servo_design`]), default 30. Where it comes from: the closed torque loop of a
    /// hydraulic arm acts as a lag of roughly 1-10 ms (`shared/notes/sarcos-master-arm.md`, slower than its
    /// 250 Hz class valves); 30 Hz is a 5.3 ms lag, the `hydraulic` preset's 5 ms first-order valve (32 Hz),
    /// so the two presets differ in the actuator's structure, not in its bandwidth. It leaves the 100 Hz spool
    /// 3.3x above the loop.
    pub torque_bandwidth_hz: f64,
    /// The PI zero as a fraction of `f_b` (`g_i = integral_ratio 2π f_b g`), default 0: a P servo (with
    /// `setpoint_weight` 1), no overshoot, and a steady error of about 2 % of the torque from the leakage. An
    /// integral removes that error and the part of the load flow the compensation misses, at the price of
    /// overshoot and peaking near the zero: 6.7 % and 7 % with the zero at 0.05, 12 % and 14 % at 0.1 (the
    /// design states them, [`HydraulicConfig::servo_design`]).
    pub integral_ratio: f64,
    /// Setpoint weight `b` of the two-degree-of-freedom PI, `u = K_p (b c - τ_m) + K_i ∫ (c - τ_m)` (Åström and
    /// Hägglund, "PID Controllers", 1995, §4.4), in `[0, 1]`, default 1 (the textbook PI on the error). Below 1
    /// the command meets only `b` of the proportional gain, which takes the PI zero's overshoot out of the
    /// command response but slows it: its gain tends to `b` above the zero, and the design refuses a
    /// bandwidth it cannot reach (module documentation).
    pub setpoint_weight: f64,
    /// Gain `k_v` of the load-velocity compensation, default 1 (full compensation, as Boaventura and Focchi); 0
    /// removes it.
    pub velocity_compensation: f64,
    /// Substeps of the spool and pressure states per plant step (and of the trial that predicts the torque
    /// inside the step), default 2: at 2 kHz the joint error after 0.1 s of the convergence study is 3.2e-4 rad
    /// with 1, 5.6e-5 with 2 and 1.2e-5 with 4 substeps, for a plant step 1.45, 1.63 and 1.83 times the
    /// `hydraulic` preset's (see `crates/sim/README.md`).
    pub substeps: usize,
}

impl Default for HydraulicConfig {
    fn default() -> Self {
        HydraulicConfig {
            supply_pressure: 20.7e6,
            return_pressure: 0.0,
            bulk_modulus: 689e6,
            laminar_pressure: 2e5,
            leakage_fraction: 0.01,
            stall_torque_margin: 1.5,
            flow_margin: 1.25,
            dead_volume_fraction: 0.5,
            spool_frequency_hz: 100.0,
            spool_damping: 0.7,
            spool_dead_band: 0.0,
            current_limit: 1.0,
            servo_rate_hz: 2000.0,
            torque_bandwidth_hz: 30.0,
            integral_ratio: 0.0,
            setpoint_weight: 1.0,
            velocity_compensation: 1.0,
            substeps: 2,
        }
    }
}

impl HydraulicConfig {
    /// Checks every number; `plant_rate_hz` must be a whole multiple of the servo rate.
    pub fn validate(&self, plant_rate_hz: f64) -> Result<(), SimError> {
        let field = |name: &str, value: f64, ok: bool, need: &str| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(SimError::InvalidConfig(format!("plant.actuator.{name} must be {need}, got {value}")))
            }
        };
        let positive = |name: &str, v: f64| field(name, v, v > 0.0, "finite and > 0");
        positive("supply_pressure", self.supply_pressure)?;
        field("return_pressure", self.return_pressure, self.return_pressure >= 0.0, "finite and >= 0")?;
        if !(self.supply_pressure > self.return_pressure) {
            return Err(SimError::InvalidConfig(format!(
                "plant.actuator.supply_pressure ({} Pa) must be above return_pressure ({} Pa)",
                self.supply_pressure, self.return_pressure
            )));
        }
        positive("bulk_modulus", self.bulk_modulus)?;
        positive("laminar_pressure", self.laminar_pressure)?;
        field("leakage_fraction", self.leakage_fraction, self.leakage_fraction >= 0.0, "finite and >= 0")?;
        positive("stall_torque_margin", self.stall_torque_margin)?;
        positive("flow_margin", self.flow_margin)?;
        positive("dead_volume_fraction", self.dead_volume_fraction)?;
        positive("spool_frequency_hz", self.spool_frequency_hz)?;
        positive("spool_damping", self.spool_damping)?;
        field("spool_dead_band", self.spool_dead_band, (0.0..0.5).contains(&self.spool_dead_band), "in [0, 0.5)")?;
        positive("current_limit", self.current_limit)?;
        positive("servo_rate_hz", self.servo_rate_hz)?;
        positive("torque_bandwidth_hz", self.torque_bandwidth_hz)?;
        field("integral_ratio", self.integral_ratio, self.integral_ratio >= 0.0, "finite and >= 0")?;
        field("setpoint_weight", self.setpoint_weight, (0.0..=1.0).contains(&self.setpoint_weight), "in [0, 1]")?;
        if self.integral_ratio == 0.0 && self.setpoint_weight != 1.0 {
            return Err(SimError::InvalidConfig(format!(
                "plant.actuator.setpoint_weight must be 1 with a P servo (integral_ratio 0), got {}: without the \
                 integral the torque settles at setpoint_weight times the command",
                self.setpoint_weight
            )));
        }
        field("velocity_compensation", self.velocity_compensation, self.velocity_compensation >= 0.0, "finite and >= 0")?;
        if self.substeps == 0 {
            return Err(SimError::InvalidConfig("plant.actuator.substeps must be at least 1, got 0".into()));
        }
        let ratio = plant_rate_hz / self.servo_rate_hz;
        if !(ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() < 1e-9) {
            return Err(SimError::InvalidConfig(format!(
                "plant.actuator.servo_rate_hz {} Hz must divide the plant rate {plant_rate_hz} Hz (a whole number of \
                 plant steps per servo period)",
                self.servo_rate_hz
            )));
        }
        Ok(())
    }
}

/// The torque servo's design for the blocked joint's linear model (module documentation), the same for every
/// joint in the normalised gains.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ServoDesign {
    /// `g = K_p K_h` (1/s): the proportional gain times the oil column's gain.
    pub loop_gain: f64,
    /// `g_i = K_i K_h` (1/s²).
    pub integral_gain: f64,
    /// The model's -3 dB bandwidth with these gains (Hz): where `|τ / c|` first falls through `1/√2` on a log
    /// grid from `f_b / 1000` (the design bandwidth, unless a PI's low-frequency dip crosses first).
    pub bandwidth_hz: f64,
    /// The model's step overshoot, as a fraction of the step.
    pub overshoot: f64,
    /// The model's largest `|τ / c|` over frequency (1 = no peaking).
    pub peak_magnitude: f64,
}

/// The blocked joint's torque loop, linear and sampled (module documentation), in the normalised gains.
struct BlockedLoop {
    /// Spool and oil column `[x, ẋ, τ/K_h]` over one servo period under the held current: `Φ`, `Γ`.
    phi: Matrix3<f64>,
    gamma: Vector3<f64>,
    period: f64,
}

impl BlockedLoop {
    fn new(config: &HydraulicConfig) -> Self {
        let w = 2.0 * std::f64::consts::PI * config.spool_frequency_hz;
        let z = config.spool_damping;
        let period = 1.0 / config.servo_rate_hz;
        let mut a = Matrix4::zeros();
        a[(0, 1)] = 1.0;
        a[(1, 0)] = -w * w;
        a[(1, 1)] = -2.0 * z * w;
        a[(1, 3)] = w * w;
        a[(2, 0)] = 1.0;
        let e = (a * period).exp();
        BlockedLoop { phi: e.fixed_view::<3, 3>(0, 0).into_owned(), gamma: e.fixed_view::<3, 1>(0, 3).into_owned(), period }
    }

    /// `τ / c` at `f` (Hz) with the gains `(g, g_i)` and the setpoint weight `b`: `(b g + I) P / (1 + C P)`,
    /// `P(z) = [0 0 1] (z I - Φ)⁻¹ Γ`, `I(z) = g_i T_s z / (z - 1)`, `C = g + I`.
    fn response(&self, (g, gi): (f64, f64), b: f64, f: f64) -> Complex<f64> {
        let z = Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * f * self.period);
        let m = Matrix3::from_fn(|r, c| if r == c { z } else { Complex::from(0.0) } - self.phi[(r, c)]);
        let inverse = m.try_inverse().expect("z on the unit circle is not a pole of a stable spool");
        let p: Complex<f64> = (0..3).map(|c| inverse[(2, c)] * self.gamma[c]).sum();
        let integral = gi * self.period * z / (z - 1.0);
        (b * g + integral) * p / (1.0 + (g + integral) * p)
    }

    /// Whether the sampled closed loop `[x, ẋ, τ/K_h, I]` is stable.
    fn stable(&self, (g, gi): (f64, f64)) -> bool {
        let t = self.period;
        let mut closed = Matrix4::zeros();
        closed.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.phi);
        // u = (g + g_i T) (c - τ) + I_{k-1}: the state feedback on τ and on the integrator.
        for r in 0..3 {
            closed[(r, 2)] -= self.gamma[r] * (g + gi * t);
            closed[(r, 3)] += self.gamma[r];
        }
        closed[(3, 2)] = -gi * t;
        closed[(3, 3)] = 1.0;
        let inside = |l: &Complex<f64>| l.norm() < 1.0 - 1e-9;
        if gi == 0.0 {
            // A P servo: the integrator stays 0 (its eigenvalue 1 is neither driven nor seen); the loop is the rest.
            closed.fixed_view::<3, 3>(0, 0).into_owned().complex_eigenvalues().iter().all(inside)
        } else {
            closed.complex_eigenvalues().iter().all(inside)
        }
    }

    /// The step response's overshoot (fraction), run until the slowest of the loop (10 / f_b) and the PI zero
    /// (5 / (integral_ratio f_b)) has settled.
    fn overshoot(&self, (g, gi): (f64, f64), b: f64, duration: f64) -> f64 {
        let steps = ((duration / self.period).ceil() as usize).min(10_000_000);
        let (mut s, mut integral, mut peak) = (Vector3::zeros(), 0.0, 0.0f64);
        for _ in 0..steps {
            let e = 1.0 - s[2];
            integral += gi * self.period * e;
            s = self.phi * s + self.gamma * (g * (b - s[2]) + integral);
            peak = peak.max(s[2] - 1.0);
        }
        peak
    }
}

impl HydraulicConfig {
    /// The torque servo's gains for the design bandwidth (module documentation): the smallest loop gain `g` at
    /// which the blocked loop's linear model, spool and sampling included, is at -3 dB at
    /// `torque_bandwidth_hz`, with its stated overshoot and peaking; an error if no stable loop reaches it.
    pub fn servo_design(&self) -> Result<ServoDesign, SimError> {
        let (model, chosen) = self.servo_gains()?;
        let (fb, b, cut) = (self.torque_bandwidth_hz, self.setpoint_weight, std::f64::consts::FRAC_1_SQRT_2);
        let settle = if self.integral_ratio > 0.0 { (10.0 / fb).max(5.0 / (self.integral_ratio * fb)) } else { 10.0 / fb };
        // The peak and the first -3 dB crossing over frequency, on a log grid from f_b / 1000 to Nyquist.
        let (f0, nyquist) = (1e-3 * fb, 0.5 * self.servo_rate_hz);
        let grid: Vec<(f64, f64)> = (0..=4000)
            .map(|k| {
                let f = f0 * (nyquist / f0).powf(k as f64 / 4000.0);
                (f, model.response(chosen, b, f).norm())
            })
            .collect();
        let peak_magnitude = grid.iter().map(|&(_, m)| m).fold(0.0, f64::max);
        let bandwidth_hz = grid
            .windows(2)
            .find(|w| w[1].1 < cut)
            .map(|w| {
                let s = (w[0].1 - cut) / (w[0].1 - w[1].1);
                (w[0].0.ln() + s * (w[1].0.ln() - w[0].0.ln())).exp()
            })
            .unwrap_or(nyquist);
        Ok(ServoDesign {
            loop_gain: chosen.0,
            integral_gain: chosen.1,
            bandwidth_hz,
            overshoot: model.overshoot(chosen, b, settle),
            peak_magnitude,
        })
    }

    /// The design's model and gains `(g, g_i)` alone, without the stated figures of [`Self::servo_design`] (its
    /// frequency sweep and step response): what building the servo needs, once per plant.
    fn servo_gains(&self) -> Result<(BlockedLoop, (f64, f64)), SimError> {
        let fb = self.torque_bandwidth_hz;
        let wb = 2.0 * std::f64::consts::PI * fb;
        let model = BlockedLoop::new(self);
        let gains = |g: f64| (g, self.integral_ratio * wb * g);
        let b = self.setpoint_weight;
        let cut = std::f64::consts::FRAC_1_SQRT_2;
        let beyond = || {
            SimError::InvalidConfig(format!(
                "plant.actuator.torque_bandwidth_hz {fb} Hz is beyond what the {} Hz spool and the {} Hz servo reach with \
                 a stable torque loop (setpoint_weight {}: below 1 the command response tends to that gain above the PI zero)",
                self.spool_frequency_hz, self.servo_rate_hz, self.setpoint_weight
            ))
        };
        if !(fb < 0.5 * self.servo_rate_hz) {
            return Err(beyond());
        }
        // Up a geometric ladder of gains to the first that reaches -3 dB at f_b, then bisection.
        let (mut lo, mut hi) = (0.0, 1e-3 * wb);
        loop {
            if !model.stable(gains(hi)) {
                return Err(beyond());
            }
            if model.response(gains(hi), b, fb).norm() >= cut {
                break;
            }
            lo = hi;
            hi *= 1.05;
            if hi > 1e3 * wb {
                return Err(beyond());
            }
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if model.response(gains(mid), b, fb).norm() >= cut {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Ok((model, gains(hi)))
    }
}

/// The constants of one joint's actuator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointHydraulics {
    /// Displacement `D` (m³/rad): torque per load pressure.
    pub displacement: f64,
    /// Valve coefficient `k` (m³/s per unit opening per √Pa): `q = k a g(Δp)`.
    pub valve_coefficient: f64,
    /// Leakage conductance `C_l` (m³/(s Pa)).
    pub leakage: f64,
    /// Dead volume `V_0` of each chamber (m³).
    pub dead_volume: f64,
    /// Total volume `V_a + V_b` (m³), independent of the position.
    pub total_volume: f64,
    /// Joint range the vane sweeps (rad).
    pub lower: f64,
    /// Upper end of the range (rad).
    pub upper: f64,
    /// Proportional gain `K_p` at mid-stroke (unit opening per N m); the servo scales it by
    /// `4 / (V_t (1/V_a(q) + 1/V_b(q)))` with the position (module documentation).
    pub kp: f64,
    /// Integral gain `K_i` at mid-stroke (unit opening per N m s), scaled like `kp`.
    pub ki: f64,
}

/// The signals of the hydraulic actuators now, for logs and time series.
#[derive(Clone, Copy, Debug)]
pub struct HydraulicSignals<'a> {
    /// Pressure of chamber A per joint (Pa).
    pub pressure_a: &'a [f64],
    /// Pressure of chamber B per joint (Pa).
    pub pressure_b: &'a [f64],
    /// Spool position per joint (1 = fully open towards A).
    pub spool: &'a [f64],
}

/// The hydraulic actuators of all joints with their states.
#[derive(Clone, Debug)]
pub(crate) struct HydraulicServo {
    config: HydraulicConfig,
    joints: Vec<JointHydraulics>,
    /// Plant steps per servo period, and the steps since the last servo sample.
    steps_per_servo: usize,
    steps_since_servo: usize,
    servo_period: f64,
    /// Exact discretisation of the spool over one substep: `[x, ẋ](δ) = Φ [x, ẋ] + Γ u`.
    spool_phi: [[f64; 2]; 2],
    spool_gamma: [f64; 2],
    /// `√p_tr`.
    sqrt_laminar: f64,
    /// States per joint.
    spool: Vec<f64>,
    spool_rate: Vec<f64>,
    pressure_a: Vec<f64>,
    pressure_b: Vec<f64>,
    integral: Vec<f64>,
    current: Vec<f64>,
    /// At the start of the plant step: the torque rate `τ̇_0`, the oil column's stiffness `K = ∂τ̇/∂(-q̇)` and
    /// the joint speed `q̇_0`, per joint (see [`HydraulicServo::begin_step`]).
    rate_start: Vec<f64>,
    stiffness_start: Vec<f64>,
    speed_start: Vec<f64>,
    /// Energy drawn from the supply, net of what the return line takes at its pressure (J), since the reset.
    supply_energy: f64,
    /// Times a pressure was clamped to `[p_r, p_s]` since the reset.
    relief_events: u64,
    /// When `Some(u)`, the servo is off and the current is held at `u` (open-loop tests).
    #[cfg(test)]
    pub(crate) open_loop: Option<f64>,
}

/// `g(Δp)`: `sign(Δp) √|Δp|` above `p_tr`, below it `√p_tr φ(Δp / p_tr)` with `φ(s) = (5 s - s³) / 4`, the odd
/// cubic that matches the square root's value and slope at `|Δp| = p_tr` (so `g` is C¹, monotone, and linear
/// with a finite laminar conductance through 0). Returns `(g, dg/dΔp)`.
#[inline]
fn orifice(dp: f64, laminar: f64, sqrt_laminar: f64) -> (f64, f64) {
    let magnitude = dp.abs();
    if magnitude >= laminar {
        let root = magnitude.sqrt();
        (dp.signum() * root, 0.5 / root)
    } else {
        let s = dp / laminar;
        (sqrt_laminar * (5.0 * s - s * s * s) * 0.25, (5.0 - 3.0 * s * s) * 0.25 / sqrt_laminar)
    }
}

/// One joint's actuator state: spool position and rate, chamber pressures.
#[derive(Clone, Copy, Debug)]
struct JointState {
    x: f64,
    xd: f64,
    pa: f64,
    pb: f64,
}

/// `γ = 1 + 1/√2` of the ROS2 Rosenbrock method.
const ROS2_GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;

/// The chamber pressures' rates of one joint at one state, their Jacobian, and the flows to account for energy.
#[derive(Clone, Copy, Debug)]
struct ChamberRates {
    /// `ṗ_a` (Pa/s).
    pa_rate: f64,
    /// `ṗ_b` (Pa/s).
    pb_rate: f64,
    /// `∂(ṗ_a, ṗ_b) / ∂(p_a, p_b)` (1/s).
    jacobian: [[f64; 2]; 2],
    /// Flow drawn from the supply (m³/s).
    from_supply: f64,
    /// Flow returned to the tank (m³/s).
    to_return: f64,
}

impl HydraulicServo {
    /// The pressure rates of joint `i` with the spool at `x`, the chambers at `(pa, pb)` and the joint at
    /// `(q, v)` (the module documentation's orifice and chamber equations).
    #[inline]
    fn chamber_rates(&self, i: usize, x: f64, pa: f64, pb: f64, q: f64, v: f64) -> ChamberRates {
        let c = &self.config;
        let j = &self.joints[i];
        let (ps, pr, laminar, root) = (c.supply_pressure, c.return_pressure, c.laminar_pressure, self.sqrt_laminar);
        let opening = x.signum() * (x.abs() - c.spool_dead_band).max(0.0) / (1.0 - c.spool_dead_band);
        let ka = j.valve_coefficient * opening.abs();
        // Flows into A and B and their slopes in p_a, p_b; the supply flow for the energy account.
        let (qa, dqa, qb, dqb, from_supply, to_return) = if opening >= 0.0 {
            let (ga, dga) = orifice(ps - pa, laminar, root);
            let (gb, dgb) = orifice(pb - pr, laminar, root);
            (ka * ga, -ka * dga, -ka * gb, -ka * dgb, ka * ga, ka * gb)
        } else {
            let (ga, dga) = orifice(pa - pr, laminar, root);
            let (gb, dgb) = orifice(ps - pb, laminar, root);
            (-ka * ga, -ka * dga, ka * gb, -ka * dgb, ka * gb, ka * ga)
        };
        let (va, vb) = self.volumes(i, q);
        let (ca, cb) = (c.bulk_modulus / va, c.bulk_modulus / vb);
        let load_flow = j.displacement * v;
        let leak = j.leakage * (pa - pb);
        ChamberRates {
            pa_rate: ca * (qa - load_flow - leak),
            pb_rate: cb * (qb + load_flow + leak),
            jacobian: [[ca * (dqa - j.leakage), ca * j.leakage], [cb * j.leakage, cb * (dqb - j.leakage)]],
            from_supply,
            to_return,
        }
    }

    /// Sizes the actuators of `model`'s joints (see the module documentation).
    pub(crate) fn new(model: &Model, plant: &PlantConfig, config: &HydraulicConfig) -> Result<Self, SimError> {
        config.validate(plant.rate_hz)?;
        let span = config.supply_pressure - config.return_pressure;
        let nominal_edge = (0.5 * span).sqrt();
        // The gains only: the design's stated figures (a frequency sweep, a step response) are not needed here.
        let (_, (loop_gain, integral_gain)) = config.servo_gains()?;
        let mut joints = Vec::with_capacity(model.nv());
        for joint in model.joints() {
            let limits = joint.limits;
            let effort = limits.effort * plant.torque_limit_scale;
            let bad = |what: String| {
                SimError::InvalidConfig(format!("the hydraulic actuator of joint '{}' {what}", joint.name))
            };
            if !(effort.is_finite() && effort > 0.0) {
                return Err(bad(format!(
                    "is sized from its effort limit, which is {effort} N m (URDF effort x torque_limit_scale)"
                )));
            }
            if !(limits.velocity.is_finite() && limits.velocity > 0.0) {
                return Err(bad(format!("sizes its valve from the velocity limit, which is {}", limits.velocity)));
            }
            if !(limits.lower.is_finite() && limits.upper.is_finite() && limits.upper > limits.lower) {
                return Err(bad(format!("needs a finite joint range, got [{}, {}]", limits.lower, limits.upper)));
            }
            let displacement = config.stall_torque_margin * effort / span;
            let rated_flow = config.flow_margin * displacement * limits.velocity;
            let valve_coefficient = rated_flow / nominal_edge;
            let leakage = config.leakage_fraction * rated_flow / span;
            let swept = displacement * (limits.upper - limits.lower);
            let dead_volume = config.dead_volume_fraction * swept;
            let total_volume = 2.0 * dead_volume + swept;
            let flow_gain = valve_coefficient * nominal_edge;
            // The oil column's gain at mid-stroke, K_h = 4 β D K_q / V_t; the servo scales it with the position.
            let oil_gain = 4.0 * config.bulk_modulus * displacement * flow_gain / total_volume;
            joints.push(JointHydraulics {
                displacement,
                valve_coefficient,
                leakage,
                dead_volume,
                total_volume,
                lower: limits.lower,
                upper: limits.upper,
                kp: loop_gain / oil_gain,
                ki: integral_gain / oil_gain,
            });
        }
        let steps_per_servo = (plant.rate_hz / config.servo_rate_hz).round() as usize;
        let h = 1.0 / plant.rate_hz;
        let (spool_phi, spool_gamma) = spool_discretisation(config, h / config.substeps as f64);
        let n = joints.len();
        Ok(HydraulicServo {
            config: config.clone(),
            joints,
            steps_per_servo,
            steps_since_servo: 0,
            servo_period: 1.0 / config.servo_rate_hz,
            spool_phi,
            spool_gamma,
            sqrt_laminar: config.laminar_pressure.sqrt(),
            spool: vec![0.0; n],
            spool_rate: vec![0.0; n],
            pressure_a: vec![0.0; n],
            pressure_b: vec![0.0; n],
            integral: vec![0.0; n],
            current: vec![0.0; n],
            rate_start: vec![0.0; n],
            stiffness_start: vec![0.0; n],
            speed_start: vec![0.0; n],
            supply_energy: 0.0,
            relief_events: 0,
            #[cfg(test)]
            open_loop: None,
        })
    }

    /// The sized constants of every joint.
    pub(crate) fn joints(&self) -> &[JointHydraulics] {
        &self.joints
    }

    /// The signals now.
    pub(crate) fn signals(&self) -> HydraulicSignals<'_> {
        HydraulicSignals { pressure_a: &self.pressure_a, pressure_b: &self.pressure_b, spool: &self.spool }
    }

    /// Energy drawn from the supply since the reset, net of the return line's (J).
    pub(crate) fn supply_energy(&self) -> f64 {
        self.supply_energy
    }

    /// How often the relief or anti-cavitation valves acted since the reset.
    pub(crate) fn relief_events(&self) -> u64 {
        self.relief_events
    }

    /// The energy stored in the compressed oil at joint positions `q` (J): `Σ V (p - p_r)² / (2 β)`.
    pub(crate) fn stored_energy(&self, q: &[f64]) -> f64 {
        let c = &self.config;
        (0..self.joints.len())
            .map(|i| {
                let (va, vb) = self.volumes(i, q[i]);
                let (pa, pb) = (self.pressure_a[i] - c.return_pressure, self.pressure_b[i] - c.return_pressure);
                (va * pa * pa + vb * pb * pb) / (2.0 * c.bulk_modulus)
            })
            .sum()
    }

    /// The chamber volumes of joint `i` at position `q` (m³), never below a tenth of the dead volume (beyond the
    /// joint limits the limit spring acts, not the vane's end stop).
    #[inline]
    fn volumes(&self, i: usize, q: f64) -> (f64, f64) {
        let j = &self.joints[i];
        let floor = 0.1 * j.dead_volume;
        ((j.dead_volume + j.displacement * (q - j.lower)).max(floor), (j.dead_volume + j.displacement * (j.upper - q)).max(floor))
    }

    /// The steady state delivering `tau` at the joint speed `v`: load pressure `τ / D` split symmetrically about
    /// the mean of supply and return, the spool open just enough to pass the leakage and the load flow `D v`,
    /// the integrator holding the part of that opening that the velocity compensation and the proportional
    /// term (`K_p (b - 1) τ` at a zero error) do not give.
    pub(crate) fn reset(&mut self, q: &[f64], v: &[f64], tau: &mut [f64]) {
        let c = &self.config;
        let mean = 0.5 * (c.supply_pressure + c.return_pressure);
        for i in 0..self.joints.len() {
            let j = self.joints[i];
            let load = (tau[i] / j.displacement).clamp(c.return_pressure - c.supply_pressure, c.supply_pressure - c.return_pressure);
            let (pa, pb) = (mean + 0.5 * load, mean - 0.5 * load);
            self.pressure_a[i] = pa;
            self.pressure_b[i] = pb;
            // Into A from supply and out of B to return when positive: the leakage A -> B and the load flow.
            let flow = j.leakage * (pa - pb) + j.displacement * v[i];
            let edge = self.edge(pa, pb, flow);
            let opening = if edge > 0.0 { (flow / (j.valve_coefficient * edge)).clamp(-1.0, 1.0) } else { 0.0 };
            let x = opening.signum() * (opening.abs() * (1.0 - c.spool_dead_band) + c.spool_dead_band);
            let x = if opening == 0.0 { 0.0 } else { x };
            self.spool[i] = x;
            self.spool_rate[i] = 0.0;
            tau[i] = j.displacement * (pa - pb);
            let proportional = self.schedule(i, q[i]) * j.kp * (c.setpoint_weight - 1.0) * tau[i];
            self.integral[i] = (x - self.compensation(i, v[i]) - proportional).clamp(-c.current_limit, c.current_limit);
            self.current[i] = x;
        }
        self.steps_since_servo = 0;
        self.supply_energy = 0.0;
        self.relief_events = 0;
    }

    /// The mean `g(Δp)` of the two metering edges that pass a flow of the sign of `flow` into A (supply -> A and
    /// B -> return when it is positive, A -> return and supply -> B otherwise).
    fn edge(&self, pa: f64, pb: f64, flow: f64) -> f64 {
        let c = &self.config;
        let g = |dp: f64| orifice(dp, c.laminar_pressure, self.sqrt_laminar).0;
        if flow >= 0.0 {
            0.5 * (g(c.supply_pressure - pa) + g(pb - c.return_pressure))
        } else {
            0.5 * (g(pa - c.return_pressure) + g(c.supply_pressure - pb))
        }
    }

    /// The servo's gain schedule of joint `i` at the position `q`: `K_h(mid-stroke) / K_h(q) = 4 / (V_t (1/V_a +
    /// 1/V_b))`, which keeps the loop gain `K_p K_h` at its design value.
    fn schedule(&self, i: usize, q: f64) -> f64 {
        let (va, vb) = self.volumes(i, q);
        4.0 / (self.joints[i].total_volume * (1.0 / va + 1.0 / vb))
    }

    /// The load-velocity compensation of joint `i` at the speed `v`: the opening `k_v D v / K_q(p)` that passes
    /// `k_v` times the load flow `D v` at the present edge drops.
    fn compensation(&self, i: usize, v: f64) -> f64 {
        let j = &self.joints[i];
        let load_flow = j.displacement * v;
        let edge = self.edge(self.pressure_a[i], self.pressure_b[i], load_flow);
        self.config.velocity_compensation * load_flow / (j.valve_coefficient * edge.max(self.sqrt_laminar))
    }

    /// The servo's valve current for joint `i` from the torque command `command`, the measured load torque and
    /// the joint position `q` and speed `v`, and its integrator's new value (the servo samples once per servo
    /// period and holds the current in between).
    fn servo_law(&self, i: usize, command: f64, q: f64, v: f64) -> (f64, f64) {
        let c = &self.config;
        let j = self.joints[i];
        let (pa, pb) = (self.pressure_a[i], self.pressure_b[i]);
        let measured = j.displacement * (pa - pb);
        let error = command - measured;
        let limit = c.current_limit;
        let compensation = self.compensation(i, v);
        // The gains scheduled on the oil column's gain at q: K_h(q) / K_h(mid-stroke) = V_t (1/V_a + 1/V_b) / 4.
        let schedule = self.schedule(i, q);
        // The two-degree-of-freedom PI, the integrator clamped to the current range (anti-windup).
        let integral = (self.integral[i] + schedule * j.ki * error * self.servo_period).clamp(-limit, limit);
        let proportional = schedule * j.kp * (c.setpoint_weight * command - measured);
        ((proportional + integral + compensation).clamp(-limit, limit), integral)
    }

    /// The valve current joint `i` holds over the step that starts now: a new servo sample if one is due.
    fn current_for_step(&self, i: usize, command: f64, q: f64, v: f64) -> f64 {
        #[cfg(test)]
        if let Some(u) = self.open_loop {
            return u;
        }
        if self.steps_since_servo == 0 {
            self.servo_law(i, command, q, v).0
        } else {
            self.current[i]
        }
    }

    /// At the start of a plant step of size `h` at the joint state `(q, v)` under the held `command`: a trial
    /// of the actuator's own integration over the step with the joint moving on at `q̇_0` gives the mean torque
    /// `τ̄` over the step, and the oil column's stiffness is `K = D² β (1/V_a + 1/V_b)` (the load flow `D q̇`
    /// enters `τ̇` as `-K q̇`); [`HydraulicServo::stage_rate`] turns both into the torque inside the step.
    /// Nothing is advanced.
    pub(crate) fn begin_step(&mut self, h: f64, command: &[f64], q: &[f64], v: &[f64]) {
        for i in 0..self.joints.len() {
            let u = self.current_for_step(i, command[i], q[i], v[i]);
            let now = self.state(i);
            let (_, _, _, mean) = self.integrate(i, u, now, h, (q[i], v[i]), (q[i] + h * v[i], v[i]));
            let d = self.joints[i].displacement;
            let (va, vb) = self.volumes(i, q[i]);
            // The ramp τ_0 + ρ s with the trial's mean torque over the step: the same impulse ∫ τ dt.
            self.rate_start[i] = 2.0 * (mean - d * (now.pa - now.pb)) / h;
            self.stiffness_start[i] = d * d * self.config.bulk_modulus * (1.0 / va + 1.0 / vb);
            self.speed_start[i] = v[i];
        }
    }

    /// The predicted torque rate of joint `i` in a stage of the rigid-body integrator where the joint moves at
    /// `v`: `τ̇ ≈ 2 (τ̄ - τ_0) / h - K (q̇ - q̇_0)`, a ramp with the trial's impulse `∫ τ dt = τ̄ h` plus the oil
    /// spring acting on the joint's departure from the trial's motion. RK4 integrates it with the arm, so the
    /// torque the joint receives follows the actuator and the joint's motion inside the step; after the step
    /// the actuator's own integration over the actual motion ([`HydraulicServo::advance`]) replaces it.
    #[inline]
    pub(crate) fn stage_rate(&self, i: usize, v: f64) -> f64 {
        self.rate_start[i] - self.stiffness_start[i] * (v - self.speed_start[i])
    }

    /// Advances every joint's actuator over one plant step `h` of the joint from `(q0, v0)` to `(q1, v1)` under
    /// the held torque `command`; writes the delivered torque into `tau`.
    pub(crate) fn advance(&mut self, h: f64, command: &[f64], (q0, v0): (&[f64], &[f64]), (q1, v1): (&[f64], &[f64]), tau: &mut [f64]) {
        if self.steps_since_servo == 0 {
            for i in 0..self.joints.len() {
                // The same current `begin_step` predicted with; the integrator is committed here.
                let current = self.current_for_step(i, command[i], q0[i], v0[i]);
                self.integral[i] = self.servo_law(i, command[i], q0[i], v0[i]).1;
                self.current[i] = current;
            }
        }
        self.steps_since_servo = (self.steps_since_servo + 1) % self.steps_per_servo;
        for i in 0..self.joints.len() {
            let (end, relief, energy, _) = self.integrate(i, self.current[i], self.state(i), h, (q0[i], v0[i]), (q1[i], v1[i]));
            self.spool[i] = end.x;
            self.spool_rate[i] = end.xd;
            self.pressure_a[i] = end.pa;
            self.pressure_b[i] = end.pb;
            self.relief_events += relief;
            self.supply_energy += energy;
            tau[i] = self.joints[i].displacement * (end.pa - end.pb);
        }
    }

    /// Joint `i`'s actuator state now.
    fn state(&self, i: usize) -> JointState {
        JointState { x: self.spool[i], xd: self.spool_rate[i], pa: self.pressure_a[i], pb: self.pressure_b[i] }
    }

    /// Joint `i`'s actuator state after a plant step `h` from `now` under the held current `u`, the joint moving
    /// from `(q0, v0)` to `(q1, v1)` linearly in time; with the number of relief clamps and the energy drawn from
    /// the supply over the step (J).
    fn integrate(&self, i: usize, u: f64, now: JointState, h: f64, (q0, v0): (f64, f64), (q1, v1): (f64, f64)) -> (JointState, u64, f64, f64) {
        let m = self.config.substeps;
        let delta = h / m as f64;
        let (ps, pr) = (self.config.supply_pressure, self.config.return_pressure);
        let (phi, gamma) = (self.spool_phi, self.spool_gamma);
        let JointState { mut x, mut xd, mut pa, mut pb } = now;
        let (mut relief, mut supply_power_sum, mut load_sum) = (0, 0.0, 0.0);
        // Joint position and speed at the fraction f of the step.
        let at = |f: f64| (q0 + f * (q1 - q0), v0 + f * (v1 - v0));
        for s in 0..m {
            let (start, end) = (at(s as f64 / m as f64), at((s + 1) as f64 / m as f64));
            // Spool: exact for the held current, then the mechanical stop.
            let x_start = x;
            let (xn, xdn) = (phi[0][0] * x + phi[0][1] * xd + gamma[0] * u, phi[1][0] * x + phi[1][1] * xd + gamma[1] * u);
            x = xn.clamp(-1.0, 1.0);
            xd = if x != xn { 0.0 } else { xdn };
            // Pressures: ROS2, the L-stable two-stage Rosenbrock method of order 2 for any Jacobian (Verwer, Spee,
            // Blom and Hundsdorfer, SIAM J. Sci. Comput. 20, 1999), with γ = 1 + 1/√2 and the exact Jacobian
            // W = I - γ δ J at the substep's start:
            //   W k₁ = f(t, p),  W k₂ = f(t + δ, p + δ k₁) - 2 k₁,  p ← p + δ (3 k₁ + k₂) / 2.
            let r1 = self.chamber_rates(i, x_start, pa, pb, start.0, start.1);
            let [[jaa, jab], [jba, jbb]] = r1.jacobian;
            let gd = ROS2_GAMMA * delta;
            let (m11, m12, m21, m22) = (1.0 - gd * jaa, -gd * jab, -gd * jba, 1.0 - gd * jbb);
            let det = m11 * m22 - m12 * m21;
            let solve = |fa: f64, fb: f64| ((m22 * fa - m12 * fb) / det, (m11 * fb - m21 * fa) / det);
            let (k1a, k1b) = solve(r1.pa_rate, r1.pb_rate);
            let r2 = self.chamber_rates(i, x, pa + delta * k1a, pb + delta * k1b, end.0, end.1);
            let (k2a, k2b) = solve(r2.pa_rate - 2.0 * k1a, r2.pb_rate - 2.0 * k1b);
            let (na, nb) = (pa + 0.5 * delta * (3.0 * k1a + k2a), pb + 0.5 * delta * (3.0 * k1b + k2b));
            let load_start = pa - pb;
            pa = na.clamp(pr, ps);
            pb = nb.clamp(pr, ps);
            relief += u64::from(pa != na) + u64::from(pb != nb);
            // Supply power by the trapezoid over the substep.
            supply_power_sum += 0.5 * (ps * (r1.from_supply + r2.from_supply) - pr * (r1.to_return + r2.to_return));
            load_sum += 0.5 * (load_start + pa - pb);
        }
        let mean_torque = self.joints[i].displacement * load_sum / m as f64;
        (JointState { x, xd, pa, pb }, relief, supply_power_sum * delta, mean_torque)
    }
}

/// `Φ = e^{A δ}`, `Γ = ∫₀^δ e^{A s} ds B` of the spool `ẍ = ω² (u - x) - 2 ζ ω ẋ`, from the exponential of the
/// augmented matrix `[[A, B], [0, 0]] δ`.
fn spool_discretisation(config: &HydraulicConfig, delta: f64) -> ([[f64; 2]; 2], [f64; 2]) {
    let w = 2.0 * std::f64::consts::PI * config.spool_frequency_hz;
    let z = config.spool_damping;
    let augmented = Matrix3::new(0.0, 1.0, 0.0, -w * w, -2.0 * z * w, w * w, 0.0, 0.0, 0.0) * delta;
    let e = augmented.exp();
    ([[e[(0, 0)], e[(0, 1)]], [e[(1, 0)], e[(1, 1)]]], [e[(0, 2)], e[(1, 2)]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::ActuatorConfig;
    use crate::plant::{JointLimitMode, NativePlant, Plant};

    /// One revolute joint about the vertical (no gravity torque), inertia `izz` (kg m²) about it.
    fn one_joint(izz: f64, range: f64) -> Model {
        Model::from_urdf_str(&format!(
            r#"<robot name="one"><link name="base"/>
            <link name="arm"><inertial><origin xyz="0 0 0"/><mass value="1"/>
              <inertia ixx="{izz}" iyy="{izz}" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial></link>
            <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
              <limit lower="-{range}" upper="{range}" effort="50" velocity="3"/></joint></robot>"#
        ))
        .unwrap()
    }

    fn plant_config(hydraulic: HydraulicConfig) -> PlantConfig {
        PlantConfig {
            actuator: ActuatorConfig::Hydraulic(hydraulic),
            valve_time_constant: 0.0,
            friction_scale: 0.0,
            joint_limits: JointLimitMode::Off,
            ..PlantConfig::default()
        }
    }

    fn servo_of(plant: &mut NativePlant) -> &mut HydraulicServo {
        match &mut plant.actuator {
            crate::actuator::Actuator::Hydraulic(h) => h.as_mut(),
            _ => unreachable!("a hydraulic plant"),
        }
    }

    #[test]
    fn the_orifice_flow_is_continuous_and_smooth_through_zero_and_the_laminar_edge() {
        let (laminar, root) = (2e5, 2e5f64.sqrt());
        let g = |dp: f64| orifice(dp, laminar, root);
        // Odd, 0 at 0, finite slope there (no singular derivative at Δp = 0).
        assert_eq!(g(0.0).0, 0.0);
        for dp in [1e-9, 1.0, 1e3, 1e5, 1.9e5, 3e5, 1e7] {
            assert_eq!(g(-dp).0, -g(dp).0);
            assert!(g(dp).1 > 0.0 && g(dp).1.is_finite());
        }
        let eps = 1e-3;
        assert!((g(eps).0 - g(-eps).0).abs() < 1e-5, "continuous at 0");
        // Value and slope match across the laminar edge.
        let (below, above) = (g(laminar * (1.0 - 1e-12)), g(laminar * (1.0 + 1e-12)));
        assert!((below.0 - above.0).abs() < 1e-6 * above.0, "{below:?} {above:?}");
        assert!((below.1 - above.1).abs() < 1e-6 * above.1, "{below:?} {above:?}");
        // The turbulent law far from the edge.
        assert!((g(1e7).0 - 1e7f64.sqrt()).abs() < 1e-9);
        // Monotone everywhere (finite differences).
        let mut last = g(-2e6).0;
        for k in -1999..=2000 {
            let now = g(k as f64 * 1e3).0;
            assert!(now > last);
            last = now;
        }
    }

    #[test]
    fn the_linearised_natural_frequency_is_the_textbook_one() {
        // Centred spool (current held at 0), equal pressures at rest, a small initial load pressure: the
        // joint and the oil column oscillate at ω_h = √(4 β D² / (V_t J)).
        for (izz, beta) in [(0.05, 689e6), (0.5, 689e6), (0.05, 1.6e9)] {
            let config = HydraulicConfig { bulk_modulus: beta, leakage_fraction: 0.0, ..HydraulicConfig::default() };
            let mut plant = NativePlant::new(one_joint(izz, 1.0), plant_config(config.clone())).unwrap();
            plant.reset(&[0.0], &[0.0], &[0.5]).unwrap();
            servo_of(&mut plant).open_loop = Some(0.0);
            let j = servo_of(&mut plant).joints()[0];
            let omega = (4.0 * beta * j.displacement * j.displacement / (j.total_volume * izz)).sqrt();
            // Zero crossings of the delivered torque over about 10 periods.
            let h = plant.step_size();
            let periods = 10.0 * 2.0 * std::f64::consts::PI / omega;
            let (mut crossings, mut last) = (Vec::new(), plant.applied_torque()[0]);
            for k in 1..=(periods / h).ceil() as usize {
                plant.advance(&[0.0], h).unwrap();
                let now = plant.applied_torque()[0];
                if last > 0.0 && now <= 0.0 {
                    crossings.push((k as f64 - now / (now - last)) * h);
                }
                last = now;
            }
            assert!(crossings.len() >= 8, "{} crossings", crossings.len());
            let measured = 2.0 * std::f64::consts::PI * (crossings.len() - 1) as f64 / (crossings[crossings.len() - 1] - crossings[0]);
            assert!((measured / omega - 1.0).abs() < 0.05, "J = {izz}, β = {beta}: ω {measured} vs ω_h {omega}");
        }
    }

    #[test]
    fn pressures_stay_between_return_and_supply_and_nothing_is_nan() {
        let config = HydraulicConfig::default();
        let (ps, pr) = (config.supply_pressure, config.return_pressure);
        // A blocked joint (a huge inertia) under saturating commands of alternating sign: the valve alone keeps
        // the pressures in range, the relief valves never act.
        let mut blocked = NativePlant::new(one_joint(1e6, 1.0), plant_config(config.clone())).unwrap();
        blocked.reset(&[0.0], &[0.0], &[0.0]).unwrap();
        for k in 0..200 {
            let command = if (k / 20) % 2 == 0 { 1e6 } else { -1e6 };
            blocked.advance(&[command], 0.002).unwrap();
            let s = blocked.hydraulic().unwrap();
            assert!((pr..=ps).contains(&s.pressure_a[0]) && (pr..=ps).contains(&s.pressure_b[0]), "{s:?}");
        }
        assert_eq!(blocked.hydraulic_relief_events(), Some(0));
        // Moving joints: every valve current and every speed up to the limit, open loop; and saturating
        // closed-loop commands that reverse a fast joint.
        for u in [-1.0, -0.5, -1e-3, 0.0, 1e-3, 0.5, 1.0] {
            for v in [-3.0, -1.0, 0.0, 1.0, 3.0] {
                let mut plant = NativePlant::new(one_joint(0.05, 1.0), plant_config(config.clone())).unwrap();
                plant.reset(&[0.0], &[v], &[0.0]).unwrap();
                servo_of(&mut plant).open_loop = Some(u);
                for _ in 0..100 {
                    plant.advance(&[0.0], 0.002).unwrap();
                    let s = plant.hydraulic().unwrap();
                    let (pa, pb) = (s.pressure_a[0], s.pressure_b[0]);
                    assert!(pa.is_finite() && pb.is_finite() && plant.q()[0].is_finite() && plant.v()[0].is_finite());
                    assert!((pr..=ps).contains(&pa) && (pr..=ps).contains(&pb), "u {u} v {v}: {pa} {pb}");
                }
            }
        }
    }

    #[test]
    fn the_supply_delivers_at_least_the_mechanical_work() {
        // The default arm under gravity compensation plus a 2 N m bias (so that the arm does net work: 8.4 J
        // measured, 0.17 J without it) and large, fast torque swings for 2 s.
        let robot = crate::Robot::default_arm();
        let config = PlantConfig { friction_scale: 0.0, ..plant_config(HydraulicConfig::default()) };
        let mut plant = NativePlant::new(robot.model.clone(), config).unwrap();
        let mut data = taskspace_dynamics::Data::new(&robot.model);
        let hold = taskspace_dynamics::gravity(&robot.model, &mut data, &robot.rest).unwrap().as_slice().to_vec();
        plant.reset(&robot.rest, &[0.0; 7], &hold).unwrap();
        let stored0 = plant.hydraulic_stored_energy().unwrap();
        let h = plant.step_size();
        let (mut work, mut command) = (0.0, vec![0.0; 7]);
        for k in 0..4000 {
            let t = k as f64 * h;
            let g = taskspace_dynamics::gravity(&robot.model, &mut data, plant.q()).unwrap();
            for i in 0..7 {
                command[i] = g[i] + 2.0 + 8.0 * (2.0 * std::f64::consts::PI * (1.0 + i as f64) * t).sin();
            }
            let (q0, tau) = (plant.q().to_vec(), plant.applied_torque().to_vec());
            plant.advance(&command, h).unwrap();
            work += (0..7).map(|i| tau[i] * (plant.q()[i] - q0[i])).sum::<f64>();
        }
        let supplied = plant.hydraulic_supply_energy().unwrap();
        let stored = plant.hydraulic_stored_energy().unwrap() - stored0;
        assert!(work.abs() > 1.0, "the run does work: {work} J");
        assert!(supplied >= work + stored, "supplied {supplied} J, mechanical work {work} J, stored {stored} J");
    }

    #[test]
    fn bad_parameters_are_clear_errors() {
        let model = one_joint(0.05, 1.0);
        let expect = |config: PlantConfig, needle: &str| {
            let err = NativePlant::new(model.clone(), config).err().expect("an error").to_string();
            assert!(err.contains(needle), "'{err}' does not name '{needle}'");
        };
        let h = HydraulicConfig::default;
        expect(plant_config(HydraulicConfig { bulk_modulus: 0.0, ..h() }), "plant.actuator.bulk_modulus");
        expect(plant_config(HydraulicConfig { bulk_modulus: f64::NAN, ..h() }), "plant.actuator.bulk_modulus");
        expect(plant_config(HydraulicConfig { stall_torque_margin: -1.0, ..h() }), "plant.actuator.stall_torque_margin");
        expect(plant_config(HydraulicConfig { supply_pressure: 1e5, return_pressure: 2e5, ..h() }), "must be above return_pressure");
        expect(plant_config(HydraulicConfig { servo_rate_hz: 3000.0, ..h() }), "plant.actuator.servo_rate_hz 3000 Hz must divide the plant rate 2000 Hz");
        expect(plant_config(HydraulicConfig { servo_rate_hz: 4000.0, ..h() }), "must divide the plant rate");
        expect(plant_config(HydraulicConfig { substeps: 0, ..h() }), "plant.actuator.substeps");
        expect(plant_config(HydraulicConfig { torque_bandwidth_hz: 500.0, ..h() }), "torque_bandwidth_hz 500 Hz is beyond what the 100 Hz spool");
        expect(plant_config(HydraulicConfig { setpoint_weight: 1.5, ..h() }), "plant.actuator.setpoint_weight");
        expect(plant_config(HydraulicConfig { integral_ratio: 0.0, setpoint_weight: 0.5, ..h() }), "setpoint_weight must be 1 with a P servo");
        expect(plant_config(HydraulicConfig { spool_dead_band: 0.5, ..h() }), "plant.actuator.spool_dead_band");
        expect(PlantConfig { valve_time_constant: 0.005, ..plant_config(h()) }, "valve_time_constant must be 0");
        expect(PlantConfig { torque_limit_scale: f64::INFINITY, ..plant_config(h()) }, "joint 'j' is sized from its effort limit");
        // A misspelt field is refused by name.
        let json = r#"{"kind": "hydraulic", "bulk_modulu": 1e9}"#;
        let err = serde_json::from_str::<ActuatorConfig>(json).unwrap_err().to_string();
        assert!(err.contains("bulk_modulu"), "{err}");
        let ok: ActuatorConfig = serde_json::from_str(r#"{"kind": "hydraulic", "bulk_modulus": 1e9}"#).unwrap();
        assert_eq!(ok, ActuatorConfig::Hydraulic(HydraulicConfig { bulk_modulus: 1e9, ..h() }));
    }

    #[test]
    fn the_servo_design_places_the_bandwidth_with_the_spool_and_states_the_overshoot() {
        // The default P servo: 30 Hz with 0.64 of the first-order rule's loop gain, no overshoot, no peaking.
        // A PI with its zero at 0.05 f_b: 6.7 % overshoot, 7 % peaking; at 0.1 f_b: 12 % and 14 %.
        let d = HydraulicConfig::default().servo_design().unwrap();
        let wb = 2.0 * std::f64::consts::PI * 30.0;
        assert!((d.bandwidth_hz - 30.0).abs() < 0.03 && (0.63..0.65).contains(&(d.loop_gain / wb)), "{d:?}");
        assert!(d.integral_gain == 0.0 && d.overshoot < 1e-3 && d.peak_magnitude < 1.0 + 1e-6, "{d:?}");
        let low = HydraulicConfig { integral_ratio: 0.05, ..HydraulicConfig::default() }.servo_design().unwrap();
        assert!((low.integral_gain / (0.05 * wb * low.loop_gain) - 1.0).abs() < 1e-12, "{low:?}");
        assert!((low.overshoot - 0.067).abs() < 0.003 && (low.peak_magnitude - 1.069).abs() < 0.003, "{low:?}");
        let pi = HydraulicConfig { integral_ratio: 0.1, setpoint_weight: 1.0, ..HydraulicConfig::default() };
        let pi = pi.servo_design().unwrap();
        assert!((pi.bandwidth_hz - 30.0).abs() < 0.03 && (pi.overshoot - 0.124).abs() < 0.005, "{pi:?}");
        assert!((pi.peak_magnitude - 1.138).abs() < 0.005, "{pi:?}");
        // The old rule's gains (g = 2π f_b, the zero at 0.2 f_b, b = 1) in the same model: above 60 Hz and 24 %
        // overshoot, as the bench measured them (64-69 Hz, 21-24 %).
        let old = BlockedLoop::new(&HydraulicConfig::default());
        let gains = (wb, 0.2 * wb * wb);
        assert!(old.response(gains, 1.0, 60.0).norm() > std::f64::consts::FRAC_1_SQRT_2 && old.stable(gains));
        assert!((old.overshoot(gains, 1.0, 1.0) - 0.24).abs() < 0.01);
        // Other design bandwidths are reached too (the same for a PI); a setpoint weight of 0.5 with the zero at 0.3 f_b reaches
        // 30 Hz only on the spool's resonance, and 20 Hz not at all (its command response tends to 0.56 at f_b).
        for fb in [5.0, 10.0, 20.0, 45.0] {
            let d = HydraulicConfig { torque_bandwidth_hz: fb, ..HydraulicConfig::default() }.servo_design().unwrap();
            assert!((d.bandwidth_hz / fb - 1.0).abs() < 1e-3, "{fb} Hz: {d:?}");
        }
        for fb in [5.0, 20.0] {
            let d = HydraulicConfig { torque_bandwidth_hz: fb, integral_ratio: 0.1, ..HydraulicConfig::default() }.servo_design().unwrap();
            assert!((d.bandwidth_hz / fb - 1.0).abs() < 1e-3, "{fb} Hz: {d:?}");
        }
        let weighted = |fb| HydraulicConfig { torque_bandwidth_hz: fb, integral_ratio: 0.3, setpoint_weight: 0.5, ..HydraulicConfig::default() };
        assert!(weighted(30.0).servo_design().is_ok());
        let err = weighted(20.0).servo_design().unwrap_err().to_string();
        assert!(err.contains("torque_bandwidth_hz 20 Hz is beyond") && err.contains("setpoint_weight 0.5"), "{err}");
    }

    #[test]
    fn runs_are_deterministic() {
        let run = || {
            let mut plant = NativePlant::new(one_joint(0.05, 1.0), plant_config(HydraulicConfig::default())).unwrap();
            plant.reset(&[0.0], &[0.0], &[0.0]).unwrap();
            for k in 0..500 {
                plant.advance(&[10.0 * (k as f64 * 0.05).sin()], 0.002).unwrap();
            }
            (plant.q()[0], plant.applied_torque()[0], plant.hydraulic_supply_energy())
        };
        assert_eq!(run(), run());
    }
}
