//! The Ride Control friction wedge against its closed-form equilibrium: cyclic vertical travel of
//! the bolster gives a friction loop with the upstroke and downstroke levels of the wedge
//! equations, no chatter, and a positive energy per cycle equal to the sliders' dissipation.

use fmu_wagons::data::WagonData;
use fmu_wagons::elements::{ColumnSide, FrictionWedge, RelativeMotion, WedgeForces, WedgeState};
use nalgebra::Vector3;

fn data() -> WagonData {
    WagonData::load(&WagonData::shipped_path()).unwrap()
}

/// One sample of a quasi-static cycle: bolster vertical travel and the wedge's forces.
struct Sample {
    w: f64,
    f: WedgeForces,
    dissipated: f64,
}

/// Drive the bolster vertically w = amplitude sin(2 pi i / n) for `cycles` cycles, committing
/// the state at every sample (as the integrator does at accepted steps); returns the last cycle.
fn cycle(wedge: &FrictionWedge, amplitude: f64, n: usize, cycles: usize) -> Vec<Sample> {
    let mut state = WedgeState::default();
    let mut out = Vec::new();
    for i in 0..=n * cycles {
        let w = amplitude * (2.0 * std::f64::consts::PI * i as f64 / n as f64).sin();
        let m = RelativeMotion::displaced(Vector3::new(0.0, 0.0, w));
        let (f, next) = wedge.evaluate_detailed(&state, &m);
        // plastic work in this step: friction force times slip increment, on both faces
        let dissipated = (f.column_friction * (next.column_slip - state.column_slip)).abs()
            + (f.slope_friction * (next.slope_slip - state.slope_slip)).abs();
        state = next;
        if i >= n * (cycles - 1) {
            out.push(Sample { w, f, dissipated });
        }
    }
    out
}

#[test]
fn closed_form_levels_for_the_data() {
    // The module's figures: P = 344 kN/m x 47.6 mm, theta 37.5 deg, mu_c 0.3, mu_s 0.15.
    let wedge = FrictionWedge::from_data(&data(), ColumnSide::Ahead);
    assert!((wedge.control_spring_preload - 16374.4).abs() < 0.1);
    let ((n_up, f_up), (n_down, f_down)) = wedge.sliding_levels(wedge.control_spring_preload);
    assert!((n_up - 19183.0).abs() < 1.0, "{n_up}");
    assert!((n_down - 22228.0).abs() < 1.0, "{n_down}");
    assert!((f_up + 5754.8).abs() < 0.5 && (f_down - 6668.5).abs() < 0.5);
}

