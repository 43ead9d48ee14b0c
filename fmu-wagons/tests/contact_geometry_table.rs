//! The contact table: interpolation against direct solutions, yaw rows, clamping, and (ignored,
//! run in release) the convergence study that justifies the default resolution.

use fmu_wagons::contact::geometry::*;

mod common;
use common::manchester;

fn table(
    g: &WheelsetGeometry,
    y_max: f64,
    dy: f64,
    yaw_max: f64,
    yaw_nodes: usize,
) -> ContactTable {
    ContactTable::build(
        g,
        TableSettings {
            y_max,
            dy,
            yaw_max,
            yaw_nodes,
            jump: 2e-3,
        },
    )
    .unwrap()
}

#[test]
fn lookup_reproduces_nodes_and_interpolates_between() {
    let g = manchester(SearchSettings::default());
    let t = table(&g, 0.008, 0.0005, 0.02, 3);
    // at a node: the node itself
    let n = *t.node(20, 1); // y = +2 mm, yaw 0
    let l = t.lookup(0.002, 0.0).unwrap();
    assert!((l.roll - n.roll).abs() < 1e-15 && (l.left.main().y - n.left.main().y).abs() < 1e-15);
    // between nodes on the smooth tread part: linear interpolation error ~ (dy^2 / 8) f'' is
    // below 2 % of the node-to-node change of roll and dr here
    let y = 0.00225;
    let direct = g.solve(y, 0.0, 0.0).unwrap();
    let l = t.lookup(y, 0.0).unwrap();
    let step_roll = (t.node(21, 1).roll - t.node(20, 1).roll).abs();
    assert!(
        (l.roll - direct.roll).abs() < 0.02 * step_roll,
        "roll {} vs {}",
        l.roll,
        direct.roll
    );
    let step_dr = (t.node(21, 1).rolling_radius_difference()
        - t.node(20, 1).rolling_radius_difference())
    .abs();
    assert!(
        (l.rolling_radius_difference() - direct.rolling_radius_difference()).abs() < 0.02 * step_dr
    );
    // across the flange jump (6.0 -> 6.5 mm) no point with a contact angle interpolated between
    // tread and flange: the tread point and the flange point are separate points, each with the
    // angle of the nodes holding it and a gap that grows toward max_gap where it is absent
    let max_gap = t.max_gap();
    let mut prev_gaps: Option<(f64, f64)> = None;
    for y in [0.00610, 0.00620, 0.00630, 0.00640] {
        let w = t.lookup(y, 0.0).unwrap().left;
        let (tread, flange) = (w.points[0], w.points[1]);
        assert_eq!(w.count, 2, "y {y}: {w:?}");
        assert!(
            tread.contact_angle < 0.5 && flange.contact_angle > 1.0,
            "y {y}: {w:?}"
        );
        assert!(tread.gap <= max_gap && flange.gap <= max_gap);
        // the tread lifts off and the flange closes as y grows, and one of them touches (the
        // wheel's smallest gap is the nodes' touching gap, about 0: no hole in the rail)
        if let Some((gt, gf)) = prev_gaps {
            assert!(
                tread.gap >= gt - 1e-12 && flange.gap <= gf + 1e-12,
                "y {y}: {w:?}"
            );
            assert!(tread.gap > gt || flange.gap < gf, "y {y}: {w:?}");
        }
        assert!(tread.gap.min(flange.gap).abs() < 1e-9, "y {y}: {w:?}");
        prev_gaps = Some((tread.gap, flange.gap));
    }
    // outside the range: an error naming y, never a clamped value
    let e = t.lookup(0.05, 0.0).unwrap_err();
    assert!(
        matches!(e, LookupError::OutsideTable { name: "y", .. }),
        "{e}"
    );
    assert!(t.lookup(0.0, 0.03).is_err());
    assert!(t.lookup(f64::NAN, 0.0).is_err());
}

