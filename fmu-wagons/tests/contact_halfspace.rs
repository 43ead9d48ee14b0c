//! The half-space reference (`contact::halfspace`): its influence coefficient against direct
//! quadrature of 1/r, its constant on Hertz's circle, Hertz's solution reproduced on grids of
//! 5-20 elements per semi-axis (the bounds of the refinement study), and then the measurement
//! it is for: on the S1002 / UIC60 wheelset's strips at loaded poses on the tread and in the
//! flange band, the reference's normal force against Kik-Piotrowski on the same strips and
//! the table's Hertz (docs/contact-forces.md, "The half-space reference").

mod common;

use common::StripColumns;

use std::f64::consts::PI;
use std::sync::OnceLock;

use fmu_wagons::contact::geometry::{
    Side, StripAtPose, StripSettings, WheelStrips, WheelsetGeometry,
};
use fmu_wagons::contact::halfspace::{
    rectangle_potential, solve, HalfSpaceContact, HalfSpaceError, HalfSpaceSettings,
};
use fmu_wagons::contact::hertz::{ContactModulus, HertzShape, RelativeCurvatures};
use fmu_wagons::contact::kik_piotrowski::{
    gauss_legendre, KikPiotrowski, Strips, PAPER_VIRTUAL_PENETRATION,
};
use fmu_wagons::contact::profile::read_profile;
use fmu_wagons::contact::wheelset::{
    lateral_relative_curvature, ContactSettings, WheelsetContactModel, WheelsetPose,
};

fn steel() -> ContactModulus {
    ContactModulus::identical(2.1e11, 0.28).unwrap()
}

fn rel(x: f64, y: f64) -> f64 {
    x / y - 1.0
}

