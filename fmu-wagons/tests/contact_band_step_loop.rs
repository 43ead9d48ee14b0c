//! The flange band's contact in the model the step loop calls (`WheelsetContactModel`, the
//! `[contact.band]` settings of tests/data/contact.toml, as the wagon's): the flanging wheel's
//! normal contact is handed over from the table's Hertz points to its strips at the pose with
//! Kik-Piotrowski between |y| = 3.9 and 4.2 mm (the data's), the two evaluations blended there. Checked:
//! off the hand-over the model is exactly one of the two; where it blends the two agree (so the
//! blend changes little); through the blend the forces are continuous; and pushed into the
//! flange at a fixed height and roll, where the table's points make a wall and a fall, the
//! model's push has neither.

mod common;

use std::sync::OnceLock;

use fmu_wagons::contact::creep::WheelsetMotion;
use fmu_wagons::contact::geometry::{Side, WheelStrips, WheelsetGeometry};
use fmu_wagons::contact::halfspace::{solve, HalfSpaceContact, HalfSpaceSettings};
use fmu_wagons::contact::hertz::ContactModulus;
use fmu_wagons::contact::kik_piotrowski::{KikPiotrowski, KpPatches};
use fmu_wagons::contact::wheelset::{
    BandScratch, ContactSettings, WheelsetContactModel, WheelsetLoads, WheelsetPose,
};

struct Setup {
    /// the data file's hand-over
    model: WheelsetContactModel,
    /// the table's points only
    table: WheelsetContactModel,
    /// the strips on the flanging wheel wherever |y| > 2 um
    band: WheelsetContactModel,
    settings: ContactSettings,
}

fn setup() -> &'static Setup {
    static SETUP: OnceLock<Setup> = OnceLock::new();
    SETUP.get_or_init(|| {
        let (s, _, _) = common::wagon_loaded_pose_settings();
        let dir = common::crate_dir();
        let mut band = s.clone();
        band.band.handover_start = 1e-6;
        band.band.handover_end = 2e-6;
        Setup {
            model: WheelsetContactModel::new(&s, &dir).unwrap(),
            table: WheelsetContactModel::new(&common::table_only(s.clone()), &dir).unwrap(),
            band: WheelsetContactModel::new(&band, &dir).unwrap(),
            settings: s,
        }
    })
}

/// Rolling at 20 m/s, nothing across the rails (no normal damping).
fn rolling() -> WheelsetMotion {
    WheelsetMotion {
        forward_speed: 20.0,
        ..Default::default()
    }
}

fn loads(model: &WheelsetContactModel, pose: &WheelsetPose) -> WheelsetLoads {
    model
        .evaluate_loads(pose, &rolling(), 0.0, f64::NAN)
        .unwrap()
}

/// The flanging wheel's index (left for y > 0).
fn flanging(y: f64) -> usize {
    if y > 0.0 {
        0
    } else {
        1
    }
}

fn lowered(y: f64, yaw: f64, depth: f64) -> WheelsetPose {
    common::lowered(setup().model.table(), y, yaw, depth)
}

/// The data's wheelset geometry, its band strips, contact modulus and Kik-Piotrowski model,
/// for the tests that solve the strips directly.
struct StripParts {
    geometry: WheelsetGeometry,
    strips: WheelStrips,
    modulus: ContactModulus,
    kp: KikPiotrowski,
}

fn strip_parts() -> StripParts {
    let (_, w, r) = common::wagon_loaded_pose_settings();
    let c = &setup().settings;
    let geometry = WheelsetGeometry::new(&w, &r, c.track, c.search).unwrap();
    let strips = WheelStrips::new(&geometry, c.band.strips).unwrap();
    let modulus =
        ContactModulus::identical(c.material.young_modulus, c.material.poisson_ratio).unwrap();
    let kp = KikPiotrowski::new(modulus, c.band.virtual_penetration).unwrap();
    StripParts {
        geometry,
        strips,
        modulus,
        kp,
    }
}

/// Kik-Piotrowski's patches on `columns` (the strips' shares in a scratch vector).
fn kp_patches(kp: &KikPiotrowski, columns: &common::StripColumns) -> KpPatches {
    let mut share = vec![0.0; columns.centre.len()];
    kp.solve(&columns.strips(), &mut share).unwrap()
}

/// The half-space reference on `columns` at element length `dx` (m) and relative `tolerance`.
fn half_space(
    modulus: ContactModulus,
    columns: &common::StripColumns,
    dx: f64,
    tolerance: f64,
) -> HalfSpaceContact {
    let settings = HalfSpaceSettings {
        dx,
        tolerance,
        max_iterations: 5000,
    };
    solve(modulus, &columns.strips(), &settings).unwrap()
}

