//! Quasi-static force distribution (prescribed constant effort) and grade deceleration
//! (validation.md, "Train"), and the route geometry.

mod common;

use fmu_ltd::route::Route;
use fmu_ltd::Train;

const MAX_STEP: f64 = fmu_ltd::fmu::DEFAULT_MAX_STEP;

#[test]
fn quasi_static_distribution_under_constant_effort() {
    let sc = common::test_scenario("constant_effort.toml");
    let mut t = Train::new(&sc, false, 0.0, None);
    // Run 30 s: the train accelerates under 420 kN against 0.3 % grade and running resistance;
    // the acceleration changes only slowly with speed, so the state stays quasi-static.
    for _ in 0..30 {
        t.advance(1.0, MAX_STEP).unwrap();
        let qs = common::quasi_static(&t);
        // validation.md: within 0.5 % or 1 kN, whichever is larger.
        let (w, c) = common::worst_ratio(&t.state.f_coupler, &qs, 0.005, 1e3);
        assert!(
            w <= 1.0,
            "t = {}: coupler {} at {} N vs {} N",
            t.state.t,
            c + 1,
            t.state.f_coupler[c],
            qs[c]
        );
    }
    // The traction really shapes the distribution: tension behind the remote locomotive, and a
    // sign change of the slope at each locomotive.
    assert!(
        t.state.f_coupler[9] > 50e3,
        "coupler 10 (behind the remote) {}",
        t.state.f_coupler[9]
    );
    assert!(t.state.f_coupler[10] < t.state.f_coupler[9]);
}

#[test]
fn grade_deceleration_of_identical_wagons() {
    let sc = common::test_scenario("uniform_grade.toml");
    let mut t = Train::new(&sc, false, 0.0, None);
    let g = sc.environment.gravity;
    let w = &sc.vehicle["wagon"];
    let q0 = w.mass / w.axles as f64 / 1000.0;
    let gamma = w.rotating_mass / w.mass;
    let sin_theta = sc.route.grade[0].gradient; // dz/ds
    let r = &w.resistance;
    let w_spec = |v: f64| {
        let kmh = v * 3.6;
        let c = |k: usize| r.coefficients[k] + r.per_axle_load_coefficients[k] / q0;
        (c(0) + c(1) * kmh + c(2) * kmh * kmh) * 1e-3
    };
    for _ in 0..5 {
        let v0 = t.state.v[0];
        let dt = 1.0;
        t.advance(dt, MAX_STEP).unwrap();
        let v1 = t.state.v[0];
        let measured = (v0 - v1) / dt;
        // w at the mid speed: its curvature over 0.1 m/s of speed change is far below 0.5 %.
        let expected = g * (sin_theta + w_spec(0.5 * (v0 + v1))) / (1.0 + gamma);
        assert!(
            (measured - expected).abs() < 0.005 * expected,
            "decel {measured} vs {expected}"
        );
        // Identical wagons decelerate alike: every gear stays in its slack.
        assert!(t.state.f_coupler.iter().all(|f| f.abs() < 1e-6));
        assert!(t.state.v.iter().all(|v| (v - v1).abs() < 1e-12));
    }
}

fn reference_route() -> Route {
    Route::from_data(&common::reference().route)
}

