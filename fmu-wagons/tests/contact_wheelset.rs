//! The wheelset-level contact the multibody model calls (`contact::wheelset`): settings from the
//! `[contact]` section, rail forces at the wheelset's own pose.

mod common;

use std::sync::OnceLock;

use fmu_wagons::contact::creep::WheelsetMotion;
use fmu_wagons::contact::geometry::{Side, WheelsetContact, WheelsetGeometry};
use fmu_wagons::contact::hertz::{ContactModulus, HertzShape, RelativeCurvatures};
use fmu_wagons::contact::profile::read_profile;
use fmu_wagons::contact::wheelset::{
    ContactError, ContactSettings, WheelsetContactModel, WheelsetForces, WheelsetPose,
};

fn fixture_text() -> String {
    std::fs::read_to_string(common::crate_dir().join("tests/data/contact.toml")).unwrap()
}

fn settings() -> ContactSettings {
    ContactSettings::from_toml_section(&fixture_text(), "tests/data/contact.toml").unwrap()
}

/// The fixture with a coarser table (test time: 0.25 mm, 5 yaw rows, +-24 mm): the
/// interpolation is not what these tests check. Built once for all tests of this file.
fn model() -> (&'static WheelsetContactModel, ContactSettings) {
    static MODEL: OnceLock<(WheelsetContactModel, ContactSettings)> = OnceLock::new();
    let (m, s) = MODEL.get_or_init(|| {
        let mut s = settings();
        s.table.y_max = 0.024;
        s.table.dy = 2.5e-4;
        s.table.yaw_nodes = 5;
        (
            WheelsetContactModel::new(&s, &common::crate_dir()).unwrap(),
            s,
        )
    });
    (m, s.clone())
}

fn geometry(s: &ContactSettings) -> WheelsetGeometry {
    let dir = common::crate_dir();
    let w = read_profile(&dir.join(&s.wheel_profile)).unwrap();
    let r = read_profile(&dir.join(&s.rail_profile)).unwrap();
    WheelsetGeometry::new(&w, &r, s.track, s.search).unwrap()
}

fn rolling(v: f64) -> WheelsetMotion {
    WheelsetMotion {
        forward_speed: v,
        ..Default::default()
    }
}

#[test]
fn centred_wheelset_pressed_down_carries_the_hertz_load() {
    let (m, s) = model();
    let g = geometry(&s);
    let c = g.solve(0.0, 0.0, 0.0).unwrap();
    let es = ContactModulus::identical(s.material.young_modulus, s.material.poisson_ratio).unwrap();
    // 100 um down from the rigid pose (about the static approach of a 16 t wheel)
    let dz = 100e-6;
    let pose = WheelsetPose {
        y: 0.0,
        z: c.z - dz,
        roll: c.roll,
        yaw: 0.0,
    };
    let f = m.evaluate(&pose, &rolling(20.0), 0.0, f64::NAN).unwrap();
    for (w, side) in [Side::Left, Side::Right].into_iter().enumerate() {
        let wheel = &f.wheels[w];
        let p = c.wheel(side).primary();
        let (sd, cd) = p.contact_angle.sin_cos();
        // the local lateral curvature (0.38 1/m) is below half the width curvature here
        // (0.99 / 2): the ellipse takes the floor, B = B_w / 2
        let b_local = 0.5 * (p.wheel_lateral_curvature + p.rail_lateral_curvature);
        assert!(b_local < 0.5 * p.width_curvature, "{p:?}");
        let curv = RelativeCurvatures::new(
            0.5 * (p.wheel_rolling_curvature + p.rail_rolling_curvature),
            0.5 * p.width_curvature,
        )
        .unwrap();
        let hertz = HertzShape::solve(curv, es).unwrap().at_penetration(dz * cd);
        assert_eq!(wheel.loaded_points, 1, "{side:?}: {wheel:?}");
        let n = wheel.points.iter().map(|p| p.normal_force).sum::<f64>();
        // the exact Hertz solver against the start-up table: 1e-8 relative
        assert!(
            (n / hertz.normal_force - 1.0).abs() < 1e-6,
            "{side:?}: N {n} vs Hertz {}",
            hertz.normal_force
        );
        // Q = N cos(delta) plus the creep forces' vertical part (|F| <= mu N, tilted by delta)
        let bound = s.material.friction * n * sd.abs() + 1e-9 * n;
        assert!(
            (wheel.vertical - n * cd).abs() <= bound,
            "{side:?}: Q {} vs N cos(delta) {}",
            wheel.vertical,
            n * cd
        );
        assert!(wheel.vertical > 50e3, "{side:?}: Q {}", wheel.vertical);
    }
    // symmetric: the wheels carry the same load
    assert!((f.wheels[0].vertical / f.wheels[1].vertical - 1.0).abs() < 1e-9);
    // at the rigid pose itself nothing is loaded
    let lifted = WheelsetPose { z: c.z, ..pose };
    let f0 = m.evaluate(&lifted, &rolling(20.0), 0.0, f64::NAN).unwrap();
    assert_eq!(f0.wheels[0].loaded_points + f0.wheels[1].loaded_points, 0);
    assert_eq!(f0.force, [0.0; 3]);
}