/// The left wheel's normal force (N, the sum over its points) of `model` at `pose`, rolling.
fn left_normal_force(model: &WheelsetContactModel, pose: &WheelsetPose) -> f64 {
    let d = model.evaluate(pose, &rolling(), 0.0, f64::NAN).unwrap();
    let w = &d.wheels[0];
    w.points[..w.count].iter().map(|p| p.normal_force).sum()
}

/// The largest relative change `|f(k) - f(k-1)| / max(f(k-1), 1)` over `k = 1..=n`, and its k.
fn largest_relative_step(n: usize, f: impl Fn(usize) -> f64) -> (f64, usize) {
    let mut last = f(0);
    let mut worst = (0.0f64, 0);
    for k in 1..=n {
        let now = f(k);
        let rel = (now - last).abs() / last.max(1.0);
        if rel > worst.0 {
            worst = (rel, k);
        }
        last = now;
    }
    worst
}

const YAWS: [f64; 5] = [-0.02, -0.01, 0.0, 0.01, 0.02];

/// Up to `handover_start` the model is the table's, bit for bit; from `handover_end` the
/// strips' on the flanging wheel, bit for bit (both wheels, both signs of y).
#[test]
fn off_the_handover_the_model_is_one_of_the_two() {
    let s = setup();
    let (start, end) = (s.settings.band.handover_start, s.settings.band.handover_end);
    let (mut on_table, mut on_strips) = (0, 0);
    for sign in [1.0, -1.0] {
        for yaw in YAWS {
            // to 7 mm: inside the table, short of the flange-climb limit
            for k in 0..=70 {
                let y = sign * 1e-4 * k as f64;
                let pose = lowered(y, yaw, 1.5e-4);
                let m = loads(&s.model, &pose);
                let reference = if y.abs() <= start {
                    on_table += 1;
                    loads(&s.table, &pose)
                } else if y.abs() >= end {
                    on_strips += 1;
                    loads(&s.band, &pose)
                } else {
                    continue;
                };
                assert_eq!(m, reference, "y {y} yaw {yaw}");
            }
        }
    }
    assert!(on_table > 300 && on_strips > 100, "{on_table} {on_strips}");
}

/// Where the two are blended (the data's |y| 3.9-4.2 mm, yaw +-20 mrad, the wheelset 100-200 um below the
/// table's rigid pose) the strips' Q on the flanging wheel is within 10 % of the table's, and
/// their Y within 6 % of that Q, so the blend moves the forces by no more than the two
/// models' known errors: Kik-Piotrowski's normal force exceeds Hertz's by 2.5-4.9 % on a
/// Hertzian gap by its construction (contact_kik_piotrowski.rs), and on the wide, nearly
/// conformal overlaps of a deep approach the table's Hertz falls short of the half-space
/// solution by up to 35 % where Kik-Piotrowski is within 13 % (contact_halfspace.rs).
/// Measured at the data's hand-over (3.9-4.2 mm): Q at most +8.65 %, Y within 4.4 % of Q
/// (at the first hand-over, 5.6-5.9 mm: +6.9 % and 4.4 %); mirror-symmetric to the last digit
/// printed.
#[test]
fn where_the_handover_blends_the_table_and_the_strips_agree() {
    let s = setup();
    let (start, end) = (s.settings.band.handover_start, s.settings.band.handover_end);
    let (mut worst_q, mut worst_y) = (0.0f64, 0.0f64);
    for sign in [1.0, -1.0] {
        for yaw in YAWS {
            for depth in [1e-4, 1.5e-4, 2e-4] {
                for k in 0..=6 {
                    let y = sign * (start + (end - start) * k as f64 / 6.0);
                    let pose = lowered(y, yaw, depth);
                    let w = flanging(y);
                    let (a, b) = (loads(&s.table, &pose), loads(&s.band, &pose));
                    let (qa, qb) = (a.wheels[w].vertical, b.wheels[w].vertical);
                    let dq = qb / qa - 1.0;
                    let dy = (b.wheels[w].lateral - a.wheels[w].lateral) / qa;
                    if dq.abs() > worst_q.abs() {
                        worst_q = dq;
                    }
                    worst_y = worst_y.max(dy.abs());
                    assert!(
                        dq.abs() < 0.10 && dy.abs() < 0.06,
                        "y {y} yaw {yaw} depth {depth}: table Q {qa} Y {}, strips Q {qb} Y {}",
                        a.wheels[w].lateral,
                        b.wheels[w].lateral
                    );
                }
            }
        }
    }
    println!(
        "hand-over: largest Q difference {:+.2} %, largest Y difference {:.2} % of Q",
        worst_q * 100.0,
        worst_y * 100.0
    );
}

