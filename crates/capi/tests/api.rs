//! The C API gives exactly what the Rust crates give: the torques of every law (position and pose tasks, with
//! and without feedback, on two arms), and each dynamics function.

use std::ffi::CString;
use std::ptr;

use taskspace_c::*;
use taskspace_controllers::{Gains, Law, StepInput, Task};
use nalgebra::Vector3;
use taskspace_dynamics::{Data, Model, ReferenceFrame};

const OK: TaskspaceStatus = TaskspaceStatus::Ok;

fn models() -> [(&'static str, &'static str, Vec<f64>); 2] {
    [
        ("sarcos_master_arm.urdf", "hand", vec![0.0, -0.3, 0.0, 1.57, 0.0, 0.0, 0.0]),
        ("panda_arm7.urdf", "panda_hand_tcp", vec![0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]),
    ]
}

fn path(file: &str) -> String {
    format!("{}/../../models/{file}", env!("CARGO_MANIFEST_DIR"))
}

fn input<'a>(q: &'a [f64], v: &'a [f64], x_d: &'a [f64], xdot_d: &'a [f64], xddot_d: &'a [f64], fb: Option<(&'a [f64], &'a [f64])>) -> TaskspaceStepInput {
    TaskspaceStepInput {
        q: q.as_ptr(),
        q_len: q.len(),
        qdot: v.as_ptr(),
        qdot_len: v.len(),
        x_d: x_d.as_ptr(),
        x_d_len: x_d.len(),
        xdot_d: xdot_d.as_ptr(),
        xdot_d_len: xdot_d.len(),
        xddot_d: xddot_d.as_ptr(),
        xddot_d_len: xddot_d.len(),
        dt: 0.002,
        feedback_x: fb.map_or(ptr::null(), |f| f.0.as_ptr()),
        feedback_x_len: fb.map_or(0, |f| f.0.len()),
        feedback_xdot: fb.map_or(ptr::null(), |f| f.1.as_ptr()),
        feedback_xdot_len: fb.map_or(0, |f| f.1.len()),
    }
}

