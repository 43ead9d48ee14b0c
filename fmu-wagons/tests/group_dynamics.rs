//! The group in motion against what is known without the model (validation.md, "Wagon group").

use std::path::PathBuf;

use fmu_wagons::dynamics::integrator::SemiImplicitEuler;
use fmu_wagons::group::{layout, WagonGroup};
use nalgebra::Vector3;

fn load() -> (WagonGroup, fmu_wagons::group::SolverSettings) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    WagonGroup::load(
        &root.join("resources/wagon.toml"),
        &root.join("../fmu-ltd/resources/train4.toml"),
    )
    .unwrap()
}

/// Started in its quasi-static state on tangent track, the group stays there: the wheel loads
/// hold to 0.1 % (a state that is not an equilibrium would ring at several %), nothing moves
/// laterally (1 um: the symmetric model has no lateral excitation), and the speed follows the
/// common acceleration of the solve (1e-4 m/s over 0.3 s).
#[test]
fn stays_in_its_quasi_static_state_on_tangent_track() {
    let (mut g, solver) = load();
    let st = g.quasi_static(25_000.0, 18.5, &solver).unwrap();
    let q0: Vec<f64> = g
        .wheel_forces
        .iter()
        .flat_map(|w| w.wheels.iter().map(|x| x.vertical))
        .collect();
    let (mut q, mut u) = (st.q.clone(), st.u.clone());
    let mut integ = SemiImplicitEuler::new(g.dofs);
    for k in 0..300 {
        integ
            .advance(
                &mut g,
                k as f64 * 1e-3,
                1e-3,
                solver.max_step,
                &mut q,
                &mut u,
            )
            .unwrap();
    }
    let q1: Vec<f64> = g
        .wheel_forces
        .iter()
        .flat_map(|w| w.wheels.iter().map(|x| x.vertical))
        .collect();
    for (a, b) in q0.iter().zip(&q1) {
        assert!((b / a - 1.0).abs() < 1e-3, "wheel load {a} -> {b}");
    }
    for b in &g.bodies {
        let dy = q[b.offset + 1] - st.q[b.offset + 1];
        assert!(
            dy.abs() < 1e-6,
            "{} moved {dy} m laterally",
            b.describe(120)
        );
    }
    let v = u[g.bodies[0].offset];
    assert!(
        (v - (18.5 + st.acceleration * 0.3)).abs() < 1e-4,
        "v = {v}, a = {}",
        st.acceleration
    );
}

