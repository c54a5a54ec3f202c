//! Characterisation of one joint's actuator, as a lab measures it on the test bench: the torque step response
//! and the closed-loop torque frequency response `τ / τ_cmd` by a chirp, with the joint blocked, moving against
//! a load inertia (by default the arm's own inertia about the joint at the posture, `M(q)_ii`, the other
//! joints locked), or driven through its range at a constant speed by the rest of the machine.
//!
//! Any actuator of [`crate::actuator`] can be measured (the first-order valve of 5 ms shows its 32 Hz). The
//! joint's load is integrated with the plant's step `h` by semi-implicit Euler on the step's mean torque,
//! `v += h (τ_0 + ρ h / 2) / J`, `q += h v`, with `ρ` the torque rate the actuator predicts over the step as
//! in the native plant's RK4 stages (no gravity or friction: the bench isolates the actuator), and the
//! actuator advances over each step's joint motion exactly as inside the plants.
//!
//! Frequency response: a logarithmic chirp `τ_cmd = τ_0 + A cos φ(t)`, `φ̇ = 2π f_0 (f_1 / f_0)^{t / T}` (the
//! cosine, whose integral has no mean, so a free inertia does not drift away), and
//! at each analysis frequency the ratio of the discrete Fourier transforms of the delivered and the commanded
//! torque deviations (the empirical transfer function estimate). The bandwidth is the first frequency at which
//! the magnitude falls below `1/√2` (-3 dB), interpolated in log frequency. A free inertia starts at the middle
//! of the joint's range, a weak PD of the bench (at a fifth of the chirp's start, part of the measured command)
//! keeps it centred against the drift of a lagging torque, and the chirp starts no lower than the frequency at
//! which `A` swings it over an eighth of the range (`f_0 ≥ √(A / (J r / 8)) / 2π`).

use serde::{Deserialize, Serialize};
use taskspace_dynamics::{crba, Data, Model};

use crate::actuator::{whole_steps, Actuator};
use crate::error::SimError;
use crate::plant::PlantConfig;

/// What the measured joint drives.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Load {
    /// The joint cannot move (`q̇ = 0`); `{"kind": "blocked"}` (a struct variant without fields, so that a
    /// misspelt field next to the kind is refused).
    Blocked {},
    /// A free inertia (kg m²); `None` takes the arm's `M(q)_ii` at the posture.
    Inertia {
        /// The inertia, or `None` for the arm's.
        inertia: Option<f64>,
    },
    /// The joint is moved at a constant `speed` (rad/s) from the end of its range, whatever the torque.
    Driven {
        /// Joint speed (rad/s).
        speed: f64,
    },
}

/// The bench's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BenchConfig {
    /// Torque bias `τ_0` as a fraction of the joint's effort limit, default 0.
    pub bias: f64,
    /// Step and chirp amplitude `A` as a fraction of the effort limit, default 0.1.
    pub amplitude: f64,
    /// Chirp start frequency `f_0` (Hz), default 2.
    pub start_hz: f64,
    /// Chirp end frequency `f_1` (Hz), default 200 (at most a quarter of the plant rate).
    pub end_hz: f64,
    /// Chirp duration `T` (s), default 2 (shortened for a driven joint to the time it takes to cross 90 % of
    /// its range).
    pub duration: f64,
    /// Analysis frequencies, log-spaced over `[f_0, f_1]`, default 40.
    pub frequencies: usize,
    /// Length of the recorded step response (s), default 0.1.
    pub step_duration: f64,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig { bias: 0.0, amplitude: 0.1, start_hz: 2.0, end_hz: 200.0, duration: 2.0, frequencies: 40, step_duration: 0.1 }
    }
}

/// What the bench measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Characterisation {
    /// The joint's name.
    pub joint: String,
    /// The load inertia used (kg m²; 0 blocked or driven).
    pub inertia: f64,
    /// Step response: time (s) and delivered torque (N m) after a step of `A` at t = 0 (empty for a free
    /// inertia).
    pub step_t: Vec<f64>,
    /// Delivered torque of the step response (N m).
    pub step_torque: Vec<f64>,
    /// Time from 10 % to 90 % of the step (s), `None` if it never gets there.
    pub rise_time: Option<f64>,
    /// Largest overshoot beyond the step, as a fraction of it.
    pub overshoot: f64,
    /// Analysis frequencies (Hz), from the chirp's start (raised for a free inertia, see the module
    /// documentation) to its end.
    pub frequency_hz: Vec<f64>,
    /// `|τ / τ_cmd|` at each frequency.
    pub magnitude: Vec<f64>,
    /// Phase of `τ / τ_cmd` (degrees, unwrapped, 0 at the first frequency's branch).
    pub phase_deg: Vec<f64>,
    /// -3 dB bandwidth (Hz): where the magnitude first falls through `1/√2`; `None` if it does not within the
    /// analysed band (above it up to `f_1`, or already below at the first frequency).
    pub bandwidth_hz: Option<f64>,
}

