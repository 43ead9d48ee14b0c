//! The master against a plain-C FMU (not built with this project's export layer): loading,
//! typed start values, analytic results, Gauss-Seidel vs Jacobi lag, .ssd vs .ssp, broken FMUs.

mod common;

use common::*;

#[test]
fn info_lists_capabilities_and_variables() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::Good);
    let (ok, out, err) = railcosim(&["info", p(&fmu)]);
    assert!(ok, "{err}");
    assert!(out.contains("model name       CStepper"), "{out}");
    assert!(out.contains("canHandleVariableCommunicationStepSize") && out.contains("yes"));
    assert!(out.contains("start 0 s, stop 1 s, step 0.1 s"), "{out}");
    assert!(out.contains("Enumeration Mode {decay=1, hold=2}"), "{out}");
    let k = out.lines().find(|l| l.contains(" k ")).unwrap();
    assert!(
        k.contains("parameter") && k.contains("fixed") && k.contains("1/s") && k.contains("Real"),
        "{k}"
    );
    assert!(out.contains("variables (25)"));
}

#[test]
fn simulate_matches_the_exact_solution() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::Good);
    let csv = dir.path().join("out.csv");
    let (ok, _, err) = railcosim(&[
        "simulate",
        p(&fmu),
        "--stop",
        "1",
        "--step",
        "0.01",
        "--output-interval",
        "0.1",
        "--start",
        "k=2",
        "--start",
        "mode=decay",
        "--out",
        p(&csv),
    ]);
    assert!(ok, "{err}");
    let (h, rows) = read_csv(&csv);
    assert_eq!(
        h,
        [
            "time",
            "x",
            "y",
            "steps",
            "time",
            "x_positive",
            "z",
            "wagon[7].axle[1].right.YQ",
            "wagon[7].axle[1].curvature",
            "wagon[7].axle[1].left.YQ2m",
            "wagon[7].axle[1].right.YQ2m"
        ]
    );
    assert_eq!(rows.len(), 11, "start row + one per 0.1 s");
    for (i, r) in rows.iter().enumerate() {
        let t = i as f64 * 0.1;
        assert!((r[0] - t).abs() < 1e-12);
        // x' = -2 x, x(0) = 1, solved exactly per step: only round-off (1e-14) differs.
        assert!((r[1] - (-2.0 * t).exp()).abs() < 1e-13, "t = {t}: {}", r[1]);
        assert_eq!(r[3], 10.0 * i as f64, "steps counts doSteps");
        assert_eq!(r[5], 1.0);
    }
}

#[test]
fn simulate_with_input_table_and_hold() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::Good);
    let input = dir.path().join("in.csv");
    std::fs::write(&input, "time,u,enabled\n0,0,1\n1,2,1\n2,2,0\n").unwrap();
    let csv = dir.path().join("out.csv");
    let (ok, _, err) = railcosim(&[
        "simulate",
        p(&fmu),
        "--stop",
        "2",
        "--step",
        "0.5",
        "--input",
        p(&input),
        "--outputs",
        "u,y,enabled",
        "--out",
        p(&csv),
    ]);
    assert!(ok, "{err}");
    let (h, rows) = read_csv(&csv);
    assert_eq!(h, ["time", "u", "y", "enabled"]);
    // u is set at t before each step (linear interpolation): the row at t_k shows u(t_{k-1}).
    let u = column(&h, &rows, "u");
    assert_eq!(u, [0.0, 0.0, 1.0, 2.0, 2.0]);
    let en = column(&h, &rows, "enabled");
    assert_eq!(
        en,
        [1.0, 1.0, 1.0, 1.0, 1.0],
        "set at t = 1.5 from the hold value 1"
    );
}

