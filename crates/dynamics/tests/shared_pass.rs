//! One kinematics pass per configuration: `all_terms` equals the separate algorithms, and the joint placements a
//! `Data` remembers are reused only for the model and the configuration they belong to.

mod common;

use common::*;
use taskspace_dynamics::{self as dynamics, Data, Model};

#[test]
fn all_terms_equal_the_separate_algorithms_on_the_bundled_robots() {
    for (r, (file, model)) in bundled_models().into_iter().enumerate() {
        let mut rng = rng(900 + r as u64);
        for s in 0..4 {
            let (q, v, _) = random_state(&model, &mut rng);
            check_all_terms(&model, &q, &v, &format!("{file}, state {s}"));
        }
    }
}

/// Results at the same `q` with the remembered placements, bit for bit those of a fresh `Data`.
#[test]
fn algorithms_at_the_same_configuration_share_the_placements_with_identical_results() {
    for (r, (file, model)) in bundled_models().into_iter().enumerate() {
        let mut rng = rng(950 + r as u64);
        let (q, v, a) = random_state(&model, &mut rng);
        let mut shared = Data::new(&model);
        dynamics::forward_kinematics(&model, &mut shared, &q).unwrap();
        let tau = dynamics::rnea(&model, &mut shared, &q, &v, &a).unwrap().clone();
        let m = dynamics::crba(&model, &mut shared, &q).unwrap().clone();
        assert_eq!(tau, *dynamics::rnea(&model, &mut Data::new(&model), &q, &v, &a).unwrap(), "{file}: rnea");
        assert_eq!(m, *dynamics::crba(&model, &mut Data::new(&model), &q).unwrap(), "{file}: crba");
    }
}

/// The wrong answers a remembered placement could give, if it were reused too widely: another robot with as many
/// joints (the Panda and the iiwa have 7 each), a configuration a few ulps away, and a clone (which may reuse them;
/// the unit test in `src/fk.rs` shows which calls do reuse them).
#[test]
fn remembered_placements_are_not_reused_for_another_model_or_another_configuration() {
    let panda = Model::from_urdf_file(model_path("panda_arm7.urdf")).unwrap();
    let iiwa = Model::from_urdf_file(model_path("iiwa.urdf")).unwrap();
    assert_eq!(panda.nv(), iiwa.nv());
    let q = vec![0.3, -0.4, 0.5, -1.2, 0.2, 1.1, -0.3];
    let mut data = Data::new(&panda);
    dynamics::crba(&panda, &mut data, &q).unwrap();
    let want = dynamics::crba(&iiwa, &mut Data::new(&iiwa), &q).unwrap().clone();
    assert_eq!(*dynamics::crba(&iiwa, &mut data, &q).unwrap(), want, "the iiwa got the Panda's placements");
    // The same robot parsed twice is two trees, equal as models: the results are the same either way.
    let again = Model::from_urdf_file(model_path("iiwa.urdf")).unwrap();
    assert_eq!(again, iiwa);
    assert_eq!(format!("{again:?}"), format!("{iiwa:?}"), "the Debug text (a cache key elsewhere) must not show the tree's id");
    assert_eq!(*dynamics::crba(&again, &mut data, &q).unwrap(), want);
    // A configuration a few ulps away: its placements differ from the remembered ones, and must be recomputed.
    let hand = iiwa.frame_id("lbr_iiwa_link_7").unwrap();
    let before = dynamics::frame_placement(&iiwa, &mut data, &q, hand).unwrap();
    let mut nudged = q.clone();
    nudged[0] = f64::from_bits(q[0].to_bits() + 8);
    let want = dynamics::frame_placement(&iiwa, &mut Data::new(&iiwa), &nudged, hand).unwrap();
    assert_ne!(want, before, "the nudge must move the frame for this test to mean anything");
    let got = dynamics::frame_placement(&iiwa, &mut data, &nudged, hand).unwrap();
    assert_eq!(got, want, "a configuration 8 ulps away reused the old placements");
    let clone = iiwa.clone();
    assert_eq!(*dynamics::crba(&clone, &mut data, &q).unwrap(), *dynamics::crba(&iiwa, &mut Data::new(&iiwa), &q).unwrap());
}
