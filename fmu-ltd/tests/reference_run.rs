//! The 260 s reference run (standalone): initial state, no spurious oscillation, energy balance,
//! the orientation of train4.md (both curves inside the window, tension under traction,
//! compression under dynamic brake). One run is shared by the tests of this file.

mod common;

use std::sync::OnceLock;

use fmu_ltd::energy::EnergyReport;
use fmu_ltd::Train;

const MAX_STEP: f64 = fmu_ltd::fmu::DEFAULT_MAX_STEP;
const DT_OUT: f64 = 0.1;

struct Run {
    /// (t, coupler forces) every 0.1 s from t = 0.1 s.
    forces: Vec<(f64, Vec<f64>)>,
    /// (t, s and v of the group's rear and front) every 0.1 s.
    group: Vec<[f64; 5]>,
    e0: EnergyReport,
    e1: EnergyReport,
    group_front: usize,
    group_rear: usize,
}

fn run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        let sc = common::reference();
        let mut t = Train::new(&sc, false, 0.0, None);
        let e0 = t.energy_report();
        let mut forces = Vec::new();
        let mut group = Vec::new();
        let (r, f) = (t.group_rear, t.group_front);
        for k in 1..=2600 {
            t.advance(DT_OUT, MAX_STEP).expect("step");
            let tk = k as f64 * DT_OUT;
            forces.push((tk, t.state.f_coupler.clone()));
            group.push([tk, t.state.s[r], t.state.v[r], t.state.s[f], t.state.v[f]]);
        }
        Run {
            forces,
            group,
            e0,
            e1: t.energy_report(),
            group_front: f,
            group_rear: r,
        }
    })
}

#[test]
fn initial_state_is_the_quasi_static_distribution() {
    let sc = common::reference();
    let mut t = Train::new(&sc, false, 0.0, None);
    // t = 0: within 0.5 % or 1 kN (validation.md); the solver converges to 1e-13 m.
    let qs = common::quasi_static(&t);
    let (w, c) = common::worst_ratio(&t.state.f_coupler, &qs, 0.005, 1e3);
    assert!(
        w <= 1.0,
        "t = 0: coupler {} at {} N vs {} N",
        c + 1,
        t.state.f_coupler[c],
        qs[c]
    );
    // The gears sit on the loading envelope and all speeds are the initial speed.
    assert!(t.state.v.iter().all(|&v| v == 18.5));
    let f_front = t.state.f_coupler[t.group_front];
    assert!(
        f_front > 100e3 && f_front < 300e3,
        "group front force at t = 0: {f_front} N (orientation ~ +175 kN)"
    );
    // t = 1 s: within 2 % or 2 kN of the quasi-static distribution recomputed at 1 s, where
    // that distribution applies. It assumes every vehicle accelerates alike; in the first
    // second the wagons entering and leaving curve 1 change their own curving resistance (the
    // quasi-static force between the transitions grows at 0.7 g (m / L) v / R = 7.9 kN/s), and
    // the train redistributes such a local change only at its wave speed (c = L sqrt(k / m):
    // 124 m/s on the 18 MN/m loading slope, 409 m/s on the locked branch, i.e. < 40 vehicles in
    // 1 s). So: couplers with no vehicle within 40 positions whose own forces changed by more
    // than 10 N must meet the plain tolerance; every other coupler must stay within the
    // tolerance plus the total change of the vehicles' own forces in that second (no ringing: a
    // start from zero force would be off by the ~200 kN of the distribution itself).
    let e0: Vec<f64> = (0..t.n).map(|i| t.external_force(i)).collect();
    t.advance(1.0, MAX_STEP).unwrap();
    let qs1 = common::quasi_static(&t);
    let de: Vec<f64> = (0..t.n)
        .map(|i| (t.external_force(i) - e0[i]).abs())
        .collect();
    // The uniform speed change moves every resistance a little; count it once per vehicle.
    let local: Vec<bool> = de.iter().map(|d| *d > 10.0).collect();
    let total_change: f64 = de.iter().sum();
    let mut strict = 0;
    #[allow(clippy::needless_range_loop)] // c indexes three arrays and a window
    for c in 0..qs1.len() {
        let f = t.state.f_coupler[c];
        let tol = (0.02 * qs1[c].abs()).max(2e3);
        let near = (c.saturating_sub(40)..(c + 41).min(t.n)).any(|j| local[j]);
        if near {
            assert!(
                (f - qs1[c]).abs() <= tol + total_change,
                "t = 1 s: coupler {} at {f} N vs {} N (+ {total_change} N)",
                c + 1,
                qs1[c]
            );
        } else {
            strict += 1;
            assert!(
                (f - qs1[c]).abs() <= tol,
                "t = 1 s: coupler {} at {f} N vs {} N",
                c + 1,
                qs1[c]
            );
        }
    }
    println!("t = 1 s: {strict} of {} couplers under the plain tolerance; total change of own forces {total_change:.0} N", qs1.len());
    assert!(
        strict >= 60,
        "too few couplers away from the curve transitions ({strict})"
    );
}

