//! Creep forces: Kalker's linear limit, saturation, spin, Polach against FASTSIM, the Kalker
//! table, and the creepage kinematics.

use std::f64::consts::PI;
use std::path::Path;

use fmu_wagons::contact::creep::{
    creepages, fastsim, kalker_linear, polach, ContactMaterial, ContactPatch,
    ContactPointKinematics, CreepError, Creepages, KalkerCoefficients, KalkerTable, WheelSide,
    WheelsetMotion,
};

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(name)
}

fn material() -> ContactMaterial {
    ContactMaterial::load(&data("contact_material.toml")).unwrap()
}

fn table() -> KalkerTable {
    KalkerTable::load(&data("kalker_coefficients.toml")).unwrap()
}

fn coeffs(a: f64, b: f64) -> KalkerCoefficients {
    table()
        .at_poisson(material().poisson_ratio)
        .unwrap()
        .coefficients(a, b)
}

fn cr(longitudinal: f64, lateral: f64, spin: f64) -> Creepages {
    Creepages {
        longitudinal,
        lateral,
        spin,
    }
}

/// FASTSIM grid of the tests: 60 x 60 (grid error below 0.5 % of mu N against 200 x 200).
const GRID: usize = 60;

/// Three ellipse shapes: tread-like a > b, a < b, and a slender flange-like a >> b.
const SHAPES: [(f64, f64); 3] = [(6.7e-3, 5.0e-3), (3.0e-3, 6.0e-3), (8.0e-3, 2.0e-3)];
const LOAD: f64 = 80e3;

fn rel(x: f64, y: f64) -> f64 {
    (x - y).abs() / y.abs()
}

#[test]
fn kalker_table_reproduces_its_nodes_and_interpolates() {
    let t = table();
    // At nu = 0.25 (a column of the table) the nodes come back exactly.
    let c25 = t.at_poisson(0.25).unwrap();
    let c = c25.coefficients(1.0, 1.0);
    assert!(rel(c.c11, 4.12) < 1e-12 && rel(c.c22, 3.67) < 1e-12);
    assert!(rel(c.c23, 1.47) < 1e-12 && rel(c.c33, 1.19) < 1e-12);
    let c = c25.coefficients(1.0, 0.5 / 0.5 * 2.0); // a/b = 0.5
    assert!(
        rel(c.c11, 3.62) < 1e-12 && rel(c.c23, 0.929) < 1e-12,
        "{c:?}"
    );
    let c = c25.coefficients(2.0, 1.0); // b/a = 0.5
    assert!(
        rel(c.c22, 4.90) < 1e-12 && rel(c.c33, 0.819) < 1e-12,
        "{c:?}"
    );
    // Halfway between a/b = 0.5 and 0.6: the mean.
    let c = c25.coefficients(0.55, 1.0);
    assert!(rel(c.c11, 0.5 * (3.62 + 3.72)) < 1e-12);
    // nu = 0.28 lies between the 0.25 and 0.5 columns, close to 0.25.
    let c28 = t.at_poisson(0.28).unwrap().coefficients(1.0, 1.0);
    assert!(
        c28.c11 > 4.12 && c28.c11 < 4.12 + 0.2 * (5.20 - 4.12),
        "{c28:?}"
    );
    // Beyond the table: Kalker's slender-ellipse asymptotes (see
    // `beyond_the_table_the_coefficients_follow_kalkers_asymptotes`), never NaN. (This test
    // asserted a clamp to the end rows before: wrong for the slender ellipses of flange contact,
    // whose C11 and C23 grow as the ellipse narrows.) a/b = 0.02: C11 tends to a constant, so it
    // stays within 1 % of the end row's 3.31; b/a = 0.02: C23 grows like g^-1.5 / ln(16/g^2),
    // far above the end row's 14.6.
    let c = c25.coefficients(1.0, 50.0);
    assert!(rel(c.c11, 3.31) < 1e-2, "{c:?}");
    let c = c25.coefficients(50.0, 1.0);
    assert!(c.c23 > 3.0 * 14.6 && c.c23.is_finite(), "{c:?}");
}

