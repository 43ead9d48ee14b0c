//! `--input-derivatives` on a system with a known coupling error: two Oscillator FMUs
//! (`master/systems/two_masses.ssd`, needs `target/fmu-test/Oscillator.fmu`, which `tools/test`
//! packs; Oscillator declares canInterpolateInputs and solves a linear input exactly) against
//! the monolithic solution: the zero-order hold's coupling error is first order in the step,
//! first-order interpolation's second order. And the flag refused where nothing can
//! interpolate.

mod common;

use std::path::{Path, PathBuf};

use common::{
    assert_replay_matches, build_cstepper, chain_ssd, monolithic, p, railcosim, read_csv, Variant,
};

fn system() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let fmu = root.join("target/fmu-test/Oscillator.fmu");
    assert!(
        fmu.is_file(),
        "{} is missing: pack the FMUs first (`cargo run --release -p tools -- package`; tools/test does)",
        fmu.display()
    );
    root.join("master/systems/two_masses.ssd")
}

/// `railcosim run two_masses.ssd --stop 2` with `args`: the largest difference of A.x and B.x
/// from the monolithic solution over the 10 ms rows (m), and the summary.
fn error(out: &Path, args: &[&str]) -> (f64, serde_json::Value) {
    let sys = system();
    let mut all = vec!["run", p(&sys), "--stop", "2", "--out", p(out)];
    all.extend_from_slice(args);
    let (ok, _, err) = railcosim(&all);
    assert!(ok, "{err}");
    let (h, rows) = read_csv(&out.join("results.csv"));
    let reference = monolithic(2.0);
    let ia = h.iter().position(|n| n == "A.x").unwrap();
    let ib = h.iter().position(|n| n == "B.x").unwrap();
    assert_eq!(rows.len(), reference.len());
    let e = rows
        .iter()
        .zip(&reference)
        .map(|(r, (a, b))| (r[ia] - a).abs().max((r[ib] - b).abs()))
        .fold(0.0, f64::max);
    let summary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (e, summary)
}

/// Fixed steps of 10, 5 and 2.5 ms (w h = 0.3 .. 0.075 at the coupled frequency 30 rad/s),
/// Gauss-Seidel and Jacobi. Halving the step quarters the interpolated run's error (order 2:
/// ratio 4, asserted 3 .. 5.5, at both halvings; measured 4.07 and 3.99 Gauss-Seidel, 4.10
/// and 4.01 Jacobi) where it halves the held one's (order 1: ratio 2, asserted 1.6 .. 2.6
/// from 5 to 2.5 ms; measured 1.99 and 2.23; Jacobi's held run at 10 ms is not yet in its
/// asymptotic range, 2.97), and at 2.5 ms the interpolation is the more accurate by 5 times
/// at least (measured 7 and 26).
#[test]
fn interpolation_makes_the_coupling_error_second_order() {
    let dir = tempfile::tempdir().unwrap();
    for order in ["gauss-seidel", "jacobi"] {
        let mut held = vec![];
        let mut interp = vec![];
        for (i, h) in ["0.01", "0.005", "0.0025"].iter().enumerate() {
            let base = ["--step", h, "--output-interval", "0.01", "--order", order];
            let out = dir.path().join(format!("{order}-{i}-held"));
            held.push(error(&out, &base).0);
            let mut with = base.to_vec();
            with.push("--input-derivatives");
            let out = dir.path().join(format!("{order}-{i}-interp"));
            interp.push(error(&out, &with).0);
        }
        println!("{order}: held {held:?}, interpolated {interp:?}");
        for k in 0..2 {
            let ri = interp[k] / interp[k + 1];
            assert!(
                (3.0..5.5).contains(&ri),
                "{order}: interpolated ratio {ri} ({interp:?})"
            );
        }
        let rh = held[1] / held[2];
        assert!(
            (1.6..2.6).contains(&rh),
            "{order}: held ratio {rh} ({held:?})"
        );
        assert!(interp[2] * 5.0 < held[2], "{order}: {held:?} vs {interp:?}");
    }
}