/// Measures `joint` of `model` at the posture `q` with the actuators of `plant` (see the module documentation).
pub fn characterise(model: &Model, plant: &PlantConfig, q: &[f64], joint: usize, load: Load, bench: &BenchConfig) -> Result<Characterisation, SimError> {
    plant.validate()?;
    let n = model.nv();
    crate::error::check_input("posture", q, n)?;
    if joint >= n {
        return Err(SimError::InvalidConfig(format!("joint index {joint} is out of range: the model has {n} joints")));
    }
    let h = 1.0 / plant.rate_hz;
    let bad = |what: &str| SimError::InvalidConfig(format!("bench {what}"));
    if !(bench.amplitude > 0.0 && bench.amplitude.is_finite() && bench.bias.is_finite()) {
        return Err(bad("amplitude must be > 0 and bias finite"));
    }
    if !(bench.start_hz > 0.0 && bench.end_hz > bench.start_hz && bench.end_hz <= 0.25 * plant.rate_hz) {
        return Err(bad(&format!("chirp needs 0 < start_hz < end_hz <= rate / 4 = {} Hz", 0.25 * plant.rate_hz)));
    }
    if !(bench.duration > 0.0 && bench.step_duration > 0.0 && bench.frequencies >= 2) {
        return Err(bad("duration and step_duration must be > 0 and frequencies >= 2"));
    }
    let j = &model.joints()[joint];
    let effort = j.limits.effort * plant.torque_limit_scale;
    if !effort.is_finite() {
        return Err(bad(&format!("amplitudes are fractions of the effort limit, and joint '{}' has none", j.name)));
    }
    let inertia = match load {
        Load::Inertia { inertia: Some(i) } if !(i > 0.0 && i.is_finite()) => return Err(bad("inertia must be > 0")),
        Load::Inertia { inertia: Some(i) } => i,
        Load::Inertia { inertia: None } => {
            let mut data = Data::new(model);
            crba(model, &mut data, q)?[(joint, joint)]
        }
        Load::Blocked {} | Load::Driven { .. } => 0.0,
    };
    let mut duration = bench.duration;
    let mut start = q.to_vec();
    let mut f0 = bench.start_hz;
    if let Load::Driven { speed } = load {
        let range = j.limits.upper - j.limits.lower;
        if !(speed.is_finite() && range.is_finite()) {
            return Err(bad(&format!("a driven joint needs a finite speed and range (joint '{}')", j.name)));
        }
        if speed != 0.0 {
            duration = duration.min(0.9 * range / speed.abs());
            start[joint] = if speed > 0.0 { j.limits.lower + 0.05 * range } else { j.limits.upper - 0.05 * range };
        }
    }
    let (bias, amplitude) = (bench.bias * effort, bench.amplitude * effort);
    if let Load::Inertia { .. } = load {
        let range = j.limits.upper - j.limits.lower;
        if range.is_finite() {
            f0 = f0.max((amplitude / (inertia * 0.125 * range)).sqrt() / (2.0 * std::f64::consts::PI));
            start[joint] = 0.5 * (j.limits.lower + j.limits.upper);
            if f0 >= bench.end_hz {
                return Err(bad(&format!(
                    "amplitude {} N m swings joint '{}' (J = {inertia:.3e} kg m²) out of its range below end_hz",
                    amplitude, j.name
                )));
            }
        }
    }
    let mut bench_run = Bench { model, plant, actuator: Actuator::new(model, plant)?, joint, load, inertia, h, start, bias };

    // Step response (not of a free inertia, which a torque step accelerates out of its range).
    let steps = match load {
        Load::Inertia { .. } => 0,
        _ => whole_steps(bench.step_duration, h).unwrap_or((bench.step_duration / h).ceil() as usize),
    };
    let (_, step_torque) = bench_run.run(steps, |_, _, _| bias + amplitude)?;
    let step_t: Vec<f64> = (1..=steps).map(|k| k as f64 * h).collect();
    let level = |f: f64| step_torque.iter().position(|&t| (t - bias) >= f * amplitude).map(|k| step_t[k]);
    let rise_time = match (level(0.1), level(0.9)) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    let overshoot = step_torque.iter().map(|&t| (t - bias - amplitude) / amplitude).fold(0.0, f64::max);

    // Chirp.
    let steps = (duration / h).floor() as usize;
    let f1 = bench.end_hz;
    let rate = (f1 / f0).ln() / duration;
    let phase = |t: f64| 2.0 * std::f64::consts::PI * f0 * ((rate * t).exp() - 1.0) / rate;
    // The command over step k is held from t_k = k h; the delivered torque is read at the end of the step.
    // A free inertia is kept centred by a weak PD on the bench (0.2 f_0, damping 0.7), far below the
    // analysed band: it is part of the command, so the estimate below still sees the actuator alone.
    let (centring_k, centring_d, middle) = match load {
        Load::Inertia { .. } => {
            let w = 2.0 * std::f64::consts::PI * 0.2 * f0;
            (inertia * w * w, 2.0 * 0.7 * inertia * w, 0.5 * (j.limits.lower + j.limits.upper))
        }
        _ => (0.0, 0.0, 0.0),
    };
    let (commanded, delivered) = bench_run.run(steps, |k, q, v| {
        bias + amplitude * phase(k as f64 * h).cos() - centring_k * (q - middle) - centring_d * v
    })?;
    let frequency_hz: Vec<f64> =
        (0..bench.frequencies).map(|k| f0 * (f1 / f0).powf(k as f64 / (bench.frequencies - 1) as f64)).collect();
    let (mut magnitude, mut phase_deg) = (Vec::new(), Vec::new());
    let mut unwrap = 0.0;
    for &f in &frequency_hz {
        let w = 2.0 * std::f64::consts::PI * f;
        let (mut u_re, mut u_im, mut y_re, mut y_im) = (0.0, 0.0, 0.0, 0.0);
        for (k, (&c, &y)) in commanded.iter().zip(&delivered).enumerate() {
            // The command held over [k h, (k + 1) h] and the torque at (k + 1) h, both at their own instants.
            let (tu, ty) = ((k as f64 + 0.5) * h, (k + 1) as f64 * h);
            let u = c - bias;
            u_re += u * (w * tu).cos();
            u_im -= u * (w * tu).sin();
            y_re += (y - bias) * (w * ty).cos();
            y_im -= (y - bias) * (w * ty).sin();
        }
        let denominator = u_re * u_re + u_im * u_im;
        let (g_re, g_im) = ((y_re * u_re + y_im * u_im) / denominator, (y_im * u_re - y_re * u_im) / denominator);
        magnitude.push((g_re * g_re + g_im * g_im).sqrt());
        let mut p = g_im.atan2(g_re).to_degrees() + unwrap;
        if let Some(&last) = phase_deg.last() {
            while p - last > 180.0 {
                p -= 360.0;
                unwrap -= 360.0;
            }
            while p - last < -180.0 {
                p += 360.0;
                unwrap += 360.0;
            }
        }
        phase_deg.push(p);
    }
    let cut = std::f64::consts::FRAC_1_SQRT_2;
    // The first frequency below the cut; none if the magnitude starts below it (a resonance further up that
    // lifts it above the cut again is not a bandwidth).
    let first_below = magnitude.iter().position(|&m| m < cut).filter(|&k| k > 0);
    let bandwidth_hz = first_below.map(|k| {
        let (a, b) = (magnitude[k - 1], magnitude[k]);
        let s = (a - cut) / (a - b);
        (frequency_hz[k - 1].ln() + s * (frequency_hz[k].ln() - frequency_hz[k - 1].ln())).exp()
    });
    Ok(Characterisation {
        joint: j.name.clone(),
        inertia,
        step_t,
        step_torque,
        rise_time,
        overshoot,
        frequency_hz,
        magnitude,
        phase_deg,
        bandwidth_hz,
    })
}