#[test]
fn every_law_steps_as_in_rust() {
    for (file, frame, rest) in models() {
        let model = Model::from_urdf_file(path(file)).unwrap();
        let (c_path, c_frame) = (CString::new(path(file)).unwrap(), CString::new(frame).unwrap());
        let gains = Gains { q_rest: rest.clone(), ..Gains::default() };
        let gains_json = CString::new(serde_json::to_string(&gains).unwrap()).unwrap();
        let mut m = ptr::null_mut();
        unsafe { assert_eq!(taskspace_model_from_urdf_file(c_path.as_ptr(), &mut m), OK) };
        for (kind, task) in [(TASKSPACE_TASK_POSITION, Task::Position { frame: frame.into(), offset: [0.01, 0.0, 0.02] }), (TASKSPACE_TASK_POSE, Task::pose(frame))] {
            let c_task = TaskspaceTask { kind, frame: c_frame.as_ptr(), offset: if kind == TASKSPACE_TASK_POSE { [0.0; 3] } else { [0.01, 0.0, 0.02] } };
            let (x_d, xdot_d, xddot_d): (Vec<f64>, Vec<f64>, Vec<f64>) = if kind == TASKSPACE_TASK_POSE {
                (vec![0.4, 0.3, 0.3, 0.0, 1.0, 0.0, 0.0], vec![0.05; 6], vec![0.1; 6])
            } else {
                (vec![0.4, 0.3, 0.3], vec![0.05; 3], vec![0.1; 3])
            };
            for law in Law::all() {
                let mut rust = law.build(model.clone(), task.clone(), gains.clone()).unwrap();
                let mut c = ptr::null_mut();
                let name = CString::new(law.short_name()).unwrap();
                unsafe { assert_eq!(taskspace_controller_new(m, name.as_ptr(), &c_task, gains_json.as_ptr(), &mut c), OK) };
                for k in 0..6 {
                    let q: Vec<f64> = rest.iter().enumerate().map(|(i, r)| r + 0.05 * ((i + k) as f64).sin()).collect();
                    let v: Vec<f64> = (0..7).map(|i| 0.3 * ((i * k) as f64).cos()).collect();
                    let feedback = (k % 2 == 1).then(|| (x_d.clone(), xdot_d.iter().map(|x| x * 0.5).collect::<Vec<f64>>()));
                    let fb = feedback.as_ref().map(|(x, xd)| (x.as_slice(), xd.as_slice()));
                    let mut expected = vec![0.0; 7];
                    let mut step = StepInput::new(&q, &v, &x_d, &xdot_d, &xddot_d, 0.002);
                    if let Some((x, xd)) = fb {
                        step = step.with_feedback(x, xd);
                    }
                    rust.step(&step, &mut expected).unwrap();
                    let mut tau = vec![0.0; 7];
                    unsafe { assert_eq!(taskspace_controller_step(c, &input(&q, &v, &x_d, &xdot_d, &xddot_d, fb), tau.as_mut_ptr(), 7), OK) };
                    assert_eq!(tau, expected, "{file} {law} {task:?} step {k}");
                }
                let mut e = vec![0.0; task.dim()];
                let mut report = TaskspaceStepReport::default();
                unsafe {
                    assert_eq!(taskspace_controller_task_error(c, e.as_mut_ptr(), e.len()), OK);
                    assert_eq!(taskspace_controller_report(c, &mut report), OK);
                    taskspace_controller_free(c);
                }
                assert_eq!(e, rust.task_error(), "{file} {law}");
                assert_eq!(report.posture_cost, rust.report().posture_cost, "{file} {law}");
            }
        }
        unsafe { taskspace_model_free(m) };
    }
}

