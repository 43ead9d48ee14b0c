//! `ContactTable::lookup`, `WheelStrips::overlap_regions` and the step loop's
//! `WheelsetContactModel::evaluate_loads` (table points, the flange band's strips with
//! Kik-Piotrowski, the hand-over) allocate nothing (the step loop never allocates): counted with
//! a global allocator wrapper in this test binary (one test, so nothing runs beside it).

mod common;

use fmu_wagons::contact::geometry::*;

#[global_allocator]
static GLOBAL: common::CountingAllocator = common::CountingAllocator;

#[test]
fn lookup_does_not_allocate() {
    let g = common::manchester(SearchSettings::default());
    let settings = TableSettings {
        y_max: 0.008,
        dy: 0.0005,
        yaw_max: 0.01,
        yaw_nodes: 3,
        jump: 0.002,
    };
    let table = ContactTable::build(&g, settings).unwrap();
    let before = common::allocations();
    let mut sum = 0.0;
    for k in 0..2000 {
        let y = -0.009 + 0.018 * (k as f64 / 2000.0);
        let yaw = -0.012 + 0.024 * ((k * 7 % 2000) as f64 / 2000.0);
        // beyond the +-8 mm of the table: an error, which allocates nothing either
        match table.lookup(y, yaw) {
            Ok(c) => sum += c.roll + c.left.main().contact_angle + c.right.primary().rolling_radius,
            Err(_) => sum += 1.0,
        }
    }
    let after = common::allocations();
    assert!(sum.is_finite());
    assert_eq!(
        after - before,
        0,
        "lookups allocated {} times",
        after - before
    );

    // the strip gaps at loaded poses (seeds from the table, a buffer too short on the way)
    let strips = WheelStrips::new(
        &g,
        StripSettings {
            width: 2e-4,
            lead_iterations: 3,
            rail_step: 1e-5,
        },
    )
    .unwrap();
    let mut out = [StripAtPose::default(); 400];
    let before = common::allocations();
    let mut found = 0;
    for k in 0..200 {
        let y = -0.0065 + 0.013 * (k as f64 / 200.0);
        let yaw = -0.008 + 0.016 * ((k * 7 % 200) as f64 / 200.0);
        let c = table.lookup(y, yaw).unwrap();
        for side in [Side::Left, Side::Right] {
            let w = c.wheel(side);
            let seeds = [w.points[0].s_wheel, w.points[w.count - 1].s_wheel];
            let z = c.z - 1e-4;
            match strips.overlap_regions(&g, side, y, yaw, z, c.roll, &seeds, &mut out) {
                Ok(n) => found += n,
                Err(_) => found += 1,
            }
            if strips
                .overlap_regions(&g, side, y, yaw, z, c.roll, &seeds, &mut out[..2])
                .is_err()
            {
                found += 1;
            }
        }
    }
    let after = common::allocations();
    assert!(found > 4000, "{found} strips");
    assert_eq!(
        after - before,
        0,
        "overlap_regions allocated {} times",
        after - before
    );

    // the wheelset evaluation the step loop calls, across the table's points, the hand-over and
    // the band's strips (y to +-7 mm)
    let (mut settings, _, _) = common::wagon_loaded_pose_settings();
    settings.table.dy = 2e-4;
    let model =
        fmu_wagons::contact::wheelset::WheelsetContactModel::new(&settings, &common::crate_dir())
            .unwrap();
    let before = common::allocations();
    let mut sum = 0.0;
    for k in 0..300 {
        let (pose, motion) =
            common::varied_wheelset_case_between(model.table(), k, 300, 0.0, 0.007);
        match model.evaluate_loads(&pose, &motion, 0.0, f64::NAN) {
            Ok(f) => sum += f.force[2],
            Err(_) => sum += 1.0,
        }
    }
    let after = common::allocations();
    assert!(sum > 0.0 && sum.is_finite());
    assert_eq!(
        after - before,
        0,
        "evaluate_loads allocated {} times",
        after - before
    );
}