#[test]
fn start_values_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::Good);
    let csv = dir.path().join("out.csv");
    for (arg, expect) in [
        ("mode=fast", "decay = 1"),
        ("k=abc", "not a finite number"),
        ("x=1", "cannot be given a start value"),
        ("nope=1", "no variable \"nope\""),
    ] {
        let (ok, _, err) = railcosim(&[
            "simulate",
            p(&fmu),
            "--stop",
            "1",
            "--step",
            "0.1",
            "--start",
            arg,
            "--out",
            p(&csv),
        ]);
        assert!(!ok);
        assert!(err.contains(expect), "{arg}: {err}");
    }
    let (ok, _, err) = railcosim(&[
        "simulate",
        p(&fmu),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--output-interval",
        "0.25",
        "--out",
        p(&csv),
    ]);
    assert!(!ok && err.contains("not an integer multiple"), "{err}");
}

#[test]
fn missing_symbols_are_named_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::MissingDoStep);
    let csv = dir.path().join("out.csv");
    let (ok, _, err) = railcosim(&[
        "simulate",
        p(&fmu),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--out",
        p(&csv),
    ]);
    assert!(!ok);
    assert!(
        err.contains(
            "lacks 2 of the 34 FMI 2.0 Co-Simulation functions: fmi2DoStep, fmi2CancelStep"
        ),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn wrong_guid_is_a_named_error_with_the_fmus_log() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::WrongGuid);
    let csv = dir.path().join("out.csv");
    let (ok, _, err) = railcosim(&[
        "simulate",
        p(&fmu),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--out",
        p(&csv),
    ]);
    assert!(!ok);
    assert!(
        err.contains("[CStepper] error: wrong GUID {c5e1a7d2-0000-4000-8000-cstepper9999}"),
        "the FMU's log line, through the C shim: {err}"
    );
    assert!(err.contains("fmi2Instantiate returned NULL"), "{err}");
}

#[test]
fn fmi2_error_stops_with_fmu_call_and_time() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::Good);
    let csv = dir.path().join("out.csv");
    let (ok, _, err) = railcosim(&[
        "simulate",
        p(&fmu),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--start",
        "fail_at=0.35",
        "--out",
        p(&csv),
    ]);
    assert!(!ok);
    assert!(
        err.contains("[CStepper] error: fail_at reached at t = 0.4"),
        "{err}"
    );
    assert!(err.contains("FMU \"CStepper\" (CStepper.fmu): fmi2DoStep returned fmi2Error at t = 0.30000000000000004 s"), "{err}");
    let (_, rows) = read_csv(&csv);
    assert_eq!(rows.len(), 4, "rows up to the failure are kept");
}

