//! Kinematic oscillation (validation: "Wheel-rail contact", first item, and "Wagon group",
//! "Kinematic oscillation"): the analytic conical test wheel (lambda = 1/40) on the analytic
//! crowned test rail (crown radius 300 mm), `tests/data/klingel_contact.toml` with the profiles
//! written by `tests/data/klingel_profiles.py`.
//!
//! 1. The contact geometry gives the rolling-radius difference 2 lambda y, corrected for the
//!    wheelset's roll (derived below), and the roll the two-wheel constraint demands.
//! 2. One free wheelset (5 DOF, `Joint::Wheelset` on a tangent frame, no suspension) loaded to
//!    about 160 kN per wheel, rolling at 5 m/s from a 0.8 mm lateral offset, integrated with the
//!    project's semi-implicit Euler at 0.05 ms, rolls with Klingel's wavelength
//!    2 pi sqrt(r0 b / lambda), and its yaw follows the kinematics psi = dy/ds.

mod common;

use std::f64::consts::PI;
use std::sync::OnceLock;

use nalgebra::Vector3;

use fmu_wagons::contact::creep::WheelsetMotion;
use fmu_wagons::contact::geometry::{equivalent_conicity, WheelsetContact};
use fmu_wagons::contact::wheelset::{
    ContactError, ContactSettings, WheelsetContactModel, WheelsetPose,
};
use fmu_wagons::dynamics::body::{slot, BodyKinematics, Inertia, Joint};
use fmu_wagons::dynamics::integrator::{Dynamics, SemiImplicitEuler};
use fmu_wagons::dynamics::statics::{newton, NewtonSettings};
use fmu_wagons::track::Frame;

/// Conicity of the test wheel (tests/data/klingel_profiles.py), -.
const LAMBDA: f64 = 1.0 / 40.0;
/// Crown radius of the test rail (same file), m.
const CROWN_RADIUS: f64 = 0.300;

const FIXTURE: &str = "tests/data/klingel_contact.toml";

fn settings() -> ContactSettings {
    let text = std::fs::read_to_string(common::crate_dir().join(FIXTURE)).unwrap();
    ContactSettings::from_toml_section(&text, FIXTURE).unwrap()
}

/// Built once for both tests (the table over +-4 mm and 3 yaw rows).
fn model() -> &'static WheelsetContactModel {
    static MODEL: OnceLock<WheelsetContactModel> = OnceLock::new();
    MODEL.get_or_init(|| WheelsetContactModel::new(&settings(), &common::crate_dir()).unwrap())
}

/// The centred wheelset's rolling radius r0 (m) and half the lateral distance between its two
/// contact points b (m): the geometric constants of Klingel's formula.
fn centred(m: &WheelsetContactModel) -> (WheelsetContact, f64, f64) {
    let c = m.table().lookup(0.0, 0.0).unwrap();
    let r0 = 0.5 * (c.left.primary().rolling_radius + c.right.primary().rolling_radius);
    let b = 0.5 * (c.left.primary().y - c.right.primary().y);
    (c, r0, b)
}

/// Rolling-radius difference and roll of a cone on a crowned rail, to first order in y.
///
/// With the wheelset shifted by y and rolled by phi (left up), the tangent of the left wheel's
/// cone is tilted by lambda + phi in the track plane, the right one's by lambda - phi, so the
/// contact points on the crowns move by -+R phi from the centred ones. The roll also swings the
/// wheels' lowest points sideways by r0 phi (the contact sits r0 below the axle). The points on
/// the wheels thus move by -+(y + (R + r0) phi): Delta r = 2 lambda (y + (R + r0) phi). The
/// heights of the two contact points (rail drop -+R lambda phi, wheel lever -+b phi) close only
/// with phi (2 b + 2 R lambda) = Delta r. Together:
///   Delta r = 2 lambda y (b + R lambda) / (b - r0 lambda),   phi = lambda y / (b - r0 lambda).
/// The roll effect is 2.6 % here (R = 0.3 m, r0 = 0.46 m, b = 0.746 m); with R = 0 it is the
/// classic (1 - r0 lambda / b)^-1 of a cone on a knife-edge rail.
fn roll_factor(r0: f64, b: f64) -> f64 {
    (b + CROWN_RADIUS * LAMBDA) / (b - r0 * LAMBDA)
}

