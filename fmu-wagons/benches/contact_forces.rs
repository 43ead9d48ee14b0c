//! Cost of the wheel-rail contact forces, per contact point and per wheelset.
//!
//! `cargo bench -p fmu-wagons --bench contact_forces` prints nanoseconds per evaluation (fastest and
//! median of 15 batches, inputs cycled over 1024 varied points so nothing is constant-folded).

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use fmu_wagons::contact::creep::{
    creepages, fastsim, polach, solve_spin_speed, solve_spin_speed_near, ContactMaterial,
    ContactPatch, ContactPointKinematics, CreepLaw, CreepModel, KalkerTable, PointForces,
    WheelSide, WheelsetMotion,
};
use fmu_wagons::contact::hertz::{ContactModulus, HertzShape, HertzTable, RelativeCurvatures};

const VARIANTS: usize = 1024;

/// Time per call, in ns, of `f(i)` over `iters` calls per batch: the fastest of 15 batches (the
/// least disturbed by other processes on a shared machine); the median is printed beside it.
fn time<F: FnMut(usize) -> f64>(iters: usize, mut f: F) -> Timing {
    let mut batches = Vec::with_capacity(15);
    let mut sink = 0.0;
    for _ in 0..15 {
        let t = Instant::now();
        for i in 0..iters {
            sink += f(i % VARIANTS);
        }
        batches.push(t.elapsed().as_nanos() as f64 / iters as f64);
    }
    black_box(sink);
    batches.sort_by(f64::total_cmp);
    Timing {
        min: batches[0],
        median: batches[batches.len() / 2],
    }
}

/// Fastest and median batch, ns per call.
#[derive(Clone, Copy)]
struct Timing {
    min: f64,
    median: f64,
}