#[test]
fn route_geometry_of_the_reference_curves() {
    let r = reference_route();
    // Curvature: 0 on tangents, 1/200 (left) in curve 1, linear in the transition.
    assert_eq!(r.curvature(27_000.0), 0.0);
    assert!((r.curvature(28_200.0) - 1.0 / 200.0).abs() < 1e-15);
    assert!((r.curvature(28_025.0) - 0.5 / 200.0).abs() < 1e-15);
    assert!((r.cant(28_025.0) - 0.08).abs() < 1e-12);
    assert!((r.cant_angle(28_200.0) - (0.16f64 / 1.5).asin()).abs() < 1e-15);
    // Heading through curve 1: transitions add L/(2R) each, the circle 300/200 rad.
    let expected = 2.0 * 50.0 / (2.0 * 200.0) + 300.0 / 200.0;
    assert!((r.heading(28_400.0) - expected).abs() < 1e-12);
    // Plan position: points on the circular part lie on one circle of radius 200 m.
    let centre = {
        let p = r.position(28_100.0);
        let th = r.heading(28_100.0);
        [p[0] - 200.0 * th.sin(), p[1] + 200.0 * th.cos()]
    };
    for s in [28_060.0, 28_200.0, 28_340.0] {
        let p = r.position(s);
        let d = ((p[0] - centre[0]).powi(2) + (p[1] - centre[1]).powi(2)).sqrt();
        assert!((d - 200.0).abs() < 1e-8, "radius {d} at {s}");
    }
    // Mean |curvature| over a wagon fully in the circle is 1/R.
    assert!((r.mean_abs_curvature(28_100.0, 28_110.5) - 1.0 / 200.0).abs() < 1e-15);
    // A chord point: a bogie-chord body in the circle, pivot beyond the bogies, lies outside
    // (to the right in a left curve) by (p^2 - b^2) / (2R) to first order.
    let y = r.chord_point_offset(28_200.0, 2.705, 4.6);
    let approx = -(4.6f64.powi(2) - 2.705f64.powi(2)) / (2.0 * 200.0);
    assert!(
        (y - approx).abs() < 1e-4 * approx.abs() + 1e-7,
        "y {y} vs {approx}"
    );
}

#[test]
fn route_vertical_profile() {
    let r = reference_route();
    // The grade break at km 30.5 is rounded over R dg = 10000 * 0.0015 = 15 m.
    assert_eq!(r.grade(30_490.0), 0.0);
    assert!((r.grade(30_500.0) + 0.00075).abs() < 1e-15);
    assert!((r.grade(30_510.0) + 0.0015).abs() < 1e-15);
    // Elevation: continuous, its slope is the grade (central difference), and the total drop
    // over the 3 km downgrade is 4.5 m.
    for s in [30_492.5, 30_500.0, 30_507.5, 31_000.0, 33_500.0] {
        let d = (r.elevation(s + 1e-3) - r.elevation(s - 1e-3)) / 2e-3;
        // At the ends of a vertical curve z'' jumps by 1e-4 1/m: the central difference is off
        // by h z''/4 = 2.5e-8 there; elsewhere it is exact to rounding.
        assert!((d - r.grade(s)).abs() < 5e-8, "slope at {s}");
    }
    assert!((r.elevation(35_000.0) - r.elevation(30_000.0) + 4.5).abs() < 1e-9);
    // Rates and the frame: a vertical curve of radius 10 km, a clothoid of 50 m into 1/200.
    assert!((r.grade_rate(30_500.0) + 1e-4).abs() < 1e-15);
    assert!((r.curvature_rate(28_025.0) - 1.0 / (200.0 * 50.0)).abs() < 1e-15);
    assert!((r.cant_rate(28_025.0) - 0.16 / 50.0).abs() < 1e-15);
    let f = r.frame(28_200.0);
    assert!(f.roll < 0.0 && (f.roll + (0.16f64 / 1.5).asin()).abs() < 1e-15);
    assert_eq!(f.position[2], r.elevation(28_200.0));
    assert!((r.frame(31_000.0).pitch + 0.0015f64.asin()).abs() < 1e-15);
}

#[test]
fn external_mode_energy_identity_gains_the_boundary_work() {
    // The group driven at constant speed from its standalone start: the integrated vehicles'
    // energy terms plus the work the driven group puts in through the boundary couplers
    // balance (DESIGN.md), to the same 1e-4 of the traction work.
    let sc = common::reference();
    let mut t = Train::new(&sc, true, 0.0, None);
    let e0 = t.energy_report();
    let (r, f) = (t.group_rear, t.group_front);
    let mut m = fmu_ltd::GroupMotion {
        rear_s: t.state.s[r],
        rear_v: 18.5,
        front_s: t.state.s[f],
        front_v: 18.5,
    };
    let h = 1e-3;
    for _ in 0..20_000 {
        t.set_group_motion(m);
        t.advance(h, MAX_STEP).unwrap();
        // Feed back exactly the extrapolated positions, so no input jumps the boundary gears.
        m.rear_s += m.rear_v * h;
        m.front_s += m.front_v * h;
    }
    let e1 = t.energy_report();
    let residual = e1.residual(&e0);
    assert!(
        e1.boundary_work.abs() > 1e5,
        "the boundary does work: {} J",
        e1.boundary_work
    );
    assert!(
        residual.abs() < 1e-4 * e1.traction,
        "residual {residual} J, traction {} J",
        e1.traction
    );
}

