//! Release benchmark of TrainLTD (`cargo bench -p fmu-ltd --bench reference_run`): wall time and
//! real-time factor of the 260 s standalone reference run, the convergence of the boundary
//! forces and the group's speed over the whole run (2, 1, 0.5 ms against 0.25 ms), and the cost
//! of one communication step with `group.external = true` at 1 ms, 0.1 ms and 0.025 ms. Prints
//! figures; asserts nothing.

use std::path::Path;
use std::time::Instant;

use fmu_ltd::{GroupMotion, Scenario, Train};

fn scenario() -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/train4.toml"))
        .expect("reference scenario")
}

/// Standalone run; returns (wall s, samples of (t, front force, rear force, v120) every 0.1 s).
fn run(sc: &Scenario, max_step: f64, t_end: f64) -> (f64, Vec<[f64; 4]>) {
    let mut tr = Train::new(sc, false, 0.0, None);
    let h = 0.1;
    let steps = (t_end / h).round() as usize;
    let mut out = Vec::with_capacity(steps);
    let t0 = Instant::now();
    for _ in 0..steps {
        tr.advance(h, max_step).expect("step");
        let st = &tr.state;
        out.push([
            st.t,
            st.f_coupler[tr.group_front],
            st.f_coupler[tr.group_rear - 1],
            st.v[tr.group_front],
        ]);
    }
    (t0.elapsed().as_secs_f64(), out)
}

fn main() {
    // `cargo bench -p fmu-ltd --bench reference_run -- rt` runs only the real-time factor.
    let only_rt = std::env::args().any(|a| a == "rt");
    let sc = scenario();
    // 1. The 260 s reference run at the default step (best of 3: the machine is shared).
    let max_step = fmu_ltd::fmu::DEFAULT_MAX_STEP;
    let wall = (0..3)
        .map(|_| run(&sc, max_step, 260.0).0)
        .fold(f64::INFINITY, f64::min);
    println!(
        "standalone 260 s run, max_step {max_step} s: wall {wall:.3} s (best of 3), rt factor {:.5}",
        wall / 260.0
    );
    if only_rt {
        return;
    }

    // 2. Convergence over the whole reference run (validation.md): the boundary forces and the
    //    group's front speed at 2, 1 and 0.5 ms against 0.25 ms, over all 260 s and per window.
    let (_, fine) = run(&sc, 2.5e-4, 260.0);
    let peak = fine
        .iter()
        .map(|r| r[1].abs().max(r[2].abs()))
        .fold(0.0, f64::max);
    for dt in [2e-3, 1e-3, 5e-4] {
        let (w, coarse) = run(&sc, dt, 260.0);
        let worst = |lo: f64, hi: f64| {
            let mut df: f64 = 0.0;
            let mut dv: f64 = 0.0;
            for (a, b) in coarse.iter().zip(&fine) {
                if a[0] > lo - 1e-9 && a[0] < hi + 1e-9 {
                    df = df.max((a[1] - b[1]).abs()).max((a[2] - b[2]).abs());
                    dv = dv.max((a[3] - b[3]).abs());
                }
            }
            (df, dv)
        };
        let (df, dv) = worst(0.0, 260.0);
        let (df1, _) = worst(0.0, 125.0);
        let (df2, _) = worst(125.0, 260.0);
        let at = coarse
            .iter()
            .zip(&fine)
            .map(|(a, b)| (a[0], (a[1] - b[1]).abs().max((a[2] - b[2]).abs())))
            .fold((0.0, 0.0), |m, x| if x.1 > m.1 { x } else { m });
        for (lo, hi) in [(125.0, 165.0), (165.0, 230.0), (230.0, 260.0)] {
            let (d, v) = worst(lo, hi);
            println!(
                "  {lo:.0}-{hi:.0} s: {:.3} % of peak, dv {v:.2e} m/s",
                100.0 * d / peak
            );
        }
        println!("  largest force difference at t = {:.1} s", at.0);
        println!(
            "max_step {dt:.1e} s vs 2.5e-4 over 0-260 s: max boundary-force difference {:.3} kN ({:.3} % of peak {:.1} kN; 0-125 s {:.3} %, 125-260 s {:.3} %), max |dv120| {dv:.2e} m/s, wall {w:.2} s",
            df / 1e3,
            100.0 * df / peak,
            peak / 1e3,
            100.0 * df1 / peak,
            100.0 * df2 / peak,
        );
    }

    // 3. External mode: cost of one communication step.
    for h in [1e-3, 1e-4, 2.5e-5] {
        let mut tr = Train::new(&sc, true, 0.0, None);
        let steps = (2.0 / h) as usize;
        let (r, f) = (tr.group_rear, tr.group_front);
        let mut m = GroupMotion {
            rear_s: tr.state.s[r],
            rear_v: tr.state.v[r],
            front_s: tr.state.s[f],
            front_v: tr.state.v[f],
        };
        let t0 = Instant::now();
        for _ in 0..steps {
            tr.set_group_motion(m);
            tr.advance(h, max_step).expect("step");
            m.rear_s += m.rear_v * h;
            m.front_s += m.front_v * h;
        }
        let per = t0.elapsed().as_secs_f64() / steps as f64;
        println!(
            "external mode, communication step {:.3} ms: {:.2} us per doStep ({:.1} % of the step in real time)",
            h * 1e3,
            per * 1e6,
            100.0 * per / h
        );
    }
}