/// Through the hand-over along the loaded path (150 um below the rigid pose, from 0.1 mm before
/// it to 0.1 mm beyond in 1 um steps, yaw 0 and 10 mrad) no step of the model's forces exceeds what the blend of two
/// continuous evaluations allows: `m = a + w (b - a)` changes by at most `max(|da|, |db|) +
/// |dw| |b - a|`, with `|dw| <= 1.5 dy / (end - start)` (the weight's steepest slope). A
/// weight that jumped would exceed it; a jump of either evaluation itself would not (the
/// push test below bounds the strips' own steps at a fixed pose).
#[test]
fn through_the_handover_the_forces_are_continuous() {
    let s = setup();
    let (start, end) = (s.settings.band.handover_start, s.settings.band.handover_end);
    let dw = 1.5 * 1e-6 / (end - start);
    // 1 um steps over the hand-over and 0.1 mm either side
    let steps = ((end - start + 2e-4) / 1e-6).round() as usize;
    let components = |l: &WheelsetLoads| {
        [
            l.force[1],
            l.force[2],
            l.moment[0],
            l.wheels[0].lateral,
            l.wheels[0].vertical,
        ]
    };
    let mut worst = 0.0f64;
    for yaw in [0.0, 0.01] {
        let at = |k: usize| {
            let pose = lowered(start - 1e-4 + 1e-6 * k as f64, yaw, 1.5e-4);
            (
                components(&loads(&s.model, &pose)),
                components(&loads(&s.table, &pose)),
                components(&loads(&s.band, &pose)),
            )
        };
        let mut last = at(0);
        for k in 1..=steps {
            let now = at(k);
            for i in 0..5 {
                let step = (now.0[i] - last.0[i]).abs();
                let allowed = (now.1[i] - last.1[i])
                    .abs()
                    .max((now.2[i] - last.2[i]).abs())
                    + dw * (now.2[i] - now.1[i])
                        .abs()
                        .max((last.2[i] - last.1[i]).abs());
                worst = worst.max(step / allowed.max(1e-9));
                assert!(
                    step <= allowed * (1.0 + 1e-9) + 1e-6,
                    "yaw {yaw} y {:.0} um, component {i}: step {step} N, allowed {allowed} N",
                    (start - 1e-4) * 1e6 + k as f64
                );
            }
            last = now;
        }
    }
    println!("largest step through the hand-over: {worst:.3} of the allowed");
}

/// Pushed into the flange at a fixed height and roll (the table's pose at 6.19 mm lowered
/// 150 um, to 6.40 mm in 1 um steps, yaw 0 and 8.5 mrad), the flanging wheel's Y from the model
/// (normal and creep forces, as the step loop gets them) never falls, and never rises in a step
/// by more than the contact allows: Y changes at most as `(1 + mu)` times the normal force,
/// whose slope along y is at most `1.5 N / delta0` (Hertz; a conformal band's is less), doubled
/// for margin. The table's points over the same push rise 39-120 times faster, then fall by MN
/// (contact_loaded_pose.rs, contact_band_forces.rs).
#[test]
fn pushed_into_the_flange_the_model_has_neither_wall_nor_fall() {
    let s = setup();
    let mu = s.settings.material.friction;
    for yaw in [0.0, 0.0085] {
        let start = lowered(0.00619, yaw, 1.5e-4);
        let at = |k: usize| {
            let pose = WheelsetPose {
                y: 0.00619 + 1e-6 * k as f64,
                ..start
            };
            let f = s.model.evaluate(&pose, &rolling(), 0.0, f64::NAN).unwrap();
            let w = &f.wheels[0];
            let points = &w.points[..w.count];
            let n: f64 = points.iter().map(|p| p.normal_force).sum();
            let deepest = points.iter().map(|p| p.approach).fold(0.0, f64::max);
            (w.lateral, n, deepest)
        };
        let mut last = at(0);
        let first = last;
        let (mut worst_rise, mut worst_fall) = (0.0f64, 0.0f64);
        for k in 1..=210 {
            let now = at(k);
            let step = now.0 - last.0;
            let bound = (1.0 + mu) * 3.0 * last.1 / last.2 * 1e-6;
            worst_fall = worst_fall.max(-step / last.0.abs().max(1.0));
            worst_rise = worst_rise.max(step / bound);
            last = now;
        }
        println!(
            "yaw {:.1} mrad: Y {:.1} -> {:.1} kN; largest fall {:.2e} of Y, largest rise {:.3} of the bound",
            yaw * 1e3,
            first.0 / 1e3,
            last.0 / 1e3,
            worst_fall,
            worst_rise
        );
        assert!(worst_fall < 1e-9, "yaw {yaw}: a fall of {worst_fall} of Y");
        assert!(
            worst_rise < 1.0,
            "yaw {yaw}: a rise of {worst_rise} times the bound"
        );
    }
}