#[test]
fn the_dynamics_are_the_rust_crates() {
    for (file, frame, rest) in models() {
        let model = Model::from_urdf_file(path(file)).unwrap();
        let mut data = Data::new(&model);
        let id = model.frame_id(frame).unwrap();
        let c_path = CString::new(path(file)).unwrap();
        let c_frame = CString::new(frame).unwrap();
        let (mut m, mut d, mut index) = (ptr::null_mut(), ptr::null_mut(), 0);
        let q: Vec<f64> = rest.iter().map(|r| r + 0.1).collect();
        let v = vec![0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1];
        let (mut out, mut mass, mut jac, mut placement, mut bias) = (vec![0.0; 7], vec![0.0; 49], vec![0.0; 42], [0.0; 16], [0.0; 6]);
        unsafe {
            assert_eq!(taskspace_model_from_urdf_file(c_path.as_ptr(), &mut m), OK);
            assert_eq!(taskspace_dynamics_new(m, &mut d), OK);
            assert_eq!(taskspace_model_frame_index(m, c_frame.as_ptr(), &mut index), OK);
            assert_eq!(index, id.index());
            assert_eq!(taskspace_rnea(d, q.as_ptr(), 7, v.as_ptr(), 7, v.as_ptr(), 7, out.as_mut_ptr(), 7), OK);
            assert_eq!(out, taskspace_dynamics::rnea(&model, &mut data, &q, &v, &v).unwrap().as_slice());
            assert_eq!(taskspace_bias_forces(d, q.as_ptr(), 7, v.as_ptr(), 7, out.as_mut_ptr(), 7), OK);
            assert_eq!(out, taskspace_dynamics::nle(&model, &mut data, &q, &v).unwrap().as_slice());
            assert_eq!(taskspace_gravity(d, q.as_ptr(), 7, out.as_mut_ptr(), 7), OK);
            assert_eq!(out, taskspace_dynamics::gravity(&model, &mut data, &q).unwrap().as_slice());
            assert_eq!(taskspace_aba(d, q.as_ptr(), 7, v.as_ptr(), 7, v.as_ptr(), 7, out.as_mut_ptr(), 7), OK);
            assert_eq!(out, taskspace_dynamics::aba(&model, &mut data, &q, &v, &v).unwrap().as_slice());
            assert_eq!(taskspace_crba(d, q.as_ptr(), 7, mass.as_mut_ptr(), 49), OK);
            assert_eq!(mass, taskspace_dynamics::crba(&model, &mut data, &q).unwrap().as_slice());
            assert_eq!(taskspace_frame_jacobian(d, index, TASKSPACE_JACOBIAN_WORLD_ALIGNED, q.as_ptr(), 7, jac.as_mut_ptr(), 42), OK);
            let j = taskspace_dynamics::frame_jacobian(&model, &mut data, &q, id, ReferenceFrame::LocalWorldAligned).unwrap();
            assert_eq!(jac, j.transpose().as_slice(), "row-major");
            assert_eq!(taskspace_frame_jacobian(d, index, TASKSPACE_JACOBIAN_LOCAL, q.as_ptr(), 7, jac.as_mut_ptr(), 42), OK);
            let j = taskspace_dynamics::frame_jacobian(&model, &mut data, &q, id, ReferenceFrame::Local).unwrap();
            assert_eq!(jac, j.transpose().as_slice(), "row-major");
            assert_eq!(taskspace_frame_placement(d, index, q.as_ptr(), 7, placement.as_mut_ptr(), 16), OK);
            let x = taskspace_dynamics::frame_placement(&model, &mut data, &q, id).unwrap();
            assert_eq!([placement[3], placement[7], placement[11]], [x.trans.x, x.trans.y, x.trans.z]);
            assert_eq!([placement[1], placement[4]], [x.rot[(0, 1)], x.rot[(1, 0)]], "row-major");
            assert_eq!(taskspace_frame_bias_acceleration(d, index, q.as_ptr(), 7, v.as_ptr(), 7, bias.as_mut_ptr(), 6), OK);
            let a = taskspace_dynamics::frame_classical_acceleration(&model, &mut data, &q, &v, id).unwrap();
            assert_eq!(bias[..3], *a.lin.as_slice());
            assert_eq!(bias[3..], *a.ang.as_slice());
            taskspace_dynamics_free(d);
            taskspace_model_free(m);
        }
    }
}

/// A failed step leaves the caller's torque buffer as it was, as the Rust `TaskController::step` does (issue 12
/// item 9): NaN input, a buffer of the wrong length, an invalid dt, NaN feedback. It used to fill `tau` with NaN.
#[test]
fn a_failed_step_leaves_the_torque_buffer_untouched() {
    let (file, frame, rest) = models()[0].clone();
    let (c_path, c_frame) = (CString::new(path(file)).unwrap(), CString::new(frame).unwrap());
    let gains = CString::new(serde_json::to_string(&Gains { q_rest: rest.clone(), ..Gains::default() }).unwrap()).unwrap();
    let (mut m, mut c) = (ptr::null_mut(), ptr::null_mut());
    let task = TaskspaceTask { kind: TASKSPACE_TASK_POSITION, frame: c_frame.as_ptr(), offset: [0.0; 3] };
    let name = CString::new("khatib").unwrap();
    unsafe {
        assert_eq!(taskspace_model_from_urdf_file(c_path.as_ptr(), &mut m), OK);
        assert_eq!(taskspace_controller_new(m, name.as_ptr(), &task, gains.as_ptr(), &mut c), OK);
    }
    let (v, x_d, zero3) = (vec![0.0; 7], vec![0.40, 0.44, 0.02], vec![0.0; 3]);
    let mut tau = vec![0.0; 7];
    unsafe { assert_eq!(taskspace_controller_step(c, &input(&rest, &v, &x_d, &zero3, &zero3, None), tau.as_mut_ptr(), 7), OK) };
    let last_good = tau.clone();
    assert!(last_good.iter().all(|t| t.is_finite() && *t != 0.0), "{last_good:?}");
    let bad_v = vec![0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0];
    let nan_x = vec![f64::NAN; 3];
    let mut bad_dt = input(&rest, &v, &x_d, &zero3, &zero3, None);
    bad_dt.dt = -1.0;
    let failures = [
        ("NaN qdot", input(&rest, &bad_v, &x_d, &zero3, &zero3, None), 7),
        ("short tau", input(&rest, &v, &x_d, &zero3, &zero3, None), 6),
        ("negative dt", bad_dt, 7),
        ("NaN feedback", input(&rest, &v, &x_d, &zero3, &zero3, Some((&nan_x, &zero3))), 7),
    ];
    for (what, i, len) in failures {
        let status = unsafe { taskspace_controller_step(c, &i, tau.as_mut_ptr(), len) };
        assert_ne!(status, OK, "{what}");
        assert_eq!(tau, last_good, "{what}: the buffer must hold the last good command");
    }
    unsafe {
        taskspace_controller_free(c);
        taskspace_model_free(m);
    }
}

