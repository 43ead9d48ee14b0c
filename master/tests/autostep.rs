//! `--step auto` on a system with a known coupling error: two Oscillator FMUs
//! (`master/systems/two_masses.ssd`, needs `target/fmu-test/Oscillator.fmu`, which `tools/test`
//! packs), against the monolithic solution of the same linear system computed here without the
//! FMUs; rollback leaves no trace; FMUs without FMU state are refused.

mod common;

use std::path::{Path, PathBuf};

use common::{
    assert_replay_matches, build_cstepper, chain_ssd, monolithic, p, railcosim, read_csv, Variant,
};
use master::engine::autostep::{read_history, AutoStep};
use master::engine::Order;
use master::strategy::{run_with, ForceDirection, Strategy, StrategyOptions};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn system() -> PathBuf {
    let fmu = root().join("target/fmu-test/Oscillator.fmu");
    assert!(
        fmu.is_file(),
        "{} is missing: pack the FMUs first (`cargo run --release -p tools -- package`; tools/test does)",
        fmu.display()
    );
    root().join("master/systems/two_masses.ssd")
}

/// `railcosim run two_masses.ssd --stop STOP` with `args`, into `out`: (header, rows,
/// summary, stderr).
fn run(
    out: &Path,
    stop: &str,
    args: &[&str],
) -> (Vec<String>, Vec<Vec<f64>>, serde_json::Value, String) {
    let sys = system();
    let mut all = vec!["run", p(&sys), "--stop", stop, "--out", p(out)];
    all.extend_from_slice(args);
    let (ok, _, err) = railcosim(&all);
    assert!(ok, "{err}");
    let (h, rows) = read_csv(&out.join("results.csv"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (h, rows, summary, err)
}

/// The largest difference of A.x and B.x from the monolithic solution, m.
fn error_against(h: &[String], rows: &[Vec<f64>], reference: &[(f64, f64)]) -> f64 {
    let ia = h.iter().position(|n| n == "A.x").unwrap();
    let ib = h.iter().position(|n| n == "B.x").unwrap();
    assert_eq!(rows.len(), reference.len(), "one row per 0.01 s");
    rows.iter()
        .zip(reference)
        .map(|(r, (a, b))| (r[ia] - a).abs().max((r[ib] - b).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn the_controller_meets_the_tolerance_and_rolls_back() {
    let dir = tempfile::tempdir().unwrap();
    let reference = monolithic(2.0);
    let mut errors = vec![];
    for (tol, name) in [("1e-2", "coarse"), ("1e-3", "fine")] {
        let out = dir.path().join(name);
        let (h, rows, summary, stderr) = run(
            &out,
            "2",
            &["--step", "auto", "--tolerance", tol, "--log-level", "debug"],
        );
        let a = &summary["autostep"];
        let tol: f64 = tol.parse().unwrap();
        // The first step is the output interval (10 ms): A's position moves ~0.03 m in it
        // (0.3 nominal units), far above both tolerances, so the controller must roll back.
        let rejected = a["rejected"].as_u64().unwrap();
        assert!(rejected >= 1, "{a}");
        // And later too, where the motion speeds up after a step that grew: not only the first
        // step's descent from 10 ms.
        let hist = std::fs::read_to_string(out.join("steps.csv")).unwrap();
        let later: u64 = hist
            .lines()
            .skip(2)
            .map(|l| l.rsplit(',').next().unwrap().parse::<u64>().unwrap())
            .sum();
        assert!(later >= 1, "no rejection after the first step");
        assert_eq!(a["forced"], 0, "{a}");
        // Every rejection is printed at --log-level debug.
        assert_eq!(
            stderr.matches("rejected the step").count() as u64,
            rejected,
            "{stderr}"
        );
        // Every accepted step's estimate is within the tolerance (the history and the peak).
        let peak = a["error_peak"].as_f64().unwrap();
        assert!(peak <= tol && peak > 0.5 * tol, "{a}");
        let hist = std::fs::read_to_string(out.join("steps.csv")).unwrap();
        let mut n = 0;
        for line in hist.lines().skip(1) {
            let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
            assert!(cells[2] <= tol, "{line}");
            n += 1;
        }
        assert_eq!(n, a["accepted"].as_u64().unwrap());
        assert_eq!(summary["steps"], a["accepted"]);
        // The step varies within its bounds and lands on the 10 ms rows.
        let (lo, hi) = (
            a["smallest_step"].as_f64().unwrap(),
            a["largest_step"].as_f64().unwrap(),
        );
        assert!(lo >= 1e-6 && hi <= 0.01 && lo < hi, "{a}");
        assert_eq!(rows.len(), 201);
        for (i, r) in rows.iter().enumerate() {
            assert!(
                (r[0] - i as f64 * 0.01).abs() < 1e-12,
                "row {i} at {}",
                r[0]
            );
        }
        errors.push((error_against(&h, &rows, &reference), rejected));
    }
    // The coupling error falls with the tolerance: a zero-order hold's error is first order in
    // h, and the controller keeps h ~ tol, so a tenth of the tolerance gives about a tenth of
    // the error (measured 0.107; asserted below 0.2).
    let (coarse, fine) = (errors[0].0, errors[1].0);
    assert!(fine < 0.2 * coarse, "{errors:?}");
    // At 1e-3 no coupling input moves more than 1e-4 m (tol x its 0.1 m nominal) in a step;
    // the positions' error from the monolithic solution stays of that order over the 2 s
    // (measured 1.25e-4 m; asserted within twice the per-step bound).
    assert!(fine < 2.0 * 1e-3 * 0.1, "{errors:?}");
}

#[test]
fn auto_is_as_accurate_as_a_fixed_step_of_its_mean_step() {
    // The error of the controlled run against that of a fixed step as long as its mean step:
    // on this system, whose coupling moves all the time, the two are alike (measured 1.25e-4
    // against 1.3e-4 m); the controller must not be worse than twice the fixed step's.
    let dir = tempfile::tempdir().unwrap();
    let reference = monolithic(2.0);
    let (h, rows, summary, _) = run(
        &dir.path().join("auto"),
        "2",
        &["--step", "auto", "--tolerance", "1e-3"],
    );
    let auto = error_against(&h, &rows, &reference);
    let mean = summary["step"].as_f64().unwrap();
    // A fixed step of the mean step (on the 10 ms grid: the multiple of 1e-5 s nearest).
    let fixed = (mean / 1e-5).round() * 1e-5;
    let fixed = format!("{}", 0.01 / (0.01 / fixed).round());
    let (hf, rf, _, _) = run(
        &dir.path().join("fixed"),
        "2",
        &["--step", &fixed, "--output-interval", "0.01"],
    );
    let fixed_err = error_against(&hf, &rf, &reference);
    assert!(
        auto < 2.0 * fixed_err,
        "auto {auto}, fixed {fixed} s: {fixed_err}"
    );
}

#[test]
fn rollback_leaves_no_trace() {
    // A run with rejections, replayed on its accepted steps without saving or restoring any
    // state: the same numbers bit for bit, so a rolled-back step left nothing in the FMUs.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("auto");
    let (_, _, summary, _) = run(&out, "1", &["--step", "auto", "--tolerance", "1e-3"]);
    assert!(summary["autostep"]["rejected"].as_u64().unwrap() >= 1);
    // Early ones too (B not stepped, only A restored): they leave no trace either.
    assert!(summary["autostep"]["rejected_early"].as_u64().unwrap() >= 1);
    assert_replay_matches(
        &system(),
        1.0,
        &out,
        &dir.path().join("replay"),
        1e-3,
        false,
    );
}

#[test]
fn jacobi_is_controlled_too() {
    let dir = tempfile::tempdir().unwrap();
    let reference = monolithic(1.0);
    let (h, rows, summary, _) = run(
        &dir.path().join("j"),
        "1",
        &["--step", "auto", "--tolerance", "1e-3", "--order", "jacobi"],
    );
    assert!(summary["autostep"]["error_peak"].as_f64().unwrap() <= 1e-3);
    // As under Gauss-Seidel (above) no coupling input moves more than tol x its 0.1 m nominal
    // = 1e-4 m in a step, but Jacobi holds both inputs from the start of the step, so the
    // lags add rather than cancel: the positions' error stays of the order of a few per-step
    // bounds (measured 6.0e-4 m over 1 s; asserted within eight).
    let e = error_against(&h, &rows, &reference);
    assert!(e < 8.0 * 1e-3 * 0.1, "{e}");
}

#[test]
fn step_bounds_that_leave_no_step_are_refused_naming_the_bound() {
    let dir = tempfile::tempdir().unwrap();
    let sys = system();
    let out = dir.path().join("out");
    let refused = |args: &[&str]| {
        let mut all = vec![
            "run",
            p(&sys),
            "--stop",
            "0.1",
            "--step",
            "auto",
            "--out",
            p(&out),
        ];
        all.extend_from_slice(args);
        let (ok, _, err) = railcosim(&all);
        assert!(!ok, "{args:?} accepted");
        err
    };
    // The output interval (10 ms) bounds the step, whatever --max-step says.
    for args in [
        &["--max-step", "0.05", "--min-step", "0.02"][..],
        &["--min-step", "0.02"][..],
    ] {
        let err = refused(args);
        assert!(
            err.contains("--min-step 0.02 s is above the output interval 0.01 s"),
            "{args:?}: {err}"
        );
    }
    let err = refused(&["--max-step", "0.004", "--min-step", "0.005"]);
    assert!(
        err.contains("--max-step 0.004 s is below --min-step 0.005 s"),
        "{err}"
    );
    // A step that rounds away next to the time.
    let err = refused(&["--min-step", "1e-15"]);
    assert!(err.contains("--min-step 1e-15 s: too small"), "{err}");
}

#[test]
fn a_max_step_above_the_output_interval_is_reduced_with_a_warning() {
    // And a stop time off the output grid is reported against the output interval, not a
    // step: under --step auto there is no fixed one.
    let dir = tempfile::tempdir().unwrap();
    let (_, rows, summary, err) = run(
        &dir.path().join("o"),
        "0.055",
        &["--step", "auto", "--max-step", "0.05"],
    );
    assert!(
        err.contains("--max-step 0.05 s is above the output interval 0.01 s"),
        "{err}"
    );
    assert_eq!(summary["autostep"]["max_step"], 0.01);
    assert!(
        err.contains(
            "--stop 0.055 s is not a multiple of the output interval 0.01 s from 0 s: the run ends at 0.05 s"
        ),
        "{err}"
    );
    assert_eq!(rows.len(), 6);
}

/// The step lengths and end times of a run's `steps.csv`, s.
fn history(out: &Path) -> Vec<(f64, f64, f64)> {
    std::fs::read_to_string(out.join("steps.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (c[0], c[1], c[2])
        })
        .collect()
}

/// `x / q` is a whole number up to the rounding of decimal multiples (relative 1e-9).
fn whole(x: f64, q: f64) -> bool {
    let n = x / q;
    (n - n.round()).abs() <= 1e-9 * n.abs().max(1.0)
}

#[test]
fn a_quantum_makes_every_step_and_every_step_end_a_whole_multiple_of_it() {
    // --step-quantum 1e-4: the controller still rolls back and varies the step (0.025-2.4 ms
    // at 1e-3 without a quantum), but every step and every step end is a whole number of
    // quanta, so an FMU that sub-steps at a divisor of the quantum keeps its sub-step. The
    // default --min-step (1e-6) is rounded up to one quantum, --max-step (10 ms) stays.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("q");
    let reference = monolithic(2.0);
    let (h, rows, summary, _) = run(
        &out,
        "2",
        &[
            "--step",
            "auto",
            "--tolerance",
            "1e-3",
            "--step-quantum",
            "1e-4",
        ],
    );
    let a = &summary["autostep"];
    assert_eq!(a["quantum"], 1e-4, "{a}");
    assert_eq!(a["min_step"], 1e-4, "{a}");
    assert_eq!(a["max_step"], 0.01, "{a}");
    assert!(a["rejected"].as_u64().unwrap() >= 1, "{a}");
    let hist = history(&out);
    assert_eq!(hist.len() as u64, a["accepted"].as_u64().unwrap());
    let mut lengths = std::collections::BTreeSet::new();
    for &(end, step, err) in &hist {
        assert!(whole(step, 1e-4) && whole(end, 1e-4), "{end} {step}");
        assert!(step >= 1e-4 * (1.0 - 1e-9), "{step}");
        // Above the tolerance only at the smallest step (forced).
        assert!(
            err <= 1e-3 || step <= 1e-4 * (1.0 + 1e-9),
            "{end} {step} {err}"
        );
        lengths.insert((step / 1e-4).round() as u64);
    }
    assert!(lengths.len() >= 3, "the step hardly varies: {lengths:?}");
    // The rows stay on the 10 ms grid, and the error stays of the order of the per-step
    // bound tol x 0.1 m (as without a quantum, above: asserted within twice it). The quantum
    // rounds the controller's steps down, but where it wants less than one quantum the step
    // is forced at one (measured: 12543 of 18820 steps, where 25042 without a quantum went
    // down to 0.025 ms), so the error could be larger than without it.
    assert_eq!(rows.len(), 201);
    let e = error_against(&h, &rows, &reference);
    assert!(e < 2.0 * 1e-3 * 0.1, "{e}");
}

#[test]
fn a_quantum_with_one_step_length_left_is_the_fixed_step() {
    // --step-quantum 2.5 ms with --min-step and --max-step 2.5 ms leaves the controller one
    // step length: the run is the fixed 2.5 ms run (every step forced, none rolled back),
    // with the same step end times (start + k q), so the same numbers up to the rounding of
    // the output points' times (0.01 k against 0.0025 (4 k): relative 1e-12 asserted).
    let dir = tempfile::tempdir().unwrap();
    let (h, rows, summary, _) = run(
        &dir.path().join("q"),
        "1",
        &[
            "--step",
            "auto",
            "--step-quantum",
            "0.0025",
            "--min-step",
            "0.0025",
            "--max-step",
            "0.0025",
        ],
    );
    let (hf, rf, _, _) = run(
        &dir.path().join("f"),
        "1",
        &["--step", "0.0025", "--output-interval", "0.01"],
    );
    assert_eq!(summary["autostep"]["rejected"], 0);
    assert_eq!(summary["steps"], 400);
    assert_eq!(h, hf);
    assert_eq!(rows.len(), rf.len());
    for (a, b) in rows.iter().zip(&rf) {
        for (x, y) in a.iter().zip(b) {
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(1e-3),
                "{a:?} against {b:?}"
            );
        }
    }
}

#[test]
fn a_quantum_that_does_not_divide_the_output_interval_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let sys = system();
    let out = dir.path().join("out");
    let refused = |args: &[&str]| {
        let mut all = vec!["run", p(&sys), "--stop", "0.1", "--out", p(&out)];
        all.extend_from_slice(args);
        let (ok, _, err) = railcosim(&all);
        assert!(!ok, "{args:?} accepted");
        err
    };
    // 3 ms into 10 ms: the output points would be unreachable.
    let err = refused(&["--step", "auto", "--step-quantum", "0.003"]);
    assert!(
        err.contains(
            "--step-quantum 0.003 s: the output interval 0.01 s is not a whole multiple of it"
        ),
        "{err}"
    );
    // Larger than the output interval.
    let err = refused(&["--step", "auto", "--step-quantum", "0.02"]);
    assert!(err.contains("is not a whole multiple of it"), "{err}");
    let err = refused(&[
        "--step",
        "auto",
        "--step-quantum",
        "0.001",
        "--max-step",
        "0.0005",
    ]);
    assert!(
        err.contains("--max-step 0.0005 s is below --step-quantum 0.001 s"),
        "{err}"
    );
    let err = refused(&["--step", "auto", "--step-quantum", "-1"]);
    assert!(
        err.contains("--step-quantum -1: must be a positive number"),
        "{err}"
    );
    let err = refused(&["--step", "0.001", "--step-quantum", "0.001"]);
    assert!(
        err.contains("--step-quantum applies to --step auto only"),
        "{err}"
    );
}

#[test]
fn a_non_finite_output_is_an_error_naming_it() {
    // A starts at 1e308 m: B's coupling force, 400 N/m times that, overflows, and B's position
    // is NaN after the first step, which no step size mends (it used to be forced at
    // --min-step to the end, an estimate of infinity every step).
    let dir = tempfile::tempdir().unwrap();
    let sys = system();
    let out = dir.path().join("out");
    let (ok, _, err) = railcosim(&[
        "run",
        p(&sys),
        "--stop",
        "0.1",
        "--step",
        "auto",
        "--start",
        "A.x0=1e308",
        "--out",
        p(&out),
    ]);
    assert!(!ok);
    assert!(
        err.contains("FMU \"B\" (Oscillator.fmu) output \"x\" is NaN after the step from t = 0 s"),
        "{err}"
    );
}

#[test]
fn an_fmu_without_fmu_state_is_refused_by_name() {
    // CStepper declares canHandleVariableCommunicationStepSize but not canGetAndSetFMUstate.
    let dir = tempfile::tempdir().unwrap();
    build_cstepper(dir.path(), Variant::Good);
    let ssd = dir.path().join("chain.ssd");
    std::fs::write(&ssd, chain_ssd("CStepper.fmu", 1.0, 3.0)).unwrap();
    let out = dir.path().join("out");
    let (ok, _, err) = railcosim(&[
        "run",
        p(&ssd),
        "--stop",
        "1",
        "--step",
        "auto",
        "--out",
        p(&out),
    ]);
    assert!(!ok);
    assert!(
        err.contains("FMU \"A\" (CStepper.fmu) does not declare canGetAndSetFMUstate"),
        "{err}"
    );
    // FMU state alone is not enough: the step varies.
    let dir2 = tempfile::tempdir().unwrap();
    build_cstepper(dir2.path(), Variant::StateWithoutVariableStep);
    let ssd2 = dir2.path().join("chain.ssd");
    std::fs::write(&ssd2, chain_ssd("CStepper.fmu", 1.0, 3.0)).unwrap();
    let (ok, _, err) = railcosim(&[
        "run",
        p(&ssd2),
        "--stop",
        "1",
        "--step",
        "auto",
        "--out",
        p(&out),
    ]);
    assert!(!ok);
    assert!(
        err.contains(
            "FMU \"A\" (CStepper.fmu) does not declare canHandleVariableCommunicationStepSize in"
        ),
        "{err}"
    );
    // The error control's options belong to --step auto.
    let (ok, _, err) = railcosim(&[
        "run",
        p(&ssd),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--tolerance",
        "1e-3",
        "--out",
        p(&out),
    ]);
    assert!(
        !ok && err.contains("--tolerance applies to --step auto only"),
        "{err}"
    );
    let (ok, _, err) = railcosim(&[
        "run",
        p(&ssd),
        "--stop",
        "1",
        "--step",
        "fast",
        "--out",
        p(&out),
    ]);
    assert!(
        !ok && err.contains("neither a number of seconds nor auto"),
        "{err}"
    );
}

#[test]
fn rollback_leaves_no_trace_in_train_ltd_and_wagon_group() {
    // As rollback_leaves_no_trace, on strategy d: TrainLTD's and WagonGroup's FMU states
    // restore everything a rejected step changed, including WagonGroup's end-of-step
    // evaluation that the next step reuses (re-done on restore). 0.4 s at a tolerance of 1e-5,
    // where the boundary forces move from the first steps on (the notch schedule starts at
    // t = 0), so that steps are rejected after the first. Held and with input derivatives
    // (part of both FMUs' states; the master's slopes come from accepted steps only).
    let fmus = common::strategy_fmu_dir();
    for derivs in [false, true] {
        rollback_in_strategy_d(&fmus, derivs);
    }
}

fn rollback_in_strategy_d(fmus: &Path, derivs: bool) {
    let dir = tempfile::tempdir().unwrap();
    fn options<'a>(out: &'a Path, fmus: &'a Path, derivs: bool) -> StrategyOptions<'a> {
        StrategyOptions {
            strategy: Strategy::D,
            out_dir: out,
            stop: 0.4,
            step: 0.01,
            force_direction: ForceDirection::Tangential,
            order: Order::GaussSeidel,
            fmu_dir: fmus,
            debug_logging: false,
            progress: false,
            progress_clock: None,
            input_derivatives: derivs,
        }
    }
    let out = dir.path().join("auto");
    let s = run_with(&options(&out, fmus, derivs), Some(&AutoStep::new(1e-5))).unwrap();
    let hist = std::fs::read_to_string(out.join("steps.csv")).unwrap();
    let later: u64 = hist
        .lines()
        .skip(2)
        .map(|l| l.rsplit(',').next().unwrap().parse::<u64>().unwrap())
        .sum();
    assert!(
        later >= 1,
        "derivatives {derivs}: no rejection after the first step: {s:?}"
    );
    // Early rejections among them (the wagon group not stepped, only TrainLTD restored).
    let early = s.autostep.as_ref().map_or(0, |a| a.rejected_early);
    assert!(
        early >= 1,
        "derivatives {derivs}: no early rejection: {s:?}"
    );
    let ends = read_history(&out.join("steps.csv")).unwrap();
    let replay = dir.path().join("replay");
    let r = run_with(
        &options(&replay, fmus, derivs),
        Some(&AutoStep {
            replay: Some(ends.clone()),
            ..AutoStep::new(1e-5)
        }),
    )
    .unwrap();
    assert_eq!(r.steps as usize, ends.len());
    let a = std::fs::read(out.join("results.csv")).unwrap();
    let b = std::fs::read(replay.join("results.csv")).unwrap();
    assert!(a == b, "derivatives {derivs}: results.csv differ");
}

#[test]
fn under_gauss_seidel_a_step_is_rejected_before_the_later_fmus_step() {
    // two_masses: A steps first, B second. A rejection for A's output x (B's input) is known
    // once A has stepped: B's step is then skipped. Jacobi steps both before any estimate.
    let dir = tempfile::tempdir().unwrap();
    let reference = monolithic(2.0);
    let (h, rows, summary, stderr) = run(
        &dir.path().join("gs"),
        "2",
        &[
            "--step",
            "auto",
            "--tolerance",
            "1e-3",
            "--log-level",
            "debug",
        ],
    );
    let a = &summary["autostep"];
    let (rejected, early) = (
        a["rejected"].as_u64().unwrap(),
        a["rejected_early"].as_u64().unwrap(),
    );
    // Both positions move alike, so A's x alone already exceeds the tolerance whenever a step
    // is too long: measured, every rejection (28 of 28) is an early one.
    assert!(early >= 1 && early <= rejected, "{a}");
    assert_eq!(
        stderr.matches("before FMU \"B\" stepped").count() as u64,
        early,
        "{stderr}"
    );
    // Each message names the deviation that rejected the step: an early one A's x.
    for line in stderr
        .lines()
        .filter(|l| l.contains("before FMU \"B\" stepped"))
    {
        assert!(
            line.contains("FMU \"A\" (Oscillator.fmu) output \"x\""),
            "{line}"
        );
    }
    // The error control is unchanged by it: accepted estimates within the tolerance, the
    // accuracy of the controller test above (within twice the per-step bound).
    assert!(a["error_peak"].as_f64().unwrap() <= 1e-3, "{a}");
    let e = error_against(&h, &rows, &reference);
    assert!(e < 2.0 * 1e-3 * 0.1, "{e}");
    let (_, _, summary, _) = run(
        &dir.path().join("j"),
        "2",
        &["--step", "auto", "--tolerance", "1e-3", "--order", "jacobi"],
    );
    let a = &summary["autostep"];
    assert!(a["rejected"].as_u64().unwrap() >= 1, "{a}");
    assert_eq!(a["rejected_early"], 0, "{a}");
}
