//! The adapter pad: its stiffnesses, the pedestal stops closing exactly at their clearance, and
//! damping 2 % of critical of the wheelset-on-pads mode measured from a free decay.

use fmu_wagons::data::WagonData;
use fmu_wagons::elements::{AdapterPad, RelativeMotion};
use nalgebra::Vector3;

fn pad() -> AdapterPad {
    AdapterPad::from_data(&WagonData::load(&WagonData::shipped_path()).unwrap())
}

fn force(p: &AdapterPad, u: Vector3<f64>) -> Vector3<f64> {
    p.wrench(&RelativeMotion::displaced(u)).force
}

#[test]
fn stiffness_and_pedestal_stops() {
    let p = pad();
    let (kx, ky, kz, ks) = (13.13e6, 8.76e6, 175.1e6, 50e6);
    // within the free travel: the pad alone, each direction (1e-9 relative: exact arithmetic)
    let f = force(&p, Vector3::new(0.004, -0.009, -0.002));
    let expect = Vector3::new(-kx * 0.004, ky * 0.009, kz * 0.002);
    assert!(
        (f - expect).norm() < 1e-9 * expect.norm(),
        "{f} vs {expect}"
    );
    // the stops close exactly at 5 mm longitudinal and 10 mm lateral
    for (axis, k, c) in [(0, kx, 0.005), (1, ky, 0.010)] {
        let mut u = Vector3::zeros();
        u[axis] = c;
        assert!(
            (force(&p, u)[axis] + k * c).abs() < 1e-6,
            "axis {axis}: no stop at the clearance"
        );
        for sign in [1.0, -1.0] {
            u[axis] = sign * (c + 0.001);
            let expect = -sign * (k * (c + 0.001) + ks * 0.001);
            assert!(
                (force(&p, u)[axis] - expect).abs() < 1e-6,
                "axis {axis} sign {sign}"
            );
        }
    }
    // no vertical stop: 30 mm of vertical travel is the pad alone
    let f = force(&p, Vector3::new(0.0, 0.0, -0.03));
    assert!((f.z - kz * 0.03).abs() < 1e-6);
    assert_eq!(
        p.wrench(&RelativeMotion::displaced(Vector3::new(0.01, 0.02, 0.03)))
            .moment,
        Vector3::zeros()
    );
}

#[test]
fn free_decay_gives_two_percent_of_critical() {
    // Half a wheelset (888.8 kg) on one pad, released from 1 mm (inside the stops) in each
    // direction, integrated with RK4 at T/2000 (its error on the decrement is < 1e-8). The
    // logarithmic decrement over 5 periods gives zeta = delta / sqrt(4 pi^2 + delta^2); the pad
    // must show the data's 2 % within 0.5 % (relative), the error of reading peaks at T/2000.
    let p = pad();
    assert!((p.modal_mass - 1777.55 / 2.0).abs() < 1e-9);
    for axis in 0..3 {
        let k = p.stiffness[axis];
        let period = 2.0 * std::f64::consts::PI * (p.modal_mass / k).sqrt();
        let dt = period / 2000.0;
        let accel = |x: f64, v: f64| {
            let mut m = RelativeMotion::default();
            m.displacement[axis] = x;
            m.velocity[axis] = v;
            p.wrench(&m).force[axis] / p.modal_mass
        };
        let (mut x, mut v) = (0.001, 0.0);
        let mut peaks = vec![x];
        let mut prev_v = 0.0;
        for _ in 0..(5 * 2000 + 100) {
            let (k1x, k1v) = (v, accel(x, v));
            let (k2x, k2v) = (
                v + 0.5 * dt * k1v,
                accel(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v),
            );
            let (k3x, k3v) = (
                v + 0.5 * dt * k2v,
                accel(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v),
            );
            let (k4x, k4v) = (v + dt * k3v, accel(x + dt * k3x, v + dt * k3v));
            x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            if prev_v > 0.0 && v <= 0.0 {
                peaks.push(x);
            }
            prev_v = v;
        }
        assert!(peaks.len() >= 6, "axis {axis}: {} peaks", peaks.len());
        let delta = (peaks[0] / peaks[5]).ln() / 5.0;
        let zeta = delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt();
        assert!(
            (zeta / 0.02 - 1.0).abs() < 0.005,
            "axis {axis}: zeta {zeta}"
        );
    }
}