#[test]
fn yaw_rows_interpolate_the_contact_lead() {
    let g = manchester(SearchSettings::default());
    let t = table(&g, 0.003, 0.0005, 0.02, 3);
    let direct = g.solve(0.001, 0.01, 0.0).unwrap();
    let l = t.lookup(0.001, 0.01).unwrap();
    // the lead is ~ r tan(delta) sin(psi): linear in yaw to O(psi^3), so the midpoint of the
    // yaw rows is within 1 % of the direct solution
    let (a, b) = (l.left.primary().x, direct.left.primary().x);
    assert!((a - b).abs() < 0.01 * b.abs(), "lead {a} vs {b}");
    assert!(
        b.abs() > 1e-3,
        "yaw moves the contact point longitudinally: {b}"
    );
}

#[test]
fn default_table_spacing_keeps_the_approach_error_far_below_the_hertz_approach() {
    // What the table step must deliver: the rigid pose (height z, roll) it interpolates sets
    // every point's normal approach, so its error, |dz| + 0.75 m |d roll| (the roll's lever at
    // the wheel), must be small against the static Hertz approach of a heavy-haul wheel (143 um
    // at 32.5 t). Probes between the nodes over the tread range (+-4 mm, where the contact moves
    // continuously) against direct solutions.
    let g = manchester(SearchSettings::default());
    let probes: Vec<f64> = (0..24).map(|k| -0.004 + (k as f64 + 0.37) / 3e3).collect();
    let direct: Vec<WheelsetContact> = probes
        .iter()
        .map(|&y| g.solve(y, 0.0, 0.0).unwrap())
        .collect();
    let error = |dy: f64| {
        let t = table(&g, 0.0048, dy, 0.0, 1);
        probes
            .iter()
            .zip(&direct)
            .map(|(y, d)| {
                let l = t.lookup(*y, 0.0).unwrap();
                (l.z - d.z).abs() + 0.75 * (l.roll - d.roll).abs()
            })
            .fold(0.0, f64::max)
    };
    let dy_default = TableSettings::default().dy;
    let (e1, e4) = (error(dy_default), error(4.0 * dy_default));
    eprintln!("approach error from the table: {e1:.2e} m at dy = 0.1 mm, {e4:.2e} m at 0.4 mm");
    // 1 % of the static approach at the default step
    assert!(e1 < 1.43e-6, "{e1}");
    // a yaw-0 table covers yaw 0 only: using it at another yaw would drop the lead silently
    let t = table(&g, 0.0048, 4e-4, 0.0, 1);
    assert!(t.lookup(0.001, 0.0).is_ok());
    assert!(matches!(
        t.lookup(0.001, 1e-3),
        Err(LookupError::OutsideTable { name: "yaw", .. })
    ));
    // and converging as dy^2 (linear interpolation of a smooth function): 4x the step gives
    // well over 4x the error (16x ideally; the contact point's curvature changes make it less)
    assert!(e4 > 4.0 * e1, "{e4} vs {e1}");
}

