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