#[test]
fn conical_wheel_on_crowned_rail_gives_two_lambda_y_with_the_roll_effect() {
    let m = model();
    let (c0, r0, b) = centred(m);
    println!(
        "centred: r0 = {r0:.6} m, b = {b:.6} m, z = {:.3e} m, roll = {:.3e}",
        c0.z, c0.roll
    );
    // the centred pose is symmetric and the taping line sits over the contact (fixture)
    assert!(c0.roll.abs() < 1e-9, "roll at y = 0: {}", c0.roll);
    assert!((r0 - 0.46).abs() < 2e-4, "r0 = {r0}");
    let factor = roll_factor(r0, b);
    let mut worst_plain: f64 = 0.0;
    for k in -6..=6 {
        if k == 0 {
            continue;
        }
        let y = k as f64 * 0.5e-3;
        let c = m.table().lookup(y, 0.0).unwrap();
        // one contact point per wheel: the flange is never near
        assert_eq!((c.left.count, c.right.count), (1, 1), "y = {y}: {c:?}");
        let dr = c.rolling_radius_difference();
        let plain = 2.0 * LAMBDA * y;
        let with_roll = plain * factor;
        let roll = LAMBDA * y / (b - r0 * LAMBDA);
        println!(
            "y = {:+.1} mm: dr = {dr:+.6e} m, dr / (2 lambda y) = {:.5}, expected {factor:.5}; \
             roll {:+.6e} vs lambda y / (b - r0 lambda) {roll:+.6e}",
            y * 1e3,
            dr / plain,
            c.roll
        );
        worst_plain = worst_plain.max((dr / plain - 1.0).abs());
        // Validation: 2 lambda y up to the roll effect, within 1 %; held here to 0.1 %: the
        // profiles are exact lines and arcs and the derivation is first order in y and phi
        // (neglected terms ~ lambda phi, y / R: below 1e-4). The roll effect itself is 2.6 %,
        // so the check fails without it.
        assert!(
            (dr / with_roll - 1.0).abs() < 1e-3,
            "y = {y}: dr = {dr} vs 2 lambda y (b + R lambda) / (b - r0 lambda) = {with_roll}"
        );
        // the roll, left wheel up when shifted left (the left wheel runs on the larger radius),
        // within 0.1 % (same reasoning)
        assert!(
            (c.roll / roll - 1.0).abs() < 1e-3,
            "y = {y}: roll {} vs lambda y / (b - r0 lambda) = {roll}",
            c.roll
        );
    }
    println!(
        "largest |dr / (2 lambda y) - 1| = {worst_plain:.5} (roll effect {:.5})",
        factor - 1.0
    );
    // The library's equivalent conicity (harmonic linearisation) of a linear dr(y) is its slope
    // / 2: lambda times the roll factor, at any amplitude in the table (0.1 %, as above).
    for amplitude in [1e-3, 3e-3] {
        let lambda_e = equivalent_conicity(m.table(), amplitude);
        println!("equivalent conicity at {amplitude} m: {lambda_e:.6}");
        assert!(
            (lambda_e / (LAMBDA * factor) - 1.0).abs() < 1e-3,
            "equivalent conicity {lambda_e} at {amplitude} m vs {}",
            LAMBDA * factor
        );
    }
}

/// Standard gravity, m/s^2.
const G: f64 = 9.81;

/// One free wheelset on a tangent track: coordinates `[s, y, z, roll, yaw]` (z the pose height
/// above the plane of the rail tops), its weight and a vertical axle load at the axle centre, the
/// rail forces of [`WheelsetContactModel::evaluate`], no suspension; the forward speed is held
/// constant (s'' = 0).
struct FreeWheelset<'a> {
    contact: &'a WheelsetContactModel,
    inertia: Inertia,
    /// Vertical load on the axle centre, N (downward).
    axle_load: f64,
    /// Spin speed of the last accepted step (the next evaluation's guess), rad/s.
    spin: f64,
    trial_spin: f64,
}

