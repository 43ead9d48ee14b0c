//! The hand-over from the rigid contact geometry (track frame) to the creep forces (wheelset
//! frame): the geometry's contact angle is measured from the track plane, the creep module's from
//! the axle, and they differ by the wheelset roll.

mod common;

use fmu_wagons::contact::creep::{ContactPointKinematics, WheelSide, WheelsetMotion};
use fmu_wagons::contact::geometry::{SearchSettings, Side};

#[test]
fn contact_normal_from_the_geometry_is_the_rail_normal_in_the_track_frame() {
    let g = common::manchester(SearchSettings::default());
    // tread contact (roll 0.18 mrad) and flange contact (roll 8.7 mrad)
    for y in [0.003, -0.003, 0.008, -0.008] {
        let c = g.solve(y, 0.0, 0.0).unwrap();
        for (side, wside, sigma) in [
            (Side::Left, WheelSide::Left, 1.0),
            (Side::Right, WheelSide::Right, -1.0),
        ] {
            let p = *c.wheel(side).primary();
            let k = ContactPointKinematics::from_geometry(wside, &p, &c, [6e-3, 5e-3], 60e3);
            let motion = WheelsetMotion {
                forward_speed: 20.0,
                roll: c.roll,
                ..Default::default()
            };
            // The normal force on the wheel is perpendicular to the rail surface, whose normal
            // in the track frame is (0, -sigma sin delta_track, cos delta_track).
            let n = k.frame_in_track(&motion).n;
            let (s, co) = p.contact_angle.sin_cos();
            let tol = 1e-12; // rotations of unit vectors, round-off only
            assert!(
                n[0].abs() < tol && (n[1] + sigma * s).abs() < tol && (n[2] - co).abs() < tol,
                "y {y} {side:?}: n {n:?}, delta_track {}, roll {}",
                p.contact_angle,
                c.roll
            );
            // Tangency: the angle from the axle is the wheel profile's own slope there,
            // atan(-dr/ds), r = r0 + v(s) - v(0) (independent of the rail and of the roll).
            let dv = g.wheel_curve().at(p.s_wheel).unwrap().dv;
            assert!(
                (k.contact_angle - (-dv).atan()).abs() < 1e-9,
                "y {y} {side:?}: {} vs wheel slope {}",
                k.contact_angle,
                (-dv).atan()
            );
            // Lateral position on the axle: the wheel circle's offset along the axle.
            let lat = sigma * (g.taping_line() + p.s_wheel);
            assert!(
                (k.lateral_position - lat).abs() < 1e-12,
                "y {y} {side:?}: {} vs {lat}",
                k.lateral_position
            );
            assert_eq!(k.rolling_radius, p.rolling_radius);
            assert_eq!(k.semi_axes, [6e-3, 5e-3]);
            assert_eq!(k.normal_force, 60e3);
        }
        // Handing over the track-frame angle unchanged would tilt the normal by the roll: in
        // flange contact that is 8.7 mrad, i.e. 0.5 kN of lateral force per 60 kN of load.
        if y.abs() > 0.005 {
            assert!(c.roll.abs() > 5e-3);
        }
    }
}

/// Independent slip of the wheel material at a contact point, in the TRACK frame: the wheelset
/// centre C = (0, y, z) moving at (V, vy, vz), angular velocity psi' e_z + Omega a (a the axle
/// R e_y, R = Rz(psi) Rx(roll)), the point P where the geometry places it (with its lead x), the
/// rail normal (0, -sigma sin delta, cos delta) (the rail is straight: its normal has no x part),
/// t1 the wheel's circumferential direction at P (forward), t2 = n x t1. Returns
/// (normal slip / V, xi_x, xi_y, spin).
fn slip_in_track_frame(
    c: &fmu_wagons::contact::geometry::WheelsetContact,
    p: &fmu_wagons::contact::geometry::ContactPoint,
    sigma: f64,
    motion: &WheelsetMotion,
    omega: f64,
) -> [f64; 4] {
    let cross = |u: [f64; 3], v: [f64; 3]| {
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    };
    let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let (sp, cp) = motion.yaw.sin_cos();
    let (sf, cf) = motion.roll.sin_cos();
    let axle = [-sp * cf, cp * cf, sf];
    let rho = [p.x, p.y - c.y, p.z - c.z];
    let w = [
        omega * axle[0],
        omega * axle[1],
        omega * axle[2] + motion.yaw_rate,
    ];
    let wr = cross(w, rho);
    let v = [
        motion.forward_speed + wr[0],
        motion.lateral_velocity + wr[1],
        motion.vertical_velocity + wr[2],
    ];
    let (sd, cd) = p.contact_angle.sin_cos();
    let n = [0.0, -sigma * sd, cd];
    let circ = cross(axle, rho);
    let norm = dot(circ, circ).sqrt();
    let t1 = [-circ[0] / norm, -circ[1] / norm, -circ[2] / norm];
    let t2 = cross(n, t1);
    let vref = motion.forward_speed;
    [
        dot(v, n) / vref,
        dot(v, t1) / vref,
        dot(v, t2) / vref,
        dot(w, n) / vref,
    ]
}

