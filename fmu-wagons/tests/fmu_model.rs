//! The WagonGroup model through the `Model` trait, as the FMI layer drives it: the frozen
//! variable table, refused modes, the tangent run against the static wheel load, and FMU states
//! that continue bit for bit.

use std::path::PathBuf;

use model_description::description::VariableType;
use model_description::export::{Context, Logger, Model};

use fmu_wagons::fmu::*;
use fmu_wagons::WagonGroupModel;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A model on the source tree's data files (as the FMU's resources/ holds them).
fn model() -> WagonGroupModel {
    let ctx = Context {
        instance_name: "test".into(),
        resource_dir: None,
    };
    let mut m = WagonGroupModel::instantiate(&ctx, &Logger::silent()).unwrap();
    let wagon = root().join("resources/wagon.toml");
    let scenario = root().join("../fmu-ltd/resources/train4.toml");
    m.set_string(VR_WAGON_FILE, wagon.to_str().unwrap())
        .unwrap();
    m.set_string(VR_SCENARIO_FILE, scenario.to_str().unwrap())
        .unwrap();
    m
}

fn vr(name: &str) -> u32 {
    WagonGroupModel::variables().unwrap().vr_of(name).unwrap()
}

#[test]
fn the_variable_table_is_the_frozen_one() {
    let t = WagonGroupModel::variables().unwrap();
    // 2 strings, 3 enumerations, 2 integers, max_step, 6 inputs, 6 outputs, 3 couplers, and per
    // wagon 4 axles x (2 x 5 wheel + 5 wheelset) + s + roll.
    assert_eq!(
        t.variables().len(),
        2 + 3 + 2 + 1 + 6 + 6 + 3 + 4 * (4 * 15 + 2)
    );
    for name in [
        "wagon[117].axle[4].right.YQ2m",
        "wagon[120].axle[1].left.dQQ",
        "wagon[118].axle[2].sumY",
        "wagon[119].axle[3].curvature",
        "wagon[117].roll",
        "coupler[117].force",
        "coupler[119].force",
        "boundary.front.force",
        "big_masses.inner_gears",
        "bodies",
        "dofs",
    ] {
        assert!(t.vr_of(name).is_some(), "{name}");
    }
    assert!(t.vr_of("coupler[120].force").is_none());
    assert!(t.vr_of("wagon[116].s").is_none());
    let names: Vec<&str> = t.types().iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["RestOfTrain", "InnerGears", "ForceDirection"]);
    let nominal = |name: &str| match &t.by_vr(t.vr_of(name).unwrap()).unwrap().kind {
        VariableType::Real { nominal, .. } => *nominal,
        _ => panic!("{name} is not a Real"),
    };
    for (name, n) in [
        ("front.force", 1e5),
        ("rear.force", 1e5),
        ("front.neighbour.s", 3e4),
        ("rear.neighbour.y", 0.1),
        ("front.s", 3e4),
        ("rear.v", 20.0),
        ("boundary.rear.force", 1e5),
    ] {
        assert_eq!(nominal(name), Some(n), "{name}");
    }
}

#[test]
fn enumeration_values_outside_their_items_are_refused_naming_the_parameter() {
    let mut m = model();
    for v in [0, 4] {
        let e = m.set_integer(VR_REST_OF_TRAIN, v).unwrap_err();
        assert!(e.message.contains("rest_of_train"), "{}", e.message);
    }
    for v in [1, 2, 3] {
        m.set_integer(VR_REST_OF_TRAIN, v).unwrap();
        assert_eq!(m.get_integer(VR_REST_OF_TRAIN).unwrap(), v);
    }
    let e = m.set_integer(VR_FORCE_DIRECTION, 3).unwrap_err();
    assert!(
        e.message.contains("boundary.force_direction"),
        "{}",
        e.message
    );
}

