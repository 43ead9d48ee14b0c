//! The spring nest: seven coils in parallel, and its preload at the reference position.

use fmu_wagons::data::WagonData;
use fmu_wagons::elements::{RelativeMotion, SpringNest};
use nalgebra::Vector3;

#[test]
fn seven_coils_in_parallel() {
    let d = WagonData::load(&WagonData::shipped_path()).unwrap();
    let nest = SpringNest::from_data(&d);
    // 7 x 572.4 kN/m = 4.0068 MN/m vertical, 7 x 208.5 kN/m = 1.4595 MN/m shear (1e-9 relative)
    let u = Vector3::new(0.003, -0.002, -0.05);
    let f = nest.wrench(&RelativeMotion::displaced(u)).force;
    let expect = Vector3::new(-1.4595e6 * 0.003, 1.4595e6 * 0.002, 4.0068e6 * 0.05);
    assert!(
        (f - expect).norm() < 1e-9 * expect.norm(),
        "{f} vs {expect}"
    );
    // The loaded wagon bounces on its 4 nests at f = sqrt(4 k_v / m) / 2 pi with m the carbody
    // and bolsters (the sprung mass): 1.84 Hz, the usual 1.5 - 2.5 Hz of a loaded freight
    // wagon (if a coil count or stiffness were off by a factor, this would leave the band).
    let sprung = d.carbody.mass + 2.0 * d.bolster.mass;
    let f_bounce = (4.0 * nest.stiffness.z / sprung).sqrt() / (2.0 * std::f64::consts::PI);
    assert!((1.5..2.5).contains(&f_bounce), "{f_bounce} Hz");
}

#[test]
fn preload_holds_the_nominal_geometry() {
    let d = WagonData::load(&WagonData::shipped_path()).unwrap();
    // the static load of one nest: a quarter of the sprung weight (9.81 m/s^2 as train4.toml)
    let load = (d.carbody.mass / 4.0 + d.bolster.mass / 2.0) * 9.81;
    let nest = SpringNest::from_data(&d).with_preload(Vector3::new(0.0, 0.0, load));
    let at_ref = nest.wrench(&RelativeMotion::default()).force;
    assert_eq!(at_ref, Vector3::new(0.0, 0.0, load));
    // without the preload the same load needs load / k_v = 73.7 mm of deflection
    let free = SpringNest::from_data(&d);
    let sag = load / free.stiffness.z;
    assert!((sag - 0.0737).abs() < 0.0005, "{sag}");
    let f = free
        .wrench(&RelativeMotion::displaced(Vector3::new(0.0, 0.0, -sag)))
        .force;
    assert!((f.z - load).abs() < 1e-6 * load);
}
