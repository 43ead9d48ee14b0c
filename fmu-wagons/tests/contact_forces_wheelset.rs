//! The wheelset spin speed from the axle-torque balance (spec/wagon.md, "Structure").

use std::path::Path;

use fmu_wagons::contact::creep::{
    point_forces, solve_spin_speed, ContactMaterial, ContactPointKinematics, CreepError, CreepLaw,
    CreepModel, KalkerTable, PointForces, WheelSide, WheelsetMotion,
};
use fmu_wagons::contact::hertz::{ContactModulus, HertzShape, RelativeCurvatures};

fn model(law: CreepLaw) -> CreepModel {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let m = ContactMaterial::load(&dir.join("contact_material.toml")).unwrap();
    let t = KalkerTable::load(&dir.join("kalker_coefficients.toml")).unwrap();
    CreepModel::new(&m, &t, law).unwrap()
}

fn mu() -> f64 {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    ContactMaterial::load(&dir.join("contact_material.toml"))
        .unwrap()
        .friction
}

/// Nominal rolling radius of the wagon's wheels, m [spec/wagon.md].
const R0: f64 = 0.4826;

/// A contact point with its ellipse from Hertz (E = 210 GPa, nu = 0.28): rolling-direction
/// curvature from the radius and contact angle, lateral relative curvature `b_curv` (1/m).
fn point(
    side: WheelSide,
    y: f64,
    r: f64,
    angle: f64,
    b_curv: f64,
    load: f64,
) -> ContactPointKinematics {
    let es = ContactModulus::identical(210e9, 0.28).unwrap();
    let curv = RelativeCurvatures::new(0.5 * angle.cos() / r, b_curv).unwrap();
    let c = HertzShape::solve(curv, es).unwrap().at_load(load);
    ContactPointKinematics {
        side,
        lateral_position: y,
        rolling_radius: r,
        contact_angle: angle,
        lead_angle: 0.0,
        semi_axes: [c.a, c.b],
        normal_force: load,
    }
}

/// Wheelset shifted left into flange contact on the left wheel: left tread + left flange
/// (radius +20 mm, contact angle 66 deg) and right tread (radius -0.4 mm), yawed 5 mrad towards
/// the flanging rail (angle of attack), 15 m/s.
fn flanging() -> ([ContactPointKinematics; 3], WheelsetMotion) {
    let pts = [
        point(WheelSide::Left, 0.745, R0 + 0.004, 0.04, 1.67, 40e3),
        point(
            WheelSide::Left,
            0.712,
            R0 + 0.020,
            66f64.to_radians(),
            15.0,
            60e3,
        ),
        point(WheelSide::Right, -0.755, R0 - 0.0004, 0.02, 1.67, 65e3),
    ];
    let motion = WheelsetMotion {
        forward_speed: 15.0,
        yaw: 5e-3,
        ..Default::default()
    };
    (pts, motion)
}

fn net_fx(out: &[PointForces]) -> f64 {
    out.iter().map(|p| p.forces.fx).sum()
}

#[test]
fn flanging_wheelset_without_axle_torque_carries_no_net_longitudinal_force() {
    let (pts, motion) = flanging();
    let total_n: f64 = pts.iter().map(|p| p.normal_force).sum();
    let mu_q = mu() * total_n;
    for law in [CreepLaw::Polach, CreepLaw::Fastsim { nx: 40, ny: 40 }] {
        let m = model(law);
        let mut out = [PointForces::default(); 3];
        let sol = solve_spin_speed(&pts, &motion, 0.0, &m, &mut out).unwrap();
        // The balance holds to round-off of the forces (~1e-9 of mu Q r).
        assert!(sol.residual.abs() < 1e-6 * mu_q * R0, "{law:?}: {sol:?}");
        let torque: f64 = out.iter().map(|p| p.axle_torque).sum();
        assert!(torque.abs() < 1e-6 * mu_q * R0);
        // Sum r_i fx_i = sum mz_i n_y,i bounds the net force: |sum fx| <= sum |fx_i| (r_i - r_min)
        // / r_min + sum |mz_i| / r_min; with radii within 20 mm that is a few % of the forces.
        let r_min = pts
            .iter()
            .map(|p| p.rolling_radius)
            .fold(f64::INFINITY, f64::min);
        let bound: f64 = pts
            .iter()
            .zip(&out)
            .map(|(p, f)| {
                (f.forces.fx.abs() * (p.rolling_radius - r_min) + f.forces.mz.abs()) / r_min
            })
            .sum();
        let net = net_fx(&out);
        assert!(
            net.abs() <= bound * (1.0 + 1e-9) + 1e-9,
            "{law:?}: net {net} bound {bound}"
        );
        assert!(
            net.abs() < 0.05 * mu_q,
            "{law:?}: net {net} N vs mu Q {mu_q} N"
        );
        // The flange slides (its radius is too large for the common spin): saturated forward
        // force on the flange, balanced by the treads.
        assert!(
            out[1].forces.fx > 0.5 * mu() * pts[1].normal_force,
            "{law:?} {:?}",
            out[1]
        );
        assert!(out[2].forces.fx < 0.0);
        // Omega lies between the pure-rolling speeds of the points.
        assert!(sol.spin_speed > 15.0 / (R0 + 0.020) && sol.spin_speed < 15.0 / (R0 - 0.0004));

        // With the spin fixed at V / r0 instead, the same wheelset carries a net longitudinal force
        // of the order of mu Q: the spurious force the torque balance removes.
        let fixed: Vec<PointForces> = pts
            .iter()
            .map(|p| point_forces(p, &motion, 15.0 / R0, &m))
            .collect();
        let net_fixed = net_fx(&fixed);
        assert!(
            net_fixed > 0.2 * mu_q,
            "{law:?}: fixed spin net {net_fixed} N, mu Q {mu_q} N"
        );
        assert!(net_fixed.abs() > 10.0 * net.abs());
        eprintln!(
            "{law:?}: Omega {:.6} rad/s ({} evaluations), net Fx {net:.1} N (bound {bound:.1} N); \
             fixed V/r0: net Fx {net_fixed:.1} N; mu Q = {mu_q:.0} N",
            sol.spin_speed, sol.evaluations
        );
    }
}