#[test]
fn friction_loop_matches_the_wedge_equations() {
    let wedge = FrictionWedge::from_data(&data(), ColumnSide::Ahead);
    let amplitude = 0.010; // m, a typical bolster bounce stroke
    let n = 2000;
    let loop_ = cycle(&wedge, amplitude, n, 2);
    // Mid-upstroke (w = 0 rising, sample 0) and mid-downstroke (sample n/2): both faces slide
    // and the forces are the closed form for the control spring force P the wedge reports.
    // Tolerance 1e-6 relative: the equilibrium is solved exactly (piecewise-linear), so only
    // rounding remains.
    for (i, up) in [(0, true), (n / 2, false)] {
        let f = &loop_[i].f;
        // the column slides; the slope face, which slid at the reversal while the wedge
        // reseated, holds its friction limit (a slider that stopped exactly at its cap)
        assert!(f.sliding[0], "sample {i}: {f:?}");
        assert!(
            ((f.slope_friction / (f.slope_normal * wedge.slope_friction)).abs() - 1.0).abs() < 1e-9,
            "sample {i}: slope below its limit: {f:?}"
        );
        assert_eq!(f.slope_friction.signum(), if up { 1.0 } else { -1.0 });
        let ((n_up, f_up), (n_down, f_down)) = wedge.sliding_levels(f.control_spring);
        let (n_cf, f_cf) = if up { (n_up, f_up) } else { (n_down, f_down) };
        assert!(
            (f.column_normal / n_cf - 1.0).abs() < 1e-6,
            "{i}: N {} vs {n_cf}",
            f.column_normal
        );
        assert!(
            (f.wrench.force.z / f_cf - 1.0).abs() < 1e-6,
            "{i}: F {} vs {f_cf}",
            f.wrench.force.z
        );
        // the bolster is pushed away from the column by N
        assert!((f.wrench.force.x + f.column_normal).abs() < 1e-9);
        // The control spring keeps its preload: its compression does not follow the bolster's
        // vertical travel, only the wedge's reseating along its slope: q = dN / (k_n sin theta)
        // = -2 kN / (5 MN/m 0.61) = -0.64 mm changes P by k_cs q cos theta = 0.18 kN (1.1 %);
        // 2 % allowed.
        assert!((f.control_spring / wedge.control_spring_preload - 1.0).abs() < 0.02);
        // and so the levels are those of the data's preload within the same 2 %
        let ((_, f_up0), (_, f_down0)) = wedge.sliding_levels(wedge.control_spring_preload);
        let f0 = if up { f_up0 } else { f_down0 };
        assert!((f.wrench.force.z / f0 - 1.0).abs() < 0.02);
    }
    // Constant damping: the level holds through the upstroke, from 7/8 of the cycle (after the
    // reversal at the bottom, 3/4, has settled: its stick travel is ~1.3 mm of the 20 mm
    // stroke) through mid-stroke (0) to the top (1/4), within 1 %.
    let f_mid_up = loop_[0].f.wrench.force.z;
    for s in loop_[..=n / 4].iter().chain(&loop_[n * 7 / 8..]) {
        assert!(
            (s.f.wrench.force.z / f_mid_up - 1.0).abs() < 0.01,
            "w {} F {}",
            s.w,
            s.f.wrench.force.z
        );
    }
}

#[test]
fn no_chatter_and_energy_is_the_loop_area() {
    let wedge = FrictionWedge::from_data(&data(), ColumnSide::Behind);
    let amplitude = 0.010;
    let n = 2000;
    let loop_ = cycle(&wedge, amplitude, n, 3);
    // No chatter: the vertical force changes sign exactly twice per cycle (once after each
    // turning point), never back and forth within a stroke.
    let signs: Vec<bool> = loop_.iter().map(|s| s.f.wrench.force.z > 0.0).collect();
    let changes = signs.windows(2).filter(|p| p[0] != p[1]).count();
    assert_eq!(changes, 2, "sign changes in one cycle");
    // Energy taken from the bolster per cycle = loop area -oint F dw (trapezoidal), which must
    // be positive and equal the plastic work of the two sliders (the elastic energy of the
    // sliders, springs and column returns over a closed cycle); 0.5 % for the discretisation.
    let area: f64 = loop_
        .windows(2)
        .map(|p| -0.5 * (p[0].f.wrench.force.z + p[1].f.wrench.force.z) * (p[1].w - p[0].w))
        .sum();
    let plastic: f64 = loop_[1..].iter().map(|s| s.dissipated).sum();
    assert!(area > 0.0);
    assert!(
        (area / plastic - 1.0).abs() < 0.005,
        "area {area} J vs plastic {plastic} J"
    );
    // and it lies below the rectangle (|F_up| + F_down) 2 A of sliding throughout, above 90 % of
    // it (the stick travel at each reversal is ~1 mm of the 20 mm stroke).
    let ((_, f_up), (_, f_down)) = wedge.sliding_levels(wedge.control_spring_preload);
    let rectangle = (f_down - f_up) * 2.0 * amplitude;
    assert!(
        area < rectangle * 1.005 && area > 0.9 * rectangle,
        "area {area} vs {rectangle}"
    );
}