/// `∫∫ dA / r` over the rectangle `|x'| <= hx`, `|y'| <= hy` seen from `(x, y)`, independent
/// of the closed form: in polar coordinates about the field point the integral is the length
/// of each ray inside the rectangle (slab method) integrated over the ray's direction, by
/// 20-point Gauss-Legendre on 32 pieces between consecutive corner directions (the length is
/// smooth between them).
fn polar_quadrature(x: f64, y: f64, hx: f64, hy: f64) -> f64 {
    let (gx, gw) = gauss_legendre::<20>();
    let length = |theta: f64| {
        let (s, c) = theta.sin_cos();
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for (p, d, h) in [(x, c, hx), (y, s, hy)] {
            if d.abs() < 1e-300 {
                if p.abs() > h {
                    return 0.0;
                }
            } else {
                let (a, b) = ((-h - p) / d, (h - p) / d);
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
        }
        (t1 - t0).max(0.0)
    };
    let mut cuts: Vec<f64> = [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]
        .iter()
        .map(|&(cx, cy)| (cy - y).atan2(cx - x).rem_euclid(2.0 * PI))
        .collect();
    cuts.push(0.0);
    cuts.push(2.0 * PI);
    cuts.sort_by(f64::total_cmp);
    let mut sum = 0.0;
    for pair in cuts.windows(2) {
        let pieces = 32;
        let h = (pair[1] - pair[0]) / pieces as f64;
        for k in 0..pieces {
            let mid = pair[0] + (k as f64 + 0.5) * h;
            for (u, w) in gx.iter().zip(&gw) {
                sum += 0.5 * h * w * length(mid + 0.5 * h * u);
            }
        }
    }
    sum
}

/// The rectangle's closed form against direct quadrature inside, on its edge and corner and
/// outside (bound 1e-9: the quadrature's own error is below 1e-12 on these smooth pieces, the
/// closed form's cancellation below 1e-13 at these distances), the centre of a square against
/// its known value `8 c ln(1 + √2)` (Johnson §3.9: 2.24 (1 - ν²) p c / E per body), and far
/// away against a point load, `area / r`, to the quadrupole's `(hx² + hy²) / r²`.
#[test]
fn the_rectangle_influence_matches_direct_quadrature() {
    let c = 3e-4;
    let centre = rectangle_potential(0.0, 0.0, c, c);
    let known = 8.0 * c * (1.0 + 2f64.sqrt()).ln();
    println!("square centre: {centre:.15e} m, 8 c ln(1 + sqrt 2) = {known:.15e} m");
    assert!(rel(centre, known).abs() < 1e-14, "{centre} {known}");
    assert!(
        (known / (c * PI) - 2.2444).abs() < 1e-4,
        "Johnson's 2.24: {}",
        known / (c * PI)
    );

    let (hx, hy) = (2e-4, 5e-5);
    let mut worst = 0.0f64;
    for (x, y) in [
        (0.0, 0.0),
        (0.7 * hx, -0.3 * hy),
        (hx, 0.2 * hy),
        (-0.4 * hx, -hy),
        (hx, hy),
        (-hx, hy),
        (1.1 * hx, 0.0),
        (0.5 * hx, 1.3 * hy),
        (2.0 * hx, -3.0 * hy),
        (-7.0 * hx, 11.0 * hy),
        (40.0 * hx, 25.0 * hy),
    ] {
        let closed = rectangle_potential(x, y, hx, hy);
        let quad = polar_quadrature(x, y, hx, hy);
        let e = rel(closed, quad);
        println!(
            "({:+.2} hx, {:+.2} hy): closed {closed:.12e} m, quadrature {quad:.12e} m, {e:+.1e}",
            x / hx,
            y / hy
        );
        worst = worst.max(e.abs());
        // the integrand is even in x and in y
        for (sx, sy) in [(-1.0, 1.0), (1.0, -1.0)] {
            let m = rectangle_potential(sx * x, sy * y, hx, hy);
            assert!(
                rel(m, closed).abs() < 1e-13,
                "mirror ({x}, {y}): {m} {closed}"
            );
        }
    }
    println!("largest difference from quadrature: {worst:.1e}");
    assert!(worst < 1e-9, "{worst}");

    let area = 4.0 * hx * hy;
    let mut last = f64::INFINITY;
    for r in [5.0 * hx, 20.0 * hx, 100.0 * hx, 1000.0 * hx] {
        let (x, y) = (0.6 * r, 0.8 * r);
        let e = rel(rectangle_potential(x, y, hx, hy) * r / area, 1.0).abs();
        let bound = (hx * hx + hy * hy) / (r * r);
        println!(
            "far field r = {:.0} hx: {e:.2e} (bound {bound:.2e})",
            r / hx
        );
        assert!(e < bound && e < last, "r {r}: {e}");
        last = e;
    }
}

/// The approach constant: Hertz's pressure on a circle, `p0 sqrt(1 - r²/a²)`, summed with the
/// rectangle coefficients over a grid of 0.01 a elements and `1/(π E*)`, gives Johnson's
/// central approach `π p0 a / (2 E*)` (3.41a). Bound 1e-4: the midpoint rule on the pressure's
/// square-root edge, measured 1.6e-6 (a wrong constant would be off by a factor, e.g. 2 for a
/// one-body formula).
#[test]
fn the_approach_constant_holds_on_hertzs_circle() {
    let e_star = steel().e_star;
    let (a, p0) = (6e-3, 1.0e9);
    let n = 200;
    let h = 2.0 * a / n as f64;
    let mut u = 0.0;
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (-a + (i as f64 + 0.5) * h, -a + (j as f64 + 0.5) * h);
            let q = 1.0 - (x * x + y * y) / (a * a);
            if q > 0.0 {
                u += p0 * q.sqrt() * rectangle_potential(x, y, 0.5 * h, 0.5 * h);
            }
        }
    }
    u /= PI * e_star;
    let johnson = PI * p0 * a / (2.0 * e_star);
    let e = rel(u, johnson);
    println!("central approach {u:.6e} m, pi p0 a / (2 E*) = {johnson:.6e} m ({e:+.2e})");
    assert!(e.abs() < 1e-4, "{e}");
}

/// One Hertz case on the reference's grid: the gap `A x² + B s² - δ` with B = 1 1/m, A = ratio
/// B, δ = 0.1 mm, on `n` elements per Hertz semi-axis (dx = a / n, strips b / n wide), the
/// strips' lattice shifted by `offset` strips.
struct HertzCase {
    hertz: fmu_wagons::contact::hertz::HertzContact,
    contact: HalfSpaceContact,
    centre: Vec<f64>,
    width: f64,
    seconds: f64,
}

