//! The strip gaps at the wheelset's own pose (`WheelStrips`, `contact::geometry::strips`) on the
//! wagon's S1002 / UIC60 wheelset, above all in the flange band (|y| 5.8-6.5 mm) where the
//! table's contact points fail at loaded poses (docs/contact-geometry.md, "Forces at loaded
//! poses in the flange band"): against the exact vertical gap of the same wheel line at that
//! pose (`WheelsetGeometry::gap_at_pose`, the circle-angle iteration run to convergence) and a
//! scan of every strip (no overlap missed), with the table's contact points as the seeds.

mod common;

use std::sync::OnceLock;

use fmu_wagons::contact::geometry::{
    ContactTable, Side, StripAtPose, StripError, StripSettings, WheelStrips, WheelsetGeometry,
};
use fmu_wagons::contact::wheelset::WheelsetPose;

struct Setup {
    geometry: WheelsetGeometry,
    table: ContactTable,
    strips: WheelStrips,
}

/// Strips of 0.1 mm along the profile, the lead in 3 circle-angle steps.
const STRIPS: StripSettings = StripSettings {
    width: 1.0e-4,
    lead_iterations: 3,
    rail_step: 1.0e-5,
};

const BUFFER: usize = 600;

/// The wagon's wheelset (tests/data/contact.toml) with the table of the loaded-pose measurement
/// (dy = 0.1 mm, y_max 8 mm, yaw +-20 mrad in 5 nodes 10 mrad apart).
fn setup() -> &'static Setup {
    static SETUP: OnceLock<Setup> = OnceLock::new();
    SETUP.get_or_init(|| {
        let (s, w, r) = common::wagon_loaded_pose_settings();
        let geometry = WheelsetGeometry::new(&w, &r, s.track, s.search).unwrap();
        let table = ContactTable::build(&geometry, s.table).unwrap();
        let strips = WheelStrips::new(&geometry, STRIPS).unwrap();
        Setup {
            geometry,
            table,
            strips,
        }
    })
}

/// The table's contact points of the wheel at (y, yaw): the seeds.
fn seeds(side: Side, y: f64, yaw: f64) -> Vec<f64> {
    let c = setup().table.lookup_lean(y, yaw).unwrap();
    c.wheel(side).points().iter().map(|p| p.s_wheel).collect()
}

/// The strips of the overlap regions at the pose, seeded by the table's points.
fn regions(side: Side, p: WheelsetPose) -> Vec<StripAtPose> {
    let s = setup();
    common::overlap_strips(&s.strips, &s.geometry, &s.table, side, &p, BUFFER)
}

/// The exact vertical gap of wheel coordinate `s` at the pose (m); `None` beside the rail.
fn exact_gap(side: Side, p: WheelsetPose, s: f64) -> Option<f64> {
    setup()
        .geometry
        .gap_at_pose(side, p.y, p.yaw, p.roll, p.z, s)
}

/// The poses of the measurement in the flange band: |y| 5.8-6.5 mm in 10 um, yaw 0, 8.5 and
/// -13.7 mrad (between the table's 10 mrad rows), lowered 50 and 200 um below the table's
/// interpolated rigid pose and rolled 0 and +-0.2 mrad from it; and the table's pose at 6.19 mm
/// lowered 150 um held fixed while pushed to 6.40 mm in 1 um (what the dynamics does).
fn band_poses() -> Vec<(Side, WheelsetPose)> {
    let s = setup();
    let mut poses = Vec::new();
    for yaw in [0.0, 0.0085, -0.0137] {
        for k in 0..=70 {
            let y = 0.0058 + 1e-5 * k as f64;
            for (sign, side) in [(1.0, Side::Left), (-1.0, Side::Right)] {
                let c = s.table.lookup_lean(sign * y, yaw).unwrap();
                for depth in [5e-5, 2e-4] {
                    for droll in [0.0, 2e-4, -2e-4] {
                        let pose = WheelsetPose {
                            y: sign * y,
                            yaw,
                            z: c.z - depth,
                            roll: c.roll + droll,
                        };
                        poses.push((side, pose));
                    }
                }
            }
        }
        let c = s.table.lookup_lean(0.00619, yaw).unwrap();
        for k in 0..=210 {
            let pose = WheelsetPose {
                y: 0.00619 + 1e-6 * k as f64,
                yaw,
                z: c.z - 1.5e-4,
                roll: c.roll,
            };
            poses.push((Side::Left, pose));
        }
    }
    poses
}

