//! The bolster gib: free within its 15 mm clearance each side, 20 MN/m beyond.

use fmu_wagons::data::WagonData;
use fmu_wagons::elements::{BolsterGib, RelativeMotion};
use nalgebra::Vector3;

#[test]
fn engages_exactly_at_the_clearance() {
    let gib = BolsterGib::from_data(&WagonData::load(&WagonData::shipped_path()).unwrap());
    let f = |y: f64| {
        gib.wrench(&RelativeMotion::displaced(Vector3::new(0.01, y, -0.02)))
            .force
    };
    for sign in [1.0, -1.0] {
        assert_eq!(
            f(sign * 0.015),
            Vector3::zeros(),
            "touching, not pressing, at 15 mm"
        );
        assert_eq!(f(sign * 0.0149), Vector3::zeros());
        // 1 um beyond: 20 N against the motion; 5 mm beyond: 100 kN (1e-6 N: rounding)
        assert!((f(sign * 0.015001).y + sign * 20.0).abs() < 1e-6);
        assert!((f(sign * 0.020).y + sign * 100e3).abs() < 1e-6);
        // nothing along x or z, whatever the lateral position
        assert_eq!((f(sign * 0.02).x, f(sign * 0.02).z), (0.0, 0.0));
    }
}
