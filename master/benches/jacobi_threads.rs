//! Jacobi on one thread per FMU against the sequential Jacobi: wall time per communication step
//! of (a) a chain of two plain-C CStepper FMUs (almost no work per step: what the threads'
//! meeting costs) and (b) strategy d (TrainLTD + WagonGroup from target/fmu, or `FMU_DIR`;
//! skipped when not packed), where the step is WagonGroup's. Times are `Engine::run` only
//! (no initialization); each figure is the minimum over the repetitions (the machine is
//! shared).
//!
//! Run: `cargo bench -p master --bench jacobi_threads`.

#[path = "../tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::time::Instant;

use master::engine::{Engine, Order, Setup};
use master::ssp::SystemDescription;
use master::strategy::strategy_d_system;
use master::system::{prepare_system, RunOptions};

fn setup(sys: SystemDescription, out: &Path, stop: f64, step: f64, threads: bool) -> Setup {
    let mut s = prepare_system(
        sys,
        &RunOptions {
            stop,
            step,
            out_dir: out,
            order: Order::Jacobi,
            starts: &[],
            output_interval: Some(stop),
            outputs: None,
            debug_logging: false,
            progress: false,
            strategy: None,
        },
        Instant::now(),
    )
    .unwrap();
    s.jacobi_threads = threads;
    s
}

/// Minimum wall seconds per step over `repeat` runs of each kind, run alternately.
fn per_step(
    open: &dyn Fn() -> SystemDescription,
    out: &Path,
    stop: f64,
    step: f64,
    repeat: usize,
) -> (f64, f64) {
    let mut best = [f64::INFINITY; 2];
    for _ in 0..repeat {
        for (i, threads) in [false, true].into_iter().enumerate() {
            let s = Engine::initialize(setup(open(), out, stop, step, threads))
                .unwrap()
                .run()
                .unwrap();
            best[i] = best[i].min(s.wall_s / s.steps as f64);
        }
    }
    (best[0], best[1])
}

fn fmu_dir() -> PathBuf {
    std::env::var_os("FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join("target")
                .join("fmu")
        })
}

fn main() {
    let dir = tempfile::tempdir().unwrap();
    common::build_cstepper(dir.path(), common::Variant::Good);
    let ssd = dir.path().join("chain.ssd");
    std::fs::write(&ssd, common::chain_ssd("CStepper.fmu", 1.0, 3.0)).unwrap();
    println!("Jacobi, wall time per communication step (min over repetitions)");
    println!("{:<34} {:>12} {:>12}", "system", "sequential", "threaded");
    let (seq, thr) = per_step(
        &|| SystemDescription::open(&ssd).unwrap(),
        &dir.path().join("chain"),
        20.0,
        1e-3,
        5,
    );
    println!(
        "{:<34} {:>9.2} us {:>9.2} us",
        "2 x CStepper, 20000 steps",
        seq * 1e6,
        thr * 1e6
    );
    let fmus = fmu_dir();
    if !(fmus.join("TrainLTD.fmu").is_file() && fmus.join("WagonGroup.fmu").is_file()) {
        println!(
            "strategy d skipped: no packed FMUs in {} (cargo run --release -p tools -- package)",
            fmus.display()
        );
        return;
    }
    let (seq, thr) = per_step(
        &|| strategy_d_system(&fmus).unwrap(),
        &dir.path().join("d"),
        2.0,
        1e-3,
        2,
    );
    println!(
        "{:<34} {:>9.2} us {:>9.2} us",
        "strategy d, 2000 steps of 1 ms",
        seq * 1e6,
        thr * 1e6
    );
}