/// Between the nodes each wheel still touches its rail at the rigid pose: the largest normal
/// approach of the interpolated points, taken at the direct solution's height and roll, is zero
/// to within 1 % of the static Hertz approach of a heavy-haul wheel (143 um at 32.5 t), as the
/// pose itself is. Where the contact point jumps between two nodes (the tread point of one node
/// is no gap minimum at the next) counting the absent point's gap as `max_gap` at that corner
/// left both points up to max_gap / 2 = 0.25 mm above the rail midway: a hole in the rail
/// that unloads the wheel and hits it again (wagon 120 at the entry of curve 1). 400 probes over
/// the tread range +-4 mm at yaw 0 and at a yaw between rows, and 120 over the tread-to-flange
/// jump (5.8-7.0 mm, reported only: see the end), with the wagon data's search settings.
#[test]
fn between_nodes_every_wheel_touches_its_rail_at_the_rigid_pose() {
    // the wagon data's search settings (fmu-wagons/resources/wagon.toml [contact.search])
    let wagon = SearchSettings {
        wheel_step: 2.0e-4,
        two_point_tolerance: 5.0e-4,
        merge_depth: 2.0e-5,
        width_depth: 1.0e-4,
    };
    let tread: Vec<f64> = (0..400)
        .map(|k| -0.004 + (k as f64 + 0.37) * 2e-5)
        .collect();
    let flange: Vec<f64> = (0..120)
        .map(|k| 0.0058 + (k as f64 + 0.37) * 1e-5)
        .collect();
    // yaw rows 0.01 apart, as in the wagon data (+-0.04 in 9 rows)
    let g = manchester(wagon);
    let t = table(&g, 0.0078, TableSettings::default().dy, 0.02, 5);
    let on_tread = worst_touch(&g, &t, &tread, (0.0, 0.0, 0.0));
    let at_flange = worst_touch(&g, &t, &flange, (0.0, 0.0, 0.0));
    eprintln!(
        "largest |approach| of a wheel at the rigid pose: tread {:.2e} m at y = {:.5} mm, yaw {}; tread-to-flange jump {:.2e} m at y = {:.5} mm, yaw {}",
        on_tread.0,
        on_tread.1 * 1e3,
        on_tread.2,
        at_flange.0,
        at_flange.1 * 1e3,
        at_flange.2
    );
    assert!(on_tread.0.abs() < 1.43e-6, "tread: {on_tread:?}");
    // NOT asserted, reported: across the tread-to-flange jump the rigid pose has a sharp kink
    // (dz/dy from about 0.03 to 2.7), the interpolated pose lies up to 0.28 mm off the true one,
    // and the flange's normal at 70 deg turns that into an approach error of 0.35-0.42 mm
    // between the nodes 6.2 and 6.3 mm (0.16-0.23 mm before the tread fix). An open item of
    // the contact table (docs/contact-geometry.md): a finer table at the jump, or each point
    // interpolated with its own touching pose.
}

/// The largest |normal approach| of a wheel's interpolated points at the direct solution's
/// pose over `probes` (yaw 0 and 0.0037), folded into `worst` = (approach, y, yaw).
fn worst_touch(
    g: &WheelsetGeometry,
    t: &ContactTable,
    probes: &[f64],
    mut worst: (f64, f64, f64),
) -> (f64, f64, f64) {
    for yaw in [0.0, 0.0037] {
        let mut roll_guess = 0.0;
        for &y in probes {
            let d = g.solve(y, yaw, roll_guess).unwrap();
            roll_guess = d.roll;
            let l = t.lookup(y, yaw).unwrap();
            for side in [Side::Left, Side::Right] {
                let touch = l
                    .wheel(side)
                    .points()
                    .iter()
                    .map(|p| l.normal_approach(side, p, d.z, d.roll))
                    .fold(f64::NEG_INFINITY, f64::max);
                if touch.abs() > worst.0.abs() {
                    worst = (touch, y, yaw);
                }
            }
        }
    }
    worst
}

