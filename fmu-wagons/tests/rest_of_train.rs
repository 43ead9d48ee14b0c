//! Strategies b and c inside WagonGroup (`rest_of_train = single_dof | big_masses`): the model
//! size counted from the assembly, a start without ringing, agreement with strategy a (TrainLTD
//! alone, its boundary forces driving the group) and between c and b over the first seconds of
//! the reference scenario, and FMU states covering the extra bodies and gears. Slow in debug:
//! run with `--release`.

use std::path::PathBuf;

use model_description::description::VariableType;
use model_description::export::{Context, Logger, Model};

use fmu_ltd::{Scenario, Train};
use fmu_wagons::fmu::*;
use fmu_wagons::WagonGroupModel;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scenario_path() -> PathBuf {
    root().join("../fmu-ltd/resources/train4.toml")
}

/// A model on the source tree's data files in mode `rest` (1 external, 2 single_dof,
/// 3 big_masses), initialized at t = 0.
fn model(rest: i32, inner_gears: i32) -> WagonGroupModel {
    let ctx = Context {
        instance_name: "test".into(),
        resource_dir: None,
    };
    let log = Logger::silent();
    let mut m = WagonGroupModel::instantiate(&ctx, &log).unwrap();
    let wagon = root().join("resources/wagon.toml");
    m.set_string(VR_WAGON_FILE, wagon.to_str().unwrap())
        .unwrap();
    m.set_string(VR_SCENARIO_FILE, scenario_path().to_str().unwrap())
        .unwrap();
    m.set_integer(VR_REST_OF_TRAIN, rest).unwrap();
    m.set_integer(VR_INNER_GEARS, inner_gears).unwrap();
    m.setup_experiment(0.0, None).unwrap();
    m.enter_initialization(&log).unwrap();
    m
}

/// One communication point: time, wagon 120's speed, the boundary forces (front, rear).
type Row = [f64; 4];

fn row(m: &mut WagonGroupModel, t: f64) -> Row {
    [
        t,
        m.get_real(VR_FRONT_V).unwrap(),
        m.get_real(VR_BOUNDARY_FRONT_FORCE).unwrap(),
        m.get_real(VR_BOUNDARY_REAR_FORCE).unwrap(),
    ]
}

const H: f64 = 1e-3;

/// Run mode b or c from t = 0 for `steps` communication steps of 1 ms.
fn run_inside(rest: i32, inner_gears: i32, steps: usize) -> Vec<Row> {
    let log = Logger::silent();
    let mut m = model(rest, inner_gears);
    m.exit_initialization(&log).unwrap();
    let mut out = vec![row(&mut m, 0.0)];
    for k in 0..steps {
        let t = k as f64 * H;
        m.do_step(t, H, &log).unwrap();
        out.push(row(&mut m, t + H));
    }
    out
}

/// Strategy a: TrainLTD alone (standalone, its own 1 ms step limit), its boundary forces and
/// neighbour pivots at each communication point driving the group in external mode over the
/// next step (as `railcosim strategy a` and fmpy's input table do).
fn run_strategy_a(steps: usize) -> Vec<Row> {
    let log = Logger::silent();
    let sc = Scenario::load(&scenario_path()).unwrap();
    let mut train = Train::new(&sc, false, 0.0, None);
    let (gr, gf) = (train.group_rear, train.group_front);
    let mut m = model(1, 1);
    let set_inputs = |m: &mut WagonGroupModel, tr: &Train| {
        let st = &tr.state;
        let (fs, fy) = tr.pivot(gf + 1, false);
        let (rs, ry) = tr.pivot(gr - 1, true);
        for (vr, x) in [
            (VR_FRONT_FORCE, st.f_coupler[gf]),
            (VR_REAR_FORCE, st.f_coupler[gr - 1]),
            (VR_FRONT_NEIGHBOUR_S, fs),
            (VR_FRONT_NEIGHBOUR_Y, fy),
            (VR_REAR_NEIGHBOUR_S, rs),
            (VR_REAR_NEIGHBOUR_Y, ry),
        ] {
            m.set_real(vr, x).unwrap();
        }
    };
    set_inputs(&mut m, &train);
    m.exit_initialization(&log).unwrap();
    let mut out = vec![row(&mut m, 0.0)];
    for k in 0..steps {
        let t = k as f64 * H;
        set_inputs(&mut m, &train);
        m.do_step(t, H, &log).unwrap();
        train
            .advance(H, fmu_ltd::fmu::DEFAULT_MAX_STEP)
            .expect("train step");
        out.push(row(&mut m, t + H));
    }
    out
}