fn hertz_case(ratio: f64, n: f64, offset: f64) -> HertzCase {
    let (b_curv, delta) = (1.0, 1e-4);
    let a_curv = ratio * b_curv;
    let shape =
        HertzShape::solve(RelativeCurvatures::new(a_curv, b_curv).unwrap(), steel()).unwrap();
    let hertz = shape.at_penetration(delta);
    let (dx, w) = (hertz.a / n, hertz.b / n);
    let m = ((delta / b_curv).sqrt() / w).ceil() as i64 + 1;
    let centre: Vec<f64> = (-m..=m).map(|k| (k as f64 + offset) * w).collect();
    let width = vec![w; centre.len()];
    let overlap: Vec<f64> = centre.iter().map(|s| delta - b_curv * s * s).collect();
    let curvature = vec![a_curv; centre.len()];
    let strips = Strips {
        centre: &centre,
        width: &width,
        overlap: &overlap,
        rolling_curvature: &curvature,
    };
    let t = std::time::Instant::now();
    let contact = solve(
        steel(),
        &strips,
        &HalfSpaceSettings {
            dx,
            tolerance: 1e-10,
            max_iterations: 2000,
        },
    )
    .unwrap();
    HertzCase {
        hertz,
        contact,
        centre,
        width: w,
        seconds: t.elapsed().as_secs_f64(),
    }
}

/// Hertz's solution from the reference, A/B = 0.2, 1, 5, on grids of about 5, 10 and 20
/// elements per semi-axis, each at two positions of the grid against the ellipse (centred, and
/// shifted by a fraction of an element with a non-integer count): N against `HertzShape` at
/// the same approach, the semi-axes on the centre lines (the extent of the loaded elements)
/// within one element, the contact conditions to 1e-6 of δ. The N bounds, 0.5 % / 0.2 % /
/// 0.05 % at 5 / 10 / 20 elements per semi-axis, are the refinement study's largest errors
/// (0.21 / 0.08 / 0.017 %, measured) with a factor 2.5 for other grid positions.
#[test]
fn hertz_is_reproduced_to_the_grids_discretisation() {
    let grids = [
        (5.0, 0.0, 5e-3),
        (5.37, 0.5, 5e-3),
        (10.0, 0.0, 2e-3),
        (10.7, 0.37, 2e-3),
        (20.0, 0.0, 5e-4),
        (20.3, 0.13, 5e-4),
    ];
    println!(
        "A/B  n/semi-axis  offset  N_ref/N_H-1  a err (elements)  b err  p_max/p0-1  iterations  s"
    );
    for ratio in [0.2, 1.0, 5.0] {
        let mut last = f64::INFINITY;
        for (n, offset, bound) in grids {
            let c = hertz_case(ratio, n, offset);
            let h = &c.hertz;
            let r = &c.contact;
            let e = rel(r.normal_force, h.normal_force);
            let nx = r.nx();
            let j0 = c
                .centre
                .iter()
                .position(|s| s.abs() <= 0.5 * c.width + 1e-15)
                .unwrap();
            let i0 = nx / 2;
            let a = (0..nx).filter(|&i| r.pressure_at(j0, i) > 0.0).count() as f64 * r.dx / 2.0;
            let b = (0..c.centre.len())
                .filter(|&j| r.pressure_at(j, i0) > 0.0)
                .count() as f64
                * c.width
                / 2.0;
            let (ea, eb) = ((a - h.a) / r.dx, (b - h.b) / c.width);
            let ep = rel(r.max_pressure, h.max_pressure);
            println!(
                "{ratio:4}  {n:5.2}  {offset:.2}  {:+.4} %  {ea:+.2}  {eb:+.2}  {:+.2} %  {}  {:.3}",
                e * 100.0,
                ep * 100.0,
                r.iterations,
                c.seconds
            );
            assert!(e.abs() < bound, "A/B {ratio} n {n}: N {e}");
            assert!(
                ea.abs() <= 1.0 && eb.abs() <= 1.0,
                "A/B {ratio} n {n}: {ea} {eb}"
            );
            assert!(
                r.gap_residual < 1e-6 * 1e-4 && r.penetration < 1e-6 * 1e-4,
                "A/B {ratio} n {n}: {} {}",
                r.gap_residual,
                r.penetration
            );
            if offset == 0.0 && n >= 10.0 {
                // centred grids: the error falls from 10 to 20 elements (at 5 it is small by
                // cancellation at some ratios: 0.005 % at A/B = 1)
                assert!(e.abs() < last, "A/B {ratio} n {n}: {e} after {last}");
                last = e.abs();
            }
        }
    }
}

