//! Kik-Piotrowski normal contact on strips (`contact::kik_piotrowski`): the strip kernel against
//! direct quadrature, the displacement condition against a brute-force Boussinesq integral, the
//! Hertzian limit against Hertz and against the model's own closed form, homogeneity, strip-grid
//! independence, independent regions, a flat (conformal) top, and bad input.
//! Run the printed tables with `--nocapture`.

use std::f64::consts::PI;

use fmu_wagons::contact::hertz::{elliptic_k_e, ContactModulus, HertzShape, RelativeCurvatures};
use fmu_wagons::contact::kik_piotrowski::{
    gauss_legendre, KikPiotrowski, KpError, KpPatches, Strips, MAX_PATCHES,
    PAPER_VIRTUAL_PENETRATION,
};

/// E = 210 GPa, ν = 0.28 (the wagon data's steel).
fn steel() -> ContactModulus {
    ContactModulus::identical(210e9, 0.28).unwrap()
}

fn solver(eps: f64) -> KikPiotrowski {
    KikPiotrowski::new(steel(), eps).unwrap()
}

fn rel(x: f64, y: f64) -> f64 {
    (x - y).abs() / y.abs()
}

/// Uniform strips of width `w` whose centres are `offset + k w` covering [lo, hi], with the
/// overlap `o(s)` and rolling curvature `a(s)` at the centres.
struct Band {
    centre: Vec<f64>,
    width: Vec<f64>,
    overlap: Vec<f64>,
    curvature: Vec<f64>,
    force: Vec<f64>,
}

impl Band {
    fn new(
        lo: f64,
        hi: f64,
        w: f64,
        offset: f64,
        o: impl Fn(f64) -> f64,
        a: impl Fn(f64) -> f64,
    ) -> Self {
        let k0 = ((lo - offset) / w).floor() as i64;
        let k1 = ((hi - offset) / w).ceil() as i64;
        let centre: Vec<f64> = (k0..=k1).map(|k| offset + k as f64 * w).collect();
        let n = centre.len();
        Self {
            width: vec![w; n],
            overlap: centre.iter().map(|&s| o(s)).collect(),
            curvature: centre.iter().map(|&s| a(s)).collect(),
            force: vec![0.0; n],
            centre,
        }
    }

    fn solve(&mut self, kp: &KikPiotrowski) -> KpPatches {
        let strips = Strips {
            centre: &self.centre,
            width: &self.width,
            overlap: &self.overlap,
            rolling_curvature: &self.curvature,
        };
        kp.solve(&strips, &mut self.force).unwrap()
    }
}

