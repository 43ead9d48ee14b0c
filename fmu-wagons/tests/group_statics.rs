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
    // The pads deflect as their rate predicts: the load through the front-left pad of wagon
    // 120 is its wheel's load less half the wheelset's weight, over 175.1 MN/m (1 %: the
    // lateral contact forces' small roll moment on the axle moves a few hundred N).
    let grav = g.gravity();
    let defl = g.deflections();
    let (name, d) = &defl[0];
    let q_wheel = g.wheel_forces[0].wheels[0].vertical;
    let through = q_wheel - 1777.55 * grav / 2.0;
    let expect = -through / 175.1e6;
    eprintln!("{name}: {:.6} m vs {expect:.6} m", d.z);
    assert!(
        (d.z / expect - 1.0).abs() < 0.01,
        "{name}: {} vs {expect}",
        d.z
    );
}

/// An off-centre load: with the carbody's centre of mass 50 mm to the left, the wheel-load
/// difference obeys the moment balance about the track centreline at rail level,
/// (Q_left - Q_right) b = sum over bodies of m_k g y_k (y_k each body's lateral position from
/// the model's own displacements, b half the distance between the contact points), within
/// 5 % (validation.md); and the plain lever rule m_c g e / b, which ignores the suspension's
/// roll, within 20 % (by hand: the carbody rolls about 5 mrad on its plates and nests under the
/// 58 kN m, moving its centre of mass 1.75 m up about 8 mm further, +16 %).
#[test]
fn off_centre_load_obeys_the_moment_balance_and_the_lever_rule() {
    let (w, sc) = files();
    let (mut g, solver) = WagonGroup::load(&w, &sc).unwrap();
    let e = 0.05;
    g.offset_carbody_mass(e);
    g.quasi_static(25_000.0, 5.0, &solver).unwrap();
    let grav = g.gravity();
    let kin = g.kinematics();
    // Wagon 120 (front): its 8 wheels and its 11 bodies.
    let (mut dq, mut b_sum, mut n) = (0.0, 0.0, 0);
    for k in 0..4 {
        let wf = g.wheelset_contact_details(k).unwrap();
        dq += wf.wheels[0].vertical - wf.wheels[1].vertical;
        let lp = wf.wheels[0].points[0].position[1];
        let rp = wf.wheels[1].points[0].position[1];
        b_sum += 0.5 * (lp - rp);
        n += 1;
    }
    let b = b_sum / n as f64;
    let moment: f64 = g
        .bodies
        .iter()
        .enumerate()
        .filter(|(_, body)| body.wagon == 0)
        .map(|(i, body)| {
            let p = kin[i].frame.rotation.transpose() * (kin[i].position - kin[i].frame.position);
            body.inertia.mass * grav * p.y
        })
        .sum();
    eprintln!(
        "(QL - QR) b = {:.0} N m, sum m g y = {moment:.0} N m, b = {b:.4} m",
        dq * b
    );
    assert!(
        (dq * b / moment - 1.0).abs() < 0.05,
        "{} vs {moment}",
        dq * b
    );
    let carbody = g.bodies[layout::CARBODY].inertia.mass;
    let lever = carbody * grav * e / b;
    assert!(
        dq > lever && (dq / lever - 1.0).abs() < 0.20,
        "dQ {dq} vs lever rule {lever}"
    );
}