/// Quasi-static curving in the circular part of the 200 m curve (validation.md): averaged over
/// one second of steady running, the lateral rail forces on wagon 120's eight wheels, plus the
/// lateral components of its coupler and boundary forces, balance
/// m (v^2 / R cos(phi) - g sin(phi)) in its track frame within 2 %. The average removes the
/// bogies' oscillation about the steady state (the wagon's mean lateral acceleration relative
/// to the track is zero there); 2 % is the validation tolerance. The same samples check the
/// wheel-load transfer's moment balance (5 %).
#[test]
fn quasi_static_curving_balance_in_the_200_m_circle() {
    let (mut g, solver) = load();
    // About the running resistance of the group in the curve, so the speed stays near 18.5 m/s.
    g.inputs.front_force = 25_000.0;
    let st = g.quasi_static(27_990.0, 18.5, &solver).unwrap();
    let (mut q, mut u) = (st.q.clone(), st.u.clone());
    let mut integ = SemiImplicitEuler::new(g.dofs);
    let mass: f64 = g
        .bodies
        .iter()
        .filter(|b| b.wagon == 0)
        .map(|b| b.inertia.mass)
        .sum();
    let (mut rails, mut couplers, mut need, mut n) = (0.0, 0.0, 0.0, 0);
    // Roll moments about the track centreline at rail level below the carbody centre.
    let (mut rail_moment, mut coupler_moment, mut inertial_moment, mut q_transfer) =
        (0.0, 0.0, 0.0, 0.0);
    let mut lead_y = 0.0_f64;
    for k in 0..6500 {
        let t = k as f64 * 1e-3;
        integ
            .advance(&mut g, t, 1e-3, solver.max_step, &mut q, &mut u)
            .unwrap();
        if k >= 5500 && k % 10 == 0 {
            let cb = WagonGroup::body_index(0, layout::CARBODY);
            let br = g.breakdown(t + 1e-3, &q, &u, cb).unwrap();
            let kin = g.kinematics();
            let frame = kin[cb].frame;
            assert!(
                (frame.curvature - 1.0 / 200.0).abs() < 1e-9,
                "wagon 120 in the circle"
            );
            let rt = frame.rotation.transpose();
            let mut lat = 0.0;
            for a in 0..4 {
                let ws = WagonGroup::body_index(0, layout::WHEELSET + a);
                let f = Vector3::from(g.wheel_forces[a].force);
                lat += (rt * (kin[ws].frame.rotation * f)).y;
            }
            rails += lat;
            let (_, coupler_force, coupler_cg_moment) = *br
                .iter()
                .find(|(name, _, _)| name.starts_with("couplers"))
                .unwrap();
            couplers += coupler_force.y;
            let v = u[g.bodies[cb].offset];
            let phi = frame.cant_angle;
            let a_y = v * v * frame.curvature * phi.cos() - g.gravity() * phi.sin();
            let g_n = v * v * frame.curvature * phi.sin() + g.gravity() * phi.cos();
            need += mass * a_y;
            // Moment balance about O (carbody frame axes): the rail forces and the couplers
            // carry every body's d'Alembert and gravity load m (a_y y^ + g_n z^) at its c.g.
            let local = |p: &Vector3<f64>| rt * (p - frame.position);
            let mut m_rails = 0.0;
            for a in 0..4 {
                let ws = WagonGroup::body_index(0, layout::WHEELSET + a);
                let w = &g.wheel_forces[a];
                let r = kin[ws].frame.rotation;
                let (f, m) = (
                    rt * (r * Vector3::from(w.force)),
                    rt * (r * Vector3::from(w.moment)),
                );
                m_rails += (m + local(&kin[ws].position).cross(&f)).x;
                // Inner (left, y > 0) minus outer wheel load.
                q_transfer += w.wheels[0].vertical - w.wheels[1].vertical;
            }
            rail_moment += m_rails;
            coupler_moment +=
                (coupler_cg_moment + local(&kin[cb].position).cross(&coupler_force)).x;
            for (b, body) in g.bodies.iter().enumerate().filter(|(_, b)| b.wagon == 0) {
                let r = local(&kin[b].position);
                inertial_moment += body.inertia.mass * (g_n * r.y - a_y * r.z);
            }
            n += 1;
            lead_y =
                lead_y.min(q[g.bodies[WagonGroup::body_index(0, layout::WHEELSET)].offset + 1]);
        }
    }
    let (rails, couplers, need) = (rails / n as f64, couplers / n as f64, need / n as f64);
    eprintln!("rails {rails:.0} N + couplers {couplers:.0} N vs m (v^2/R cos phi - g sin phi) = {need:.0} N; leading wheelset y {lead_y:.4} m");
    assert!(
        ((rails + couplers) / need - 1.0).abs() < 0.02,
        "rails {rails} + couplers {couplers} vs {need}"
    );
    // The wheel-load transfer (validation.md): the rails' roll moment about the centreline at
    // rail level, with the couplers', carries sum m_k (g_n y_k - a_y h_k) over the wagon's 11
    // bodies at their displaced c.g.s (y left = inward, h above rail). 5 % is the validation
    // tolerance: it leaves room for the terms the static sum omits (the wheelsets' gyroscopic
    // roll moments, about 0.5 kN m each, and the bodies' oscillation about the steady state).
    let nf = n as f64;
    let (rail_moment, coupler_moment, inertial_moment) =
        (rail_moment / nf, coupler_moment / nf, inertial_moment / nf);
    // The rails' moment is sum Q y_c - Y z_c over the contact points (their true positions):
    // the nominal lever b = 0.75 m would overstate it, since the flange contact points of the
    // outer wheels lie inside the tread's and the end wheelsets run 26 mm inward of the carbody's
    // centreline in the 200 m curve. The effective lever is printed beside it.
    eprintln!(
        "roll moment about the centreline: rails {rail_moment:.0} N m + couplers {coupler_moment:.0} N m vs sum m (g_n y - a_y h) = {inertial_moment:.0} N m; sum (Q_in - Q_out) {:.0} N, effective lever {:.3} m",
        q_transfer / nf,
        rail_moment / (q_transfer / nf)
    );
    assert!(
        ((rail_moment + coupler_moment) / inertial_moment - 1.0).abs() < 0.05,
        "rails {rail_moment} + couplers {coupler_moment} vs {inertial_moment}"
    );
    // The leading wheelset runs in flange contact at the outer (right) rail: S1002/UIC60 flange
    // contact begins near 6 mm.
    assert!(lead_y < -0.005, "leading wheelset y = {lead_y}");

    // Spin (validation.md): the flanging, yawed leading wheelset, with no drive or brake, turns
    // at the speed at which its creep forces' moment about the axle vanishes, so their
    // longitudinal components form a couple, the outer wheel's (at the flange, on the larger
    // radius) against the inner's, and nearly cancel. What remains is the wheelset's curving
    // drag: of the order of the empirical curving resistance per axle, 700 / R N/kN of its load
    // (train4.md's formula: 3.5 N/kN in the 200 m circle, about 1.1 kN for 32.5 t); bounded at
    // twice that (observed 0.8 kN against a 5.6 kN couple). A spin fixed at V / r0 instead
    // leaves a net force of the order of each wheel's (contact_forces_wheelset.rs).
    let lead = g.wheelset_contact_details(0).unwrap();
    let per_wheel: Vec<f64> = lead
        .wheels
        .iter()
        .map(|w| w.points[..w.count].iter().map(|p| p.force[0]).sum())
        .collect();
    let axle_load: f64 = lead.wheels.iter().map(|w| w.vertical).sum();
    let curving_share = 700.0 / 200.0 * 1e-3 * axle_load;
    eprintln!(
        "leading wheelset: longitudinal rail forces per wheel {per_wheel:?} N, net {:.0} N, empirical curving resistance share {curving_share:.0} N, spin {:.3} rad/s",
        lead.force[0], lead.spin_speed
    );
    assert!(
        per_wheel[0] * per_wheel[1] < 0.0 && per_wheel[0].abs().min(per_wheel[1].abs()) > 2_000.0,
        "the flanging wheelset carries a longitudinal couple: {per_wheel:?}"
    );
    // The whole wagon's creep drag against the empirical curving resistance that the group also
    // applies at rail height (train4.md's formula; printed for the spec question whether the
    // two count the same drag twice).
    let creep_drag: f64 = (0..4).map(|a| -g.wheel_forces[a].force[0]).sum();
    eprintln!(
        "wagon 120: creep drag of its 4 wheelsets {creep_drag:.0} N, empirical curving resistance {:.0} N",
        700.0 / 200.0 * 1e-3 * mass * g.gravity()
    );
    assert!(
        lead.force[0].abs() < 2.0 * curving_share,
        "net longitudinal force {} N against the wheels' {per_wheel:?} N",
        lead.force[0]
    );
}

