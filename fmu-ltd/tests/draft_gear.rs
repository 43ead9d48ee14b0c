//! The draft-gear characteristic under prescribed displacement (validation.md, "Draft gear").

mod common;

use fmu_ltd::draft_gear::{DraftGear, GearState};

fn gear() -> DraftGear {
    DraftGear::from_data(&common::reference().draft_gear)
}

/// Piecewise-linear interpolation of (x, F) points (independent of the library's envelope).
fn interp(p: &[[f64; 2]], x: f64) -> f64 {
    for w in p.windows(2) {
        if x <= w[1][0] {
            return w[0][1] + (x - w[0][0]) * (w[1][1] - w[0][1]) / (w[1][0] - w[0][0]);
        }
    }
    let (a, b) = (p[p.len() - 2], p[p.len() - 1]);
    b[1] + (x - b[0]) * (b[1] - a[1]) / (b[0] - a[0])
}

/// Run x(t) = amp sin(2 pi t / period) for `cycles`; returns (x, F) samples.
fn cycle(g: &DraftGear, amp: f64, period: f64, cycles: usize, n_per: usize) -> Vec<(f64, f64)> {
    let mut st = GearState::default();
    let mut out = Vec::new();
    let w = 2.0 * std::f64::consts::PI / period;
    for k in 0..=cycles * n_per {
        let t = k as f64 * period / n_per as f64;
        let (x, xd) = (amp * (w * t).sin(), amp * w * (w * t).cos());
        out.push((x, g.update(&mut st, x, xd)));
    }
    out
}

fn loop_area(samples: &[(f64, f64)]) -> f64 {
    samples
        .windows(2)
        .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
        .sum()
}

#[test]
fn cyclic_displacement_gives_a_closed_loop_on_the_envelopes() {
    let data = common::reference().draft_gear;
    let g = gear();
    let amp = 0.08; // m, between the envelopes' knees and the travel
    let n_per = 20_000;
    // A slow cycle (100 s period): damping forces c x' <= 0.36e6 * 5e-3 = 1.8 kN, small.
    let s = cycle(&g, amp, 100.0, 2, n_per);
    for &(x, f) in &s {
        let a = x.abs();
        let (lo, hi) = if a <= data.loading[0][0] {
            (0.0, 0.0)
        } else {
            (interp(&data.unloading, a), interp(&data.loading, a))
        };
        // The clamp keeps |F| between the envelopes of the data (to rounding).
        assert!(
            f.abs() <= hi + 1e-6 && f.abs() >= lo - 1e-6,
            "x {x}: |F| {} outside [{lo}, {hi}]",
            f.abs()
        );
        assert!(f * x >= 0.0, "force and extension of the same sign");
    }
    // Loop area per cycle, both cycles equal (the loop closes) and positive.
    let a1 = loop_area(&s[..=n_per]);
    let a2 = loop_area(&s[n_per..]);
    assert!(a1 > 0.0);
    assert!((a1 - a2).abs() < 1e-6 * a1, "cycles differ: {a1} vs {a2}");
    // Expected area: per side, the area between the envelopes from the slack to amp, less the
    // locked-drop triangle from (amp, L) down slope k to the unloading envelope (U linear there).
    let slack = data.loading[0][0];
    let n = 100_000;
    let dx = (amp - slack) / n as f64;
    let between: f64 = (0..n)
        .map(|j| {
            let x = slack + (j as f64 + 0.5) * dx;
            (interp(&data.loading, x) - interp(&data.unloading, x)) * dx
        })
        .sum();
    let (l, u) = (interp(&data.loading, amp), interp(&data.unloading, amp));
    let us = (data.unloading[2][1] - data.unloading[1][1])
        / (data.unloading[2][0] - data.unloading[1][0]);
    let drop = (l - u) / (data.locked_stiffness - us);
    let expected = 2.0 * (between - 0.5 * (l - u) * drop);
    // 1 %: the slow cycle's damping adds c * integral x'^2 ~ 0.36e6 * amp^2 w pi (0.2 %) and the
    // sampling error of the loop is far smaller.
    assert!(
        (a1 - expected).abs() < 0.01 * expected,
        "area {a1} J vs expected {expected} J"
    );
}