/// The model size comes from the assembly: 44 multibody bodies (248 coordinates) plus 239
/// single vehicles (b) or 9 lumped blocks (c), one coordinate each: 283 / 487 and 53 / 257
/// (validation.md, "Model size"), read through the FMU's `bodies` and `dofs`.
#[test]
fn bodies_and_dofs_are_counted_from_the_assembled_model() {
    for (rest, bodies, dofs) in [(2, 283, 487), (3, 53, 257)] {
        let mut m = model(rest, 1);
        let g = m.group().unwrap();
        let extra = g.rest.as_ref().unwrap().len();
        assert_eq!(g.body_count(), g.bodies.len() + extra);
        assert_eq!(g.coordinates(), g.dofs + extra);
        assert_eq!(
            (g.bodies.len(), g.dofs, extra),
            (44, 248, bodies as usize - 44)
        );
        assert_eq!(m.get_integer(VR_BODIES).unwrap(), bodies);
        assert_eq!(m.get_integer(VR_DOFS).unwrap(), dofs);
    }
}

/// The start is the whole train's quasi-static state: the boundary forces at t = 0 and just
/// after (the first 20 ms, shorter than any gear's period of ~0.1 s) stay within 0.2 % or
/// 500 N of the LTD's initial coupler 120 / 116 forces (a start off the equilibrium rings at
/// once, by tens of kN: a neighbour pivot left on the centreline, 0.87 m below the group's,
/// dropped them by 64 kN in 20 ms); wagon 120 keeps the initial speed within 1e-3 m/s.
#[test]
fn b_and_c_start_at_the_trains_quasi_static_forces() {
    let sc = Scenario::load(&scenario_path()).unwrap();
    let train = Train::new(&sc, false, 0.0, None);
    let (gr, gf) = (train.group_rear, train.group_front);
    let (f_front, f_rear) = (train.state.f_coupler[gf], train.state.f_coupler[gr - 1]);
    let v0 = train.state.v[gf];
    for rest in [2, 3] {
        let rows = run_inside(rest, 1, 20);
        for r in &rows {
            let tol = |f: f64| (0.002 * f.abs()).max(500.0);
            assert!(
                (r[2] - f_front).abs() < tol(f_front) && (r[3] - f_rear).abs() < tol(f_rear),
                "mode {rest}, t = {}: boundary {} / {} N vs the LTD's {f_front} / {f_rear} N",
                r[0],
                r[2],
                r[3]
            );
            assert!((r[1] - v0).abs() < 1e-3, "t {}: v {}", r[0], r[1]);
        }
        println!(
            "mode {rest}: t=0+ boundary {:.0} / {:.0} N vs LTD {f_front:.0} / {f_rear:.0} N",
            rows[1][2], rows[1][3]
        );
    }
}

