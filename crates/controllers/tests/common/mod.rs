//! Shared helpers of the integration tests: the bundled robots, random states, an exact-model plant and the
//! figure-8 reference of the default arm's URDF.
#![allow(dead_code)] // each test binary uses a different subset

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taskspace_controllers::{orientation_error, Gains, Law, StepInput, Task, TaskController};
use taskspace_dynamics::{
    forward_dynamics, frame_classical_acceleration, frame_jacobian, frame_placement, point_classical_acceleration,
    point_jacobian, Data, Model, ReferenceFrame,
};

pub fn model_path(name: &str) -> String {
    format!("{}/../../models/{name}", env!("CARGO_MANIFEST_DIR"))
}

pub fn sarcos() -> Model {
    Model::from_urdf_file(model_path("sarcos_master_arm.urdf")).unwrap()
}

pub fn panda() -> Model {
    Model::from_urdf_file(model_path("panda_arm7.urdf")).unwrap()
}

pub fn iiwa() -> Model {
    Model::from_urdf_file(model_path("iiwa.urdf")).unwrap()
}

/// The iiwa's bundled rest posture (`taskspace_sim::robot`): shoulder forward 30°, elbow bent 90°.
pub fn iiwa_gains() -> Gains {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_3, FRAC_PI_6};
    Gains { q_rest: vec![0.0, FRAC_PI_6, 0.0, -FRAC_PI_2, 0.0, FRAC_PI_3, 0.0], ..Gains::default() }
}

/// A valid rest posture for the Panda (the default q_rest is the Sarcos arm's).
pub fn panda_gains() -> Gains {
    Gains { q_rest: vec![0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8], ..Gains::default() }
}

/// The robots and tasks the identities are checked on.
pub fn cases() -> Vec<(&'static str, Model, Task, Gains)> {
    vec![
        ("sarcos position", sarcos(), Task::default(), Gains::default()),
        ("sarcos pose", sarcos(), Task::pose("hand"), Gains::default()),
        ("panda position", panda(), Task::Position { frame: "panda_hand_tcp".into(), offset: [0.0, 0.02, 0.05] }, panda_gains()),
        ("panda pose", panda(), Task::pose("panda_hand_tcp"), panda_gains()),
    ]
}

/// q uniform within the joint limits, q̇ in ±2 rad/s.
pub fn random_state(model: &Model, rng: &mut impl Rng) -> (Vec<f64>, Vec<f64>) {
    let q = model.joints().iter().map(|j| rng.gen_range(j.limits.lower..j.limits.upper)).collect();
    let v = (0..model.nv()).map(|_| rng.gen_range(-2.0..2.0)).collect();
    (q, v)
}

/// The task position `x` (3 or 7 coordinates), velocity `ẋ = J q̇`, `J` and `J̇ q̇` from the dynamics library
/// alone (independently of the controllers crate).
pub struct Kin {
    pub x: Vec<f64>,
    pub xdot: Vec<f64>,
    pub jac: nalgebra::DMatrix<f64>,
    pub jdot_v: Vec<f64>,
}

pub fn kinematics(model: &Model, task: &Task, q: &[f64], v: &[f64]) -> Kin {
    kinematics_with(model, &mut Data::new(model), task, q, v)
}

pub fn kinematics_with(model: &Model, data: &mut Data, task: &Task, q: &[f64], v: &[f64]) -> Kin {
    let frame = model.frame_id(task.frame()).unwrap();
    let placement = frame_placement(model, data, q, frame).unwrap();
    match task {
        Task::Position { offset, .. } => {
            let offset = Vector3::from(*offset);
            let jac = point_jacobian(model, data, q, frame, &offset).unwrap().clone();
            let jdot_v = point_classical_acceleration(model, data, q, v, frame, &offset).unwrap();
            let p = placement.act_point(&offset);
            Kin { x: p.as_slice().to_vec(), xdot: (&jac * nalgebra::DVector::from_column_slice(v)).as_slice().to_vec(), jac, jdot_v: jdot_v.as_slice().to_vec() }
        }
        Task::Pose { .. } => {
            let jac = frame_jacobian(model, data, q, frame, ReferenceFrame::LocalWorldAligned).unwrap().clone();
            let a = frame_classical_acceleration(model, data, q, v, frame).unwrap();
            let r = UnitQuaternion::from_matrix(&placement.rot);
            let p = placement.trans;
            Kin {
                x: vec![p.x, p.y, p.z, r.w, r.i, r.j, r.k],
                xdot: (&jac * nalgebra::DVector::from_column_slice(v)).as_slice().to_vec(),
                jac,
                jdot_v: [a.lin.as_slice(), a.ang.as_slice()].concat(),
            }
        }
    }
}

/// `e = x_d - x` for the task (orientation rows by the quaternion error).
pub fn task_error(task: &Task, x_d: &[f64], x: &[f64]) -> Vec<f64> {
    let mut e: Vec<f64> = (0..3).map(|i| x_d[i] - x[i]).collect();
    if let Task::Pose { .. } = task {
        let q = |s: &[f64]| UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(s[0], s[1], s[2], s[3]));
        e.extend_from_slice(orientation_error(&q(&x_d[3..7]), &q(&x[3..7])).as_slice());
    }
    e
}

