//! The step loop does not allocate: the master's heap allocations during `Engine::run` do not
//! grow with the number of steps (the C test FMU allocates with its own calloc, not through
//! this counter).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

use master::engine::{Engine, Order, Setup};
use master::railway::RailwaySummary;
use master::system::{prepare, RunOptions};

/// Allocations during `Engine::run` of the chain for `steps` steps of 1 ms, recording every
/// `every` steps; with `railway`, under the threaded Jacobi with the railway summary watching
/// CStepper's wagon outputs at every step.
fn allocations(dir: &std::path::Path, steps: u64, every: u64, railway: bool) -> u64 {
    let ssd = dir.join("chain.ssd");
    std::fs::write(&ssd, common::chain_ssd("CStepper.fmu", 1.0, 3.0)).unwrap();
    let out = dir.join(format!("o{steps}{railway}"));
    let stop = steps as f64 * 1e-3;
    let setup = prepare(
        &ssd,
        &RunOptions {
            stop,
            step: 1e-3,
            out_dir: &out,
            order: if railway {
                Order::Jacobi
            } else {
                Order::GaussSeidel
            },
            starts: &[],
            output_interval: Some(every as f64 * 1e-3),
            outputs: None,
            debug_logging: false,
            progress: false,
            strategy: None,
        },
    )
    .unwrap();
    let setup = Setup {
        observer: railway
            .then(|| Box::new(RailwaySummary::new()) as Box<dyn master::engine::Observer>),
        jacobi_threads: true,
        ..setup
    };
    let engine = Engine::initialize(setup).unwrap();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let s = engine.run().unwrap();
    let n = ALLOCATIONS.load(Ordering::Relaxed) - before;
    assert_eq!(s.steps, steps);
    n
}

#[test]
fn step_loop_does_not_allocate() {
    let dir = tempfile::tempdir().unwrap();
    common::build_cstepper(dir.path(), common::Variant::Good);
    // Rows every 10 steps: 10x more steps also means 10x more rows through the writer thread.
    let short = allocations(dir.path(), 2_000, 10, false);
    let long = allocations(dir.path(), 20_000, 10, false);
    // Fixed costs only (thread start, summary, terminate); a per-step or per-row allocation
    // would add at least 18 000 or 1 800.
    assert!(
        long <= short + 20,
        "{short} allocations for 2000 steps, {long} for 20000"
    );
    // Under the threaded Jacobi with the railway summary watching CStepper's wagon outputs:
    // the threads start once per run and the summary's curves are reserved before it, so
    // again fixed costs only. (One test: the counter is process-wide, so a second test running
    // in parallel would count into this one.)
    let short = allocations(dir.path(), 2_000, 10, true);
    let long = allocations(dir.path(), 20_000, 10, true);
    assert!(
        long <= short + 20,
        "threaded Jacobi + railway summary: {short} allocations for 2000 steps, {long} for 20000"
    );
}
