//! The track frame's kinematics (`Route::kinematics`): rotation, Omega = vee(R^T dR/ds) and
//! dOmega/ds checked against finite differences of the route itself, on the reference route and
//! on a steeper variant whose vertical curves lie inside the transitions (so that every cross
//! term of curvature, cant and grade is exercised), left- and right-hand.

// Matrix entries read clearest by index.
#![allow(clippy::needless_range_loop)]

mod common;

use fmu_ltd::route::{FrameKinematics, Route, RouteHint};
use fmu_ltd::scenario::{Hand, RouteData};

fn reference() -> Route {
    Route::from_data(&common::reference().route)
}

/// The reference route with grades of +2 %, -2 % and +1 % whose breaks (vertical curves of
/// 1000 m radius: 40 m and 30 m long) fall inside the first curve's entry transition
/// (28005-28045 m in 28000-28050 m) and inside the second curve's entry transition
/// (32010-32040 m in 32000-32050 m); the second curve turned right-hand.
fn steep() -> Route {
    let mut sc = common::reference();
    let r: &mut RouteData = &mut sc.route;
    r.vertical_curve_radius = 1000.0;
    r.grade[0].to = 28_025.0;
    r.grade[0].gradient = 0.02;
    r.grade[1].from = 28_025.0;
    r.grade[1].to = 32_025.0;
    r.grade[1].gradient = -0.02;
    r.grade[2].from = 32_025.0;
    r.grade[2].gradient = 0.01;
    r.horizontal[6].hand = Some(Hand::Right);
    sc.validate("steep variant").expect("valid variant");
    Route::from_data(&sc.route)
}

/// Points at least 1 m from every break: tangent, transition (curvature and cant ramps),
/// circle, vertical curve; on the steep variant the transitions with a vertical curve inside.
const REFERENCE_POINTS: [f64; 7] = [
    27_000.0, 28_025.0, 28_200.0, 28_375.0, 30_500.0, 32_020.0, 32_200.0,
];
const STEEP_POINTS: [f64; 8] = [
    28_015.0, 28_025.0, 28_040.0, 28_048.0, 28_200.0, 32_020.0, 32_030.0, 32_200.0,
];

fn mat_t_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[k][i] * b[k][j]).sum();
        }
    }
    c
}

fn both() -> Vec<(&'static str, Route, Vec<f64>)> {
    vec![
        ("reference", reference(), REFERENCE_POINTS.to_vec()),
        ("steep", steep(), STEEP_POINTS.to_vec()),
    ]
}

#[test]
fn rotation_is_proper_orthonormal_and_matches_the_track_frame() {
    for (name, r, _) in both() {
        let mut s = r.start();
        while s <= r.end() {
            let k = r.kinematics(s);
            let rr = mat_t_mul(&k.rotation, &k.rotation);
            for (i, row) in rr.iter().enumerate() {
                for (j, v) in row.iter().enumerate() {
                    let e = if i == j { 1.0 } else { 0.0 };
                    // Products of unit-length rounded entries: a few ulp.
                    assert!(
                        (v - e).abs() < 1e-14,
                        "{name} s {s}: R^T R [{i}][{j}] = {v}"
                    );
                }
            }
            let m = &k.rotation;
            let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
            assert!((det - 1.0).abs() < 1e-14, "{name} s {s}: det {det}");
            // The same frame as TrackFrame: x = (cos h cos p, sin h cos p, sin p), and the
            // track's y axis has the elevation component cos p sin(roll).
            let f = r.frame(s);
            let ex = [
                f.heading.cos() * f.pitch.cos(),
                f.heading.sin() * f.pitch.cos(),
                f.pitch.sin(),
            ];
            for i in 0..3 {
                assert!((m[i][0] - ex[i]).abs() < 1e-13, "{name} s {s}: R e_x [{i}]");
            }
            assert!((m[2][1] - f.pitch.cos() * f.roll.sin()).abs() < 1e-14);
            // Circles on a constant grade: the frame takes the closed-form integral, the
            // track frame the 8-point rule, both exact to rounding (positions of 3e4 m).
            for i in 0..3 {
                assert!(
                    (k.position[i] - f.position[i]).abs() < 1e-10,
                    "{name} s {s}: position {:?} vs {:?}",
                    k.position,
                    f.position
                );
            }
            assert_eq!(k.curvature, r.curvature(s));
            assert_eq!(k.grade, r.grade(s));
            assert!((k.cant_angle - r.cant_angle(s)).abs() < 1e-15);
            s += 37.3;
        }
    }
}

/// Central difference of R^T dR/ds, its skew part as a vector.
fn omega_fd(r: &Route, s: f64, h: f64) -> [f64; 3] {
    let (a, b, c) = (r.kinematics(s + h), r.kinematics(s - h), r.kinematics(s));
    let mut d = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            d[i][j] = (a.rotation[i][j] - b.rotation[i][j]) / (2.0 * h);
        }
    }
    let w = mat_t_mul(&c.rotation, &d);
    [
        0.5 * (w[2][1] - w[1][2]),
        0.5 * (w[0][2] - w[2][0]),
        0.5 * (w[1][0] - w[0][1]),
    ]
}