#[test]
fn spin_up_torque_is_carried_by_the_creep_forces() {
    // Straight track, centred wheelset accelerating at a = 0.5 m/s^2: I_y a / r0 with
    // I_y = 138 kg m^2 [spec/wagon.md] must come from backward creep forces on the wheels, so the
    // wheelset turns slightly slower than rolling (positive longitudinal creepage).
    let m = model(CreepLaw::Polach);
    let pts = [
        point(WheelSide::Left, 0.75, R0, 0.025, 1.67, 60e3),
        point(WheelSide::Right, -0.75, R0, 0.025, 1.67, 60e3),
    ];
    let motion = WheelsetMotion {
        forward_speed: 20.0,
        ..Default::default()
    };
    let torque = 138.0 * 0.5 / R0;
    let mut out = [PointForces::default(); 2];
    let sol = solve_spin_speed(&pts, &motion, torque, &m, &mut out).unwrap();
    let sum_r_fx: f64 = pts
        .iter()
        .zip(&out)
        .map(|(p, f)| p.rolling_radius * f.forces.fx)
        .sum();
    // Sum of the forces on the wheels times radii = -I_y a / r0 (no spin moment in Polach).
    assert!(
        (sum_r_fx + torque).abs() < 1e-9 * torque,
        "{sum_r_fx} vs {torque}"
    );
    assert!(sol.spin_speed < 20.0 / R0);
    for f in &out {
        assert!(f.forces.fx < 0.0 && f.creepages.longitudinal > 0.0);
    }
    // Symmetric wheelset: both wheels carry half.
    assert!((out[0].forces.fx - out[1].forces.fx).abs() < 1e-6 * out[0].forces.fx.abs());
    // Without torque: pure rolling exactly (up to the root tolerance).
    let sol0 = solve_spin_speed(&pts, &motion, 0.0, &m, &mut out).unwrap();
    assert!(
        ((sol0.spin_speed - 20.0 / R0) / (20.0 / R0)).abs() < 1e-10,
        "{sol0:?}"
    );
}

#[test]
fn impossible_torque_and_bad_input_are_errors() {
    let m = model(CreepLaw::Polach);
    let pts = [
        point(WheelSide::Left, 0.75, R0, 0.025, 1.67, 60e3),
        point(WheelSide::Right, -0.75, R0, 0.025, 1.67, 60e3),
    ];
    let motion = WheelsetMotion {
        forward_speed: 20.0,
        ..Default::default()
    };
    let mut out = [PointForces::default(); 2];
    // More than mu Q r of torque cannot be carried: the wheelset slides.
    let too_much = 2.0 * mu() * 120e3 * R0;
    let e = solve_spin_speed(&pts, &motion, too_much, &m, &mut out).unwrap_err();
    assert!(matches!(e, CreepError::Spin(_)), "{e}");
    let mut short = [PointForces::default(); 1];
    assert!(solve_spin_speed(&pts, &motion, 0.0, &m, &mut short).is_err());
    let mut bad = pts;
    bad[0].rolling_radius = -0.1;
    let e = solve_spin_speed(&bad, &motion, 0.0, &m, &mut out).unwrap_err();
    assert!(e.to_string().contains("rolling_radius"), "{e}");
}

