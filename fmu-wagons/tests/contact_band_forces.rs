//! The distributed normal contact at the wheelset's own pose: Kik & Piotrowski's model
//! (`contact::kik_piotrowski`) on the strip gaps (`WheelStrips`), against the contact table's
//! Hertz per linearised point (the wheelset model of today) on the wagon's S1002 / UIC60
//! wheelset. Pushed into the flange at a fixed pose, where the table's push rises 39-120 times
//! too fast and then falls by MN, the strips' push must have neither wall nor fall (asserted).
//! On the tread the two differ by 4-74 %; neither is a reference for the other there, the
//! half-space solution of the same gap is (`contact_halfspace.rs` compares all three).

mod common;

use std::sync::OnceLock;

use fmu_wagons::contact::geometry::{Side, StripSettings, WheelStrips, WheelsetGeometry};
use fmu_wagons::contact::hertz::ContactModulus;
use fmu_wagons::contact::kik_piotrowski::{KikPiotrowski, PAPER_VIRTUAL_PENETRATION};
use fmu_wagons::contact::wheelset::{WheelsetContactModel, WheelsetPose};

struct Setup {
    model: WheelsetContactModel,
    geometry: WheelsetGeometry,
    strips: WheelStrips,
    kp: KikPiotrowski,
}

const STRIPS: StripSettings = StripSettings {
    width: 1.0e-4,
    lead_iterations: 3,
    rail_step: 1.0e-5,
};

/// The wagon's wheelset (tests/data/contact.toml) with the table of the loaded-pose measurement
/// (dy = 0.1 mm, y_max 8 mm, yaw +-20 mrad in 5 nodes 10 mrad apart).
fn setup() -> &'static Setup {
    static SETUP: OnceLock<Setup> = OnceLock::new();
    SETUP.get_or_init(|| {
        let (s, w, r) = common::wagon_loaded_pose_settings();
        let model = WheelsetContactModel::new(&common::table_only(s.clone()), &common::crate_dir())
            .unwrap();
        let geometry = WheelsetGeometry::new(&w, &r, s.track, s.search).unwrap();
        let strips = WheelStrips::new(&geometry, STRIPS).unwrap();
        let modulus =
            ContactModulus::identical(s.material.young_modulus, s.material.poisson_ratio).unwrap();
        let kp = KikPiotrowski::new(modulus, PAPER_VIRTUAL_PENETRATION).unwrap();
        Setup {
            model,
            geometry,
            strips,
            kp,
        }
    })
}

/// One wheel's normal forces: sum N sin(delta) (toward the track centre: the flanging push),
/// sum N cos(delta), sum N, patches (delta: the track-frame contact angle).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct WheelSum {
    lateral: f64,
    vertical: f64,
    total: f64,
    patches: usize,
    /// the deepest strip overlap (m)
    deepest: f64,
}

/// The table model's normal forces of the `side` wheel.
fn table_sum(side: Side, p: WheelsetPose) -> WheelSum {
    let w = common::table_wheel(&setup().model, side, &p);
    let mut sum = WheelSum::default();
    for q in &w.points[..w.count] {
        if q.normal_force > 0.0 {
            sum.lateral += q.normal_force * q.contact_angle.sin();
            sum.vertical += q.normal_force * q.contact_angle.cos();
            sum.total += q.normal_force;
            sum.patches += 1;
        }
    }
    sum
}

/// Kik-Piotrowski on the strips of the `side` wheel at the pose, seeded by the table's points.
fn strip_sum(side: Side, p: WheelsetPose) -> WheelSum {
    let s = setup();
    let out = common::overlap_strips(&s.strips, &s.geometry, s.model.table(), side, &p, 800);
    let columns = common::StripColumns::new(&out);
    let mut share = vec![0.0; out.len()];
    let patches = s.kp.solve(&columns.strips(), &mut share).unwrap();
    let mut sum = WheelSum {
        patches: patches.len(),
        deepest: columns.overlap.iter().copied().fold(0.0, f64::max),
        ..Default::default()
    };
    for (q, f) in out.iter().zip(&share) {
        sum.lateral += f * q.rail_normal[0];
        sum.vertical += f * q.rail_normal[1];
        sum.total += f;
    }
    sum
}

fn lowered(y: f64, yaw: f64, depth: f64) -> WheelsetPose {
    common::lowered(setup().model.table(), y, yaw, depth)
}

/// Pushed into the flange at a fixed height and roll (the table's pose at 6.19 mm lowered 150
/// um, to 6.40 mm in 1 um steps, yaw 0 and 8.5 mrad), the flanging wheel's push S = sum N
/// sin(delta): no fall (it never drops, to 1e-9 of itself) and no wall (it
/// never rises in a 1 um step by more than a contact's stiffness allows: dS/dy = sin^2(delta)
/// dN/d(delta) with dN/d(delta) = 1.5 N / delta for Hertz, steeper than a conformal band's; the
/// bound 3 N / delta0 um per um, delta0 the deepest overlap, leaves a factor 2).
#[test]
fn pushed_into_the_flange_the_strips_have_neither_wall_nor_fall() {
    for yaw in [0.0, 0.0085] {
        let start = lowered(0.00619, yaw, 1.5e-4);
        let mut last = strip_sum(Side::Left, start);
        let (mut worst_rise, mut worst_fall) = (0.0f64, 0.0f64);
        for k in 1..=210 {
            let pose = WheelsetPose {
                y: 0.00619 + 1e-6 * k as f64,
                ..start
            };
            let now = strip_sum(Side::Left, pose);
            let step = now.lateral - last.lateral;
            if k % 20 == 1 || k == 210 {
                let t = table_sum(Side::Left, pose);
                println!(
                    "yaw {:.1} mrad y {:.3} mm: strips S {:.1} kN C {:.1} kN ({} patches); table S {:.1} kN C {:.1} kN",
                    yaw * 1e3,
                    pose.y * 1e3,
                    now.lateral / 1e3,
                    now.vertical / 1e3,
                    now.patches,
                    t.lateral / 1e3,
                    t.vertical / 1e3
                );
            }
            worst_fall = worst_fall.max(-step / last.lateral.max(1.0));
            // bound from the previous state: 3 N / delta0 per unit y, over 1e-6
            worst_rise = worst_rise.max(step / (3.0 * last.total / last.deepest * 1e-6));
            last = now;
        }
        println!(
            "yaw {yaw}: largest fall {:.3} % of S per step; largest rise {:.3} of the bound",
            worst_fall * 100.0,
            worst_rise
        );
        assert!(worst_fall < 1e-9, "yaw {yaw}: a fall of {worst_fall} of S");
        assert!(
            worst_rise < 1.0,
            "yaw {yaw}: a rise of {worst_rise} times the bound"
        );
    }
}