#[test]
fn omega_is_the_derivative_of_the_rotation() {
    // Central difference with h = 0.1 m: truncation h^2 / 6 |R'''|, and on these routes
    // |Omega| <= 1e-2 1/m, |Omega'| <= 2e-4 1/m^2, |Omega''| <= 1e-6 1/m^3, so |R'''| <=
    // |Omega|^3 + 3 |Omega| |Omega'| + |Omega''| < 1e-5 1/m^3: 1.7e-8 1/m; rounding of R (1e-16)
    // over 2h adds 1e-15.
    let h = 0.1;
    let tol = h * h / 6.0 * 1e-5 + 1e-14;
    for (name, r, points) in both() {
        for &s in &points {
            let k = r.kinematics(s);
            let fd = omega_fd(&r, s, h);
            for i in 0..3 {
                assert!(
                    (k.omega[i] - fd[i]).abs() < tol,
                    "{name} s {s}: Omega[{i}] {} vs finite difference {}",
                    k.omega[i],
                    fd[i]
                );
            }
        }
    }
    // The figures are not trivial: in the steep transition every component is non-zero (roll
    // rate, the curvature's and the grade rate's shares in y and z).
    let k = steep().kinematics(28_025.0);
    assert!(k.omega.iter().all(|w| w.abs() > 1e-4), "{:?}", k.omega);
}

#[test]
fn omega_rate_is_the_derivative_of_omega() {
    // Central difference with h = 0.5 m: truncation h^2 / 6 |Omega'''|; within a piece the
    // third derivative is built from products of three rates (curvature rate 1e-4 1/m^2, cant
    // angle rate 2e-3 1/m, grade rate 1e-3 1/m, curvature 5e-3 1/m): < 1e-8 1/m^4, so 4e-10;
    // Omega (1e-2) is exact to 1e-17, which over 2h adds 1e-17.
    let h = 0.5;
    let tol = h * h / 6.0 * 1e-8 + 1e-15;
    for (name, r, points) in both() {
        for &s in &points {
            let k = r.kinematics(s);
            let (a, b) = (r.kinematics(s + h), r.kinematics(s - h));
            for i in 0..3 {
                let fd = (a.omega[i] - b.omega[i]) / (2.0 * h);
                assert!(
                    (k.omega_rate[i] - fd).abs() < tol,
                    "{name} s {s}: Omega'[{i}] {} vs finite difference {fd}",
                    k.omega_rate[i]
                );
            }
        }
    }
    // Inside a clothoid with its linear cant ramp Omega' is not zero: in z it is the curvature
    // rate 1/(200 m 50 m), times cos(cant angle) = 0.9986 and less psi' sin(roll) roll'
    // (0.3 %); and in a circle on a constant grade it is zero.
    let r = reference();
    let k = r.kinematics(28_025.0);
    let dk = 1.0 / (200.0 * 50.0);
    assert!(
        (k.omega_rate[2] - dk).abs() < 0.01 * dk,
        "{:?}",
        k.omega_rate
    );
    let k = steep().kinematics(28_200.0);
    assert!(
        k.omega_rate.iter().all(|w| w.abs() < 1e-18),
        "{:?}",
        k.omega_rate
    );
}

#[test]
fn position_moves_along_the_frame_x_axis() {
    // dr0/ds = R e_x: the chainage is the arc length in space. Central difference with h =
    // 0.05 m: truncation h^2 / 6 |r0'''| with |r0'''| <= |Omega|^2 + |Omega'| < 3e-4 1/m^2:
    // 1.3e-7; positions up to 2e4 m carry 4e-12 m of rounding, over 2h 4e-11.
    let h = 0.05;
    let tol = h * h / 6.0 * 3e-4 + 1e-10;
    for (name, r, points) in both() {
        let mut all = points.clone();
        all.extend([20_500.0, 35_000.0, 39_990.0]);
        for &s in &all {
            let k = r.kinematics(s);
            let (a, b) = (r.kinematics(s + h), r.kinematics(s - h));
            for i in 0..3 {
                let fd = (a.position[i] - b.position[i]) / (2.0 * h);
                assert!(
                    (fd - k.rotation[i][0]).abs() < tol,
                    "{name} s {s}: dr0/ds[{i}] {fd} vs R e_x {}",
                    k.rotation[i][0]
                );
            }
        }
    }
}

