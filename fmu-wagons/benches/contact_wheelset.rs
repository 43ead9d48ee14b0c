//! Cost of one full wheelset contact evaluation (issue 9 speed target: <= 0.5 us), the
//! `WheelsetContactModel::evaluate` with every point's details and the lean `evaluate_loads`
//! the multibody model calls, against the same evaluation put
//! together from the building blocks as before issue 9 (lookup, approaches, Hertz table per
//! point, creep kinematics, warm-started spin balance; "baseline"), in one run.
//! The issue-9 figures are the table's points alone (`[contact.band]` moved away); the flange
//! band's evaluations (the flanging wheel on its strips with Kik-Piotrowski, and the hand-over
//! that runs both) are timed on their own poses after them.
//! Run: `cargo bench -p fmu-wagons --bench contact_wheelset`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use fmu_wagons::contact::creep::{
    resultant_in_track, solve_spin_speed_near, ContactPointKinematics, PointForces, WheelSide,
    WheelsetMotion,
};
use fmu_wagons::contact::geometry::{Side, WheelsetContact};
use fmu_wagons::contact::hertz::{ContactModulus, HertzTable, RelativeCurvatures};
use fmu_wagons::contact::wheelset::{
    lateral_relative_curvature, ContactSettings, WheelsetContactModel, WheelsetPose,
};

#[path = "../tests/common/mod.rs"]
mod common;

const VARIANTS: usize = 1024;

struct Case {
    pose: WheelsetPose,
    motion: WheelsetMotion,
    guess: f64,
}

fn bench(c: &mut Criterion) {
    let text = std::fs::read_to_string(common::crate_dir().join("tests/data/contact.toml"))
        .expect("fixture");
    let mut s = ContactSettings::from_toml_section(&text, "tests/data/contact.toml").unwrap();
    // the lookup's cost does not depend on the table's size: a smaller table builds faster
    s.table.y_max = 0.012;
    s.table.yaw_nodes = 5;
    let model =
        WheelsetContactModel::new(&common::table_only(s.clone()), &common::crate_dir()).unwrap();
    let band_model = WheelsetContactModel::new(&s, &common::crate_dir()).unwrap();
    let hertz = HertzTable::new(1e4, 256).unwrap();
    let modulus =
        ContactModulus::identical(s.material.young_modulus, s.material.poisson_ratio).unwrap();
    // tread and flange poses, yawed, pressed 120-200 um below the interpolated rigid pose, moving
    let cases: Vec<Case> = (0..VARIANTS)
        .map(|k| {
            let (pose, motion) = common::varied_wheelset_case(model.table(), k, VARIANTS);
            let f = model.evaluate(&pose, &motion, 0.0, f64::NAN).unwrap();
            Case {
                pose,
                motion,
                guess: f.spin_speed * (1.0 + 1e-6),
            }
        })
        .collect();
    let mut k = 0;
    c.bench_function("part: table lookup", |b| {
        b.iter(|| {
            let case = &cases[k % VARIANTS];
            k += 1;
            black_box(
                model
                    .table()
                    .lookup(black_box(case.pose.y), case.pose.yaw)
                    .unwrap()
                    .z,
            )
        })
    });
    let mut k = 0;
    c.bench_function("part: lookup + approaches + Hertz table", |b| {
        b.iter(|| {
            let case = &cases[k % VARIANTS];
            k += 1;
            let c = model
                .table()
                .lookup(black_box(case.pose.y), case.pose.yaw)
                .unwrap();
            let mut sum = 0.0;
            for side in [Side::Left, Side::Right] {
                for p in c.wheel(side).points() {
                    let approach = c.normal_approach(side, p, case.pose.z, case.pose.roll);
                    if approach > 0.0 {
                        let curv = RelativeCurvatures::new(
                            0.5 * (p.wheel_rolling_curvature + p.rail_rolling_curvature),
                            lateral_relative_curvature(p),
                        )
                        .unwrap();
                        sum += hertz
                            .solve(curv, modulus)
                            .unwrap()
                            .at_penetration(approach)
                            .a;
                    }
                }
            }
            black_box(sum)
        })
    });
    let mut k = 0;
    c.bench_function("wheelset evaluate (warm start, 1e-6 off)", |b| {
        b.iter(|| {
            let case = &cases[k % VARIANTS];
            k += 1;
            let f = model
                .evaluate(black_box(&case.pose), &case.motion, 0.0, case.guess)
                .unwrap();
            black_box(f.force[1] + f.spin_speed)
        })
    });
    let mut k = 0;
    c.bench_function(
        "wheelset evaluate_loads, the step loop's (warm start)",
        |b| {
            b.iter(|| {
                let case = &cases[k % VARIANTS];
                k += 1;
                let f = model
                    .evaluate_loads(black_box(&case.pose), &case.motion, 0.0, case.guess)
                    .unwrap();
                black_box(f.force[1] + f.spin_speed)
            })
        },
    );
    let mut k = 0;
    c.bench_function(
        "wheelset baseline from the building blocks (warm start)",
        |b| {
            b.iter(|| {
                let case = &cases[k % VARIANTS];
                k += 1;
                black_box(baseline(&model, &hertz, modulus, black_box(case)))
            })
        },
    );
    let (start, end) = (s.band.handover_start, s.band.handover_end);
    for (label, lo, hi) in [
        (
            "the flanging wheel on its strips, |y| from the hand-over's end to 7 mm",
            end,
            0.007,
        ),
        ("the hand-over, both evaluations", start, end),
    ] {
        let cases: Vec<Case> = (0..VARIANTS)
            .map(|k| band_case(&band_model, k, lo, hi))
            .collect();
        let mut k = 0;
        c.bench_function(&format!("wheelset evaluate_loads, {label}"), |b| {
            b.iter(|| {
                let case = &cases[k % VARIANTS];
                k += 1;
                let f = band_model
                    .evaluate_loads(black_box(&case.pose), &case.motion, 0.0, case.guess)
                    .unwrap();
                black_box(f.force[1] + f.spin_speed)
            })
        });
    }
}

