//! Cost of one flanging wheel's overlap regions (`WheelStrips::overlap_regions`, the strips'
//! step-loop operation) on the wagon's S1002 / UIC60 wheelset at a flange-band pose: 6.2 mm,
//! 8.5 mrad, the table's rigid pose lowered 150 um (as `cost_of_one_wheel` in
//! tests/contact_strips.rs), strips of 0.1 and 0.25 mm, the lead in 3 circle-angle steps.
//! Run: `cargo bench -p fmu-wagons --bench contact_strips`; the time per strip (per strip
//! returned) is printed before the benchmarks.
//!
//! For a repeatable figure on a shared machine, count instructions instead:
//! `STRIP_CALLS=100 valgrind --tool=callgrind --toggle-collect='*WheelStrips::overlap_regions'
//! target/release/deps/contact_strips-HASH` runs each case `STRIP_CALLS` times without
//! criterion (divide the collected instructions by the calls); `STRIP_WIDTH_MM=0.1` (or 0.25)
//! runs that case alone. (The pattern names the function exactly: a `*...*` pattern would also
//! match its closures, and callgrind toggles collection at each of them.)

use criterion::{black_box, Criterion};
use fmu_wagons::contact::geometry::*;

#[path = "../tests/common/mod.rs"]
mod common;

const Y: f64 = 0.0062;
const YAW: f64 = 0.0085;
const DEPTH: f64 = 1.5e-4;

struct Case {
    label: String,
    strips: WheelStrips,
}

struct Setup {
    geometry: WheelsetGeometry,
    seeds: Vec<f64>,
    z: f64,
    roll: f64,
    cases: Vec<Case>,
}

fn setup() -> Setup {
    let (s, w, r) = common::wagon_loaded_pose_settings();
    let geometry = WheelsetGeometry::new(&w, &r, s.track, s.search).unwrap();
    let table = ContactTable::build(&geometry, s.table).unwrap();
    let c = table.lookup_lean(Y, YAW).unwrap();
    let seeds = c
        .wheel(Side::Left)
        .points()
        .iter()
        .map(|p| p.s_wheel)
        .collect();
    let cases = [1.0e-4, 2.5e-4]
        .into_iter()
        .map(|width| Case {
            label: format!("overlap_regions, flanging wheel, strips {} mm", width * 1e3),
            strips: WheelStrips::new(
                &geometry,
                StripSettings {
                    width,
                    lead_iterations: 3,
                    rail_step: 1.0e-5,
                },
            )
            .unwrap(),
        })
        .collect();
    Setup {
        geometry,
        seeds,
        z: c.z - DEPTH,
        roll: c.roll,
        cases,
    }
}

/// One call: the number of strips returned.
fn call(s: &Setup, strips: &WheelStrips, out: &mut [StripAtPose]) -> usize {
    strips
        .overlap_regions(
            &s.geometry,
            Side::Left,
            black_box(Y),
            black_box(YAW),
            black_box(s.z),
            black_box(s.roll),
            &s.seeds,
            out,
        )
        .unwrap()
}

fn main() {
    let s = setup();
    let mut out = vec![StripAtPose::default(); 2000];
    if let Ok(calls) = std::env::var("STRIP_CALLS") {
        let calls: usize = calls.parse().expect("STRIP_CALLS is a count");
        let only = std::env::var("STRIP_WIDTH_MM").ok();
        for case in &s.cases {
            if only
                .as_ref()
                .is_some_and(|w| !case.label.ends_with(&format!(" {w} mm")))
            {
                continue;
            }
            let mut n = 0;
            for _ in 0..calls {
                n = black_box(call(&s, &case.strips, &mut out));
            }
            eprintln!("{}: {calls} calls, {n} strips each", case.label);
        }
        return;
    }
    for case in &s.cases {
        let reps = 2000;
        let t0 = std::time::Instant::now();
        let mut n = 0;
        for _ in 0..reps {
            n = black_box(call(&s, &case.strips, &mut out));
        }
        let per = t0.elapsed().as_secs_f64() / reps as f64;
        eprintln!(
            "{}: {n} strips, {:.2} us per call, {:.0} ns per strip",
            case.label,
            per * 1e6,
            per * 1e9 / n as f64
        );
    }
    let mut c = Criterion::default().configure_from_args();
    for case in &s.cases {
        c.bench_function(&case.label, |b| b.iter(|| call(&s, &case.strips, &mut out)));
    }
    c.final_summary();
}
