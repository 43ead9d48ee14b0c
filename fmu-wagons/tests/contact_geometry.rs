//! Contact geometry: analytic limits (cone on a crowned rail, yawed cone), symmetry, the profile
//! reader round trip, and the Manchester S1002 / UIC60 set-up against published CONTACT results.

use fmu_wagons::contact::geometry::*;
use fmu_wagons::contact::profile::{parse_profile, read_profile, Profile, ProfileKind};
use std::path::Path;

fn profiles_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles")
}

fn manchester() -> WheelsetGeometry {
    let w = read_profile(&profiles_dir().join("MBench_S1002_v3.prw")).unwrap();
    let r = read_profile(&profiles_dir().join("MBench_UIC60_v3.prr")).unwrap();
    WheelsetGeometry::new(&w, &r, manchester_dims(), SearchSettings::default()).unwrap()
}

mod common;
use common::manchester_dims;

/// Cone of slope `lambda` (radius decreasing outward), no flange, SIMPACK axes (z down).
fn cone_wheel(lambda: f64) -> Profile {
    let points = (-700..=700).map(|k| {
        let s = k as f64 * 1e-4;
        [s, -lambda * s]
    });
    Profile {
        kind: ProfileKind::Wheel,
        points: points.collect(),
        source: "cone".into(),
    }
}

/// Circular crown of radius `radius`, top at s = 0, z down.
fn crowned_rail(radius: f64) -> Profile {
    let points = (-350..=350).map(|k| {
        let s = k as f64 * 1e-4;
        [s, radius - (radius * radius - s * s).sqrt()]
    });
    Profile {
        kind: ProfileKind::Rail,
        points: points.collect(),
        source: "crown".into(),
    }
}

fn cone_dims() -> TrackWheelset {
    TrackWheelset {
        gauge: 1.435,
        gauge_depth: 0.001,
        rail_inclination: 0.0,
        flange_back_distance: 1.360,
        flange_back_to_taping_line: 0.070,
        nominal_radius: 0.46,
    }
}