#[test]
fn kalker_table_errors_name_the_key() {
    let bad = "poisson_ratios = [0.0, 0.25, 0.5]\n[[row]]\na_over_b = 0.5\nc11 = [1.0, 2.0]\n\
               c22 = [1.0, 2.0, 3.0]\nc23 = [1.0, 2.0, 3.0]\nc33 = [1.0, 2.0, 3.0]\n\
               [[row]]\na_over_b = 1.0\nc11 = [1.0, 2.0, 3.0]\nc22 = [1.0, 2.0, 3.0]\n\
               c23 = [1.0, 2.0, 3.0]\nc33 = [1.0, 2.0, 3.0]\n";
    let e = KalkerTable::from_toml_str(bad, "test.toml").unwrap_err();
    let s = e.to_string();
    assert!(
        s.contains("test.toml") && s.contains("c11") && s.contains("row"),
        "{s}"
    );
    let missing =
        "young_modulus = 210e9\npoisson_ratio = 0.28\nshear_modulus = 82e9\nfriction = 0.3\n";
    let e = ContactMaterial::from_toml_str(missing, "m.toml").unwrap_err();
    assert!(e.to_string().contains("v_min"), "{e}");
    let e = ContactMaterial::from_toml_str(
        "young_modulus = 210e9\npoisson_ratio = 0.28\nshear_modulus = -1.0\nfriction = 0.3\nv_min = 1.0\n",
        "m.toml",
    )
    .unwrap_err();
    assert!(e.to_string().contains("shear_modulus"), "{e}");
    assert!(matches!(
        table().at_poisson(0.7),
        Err(CreepError::Input {
            name: "poisson_ratio",
            ..
        })
    ));
}

#[test]
fn small_creepage_follows_kalkers_slopes() {
    // At creepage 1e-7 both laws must equal G a b C_ij times the creepage (saturation effects are
    // of relative order the creepage over the adhesion limit ~ 1e-4; FASTSIM grid error is zero
    // for the linear creepage terms with midpoint sums, ~1e-3 for spin).
    let m = material();
    let g = m.shear_modulus;
    for (a, b) in SHAPES {
        let c = coeffs(a, b);
        let p = ContactPatch {
            a,
            b,
            normal_force: LOAD,
        };
        let ab = a * b;
        let s = 1e-7;
        let fx_lin = -g * ab * c.c11 * s;
        let fy_lin = -g * ab * c.c22 * s;
        for law in ["polach", "fastsim"] {
            let f = |k: &Creepages| match law {
                "polach" => polach(&p, k, &c, g, m.friction),
                _ => fastsim(&p, k, &c, g, m.friction, GRID, GRID),
            };
            let fx = f(&cr(s, 0.0, 0.0));
            assert!(
                rel(fx.fx, fx_lin) < 2e-3,
                "{law} {a} {b}: {} vs {fx_lin}",
                fx.fx
            );
            assert!(fx.fy.abs() < 1e-9 * fx_lin.abs());
            let fy = f(&cr(0.0, s, 0.0));
            assert!(
                rel(fy.fy, fy_lin) < 2e-3,
                "{law} {a} {b}: {} vs {fy_lin}",
                fy.fy
            );
            assert!(fy.fx.abs() < 1e-9 * fy_lin.abs());
        }
        // The linear law itself is the formula.
        let lin = kalker_linear(&p, &cr(s, s, 0.0), &c, g);
        assert!(rel(lin.fx, fx_lin) < 1e-14 && rel(lin.fy, fy_lin) < 1e-14);
    }
}