/// The tread's two-point zone on the strips since the hand-over moved to 3.9-4.2 mm: |y|
/// 4.2-5.8 mm in 50 um (where the tread and root humps swap, split and rejoin), yaw 0, 8.5 and
/// -13.7 mrad, lowered 50 and 150 um, the flanging wheel (left for y > 0).
fn two_point_poses() -> Vec<(Side, WheelsetPose)> {
    let s = setup();
    let mut poses = Vec::new();
    for yaw in [0.0, 0.0085, -0.0137] {
        for k in 0..=32 {
            let y = 4.2e-3 + 5e-5 * k as f64;
            for (sign, side) in [(1.0, Side::Left), (-1.0, Side::Right)] {
                let c = s.table.lookup_lean(sign * y, yaw).unwrap();
                for depth in [5e-5, 1.5e-4] {
                    let pose = WheelsetPose {
                        y: sign * y,
                        yaw,
                        z: c.z - depth,
                        roll: c.roll,
                    };
                    poses.push((side, pose));
                }
            }
        }
    }
    poses
}

/// Tread and root: |y| 0-5.5 mm, 0.37 mm apart, at four yaws, lowered 50 and 200 um.
fn tread_poses() -> Vec<(Side, WheelsetPose)> {
    let s = setup();
    let mut poses = Vec::new();
    for yaw in [0.0, 0.0043, 0.0137, -0.0191] {
        for k in 0..15 {
            let y = 0.37e-3 * k as f64 + 1.3e-5;
            for sign in [1.0, -1.0] {
                let c = s.table.lookup_lean(sign * y, yaw).unwrap();
                for depth in [5e-5, 2e-4] {
                    for side in [Side::Left, Side::Right] {
                        let pose = WheelsetPose {
                            y: sign * y,
                            yaw,
                            z: c.z - depth,
                            roll: c.roll + 1e-4,
                        };
                        poses.push((side, pose));
                    }
                }
            }
        }
    }
    poses
}

/// Every strip's gap is the exact gap of its wheel line at the pose, but for the lead's 3
/// circle-angle steps against the converged iteration: 1.2e-7 m measured (with 6 steps
/// 1.6e-11 m: it is the iteration, whose step gains a factor up to 0.3 on the yawed gauge
/// corner). Bound 2e-7 m: 0.2 % of the 100 um overlaps of the band.
#[test]
fn each_strip_is_the_exact_gap_at_the_pose() {
    let mut worst = 0.0f64;
    let mut checked = 0;
    for (side, pose) in band_poses().into_iter().chain(tread_poses()) {
        for p in regions(side, pose) {
            let exact = exact_gap(side, pose, p.s_wheel).expect("a strip found lies over the rail");
            worst = worst.max((p.gap - exact).abs());
            checked += 1;
            assert!(
                (p.overlap + p.gap * p.contact_angle().cos()).abs() < 1e-15,
                "overlap is -gap cos(delta)"
            );
        }
    }
    println!("{checked} strips, largest |gap - exact| {worst:e} m");
    assert!(checked > 100_000);
    assert!(worst < 2e-7, "largest strip gap error {worst:e} m");
}