/// One joint on the bench, the other joints locked at the posture with their actuators idle.
struct Bench<'a> {
    model: &'a Model,
    plant: &'a PlantConfig,
    actuator: Actuator,
    joint: usize,
    load: Load,
    inertia: f64,
    h: f64,
    start: Vec<f64>,
    bias: f64,
}

impl Bench<'_> {
    /// From rest at the start posture holding the bias, `steps` plant steps under `command(k, q, v)` on the
    /// joint; the commands and the delivered torque after each step.
    fn run(&mut self, steps: usize, command: impl Fn(usize, f64, f64) -> f64) -> Result<(Vec<f64>, Vec<f64>), SimError> {
        let n = self.model.nv();
        let i = self.joint;
        let mut q = self.start.clone();
        let mut v = vec![0.0; n];
        if let Load::Driven { speed } = self.load {
            v[i] = speed;
        }
        let mut tau = vec![0.0; n];
        tau[i] = self.bias;
        let mut held = tau.clone();
        self.actuator.reset(&q, &v, &mut tau);
        let (mut q0, mut v0) = (q.clone(), v.clone());
        let (mut commands, mut out) = (Vec::with_capacity(steps), Vec::with_capacity(steps));
        let limits = self.model.joints()[i].limits;
        for k in 0..steps {
            held[i] = command(k, q[i], v[i]);
            commands.push(held[i]);
            q0.copy_from_slice(&q);
            v0.copy_from_slice(&v);
            match self.load {
                Load::Blocked {} => {}
                Load::Inertia { .. } => {
                    // The step's mean torque, as the native plant's RK4 stages receive it: the actuator's
                    // prediction over the step (the hydraulic servo's impulse, the valve's lag), τ_0 + ρ h / 2.
                    self.actuator.begin_step(self.h, &held, &q, &v);
                    let (_, rate) = self.actuator.stage(i, held[i], tau[i], v[i]);
                    v[i] += self.h * (tau[i] + 0.5 * self.h * rate) / self.inertia;
                    q[i] += self.h * v[i];
                }
                Load::Driven { speed } => q[i] += self.h * speed,
            }
            if self.plant.joint_limits != crate::plant::JointLimitMode::Off && (q[i] < limits.lower || q[i] > limits.upper) {
                return Err(SimError::InvalidConfig(format!(
                    "bench: joint '{}' left its range at t = {:.3} s (q = {:.3}); lower the amplitude or the inertia's \
                     travel (raise start_hz)",
                    self.model.joints()[i].name,
                    (k + 1) as f64 * self.h,
                    q[i]
                )));
            }
            self.actuator.finish_step(self.h, false, &held, (&q0, &v0), (&q, &v), &mut tau);
            if !tau[i].is_finite() {
                return Err(SimError::Diverged { time: (k + 1) as f64 * self.h, reason: "the delivered torque is not finite".into() });
            }
            out.push(tau[i]);
        }
        Ok((commands, out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::{ActuatorConfig, HydraulicConfig};
    use crate::Robot;

    fn hydraulic() -> PlantConfig {
        PlantConfig { actuator: ActuatorConfig::Hydraulic(HydraulicConfig::default()), valve_time_constant: 0.0, ..PlantConfig::default() }
    }

    #[test]
    fn the_bench_measures_the_first_order_valve_at_its_analytic_bandwidth() {
        // |1 / (1 + j ω T_v)| = 1/√2 at f = 1 / (2π T_v) = 31.8 Hz for the 5 ms valve.
        let robot = Robot::default_arm();
        let c = characterise(&robot.model, &PlantConfig::default(), &robot.rest, 3, Load::Blocked {}, &BenchConfig::default()).unwrap();
        let expected = 1.0 / (2.0 * std::f64::consts::PI * 0.005);
        let measured = c.bandwidth_hz.unwrap();
        assert!((measured / expected - 1.0).abs() < 0.03, "{measured} Hz vs {expected} Hz");
        // Its step response: rise time 10-90 % = T_v ln 9.
        assert!((c.rise_time.unwrap() / (0.005 * 9f64.ln()) - 1.0).abs() < 0.05, "{:?}", c.rise_time);
    }

    #[test]
    fn the_blocked_torque_loop_has_its_design_bandwidth_and_overshoot_on_the_default_arm_and_the_panda() {
        // The servo design (spool, oil column and sampling in its model, gains scheduled on the position) gives
        // every blocked joint its design bandwidth within 10 % and the design's overshoot within 3 points, at the
        // rest posture of either arm; the textbook PI's stated overshoot (12 %) too.
        let pi = HydraulicConfig { integral_ratio: 0.1, setpoint_weight: 1.0, ..HydraulicConfig::default() };
        for (robot, config, joints) in [
            (Robot::default_arm(), HydraulicConfig::default(), 0..7),
            (Robot::bundled("panda").unwrap(), HydraulicConfig::default(), 0..7),
            (Robot::default_arm(), pi, 3..4),
        ] {
            let design = config.servo_design().unwrap();
            assert!((design.bandwidth_hz / config.torque_bandwidth_hz - 1.0).abs() < 1e-3, "{design:?}");
            let plant = PlantConfig { actuator: ActuatorConfig::Hydraulic(config.clone()), ..hydraulic() };
            for joint in joints {
                let c = characterise(&robot.model, &plant, &robot.rest, joint, Load::Blocked {}, &BenchConfig::default()).unwrap();
                let measured = c.bandwidth_hz.expect("a bandwidth");
                let name = &c.joint;
                assert!((measured / config.torque_bandwidth_hz - 1.0).abs() < 0.1, "{name}: {measured} Hz, design {design:?}");
                assert!((c.overshoot - design.overshoot).abs() < 0.03, "{name}: overshoot {}, design {design:?}", c.overshoot);
            }
        }
    }

    #[test]
    fn the_torque_servo_follows_a_slow_command_and_its_bandwidth_falls_with_the_load_speed_unless_compensated() {
        let robot = Robot::default_arm();
        let with_compensation = |k_v| PlantConfig {
            actuator: ActuatorConfig::Hydraulic(HydraulicConfig { velocity_compensation: k_v, ..HydraulicConfig::default() }),
            valve_time_constant: 0.0,
            ..PlantConfig::default()
        };
        let bench = BenchConfig { amplitude: 0.2, start_hz: 1.0, end_hz: 100.0, ..BenchConfig::default() };
        for joint in [0, 3, 6] {
            let blocked = characterise(&robot.model, &hydraulic(), &robot.rest, joint, Load::Blocked {}, &bench).unwrap();
            // A slow (1 Hz) command is followed within 3 % in magnitude and 5 degrees in phase: the P servo's
            // steady error of the leakage, measured 1.4, 1.8 and 2.5 % (and -2.9 degrees).
            assert!((blocked.magnitude[0] - 1.0).abs() < 0.03, "joint {joint}: |G(1 Hz)| = {}", blocked.magnitude[0]);
            assert!(blocked.phase_deg[0].abs() < 5.0, "joint {joint}: phase {}", blocked.phase_deg[0]);
            let blocked = blocked.bandwidth_hz.expect("a finite bandwidth");
            // Driven through its range, the piston's flow D q̇ is one the torque loop must supply. Without the
            // load-velocity compensation the bandwidth falls as the joint moves faster, to less than 60 % of the
            // blocked one at 0.8 of the speed limit (0 Hz: below -3 dB from the chirp's start, the P servo's
            // steady error of the load flow); the full compensation keeps more than 60 % at 0.8 q̇_max. Measured
            // with this bench on joints 0, 3 and 6: 28.7, 28.7, 28.5 Hz blocked; without the compensation 20.4,
            // 14.7 and 0 Hz at 0.4 q̇_max and 0 Hz on all three at 0.8; with it 24.7, 21.2, 17.6 Hz at 0.8.
            let driven = |k_v, fraction: f64| {
                let speed = fraction * robot.model.joints()[joint].limits.velocity;
                let c = characterise(&robot.model, &with_compensation(k_v), &robot.rest, joint, Load::Driven { speed }, &bench).unwrap();
                // No crossing: below -3 dB from the first frequency on, or above it over the whole band.
                let fallback = if c.magnitude[0] < std::f64::consts::FRAC_1_SQRT_2 { 0.0 } else { f64::INFINITY };
                c.bandwidth_hz.unwrap_or(fallback)
            };
            let (slow, fast, compensated) = (driven(0.0, 0.4), driven(0.0, 0.8), driven(1.0, 0.8));
            assert!(fast <= slow && slow < blocked, "joint {joint}: {blocked} Hz blocked, {slow} and {fast} Hz driven at 0.4 and 0.8 q̇_max");
            assert!(fast < 0.6 * blocked, "joint {joint}: {fast} Hz driven without compensation, {blocked} Hz blocked");
            assert!(compensated > 0.6 * blocked, "joint {joint}: {compensated} Hz driven with compensation, {blocked} Hz blocked");
        }
    }

    #[test]
    fn bad_bench_settings_are_errors() {
        let robot = Robot::default_arm();
        let plant = hydraulic();
        let run = |joint, load, bench: BenchConfig| characterise(&robot.model, &plant, &robot.rest, joint, load, &bench);
        assert!(run(7, Load::Blocked {}, BenchConfig::default()).unwrap_err().to_string().contains("joint index 7"));
        assert!(run(0, Load::Blocked {}, BenchConfig { end_hz: 900.0, ..BenchConfig::default() }).is_err());
        assert!(run(0, Load::Inertia { inertia: Some(-1.0) }, BenchConfig::default()).is_err());
        assert!(run(0, Load::Blocked {}, BenchConfig { amplitude: 0.0, ..BenchConfig::default() }).is_err());
    }
}