fn chain_run(
    dir: &std::path::Path,
    system: &std::path::Path,
    order: &str,
    name: &str,
) -> (Vec<String>, Vec<Vec<f64>>, serde_json::Value) {
    let out = dir.join(name);
    let (ok, _, err) = railcosim(&[
        "run",
        p(system),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--order",
        order,
        "--output-interval",
        "0.1",
        "--out",
        p(&out),
    ]);
    assert!(ok, "{err}");
    let (h, rows) = read_csv(&out.join("results.csv"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (h, rows, summary)
}

#[test]
fn direct_feedthrough_chain_lags_zero_steps_gauss_seidel_one_step_jacobi() {
    let dir = tempfile::tempdir().unwrap();
    build_cstepper(dir.path(), Variant::Good);
    let ssd = dir.path().join("chain.ssd");
    std::fs::write(&ssd, chain_ssd("CStepper.fmu", 1.0, 3.0)).unwrap();
    let (h, gs, summary) = chain_run(dir.path(), &ssd, "gauss-seidel", "gs");
    let (ok, _, err) = railcosim(&[
        "run",
        p(&ssd),
        "--stop",
        "0.1",
        "--step",
        "0.1",
        "--out",
        p(&dir.path().join("quiet")),
    ]);
    assert!(
        ok && !err.contains("do not agree"),
        "a chain agrees in Initialization Mode: {err}"
    );
    assert_eq!(&h[..4], ["time", "A.x", "A.y", "A.steps"]);
    assert!(
        h.contains(&"B.u".to_string()),
        "connected inputs are written: {h:?}"
    );
    let (ax, by) = (column(&h, &gs, "A.x"), column(&h, &gs, "B.y"));
    for k in 0..ax.len() {
        assert_eq!(
            by[k], ax[k],
            "Gauss-Seidel: B.y(t_k) = A.x(t_k) exactly, k = {k}"
        );
    }
    let (hj, jac, _) = chain_run(dir.path(), &ssd, "jacobi", "jac");
    let (ax, by) = (column(&hj, &jac, "A.x"), column(&hj, &jac, "B.y"));
    assert_eq!(by[0], ax[0], "initialization propagates A.x(0) into B.u");
    for k in 1..ax.len() {
        assert_eq!(by[k], ax[k - 1], "Jacobi: B.y(t_k) = A.x(t_(k-1)), k = {k}");
    }
    assert_eq!(summary["strategy"], "chain");
    assert_eq!(summary["steps"], 10);
    assert_eq!(summary["step"], 0.1);
    // Each CStepper declares bodies = 3 and dofs = 7: the summary sums them over the FMUs.
    assert_eq!(
        (summary["bodies"].as_i64(), summary["dofs"].as_i64()),
        (Some(6), Some(14)),
        "{summary}"
    );
    // The railway summary sees every communication point (all of them are rows here: output
    // interval = step). CStepper's wagon 7: leading-wheelset curvature u - 0.5, left YQ2m
    // x (1 - x), right YQ2m u. A (u = 0): one right-hand curve, outer = left wheel. B (u = A.x,
    // from 1 down through 0.5 at t = ln 2): a left-hand curve (outer = right, peak = max u), then
    // a right-hand one (outer = left). Computed here from the written columns.
    let col = |c: &str, v: &str| column(&h, &gs, &format!("{c}.wagon[7].axle[1].{v}"));
    let peak = |k: &[f64], yq: &[f64], positive: bool| {
        k.iter()
            .zip(yq)
            .filter(|(k, _)| if positive { **k > 0.0 } else { **k < 0.0 })
            .fold(f64::NEG_INFINITY, |m, (_, v)| m.max(*v))
    };
    let (ka, la) = (col("A", "curvature"), col("A", "left.YQ2m"));
    let (kb, lb, rb) = (
        col("B", "curvature"),
        col("B", "left.YQ2m"),
        col("B", "right.YQ2m"),
    );
    assert!(kb[0] > 0.0 && *kb.last().unwrap() < 0.0, "{kb:?}");
    let expected = [
        ("A.wagon7", "curve1", peak(&ka, &la, false)),
        ("B.wagon7", "curve1", peak(&kb, &rb, true)),
        ("B.wagon7", "curve2", peak(&kb, &lb, false)),
    ];
    for (wagon, curve, want) in expected {
        let got = summary["peak_yq"][wagon][curve].as_f64().unwrap();
        // 2e-16 relative: serde_json's default float parser (reading the file back here) may be
        // one ulp off; the file holds the shortest round-trip text.
        assert!(
            (got - want).abs() <= 2e-16 * want.abs(),
            "{wagon} {curve}: {got} vs {want} ({summary})"
        );
    }
    assert_eq!(summary["peak_yq"]["A.wagon7"].as_object().unwrap().len(), 1);
    assert_eq!(summary["peak_yq"]["B.wagon7"].as_object().unwrap().len(), 2);
    assert!(summary["wall_s"].as_f64().unwrap() >= 0.0 && summary["rt_factor"].as_f64().is_some());
}

#[test]
fn loose_ssd_and_ssp_archive_give_identical_results() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::Good);
    let ssd = dir.path().join("chain.ssd");
    std::fs::write(&ssd, chain_ssd("CStepper.fmu", 1.0, 3.0)).unwrap();
    let ssp = dir.path().join("chain.ssp");
    pack_ssp(
        &ssp,
        &chain_ssd("resources/CStepper.fmu", 1.0, 3.0),
        &[("CStepper.fmu", &fmu)],
    );
    let (h1, r1, _) = chain_run(dir.path(), &ssd, "gauss-seidel", "ssd");
    let (h2, r2, _) = chain_run(dir.path(), &ssp, "gauss-seidel", "ssp");
    assert_eq!(h1, h2);
    assert_eq!(r1, r2);
    let a = std::fs::read(dir.path().join("ssd/results.csv")).unwrap();
    let b = std::fs::read(dir.path().join("ssp/results.csv")).unwrap();
    assert_eq!(a, b, "byte for byte");
}

