//! The model through the `Model` trait, as the FMI layer drives it: exact arrival for any
//! communication step, bad data refused at initialization, FMU states, and the external mode's
//! consistency with the standalone run.

mod common;

use model_description::export::{Context, Logger, Model};

use fmu_ltd::fmu::*;
use fmu_ltd::TrainLtdModel;

fn ctx() -> Context {
    Context {
        instance_name: "test".into(),
        resource_dir: Some(common::manifest().join("resources")),
    }
}

fn model(external: bool, log: &Logger) -> TrainLtdModel {
    let mut m = TrainLtdModel::instantiate(&ctx(), log).unwrap();
    m.set_boolean(VR_GROUP_EXTERNAL, external).unwrap();
    m
}

#[test]
fn the_variable_table_is_legal_and_complete() {
    let t = TrainLtdModel::variables().unwrap();
    assert_eq!(t.vr_of("vehicle[243].v"), Some(VR_VEHICLE_V + 243));
    assert_eq!(t.vr_of("coupler[242].force"), Some(VR_COUPLER_FORCE + 242));
    assert!(t.vr_of("coupler[243].force").is_none());
    for name in [
        "group.front.neighbour.y",
        "energy.gear_stored",
        "loco.remote.notch",
        "solver.max_step",
    ] {
        assert!(t.vr_of(name).is_some(), "{name}");
    }
    // 3 parameters + 4 inputs + 8 + 9 + 243 * 2 + 242 outputs
    assert_eq!(t.variables().len(), 3 + 4 + 17 + 486 + 242);
    assert_eq!(t.vr_of("energy.boundary"), Some(VR_ENERGY + 8));
    // DESIGN.md's nominal values on the coupling variables, none elsewhere.
    let nominal = |name: &str| match &t.by_vr(t.vr_of(name).unwrap()).unwrap().kind {
        model_description::description::VariableType::Real { nominal, .. } => *nominal,
        _ => panic!("{name} is not a Real"),
    };
    for (name, n) in [
        ("group.front.s", 3e4),
        ("group.rear.s", 3e4),
        ("group.front.v", 20.0),
        ("group.rear.v", 20.0),
        ("group.front.force", 1e5),
        ("group.rear.force", 1e5),
        ("group.front.neighbour.s", 3e4),
        ("group.rear.neighbour.s", 3e4),
        ("group.front.neighbour.y", 0.1),
        ("group.rear.neighbour.y", 0.1),
    ] {
        assert_eq!(nominal(name), Some(n), "{name}");
    }
    assert_eq!(nominal("coupler[5].force"), None);
    assert_eq!(nominal("loco.head.notch"), None);
    let md = model_description::export::model_description::<TrainLtdModel>(None).unwrap();
    assert_eq!(md.model_structure.outputs.len(), 17 + 486 + 242);
    assert!(md
        .model_structure
        .outputs
        .iter()
        .all(|o| o.dependencies == Some(vec![])));
}

#[test]
fn any_communication_step_arrives_exactly() {
    let log = Logger::silent();
    let mut a = model(false, &log);
    a.enter_initialization(&log).unwrap();
    a.exit_initialization(&log).unwrap();
    // 1 s in uneven pieces: 10 us, 1 ms, 0.37 s, 0.6 s, 29.99 ms.
    let mut t = 0.0;
    for h in [1e-5, 1e-3, 0.37, 0.6, 0.02999] {
        a.do_step(t, h, &log).unwrap();
        t += h;
        assert_eq!(a.train().unwrap().state.t, t, "arrives exactly at t + h");
    }
    // The same second in one step of 1 s: the same physics to rounding (the sub-steps differ).
    let mut b = model(false, &log);
    b.enter_initialization(&log).unwrap();
    b.exit_initialization(&log).unwrap();
    b.do_step(0.0, 1.0, &log).unwrap();
    for vr in [
        VR_FRONT_FORCE,
        VR_REAR_FORCE,
        VR_VEHICLE_S + 243,
        VR_VEHICLE_V + 1,
    ] {
        let (x, y) = (a.get_real(vr).unwrap(), b.get_real(vr).unwrap());
        // Sub-steps of <= 1 ms either way; differences of the order of the step's own error.
        assert!(
            (x - y).abs() <= 1e-3 * y.abs().max(1e3),
            "vr {vr}: {x} vs {y}"
        );
    }
    assert_eq!(a.get_real(VR_HEAD_NOTCH).unwrap(), 8.0);
    let f = a.get_real(VR_FRONT_FORCE).unwrap();
    assert!(f > 100e3, "group front in tension at 1 s: {f}");
}

