//! The assembled group at rest on its wheels: the static equilibrium against what is known
//! without the model (validation.md, "Wagon group", Statics).

use std::path::PathBuf;

use fmu_wagons::group::{layout, WagonGroup};

fn files() -> (PathBuf, PathBuf) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    (
        root.join("resources/wagon.toml"),
        root.join("../fmu-ltd/resources/train4.toml"),
    )
}

/// On tangent track at 5 m/s, friction relaxed, no boundary forces: each wheel carries an eighth
/// of its wagon's weight within 1 % (the symmetric wagon: the model's own geometry can shift
/// load only through asymmetries it does not have; 1 % is the validation tolerance), and the
/// group reports the counts it assembled.
#[test]
fn tangent_track_wheel_loads_are_an_eighth_of_the_weight() {
    let (w, sc) = files();
    let (mut g, solver) = WagonGroup::load(&w, &sc).unwrap();
    assert_eq!(g.body_count(), 44);
    assert_eq!(g.dofs, 248);
    let t0 = std::time::Instant::now();
    let st = g.quasi_static(25_000.0, 5.0, &solver).unwrap();
    eprintln!(
        "static solve: {} iterations, residual {:e}, a = {:e} m/s^2, {:?}",
        st.iterations,
        st.residual,
        st.acceleration,
        t0.elapsed()
    );
    let weight = 130_000.0 * g.gravity();
    for (k, wf) in g.wheel_forces.iter().enumerate() {
        for (side, wheel) in wf.wheels.iter().enumerate() {
            let q = wheel.vertical;
            eprintln!(
                "wheelset {k} side {side}: Q = {q:.1} N, Y = {:.1} N",
                wheel.lateral
            );
            assert!(
                (q / (weight / 8.0) - 1.0).abs() < 0.01,
                "wheelset {k} side {side}: Q = {q} N vs {}",
                weight / 8.0
            );
        }
    }
    let _ = layout::CARBODY;
}