#[test]
fn system_errors_name_the_file_line_and_connector() {
    let dir = tempfile::tempdir().unwrap();
    build_cstepper(dir.path(), Variant::Good);
    let ssd = dir.path().join("bad.ssd");
    let out = dir.path().join("o");
    // A connector typed Integer for the Real variable u.
    std::fs::write(
        &ssd,
        chain_ssd("CStepper.fmu", 1.0, 3.0).replacen(
            r#"name="u" kind="input"><ssc:Real/>"#,
            r#"name="u" kind="input"><ssc:Integer/>"#,
            1,
        ),
    )
    .unwrap();
    let (ok, _, err) = railcosim(&[
        "run",
        p(&ssd),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--out",
        p(&out),
    ]);
    assert!(!ok);
    assert!(
        err.contains("bad.ssd: line 7: connector A.u: type Integer but the FMU variable is Real"),
        "{err}"
    );
    // An unknown parameter.
    std::fs::write(
        &ssd,
        chain_ssd("CStepper.fmu", 1.0, 3.0).replacen(r#"name="k""#, r#"name="kk""#, 1),
    )
    .unwrap();
    let (ok, _, err) = railcosim(&[
        "run",
        p(&ssd),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--out",
        p(&out),
    ]);
    assert!(
        !ok && err.contains("parameter \"kk\"") && err.contains("line 17"),
        "{err}"
    );
    // A missing FMU.
    std::fs::write(&ssd, chain_ssd("nowhere.fmu", 1.0, 3.0)).unwrap();
    let (ok, _, err) = railcosim(&[
        "run",
        p(&ssd),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--out",
        p(&out),
    ]);
    assert!(
        !ok && err.contains("component A") && err.contains("nowhere.fmu"),
        "{err}"
    );
}

#[test]
fn fmi2_warning_is_logged_and_the_run_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::Good);
    let csv = dir.path().join("out.csv");
    let (ok, _, err) = railcosim(&[
        "simulate",
        p(&fmu),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--start",
        "k=-1",
        "--out",
        p(&csv),
    ]);
    assert!(ok, "{err}");
    assert!(
        err.contains("[CStepper] warning: k = -1 <= 0: x grows"),
        "{err}"
    );
    assert!(err.contains("FMU \"CStepper\" (CStepper.fmu): fmi2SetReal (k) returned fmi2Warning at t = 0 s; continuing"), "{err}");
    let (h, rows) = read_csv(&csv);
    let x = column(&h, &rows, "x");
    // k = -1 kept: x' = x, x(1) = e (exact per step, round-off only).
    assert!((x[10] - 1f64.exp()).abs() < 1e-13, "{}", x[10]);
}