#[test]
fn small_spin_gives_the_lateral_force_of_c23_with_its_sign() {
    // Pure spin phi > 0 (wheel turning anticlockwise about the normal, seen from the wheel): the
    // lateral force on the wheel is Fy = -G (ab)^1.5 C23 phi, negative, in both laws.
    let m = material();
    let g = m.shear_modulus;
    for (a, b) in SHAPES {
        let c = coeffs(a, b);
        let p = ContactPatch {
            a,
            b,
            normal_force: LOAD,
        };
        let phi = 1e-5; // 1/m: phi * a ~ 1e-7, far below saturation
        let expected = -g * (a * b).powf(1.5) * c.c23 * phi;
        assert!(expected < 0.0);
        let pol = polach(&p, &cr(0.0, 0.0, phi), &c, g, m.friction);
        assert!(
            rel(pol.fy, expected) < 2e-3,
            "polach {a} {b}: {} vs {expected}",
            pol.fy
        );
        let fs = fastsim(&p, &cr(0.0, 0.0, phi), &c, g, m.friction, GRID, GRID);
        // FASTSIM: second-order grid error of the spin term, 1 % at 60 x 60.
        assert!(
            rel(fs.fy, expected) < 1e-2,
            "fastsim {a} {b}: {} vs {expected}",
            fs.fy
        );
        assert!(
            fs.fx.abs() < 1e-6 * expected.abs(),
            "pure spin gives no Fx by symmetry"
        );
        // Spin of the other sense flips the force.
        let neg = polach(&p, &cr(0.0, 0.0, -phi), &c, g, m.friction);
        assert!(rel(neg.fy, -expected) < 2e-3);
        // FASTSIM's spin moment opposes the spin (negative for phi > 0).
        assert!(fs.mz < 0.0);
    }
}

#[test]
fn large_creepage_saturates_at_mu_n() {
    let m = material();
    let g = m.shear_modulus;
    let mu_n = m.friction * LOAD;
    for (a, b) in SHAPES {
        let c = coeffs(a, b);
        let p = ContactPatch {
            a,
            b,
            normal_force: LOAD,
        };
        for k in [cr(0.1, 0.0, 0.0), cr(0.0, -0.1, 0.0), cr(0.06, 0.08, 0.0)] {
            let pol = polach(&p, &k, &c, g, m.friction);
            let fs = fastsim(&p, &k, &c, g, m.friction, GRID, GRID);
            // Polach: F = (2 mu N / pi)(eps/(1+eps^2) + atan eps) -> mu N (1 - O(1/eps^3))).
            assert!(rel(pol.fx.hypot(pol.fy), mu_n) < 1e-3, "{k:?}: {pol:?}");
            // FASTSIM: full sliding, the bound integrates to mu N up to the midpoint rule (1e-3).
            assert!(rel(fs.fx.hypot(fs.fy), mu_n) < 1e-3, "{k:?}: {fs:?}");
            // Forces oppose the creepage.
            assert!(pol.fx * k.longitudinal <= 0.0 && pol.fy * k.lateral <= 0.0);
            // Polach: the saturated force is along the creepage vector. (FASTSIM's is along
            // (C11 xi_x, C22 xi_y), an artefact of its separate flexibilities, so not checked.)
            let dir = (k.longitudinal * pol.fy - k.lateral * pol.fx).abs()
                / (mu_n * k.longitudinal.hypot(k.lateral));
            assert!(dir < 1e-9, "{k:?}: {pol:?}");
        }
        // Monotone and bounded along a creep curve.
        let mut last = 0.0;
        for i in 1..=60 {
            let s = 1e-4 * i as f64;
            let f = -polach(&p, &cr(s, 0.0, 0.0), &c, g, m.friction).fx;
            assert!(f > last && f <= mu_n);
            last = f;
        }
    }
}

