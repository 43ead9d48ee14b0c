//! Criterion benchmark of the track-frame lookup (`cargo bench -p fmu-ltd --bench
//! route_kinematics`): `Route::kinematics_hinted` for a body moving 2 cm per call (20 m/s at
//! 1 ms) through a tangent, the 200 m curve's clothoid and its circle, the unhinted lookup,
//! and `Route::frame` (position, heading, pitch, roll without rates) for comparison.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use fmu_ltd::route::{Route, RouteHint};
use fmu_ltd::Scenario;

fn route() -> Route {
    let sc = Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/train4.toml"))
        .expect("reference scenario");
    Route::from_data(&sc.route)
}

fn bench(c: &mut Criterion) {
    let r = route();
    for (name, from, to) in [
        ("tangent", 27_000.0, 27_040.0),
        ("clothoid", 28_005.0, 28_045.0),
        ("circle", 28_100.0, 28_140.0),
    ] {
        c.bench_function(&format!("kinematics_hinted/{name}"), |b| {
            let mut hint = RouteHint::default();
            let mut s = from;
            b.iter(|| {
                s += 0.02;
                if s > to {
                    s = from;
                }
                black_box(r.kinematics_hinted(black_box(s), &mut hint))
            })
        });
    }
    c.bench_function("kinematics_unhinted/clothoid", |b| {
        let mut s = 28_005.0;
        b.iter(|| {
            s += 0.02;
            if s > 28_045.0 {
                s = 28_005.0;
            }
            black_box(r.kinematics(black_box(s)))
        })
    });
    c.bench_function("frame/clothoid", |b| {
        let mut s = 28_005.0;
        b.iter(|| {
            s += 0.02;
            if s > 28_045.0 {
                s = 28_005.0;
            }
            black_box(r.frame(black_box(s)))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