/// The strips of the data (`[contact.band.strips]`: 0.25 mm wide, 2 lead steps) against strips
/// 0.05 mm wide with the lead converged (6 steps), on the flanging wheel in the band (|y| 6.0-6.6 mm, yaw 0 and +-10 mrad, 100 and 200
/// um below the rigid pose): Y and Q within 2 % of the wheel's resultant |(Y, Q)|, below the
/// model's own error there (Kik-Piotrowski +4..+14 % against the half-space solution in the
/// band, contact_halfspace.rs). The width sets the cost (each strip in overlap is evaluated);
/// the figures say what another would cost in accuracy. Measured: 0.1 mm 0.20 %, 0.25 mm
/// 0.88 %, 0.5 mm 4.1 %, 1 mm 14 % (the narrow flange patches of a light flange contact, a
/// few strips wide at 0.5 mm, converge slowest; there Y alone is off by up to 3 % of
/// itself at 0.25 mm). The lead's third step changes none of these figures beyond 0.02 %.
#[test]
fn the_strip_width_of_the_data_is_converged() {
    let s = setup();
    let dir = common::crate_dir();
    let with_width = |width: f64, lead_iterations: usize| {
        let mut t = s.settings.clone();
        t.band.strips.width = width;
        t.band.strips.lead_iterations = lead_iterations;
        WheelsetContactModel::new(&t, &dir).unwrap()
    };
    // the reference's lead converged (6 steps: 1.6e-11 m of gap, contact_strips.rs)
    let fine = with_width(5e-5, 6);
    let widths = [1e-4, 2.5e-4, 5e-4, 1e-3];
    let lead = s.settings.band.strips.lead_iterations;
    let coarse: Vec<WheelsetContactModel> = widths.iter().map(|&w| with_width(w, lead)).collect();
    let mut worst = [0.0f64; 4];
    let mut worst_data = 0.0f64;
    for yaw in [-0.01, 0.0, 0.01] {
        for depth in [1e-4, 2e-4] {
            for k in 0..=12 {
                let y = 0.006 + 5e-5 * k as f64;
                let pose = lowered(y, yaw, depth);
                let reference = loads(&fine, &pose).wheels[0];
                let error = |m: &WheelsetContactModel| {
                    let w = loads(m, &pose).wheels[0];
                    ((w.lateral - reference.lateral).abs())
                        .max((w.vertical - reference.vertical).abs())
                        / reference.lateral.hypot(reference.vertical)
                };
                for (e, m) in worst.iter_mut().zip(&coarse) {
                    *e = e.max(error(m));
                }
                worst_data = worst_data.max(error(&s.model));
            }
        }
    }
    for (w, e) in widths.iter().zip(worst) {
        println!(
            "strips {:.2} mm: Y and Q within {:.3} % of |(Y, Q)| of the 0.05 mm strips",
            w * 1e3,
            e * 100.0
        );
    }
    println!(
        "the data's {:.2} mm: within {:.3} %",
        s.settings.band.strips.width * 1e3,
        worst_data * 100.0
    );
    assert!(worst_data < 0.02, "{worst_data}");
}

/// The step loop's evaluation in a reused scratch (`evaluate_loads_in`) equals
/// `evaluate_loads` (buffers on the stack) bit for bit, on the table's points, in the hand-over
/// and on the band's strips, the scratch carrying the previous pose's strips into each call.
#[test]
fn the_scratch_gives_the_stack_buffers_results() {
    let s = setup();
    let mut scratch = BandScratch::new();
    let mut in_band = 0;
    for k in 0..400 {
        let (pose, motion) =
            common::varied_wheelset_case_between(s.model.table(), k, 400, 0.0, 0.007);
        let a = s
            .model
            .evaluate_loads(&pose, &motion, 0.0, f64::NAN)
            .unwrap();
        let b = s
            .model
            .evaluate_loads_in(&pose, &motion, 0.0, f64::NAN, &mut scratch)
            .unwrap();
        assert_eq!(a, b, "pose {pose:?}");
        if pose.y.abs() > s.settings.band.handover_start {
            in_band += 1;
        }
    }
    assert!(in_band > 40, "{in_band}");
}