/// Convergence study behind the defaults (run: cargo test --release -p fmu-wagons --test
/// contact_geometry_table -- --ignored --nocapture).
#[test]
#[ignore]
fn convergence_study() {
    // 1. sampling step of the gap search
    let reference = manchester(SearchSettings {
        wheel_step: 2.5e-5,
        ..SearchSettings::default()
    });
    let ys: Vec<f64> = (0..=80)
        .map(|k| -0.008 + k as f64 * 2e-4 + 1.3e-5)
        .collect();
    let refs: Vec<WheelsetContact> = ys
        .iter()
        .map(|&y| reference.solve(y, 0.0, 0.0).unwrap())
        .collect();
    for step in [8e-4, 4e-4, 2e-4, 1e-4] {
        let g = manchester(SearchSettings {
            wheel_step: step,
            ..SearchSettings::default()
        });
        let mut max_y: f64 = 0.0;
        let mut max_roll: f64 = 0.0;
        for (y, r) in ys.iter().zip(&refs) {
            let c = g.solve(*y, 0.0, 0.0).unwrap();
            max_y = max_y.max((c.left.primary().y - r.left.primary().y).abs());
            max_roll = max_roll.max((c.roll - r.roll).abs());
        }
        println!(
            "wheel_step {:.3} mm: max |contact y - ref| {:.3e} m, max |roll - ref| {:.3e} rad",
            step * 1e3,
            max_y,
            max_roll
        );
    }
    // 2. table step: errors of lookups against direct solutions at 400 shifts in +-8 mm
    let g = manchester(SearchSettings::default());
    let probe: Vec<f64> = (0..400)
        .map(|k| -0.008 + (k as f64 + 0.37) * 0.016 / 400.0)
        .collect();
    let direct: Vec<WheelsetContact> = probe
        .iter()
        .map(|&y| g.solve(y, 0.0, 0.0).unwrap())
        .collect();
    for dy in [4e-4, 2e-4, 1e-4, 5e-5] {
        let t = table(&g, 0.008, dy, 0.0, 1);
        let mut e_dr = Vec::new();
        let mut e_roll = Vec::new();
        let mut e_angle = Vec::new();
        for (y, d) in probe.iter().zip(&direct) {
            let l = t.lookup(*y, 0.0).unwrap();
            e_dr.push((l.rolling_radius_difference() - d.rolling_radius_difference()).abs());
            e_roll.push((l.roll - d.roll).abs());
            e_angle.push((l.left.primary().contact_angle - d.left.primary().contact_angle).abs());
        }
        let stats = |v: &mut Vec<f64>| {
            v.sort_by(|a, b| a.partial_cmp(b).unwrap());
            let rms = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
            (v[v.len() / 2], v[(v.len() * 95) / 100], rms)
        };
        let (m_dr, p_dr, r_dr) = stats(&mut e_dr);
        let (m_ro, p_ro, r_ro) = stats(&mut e_roll);
        let (m_an, p_an, r_an) = stats(&mut e_angle);
        println!(
            "dy {:.3} mm: dr error median {:.2e} p95 {:.2e} rms {:.2e} m | roll median {:.2e} p95 {:.2e} rms {:.2e} rad | left angle median {:.2e} p95 {:.2e} rms {:.2e} rad",
            dy * 1e3, m_dr, p_dr, r_dr, m_ro, p_ro, r_ro, m_an, p_an, r_an
        );
    }
}

#[test]
fn equivalent_conicity_of_a_cone_is_its_slope() {
    use fmu_wagons::contact::profile::{Profile, ProfileKind};
    let lambda = 0.05;
    let wheel = Profile {
        kind: ProfileKind::Wheel,
        points: (-700..=700)
            .map(|k| [k as f64 * 1e-4, -lambda * k as f64 * 1e-4])
            .collect(),
        source: "cone".into(),
    };
    let crown: f64 = 0.3;
    let rail = Profile {
        kind: ProfileKind::Rail,
        points: (-350..=350)
            .map(|k| {
                let s = k as f64 * 1e-4;
                [s, crown - (crown * crown - s * s).sqrt()]
            })
            .collect(),
        source: "crown".into(),
    };
    let dims = TrackWheelset {
        gauge: 1.435,
        gauge_depth: 0.001,
        rail_inclination: 0.0,
        flange_back_distance: 1.360,
        flange_back_to_taping_line: 0.070,
        nominal_radius: 0.46,
    };
    let g = WheelsetGeometry::new(&wheel, &rail, dims, SearchSettings::default()).unwrap();
    let t = table(&g, 0.004, 0.0005, 0.0, 1);
    let harmonic = equivalent_conicity(&t, 0.003);
    let secant = secant_conicity(&t, 0.003);
    // delta_r is linear in y here, so the describing function equals the secant (0.1 %), and
    // both are lambda raised by the roll effect 1 / (1 - lambda (r0 + R) / e) = 1.054 (1 %)
    assert!(
        (harmonic - secant).abs() < 1e-3 * secant,
        "{harmonic} vs {secant}"
    );
    assert!((harmonic / lambda - 1.054).abs() < 0.01, "{harmonic}");
    // An amplitude beyond the table (here 4 mm) would read the clamped end rows and give a
    // silently wrong value: NaN instead, as for a non-positive amplitude.
    for bad in [0.005, 0.0, -0.003, f64::NAN] {
        assert!(equivalent_conicity(&t, bad).is_nan(), "amplitude {bad}");
        assert!(secant_conicity(&t, bad).is_nan(), "amplitude {bad}");
    }
    assert!(equivalent_conicity(&t, 0.004).is_finite());
}