#[test]
fn creepages_at_a_led_flange_point_match_an_independent_vector_calculation() {
    use fmu_wagons::contact::creep::creepages;
    let g = common::manchester(SearchSettings::default());
    // Flange contact on the left wheel (delta = 57.5 deg), yawed 10 mrad: the flange point leads
    // its wheel's centre by about r tan(delta) sin(psi) = 7.5 mm.
    let yaw = 0.01;
    let c = g.solve(0.0075, yaw, 0.0).unwrap();
    for (side, wside, sigma) in [
        (Side::Left, WheelSide::Left, 1.0),
        (Side::Right, WheelSide::Right, -1.0),
    ] {
        for p in c.wheel(side).points() {
            let motion = WheelsetMotion {
                forward_speed: 20.0,
                lateral_velocity: 0.05,
                vertical_velocity: 0.0,
                yaw,
                yaw_rate: 0.02,
                roll: c.roll,
                roll_rate: 0.0,
            };
            let omega = 20.0 / p.rolling_radius;
            let k = ContactPointKinematics::from_geometry(wside, p, &c, [6e-3, 5e-3], 60e3);
            let ours = creepages(&k, &motion, omega, 1.0);
            let [normal, xi_x, xi_y, spin] = slip_in_track_frame(&c, p, sigma, &motion, omega);
            // The geometry's point is a tangency point: rolling gives no normal slip; the lateral
            // velocity and the yaw rate's sweep of the led point (psi' x) give their n_y part.
            let expected_normal = (0.05 + 0.02 * p.x) * (-sigma * p.contact_angle.sin()) / 20.0;
            assert!(
                (normal - expected_normal).abs() < 1e-9,
                "{side:?} {p:?}: normal slip {normal} vs {expected_normal}"
            );
            // Same frame, same slip: round-off and the geometry's tangency (1e-10 m) only.
            let tol = 1e-8;
            assert!(
                (ours.longitudinal - xi_x).abs() < tol
                    && (ours.lateral - xi_y).abs() < tol
                    && (ours.spin - spin).abs() < 1e-6 * spin.abs().max(1.0),
                "{side:?} delta {:.3} lead {:.4} m: ours {ours:?} vs independent ({xi_x}, {xi_y}, {spin})",
                p.contact_angle,
                p.x
            );
        }
    }
    // The flange point: led, and at rest in yaw (no lateral velocity, no yaw
    // rate), a lateral creepage close to -psi / cos(delta), not -psi cos(delta).
    let flange = c.left.main();
    assert!(
        flange.contact_angle > 1.0,
        "flange contact expected: {flange:?}"
    );
    // the lead from the wheel's own centre (the track-frame x also holds the yawed axle's
    // -sin(psi) y offset of the wheel): about r tan(delta) sin(psi)
    let lead = flange.x * yaw.cos() + (flange.y - c.y) * yaw.sin();
    let expected = flange.rolling_radius * flange.contact_angle.tan() * yaw.sin();
    assert!(
        (lead / expected - 1.0).abs() < 0.1,
        "lead {lead} m vs r tan(delta) sin(psi) = {expected} m"
    );
    let motion = WheelsetMotion {
        forward_speed: 20.0,
        yaw,
        roll: c.roll,
        ..Default::default()
    };
    let omega = 20.0 / flange.rolling_radius;
    let k = ContactPointKinematics::from_geometry(WheelSide::Left, flange, &c, [6e-3, 5e-3], 60e3);
    let xi_y = creepages(&k, &motion, omega, 1.0).lateral;
    let cos_d = flange.contact_angle.cos();
    // within 10 %: the roll and the tread's cone angle enter at that order
    assert!(
        (xi_y / (-yaw / cos_d) - 1.0).abs() < 0.1,
        "xi_y {xi_y} vs -psi/cos(delta) {} (and -psi cos(delta) {})",
        -yaw / cos_d,
        -yaw * cos_d
    );
}