/// The `k`-th of [`VARIANTS`] poses with |y| in `[lo, hi]` (both signs,
/// `common::varied_wheelset_case_between`), warm-started 1e-6 off its spin.
fn band_case(model: &WheelsetContactModel, k: usize, lo: f64, hi: f64) -> Case {
    let (pose, motion) = common::varied_wheelset_case_between(model.table(), k, VARIANTS, lo, hi);
    let f = model.evaluate(&pose, &motion, 0.0, f64::NAN).unwrap();
    Case {
        pose,
        motion,
        guess: f.spin_speed * (1.0 + 1e-6),
    }
}

/// The evaluation as the pieces allowed before issue 9: every step recomputes the Hertz shape
/// from the curvatures and solves the spin balance from the guess at 1e-12.
fn baseline(
    m: &WheelsetContactModel,
    hertz: &HertzTable,
    modulus: ContactModulus,
    case: &Case,
) -> f64 {
    let c: WheelsetContact = m.table().lookup(case.pose.y, case.pose.yaw).unwrap();
    let mut kin = [ContactPointKinematics {
        side: WheelSide::Left,
        lateral_position: 0.0,
        rolling_radius: 0.48,
        contact_angle: 0.0,
        lead_angle: 0.0,
        semi_axes: [0.0; 2],
        normal_force: 0.0,
    }; 4];
    let mut n = 0;
    for (side, ws) in [
        (Side::Left, WheelSide::Left),
        (Side::Right, WheelSide::Right),
    ] {
        for p in c.wheel(side).points() {
            let approach = c.normal_approach(side, p, case.pose.z, case.pose.roll);
            if approach <= 0.0 {
                continue;
            }
            let curv = RelativeCurvatures::new(
                0.5 * (p.wheel_rolling_curvature + p.rail_rolling_curvature),
                lateral_relative_curvature(p),
            )
            .unwrap();
            let h = hertz.solve(curv, modulus).unwrap().at_penetration(approach);
            kin[n] = ContactPointKinematics::from_geometry(ws, p, &c, [h.a, h.b], h.normal_force);
            n += 1;
        }
    }
    let motion = WheelsetMotion {
        yaw: case.pose.yaw,
        roll: case.pose.roll,
        ..case.motion
    };
    if n == 0 {
        return 0.0;
    }
    let mut out = [PointForces::default(); 4];
    let sol = solve_spin_speed_near(
        &kin[..n],
        &motion,
        0.0,
        m.creep_model(),
        case.guess,
        &mut out[..n],
    )
    .unwrap();
    let mut fy = 0.0;
    for i in 0..n {
        fy += resultant_in_track(&kin[i], &motion, &out[i].forces).0[1];
    }
    fy + sol.spin_speed
}

criterion_group!(benches, bench);
criterion_main!(benches);