/// `taskspace_gains_for_robot` is `Gains::for_robot`, its vectors in the caller's storage; on an error nothing is
/// written.
#[test]
fn gains_for_another_robot_are_the_rust_ones_in_the_callers_storage() {
    let (file, _frame, rest) = &models()[1];
    let model = Model::from_urdf_file(path(file)).unwrap();
    let want = Gains::for_robot(&model, rest).unwrap();
    assert_ne!(want.kqd, Gains::default().kqd, "the Panda's derived gains differ from the default arm's");
    let c_path = CString::new(path(file)).unwrap();
    let mut m = ptr::null_mut();
    let mut storage = vec![0.0; 35];
    let mut gains = std::mem::MaybeUninit::<TaskspaceGains>::zeroed();
    unsafe {
        assert_eq!(taskspace_model_from_urdf_file(c_path.as_ptr(), &mut m), OK);
        let g = gains.as_mut_ptr();
        let (s, len) = (storage.as_mut_ptr(), storage.len());
        assert_eq!(taskspace_gains_for_robot(m, rest.as_ptr(), 6, s, len, g), TaskspaceStatus::DimensionMismatch);
        assert_eq!(taskspace_gains_for_robot(m, rest.as_ptr(), 7, s, 34, g), TaskspaceStatus::DimensionMismatch);
        assert_eq!(taskspace_gains_for_robot(m, rest.as_ptr(), 7, s, len, ptr::null_mut()), TaskspaceStatus::NullPointer);
        let nan = [f64::NAN; 7];
        assert_eq!(taskspace_gains_for_robot(m, nan.as_ptr(), 7, s, len, g), TaskspaceStatus::NonFinite);
        assert!(storage.iter().all(|&x| x == 0.0) && (*g).kqd.is_null(), "a failed call wrote something");
        assert_eq!(taskspace_gains_for_robot(m, rest.as_ptr(), 7, s, len, g), OK);
        let c = &*g;
        let got = |p: *const f64| std::slice::from_raw_parts(p, 7).to_vec();
        assert_eq!((c.n, c.kp, c.kd, c.alpha), (7, want.kp, want.kd, want.alpha));
        assert_eq!((got(c.kqd), got(c.kqp), got(c.kw), got(c.q_rest), got(c.kn)), (want.kqd.clone(), want.kqp.clone(), want.kw.clone(), want.q_rest.clone(), want.kn.clone()));
        assert_eq!(c.kqd, storage.as_ptr());
        // Again from its own q_rest, which lies in the storage the call overwrites.
        let own_rest = c.q_rest;
        assert_eq!(taskspace_gains_for_robot(m, own_rest, 7, s, len, g), OK);
        assert_eq!(got((*g).kqd), want.kqd);
        assert_eq!(got((*g).q_rest), want.q_rest);
        taskspace_model_free(m);
    }
}