/// The strips' evaluation (`overlap_regions`, `strip_at_pose`: the lead's steps from the
/// sine and cosine of the circle angle, no atan2 or sin_cos per step, the rail table's cubic in
/// powers) is the reference evaluation (the search's `gap_at_iter_on` over the rail table's
/// Hermite cubic) to rounding, at the band's and the tread's poses: the same regions, strip by
/// strip; and every strip of a window of 40 around them (where the regions' strips, evaluated
/// four at a time, equal the strip evaluated alone to the bit). Measured: gap and overlap within
/// 5.0e-16 m, point 4.1e-15 m (rounding of 0.5 m quantities, a few ulp), contact angle
/// 1.5e-13 rad and lead angle 8.2e-15 rad (the reference's slope: the Hermite basis sums the
/// node heights, up to 0.02 m, times weights up to 6 and divides by the 10 um step, so it rounds
/// to about 0.02 x 1.1e-16 x 12 / 1e-5 = 2.6e-12, which the lead's step takes times sin(yaw);
/// the powers' coefficients hold the height differences). Bounds: 1e-14 m for the gap, overlap, point and lead angle's arc (0.5 m x
/// the angle), 1e-12 rad for the contact angle; rounding far below any physical figure.
#[test]
fn the_strips_are_the_reference_evaluation_to_rounding() {
    let s = setup();
    let (mut worst_gap, mut worst_angle, mut worst_lead, mut worst_rho) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut checked = 0;
    let mut reference = vec![StripAtPose::default(); BUFFER];
    let mut compare = |a: &StripAtPose, b: &StripAtPose| {
        assert_eq!(
            (
                a.index,
                a.arc,
                a.s_wheel,
                a.width,
                a.rolling_radius,
                a.rolling_curvature
            ),
            (
                b.index,
                b.arc,
                b.s_wheel,
                b.width,
                b.rolling_radius,
                b.rolling_curvature
            )
        );
        worst_gap = worst_gap.max((a.gap - b.gap).abs().max((a.overlap - b.overlap).abs()));
        worst_angle = worst_angle.max((a.contact_angle() - b.contact_angle()).abs());
        worst_lead = worst_lead.max((a.lead_angle - b.lead_angle).abs());
        for i in 0..3 {
            worst_rho = worst_rho.max((a.rho[i] - b.rho[i]).abs());
        }
        checked += 1;
    };
    for (side, pose) in band_poses().into_iter().chain(tread_poses()) {
        let found = regions(side, pose);
        let seed = seeds(side, pose.y, pose.yaw);
        let n = s
            .strips
            .overlap_regions_reference(
                &s.geometry,
                side,
                pose.y,
                pose.yaw,
                pose.z,
                pose.roll,
                &seed,
                &mut reference,
            )
            .unwrap();
        assert_eq!(found.len(), n, "{side:?} {pose:?}: number of strips");
        for (a, b) in found.iter().zip(&reference[..n]) {
            compare(a, b);
        }
        let (Some(first), Some(last)) = (found.first(), found.last()) else {
            continue;
        };
        let window = first.index.saturating_sub(20)..(last.index + 20).min(s.strips.count());
        for k in window {
            let (y, yaw, z, roll) = (pose.y, pose.yaw, pose.z, pose.roll);
            match (
                s.strips
                    .strip_at_pose(&s.geometry, side, y, yaw, z, roll, k),
                s.strips
                    .strip_at_pose_reference(&s.geometry, side, y, yaw, z, roll, k),
            ) {
                (Some(a), Some(b)) => {
                    compare(&a, &b);
                    // the regions' strips, evaluated four at a time, are the strip alone
                    if let Some(f) = found.iter().find(|f| f.index == k) {
                        assert_eq!(*f, a, "{side:?} {pose:?} strip {k}");
                    }
                }
                (None, None) => {}
                (a, b) => panic!("{side:?} {pose:?} strip {k}: {a:?} against {b:?}"),
            }
        }
    }
    println!(
        "{checked} strips: gap / overlap within {worst_gap:e} m, contact angle {worst_angle:e} rad, lead angle {worst_lead:e} rad, point {worst_rho:e} m"
    );
    assert!(checked > 100_000);
    assert!(worst_gap < 1e-14, "{worst_gap:e} m");
    assert!(worst_rho < 1e-14, "{worst_rho:e} m");
    assert!(worst_lead * 0.5 < 1e-14, "{worst_lead:e} rad");
    assert!(worst_angle < 1e-12, "{worst_angle:e} rad");
}