/// Strategy c with series inner gears: the boundary couplers are, like every joint between
/// blocks, the real gear in series with the inner gears of the neighbour block that face the
/// group (train4.toml's `series_front` of the block ending at vehicle 116: 14 of its 28, so 15
/// gears between the group's pivot and that block; the remote locomotive ahead has none, so 1).
/// N equal gears at one force deflect N times one gear's loaded extension at that force: at the
/// start (quasi-static, every gear on its loading envelope) the coupler's extension is N times
/// the loaded extension at its force (1e-9 m: the placing solves the extension to 1e-12 m and the
/// envelope's inverse is exact within a linear segment), of which the 3-D line between the
/// pivots holds one gear's; with rigid inner gears N = 1. Without the block's gears in the boundary
/// coupler the block would be rigid on the side facing the group, the coupler next to the
/// compared boundary force 15 times too stiff. The start stays at the train's forces as b's does.
#[test]
fn c_series_boundary_couplers_hold_the_neighbour_blocks_gears() {
    let sc = Scenario::load(&scenario_path()).unwrap();
    let train = Train::new(&sc, false, 0.0, None);
    let bm = sc.big_masses("train4.toml").unwrap();
    // Vehicle numbers from 1: the group's rear neighbour is number group_rear (0-based gr - 1).
    let (gr, gf) = (train.group_rear, train.group_front);
    let behind = bm.blocks.iter().find(|b| b.last == gr).unwrap();
    let ahead = bm.blocks.iter().find(|b| b.first == gf + 2).unwrap();
    let series = [1 + ahead.series_rear, 1 + behind.series_front];
    assert_eq!(
        series,
        [1, 15],
        "the reference split: half of the 28 inner gears of 88..116"
    );
    let log = Logger::silent();
    for inner in [1, 2] {
        let mut m = model(3, inner);
        m.exit_initialization(&log).unwrap();
        let rest = m.group().unwrap().rest.as_ref().unwrap();
        for (which, &gears) in series.iter().enumerate() {
            let n = if inner == 2 { gears } else { 1 };
            let f = rest.boundary_force[which];
            let x = rest.boundary_extension[which];
            let line = rest.boundary_line_extension[which];
            let x1 = train.gear.loaded_extension(f);
            println!(
                "inner {inner}, boundary {which}: {f:.0} N, extension {x:.6} m = {:.3} x {x1:.6} m, line {line:.6} m",
                x / x1
            );
            assert!(f.abs() > 5e4, "a loaded coupler: {f} N");
            assert!(
                (x - n as f64 * x1).abs() < 1e-9,
                "inner gears {inner}, boundary coupler {which}: extension {x} m, expected {n} x {x1} m"
            );
            // The 3-D line between the pivots is one gear (its length b's at the same force, so
            // the coupler's angle and lateral component are b's); the inner gears lie along the
            // track inside the block.
            assert!(
                (line - x1).abs() < 1e-9,
                "inner gears {inner}, boundary coupler {which}: the line holds {line} m, one gear {x1} m"
            );
        }
    }
    let (f_front, f_rear) = (train.state.f_coupler[gf], train.state.f_coupler[gr - 1]);
    for r in run_inside(3, 2, 20) {
        let tol = |f: f64| (0.002 * f.abs()).max(500.0);
        assert!(
            (r[2] - f_front).abs() < tol(f_front) && (r[3] - f_rear).abs() < tol(f_rear),
            "c series, t = {}: boundary {} / {} N vs the LTD's {f_front} / {f_rear} N",
            r[0],
            r[2],
            r[3]
        );
    }
}

/// Strategy b against strategy a over the first 3 s of the reference scenario (tangent track,
/// the run-in of the notch schedule): the same train, the group's boundary couplers integrated
/// with it (b) or driven by TrainLTD's (a). They differ by the integrators (0.1 ms sub-steps in
/// the group against the LTD's 1 ms; one step of delay in a's inputs) and by the coupler
/// direction (point to point in b, tangential in a: on tangent track the same line). Over
/// these 3 s the forces change by a few kN/s, so one 1 ms step of input delay is worth a few
/// N: wagon 120's speed within 1e-4 m/s, the boundary forces within 0.5 % of their peak
/// (observed: 3.5e-6 m/s, 15 N and 21 N).
#[test]
fn b_agrees_with_strategy_a_on_the_first_seconds() {
    let steps = 3000;
    let a = run_strategy_a(steps);
    let b = run_inside(2, 1, steps);
    let peak = |k: usize| a.iter().map(|r| r[k].abs()).fold(0.0, f64::max);
    let (pf, pr) = (peak(2), peak(3));
    let mut worst = [0.0f64; 3];
    for (ra, rb) in a.iter().zip(&b) {
        worst[0] = worst[0].max((ra[1] - rb[1]).abs());
        worst[1] = worst[1].max((ra[2] - rb[2]).abs());
        worst[2] = worst[2].max((ra[3] - rb[3]).abs());
    }
    println!(
        "b vs a over 3 s: speed {:.2e} m/s, front force {:.0} N (peak {pf:.0}), rear {:.0} N (peak {pr:.0})",
        worst[0], worst[1], worst[2]
    );
    assert!(worst[0] < 1e-4, "speed differs by {} m/s", worst[0]);
    assert!(worst[1] < 0.005 * pf, "front force {}", worst[1]);
    assert!(worst[2] < 0.005 * pr, "rear force {}", worst[2]);
}