/// In a cant ramp the rails roll with the track frame: a wheelset centred on them and moving
/// with the frame (no rate relative to it) has no approach rate and no creepage from that
/// roll, so its two wheels carry equal loads and no net lateral force (the symmetric pose).
/// Before the fix the frame's roll rate s' dphi/ds (0.04 rad/s at 18.5 m/s in the 160 mm
/// ramp) entered the contact as a wheelset roll: +-2.3 % on Q and 1.5 kN of lateral force.
#[test]
fn the_frames_roll_in_a_cant_ramp_is_not_a_wheelset_motion() {
    let (mut g, _) = load();
    let s0 = 28_025.0;
    let (q, u) = g.initial_guess(&[s0, s0 - 10.5, s0 - 21.0, s0 - 31.5], 18.5);
    let mut a = vec![0.0; g.dofs];
    g.evaluate(0.0, &q, &u, &mut a).unwrap();
    let ws = WagonGroup::body_index(0, layout::WHEELSET);
    let frame = g.kinematics()[ws].frame;
    assert!(
        frame.omega.x.abs() > 1e-3,
        "axle 1 of wagon 120 is in the ramp"
    );
    let w = &g.wheel_forces[0];
    let (ql, qr) = (w.wheels[0].vertical, w.wheels[1].vertical);
    assert!(ql > 50e3, "loaded: Q = {ql}");
    // Symmetric pose: equal within 1e-4 (the curving yaw rate V kappa leaves 5e-5 through
    // the spin balance), 200 times below the error fixed. (A net lateral force of about
    // 0.5 kN remains: the spin creepage of the yaw rate V kappa, the same sign on both wheels.)
    assert!((ql / qr - 1.0).abs() < 1e-4, "QL {ql} QR {qr}");
}