#[test]
fn bad_scenario_is_refused_at_initialization() {
    let log = Logger::capturing();
    let dir = std::env::temp_dir().join(format!("fmu-ltd-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("negative_mass.toml");
    std::fs::write(
        &path,
        common::reference_text().replacen("mass = 188000.0", "mass = -5.0", 1),
    )
    .unwrap();
    let mut m = model(false, &log);
    m.set_string(VR_SCENARIO_FILE, path.to_str().unwrap())
        .unwrap();
    let err = m.enter_initialization(&log).expect_err("refused");
    assert!(
        err.message.contains("negative_mass.toml"),
        "{}",
        err.message
    );
    assert!(
        err.message.contains("vehicle.locomotive.mass") && err.message.contains("-5"),
        "{}",
        err.message
    );
    // A relative path that does not exist names the resolved path.
    let mut m = model(false, &log);
    m.set_string(VR_SCENARIO_FILE, "nope.toml").unwrap();
    let err = m.enter_initialization(&log).expect_err("refused");
    assert!(err.message.contains("nope.toml"), "{}", err.message);
    // An unstable step limit is refused too.
    let mut m = model(false, &log);
    m.set_real(VR_MAX_STEP, 0.05).unwrap();
    let err = m.enter_initialization(&log).expect_err("refused");
    assert!(err.message.contains("solver.max_step"), "{}", err.message);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn fmu_state_round_trip_is_bit_exact() {
    // Saved at 2 s (the group on the tangent) and at 20 s (wagon 120 and the remote locomotive
    // in the 200 m circle, where the boundary couplers' chord differs from the arc): the
    // continuation after restoring, from the snapshot and from its bytes (deserialized into an
    // instance that has moved on), repeats every coupler force and every energy bit for bit.
    let log = Logger::silent();
    let mut m = model(false, &log);
    m.enter_initialization(&log).unwrap();
    m.exit_initialization(&log).unwrap();
    let outputs = |m: &mut TrainLtdModel| -> Vec<f64> {
        let mut out: Vec<f64> = (1..=242)
            .map(|i| m.get_real(VR_COUPLER_FORCE + i).unwrap())
            .collect();
        out.extend((0..9).map(|k| m.get_real(VR_ENERGY + k).unwrap()));
        out
    };
    let mut t = 0.0;
    for save_at in [2.0, 20.0] {
        m.do_step(t, save_at - t, &log).unwrap();
        let saved = m.save_state();
        let mut bytes = Vec::new();
        TrainLtdModel::serialize_state(&saved, &mut bytes);
        m.do_step(save_at, 0.5, &log).unwrap();
        let first = outputs(&mut m);
        for restore in [saved.clone(), m.deserialize_state(&bytes).unwrap()] {
            m.restore_state(&restore);
            m.do_step(save_at, 0.5, &log).unwrap();
            let again = outputs(&mut m);
            for (k, (a, b)) in first.iter().zip(&again).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "saved at {save_at} s: output {k}: {a} vs {b}"
                );
            }
        }
        assert!(m.deserialize_state(&bytes[..bytes.len() - 8]).is_err());
        t = save_at + 0.5;
    }
}

#[test]
fn external_mode_reproduces_the_standalone_boundary_forces() {
    let log = Logger::silent();
    let h = 1e-3;
    let steps = 30_000; // 30 s: the group enters curve 1 at ~11 s
                        // Standalone run, recording the group's motion and the boundary forces at every point.
    let mut a = model(false, &log);
    a.enter_initialization(&log).unwrap();
    a.exit_initialization(&log).unwrap();
    let record = |m: &mut TrainLtdModel| {
        [
            m.get_real(VR_VEHICLE_S + 117).unwrap(),
            m.get_real(VR_VEHICLE_V + 117).unwrap(),
            m.get_real(VR_VEHICLE_S + 120).unwrap(),
            m.get_real(VR_VEHICLE_V + 120).unwrap(),
            m.get_real(VR_REAR_FORCE).unwrap(),
            m.get_real(VR_FRONT_FORCE).unwrap(),
            m.get_real(VR_FRONT_NEIGHBOUR_S).unwrap(),
            m.get_real(VR_REAR_NEIGHBOUR_Y).unwrap(),
        ]
    };
    let mut rec = vec![record(&mut a)];
    for k in 0..steps {
        a.do_step(k as f64 * h, h, &log).unwrap();
        rec.push(record(&mut a));
    }
    // External run fed with that motion (Gauss-Seidel style: inputs at the start of each step).
    let mut b = model(true, &log);
    let set = |m: &mut TrainLtdModel, r: &[f64; 8]| {
        m.set_real(VR_REAR_S, r[0]).unwrap();
        m.set_real(VR_REAR_V, r[1]).unwrap();
        m.set_real(VR_FRONT_S, r[2]).unwrap();
        m.set_real(VR_FRONT_V, r[3]).unwrap();
    };
    b.enter_initialization(&log).unwrap();
    set(&mut b, &rec[0]);
    b.exit_initialization(&log).unwrap();
    let peak = rec
        .iter()
        .map(|r| r[4].abs().max(r[5].abs()))
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    let mut worst_pos: f64 = 0.0;
    for k in 0..steps {
        set(&mut b, &rec[k]);
        b.do_step(k as f64 * h, h, &log).unwrap();
        let out = record(&mut b);
        // Couplers inside the group read 0 in external mode.
        assert_eq!(b.get_real(VR_COUPLER_FORCE + 118).unwrap(), 0.0);
        let r = &rec[k + 1];
        worst = worst.max((out[4] - r[4]).abs()).max((out[5] - r[5]).abs());
        worst_pos = worst_pos
            .max((out[6] - r[6]).abs())
            .max((out[7] - r[7]).abs());
    }
    println!("external vs standalone: max boundary-force difference {worst} N (peak {peak} N), neighbour s/y {worst_pos} m");
    // The external run sees the group positions extrapolated with the start-of-step speed
    // (s + v0 h) where the standalone step moved them by v1 h: a difference of h^2 a per step
    // (<= 5e-7 m at the group's ~0.5 m/s^2 gear accelerations), which the locked gear
    // (200 MN/m) turns into <= ~100 N, and which the next step's inputs correct. So the forces
    // agree to far better than 0.1 % of their peak.
    assert!(
        worst < 1e-3 * peak,
        "max difference {worst} N against a peak of {peak} N"
    );
    assert!(worst_pos < 1e-6);
}

#[test]
fn inputs_in_initialization_mode_move_the_initial_state() {
    let log = Logger::silent();
    let mut m = model(true, &log);
    m.enter_initialization(&log).unwrap();
    let f0 = m.get_real(VR_FRONT_FORCE).unwrap();
    // Moving the group's front 5 mm forward stretches coupler 120 (wagon 120 - remote loco is
    // placed from the front anchor, so the coupler keeps its quasi-static force) and the
    // neighbour pivot follows the anchor.
    let s0 = m.get_real(VR_FRONT_NEIGHBOUR_S).unwrap();
    m.set_real(VR_FRONT_S, 27800.005).unwrap();
    let s1 = m.get_real(VR_FRONT_NEIGHBOUR_S).unwrap();
    assert!((s1 - s0 - 0.005).abs() < 1e-9, "{s0} -> {s1}");
    assert!((m.get_real(VR_FRONT_FORCE).unwrap() - f0).abs() < 1.0);
    m.exit_initialization(&log).unwrap();
}

#[test]
fn energy_boundary_is_the_work_through_the_boundary_couplers() {
    // External mode, the group driven with a speed that swings +-0.3 m/s about 18.5 m/s
    // (period 4 s), so the boundary gears load and unload. energy.boundary is checked against
    // a sum written here from the outputs alone: the power the group puts in through coupler
    // 116 (tension pulls the group's rear back, so the group does work F v_rear on the gear
    // and the train behind) and coupler 120 (-F v_front), F at the start of each step (the
    // outputs after the previous step, which the step applies) times the input speed. Both
    // are sums of the same products up to the boundary gears' re-evaluation at the new inputs
    // (<= the force change over one step; 9e-6 of the total found): 1e-4 of the total. A missing term, a sign error or
    // a factor would be off by the whole.
    let log = Logger::silent();
    let mut m = model(true, &log);
    m.enter_initialization(&log).unwrap();
    m.exit_initialization(&log).unwrap();
    let h = 1e-3;
    let (mut rs, mut fs) = (
        m.get_real(VR_REAR_S).unwrap(),
        m.get_real(VR_FRONT_S).unwrap(),
    );
    let mut sum = 0.0;
    let mut sum_abs = 0.0;
    let e_traction = |m: &mut TrainLtdModel| m.get_real(VR_ENERGY).unwrap();
    let read = |m: &mut TrainLtdModel| {
        [
            m.get_real(VR_REAR_FORCE).unwrap(),
            m.get_real(VR_FRONT_FORCE).unwrap(),
        ]
    };
    let mut f = read(&mut m);
    let start: Vec<f64> = (0..9).map(|k| m.get_real(VR_ENERGY + k).unwrap()).collect();
    for k in 0..10_000 {
        let t = k as f64 * h;
        let v = 18.5 + 0.3 * (2.0 * std::f64::consts::PI * t / 4.0).sin();
        m.set_real(VR_REAR_S, rs).unwrap();
        m.set_real(VR_REAR_V, v).unwrap();
        m.set_real(VR_FRONT_S, fs).unwrap();
        m.set_real(VR_FRONT_V, v).unwrap();
        m.do_step(t, h, &log).unwrap();
        let p = f[0] * v - f[1] * v;
        sum += p * h;
        sum_abs += p.abs() * h;
        rs += v * h;
        fs += v * h;
        f = read(&mut m);
    }
    let boundary = m.get_real(VR_ENERGY + 8).unwrap();
    println!("energy.boundary {boundary} J, independent sum {sum} J (|.| {sum_abs} J)");
    assert!(sum_abs > 1e5, "the boundary does work: {sum_abs} J");
    assert!(
        (boundary - sum).abs() < 1e-4 * sum_abs,
        "energy.boundary {boundary} J vs sum of F v dt {sum} J"
    );
    // The identity of DESIGN.md with + energy.boundary, from the outputs.
    let e: Vec<f64> = (0..9).map(|k| m.get_real(VR_ENERGY + k).unwrap()).collect();
    let lhs = e[0] - e[1] - e[2] - e[3] - e[4] + e[8];
    let rhs = (e[5] - start[5]) + (e[6] - start[6]) + (e[7] - start[7]);
    assert!(
        (lhs - rhs).abs() < 1e-4 * e_traction(&mut m),
        "identity: {lhs} J vs {rhs} J"
    );
}
