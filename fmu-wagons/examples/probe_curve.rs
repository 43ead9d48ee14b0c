use fmu_wagons::group::WagonGroup;
use std::path::PathBuf;
fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let (mut g, _solver) = WagonGroup::load(
        &root.join("resources/wagon.toml"),
        &root.join("../fmu-ltd/resources/train4.toml"),
    )
    .unwrap();
    let s0: f64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let (q, u) = g.initial_guess(&[s0, s0 - 10.5, s0 - 21.0, s0 - 31.5], 18.5);
    let mut a = vec![0.0; g.dofs];
    g.friction = false;
    g.evaluate(0.0, &q, &u, &mut a).unwrap();
    for i in 0..11 {
        let b = &g.bodies[i];
        let f = g.kinematics()[i].frame.rotation.transpose() * g.body_force(i);
        let w = b.inertia.mass * 9.81;
        println!(
            "{:35} F/W track = ({:8.3} {:8.3} {:8.3}) y {:.4} z {:.4}",
            b.describe(120),
            f.x / w,
            f.y / w,
            f.z / w,
            q[b.offset + 1],
            q[b.offset + 2]
        );
    }
}