#[test]
fn a_wagon_file_that_does_not_parse_is_refused_naming_file_and_line() {
    let dir = std::env::temp_dir().join(format!("wagon-group-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("wagon.toml");
    std::fs::write(&bad, "[carbody]\nmass = = 1\n").unwrap();
    let mut m = model();
    m.set_string(VR_WAGON_FILE, bad.to_str().unwrap()).unwrap();
    let e = m.enter_initialization(&Logger::silent()).unwrap_err();
    assert!(e.message.contains("wagon.toml:2"), "{}", e.message);
    std::fs::remove_dir_all(&dir).ok();
}

fn all_outputs(m: &mut WagonGroupModel, vrs: &[u32]) -> Vec<u64> {
    vrs.iter()
        .map(|&r| m.get_real(r).unwrap().to_bits())
        .collect()
}

/// On tangent track with zero boundary forces (issue 12): the 32 wheel loads stay within 1 % of
/// 130 t g / 8 (the quasi-static state is an equilibrium; a wrong load share or an unsettled
/// start misses by several %), |Y/Q| < 0.1 at every communication point (nothing excites the
/// symmetric group laterally). Then FMU states: save, run on, restore from the serialized
/// bytes, run on again: every output identical bit for bit.
#[test]
fn tangent_run_holds_the_static_wheel_loads_and_states_restore_bit_for_bit() {
    let log = Logger::silent();
    let mut m = model();
    m.setup_experiment(0.0, None).unwrap();
    m.enter_initialization(&log).unwrap();
    let g = m.group().unwrap();
    let (bodies, dofs) = (g.body_count() as i32, g.coordinates() as i32);
    assert_eq!(m.get_integer(VR_BODIES).unwrap(), bodies);
    assert_eq!(m.get_integer(VR_DOFS).unwrap(), dofs);
    assert_eq!(bodies, 44);
    // An input changed in Initialization Mode re-solves the initial state: a pull at the front
    // stretches the gears inside the group.
    let c119 = vr("coupler[119].force");
    let before = m.get_real(c119).unwrap();
    m.set_real(VR_FRONT_FORCE, 50e3).unwrap();
    let pulled = m.get_real(c119).unwrap();
    assert!(
        pulled > before + 30e3,
        "coupler 119: {before} -> {pulled} N"
    );
    m.set_real(VR_FRONT_FORCE, 0.0).unwrap();
    m.exit_initialization(&log).unwrap();

    let table = WagonGroupModel::variables().unwrap();
    let outputs: Vec<u32> = table
        .variables()
        .iter()
        .filter(|v| {
            v.name.starts_with("wagon[")
                || v.name.contains(".force")
                || v.name.ends_with(".s")
                || v.name.ends_with(".v")
        })
        .filter(|v| matches!(v.kind, VariableType::Real { .. }))
        .map(|v| v.value_reference)
        .collect();
    let wheel =
        |k: u32, j: u32, side: &str, f: &str| vr(&format!("wagon[{k}].axle[{j}].{side}.{f}"));
    let q_static = 130e3 * 9.81 / 8.0;
    for k in 117..=120 {
        for j in 1..=4 {
            for side in ["left", "right"] {
                assert_eq!(m.get_real(wheel(k, j, side, "dQQ")).unwrap(), 0.0);
            }
        }
    }
    let h = 1e-3;
    let mut t = 0.0;
    let check = |m: &mut WagonGroupModel, t: f64| {
        for k in 117..=120 {
            for j in 1..=4 {
                for side in ["left", "right"] {
                    let q = m.get_real(wheel(k, j, side, "Q")).unwrap();
                    let yq = m.get_real(wheel(k, j, side, "YQ")).unwrap();
                    assert!(
                        (q / q_static - 1.0).abs() < 0.01,
                        "t {t}: {k}/{j} {side} Q = {q} N"
                    );
                    assert!(yq.abs() < 0.1, "t {t}: {k}/{j} {side} Y/Q = {yq}");
                }
            }
        }
    };
    for _ in 0..100 {
        m.do_step(t, h, &log).unwrap();
        t += h;
        check(&mut m, t);
    }
    let front_s = m.get_real(VR_FRONT_S).unwrap();
    assert!(
        (front_s - (27800.0 + 18.5 * t)).abs() < 0.05,
        "front.s = {front_s}"
    );

    let saved = m.save_state();
    let mut bytes = Vec::new();
    WagonGroupModel::serialize_state(&saved, &mut bytes);
    let t_saved = t;
    let mut first = Vec::new();
    for _ in 0..50 {
        m.do_step(t, h, &log).unwrap();
        t += h;
        first.push(all_outputs(&mut m, &outputs));
    }
    check(&mut m, t);
    let restored = m.deserialize_state(&bytes).unwrap();
    m.restore_state(&restored);
    t = t_saved;
    for (n, row) in first.iter().enumerate() {
        m.do_step(t, h, &log).unwrap();
        t += h;
        assert!(
            all_outputs(&mut m, &outputs) == *row,
            "restored run differs at step {n}"
        );
    }
    assert!(m.deserialize_state(&bytes[..bytes.len() - 3]).is_err());
}

/// The state a co-simulation master with rollback saves: after it has set the next step's
/// inputs, before the step (the inputs change at every step here, as from a partner FMU).
/// Restored from the serialized bytes, the run continues bit for bit: the restore must bring
/// back the inputs of the last end-of-step evaluation (which the next step reuses) apart from
/// the inputs already set, or the first sub-step would apply the wrong boundary forces.
#[test]
fn a_state_saved_after_new_inputs_continues_bit_for_bit() {
    let log = Logger::silent();
    let mut m = model();
    m.setup_experiment(0.0, None).unwrap();
    m.enter_initialization(&log).unwrap();
    m.exit_initialization(&log).unwrap();
    let outputs: Vec<u32> = WagonGroupModel::variables()
        .unwrap()
        .variables()
        .iter()
        .filter(|v| v.name.starts_with("wagon[") && matches!(v.kind, VariableType::Real { .. }))
        .map(|v| v.value_reference)
        .collect();
    let h = 1e-3;
    let force = |k: usize| 20e3 * (k as f64 * 0.3).sin();
    let mut t = 0.0;
    for k in 0..20 {
        m.set_real(VR_FRONT_FORCE, force(k)).unwrap();
        m.set_real(VR_REAR_FORCE, 0.5 * force(k + 3)).unwrap();
        m.do_step(t, h, &log).unwrap();
        t += h;
    }
    m.set_real(VR_FRONT_FORCE, force(20)).unwrap();
    let mut bytes = Vec::new();
    WagonGroupModel::serialize_state(&m.save_state(), &mut bytes);
    let (t_saved, mut first) = (t, Vec::new());
    for k in 20..40 {
        m.set_real(VR_FRONT_FORCE, force(k)).unwrap();
        m.do_step(t, h, &log).unwrap();
        t += h;
        first.push(all_outputs(&mut m, &outputs));
    }
    m.restore_state(&m.deserialize_state(&bytes).unwrap());
    assert_eq!(m.get_real(VR_FRONT_FORCE).unwrap(), force(20));
    t = t_saved;
    for (n, k) in (20..40).enumerate() {
        m.set_real(VR_FRONT_FORCE, force(k)).unwrap();
        m.do_step(t, h, &log).unwrap();
        t += h;
        assert!(
            all_outputs(&mut m, &outputs) == first[n],
            "restored run differs at step {n}"
        );
    }
}

/// A lateral pull the flanges cannot hold ends the simulation as FMI 2.0 provides (a result,
/// not a fault): the front neighbour's pivot 0.8 m to the left of the centreline, 1.2 MN of
/// tension along the coupler line (coupler_line) put about 1.2 MN x 0.8 / 1.5 = 640 kN
/// sideways at wagon 120's front pivot, applied as a step: about 320 kN per wheelset of the
/// front bogie, more than a climbing wheel holds (Nadal's 1.34 x 159 kN = 213 kN). `do_step`
/// returns `ModelError::ended` (fmi2Discard through the layer) at a time inside the step,
/// naming the wagon and axle; a fault (fmi2Error) would have no end time. (Observed: wagon 120
/// axle 2, left wheel, at 0.134 s. The pull this test used before, 0.4 m and 600 kN, 180 kN
/// sideways and below the flanges' limit, derailed the right wheel at 0.244 s, through the
/// contact table's fall at the flange root; with the flange band's contact it runs 3 s.)
#[test]
fn a_derailment_ends_the_simulation() {
    let log = Logger::silent();
    let mut m = model();
    m.set_integer(VR_FORCE_DIRECTION, 2).unwrap();
    m.setup_experiment(0.0, None).unwrap();
    m.enter_initialization(&log).unwrap();
    m.exit_initialization(&log).unwrap();
    m.set_real(VR_FRONT_NEIGHBOUR_Y, 0.8).unwrap();
    m.set_real(VR_FRONT_FORCE, 1.2e6).unwrap();
    m.set_real(VR_REAR_FORCE, 1.15e6).unwrap();
    let h = 1e-2;
    let mut t = 0.0;
    let end = loop {
        match m.do_step(t, h, &log) {
            Ok(()) => t += h,
            Err(e) => break e,
        }
        assert!(t < 3.0, "no derailment in 3 s");
    };
    let at = end
        .ended_at()
        .unwrap_or_else(|| panic!("a fault, not the end: {}", end.message));
    assert!(
        at >= t && at <= t + h,
        "ended at {at}, step [{t}, {}]",
        t + h
    );
    assert!(
        end.message.contains("derailment") && end.message.contains("wagon"),
        "{}",
        end.message
    );
}

/// `YQ2m` depends neither on the communication step (wagon.md): the filter runs on its own
/// 0.1 ms grid of simulated time. Under a lateral pull that loads the flanges (front neighbour's
/// pivot 0.1 m to the left, 300 kN along the coupler line), 0.3 s at h = 1 ms and h = 0.5 ms
/// give the same `YQ2m` at every common instant to 1e-6 (both sub-step at 0.1 ms; only the
/// rounding of the step times differs), while the ratio itself moves by far more. A filter
/// stepped once per communication step would differ at the level of the signal.
#[test]
fn yq2m_does_not_depend_on_the_communication_step() {
    let log = Logger::silent();
    let names: Vec<u32> = (1..=4)
        .flat_map(|j| ["left", "right"].map(|s| vr(&format!("wagon[120].axle[{j}].{s}.YQ2m"))))
        .collect();
    let yq = vr("wagon[120].axle[1].left.YQ");
    let run = |h: f64| {
        let mut m = model();
        m.set_integer(VR_FORCE_DIRECTION, 2).unwrap();
        m.setup_experiment(0.0, None).unwrap();
        m.enter_initialization(&log).unwrap();
        m.exit_initialization(&log).unwrap();
        m.set_real(VR_FRONT_NEIGHBOUR_Y, 0.1).unwrap();
        m.set_real(VR_FRONT_FORCE, 300e3).unwrap();
        m.set_real(VR_REAR_FORCE, 280e3).unwrap();
        let per_ms = (1e-3 / h).round() as usize;
        let mut rows = Vec::new();
        let mut yq_range = (f64::INFINITY, f64::NEG_INFINITY);
        for n in 0..300 * per_ms {
            m.do_step(n as f64 * h, h, &log).unwrap();
            let x = m.get_real(yq).unwrap();
            yq_range = (yq_range.0.min(x), yq_range.1.max(x));
            if (n + 1) % per_ms == 0 {
                rows.push(
                    names
                        .iter()
                        .map(|&r| m.get_real(r).unwrap())
                        .collect::<Vec<_>>(),
                );
            }
        }
        (rows, yq_range)
    };
    let (a, range) = run(1e-3);
    let (b, _) = run(5e-4);
    assert!(
        range.1 - range.0 > 0.05,
        "the pull moves Y/Q too little: {range:?}"
    );
    for (k, (ra, rb)) in a.iter().zip(&b).enumerate() {
        for (x, y) in ra.iter().zip(rb) {
            assert!((x - y).abs() < 1e-6, "{} ms: YQ2m {x} vs {y}", k + 1);
        }
    }
}
