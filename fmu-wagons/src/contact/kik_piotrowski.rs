//! Non-Hertzian normal contact on lateral strips: Kik & Piotrowski's model (J. Piotrowski,
//! W. Kik, "A simplified model of wheel/rail contact mechanics for non-Hertzian problems and its
//! application in rail vehicle dynamic simulations", Vehicle System Dynamics 46 (2008) 27-48).
//!
//! # Input: strips across the contact band
//! Strip `j` has centre `s_j` (m, arc length across the profiles, strictly increasing), width
//! `w_j` (m; the strip is `[s_j - w_j/2, s_j + w_j/2]`, strips must not overlap), undeformed
//! overlap `o_j` (m, along the strip's normal, `> 0` where the undeformed surfaces
//! interpenetrate) and rolling-direction relative curvature `A_j` (1/m: the undeformed distance
//! grows along the rolling direction x as `A_j x²`, as in [`super::hertz`]'s `h = A x² + B y²`;
//! `A = cos δ / (2 r)` for a wheel of rolling radius r on a straight rail).
//!
//! # The model, per connected overlap region R (contiguous strips with `o_j > 0`)
//! ```text
//! penetration      δ_R  = max o  (vertex of the parabola through the three strips around the
//!                                 largest o_j), at s0
//! virtual overlap  g_j  = o_j - (1 - ε) δ_R          (contact strips: g_j > 0; ε = 0.55 in the paper)
//! half-length      x_j  = sqrt(g_j / A_j)            (front/rear edge of the strip's patch part)
//! pressure         p(x, s) = C sqrt(x_j² - x²)       (semi-elliptic along x, per strip)
//! condition        δ_R  = 1/(π E*) ∫∫ p / r dA,      r = distance from (s0, x = 0)
//!                       = C/(π E*) Σ_j x_j² [Φ((s_j + w_j/2 - s0)/x_j) - Φ((s_j - w_j/2 - s0)/x_j)]
//! normal force     N_R  = C Σ_j (π/2) x_j² w_j       (strip share F_j = C (π/2) x_j² w_j)
//! ```
//! `E*` is [`ContactModulus::e_star`] (`E / (2 (1 - ν²))` for identical steels): the Boussinesq
//! surface displacement of either half-space under a point load P at distance r is
//! `(1 - ν²) P / (π E r)`, the approach of the two bodies twice that, `P / (π E* r)`. Check with
//! Hertz's circle: `p = p0 sqrt(1 - r²/a²)` gives the central approach
//! `(1/(π E*)) ∫ p0 sqrt(1 - r²/a²) 2π dr = π p0 a / (2 E*)`, Johnson (3.41a). In the paper the
//! resulting load is its eq. (13) (as public re-implementations cite it), written with
//! `E / (2 (1 - ν²))` and `x_l(y) = sqrt(2 R g(y))`.
//!
//! The strip kernel (x and s in units of the strip's half-length `x_j`):
//! ```text
//! Φ(η) = ∫_{-1}^{1} sqrt(1 - u²) asinh(η / |u|) du   (odd; Φ(η) ≈ 2 η ln(4/η) for small η,
//!                                                       (π/2)(ln 4η + 1/2) for large η)
//! ```
//! is the 1/r integral of a unit semi-elliptic strip from s = 0 to η; it carries the integrable
//! log singularity of the strip containing s0 (there the bounds have opposite signs). It is
//! tabulated once at construction ([`KikPiotrowski::new`]): quintic Hermite per 1/16 of an octave
//! of |η| in [2⁻²⁶, 2²⁰), with `Φ'` and `Φ''` in closed form from complete elliptic integrals
//! (`Φ'(η) = 2 sqrt(1 + η²) (K(m) - E(m))`, `m² = 1/(1 + η²)`) and `Φ` by Gauss-Legendre
//! integration of `Φ'`; the interval is indexed from the bits of η (no logarithm); the
//! asymptotes beyond. About 1e-10 relative.
//!
//! # Choices (documented simplifications)
//! - **Parabola for s0.** The maximum of the overlap lies between strip centres; the vertex of
//!   the parabola through the largest `o_j` and its two neighbours gives `δ_R` and `s0`, exact for
//!   a quadratic overlap, so that they move continuously as a smooth overlap slides across the
//!   strip grid (test `shifted_bump_keeps_its_force`); at the end of the strip array, or on an
//!   exactly flat top, `δ_R = o_j`, `s0 = s_j`. Ties are broken towards the first strip, so a flat
//!   top (the flange root) puts s0 at its first strip; the model's condition is at one point, and
//!   on a near-flat top that point is ill-conditioned (it jumps across the top as the tilt
//!   changes sign: the jump in N is measured in the tests and in docs/contact-forces.md). If the
//!   parabola, on an overlap kinked at the strip scale, extrapolates so far that no strip would
//!   carry contact, `δ_R = o_j`, `s0 = s_j` instead.
//! - **Two humps in one region.** Where a region's second-highest hump comes within
//!   [`HUMP_BLEND`] (20 %) of the highest's overlap, the solutions with the condition at either
//!   are blended (weight of the lower `(1 - S(d/h)) S(p/h) / 2`, `d` their height difference,
//!   `p` the lower one's prominence above the saddle between them, `h = HUMP_BLEND δ`, `S` the
//!   smoothstep): otherwise the condition jumps across the saddle where the humps swap (the
//!   S1002 tread and root at 4.85 mm: N by 56 % in 1 µm of wheelset shift; now at most 1.1 %).
//! - **Strips.** Within a strip `x_j` is constant (from the strip centre's `g_j`); the strip's
//!   force and its 1/r integral are exact for that piecewise-constant half-length. A strip's
//!   share tends to zero with `g_j`, so N is continuous as a patch edge crosses a strip centre.
//! - **Regions apart are independent**: the condition of a region uses its own pressure only
//!   (as in the paper); at most [`MAX_PATCHES`] regions, more is an error. **Regions that
//!   nearly touch** are blended with their solution as one region (the condition at the higher
//!   hump, the other's pressure in its 1/r integral): weight `1 - S(gap / (REGION_BLEND L))`,
//!   `gap` between their zero crossings, `L` the narrower one's full width between its zero
//!   crossings ([`REGION_BLEND`] = 2: solved alone from a gap of twice that width). A
//!   regularisation, not the elastic interaction's length: solved as one the two share one C
//!   and one floor. Otherwise N jumps where a saddle falls through zero and one region splits
//!   in two (the S1002 tread and root at 4.97 mm, 50 um below the rigid pose: 45 % in 1 um);
//!   the half-space reference there lies between the two solutions, nearer the one region's
//!   (test `just_past_a_region_split_the_strips_follow_the_half_space`). Neighbours are paired
//!   in strip order, each region in at most one pair: with three regions in a row, the middle
//!   one near both, N jumps where the pairing changes (14.7 % in a review's probe); the band
//!   has at most two regions (two seeds). Each region keeps its own patch, its force, centroid
//!   and contact strips from the blended shares, its ellipse from its own solution: only the
//!   elastic normal force is continuous at the split; what the creep model receives is not
//!   (one point becomes two: in the double-well test the ellipses' Σab rises 14 % and a second
//!   point with 28 % of N appears), nor the normal damping, which acts per point.
//! - **Equivalent ellipse** for the creep model: `a` = the largest half-length (the larger of
//!   `max x_j` and `x(s0) = sqrt(ε δ_R / A(s0))`), `b` = area / (π a): an ellipse with the
//!   patch's length and area, not its shape (a flat-topped or long narrow patch's spin and
//!   lateral creep response differ from that ellipse's).
//!
//! Not here: the tangential problem; the strips' geometry (the caller's).
//!
//! Everything is in SI units; [`KikPiotrowski::solve`] allocates nothing.