#[test]
fn initialization_loop_without_agreement_warns_and_runs() {
    let dir = tempfile::tempdir().unwrap();
    build_cstepper(dir.path(), Variant::Good);
    // A.z = A.u / 2 + 1 feeds B.u and B.z feeds A.u: the loop's fixed point z = 2 is approached
    // by halving the error each pass, so 5 passes cannot reach a relative 1e-9.
    let conn = |n: &str| {
        format!(
            r#"<ssd:Component name="{n}" source="CStepper.fmu"><ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector><ssd:Connector name="z" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors></ssd:Component>"#
        )
    };
    let ssd = format!(
        r#"<?xml version="1.0"?><ssd:SystemStructureDescription {NS} version="1.0" name="loop"><ssd:System name="s"><ssd:Elements>{}{}</ssd:Elements><ssd:Connections><ssd:Connection startElement="A" startConnector="z" endElement="B" endConnector="u"/><ssd:Connection startElement="B" startConnector="z" endElement="A" endConnector="u"/></ssd:Connections></ssd:System></ssd:SystemStructureDescription>"#,
        conn("A"),
        conn("B")
    );
    let path = dir.path().join("loop.ssd");
    std::fs::write(&path, ssd).unwrap();
    let out = dir.path().join("o");
    let (ok, _, err) = railcosim(&[
        "run",
        p(&path),
        "--stop",
        "0.2",
        "--step",
        "0.1",
        "--out",
        p(&out),
    ]);
    assert!(ok, "{err}");
    assert!(
        err.contains("connected values do not agree after 5 passes (relative tolerance 1e-9)"),
        "{err}"
    );
    assert!(err.contains("in A.z") || err.contains("in B.z"), "{err}");
    let (h, rows) = read_csv(&out.join("results.csv"));
    let z = column(&h, &rows, "A.z");
    assert!(
        (z[0] - 2.0).abs() < 0.1 && z[0] != 2.0,
        "near the fixed point, not on it: {}",
        z[0]
    );
}

// --- the FMI paths third-party FMUs take (issue 11) -------------------------------------------

#[test]
fn an_fmu_that_ends_the_simulation_ends_the_run_at_its_time() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::Good);
    let csv = dir.path().join("out.csv");
    let summary = dir.path().join("summary.json");
    let (ok, _, err) = railcosim(&[
        "simulate",
        p(&fmu),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--start",
        "end_at=0.35",
        "--out",
        p(&csv),
        "--summary",
        p(&summary),
    ]);
    assert!(ok, "a model's end is not a failure: {err}");
    assert!(
        err.contains("ended the simulation at t = 0.35 s") && err.contains("after 3 full step(s)"),
        "{err}"
    );
    assert!(
        err.contains("end_at = 0.35 reached"),
        "the FMU's reason is shown: {err}"
    );
    let (_, rows) = read_csv(&csv);
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(
        times.len(),
        5,
        "0, 0.1, 0.2, 0.3 and the end row: {times:?}"
    );
    assert_eq!(times[4], 0.35);
    // x' = -x from x = 1, advanced exactly to end_at: only round-off differs.
    assert!(
        (rows[4][1] - (-0.35f64).exp()).abs() < 1e-13,
        "{}",
        rows[4][1]
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(s["steps"], 3);
    assert!(
        (s["simulated_s"].as_f64().unwrap() - 0.35).abs() < 1e-12,
        "{s}"
    );
}

#[test]
fn a_discard_without_terminated_is_an_error_naming_the_fmu_and_time() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::Good);
    let (ok, _, err) = railcosim(&[
        "simulate",
        p(&fmu),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--start",
        "discard_at=0.25",
        "--out",
        p(&dir.path().join("out.csv")),
    ]);
    assert!(!ok);
    assert!(
        err.contains("(CStepper.fmu): fmi2DoStep returned fmi2Discard at t = 0.2 s")
            && err.contains("the step to t = 0.3")
            && err.contains("did not end the simulation"),
        "{err}"
    );
}

/// FMI 2.0 forbids fmi2Terminate in Initialization Mode: when B fails to enter it, A (already
/// in Initialization Mode) is freed without fmi2Terminate, and only B's error is reported.
#[test]
fn terminate_is_never_called_in_initialization_mode() {
    let dir = tempfile::tempdir().unwrap();
    build_cstepper(dir.path(), Variant::Good);
    let ssd = dir.path().join("chain.ssd");
    std::fs::write(&ssd, chain_ssd("CStepper.fmu", 1.0, 3.0)).unwrap();
    let (ok, _, err) = railcosim(&[
        "run",
        p(&ssd),
        "--stop",
        "0.2",
        "--step",
        "0.1",
        "--start",
        "B.fail_at=0",
        "--out",
        p(&dir.path().join("out")),
    ]);
    assert!(!ok);
    assert!(
        err.contains("failing in fmi2EnterInitializationMode")
            && err.contains("fmi2EnterInitializationMode returned fmi2Error"),
        "{err}"
    );
    assert!(
        !err.contains("fmi2Terminate"),
        "no fmi2Terminate in Initialization Mode: {err}"
    );
}