#[test]
fn plan_position_against_an_independent_quadrature() {
    // The plan position from the nodes against a composite Simpson rule, written here, of
    // cos(asin g) (cos, sin)(heading) from the route's heading and grade, over the steep
    // variant's first curve (transition with vertical curve, circle on -2 %, exit transition).
    // Simpson with 0.01 m panels: h^4/180 |f''''| ~ 1e-8 * 1e-9 per metre, nil; summation
    // rounding over 1e5 panels ~1e-11 m.
    let r = steep();
    let s0 = 27_990.0;
    let p0 = r.position(s0);
    // The increment from s0 (summed from zero, so its rounding stays ~1e-13 m per panel).
    let mut p = [0.0; 2];
    let f = |s: f64| {
        let (sh, ch) = r.heading(s).sin_cos();
        let cp = (1.0 - r.grade(s).powi(2)).sqrt();
        [cp * ch, cp * sh]
    };
    let dh = 0.01;
    let mut s = s0;
    for end in [28_005.0, 28_045.0, 28_050.0, 28_350.0, 28_400.0, 28_410.0] {
        // Panels end exactly at every break (where the integrand's derivatives jump).
        let n = ((end - s) / dh).round() as usize;
        let w = (end - s) / n as f64;
        for j in 0..n {
            let a = s + j as f64 * w;
            let (fa, fm, fb) = (f(a), f(a + 0.5 * w), f(a + w));
            for i in 0..2 {
                p[i] += w / 6.0 * (fa[i] + 4.0 * fm[i] + fb[i]);
            }
        }
        s = end;
        let q = r.position(end);
        let q = [q[0] - p0[0], q[1] - p0[1]];
        let d = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
        assert!(d < 1e-9, "at {end}: {q:?} vs quadrature {p:?} ({d} m)");
    }
}

#[test]
fn hinted_lookups_equal_unhinted_forward_and_backward() {
    for (name, r, _) in both() {
        let mut hint = RouteHint::default();
        let check = |s: f64, hint: &mut RouteHint| {
            let a: FrameKinematics = r.kinematics_hinted(s, hint);
            assert_eq!(a, r.kinematics(s), "{name} s {s}");
        };
        // Forward in 0.37 m steps over both curves and a grade break, then back; and jumps.
        let mut s = 27_990.0;
        while s < 32_410.0 {
            check(s, &mut hint);
            s += 0.37;
        }
        while s > 27_990.0 {
            check(s, &mut hint);
            s -= 0.37;
        }
        for s in [39_000.0, 20_001.0, 28_050.0, 28_050.0 - 1e-9, 30_500.0] {
            check(s, &mut hint);
        }
    }
}

/// The track frame is continuous where the route's pieces join (a discontinuity of 0.01 mm in
/// rail level is a tenth of the wheels' static Hertz approach, about 0.1 mm, and would load or
/// unload a wheel impulsively): position within 1e-8 m and rotation within 1e-9 across every
/// break, from 1e-7 m before to 1e-7 m after (the frame itself moves 1e-7 m along x, and turns
/// by at most Omega 1e-7 m there).
#[test]
fn the_frame_is_continuous_across_every_break() {
    for (name, route, _) in both() {
        for s in route.kinks() {
            let (a, b) = (route.kinematics(s - 1e-7), route.kinematics(s + 1e-7));
            let mut dp = 0.0_f64;
            for i in 0..3 {
                // Less the frame's own travel along its x axis over 2e-7 m.
                let travel = a.rotation[i][0] * 2e-7;
                dp = dp.max((b.position[i] - a.position[i] - travel).abs());
            }
            assert!(
                dp < 1e-8,
                "{name}: the frame's position jumps by {dp:e} m at s = {s} m"
            );
            let mut dr = 0.0_f64;
            for i in 0..3 {
                for j in 0..3 {
                    dr = dr.max((b.rotation[i][j] - a.rotation[i][j]).abs());
                }
            }
            assert!(
                dr < 1e-9,
                "{name}: the frame's rotation jumps by {dr:e} at s = {s} m"
            );
        }
    }
}

#[test]
fn frames_in_circles_take_the_closed_form_equal_to_the_rule() {
    // In a circle on a constant grade the frame's plan position and tangent come from the
    // closed-form integral; the plan position and the train's chord geometry from the 8-point
    // rule. Both are exact to rounding (the rule's error at a node phase of 0.05 is below
    // 1e-20 relative): equal to 1e-10 m at chainages of 3e4 m (rounding ~4e-12 m) and 1e-14
    // in the tangent, at every 0.37 m through the reference route's first circle (level) and
    // the steep variant's right-hand second circle (on +1 %).
    let cases = [
        ("reference", reference(), 28_051.0, 28_349.0),
        ("steep", steep(), 32_051.0, 32_349.0),
    ];
    for (name, r, from, to) in cases {
        let mut hint = RouteHint::default();
        let mut s = from;
        let mut checked = 0;
        while s < to {
            let k = r.kinematics(s);
            let p = r.position(s);
            let (q, t) = r.point_and_tangent_hinted(s, &mut hint);
            for i in 0..2 {
                assert!(
                    (k.position[i] - p[i]).abs() < 1e-10 && (k.position[i] - q[i]).abs() < 1e-10,
                    "{name} s {s}: position[{i}] {} vs rule {} / {}",
                    k.position[i],
                    p[i],
                    q[i]
                );
                assert!(
                    (k.rotation[i][0] - t[i]).abs() < 1e-14,
                    "{name} s {s}: tangent[{i}] {} vs rule {}",
                    k.rotation[i][0],
                    t[i]
                );
            }
            assert!(k.curvature.abs() > 1e-3, "{name} s {s}: in the circle");
            checked += 1;
            s += 0.37;
        }
        assert!(checked > 800);
    }
}
