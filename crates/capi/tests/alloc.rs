//! Through the C API, a controller step of every law, the in-place retuning calls and every dynamics function
//! allocate nothing (a counting global allocator, counting on this thread only).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::CString;
use std::ptr;
use std::sync::atomic::{AtomicUsize, Ordering};

use taskspace_c::*;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn counted<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (r, ALLOCATIONS.load(Ordering::Relaxed) - before)
}

const OK: TaskspaceStatus = TaskspaceStatus::Ok;

#[test]
fn c_api_steps_retuning_and_dynamics_allocate_nothing() {
    let (_, probe) = counted(|| vec![0u8; 16]);
    assert_eq!(probe, 1, "the counter counts");
    let path = CString::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/sarcos_master_arm.urdf")).unwrap();
    let hand = CString::new("hand").unwrap();
    let mut model = ptr::null_mut();
    unsafe {
        assert_eq!(taskspace_model_from_urdf_file(path.as_ptr(), &mut model), OK);
        let mut dynamics = ptr::null_mut();
        assert_eq!(taskspace_dynamics_new(model, &mut dynamics), OK);
        let mut frame = 0;
        assert_eq!(taskspace_model_frame_index(model, hand.as_ptr(), &mut frame), OK);
        let task = TaskspaceTask { kind: TASKSPACE_TASK_POSITION, frame: hand.as_ptr(), offset: [0.0; 3] };
        let moved = TaskspaceTask { offset: [0.0, 0.01, 0.03], ..task };
        let mut defaults = std::mem::zeroed::<TaskspaceGains>();
        assert_eq!(taskspace_gains_default(&mut defaults), OK);
        let stiffer = TaskspaceGains { kp: 150.0, hsu_pinv_rate: TASKSPACE_PINV_RATE_NUMERICAL, ..defaults };

        let q = [0.1, -0.4, 0.2, 1.5, -0.1, 0.3, 0.05];
        let v = [0.2, -0.1, 0.3, 0.0, 0.5, -0.2, 0.1];
        let (x_d, xdot_d, xddot_d, x, xdot) = ([0.42, 0.43, 0.03], [0.05, 0.0, -0.02], [0.1, 0.0, 0.3], [0.41, 0.44, 0.02], [0.0; 3]);
        let mut tau = [0.0; 7];
        let mut out = [0.0; 49];
        // the default arm's own M and 3-row J at q, computed before counting
        let mut terms_mass = [0.0; 49];
        let mut terms_jacobian = [0.0; 42];
        assert_eq!(taskspace_crba(dynamics, q.as_ptr(), 7, terms_mass.as_mut_ptr(), 49), OK);
        assert_eq!(taskspace_frame_jacobian(dynamics, frame, TASKSPACE_JACOBIAN_WORLD_ALIGNED, q.as_ptr(), 7, terms_jacobian.as_mut_ptr(), 42), OK);
        for k in 0..8 {
            let mut law = ptr::null();
            assert_eq!(taskspace_law_name(k, &mut law), OK);
            let mut c = ptr::null_mut();
            assert_eq!(taskspace_controller_new(model, law, &task, ptr::null(), &mut c), OK);
            for i in 0..10 {
                let feedback = i % 2 == 1;
                let input = TaskspaceStepInput {
                    q: q.as_ptr(),
                    q_len: 7,
                    qdot: v.as_ptr(),
                    qdot_len: 7,
                    x_d: x_d.as_ptr(),
                    x_d_len: 3,
                    xdot_d: xdot_d.as_ptr(),
                    xdot_d_len: 3,
                    xddot_d: xddot_d.as_ptr(),
                    xddot_d_len: 3,
                    dt: 0.002,
                    feedback_x: if feedback { x.as_ptr() } else { ptr::null() },
                    feedback_x_len: 3,
                    feedback_xdot: if feedback { xdot.as_ptr() } else { ptr::null() },
                    feedback_xdot_len: 3,
                };
                let (status, allocations) = counted(|| taskspace_controller_step(c, &input, tau.as_mut_ptr(), 7));
                assert_eq!(status, OK, "law {k} step {i}");
                assert_eq!(allocations, 0, "law {k}: step {i} allocated {allocations} times");
                if k > 0 {
                    // the caller's terms (law 1 refuses them): any finite M, bias, J and J̇q̇ of the right sizes
                    let terms = TaskspaceDynamicsTerms {
                        mass_matrix: terms_mass.as_ptr(),
                        mass_matrix_len: 49,
                        bias: v.as_ptr(),
                        bias_len: 7,
                        x: x.as_ptr(),
                        x_len: 3,
                        jacobian: terms_jacobian.as_ptr(),
                        jacobian_len: 21,
                        jdot_qdot: xdot_d.as_ptr(),
                        jdot_qdot_len: 3,
                        jdot: terms_jacobian.as_ptr(),
                        jdot_len: 21,
                    };
                    let (status, allocations) = counted(|| taskspace_controller_step_with_terms(c, &input, &terms, tau.as_mut_ptr(), 7));
                    assert_eq!(status, OK, "law {k} step {i} with terms");
                    assert_eq!(allocations, 0, "law {k}: step {i} with terms allocated {allocations} times");
                }
                let (statuses, allocations) = counted(|| {
                    [
                        taskspace_controller_set_gains(c, if i % 2 == 0 { &stiffer } else { &defaults }),
                        taskspace_controller_set_task(c, if i % 2 == 0 { &moved } else { &task }),
                        taskspace_controller_task_error(c, out.as_mut_ptr(), 3),
                    ]
                });
                assert_eq!(statuses, [OK; 3], "law {k}");
                assert_eq!(allocations, 0, "law {k}: set_gains, set_task or task_error allocated");
            }
            let (status, allocations) = counted(|| taskspace_controller_reset_to(c, q.as_ptr(), 7));
            assert_eq!((status, allocations), (OK, 0), "law {k}: reset_to");
            taskspace_controller_free(c);
        }
        let d = dynamics;
        let (statuses, allocations) = counted(|| {
            [
                taskspace_rnea(d, q.as_ptr(), 7, v.as_ptr(), 7, v.as_ptr(), 7, tau.as_mut_ptr(), 7),
                taskspace_bias_forces(d, q.as_ptr(), 7, v.as_ptr(), 7, tau.as_mut_ptr(), 7),
                taskspace_gravity(d, q.as_ptr(), 7, tau.as_mut_ptr(), 7),
                taskspace_aba(d, q.as_ptr(), 7, v.as_ptr(), 7, q.as_ptr(), 7, tau.as_mut_ptr(), 7),
                taskspace_crba(d, q.as_ptr(), 7, out.as_mut_ptr(), 49),
                taskspace_frame_placement(d, frame, q.as_ptr(), 7, out.as_mut_ptr(), 16),
                taskspace_frame_jacobian(d, frame, TASKSPACE_JACOBIAN_WORLD_ALIGNED, q.as_ptr(), 7, out.as_mut_ptr(), 42),
                taskspace_frame_bias_acceleration(d, frame, q.as_ptr(), 7, v.as_ptr(), 7, out.as_mut_ptr(), 6),
            ]
        });
        assert_eq!(statuses, [OK; 8]);
        assert_eq!(allocations, 0, "a dynamics function allocated");
        taskspace_dynamics_free(dynamics);
        taskspace_model_free(model);
    }
}