/// Strategy c (rigid and series inner gears) against b over the first 3 s: lumping changes the
/// train's internal dynamics far from the group, not the momentum balance, so wagon 120's speed
/// stays within 0.01 m/s of b's (validation's coupling tolerance), and the boundary forces keep
/// the order of b's (within 10 % of b's peak: about twice the rigid blocks' observed share). Observed:
/// rigid 1.5e-3 m/s, 9.4 kN (5.5 %); series (the boundary coupler 116 with its 15 gears)
/// 8.7e-4 m/s, 4.2 kN (2.5 %): the series gears keep the train's compliance.
#[test]
fn c_agrees_with_b_on_the_first_seconds() {
    let steps = 3000;
    let b = run_inside(2, 1, steps);
    let peak = |k: usize| b.iter().map(|r| r[k].abs()).fold(0.0, f64::max);
    for inner in [1, 2] {
        let c = run_inside(3, inner, steps);
        let mut worst = [0.0f64; 3];
        for (rb, rc) in b.iter().zip(&c) {
            for k in 0..3 {
                worst[k] = worst[k].max((rb[k + 1] - rc[k + 1]).abs());
            }
        }
        println!(
            "c (inner gears {inner}) vs b over 3 s: speed {:.2e} m/s, front {:.0} N, rear {:.0} N (b's peaks {:.0} / {:.0} N)",
            worst[0],
            worst[1],
            worst[2],
            peak(2),
            peak(3)
        );
        assert!(worst[0] < 0.01, "speed {}", worst[0]);
        assert!(worst[1] < 0.1 * peak(2), "front force {}", worst[1]);
        assert!(worst[2] < 0.1 * peak(3), "rear force {}", worst[2]);
    }
}

/// FMU states cover the rest of the train: save in mode b (and c) after 50 ms, run 30 ms,
/// restore from the serialized bytes, run again: every output the same bit for bit.
#[test]
fn states_with_the_rest_of_the_train_restore_bit_for_bit() {
    let log = Logger::silent();
    let table = WagonGroupModel::variables().unwrap();
    let outputs: Vec<u32> = table
        .variables()
        .iter()
        .filter(|v| {
            v.name.contains(".force")
                || v.name.ends_with(".s")
                || v.name.ends_with(".v")
                || v.name.ends_with(".Q")
        })
        .filter(|v| matches!(v.kind, VariableType::Real { .. }))
        .map(|v| v.value_reference)
        .collect();
    for rest in [2, 3] {
        let mut m = model(rest, 2);
        m.exit_initialization(&log).unwrap();
        let mut t = 0.0;
        for _ in 0..50 {
            m.do_step(t, H, &log).unwrap();
            t += H;
        }
        let mut bytes = Vec::new();
        WagonGroupModel::serialize_state(&m.save_state(), &mut bytes);
        let t_saved = t;
        let all = |m: &mut WagonGroupModel| -> Vec<u64> {
            outputs
                .iter()
                .map(|&r| m.get_real(r).unwrap().to_bits())
                .collect()
        };
        let mut first = Vec::new();
        for _ in 0..30 {
            m.do_step(t, H, &log).unwrap();
            t += H;
            first.push(all(&mut m));
        }
        let restored = m.deserialize_state(&bytes).unwrap();
        m.restore_state(&restored);
        t = t_saved;
        for (n, r) in first.iter().enumerate() {
            m.do_step(t, H, &log).unwrap();
            t += H;
            assert!(
                all(&mut m) == *r,
                "mode {rest}: restored run differs at step {n}"
            );
        }
    }
}
