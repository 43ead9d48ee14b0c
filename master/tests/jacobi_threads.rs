//! Jacobi on one thread per FMU gives the sequential Jacobi's results bit for bit: on the C
//! test FMU chain, and on strategy d (TrainLTD + WagonGroup, the packed FMUs of
//! `target/fmu`, which `tools/test` packs before the Rust tests).

mod common;

use std::path::{Path, PathBuf};
use std::time::Instant;

use master::engine::{Engine, Order, Setup};
use master::railway::RailwaySummary;
use master::ssp::SystemDescription;
use master::strategy::{result_columns, strategy_d_system};
use master::system::{prepare_system, RunOptions};

/// The run of `sys` under Jacobi (threaded or not) into `out`, every step recorded.
fn jacobi_setup(
    sys: SystemDescription,
    out: &Path,
    stop: f64,
    step: f64,
    outputs: Option<&[String]>,
    threads: bool,
) -> Setup {
    let mut setup = prepare_system(
        sys,
        &RunOptions {
            stop,
            step,
            out_dir: out,
            order: Order::Jacobi,
            starts: &[],
            output_interval: Some(step),
            outputs,
            debug_logging: false,
            progress: false,
            strategy: None,
        },
        Instant::now(),
    )
    .unwrap();
    setup.jacobi_threads = threads;
    setup
}

/// Runs `sys` under Jacobi (threaded or not) into `out`; returns results.csv's text and the
/// summary's peak_yq.
fn jacobi(
    sys: SystemDescription,
    out: &Path,
    stop: f64,
    step: f64,
    outputs: Option<&[String]>,
    threads: bool,
) -> (String, String) {
    let mut setup = jacobi_setup(sys, out, stop, step, outputs, threads);
    setup.observer = Some(Box::new(RailwaySummary::new()));
    let summary = Engine::initialize(setup).unwrap().run().unwrap();
    (
        std::fs::read_to_string(out.join("results.csv")).unwrap(),
        serde_json::to_string(&summary.peak_yq).unwrap(),
    )
}

/// The C test FMU chain (two CStepper instances) in `dir`: its system file.
fn c_chain(dir: &Path) -> PathBuf {
    common::build_cstepper(dir, common::Variant::Good);
    let ssd = dir.join("chain.ssd");
    std::fs::write(&ssd, common::chain_ssd("CStepper.fmu", 1.0, 3.0)).unwrap();
    ssd
}

#[test]
fn threaded_jacobi_equals_sequential_on_the_c_chain() {
    let dir = tempfile::tempdir().unwrap();
    let ssd = c_chain(dir.path());
    let open = || SystemDescription::open(&ssd).unwrap();
    let seq = jacobi(open(), &dir.path().join("seq"), 1.0, 0.01, None, false);
    let thr = jacobi(open(), &dir.path().join("thr"), 1.0, 0.01, None, true);
    assert_eq!(seq.0.lines().count(), 102, "header + 101 rows");
    // The one-step lag of Jacobi is there in both (B.u(t_k) = A.x(t_(k-1))): the files are
    // not trivially equal.
    assert_eq!(seq.0, thr.0, "results.csv differ");
    assert_eq!(seq.1, thr.1, "peak_yq differ");
}

#[test]
fn threaded_jacobi_equals_sequential_on_strategy_d() {
    let fmus = common::strategy_fmu_dir();
    let dir = tempfile::tempdir().unwrap();
    let md = master::fmu::Fmu::open(&fmus.join("WagonGroup.fmu"))
        .unwrap()
        .description
        .clone();
    let outputs: Vec<String> = result_columns(&md)
        .unwrap()
        .into_iter()
        .map(|n| format!("wagons.{n}"))
        .chain(["train.group.front.force".to_string()])
        .collect();
    // 0.1 s at 1 ms: 100 communication steps, every one a row; the boundary forces and the
    // wheel forces move from the first step on (the train's notch schedule starts at t = 0).
    let run = |name: &str, threads: bool| {
        jacobi(
            strategy_d_system(&fmus).unwrap(),
            &dir.path().join(name),
            0.1,
            0.001,
            Some(&outputs),
            threads,
        )
    };
    let seq = run("seq", false);
    let thr = run("thr", true);
    assert_eq!(seq.0.lines().count(), 102, "header + 101 rows");
    let rows: Vec<&str> = seq.0.lines().collect();
    let values = |row: &str| row.split_once(',').unwrap().1.to_string();
    assert_ne!(values(rows[2]), values(rows[101]), "the state moves");
    assert_eq!(seq.0, thr.0, "results.csv differ");
    assert_eq!(seq.1, thr.1, "peak_yq differ");
}

/// An observer that panics at its 20th communication point.
struct PanickingObserver(u32);

impl master::engine::Observer for PanickingObserver {
    fn watch(
        &mut self,
        _components: &[(&str, &model_description::ModelDescription)],
    ) -> anyhow::Result<Vec<(usize, String)>> {
        Ok(Vec::new())
    }
    fn observe(&mut self, _t: f64, _values: &[f64]) {
        self.0 += 1;
        if self.0 == 20 {
            panic!("observer fails on purpose");
        }
    }
    fn finish(&mut self, _summary: &mut master::output::Summary) {}
}

/// A panic on the loop's thread while the workers wait at the gate is reported as that panic,
/// not a run that never ends (the workers are released when the loop's thread unwinds). The
/// run is in a thread of its own so that a hang fails the test after 60 s instead of blocking.
#[test]
fn a_panic_on_the_loop_thread_ends_a_threaded_run() {
    let dir = tempfile::tempdir().unwrap();
    let ssd = c_chain(dir.path());
    let out = dir.path().join("out");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let sys = SystemDescription::open(&ssd).unwrap();
            let mut setup = jacobi_setup(sys, &out, 1.0, 0.01, None, true);
            setup.observer = Some(Box::new(PanickingObserver(0)));
            let _ = Engine::initialize(setup).unwrap().run();
        }));
        let _ = tx.send(run.is_err());
    });
    let panicked = rx
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("the threaded run hung after a panic on the loop's thread");
    assert!(panicked, "the observer's panic was not raised");
}
