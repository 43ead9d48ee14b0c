//! The centre plate: its ring support against the closed form (full contact: K vertical and
//! K R^2 / 2 per unit roll or pitch) and against a fine segment sum once one side lifts off; the
//! rim stop beyond its clearance; the yaw friction breaking away at mu N (2/3) R.

use std::f64::consts::PI;

use fmu_wagons::data::WagonData;
use fmu_wagons::elements::{CentrePlate, CentrePlateState, RelativeMotion};
use nalgebra::Vector3;

fn plate() -> CentrePlate {
    CentrePlate::from_data(&WagonData::load(&WagonData::shipped_path()).unwrap())
}

fn motion(u: Vector3<f64>, rot: Vector3<f64>) -> RelativeMotion {
    RelativeMotion {
        displacement: u,
        rotation: rot,
        ..RelativeMotion::default()
    }
}

/// The ring as `n` discrete springs: force and moment on the carbody (the reference the closed
/// form must meet; midpoint rule, error O(1/n^2) away from the lift-off kinks).
fn segments(p: &CentrePlate, m: &RelativeMotion, n: usize) -> (f64, Vector3<f64>) {
    let (r, k) = (p.radius, p.vertical_stiffness / n as f64);
    let (mut fz, mut mom) = (0.0, Vector3::zeros());
    for i in 0..n {
        let phi = 2.0 * PI * (i as f64 + 0.5) / n as f64;
        let arm = Vector3::new(r * phi.cos(), r * phi.sin(), 0.0);
        let dz = m.displacement.z + m.rotation.cross(&arm).z;
        let f = k * (-dz).max(0.0);
        fz += f;
        mom += arm.cross(&Vector3::new(0.0, 0.0, f));
    }
    (fz, mom)
}

#[test]
fn full_contact_is_the_closed_form() {
    let p = plate();
    let (k, r) = (876e6, 0.3556 / 2.0);
    // 1 mm compression, 2 mrad roll and 1 mrad pitch: R |theta| = 0.40 mm < 1 mm, full contact
    let m = motion(
        Vector3::new(0.0, 0.0, -0.001),
        Vector3::new(0.002, -0.001, 0.0),
    );
    let (f, _) = p.evaluate_detailed(&CentrePlateState::default(), &m);
    assert_eq!(f.contact_half_angle, PI);
    // exact integration: 1e-9 relative
    assert!((f.normal_force / (k * 0.001) - 1.0).abs() < 1e-9);
    let krr = k * r * r / 2.0;
    assert!(
        (f.wrench.moment.x / (-krr * 0.002) - 1.0).abs() < 1e-9,
        "{}",
        f.wrench.moment.x
    );
    assert!(
        (f.wrench.moment.y / (krr * 0.001) - 1.0).abs() < 1e-9,
        "{}",
        f.wrench.moment.y
    );
}

#[test]
fn one_side_lifts_off() {
    let p = plate();
    // 0.3 mm compression and 6 mrad roll + 2 mrad pitch: R |theta| = 1.12 mm > 0.3 mm, so part of
    // the ring lifts off. The closed form must equal the segment sum within 0.1 % (20000
    // segments: their own error is ~1e-7).
    let m = motion(
        Vector3::new(0.0, 0.0, -0.0003),
        Vector3::new(0.006, 0.002, 0.0),
    );
    let (f, _) = p.evaluate_detailed(&CentrePlateState::default(), &m);
    assert!(f.contact_half_angle > 0.0 && f.contact_half_angle < PI);
    let (fz, mom) = segments(&p, &m, 20000);
    assert!(
        (f.normal_force / fz - 1.0).abs() < 1e-3,
        "{} vs {fz}",
        f.normal_force
    );
    assert!((f.wrench.moment.x / mom.x - 1.0).abs() < 1e-3);
    assert!((f.wrench.moment.y / mom.y - 1.0).abs() < 1e-3);
    // Lifting off, the ring carries more load than the linear spring would (the lifted side
    // no longer pulls) and less roll moment than K R^2 / 2 theta_x.
    assert!(f.normal_force > 876e6 * 0.0003);
    let linear = 876e6 * p.radius.powi(2) / 2.0 * 0.006;
    assert!(f.wrench.moment.x.abs() < linear);
    // the carbody lifted clear: nothing at all
    let up = motion(Vector3::new(0.0, 0.0, 0.002), Vector3::new(0.006, 0.0, 0.0));
    let (f, _) = p.evaluate_detailed(&CentrePlateState::default(), &up);
    assert_eq!((f.normal_force, f.wrench.moment), (0.0, Vector3::zeros()));
}

