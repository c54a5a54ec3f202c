//! Helpers shared by the integration tests of the dynamics crate: the bundled robots, seeded random states,
//! closeness checks and an independent (test-side) rotation from URDF roll-pitch-yaw.

#![allow(dead_code)]

use nalgebra::{DMatrix, Matrix3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use taskspace_dynamics::{Data, FrameId, Model, Transform};

/// The URDFs bundled in `models/`, by file name.
pub const BUNDLED: [&str; 3] = ["panda_arm7.urdf", "iiwa.urdf", "sarcos_master_arm.urdf"];

/// Path of a bundled URDF.
pub fn model_path(file: &str) -> String {
    format!("{}/../../models/{file}", env!("CARGO_MANIFEST_DIR"))
}

/// The text of a bundled URDF.
pub fn model_text(file: &str) -> String {
    std::fs::read_to_string(model_path(file)).unwrap_or_else(|e| panic!("cannot read {file}: {e}"))
}

/// Every bundled robot, loaded from its file.
pub fn bundled_models() -> Vec<(&'static str, Model)> {
    BUNDLED
        .iter()
        .map(|f| (*f, Model::from_urdf_file(model_path(f)).unwrap_or_else(|e| panic!("{f}: {e}"))))
        .collect()
}

/// A seeded generator, different for each (test, robot) pair.
pub fn rng(seed: u64) -> ChaCha8Rng {
    use rand::SeedableRng;
    ChaCha8Rng::seed_from_u64(seed)
}

/// A configuration within the joint limits (continuous or unbounded joints: within ±π).
pub fn random_q(model: &Model, rng: &mut ChaCha8Rng) -> Vec<f64> {
    model
        .joints()
        .iter()
        .map(|j| {
            let lo = if j.limits.lower.is_finite() { j.limits.lower } else { -std::f64::consts::PI };
            let hi = if j.limits.upper.is_finite() { j.limits.upper } else { std::f64::consts::PI };
            if hi > lo {
                rng.gen_range(lo..hi)
            } else {
                lo
            }
        })
        .collect()
}

/// `n` samples of U(-r, r).
pub fn uniform(n: usize, r: f64, rng: &mut ChaCha8Rng) -> Vec<f64> {
    (0..n).map(|_| rng.gen_range(-r..r)).collect()
}

/// A random state: q within limits, v ~ U(-2, 2), a ~ U(-5, 5).
pub fn random_state(model: &Model, rng: &mut ChaCha8Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = model.nv();
    (random_q(model, rng), uniform(n, 2.0, rng), uniform(n, 5.0, rng))
}

/// `x + s y`.
pub fn axpy(x: &[f64], s: f64, y: &[f64]) -> Vec<f64> {
    x.iter().zip(y).map(|(a, b)| a + s * b).collect()
}

/// The unit vector `e_i` of length n.
pub fn unit(n: usize, i: usize) -> Vec<f64> {
    let mut e = vec![0.0; n];
    e[i] = 1.0;
    e
}

/// Largest absolute entry.
pub fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Largest absolute difference.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "length mismatch");
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// Asserts `|got - want|_∞ <= tol (1 + |want|_∞)`.
#[track_caller]
pub fn assert_close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    let err = max_diff(got, want);
    let bound = tol * (1.0 + max_abs(want));
    assert!(
        err <= bound && err.is_finite(),
        "{what}: max abs error {err:e} > {bound:e}\n got  {got:?}\n want {want:?}"
    );
}

/// Matrix version of [`assert_close`].
#[track_caller]
pub fn assert_close_matrix(what: &str, got: &DMatrix<f64>, want: &DMatrix<f64>, tol: f64) {
    assert_eq!(got.shape(), want.shape(), "{what}: shape");
    let err = max_diff(got.as_slice(), want.as_slice());
    let bound = tol * (1.0 + max_abs(want.as_slice()));
    assert!(err <= bound && err.is_finite(), "{what}: max abs error {err:e} > {bound:e}\n got  {got}\n want {want}");
}

/// URDF roll-pitch-yaw, written out independently of the library: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

/// Rotation by `angle` about the unit `axis` (Rodrigues), test-side.
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(*axis), angle).into_inner()
}