/// Polach's method against FASTSIM (the reference here). The tolerances (fractions of mu N) are
/// ours: the two laws are different approximations of Kalker's theory (FASTSIM with its parabolic
/// pressure and separate flexibilities, Polach a closed-form fit), which differ by a few per cent
/// of mu N in the transition from adhesion to sliding (measured: at most 5.4 %, table in
/// docs/contact-forces.md). 6 % for pure and combined creepage, 10 % where spin enters (Polach's
/// spin term is the cruder approximation), 4 % near saturation.
#[test]
fn polach_agrees_with_fastsim() {
    let m = material();
    let g = m.shear_modulus;
    let mu_n = m.friction * LOAD;
    let cases: [(Creepages, f64); 9] = [
        (cr(1e-3, 0.0, 0.0), 0.06),
        (cr(3e-3, 0.0, 0.0), 0.06),
        (cr(1e-2, 0.0, 0.0), 0.04),
        (cr(0.0, -2e-3, 0.0), 0.06),
        (cr(0.0, 5e-3, 0.0), 0.06),
        (cr(1.5e-3, 1.5e-3, 0.0), 0.06),
        (cr(0.0, 0.0, 0.5), 0.10),
        (cr(0.0, 1e-3, -1.0), 0.10),
        (cr(0.0, 1e-3, 1.0), 0.10),
    ];
    let mut worst: f64 = 0.0;
    for (a, b) in SHAPES {
        let c = coeffs(a, b);
        let p = ContactPatch {
            a,
            b,
            normal_force: LOAD,
        };
        for (k, tol) in cases {
            let pol = polach(&p, &k, &c, g, m.friction);
            let fs = fastsim(&p, &k, &c, g, m.friction, GRID, GRID);
            let dx = (pol.fx - fs.fx).abs() / mu_n;
            let dy = (pol.fy - fs.fy).abs() / mu_n;
            worst = worst.max(dx).max(dy);
            assert!(
                dx < tol && dy < tol,
                "a {a} b {b} {k:?}: polach {pol:?} fastsim {fs:?}"
            );
        }
    }
    assert!(
        worst > 1e-3,
        "the two laws are different methods, not the same code"
    );
}

fn tread_point(side: WheelSide) -> ContactPointKinematics {
    let (y, angle) = match side {
        WheelSide::Left => (0.75, 0.05),
        WheelSide::Right => (-0.75, 0.05),
    };
    ContactPointKinematics {
        side,
        lateral_position: y,
        rolling_radius: 0.46,
        contact_angle: angle,
        lead_angle: 0.0,
        semi_axes: [6.7e-3, 5.0e-3],
        normal_force: LOAD,
    }
}

#[test]
fn creepages_follow_the_rigid_body_kinematics() {
    let v = 20.0;
    let r = 0.46;
    let still = WheelsetMotion {
        forward_speed: v,
        ..Default::default()
    };
    // Pure rolling: no longitudinal or lateral creepage; spin from the contact angle,
    // phi = -+ sin(delta) / r (left / right: the cone of a coned wheelset).
    for side in [WheelSide::Left, WheelSide::Right] {
        let p = tread_point(side);
        let k = creepages(&p, &still, v / r, 1.0);
        assert!(k.longitudinal.abs() < 1e-15 && k.lateral.abs() < 1e-15);
        let sign = if side == WheelSide::Left { -1.0 } else { 1.0 };
        assert!(
            rel(k.spin, sign * 0.05f64.sin() / r) < 1e-12,
            "{side:?} {k:?}"
        );
    }
    // Spinning 1 % slower than rolling: xi_x = +0.01 (the wheel slides forward: braking).
    let k = creepages(&tread_point(WheelSide::Left), &still, 0.99 * v / r, 1.0);
    assert!(rel(k.longitudinal, 0.01) < 1e-12);
    // Yaw psi (nose left) while running straight: xi_y = -psi cos(delta) on the tread, to first
    // order, on both wheels.
    let psi = 4e-3;
    let yawed = WheelsetMotion { yaw: psi, ..still };
    for side in [WheelSide::Left, WheelSide::Right] {
        let k = creepages(&tread_point(side), &yawed, v / r, 1.0);
        assert!(
            rel(k.lateral, -psi.sin() * 0.05f64.cos()) < 1e-9,
            "{side:?} {k:?}"
        );
    }
    // Yaw rate: xi_x = -+ y psi' / V on left / right (the outer wheel of a turn slides forward
    // relative to the rolling speed).
    let turning = WheelsetMotion {
        yaw_rate: 0.1,
        ..still
    };
    let kl = creepages(&tread_point(WheelSide::Left), &turning, v / r, 1.0);
    let kr = creepages(&tread_point(WheelSide::Right), &turning, v / r, 1.0);
    assert!(rel(kl.longitudinal, -0.75 * 0.1 / v) < 1e-12);
    assert!(rel(kr.longitudinal, 0.75 * 0.1 / v) < 1e-12);
    // At rest, creepages are divided by V_min, not by zero.
    let rest = WheelsetMotion {
        lateral_velocity: 0.01,
        ..Default::default()
    };
    let k = creepages(&tread_point(WheelSide::Left), &rest, 0.0, 1.0);
    assert!(
        k.lateral.is_finite() && rel(k.lateral, 0.01 * 0.05f64.cos()) < 1e-12,
        "{k:?}"
    );
}

