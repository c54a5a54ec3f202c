//! After `Data::new`, no algorithm touches the heap. A counting global allocator (this test binary only) counts
//! allocations, reallocations and frees *per thread*: the test harness runs tests on parallel threads and
//! allocates for itself, and only the measuring thread's own calls are counted.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::*;
use nalgebra::Vector3;
use taskspace_dynamics::{self as dynamics, Data, Model, ReferenceFrame};

struct Counting;

thread_local! {
    // Const-initialised and without destructor: reading it never allocates, even inside the allocator.
    static HEAP_CALLS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    let _ = HEAP_CALLS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        bump();
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The number of heap calls this thread makes while running `f`.
fn heap_calls<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = HEAP_CALLS.with(Cell::get);
    let r = f();
    let after = HEAP_CALLS.with(Cell::get);
    (r, after - before)
}

/// Runs every algorithm once per random state, measuring each call on its own; returns (algorithm, heap calls)
/// for the calls that allocated.
fn allocating_calls(model: &Model, states: usize, seed: u64) -> Vec<(String, usize)> {
    let mut rng = rng(seed);
    let n = model.nv();
    let frames: Vec<_> = model.frames().iter().map(|f| model.frame_id(&f.name).unwrap()).collect();
    let inputs: Vec<_> = (0..states).map(|_| random_state(model, &mut rng)).collect();
    let taus: Vec<Vec<f64>> = (0..states).map(|_| uniform(n, 20.0, &mut rng)).collect();
    let offset = Vector3::new(0.01, -0.02, 0.1);
    let mut found = Vec::new();
    // Everything above allocates; from here on only the algorithms run.
    let mut data = Data::new(model);
    let d = &mut data;
    let mut check = |what: &str, calls: usize| {
        if calls > 0 {
            found.push((what.to_string(), calls));
        }
    };
    for ((q, v, a), tau) in inputs.iter().zip(&taus) {
        macro_rules! measure {
            ($name:expr, $call:expr) => {{
                let (r, calls) = heap_calls(|| $call.is_ok());
                assert!(r, "{} failed", $name);
                check($name, calls);
            }};
        }
        measure!("rnea", dynamics::rnea(model, d, q, v, a));
        measure!("nle", dynamics::nle(model, d, q, v));
        measure!("gravity", dynamics::gravity(model, d, q));
        measure!("crba", dynamics::crba(model, d, q));
        measure!("aba", dynamics::aba(model, d, q, v, tau));
        measure!("forward_dynamics", dynamics::forward_dynamics(model, d, q, v, tau));
        measure!("minverse", dynamics::minverse(model, d, q));
        measure!("coriolis_matrix", dynamics::coriolis_matrix(model, d, q, v));
        measure!("forward_kinematics", dynamics::forward_kinematics(model, d, q));
        measure!("joint_jacobians", dynamics::joint_jacobians(model, d, q));
        measure!("kinetic_energy", dynamics::kinetic_energy(model, d, q, v));
        measure!("potential_energy", dynamics::potential_energy(model, d, q));
        for &f in &frames {
            measure!("frame_placement", dynamics::frame_placement(model, d, q, f));
            measure!("all_terms", dynamics::all_terms(model, d, q, v, f));
            measure!("frame_jacobian lwa", dynamics::frame_jacobian(model, d, q, f, ReferenceFrame::LocalWorldAligned));
            measure!("frame_jacobian local", dynamics::frame_jacobian(model, d, q, f, ReferenceFrame::Local));
            measure!("point_jacobian", dynamics::point_jacobian(model, d, q, f, &offset));
            measure!("frame_classical_acceleration", dynamics::frame_classical_acceleration(model, d, q, v, f));
            measure!("point_classical_acceleration", dynamics::point_classical_acceleration(model, d, q, v, f, &offset));
            measure!("frame_jacobian_time_variation", dynamics::frame_jacobian_time_variation(model, d, q, v, f));
            measure!("point_jacobian_time_variation", dynamics::point_jacobian_time_variation(model, d, q, v, f, &offset));
            let (_, calls) = heap_calls(|| d.frame_placement(model, f));
            check("Data::frame_placement", calls);
        }
    }
    found
}

#[test]
fn the_counter_sees_allocations() {
    // A test that could not fail would prove nothing: the counter must see this thread's allocations.
    let (v, calls) = heap_calls(|| vec![1.0f64; 100]);
    assert!(calls >= 1, "a Vec allocation was not counted");
    let (_, calls) = heap_calls(move || drop(v));
    assert!(calls >= 1, "a free was not counted");
    // And a library call that does allocate (Data::new, solve_mass_matrix) is seen.
    let model = Model::from_urdf_file(model_path("iiwa.urdf")).unwrap();
    let (mut data, calls) = heap_calls(|| Data::new(&model));
    assert!(calls > 0);
    dynamics::crba(&model, &mut data, &[0.1; 7]).unwrap();
    let (_, calls) = heap_calls(|| dynamics::solve_mass_matrix(&model, &mut data, &[1.0; 7]).unwrap());
    assert!(calls > 0, "solve_mass_matrix allocates its result");
}

#[test]
fn no_algorithm_allocates_after_data_new_on_the_bundled_robots() {
    for (r, (file, model)) in bundled_models().into_iter().enumerate() {
        let found = allocating_calls(&model, 3, 500 + r as u64);
        assert!(found.is_empty(), "{file}: allocating calls (algorithm, heap calls): {found:?}");
    }
}

/// A branched tree with fixed joints, a prismatic and a continuous joint: the other code paths.
#[test]
fn no_algorithm_allocates_after_data_new_on_a_branched_tree() {
    let inertial = r#"<inertial><origin xyz="0.02 0.01 0.1" rpy="0.1 0.2 0.3"/><mass value="1"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial>"#;
    let limit = r#"<limit lower="-1" upper="1" effort="10" velocity="1"/>"#;
    let link = |name: &str| format!(r#"<link name="{name}">{inertial}</link>"#);
    let joint = |name: &str, kind: &str, parent: &str, child: &str| {
        let limit = if kind == "revolute" || kind == "prismatic" { limit } else { "" };
        format!(
            r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="0.1 0 0.2" rpy="0.3 0 0"/><axis xyz="0 1 1"/>{limit}</joint>"#
        )
    };
    let urdf = format!(
        "<robot name=\"tree\">{}{}{}{}{}{}<link name=\"tool\"/>{}{}{}{}{}{}</robot>",
        link("base"),
        link("a"),
        link("b"),
        link("c"),
        link("d"),
        link("e"),
        joint("ja", "revolute", "base", "a"),
        joint("jb", "prismatic", "a", "b"),
        joint("jc", "continuous", "a", "c"),
        joint("jd", "fixed", "c", "d"),
        joint("je", "revolute", "d", "e"),
        joint("jt", "fixed", "e", "tool"),
    );
    let model = Model::from_urdf_str(&urdf).unwrap();
    assert_eq!(model.nv(), 4);
    let found = allocating_calls(&model, 3, 600);
    assert!(found.is_empty(), "allocating calls (algorithm, heap calls): {found:?}");
}