/// Bad `[contact.band]` settings are refused naming the key.
#[test]
fn bad_band_settings_are_named() {
    let s = setup();
    let dir = common::crate_dir();
    let refused = |change: &dyn Fn(&mut ContactSettings), key: &str| {
        let mut t = s.settings.clone();
        change(&mut t);
        let e = WheelsetContactModel::new(&t, &dir)
            .err()
            .unwrap_or_else(|| panic!("{key}: accepted"))
            .to_string();
        assert!(e.contains(key), "{key}: {e}");
    };
    refused(&|t| t.band.handover_start = -1e-3, "band.handover_start");
    refused(
        &|t| t.band.handover_end = t.band.handover_start,
        "band.handover_end",
    );
    refused(
        &|t| t.band.virtual_penetration = 0.0,
        "band.virtual_penetration",
    );
    refused(
        &|t| t.band.virtual_penetration = f64::NAN,
        "band.virtual_penetration",
    );
    refused(&|t| t.band.strips.width = 0.0, "strips.width");
    refused(
        &|t| t.band.strips.lead_iterations = 0,
        "strips.lead_iterations",
    );
}

/// A band patch's normal force is the sum of its strips' forces along their own normals: over
/// the wheel, `N sin(delta)` and `N cos(delta)` of the model's points (rolling, no motion across
/// the rails, so no damping) equal `sum F_j sin(delta_j)` and `sum F_j cos(delta_j)` of the same
/// strips solved directly (their Kik-Piotrowski shares), to 1e-9 of the wheel's force. A patch
/// taken along the rail normal at its centroid instead is off by the spread of its contact
/// angle (the flange patches of 6.2-6.6 mm run over tens of degrees).
#[test]
fn a_band_patch_carries_its_strips_forces_along_their_normals() {
    let s = setup();
    let StripParts {
        geometry,
        strips,
        kp,
        ..
    } = strip_parts();
    let mut worst = 0.0f64;
    for yaw in [-0.01, 0.0, 0.01] {
        for k in 0..=8 {
            let y = 0.006 + 1e-4 * k as f64 * 0.75;
            let pose = lowered(y, yaw, 1.5e-4);
            let out =
                common::overlap_strips(&strips, &geometry, s.band.table(), Side::Left, &pose, 800);
            let columns = common::StripColumns::new(&out);
            let mut share = vec![0.0; out.len()];
            kp.solve(&columns.strips(), &mut share).unwrap();
            let (mut lat, mut ver) = (0.0, 0.0);
            for (q, f) in out.iter().zip(&share) {
                lat += f * q.rail_normal[0];
                ver += f * q.rail_normal[1];
            }
            let d = s.band.evaluate(&pose, &rolling(), 0.0, f64::NAN).unwrap();
            let wheel = &d.wheels[0];
            let (mut mlat, mut mver) = (0.0, 0.0);
            for p in &wheel.points[..wheel.count] {
                mlat += p.normal_force * p.contact_angle.sin();
                mver += p.normal_force * p.contact_angle.cos();
            }
            let scale = lat.hypot(ver);
            let e = (mlat - lat).abs().max((mver - ver).abs()) / scale;
            worst = worst.max(e);
            assert!(
                e < 1e-9,
                "y {y} yaw {yaw}: model ({mlat}, {mver}) strips ({lat}, {ver})"
            );
        }
    }
    println!("largest difference {worst:e} of the wheel's force");
}

