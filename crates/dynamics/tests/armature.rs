//! Rotor inertia (`Model::with_armature`): it adds to `M`'s diagonal and nowhere else, so every algorithm keeps
//! its identities (ABA inverts RNEA, `M⁻¹ M = I`, `T = ½ q̇ᵀ M q̇`), a zero armature is the URDF's model bit for
//! bit, and a bad value names its joint. MuJoCo's `mj_fullM` with the same joint `armature` is the external
//! check (`crates/py/tests/test_mujoco.py`).

mod common;

use common::*;
use nalgebra::DMatrix;
use taskspace_dynamics::{self as dynamics, Data, Error, Model};

/// A rotor inertia per joint of the size a geared arm has (0.05-0.4 kg m², several times a light link's).
fn rotors(model: &Model) -> Vec<f64> {
    (0..model.nv()).map(|i| 0.05 + 0.05 * i as f64).collect()
}

#[test]
fn armature_adds_to_the_mass_matrix_diagonal_and_to_rnea_only() {
    for (r, (file, plain)) in bundled_models().into_iter().enumerate() {
        let armature = rotors(&plain);
        let geared = plain.clone().with_armature(&armature).unwrap();
        assert_eq!(geared.armature(), armature);
        let (mut dp, mut dg) = (Data::new(&plain), Data::new(&geared));
        let mut rng = rng(1200 + r as u64);
        for s in 0..4 {
            let (q, v, a) = random_state(&plain, &mut rng);
            let what = format!("{file}, state {s}");
            let mut m = dynamics::crba(&plain, &mut dp, &q).unwrap().clone();
            for (i, b) in armature.iter().enumerate() {
                m[(i, i)] += b;
            }
            assert_eq!(*dynamics::crba(&geared, &mut dg, &q).unwrap(), m, "{what}: crba");
            let tau: Vec<f64> = dynamics::rnea(&plain, &mut dp, &q, &v, &a).unwrap().iter().zip(&armature).zip(&a).map(|((t, b), a)| t + b * a).collect();
            assert_close(&format!("{what}: rnea"), dynamics::rnea(&geared, &mut dg, &q, &v, &a).unwrap().as_slice(), &tau, 1e-12);
            // constant rotor inertia: no Coriolis, centrifugal or gravity torque of its own
            assert_eq!(dynamics::nle(&geared, &mut dg, &q, &v).unwrap(), dynamics::nle(&plain, &mut dp, &q, &v).unwrap(), "{what}: nle");
            assert_eq!(dynamics::gravity(&geared, &mut dg, &q).unwrap(), dynamics::gravity(&plain, &mut dp, &q).unwrap(), "{what}: g");
            assert_eq!(
                dynamics::coriolis_matrix(&geared, &mut dg, &q, &v).unwrap(),
                dynamics::coriolis_matrix(&plain, &mut dp, &q, &v).unwrap(),
                "{what}: C"
            );
        }
    }
}

#[test]
fn the_algorithms_keep_their_identities_with_armature() {
    for (r, (file, plain)) in bundled_models().into_iter().enumerate() {
        let geared = plain.clone().with_armature(&rotors(&plain)).unwrap();
        let n = geared.nv();
        let mut data = Data::new(&geared);
        let mut rng = rng(1300 + r as u64);
        for s in 0..4 {
            let (q, v, a) = random_state(&geared, &mut rng);
            let what = format!("{file}, state {s}");
            // ABA inverts RNEA, and agrees with the CRBA-based forward dynamics
            let tau = dynamics::rnea(&geared, &mut data, &q, &v, &a).unwrap().clone();
            assert_close(&format!("{what}: aba(rnea(a))"), dynamics::aba(&geared, &mut data, &q, &v, tau.as_slice()).unwrap().as_slice(), &a, 1e-9);
            let fd = dynamics::forward_dynamics(&geared, &mut data, &q, &v, tau.as_slice()).unwrap().clone();
            assert_close(&format!("{what}: forward_dynamics"), fd.as_slice(), &a, 1e-9);
            // M⁻¹ M = I
            let m = dynamics::crba(&geared, &mut data, &q).unwrap().clone();
            let product = dynamics::minverse(&geared, &mut data, &q).unwrap() * &m;
            assert_close_matrix(&format!("{what}: minverse"), &product, &DMatrix::identity(n, n), 1e-10);
            // T = ½ q̇ᵀ M q̇
            let t = dynamics::kinetic_energy(&geared, &mut data, &q, &v).unwrap();
            let want = 0.5 * (m.clone() * nalgebra::DVector::from_column_slice(&v)).dot(&nalgebra::DVector::from_column_slice(&v));
            assert!((t - want).abs() <= 1e-12 * want.abs().max(1.0), "{what}: kinetic energy {t} vs {want}");
            // the shared pass gives the same M
            let frame = geared.frame_id(&geared.frames().last().unwrap().name).unwrap();
            let all = dynamics::all_terms(&geared, &mut data, &q, &v, frame).unwrap();
            assert_close_matrix(&format!("{what}: all_terms"), all.mass_matrix, &m, 1e-12);
        }
    }
}

#[test]
fn a_zero_armature_is_the_urdf_model_and_bad_values_name_their_joint() {
    let (file, model) = bundled_models().swap_remove(0);
    assert_eq!(model.armature(), vec![0.0; model.nv()], "{file}: a URDF has no rotor inertia");
    assert_eq!(model.clone().with_armature(&vec![0.0; model.nv()]).unwrap(), model);
    let err = model.clone().with_armature(&[0.1; 3]).unwrap_err();
    assert_eq!(err, Error::DimensionMismatch { what: "armature", expected: model.nv(), got: 3 });
    for bad in [-0.1, f64::NAN, f64::INFINITY] {
        let mut armature = vec![0.1; model.nv()];
        armature[2] = bad;
        let err = model.clone().with_armature(&armature).unwrap_err();
        let joint = model.joints()[2].name.clone();
        assert!(matches!(&err, Error::InvalidArmature { joint: j, .. } if *j == joint), "{err}");
        assert!(err.to_string().contains(&joint), "{err}");
    }
}