/// Φ(η) = 2 ∫_0^1 sqrt(1 - u²) asinh(η/u) du by direct quadrature of the definition (not of Φ'
/// as the table is built): u = sin θ removes the square-root end; the log singularity at θ = 0
/// and the change of scale at θ ~ η are resolved by 20-point Gauss-Legendre on intervals halving
/// towards 0, [π/2⁽ᵏ⁺¹⁾, π/2ᵏ], down to θ = 1e-12 η; the rest, 2 θ (ln(2η/θ) + 1), analytic.
fn phi_quadrature(eta: f64) -> f64 {
    let (gx, gw) = gauss_legendre::<20>();
    let f = |th: f64| 2.0 * th.cos().powi(2) * (eta / th.sin()).asinh();
    let mut sum = 0.0;
    let mut hi = 0.5 * PI;
    while hi > 1e-12 * eta {
        let lo = 0.5 * hi;
        let (m, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        sum += h * gx
            .iter()
            .zip(&gw)
            .map(|(x, w)| w * f(m + h * x))
            .sum::<f64>();
        hi = lo;
    }
    sum + 2.0 * hi * ((2.0 * eta / hi).ln() + 1.0)
}

#[test]
fn strip_kernel_matches_direct_quadrature() {
    let kp = solver(PAPER_VIRTUAL_PENETRATION);
    // Tolerance 1e-9 relative: the table's quintic Hermite error is ~2e-10 (h⁶ f⁽⁶⁾/46080 for
    // 1/16 of an octave), the quadrature's ~1e-14.
    let mut worst: f64 = 0.0;
    let n = 400;
    for i in 0..=n {
        // 1e-4 .. 1e4, log-spaced, off the table's nodes (an irrational step).
        let eta = 1e-4 * 1e8f64.powf(i as f64 / n as f64) * (1.0 + 0.1 * (i as f64 * 0.7).sin());
        let q = phi_quadrature(eta);
        let t = kp.strip_kernel(eta);
        worst = worst.max(rel(t, q));
        assert!(rel(t, q) < 1e-9, "Φ({eta}) = {t}, quadrature {q}");
        assert_eq!(kp.strip_kernel(-eta), -t, "Φ is odd");
    }
    // Beyond the table (2⁻²⁶, 2²⁰) the asymptotes: same tolerance.
    for eta in [1e-9, 3e-8, 2e6, 1e9] {
        let q = phi_quadrature(eta);
        let t = kp.strip_kernel(eta);
        assert!(rel(t, q) < 1e-9, "Φ({eta}) = {t}, quadrature {q}");
    }
    assert_eq!(kp.strip_kernel(0.0), 0.0);
    println!("Φ table against quadrature on [1e-4, 1e4]: worst relative error {worst:.2e}");
}

/// Approach at (s0, x = 0) of the model's pressure `C sqrt(x_j² - x²)` on the contact strips,
/// brute force in polar coordinates about (s0, 0) (the Jacobian r cancels the 1/r), midpoint
/// rule on n_θ × n_r: `(1/(π E*)) ∫∫ p / r dA`. Independent of Φ.
fn brute_force_approach(
    band: &Band,
    half_length: &[f64],
    c: f64,
    s0: f64,
    e_star: f64,
    n_theta: usize,
    n_r: usize,
) -> f64 {
    let w = band.width[0];
    let first_edge = band.centre[0] - 0.5 * w;
    let last_edge = band.centre[band.centre.len() - 1] + 0.5 * w;
    let x_max = half_length.iter().cloned().fold(0.0, f64::max);
    let r_max =
        ((s0 - first_edge).abs().max((last_edge - s0).abs()).powi(2) + x_max * x_max).sqrt();
    let dth = PI / n_theta as f64;
    let dr = r_max / n_r as f64;
    let mut sum = 0.0;
    for it in 0..n_theta {
        let th = (it as f64 + 0.5) * dth;
        let (cs, sn) = (th.cos(), th.sin());
        let mut ray = 0.0;
        for ir in 0..n_r {
            let r = (ir as f64 + 0.5) * dr;
            let s = s0 + r * cs;
            let x = r * sn;
            let k = ((s - first_edge) / w).floor();
            if k < 0.0 || k as usize >= half_length.len() {
                continue;
            }
            let xl = half_length[k as usize];
            if x < xl {
                ray += (xl * xl - x * x).sqrt();
            }
        }
        sum += ray;
    }
    // Both halves x > 0 and x < 0.
    2.0 * c * sum * dr * dth / (PI * e_star)
}

#[test]
fn displacement_condition_holds_by_brute_force_quadrature() {
    // A non-Hertzian patch: lateral curvature 1.0 1/m left of the peak, 3.0 right, and a rolling
    // curvature varying by ±30 % across it; strips of 0.1 mm, the peak between strip centres.
    let eps = PAPER_VIRTUAL_PENETRATION;
    let kp = solver(eps);
    let delta = 1e-4;
    let o = move |s: f64| {
        let u = s - 0.37e-4;
        delta - if u < 0.0 { 1.0 } else { 3.0 } * u * u
    };
    let a = |s: f64| 2.0 * (1.0 + 30.0 * s);
    let mut band = Band::new(-0.012, 0.008, 1e-4, 0.0, o, a);
    let patches = band.solve(&kp);
    assert_eq!(patches.len(), 1);
    let p = patches.as_slice()[0];
    // Half-lengths from the inputs and the reported δ_R (not from the force shares).
    let floor = (1.0 - eps) * p.penetration;
    let half: Vec<f64> = band
        .overlap
        .iter()
        .zip(&band.curvature)
        .map(|(&o, &a)| {
            if o > floor {
                ((o - floor) / a).sqrt()
            } else {
                0.0
            }
        })
        .collect();
    let approach = brute_force_approach(
        &band,
        &half,
        p.pressure_coefficient,
        p.peak,
        steel().e_star,
        3000,
        20000,
    );
    println!(
        "brute-force approach at s0: {approach:.6e} m, δ_R = {:.6e} m, relative {:.2e}",
        p.penetration,
        rel(approach, p.penetration)
    );
    // Tolerance 1e-5 (measured 7e-8): the midpoint rule along rays crosses ~200 jumps of the
    // piecewise-constant half-length and the sqrt edges of each strip's ellipse, O(dr) each.
    assert!(rel(approach, p.penetration) < 1e-5);
    // The force shares are C (π/2) x_j² w_j and sum to N.
    let mut total = 0.0;
    for (j, &f) in band.force.iter().enumerate() {
        let expect = p.pressure_coefficient * 0.5 * PI * half[j] * half[j] * band.width[j];
        assert!(
            (f - expect).abs() <= 1e-12 * p.normal_force,
            "strip {j}: {f} vs {expect}"
        );
        total += f;
    }
    assert!(rel(total, p.normal_force) < 1e-12);
}

/// The model's own closed form in the Hertzian case (quadratic overlap δ - B s², constant A):
/// the contact strips fill the ellipse a_x = sqrt(ε δ / A), a_y = sqrt(ε δ / B), the pressure is
/// `C a_x sqrt(1 - x²/a_x² - y²/a_y²)`, whose central approach is `p0 n K(e) / E*` (n the minor
/// semi-axis; Johnson §3.6), so `N = (2π/3) E* δ m / K(e)` (m the major semi-axis).
fn kp_hertzian_closed_form(eps: f64, delta: f64, a: f64, b: f64, e_star: f64) -> (f64, f64, f64) {
    let ax = (eps * delta / a).sqrt();
    let ay = (eps * delta / b).sqrt();
    let (m, n) = if ax >= ay { (ax, ay) } else { (ay, ax) };
    let (kk, _, _) = elliptic_k_e(n / m);
    (2.0 * PI / 3.0 * e_star * delta * m / kk, ax, ay)
}

#[test]
fn hertzian_limit_against_hertz_and_the_closed_form() {
    let e_star = steel().e_star;
    let delta: f64 = 1e-4; // m
    let b_curv: f64 = 1.0; // 1/m, lateral relative curvature B
    let w = 1e-5; // strips of 0.01 mm
    let start = std::time::Instant::now();
    let kp = solver(PAPER_VIRTUAL_PENETRATION);
    println!(
        "construction (the kernel table): {:.2} ms",
        start.elapsed().as_secs_f64() * 1e3
    );
    println!("Hertzian limit, δ = 0.1 mm, B = 1 1/m, strips 0.01 mm, ε = 0.55");
    println!(
        " A/B   N_KP kN  N_H kN  N_KP/N_H  a_KP/a_H  b_KP/b_H  N/closed-1  a/closed-1  b/closed-1"
    );
    for ratio in [0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0] {
        let a_curv = ratio * b_curv;
        let half = (delta / b_curv).sqrt();
        let mut band = Band::new(
            -half,
            half,
            w,
            0.3 * w,
            |s| delta - b_curv * s * s,
            |_| a_curv,
        );
        let p = band.solve(&kp).as_slice()[0];
        let hertz = HertzShape::solve(RelativeCurvatures::new(a_curv, b_curv).unwrap(), steel())
            .unwrap()
            .at_penetration(delta);
        let (n_cf, ax, ay) =
            kp_hertzian_closed_form(PAPER_VIRTUAL_PENETRATION, delta, a_curv, b_curv, e_star);
        let (ea, eb) = (p.ellipse.a, p.ellipse.b);
        println!(
            "{ratio:5.1} {:8.3} {:8.3} {:9.4} {:9.4} {:9.4} {:10.1e} {:10.1e} {:10.1e}",
            p.normal_force / 1e3,
            hertz.normal_force / 1e3,
            p.normal_force / hertz.normal_force,
            ea / hertz.a,
            eb / hertz.b,
            p.normal_force / n_cf - 1.0,
            ea / ax - 1.0,
            eb / ay - 1.0
        );
        // Against the closed form: strips of 0.01 mm across a patch of ±7.4 mm, the half-lengths
        // at strip centres (the lateral edge falls inside a strip; the midpoint rule of the
        // ellipse's sqrt edge errs by ~(w/b)^1.5 = 5e-5 at worst, measured 5e-8 on N and 2.6e-6
        // on b; a is x(s0), exact): 1e-5.
        assert!(
            rel(p.normal_force, n_cf) < 1e-5,
            "N {} vs {n_cf}",
            p.normal_force
        );
        assert!(
            rel(ea, ax) < 1e-5 && rel(eb, ay) < 1e-5,
            "a {ea} vs {ax}, b {eb} vs {ay}"
        );
        // Against Hertz: KP is approximate here by construction (its ellipse has the axis ratio
        // sqrt(A/B), Hertz's about (A/B)^(2/3); ε fitted). The closed form gives at most +4.9 %
        // on N (the circle: sqrt(2 ε) - 1) and 29 % on a semi-axis (A/B = 0.1 and 10) over
        // this range: bounds 5 % and 30 %.
        assert!(rel(p.normal_force, hertz.normal_force) < 0.05);
        assert!(rel(ea, hertz.a) < 0.30 && rel(eb, hertz.b) < 0.30);
    }
    // ε = 1/2 on a circle is exactly Hertz (patch radius sqrt(δ/(2A)) = Hertz's): checks the
    // Boussinesq constant 1/(π E*) of the displacement condition. Tolerance 1e-5 as above
    // (measured 1.4e-7 on N).
    let kp_half = solver(0.5);
    let half = (delta / b_curv).sqrt();
    let mut band = Band::new(
        -half,
        half,
        w,
        0.3 * w,
        |s| delta - b_curv * s * s,
        |_| b_curv,
    );
    let p = band.solve(&kp_half).as_slice()[0];
    let hertz = HertzShape::solve(RelativeCurvatures::new(b_curv, b_curv).unwrap(), steel())
        .unwrap()
        .at_penetration(delta);
    println!(
        "ε = 0.5, circle: N/N_H - 1 = {:.1e}, a/a_H - 1 = {:.1e}, p0/p0_H - 1 = {:.1e}",
        p.normal_force / hertz.normal_force - 1.0,
        p.ellipse.a / hertz.a - 1.0,
        p.max_pressure / hertz.max_pressure - 1.0
    );
    assert!(rel(p.normal_force, hertz.normal_force) < 1e-5);
    assert!(rel(p.ellipse.a, hertz.a) < 1e-5 && rel(p.ellipse.b, hertz.b) < 1e-5);
    assert!(rel(p.max_pressure, hertz.max_pressure) < 1e-5);

    // Cost of one solve on 100 strips, all in contact (rough, not asserted).
    let mut band = Band::new(-0.00495, 0.00495, 1e-4, 0.5e-4, |s| 6e-5 - s * s, |_| 1.0);
    while band.centre.len() > 100 {
        // Band::new's rounding may add an end strip (out of contact either way).
        for v in [
            &mut band.centre,
            &mut band.width,
            &mut band.overlap,
            &mut band.curvature,
        ] {
            v.pop();
        }
        band.force.pop();
    }
    assert_eq!(band.centre.len(), 100);
    assert_eq!(band.solve(&kp).as_slice()[0].contact_strips().len(), 100);
    let reps = 20000;
    let start = std::time::Instant::now();
    let mut sink = 0.0;
    for k in 0..reps {
        band.overlap[50] = 6e-5 + 1e-12 * (k % 7) as f64;
        sink += band.solve(&kp).normal_force();
    }
    let per = start.elapsed().as_secs_f64() / reps as f64;
    assert!(sink.is_finite());
    let saved = band.overlap.clone();
    band.overlap.iter_mut().for_each(|o| *o = -1.0);
    let start = std::time::Instant::now();
    for _ in 0..reps {
        sink += band.solve(&kp).normal_force();
    }
    let empty = start.elapsed().as_secs_f64() / reps as f64;
    band.overlap = saved;
    println!(
        "(of which checks and scan, no contact: {:.2} µs)",
        empty * 1e6
    );
    let etas: Vec<f64> = (0..1000).map(|k| 1e-3 * 1.0137f64.powi(k) - 0.5).collect();
    let start = std::time::Instant::now();
    for _ in 0..1000 {
        for &e in &etas {
            sink += kp.strip_kernel(e);
        }
    }
    let per_phi = start.elapsed().as_secs_f64() / 1e6;
    assert!(sink.is_finite());
    println!("(one Φ: {:.1} ns)", per_phi * 1e9);
    println!(
        "one solve, 100 strips in contact: {:.2} µs ({:.1} ns per strip; this build's profile)",
        per * 1e6,
        per * 1e9 / 100.0
    );
}

#[test]
fn quadratic_overlap_gives_the_three_halves_power() {
    // N = K δ^{3/2} exactly for a quadratic overlap (every length scales with sqrt δ); the strips
    // (0.01 mm) do not scale: their error (the edge strips; ~(w/b)^1.5 = 2e-4 at worst on the
    // smallest patch, ±2.3 mm, measured spread 4e-7) bounds the spread of N / δ^{3/2}: 1e-5.
    let kp = solver(PAPER_VIRTUAL_PENETRATION);
    let mut values = Vec::new();
    for delta in [1e-5, 3e-5, 1e-4, 3e-4] {
        let half = (delta / 2.0_f64).sqrt();
        let mut band = Band::new(-half, half, 1e-5, 0.17e-5, |s| delta - 2.0 * s * s, |_| 1.2);
        let n = band.solve(&kp).normal_force();
        values.push(n / delta.powf(1.5));
    }
    let lo = values.iter().cloned().fold(f64::MAX, f64::min);
    let hi = values.iter().cloned().fold(0.0, f64::max);
    println!(
        "N / δ^1.5 over δ = 0.01..0.3 mm: {values:?}, spread {:.1e}",
        hi / lo - 1.0
    );
    assert!(hi / lo - 1.0 < 1e-5);
}

/// A smooth, asymmetric, non-quadratic bump (so that the parabola through three strips is not
/// exact): o(s) = δ - B u² (1 + 60 u + 4000 u²) about its top at `centre` (the factor has no
/// real root: one maximum; 0.8 at u = -5 mm, 1.4 at +5 mm).
fn bump(centre: f64) -> impl Fn(f64) -> f64 {
    move |s: f64| {
        let u = s - centre;
        1e-4 - 2.0 * u * u * (1.0 + 60.0 * u + 4000.0 * u * u)
    }
}

#[test]
fn shifted_bump_keeps_its_force() {
    let kp = solver(PAPER_VIRTUAL_PENETRATION);
    let a = |s: f64| 1.1 + 20.0 * s;
    // N of the bump shifted by k/10 of a strip, k = 0..10, on strips of width w.
    let shifted = |w: f64| -> Vec<f64> {
        (0..=10)
            .map(|k| {
                let shift = k as f64 * w / 10.0;
                let mut band = Band::new(-0.012, 0.012, w, 0.0, bump(shift), move |s| a(s - shift));
                band.solve(&kp).normal_force()
            })
            .collect()
    };
    let spread = |v: &[f64]| {
        let lo = v.iter().cloned().fold(f64::MAX, f64::min);
        let hi = v.iter().cloned().fold(0.0, f64::max);
        hi / lo - 1.0
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let forces = shifted(1e-4);
    println!(
        "bump shifted across a 0.1 mm strip in tenths: N = {:.4} kN, spread {:.1e}",
        mean(&forces) / 1e3,
        spread(&forces)
    );
    // Bound 1e-4 (measured 3.8e-5): the strips' piecewise-constant half-lengths at the patch
    // edges (0.1 mm on a ±5 mm patch) and the parabola's vertex on a non-quadratic overlap.
    assert!(spread(&forces) < 1e-4);

    // Refinement 0.2 -> 0.1 -> 0.05 mm: the spread over the shifts shrinks, and the mean over
    // the shifts converges (against 0.025 mm).
    let runs: Vec<Vec<f64>> = [2e-4, 1e-4, 5e-5, 2.5e-5]
        .iter()
        .map(|&w| shifted(w))
        .collect();
    let reference = mean(&runs[3]);
    let spreads: Vec<f64> = runs.iter().map(|r| spread(r)).collect();
    let errors: Vec<f64> = runs[..3].iter().map(|r| rel(mean(r), reference)).collect();
    println!(
        "refinement 0.2/0.1/0.05/0.025 mm: spread over shifts {:?}, mean against 0.025 mm {:?}",
        spreads
            .iter()
            .map(|v| format!("{v:.1e}"))
            .collect::<Vec<_>>(),
        errors
            .iter()
            .map(|v| format!("{v:.1e}"))
            .collect::<Vec<_>>()
    );
    for k in 0..3 {
        assert!(spreads[k + 1] < spreads[k], "spreads {spreads:?}");
    }
    assert!(
        errors[1] < errors[0] && errors[2] < errors[1],
        "errors {errors:?}"
    );
}

#[test]
fn separated_bumps_are_independent_patches() {
    let kp = solver(PAPER_VIRTUAL_PENETRATION);
    let w = 5e-5;
    let tread = |s: f64| 8e-5 - 1.5 * (s + 0.01).powi(2);
    let flange = |s: f64| 3e-5 - 40.0 * (s - 0.012).powi(2);
    let a = |s: f64| 1.0 + 10.0 * s;
    let mut both = Band::new(-0.03, 0.03, w, 0.0, move |s| tread(s).max(flange(s)), a);
    let mut alone_t = Band::new(-0.03, 0.03, w, 0.0, tread, a);
    let mut alone_f = Band::new(-0.03, 0.03, w, 0.0, flange, a);
    let pb = both.solve(&kp);
    let pt = alone_t.solve(&kp);
    let pf = alone_f.solve(&kp);
    assert_eq!(pb.len(), 2);
    assert_eq!((pt.len(), pf.len()), (1, 1));
    // Regions are independent by construction: the same arithmetic on the same strips, so equal
    // to rounding (1e-12).
    for (p, q) in [
        (pb.as_slice()[0], pt.as_slice()[0]),
        (pb.as_slice()[1], pf.as_slice()[0]),
    ] {
        assert!(rel(p.normal_force, q.normal_force) < 1e-12);
        assert!(rel(p.area, q.area) < 1e-12 && (p.centroid - q.centroid).abs() < 1e-12);
    }
    assert!(rel(pb.normal_force(), pt.normal_force() + pf.normal_force()) < 1e-12);
    println!(
        "two patches: {:.2} kN at {:.2} mm, {:.2} kN at {:.2} mm",
        pb.as_slice()[0].normal_force / 1e3,
        pb.as_slice()[0].centroid * 1e3,
        pb.as_slice()[1].normal_force / 1e3,
        pb.as_slice()[1].centroid * 1e3
    );
    // No overlap: no patch, N = 0, every share zero (also after a loaded solve).
    let mut none = Band::new(-0.01, 0.01, w, 0.0, |s| -1e-6 - s * s, |_| 1.0);
    none.force.iter_mut().for_each(|f| *f = 7.0);
    let p = none.solve(&kp);
    assert!(p.is_empty());
    assert_eq!(p.normal_force(), 0.0);
    assert!(none.force.iter().all(|&f| f == 0.0));
}

/// Two humps (a tilted double well, tops near s = -5 and +5 mm, 100 and ~80 um) lowered until
/// the saddle between them falls through zero: one region splits into two. The total normal
/// force stays continuous (no 1e-8 m step of the lowering moves it by more than 1e-3, the
/// contact's own N ~ delta^1.5 moves it ~2e-4), the patches' forces add up to the strips'
/// shares, and the two solutions blended at the split are not equal (so that the blend, not a
/// coincidence, keeps N continuous): the regions solved alone carry more than solved as one
/// at the split. Lowered on through the blend's tail (to where the two are solved alone, the
/// pair's N then the two alone's: from 59.4 um) no 0.1 um step moves N by more than twice the
/// contact's own (measured 0.75). Without the blend (before `REGION_BLEND`) N jumped here.
#[test]
fn a_region_that_splits_keeps_its_force_continuous() {
    let kp = solver(PAPER_VIRTUAL_PENETRATION);
    let w = 5e-5;
    let (c, top, k, tilt) = (5e-3, 1e-4, 1.12e5, -2e-3);
    let double_well = move |s: f64| top - k * (s * s - c * c).powi(2) + tilt * (s + c);
    let a = |s: f64| 1.0 + 10.0 * s;
    let force = |d: f64| {
        let mut band = Band::new(-0.012, 0.012, w, 0.0, move |s| double_well(s) - d, a);
        let p = band.solve(&kp);
        let shares: f64 = band.force.iter().sum();
        assert!(rel(p.normal_force(), shares) < 1e-12, "{d}: {p:?}");
        (p.normal_force(), p.len())
    };
    let (mut last, mut worst, mut split_at) = (force(1.5e-5), 0.0f64, None);
    for i in 1..=1000 {
        let d = 1.5e-5 + 1e-8 * i as f64;
        let now = force(d);
        worst = worst.max((now.0 - last.0).abs() / last.0);
        if now.1 == 2 && last.1 == 1 {
            split_at = Some(d);
        }
        last = now;
    }
    let d = split_at.expect("the saddle never fell through zero");
    println!(
        "split at a lowering of {:.2} um; largest relative step {worst:.2e}",
        d * 1e6
    );
    assert!(worst < 1e-3, "{worst}");
    // just past the split, each region alone (the strips on its side of s = 0; those near the
    // saddle, at +0.2 mm, carry nothing) against the pair's N
    let mut alone = 0.0;
    for range in [-0.012..0.0, 0.0..0.012] {
        let mut band = Band::new(
            range.start,
            range.end,
            w,
            0.0,
            move |s| double_well(s) - d,
            a,
        );
        alone += band.solve(&kp).normal_force();
    }
    let pair = force(d).0;
    println!(
        "at the split: the pair {:.2} kN, the two alone {:.2} kN",
        pair / 1e3,
        alone / 1e3
    );
    assert!(alone > 1.05 * pair, "{alone} vs {pair}");

    // the blend's tail: lowered on in 0.1 um steps until the two are solved alone (the pair's
    // N is then the two alone's to rounding), no step larger than the contact's own: N ~ δ^1.5
    // moves by 1.5 Δ/δ with δ the lower hump's remaining height (80 um - d), twice that allowed
    let alone_at = |d: f64| {
        [-0.012..0.0, 0.0..0.012]
            .into_iter()
            .map(|r| {
                Band::new(r.start, r.end, w, 0.0, move |s| double_well(s) - d, a)
                    .solve(&kp)
                    .normal_force()
            })
            .sum::<f64>()
    };
    let (mut last, mut worst, mut apart) = (force(d).0, 0.0f64, None);
    for i in 1..=500 {
        let di = d + 1e-7 * i as f64;
        let now = force(di).0;
        let natural = 1.5 * 1e-7 / (8e-5 - di);
        worst = worst.max((now - last).abs() / last / natural);
        last = now;
        if apart.is_none() && rel(now, alone_at(di)) < 1e-12 {
            apart = Some(di);
        }
    }
    let apart = apart.expect("the blend never ran out");
    println!(
        "solved alone from a lowering of {:.1} um; largest step {worst:.2} of the contact's own",
        apart * 1e6
    );
    assert!(worst < 2.0, "{worst}");
}

/// Two regions that touch (a saddle strip at exactly zero overlap: the blend's weight of the
/// two as one is 1), the lower hump below the higher's floor (1 - ε) δ: it carries nothing
/// when they are solved as one. Each patch's force is the sum of its strips' shares, and a
/// patch without force has no contact strips. Failed when the lower region kept its force from
/// its own solution (389 N against shares of zero: found by review).
#[test]
fn a_patch_carries_what_its_strips_share() {
    let kp = solver(PAPER_VIRTUAL_PENETRATION);
    let overlap: Vec<f64> = [-1.0, 10.0, 20.0, 10.0, 0.0, 3.0, 4.0, 3.0, -1.0]
        .iter()
        .map(|o| o * 1e-6)
        .collect();
    let n = overlap.len();
    let centre: Vec<f64> = (0..n).map(|k| k as f64 * 1e-4).collect();
    let (width, curvature) = (vec![1e-4; n], vec![1.0; n]);
    let mut share = vec![0.0; n];
    let patches = kp
        .solve(
            &Strips {
                centre: &centre,
                width: &width,
                overlap: &overlap,
                rolling_curvature: &curvature,
            },
            &mut share,
        )
        .unwrap();
    assert_eq!(patches.len(), 2);
    for p in patches.as_slice() {
        let strips: f64 = share[p.region_start..p.region_end].iter().sum();
        let contact: f64 = share[p.contact_strips()].iter().sum();
        println!(
            "patch {}..{}: {:.1} N, shares {strips:.1} N, contact strips {:?}",
            p.region_start,
            p.region_end,
            p.normal_force,
            p.contact_strips()
        );
        assert!(
            (p.normal_force - strips).abs() <= 1e-12 * strips.max(1.0),
            "{p:?}"
        );
        assert_eq!(contact, strips, "{p:?}");
        assert!(
            p.normal_force > 0.0 || p.contact_strips().is_empty(),
            "{p:?}"
        );
    }
}

/// A flat top of width 2c (the flange root is flat over ~4 mm): o = δ inside, δ - B (|s| - c)²
/// outside.
fn flat_top(delta: f64, c: f64, b: f64) -> impl Fn(f64) -> f64 {
    move |s: f64| {
        let u = (s.abs() - c).max(0.0);
        delta - b * u * u
    }
}

#[test]
fn flat_top_is_finite_increasing_and_tends_to_hertz() {
    let kp = solver(PAPER_VIRTUAL_PENETRATION);
    let w = 2e-5;
    let b = 30.0; // 1/m, the flanks' lateral curvature
    let a = |_: f64| 1.05;
    let force = |delta: f64, c: f64| {
        let mut band = Band::new(-0.006, 0.006, w, 0.0, flat_top(delta, c, b), a);
        band.solve(&kp)
    };
    // Finite and increasing with δ on a 4 mm flat top.
    let mut last = 0.0;
    println!("flat top 2c = 4 mm, B = 30 1/m: δ (mm), N (kN), patch width (mm), a (mm)");
    for delta in [1e-6, 3e-6, 1e-5, 3e-5, 1e-4] {
        let p = force(delta, 2e-3).as_slice()[0];
        let width = (p.contact_end - p.contact_start) as f64 * w;
        println!(
            "  {:.3}  {:8.3}  {:6.2}  {:5.2}",
            delta * 1e3,
            p.normal_force / 1e3,
            width * 1e3,
            p.ellipse.a * 1e3
        );
        assert!(p.normal_force.is_finite() && p.normal_force > last);
        last = p.normal_force;
    }
    // Continuous as c -> 0 (the Hertzian case c = 0), and increasing with c (the overlap grows
    // everywhere): N(c) - N(0) shrinks with c, below 1e-3 relative at c = 1 µm (a 20th of a strip).
    let delta = 3e-5;
    let n0 = force(delta, 0.0).normal_force();
    let mut prev = f64::MAX;
    for c in [2e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6] {
        let n = force(delta, c).normal_force();
        println!(
            "  c = {:.4} mm: N = {:.3} kN, N/N(0) - 1 = {:.2e}",
            c * 1e3,
            n / 1e3,
            n / n0 - 1.0
        );
        assert!(
            n > n0 && n < prev,
            "c = {c}: {n} vs N(0) {n0}, previous {prev}"
        );
        prev = n;
    }
    assert!(prev / n0 - 1.0 < 1e-3);

    // Not asserted, measured: on a flat top the peak is ill-conditioned. Any tilt, however
    // small, puts s0 at one end of the top or the other; with unequal flanks N jumps as the tilt
    // changes sign (the jump does not shrink with the tilt).
    let asym = |tilt: f64| {
        move |s: f64| {
            let (c, bl, br) = (2e-3, 30.0, 80.0);
            let u = (s.abs() - c).max(0.0);
            delta - if s < 0.0 { bl } else { br } * u * u + tilt * s
        }
    };
    for tilt in [-1e-4, -1e-6, -1e-9, 0.0, 1e-9, 1e-6, 1e-4] {
        let mut band = Band::new(-0.006, 0.006, w, 0.0, asym(tilt), a);
        let p = band.solve(&kp).as_slice()[0];
        println!(
            "  unequal flanks, tilt {tilt:+.0e}: s0 = {:+.3} mm, N = {:.3} kN",
            p.peak * 1e3,
            p.normal_force / 1e3
        );
    }
}

#[test]
fn bad_input_is_an_error_naming_it() {
    let kp = solver(PAPER_VIRTUAL_PENETRATION);
    let centre = [0.0, 1e-4, 2e-4];
    let width = [1e-4; 3];
    let overlap = [1e-6, 2e-6, 1e-6];
    let curv = [1.0; 3];
    let mut out = [0.0; 3];
    let ok = Strips {
        centre: &centre,
        width: &width,
        overlap: &overlap,
        rolling_curvature: &curv,
    };
    assert_eq!(kp.solve(&ok, &mut out).unwrap().len(), 1);
    let check = |strips: Strips, out_len: usize, word: &str| {
        let mut out = vec![5.0; out_len];
        let e = kp.solve(&strips, &mut out).unwrap_err();
        assert!(e.to_string().contains(word), "{e} should name {word}");
        assert!(out.iter().all(|&f| f == 0.0), "shares zeroed on error");
    };
    check(
        Strips {
            width: &width[..2],
            ..ok
        },
        3,
        "width",
    );
    check(
        Strips {
            overlap: &overlap[..2],
            ..ok
        },
        3,
        "overlap",
    );
    check(
        Strips {
            rolling_curvature: &curv[..1],
            ..ok
        },
        3,
        "rolling_curvature",
    );
    check(ok, 2, "force_share");
    check(
        Strips {
            overlap: &[1e-6, f64::NAN, 1e-6],
            ..ok
        },
        3,
        "overlap[1]",
    );
    check(
        Strips {
            centre: &[0.0, f64::INFINITY, 2e-4],
            ..ok
        },
        3,
        "centre[1]",
    );
    check(
        Strips {
            width: &[1e-4, 0.0, 1e-4],
            ..ok
        },
        3,
        "width[1]",
    );
    check(
        Strips {
            rolling_curvature: &[1.0, 1.0, -1.0],
            ..ok
        },
        3,
        "rolling_curvature[2]",
    );
    check(
        Strips {
            centre: &[0.0, 2e-4, 1e-4],
            ..ok
        },
        3,
        "centre[2]",
    );
    check(
        Strips {
            centre: &[0.0, 0.5e-4, 2e-4],
            ..ok
        },
        3,
        "overlaps strip 0",
    );
    // More regions than MAX_PATCHES: the count is named.
    let n = 2 * (MAX_PATCHES + 1);
    let c: Vec<f64> = (0..n).map(|k| k as f64 * 1e-4).collect();
    let o: Vec<f64> = (0..n)
        .map(|k| if k % 2 == 0 { 1e-6 } else { -1e-6 })
        .collect();
    let (wn, an) = (vec![1e-4; n], vec![1.0; n]);
    let many = Strips {
        centre: &c,
        width: &wn,
        overlap: &o,
        rolling_curvature: &an,
    };
    check(many, n, &format!("{} overlap regions", MAX_PATCHES + 1));
    // Constructor parameters.
    for eps in [0.0, 1.5, f64::NAN] {
        let e = KikPiotrowski::new(steel(), eps).unwrap_err();
        assert!(
            matches!(
                e,
                KpError::Parameter {
                    name: "virtual_penetration",
                    ..
                }
            ),
            "{e}"
        );
    }
    let e = KikPiotrowski::new(ContactModulus { e_star: -1.0 }, 0.55).unwrap_err();
    assert!(e.to_string().contains("e_star"), "{e}");
}
