//! The table's normal forces at loaded poses against the same Hertz-per-point model evaluated
//! exactly at the loaded pose (docs/contact-geometry.md, "Forces at loaded poses in the flange
//! band").
//!
//! The wheelset model takes each contact point from the table of the rigid pose over (y, yaw)
//! and its normal approach at the wheelset's own (loaded) height and roll by linearisation from
//! that pose. The reference here uses no table and no linearisation: at the loaded pose itself
//! it takes every local minimum of each wheel's vertical gap function that interpenetrates
//! (`WheelsetGeometry::gap_minima`, the search `solve` uses, at that pose), its normal approach
//! `-gap cos(delta)` and Hertz from that point's own curvatures, by the same functions the model
//! tabulates at start-up (`lateral_relative_curvature`, `HertzShape::solve`).

mod common;

use std::sync::OnceLock;

use fmu_wagons::contact::creep::WheelsetMotion;
use fmu_wagons::contact::geometry::{ContactPoint, SearchSettings, Side, WheelsetGeometry};
use fmu_wagons::contact::hertz::{ContactModulus, HertzShape, RelativeCurvatures};
use fmu_wagons::contact::wheelset::{
    lateral_relative_curvature, WheelsetContactModel, WheelsetPose,
};

struct Setup {
    model: WheelsetContactModel,
    geometry: WheelsetGeometry,
    modulus: ContactModulus,
}

/// The reference's sampling step along the wheel profile (m).
const REFERENCE_STEP: f64 = 2e-5;

/// The wagon's wheelset settings (tests/data/contact.toml: search settings and dy = 0.1 mm of
/// the wagon data) with the table of the push-back test in contact_wheelset.rs (y_max 8 mm,
/// yaw +-20 mrad in 5 nodes), and the same geometry untabulated.
fn setup() -> &'static Setup {
    static SETUP: OnceLock<Setup> = OnceLock::new();
    SETUP.get_or_init(|| {
        let (s, w, r) = common::wagon_loaded_pose_settings();
        let model = WheelsetContactModel::new(&common::table_only(s.clone()), &common::crate_dir())
            .unwrap();
        // the reference samples the gap 10 times finer than the table's search (20 um): a
        // minimum just born beside its ridge is narrower than the search's 0.2 mm, and the
        // sampled search sees it only once the two are a sample apart
        let search = SearchSettings {
            wheel_step: REFERENCE_STEP,
            ..s.search
        };
        let geometry = WheelsetGeometry::new(&w, &r, s.track, search).unwrap();
        let modulus =
            ContactModulus::identical(s.material.young_modulus, s.material.poisson_ratio).unwrap();
        Setup {
            model,
            geometry,
            modulus,
        }
    })
}

/// One wheel's normal forces: sum N sin(delta) (toward the track centre: the flanging push),
/// sum N cos(delta), sum N, the number of loaded points (delta: the track-frame contact angle).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct WheelSum {
    lateral: f64,
    vertical: f64,
    total: f64,
    points: usize,
}

impl WheelSum {
    fn add(&mut self, n: f64, delta: f64) {
        self.lateral += n * delta.sin();
        self.vertical += n * delta.cos();
        self.total += n;
        self.points += 1;
    }
}

/// One interpenetrating gap minimum at the loaded pose and its Hertz force.
#[derive(Debug, Clone, Copy)]
struct RefPoint {
    s_wheel: f64,
    gap: f64,
    delta: f64,
    approach: f64,
    normal: f64,
}

fn rolling() -> WheelsetMotion {
    WheelsetMotion {
        forward_speed: 20.0,
        ..Default::default()
    }
}

/// The table model's normal forces per wheel [left, right] (no motion across the rails, so no
/// normal damping: N is Hertz at the linearised approach).
fn table_sums(pose: &WheelsetPose) -> [WheelSum; 2] {
    let f = setup()
        .model
        .evaluate(pose, &rolling(), 0.0, f64::NAN)
        .unwrap();
    f.wheels.map(|w| {
        let mut sum = WheelSum::default();
        for p in &w.points[..w.count] {
            if p.normal_force > 0.0 {
                sum.add(p.normal_force, p.contact_angle);
            }
        }
        assert_eq!(sum.points, w.loaded_points);
        sum
    })
}

/// Hertz at a gap minimum of the loaded pose, from its own curvatures, as the model's start-up
/// tabulation does for a node point (wheelset.rs, `WheelsetContactModel::new`).
fn hertz_point(p: &ContactPoint) -> RefPoint {
    let s = setup();
    let approach = -p.gap * p.contact_angle.cos();
    let curv = RelativeCurvatures::new(
        0.5 * (p.wheel_rolling_curvature + p.rail_rolling_curvature),
        lateral_relative_curvature(p),
    )
    .unwrap();
    let normal = HertzShape::solve(curv, s.modulus)
        .unwrap()
        .at_penetration(approach)
        .normal_force;
    RefPoint {
        s_wheel: p.s_wheel,
        gap: p.gap,
        delta: p.contact_angle,
        approach,
        normal,
    }
}