#[test]
fn evaluate_has_no_side_effect_and_rear_mirrors_front() {
    let d = data();
    let front = FrictionWedge::from_data(&d, ColumnSide::Ahead);
    let rear = FrictionWedge::from_data(&d, ColumnSide::Behind);
    let state = WedgeState {
        column_slip: 0.0003,
        slope_slip: -0.0001,
        lateral_slip: 0.0,
        mode_hint: 0,
    };
    let m = RelativeMotion::displaced(Vector3::new(0.002, 0.0, 0.004));
    let a = front.evaluate(&state, &m);
    let b = front.evaluate(&state, &m);
    assert_eq!(a, b, "same input, same output");
    // the rear wedge under the mirrored longitudinal motion gives the mirrored force
    let mm = RelativeMotion::displaced(Vector3::new(-0.002, 0.0, 0.004));
    let (r, rs) = rear.evaluate(&state, &mm);
    assert!((r.force.x + a.0.force.x).abs() < 1e-9 && (r.force.z - a.0.force.z).abs() < 1e-9);
    assert_eq!(rs, a.1);
    // The bolster moving towards the column squeezes the wedge: N grows with k_n-ish stiffness,
    // N(g) - N(0) > 0 and below k_n g (part of the squeeze goes into reseating).
    let n0 = front
        .evaluate_detailed(&WedgeState::default(), &RelativeMotion::default())
        .0;
    assert!((n0.column_normal - 16374.4 / 37.5f64.to_radians().tan()).abs() < 0.1);
    let n1 = front
        .evaluate_detailed(
            &WedgeState::default(),
            &RelativeMotion::displaced(Vector3::new(0.001, 0.0, 0.0)),
        )
        .0;
    let dn = n1.column_normal - n0.column_normal;
    assert!(
        dn > 0.0 && dn < front.column_normal_stiffness * 0.001,
        "{dn}"
    );
}

#[test]
fn equilibrium_holds_over_random_motion() {
    // A random walk of the bolster (vertical +-60 mm, towards/away from the column +-8 mm,
    // lateral +-20 mm) with
    // the state committed at every step: the wedge must always find its seated equilibrium, and
    // it must be one: the along-slope balance to 1e-9 of the preload, both friction forces
    // within their cones, both normal forces compressive.
    let wedge = FrictionWedge::from_data(&data(), ColumnSide::Ahead);
    let (s, c) = wedge.slope_angle.sin_cos();
    let p0 = wedge.control_spring_preload;
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut uniform = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let (mut w, mut g, mut y) = (0.0f64, 0.0f64, 0.0f64);
    let mut state = WedgeState::default();
    let mut slid = [0usize; 2];
    for _ in 0..20000 {
        w = (w + 0.002 * uniform()).clamp(-0.06, 0.06);
        g = (g + 0.0005 * uniform()).clamp(-0.008, 0.008);
        y = (y + 0.001 * uniform()).clamp(-0.02, 0.02);
        let m = RelativeMotion::displaced(Vector3::new(g, y, w));
        let (f, next) = wedge.evaluate_detailed(&state, &m);
        assert!(f.seated, "loose at w {w} g {g}");
        let residual =
            f.control_spring * c - f.column_normal * s + f.column_friction * c + f.slope_friction;
        assert!(
            residual.abs() < 1e-9 * p0,
            "residual {residual} at w {w} g {g}"
        );
        assert!(f.column_normal > 0.0 && f.slope_normal > 0.0);
        assert!(f.column_friction.abs() <= wedge.column_friction * f.column_normal * (1.0 + 1e-9));
        assert!(f.slope_friction.abs() <= wedge.slope_friction * f.slope_normal * (1.0 + 1e-9));
        // the column's friction cone holds the vertical and lateral friction together
        assert!(
            f.column_friction.hypot(f.lateral_friction)
                <= wedge.column_friction * f.column_normal * (1.0 + 1e-9)
        );
        for (k, sliding) in f.sliding.iter().enumerate() {
            slid[k] += usize::from(*sliding);
        }
        state = next;
    }
    // the walk exercised both faces' sliding
    assert!(slid[0] > 1000 && slid[1] > 100, "{slid:?}");
}

