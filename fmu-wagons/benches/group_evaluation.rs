//! CPU time of one full force evaluation of the 248-DOF group in the 200 m curve (the leading
//! wheelsets in flange contact), and its breakdown by stage: frames and kinematics, suspension
//! elements, contact (lookup, approaches, Hertz, creep, spin balance), couplers and
//! resistances, the bodies' equations of motion, and one integrator update.
//!
//! `cargo bench -p fmu-wagons --bench group_evaluation`

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use fmu_wagons::dynamics::integrator::SemiImplicitEuler;
use fmu_wagons::group::WagonGroup;

/// The group after 6 s from the tangent at 27.99 km: wagon 120 in the circle of curve 1.
fn in_the_curve() -> (WagonGroup, Vec<f64>, Vec<f64>, f64) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let (mut g, solver) = WagonGroup::load(
        &root.join("resources/wagon.toml"),
        &root.join("../fmu-ltd/resources/train4.toml"),
    )
    .unwrap();
    g.inputs.front_force = 25_000.0;
    let st = g.quasi_static(27_990.0, 18.5, &solver).unwrap();
    let (mut q, mut u) = (st.q, st.u);
    let mut integ = SemiImplicitEuler::new(g.dofs);
    for k in 0..6000 {
        integ
            .advance(
                &mut g,
                k as f64 * 1e-3,
                1e-3,
                solver.max_step,
                &mut q,
                &mut u,
            )
            .unwrap();
    }
    (g, q, u, 6.0)
}

fn bench(c: &mut Criterion) {
    let (mut g, q, u, t) = in_the_curve();
    let mut a = vec![0.0; g.dofs];
    let mut grp = c.benchmark_group("group (248 DOF, 200 m curve)");
    grp.bench_function("full evaluation", |b| {
        b.iter(|| g.evaluate(black_box(t), &q, &u, &mut a).unwrap())
    });
    grp.bench_function("stage: frames and kinematics", |b| {
        b.iter(|| g.stage_frames(black_box(t), &q, &u).unwrap())
    });
    grp.bench_function("stage: suspension elements", |b| {
        b.iter(|| g.stage_suspension())
    });
    grp.bench_function("stage: contact (16 wheelsets)", |b| {
        b.iter(|| g.stage_contact(black_box(t)).unwrap())
    });
    grp.bench_function("stage: couplers, boundary, resistance", |b| {
        b.iter(|| g.stage_couplers())
    });
    grp.bench_function("stage: equations of motion", |b| {
        b.iter(|| g.stage_dynamics(black_box(t), &mut a).unwrap())
    });
    let (mut q2, mut u2) = (q.clone(), u.clone());
    let mut integ = SemiImplicitEuler::new(g.dofs);
    let mut t2 = t;
    grp.bench_function("one 0.1 ms step (evaluation + commit + update)", |b| {
        b.iter(|| {
            integ
                .advance(&mut g, t2, 1e-4, 1e-4, &mut q2, &mut u2)
                .unwrap();
            t2 += 1e-4;
        })
    });
    grp.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_secs(1)).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