/// Where the flanging wheel's overlap has two humps (tread and flange root) joined by a saddle
/// that still overlaps, the band takes the region as one Kik-Piotrowski patch (one δ, the
/// root's), which leaves the shallower tread hump unloaded. Splitting the region at the saddle
/// into two independent patches would load the tread hump with its own δ. The half-space
/// reference (`contact::halfspace`, the elastic interaction of the whole overlap) decides: the
/// root's pressure depresses the tread hump too, which carries 0-9 % of the force there.
/// Measured (4 poses found by scanning |y| 5.9-7.5 mm, yaw ±20 mrad, 50-250 µm below the
/// rigid pose: 10 of 990 poses have such a saddle): the model's total within -2.0..+4.4 % of
/// the reference, two patches +14..+30 %. Asserted: within 8 % (Kik-Piotrowski's own bias in
/// the band, +4..+14 % against the reference in contact_halfspace.rs, 8 % at the band's
/// narrow root patches), and the split at least twice as far off.
#[test]
fn a_saddle_that_still_overlaps_keeps_one_patch_as_the_half_space_does() {
    let s = setup();
    let StripParts {
        geometry,
        strips,
        modulus,
        kp,
    } = strip_parts();
    for (y, yaw, depth) in [
        (6.05e-3, 0.02, 2.5e-4),
        (6.1e-3, 0.02, 1.5e-4),
        (6.1e-3, -0.02, 2.5e-4),
        (6.2e-3, 0.01, 5e-5),
    ] {
        let pose = lowered(y, yaw, depth);
        let out =
            common::overlap_strips(&strips, &geometry, s.band.table(), Side::Left, &pose, 800);
        let columns = common::StripColumns::new(&out);
        let o = &columns.overlap;
        // the deepest saddle: a local minimum of the overlap inside one region
        let saddle = (1..o.len() - 1)
            .filter(|&j| {
                o[j] < o[j - 1] && o[j] <= o[j + 1] && out[j].index == out[j - 1].index + 1
            })
            .min_by(|&a, &b| o[a].total_cmp(&o[b]))
            .unwrap_or_else(|| panic!("y {y} yaw {yaw}: no saddle (the scan's pose moved)"));
        let hump = |r: std::ops::Range<usize>| o[r].iter().cloned().fold(0.0, f64::max);
        let (tread, root) = (hump(0..saddle), hump(saddle..o.len()));
        assert!(
            o[saddle] > 0.0 && o[saddle] < 0.8 * tread.min(root),
            "y {y} yaw {yaw}: saddle {} um, humps {} and {} um",
            o[saddle] * 1e6,
            tread * 1e6,
            root * 1e6
        );
        let part = |r| kp_patches(&kp, &columns.part(r)).normal_force();
        let split = part(0..saddle) + part(saddle..o.len());
        let reference = half_space(modulus, &columns, 5e-5, 1e-9);
        let model = left_normal_force(&s.band, &pose);
        let (e_model, e_split) = (
            model / reference.normal_force - 1.0,
            split / reference.normal_force - 1.0,
        );
        println!(
            "y {:.2} mm yaw {yaw} {:.0} um: humps {:.1} / {:.1} um, saddle {:.1} um; \
             reference {:.1} kN, model {:+.1} %, two patches {:+.1} %",
            y * 1e3,
            depth * 1e6,
            tread * 1e6,
            root * 1e6,
            o[saddle] * 1e6,
            reference.normal_force / 1e3,
            100.0 * e_model,
            100.0 * e_split
        );
        assert!(e_model.abs() < 0.08, "y {y} yaw {yaw}: model {e_model}");
        assert!(
            e_split.abs() > 2.0 * e_model.abs(),
            "y {y} yaw {yaw}: split {e_split}"
        );
    }
}

/// What the flanging wheel's normal forces lean on the rail: at a fixed vertical load (the
/// normal forces' vertical sum Q_n = 170 kN, the loaded wheel's, the depth found by secant)
/// the ratio Y_n / Q_n of their lateral and vertical sums, the model's against the half-space
/// reference on the same strips (`contact::halfspace`: the overlap's elastic interaction,
/// independent of both normal-contact models). At a fixed load the vehicle's dynamics sets, so
/// this is what the contact adds to Y/Q. Poses from the tread's two-point zone (4.6-5.4 mm,
/// where the root's point is born and the tread's dies) to the root (6.0 mm), yaw 0 and 10
/// mrad. Measured with the table's points there: Y_n/Q_n +27 % at 5.2 mm and +13 % at 5.4 mm
/// (its tread point unloads 0.2 mm early: one Hertz point on the root carries the wheel);
/// with the strips -6..+6 %. Asserted: within 10 % (Kik-Piotrowski's own bias on these
/// patches, +4..+14 % of N against the reference at a fixed approach, contact_halfspace.rs).
/// The reference is solved on the seeded regions' strips, as the model: a region the seeds
/// missed would be missed by both, which the scan of every strip in contact_strips.rs rules
/// out over this zone (|y| 4.2-5.8 mm, yaw 0 to 13.7 mrad, 50 and 150 um below the rigid pose).
#[test]
fn at_a_fixed_load_the_normal_forces_lean_as_the_half_space_says() {
    let s = setup();
    let c = &s.settings;
    let StripParts {
        geometry,
        strips,
        modulus,
        ..
    } = strip_parts();
    let load = 170e3;
    let (start, end) = (c.band.handover_start, c.band.handover_end);
    let mut worst = 0.0f64;
    for yaw in [0.0, 0.01] {
        for y in [4.6e-3, 5.0e-3, 5.2e-3, 5.4e-3, 6.0e-3] {
            if (start..=end).contains(&y) {
                continue; // the blend: its details are two evaluations'
            }
            // (Y_n, Q_n) of the left (flanging) wheel's normal forces at a depth below the
            // rigid pose
            let model = |depth: f64| {
                let d = s
                    .model
                    .evaluate(&lowered(y, yaw, depth), &rolling(), 0.0, f64::NAN)
                    .unwrap();
                let wheel = &d.wheels[0];
                wheel.points[..wheel.count]
                    .iter()
                    .fold((0.0, 0.0), |(l, v), p| {
                        let (sd, cd) = p.contact_angle.sin_cos();
                        (l + p.normal_force * sd, v + p.normal_force * cd)
                    })
            };
            let reference = |depth: f64| {
                let pose = lowered(y, yaw, depth);
                let out = common::overlap_strips(
                    &strips,
                    &geometry,
                    s.model.table(),
                    Side::Left,
                    &pose,
                    800,
                );
                let columns = common::StripColumns::new(&out);
                let h = half_space(modulus, &columns, 1e-4, 1e-8);
                out.iter().zip(h.line_load.iter().zip(&columns.width)).fold(
                    (0.0, 0.0),
                    |(l, v), (q, (f, w))| {
                        let [sd, cd] = q.rail_normal;
                        (l + f * w * sd, v + f * w * cd)
                    },
                )
            };
            // secant on the depth for Q_n = load; Y_n/Q_n at the last depth
            let lean_at_load = |f: &dyn Fn(f64) -> (f64, f64)| {
                let (mut d0, mut d1) = (1.2e-4, 1.6e-4);
                let (mut q0, mut q1) = (f(d0).1, f(d1).1);
                for _ in 0..6 {
                    if (q1 - load).abs() < 1e-3 * load {
                        break;
                    }
                    let d2 = d1 + (load - q1) * (d1 - d0) / (q1 - q0);
                    (d0, q0) = (d1, q1);
                    d1 = d2.clamp(2e-5, 4e-4);
                    q1 = f(d1).1;
                }
                let (l, v) = f(d1);
                assert!((v / load - 1.0).abs() < 0.01, "y {y} yaw {yaw}: Q_n {v} N");
                l / v
            };
            let (m, h) = (lean_at_load(&model), lean_at_load(&reference));
            let e = m / h - 1.0;
            worst = worst.max(e.abs());
            println!(
                "y {:.1} mm yaw {:.0} mrad: Y_n/Q_n model {m:.3}, half-space {h:.3} ({:+.1} %)",
                y * 1e3,
                yaw * 1e3,
                100.0 * e
            );
            assert!(e.abs() < 0.10, "y {y} yaw {yaw}: model {m}, half-space {h}");
        }
    }
    println!("largest difference {:.1} %", 100.0 * worst);
}