/// Bad input is an error naming it.
#[test]
fn bad_input_is_an_error_naming_it() {
    let settings = HalfSpaceSettings {
        dx: 1e-4,
        tolerance: 1e-10,
        max_iterations: 100,
    };
    let centre = [0.0, 1e-4, 3e-4];
    let width = [1e-4; 3];
    let overlap = [1e-5; 3];
    let curvature = [1.0; 3];
    let strips = |centre: &'static [f64], width: &'static [f64]| Strips {
        centre,
        width,
        overlap: &[1e-5; 3],
        rolling_curvature: &[1.0; 3],
    };
    let ok = Strips {
        centre: &centre,
        width: &width,
        overlap: &overlap,
        rolling_curvature: &curvature,
    };
    assert!(solve(steel(), &ok, &settings).is_ok());
    let unequal = solve(
        steel(),
        &strips(&[0.0, 1e-4, 3e-4], &[1e-4, 2e-4, 1e-4]),
        &settings,
    );
    assert!(
        matches!(
            unequal,
            Err(HalfSpaceError::Strip {
                name: "width",
                index: 1,
                ..
            })
        ),
        "{unequal:?}"
    );
    let off = solve(
        steel(),
        &strips(&[0.0, 1.5e-4, 3e-4], &[1e-4; 3]),
        &settings,
    );
    assert!(
        matches!(
            off,
            Err(HalfSpaceError::Strip {
                name: "centre",
                index: 1,
                ..
            })
        ),
        "{off:?}"
    );
    let bad_dx = solve(
        steel(),
        &ok,
        &HalfSpaceSettings {
            dx: 0.0,
            ..settings
        },
    );
    assert!(
        matches!(bad_dx, Err(HalfSpaceError::Parameter { name: "dx", .. })),
        "{bad_dx:?}"
    );
    let short = Strips {
        overlap: &overlap[..2],
        ..ok
    };
    assert!(matches!(
        solve(steel(), &short, &settings),
        Err(HalfSpaceError::Length {
            name: "overlap",
            len: 2,
            strips: 3
        })
    ));
    let nan = [1e-5, f64::NAN, 1e-5];
    let with_nan = Strips {
        overlap: &nan,
        ..ok
    };
    assert!(matches!(
        solve(steel(), &with_nan, &settings),
        Err(HalfSpaceError::Strip {
            name: "overlap",
            index: 1,
            ..
        })
    ));
    let few = solve(
        steel(),
        &ok,
        &HalfSpaceSettings {
            max_iterations: 1,
            ..settings
        },
    );
    assert!(
        matches!(few, Err(HalfSpaceError::NotConverged { iterations: 1, .. })),
        "{few:?}"
    );
    let none = solve(
        steel(),
        &Strips {
            overlap: &[-1e-5; 3],
            ..ok
        },
        &settings,
    )
    .unwrap();
    assert_eq!((none.normal_force, none.area), (0.0, 0.0));
}

// ---------------------------------------------------------------------------------------------
// The wheelset: the reference against Kik-Piotrowski and the table's Hertz.

struct Setup {
    model: WheelsetContactModel,
    geometry: WheelsetGeometry,
    /// the band test's strips (0.1 mm), for Kik-Piotrowski as contact_band_forces.rs runs it
    fine: WheelStrips,
    /// the reference's strips, 0.8 / 0.4 / 0.2 mm
    coarse: [WheelStrips; 3],
    kp: KikPiotrowski,
    modulus: ContactModulus,
}

const COARSE_WIDTHS: [f64; 3] = [8e-4, 4e-4, 2e-4];
/// The comparison's grid: strips 0.4 mm, dx 0.4 mm (the refinement test's middle level).
const REFERENCE: usize = 1;