#[test]
fn contact_frame_and_resultant_point_the_right_way() {
    use fmu_wagons::contact::creep::{resultant_in_track, CreepForces};
    // Left flange at 60 deg: the normal force pushes the wheel up and to the right (towards the
    // track centre), the flanging reaction of spec/wagon.md's Y; the right flange mirrors it.
    let q = 10e3;
    let d = 60f64.to_radians();
    let none = CreepForces::default();
    let still = WheelsetMotion {
        forward_speed: 10.0,
        ..Default::default()
    };
    for (side, y_sign) in [(WheelSide::Left, -1.0), (WheelSide::Right, 1.0)] {
        let p = ContactPointKinematics {
            side,
            lateral_position: -y_sign * 0.72,
            rolling_radius: 0.5,
            contact_angle: d,
            lead_angle: 0.0,
            semi_axes: [5e-3, 2e-3],
            normal_force: q,
        };
        let (f, m) = resultant_in_track(&p, &still, &none);
        assert!((f[0]).abs() < 1e-9 && (f[1] - y_sign * q * d.sin()).abs() < 1e-9);
        assert!((f[2] - q * d.cos()).abs() < 1e-9 && m == [0.0; 3]);
        // t1 forward, t2 with a positive y component, frame right-handed (t2 = n x t1).
        let fr = p.frame_in_wheelset();
        assert_eq!(fr.t1, [1.0, 0.0, 0.0]);
        assert!(fr.t2[1] > 0.0);
        let c = [
            fr.n[1] * fr.t1[2] - fr.n[2] * fr.t1[1],
            fr.n[2] * fr.t1[0] - fr.n[0] * fr.t1[2],
            fr.n[0] * fr.t1[1] - fr.n[1] * fr.t1[0],
        ];
        assert!((0..3).all(|k| (c[k] - fr.t2[k]).abs() < 1e-15));
        // A forward creep force on a yawed wheelset points along the yawed rolling direction.
        let yawed = WheelsetMotion { yaw: 0.01, ..still };
        let fx = CreepForces {
            fx: 1e3,
            fy: 0.0,
            mz: 0.0,
        };
        let (f, _) = resultant_in_track(&p, &yawed, &fx);
        // x: the creep force along the yawed t1, plus the yawed normal's x component.
        let (sp, cp) = 0.01f64.sin_cos();
        assert!((f[0] - (1e3 * cp - sp * y_sign * q * d.sin())).abs() < 1e-6);
        assert!((f[1] - (y_sign * q * d.sin() * cp + 1e3 * sp)).abs() < 1e-6);
    }
}