#[test]
fn no_force_jump_at_reversal() {
    let data = common::reference().draft_gear;
    let g = gear();
    // A fast cycle (1 s period) so that the damping matters: F must stay continuous anyway.
    let n_per = 100_000;
    let s = cycle(&g, 0.06, 1.0, 1, n_per);
    let dx_max = 0.06 * 2.0 * std::f64::consts::PI / n_per as f64;
    // Per sample, |dF| <= k |dx| + c |dx'| (the locked branch with its damping is the steepest
    // path); with dx' <= amp w^2 dt the bound is (k + c w) dx_max.
    let w = 2.0 * std::f64::consts::PI;
    let bound = (data.locked_stiffness + data.locked_damping * w) * dx_max * 1.01;
    let worst = s
        .windows(2)
        .map(|p| (p[1].1 - p[0].1).abs())
        .fold(0.0, f64::max);
    assert!(
        worst <= bound,
        "largest force increment {worst} N exceeds {bound} N"
    );
}

#[test]
fn solid_stop_and_monotonic_loading() {
    let g = gear();
    let data = common::reference().draft_gear;
    // Loading monotonically from zero reproduces the loading envelope, then the stop.
    let mut st = GearState::default();
    for k in 0..=1400 {
        let x = k as f64 * 1e-4;
        let f = g.update(&mut st, x, 0.0);
        let expected = if x <= data.loading[0][0] {
            0.0
        } else if x <= data.travel {
            interp(&data.loading, x)
        } else {
            interp(&data.loading, data.travel) + data.stop_stiffness * (x - data.travel)
        };
        assert!(
            (f - expected).abs() < 1e-6 * expected.max(1.0),
            "x {x}: {f} vs {expected}"
        );
        // The same point in compression, by symmetry.
        let mut sc = GearState::default();
        for j in 0..=k {
            g.update(&mut sc, -(j as f64) * 1e-4, 0.0);
        }
        assert!((g.update(&mut sc, -x, 0.0) + expected).abs() < 1e-6 * expected.max(1.0));
        if k % 200 == 0 {
            // The inverse used by the initial state.
            if expected > 0.0 {
                assert!(
                    (g.loaded_extension(expected) - x).abs() < 1e-9,
                    "inverse at {x}"
                );
            }
        }
    }
}

#[test]
fn stored_energy_is_what_unloading_returns() {
    let g = gear();
    // Load to 60 mm, then unload slowly to the slack: the work returned equals stored_energy.
    let mut st = GearState::default();
    let n = 60_000;
    for k in 0..=n {
        g.update(&mut st, 0.06 * k as f64 / n as f64, 0.0);
    }
    let stored = g.stored_energy(&st, 0.06);
    let mut returned = 0.0;
    let mut f_prev = g.update(&mut st, 0.06, 0.0);
    for k in (0..n).rev() {
        let x = 0.06 * k as f64 / n as f64;
        let f = g.update(&mut st, x, 0.0);
        returned += 0.5 * (f + f_prev) * 0.06 / n as f64;
        f_prev = f;
    }
    // Trapezoid error on a 1 um grid of a piecewise-linear curve: 1e-4 relative is generous.
    assert!(
        (returned - stored).abs() < 1e-4 * stored,
        "returned {returned} J, stored {stored} J"
    );
}

