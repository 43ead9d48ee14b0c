//! Bodies as blocks of consecutive vehicles, evaluated on a borrowed state
//! (`fmu_ltd::bodies`): the same forces as the train's own integrator for blocks of 1, the
//! analytic acceleration of a lumped block, series inner gears, internal forces cancelling.

mod common;

use fmu_ltd::bodies::{BodySet, EndForce};
use fmu_ltd::draft_gear::GearState;
use fmu_ltd::Train;

const MAX_STEP: f64 = fmu_ltd::fmu::DEFAULT_MAX_STEP;

/// The bodies' coordinates, speeds and committed gear states taken from the train's state.
fn borrowed(t: &Train, set: &BodySet) -> (Vec<f64>, Vec<f64>, Vec<GearState>) {
    let s = set.blocks.iter().map(|b| t.state.s[b.first]).collect();
    let v = set.blocks.iter().map(|b| t.state.v[b.first]).collect();
    let g = set
        .joints
        .iter()
        .map(|j| t.state.gears[j.coupler])
        .collect();
    (s, v, g)
}

/// Blocks of 1 over the whole reference train, 3 s into the run (traction, gears out of their
/// slack, the boundary couplers on the pivot chord): the borrowed-state evaluation gives every
/// vehicle's net force, every coupler force and every gear's state bit for bit as the train's
/// own `compute_forces`. The train's committed gear states are its trial states at the same
/// point (a gear evaluated again where it was committed stays there), and its two boundary
/// couplers enter as end forces, as the train applies them (-F dx/ds).
#[test]
fn borrowed_state_forces_equal_the_trains_own_bit_for_bit() {
    let sc = common::reference();
    let mut t = Train::new(&sc, false, 0.0, None);
    t.advance(3.0, MAX_STEP).unwrap();
    let mut set = BodySet::single_vehicles(&t, (t.n, t.n));
    assert_eq!(set.len(), t.n);
    for c in t.chord_couplers {
        set.open_at(c);
    }
    assert_eq!(set.joints.len(), t.n - 3);
    let (s, v, gears) = borrowed(&t, &set);
    let st = &t.state;
    let mut ends = Vec::new();
    for (k, &c) in t.chord_couplers.iter().enumerate() {
        let f = st.f_coupler[c];
        ends.push(EndForce {
            body: c,
            front: true,
            force: -f * st.chord[k].dx_ds[0],
        });
        ends.push(EndForce {
            body: c + 1,
            front: false,
            force: -f * st.chord[k].dx_ds[1],
        });
    }
    let mut out = set.forces(&t);
    set.evaluate(&t, st.t, &s, &v, &gears, &ends, &mut out);
    let mut moving = 0;
    for i in 0..t.n {
        assert_eq!(
            out.net[i].to_bits(),
            st.f_net[i].to_bits(),
            "vehicle {}: {} vs {}",
            i + 1,
            out.net[i],
            st.f_net[i]
        );
    }
    for (j, jt) in set.joints.iter().enumerate() {
        assert_eq!(out.joint[j].to_bits(), st.f_coupler[jt.coupler].to_bits());
        assert_eq!(out.trial[j], st.gears[jt.coupler]);
        if out.joint[j].abs() > 1e3 {
            moving += 1;
        }
    }
    // Not a trivial state: most gears carry load.
    assert!(moving > 200, "{moving} gears loaded");
}