/// The row-major terms of `model` for a position task on `frame` at `(q, v)`: M, nle, x, J (3 x n), J̇q̇.
fn position_terms(model: &Model, frame: &str, q: &[f64], v: &[f64]) -> [Vec<f64>; 5] {
    let mut data = Data::new(model);
    let id = model.frame_id(frame).unwrap();
    let mass = taskspace_dynamics::crba(model, &mut data, q).unwrap().transpose().as_slice().to_vec();
    let bias = taskspace_dynamics::nle(model, &mut data, q, v).unwrap().as_slice().to_vec();
    let x = taskspace_dynamics::frame_placement(model, &mut data, q, id).unwrap().trans.as_slice().to_vec();
    let j = taskspace_dynamics::frame_jacobian(model, &mut data, q, id, ReferenceFrame::LocalWorldAligned).unwrap();
    let jac = j.rows(0, 3).transpose().as_slice().to_vec();
    let jdot_v = taskspace_dynamics::frame_classical_acceleration(model, &mut data, q, v, id).unwrap().lin.as_slice().to_vec();
    [mass, bias, x, jac, jdot_v]
}

fn c_terms(t: &[Vec<f64>; 5], jdot: Option<&[f64]>) -> TaskspaceDynamicsTerms {
    TaskspaceDynamicsTerms {
        mass_matrix: t[0].as_ptr(),
        mass_matrix_len: t[0].len(),
        bias: t[1].as_ptr(),
        bias_len: t[1].len(),
        x: t[2].as_ptr(),
        x_len: t[2].len(),
        jacobian: t[3].as_ptr(),
        jacobian_len: t[3].len(),
        jdot_qdot: t[4].as_ptr(),
        jdot_qdot_len: t[4].len(),
        jdot: jdot.map_or(ptr::null(), |j| j.as_ptr()),
        jdot_len: jdot.map_or(0, |j| j.len()),
    }
}