/// Where one overlap region's tread and root humps swap which is the higher (|y| 4.80-4.95 mm
/// on S1002/UIC60, yaw 0 and 10 mrad, along the loaded path 50 and 150 um below the rigid pose)
/// no 1 um step changes the flanging wheel's normal force by more than 2 % (as below). Failed
/// before the hump blend of `KikPiotrowski` (56.4 % at 4.849 mm: the condition moved 10 mm
/// along the profile at once).
#[test]
fn where_two_humps_swap_the_strips_normal_force_is_continuous() {
    let s = setup();
    let mut worst = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for yaw in [0.0, 0.01] {
        for depth in [5e-5, 1.5e-4] {
            let (rel, k) = largest_relative_step(150, |k| {
                left_normal_force(&s.model, &lowered(4.8e-3 + 1e-6 * k as f64, yaw, depth))
            });
            if rel > worst.0 {
                worst = (rel, 4.8 + 1e-3 * k as f64, yaw, depth);
            }
        }
    }
    println!(
        "largest 1 um step of N: {:.2} % at {:.3} mm (yaw {}, {:.0} um)",
        100.0 * worst.0,
        worst.1,
        worst.2,
        worst.3 * 1e6
    );
    assert!(worst.0 < 0.02, "{worst:?}");
}

/// Through the tread's two-point zone on the strips (|y| 4.6-5.2 mm, yaw 0, along the loaded
/// path 50 and 150 um below the rigid pose, and at the fixed height and roll of the 4.86 mm
/// pose lowered 150 um) no 1 um step changes the flanging wheel's normal force by more than
/// 2 % (the contact's own stiffness: N ~ delta^1.5 moves by 1.5 dy tan(delta_c) / delta0 per
/// step, under 0.5 % here at contact angles below 30 deg and delta0 >= 50 um; 2 % leaves room).
/// Failed (45 % at 4.972 mm, 50 um: 22.0 -> 31.9 kN) before `KikPiotrowski` blended
/// neighbouring regions: where the saddle between the tread and root humps crosses zero and
/// one region splits into two, the two were solved independently at once; now they are solved
/// as one where they touch, blended to alone over a gap of `REGION_BLEND` times the narrower
/// one's width (1.15 % at 4.955 mm). The hump swap inside one region, which jumped 56 %
/// here, is mended too (the test above).
#[test]
fn through_the_two_point_zone_the_strips_normal_force_is_continuous() {
    let s = setup();
    let fixed = lowered(4.86e-3, 0.0, 1.5e-4);
    let mut worst = (0.0f64, 0.0f64, "");
    for (label, depth) in [
        ("loaded path 50 um", Some(5e-5)),
        ("loaded path 150 um", Some(1.5e-4)),
        ("fixed z, roll", None),
    ] {
        let normal = |k: usize| {
            let y = 4.6e-3 + 1e-6 * k as f64;
            let pose = match depth {
                Some(d) => lowered(y, 0.0, d),
                None => WheelsetPose { y, ..fixed },
            };
            left_normal_force(&s.model, &pose)
        };
        let (rel, k) = largest_relative_step(600, normal);
        if rel > worst.0 {
            worst = (rel, 4.6 + 1e-3 * k as f64, label);
        }
    }
    println!(
        "largest 1 um step of N: {:.2} % at {:.3} mm ({})",
        100.0 * worst.0,
        worst.1,
        worst.2
    );
    assert!(worst.0 < 0.02, "{worst:?}");
}