#[test]
fn initial_state_against_an_independent_quasi_static_calculation() {
    // The distribution at t = 0 from the data alone (not from the model's per-vehicle forces):
    // every vehicle's own force at 18.5 m/s from the scenario's formulas (traction at notch 8:
    // min(P8 / v, F8) per locomotive; running resistance c0 + c1 V + c2 V^2 + (d0 + d1 V + d2
    // V^2) / q0 N/kN, the locomotives' powered one; curving 0.7 m g x mean |curvature| over the
    // vehicle, the curvature of curve 1 integrated numerically from its segments; level track),
    // then a = sum E / sum m_eff and F_c = sum over i <= c of (m_eff,i a - E_i). Only the
    // positions are the model's.
    let sc = common::reference();
    let t = Train::new(&sc, false, 0.0, None);
    let g = sc.environment.gravity;
    let v = 18.5;
    let kmh = v * 3.6;
    let kappa = |s: f64| -> f64 {
        if s <= 28_000.0 || s >= 28_400.0 {
            0.0
        } else if s < 28_050.0 {
            (s - 28_000.0) / 50.0 / 200.0
        } else if s <= 28_350.0 {
            1.0 / 200.0
        } else {
            (28_400.0 - s) / 50.0 / 200.0
        }
    };
    let names: Vec<&str> = sc.vehicle_names().collect();
    let mut e = Vec::new();
    let mut m_eff = Vec::new();
    for (i, name) in names.iter().enumerate() {
        let vt = &sc.vehicle[*name];
        let q0 = vt.mass / vt.axles as f64 / 1000.0;
        let r = vt.resistance_powered.as_ref().unwrap_or(&vt.resistance);
        let c = |k: usize| r.coefficients[k] + r.per_axle_load_coefficients[k] / q0;
        let running = (c(0) + c(1) * kmh + c(2) * kmh * kmh) * 1e-3 * vt.mass * g;
        let (s, half) = (t.state.s[i], 0.5 * vt.length);
        let n = 400;
        let mean_kappa = (0..n)
            .map(|j| kappa(s - half + (j as f64 + 0.5) * 2.0 * half / n as f64))
            .sum::<f64>()
            / n as f64;
        let curving =
            sc.environment.curving_resistance_coefficient * 1e-3 * vt.mass * g * mean_kappa;
        let traction = match &vt.traction {
            Some(name) => {
                let tr = &sc.traction[name];
                (tr.notch_power[7] / v).min(tr.notch_max_effort[7])
            }
            None => 0.0,
        };
        e.push(traction - running - curving);
        m_eff.push(vt.mass + vt.rotating_mass);
    }
    let a = e.iter().sum::<f64>() / m_eff.iter().sum::<f64>();
    let mut acc = 0.0;
    let mut worst: f64 = 0.0;
    for c in 0..t.n - 1 {
        acc += m_eff[c] * a - e[c];
        let f = t.state.f_coupler[c];
        // validation.md: 0.5 % or 1 kN. The midpoint rule over 400 points integrates the
        // transitions' linear curvature exactly except at the segment ends inside a vehicle
        // (< 1e-4 of its curving force).
        worst = worst.max((f - acc).abs());
        assert!(
            (f - acc).abs() <= (0.005 * acc.abs()).max(1e3),
            "coupler {}: {f} N vs independent {acc} N",
            c + 1
        );
    }
    println!("t = 0: worst coupler difference from the independent calculation {worst:.3e} N");
    // Beyond validation.md's tolerance: the same formulas coded independently agree to the
    // midpoint rule's error on the curving force (4e-4 N found), so 1 N would catch a wrong
    // resistance, rotating mass or traction term that the 1 kN band could hide.
    assert!(worst < 1.0, "worst difference {worst} N");
    // The distribution is not trivial: tension at the group front about +175 kN.
    assert!(t.state.f_coupler[t.group_front] > 100e3);
}