#[test]
fn rim_stop_beyond_the_clearance() {
    let p = plate();
    // 1 mm compression: N = 876 kN, friction cap 0.2 N = 175.2 kN
    let n = 876e6 * 0.001;
    let h = |u: Vector3<f64>| {
        let (f, _) =
            p.evaluate_detailed(&CentrePlateState::default(), &motion(u, Vector3::zeros()));
        let fr = f.horizontal_friction;
        (f.wrench.force - Vector3::new(fr[0], fr[1], 0.0), fr)
    };
    assert_eq!(
        h(Vector3::new(0.0029, 0.0, -0.001)).0.x,
        0.0,
        "inside the clearance: no rim"
    );
    // 1 mm beyond the 3 mm clearance: 175 kN, radial, any direction (0.2 N: rounding)
    let (rim, fr) = h(Vector3::new(0.004, 0.0, -0.001));
    assert!((rim.x + 175e3).abs() < 0.2 && rim.y == 0.0);
    // and the friction, slid to its cap mu N against the motion
    assert!((fr[0] + 0.2 * n).abs() < 1e-6 * n && fr[1] == 0.0);
    let d = 0.004 / 2f64.sqrt();
    let (rim, fr) = h(Vector3::new(-d, d, -0.001));
    assert!((rim.x - 175e3 / 2f64.sqrt()).abs() < 0.2 && (rim.y + 175e3 / 2f64.sqrt()).abs() < 0.2);
    assert!((fr[0].hypot(fr[1]) - 0.2 * n).abs() < 1e-6 * n);
}

#[test]
fn horizontal_friction_holds_then_slides_at_mu_n() {
    let p = plate();
    let n = 876e6 * 0.001;
    let cap = 0.2 * n;
    let k = p.horizontal_stick_stiffness;
    // 1.75 mm of stick before sliding; push laterally to 1.5 x that, still inside the 3 mm rim
    // clearance
    let travel = cap / k;
    assert!(1.5 * travel < 0.003);
    let mut state = CentrePlateState::default();
    let mut last = 0.0;
    for i in 0..=100 {
        let y = 1.5 * travel * i as f64 / 100.0;
        let (f, next) = p.evaluate_detailed(
            &state,
            &motion(Vector3::new(0.0, y, -0.001), Vector3::zeros()),
        );
        state = next;
        last = f.wrench.force.y;
        if y < travel * (1.0 - 1e-9) {
            assert!((last + k * y).abs() < 1e-6 * cap, "stick at {y}");
        }
    }
    assert!((last + cap).abs() < 1e-9 * cap, "sliding at mu N: {last}");
    // unloading from the slid position is elastic: back by one stick travel, zero force
    let y = 0.5 * travel;
    let (f, _) = p.evaluate_detailed(
        &state,
        &motion(Vector3::new(0.0, y, -0.001), Vector3::zeros()),
    );
    assert!(f.wrench.force.y.abs() < 1e-6 * cap, "{}", f.wrench.force.y);
}