#[test]
fn lateral_friction_uses_what_the_vertical_leaves() {
    let wedge = FrictionWedge::from_data(&data(), ColumnSide::Ahead);
    let k = wedge.stick_stiffness;
    // At rest vertically (F_c = 0) the whole cone is lateral: breakaway at mu_c N0 with
    // N0 = P0 cot(theta) = 21.34 kN, i.e. 6.40 kN after 0.64 mm (1e-9 relative: exact slider).
    let n0 = wedge.control_spring_preload / wedge.slope_angle.tan();
    let cap = wedge.column_friction * n0;
    let mut state = WedgeState::default();
    let mut fy = 0.0;
    for i in 0..=100 {
        let y = 2.0 * cap / k * i as f64 / 100.0;
        let (f, next) = wedge.evaluate_detailed(
            &state,
            &RelativeMotion::displaced(Vector3::new(0.0, y, 0.0)),
        );
        fy = f.lateral_friction;
        assert_eq!(f.wrench.force.y, fy);
        if y < cap / k * (1.0 - 1e-9) {
            assert!((fy + k * y).abs() < 1e-9 * cap, "stick at {y}");
        }
        state = next;
    }
    assert!((fy + cap).abs() < 1e-9 * cap, "{fy} vs {cap}");
    // While the wedge slides vertically the cone is used up: no lateral friction.
    let loop_state = {
        let mut st = WedgeState::default();
        for i in 0..=500 {
            let w = 0.01 * i as f64 / 500.0;
            st = wedge
                .evaluate(&st, &RelativeMotion::displaced(Vector3::new(0.0, 0.0, w)))
                .1;
        }
        st
    };
    let (f, _) = wedge.evaluate_detailed(
        &loop_state,
        &RelativeMotion::displaced(Vector3::new(0.0, 0.002, 0.0101)),
    );
    assert!(f.sliding[0]);
    assert!(
        f.lateral_friction.abs() < 1e-6 * cap,
        "{}",
        f.lateral_friction
    );
}