/// The t = 1 s check above tells a quasi-static start from one that rings: the same train
/// started with every gear at zero force (centred in its slack) fails it by far.
#[test]
fn a_start_from_zero_force_fails_the_initial_state_check() {
    let sc = common::reference();
    let mut t = Train::new(&sc, false, 0.0, None);
    let r = t.initial_vehicle;
    for c in r..t.n - 1 {
        t.state.s[c + 1] = t.state.s[c] + t.rest[c];
    }
    for c in (0..r).rev() {
        t.state.s[c] = t.state.s[c + 1] - t.rest[c];
    }
    for g in t.state.gears.iter_mut() {
        *g = Default::default();
    }
    t.compute_forces(0.0);
    t.advance(1.0, MAX_STEP).unwrap();
    let qs1 = common::quasi_static(&t);
    let worst = t
        .state
        .f_coupler
        .iter()
        .zip(&qs1)
        .map(|(f, q)| (f - q).abs())
        .fold(0.0, f64::max);
    println!(
        "zero-force start: worst deviation at 1 s {:.1} kN",
        worst / 1e3
    );
    // Far beyond the 2 kN + 15.8 kN the quasi-static start stays within.
    assert!(worst > 50e3, "a ringing start deviates by only {worst} N");
}

#[test]
fn no_spurious_oscillation_between_20_and_100_s() {
    let r = run();
    let rows: Vec<&(f64, Vec<f64>)> = r
        .forces
        .iter()
        .filter(|(t, _)| *t >= 20.0 - 1e-9 && *t <= 100.0 + 1e-9)
        .collect();
    let n_c = rows[0].1.len();
    let half = (5.0 / DT_OUT).round() as usize; // 10 s centred window
    let mut worst = (0.0, 0, 0.0, 0.0);
    for c in 0..n_c {
        let f: Vec<f64> = rows.iter().map(|(_, v)| v[c]).collect();
        let mut dev = Vec::new();
        for k in half..f.len() - half {
            let mean = f[k - half..=k + half].iter().sum::<f64>() / (2 * half + 1) as f64;
            dev.push(f[k] - mean);
        }
        let sd = (dev.iter().map(|d| d * d).sum::<f64>() / dev.len() as f64).sqrt();
        let mean_mag = f.iter().map(|x| x.abs()).sum::<f64>() / f.len() as f64;
        let limit = (0.05 * mean_mag).max(10e3);
        let ratio = sd / limit;
        if ratio > worst.0 {
            worst = (ratio, c, sd, limit);
        }
    }
    println!(
        "worst coupler {}: sd {:.1} N, limit {:.1} N",
        worst.1 + 1,
        worst.2,
        worst.3
    );
    assert!(
        worst.0 < 1.0,
        "coupler {}: sd {} N >= {} N",
        worst.1 + 1,
        worst.2,
        worst.3
    );
}

#[test]
fn energy_balance_over_the_reference_run() {
    let r = run();
    let (e0, e1) = (&r.e0, &r.e1);
    let residual = e1.residual(e0);
    println!(
        "{e1:?}\nresidual {residual} J, potential change {} J vs grade work {} J",
        e1.potential - e0.potential,
        e1.grade_work
    );
    assert!(e1.traction > 1e9, "traction work {} J", e1.traction);
    assert!(
        e1.dynamic_brake > 1e8,
        "dynamic brake work {} J",
        e1.dynamic_brake
    );
    assert!(e1.gear_dissipated >= 0.0);
    // validation.md: within 1e-4 of the traction work.
    assert!(
        residual.abs() < 1e-4 * e1.traction,
        "residual {residual} J vs traction work {} J",
        e1.traction
    );
}