/// Horizontal sliding in the bowl: stick with the slider's stiffness, then sliding at mu N in
/// the direction opposing the motion, within the rim clearance (the same friction coefficient
/// as the yaw friction: one surface).
#[test]
fn plate_slides_in_the_bowl_at_mu_n() {
    let p = plate();
    let n = 118550.0 / 2.0 * 9.81;
    let uz = -n / 876e6;
    let st = CentrePlateState::default();
    // 0.1 mm: stick, F = -k u.
    let (w, s1) = p.evaluate(&st, &motion(Vector3::new(1e-4, 0.0, uz), Vector3::zeros()));
    assert!((w.force.x + p.horizontal_stick_stiffness * 1e-4).abs() < 1e-6);
    assert_eq!(s1.horizontal_slip, [0.0, 0.0]);
    // 2 mm diagonally: slipping, |F| = mu N opposite to the displacement (1e-9 relative).
    let d = 0.002 / 2f64.sqrt();
    let (w, s2) = p.evaluate(&st, &motion(Vector3::new(d, -d, uz), Vector3::zeros()));
    let cap = p.yaw_friction * n;
    let f = w.force.x.hypot(w.force.y);
    assert!((f / cap - 1.0).abs() < 1e-9, "{f} vs {cap}");
    assert!(w.force.x < 0.0 && w.force.y > 0.0);
    // The slip coordinate moved so that the slider holds exactly the cap there.
    let back = p
        .evaluate(&s2, &motion(Vector3::new(d, -d, uz), Vector3::zeros()))
        .0;
    assert!((back.force.x.hypot(back.force.y) / cap - 1.0).abs() < 1e-9);
}

#[test]
fn yaw_breaks_away_at_mu_n_two_thirds_r() {
    let p = plate();
    // the static load of one plate, 581 kN: compression 581 kN / 876 MN/m
    let n = 118550.0 / 2.0 * 9.81;
    let u = Vector3::new(0.0, 0.0, -n / 876e6);
    let breakaway = 0.2 * n * (2.0 / 3.0) * 0.3556 / 2.0; // 13.8 kN m
    let k = p.yaw_stick_stiffness;
    let psi_break = breakaway / k;
    let mut state = CentrePlateState::default();
    let mut torque = Vec::new();
    // yaw out to 3 x the breakaway angle and back by 2 x: stick, slide at the limit, then
    // elastic unloading from the slid position (a friction hysteresis)
    let path: Vec<f64> = (0..=300)
        .map(|i| 3.0 * psi_break * i as f64 / 300.0)
        .chain((1..=200).map(|i| 3.0 * psi_break * (1.0 - i as f64 / 300.0)))
        .collect();
    for &psi in &path {
        let (f, next) = p.evaluate_detailed(&state, &motion(u, Vector3::new(0.0, 0.0, psi)));
        assert!((f.breakaway_torque / breakaway - 1.0).abs() < 1e-9);
        torque.push(f.wrench.moment.z);
        state = next;
    }
    // 1e-9 relative throughout: the slider is exact
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9 * breakaway;
    assert!(close(torque[90], -0.9 * breakaway), "stick: -k psi");
    assert!(close(torque[150], -breakaway), "sliding at mu N (2/3) R");
    assert!(close(torque[300], -breakaway));
    // back by psi_break from 3 psi_break: unloaded elastically by k psi_break = breakaway -> 0
    assert!(close(torque[400], 0.0), "{}", torque[400]);
    // back by 2 psi_break: sliding the other way at +breakaway
    assert!(close(torque[500], breakaway), "{}", torque[500]);
    // it broke away exactly at psi = breakaway / k: stick up to there (100 of 300 steps)
    assert!(close(torque[100], -breakaway) && torque[99] > -breakaway);
}

#[test]
fn unstressed_state_has_no_friction() {
    let p = plate();
    let m = motion(
        Vector3::new(0.001, -0.002, -0.0007),
        Vector3::new(0.0, 0.0, 0.003),
    );
    let (f, _) = p.evaluate_detailed(&p.unstressed_state(&m), &m);
    assert_eq!(f.horizontal_friction, [0.0, 0.0]);
    assert_eq!(f.wrench.moment.z, 0.0);
    assert!(f.normal_force > 0.0);
}