/// No overlap is missed: a scan of every strip of the profile at the pose (the band's, the
/// tread's and the two-point zone's poses) finds no strip in overlap that the regions lack, and the regions are what they say: inside, every strip
/// overlaps; their edge strips do not (unless at the rail's end).
#[test]
fn the_regions_hold_every_overlapping_strip() {
    let s = setup();
    let mut regions_seen = [0usize; 4];
    for (side, pose) in band_poses()
        .into_iter()
        .step_by(7)
        .chain(tread_poses())
        .chain(two_point_poses())
    {
        let found = regions(side, pose);
        let mut in_found = vec![false; s.strips.count()];
        for p in &found {
            in_found[p.index] = true;
        }
        for (k, &held) in in_found.iter().enumerate() {
            let sk = s.strips.s_wheel(k);
            if let Some(g) = exact_gap(side, pose, sk) {
                assert!(
                    g >= 0.0 || held,
                    "{side:?} {pose:?}: strip {k} (s {sk}) overlaps by {g:e} m but no region has it"
                );
            }
        }
        // runs of consecutive indices; in a run the regions, each overlapping strips between
        // edge strips that do not overlap (two regions whose edges meet keep one, or two side
        // by side: a saddle just below zero), never a third such strip in a row
        let mut runs = 0;
        for run in found.chunk_by(|a, b| b.index == a.index + 1) {
            for m in 1..run.len().saturating_sub(1) {
                assert!(
                    run[m].gap < 0.0 || run[m - 1].gap < 0.0 || run[m + 1].gap < 0.0,
                    "{pose:?}: strip {} inside a run is no region's edge (gap {:e})",
                    run[m].index,
                    run[m].gap
                );
            }
            runs += run
                .chunk_by(|a, b| (a.gap < 0.0) == (b.gap < 0.0))
                .filter(|c| c[0].gap < 0.0)
                .count();
        }
        regions_seen[runs.min(3)] += 1;
    }
    // in the band the root and the flank overlap as one band (docs/contact-geometry.md); some
    // poses are lifted clear by the roll
    println!("poses by number of regions (0, 1, 2, 3+): {regions_seen:?}");
    assert!(regions_seen[1] > 500, "{regions_seen:?}");
}