/// Where the saddle between the tread and root humps dips just below zero (|y| 4.975-5.090 mm,
/// yaw 0, 50 um below the rigid pose: one region splits in two and they rejoin), the band's
/// normal force against the half-space reference on the same strips (`contact::halfspace`),
/// beside the two solutions `KikPiotrowski` blends there: the two regions solved as one
/// (the gap strips lifted to a hair above zero) and each solved alone (its strips with its
/// edge strips, as it was before the blend). Measured: the reference falls smoothly 28.8 ->
/// 19.6 kN; solved as one -20.1..+1.8 %, alone up to +21.1 % at once at the split (the jump the
/// continuity test above caught), the model -18.1..+7.1 %, its mean |difference| over the 36
/// poses 6.5 % against alone's 10.8 %. Asserted: the model's mean |difference| at most 0.75 of
/// alone's, and none beyond 20 % (Kik-Piotrowski's own bias in this zone: -16.2 % on the one
/// region just before the split, +27 % at 100 um).
#[test]
fn just_past_a_region_split_the_strips_follow_the_half_space() {
    let s = setup();
    let StripParts {
        geometry,
        strips,
        modulus,
        kp,
    } = strip_parts();
    let solve_kp = |c: &common::StripColumns| {
        let p = kp_patches(&kp, c);
        (p.normal_force(), p.len())
    };
    let (mut sum_model, mut sum_alone, mut worst, mut splits) = (0.0, 0.0, 0.0f64, 0);
    for k in 0..36 {
        let y = 4.95e-3 + 5e-6 * k as f64;
        let pose = lowered(y, 0.0, 5e-5);
        let out =
            common::overlap_strips(&strips, &geometry, s.band.table(), Side::Left, &pose, 800);
        let columns = common::StripColumns::new(&out);
        let o = &columns.overlap;
        let (model, regions) = solve_kp(&columns);
        let mut one = columns.part(0..o.len());
        let first = o.iter().position(|&v| v > 0.0).unwrap();
        let last = o.iter().rposition(|&v| v > 0.0).unwrap();
        for v in &mut one.overlap[first..=last] {
            *v = v.max(1e-15);
        }
        let (as_one, _) = solve_kp(&one);
        let mut alone = 0.0;
        let mut j = 0;
        while j < o.len() {
            if o[j] <= 0.0 {
                j += 1;
                continue;
            }
            let a = j.saturating_sub(1);
            while j < o.len() && o[j] > 0.0 {
                j += 1;
            }
            alone += solve_kp(&columns.part(a..(j + 1).min(o.len()))).0;
        }
        let reference = half_space(modulus, &columns, 1e-4, 1e-8).normal_force;
        let e = |f: f64| f / reference - 1.0;
        println!(
            "y {:.3} mm, {regions} regions: reference {:.1} kN, model {:+.1} %, as one {:+.1} %, \
             alone {:+.1} %",
            y * 1e3,
            reference / 1e3,
            100.0 * e(model),
            100.0 * e(as_one),
            100.0 * e(alone)
        );
        splits += usize::from(regions == 2);
        sum_model += e(model).abs();
        sum_alone += e(alone).abs();
        worst = worst.max(e(model).abs());
    }
    println!(
        "{splits} poses split; mean |difference| model {:.1} %, alone {:.1} %; largest {:.1} %",
        100.0 * sum_model / 36.0,
        100.0 * sum_alone / 36.0,
        100.0 * worst
    );
    assert!(splits >= 10, "the window no longer splits: {splits} poses");
    assert!(sum_model <= 0.75 * sum_alone, "{sum_model} vs {sum_alone}");
    assert!(worst < 0.20, "{worst}");
}
