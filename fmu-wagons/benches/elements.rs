//! Cost of the bogie's force elements: each element alone, and the suspension of one bogie
//! (4 adapter pads, 2 spring nests, 4 friction wedges, 2 gibs, 1 centre plate, 2 side bearings),
//! of which the wagon group has 8.
//!
//! `cargo bench -p fmu-wagons --bench elements`. Inputs are cycled over 1024 varied motions so
//! nothing is constant-folded; the friction elements start from varied slider states.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use fmu_wagons::data::WagonData;
use fmu_wagons::elements::{
    AdapterPad, BolsterGib, CentrePlate, CentrePlateState, ColumnSide, FrictionWedge,
    RelativeMotion, SideBearing, SpringNest, WedgeState,
};
use nalgebra::Vector3;

const VARIANTS: usize = 1024;

fn motions(scale: f64) -> Vec<RelativeMotion> {
    let mut seed: u64 = 0x2545_F491_4F6C_DD1D;
    let mut uniform = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..VARIANTS)
        .map(|_| RelativeMotion {
            displacement: Vector3::new(uniform(), uniform(), uniform()) * scale,
            velocity: Vector3::new(uniform(), uniform(), uniform()) * 0.1,
            rotation: Vector3::new(uniform(), uniform(), uniform()) * 0.005,
            angular_velocity: Vector3::new(uniform(), uniform(), uniform()) * 0.05,
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let d = WagonData::load(&WagonData::shipped_path()).unwrap();
    let pad = AdapterPad::from_data(&d);
    let nest = SpringNest::from_data(&d);
    let wedge = FrictionWedge::from_data(&d, ColumnSide::Ahead);
    let gib = BolsterGib::from_data(&d);
    let plate = CentrePlate::from_data(&d);
    let bearing = SideBearing::from_data(&d);
    let m = motions(0.01);
    // the plate compressed by about its static load (0.66 mm) so the ring is mostly in contact
    let plate_m: Vec<RelativeMotion> = motions(0.0003)
        .into_iter()
        .map(|mut x| {
            x.displacement.z -= 0.0007;
            x.rotation *= 0.2;
            x
        })
        .collect();
    // Worst case: slider states from a random walk paired with unrelated motions, so most
    // evaluations must search the stick/slip combinations.
    let mut wedge_states = Vec::with_capacity(VARIANTS);
    let mut st = WedgeState::default();
    for x in &m {
        st = wedge.evaluate(&st, x).1;
        wedge_states.push(st);
    }
    wedge_states.rotate_left(1);
    // As in the step loop: each evaluation from the state committed at the step before, along
    // a bolster bounce of 10 mm at 2 Hz with some lateral and longitudinal motion, 1024 steps of
    // 2.5 ms (5 cycles with their stick-slip reversals; coarser than the 0.1 ms of the group, so
    // the stick/slip combination changes more often than there).
    let trajectory: Vec<RelativeMotion> = (0..VARIANTS)
        .map(|i| {
            let t = i as f64 * 2.5e-3;
            let w = 2.0 * std::f64::consts::PI * 2.0;
            RelativeMotion::displaced(Vector3::new(
                0.002 * (0.7 * w * t).sin(),
                0.004 * (0.3 * w * t).sin(),
                0.010 * (w * t).sin(),
            ))
        })
        .collect();
    let mut trajectory_states = Vec::with_capacity(VARIANTS);
    let mut st = WedgeState::default();
    for x in &trajectory {
        trajectory_states.push(st);
        st = wedge.evaluate(&st, x).1;
    }

    let mut i = 0;
    let mut next = move || {
        i = (i + 1) % VARIANTS;
        i
    };
    c.bench_function("adapter_pad", |b| {
        b.iter(|| pad.wrench(black_box(&m[next()])))
    });
    c.bench_function("spring_nest", |b| {
        b.iter(|| nest.wrench(black_box(&m[next()])))
    });
    c.bench_function("friction_wedge_worst_case", |b| {
        b.iter(|| {
            let k = next();
            wedge.evaluate(black_box(&wedge_states[k]), black_box(&m[k]))
        })
    });
    c.bench_function("friction_wedge_step_loop", |b| {
        b.iter(|| {
            let k = next();
            wedge.evaluate(black_box(&trajectory_states[k]), black_box(&trajectory[k]))
        })
    });
    c.bench_function("bolster_gib", |b| {
        b.iter(|| gib.wrench(black_box(&m[next()])))
    });
    c.bench_function("centre_plate", |b| {
        b.iter(|| {
            plate.evaluate(
                black_box(&CentrePlateState::default()),
                black_box(&plate_m[next()]),
            )
        })
    });
    c.bench_function("side_bearing", |b| {
        b.iter(|| bearing.wrench(black_box(&m[next()])))
    });
    c.bench_function("bogie_suspension", |b| {
        b.iter(|| {
            let k = next();
            let mut sum = Vector3::zeros();
            for j in 0..4 {
                sum += pad.wrench(black_box(&m[(k + j) % VARIANTS])).force;
                let s = (k + 4 + j) % VARIANTS;
                sum += wedge
                    .evaluate(&trajectory_states[s], black_box(&trajectory[s]))
                    .0
                    .force;
            }
            for j in 0..2 {
                sum += nest.wrench(black_box(&m[(k + 8 + j) % VARIANTS])).force;
                sum += gib.wrench(black_box(&m[(k + 10 + j) % VARIANTS])).force;
                sum += bearing.wrench(black_box(&m[(k + 12 + j) % VARIANTS])).force;
            }
            sum += plate
                .evaluate(&CentrePlateState::default(), black_box(&plate_m[k]))
                .0
                .force;
            sum
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