/// `taskspace_controller_step_with_terms` is the Rust step with those terms: the model's own terms give the
/// model's torques (every law that takes them), other terms other torques; law 1 and a missing J̇ for law 3's
/// analytic J̇† are refused with a message, and `tau` is then untouched.
#[test]
fn a_step_with_the_callers_terms_is_the_rust_one() {
    for (file, frame, rest) in models() {
        let model = Model::from_urdf_file(path(file)).unwrap();
        let (c_path, c_frame) = (CString::new(path(file)).unwrap(), CString::new(frame).unwrap());
        let gains = Gains { q_rest: rest.clone(), hsu_pinv_rate: taskspace_controllers::PinvRate::Numerical, ..Gains::default() };
        let gains_json = CString::new(serde_json::to_string(&gains).unwrap()).unwrap();
        let c_task = TaskspaceTask { kind: TASKSPACE_TASK_POSITION, frame: c_frame.as_ptr(), offset: [0.0; 3] };
        let mut m = ptr::null_mut();
        unsafe { assert_eq!(taskspace_model_from_urdf_file(c_path.as_ptr(), &mut m), OK) };
        let (x_d, xdot_d, xddot_d) = (vec![0.4, 0.3, 0.3], vec![0.05; 3], vec![0.1; 3]);
        for law in Law::all() {
            let name = CString::new(law.short_name()).unwrap();
            let mut c = ptr::null_mut();
            unsafe { assert_eq!(taskspace_controller_new(m, name.as_ptr(), &c_task, gains_json.as_ptr(), &mut c), OK) };
            let mut own = law.build(model.clone(), Task::Position { frame: frame.into(), offset: [0.0; 3] }, gains.clone()).unwrap();
            for k in 0..4 {
                let q: Vec<f64> = rest.iter().enumerate().map(|(i, r)| r + 0.05 * ((i + k) as f64).sin()).collect();
                let v: Vec<f64> = (0..7).map(|i| 0.3 * ((i * k) as f64).cos()).collect();
                let terms = position_terms(&model, frame, &q, &v);
                let mut tau = vec![1.5; 7];
                let status = unsafe { taskspace_controller_step_with_terms(c, &input(&q, &v, &x_d, &xdot_d, &xddot_d, None), &c_terms(&terms, None), tau.as_mut_ptr(), 7) };
                if law == Law::VelInt {
                    assert_eq!(status, TaskspaceStatus::InvalidArgument);
                    let message = unsafe { std::ffi::CStr::from_ptr(taskspace_last_error()) }.to_str().unwrap().to_owned();
                    assert!(message.starts_with("taskspace_controller_step_with_terms: ") && message.contains("q_r"), "{message}");
                    assert_eq!(tau, vec![1.5; 7], "a refused step wrote tau");
                    continue;
                }
                assert_eq!(status, OK, "{file} {law} step {k}");
                let mut expected = vec![0.0; 7];
                own.step(&StepInput::new(&q, &v, &x_d, &xdot_d, &xddot_d, 0.002), &mut expected).unwrap();
                let scale = 1.0 + expected.iter().fold(0.0f64, |a, t| a.max(t.abs()));
                let err = tau.iter().zip(&expected).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
                assert!(err <= 1e-10 * scale, "{file} {law} step {k}: {tau:?} vs {expected:?}");
            }
            unsafe { taskspace_controller_free(c) };
        }
        // law 3 with the analytic J̇† needs J̇; a short or NaN buffer is named; NULL terms are refused
        let (q, v) = (rest.clone(), vec![0.1; 7]);
        let terms = position_terms(&model, frame, &q, &v);
        let name = CString::new("hsu").unwrap();
        let mut c = ptr::null_mut();
        unsafe { assert_eq!(taskspace_controller_new(m, name.as_ptr(), &c_task, ptr::null(), &mut c), OK) };
        let i = input(&q, &v, &x_d, &xdot_d, &xddot_d, None);
        let mut tau = vec![0.0; 7];
        let message = || unsafe { std::ffi::CStr::from_ptr(taskspace_last_error()) }.to_str().unwrap().to_owned();
        unsafe {
            assert_eq!(taskspace_controller_step_with_terms(c, &i, &c_terms(&terms, None), tau.as_mut_ptr(), 7), TaskspaceStatus::InvalidArgument);
            assert!(message().contains("terms.jdot"), "{}", message());
            let short = TaskspaceDynamicsTerms { bias_len: 6, ..c_terms(&terms, None) };
            assert_eq!(taskspace_controller_step_with_terms(c, &i, &short, tau.as_mut_ptr(), 7), TaskspaceStatus::DimensionMismatch);
            assert!(message().contains("terms.bias has 6 elements, expected 7"), "{}", message());
            let mut nan = terms.clone();
            nan[0][10] = f64::NAN;
            assert_eq!(taskspace_controller_step_with_terms(c, &i, &c_terms(&nan, None), tau.as_mut_ptr(), 7), TaskspaceStatus::NonFinite);
            assert!(message().contains("terms.mass_matrix[10]"), "{}", message());
            assert_eq!(taskspace_controller_step_with_terms(c, &i, ptr::null(), tau.as_mut_ptr(), 7), TaskspaceStatus::NullPointer);
            assert!(message().contains("terms is NULL"), "{}", message());
            let null_bias = TaskspaceDynamicsTerms { bias: ptr::null(), ..c_terms(&terms, None) };
            assert_eq!(taskspace_controller_step_with_terms(c, &i, &null_bias, tau.as_mut_ptr(), 7), TaskspaceStatus::NullPointer);
            assert!(message().contains("terms.bias is NULL"), "{}", message());
            // given J̇ (row-major 3 x n), law 3's analytic J̇† is the Rust one's
            let id = model.frame_id(frame).unwrap();
            let mut data = Data::new(&model);
            let jdot = taskspace_dynamics::point_jacobian_time_variation(&model, &mut data, &q, &v, id, &Vector3::zeros()).unwrap();
            let jdot_rows = jdot.transpose().as_slice().to_vec();
            assert_eq!(taskspace_controller_step_with_terms(c, &i, &c_terms(&terms, Some(&jdot_rows)), tau.as_mut_ptr(), 7), OK);
            let mut hsu = Law::Hsu.build(model.clone(), Task::Position { frame: frame.into(), offset: [0.0; 3] }, Gains::default()).unwrap();
            let mut expected = vec![0.0; 7];
            hsu.step(&StepInput::new(&q, &v, &x_d, &xdot_d, &xddot_d, 0.002), &mut expected).unwrap();
            let scale = 1.0 + expected.iter().fold(0.0f64, |a, t| a.max(t.abs()));
            let err = tau.iter().zip(&expected).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            assert!(err <= 1e-10 * scale, "{file} hsu (analytic J̇†) with J̇: {tau:?} vs {expected:?}");
            taskspace_controller_free(c);
            taskspace_model_free(m);
        }
    }
}