/// One block of the whole 23-vehicle test train under constant tractive efforts on a uniform
/// 0.3 % grade (tangent): its acceleration is that of the sum of its members, computed here
/// from the scenario's data: (sum F - sum w_i m_i g - sum m_i g G) / sum m_eff,i, w_i from the
/// railway formula at the block's speed (locomotives under power). Tolerance 1e-9 relative
/// (rounding of sums of 23 terms of ~1e5 N).
#[test]
fn a_lumped_block_accelerates_as_the_sum_of_its_members() {
    let sc = common::test_scenario("constant_effort.toml");
    let t = Train::new(&sc, false, 0.0, None);
    let set = BodySet::from_ranges(&t, &[(0, t.n)], &[(0, 0)]);
    let v = 12.0;
    let mut out = set.forces(&t);
    set.evaluate(&t, 0.0, &[1000.0], &[v], &[], &[], &mut out);
    let a = out.net[0] / set.blocks[0].m_eff;
    let g = sc.environment.gravity;
    let grade = sc.route.grade[0].gradient;
    let (mut force, mut m_eff) = (0.0, 0.0);
    for name in sc.vehicle_names() {
        let vt = &sc.vehicle[name];
        let r = vt.resistance_powered.as_ref().unwrap_or(&vt.resistance);
        let q0 = vt.mass / vt.axles as f64 / 1000.0;
        let kmh = v * 3.6;
        let c = |k: usize| r.coefficients[k] + r.per_axle_load_coefficients[k] / q0;
        let w = (c(0) + c(1) * kmh + c(2) * kmh * kmh) * 1e-3;
        force -= w * vt.mass * g + vt.mass * g * grade;
        m_eff += vt.mass + vt.rotating_mass;
    }
    let effort: f64 = sc.control.prescribed_effort.as_ref().unwrap().iter().sum();
    force += effort;
    let expected = force / m_eff;
    assert!(
        (a - expected).abs() < 1e-9 * expected.abs(),
        "a {a} vs {expected}"
    );
    // Uphill against 420 kN of effort: a definite sign, so the test could fail.
    assert!(expected.abs() > 1e-3);
}

/// Two blocks whose joint has N = 1 + 4 + 5 gears in series (4 of the rear block's inner
/// gears, 5 of the front block's): under a static tension F the joint deflects N times as far
/// as the single gear loaded to F (equal force, displacements added); with rigid inner gears
/// it deflects as the single gear. Checked at three forces on the loading envelope, to 1e-9
/// relative (the envelope inverse is exact up to the rounding of x, times a slope of ~2e7 N/m).
#[test]
fn series_inner_gears_deflect_n_times_the_joint() {
    let sc = common::reference();
    let t = Train::new(&sc, false, 0.0, None);
    let ranges = [(0, 10), (10, 10)];
    let series = BodySet::from_ranges(&t, &ranges, &[(0, 4), (5, 0)]);
    let rigid = BodySet::from_ranges(&t, &ranges, &[(0, 0), (0, 0)]);
    assert_eq!(series.joints[0].gears, 10);
    assert_eq!(rigid.joints[0].gears, 1);
    for f in [100e3, 400e3, 1000e3] {
        for (set, n) in [(&series, 10.0), (&rigid, 1.0)] {
            let x1 = t.gear.loaded_extension(f);
            let x = n * x1;
            let neutral = set.joints[0].neutral;
            let s = [1000.0, 1000.0 + neutral + x];
            let gears = [t.gear.loaded_state(x1)];
            let mut out = set.forces(&t);
            set.evaluate(&t, 0.0, &s, &[0.0, 0.0], &gears, &[], &mut out);
            assert!(
                (out.joint[0] - f).abs() < 1e-9 * f,
                "N = {n}: {} at {x} m vs {f}",
                out.joint[0]
            );
            // Each gear takes 1/N of the extension (to the rounding of positions ~1e3 m).
            assert!((set.joint_extension(0, &s, &[0.0, 0.0]).0 - x1).abs() < 1e-12);
        }
    }
}