#[test]
fn wheelset_at_rest_is_finite() {
    // V = 0: creepages normalised by V_min; the balance still has a finite root near Omega = 0.
    let m = model(CreepLaw::Polach);
    let (pts, mut motion) = flanging();
    motion.forward_speed = 0.0;
    let mut out = [PointForces::default(); 3];
    let sol = solve_spin_speed(&pts, &motion, 0.0, &m, &mut out).unwrap();
    assert!(
        sol.spin_speed.is_finite() && sol.spin_speed.abs() < 1.0,
        "{sol:?}"
    );
    assert!(out
        .iter()
        .all(|p| p.forces.fx.is_finite() && p.forces.fy.is_finite()));
}

#[test]
fn warm_start_finds_the_same_spin_with_fewer_evaluations() {
    use fmu_wagons::contact::creep::solve_spin_speed_near;
    let (pts, motion) = flanging();
    let m = model(CreepLaw::Polach);
    let mut out = [PointForces::default(); 3];
    let cold = solve_spin_speed(&pts, &motion, 0.0, &m, &mut out).unwrap();
    // A guess as a time step would leave it: 1e-6 relative away.
    for guess in [
        cold.spin_speed * (1.0 + 1e-6),
        cold.spin_speed * (1.0 - 1e-6),
    ] {
        let warm = solve_spin_speed_near(&pts, &motion, 0.0, &m, guess, &mut out).unwrap();
        assert!(((warm.spin_speed - cold.spin_speed) / cold.spin_speed).abs() < 1e-11);
        assert!(warm.evaluations < cold.evaluations, "{warm:?} vs {cold:?}");
    }
    // A bad guess still converges; an impossible torque is still an error.
    let far =
        solve_spin_speed_near(&pts, &motion, 0.0, &m, 0.5 * cold.spin_speed, &mut out).unwrap();
    assert!(((far.spin_speed - cold.spin_speed) / cold.spin_speed).abs() < 1e-11);
    assert!(solve_spin_speed_near(&pts, &motion, 1e7, &m, cold.spin_speed, &mut out).is_err());
}

/// Spoils one field of a contact point.
type Spoil = fn(&mut ContactPointKinematics);

#[test]
fn unphysical_contact_point_or_motion_is_an_error_naming_the_input() {
    // A negative or NaN normal force, a loaded point without a contact ellipse (zero, negative or
    // NaN semi-axes), a contact angle beyond +-90 deg or a non-finite motion are upstream bugs: the
    // balance must refuse them by name instead of silently dropping the point's creep forces.
    let m = model(CreepLaw::Polach);
    let pts = [
        point(WheelSide::Left, 0.75, R0, 0.025, 1.67, 60e3),
        point(WheelSide::Right, -0.75, R0, 0.025, 1.67, 60e3),
    ];
    let motion = WheelsetMotion {
        forward_speed: 20.0,
        ..Default::default()
    };
    let mut out = [PointForces::default(); 2];
    let cases: [(&str, Spoil); 7] = [
        ("normal_force", |p| p.normal_force = -5e3),
        ("normal_force", |p| p.normal_force = f64::NAN),
        ("semi_axes", |p| p.semi_axes = [0.0, 0.0]),
        ("semi_axes", |p| p.semi_axes[1] = -1e-3),
        ("semi_axes", |p| p.semi_axes[0] = f64::NAN),
        ("contact_angle", |p| p.contact_angle = 2.0),
        ("lateral_position", |p| p.lateral_position = f64::INFINITY),
    ];
    for (name, spoil) in &cases {
        let mut bad = pts;
        spoil(&mut bad[1]);
        let e = solve_spin_speed(&bad, &motion, 0.0, &m, &mut out)
            .expect_err(&format!("{name}: {:?} accepted", bad[1]));
        assert!(
            matches!(e, CreepError::Input { .. }) && e.to_string().contains(name),
            "{name}: {e}"
        );
    }
    // An unloaded point (N = 0) may have no ellipse: it is simply out of contact.
    let mut lifted = pts;
    lifted[1].normal_force = 0.0;
    lifted[1].semi_axes = [0.0, 0.0];
    assert!(solve_spin_speed(&lifted, &motion, 0.0, &m, &mut out).is_ok());
    let mut spoilt = motion;
    spoilt.forward_speed = f64::NAN;
    let e = solve_spin_speed(&pts, &spoilt, 0.0, &m, &mut out).unwrap_err();
    assert!(e.to_string().contains("forward_speed"), "{e}");
    spoilt = motion;
    spoilt.yaw_rate = f64::INFINITY;
    let e = solve_spin_speed(&pts, &spoilt, 0.0, &m, &mut out).unwrap_err();
    assert!(e.to_string().contains("yaw_rate"), "{e}");
}