/// Independent solution for cones on circular crowns at yaw 0: each wheel's generatrix is a
/// straight line tangent to the rail circle; Newton on (height, roll). Returns
/// (roll, r_left, r_right).
fn cone_reference(
    lambda: f64,
    crown: f64,
    y: f64,
    rail_origin: f64,
    taping: f64,
    r0: f64,
) -> (f64, f64, f64) {
    // distance residuals and contact wheel coordinates for (z, phi)
    let eval = |z: f64, phi: f64| -> ([f64; 2], [f64; 2]) {
        let (sf, cf) = phi.sin_cos();
        let rot = |p: [f64; 2]| [cf * p[0] - sf * p[1], sf * p[0] + cf * p[1]];
        let mut res = [0.0; 2];
        let mut s_c = [0.0; 2];
        for (k, sigma) in [1.0f64, -1.0].iter().enumerate() {
            let a_local = [sigma * taping, -r0];
            let d_local = [sigma * 1.0, lambda];
            let a = rot(a_local);
            let a = [a[0] + y, a[1] + z];
            let dn = (1.0 + lambda * lambda).sqrt();
            let d = rot(d_local);
            let d = [d[0] / dn, d[1] / dn];
            // downward normal of the line
            let n = if *sigma > 0.0 {
                [d[1], -d[0]]
            } else {
                [-d[1], d[0]]
            };
            let c = [sigma * rail_origin, -crown];
            res[k] = (c[0] - a[0]) * n[0] + (c[1] - a[1]) * n[1] - crown;
            let foot = [c[0] - crown * n[0], c[1] - crown * n[1]];
            s_c[k] = ((foot[0] - a[0]) * d[0] + (foot[1] - a[1]) * d[1]) / dn;
        }
        (res, s_c)
    };
    let (mut z, mut phi) = (r0, 0.0);
    for _ in 0..50 {
        let (f, _) = eval(z, phi);
        let h = 1e-7;
        let (fz, _) = eval(z + h, phi);
        let (fp, _) = eval(z, phi + h);
        let j = [
            [(fz[0] - f[0]) / h, (fp[0] - f[0]) / h],
            [(fz[1] - f[1]) / h, (fp[1] - f[1]) / h],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let dz = (f[0] * j[1][1] - f[1] * j[0][1]) / det;
        let dp = (j[0][0] * f[1] - j[1][0] * f[0]) / det;
        z -= dz;
        phi -= dp;
        if dz.abs() + dp.abs() < 1e-15 {
            break;
        }
    }
    let (_, s_c) = eval(z, phi);
    (phi, r0 - lambda * s_c[0], r0 - lambda * s_c[1])
}

#[test]
fn cone_on_crowned_rail_gives_rolling_radius_difference_2_lambda_y() {
    let lambda = 0.05;
    let crown = 0.3;
    let g = WheelsetGeometry::new(
        &cone_wheel(lambda),
        &crowned_rail(crown),
        cone_dims(),
        SearchSettings::default(),
    )
    .unwrap();
    for &y in &[-0.004, -0.001, 0.0005, 0.002, 0.006] {
        let c = g.solve(y, 0.0, 0.0).unwrap();
        let dr = c.rolling_radius_difference();
        let (phi, rl, rr) =
            cone_reference(lambda, crown, y, g.rail_origin(), g.taping_line(), 0.46);
        // against the independent tangent-line solution: the contact is polished to
        // d(gap)/ds = 0, the spline of the circle is exact to ~1e-12 m
        assert!(
            (dr - (rl - rr)).abs() < 1e-12,
            "y {y}: dr {dr} vs reference {}",
            rl - rr
        );
        assert!(
            (c.roll - phi).abs() < 1e-11,
            "y {y}: roll {} vs {phi}",
            c.roll
        );
        // against the linear theory: dr = 2 lambda y when roll is neglected. Roll phi ~ dr / 2e
        // (e = half the distance of the contact points) moves both wheel contacts by
        // (r0 + R cos alpha) phi, so to first order dr = 2 lambda y / (1 - lambda (r0 + R cos
        // alpha) / e): 5 % above 2 lambda y here. The remaining terms are second order
        // (phi^2) or come from the O(lambda) changes of the lever arms the formula neglects:
        // 0.5 % bounds them.
        let e = 0.5 * (c.left.primary().y - c.right.primary().y);
        let alpha = lambda.atan();
        let linear = 2.0 * lambda * y / (1.0 - lambda * (0.46 + crown * alpha.cos()) / e);
        assert!(
            (dr - linear).abs() < 5e-3 * linear.abs(),
            "y {y}: dr {dr} vs {linear} (2 lambda y = {})",
            2.0 * lambda * y
        );
        assert!(
            (dr / (2.0 * lambda * y) - 1.0).abs() < 0.06,
            "y {y}: dr {dr} vs 2 lambda y"
        );
        assert_eq!(c.left.count, 1);
        assert_eq!(c.right.count, 1);
        // contact angle of a cone rolled by phi: atan(lambda) + phi on the left, - phi on the
        // right (to the spline's interpolation error of the crown)
        assert!((c.left.primary().contact_angle - (lambda.atan() + c.roll)).abs() < 1e-11);
        assert!((c.right.primary().contact_angle - (lambda.atan() - c.roll)).abs() < 1e-11);
    }
}

#[test]
fn yawed_cone_moves_the_contact_point_as_the_analytic_expression() {
    // cone angle alpha = atan(lambda); the wheel normal has no longitudinal component at the
    // circle angle t with sin t = tan(alpha) tan(psi), so the contact leads the wheel centre by
    // r sin t cos psi = r tan(alpha) sin psi, and the track-frame contact angle is
    // atan(tan(alpha) / (cos psi cos t)); on a crown of radius R the rail contact is at
    // s_r = -R sin(delta).
    let lambda = 0.2;
    let crown = 0.1;
    let g = WheelsetGeometry::new(
        &cone_wheel(lambda),
        &crowned_rail(crown),
        cone_dims(),
        SearchSettings::default(),
    )
    .unwrap();
    let alpha = lambda.atan();
    // tolerance: the contact is polished to d(gap)/ds = 0 (rounding level); 1e-11 leaves room
    // for the spline's interpolation of the circle (~1e-12 m at 0.1 mm point spacing)
    let tol = 1e-11;
    for &psi in &[0.01f64, 0.03, -0.02] {
        let c = g.solve(0.0, psi, 0.0).unwrap();
        assert!(
            c.roll.abs() < 1e-10,
            "symmetric under a half turn about z: roll {}",
            c.roll
        );
        let t = (alpha.tan() * psi.tan()).asin();
        let delta = (alpha.tan() / (psi.cos() * t.cos())).atan();
        for side in [Side::Left, Side::Right] {
            let p = c.wheel(side).primary();
            let sigma = side.sigma();
            let r = p.rolling_radius;
            // wheel circle centre: axle direction (-sin psi, cos psi, 0) times sigma (taping + s)
            let centre_x = -sigma * (g.taping_line() + p.s_wheel) * psi.sin();
            let lead = p.x - centre_x;
            let expected_lead = sigma * r * alpha.tan() * psi.sin();
            assert!(
                (lead - expected_lead).abs() < tol * 0.1,
                "{side:?} psi {psi}: lead {lead} vs {expected_lead}"
            );
            assert!(
                (p.contact_angle - delta).abs() < tol,
                "{side:?} psi {psi}: angle {} vs {delta}",
                p.contact_angle
            );
            assert!(
                (p.s_rail + crown * delta.sin()).abs() < tol * 0.1,
                "{side:?} psi {psi}: s_rail {}",
                p.s_rail
            );
            // lateral position of the contact relative to the circle centre: r sin t sin psi
            let centre_y = sigma * (g.taping_line() + p.s_wheel) * psi.cos();
            let expected_dy = r * (sigma * t).sin() * psi.sin(); // t changes sign with the side
            assert!(
                (p.y - centre_y - expected_dy).abs() < tol * 0.1,
                "{side:?} psi {psi}: lateral shift of the contact"
            );
        }
    }
}

#[test]
fn zero_shift_is_symmetric_and_shifts_are_antisymmetric() {
    let g = manchester();
    let c = g.solve(0.0, 0.0, 0.0).unwrap();
    assert!(c.roll.abs() < 1e-12, "roll at y = 0: {}", c.roll);
    assert_eq!(c.left.count, c.right.count);
    for (l, r) in c.left.points().iter().zip(c.right.points()) {
        assert!((l.y + r.y).abs() < 1e-12);
        assert!((l.contact_angle - r.contact_angle).abs() < 1e-12);
        assert!((l.rolling_radius - r.rolling_radius).abs() < 1e-12);
    }
    for &y in &[0.001, 0.0035, 0.0062] {
        let a = g.solve(y, 0.0, 0.0).unwrap();
        let b = g.solve(-y, 0.0, 0.0).unwrap();
        assert!((a.roll + b.roll).abs() < 1e-11, "roll at +-{y}");
        assert!((a.rolling_radius_difference() + b.rolling_radius_difference()).abs() < 1e-11);
        assert!((a.left.primary().contact_angle - b.right.primary().contact_angle).abs() < 1e-10);
    }
}

#[test]
fn reader_reproduces_points_written_in_another_unit_and_orientation() {
    let original = read_profile(&profiles_dir().join("MBench_S1002_v3.prw")).unwrap();
    // write the points in cm, mirrored in z, rotated by -0.1 rad, shifted, reversed, so that
    // the header's steps (shift, rotate +0.1, mirror z, inversion, units) give them back
    let f = 100.0;
    let angle: f64 = 0.1;
    let (shift_y, shift_z) = (1.5, -0.7);
    let (sa, ca) = (-angle).sin_cos();
    let mut lines = Vec::new();
    for q in original.points.iter().rev() {
        let (y, z) = (q[0] * f, -q[1] * f); // undo units, undo mirror z
        let (y, z) = (y * ca - z * sa, y * sa + z * ca); // undo rotation
        lines.push(format!("{:.15e}  {:.15e}  1.0", y - shift_y, z - shift_z));
        if lines.len() == 10 {
            lines.push("! a comment line inside the point block".into());
        }
    }
    let text = format!(
        "header.begin\n type = 1\nheader.end\nspline.begin\n shift.y = {shift_y}\n shift.z = {shift_z}\n rotate = {}\n bound.y.min = 1\n bound.y.max = 0\n bound.y.max = 0\n mirror.z = 1\n inversion = 1\n units.len.f = {f}\n units.ang.f = 57.29577951308232\n point.begin\n{}\n point.end\nspline.end\n",
        angle * 57.29577951308232,
        lines.join("\n")
    );
    let back = parse_profile(&text, "written.prw").unwrap();
    assert_eq!(back.points.len(), original.points.len());
    for (a, b) in back.points.iter().zip(&original.points) {
        // 15 printed digits of values ~ 10 cm: round-off ~1e-15 m
        assert!(
            (a[0] - b[0]).abs() < 1e-13 && (a[1] - b[1]).abs() < 1e-13,
            "{a:?} vs {b:?}"
        );
    }
}

#[test]
fn reader_cuts_at_the_y_bounds_and_clips_at_the_z_bounds() {
    // SIMPACK's step 4 (CONTACT's reader of the same files, m_profile.f90, "modification 5/6"):
    // `bound.y` removes the points outside [min, max] (trims the profile's ends), `bound.z`
    // CLIPS z to [min, max] (e.g. flattens a flange tip); dropping points by z would cut holes
    // into the middle of a profile and let the spline bridge them.
    let text = "header.begin\n type = 1\nheader.end\nspline.begin\n bound.y.min = -2.5\n \
                bound.y.max = 10\n bound.z.min = 0.5\n bound.z.max = 5\n units.len.f = 1000\n \
                point.begin\n-3 9\n-2 4\n-1 1\n0 0\n1 1\n2 4\n3 9\n point.end\nspline.end\n";
    let p = parse_profile(text, "bounds.prw").unwrap();
    let expected = [
        [-2.0, 4.0],
        [-1.0, 1.0],
        [0.0, 0.5],
        [1.0, 1.0],
        [2.0, 4.0],
        [3.0, 5.0],
    ];
    assert_eq!(p.points.len(), expected.len(), "{:?}", p.points);
    for (a, e) in p.points.iter().zip(expected) {
        assert!(
            (a[0] - e[0] * 1e-3).abs() < 1e-15 && (a[1] - e[1] * 1e-3).abs() < 1e-15,
            "{:?} vs {e:?} mm",
            p.points
        );
    }
}

#[test]
fn manchester_profiles_are_read_as_the_origin_note_says() {
    let w = read_profile(&profiles_dir().join("MBench_S1002_v3.prw")).unwrap();
    let r = read_profile(&profiles_dir().join("MBench_UIC60_v3.prr")).unwrap();
    // wheel after mirror and inversion: flange on -y, the flange tip 28 mm below the taping line
    let (ymin, ymax) = w
        .points
        .iter()
        .fold((f64::MAX, f64::MIN), |a, q| (a.0.min(q[0]), a.1.max(q[0])));
    assert!(
        (ymin + 0.0696).abs() < 1e-4 && (ymax - 0.060).abs() < 1e-9,
        "{ymin} {ymax}"
    );
    let zmax = w.points.iter().map(|q| q[1]).fold(f64::MIN, f64::max);
    assert!((zmax - 0.028).abs() < 1e-5);
    // rail: gauge side -y, origin at the top
    assert!(r.points.iter().all(|q| q[1] >= 0.0));
    let g = manchester();
    // the gauge point of the inclined UIC60 head, 14 mm below the top: 43.03 mm to the gauge
    // side (CONTACT's MBench script finds 43.031 mm by linear interpolation of the same points)
    assert!(
        (g.gauge_point() + 0.043031).abs() < 2e-6,
        "gauge point {}",
        g.gauge_point()
    );
}

#[test]
fn curvatures_are_the_uic60_radii() {
    let g = manchester();
    // at y = 0 the touching point is on the 300 mm crown
    let c = g.solve(0.0, 0.0, 0.0).unwrap();
    let k = c.left.primary().rail_lateral_curvature;
    assert!((k - 1.0 / 0.3).abs() < 0.01 / 0.3, "crown curvature {k}");
    // in flange contact the rail touches on its 13 mm gauge corner
    let c = g.solve(0.008, 0.0, 0.0).unwrap();
    let k = c.left.primary().rail_lateral_curvature;
    assert!(
        (k - 1.0 / 0.013).abs() < 0.01 / 0.013,
        "gauge corner curvature {k}"
    );
    // rolling-direction curvature of the flange: cos(delta_w) / r
    let p = c.left.primary();
    assert!(p.wheel_rolling_curvature < 1.0 / p.rolling_radius && p.wheel_rolling_curvature > 0.0);
}

/// CONTACT (Vtech CMCC, open-source), Manchester benchmark case a2.2 with S1002 / UIC60 at this
/// set-up, file `examples/mbench_a22_left.ref_out` of github.com/eve70a/CONTACT: the wheel moving
/// away from its rail (their left wheel; ours the right one at +y). Values: (y mm, wheel contact
/// outward of the taping line mm, contact angle rad, |roll| rad). CONTACT solves the elastic
/// problem at 10 kN with the benchmark's yaw of 2.4 mrad per mm, and reports the centre of the
/// contact patch, so a rigid, unyawed contact point differs by a few tenths of a mm.
const CONTACT_A22: [(f64, f64, f64, f64); 4] = [
    (0.5, 4.7204, 0.0211, 2.304e-5),
    (1.0, 6.2694, 0.0176, 5.049e-5),
    (1.5, 7.5089, 0.0152, 8.103e-5),
    (2.0, 8.5660, 0.0134, 1.128e-4),
];

#[test]
fn manchester_benchmark_against_contact() {
    let g = manchester();
    for &(y_mm, s_mm, delta, roll) in &CONTACT_A22 {
        let c = g.solve(y_mm * 1e-3, 0.0, 0.0).unwrap();
        let p = c.right.primary();
        assert!(
            (p.s_wheel * 1e3 - s_mm).abs() < 0.5,
            "y {y_mm}: wheel contact {} mm vs {s_mm}",
            p.s_wheel * 1e3
        );
        assert!(
            (p.contact_angle - delta).abs() < 0.0015,
            "y {y_mm}: angle {} vs {delta}",
            p.contact_angle
        );
        assert!(
            (c.roll.abs() - roll).abs() < 0.1 * roll,
            "y {y_mm}: roll {} vs {roll}",
            c.roll
        );
    }
    // flange contact: CONTACT's lateral force on the flanging wheel jumps from 1.4 kN to 12.5 kN
    // between y = 6.0 and 6.5 mm (testbank/test_mbench.ref_out, same case sequence)
    let onset = flange_contact_onset(&g, 0.0, 1.0, 0.010, 2.5e-4, 1e-6, false)
        .unwrap()
        .unwrap();
    assert!(
        onset > 0.0060 && onset < 0.0065,
        "flange contact onset {onset}"
    );
    let yawed = flange_contact_onset(&g, 0.0156, 1.0, 0.010, 2.5e-4, 1e-6, false)
        .unwrap()
        .unwrap();
    assert!(
        yawed > 0.0060 && yawed < 0.0065,
        "flange contact onset with the benchmark yaw {yawed}"
    );
}

#[test]
fn two_point_contact_is_found_before_flange_contact() {
    let g = manchester();
    // approaching the flange the tread point and a flange-root point coexist within 0.1 mm
    let c = g.solve(0.0045, 0.0, 0.0).unwrap();
    assert_eq!(c.left.count, 2, "{:?}", c.left);
    let p = c.left.points();
    assert!(p[0].s_wheel > p[1].s_wheel, "ordered tread first");
    assert!(p.iter().any(|q| q.gap == 0.0) || p.iter().any(|q| q.gap.abs() < 1e-12));
    assert!(p
        .iter()
        .all(|q| q.gap <= g.settings().two_point_tolerance + 1e-12));
    assert!(c.left.main().contact_angle >= p[0].contact_angle.max(p[1].contact_angle));
}

#[test]
fn bad_parameters_name_the_parameter() {
    let w = read_profile(&profiles_dir().join("MBench_S1002_v3.prw")).unwrap();
    let r = read_profile(&profiles_dir().join("MBench_UIC60_v3.prr")).unwrap();
    let mut dims = manchester_dims();
    dims.gauge = -1.0;
    let e = WheelsetGeometry::new(&w, &r, dims, SearchSettings::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("gauge"), "{e}");
    let e = WheelsetGeometry::new(&r, &w, manchester_dims(), SearchSettings::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("MBench_UIC60_v3.prr") && e.contains("wheel"),
        "{e}"
    );
    let mut dims = manchester_dims();
    dims.gauge_depth = 0.2;
    let e = WheelsetGeometry::new(&w, &r, dims, SearchSettings::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("gauge side"), "{e}");
}

#[test]
fn dimensions_read_from_toml_require_every_key() {
    let full = "gauge = 1.435\ngauge_depth = 0.014\nrail_inclination = 0.0\nflange_back_distance = 1.36\nflange_back_to_taping_line = 0.07\nnominal_radius = 0.4826\n";
    let d: TrackWheelset = toml::from_str(full).unwrap();
    assert_eq!(d.nominal_radius, 0.4826);
    let missing = full.replace("gauge_depth = 0.014\n", "");
    let e = toml::from_str::<TrackWheelset>(&missing)
        .unwrap_err()
        .to_string();
    assert!(e.contains("gauge_depth"), "{e}");
    // settings too: the data file states every one (no defaults filled in behind its back)
    let e = toml::from_str::<TableSettings>("dy = 0.0002")
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing field"), "{e}");
}

/// The rigid pose touches both rails and no point lies below its rail, also where the yawed
/// flange's gap minimum is hard to sample: S1002 / UIC60 on the wagon's wheelset (its search
/// settings) at 25-40 mrad of yaw near the root-to-flank transition (|y| 5.8-6.4 mm), where the
/// sampled flank gap (two fixed-point iterations of the circle angle) lay more than the search
/// margin above the root's although its refined minimum was lower, so the roll was solved
/// against the root and the flank then stood up to 87 um below the rail (about half the 143 um
/// static Hertz approach of a 32.5 t axle: a load the table passed on as an approach). Bound
/// 0.1 um (the roll iteration's residual is 1e-12 m, a refined minimum's location error a few
/// nanometres).
#[test]
fn the_rigid_pose_has_no_point_below_the_rail_at_large_yaw() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    let text = std::fs::read_to_string(dir.join("wagon.toml")).unwrap();
    let s = fmu_wagons::contact::wheelset::ContactSettings::from_toml_section(&text, "wagon.toml")
        .unwrap();
    let wheel = read_profile(&dir.join(&s.wheel_profile)).unwrap();
    let rail = read_profile(&dir.join(&s.rail_profile)).unwrap();
    let g = WheelsetGeometry::new(&wheel, &rail, s.track, s.search).unwrap();
    let mut worst = (0.0f64, 0.0, 0.0);
    let mut untouched = (0.0f64, 0.0, 0.0);
    for yaw in [0.025, 0.03, 0.035, 0.04, -0.035] {
        let mut guess = 0.0;
        for k in 0..=120 {
            for sign in [-1.0, 1.0] {
                let y = sign * (5.8e-3 + 5e-6 * k as f64);
                let c = g.solve(y, yaw, guess).unwrap();
                guess = c.roll;
                for side in [Side::Left, Side::Right] {
                    let lowest = c
                        .wheel(side)
                        .points()
                        .iter()
                        .map(|p| p.gap)
                        .fold(f64::INFINITY, f64::min);
                    if lowest < worst.0 {
                        worst = (lowest, y, yaw);
                    }
                    if lowest > untouched.0 {
                        untouched = (lowest, y, yaw);
                    }
                }
            }
        }
    }
    eprintln!(
        "lowest point {:.2} um at y {:.4} mm, yaw {}; a wheel's smallest gap up to {:.2} um (y {:.4} mm, yaw {})",
        worst.0 * 1e6,
        worst.1 * 1e3,
        worst.2,
        untouched.0 * 1e6,
        untouched.1 * 1e3,
        untouched.2
    );
    assert!(
        worst.0 > -1e-7,
        "a point {:.2} um below the rail",
        -worst.0 * 1e6
    );
    assert!(
        untouched.0 < 1e-7,
        "a wheel {:.2} um above its rail",
        untouched.0 * 1e6
    );
}