/// Internal forces cancel: for the reference train 3 s into the run, the blocks of 1 and the
/// same vehicles lumped as 9 blocks (at the single vehicles' speeds averaged, positions at
/// neutral spacing) carry the same total external force: sum of net forces of the singles at the
/// lumped positions = sum over the 9 blocks. Tolerance 1e-9 of the sum of |forces| (rounding).
#[test]
fn joints_cancel_in_the_sum_of_net_forces() {
    let sc = common::reference();
    let mut t = Train::new(&sc, false, 0.0, None);
    t.advance(3.0, MAX_STEP).unwrap();
    let lumped =
        BodySet::lumped(&t, &sc, "train4.toml", fmu_ltd::bodies::InnerGears::Rigid).unwrap();
    assert_eq!(lumped.len(), 9);
    let singles = BodySet::single_vehicles(&t, (t.group_rear, t.group_front));
    assert_eq!(singles.len(), 239);
    let v0 = t.state.v[0];
    let s_l: Vec<f64> = lumped.blocks.iter().map(|b| t.state.s[b.first]).collect();
    let v_l = vec![v0; lumped.len()];
    let g_l = vec![GearState::default(); lumped.joints.len()];
    let mut out_l = lumped.forces(&t);
    lumped.evaluate(&t, 3.0, &s_l, &v_l, &g_l, &[], &mut out_l);
    // Singles at the lumped members' positions, with joint forces of the state.
    let s_s: Vec<f64> = singles
        .blocks
        .iter()
        .map(|b| {
            let k = lumped.body_of(b.first).unwrap();
            s_l[k] + lumped.offset[b.first]
        })
        .collect();
    let v_s = vec![v0; singles.len()];
    let g_s: Vec<GearState> = singles
        .joints
        .iter()
        .map(|j| t.state.gears[j.coupler])
        .collect();
    let mut out_s = singles.forces(&t);
    singles.evaluate(&t, 3.0, &s_s, &v_s, &g_s, &[], &mut out_s);
    let sum_l: f64 = out_l.net.iter().sum();
    let sum_s: f64 = out_s.net.iter().sum();
    let scale: f64 = out_s.net.iter().map(|f| f.abs()).sum();
    assert!(
        (sum_l - sum_s).abs() < 1e-9 * scale,
        "{sum_l} vs {sum_s} (scale {scale})"
    );
    // Lumped rigid joints at the block's own spacing: within the slack or loaded as the state.
    assert!(sum_l.abs() > 1e3);
}

/// The `[big_masses]` table is checked where strategy c asks for it: a missing table, a gap in
/// the blocks, series gears facing the train's tail or head and more series gears than a block
/// holds are refused naming file and key.
#[test]
fn big_masses_table_errors_name_file_and_key() {
    let sc = common::reference();
    let t = Train::new(&sc, false, 0.0, None);
    let rigid = fmu_ltd::bodies::InnerGears::Rigid;
    let mut missing = sc.clone();
    missing.big_masses = None;
    let e = BodySet::lumped(&t, &missing, "x.toml", rigid).unwrap_err();
    assert!(
        e.to_string().contains("x.toml") && e.key == "big_masses",
        "{e}"
    );
    let text = common::reference_text();
    for (from, to, key) in [
        (
            "{ first = 30, last = 58,",
            "{ first = 31, last = 58,",
            "big_masses.blocks[1].first",
        ),
        (
            "{ first = 1, last = 29, series_rear = 0, series_front = 14 }",
            "{ first = 1, last = 29, series_rear = 1, series_front = 14 }",
            "big_masses.blocks[0].series_rear",
        ),
        (
            "{ first = 242, last = 243, series_rear = 1, series_front = 0 }",
            "{ first = 242, last = 243, series_rear = 0, series_front = 1 }",
            "big_masses.blocks[8].series_front",
        ),
        (
            "{ first = 88, last = 116, series_rear = 14, series_front = 14 }",
            "{ first = 88, last = 116, series_rear = 14, series_front = 15 }",
            "big_masses.blocks[3].series_front",
        ),
    ] {
        let edited = text.replacen(from, to, 1);
        assert_ne!(edited, text, "{from}");
        let sc = fmu_ltd::Scenario::parse(&edited, "edited.toml").unwrap();
        let e = BodySet::lumped(&t, &sc, "edited.toml", rigid).unwrap_err();
        assert_eq!(e.key, key, "{e}");
        assert!(e.to_string().contains("edited.toml"));
    }
    let e = fmu_ltd::Scenario::parse(
        &text.replacen(", series_rear = 0, series_front = 14 }", " }", 1),
        "edited.toml",
    )
    .unwrap_err();
    assert!(e.to_string().contains("series_rear"), "{e}");
}