/// The reference: every local gap minimum of the wheel at the pose with gap < 0, its approach
/// and Hertz force, ordered by wheel coordinate.
fn reference_points(side: Side, pose: &WheelsetPose) -> Vec<RefPoint> {
    let g = &setup().geometry;
    let mut pts: Vec<RefPoint> = g
        .gap_minima(side, pose.y, pose.yaw, pose.roll, pose.z)
        .iter()
        .filter(|p| p.gap < 0.0)
        .map(hertz_point)
        .collect();
    pts.sort_by(|a, b| a.s_wheel.total_cmp(&b.s_wheel));
    pts
}

/// Largest vertical gap between two wheel coordinates at the pose (10 um scan).
fn ridge(side: Side, pose: &WheelsetPose, a: f64, b: f64) -> f64 {
    let g = &setup().geometry;
    let n = (((b - a).abs() / 1e-5).ceil() as usize).max(2);
    (0..=n)
        .map(|k| {
            let s = a + (b - a) * k as f64 / n as f64;
            g.gap_at_pose(side, pose.y, pose.yaw, pose.roll, pose.z, s)
                .unwrap_or(f64::INFINITY)
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The reference with one point per connected interpenetration region (minima whose gap stays
/// below 0 between them are one patch: the deepest one carries it).
fn connected(side: Side, pose: &WheelsetPose, pts: &[RefPoint]) -> Vec<RefPoint> {
    let mut out: Vec<RefPoint> = Vec::new();
    for p in pts {
        if let Some(last) = out.last_mut() {
            if ridge(side, pose, last.s_wheel, p.s_wheel) < 0.0 {
                if p.gap < last.gap {
                    *last = *p;
                }
                continue;
            }
        }
        out.push(*p);
    }
    out
}

fn sums(pts: &[RefPoint]) -> WheelSum {
    let mut s = WheelSum::default();
    for p in pts {
        s.add(p.normal, p.delta);
    }
    s
}

fn wheel_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// The two readings of the reference: one Hertz ellipse per interpenetrating gap minimum (the
/// model's own rule, applied at the loaded pose), or one per connected interpenetration region
/// (at its deepest minimum).
const RAW: usize = 0;
const CONNECTED: usize = 1;

const SIDES: [Side; 2] = [Side::Left, Side::Right];

/// One evaluated pose, both wheels [left, right].
#[derive(Debug, Clone)]
struct Row {
    y: f64,
    table: [WheelSum; 2],
    /// [wheel][RAW / CONNECTED]
    reference: [[WheelSum; 2]; 2],
    points: [[Vec<RefPoint>; 2]; 2],
}

fn reference(side: Side, pose: &WheelsetPose, variant: usize) -> Vec<RefPoint> {
    let raw = reference_points(side, pose);
    if variant == RAW {
        raw
    } else {
        connected(side, pose, &raw)
    }
}

fn evaluate_row(pose: &WheelsetPose) -> Row {
    let mut row = Row {
        y: pose.y,
        table: table_sums(pose),
        reference: [[WheelSum::default(); 2]; 2],
        points: Default::default(),
    };
    for side in SIDES {
        let w = wheel_index(side);
        let raw = reference_points(side, pose);
        let conn = connected(side, pose, &raw);
        row.reference[w] = [sums(&raw), sums(&conn)];
        row.points[w] = [raw, conn];
    }
    row
}

type PoseAt = Box<dyn Fn(f64) -> WheelsetPose>;

fn sweep(ys: &[f64], pose_at: &PoseAt) -> Vec<Row> {
    ys.iter().map(|&y| evaluate_row(&pose_at(y))).collect()
}

/// |y| from `from` to `to` in `step`, toward the rail of `sign`.
fn shifts(sign: f64, from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step).round() as usize;
    (0..=n).map(|k| sign * (from + step * k as f64)).collect()
}

/// A discontinuity of the reference along a sweep, located by bisection on its force to
/// below 1 nm of y: a gap minimum born already interpenetrating or vanishing (merging into a
/// slope) while still loaded, or, connected, the deepest minimum of a region changing.
#[derive(Debug, Clone, Copy)]
struct Jump {
    wheel: usize,
    variant: usize,
    y: f64,
    /// the jump of sum N sin(delta), sum N cos(delta), loaded points, outward minus inward
    d_lateral: f64,
    d_vertical: f64,
    d_points: i64,
}

/// Below this a change of the force over the bisected interval is no jump (N).
const JUMP_MIN: f64 = 1.0e3;

fn distance(a: &WheelSum, b: &WheelSum) -> f64 {
    (a.lateral - b.lateral).abs() + (a.vertical - b.vertical).abs()
}

/// Bisects [ya, yb] toward the larger change of the reference's force.
fn bisect(wheel: usize, variant: usize, pose_at: &PoseAt, ya: f64, yb: f64) -> Option<Jump> {
    let f = |y: f64| sums(&reference(SIDES[wheel], &pose_at(y), variant));
    let (mut a, mut b) = (ya, yb);
    let (mut fa, mut fb) = (f(a), f(b));
    while (b - a).abs() > 1e-9 {
        let m = 0.5 * (a + b);
        let fm = f(m);
        if distance(&fa, &fm) >= distance(&fm, &fb) {
            (b, fb) = (m, fm);
        } else {
            (a, fa) = (m, fm);
        }
    }
    if distance(&fa, &fb) < JUMP_MIN {
        return None;
    }
    let (inner, outer) = if a.abs() < b.abs() {
        (fa, fb)
    } else {
        (fb, fa)
    };
    Some(Jump {
        wheel,
        variant,
        y: 0.5 * (a + b),
        d_lateral: outer.lateral - inner.lateral,
        d_vertical: outer.vertical - inner.vertical,
        d_points: outer.points as i64 - inner.points as i64,
    })
}

/// The reference's jumps along a sweep: every step between rows where a loaded point (above
/// JUMP_MIN) has no loaded point within 1 mm of wheel coordinate in the other row, or the
/// number of loaded points changes, is bisected.
fn jumps(rows: &[Row], pose_at: &PoseAt) -> Vec<Jump> {
    const SAME: f64 = 1.0e-3;
    let lost = |from: &[RefPoint], to: &[RefPoint]| {
        from.iter()
            .filter(|p| p.normal > JUMP_MIN)
            .any(|p| !to.iter().any(|q| (q.s_wheel - p.s_wheel).abs() < SAME))
    };
    let mut out = Vec::new();
    for w in rows.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        for wheel in 0..2 {
            for variant in [RAW, CONNECTED] {
                let (pa, pb) = (&a.points[wheel][variant], &b.points[wheel][variant]);
                if pa.len() != pb.len() || lost(pa, pb) || lost(pb, pa) {
                    out.extend(bisect(wheel, variant, pose_at, a.y, b.y));
                }
            }
        }
    }
    out
}

/// Largest differences table - reference of one wheel over a sweep, skipping rows within
/// `GUARD` of a jump of that wheel and reading.
#[derive(Debug, Clone, Copy, Default)]
struct Worst {
    /// |table - reference| of sum N sin(delta) (N), at y, the reference's and the table's
    /// sum N sin(delta) there
    lateral: (f64, f64, f64, f64),
    /// the same for sum N cos(delta)
    vertical: (f64, f64, f64, f64),
    /// largest max(|d lateral|, |d vertical|) / the reference's sum N, over rows where the
    /// reference carries more than 20 kN
    rel: f64,
    /// rows where the numbers of loaded points differ, rows compared
    count_mismatch: (usize, usize),
}

const GUARD: f64 = 2.0e-5;

fn worst(rows: &[Row], jumps: &[Jump], wheel: usize, variant: usize) -> Worst {
    let mut w = Worst::default();
    for r in rows {
        if jumps
            .iter()
            .any(|j| j.wheel == wheel && j.variant == variant && (r.y - j.y).abs() < GUARD)
        {
            continue;
        }
        let (t, rf) = (r.table[wheel], r.reference[wheel][variant]);
        let dl = (t.lateral - rf.lateral).abs();
        let dv = (t.vertical - rf.vertical).abs();
        if dl > w.lateral.0 {
            w.lateral = (dl, r.y, rf.lateral, t.lateral);
        }
        if dv > w.vertical.0 {
            w.vertical = (dv, r.y, rf.vertical, t.vertical);
        }
        if rf.total > 20e3 {
            w.rel = w.rel.max(dl.max(dv) / rf.total);
        }
        w.count_mismatch.1 += 1;
        if t.points != rf.points {
            w.count_mismatch.0 += 1;
        }
    }
    w
}

/// The yaw cases: (yaw, sign of y toward the flanging rail): those of the push-back test in
/// contact_wheelset.rs (0 on the left, 8.5 mrad on the left, -8.5 on the right, 13.7 on the
/// right) and 13.7 on the left. The normal problem is even in yaw (the rail is uniform along
/// x: the pose mirrored fore and aft), so +8.5 on the left and -8.5 on the right are mirror
/// images, and so are the two 13.7 cases: a symmetry check of both models.
const CASES: [(f64, f64); 5] = [
    (0.0, 1.0),
    (0.0085, 1.0),
    (-0.0085, -1.0),
    (0.0137, -1.0),
    (0.0137, 1.0),
];

const DEPTHS: [f64; 4] = [50e-6, 100e-6, 150e-6, 200e-6];

fn flanging_wheel(sign: f64) -> usize {
    if sign > 0.0 {
        0
    } else {
        1
    }
}

fn kn(x: f64) -> f64 {
    x / 1e3
}

fn dump(label: &str, rows: &[Row], wheel: usize) {
    if std::env::var_os("LOADED_POSE_DUMP").is_none() {
        return;
    }
    for r in rows {
        let (t, rf, c) = (
            r.table[wheel],
            r.reference[wheel][RAW],
            r.reference[wheel][CONNECTED],
        );
        eprintln!(
            "{label} y {:.3} mm: table S {:.2} C {:.2} n {} | ref S {:.2} C {:.2} n {} | conn S {:.2} C {:.2} n {} | {}",
            r.y * 1e3,
            kn(t.lateral),
            kn(t.vertical),
            t.points,
            kn(rf.lateral),
            kn(rf.vertical),
            rf.points,
            kn(c.lateral),
            kn(c.vertical),
            c.points,
            r.points[wheel][RAW]
                .iter()
                .map(|p| format!(
                    "[s {:.2} mm, gap {:.1} um, approach {:.1} um, d {:.3}, N {:.1} kN]",
                    p.s_wheel * 1e3,
                    p.gap * 1e6,
                    p.approach * 1e6,
                    p.delta,
                    kn(p.normal)
                ))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
}

fn cell(w: &(f64, f64, f64, f64)) -> String {
    format!(
        "{:.1} ({:.2}; {:.1} / {:.1})",
        kn(w.0),
        w.1.abs() * 1e3,
        kn(w.2),
        kn(w.3)
    )
}

/// One family's results per case and depth.
struct Measured {
    yaw: f64,
    sign: f64,
    depth: f64,
    rows: Vec<Row>,
    jumps: Vec<Jump>,
    /// [wheel][variant]
    worst: [[Worst; 2]; 2],
}

/// Sweeps one family of poses over `cases` and `depths`, printing per case and depth the
/// flanging wheel's largest differences from the reference (raw, then connected) away from the
/// reference's jumps, the other wheel's, and the jumps (markdown rows).
fn measure(
    family: &str,
    cases: &[(f64, f64)],
    depths: &[f64],
    ys: &dyn Fn(f64) -> Vec<f64>,
    pose_for: &dyn Fn(f64, f64, f64) -> PoseAt,
) -> Vec<Measured> {
    let mut out = Vec::new();
    eprintln!("\n### {family}\n");
    eprintln!("| yaw mrad, wheel, depth um | dS kN (\\|y\\| mm; ref / table) | dC kN (\\|y\\| mm; ref / table) | max % of ref N | points differ | connected: dS | connected: dC | other wheel dS / dC |");
    eprintln!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for &(yaw, sign) in cases {
        let wf = flanging_wheel(sign);
        for &depth in depths {
            let pose_at = pose_for(yaw, sign, depth);
            let rows = sweep(&ys(sign), &pose_at);
            let label = format!("{:.1}, {}, {:.0}", yaw * 1e3, SIDES[wf].name(), depth * 1e6);
            dump(&format!("{family} {label}"), &rows, wf);
            let js = jumps(&rows, &pose_at);
            let wst = [0, 1].map(|w| [RAW, CONNECTED].map(|v| worst(&rows, &js, w, v)));
            let (f, o) = (&wst[wf], &wst[1 - wf]);
            eprintln!(
                "| {label} | {} | {} | {:.1} | {}/{} | {} | {} | {:.1} / {:.1} |",
                cell(&f[RAW].lateral),
                cell(&f[RAW].vertical),
                100.0 * f[RAW].rel,
                f[RAW].count_mismatch.0,
                f[RAW].count_mismatch.1,
                cell(&f[CONNECTED].lateral),
                cell(&f[CONNECTED].vertical),
                kn(o[RAW].lateral.0),
                kn(o[RAW].vertical.0),
            );
            out.push(Measured {
                yaw,
                sign,
                depth,
                rows,
                jumps: js,
                worst: wst,
            });
        }
    }
    eprintln!("\njumps of the reference ({family}):\n");
    eprintln!("| yaw mrad, wheel, depth um | reading | \\|y\\| mm | d(sum N sin) kN | d(sum N cos) kN | d points |");
    eprintln!("| --- | --- | --- | --- | --- | --- |");
    for m in &out {
        for j in &m.jumps {
            eprintln!(
                "| {:.1}, {}, {:.0} | {} | {:.4} | {:+.1} | {:+.1} | {:+} |",
                m.yaw * 1e3,
                SIDES[j.wheel].name(),
                m.depth * 1e6,
                if j.variant == RAW { "raw" } else { "connected" },
                j.y.abs() * 1e3,
                kn(j.d_lateral),
                kn(j.d_vertical),
                j.d_points
            );
        }
    }
    out
}

fn lowered_below_table(yaw: f64, depth: f64) -> PoseAt {
    Box::new(move |y| {
        let c = setup().model.table().lookup(y, yaw).unwrap();
        WheelsetPose {
            y,
            z: c.z - depth,
            roll: c.roll,
            yaw,
        }
    })
}

fn lowered_below_exact(yaw: f64, depth: f64) -> PoseAt {
    Box::new(move |y| {
        let c = setup().model.table().lookup(y, yaw).unwrap();
        let e = setup().geometry.solve(y, yaw, c.roll).unwrap();
        WheelsetPose {
            y,
            z: e.z - depth,
            roll: e.roll,
            yaw,
        }
    })
}

/// Fixed height and roll: the table's rigid pose at |y| = `y_fix`, lowered by `depth`.
fn fixed_pose(yaw: f64, sign: f64, y_fix: f64, depth: f64) -> PoseAt {
    let c = setup().model.table().lookup(sign * y_fix, yaw).unwrap();
    let (z, roll) = (c.z - depth, c.roll);
    Box::new(move |y| WheelsetPose { y, z, roll, yaw })
}

#[test]
#[ignore = "measurement (2.5 min in release): the flange band's figures, \
            docs/contact-geometry.md; fails today: the table is far off there"]
fn loaded_pose_forces_in_the_flange_band() {
    let band = |s: f64| shifts(s, 5.8e-3, 6.5e-3, 1e-5);
    let below_table = |yaw, _, depth| lowered_below_table(yaw, depth);
    let below_exact = |yaw, _, depth| lowered_below_exact(yaw, depth);
    let a = measure(
        "flange band, lowered below the table's rigid pose",
        &CASES,
        &DEPTHS,
        &band,
        &below_table,
    );
    // the same by window of |y|: the root short of the jump, the node cells around the jump
    // (the yaw rows' jumps lie at 6.24 mm at 0 mrad and nearer 6.1-6.2 mm at 10 and 20 mrad),
    // the flank beyond
    let windows = [(5.8e-3, 6.1e-3), (6.1e-3, 6.3e-3), (6.3e-3, 6.5e-3)];
    eprintln!("\nby window of |y| (flanging wheel, raw reference; max |dS| / |dC| kN, max % of the reference's N where it carries more than 20 kN):\n");
    eprintln!("| yaw mrad, wheel, depth um | 5.8-6.1 mm | 6.1-6.3 mm | 6.3-6.5 mm |");
    eprintln!("| --- | --- | --- | --- |");
    for m in &a {
        let wf = flanging_wheel(m.sign);
        let cells: Vec<String> = windows
            .iter()
            .map(|&(lo, hi)| {
                let rows: Vec<Row> = m
                    .rows
                    .iter()
                    .filter(|r| r.y.abs() >= lo - 1e-9 && r.y.abs() <= hi + 1e-9)
                    .cloned()
                    .collect();
                let w = worst(&rows, &m.jumps, wf, RAW);
                format!(
                    "{:.1} / {:.1} ({:.0} %)",
                    kn(w.lateral.0),
                    kn(w.vertical.0),
                    100.0 * w.rel
                )
            })
            .collect();
        eprintln!(
            "| {:.1}, {}, {:.0} | {} |",
            m.yaw * 1e3,
            SIDES[wf].name(),
            m.depth * 1e6,
            cells.join(" | ")
        );
    }
    let _ = measure(
        "flange band, lowered below the exact rigid pose",
        &CASES,
        &DEPTHS,
        &band,
        &below_exact,
    );
    let zone = |s: f64| shifts(s, 3.8e-3, 5.0e-3, 1e-5);
    let _ = measure(
        "tread to flange root (the root's minimum comes in), lowered below the table's rigid pose",
        &CASES,
        &DEPTHS,
        &zone,
        &below_table,
    );
    for y_fix in [5.9e-3, 6.19e-3] {
        let push = move |s: f64| shifts(s, y_fix, y_fix + 0.2e-3, 1e-5);
        let fixed = move |yaw, sign, depth| fixed_pose(yaw, sign, y_fix, depth);
        let m = measure(
            &format!(
                "flange band, fixed height and roll (the table's rigid pose at {:.2} mm lowered)",
                y_fix * 1e3
            ),
            &CASES,
            &DEPTHS,
            &push,
            &fixed,
        );
        // the push itself, row by row, at 150 um
        eprintln!("\n| yaw mrad | \\|y\\| mm | table: sum N sin kN, sum N cos kN, points | reference (raw) | reference (connected) |");
        eprintln!("| --- | --- | --- | --- | --- |");
        for r in m.iter().filter(|r| r.depth == 150e-6 && r.sign > 0.0) {
            for row in r.rows.iter().step_by(2) {
                let w = flanging_wheel(r.sign);
                let f = |s: &WheelSum| {
                    format!("{:.1}, {:.1}, {}", kn(s.lateral), kn(s.vertical), s.points)
                };
                eprintln!(
                    "| {:.1} | {:.2} | {} | {} | {} |",
                    r.yaw * 1e3,
                    row.y.abs() * 1e3,
                    f(&row.table[w]),
                    f(&row.reference[w][RAW]),
                    f(&row.reference[w][CONNECTED])
                );
            }
        }
    }
    // the table at a fixed pose across the node past the jump (6.3 mm), 1 um steps: its
    // root point, loaded far beyond the two-point tolerance there, ends with the cell
    eprintln!("\nthe table at the fixed pose (6.19 mm, 150 um) across 6.3 mm, flanging wheel:\n");
    eprintln!(
        "| yaw mrad | \\|y\\| mm | table sum N sin kN | points | reference (raw) sum N sin kN |"
    );
    eprintln!("| --- | --- | --- | --- | --- |");
    for (yaw, sign) in [CASES[0], CASES[1], CASES[4]] {
        let pose_at = fixed_pose(yaw, sign, 6.19e-3, 150e-6);
        let w = flanging_wheel(sign);
        for y in shifts(sign, 6.296e-3, 6.302e-3, 1e-6) {
            let r = evaluate_row(&pose_at(y));
            eprintln!(
                "| {:.1} | {:.3} | {:.1} | {} | {:.1} |",
                yaw * 1e3,
                y.abs() * 1e3,
                kn(r.table[w].lateral),
                r.table[w].points,
                kn(r.reference[w][RAW].lateral)
            );
        }
    }
    // the target the band misses today: the flanging wheel's forces within a tenth of the
    // static wheel load (130 t g / 8 = 159 kN) of the reference away from its own jumps
    let target = 0.1 * 130e3 * 9.81 / 8.0;
    for m in &a {
        let w = &m.worst[flanging_wheel(m.sign)][RAW];
        assert!(
            w.lateral.0 < target && w.vertical.0 < target,
            "yaw {} depth {}: {w:?}",
            m.yaw,
            m.depth
        );
    }
}

/// The reference finds every interpenetrating minimum: a 5 um scan of the gap at the pose
/// (`gap_at_pose`, no search) has no local minimum below -1 um that the reference does not
/// hold within 0.25 mm at a gap no higher (to 0.1 um, the scan's step on a flank), and no
/// sample below the reference's lowest point.
fn check_reference_is_complete(side: Side, pose: &WheelsetPose) {
    let g = &setup().geometry;
    let mins = g.gap_minima(side, pose.y, pose.yaw, pose.roll, pose.z);
    let lowest = mins.iter().map(|p| p.gap).fold(f64::INFINITY, f64::min);
    let (s0, s1) = g.wheel_curve().s_range();
    let n = ((s1 - s0) / 5e-6) as usize;
    let scan: Vec<(f64, f64)> = (0..=n)
        .map(|k| s0 + (s1 - s0) * k as f64 / n as f64)
        .filter_map(|s| {
            g.gap_at_pose(side, pose.y, pose.yaw, pose.roll, pose.z, s)
                .map(|v| (s, v))
        })
        .collect();
    for w in scan.windows(3) {
        let (s, v) = w[1];
        assert!(
            v >= lowest - 1e-10,
            "{side:?} {pose:?}: scan {v} at s {s} below the lowest minimum {lowest}"
        );
        if v < w[0].1 && v <= w[2].1 && v < -1e-6 {
            assert!(
                mins.iter()
                    .any(|p| (p.s_wheel - s).abs() < 2.5e-4 && p.gap <= v + 1e-7),
                "{side:?} {pose:?}: the scan's minimum {v} at s {s} is not in {:?}",
                mins.iter().map(|p| (p.s_wheel, p.gap)).collect::<Vec<_>>()
            );
        }
    }
}

#[test]
fn the_reference_holds_every_interpenetrating_minimum() {
    for (yaw, sign) in [CASES[0], CASES[1], CASES[4]] {
        for depth in [50e-6, 200e-6] {
            let pose_at = lowered_below_table(yaw, depth);
            for y in shifts(sign, 5.9e-3, 6.4e-3, 5e-5)
                .into_iter()
                .chain([sign * 3e-3, sign * 4.5e-3])
            {
                let pose = pose_at(y);
                for side in SIDES {
                    check_reference_is_complete(side, &pose);
                }
            }
        }
    }
}

/// At a yaw-0 node the table's rigid pose is exact and the wheelset lowered vertically keeps
/// its gap minima where they are, each `depth` deeper: the table's linearised approach is then
/// the reference's exactly, and so is the force where both load one point (same Hertz data:
/// the start-up exact root at the node against the exact root here). A check that the reference
/// and the model read the same thing, not of the interpolation.
#[test]
fn at_the_yaw_zero_nodes_the_table_is_the_reference() {
    let mut checked = 0;
    for depth in DEPTHS {
        let pose_at = lowered_below_table(0.0, depth);
        for y in shifts(1.0, 2.0e-3, 6.5e-3, 1e-4) {
            let r = evaluate_row(&pose_at(y));
            for w in 0..2 {
                let (t, rf) = (r.table[w], r.reference[w][RAW]);
                if t.points != 1 || rf.points != 1 {
                    continue;
                }
                checked += 1;
                for (a, b) in [(t.lateral, rf.lateral), (t.vertical, rf.vertical)] {
                    assert!(
                        (a - b).abs() < 1e-6 * rf.total,
                        "y {y} depth {depth} wheel {w}: table {t:?} reference {rf:?}"
                    );
                }
            }
        }
    }
    assert!(checked > 300, "{checked}");
}

/// The control: on the tread (|y| 2.0-3.8 mm, one gap minimum per wheel, a smooth rigid
/// pose) the table's forces at the loaded poses agree with the reference, within what the
/// table's own rigid-pose error explains.
#[test]
fn on_the_tread_the_table_agrees_with_the_forces_at_the_loaded_pose() {
    let tread = |s: f64| shifts(s, 2.0e-3, 3.8e-3, 4e-5);
    let below_table = |yaw, _, depth| lowered_below_table(yaw, depth);
    let cases = [CASES[0], CASES[1], CASES[3]];
    let m = measure(
        "tread, lowered below the table's rigid pose",
        &cases,
        &[50e-6, 200e-6],
        &tread,
        &below_table,
    );
    // the table's rigid-pose error on the tread (its linear interpolation between nodes 0.1 mm
    // and 10 mrad apart), as the largest vertical shift of a wheel, |dz| + 0.75 m |d roll|
    let rigid_error = |yaw: f64, sign: f64| {
        let mut guess = 0.0;
        tread(sign)
            .into_iter()
            .map(|y| {
                let c = setup().model.table().lookup(y, yaw).unwrap();
                let e = setup().geometry.solve(y, yaw, guess).unwrap();
                guess = e.roll;
                (c.z - e.z).abs() + 0.75 * (c.roll - e.roll).abs()
            })
            .fold(0.0, f64::max)
    };
    for &(yaw, sign) in &cases {
        let e = rigid_error(yaw, sign);
        eprintln!(
            "tread, yaw {:.1} mrad: the table's rigid pose within {:.2} um",
            yaw * 1e3,
            e * 1e6
        );
        for r in m.iter().filter(|r| r.yaw == yaw && r.sign == sign) {
            // no jumps on the tread
            assert!(r.jumps.is_empty(), "{:?}", r.jumps);
            for w in 0..2 {
                let x = &r.worst[w][RAW];
                // N ~ approach^1.5: the rigid pose's error alone moves the force by at most
                // 1.5 e / depth; 0.2 % more for the point data's interpolation (contact angle,
                // Hertz shape) over the node cell
                let bound = 1.5 * e / r.depth + 0.002;
                assert!(
                    x.rel < bound && x.rel < 0.03,
                    "yaw {yaw} depth {} wheel {w}: {:.2} % of N (bound {:.2} %): {x:?}",
                    r.depth,
                    100.0 * x.rel,
                    100.0 * bound
                );
                assert_eq!(x.count_mismatch.0, 0, "{x:?}");
            }
        }
    }
}

/// At a fixed height and roll (the table's rigid pose at |y| = 5.9 mm, lowered) pushed 0.2 mm
/// toward the rail on the flange root, short of the root-to-flank jump, the table's forces
/// agree with the reference: there its rigid pose is smooth and the linearisation in height and
/// roll holds. Measured: 6.3 % of N at most (13.7 mrad, 50 um: the yaw rows' interpolation at
/// a small approach, as on the tread), 2 % at yaw 0; asserted within 8 %: the tread's bound
/// for the yaw rows' rigid-pose error (1.5 e / depth, 2.5 % at 50 um with the tread's 0.84 um)
/// does not carry over, the root's touching point moving faster with yaw, so the largest
/// measured with a margin; a linearisation from a wrong pose, as in the jump's cells, is off by
/// tens of % (the ignored measurement).
#[test]
fn on_the_flange_root_the_table_agrees_at_a_fixed_pose() {
    let push = |s: f64| shifts(s, 5.9e-3, 6.1e-3, 1e-5);
    let fixed = |yaw, sign, depth| fixed_pose(yaw, sign, 5.9e-3, depth);
    let cases = [CASES[0], CASES[1], CASES[3]];
    let m = measure(
        "flange root, fixed height and roll (the table's rigid pose at 5.90 mm lowered)",
        &cases,
        &[50e-6, 200e-6],
        &push,
        &fixed,
    );
    for r in &m {
        assert!(r.jumps.is_empty(), "{:?}", r.jumps);
        let x = &r.worst[flanging_wheel(r.sign)][RAW];
        assert!(x.rel < 0.08, "yaw {} depth {}: {x:?}", r.yaw, r.depth);
        assert_eq!(x.count_mismatch.0, 0, "{x:?}");
    }
}

/// The normal overlap of the undeformed profiles at a yaw-0 pose, independent of the gap
/// function: at yaw 0 the wheel's lowest points lie in the plane x = 0, the wheel profile
/// rotated by the roll about the axle centre; for each rail point near wheel coordinate
/// `s_near` the distance along the rail's normal to that polyline (5 um in s), the largest
/// overlap (m, positive into contact).
fn normal_overlap_yaw0(side: Side, pose: &WheelsetPose, s_near: f64) -> f64 {
    let g = &setup().geometry;
    let sigma = side.sigma();
    let (sf, cf) = pose.roll.sin_cos();
    let r0 = g.dims().nominal_radius;
    let v0 = g.wheel_curve().at(0.0).unwrap().v;
    let wheel: Vec<[f64; 2]> = (-1000..=1000)
        .filter_map(|k| {
            let s = s_near + 5e-6 * k as f64;
            let v = g.wheel_curve().at(s)?.v;
            let (lat, r) = (sigma * (g.taping_line() + s), r0 + v - v0);
            Some([pose.y + lat * cf + r * sf, pose.z + lat * sf - r * cf])
        })
        .collect();
    let mut best = f64::NEG_INFINITY;
    // rail points under the wheel polyline's lateral span
    let (ya, yb) = (wheel[0][0], wheel[wheel.len() - 1][0]);
    let (lo, hi) = (ya.min(yb), ya.max(yb));
    for k in 0..=2000 {
        let y_track = lo + (hi - lo) * k as f64 / 2000.0;
        let s_r = sigma * y_track - g.rail_origin();
        let Some(rail) = g.rail_curve().at(s_r) else {
            continue;
        };
        let p = [y_track, -rail.v];
        let len = (1.0 + rail.dv * rail.dv).sqrt();
        let n = [sigma * rail.dv / len, 1.0 / len];
        // the polyline's crossing of the normal line p + tau n
        for w in wheel.windows(2) {
            let (a, b) = (w[0], w[1]);
            let side_of = |q: [f64; 2]| (q[0] - p[0]) * n[1] - (q[1] - p[1]) * n[0];
            let (da, db) = (side_of(a), side_of(b));
            if da == 0.0 || da.signum() != db.signum() {
                let f = da / (da - db);
                let q = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
                let tau = (q[0] - p[0]) * n[0] + (q[1] - p[1]) * n[1];
                best = best.max(-tau);
            }
        }
    }
    best
}

/// The reference's approach `-gap cos(delta)` (the vertical overlap at the gap minimum on the
/// normal) against the profiles' normal overlap at yaw 0, for small and large overlaps on the
/// root and the flank, with the table's linearised approach beside it (printed). Where the
/// overlap is one Hertzian lens the two agree (asserted); where it is a wide band from the
/// flank over the gauge corner toward the root (pushed past the jump at a fixed pose) the lens's
/// thickest normal section is well above either minimum's projection: printed, not asserted,
/// since no single Hertz approach describes that band.
#[test]
fn the_reference_approach_is_the_normal_overlap() {
    let below = |y: f64| lowered_below_table(0.0, 150e-6)(y);
    let pushed = |y: f64| fixed_pose(0.0, 1.0, 6.19e-3, 150e-6)(y);
    let cases: Vec<(&str, WheelsetPose, bool)> = vec![
        (
            "root, 150 um below the table's pose at 6.10 mm",
            below(6.1e-3),
            true,
        ),
        (
            "flank, 150 um below the table's pose at 6.40 mm",
            below(6.4e-3),
            true,
        ),
        (
            "150 um below the table's pose at 6.25 mm",
            below(6.25e-3),
            true,
        ),
        (
            "pushed from 6.19 mm to 6.23 mm at a fixed pose",
            pushed(6.23e-3),
            true,
        ),
        (
            "pushed from 6.19 mm to 6.29 mm at a fixed pose",
            pushed(6.29e-3),
            false,
        ),
        (
            "pushed from 6.19 mm to 6.39 mm at a fixed pose",
            pushed(6.39e-3),
            false,
        ),
    ];
    for (name, pose, hertzian) in cases {
        let f = setup()
            .model
            .evaluate(&pose, &rolling(), 0.0, f64::NAN)
            .unwrap();
        let table: Vec<String> = f.wheels[0].points[..f.wheels[0].count]
            .iter()
            .map(|p| format!("{:.1} um at {:.3} rad", p.approach * 1e6, p.contact_angle))
            .collect();
        for p in reference_points(Side::Left, &pose) {
            let overlap = normal_overlap_yaw0(Side::Left, &pose, p.s_wheel);
            eprintln!(
                "{name}: reference {:.1} um at {:.3} rad (s {:.2} mm), normal overlap {:.1} um; table {}",
                p.approach * 1e6,
                p.delta,
                p.s_wheel * 1e3,
                overlap * 1e6,
                table.join(", ")
            );
            // 5 %: the projection at the minimum against the lens's thickest normal section,
            // second order in the normal's turn across the lens (3.5 % on the conformal root);
            // 0.5 um: the polyline's chords and the rail sampling
            if hertzian {
                assert!(
                    (p.approach - overlap).abs() < 0.05 * overlap + 0.5e-6,
                    "{name}: {} vs {overlap}",
                    p.approach
                );
            }
        }
    }
}