impl FreeWheelset<'_> {
    fn slots(q: &[f64]) -> [f64; 6] {
        let mut s = [0.0; 6];
        s[slot::S] = q[0];
        s[slot::Y] = q[1];
        s[slot::Z] = q[2];
        s[slot::ROLL] = q[3];
        s[slot::YAW] = q[4];
        s
    }

    /// Resultant force and moment (global axes, about the centre) and the solved spin speed.
    fn loads(
        &self,
        q: &[f64],
        u: &[f64],
    ) -> Result<(BodyKinematics, Vector3<f64>, Vector3<f64>, f64), ContactError> {
        let frame = Frame::tangent(q[0]);
        let kin = BodyKinematics::new(&frame, &Self::slots(q), &Self::slots(u));
        let v = kin.track_velocity();
        let pose = WheelsetPose {
            y: q[1],
            z: q[2],
            roll: q[3],
            yaw: q[4],
        };
        let motion = WheelsetMotion {
            forward_speed: v.x,
            lateral_velocity: v.y,
            vertical_velocity: v.z,
            yaw: q[4],
            // tangent track: the absolute yaw rate is the relative one
            yaw_rate: u[4],
            roll: q[3],
            roll_rate: u[3],
        };
        let f = self.contact.evaluate(&pose, &motion, 0.0, self.spin)?;
        let rail = frame.rotation * Vector3::from(f.force);
        let moment = frame.rotation * Vector3::from(f.moment);
        let weight = frame.rotation * frame.gravity(G) * self.inertia.mass;
        let load = Vector3::new(0.0, 0.0, -self.axle_load);
        Ok((kin, rail + weight + load, moment, f.spin_speed))
    }
}

impl Dynamics for FreeWheelset<'_> {
    type Error = ContactError;
    fn accelerations(
        &mut self,
        _t: f64,
        q: &[f64],
        u: &[f64],
        a: &mut [f64],
    ) -> Result<(), ContactError> {
        let (kin, force, moment, spin) = self.loads(q, u)?;
        let acc = kin.accelerations(Joint::Wheelset, &self.inertia, &force, &moment, spin);
        self.trial_spin = spin;
        // forward speed held: the net longitudinal creep force (near 0) is taken by the holder
        a[0] = 0.0;
        a[1] = acc[slot::Y];
        a[2] = acc[slot::Z];
        a[3] = acc[slot::ROLL];
        a[4] = acc[slot::YAW];
        Ok(())
    }
    fn commit(&mut self) {
        self.spin = self.trial_spin;
    }
}

/// Zero crossings of samples `(s, value)`, linearly interpolated: `(s, rising)`.
fn zero_crossings(samples: &[(f64, f64)]) -> Vec<(f64, bool)> {
    samples
        .windows(2)
        .filter(|w| (w[0].1 < 0.0) != (w[1].1 < 0.0))
        .map(|w| {
            let (s0, v0) = w[0];
            let (s1, v1) = w[1];
            (s0 + (s1 - s0) * v0 / (v0 - v1), v1 > v0)
        })
        .collect()
}

/// Samples `(s, value)`: arc length (m) and a coordinate.
type History = Vec<(f64, f64)>;