/// A random reference near the current task position: x_d within 5 cm / 0.2 rad, ẋ_d, ẍ_d random.
pub fn random_reference(task: &Task, x: &[f64], rng: &mut impl Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let m = task.dim();
    let mut x_d: Vec<f64> = (0..3).map(|i| x[i] + rng.gen_range(-0.05..0.05)).collect();
    if let Task::Pose { .. } = task {
        let r = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(x[3], x[4], x[5], x[6]));
        let d = UnitQuaternion::from_scaled_axis(Vector3::new(rng.gen_range(-0.2..0.2), rng.gen_range(-0.2..0.2), rng.gen_range(-0.2..0.2)));
        let rd = d * r;
        x_d.extend_from_slice(&[rd.w, rd.i, rd.j, rd.k]);
    }
    let xdot_d = (0..m).map(|_| rng.gen_range(-0.5..0.5)).collect();
    let xddot_d = (0..m).map(|_| rng.gen_range(-5.0..5.0)).collect();
    (x_d, xdot_d, xddot_d)
}

/// A random state of the arm and a random reference near its task point: the identity tests' sample.
pub struct Sample {
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub x_d: Vec<f64>,
    pub xdot_d: Vec<f64>,
    pub xddot_d: Vec<f64>,
    /// The task's kinematics at `(q, v)`.
    pub kin: Kin,
}

/// `count` samples of `model` with `task`, seeded.
pub fn samples(model: &Model, task: &Task, seed: u64, count: usize) -> Vec<Sample> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let (q, v) = random_state(model, &mut rng);
            let kin = kinematics(model, task, &q, &v);
            let (x_d, xdot_d, xddot_d) = random_reference(task, &kin.x, &mut rng);
            Sample { q, v, x_d, xdot_d, xddot_d, kin }
        })
        .collect()
}

/// The task acceleration `ẍ = J q̈ + J̇ q̇` that `tau` produces on the exact model.
pub fn task_acceleration(model: &Model, task: &Task, q: &[f64], v: &[f64], tau: &[f64]) -> Vec<f64> {
    let mut data = Data::new(model);
    let qdd = forward_dynamics(model, &mut data, q, v, tau).unwrap().clone();
    let k = kinematics(model, task, q, v);
    let jq = &k.jac * qdd;
    (0..task.dim()).map(|i| jq[i] + k.jdot_v[i]).collect()
}

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// An exact-model plant: semi-implicit Euler on the dynamics library's forward dynamics.
pub struct Plant {
    pub model: Model,
    data: Data,
    pub q: Vec<f64>,
    pub v: Vec<f64>,
}

impl Plant {
    pub fn new(model: Model, q: Vec<f64>) -> Self {
        let n = model.nv();
        Plant { data: Data::new(&model), model, q, v: vec![0.0; n] }
    }

    /// The task kinematics of the plant's state.
    pub fn kinematics(&mut self, task: &Task) -> Kin {
        kinematics_with(&self.model, &mut self.data, task, &self.q, &self.v)
    }

    /// Holds `tau` for `dt`, in `substeps` steps.
    pub fn advance(&mut self, tau: &[f64], dt: f64, substeps: usize) {
        let h = dt / substeps as f64;
        for _ in 0..substeps {
            let a = forward_dynamics(&self.model, &mut self.data, &self.q, &self.v, tau).unwrap();
            for i in 0..self.q.len() {
                self.v[i] += h * a[i];
                self.q[i] += h * self.v[i];
            }
        }
    }
}

/// The hand's rest position and the figure-8 of the default arm's URDF: x = c + (a sin ωt, 0, b sin 2ωt).
pub const HAND_REST: [f64; 3] = [0.40432, 0.43870, 0.01974];

pub fn figure8(t: f64, period: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let (a, b, w) = (0.10, 0.05, 2.0 * std::f64::consts::PI / period);
    let (s1, c1, s2, c2) = ((w * t).sin(), (w * t).cos(), (2.0 * w * t).sin(), (2.0 * w * t).cos());
    let c = HAND_REST;
    (
        [c[0] + a * s1, c[1], c[2] + b * s2],
        [a * w * c1, 0.0, 2.0 * b * w * c2],
        [-a * w * w * s1, 0.0, -4.0 * b * w * w * s2],
    )
}

/// Runs `controller` on the exact plant from `q0` for `duration` at control period `dt`, with the reference
/// `reference(t)`; returns the hand position error norm at every control step.
pub fn run(
    controller: &mut dyn TaskController,
    plant: &mut Plant,
    duration: f64,
    dt: f64,
    reference: impl Fn(f64) -> ([f64; 3], [f64; 3], [f64; 3]),
) -> Vec<f64> {
    let task = controller.task().clone();
    let mut tau = vec![0.0; plant.model.nv()];
    let steps = (duration / dt).round() as usize;
    let mut errors = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * dt;
        let (x_d, xdot_d, xddot_d) = reference(t);
        let input = StepInput::new(&plant.q, &plant.v, &x_d, &xdot_d, &xddot_d, dt);
        controller.step(&input, &mut tau).unwrap_or_else(|e| panic!("{} at t = {t}: {e}", controller.law()));
        let x = plant.kinematics(&task).x;
        errors.push(((0..3).map(|i| (x_d[i] - x[i]).powi(2)).sum::<f64>()).sqrt());
        plant.advance(&tau, dt, 4);
    }
    errors
}

pub fn rms(e: &[f64]) -> f64 {
    (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
}

pub fn build(law: Law, model: &Model, task: &Task, gains: &Gains) -> Box<dyn TaskController + Send> {
    law.build(model.clone(), task.clone(), gains.clone()).unwrap()
}