/// Under --step auto with derivatives the estimate is the first-order predictor's error and
/// the controller's p is 1: at the same tolerance (1e-3) the run takes a tenth of the held
/// run's steps at most (measured 1244 against 25042), its position error stays within 3 times
/// the tolerance's per-step bound on the inputs (1e-3 x the 0.1 m nominal; measured 2.4e-4 m,
/// the held run 1.25e-4 m), and every accepted estimate is within the tolerance.
#[test]
fn auto_step_with_derivatives_controls_the_predictor_error() {
    let dir = tempfile::tempdir().unwrap();
    let auto = ["--step", "auto", "--tolerance", "1e-3"];
    let (e_held, s_held) = error(&dir.path().join("held"), &auto);
    let mut with = auto.to_vec();
    with.push("--input-derivatives");
    let (e_interp, s_interp) = error(&dir.path().join("interp"), &with);
    println!(
        "held: {e_held} m in {} steps; interpolated: {e_interp} m in {} steps",
        s_held["steps"], s_interp["steps"]
    );
    let a = &s_interp["autostep"];
    assert!(a["error_peak"].as_f64().unwrap() <= 1e-3, "{a}");
    let (n_held, n_interp) = (
        s_held["steps"].as_u64().unwrap(),
        s_interp["steps"].as_u64().unwrap(),
    );
    assert!(10 * n_interp < n_held, "{n_interp} vs {n_held} steps");
    assert!(e_interp < 3.0 * 1e-3 * 0.1, "{e_interp} (held {e_held})");
}

/// CStepper (tests/cfmu) does not declare canInterpolateInputs: with no input to interpolate
/// the flag is refused, naming it and the FMUs, rather than silently running held.
#[test]
fn the_flag_is_refused_when_no_input_can_be_interpolated() {
    let dir = tempfile::tempdir().unwrap();
    build_cstepper(dir.path(), Variant::Good);
    let ssd = dir.path().join("chain.ssd");
    std::fs::write(&ssd, chain_ssd("CStepper.fmu", 1.0, 3.0)).unwrap();
    let out = dir.path().join("out");
    let (ok, _, err) = railcosim(&[
        "run",
        p(&ssd),
        "--stop",
        "0.1",
        "--step",
        "0.01",
        "--input-derivatives",
        "--out",
        p(&out),
    ]);
    assert!(!ok);
    assert!(
        err.contains("--input-derivatives")
            && err.contains("canInterpolateInputs")
            && err.contains("CStepper.fmu"),
        "{err}"
    );
}

/// A run with derivatives and rejections, replayed on its accepted steps without saving or
/// restoring any state: the same numbers bit for bit, so a rolled-back step left nothing, in
/// the FMUs (their input derivatives are in their FMU state) nor in the slopes the master
/// extrapolates with (a rejected attempt does not move the point before t).
#[test]
fn rollback_with_derivatives_leaves_no_trace() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("auto");
    let (_, summary) = error(
        &out,
        &[
            "--step",
            "auto",
            "--tolerance",
            "1e-4",
            "--input-derivatives",
        ],
    );
    assert!(
        summary["autostep"]["rejected"].as_u64().unwrap() >= 1,
        "{summary}"
    );
    // Early ones among them: B not stepped, no derivative left pending in it.
    assert!(
        summary["autostep"]["rejected_early"].as_u64().unwrap() >= 1,
        "{summary}"
    );
    assert_replay_matches(&system(), 2.0, &out, &dir.path().join("replay"), 1e-4, true);
}

/// The defaults of --step auto follow the flag: with --input-derivatives tolerance 3e-4 and
/// the largest step 2 ms (measured on strategy d, docs/master.md), without it 1e-4 and the
/// output interval (10 ms here); a given --max-step or --tolerance wins.
#[test]
fn auto_step_defaults_follow_input_derivatives() {
    let dir = tempfile::tempdir().unwrap();
    let bounds = |name: &str, extra: &[&str]| {
        let mut args = vec!["--step", "auto"];
        args.extend_from_slice(extra);
        let (_, s) = error(&dir.path().join(name), &args);
        let a = &s["autostep"];
        (
            a["tolerance"].as_f64().unwrap(),
            a["max_step"].as_f64().unwrap(),
            a["largest_step"].as_f64().unwrap(),
        )
    };
    let (tol, max, largest) = bounds("d", &["--input-derivatives"]);
    assert_eq!((tol, max), (3e-4, 2e-3));
    assert!(largest <= 2e-3 * (1.0 + 1e-12), "{largest}");
    let (tol, max, _) = bounds("h", &[]);
    assert_eq!((tol, max), (1e-4, 0.01));
    let (tol, max, _) = bounds(
        "given",
        &[
            "--input-derivatives",
            "--max-step",
            "5e-3",
            "--tolerance",
            "1e-3",
        ],
    );
    assert_eq!((tol, max), (1e-3, 5e-3));
}