/// The wagon's wheelset (tests/data/contact.toml) with the table of contact_band_forces.rs
/// (dy = 0.1 mm, y_max 8 mm, yaw +-20 mrad in 5 nodes 10 mrad apart).
fn setup() -> &'static Setup {
    static SETUP: OnceLock<Setup> = OnceLock::new();
    SETUP.get_or_init(|| {
        let dir = common::crate_dir();
        let text = std::fs::read_to_string(dir.join("tests/data/contact.toml")).unwrap();
        let mut s = ContactSettings::from_toml_section(&text, "tests/data/contact.toml").unwrap();
        s.table.y_max = 0.008;
        s.table.yaw_max = 0.02;
        s.table.yaw_nodes = 5;
        let model = WheelsetContactModel::new(&common::table_only(s.clone()), &dir).unwrap();
        let w = read_profile(&dir.join(&s.wheel_profile)).unwrap();
        let r = read_profile(&dir.join(&s.rail_profile)).unwrap();
        let geometry = WheelsetGeometry::new(&w, &r, s.track, s.search).unwrap();
        let strips = |width| {
            WheelStrips::new(
                &geometry,
                StripSettings {
                    width,
                    lead_iterations: 3,
                    rail_step: 1.0e-5,
                },
            )
            .unwrap()
        };
        let fine = strips(1e-4);
        let coarse = COARSE_WIDTHS.map(strips);
        let modulus =
            ContactModulus::identical(s.material.young_modulus, s.material.poisson_ratio).unwrap();
        let kp = KikPiotrowski::new(modulus, PAPER_VIRTUAL_PENETRATION).unwrap();
        Setup {
            model,
            geometry,
            fine,
            coarse,
            kp,
            modulus,
        }
    })
}

/// The table model's total normal force of the `side` wheel, as `table_sum` in
/// contact_band_forces.rs.
fn table_total(side: Side, p: WheelsetPose) -> f64 {
    let w = common::table_wheel(&setup().model, side, &p);
    w.points[..w.count]
        .iter()
        .map(|q| q.normal_force.max(0.0))
        .sum()
}

/// The strips of the overlap regions at the pose, seeded by the table's points.
fn strips_at(strips: &WheelStrips, side: Side, p: WheelsetPose) -> Vec<StripAtPose> {
    let s = setup();
    common::overlap_strips(strips, &s.geometry, s.model.table(), side, &p, 2000)
}

impl StripColumns {
    fn kik_piotrowski(&self) -> f64 {
        let mut share = vec![0.0; self.centre.len()];
        setup()
            .kp
            .solve(&self.strips(), &mut share)
            .unwrap()
            .normal_force()
    }

    /// The reference at element length `dx` (m): the solution and its wall-clock time (s).
    fn reference(&self, dx: f64) -> (HalfSpaceContact, f64) {
        let t = std::time::Instant::now();
        let r = solve(
            setup().modulus,
            &self.strips(),
            &HalfSpaceSettings {
                dx,
                tolerance: 1e-10,
                max_iterations: 5000,
            },
        )
        .unwrap();
        (r, t.elapsed().as_secs_f64())
    }
}

/// Hertz at the loaded pose without the table: per overlap region of the 0.1 mm strips, the
/// deepest interpenetrating gap minimum of the pose (`gap_minima`) with its own curvatures,
/// as contact_loaded_pose.rs's reference (what the table would give were its linearisation
/// exact).
fn hertz_at_pose(side: Side, p: WheelsetPose) -> f64 {
    let s = setup();
    let strips = strips_at(&s.fine, side, p);
    let minima = s.geometry.gap_minima(side, p.y, p.yaw, p.roll, p.z);
    let mut total = 0.0;
    let mut start = 0;
    while start < strips.len() {
        let mut end = start + 1;
        while end < strips.len() && strips[end].index == strips[end - 1].index + 1 {
            end += 1;
        }
        let (lo, hi) = (strips[start].s_wheel, strips[end - 1].s_wheel);
        let deepest = minima
            .iter()
            .filter(|q| q.gap < 0.0 && (lo..=hi).contains(&q.s_wheel))
            .min_by(|a, b| a.gap.total_cmp(&b.gap));
        if let Some(q) = deepest {
            let curv = RelativeCurvatures::new(
                0.5 * (q.wheel_rolling_curvature + q.rail_rolling_curvature),
                lateral_relative_curvature(q),
            )
            .unwrap();
            total += HertzShape::solve(curv, s.modulus)
                .unwrap()
                .at_penetration(-q.gap * q.contact_angle.cos())
                .normal_force;
        }
        start = end;
    }
    total
}

fn lowered(y: f64, yaw: f64, depth: f64) -> WheelsetPose {
    common::lowered(setup().model.table(), y, yaw, depth)
}

/// The flange band's fixed pose of contact_band_forces.rs's push test (the table's pose at
/// 6.19 mm lowered 150 um, held in height and roll) shifted to `y`.
fn pushed(y: f64, yaw: f64) -> WheelsetPose {
    WheelsetPose {
        y,
        ..lowered(0.00619, yaw, 1.5e-4)
    }
}