/// `vee` of the skew-symmetric part of `m`: for `m = [w]×` it returns `w`.
pub fn vee_skew(m: &Matrix3<f64>) -> Vector3<f64> {
    let a = (m - m.transpose()) * 0.5;
    Vector3::new(a[(2, 1)], a[(0, 2)], a[(1, 0)])
}

/// World placement of a frame at q (through the library's forward kinematics).
pub fn pose(model: &Model, data: &mut Data, q: &[f64], frame: FrameId) -> Transform {
    taskspace_dynamics::frame_placement(model, data, q, frame).expect("frame_placement")
}

/// Central finite-difference Jacobian (6 x n, `[linear; angular]`, world axes) of the world position of the point
/// `offset` (frame coordinates) on `frame` and of the frame's orientation: linear rows from positions, angular
/// rows from `vee(R(q + h e_i) R(q - h e_i)ᵀ) / 2h` (the skew part, accurate for small angles).
pub fn fd_jacobian(model: &Model, data: &mut Data, q: &[f64], frame: FrameId, offset: &Vector3<f64>, h: f64) -> DMatrix<f64> {
    let n = model.nv();
    let mut j = DMatrix::zeros(6, n);
    for i in 0..n {
        let e = unit(n, i);
        let plus = pose(model, data, &axpy(q, h, &e), frame);
        let minus = pose(model, data, &axpy(q, -h, &e), frame);
        let lin = (plus.act_point(offset) - minus.act_point(offset)) / (2.0 * h);
        let ang = vee_skew(&(plus.rot * minus.rot.transpose())) / (2.0 * h);
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
    }
    j
}

/// `(ixx, ixy, ixz, iyy, iyz, izz)` of a symmetric tensor, formatted as URDF `<inertia>` attributes with
/// round-trip precision.
pub fn inertia_attrs(i: &Matrix3<f64>) -> String {
    format!(
        r#"ixx="{}" ixy="{}" ixz="{}" iyy="{}" iyz="{}" izz="{}""#,
        i[(0, 0)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 1)],
        i[(1, 2)],
        i[(2, 2)]
    )
}

/// `"x y z"` with round-trip precision.
pub fn triple(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

/// [`taskspace_dynamics::all_terms`] at `(q, v)` for every frame of `model` equals the separate algorithms (each
/// on a `Data` of its own, so that no placement is shared) to `1e-12` relative.
pub fn check_all_terms(model: &Model, q: &[f64], v: &[f64], tag: &str) {
    use taskspace_dynamics as dynamics;
    let mut data = Data::new(model);
    for f in model.frames() {
        let id = model.frame_id(&f.name).unwrap();
        let fresh = || Data::new(model);
        let m = dynamics::crba(model, &mut fresh(), q).unwrap().clone();
        let nle = dynamics::nle(model, &mut fresh(), q, v).unwrap().clone();
        let j = dynamics::frame_jacobian(model, &mut fresh(), q, id, dynamics::ReferenceFrame::LocalWorldAligned).unwrap().clone();
        let bias = dynamics::frame_classical_acceleration(model, &mut fresh(), q, v, id).unwrap();
        let placement = dynamics::frame_placement(model, &mut fresh(), q, id).unwrap();
        let terms = dynamics::all_terms(model, &mut data, q, v, id).unwrap();
        let what = |w: &str| format!("{tag}, frame {}: all_terms {w}", f.name);
        assert_close_matrix(&what("M"), terms.mass_matrix, &m, 1e-12);
        assert_close(&what("nle"), terms.nonlinear_effects.as_slice(), nle.as_slice(), 1e-12);
        assert_close_matrix(&what("J"), terms.jacobian, &j, 1e-12);
        assert_close(&what("J̇q̇ linear"), terms.bias_acceleration.lin.as_slice(), bias.lin.as_slice(), 1e-12);
        assert_close(&what("J̇q̇ angular"), terms.bias_acceleration.ang.as_slice(), bias.ang.as_slice(), 1e-12);
        assert_close(&what("R"), terms.placement.rot.as_slice(), placement.rot.as_slice(), 1e-12);
        assert_close(&what("p"), terms.placement.trans.as_slice(), placement.trans.as_slice(), 1e-12);
    }
}
