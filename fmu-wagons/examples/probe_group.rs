//! Scratch probe (to be removed): runs the group from its quasi-static state.
use fmu_wagons::dynamics::integrator::SemiImplicitEuler;
use fmu_wagons::group::WagonGroup;
use std::path::PathBuf;
fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let (s0, v, tend, h) = (args[0], args[1], args[2], args[3]);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let (mut g, solver) = WagonGroup::load(
        &root.join("resources/wagon.toml"),
        &root.join("../fmu-ltd/resources/train4.toml"),
    )
    .unwrap();
    g.inputs.front_force = args.get(4).copied().unwrap_or(0.0);
    let st = g.quasi_static(s0, v, &solver).unwrap();
    eprintln!("static: {} it, a = {}", st.iterations, st.acceleration);
    let (mut q, mut u) = (st.q.clone(), st.u.clone());
    if let Some(&dy) = args.get(5) {
        let o = g.bodies[7].offset;
        q[o + 1] += dy;
    }
    let mut integ = SemiImplicitEuler::new(g.dofs);
    let dt = 1e-3;
    let n = (tend / dt).round() as usize;
    let t0 = std::time::Instant::now();
    for k in 0..n {
        let t = k as f64 * dt;
        if let Err(e) = integ.advance(&mut g, t, dt, h, &mut q, &mut u) {
            eprintln!("t {t}: {e}");
            break;
        }
        if k == 70000000 {
            for b in [0usize, 1, 3, 7] {
                let br = g.breakdown(t, &q, &u, b).unwrap();
                println!("body {}", g.bodies[b].describe(120));
                for (n, f, m) in br {
                    println!(
                        "   {n:32} F ({:10.1} {:10.1} {:10.1}) M ({:10.1} {:10.1} {:10.1})",
                        f.x, f.y, f.z, m.x, m.y, m.z
                    );
                }
            }
        }
        if k % 100 == 99 || (k % 1000 == 0) {
            let w = &g.wheel_forces[0].wheels;
            let o = g.bodies[7].offset;
            let oc = g.bodies[0].offset;
            println!(
                "{:.2} s {:.3} v {:.4} ws1 y {:.3}mm yaw {:.3}mrad QL {:.1} QR {:.1} YL {:.1} YR {:.1} cb y {:.2}mm roll {:.2}mrad k {:.5}",
                t + dt, q[oc], u[oc], q[o + 1] * 1e3, q[o + 4] * 1e3, w[0].vertical / 1e3, w[1].vertical / 1e3,
                w[0].lateral / 1e3, w[1].lateral / 1e3, q[oc + 1] * 1e3, q[oc + 3] * 1e3, g.kinematics()[7].frame.curvature
            );
            println!("   ws1 z {:.4}mm roll {:.4}mrad rolldot {:.4} ydot {:.4} sf y {:.3}mm bol y {:.3}mm", (q[o+2]-0.4826)*1e3, q[o+3]*1e3, u[o+3], u[o+1], (q[g.bodies[3].offset+1]-1.098)*1e3, q[g.bodies[1].offset+1]*1e3);
        }
    }
    eprintln!("wall {:?} for {tend} s", t0.elapsed());
}