/// The reference converges under grid refinement: strips and dx 0.8, 0.4, 0.2 mm at the
/// tread pose where the models differ most (left wheel, y 1.0 mm, yaw 0, lowered 200 um: a
/// flat overlap 26 mm wide) and in the flange band (6.31 mm, where A jumps across the patch):
/// each refinement's change at most half the previous one, and the 0.4 mm grid (the
/// comparison's) within 0.2 % of the 0.2 mm one (bound: hertz_is_reproduced's 0.2 % at 10
/// elements per semi-axis; these patches have 10-30 at 0.4 mm).
#[test]
fn the_reference_converges_under_grid_refinement() {
    let s = setup();
    for (name, side, pose) in [
        ("tread", Side::Left, lowered(1.0e-3, 0.0, 2e-4)),
        ("flange", Side::Left, pushed(6.31e-3, 0.0)),
    ] {
        let mut n = [0.0; 3];
        for (k, strips) in s.coarse.iter().enumerate() {
            let c = StripColumns::new(&strips_at(strips, side, pose));
            let (r, t) = c.reference(COARSE_WIDTHS[k]);
            n[k] = r.normal_force;
            println!(
                "{name}: {:.1} mm grid: N {:.3} kN, {} x {} elements, {} iterations, {:.2} s",
                COARSE_WIDTHS[k] * 1e3,
                r.normal_force / 1e3,
                r.nx(),
                c.centre.len(),
                r.iterations,
                t
            );
        }
        let (d1, d2) = ((n[0] - n[1]).abs(), (n[1] - n[2]).abs());
        println!(
            "{name}: changes {:.3} % then {:.3} %",
            d1 / n[2] * 100.0,
            d2 / n[2] * 100.0
        );
        assert!(d2 <= 0.5 * d1, "{name}: {d1} then {d2}");
        assert!(d2 / n[2] < 2e-3, "{name}: {}", d2 / n[2]);
    }
}

/// One pose of the comparison: forces (N) of the reference, Kik-Piotrowski on the same
/// strips and on the band test's 0.1 mm strips, the table's Hertz and Hertz at the pose.
#[derive(Debug, Clone, Copy)]
struct Row {
    y: f64,
    yaw: f64,
    depth: f64,
    side: Side,
    reference: f64,
    kp: f64,
    kp_fine: f64,
    table: f64,
    hertz: f64,
    seconds: f64,
    elements: usize,
    iterations: usize,
}

fn row(y: f64, yaw: f64, depth: f64, side: Side, pose: WheelsetPose) -> Row {
    let s = setup();
    let c = StripColumns::new(&strips_at(&s.coarse[REFERENCE], side, pose));
    let (r, seconds) = c.reference(COARSE_WIDTHS[REFERENCE]);
    // the solver's contact conditions, to 1e-6 of the deepest overlap
    let deepest = c.overlap.iter().copied().fold(0.0, f64::max);
    assert!(
        r.gap_residual < 1e-6 * deepest && r.penetration < 1e-6 * deepest,
        "y {y} {side:?}: {} {}",
        r.gap_residual,
        r.penetration
    );
    Row {
        y,
        yaw,
        depth,
        side,
        reference: r.normal_force,
        kp: c.kik_piotrowski(),
        kp_fine: StripColumns::new(&strips_at(&s.fine, side, pose)).kik_piotrowski(),
        table: table_total(side, pose),
        hertz: hertz_at_pose(side, pose),
        seconds,
        elements: r.nx() * c.centre.len(),
        iterations: r.iterations,
    }
}

fn print_rows(rows: &[Row]) {
    println!(
        "y mm  yaw mrad  depth um  wheel  reference kN  KP %  KP(0.1 mm) %  table %  Hertz at pose %  elements  iterations  s"
    );
    for r in rows {
        println!(
            "{:.2}  {:.1}  {:.0}  {:?}  {:.2}  {:+.2}  {:+.2}  {:+.2}  {:+.2}  {}  {}  {:.3}",
            r.y * 1e3,
            r.yaw * 1e3,
            r.depth * 1e6,
            r.side,
            r.reference / 1e3,
            rel(r.kp, r.reference) * 100.0,
            rel(r.kp_fine, r.reference) * 100.0,
            rel(r.table, r.reference) * 100.0,
            rel(r.hertz, r.reference) * 100.0,
            r.elements,
            r.iterations,
            r.seconds
        );
    }
}