#[test]
fn locked_branch_carries_its_damping_between_the_envelopes() {
    // train4.md: F = clamp(F_locked + c x', F_unloading(x), F_loading(x)), symmetric. Load to
    // 60 mm along the loading envelope (773.4 kN), back off 1 mm onto the locked branch
    // (773.4 - 200 MN/m x 1 mm = 573.4 kN, well above the unloading envelope's 185.5 kN there),
    // then the force is the locked force plus c x' for a rate that stays inside the envelopes.
    let data = common::reference().draft_gear;
    let g = gear();
    let (k, c) = (data.locked_stiffness, data.locked_damping);
    for sign in [1.0, -1.0] {
        let mut st = GearState::default();
        let n = 600;
        for j in 0..=n {
            g.update(&mut st, sign * 0.06 * j as f64 / n as f64, 0.0);
        }
        let x = sign * 0.059;
        let locked = interp(&data.loading, 0.06) - k * 1e-3;
        assert!(locked > interp(&data.unloading, 0.059) + 0.2 * c);
        for rate in [-0.1, 0.0, 0.1] {
            // Evaluate from a copy of the state: every rate sees the same hidden state.
            let mut s = st;
            let f = g.update(&mut s, x, sign * rate);
            let expected = sign * (locked + c * rate);
            // Rounding of the 1 mm step on the 200 MN/m branch: 1e-6 relative.
            assert!(
                (f - expected).abs() < 1e-6 * expected.abs(),
                "x {x} m, x' {} m/s: {f} N vs {expected} N",
                sign * rate
            );
        }
    }
}

/// A displacement path through every branch: slack, loading, locked reversals inside the
/// envelopes, unloading, the solid stop, both signs; with rates of both signs.
fn wild_path() -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut x = 0.0;
    for k in 0..20_000 {
        // A slow swing between -0.14 and +0.14 m (beyond the 0.1255 m travel) with steps of
        // random size and sign superposed.
        let base = 0.14 * (k as f64 * 2e-3).sin();
        x = 0.7 * x + 0.3 * base + 4e-3 * (next() - 0.5);
        out.push((x, 0.2 * (next() - 0.5)));
    }
    out
}

#[test]
fn update_is_evaluate_then_commit() {
    let g = gear();
    let (mut a, mut b) = (GearState::default(), GearState::default());
    let mut branches = [false; 4]; // slack, inside the travel (in tension), compression, stop
    for (x, xd) in wild_path() {
        let (f_eval, trial) = g.evaluate(&b, x, xd);
        // evaluate only reads: a second call from the same state gives the same, bit for bit.
        let again = g.evaluate(&b, x, xd);
        assert_eq!(again.0.to_bits(), f_eval.to_bits());
        assert_eq!(again.1, trial);
        b = trial;
        let f_upd = g.update(&mut a, x, xd);
        assert_eq!(f_upd.to_bits(), f_eval.to_bits(), "x {x}");
        assert_eq!(a, b);
        let ax = x.abs();
        branches[0] |= ax <= g.slack;
        branches[1] |= x > g.slack && x < g.travel;
        branches[2] |= x < -g.slack;
        branches[3] |= ax > g.travel;
    }
    assert!(branches.iter().all(|&b| b), "path covers {branches:?}");
}

#[test]
fn trial_evaluations_leave_the_committed_path_alone() {
    // A Newton-like use: between commits, evaluate at far-off trial points (here +-5 cm
    // around the accepted one). The accepted sequence's forces must equal those of the same
    // path updated alone; had the trials committed, the locked force would have moved.
    let g = gear();
    let (mut alone, mut with_trials) = (GearState::default(), GearState::default());
    let mut moved = 0;
    for (x, xd) in wild_path() {
        let f_alone = g.update(&mut alone, x, xd);
        let mut scratch = with_trials;
        for dx in [0.05, -0.05, 0.01] {
            let _ = g.evaluate(&with_trials, x + dx, xd);
            // The committing call at the same trial points would drift the state.
            g.update(&mut scratch, x + dx, xd);
        }
        let f_trial = g.update(&mut with_trials, x, xd);
        assert_eq!(f_alone.to_bits(), f_trial.to_bits());
        let f_scratch = g.update(&mut scratch, x, xd);
        if (f_scratch - f_alone).abs() > 1.0 {
            moved += 1;
        }
    }
    // The test can tell: committing the trials would have changed the force (> 1 N) often.
    assert!(
        moved > 100,
        "committed trials moved the force only {moved} times"
    );
}
