//! A fixed workload for instruction-count profiles of the group's force evaluation (callgrind
//! counts instructions, which is repeatable on a busy machine where criterion's times are not).
//!
//! `prepare FILE`: run the benchmark's 6 s from the tangent at 27.99 km into the 200 m curve and
//! write the state (q, u, hidden state) to FILE. `run FILE N [wait]`: read it and run N
//! full evaluations, then N 0.1 ms steps (`wait`: after loading, wait for a line on stdin, so
//! that instrumentation can be switched on only for the measured part; see `tools/callgrind-group`).
//!
//! `cargo run --release -p fmu-wagons --example group_profile -- prepare /tmp/curve.state`
//!
//! `GROUP_PROFILE_WAGON=path/to/wagon.toml` loads another wagon data file (e.g. a copy beside the
//! shipped one with a setting changed, for a before/after on the same state).

use std::hint::black_box;
use std::path::PathBuf;

use fmu_wagons::dynamics::integrator::SemiImplicitEuler;
use fmu_wagons::group::{SolverSettings, WagonGroup};

fn load() -> (WagonGroup, SolverSettings) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let wagon = std::env::var_os("GROUP_PROFILE_WAGON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("resources/wagon.toml"));
    let (mut g, solver) = WagonGroup::load(&wagon, &root.join("../fmu-ltd/resources/train4.toml"))
        .expect("the wagon data loads");
    g.inputs.front_force = 25_000.0;
    (g, solver)
}

#[inline(never)]
fn evaluations(g: &mut WagonGroup, q: &[f64], u: &[f64], a: &mut [f64], n: usize) {
    for _ in 0..n {
        g.evaluate(black_box(6.0), q, u, a).expect("evaluation");
    }
}

#[inline(never)]
fn step_evaluations(g: &mut WagonGroup, q: &mut [f64], u: &mut [f64], n: usize) {
    let mut integ = SemiImplicitEuler::new(g.dofs);
    for k in 0..n {
        integ
            .advance(g, 6.0 + k as f64 * 1e-4, 1e-4, 1e-4, q, u)
            .expect("step");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("prepare") => {
            let (mut g, solver) = load();
            let st = g
                .quasi_static(27_990.0, 18.5, &solver)
                .expect("quasi-static");
            let (mut q, mut u) = (st.q, st.u);
            let mut integ = SemiImplicitEuler::new(g.dofs);
            for k in 0..6000 {
                integ
                    .advance(
                        &mut g,
                        k as f64 * 1e-3,
                        1e-3,
                        solver.max_step,
                        &mut q,
                        &mut u,
                    )
                    .expect("step");
            }
            let h = g.hidden_state().values();
            let line = |v: &[f64]| {
                v.iter()
                    .map(|x| format!("{x:e}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            let text = format!("{}\n{}\n{}\n", line(&q), line(&u), line(&h));
            std::fs::write(&args[2], text).expect("write the state");
        }
        Some("run") => {
            let text = std::fs::read_to_string(&args[2]).expect("read the state");
            let n: usize = args[3].parse().expect("N");
            let rows: Vec<Vec<f64>> = text
                .lines()
                .map(|l| l.split(' ').map(|x| x.parse().expect("a number")).collect())
                .collect();
            let (mut g, _) = load();
            let (mut q, mut u) = (rows[0].clone(), rows[1].clone());
            let mut h = g.hidden_state();
            h.set_values(&rows[2]).expect("same shape");
            g.set_hidden_state(&h);
            if args.get(4).map(String::as_str) == Some("wait") {
                // Loading (the contact table) is slow under valgrind: run it uninstrumented
                // (`--instr-atstart=no`) and switch on with `callgrind_control -i on` here.
                println!("ready");
                let mut line = String::new();
                std::io::stdin()
                    .read_line(&mut line)
                    .expect("a line on stdin");
            }
            let mut a = vec![0.0; g.dofs];
            evaluations(&mut g, &q, &u, &mut a, n);
            let y: f64 = g.wheel_forces.iter().map(|w| w.force[1]).sum();
            println!(
                "sum of wheelset lateral forces {y:.6e} N, a[0] {:.6e}",
                a[0]
            );
            step_evaluations(&mut g, &mut q, &mut u, n);
            // Every wheel's Y and Q (N) after the steps, to compare two builds' results.
            for (k, w) in g.wheel_forces.iter().enumerate() {
                for (side, wheel) in ["left", "right"].iter().zip(&w.wheels) {
                    println!(
                        "wheelset {k:2} {side:5} Y {:.9e} Q {:.9e}",
                        wheel.lateral, wheel.vertical
                    );
                }
            }
        }
        _ => eprintln!("usage: group_profile prepare FILE | run FILE N"),
    }
}