/// The master's own logger callback: NULL instance name, category and message, fmi2Pending, an
/// out-of-range status, non-UTF-8 bytes and printf arguments, all shown, none aborting.
#[test]
fn odd_logger_calls_are_shown_and_do_not_abort() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::Good);
    let (ok, _, err) = railcosim(&[
        "simulate",
        p(&fmu),
        "--stop",
        "0.1",
        "--step",
        "0.1",
        "--start",
        "odd_logs=1",
        "--out",
        p(&dir.path().join("out.csv")),
    ]);
    assert!(ok, "{err}");
    for want in [
        "[(null)] info: odd 1: NULL instance name\n",
        "] info: odd 2: NULL category (category (null))\n",
        "] info: (null)\n",
        "] info: odd 4: status fmi2Pending (fmi2Pending)\n",
        "] warning: odd 5: status 42 (invalid status 42)\n",
        "] warning: odd 6: caf\u{FFFD} \u{FFFD} (Latin-1 bytes)\n",
        "] info: odd 7: 42 args 3.142\n",
    ] {
        assert!(err.contains(want), "missing {want:?} in\n{err}");
    }
}

#[test]
fn an_input_column_must_be_an_input_or_a_tunable_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::Good);
    let input = dir.path().join("in.csv");
    // rate is a tunable calculated parameter: FMI 2.0 does not let an importer set it.
    std::fs::write(&input, "time,u,rate\n0,0,1\n1,1,2\n").unwrap();
    let csv = dir.path().join("out.csv");
    let (ok, _, err) = railcosim(&[
        "simulate",
        p(&fmu),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--input",
        p(&input),
        "--out",
        p(&csv),
    ]);
    assert!(!ok);
    assert!(
        err.contains("column \"rate\"")
            && err.contains("causality calculatedParameter and variability tunable")
            && err.contains("inputs and tunable parameters only"),
        "{err}"
    );
    assert!(
        !err.contains("fmi2SetReal"),
        "refused up front, not at the first step: {err}"
    );
}

