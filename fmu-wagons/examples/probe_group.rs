use fmu_wagons::group::WagonGroup;
use std::path::PathBuf;
fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let t0 = std::time::Instant::now();
    let (mut g, _solver) = WagonGroup::load(
        &root.join("resources/wagon.toml"),
        &root.join("../fmu-ltd/resources/train4.toml"),
    )
    .unwrap();
    eprintln!("load {:?}", t0.elapsed());
    let (q, u) = g.nominal_state(&[25000.0, 24989.5, 24979.0, 24968.5], 5.0);
    let mut a = vec![0.0; g.dofs];
    let t0 = std::time::Instant::now();
    for _ in 0..100 {
        let _ = g.evaluate(0.0, &q, &u, &mut a);
    }
    eprintln!(
        "eval {:?} per call; {:?}",
        t0.elapsed() / 100,
        g.evaluate(0.0, &q, &u, &mut a)
    );
    let mut solver = _solver;
    for it in [1usize, 3, 30] {
        solver.static_max_iterations = it;
        let t0 = std::time::Instant::now();
        let r = g.quasi_static(25_000.0, 5.0, &solver);
        eprintln!(
            "{it} iterations: {:?} {:?}",
            t0.elapsed(),
            r.as_ref()
                .map(|s| (s.residual, s.acceleration))
                .map_err(|e| e.to_string())
        );
    }
}
#[allow(dead_code)]
fn unused() {}