#[test]
fn resistances_of_single_vehicles_at_their_positions() {
    // The reference train at t = 0 straddles curve 1: check every wagon's curving resistance
    // against 700/R N/kN over the part of the wagon in the curve, with |curvature| integrated
    // here numerically from the segment data (transition linear 0 -> 1/200 over 28000-28050,
    // circle to 28350, transition back to 0 at 28400).
    let sc = common::reference();
    let t = Train::new(&sc, false, 0.0, None);
    let kappa = |s: f64| -> f64 {
        if s <= 28_000.0 || s >= 28_400.0 {
            0.0
        } else if s < 28_050.0 {
            (s - 28_000.0) / 50.0 / 200.0
        } else if s <= 28_350.0 {
            1.0 / 200.0
        } else {
            (28_400.0 - s) / 50.0 / 200.0
        }
    };
    let g = sc.environment.gravity;
    let mut in_circle = 0;
    for i in 0..t.n {
        let (s, half) = (t.state.s[i], 0.5 * t.length[i]);
        let n = 2000;
        let h = 2.0 * half / n as f64;
        let mean: f64 = (0..n)
            .map(|k| kappa(s - half + (k as f64 + 0.5) * h))
            .sum::<f64>()
            / n as f64;
        let expected = -700.0 * mean * 1e-3 * t.mass[i] * g;
        // Midpoint rule on a piecewise-linear integrand with kinks: 1e-6 relative + 1e-6 N.
        assert!(
            (t.state.f_curving[i] - expected).abs() < 1e-6 * expected.abs() + 1e-6,
            "vehicle {}: {} vs {expected}",
            i + 1,
            t.state.f_curving[i]
        );
        if s - half > 28_050.0 && s + half < 28_350.0 && t.mass[i] == 130e3 {
            in_circle += 1;
            // 700 / 200 = 3.5 N/kN of the weight, exactly.
            assert!((t.state.f_curving[i] + 3.5e-3 * 130e3 * g).abs() < 1e-6);
        }
        // Level track here: no grade force.
        assert_eq!(t.state.f_grade[i], 0.0);
    }
    assert!(in_circle > 20);
    // Running resistance of a wagon at 18.5 m/s (66.6 km/h): w0 = 0.7 + (3 + 0.1 V + 0.0025 V^2)/32.5.
    let v_kmh = 18.5 * 3.6;
    let w0 = 0.7 + (3.0 + 0.1 * v_kmh + 0.0025 * v_kmh * v_kmh) / 32.5;
    assert!((t.state.f_running[0] + w0 * 1e-3 * 130e3 * g).abs() < 1e-9 * 130e3 * g);
    // Locomotive under notch 8 at 18.5 m/s: power-limited 3209 kW / 18.5 m/s = 173.5 kN, and
    // the powered running resistance 1.9 + 0.01 V + 0.0003 V^2 N/kN.
    let loco = 120;
    assert!((t.state.f_traction[loco] - 3209e3 / 18.5).abs() < 1e-6);
    let w_loco = 1.9 + 0.01 * v_kmh + 0.0003 * v_kmh * v_kmh;
    assert!((t.state.f_running[loco] + w_loco * 1e-3 * 188e3 * g).abs() < 1e-6);
}