#[test]
fn both_curves_inside_the_window_with_the_right_force_signs() {
    let r = run();
    // Wagon 120 (group front) enters curve 1 (km 28.0) under traction and the last group wagon
    // (117) leaves curve 2 (km 32.4 plus half a wagon) before 260 s.
    let in_c1: Vec<f64> = r
        .group
        .iter()
        .filter(|g| g[3] > 28000.0 && g[3] < 28400.0)
        .map(|g| g[0])
        .collect();
    let in_c2: Vec<f64> = r
        .group
        .iter()
        .filter(|g| g[3] > 32000.0 && g[3] < 32400.0)
        .map(|g| g[0])
        .collect();
    assert!(!in_c1.is_empty() && !in_c2.is_empty());
    let (c1a, c1b) = (in_c1[0], *in_c1.last().unwrap());
    let (c2a, c2b) = (in_c2[0], *in_c2.last().unwrap());
    println!("wagon 120 in curve 1: {c1a:.1}-{c1b:.1} s; in curve 2: {c2a:.1}-{c2b:.1} s");
    assert!(c1b < 110.0, "curve 1 under full traction");
    assert!(c2a > 150.0, "curve 2 under dynamic brake");
    let last = r.group.last().unwrap();
    assert!(
        last[1] - 5.25 > 32400.0,
        "wagon 117 clears curve 2 by 260 s (at {})",
        last[1]
    );
    // The group front force: tension while in curve 1, compression while in curve 2.
    let f = r.group_front;
    let front: Vec<(f64, f64)> = r.forces.iter().map(|(t, v)| (*t, v[f])).collect();
    assert!(front
        .iter()
        .filter(|(t, _)| *t >= c1a && *t <= c1b)
        .all(|(_, x)| *x > 0.0));
    assert!(front
        .iter()
        .filter(|(t, _)| *t >= c2a && *t <= c2b)
        .all(|(_, x)| *x < 0.0));
    let rear = r.group_rear - 1;
    let maxima = |lo: usize, hi: usize| {
        r.forces.iter().fold((0.0f64, 0.0f64), |(mx, mn), (_, v)| {
            let seg = &v[lo..hi];
            (
                mx.max(seg.iter().cloned().fold(f64::MIN, f64::max)),
                mn.min(seg.iter().cloned().fold(f64::MAX, f64::min)),
            )
        })
    };
    for (name, lo, hi) in [
        ("1-120 (rear half)", 0, 120),
        ("121-241 (front half)", 120, 241),
        ("242 (head locos)", 241, 242),
    ] {
        let (mx, mn) = maxima(lo, hi);
        println!(
            "couplers {name}: max tension {:.1} kN, max compression {:.1} kN",
            mx / 1e3,
            -mn / 1e3
        );
        // Plausible: below the gear's solid-stop force (1352 kN) for this gentle run.
        assert!(mx < 1352.3e3 && -mn < 1352.3e3);
    }
    let _ = rear;
}

/// FNV-1a over the bits of every recorded output (coupler forces, group s and v).
fn outputs_digest(r: &Run) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for (t, f) in &r.forces {
        eat(*t);
        f.iter().for_each(|&x| eat(x));
    }
    r.group.iter().flatten().for_each(|&x| eat(x));
    h
}

#[test]
fn reference_outputs_unchanged_bit_for_bit() {
    // The digest of the 260 s run's outputs: a refactoring of the train's force path that
    // changes any output in any bit fails here. Recorded before `DraftGear::update` became
    // `evaluate` + commit (0x0567bc91685582bb, commit 456ece4, which the split reproduced),
    // then re-recorded deliberately for each change that moves the run: the unloading
    // envelope's 18.8 mm -> 48.0 kN point (0x0d9f926940989829), the pivot-to-pivot chord at
    // couplers 116 and 120.
    let d = outputs_digest(run());
    println!("outputs digest {d:#018x}");
    assert_eq!(
        d, 0xb96e_430b_77dc_b489,
        "reference outputs changed: digest {d:#018x}"
    );
}