#[test]
fn no_chatter_in_dynamics() {
    // A quarter of the sprung mass (carbody / 4 + bolster / 2 = 30.1 t) on one spring nest
    // (preloaded with its static load, so the nominal is the static position) and its two
    // wedges, the side frame shaken vertically by 5 mm at 3 Hz (the inertial force
    // m w^2 A = 53 kN far exceeds the 12 kN of wedge friction, so the wedges stick and slip
    // every cycle). Semi-implicit Euler at 0.1 ms, the wedge states committed at every step as
    // the group's integrator does. No chatter: in the last two cycles each wedge's vertical force
    // changes sign exactly twice per cycle.
    use fmu_wagons::elements::SpringNest;
    let d = data();
    let mass = d.carbody.mass / 4.0 + d.bolster.mass / 2.0;
    let g = 9.81;
    let nest = SpringNest::from_data(&d).with_preload(Vector3::new(0.0, 0.0, mass * g));
    let wedges = [
        FrictionWedge::from_data(&d, ColumnSide::Ahead),
        FrictionWedge::from_data(&d, ColumnSide::Behind),
    ];
    let mut states = [WedgeState::default(); 2];
    let (amplitude, freq) = (0.005, 3.0);
    let omega = 2.0 * std::f64::consts::PI * freq;
    let h = 1e-4;
    let steps_per_cycle = (1.0 / freq / h).round() as usize;
    let cycles = 6;
    let (mut z, mut v) = (0.0f64, 0.0f64);
    let mut forces = [Vec::new(), Vec::new()];
    for i in 0..steps_per_cycle * cycles {
        let t = i as f64 * h;
        let (zb, vb) = (
            amplitude * (omega * t).sin(),
            amplitude * omega * (omega * t).cos(),
        );
        let m = RelativeMotion {
            displacement: Vector3::new(0.0, 0.0, z - zb),
            velocity: Vector3::new(0.0, 0.0, v - vb),
            ..RelativeMotion::default()
        };
        let mut fz = nest.wrench(&m).force.z - mass * g;
        for k in 0..2 {
            let (w, next) = wedges[k].evaluate(&states[k], &m);
            fz += w.force.z;
            states[k] = next;
            if i >= steps_per_cycle * (cycles - 2) {
                forces[k].push(w.force.z);
            }
        }
        v += h * fz / mass;
        z += h * v;
    }
    for (k, f) in forces.iter().enumerate() {
        let changes = f
            .windows(2)
            .filter(|p| (p[0] > 0.0) != (p[1] > 0.0))
            .count();
        assert_eq!(changes, 4, "wedge {k}: sign changes in two cycles");
        // both sliding levels reached: the wedges really slide every cycle
        let (lo, hi) = f
            .iter()
            .fold((0.0f64, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let ((_, f_up), (_, f_down)) = wedges[k].sliding_levels(wedges[k].control_spring_preload);
        assert!(
            lo < 0.95 * f_up && hi > 0.95 * f_down,
            "wedge {k}: {lo} .. {hi}"
        );
    }
}

#[test]
fn mode_hint_changes_nothing_but_speed() {
    // The hint only orders the stick/slip combinations tried; the equilibrium is unique, so every
    // hint (also an out-of-range one) gives the same forces and slips (1e-9 relative: the
    // tolerance of the consistency check at a stick/slip boundary).
    let wedge = FrictionWedge::from_data(&data(), ColumnSide::Ahead);
    let mut state = WedgeState::default();
    for i in 0..400 {
        let t = i as f64 / 100.0;
        let m = RelativeMotion::displaced(Vector3::new(
            0.003 * (1.3 * t).sin(),
            0.004 * (2.1 * t).sin(),
            0.02 * (6.0 * t).sin(),
        ));
        let (reference, next) = wedge.evaluate_detailed(&state, &m);
        for hint in (0..9).chain([200]) {
            let (f, n) = wedge.evaluate_detailed(
                &WedgeState {
                    mode_hint: hint,
                    ..state
                },
                &m,
            );
            let scale = wedge.control_spring_preload;
            assert!(
                (f.wrench.force - reference.wrench.force).norm() < 1e-9 * scale,
                "{i} {hint}"
            );
            assert!((n.column_slip - next.column_slip).abs() < 1e-12);
            assert!((n.slope_slip - next.slope_slip).abs() < 1e-12);
            assert!((n.lateral_slip - next.lateral_slip).abs() < 1e-12);
        }
        state = next;
    }
}

#[test]
fn unstressed_state_is_the_frictionless_equilibrium() {
    // After a frictionless static solve the sliders start unstressed: at that state and motion
    // the wedge's three friction forces vanish and its force equals that of the same wedge with
    // both coefficients zero (1e-9 relative: the same equations).
    let d = data();
    let mut free = d.clone();
    free.friction_wedge.column_friction = 0.0;
    free.friction_wedge.slope_friction = 0.0;
    for side in [ColumnSide::Ahead, ColumnSide::Behind] {
        let wedge = FrictionWedge::from_data(&d, side);
        let frictionless = FrictionWedge::from_data(&free, side);
        let m = RelativeMotion::displaced(Vector3::new(0.0015, -0.004, -0.07));
        let st = wedge.unstressed_state(&m);
        let (f, next) = wedge.evaluate_detailed(&st, &m);
        let scale = wedge.control_spring_preload;
        assert!(f.column_friction.abs() < 1e-9 * scale, "{f:?}");
        assert!(f.slope_friction.abs() < 1e-9 * scale && f.lateral_friction.abs() < 1e-9 * scale);
        let (g, _) = frictionless.evaluate_detailed(&WedgeState::default(), &m);
        assert!(
            (f.wrench.force - g.wrench.force).norm() < 1e-9 * scale,
            "{f:?} vs {g:?}"
        );
        // and it is a stuck state: evaluating again changes no slip
        assert_eq!(
            (next.column_slip, next.slope_slip),
            (st.column_slip, st.slope_slip)
        );
    }
}