use std::f64::consts::PI;

use super::hertz::{elliptic_k_e, ContactModulus};
use super::smoothstep;

/// The paper's virtual-penetration factor ε (Piotrowski & Kik 2008): contact where the overlap
/// exceeds `(1 - ε) δ`. Passed explicitly to [`KikPiotrowski::new`].
pub const PAPER_VIRTUAL_PENETRATION: f64 = 0.55;

/// Neighbouring overlap regions closer than this many times the narrower one's width are
/// blended with their solution as one region ([`KikPiotrowski::solve`]; a numerical setting of
/// the model, like [`HUMP_BLEND`]: the length of the blend in the gap between them).
pub const REGION_BLEND: f64 = 2.0;

/// Most patches (connected overlap regions) one [`KikPiotrowski::solve`] returns.
pub const MAX_PATCHES: usize = 4;

/// Where a region's second-highest hump comes within this fraction of the highest's overlap,
/// the patch blends the conditions at both (`KikPiotrowski::solve`; a numerical setting of the
/// model, not of the data: the width of the blend in hump height).
pub const HUMP_BLEND: f64 = 0.2;

/// Errors of the Kik-Piotrowski solution; each names the offending input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KpError {
    /// A constructor parameter is not valid.
    #[error("Kik-Piotrowski: {name} = {value} is not valid ({why})")]
    Parameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is required.
        why: &'static str,
    },
    /// A slice's length differs from the number of strip centres.
    #[error("Kik-Piotrowski strips: {name} has {len} entries for {strips} strip centres")]
    Length {
        /// Slice name.
        name: &'static str,
        /// Its length.
        len: usize,
        /// Number of strip centres.
        strips: usize,
    },
    /// A strip value is not finite.
    #[error("Kik-Piotrowski strips: {name}[{index}] = {value} is not finite")]
    NotFinite {
        /// Slice name.
        name: &'static str,
        /// Strip index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A strip width or curvature is not positive.
    #[error("Kik-Piotrowski strips: {name}[{index}] = {value} must be positive")]
    NotPositive {
        /// Slice name.
        name: &'static str,
        /// Strip index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Strip centres not strictly increasing.
    #[error("Kik-Piotrowski strips: centre[{index}] = {value} m does not follow centre[{before}] = {previous} m", before = .index - 1)]
    Unsorted {
        /// Strip index.
        index: usize,
        /// Its centre, m.
        value: f64,
        /// The previous centre, m.
        previous: f64,
    },
    /// Neighbouring strips overlap (by more than 1e-6 of the narrower width).
    #[error("Kik-Piotrowski strips: strip {index} (centre {centre} m, width {width} m) overlaps strip {before} by {overlap} m", before = .index - 1)]
    StripsOverlap {
        /// Strip index.
        index: usize,
        /// Its centre, m.
        centre: f64,
        /// Its width, m.
        width: f64,
        /// Overlap of the two strips, m.
        overlap: f64,
    },
    /// More overlap regions than [`MAX_PATCHES`].
    #[error("Kik-Piotrowski: {count} overlap regions, at most {max} patches are supported")]
    TooManyPatches {
        /// Regions found.
        count: usize,
        /// The limit.
        max: usize,
    },
}

/// The strips across the contact band (see the module doc); all slices of one length.
#[derive(Debug, Clone, Copy)]
pub struct Strips<'a> {
    /// Strip centres `s_j`, m, strictly increasing.
    pub centre: &'a [f64],
    /// Strip widths `w_j`, m, positive.
    pub width: &'a [f64],
    /// Undeformed overlap `o_j`, m (positive where the surfaces interpenetrate).
    pub overlap: &'a [f64],
    /// Rolling-direction relative curvature `A_j`, 1/m, positive.
    pub rolling_curvature: &'a [f64],
}