/// (smallest, largest) of `f` over `rows`.
fn range(rows: &[Row], f: impl Fn(&Row) -> f64) -> (f64, f64) {
    rows.iter()
        .map(f)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        })
}

/// The measurement: at the tread poses of contact_band_forces.rs (|y| 1.0-3.8 mm in 0.4 mm
/// steps, both wheels, lowered 50 and 200 um below the table's pose, yaw 0 / 8.5 / 13.7 mrad)
/// and the flange band's fixed pose (6.19 / 6.25 / 6.31 / 6.39 mm, yaw 0 and 8.5 mrad, both
/// wheels), the reference on 0.4 mm strips and dx 0.4 mm against Kik-Piotrowski on the same
/// strips, on the band test's 0.1 mm strips, the table's Hertz and Hertz at the pose. Asserted:
/// the reference's contact conditions at every pose; Kik-Piotrowski's N on the 0.4 mm strips
/// within 0.3 % of its N on the band test's 0.1 mm strips (so the comparison on the same strips
/// is the band test's comparison: 0.3 % is far below the model differences measured, 1-14 %);
/// and where the gap is Hertzian over the
/// patch (Hertz at the pose within 1 % of the reference), Kik-Piotrowski is within its Hertzian
/// error of the reference, +2.5..+4.9 % (docs/contact-forces.md) widened by that 1 % and the
/// reference's 0.2 %.
#[test]
fn the_reference_against_kik_piotrowski_and_the_tables_hertz() {
    let mut tread = Vec::new();
    for yaw in [0.0, 0.0085, 0.0137] {
        for k in (0..=14).step_by(2) {
            let y = 1.0e-3 + 0.2e-3 * k as f64;
            for depth in [5e-5, 2e-4] {
                let pose = lowered(y, yaw, depth);
                for side in [Side::Left, Side::Right] {
                    tread.push(row(y, yaw, depth, side, pose));
                }
            }
        }
    }
    let mut band = Vec::new();
    for yaw in [0.0, 0.0085] {
        for y in [6.19e-3, 6.25e-3, 6.31e-3, 6.39e-3] {
            for side in [Side::Left, Side::Right] {
                band.push(row(y, yaw, 1.5e-4, side, pushed(y, yaw)));
            }
        }
    }
    println!("tread (force differences relative to the reference):");
    print_rows(&tread);
    println!("flange band, the push test's fixed pose (left wheel flanging):");
    print_rows(&band);
    for (name, rows) in [("tread", &tread), ("band", &band)] {
        let kp = range(rows, |r| rel(r.kp, r.reference));
        let table = range(rows, |r| rel(r.table, r.reference));
        let hertz = range(rows, |r| rel(r.hertz, r.reference));
        let time = range(rows, |r| r.seconds);
        println!(
            "{name}: KP {:+.2}..{:+.2} %, table {:+.2}..{:+.2} %, Hertz at the pose {:+.2}..{:+.2} %; reference {:.3}-{:.3} s per wheel",
            kp.0 * 100.0,
            kp.1 * 100.0,
            table.0 * 100.0,
            table.1 * 100.0,
            hertz.0 * 100.0,
            hertz.1 * 100.0,
            time.0,
            time.1
        );
    }
    let all: Vec<Row> = tread.iter().chain(&band).copied().collect();
    let strip_width = range(&all, |r| rel(r.kp_fine, r.kp).abs()).1;
    println!(
        "KP: 0.1 mm against 0.4 mm strips at most {:.3} %",
        strip_width * 100.0
    );
    assert!(strip_width < 3e-3, "{strip_width}");
    let hertzian: Vec<Row> = tread
        .iter()
        .filter(|r| rel(r.hertz, r.reference).abs() < 0.01)
        .copied()
        .collect();
    let kp = range(&hertzian, |r| rel(r.kp, r.reference));
    println!(
        "{} tread poses with Hertz at the pose within 1 % of the reference: KP {:+.2}..{:+.2} %",
        hertzian.len(),
        kp.0 * 100.0,
        kp.1 * 100.0
    );
    assert!(!hertzian.is_empty());
    assert!(
        kp.0 > 0.025 - 0.012 && kp.1 < 0.049 + 0.012,
        "KP at the Hertzian poses: {kp:?}"
    );
}
