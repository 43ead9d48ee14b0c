//! The normal approach of each contact point at the wheelset's own pose (height and roll
//! differing from the rigid contact pose the geometry solves): issue 9, item 2.

mod common;

use fmu_wagons::contact::geometry::{SearchSettings, Side};

#[test]
fn approach_is_zero_at_the_rigid_pose_and_follows_the_normal_for_height_and_roll() {
    let g = common::manchester(SearchSettings::default());
    // tread (y = 2 mm) and flange contact (y = 7.5 mm, delta ~ 57 deg on the left wheel), with
    // and without yaw
    for (y, yaw) in [
        (0.002, 0.0),
        (0.0075, 0.0),
        (0.0075, 0.01),
        (-0.0075, -0.01),
    ] {
        let c = g.solve(y, yaw, 0.0).unwrap();
        for side in [Side::Left, Side::Right] {
            let sigma = side.sigma();
            for p in c.wheel(side).points() {
                let (sd, cd) = p.contact_angle.sin_cos();
                // rigid pose: the touching point has zero approach, a second point its gap
                // projected on the normal (negative approach)
                let a0 = c.normal_approach(side, p, c.z, c.roll);
                assert!(
                    (a0 + p.gap * cd).abs() < 1e-15,
                    "y {y} {side:?}: rigid approach {a0}, gap {}",
                    p.gap
                );
                // vertical displacement dz: dz cos(delta) (exact: a translation)
                let dz = -80e-6;
                let a = c.normal_approach(side, p, c.z + dz, c.roll);
                assert!(
                    (a - a0 + dz * cd).abs() < 1e-15,
                    "y {y} {side:?}: {a} vs {}",
                    -dz * cd
                );
                // roll d phi: the lever rule, -d phi (rho_y cos(delta) + sigma rho_z sin(delta))
                // at yaw 0 (rho from the wheelset centre); with yaw the lateral lever is the
                // distance along the yawed axle. Small-angle: the rotation's second-order term is
                // below d phi^2 |rho| = 3.5e-8 m at |rho| = 0.87 m.
                let dphi = 2e-4;
                let a = c.normal_approach(side, p, c.z, c.roll + dphi);
                let (sp, cp) = yaw.sin_cos();
                let rho_y = -sp * p.x + cp * (p.y - c.y);
                let rho_z = p.z - c.z;
                let lever = -dphi * (rho_y * cd + sigma * rho_z * sd);
                assert!(
                    (a - a0 - lever).abs() < 4e-8,
                    "y {y} {side:?}: roll approach {} vs lever rule {lever}",
                    a - a0
                );
            }
        }
    }
}

#[test]
fn approach_in_flange_contact_is_the_vertical_overlap_times_cos_delta() {
    // Independent check against the profiles themselves: roll the wheelset into the left rail
    // and read the largest vertical overlap of the left wheel from the sampled gap function.
    // For a small rigid displacement the vertical overlap is the normal approach / cos(delta),
    // 2.6 times it at delta = 67 deg (the vertical gap overstates the approach).
    // gap sampled every 0.02 mm: the sampled minimum misses the true one by kappa h^2 / 8 with
    // the gap's curvature along s (~800 1/m on the flange), 0.04 um
    let g = common::manchester(SearchSettings {
        wheel_step: 2e-5,
        ..SearchSettings::default()
    });
    let c = g.solve(0.0075, 0.0, 0.0).unwrap();
    let p = c.left.primary();
    assert!(p.contact_angle > 0.9, "{p:?}");
    // (the flange's normal line passes within 2 cm of the wheelset centre, so a roll alone
    // barely changes its approach: roll and height together)
    for (dz, dphi) in [(-60e-6, 0.0), (-40e-6, 1e-4), (-40e-6, -1e-4)] {
        let approach = c.normal_approach(Side::Left, p, c.z + dz, c.roll + dphi);
        let overlap = -g
            .gap_function(Side::Left, c.y, c.yaw, c.roll + dphi, c.z + dz)
            .iter()
            .filter(|(s, _)| (s - p.s_wheel).abs() < 3e-3)
            .map(|&(_, gap)| gap)
            .fold(f64::INFINITY, f64::min);
        let expected = overlap * p.contact_angle.cos();
        // the surfaces' curvature over the roll's lateral displacement of the point (first-order
        // rule): about kappa d^2 ~ 1 um, 3 % of ~30-60 um
        assert!(
            (approach / expected - 1.0).abs() < 0.03,
            "dz {dz} dphi {dphi}: approach {approach} vs overlap cos(delta) {expected} (vertical overlap {overlap})"
        );
        assert!(approach > 15e-6);
    }
}