impl std::fmt::Display for Timing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:9.1} ns (median {:.1})", self.min, self.median)
    }
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let material = ContactMaterial::load(&dir.join("contact_material.toml")).expect("material");
    let table = KalkerTable::load(&dir.join("kalker_coefficients.toml")).expect("Kalker table");
    let polach_model = CreepModel::new(&material, &table, CreepLaw::Polach).expect("model");
    let modulus =
        ContactModulus::identical(material.young_modulus, material.poisson_ratio).expect("E*");
    let g = material.shear_modulus;
    let mu = material.friction;

    // Varied tread-like points: radius, contact angle, lateral curvature, penetration, creep.
    let pts: Vec<(RelativeCurvatures, f64, ContactPointKinematics)> = (0..VARIANTS)
        .map(|i| {
            let u = i as f64 / VARIANTS as f64;
            let r = 0.48 + 0.01 * u;
            let angle = 0.01 + 0.1 * u;
            let curv = RelativeCurvatures::new(0.5 * angle.cos() / r, 1.2 + 3.0 * u).unwrap();
            let pen = 60e-6 + 40e-6 * u;
            let c = HertzShape::solve(curv, modulus)
                .unwrap()
                .at_penetration(pen);
            let p = ContactPointKinematics {
                side: if i % 2 == 0 {
                    WheelSide::Left
                } else {
                    WheelSide::Right
                },
                lateral_position: if i % 2 == 0 { 0.75 } else { -0.75 },
                rolling_radius: r,
                contact_angle: angle,
                lead_angle: 0.0,
                semi_axes: [c.a, c.b],
                normal_force: c.normal_force,
            };
            (curv, pen, p)
        })
        .collect();
    let shapes: Vec<HertzShape> = pts
        .iter()
        .map(|(c, _, _)| HertzShape::solve(*c, modulus).unwrap())
        .collect();
    let motions: Vec<WheelsetMotion> = (0..VARIANTS)
        .map(|i| {
            let u = i as f64 / VARIANTS as f64;
            WheelsetMotion {
                forward_speed: 20.0,
                lateral_velocity: 0.02 * (u - 0.5),
                yaw: 2e-3 * (u - 0.3),
                yaw_rate: 0.01 * u,
                ..Default::default()
            }
        })
        .collect();
    let spin = |i: usize| 20.0 / pts[i].2.rolling_radius * (1.0 + 1e-3 * (i as f64 / 512.0 - 1.0));

    let n = 200_000;
    println!("contact-force costs per evaluation (release, one core; fastest of 15 batches):");
    let t_hertz_solve = time(n, |i| {
        HertzShape::solve(black_box(pts[i].0), modulus)
            .map(|s| s.a_unit)
            .unwrap_or(0.0)
    });
    println!(
        "  {:<64}{t_hertz_solve}",
        "Hertz solve from curvatures (eccentricity root)"
    );
    let t0 = Instant::now();
    let hertz_table = HertzTable::new(1e4, 256).expect("Hertz table");
    let t_build = t0.elapsed().as_secs_f64() * 1e3;
    let t_hertz_table = time(n, |i| {
        hertz_table
            .solve(black_box(pts[i].0), modulus)
            .map(|s| s.a_unit)
            .unwrap_or(0.0)
    });
    println!(
        "  {:<64}{t_hertz_table} (table built in {t_build:.1} ms)",
        "Hertz from curvatures, start-up table"
    );
    let t_hertz_pen = time(n, |i| {
        shapes[i].at_penetration(black_box(pts[i].1)).normal_force
    });
    println!(
        "  {:<64}{t_hertz_pen}",
        "Hertz force from penetration (shape known)"
    );
    let t_kalker = time(n, |i| {
        let p = &pts[i].2;
        polach_model
            .kalker
            .coefficients(black_box(p.semi_axes[0]), p.semi_axes[1])
            .c23
    });
    println!("  {:<64}{t_kalker}", "Kalker coefficients lookup");
    let t_creep = time(n, |i| {
        creepages(&pts[i].2, &motions[i], black_box(spin(i)), material.v_min).spin
    });
    println!("  {:<64}{t_creep}", "creepages from the wheelset motion");
    let cr: Vec<_> = (0..VARIANTS)
        .map(|i| creepages(&pts[i].2, &motions[i], spin(i), material.v_min))
        .collect();
    let coefs: Vec<_> = pts
        .iter()
        .map(|(_, _, p)| {
            polach_model
                .kalker
                .coefficients(p.semi_axes[0], p.semi_axes[1])
        })
        .collect();
    let t_polach = time(n, |i| {
        polach(&pts[i].2.patch(), black_box(&cr[i]), &coefs[i], g, mu).fy
    });
    println!("  {:<64}{t_polach}", "Polach creep forces");
    for grid in [20, 40] {
        let t = time(n / 200, |i| {
            fastsim(
                &pts[i].2.patch(),
                black_box(&cr[i]),
                &coefs[i],
                g,
                mu,
                grid,
                grid,
            )
            .fy
        });
        println!("  {:<64}{t}", format!("FASTSIM {grid} x {grid}"));
    }

    // One full contact-force evaluation per point: normal force from penetration, ellipse,
    // Kalker's coefficients, creepages, Polach.
    let full = |i: usize, shape: &HertzShape| {
        let c = shape.at_penetration(pts[i].1);
        let mut p = pts[i].2;
        p.semi_axes = [c.a, c.b];
        p.normal_force = c.normal_force;
        let k = creepages(&p, &motions[i], spin(i), material.v_min);
        let f = polach_model.forces(
            &ContactPatch {
                a: c.a,
                b: c.b,
                normal_force: c.normal_force,
            },
            &k,
        );
        f.fx + f.fy + c.normal_force
    };
    let t_full_known = time(n, |i| full(black_box(i), &shapes[i]));
    println!(
        "  {:<64}{t_full_known}",
        "FULL per point, Hertz shape tabulated (normal + tangential, Polach)"
    );
    let t_full = time(n, |i| {
        let shape = HertzShape::solve(black_box(pts[i].0), modulus).unwrap();
        full(i, &shape)
    });
    println!(
        "  {:<64}{t_full}",
        "FULL per point, Hertz solved from curvatures (Polach)"
    );
    let t_full_table = time(n, |i| {
        let shape = hertz_table.solve(black_box(pts[i].0), modulus).unwrap();
        full(i, &shape)
    });
    println!(
        "  {:<64}{t_full_table}",
        "FULL per point, Hertz from curvatures via table (Polach)"
    );

    // A wheelset: 3 points (two-point contact on one wheel), spin from the torque balance.
    let wheelset = |i: usize| {
        let j = (i + 1) % VARIANTS;
        let k = (i + 2) % VARIANTS;
        let mut a = pts[i].2;
        let mut b = pts[j].2;
        let mut c = pts[k].2;
        a.side = WheelSide::Left;
        b.side = WheelSide::Left;
        c.side = WheelSide::Right;
        a.lateral_position = 0.75;
        b.lateral_position = 0.72;
        c.lateral_position = -0.75;
        [a, b, c]
    };
    let mut out = [PointForces::default(); 3];
    let t_ws = time(n / 20, |i| {
        solve_spin_speed(&wheelset(i), &motions[i], 0.0, &polach_model, &mut out)
            .map(|s| s.spin_speed)
            .unwrap_or(0.0)
    });
    println!(
        "  {:<64}{t_ws}",
        "wheelset spin from the axle-torque balance, 3 points, Polach"
    );
    // Warm start from the solution perturbed by 1e-6 (what the previous time step leaves).
    let solved: Vec<f64> = (0..VARIANTS)
        .map(|i| {
            solve_spin_speed(&wheelset(i), &motions[i], 0.0, &polach_model, &mut out)
                .map(|s| s.spin_speed)
                .unwrap_or(0.0)
        })
        .collect();
    let t_ws_warm = time(n / 20, |i| {
        let guess = solved[i] * (1.0 + 1e-6);
        solve_spin_speed_near(
            &wheelset(i),
            &motions[i],
            0.0,
            &polach_model,
            guess,
            &mut out,
        )
        .map(|s| s.spin_speed)
        .unwrap_or(0.0)
    });
    println!(
        "  {:<64}{t_ws_warm}",
        "same, warm start from the previous step (guess 1e-6 off)"
    );
}