/// Rolling from tangent track into curve 1 (its 50 m entry transition: curvature and cant
/// ramps from km 28.000), wagon 120's leading wheelset keeps both wheels on the rails with loads
/// near their static share: a cant ramp's roll-rate step (0.04 rad/s at 18.5 m/s) gives about
/// 50 kN through the Hertz contact and the wheelset's roll inertia, the curvature ramp nothing
/// impulsive, and the lateral demand at the entry is small. But 2 mm into the ramp the right
/// wheel's contact point jumps across the tread (S1002 / UIC60 between y = -0.2 and -0.3 mm:
/// contact angle 0.027 -> 0.065 rad, 10 mm along the axle), a real geometric event that loads
/// the wheel dynamically (measured: 85-256 kN). 0.3 to 2 times the static load (160 kN) bounds
/// that; a wheel that unloads (Q = 0) or is hit at several times its load fails, as it did while
/// the contact table left a 0.25 mm hole in the rail at that jump (0 to 694 kN).
#[test]
fn the_leading_wheelset_enters_the_transition_without_unloading() {
    let (mut g, solver) = load();
    g.inputs.front_force = 25_000.0;
    let st = g.quasi_static(27_990.0, 18.5, &solver).unwrap();
    let (mut q, mut u) = (st.q.clone(), st.u.clone());
    let mut integ = SemiImplicitEuler::new(g.dofs);
    let ws = WagonGroup::body_index(0, layout::WHEELSET);
    let o = g.bodies[ws].offset;
    let q_static = 130e3 * g.gravity() / 8.0;
    let (mut lo, mut hi, mut crossed) = (f64::INFINITY, 0.0_f64, false);
    let mut at = (0.0, 0.0);
    let h = 1e-4;
    let mut a = vec![0.0; g.dofs];
    for k in 0..8000 {
        let t = k as f64 * h;
        integ
            .advance(&mut g, t, h, solver.max_step, &mut q, &mut u)
            .unwrap();
        g.evaluate(t + h, &q, &u, &mut a).unwrap();
        let w = &g.wheel_forces[0];
        crossed |= q[o] > 28_000.0;
        for (side, wheel) in w.wheels.iter().enumerate() {
            let qn = wheel.vertical;
            if qn < lo || qn > hi {
                at = (t + h, side as f64);
            }
            lo = lo.min(qn);
            hi = hi.max(qn);
        }
    }
    assert!(crossed, "the leading wheelset reached the transition");
    eprintln!(
        "leading wheelset Q from {lo:.0} to {hi:.0} N (last extreme at {:.4} s, side {})",
        at.0, at.1
    );
    assert!(
        lo > 0.3 * q_static && hi < 2.0 * q_static,
        "Q from {lo:.0} to {hi:.0} N, static {q_static:.0} N"
    );
}

/// The FMU reuses its end-of-step evaluation as the next step's first, changing only the
/// boundary forces to the new inputs (`WagonGroup::rebase_inputs`). That must equal a fresh
/// evaluation under the new inputs: every acceleration within 1e-9 of its scale (round-off of
/// the force difference; a missing moment of the changed force, a wrong body or a stale
/// spin-up acceleration would be off by orders more), and exactly when the inputs are the
/// same. Checked on a yawed, laterally displaced state in the cant ramp of curve 1 (so every
/// term is nonzero), in both force directions.
#[test]
fn rebased_inputs_equal_a_fresh_evaluation() {
    use fmu_wagons::group::{BoundaryInputs, ForceDirection};
    let (mut g, solver) = load();
    g.inputs.front_force = 150_000.0;
    g.inputs.rear_force = 120_000.0;
    let st = g.quasi_static(27_990.0, 18.5, &solver).unwrap();
    let (mut q, u) = (st.q.clone(), st.u.clone());
    // Move the state into the transition and off the centreline.
    for b in &g.bodies {
        q[b.offset] += 30.0;
        q[b.offset + 1] += 0.004;
    }
    let old = g.inputs;
    let new = BoundaryInputs {
        front_force: 180_000.0,
        rear_force: 90_000.0,
        front_neighbour: (old.front_neighbour.0 + 30.1, 0.02),
        rear_neighbour: (old.rear_neighbour.0 + 29.9, -0.015),
    };
    use fmu_wagons::dynamics::integrator::Dynamics;
    let hidden = g.hidden_state();
    for direction in [ForceDirection::Tangential, ForceDirection::CouplerLine] {
        g.force_direction = direction;
        let t = 1.0;
        // Fresh: what a sub-step evaluates, committed (the spin-up accelerations included).
        let mut fresh = vec![0.0; g.dofs];
        g.set_hidden_state(&hidden);
        g.inputs = new;
        g.accelerations(t, &q, &u, &mut fresh).unwrap();
        g.commit();
        let fresh_hidden = g.hidden_state().values();
        // Rebased: the FMU's end-of-step evaluation (evaluate, which sets no spin-up
        // acceleration) under the old inputs, then the new inputs, committed.
        let mut rebased = vec![0.0; g.dofs];
        g.set_hidden_state(&hidden);
        g.inputs = old;
        g.evaluate(t, &q, &u, &mut rebased).unwrap();
        let before = rebased.clone();
        g.rebase_inputs(t, old, &mut rebased).unwrap();
        assert_eq!(
            before, rebased,
            "{direction:?}: unchanged inputs must change nothing"
        );
        g.rebase_inputs(t, new, &mut rebased).unwrap();
        assert_eq!(g.inputs, new);
        g.commit();
        for (i, (f, r)) in fresh_hidden
            .iter()
            .zip(g.hidden_state().values())
            .enumerate()
        {
            assert!(
                (f - r).abs() <= 1e-9 * f.abs().max(1.0),
                "{direction:?}: hidden state {i}: fresh {f} vs rebased {r}"
            );
        }
        let scale = fresh.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut changed = 0;
        for (i, (f, r)) in fresh.iter().zip(&rebased).enumerate() {
            assert!(
                (f - r).abs() <= 1e-9 * scale,
                "{direction:?}: coordinate {i}: fresh {f} vs rebased {r}"
            );
            if (before[i] - f).abs() > 1e-6 * scale {
                changed += 1;
            }
        }
        // The inputs do move the end carbodies (else the test would prove nothing).
        assert!(
            changed >= 2,
            "{direction:?}: only {changed} accelerations changed"
        );
    }
}