#[test]
fn traction_and_dynamic_brake_curves() {
    use fmu_ltd::traction::{NotchSchedule, TractionCurve};
    let sc = common::reference();
    let c = TractionCurve::new(&sc.traction["ac_evo"]);
    // train4.md: at 18.5 m/s notch 8 is power-limited (173 kN); at 17.5 m/s DB 4 is
    // power-limited (about 111 kN); at low speed the effort limits apply.
    assert!((c.tractive_effort(8.0, 18.5) - 3209e3 / 18.5).abs() < 1e-6);
    assert!((c.brake_effort(4.0, 17.5) - 3900e3 * 0.5 / 17.5).abs() < 1e-6);
    assert_eq!(c.tractive_effort(8.0, 2.0), 800.7e3);
    assert_eq!(c.brake_effort(8.0, 5.0), 436e3);
    // Fade: linear below 3 m/s.
    assert!((c.brake_effort(8.0, 1.5) - 0.5 * 436e3).abs() < 1e-6);
    // A fractional notch interpolates between its neighbours' efforts at the same speed.
    let (f7, f8) = (c.tractive_effort(7.0, 10.0), c.tractive_effort(8.0, 10.0));
    assert!((c.tractive_effort(7.25, 10.0) - (0.75 * f7 + 0.25 * f8)).abs() < 1e-9);
    assert!((c.tractive_effort(0.5, 10.0) - 0.5 * c.tractive_effort(1.0, 10.0)).abs() < 1e-9);
    // The reference schedule: linear between breakpoints, held after the last.
    let s = NotchSchedule::new(sc.control.notch_schedule.as_ref().unwrap());
    assert_eq!(s.notch(50.0), 8.0);
    assert_eq!(s.notch(120.0), 4.0);
    assert_eq!(s.notch(145.0), -2.0);
    assert_eq!(s.notch(300.0), -4.0);
}

#[test]
fn external_group_next_to_the_tail_runs() {
    // group.rear = 2: the rear neighbour is the tail vehicle, which has no coupler behind it
    // (the boundary update once indexed coupler -1 there). The driven group at constant speed
    // from the standalone start: the boundary forces stay finite and the tail wagon is pulled
    // along (tension in coupler 1 once the group has moved ahead of it).
    let text = common::reference_text().replacen(
        "group = { rear = 117, front = 120 }",
        "group = { rear = 2, front = 5 }",
        1,
    );
    let sc = fmu_ltd::Scenario::parse(&text, "rear2.toml").expect("valid scenario");
    let mut t = Train::new(&sc, true, 0.0, None);
    let (r, f) = (t.group_rear, t.group_front);
    assert_eq!((r, f), (1, 4));
    let mut m = fmu_ltd::GroupMotion {
        rear_s: t.state.s[r],
        rear_v: 18.6,
        front_s: t.state.s[f],
        front_v: 18.6,
    };
    let h = 1e-3;
    let mut f_max: f64 = 0.0;
    let v_tail0 = t.state.v[0];
    for _ in 0..2000 {
        t.set_group_motion(m);
        t.advance(h, MAX_STEP).unwrap();
        m.rear_s += m.rear_v * h;
        m.front_s += m.front_v * h;
        f_max = f_max.max(t.state.f_coupler[0]);
    }
    let f0 = t.state.f_coupler[0];
    assert!(f0.is_finite() && f_max > 1e4, "coupler 1: max {f_max} N");
    assert!(
        t.state.v[0] > v_tail0 + 0.05,
        "tail wagon pulled along: {} m/s",
        t.state.v[0]
    );
    // The tail wagon's net force is just that coupler's pull less its own resistances.
    let st = &t.state;
    let own = st.f_traction[0] + st.f_brake[0] + st.f_running[0] + st.f_curving[0] + st.f_grade[0];
    assert!((st.f_net[0] - (f0 + own)).abs() < 1e-9 * f0.abs().max(1.0));
}

