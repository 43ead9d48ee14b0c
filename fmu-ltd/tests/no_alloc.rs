//! The step loop allocates nothing: a counting allocator around the system one (this test
//! binary only) sees no allocation during doStep, standalone or external.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use model_description::export::{Context, Logger, Model};

use fmu_ltd::fmu::*;
use fmu_ltd::TrainLtdModel;

struct Counting;

// Counted per thread: the test harness's own threads allocate at times (output capture,
// timers), which made a process-wide count fail now and then (4 allocations seen twice).
// A const-initialised thread local never allocates itself.
thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn do_step_does_not_allocate() {
    let log = Logger::silent();
    let ctx = Context {
        instance_name: "no_alloc".into(),
        resource_dir: Some(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")),
    };
    for external in [false, true] {
        let mut m = TrainLtdModel::instantiate(&ctx, &log).unwrap();
        m.set_boolean(VR_GROUP_EXTERNAL, external).unwrap();
        m.enter_initialization(&log).unwrap();
        m.exit_initialization(&log).unwrap();
        let mut t = 0.0;
        let mut s = 27800.0;
        let before = allocations();
        for h in [1e-3, 2.5e-5, 0.0137, 0.3] {
            if external {
                m.set_real(VR_FRONT_S, s).unwrap();
                m.set_real(VR_REAR_S, s - 31.5).unwrap();
            }
            m.do_step(t, h, &log).unwrap();
            // Reading outputs (including the lazily computed ones) allocates nothing either.
            let _ = m.get_real(VR_FRONT_FORCE).unwrap() + m.get_real(VR_ENERGY + 5).unwrap();
            let _ = m.get_real(VR_FRONT_NEIGHBOUR_Y).unwrap();
            t += h;
            s += 18.5 * h;
        }
        let after = allocations();
        assert_eq!(
            after,
            before,
            "external = {external}: {} allocations in doStep",
            after - before
        );
    }
}

/// The borrowed-state evaluation of strategies b and c allocates nothing: single vehicles and
/// lumped blocks (series gears) of the reference train, evaluated and committed 100 times.
#[test]
fn body_set_evaluation_does_not_allocate() {
    use fmu_ltd::bodies::{BodySet, EndForce, InnerGears};
    use fmu_ltd::draft_gear::GearState;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/train4.toml");
    let sc = fmu_ltd::Scenario::load(&path).unwrap();
    let train = fmu_ltd::Train::new(&sc, false, 0.0, None);
    let skip = (train.group_rear, train.group_front);
    let sets = [
        BodySet::single_vehicles(&train, skip),
        BodySet::lumped(&train, &sc, "train4.toml", InnerGears::Series).unwrap(),
    ];
    for set in &sets {
        let s: Vec<f64> = set.blocks.iter().map(|b| train.state.s[b.first]).collect();
        let v: Vec<f64> = set.blocks.iter().map(|b| train.state.v[b.first]).collect();
        let mut gears = vec![GearState::default(); set.joints.len()];
        let ends = [EndForce {
            body: 0,
            front: false,
            force: 1e3,
        }];
        let mut out = set.forces(&train);
        let before = allocations();
        for k in 0..100 {
            set.evaluate(&train, k as f64 * 1e-3, &s, &v, &gears, &ends, &mut out);
            out.commit(&mut gears);
        }
        let after = allocations();
        assert_eq!(
            after,
            before,
            "{} bodies: {} allocations",
            set.len(),
            after - before
        );
        assert!(out.net.iter().all(|f| f.is_finite()));
    }
}
