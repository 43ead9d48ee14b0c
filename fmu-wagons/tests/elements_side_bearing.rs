//! The roller side bearing: closes at its 25.4 mm gap, i.e. at a carbody roll of 0.040 rad on the
//! +-0.635 m spacing, compression only, no friction.

use fmu_wagons::data::WagonData;
use fmu_wagons::elements::{RelativeMotion, SideBearing};
use nalgebra::{Rotation3, Vector3};

#[test]
fn closes_at_the_gap() {
    let d = WagonData::load(&WagonData::shipped_path()).unwrap();
    let sb = SideBearing::from_data(&d);
    let f = |z: f64| {
        sb.wrench(&RelativeMotion::displaced(Vector3::new(0.002, 0.003, z)))
            .force
    };
    assert_eq!(f(-0.0254), Vector3::zeros());
    assert!((f(-0.0264).z - 20e6 * 0.001).abs() < 1e-6);
    assert_eq!(
        (f(-0.0264).x, f(-0.0264).y),
        (0.0, 0.0),
        "rollers: no horizontal force"
    );
    assert_eq!(f(0.01), Vector3::zeros(), "compression only");
}

#[test]
fn closes_at_a_roll_of_0_040_rad() {
    let d = WagonData::load(&WagonData::shipped_path()).unwrap();
    let sb = SideBearing::from_data(&d);
    let [left, right] = SideBearing::points(&d);
    let pivot = fmu_wagons::elements::CentrePlate::point(&d);
    // Carbody rolled by phi about the centre plate (exact rotation): the bearing points move by
    // R r - r with r from the pivot. With the bearings at the pivot's height, the right one
    // closes at 0.635 sin(phi) = 25.4 mm: phi = asin(0.04) = 0.040011 rad.
    let motion = |p: Vector3<f64>, phi: f64| {
        let r = p - pivot;
        RelativeMotion::displaced(Rotation3::from_axis_angle(&Vector3::x_axis(), phi) * r - r)
    };
    let closing = (0.0254f64 / 0.635).asin();
    assert!((closing - 0.040).abs() < 2e-5);
    assert_eq!(
        sb.wrench(&motion(right, closing * (1.0 - 1e-6))).force.z,
        0.0
    );
    let phi = closing + 0.001;
    let fz = sb.wrench(&motion(right, phi)).force.z;
    assert!(
        (fz - 20e6 * (0.635 * phi.sin() - 0.0254)).abs() < 1e-3,
        "{fz}"
    );
    // the left bearing opens further
    assert_eq!(sb.wrench(&motion(left, phi)).force.z, 0.0);
}