#[test]
fn tangential_force_never_exceeds_mu_n() {
    // Coulomb bound over a sweep of creepage and spin (up to 1 % and 0.5 1/m, quadratic spacing):
    // Polach's resultant stays below mu N; FASTSIM's within its midpoint-rule error (2e-3).
    let m = material();
    let g = m.shear_modulus;
    let mu_n = m.friction * LOAD;
    for (a, b) in [(6.7e-3, 5.0e-3), (3e-3, 6e-3), (8e-3, 2e-3), (2e-3, 9e-3)] {
        let c = coeffs(a, b);
        let p = ContactPatch {
            a,
            b,
            normal_force: LOAD,
        };
        for i in -5..=5 {
            for j in -5..=5 {
                for k in -3..=3 {
                    let q = |n: i32, top: i32, max: f64| {
                        max * (n * n.abs()) as f64 / (top * top) as f64
                    };
                    let k = cr(q(i, 5, 1e-2), q(j, 5, 1e-2), q(k, 3, 0.5));
                    let pol = polach(&p, &k, &c, g, m.friction);
                    assert!(pol.fx.hypot(pol.fy) <= mu_n, "{k:?}: {pol:?}");
                    let fs = fastsim(&p, &k, &c, g, m.friction, 20, 20);
                    assert!(fs.fx.hypot(fs.fy) <= mu_n * (1.0 + 2e-3), "{k:?}: {fs:?}");
                }
            }
        }
    }
}

/// Kalker's asymptotes of C11, C22, C23 for a slender ellipse, `g = b/a -> 0` (long in the
/// rolling direction), `L = ln(16 / g^2)` [src: Kalker 1990, Table E.3, as in the CONTACT code's
/// linrol], written out here independently of the library.
fn slender_along_rolling(g: f64, nu: f64) -> [f64; 3] {
    let l = (16.0 / (g * g)).ln();
    let k = 3.0 - 4f64.ln();
    let c11 = 2.0 * PI / ((l - 2.0 * nu) * g) * (1.0 + k / (l - 2.0 * nu));
    let d = (1.0 - nu) * l + 2.0 * nu;
    let c22 = 2.0 * PI / g * (1.0 + (1.0 - nu) * k / d) / d;
    let c23 = 2.0 * PI / 3.0 / (g.powf(1.5) * ((1.0 - nu) * l - 2.0 + 4.0 * nu));
    [c11, c22, c23]
}