/// Equivalent ellipse of a patch for the creep model (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EquivalentEllipse {
    /// Semi-axis along the rolling direction, m: the patch's largest half-length.
    pub a: f64,
    /// Lateral semi-axis, m: area / (π a).
    pub b: f64,
}

/// One contact patch (one connected overlap region).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KpPatch {
    /// Normal force N_R, N.
    pub normal_force: f64,
    /// Penetration δ_R (maximum overlap of the undeformed surfaces), m.
    pub penetration: f64,
    /// Where that maximum is, s0, m.
    pub peak: f64,
    /// Pressure coefficient C, Pa/m: `p(x, s) = C sqrt(x_j² - x²)` on strip j.
    pub pressure_coefficient: f64,
    /// Maximum pressure `C x(s0)` at (s0, x = 0), Pa, with `x(s0) = sqrt(ε δ_R / A(s0))`
    /// (A interpolated linearly between strip centres).
    pub max_pressure: f64,
    /// Patch area `Σ 2 x_j w_j`, m².
    pub area: f64,
    /// Force-weighted centroid `Σ F_j s_j / N`, m.
    pub centroid: f64,
    /// Equivalent ellipse for the creep model.
    pub ellipse: EquivalentEllipse,
    /// First strip of the overlap region.
    pub region_start: usize,
    /// One past the last strip of the overlap region.
    pub region_end: usize,
    /// First contact strip (`g_j > 0`).
    pub contact_start: usize,
    /// One past the last contact strip (strips in between may carry none).
    pub contact_end: usize,
}

impl KpPatch {
    /// The contact strips' index range.
    pub fn contact_strips(&self) -> std::ops::Range<usize> {
        self.contact_start..self.contact_end
    }
}

/// The patches of one solve, in strip order.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KpPatches {
    len: usize,
    items: [KpPatch; MAX_PATCHES],
}

impl KpPatches {
    /// The patches found (empty: no overlap).
    pub fn as_slice(&self) -> &[KpPatch] {
        &self.items[..self.len]
    }

    /// Number of patches.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No patch (no overlap anywhere).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Sum of the patches' normal forces, N.
    pub fn normal_force(&self) -> f64 {
        self.as_slice().iter().map(|p| p.normal_force).sum()
    }
}

/// Lowest and one past the highest octave of |η| the kernel table covers.
const OCTAVE_MIN: i32 = -26;
const OCTAVE_END: i32 = 20;
/// Intervals per octave (a power of two: indexed from the mantissa's top bits).
const SUB_BITS: u32 = 4;
const SUB: usize = 1 << SUB_BITS;

/// Φ(η) and its first two derivatives for η > 0, from complete elliptic integrals of modulus
/// `m = 1/sqrt(1 + η²)` (see the module doc).
fn phi_derivatives(eta: f64) -> (f64, f64) {
    let q = 1.0 + eta * eta;
    let root = q.sqrt();
    // elliptic_k_e takes the complementary modulus m' = η / sqrt(1 + η²).
    let (kk, _e, d) = elliptic_k_e(eta / root);
    // D = (K - E)/m² = (K - E) q; Φ' = 2 sqrt(q) (K - E) = 2 D / sqrt(q).
    let d1 = 2.0 * d / root;
    // Φ'' = -2 η ∫ sqrt(1-u²) (u² + η²)^(-3/2) du = -(2 η / sqrt(q)) (E/η² - D/q).
    let e = kk - d / q;
    let d2 = -2.0 * eta / root * (e / (eta * eta) - d / q);
    (d1, d2)
}