/// Lateral and yaw histories of a free wheelset (the wagon's [seed] mass and inertia,
/// `wheel_load` N per wheel) rolling at `speed` (m/s) from a lateral offset `y0` (m) at rest in
/// yaw, over `distance` m, sampled every 1 ms, integrated at 0.05 ms.
fn roll_out(
    m: &WheelsetContactModel,
    wheel_load: f64,
    speed: f64,
    y0: f64,
    distance: f64,
) -> (History, History) {
    // A freight wheelset [seed: the wagon's wheelset, as in dynamics::body's tests].
    let inertia = Inertia {
        mass: 1777.55,
        moments: Vector3::new(1179.6, 138.0, 1179.6),
    };
    // weight plus axle load = two wheel loads
    let mut ws = FreeWheelset {
        contact: m,
        inertia,
        axle_load: 2.0 * wheel_load - inertia.mass * G,
        spin: f64::NAN,
        trial_spin: f64::NAN,
    };

    // Static start: height and roll at y0 (yaw 0, rolling) such that the vertical force and the
    // roll moment balance (the library's Newton on a finite-difference Jacobian).
    let c = m.table().lookup(y0, 0.0).unwrap();
    let mut q = [0.0, y0, c.z - 1e-4, c.roll, 0.0];
    let u = [speed, 0.0, 0.0, 0.0, 0.0];
    // residuals scaled to 1 N and 1 N m; increments 1e-3 of 100 um and 100 urad
    let mut x = [q[2], q[3]];
    let report = newton(
        |x: &[f64], r: &mut [f64]| {
            let (_, f, mo, _) = ws.loads(&[q[0], q[1], x[0], x[1], q[4]], &u)?;
            r[0] = f.z;
            r[1] = mo.x;
            Ok::<(), ContactError>(())
        },
        &mut x,
        &[1e-4, 1e-4],
        &NewtonSettings {
            tolerance: 0.1,
            max_iterations: 30,
            fd_relative: 1e-3,
            // plain Newton: both unknowns are stiff (Hertz) and the start is within 0.1 mm
            regularization: 0.0,
            max_change: f64::INFINITY,
        },
    )
    .unwrap();
    (q[2], q[3]) = (x[0], x[1]);
    let (_, f_static, _, _) = ws.loads(&q, &u).unwrap();
    assert!(
        f_static.z.abs() < 1.0,
        "static vertical residual {}",
        f_static.z
    );
    let f0 = m
        .evaluate(
            &WheelsetPose {
                y: q[1],
                z: q[2],
                roll: q[3],
                yaw: q[4],
            },
            &WheelsetMotion {
                forward_speed: speed,
                yaw: 0.0,
                roll: q[3],
                ..Default::default()
            },
            0.0,
            f64::NAN,
        )
        .unwrap();
    println!(
        "static start ({} Newton iterations): z = {:.4e} m (approach {:.1} um below the rigid \
         pose), roll {:.4e}, Q = {:.1} / {:.1} kN",
        report.iterations,
        q[2],
        (c.z - q[2]) * 1e6,
        q[3],
        f0.wheels[0].vertical * 1e-3,
        f0.wheels[1].vertical * 1e-3
    );

    let mut u = u;
    let mut integ = SemiImplicitEuler::new(5);
    let (h, max_step) = (1e-3, 5e-5);
    let steps = (distance / speed / h).ceil() as usize;
    let mut lateral = Vec::with_capacity(steps + 1);
    let mut yaw = Vec::with_capacity(steps + 1);
    lateral.push((q[0], q[1]));
    yaw.push((q[0], q[4]));
    for k in 0..steps {
        integ
            .advance(&mut ws, k as f64 * h, h, max_step, &mut q, &mut u)
            .unwrap();
        lateral.push((q[0], q[1]));
        yaw.push((q[0], q[4]));
    }
    (lateral, yaw)
}