#[test]
fn beyond_the_table_the_coefficients_follow_kalkers_asymptotes() {
    // Flange contact of S1002 on UIC60 has a/b = 16 ... 24 (b/a = 0.04 ... 0.06), beyond the
    // table's b/a = 0.1: clamping to that row would understate C11 there by ~35 %.
    let nu = material().poisson_ratio;
    let curve = table().at_poisson(nu).unwrap();
    let end = curve.coefficients(1.0, 0.1);
    // continuous at the end row
    let c = curve.coefficients(1.0, 0.1 * (1.0 - 1e-12));
    assert!(rel(c.c11, end.c11) < 1e-9 && rel(c.c22, end.c22) < 1e-9 && rel(c.c23, end.c23) < 1e-9);
    // the table's end row is within 4 % of the asymptote already (a consistency check of both)
    let at_end = slender_along_rolling(0.1, nu);
    for (x, y) in [
        (end.c11, at_end[0]),
        (end.c22, at_end[1]),
        (end.c23, at_end[2]),
    ] {
        assert!(rel(x, y) < 0.04, "end row {x} vs asymptote {y}");
    }
    // far out the asymptote itself (0.5 %: the blend to the end row fades linearly in g)
    let g = 1e-3;
    let far = curve.coefficients(1.0, g);
    let asym = slender_along_rolling(g, nu);
    for (x, y) in [(far.c11, asym[0]), (far.c22, asym[1]), (far.c23, asym[2])] {
        assert!(rel(x, y) < 5e-3, "b/a = {g}: {x} vs asymptote {y}");
    }
    // in the flange range: well above the end row, as the asymptote scales
    let mid = curve.coefficients(1.0, 0.05);
    let ratio = slender_along_rolling(0.05, nu)[0] / at_end[0];
    assert!(mid.c11 > 1.4 * end.c11, "{mid:?} vs {end:?}");
    assert!(
        rel(mid.c11 / end.c11, ratio) < 0.04,
        "{} vs {ratio}",
        mid.c11 / end.c11
    );
    // the other side, a/b -> 0: C11 -> pi^2 / (4 (1 - nu)), C22 -> pi^2 / 4,
    // C23 -> pi sqrt(g) / (3 (1 - nu)) (1 + nu (ln(16 / g) - 5)), C33 -> pi^2 / (16 (1 - nu) g)
    let g = 1e-3;
    let thin = curve.coefficients(g, 1.0);
    let c23 = PI * g.sqrt() / (3.0 * (1.0 - nu)) * (1.0 + nu * ((16.0 / g).ln() - 5.0));
    assert!(
        rel(thin.c11, PI * PI / (4.0 * (1.0 - nu))) < 5e-3,
        "{thin:?}"
    );
    assert!(rel(thin.c22, PI * PI / 4.0) < 5e-3, "{thin:?}");
    assert!(rel(thin.c23, c23) < 5e-3, "{thin:?} vs {c23}");
    assert!(
        rel(thin.c33, PI * PI / (16.0 * (1.0 - nu) * g)) < 5e-3,
        "{thin:?}"
    );
    // degenerate ellipses stay finite (the forces vanish with the patch anyway)
    for c in [curve.coefficients(0.0, 1.0), curve.coefficients(1.0, 0.0)] {
        assert!(c.c11.is_finite() && c.c22.is_finite() && c.c23.is_finite() && c.c33.is_finite());
    }
}

/// Polach's fx derivative along a creepage direction (the spin balance's Newton slope) is the
/// derivative of `forces`: central differences at small, saturated and spin-dominated creepages
/// on the three shapes (not at zero creepage, where Polach's C_jj has a kink). Tolerance 1e-6 relative to the largest |dfx/dlambda| of the case: the
/// difference's truncation (h^2 f''') and round-off (1e-16 |fx| / h) are both below 1e-8 there.
#[test]
fn polach_fx_rate_is_the_derivative_of_its_force() {
    use fmu_wagons::contact::creep::PolachPoint;
    let m = material();
    let states = [
        (cr(1e-4, -2e-4, 0.01), cr(3e-5, 1e-6, 0.002)),
        (cr(-3e-3, 1e-3, 0.05), cr(2e-5, -4e-6, 0.0)),
        (cr(2e-5, 1e-5, 0.8), cr(1e-5, 0.0, 0.01)),
        (cr(-5e-4, 0.0, 0.0), cr(1e-5, 1e-5, 0.0)),
    ];
    for (a, b) in SHAPES {
        let patch = ContactPatch {
            a,
            b,
            normal_force: LOAD,
        };
        let p = PolachPoint::new(&patch, &coeffs(a, b), m.shear_modulus, m.friction);
        for (c, d) in states {
            let at = |l: f64| {
                p.forces(&cr(
                    c.longitudinal + l * d.longitudinal,
                    c.lateral + l * d.lateral,
                    c.spin + l * d.spin,
                ))
                .fx
            };
            let (f, rate) = p.forces_and_fx_rate(&c, &d);
            assert_eq!(f, p.forces(&c), "the same forces");
            let h = 1e-4;
            let fd = (at(h) - at(-h)) / (2.0 * h);
            let scale = rate.abs().max(fd.abs());
            assert!(scale > 0.0, "a case that moves fx: {c:?} {d:?}");
            assert!(
                (rate - fd).abs() <= 1e-6 * scale,
                "a = {a}, b = {b}, cr {c:?} along {d:?}: {rate} vs {fd}"
            );
        }
    }
}