/// Small-η asymptote `2 η ln(4/η)` (relative error O(η²)).
fn phi_small(eta: f64) -> f64 {
    if eta == 0.0 {
        0.0
    } else {
        2.0 * eta * (4.0 / eta).ln()
    }
}

/// Large-η expansion `(π/2)(ln 4η + 1/2) + π/(32 η²) - 3π/(512 η⁴)`.
fn phi_large(eta: f64) -> f64 {
    let inv2 = 1.0 / (eta * eta);
    0.5 * PI * ((4.0 * eta).ln() + 0.5) + PI / 32.0 * inv2 - 3.0 * PI / 512.0 * inv2 * inv2
}

/// Gauss-Legendre nodes and weights on [-1, 1] by Newton's iteration on the Legendre recurrence
/// (`N` points; Φ's table uses 10, the tests' independent quadratures 20).
pub fn gauss_legendre<const N: usize>() -> ([f64; N], [f64; N]) {
    let mut x = [0.0; N];
    let mut w = [0.0; N];
    for (i, (xi, wi)) in x.iter_mut().zip(w.iter_mut()).enumerate() {
        let mut t = (PI * (i as f64 + 0.75) / (N as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, t);
            for k in 2..=N {
                let p2 = ((2 * k - 1) as f64 * t * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = N as f64 * (t * p1 - p0) / (t * t - 1.0);
            let step = p1 / dp;
            t -= step;
            if step.abs() < 1e-16 {
                break;
            }
        }
        *xi = t;
        *wi = 2.0 / ((1.0 - t * t) * dp * dp);
    }
    (x, w)
}

/// The tabulated strip kernel Φ (see the module doc).
#[derive(Debug, Clone, PartialEq)]
struct PhiTable {
    /// Per interval, the quintic's coefficients in the local coordinate t ∈ [0, 1).
    coeffs: Vec<[f64; 6]>,
}

impl PhiTable {
    fn new() -> Self {
        let octaves = (OCTAVE_END - OCTAVE_MIN) as usize;
        let intervals = octaves * SUB;
        let node = |i: usize| {
            let octave = OCTAVE_MIN + (i / SUB) as i32;
            2f64.powi(octave) * (1.0 + (i % SUB) as f64 / SUB as f64)
        };
        let (gx, gw) = gauss_legendre::<10>();
        let mut coeffs = Vec::with_capacity(intervals);
        let mut eta0 = node(0);
        let mut f0 = phi_small(eta0);
        let (mut d0, mut s0) = phi_derivatives(eta0);
        for i in 0..intervals {
            let eta1 = node(i + 1);
            let h = eta1 - eta0;
            let mut integral = 0.0;
            for (x, w) in gx.iter().zip(&gw) {
                integral += w * phi_derivatives(eta0 + 0.5 * h * (1.0 + x)).0;
            }
            let f1 = f0 + 0.5 * h * integral;
            let (d1, s1) = phi_derivatives(eta1);
            // Quintic Hermite in t = (η - η0)/h: value, slope and curvature at both ends.
            let (c0, c1, c2) = (f0, d0 * h, 0.5 * s0 * h * h);
            let r0 = f1 - (c0 + c1 + c2);
            let r1 = d1 * h - (c1 + 2.0 * c2);
            let r2 = s1 * h * h - 2.0 * c2;
            coeffs.push([
                c0,
                c1,
                c2,
                10.0 * r0 - 4.0 * r1 + 0.5 * r2,
                -15.0 * r0 + 7.0 * r1 - r2,
                6.0 * r0 - 3.0 * r1 + 0.5 * r2,
            ]);
            (eta0, f0, d0, s0) = (eta1, f1, d1, s1);
        }
        Self { coeffs }
    }

    /// Φ(η), odd: the table for |η| in [2⁻²⁶, 2²⁰), the asymptotes outside (out of line, so
    /// that the hot path keeps its registers).
    #[inline]
    fn eval(&self, eta: f64) -> f64 {
        let magnitude = eta.abs();
        let bits = magnitude.to_bits();
        let octave = (bits >> 52) as i32 - 1023 - OCTAVE_MIN;
        let value = if (0..OCTAVE_END - OCTAVE_MIN).contains(&octave) {
            let sub = ((bits >> (52 - SUB_BITS)) & (SUB as u64 - 1)) as usize;
            let frac_bits = 52 - SUB_BITS;
            let t = (bits & ((1u64 << frac_bits) - 1)) as f64 * (1.0 / (1u64 << frac_bits) as f64);
            let c = &self.coeffs[octave as usize * SUB + sub];
            // Estrin's scheme: a shorter dependency chain than Horner's.
            let t2 = t * t;
            (c[0] + c[1] * t) + t2 * ((c[2] + c[3] * t) + t2 * (c[4] + c[5] * t))
        } else {
            phi_outside(magnitude)
        };
        value.copysign(eta)
    }
}

/// Φ(η) for η ≥ 0 outside the table: the asymptotes.
#[cold]
#[inline(never)]
fn phi_outside(eta: f64) -> f64 {
    if eta < 1.0 {
        phi_small(eta)
    } else {
        phi_large(eta)
    }
}

/// Kik-Piotrowski normal contact solver: contact modulus, virtual-penetration factor ε and the
/// tabulated strip kernel.
#[derive(Debug, Clone, PartialEq)]
pub struct KikPiotrowski {
    e_star: f64,
    virtual_penetration: f64,
    phi: PhiTable,
}

/// A strip's contribution, accumulated per patch.
#[derive(Default)]
struct PatchSums {
    /// Σ x_j² [Φ(η_b) - Φ(η_a)], m².
    influence: f64,
    /// Σ x_j² w_j, m³.
    force_weight: f64,
    /// Σ x_j² w_j s_j, m⁴.
    moment: f64,
    /// Σ 2 x_j w_j, m².
    area: f64,
    /// max x_j, m.
    max_half_length: f64,
    contact_start: usize,
    contact_end: usize,
}

impl KikPiotrowski {
    /// Solver for the contact modulus `modulus` and the virtual-penetration factor
    /// `virtual_penetration` ε ∈ (0, 1] ([`PAPER_VIRTUAL_PENETRATION`] is the paper's 0.55).
    /// Tabulates the strip kernel (0.4 ms measured, release build).
    pub fn new(modulus: ContactModulus, virtual_penetration: f64) -> Result<Self, KpError> {
        let e_star = modulus.e_star;
        if !(e_star.is_finite() && e_star > 0.0) {
            return Err(KpError::Parameter {
                name: "e_star",
                value: e_star,
                why: "a positive finite contact modulus in Pa",
            });
        }
        let eps = virtual_penetration;
        if !(eps.is_finite() && eps > 0.0 && eps <= 1.0) {
            return Err(KpError::Parameter {
                name: "virtual_penetration",
                value: eps,
                why: "a factor in (0, 1]",
            });
        }
        Ok(Self {
            e_star,
            virtual_penetration: eps,
            phi: PhiTable::new(),
        })
    }

    /// The contact modulus E*, Pa.
    pub fn e_star(&self) -> f64 {
        self.e_star
    }

    /// The virtual-penetration factor ε.
    pub fn virtual_penetration(&self) -> f64 {
        self.virtual_penetration
    }

    /// The strip kernel `Φ(η) = ∫_{-1}^{1} sqrt(1 - u²) asinh(η / |u|) du` (tabulated).
    pub fn strip_kernel(&self, eta: f64) -> f64 {
        self.phi.eval(eta)
    }

    /// Normal contact on `strips`: one patch per connected overlap region, and each strip's
    /// normal-force share F_j (N) written into `force_share` (zero outside contact; the caller
    /// sums `F_j n_j` with each strip's normal). On error `force_share` is zeroed.
    pub fn solve(&self, strips: &Strips, force_share: &mut [f64]) -> Result<KpPatches, KpError> {
        force_share.iter_mut().for_each(|f| *f = 0.0);
        check_strips(strips, force_share.len())?;
        let o = strips.overlap;
        let n = o.len();
        // the overlap regions (start, end, strip of the largest overlap)
        let mut regions = [(0usize, 0usize, 0usize); MAX_PATCHES];
        let mut count = 0;
        let mut j = 0;
        while j < n {
            if o[j] <= 0.0 {
                j += 1;
                continue;
            }
            let start = j;
            let mut peak = j;
            while j < n && o[j] > 0.0 {
                if o[j] > o[peak] {
                    peak = j;
                }
                j += 1;
            }
            if count < MAX_PATCHES {
                regions[count] = (start, j, peak);
            }
            count += 1;
        }
        if count > MAX_PATCHES {
            return Err(KpError::TooManyPatches {
                count,
                max: MAX_PATCHES,
            });
        }
        let mut patches = KpPatches {
            len: count,
            ..KpPatches::default()
        };
        let mut i = 0;
        while i < count {
            if i + 1 < count {
                let merged = merge_weight(strips, regions[i], regions[i + 1]);
                if merged > 0.0 {
                    let pair =
                        self.near_regions(strips, regions[i], regions[i + 1], merged, force_share);
                    patches.items[i..i + 2].copy_from_slice(&pair);
                    i += 2;
                    continue;
                }
            }
            let (start, end, peak) = regions[i];
            patches.items[i] = self.region_patch(strips, start, end, peak, force_share, None);
            i += 1;
        }
        Ok(patches)
    }

    /// The patches of two neighbouring regions `r1`, `r2` ((start, end, peak) each) that nearly
    /// touch: the strips' shares are `merged` times those of the two solved as one region (the
    /// condition at the higher hump, the other's pressure in its 1/r integral: what the regions
    /// were before the saddle between them fell below zero) plus `1 - merged` times those of
    /// each solved alone. Each region's patch takes its normal force, centroid and contact
    /// strips from those shares, its penetration, peak, pressure and ellipse from its own
    /// solution (they are the region's geometry and the creep model's input; a region that
    /// splits off starts a creep point of its own, as before).
    fn near_regions(
        &self,
        strips: &Strips,
        r1: (usize, usize, usize),
        r2: (usize, usize, usize),
        merged: f64,
        force_share: &mut [f64],
    ) -> [KpPatch; 2] {
        let o = strips.overlap;
        let (start, end) = (r1.0, r2.1);
        force_share[start..end].iter_mut().for_each(|f| *f = 0.0);
        let top = if o[r2.2] > o[r1.2] { r2.2 } else { r1.2 };
        // its shares only: the patch is each region's, below
        self.region_patch(strips, start, end, top, force_share, Some(merged));
        [r1, r2].map(|(start, end, peak)| {
            let mut patch =
                self.region_patch(strips, start, end, peak, force_share, Some(1.0 - merged));
            let (mut force, mut moment) = (0.0, 0.0);
            let (mut first, mut last) = (end, start);
            for (j, (&f, &s)) in force_share[start..end]
                .iter()
                .zip(&strips.centre[start..end])
                .enumerate()
            {
                if f > 0.0 {
                    force += f;
                    moment += f * s;
                    first = first.min(start + j);
                    last = start + j + 1;
                }
            }
            // where the region carries nothing (solved as one below the other's floor, at a
            // weight of exactly 1) its patch carries nothing either
            patch.normal_force = force;
            if force > 0.0 {
                patch.centroid = moment / force;
                patch.contact_start = first;
                patch.contact_end = last;
            } else {
                patch.contact_start = patch.contact_start.min(patch.contact_end);
                patch.contact_end = patch.contact_start;
            }
            patch
        })
    }

    /// The patch of the overlap region `start..end` whose largest overlap is at strip `peak`,
    /// continuous where the region has two humps of nearly equal height: the condition is
    /// imposed at one point, the highest hump's, and where a second hump rises past it that
    /// point would move across the saddle at once (N jumped by up to 57 % in 1 um of wheelset
    /// shift). Where the second-highest hump (a local maximum with prominence `p` above the
    /// saddle between them) is within `HUMP_BLEND` of the highest's overlap, the two
    /// solutions are blended: the second's weight `w2 = (1 - S(d / h)) S(p / h) / 2`, `d` the
    /// height difference, `h = HUMP_BLEND δ`, `S` the smoothstep; equal humps half each.
    ///
    /// `added`: as [`Self::patch`]'s.
    fn region_patch(
        &self,
        strips: &Strips,
        start: usize,
        end: usize,
        peak: usize,
        force_share: &mut [f64],
        added: Option<f64>,
    ) -> KpPatch {
        let o = strips.overlap;
        let top = o[peak];
        let h = HUMP_BLEND * top;
        // the second-highest hump and its prominence above the saddle toward `peak`
        let mut second: Option<(usize, f64)> = None;
        for k in start + 1..end.saturating_sub(1) {
            if k == peak || !(o[k] > o[k - 1] && o[k] >= o[k + 1]) || top - o[k] >= h {
                continue;
            }
            let between = if k < peak { k..peak } else { peak..k + 1 };
            let saddle = o[between].iter().cloned().fold(f64::INFINITY, f64::min);
            let prominence = o[k] - saddle;
            if prominence > 0.0 && second.is_none_or(|(q, _)| o[k] > o[q]) {
                second = Some((k, prominence));
            }
        }
        let w2 = second.map_or(0.0, |(k, p)| {
            0.5 * (1.0 - smoothstep((top - o[k]) / h)) * smoothstep(p / h)
        });
        let Some((k, _)) = second.filter(|_| w2 > 0.0) else {
            return self.patch(strips, start, end, peak, force_share, added);
        };
        let scale = match added {
            Some(w) => w,
            None => {
                force_share[start..end].iter_mut().for_each(|f| *f = 0.0);
                1.0
            }
        };
        let w1 = 1.0 - w2;
        let a = self.patch(strips, start, end, peak, force_share, Some(scale * w1));
        let b = self.patch(strips, start, end, k, force_share, Some(scale * w2));
        let mix = |x: f64, y: f64| w1 * x + w2 * y;
        let normal_force = mix(a.normal_force, b.normal_force);
        let area = mix(a.area, b.area);
        let ellipse_a = mix(a.ellipse.a, b.ellipse.a);
        KpPatch {
            normal_force,
            penetration: mix(a.penetration, b.penetration),
            peak: mix(a.peak, b.peak),
            pressure_coefficient: mix(a.pressure_coefficient, b.pressure_coefficient),
            max_pressure: mix(a.max_pressure, b.max_pressure),
            area,
            centroid: if normal_force > 0.0 {
                (w1 * a.normal_force * a.centroid + w2 * b.normal_force * b.centroid) / normal_force
            } else {
                a.centroid
            },
            ellipse: EquivalentEllipse {
                a: ellipse_a,
                b: area / (PI * ellipse_a),
            },
            region_start: start,
            region_end: end,
            contact_start: a.contact_start.min(b.contact_start),
            contact_end: a.contact_end.max(b.contact_end),
        }
    }

    /// The patch of the overlap region `start..end` whose largest overlap is at strip `peak`.
    ///
    /// `added`: `None` writes the strips' shares into `force_share` (the region's slice
    /// overwritten); `Some(w)` adds `w` times them to what is there (a blend of two conditions).
    fn patch(
        &self,
        strips: &Strips,
        start: usize,
        end: usize,
        peak: usize,
        force_share: &mut [f64],
        added: Option<f64>,
    ) -> KpPatch {
        let write = added.is_none();
        let (mut delta, mut s0) = parabola_peak(strips.centre, strips.overlap, peak);
        let mut sums = self.sums(strips, start, end, delta, s0, force_share, write);
        if sums.force_weight == 0.0 {
            // The parabola extrapolated beyond every strip's reach (an overlap kinked at the
            // strip scale): fall back to the largest strip value.
            delta = strips.overlap[peak];
            s0 = strips.centre[peak];
            sums = self.sums(strips, start, end, delta, s0, force_share, write);
        }
        if sums.influence <= 0.0 {
            // Every contact strip's g/A underflowed (an overlap below ~1e-300 m): no force.
            if write {
                force_share[start..end].iter_mut().for_each(|f| *f = 0.0);
            }
            return KpPatch {
                penetration: delta,
                peak: s0,
                region_start: start,
                region_end: end,
                contact_start: peak,
                contact_end: peak,
                ..KpPatch::default()
            };
        }
        let c = PI * self.e_star * delta / sums.influence;
        let share = 0.5 * PI * c;
        match added {
            None => {
                for f in &mut force_share[sums.contact_start..sums.contact_end] {
                    *f *= share;
                }
            }
            Some(weight) => {
                let floor = (1.0 - self.virtual_penetration) * delta;
                let scale = share * weight;
                let range = sums.contact_start..sums.contact_end;
                let rows = strips.overlap[range.clone()]
                    .iter()
                    .zip(&strips.rolling_curvature[range.clone()])
                    .zip(&strips.width[range.clone()])
                    .zip(&mut force_share[range]);
                for (((&o, &a), &w), f) in rows {
                    let g = o - floor;
                    if g > 0.0 {
                        *f += g / a * w * scale;
                    }
                }
            }
        }
        let x_peak = (self.virtual_penetration * delta
            / curvature_at(strips.centre, strips.rolling_curvature, peak, s0))
        .sqrt();
        let a = x_peak.max(sums.max_half_length);
        KpPatch {
            normal_force: share * sums.force_weight,
            penetration: delta,
            peak: s0,
            pressure_coefficient: c,
            max_pressure: c * x_peak,
            area: sums.area,
            centroid: sums.moment / sums.force_weight,
            ellipse: EquivalentEllipse {
                a,
                b: sums.area / (PI * a),
            },
            region_start: start,
            region_end: end,
            contact_start: sums.contact_start,
            contact_end: sums.contact_end,
        }
    }

    /// Contact strips of the region at penetration `delta` with its peak at `s0`; writes
    /// `x_j² w_j` into `force_share` (scaled to forces by the caller).
    #[allow(clippy::too_many_arguments)]
    fn sums(
        &self,
        strips: &Strips,
        start: usize,
        end: usize,
        delta: f64,
        s0: f64,
        force_share: &mut [f64],
        write: bool,
    ) -> PatchSums {
        let floor = (1.0 - self.virtual_penetration) * delta;
        let mut sums = PatchSums {
            contact_start: end,
            contact_end: start,
            ..PatchSums::default()
        };
        let rows = strips.centre[start..end]
            .iter()
            .zip(&strips.width[start..end])
            .zip(&strips.overlap[start..end])
            .zip(&strips.rolling_curvature[start..end])
            .zip(&mut force_share[start..end]);
        for (j, ((((&s, &w), &o), &a), share)) in (start..end).zip(rows) {
            let g = o - floor;
            if write {
                *share = 0.0;
            }
            if g <= 0.0 {
                continue;
            }
            let x2 = g / a;
            if x2 == 0.0 {
                // g/A underflowed: no length, no force (and no 0 * inf below).
                continue;
            }
            let x = x2.sqrt();
            let inv = 1.0 / x;
            let rel = s - s0;
            let eta_a = (rel - 0.5 * w) * inv;
            let eta_b = (rel + 0.5 * w) * inv;
            sums.influence += x2 * (self.phi.eval(eta_b) - self.phi.eval(eta_a));
            let fw = x2 * w;
            if write {
                *share = fw;
            }
            sums.force_weight += fw;
            sums.moment += fw * s;
            sums.area += 2.0 * x * w;
            sums.max_half_length = sums.max_half_length.max(x);
            sums.contact_start = sums.contact_start.min(j);
            sums.contact_end = j + 1;
        }
        sums
    }
}

/// How far two neighbouring overlap regions ((start, end, peak) each, `r1` before `r2`) are
/// solved as one: 1 where they touch, falling smoothly (smoothstep) to 0 where the gap between
/// them has grown to [`REGION_BLEND`] times the narrower one's width (see the module doc).
fn merge_weight(strips: &Strips, r1: (usize, usize, usize), r2: (usize, usize, usize)) -> f64 {
    let (a1, b1) = region_extent(strips, r1.0, r1.1);
    let (a2, b2) = region_extent(strips, r2.0, r2.1);
    let length = REGION_BLEND * (b1 - a1).min(b2 - a2);
    if length <= 0.0 {
        return 0.0;
    }
    1.0 - smoothstep((a2 - b1) / length)
}

/// Where the overlap of the region `start..end` crosses zero on either side, m: linear between
/// its edge strip and the strip beyond (continuous as the region grows by a strip); the outer
/// edge of the strip at the end of the array.
fn region_extent(strips: &Strips, start: usize, end: usize) -> (f64, f64) {
    let (s, o, w) = (strips.centre, strips.overlap, strips.width);
    let low = if start > 0 {
        let t = -o[start - 1] / (o[start] - o[start - 1]);
        s[start - 1] + t * (s[start] - s[start - 1])
    } else {
        s[start] - 0.5 * w[start]
    };
    let high = if end < s.len() {
        let t = o[end - 1] / (o[end - 1] - o[end]);
        s[end - 1] + t * (s[end] - s[end - 1])
    } else {
        s[end - 1] + 0.5 * w[end - 1]
    };
    (low, high)
}

/// Vertex of the parabola through the overlap at strip `peak` (the region's largest) and its
/// two neighbours: `(δ, s0)`; the strip's own value at the ends of the array or on a flat top.
fn parabola_peak(centre: &[f64], overlap: &[f64], peak: usize) -> (f64, f64) {
    let (sj, oj) = (centre[peak], overlap[peak]);
    if peak == 0 || peak + 1 == overlap.len() {
        return (oj, sj);
    }
    let (h1, h2) = (sj - centre[peak - 1], centre[peak + 1] - sj);
    let slope_left = (oj - overlap[peak - 1]) / h1;
    let slope_right = (overlap[peak + 1] - oj) / h2;
    // p(s) = oj + b (s - sj) + c (s - sj)², c ≤ 0 since oj is the largest of the three.
    let c = (slope_right - slope_left) / (h1 + h2);
    if c >= 0.0 {
        return (oj, sj);
    }
    let b = slope_left + c * h1;
    let t = -b / (2.0 * c);
    (oj - b * b / (4.0 * c), sj + t)
}

/// `A` at s0, linear between the strip centres around it (s0 lies within a strip spacing of
/// strip `peak`).
fn curvature_at(centre: &[f64], curvature: &[f64], peak: usize, s0: f64) -> f64 {
    let (i, k) = if s0 >= centre[peak] {
        if peak + 1 == centre.len() {
            return curvature[peak];
        }
        (peak, peak + 1)
    } else {
        if peak == 0 {
            return curvature[peak];
        }
        (peak - 1, peak)
    };
    let u = ((s0 - centre[i]) / (centre[k] - centre[i])).clamp(0.0, 1.0);
    curvature[i] + u * (curvature[k] - curvature[i])
}

/// Validate the strips (lengths, finiteness, positivity, order, no overlap of strips): one pass
/// over the strips; the offending input is looked for only on failure.
fn check_strips(strips: &Strips, out_len: usize) -> Result<(), KpError> {
    let n = strips.centre.len();
    for (name, len) in [
        ("width", strips.width.len()),
        ("overlap", strips.overlap.len()),
        ("rolling_curvature", strips.rolling_curvature.len()),
        ("force_share", out_len),
    ] {
        if len != n {
            return Err(KpError::Length {
                name,
                len,
                strips: n,
            });
        }
    }
    let mut previous_end = f64::NEG_INFINITY;
    let mut previous = (f64::NEG_INFINITY, f64::INFINITY);
    for j in 0..n {
        let (s, w) = (strips.centre[j], strips.width[j]);
        let (o, a) = (strips.overlap[j], strips.rolling_curvature[j]);
        let finite = s.is_finite() & w.is_finite() & o.is_finite() & a.is_finite();
        let start = s - 0.5 * w;
        let overlap = previous_end - start;
        // Non-short-circuit `&`: few branches per strip in the common case.
        if finite
            & (w > 0.0)
            & (a > 0.0)
            & (s > previous.0)
            & (overlap <= 1e-6 * w)
            & (overlap <= 1e-6 * previous.1)
        {
            previous_end = s + 0.5 * w;
            previous = (s, w);
            continue;
        }
        for (name, value) in [
            ("centre", s),
            ("width", w),
            ("overlap", o),
            ("rolling_curvature", a),
        ] {
            if !value.is_finite() {
                return Err(KpError::NotFinite {
                    name,
                    index: j,
                    value,
                });
            }
        }
        for (name, value) in [("width", w), ("rolling_curvature", a)] {
            if value <= 0.0 {
                return Err(KpError::NotPositive {
                    name,
                    index: j,
                    value,
                });
            }
        }
        if s <= previous.0 {
            return Err(KpError::Unsorted {
                index: j,
                value: s,
                previous: previous.0,
            });
        }
        return Err(KpError::StripsOverlap {
            index: j,
            centre: s,
            width: w,
            overlap,
        });
    }
    Ok(())
}