#[test]
fn lookups_refuse_the_flange_climb_and_the_outside_instead_of_clamping() {
    let g = manchester(SearchSettings::default());
    let mu: f64 = 0.3;
    let settings = TableSettings {
        y_max: 0.024,
        dy: 0.0005,
        yaw_max: 0.04,
        yaw_nodes: 3,
        jump: 2e-3,
    };
    let t = ContactTable::build_with_climb(&g, settings, mu.atan()).unwrap();
    let j = t.yaw_zero_index();
    let ([right, left], [climbs_r, climbs_l]) = t.flange_climb_limits(j);
    assert!(climbs_r && climbs_l, "{right} {left}");
    // S1002 on UIC60: flange contact from 6.3 mm at 67 deg, the contact angle then falls as
    // the flange runs up the gauge corner, to atan(0.3) = 16.7 deg near 20 mm
    assert!(left > 0.015 && left < 0.024, "left limit {left}");
    eprintln!("flange-climb limit at yaw 0, mu {mu}: {left} m");
    // symmetric profiles, yaw 0: the same limit on both sides (bisection to 1e-7 m)
    assert!((left + right).abs() < 1e-6, "{left} {right}");
    // independent: the direct solution at the limit has the contact angle atan(mu) (the
    // bisection brackets it within 1e-7 m, where the angle changes by ~3e-3 rad/mm)
    let c = g.solve(left, 0.0, 0.0).unwrap();
    let d = c.left.primary().contact_angle;
    assert!((d - mu.atan()).abs() < 1e-3, "angle at the limit {d}");
    let inside = g.solve(left - 1e-4, 0.0, 0.0).unwrap();
    assert!(inside.left.primary().contact_angle > mu.atan());
    // lookups: inside fine, at and beyond the limit a flange climb naming the wheel
    assert!(t.lookup(left - 1e-6, 0.0).is_ok());
    for (y, side) in [
        (left, Side::Left),
        (0.0239, Side::Left),
        (right, Side::Right),
    ] {
        match t.lookup(y, 0.0) {
            Err(LookupError::FlangeClimb { side: s, limit, .. }) => {
                assert_eq!(s, side);
                assert!(limit.abs() <= y.abs());
            }
            other => panic!("y {y}: {other:?}"),
        }
    }
    // the yaw range reaches +-40 mrad (no clamp at 20 mrad any more): the lead at 30 mrad
    // interpolated between the 0 and 40 mrad rows matches the direct solution (lead ~ sin psi)
    let l = t.lookup(0.001, 0.03).unwrap();
    let direct = g.solve(0.001, 0.03, 0.0).unwrap();
    let (a, b) = (l.left.primary().x, direct.left.primary().x);
    assert!((a - b).abs() < 0.01 * b.abs(), "lead {a} vs {b}");
    let e = t.lookup(0.001, 0.041).unwrap_err();
    assert!(
        matches!(e, LookupError::OutsideTable { name: "yaw", .. }),
        "{e}"
    );
    assert!(e.to_string().contains("yaw = 0.041"), "{e}");
}