/// The curve run of the benchmark (6 s from the tangent at 27.99 km into the 200 m curve, 25 kN
/// at the front): at every 1 ms step of the next 0.3 s each wheelset's lean contact result in
/// the group (`wheel_forces`, from `evaluate_loads`) equals the full evaluation at the same
/// inputs (`wheelset_contact_details`) bit for bit (the same arithmetic in the same order);
/// the run has flange contact (a wheel's Y above 20 kN) and wheelsets beyond the flange band's
/// hand-over (on their strips with Kik-Piotrowski), so the table's tread and flange points and
/// the band's patches are all compared.
#[test]
fn lean_contact_in_the_curve_run_equals_the_full_evaluation() {
    let (mut g, solver) = load();
    g.inputs.front_force = 25_000.0;
    let st = g.quasi_static(27_990.0, 18.5, &solver).unwrap();
    let (mut q, mut u) = (st.q, st.u);
    let mut integ = SemiImplicitEuler::new(g.dofs);
    let mut a = vec![0.0; g.dofs];
    let mut y_max: f64 = 0.0;
    let mut shift_max: f64 = 0.0;
    for k in 0..6300 {
        let t = k as f64 * 1e-3;
        integ
            .advance(&mut g, t, 1e-3, solver.max_step, &mut q, &mut u)
            .unwrap();
        if k < 6000 {
            continue;
        }
        g.evaluate(t + 1e-3, &q, &u, &mut a).unwrap();
        for (w, lean) in g.wheel_forces.iter().enumerate() {
            let full = g.wheelset_contact_details(w).unwrap().loads();
            assert!(
                lean.force
                    .iter()
                    .zip(&full.force)
                    .all(|(x, y)| x.to_bits() == y.to_bits())
                    && lean
                        .moment
                        .iter()
                        .zip(&full.moment)
                        .all(|(x, y)| x.to_bits() == y.to_bits())
                    && lean.spin_speed.to_bits() == full.spin_speed.to_bits()
                    && lean.wheels == full.wheels,
                "step {k} wheelset {w}: {lean:?} vs {full:?}"
            );
            y_max = y_max
                .max(lean.wheels[0].lateral)
                .max(lean.wheels[1].lateral);
        }
        for wagon in 0..4 {
            for axle in 0..4 {
                let body = WagonGroup::body_index(wagon, layout::WHEELSET + axle);
                shift_max = shift_max.max(g.unpack(body, &q)[1].abs());
            }
        }
    }
    assert!(
        y_max > 20e3,
        "largest Y {y_max} N: no flange contact in the run"
    );
    // the lean and full paths compared in the flange band's own contact too
    let (_, band) = g.contact_model().band_handover();
    assert!(
        shift_max > band,
        "largest |y| {shift_max} m: no wheelset beyond the band's hand-over {band} m"
    );
}