/// `taskspace_model_with_armature` is `Model::with_armature`: a new model whose dynamics and controllers include
/// the rotors, the old one unchanged; bad values are named.
#[test]
fn armature_through_the_c_api_is_the_rust_models() {
    let (file, _, rest) = models()[0].clone();
    let armature = [0.3, 0.25, 0.2, 0.15, 0.1, 0.05, 0.02];
    let geared = Model::from_urdf_file(path(file)).unwrap().with_armature(&armature).unwrap();
    let c_path = CString::new(path(file)).unwrap();
    let (mut m, mut g, mut d) = (ptr::null_mut(), ptr::null_mut(), ptr::null_mut());
    let mut out = vec![1.0; 7];
    let mut mass = vec![0.0; 49];
    let message = || unsafe { std::ffi::CStr::from_ptr(taskspace_last_error()) }.to_str().unwrap().to_owned();
    unsafe {
        assert_eq!(taskspace_model_from_urdf_file(c_path.as_ptr(), &mut m), OK);
        assert_eq!(taskspace_model_armature(m, out.as_mut_ptr(), 7), OK);
        assert_eq!(out, vec![0.0; 7]);
        assert_eq!(taskspace_model_with_armature(m, armature.as_ptr(), 7, &mut g), OK);
        assert_eq!(taskspace_model_armature(g, out.as_mut_ptr(), 7), OK);
        assert_eq!(out, armature);
        assert_eq!(taskspace_dynamics_new(g, &mut d), OK);
        assert_eq!(taskspace_crba(d, rest.as_ptr(), 7, mass.as_mut_ptr(), 49), OK);
        assert_eq!(mass, geared.mass_matrix(&rest).unwrap().as_slice());
        let mut bad = armature;
        bad[4] = -0.1;
        let mut untouched = ptr::null_mut();
        assert_eq!(taskspace_model_with_armature(m, bad.as_ptr(), 7, &mut untouched), TaskspaceStatus::InvalidArgument);
        assert!(message().contains(&geared.joints()[4].name) && message().contains("-0.1"), "{}", message());
        assert!(untouched.is_null());
        assert_eq!(taskspace_model_with_armature(m, armature.as_ptr(), 6, &mut untouched), TaskspaceStatus::DimensionMismatch);
        assert!(message().contains("armature has 6 elements, expected 7"), "{}", message());
        assert_eq!(taskspace_model_armature(m, out.as_mut_ptr(), 6), TaskspaceStatus::DimensionMismatch);
        taskspace_dynamics_free(d);
        taskspace_model_free(g);
        taskspace_model_free(m);
    }
}