/// A yawed wheelset in flange contact on the left rail, pressed 120 um into the rails.
fn flanging(m: &WheelsetContactModel, y: f64, yaw: f64) -> (WheelsetContact, WheelsetPose) {
    let c = m.table().lookup(y, yaw).unwrap();
    let pose = WheelsetPose {
        y,
        z: c.z - 120e-6,
        roll: c.roll,
        yaw,
    };
    (c, pose)
}

fn cross(u: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

#[test]
fn moment_is_the_sum_of_point_forces_times_their_lever_arms() {
    let (m, _) = model();
    let (c, pose) = flanging(m, 0.0075, 0.01);
    let motion = WheelsetMotion {
        forward_speed: 20.0,
        lateral_velocity: 0.02,
        yaw_rate: 0.1,
        ..Default::default()
    };
    let f: WheelsetForces = m.evaluate(&pose, &motion, 150.0, f64::NAN).unwrap();
    // Independent lever arms: the points where the geometry places them at the rigid pose,
    // relative to the wheelset centre (the pose's roll moves them by d phi x rho, ~0.1 mm).
    let mut force = [0.0; 3];
    let mut moment = [0.0; 3];
    let mut f_abs = 0.0;
    for (w, side) in [Side::Left, Side::Right].into_iter().enumerate() {
        let wheel = &f.wheels[w];
        for (k, p) in c.wheel(side).points().iter().enumerate() {
            let r = &wheel.points[k];
            if r.normal_force == 0.0 {
                assert_eq!(r.force, [0.0; 3]);
                continue;
            }
            let rho = [p.x, p.y - c.y, p.z - c.z];
            let mf = cross(rho, r.force);
            for j in 0..3 {
                force[j] += r.force[j];
                moment[j] += mf[j] + r.spin_moment[j];
            }
            f_abs += (r.force[0].powi(2) + r.force[1].powi(2) + r.force[2].powi(2)).sqrt();
            // the force's normal part is the Hertz force: the rail normal, tilted by the roll
            // difference from the rigid pose (below 1e-3 rad here)
            let (sd, cd) = p.contact_angle.sin_cos();
            let n = [0.0, -side.sigma() * sd, cd];
            let fn_ = r.force[1] * n[1] + r.force[2] * n[2] + r.force[0] * n[0];
            assert!(
                (fn_ - r.normal_force).abs() < 2e-3 * r.normal_force,
                "{side:?} {k}: F.n {fn_} vs N {}",
                r.normal_force
            );
        }
    }
    let lever_tol = 2e-4 * f_abs; // the lever-arm shift of the roll (< 0.2 mm)
    for j in 0..3 {
        assert!(
            (force[j] - f.force[j]).abs() < 1e-9 * f_abs,
            "force {j}: {force:?} vs {:?}",
            f.force
        );
        assert!(
            (moment[j] - f.moment[j]).abs() < lever_tol,
            "moment {j}: {moment:?} vs {:?} (tolerance {lever_tol} N m)",
            f.moment
        );
    }
    // Y and Q sum to the total lateral and vertical force
    let y_sum = -f.wheels[0].lateral + f.wheels[1].lateral;
    assert!((y_sum - f.force[1]).abs() < 1e-9 * f_abs);
    assert!((f.wheels[0].vertical + f.wheels[1].vertical - f.force[2]).abs() < 1e-9 * f_abs);
}

#[test]
fn yawed_flanging_wheelset_without_drive_has_no_net_longitudinal_force() {
    let (m, s) = model();
    let (_, pose) = flanging(m, 0.0075, 0.01);
    let f = m.evaluate(&pose, &rolling(20.0), 0.0, f64::NAN).unwrap();
    let q = f.wheels[0].vertical + f.wheels[1].vertical;
    let mu_q = s.material.friction * q;
    assert!(f.wheels[0].loaded_points >= 1 && f.wheels[1].loaded_points >= 1);
    // The axle-torque balance: sum r_i fx_i = sum mz_i n_y,i (Polach: mz = 0), so the net
    // longitudinal force is bounded by the spread of the radii (flange 20 mm larger): a few %
    // of mu Q, where a spin fixed at V / r0 would leave the order of mu Q.
    assert!(
        f.force[0].abs() < 0.05 * mu_q,
        "net Fx {} N vs mu Q {mu_q} N",
        f.force[0]
    );
    // Warm start from the solution: the same spin
    let g = m
        .evaluate(&pose, &rolling(20.0), 0.0, f.spin_speed)
        .unwrap();
    assert!((g.spin_speed / f.spin_speed - 1.0).abs() < 1e-10);
    // a spin-up torque I_y a / r0 is carried by the creep forces: sum of forces x radii
    let torque = 138.0 * 0.5 / 0.4826;
    let h = m
        .evaluate(&pose, &rolling(20.0), torque, f.spin_speed)
        .unwrap();
    assert!(h.spin_speed < f.spin_speed);
    assert!(h.force[0] < f.force[0]);
}

#[test]
fn y_and_q_signs_follow_the_derailment_convention() {
    let (m, s) = model();
    for (y, flanging_wheel, other) in [(0.0075, 0, 1), (-0.0075, 1, 0)] {
        let (_, pose) = flanging(m, y, 0.0);
        let f = m.evaluate(&pose, &rolling(20.0), 0.0, f64::NAN).unwrap();
        let fw = &f.wheels[flanging_wheel];
        let ow = &f.wheels[other];
        assert!(fw.vertical > 0.0 && ow.vertical > 0.0);
        // the flanging wheel is pushed back toward the track centre: Y > 0, and its Y/Q lies
        // between the tread's and Nadal's tan(delta) range (delta ~ 57 deg: tan = 1.6)
        let yq = fw.lateral / fw.vertical;
        assert!(yq > 0.3 && yq < 1.7, "y {y}: Y/Q {yq} {fw:?}");
        assert!(
            ow.lateral.abs() < fw.lateral,
            "y {y}: other wheel Y {}",
            ow.lateral
        );
        // and the total lateral force on the wheelset points back to the centre
        assert!(f.force[1] * y < 0.0, "y {y}: Fy {}", f.force[1]);
        let _ = &s;
    }
}

#[test]
fn bad_input_names_the_input_and_the_table_range() {
    let (m, _) = model();
    let (_, pose) = flanging(m, 0.002, 0.0);
    let e = m
        .evaluate(
            &WheelsetPose {
                z: f64::NAN,
                ..pose
            },
            &rolling(20.0),
            0.0,
            f64::NAN,
        )
        .unwrap_err();
    assert!(
        matches!(e, ContactError::NotFinite { name: "pose.z", .. }),
        "{e}"
    );
    let e = m
        .evaluate(
            &WheelsetPose { yaw: 0.05, ..pose },
            &rolling(20.0),
            0.0,
            f64::NAN,
        )
        .unwrap_err();
    assert!(
        e.to_string().contains("pose.yaw") && !e.is_flange_climb(),
        "{e}"
    );
    // a flange climb is a result, naming the wheel; a pose within the limit is not
    for (y, wheel) in [(0.0235, "left"), (-0.0235, "right")] {
        let e = m
            .evaluate(&WheelsetPose { y, ..pose }, &rolling(20.0), 0.0, f64::NAN)
            .unwrap_err();
        assert!(e.is_flange_climb() && e.to_string().contains(wheel), "{e}");
    }
    let mut bad = rolling(20.0);
    bad.yaw_rate = f64::INFINITY;
    let e = m.evaluate(&pose, &bad, 0.0, f64::NAN).unwrap_err();
    assert!(e.to_string().contains("yaw_rate"), "{e}");
}

#[test]
fn settings_require_every_key_and_refuse_unknown_ones() {
    let text = fixture_text();
    assert!(ContactSettings::from_toml_section(&text, "f").is_ok());
    let missing = text.replace("friction = 0.3", "");
    let e = ContactSettings::from_toml_section(&missing, "wagon.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("wagon.toml") && e.contains("friction"), "{e}");
    let unknown = text.replace("v_min = 1.0", "v_min = 1.0\nv_max = 2.0");
    let e = ContactSettings::from_toml_section(&unknown, "wagon.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("v_max"), "{e}");
    let missing_table = text.replace("dy = 1.0e-4", "");
    let e = ContactSettings::from_toml_section(&missing_table, "wagon.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("dy"), "{e}");
    // Polach's reduction factors other than 1 are refused by name
    let mut s = settings();
    s.creep = toml::from_str("law = \"polach\"\nreduction_ka = 0.5\nreduction_ks = 1.0").unwrap();
    let e = WheelsetContactModel::new(&s, &common::crate_dir())
        .unwrap_err()
        .to_string();
    assert!(e.contains("reduction_ka"), "{e}");
    // an unphysical material value names its key
    let mut s = settings();
    s.material.friction = -0.3;
    let e = WheelsetContactModel::new(&s, &common::crate_dir())
        .unwrap_err()
        .to_string();
    assert!(e.contains("friction"), "{e}");
    // a missing profile names the file
    let mut s = settings();
    s.wheel_profile = "profiles/none.prw".into();
    let e = WheelsetContactModel::new(&s, &common::crate_dir())
        .unwrap_err()
        .to_string();
    assert!(e.contains("none.prw"), "{e}");
}

/// Height at which the wheelset carries the total vertical load `load` (N) at shift `y`, roll
/// at the rigid pose's (secant iterations on Q(z), monotone); returns the forces.
fn pressed_to_load(m: &WheelsetContactModel, y: f64, load: f64) -> WheelsetForces {
    let c = m.table().lookup(y, 0.0).unwrap();
    let q = |z: f64| {
        let pose = WheelsetPose {
            y,
            z,
            roll: c.roll,
            yaw: 0.0,
        };
        let f = m.evaluate(&pose, &rolling(20.0), 0.0, f64::NAN).unwrap();
        (f.force[2] - load, f)
    };
    let (mut z0, mut z1) = (c.z - 100e-6, c.z - 150e-6);
    let (mut r0, _) = q(z0);
    let (mut r1, mut f1) = q(z1);
    for _ in 0..50 {
        if r1.abs() < 1e-9 * load {
            break;
        }
        let z2 = z1 - r1 * (z1 - z0) / (r1 - r0);
        (z0, r0) = (z1, r1);
        z1 = z2;
        (r1, f1) = q(z1);
    }
    assert!(r1.abs() < 1e-6 * load, "y {y}: load residual {r1}");
    f1
}

#[test]
fn normal_forces_are_continuous_through_the_two_point_contact_under_constant_load() {
    // The fixture's table (0.1 mm nodes, secondary points kept up to a 0.5 mm gap), yaw row
    // only, its points on both wheels (the table's continuity is what this measures; the flange
    // band's strips from 4.2 mm are contact_band_step_loop.rs's)
    let mut s = settings();
    s.table.y_max = 0.008;
    s.table.yaw_nodes = 1;
    let m = WheelsetContactModel::new(&common::table_only(s), &common::crate_dir()).unwrap();
    // a 32.5 t axle: 318.8 kN on the two wheels
    let load = 32.5e3 * 9.81;
    let mut prev: Option<WheelsetForces> = None;
    let (mut worst, mut worst_y) = (0.0_f64, 0.0);
    let mut two_point = 0;
    for k in 0..=200 {
        let y = 0.004 + 1e-5 * k as f64;
        let f = pressed_to_load(&m, y, load);
        if f.wheels[0].loaded_points == 2 {
            two_point += 1;
        }
        if let Some(p) = prev {
            for w in 0..2 {
                let dq = (f.wheels[w].vertical - p.wheels[w].vertical).abs();
                if dq > worst {
                    (worst, worst_y) = (dq, y);
                }
            }
        }
        prev = Some(f);
    }
    eprintln!(
        "largest change of a wheel's Q between 0.01 mm steps: {worst:.1} N at y = {worst_y}; \
         {two_point} of 201 poses in two-point contact"
    );
    // the left wheel goes through two-point contact (tread and flange root) in this range
    assert!(two_point > 10, "{two_point}");
    // Continuity, two ways. (1) The loads are interpolated linearly between the 0.1 mm nodes of
    // the table, so one 0.01 mm step moves at most a tenth of what a point carries at a node
    // (<= the 159 kN wheel load): a point dropped, or taken from the nearest node, would move
    // its whole load (~100 kN here) in one step.
    let wheel_load = 0.5 * load;
    assert!(
        worst < 0.1 * wheel_load,
        "jump of {worst} N at y = {worst_y}"
    );
    // (2) Where the change is largest (a second minimum being born or merging), half the step
    // gives half the change (a jump would not shrink): within 10 % of proportional.
    let q = |y: f64| pressed_to_load(&m, y, load).wheels.map(|w| w.vertical);
    let (a, b, c) = (q(worst_y - 1e-5), q(worst_y - 5e-6), q(worst_y));
    let full = (c[0] - a[0]).abs().max((c[1] - a[1]).abs());
    let half = (b[0] - a[0]).abs().max((b[1] - a[1]).abs());
    assert!(
        (half / full - 0.5).abs() < 0.1,
        "at y = {worst_y}: change {full} N over 0.01 mm, {half} N over 0.005 mm"
    );
}

#[test]
fn every_pose_inside_the_flange_climb_limit_evaluates() {
    // No error inside a step for a physically reachable pose: a grid of shifts up to the
    // flange-climb limit and yaws over the table's range, pressed 150 um below the rigid pose,
    // with the lateral curvature of every loaded point positive (local or from the width).
    let (m, _) = model();
    let mut loaded = 0;
    for i in 0..=46 {
        let y = -0.023 + i as f64 * 1e-3;
        for yaw in [-0.04, -0.025, 0.0, 0.013, 0.04] {
            let c = match m.table().lookup(y, yaw) {
                Ok(c) => c,
                Err(e) => {
                    // only the flange climb beyond ~20 mm may refuse
                    assert!(y.abs() > 0.019, "y {y} yaw {yaw}: {e}");
                    continue;
                }
            };
            let pose = WheelsetPose {
                y,
                z: c.z - 150e-6,
                roll: c.roll,
                yaw,
            };
            let f = m
                .evaluate(&pose, &rolling(20.0), 0.0, f64::NAN)
                .unwrap_or_else(|e| panic!("y {y} yaw {yaw}: {e}"));
            for (side, w) in [(Side::Left, 0), (Side::Right, 1)] {
                for (k, p) in c.wheel(side).points().iter().enumerate() {
                    if f.wheels[w].points[k].normal_force > 0.0 {
                        loaded += 1;
                        let b = fmu_wagons::contact::wheelset::lateral_relative_curvature(p);
                        assert!(b > 0.0 && b.is_finite(), "y {y} yaw {yaw}: {p:?}");
                    }
                }
            }
        }
    }
    assert!(loaded > 300, "{loaded}");
}

/// The step loop's lean evaluation (`evaluate_loads`) gives the full evaluation's force,
/// moment, Y, Q, loaded points and spin speed bit for bit (it is the same arithmetic in the
/// same order, without the per-point details) over the benchmark's 1024 varied poses (tread
/// and flange, yawed +-10 mrad, pressed 120-200 um, moving), warm (1e-6 off) and cold, with and
/// without a spin-up torque. A difference in any bit fails.
#[test]
fn lean_evaluation_equals_the_full_one_bit_for_bit() {
    let (m, _) = model();
    let n = 1024;
    let mut flanging = 0;
    for k in 0..n {
        let (pose, motion) = common::varied_wheelset_case(m.table(), k, n);
        let cold = m.evaluate(&pose, &motion, 0.0, f64::NAN).unwrap();
        for (torque, guess) in [
            (0.0, f64::NAN),
            (0.0, cold.spin_speed * (1.0 + 1e-6)),
            (150.0, cold.spin_speed * (1.0 - 1e-6)),
        ] {
            let full = m.evaluate(&pose, &motion, torque, guess).unwrap();
            let lean = m.evaluate_loads(&pose, &motion, torque, guess).unwrap();
            let bits = |l: &fmu_wagons::contact::wheelset::WheelsetLoads| {
                let mut b: Vec<u64> = l
                    .force
                    .iter()
                    .chain(&l.moment)
                    .map(|x| x.to_bits())
                    .collect();
                for w in &l.wheels {
                    b.extend([
                        w.lateral.to_bits(),
                        w.vertical.to_bits(),
                        w.loaded_points as u64,
                    ]);
                }
                b.push(l.spin_speed.to_bits());
                b
            };
            assert_eq!(
                bits(&lean),
                bits(&full.loads()),
                "pose {pose:?} torque {torque} guess {guess}"
            );
        }
        if cold.wheels.iter().any(|w| w.lateral > 20e3) {
            flanging += 1;
        }
    }
    // the poses include flange contact (Y above 20 kN on a wheel)
    assert!(flanging > 50, "{flanging} flanging poses");
}

/// The fixture at the wagon's table spacing (dy 0.1 mm, yaw rows 10 mrad apart) over +-8 mm and
/// +-20 mrad: the flange band at the spacing the group uses. Built once for the tests below.
fn wagon_spacing_model() -> &'static WheelsetContactModel {
    static MODEL: OnceLock<WheelsetContactModel> = OnceLock::new();
    MODEL.get_or_init(|| {
        let mut s = settings();
        s.table.y_max = 0.008;
        s.table.yaw_max = 0.02;
        s.table.yaw_nodes = 5;
        WheelsetContactModel::new(&s, &common::crate_dir()).unwrap()
    })
}

/// The wheelset and its rails are symmetric about the track centreline, so a pose mirrored
/// there (y, yaw, roll -> -y, -yaw, -roll) must load the right wheel as the original loads the
/// left (the table's nodes are mirror images of each other to the last bit). Checked on a grid
/// over the whole table (20 um x 0.5 mrad, every cell), 150 um below the table's rigid pose (the
/// static Hertz approach of the wagon's axle): each wheel's sum N against its mirror's within
/// 1e-6 of it + 1 N (rounding of the lookup's weights at +y and -y). A lookup whose points
/// depended on the order in which it visits the cell's corners fails this (it held a second
/// tread point 10 um from the rail on one side and 490 um on the other at 6.25 mm, 10.2 mrad).
#[test]
fn a_mirrored_pose_loads_the_mirrored_wheel_alike() {
    let m = wagon_spacing_model();
    let normal = |f: &WheelsetForces, w: usize| -> f64 {
        f.wheels[w].points[..f.wheels[w].count]
            .iter()
            .map(|p| p.normal_force)
            .sum()
    };
    let mut worst = (0.0f64, 0.0, 0.0);
    let mut compared = 0;
    for k in 0..=80 {
        let yaw = -0.02 + 5e-4 * k as f64;
        for i in 0..=800 {
            let y = -0.008 + 2e-5 * i as f64;
            let Ok(c) = m.table().lookup(y, yaw) else {
                continue;
            };
            let z = c.z - 150e-6;
            let pose = WheelsetPose {
                y,
                z,
                roll: c.roll,
                yaw,
            };
            let mirror = WheelsetPose {
                y: -y,
                z,
                roll: -c.roll,
                yaw: -yaw,
            };
            let (Ok(a), Ok(b)) = (
                m.evaluate(&pose, &rolling(20.0), 0.0, f64::NAN),
                m.evaluate(&mirror, &rolling(20.0), 0.0, f64::NAN),
            ) else {
                continue;
            };
            compared += 1;
            for (w, wm) in [(0, 1), (1, 0)] {
                let (n, nm) = (normal(&a, w), normal(&b, wm));
                let excess = (n - nm).abs() - (1e-6 * n.abs().max(nm.abs()) + 1.0);
                if excess > worst.0 {
                    worst = (excess, y, yaw);
                }
            }
        }
    }
    assert!(compared > 50_000, "{compared} poses compared");
    assert!(
        worst.0 <= 0.0,
        "a wheel's load differs from its mirror's by {} N beyond the bound at y = {} m, yaw = {} rad",
        worst.0,
        worst.1,
        worst.2
    );
}

/// At a fixed loaded height and roll (pressed 150 um below the rigid pose at |y| = 6.19 mm, on
/// the flange root), a wheelset moved toward its flanging rail across the root-to-flank jump of
/// the touching point (6.21-6.25 mm, by yaw): every material point of the flanging wheel on
/// the root and flank moves into the rail (its normal has a lateral component toward it), so
/// the lateral part of the flanging wheel's normal forces, `sum N sin(delta)`, can only grow
/// with the shift. Past the jump the rigid pose climbs steeply (its centre rises ~17 um per um
/// of shift at 8.5 mrad), so a loaded wheelset there lies far below its rigid pose, and the
/// points the table takes from the rigid pose must keep the root and the flank loaded there: a
/// table that resolves the jump but drops the root past it (a development branch did: the
/// force fell by half within 10 um, and a flanging wheelset of the group was kicked over its
/// flange at a curve exit, 30.65 s into strategy d) fails this. Bound: no fall above 0.5 kN
/// between 0.4 um steps (the interpolated points move along the wheel with the shift, so the
/// sum is monotone only to that), over 80 um from the root onto the flank; yaw on a row (0)
/// and between rows (+-8.5, 13.7 mrad), both wheels.
#[test]
fn the_flanging_wheel_pushed_toward_its_rail_at_a_fixed_pose_is_pushed_back_harder() {
    let m = wagon_spacing_model();
    for (yaw, sign) in [(0.0, 1.0), (-0.0085, -1.0), (0.0085, 1.0), (0.0137, -1.0)] {
        // the flanging wheel: left (index 0) for y > 0
        let w = if sign > 0.0 { 0 } else { 1 };
        let flange_push = |y: f64, z: f64, roll: f64| {
            let pose = WheelsetPose { y, z, roll, yaw };
            let f = m.evaluate(&pose, &rolling(20.0), 0.0, f64::NAN).unwrap();
            let wheel = &f.wheels[w];
            wheel.points[..wheel.count]
                .iter()
                .map(|p| p.normal_force * p.contact_angle.sin())
                .sum::<f64>()
        };
        let y0 = sign * 6.19e-3;
        let c = m.table().lookup(y0, yaw).unwrap();
        let (z, roll) = (c.z - 150e-6, c.roll);
        let mut worst = (0.0f64, y0);
        let mut prev = flange_push(y0, z, roll);
        let first = prev;
        for k in 1..=200 {
            let y = y0 + sign * 0.4e-6 * k as f64;
            let f = flange_push(y, z, roll);
            if prev - f > worst.0 {
                worst = (prev - f, y);
            }
            prev = f;
        }
        eprintln!(
            "yaw {yaw}: sum N sin(delta) {:.1} -> {:.1} kN over 80 um; largest fall {:.3} kN per \
             0.4 um at y = {:.4} mm",
            first / 1e3,
            prev / 1e3,
            worst.0 / 1e3,
            worst.1 * 1e3
        );
        assert!(
            worst.0 < 500.0,
            "yaw {yaw}: the flanging wheel's push fell by {} N at y = {}",
            worst.0,
            worst.1
        );
        assert!(prev > first, "yaw {yaw}: {first} N -> {prev} N");
    }
}
