//! The two couplers at the group's boundary (116 and 120) are measured by the pivot-to-pivot
//! chord (train4.md, "Draft gear"), every other coupler by the arc: checked in the 200 m circle
//! of curve 1 against the closed form for the pivots' geometry.

mod common;

use fmu_ltd::Train;

/// The closed form in a level circle of radius R: a body whose bogie centres lie on the circle
/// at arc lengths s +- b has its chord midpoint at radius R cos(b/R) and its pivot, `along`
/// from the midpoint along the chord, at radius rho = sqrt(R^2 cos^2(b/R) + along^2) and angle
/// s/R + atan(along / (R cos(b/R))). Returns (rho, angle).
fn pivot_polar(r: f64, s: f64, b: f64, along: f64) -> (f64, f64) {
    let m = r * (b / r).cos();
    ((m * m + along * along).sqrt(), s / r + (along / m).atan())
}

/// Chord length between the rear vehicle's front pivot and the front vehicle's rear pivot, and
/// its derivative with respect to the front vehicle's arc length (closed form).
fn chord(t: &Train, c: usize, r: f64) -> (f64, f64) {
    let s = &t.state.s;
    let (r1, a1) = pivot_polar(r, s[c], t.bogie_offset[c], t.pivot_offset[c]);
    let (r2, a2) = pivot_polar(r, s[c + 1], t.bogie_offset[c + 1], -t.pivot_offset[c + 1]);
    let d = (r1 * r1 + r2 * r2 - 2.0 * r1 * r2 * (a2 - a1).cos()).sqrt();
    (d, r1 * r2 * (a2 - a1).sin() / (d * r))
}

#[test]
fn boundary_couplers_use_the_pivot_chord_in_the_200_m_circle() {
    // The whole group and its neighbours in the circle (28050-28350 m): wagon 120 at 28200 m.
    let mut sc = common::reference();
    sc.initial.vehicle = 120;
    sc.initial.position = 28_200.0;
    let t = Train::new(&sc, false, 0.0, None);
    let r = 200.0;
    let [rear, front] = t.chord_couplers;
    assert_eq!((rear + 1, front + 1), (116, 120), "couplers 116 and 120");
    for (k, c) in [(0, rear), (1, front)] {
        // Every bogie centre of both vehicles inside the circle.
        for i in [c, c + 1] {
            let s = t.state.s[i];
            assert!(s - t.bogie_offset[i] > 28_050.0 && s + t.bogie_offset[i] < 28_350.0);
        }
        let (d, dd_ds) = chord(&t, c, r);
        let neutral = t.rest[c] - t.pivot_offset[c] - t.pivot_offset[c + 1];
        let arc = t.state.s[c + 1] - t.state.s[c] - t.rest[c];
        let expected = (d - neutral) - arc;
        let ch = &t.state.chord[k];
        println!(
            "coupler {}: chord - arc {:.4} mm (closed form {:.4} mm), extension {:.4} mm",
            c + 1,
            ch.chord_minus_arc * 1e3,
            expected * 1e3,
            ch.x * 1e3
        );
        // The route's plan positions are exact to ~1e-10 m on a circle (nodes + series), and
        // positions of 3e4 m carry 1e-11 m of rounding: 1e-8 m.
        assert!(
            (ch.chord_minus_arc - expected).abs() < 1e-8,
            "coupler {}: {} m vs closed form {} m",
            c + 1,
            ch.chord_minus_arc,
            expected
        );
        // The pivots overhang their bogie centres, so in the curve they sit outside the body
        // chords and the pivot-to-pivot chord is longer than the arc measure: by millimetres,
        // far more than rounding.
        assert!(expected > 5e-4, "{expected}");
        // The gear sees the chord: its force is the loading envelope at the chord extension
        // (the initial state loads every gear monotonically).
        let f = t.state.f_coupler[c];
        assert!(
            (t.gear.loaded_extension(f) - ch.x).abs() < 1e-9,
            "coupler {}: force {f} N at chord extension {}",
            c + 1,
            ch.x
        );
        // dx/ds: a rigid rotation along the circle leaves the chord unchanged, so the two
        // derivatives cancel, and each is the closed form's.
        assert!((ch.dx_ds[0] + ch.dx_ds[1]).abs() < 1e-9, "{:?}", ch.dx_ds);
        assert!(
            (ch.dx_ds[1] - dd_ds).abs() < 1e-9,
            "{:?} vs {dd_ds}",
            ch.dx_ds
        );
    }
    // The wagon-locomotive joint (120) differs by about 10.35 mm (train4.md), the wagon-wagon
    // joint (116) by about 1 mm.
    let (c116, c120) = (
        t.state.chord[0].chord_minus_arc,
        t.state.chord[1].chord_minus_arc,
    );
    assert!((c120 - 10.35e-3).abs() < 0.1e-3, "coupler 120: {c120}");
    assert!((c116 - 1.0e-3).abs() < 0.2e-3, "coupler 116: {c116}");
    // The other couplers keep the arc measure: coupler 118 (inside the group) is on the arc,
    // its force is the loading envelope at the arc extension.
    let c = 117;
    let arc = t.state.s[c + 1] - t.state.s[c] - t.rest[c];
    assert!((t.gear.loaded_extension(t.state.f_coupler[c]) - arc).abs() < 1e-9);
}