#[test]
fn grade_deceleration_with_the_gears_working() {
    // A uniform 2 % grade, ten loaded (130 t) wagons behind ten empty (25 t) ones: alone they
    // would decelerate differently (the rotating mass is 1.8 % of a loaded and 9.5 % of an
    // empty wagon; the resistance per tonne depends on the axle load), so every gear carries
    // force (the empties ahead decelerate more: compression, largest mid-train). Closed form of
    // the rigid train, computed here from the data: a = -sum (m g sin
    // theta + R_i(v)) / sum m_eff, and each coupler F_c = sum over i <= c of (m_eff,i a + m_i g
    // sin theta + R_i). A single point mass passes the first and fails the second.
    let text = common::manifest().join("tests/data/uniform_grade.toml");
    let text = std::fs::read_to_string(text).unwrap();
    let text = text
        .replacen(
            "[draft_gear]",
            "[vehicle.empty]\nmass = 25000.0\naxles = 4\nlength = 10.5\npivot_offset = 4.6\n\
             bogie_offset = 2.705\nrotating_mass = 2370.0\n\
             resistance = { coefficients = [0.7, 0.0, 0.0], per_axle_load_coefficients = [3.0, 0.1, 0.0025] }\n\n\
             [draft_gear]",
            1,
        )
        .replacen(
            "blocks = [{ vehicle = \"wagon\", count = 20 }]",
            "blocks = [{ vehicle = \"wagon\", count = 10 }, { vehicle = \"empty\", count = 10 }]",
            1,
        )
        .replacen("gradient = 0.01 ", "gradient = 0.02 ", 1);
    let sc = fmu_ltd::Scenario::parse(&text, "mixed_grade.toml").expect("valid scenario");
    let mut t = Train::new(&sc, false, 0.0, None);
    let g = sc.environment.gravity;
    let sin_theta = sc.route.grade[0].gradient;
    let types: Vec<_> = sc.vehicle_names().map(|n| sc.vehicle[n].clone()).collect();
    assert_eq!(types.len(), 20);
    // Running resistance of a vehicle type at speed v (N), from the data's formula.
    let resistance = |w: &fmu_ltd::scenario::VehicleType, v: f64| {
        let q0 = w.mass / w.axles as f64 / 1000.0;
        let c = |k: usize| {
            w.resistance.coefficients[k] + w.resistance.per_axle_load_coefficients[k] / q0
        };
        let kmh = v * 3.6;
        (c(0) + c(1) * kmh + c(2) * kmh * kmh) * 1e-3 * w.mass * g
    };
    let mut worst: f64 = 0.0;
    for _ in 0..10 {
        let v0 = t.state.v[0];
        t.advance(1.0, MAX_STEP).unwrap();
        let v1 = t.state.v[0];
        // The forces at the mid speed (their change over 0.1 m/s is far below the tolerances).
        let vm = 0.5 * (v0 + v1);
        let own: Vec<f64> = types
            .iter()
            .map(|w| w.mass * g * sin_theta + resistance(w, vm))
            .collect();
        let m_eff: Vec<f64> = types.iter().map(|w| w.mass + w.rotating_mass).collect();
        let a = -own.iter().sum::<f64>() / m_eff.iter().sum::<f64>();
        // validation.md: the deceleration within 0.5 %.
        assert!(
            ((v1 - v0) - a).abs() < 0.005 * a.abs(),
            "decel {} vs {a}",
            v0 - v1
        );
        // Every vehicle moves with the train (quasi-static: the same speed to 1 mm/s).
        assert!(t.state.v.iter().all(|v| (v - v1).abs() < 1e-3));
        // Coupler forces at the end of the step against the closed form at v1: 1 % or 20 N
        // (the distribution follows the slowly speed-dependent resistance with the lag of a
        // train wave; 1.8 N found).
        let own1: Vec<f64> = types
            .iter()
            .map(|w| w.mass * g * sin_theta + resistance(w, v1))
            .collect();
        let a1 = -own1.iter().sum::<f64>() / m_eff.iter().sum::<f64>();
        let mut acc = 0.0;
        for c in 0..19 {
            acc += m_eff[c] * a1 + own1[c];
            let f = t.state.f_coupler[c];
            worst = worst.max((f - acc).abs());
            assert!(
                (f - acc).abs() < (0.01 * acc.abs()).max(20.0),
                "t = {}: coupler {} at {f} N vs closed form {acc} N",
                t.state.t,
                c + 1
            );
        }
    }
    // The gears work: the largest coupler force is ~2 kN (1.96 kN found), beyond the slack.
    let f_max = t.state.f_coupler.iter().fold(0.0f64, |m, f| m.max(f.abs()));
    println!("largest coupler force {f_max} N, worst difference from the closed form {worst} N");
    assert!(f_max > 1.5e3, "largest coupler force {f_max} N");
}