/// Pushed through the band at a fixed height and roll in 1 um steps, across the nodes 6.2 and
/// 6.3 mm where the table's points jump, the flanging wheel's deepest overlap changes by no more
/// than a material line's can: at yaw 0 its vertical gap changes with y by the rail slope under
/// it, tan(delta), so its normal overlap by sin(delta) <= 1 per unit of y; with yaw the lead's
/// dip `r h'^2 psi^2 / 2` changes too, by `r h' h'' psi^2` cos(delta), about 0.8 on the gauge
/// face at 13.7 mrad. Bound 2 um per 1 um step (the table's points rose 39-120 times too fast).
#[test]
fn pushed_through_the_band_the_overlap_has_no_jump() {
    let s = setup();
    for yaw in [0.0, 0.0085, -0.0137] {
        let c = s.table.lookup_lean(0.0059, yaw).unwrap();
        let deepest = |y: f64| {
            let pose = WheelsetPose {
                y,
                yaw,
                z: c.z - 1e-4,
                roll: c.roll,
            };
            regions(Side::Left, pose)
                .iter()
                .map(|p| p.overlap)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let mut last = deepest(0.0059);
        let mut largest_step = 0.0f64;
        for k in 1..=600 {
            let d = deepest(0.0059 + 1e-6 * k as f64);
            largest_step = largest_step.max((d - last).abs());
            last = d;
        }
        println!(
            "yaw {yaw}: largest change of the deepest overlap per 1 um: {:.3} um",
            largest_step * 1e6
        );
        assert!(
            largest_step < 2e-6,
            "yaw {yaw}: {largest_step:e} m per 1 um"
        );
    }
}

/// Bad input gets an error naming it.
#[test]
fn bad_input_gets_an_error_naming_it() {
    let s = setup();
    let mut out = vec![StripAtPose::default(); BUFFER];
    let c = s.table.lookup_lean(0.0062, 0.0).unwrap();
    let call = |y: f64, z: f64, seeds: &[f64], out: &mut [StripAtPose]| {
        s.strips
            .overlap_regions(&s.geometry, Side::Left, y, 0.0, z, c.roll, seeds, out)
    };
    let seed = seeds(Side::Left, 0.0062, 0.0);
    assert!(matches!(
        call(f64::NAN, c.z, &seed, &mut out),
        Err(StripError::NotFinite { name: "y", .. })
    ));
    assert!(matches!(
        call(0.0062, c.z - 1e-4, &[f64::INFINITY], &mut out),
        Err(StripError::NotFinite { name: "seed", .. })
    ));
    assert!(matches!(
        call(0.0062, c.z - 2e-4, &seed, &mut out[..3]),
        Err(StripError::Buffer { len: 3, .. })
    ));
    for (settings, name) in [
        (
            StripSettings {
                width: 0.0,
                ..STRIPS
            },
            "strips.width",
        ),
        (
            StripSettings {
                width: f64::NAN,
                ..STRIPS
            },
            "strips.width",
        ),
        (
            StripSettings {
                lead_iterations: 0,
                ..STRIPS
            },
            "strips.lead_iterations",
        ),
    ] {
        let e = WheelStrips::new(&s.geometry, settings).unwrap_err();
        assert!(e.to_string().contains(name), "{e}");
    }
}

/// The cost of one wheel's regions (printed, not asserted: a rough figure on a shared machine).
#[test]
fn cost_of_one_wheel() {
    let s = setup();
    let c = s.table.lookup_lean(0.0062, 0.0085).unwrap();
    let mut out = vec![StripAtPose::default(); BUFFER];
    println!("{} strips over the wheel profile", s.strips.count());
    for (side, label) in [(Side::Left, "flanging"), (Side::Right, "tread")] {
        let seed = seeds(side, 0.0062, 0.0085);
        let t0 = std::time::Instant::now();
        let reps = 2000;
        let mut n = 0;
        for _ in 0..reps {
            n = s
                .strips
                .overlap_regions(
                    &s.geometry,
                    side,
                    0.0062,
                    0.0085,
                    c.z - 1.5e-4,
                    c.roll,
                    &seed,
                    &mut out,
                )
                .unwrap();
        }
        let per = t0.elapsed().as_secs_f64() / reps as f64;
        println!("{label} wheel at 6.2 mm, 8.5 mrad, lowered 150 um: {n} strips, {:.2} us per call, {:.0} ns per strip", per * 1e6, per * 1e9 / n as f64);
    }
}

/// The rail table against the rail's spline, between its nodes (1 um apart, off the 10 um grid):
/// height within 1 nm wherever the rail is less steep than 79 deg (slope 5), where contact
/// angles stay before the flange climbs (Hermite's `h^4 v'''' / 384`: 0.3 nm at 10 um on the
/// 13 mm corner at slope 5); the steeper gauge face below is reported.
#[test]
fn the_rail_table_is_the_rail_spline() {
    let s = setup();
    let rail = s.geometry.rail_curve();
    let (lo, hi) = rail.s_range();
    let (mut worst, mut worst_steep, mut worst_slope) = (0.0f64, 0.0f64, 0.0f64);
    let n = ((hi - lo) / 1e-6) as usize;
    for k in 1..n {
        let x = lo + k as f64 * 1e-6 + 3.3e-7;
        let (Some(exact), Some((v, dv))) = (rail.at(x), s.strips.rail_at(x)) else {
            continue;
        };
        let e = (v - exact.v).abs();
        if exact.dv.abs() < 5.0 {
            worst = worst.max(e);
            worst_slope = worst_slope.max((dv - exact.dv).abs() / (1.0 + exact.dv.abs()));
        } else {
            worst_steep = worst_steep.max(e);
        }
    }
    println!(
        "rail table: height within {worst:e} m (slope < 5), {worst_steep:e} m steeper; slope within {worst_slope:e} (relative to 1 + |slope|)"
    );
    assert!(worst < 1e-9, "{worst:e}");
    assert!(worst_slope < 1e-5, "{worst_slope:e}");
}