/// The chain A.x -> B.u with units on the two connectors, `ssd:Units` and optionally
/// suppressUnitConversion.
fn unit_chain(from: &str, to: &str, units: &str, suppress: bool) -> String {
    let ssd = chain_ssd("CStepper.fmu", 1.0, 3.0)
        .replacen(
            r#"<ssd:Connector name="x" kind="output"><ssc:Real/>"#,
            &format!(r#"<ssd:Connector name="x" kind="output"><ssc:Real unit="{from}"/>"#),
            1,
        )
        .replacen(
            "<ssd:Connector name=\"u\" kind=\"input\"><ssc:Real/>",
            "@@U@@",
            1,
        )
        .replacen(
            "<ssd:Connector name=\"u\" kind=\"input\"><ssc:Real/>",
            &format!(r#"<ssd:Connector name="u" kind="input"><ssc:Real unit="{to}"/>"#),
            1,
        )
        .replacen(
            "@@U@@",
            "<ssd:Connector name=\"u\" kind=\"input\"><ssc:Real/>",
            1,
        )
        .replace(
            "</ssd:Enumerations>",
            &format!("</ssd:Enumerations>\n  <ssd:Units>{units}</ssd:Units>"),
        );
    if suppress {
        ssd.replace(
            r#"endConnector="u"/>"#,
            r#"endConnector="u" suppressUnitConversion="true"/>"#,
        )
    } else {
        ssd
    }
}

const SPEED_UNITS: &str = r#"<ssc:Unit name="km/h"><ssc:BaseUnit m="1" s="-1" factor="0.2777777777777778"/></ssc:Unit><ssc:Unit name="m/s"><ssc:BaseUnit m="1" s="-1"/></ssc:Unit><ssc:Unit name="N"><ssc:BaseUnit kg="1" m="1" s="-2"/></ssc:Unit>"#;

fn column(h: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = h.iter().position(|c| c == name).unwrap();
    rows.iter().map(|r| r[i]).collect()
}

#[test]
fn a_km_per_h_to_m_per_s_connection_converts() {
    let dir = tempfile::tempdir().unwrap();
    build_cstepper(dir.path(), Variant::Good);
    let ssd = dir.path().join("units.ssd");
    // A's x is declared in km/h, B's u in m/s: B receives x / 3.6.
    std::fs::write(&ssd, unit_chain("km/h", "m/s", SPEED_UNITS, false)).unwrap();
    let (h, rows, _) = chain_run(dir.path(), &ssd, "gauss-seidel", "conv");
    let (x, u) = (column(&h, &rows, "A.x"), column(&h, &rows, "B.u"));
    for (x, u) in x.iter().zip(&u) {
        // One multiplication by the factor 0.2777...8 (1/3.6 rounded): within 2 ulp of x / 3.6.
        assert!(
            (u - x / 3.6).abs() <= 4e-16 * x.abs(),
            "u = {u}, x / 3.6 = {}",
            x / 3.6
        );
    }
    assert!(x.iter().any(|&v| v != 0.0), "x is not trivially zero");

    // suppressUnitConversion: the value passes as is.
    std::fs::write(&ssd, unit_chain("km/h", "m/s", SPEED_UNITS, true)).unwrap();
    let (h, rows, _) = chain_run(dir.path(), &ssd, "gauss-seidel", "suppressed");
    assert_eq!(column(&h, &rows, "A.x"), column(&h, &rows, "B.u"));
}

#[test]
fn incompatible_units_are_refused_and_undefined_ones_warned() {
    let dir = tempfile::tempdir().unwrap();
    build_cstepper(dir.path(), Variant::Good);
    let ssd = dir.path().join("units.ssd");
    std::fs::write(&ssd, unit_chain("N", "m/s", SPEED_UNITS, false)).unwrap();
    let out = dir.path().join("out");
    let args = |ssd: &std::path::Path| {
        railcosim(&[
            "run",
            p(ssd),
            "--stop",
            "0.2",
            "--step",
            "0.1",
            "--out",
            p(&out),
        ])
    };
    let (ok, _, err) = args(&ssd);
    assert!(!ok);
    assert!(
        err.contains("connection A.x -> B.u")
            && err.contains("\"N\" and \"m/s\" are of different dimensions"),
        "{err}"
    );
    // A unit the .ssd does not define: a warning naming it, no conversion.
    std::fs::write(&ssd, unit_chain("mph", "m/s", SPEED_UNITS, false)).unwrap();
    let (ok, _, err) = args(&ssd);
    assert!(ok, "{err}");
    assert!(
        err.contains("unit \"mph\" is not defined in ssd:Units"),
        "{err}"
    );
    let (h, rows) = read_csv(&out.join("results.csv"));
    assert_eq!(column(&h, &rows, "A.x"), column(&h, &rows, "B.u"));
}

/// fmi2SetupExperiment gets DefaultExperiment.tolerance (as fmpy passes it) and the stop time.
#[test]
fn setup_experiment_passes_the_default_tolerance_and_the_stop_time() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_cstepper(dir.path(), Variant::Good);
    let csv = dir.path().join("out.csv");
    let (ok, _, err) = railcosim(&[
        "simulate",
        p(&fmu),
        "--stop",
        "0.5",
        "--step",
        "0.1",
        "--outputs",
        "setup.tolerance,setup.stop",
        "--out",
        p(&csv),
    ]);
    assert!(ok, "{err}");
    let (h, rows) = read_csv(&csv);
    assert_eq!(h, ["time", "setup.tolerance", "setup.stop"]);
    assert_eq!((rows[0][1], rows[0][2]), (1e-6, 0.5));
}