#[test]
fn free_wheelset_rolls_with_klingels_wavelength() {
    let m = model();
    let (_, r0, b) = centred(m);
    let klingel = 2.0 * PI * (r0 * b / LAMBDA).sqrt();
    // with the roll effect the geometry's effective conicity is lambda times the roll factor
    let lambda_eff = LAMBDA * roll_factor(r0, b);
    let klingel_eff = 2.0 * PI * (r0 * b / lambda_eff).sqrt();
    // 160 kN per wheel, 5 m/s, 0.8 mm; 2.3 Klingel wavelengths: the first zero crossing is a
    // quarter wavelength out, then two full cycles.
    let (lateral, yaw) = roll_out(m, 160e3, 5.0, 0.8e-3, 2.3 * klingel);
    let y_max = lateral.iter().fold(0.0_f64, |a, p| a.max(p.1.abs()));
    let yc = zero_crossings(&lateral);
    let pc = zero_crossings(&yaw);
    println!(
        "Klingel 2 pi sqrt(r0 b / lambda) = {klingel:.3} m (with the roll effect {klingel_eff:.3} m); \
         largest |y| {:.3} mm; y crossings {:?}; yaw crossings {:?}",
        y_max * 1e3,
        yc.iter().map(|c| c.0).collect::<Vec<_>>(),
        pc.iter().map(|c| c.0).collect::<Vec<_>>()
    );
    // small amplitude throughout (validation: <= 1 mm; the free wheelset's amplitude grows
    // slowly, about 1 % over these cycles at 5 m/s, from the 0.8 mm start)
    assert!(y_max <= 1.0e-3, "largest |y| {y_max}");
    assert!(yc.len() >= 5, "y crossings {yc:?}");
    // y starts positive at an extreme: the first crossing falls
    assert!(!yc[0].1);
    // Wavelengths between every other crossing over the first two cycles. Validation: within
    // 3 % of Klingel's (the free wheelset's inertia and the gravitational stiffness shift it a
    // little from the pure kinematics; the roll effect shortens it by 1.3 %).
    for w in yc.windows(3).take(3) {
        let wavelength = w[2].0 - w[0].0;
        println!(
            "wavelength {:.3} m from s = {:.3} m: {:+.2} % vs Klingel, {:+.2} % vs Klingel with roll",
            wavelength,
            w[0].0,
            (wavelength / klingel - 1.0) * 100.0,
            (wavelength / klingel_eff - 1.0) * 100.0
        );
        assert!(
            (wavelength / klingel - 1.0).abs() < 0.03,
            "wavelength {wavelength} m vs Klingel {klingel} m"
        );
    }
    // Yaw: kinematics demands psi = dy/ds (a wheelset rolling forward with its nose to the left
    // moves to the left), so the yaw crosses zero where y is extreme, a quarter wavelength after
    // each y crossing, and has the sign of dy/ds there: positive at a rising y crossing.
    // Checked: each yaw crossing within 3 % of a wavelength of the midpoint of two y crossings;
    // the yaw at each y crossing has the sign of dy/ds; the amplitude ratio is 2 pi / L within
    // 5 % (the amplitude changes slowly over a cycle on the free wheelset).
    for w in yc.windows(2) {
        let mid = 0.5 * (w[0].0 + w[1].0);
        let nearest = pc
            .iter()
            .map(|p| p.0 - mid)
            .min_by(|a, b| a.abs().total_cmp(&b.abs()))
            .unwrap();
        println!(
            "yaw crossing {:+.3} m from the y extreme at s = {mid:.3} m ({:+.2} % of L)",
            nearest,
            nearest / klingel * 100.0
        );
        assert!(
            nearest.abs() < 0.03 * klingel,
            "yaw crossing {nearest} m from the y extreme at {mid}"
        );
    }
    for &(s, rising) in &yc {
        let i = yaw.partition_point(|p| p.0 < s);
        let psi = yaw[i].1;
        assert_eq!(psi > 0.0, rising, "yaw {psi} at the y crossing at s = {s}");
    }
    let span = |v: &[(f64, f64)], from: f64, to: f64| {
        v.iter()
            .filter(|p| p.0 >= from && p.0 <= to)
            .fold(0.0_f64, |a, p| a.max(p.1.abs()))
    };
    let (s_a, s_b) = (yc[0].0, yc[2].0);
    let ratio = span(&yaw, s_a, s_b) / span(&lateral, s_a, s_b);
    println!(
        "yaw / lateral amplitude {ratio:.4} 1/m vs 2 pi / L = {:.4} 1/m",
        2.0 * PI / klingel
    );
    assert!(
        (ratio / (2.0 * PI / klingel) - 1.0).abs() < 0.05,
        "amplitude ratio {ratio}"
    );
    // Kinematic: the path in s does not depend on the speed. At half the speed the inertia
    // forces are a quarter; a wavelength set by them would move by 3/4 of their share. The
    // measured one moves by about 1e-5 (also unchanged at 0.025 ms): within 0.3 %.
    let (slow, _) = roll_out(m, 160e3, 2.5, 0.8e-3, 1.3 * klingel);
    let sc = zero_crossings(&slow);
    assert!(sc.len() >= 3, "crossings at 2.5 m/s {sc:?}");
    let (fast, slow) = (yc[2].0 - yc[0].0, sc[2].0 - sc[0].0);
    println!("wavelength at 5 m/s {fast:.4} m, at 2.5 m/s {slow:.4} m");
    assert!(
        (slow / fast - 1.0).abs() < 3e-3,
        "wavelength {slow} m at 2.5 m/s vs {fast} m at 5 m/s"
    );
}
