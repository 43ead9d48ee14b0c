//! Convergence study that justifies `solver.max_step`'s default (1 ms): over two windows of the
//! reference run (the group entering curve 1 under traction, 0-20 s: 4, 2 and 1 ms against
//! 0.1 ms; the change from traction to dynamic brake with its slack run-in, 105-165 s: 1 and
//! 0.5 ms against 0.25 ms), the boundary forces and speeds converge pointwise. The full 260 s
//! is printed by the release bench.

mod common;

use fmu_ltd::Train;

/// (t, front force, rear force, v120) every 0.1 s over `window` s from the train's state.
fn samples(mut t: Train, max_step: f64, window: f64) -> Vec<[f64; 3]> {
    let n = (window / 0.1).round() as usize;
    let (r, f) = (t.group_rear, t.group_front);
    (0..n)
        .map(|_| {
            t.advance(0.1, max_step).unwrap();
            [t.state.f_coupler[f], t.state.f_coupler[r - 1], t.state.v[f]]
        })
        .collect()
}

fn study(start: Train, window: f64, label: &str) {
    let fine = samples(start.clone(), 1e-4, window);
    let peak = fine
        .iter()
        .map(|x| x[0].abs().max(x[1].abs()))
        .fold(0.0, f64::max);
    let mut last = f64::INFINITY;
    for dt in [4e-3, 2e-3, 1e-3] {
        let c = samples(start.clone(), dt, window);
        let df = c
            .iter()
            .zip(&fine)
            .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
            .fold(0.0, f64::max);
        let dv = c
            .iter()
            .zip(&fine)
            .map(|(a, b)| (a[2] - b[2]).abs())
            .fold(0.0, f64::max);
        println!("{label}: max_step {dt:e}: force error {:.3} % of peak {:.0} kN, speed error {dv:.2e} m/s", 100.0 * df / peak, peak / 1e3);
        // Errors shrink as the step shrinks (first-order scheme).
        assert!(df < last, "{label}: no convergence at {dt}");
        last = df;
        if dt == 1e-3 {
            // The default: boundary forces within 0.5 % of their peak, speed within 1 mm/s
            // (validation.md asks 2 % / 0.01 m/s of the co-simulation at 0.1 ms; the train's own
            // step must be well inside that).
            assert!(
                df < 0.005 * peak,
                "{label}: force error {df} N at the default step"
            );
            assert!(
                dv < 1e-3,
                "{label}: speed error {dv} m/s at the default step"
            );
        }
    }
}

#[test]
fn default_max_step_converged_entering_curve_1() {
    let t = Train::new(&common::reference(), false, 0.0, None);
    study(t, 20.0, "0-20 s");
}

/// validation.md, "Convergence over the whole reference run", over the window that holds the
/// run-in (the notches drop at 110-130 s and the dynamic brake builds from 140 s; the slack
/// closes through the train until ~155 s): from the 1 ms run's state at 105 s, the boundary
/// coupler forces (116, 120) and the group's speeds at 1 ms and 0.5 ms against 0.25 ms over
/// 105-165 s. Required: within 2 % of the peak force and 0.005 m/s, and shrinking with the
/// step. With the old data (the envelopes coinciding over 11.9-18.8 mm, elastic slack impacts)
/// this fails (checked: 52 % of the peak at 1 ms). The full 260 s is the release bench's.
#[test]
fn boundary_forces_converge_through_the_run_in() {
    let mut start = Train::new(&common::reference(), false, 0.0, None);
    start
        .advance(105.0, fmu_ltd::fmu::DEFAULT_MAX_STEP)
        .unwrap();
    let run = |dt: f64| {
        let mut t = start.clone();
        let (r, f) = (t.group_rear, t.group_front);
        (0..600)
            .map(|_| {
                t.advance(0.1, dt).unwrap();
                let st = &t.state;
                [st.f_coupler[r - 1], st.f_coupler[f], st.v[r], st.v[f]]
            })
            .collect::<Vec<_>>()
    };
    let fine = run(2.5e-4);
    let peak = fine
        .iter()
        .map(|x| x[0].abs().max(x[1].abs()))
        .fold(0.0, f64::max);
    let mut last = (f64::INFINITY, f64::INFINITY);
    for dt in [1e-3, 5e-4] {
        let c = run(dt);
        let df = c
            .iter()
            .zip(&fine)
            .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
            .fold(0.0, f64::max);
        let dv = c
            .iter()
            .zip(&fine)
            .map(|(a, b)| (a[2] - b[2]).abs().max((a[3] - b[3]).abs()))
            .fold(0.0, f64::max);
        println!(
            "105-165 s: max_step {dt:e} vs 2.5e-4: boundary force {:.3} % of peak {:.0} kN, group speed {dv:.2e} m/s",
            100.0 * df / peak,
            peak / 1e3
        );
        assert!(df < 0.02 * peak, "force difference {df} N at {dt}");
        assert!(dv < 0.005, "speed difference {dv} m/s at {dt}");
        // Shrinking with the step: halving it must cut the differences.
        assert!(df < last.0 && dv < last.1, "no convergence at {dt}");
        last = (df, dv);
    }
}
