//! Tangential wheel-rail contact: creepages, creep forces with spin, and the wheelset spin speed
//! from the axle-torque balance.
//!
//! # Conventions (SI units throughout)
//! Contact frame of a point, right-handed `(t1, t2, n)`:
//! - `n`: contact normal, pointing from the rail into the wheel (the direction of the normal force
//!   on the wheel);
//! - `t1`: the wheel's rolling direction (forward, perpendicular to the axle, in the tangent plane);
//! - `t2 = n × t1`: lateral in the tangent plane, with a positive component along the wheelset's
//!   +y axis (to the left) on both wheels.
//!
//! Creepages are Kalker's: the rigid slip velocity of the wheel relative to the rail at the contact
//! point, divided by the reference speed `max(|V|, V_min)`:
//! `ξx = v_slip·t1 / V_ref`, `ξy = v_slip·t2 / V_ref` (dimensionless), spin `φ = ω_wheel·n / V_ref`
//! (1/m). `ξx > 0` means the wheel surface moves forward relative to the rail (the wheel turns
//! slower than rolling: braking); `ξx < 0` is traction.
//!
//! Forces are those ON THE WHEEL, in N, along `t1` (`fx`) and `t2` (`fy`); `mz` (N m) is the spin
//! moment on the wheel about `n`. Kalker's linear theory in this convention
//! (`c = sqrt(a b)`, G the shear modulus):
//! ```text
//! fx = -G c² C11 ξx
//! fy = -G c² C22 ξy - G c³ C23 φ
//! mz =  G c³ C23 ξy - G c⁴ C33 φ
//! ```
//! The saturated laws [`polach`] (Polach 1999/2000, no reduction factors: kA = kS = 1, constant
//! friction) and [`fastsim`] (Kalker 1982, parabolic pressure, three flexibilities) tend to these
//! at small creepage and to `|F| = μ N` at large creepage.

use std::f64::consts::PI;
use std::path::Path;

use serde::Deserialize;

/// Errors of the creep-force module; each names its input or data file.
#[derive(Debug, thiserror::Error)]
pub enum CreepError {
    /// A data file could not be read.
    #[error("reading {path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A data file is malformed or holds unphysical values.
    #[error("{origin}: {message}")]
    Data {
        /// File (or other origin) of the data.
        origin: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A numerical input is out of range.
    #[error("{name} = {value}: {why}")]
    Input {
        /// Input name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Why it is refused.
        why: &'static str,
    },
    /// The axle-torque balance has no solution (the wheelset would slide).
    #[error("axle-torque balance: {0}")]
    Spin(String),
}

/// Errors of [`brent`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RootError {
    /// f(a) and f(b) have the same sign.
    NotBracketed,
    /// No convergence within the iteration limit.
    NoConvergence,
}

/// Brent's method for a root of `f` in `[a, b]`, given `fa = f(a)`, `fb = f(b)` of opposite
/// signs; stops when the bracket is below `tol` (absolute, in x).
pub fn brent<F: FnMut(f64) -> f64>(
    mut f: F,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
    tol: f64,
    max_iter: usize,
) -> Result<f64, RootError> {
    if fa == 0.0 {
        return Ok(a);
    }
    if fb == 0.0 {
        return Ok(b);
    }
    if fa.is_nan() || fb.is_nan() || fa.signum() == fb.signum() {
        return Err(RootError::NotBracketed);
    }
    let mut c = a;
    let mut fc = fa;
    let mut d = b - a;
    let mut e = d;
    for _ in 0..max_iter {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return Ok(b);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation, or the secant step when only two points differ.
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
        if fb.is_nan() {
            return Err(RootError::NoConvergence);
        }
    }
    Err(RootError::NoConvergence)
}

// ---------------------------------------------------------------------------------------------
// Data: material and Kalker's coefficients
// ---------------------------------------------------------------------------------------------

/// Contact material and friction data (from a TOML file; every key required).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactMaterial {
    /// Young's modulus E of wheel and rail, Pa.
    pub young_modulus: f64,
    /// Poisson's ratio ν.
    pub poisson_ratio: f64,
    /// Shear modulus G, Pa.
    pub shear_modulus: f64,
    /// Coefficient of friction μ (constant).
    pub friction: f64,
    /// Minimum reference speed for the creepage normalisation, m/s.
    pub v_min: f64,
}

impl ContactMaterial {
    /// Parse and check; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, CreepError> {
        let m: Self = toml::from_str(text).map_err(|e| CreepError::Data {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        m.check(origin)?;
        Ok(m)
    }

    /// Refuses unphysical values (non-positive moduli, friction or V_min; Poisson's ratio
    /// outside [0, 0.5)); `origin` names the source (file and table) in the error.
    pub fn check(&self, origin: &str) -> Result<(), CreepError> {
        let m = self;
        let bad = |key: &str, v: f64| CreepError::Data {
            origin: origin.to_string(),
            message: format!("key `{key}` = {v} is out of range"),
        };
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(m.young_modulus) {
            return Err(bad("young_modulus", m.young_modulus));
        }
        if !(m.poisson_ratio.is_finite() && (0.0..0.5).contains(&m.poisson_ratio)) {
            return Err(bad("poisson_ratio", m.poisson_ratio));
        }
        if !pos(m.shear_modulus) {
            return Err(bad("shear_modulus", m.shear_modulus));
        }
        if !pos(m.friction) {
            return Err(bad("friction", m.friction));
        }
        if !pos(m.v_min) {
            return Err(bad("v_min", m.v_min));
        }
        Ok(())
    }

    /// Read from a TOML file.
    pub fn load(path: &Path) -> Result<Self, CreepError> {
        let text = read(path)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }
}

fn read(path: &Path) -> Result<String, CreepError> {
    std::fs::read_to_string(path).map_err(|source| CreepError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Kalker's coefficients at one ellipse ratio and Poisson ratio (dimensionless).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalkerCoefficients {
    /// Longitudinal creepage.
    pub c11: f64,
    /// Lateral creepage.
    pub c22: f64,
    /// Lateral creepage - spin coupling.
    pub c23: f64,
    /// Spin.
    pub c33: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTable {
    poisson_ratios: Vec<f64>,
    row: Vec<RawRow>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRow {
    a_over_b: Option<f64>,
    b_over_a: Option<f64>,
    c11: Vec<f64>,
    c22: Vec<f64>,
    c23: Vec<f64>,
    c33: Vec<f64>,
}

/// Kalker's table over the ellipse ratio and Poisson's ratio, as read from its data file.
#[derive(Debug, Clone, PartialEq)]
pub struct KalkerTable {
    poisson: Vec<f64>,
    /// Ratio coordinate of each row: `a/b` for a <= b, `2 - b/a` for a > b (increasing).
    t: Vec<f64>,
    /// `values[row][coef][poisson column]`, coef = C11, C22, C23, C33.
    values: Vec<[Vec<f64>; 4]>,
}

/// Ratio coordinate of the table: `a/b` for `a <= b`, `2 - b/a` for `a > b`.
#[inline]
pub fn ratio_coordinate(a: f64, b: f64) -> f64 {
    if a <= b {
        a / b
    } else {
        2.0 - b / a
    }
}

impl KalkerTable {
    /// Parse and check; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, CreepError> {
        let err = |message: String| CreepError::Data {
            origin: origin.to_string(),
            message,
        };
        let raw: RawTable = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        let np = raw.poisson_ratios.len();
        if np < 2 {
            return Err(err(format!(
                "key `poisson_ratios` needs at least 2 values, has {np}"
            )));
        }
        for w in raw.poisson_ratios.windows(2) {
            if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                return Err(err(format!(
                    "key `poisson_ratios` must increase: {:?}",
                    raw.poisson_ratios
                )));
            }
        }
        if raw.row.len() < 2 {
            return Err(err("needs at least 2 [[row]] entries".into()));
        }
        let mut rows: Vec<(f64, [Vec<f64>; 4])> = Vec::with_capacity(raw.row.len());
        for (i, r) in raw.row.into_iter().enumerate() {
            let t = match (r.a_over_b, r.b_over_a) {
                (Some(g), None) if g > 0.0 && g <= 1.0 => g,
                (None, Some(g)) if g > 0.0 && g <= 1.0 => 2.0 - g,
                _ => {
                    return Err(err(format!(
                        "[[row]] {} needs exactly one of `a_over_b`, `b_over_a` in (0, 1]",
                        i + 1
                    )))
                }
            };
            for (name, v) in [
                ("c11", &r.c11),
                ("c22", &r.c22),
                ("c23", &r.c23),
                ("c33", &r.c33),
            ] {
                if v.len() != np {
                    return Err(err(format!(
                        "[[row]] {} key `{name}` has {} values, `poisson_ratios` has {np}",
                        i + 1,
                        v.len()
                    )));
                }
                if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
                    return Err(err(format!(
                        "[[row]] {} key `{name}` has a non-positive value {x}",
                        i + 1
                    )));
                }
            }
            rows.push((t, [r.c11, r.c22, r.c23, r.c33]));
        }
        rows.sort_by(|x, y| x.0.total_cmp(&y.0));
        for w in rows.windows(2) {
            if w[1].0 - w[0].0 < 1e-12 {
                return Err(err(format!(
                    "two [[row]] entries for the same ratio ({})",
                    w[0].0
                )));
            }
        }
        let (t, values) = rows.into_iter().unzip();
        Ok(Self {
            poisson: raw.poisson_ratios,
            t,
            values,
        })
    }

    /// Read from a TOML file.
    pub fn load(path: &Path) -> Result<Self, CreepError> {
        let text = read(path)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The table reduced to one Poisson ratio: Lagrange interpolation through all columns on
    /// `1/C` (close to linear in ν, as `C11 ∝ 1/(1-ν)` in the slender limits).
    pub fn at_poisson(&self, poisson: f64) -> Result<KalkerCurve, CreepError> {
        let (lo, hi) = (self.poisson[0], *self.poisson.last().unwrap_or(&0.0));
        if !(poisson.is_finite() && poisson >= lo && poisson <= hi) {
            return Err(CreepError::Input {
                name: "poisson_ratio",
                value: poisson,
                why: "outside the Poisson ratios of the Kalker table",
            });
        }
        let weights: Vec<f64> = (0..self.poisson.len())
            .map(|i| {
                let mut w = 1.0;
                for (j, &pj) in self.poisson.iter().enumerate() {
                    if j != i {
                        w *= (poisson - pj) / (self.poisson[i] - pj);
                    }
                }
                w
            })
            .collect();
        let interp = |col: &Vec<f64>| {
            let inv: f64 = col.iter().zip(&weights).map(|(c, w)| w / c).sum();
            1.0 / inv
        };
        let coefficients = self
            .values
            .iter()
            .map(|v| KalkerCoefficients {
                c11: interp(&v[0]),
                c22: interp(&v[1]),
                c23: interp(&v[2]),
                c33: interp(&v[3]),
            })
            .collect();
        Ok(KalkerCurve {
            t: self.t.clone(),
            coefficients,
            poisson,
        })
    }
}

/// Kalker's coefficients at one Poisson ratio over the ellipse ratio.
#[derive(Debug, Clone, PartialEq)]
pub struct KalkerCurve {
    t: Vec<f64>,
    coefficients: Vec<KalkerCoefficients>,
    /// Poisson's ratio the curve is taken at.
    poisson: f64,
}

/// Kalker's asymptotic forms for a slender ellipse, up to their constant factors
/// [src: J.J. Kalker, "Three-dimensional elastic bodies in rolling contact", 1990, Table E.3; the
/// same expressions as the CONTACT code's `linrol`]. `g` is the ratio of the short to the long
/// semi-axis; returns the g-dependence of (C11, C22, C23, C33).
///
/// - `a/b = g -> 0` (narrow in the rolling direction): `C11 = π²/(4(1-ν))`, `C22 = π²/4`,
///   `C23 = π √g / (3(1-ν)) (1 + ν (ln(16/g) - 5))`, `C33 = π² / (16 (1-ν) g)`;
/// - `b/a = g -> 0` (long in the rolling direction), `Λ = ln(16/g²)`:
///   `C11 = 2π / ((Λ-2ν) g) (1 + (3 - ln 4)/(Λ-2ν))`,
///   `C22 = 2π / g (1 + (1-ν)(3 - ln 4) / ((1-ν)Λ + 2ν)) / ((1-ν)Λ + 2ν)`,
///   `C23 = 2π / (3 g^{3/2} ((1-ν)Λ - 2 + 4ν))`; no C33 form is used on this side (C33 keeps the
///   end row's value).
fn slender_asymptote(g: f64, nu: f64, narrow_in_rolling: bool) -> [f64; 4] {
    if narrow_in_rolling {
        [
            PI * PI / (4.0 * (1.0 - nu)),
            PI * PI / 4.0,
            PI * g.sqrt() / (3.0 * (1.0 - nu)) * (1.0 + nu * ((16.0 / g).ln() - 5.0)),
            PI * PI / (16.0 * (1.0 - nu) * g),
        ]
    } else {
        let l = (16.0 / (g * g)).ln();
        let k = 3.0 - 4f64.ln();
        let d = (1.0 - nu) * l + 2.0 * nu;
        [
            2.0 * PI / ((l - 2.0 * nu) * g) * (1.0 + k / (l - 2.0 * nu)),
            2.0 * PI / g * (1.0 + (1.0 - nu) * k / d) / d,
            2.0 * PI / (3.0 * g.powf(1.5) * ((1.0 - nu) * l - 2.0 + 4.0 * nu)),
            f64::NAN, // not used: C33 is held at the end row
        ]
    }
}

impl KalkerCurve {
    /// Coefficients for semi-axes `a` (rolling) and `b` (lateral): linear interpolation in the
    /// ratio coordinate inside the table. Beyond its end rows (a/b < 0.1 or b/a < 0.1 in the
    /// shipped table; flange contact of S1002 / UIC60 reaches b/a = 0.04) Kalker's slender-ellipse
    /// asymptotes ([`slender_asymptote`]) take over, blended so as to be continuous at the end
    /// row: `C(g) = C_asym(g) (1 + (C_row/C_asym(g0) - 1) g/g0)`, g0 the end row's ratio (the
    /// shipped end rows lie within 4 % of the asymptotes). C33 is held at the end row for
    /// b/a < 0.1. A degenerate ratio (a or b zero or NaN) takes the end row.
    pub fn coefficients(&self, a: f64, b: f64) -> KalkerCoefficients {
        let t = ratio_coordinate(a, b);
        let n = self.t.len();
        if t.partial_cmp(&self.t[0]) != Some(std::cmp::Ordering::Greater) {
            // a/b below the first row (the first row is an a/b row in any sensible table)
            return self.beyond(0, a / b, true);
        }
        if t >= self.t[n - 1] {
            return self.beyond(n - 1, b / a, false);
        }
        let i = self.t.partition_point(|&x| x <= t); // 1..n-1
        let (t0, t1) = (self.t[i - 1], self.t[i]);
        let w = (t - t0) / (t1 - t0);
        let (c0, c1) = (&self.coefficients[i - 1], &self.coefficients[i]);
        let l = |x: f64, y: f64| x + w * (y - x);
        KalkerCoefficients {
            c11: l(c0.c11, c1.c11),
            c22: l(c0.c22, c1.c22),
            c23: l(c0.c23, c1.c23),
            c33: l(c0.c33, c1.c33),
        }
    }

    /// Beyond end row `row` at ratio `g` (short / long semi-axis): the blended asymptote.
    fn beyond(&self, row: usize, g: f64, narrow_in_rolling: bool) -> KalkerCoefficients {
        let end = self.coefficients[row];
        let t0 = self.t[row];
        let g0 = if t0 <= 1.0 { t0 } else { 2.0 - t0 };
        // The end row must be on the side being extended, and g a proper ratio below it.
        if !(g > 0.0 && g < g0) || (t0 <= 1.0) != narrow_in_rolling {
            return end;
        }
        let f = slender_asymptote(g, self.poisson, narrow_in_rolling);
        let f0 = slender_asymptote(g0, self.poisson, narrow_in_rolling);
        let w = g / g0;
        let blend = |c_end: f64, fg: f64, fg0: f64| {
            if fg.is_finite() && fg0.is_finite() && fg0 > 0.0 {
                fg * (1.0 + (c_end / fg0 - 1.0) * w)
            } else {
                c_end
            }
        };
        KalkerCoefficients {
            c11: blend(end.c11, f[0], f0[0]),
            c22: blend(end.c22, f[1], f0[1]),
            c23: blend(end.c23, f[2], f0[2]),
            c33: blend(end.c33, f[3], f0[3]),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Creep-force laws
// ---------------------------------------------------------------------------------------------

/// Creepages at a contact point (see the module doc for the sign convention).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Creepages {
    /// ξx, dimensionless.
    pub longitudinal: f64,
    /// ξy, dimensionless.
    pub lateral: f64,
    /// φ, 1/m.
    pub spin: f64,
}

/// Creep forces on the wheel at one point: `fx` along t1, `fy` along t2 (N), `mz` about n (N m).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CreepForces {
    /// Longitudinal force, N.
    pub fx: f64,
    /// Lateral force, N.
    pub fy: f64,
    /// Spin moment, N m.
    pub mz: f64,
}

/// The contact ellipse and its load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPatch {
    /// Semi-axis along the rolling direction, m.
    pub a: f64,
    /// Lateral semi-axis, m.
    pub b: f64,
    /// Normal force, N.
    pub normal_force: f64,
}

impl ContactPatch {
    fn active(&self) -> bool {
        self.normal_force > 0.0 && self.a > 0.0 && self.b > 0.0
    }
}

/// Kalker's linear theory (no saturation): the small-creepage limit of every law here.
pub fn kalker_linear(
    patch: &ContactPatch,
    cr: &Creepages,
    c: &KalkerCoefficients,
    shear_modulus: f64,
) -> CreepForces {
    let ab = patch.a * patch.b;
    let cc = ab.sqrt();
    let g = shear_modulus;
    CreepForces {
        fx: -g * ab * c.c11 * cr.longitudinal,
        fy: -g * ab * (c.c22 * cr.lateral + cc * c.c23 * cr.spin),
        mz: g * ab * cc * (c.c23 * cr.lateral - cc * c.c33 * cr.spin),
    }
}

/// Polach's method with spin (O. Polach, "A fast wheel-rail forces calculation computer code",
/// VSD 33 suppl., 1999), without reduction factors (kA = kS = 1), constant friction `friction`.
///
/// `F = (2 μN/π) (ε/(1+ε²) + atan ε)`, `ε = π G a b C_jj s_C / (4 μN)`,
/// `C_jj = sqrt((C11 ξx/s)² + (C22 ξy/s)²)`, `s_C = |(ξx, ξy_C)|` with
/// `ξy_C = ξy + φ a` when that increases `|ξy|`, else `ξy`; spin adds
/// `Fy_S = (9/16) a μN K_M (1 + 6.3 (1 - e^{-a/b})) φ / s_C` with Polach's `K_M(ε_M)`,
/// `ε_M = 8 G b sqrt(ab) C23 s_C / (3 (1 + 6.3 (1 - e^{-a/b})) μN)`. Signs follow the module
/// convention (forces on the wheel, Kalker's linear law as the limit). No spin moment: `mz = 0`.
pub fn polach(
    patch: &ContactPatch,
    cr: &Creepages,
    c: &KalkerCoefficients,
    shear_modulus: f64,
    friction: f64,
) -> CreepForces {
    PolachPoint::new(patch, c, shear_modulus, friction).forces(cr)
}

/// [`polach`] at one contact patch with the creepage-independent factors computed once (the
/// spin balance evaluates the same patch at several spin speeds).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PolachPoint {
    active: bool,
    a: f64,
    c11: f64,
    c22: f64,
    mu_n: f64,
    /// `π G a b / (4 μN)`: ε per unit of `C_jj s_C`
    eps_factor: f64,
    /// `8 G b sqrt(ab) C23 / (3 k_s μN)`: ε_M per unit of `s_C`
    eps_m_factor: f64,
    /// `(9/16) a μN k_s`
    spin_factor: f64,
}

impl PolachPoint {
    /// The factors of patch `patch` with Kalker's coefficients `c`, G `shear_modulus` (Pa) and
    /// μ `friction`.
    pub fn new(
        patch: &ContactPatch,
        c: &KalkerCoefficients,
        shear_modulus: f64,
        friction: f64,
    ) -> Self {
        if !patch.active() {
            return Self::default();
        }
        let (a, b) = (patch.a, patch.b);
        let mu_n = friction * patch.normal_force;
        let g = shear_modulus;
        let ks = 1.0 + 6.3 * (1.0 - (-a / b).exp());
        Self {
            active: true,
            a,
            c11: c.c11,
            c22: c.c22,
            mu_n,
            eps_factor: PI * g * a * b / (4.0 * mu_n),
            eps_m_factor: 8.0 * g * b * (a * b).sqrt() * c.c23 / (3.0 * ks * mu_n),
            spin_factor: 9.0 / 16.0 * a * mu_n * ks,
        }
    }

    /// Creep forces at creepages `cr`.
    #[inline]
    pub fn forces(&self, cr: &Creepages) -> CreepForces {
        self.forces_impl::<false>(cr, &Creepages::default()).0
    }

    /// [`Self::forces`] at `cr` and the derivative of its `fx` (N) along the creepage
    /// direction `dcr` (d fx / d lambda at `cr + lambda dcr`, lambda = 0): the exact chain rule
    /// of the same expressions (within the branch that `cr` lies in), for Newton's method on
    /// the spin balance.
    #[inline]
    pub fn forces_and_fx_rate(&self, cr: &Creepages, dcr: &Creepages) -> (CreepForces, f64) {
        self.forces_impl::<true>(cr, dcr)
    }

    #[inline]
    fn forces_impl<const RATE: bool>(&self, cr: &Creepages, dcr: &Creepages) -> (CreepForces, f64) {
        if !self.active {
            return (CreepForces::default(), 0.0);
        }
        let (sx, sy, phi) = (cr.longitudinal, cr.lateral, cr.spin);
        let (dsx, dsy, dphi) = (dcr.longitudinal, dcr.lateral, dcr.spin);
        let sy_spin = sy + phi * self.a;
        let (sy_c, dsy_c) = if sy_spin.abs() > sy.abs() {
            (sy_spin, dsy + dphi * self.a)
        } else {
            (sy, dsy)
        };
        let s_c = (sx * sx + sy_c * sy_c).sqrt();
        if s_c == 0.0 {
            return (CreepForces::default(), 0.0);
        }
        let s = (sx * sx + sy * sy).sqrt();
        let (c_jj, dc_jj) = if s > 0.0 {
            let (u, v) = (self.c11 * sx, self.c22 * sy);
            let q = (u * u + v * v).sqrt();
            let c_jj = q / s;
            let dc_jj = if RATE {
                let ds = (sx * dsx + sy * dsy) / s;
                let dq = (u * self.c11 * dsx + v * self.c22 * dsy) / q;
                (dq - c_jj * ds) / s
            } else {
                0.0
            };
            (c_jj, dc_jj)
        } else {
            (self.c22, 0.0)
        };
        let eps = self.eps_factor * c_jj * s_c;
        let f = 2.0 * self.mu_n / PI * (eps / (1.0 + eps * eps) + eps.atan());
        let eps_m = self.eps_m_factor * s_c;
        let e2 = eps_m * eps_m;
        let d = (e2 - 1.0) / (e2 + 1.0);
        let one_minus_d2 = 4.0 * e2 / ((e2 + 1.0) * (e2 + 1.0));
        let km = eps_m * (d * d * d / 3.0 - d * d / 2.0 + 1.0 / 6.0)
            - one_minus_d2 * one_minus_d2.sqrt() / 3.0;
        let fy_spin = self.spin_factor * km * phi / s_c;
        let forces = CreepForces {
            fx: -f * sx / s_c,
            fy: -f * sy / s_c + fy_spin,
            mz: 0.0,
        };
        if !RATE {
            return (forces, 0.0);
        }
        let ds_c = (sx * dsx + sy_c * dsy_c) / s_c;
        let deps = self.eps_factor * (dc_jj * s_c + c_jj * ds_c);
        // d/d eps of eps / (1 + eps^2) + atan(eps) = 2 / (1 + eps^2)^2
        let e1 = 1.0 + eps * eps;
        let df = 2.0 * self.mu_n / PI * 2.0 / (e1 * e1) * deps;
        // fx = -f sx / s_c
        let dfx = -(df * sx + f * dsx) / s_c + f * sx * ds_c / (s_c * s_c);
        (forces, dfx)
    }
}

/// FASTSIM (J.J. Kalker, "A fast algorithm for the simplified theory of rolling contact", VSD 11,
/// 1982): parabolic pressure `p = 2N/(πab) (1 - x²/a² - y²/b²)`, flexibilities
/// `L1 = 8a/(3 G C11)`, `L2 = 8a/(3 G C22)`, `L3 = π a sqrt(a/b)/(4 G C23)`, on `ny` strips
/// (midpoints in y) of `nx` elements each, marching from the leading edge x = +a(y) backwards and
/// bounding |p| by μ p at each node; forces from the tractions at the element midpoints (exact for
/// the linear creepage terms, second order for spin).
pub fn fastsim(
    patch: &ContactPatch,
    cr: &Creepages,
    c: &KalkerCoefficients,
    shear_modulus: f64,
    friction: f64,
    nx: usize,
    ny: usize,
) -> CreepForces {
    if !patch.active() || nx == 0 || ny == 0 {
        return CreepForces::default();
    }
    let (a, b) = (patch.a, patch.b);
    let g = shear_modulus;
    let l1 = 8.0 * a / (3.0 * g * c.c11);
    let l2 = 8.0 * a / (3.0 * g * c.c22);
    let l3 = PI * a * (a / b).sqrt() / (4.0 * g * c.c23);
    let (kx, ky, ks) = (cr.longitudinal / l1, cr.lateral / l2, cr.spin / l3);
    let mu_p0_over_a2 = friction * 2.0 * patch.normal_force / (PI * a * b) / (a * a);
    let dy = 2.0 * b / ny as f64;
    let (mut fx, mut fy, mut mz) = (0.0, 0.0, 0.0);
    for j in 0..ny {
        let y = -b + (j as f64 + 0.5) * dy;
        let ay2 = a * a * (1.0 - (y / b) * (y / b));
        let ay = ay2.sqrt();
        let dx = 2.0 * ay / nx as f64;
        let dpx = kx - ks * y; // dp_x/dx
        let (mut px, mut py) = (0.0_f64, 0.0_f64); // traction at the node x0 (leading edge: 0)
        let (mut sx, mut sy, mut sm) = (0.0, 0.0, 0.0);
        for i in 0..nx {
            let x0 = ay - i as f64 * dx;
            let xm = x0 - 0.5 * dx;
            let x1 = x0 - dx;
            // element midpoint: march half a step from the node, bound by μ p there
            let (mx, my) = saturate(
                px - dpx * 0.5 * dx,
                py - ky * 0.5 * dx - 0.5 * ks * (x0 * x0 - xm * xm),
                mu_p0_over_a2 * (ay2 - xm * xm),
            );
            sx += mx;
            sy += my;
            sm += xm * my - y * mx;
            // next node: the state carried along the strip
            let (nx_, ny_) = saturate(
                px - dpx * dx,
                py - ky * dx - 0.5 * ks * (x0 * x0 - x1 * x1),
                mu_p0_over_a2 * (ay2 - x1 * x1).max(0.0),
            );
            px = nx_;
            py = ny_;
        }
        fx += sx * dx;
        fy += sy * dx;
        mz += sm * dx;
    }
    CreepForces {
        fx: fx * dy,
        fy: fy * dy,
        mz: mz * dy,
    }
}

/// Scale (px, py) back onto the traction bound when it exceeds it.
#[inline]
fn saturate(px: f64, py: f64, bound: f64) -> (f64, f64) {
    let mag2 = px * px + py * py;
    if mag2 > bound * bound {
        // mag2 > 0 here since bound >= 0.
        let r = bound / mag2.sqrt();
        (px * r, py * r)
    } else {
        (px, py)
    }
}

/// Which creep-force law a [`CreepModel`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CreepLaw {
    /// [`polach`].
    Polach,
    /// [`fastsim`] with `nx` elements per strip and `ny` strips.
    Fastsim {
        /// Elements per strip.
        nx: usize,
        /// Strips.
        ny: usize,
    },
}

/// Everything the creep forces need besides the kinematics: Kalker's coefficients at the
/// material's Poisson ratio, G, μ, V_min and the law.
#[derive(Debug, Clone, PartialEq)]
pub struct CreepModel {
    /// Kalker's coefficients at the material's Poisson ratio.
    pub kalker: KalkerCurve,
    /// G, Pa.
    pub shear_modulus: f64,
    /// μ.
    pub friction: f64,
    /// V_min, m/s.
    pub v_min: f64,
    /// The law.
    pub law: CreepLaw,
}

impl CreepModel {
    /// From the material data and Kalker's table.
    pub fn new(
        material: &ContactMaterial,
        table: &KalkerTable,
        law: CreepLaw,
    ) -> Result<Self, CreepError> {
        if let CreepLaw::Fastsim { nx, ny } = law {
            if nx == 0 || ny == 0 {
                return Err(CreepError::Input {
                    name: "fastsim grid",
                    value: (nx.min(ny)) as f64,
                    why: "needs at least one element and one strip",
                });
            }
        }
        Ok(Self {
            kalker: table.at_poisson(material.poisson_ratio)?,
            shear_modulus: material.shear_modulus,
            friction: material.friction,
            v_min: material.v_min,
            law,
        })
    }

    /// Creep forces at a patch for given creepages.
    pub fn forces(&self, patch: &ContactPatch, cr: &Creepages) -> CreepForces {
        let c = self.kalker.coefficients(patch.a, patch.b);
        self.forces_with(patch, cr, &c)
    }

    /// As [`Self::forces`] with Kalker's coefficients already looked up.
    #[inline]
    pub fn forces_with(
        &self,
        patch: &ContactPatch,
        cr: &Creepages,
        c: &KalkerCoefficients,
    ) -> CreepForces {
        match self.law {
            CreepLaw::Polach => polach(patch, cr, c, self.shear_modulus, self.friction),
            CreepLaw::Fastsim { nx, ny } => {
                fastsim(patch, cr, c, self.shear_modulus, self.friction, nx, ny)
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Kinematics: creepages from the wheelset motion
// ---------------------------------------------------------------------------------------------

/// Which wheel a contact point belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WheelSide {
    /// Wheel on the +y (left) side.
    Left,
    /// Wheel on the -y (right) side.
    Right,
}

impl From<super::geometry::Side> for WheelSide {
    fn from(side: super::geometry::Side) -> Self {
        match side {
            super::geometry::Side::Left => WheelSide::Left,
            super::geometry::Side::Right => WheelSide::Right,
        }
    }
}

/// One contact point as the contact geometry delivers it (issue 5), in the wheelset's axes
/// (x forward, y along the axle to the left, z up, origin at the wheelset centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPointKinematics {
    /// Left or right wheel.
    pub side: WheelSide,
    /// y of the contact point on the axle, m (positive left; about +0.75 m on the left tread).
    pub lateral_position: f64,
    /// Rolling radius at the point (distance from the axle to the point), m.
    pub rolling_radius: f64,
    /// Contact angle δ of the tangent plane to the axle, rad, positive when the normal tilts
    /// towards the track centre (tread: small positive, flange: up to ~70°), measured in the
    /// wheel's meridian plane through the contact point (the wheel profile's own slope).
    pub contact_angle: f64,
    /// Circle angle of the contact point from the wheel's lowest point (rad, about the axle,
    /// positive when the point leads, i.e. lies ahead of the axle): a yawed wheelset's flange
    /// point leads by `r sin(lead_angle)`, about `r tan δ ψ` (12 mm at δ = 67°, ψ = 10 mrad).
    /// The point sits at `ρ = (r sin t, y, -r cos t)` in the wheelset axes and its contact
    /// frame is the yaw-free frame rotated by `t` about the axle.
    pub lead_angle: f64,
    /// Semi-axes (a along the rolling direction, b lateral) of the contact ellipse, m.
    pub semi_axes: [f64; 2],
    /// Normal force on the wheel, N (0 = no contact).
    pub normal_force: f64,
}

/// Wheelset motion relative to the ground, in the local track axes at the wheelset (x along the
/// track, y left, z up), with SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetMotion {
    /// Forward speed V of the wheelset centre, m/s.
    pub forward_speed: f64,
    /// Lateral velocity, m/s.
    pub lateral_velocity: f64,
    /// Vertical velocity, m/s.
    pub vertical_velocity: f64,
    /// Yaw angle ψ relative to the track, rad (positive: nose to the left).
    pub yaw: f64,
    /// Absolute yaw rate (includes the track's V/R in curves), rad/s.
    pub yaw_rate: f64,
    /// Roll angle relative to the track, rad (about +x: positive lifts the left wheel).
    pub roll: f64,
    /// Roll rate, rad/s.
    pub roll_rate: f64,
}

type V3 = [f64; 3];

#[inline]
fn dot(u: V3, v: V3) -> f64 {
    u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
}

#[inline]
fn cross(u: V3, v: V3) -> V3 {
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

/// Contact frame `(t1, t2, n)` of a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactFrame {
    /// Rolling direction.
    pub t1: V3,
    /// Lateral direction in the tangent plane.
    pub t2: V3,
    /// Normal, rail into wheel.
    pub n: V3,
}

impl ContactPointKinematics {
    /// The point as the creep module needs it, from a point of the rigid contact geometry
    /// ([`super::geometry`]), whose quantities are in the TRACK frame, at the wheelset pose
    /// `wheelset` (its roll φ, shift, height and yaw). The point's offset from the wheelset
    /// centre, `(x, y - y_c, z - z_c)` in the track frame, rotated into the wheelset axes
    /// (`R^T`, `R = Rz(ψ) Rx(φ)`) is `(r sin t, l, -r cos t)`: it gives the lateral position `l`
    /// on the axle and the lead angle `t`; the contact angle from the axle is the rail normal
    /// `(0, -σ sin δ_track, cos δ_track)` seen in the wheel's meridian plane through the point
    /// (rotated back by `R^T` and by `-t` about the axle), which at yaw 0 is `δ_track - σ φ`.
    /// The rolling radius is taken as given.
    ///
    /// `semi_axes` (m, a along the rolling direction) and `normal_force` (N) come from the normal
    /// contact ([`super::hertz`]).
    pub fn from_geometry(
        side: WheelSide,
        point: &super::geometry::ContactPoint,
        wheelset: &super::geometry::WheelsetContact,
        semi_axes: [f64; 2],
        normal_force: f64,
    ) -> Self {
        let motion = WheelsetMotion {
            yaw: wheelset.yaw,
            roll: wheelset.roll,
            ..Default::default()
        };
        let offset = [point.x, point.y - wheelset.y, point.z - wheelset.z];
        let (lateral_position, lead_angle, contact_angle) =
            wheel_point_angles(side, &motion, offset, point.contact_angle);
        Self {
            side,
            lateral_position,
            rolling_radius: point.rolling_radius,
            contact_angle,
            lead_angle,
            semi_axes,
            normal_force,
        }
    }

    /// The contact frame in the wheelset's axes: the yaw-free frame
    /// `t1 = (1, 0, 0)`, `t2 = (0, cos δ, ±sin δ)`, `n = (0, ∓sin δ, cos δ)` (upper sign left)
    /// rotated by the lead angle `t` about the axle, which takes `(x, z)` to
    /// `(x cos t - z sin t, x sin t + z cos t)`.
    pub fn frame_in_wheelset(&self) -> ContactFrame {
        self.frame_and_position().0
    }

    /// [`Self::frame_in_wheelset`] and [`Self::position_in_wheelset`] together, the lead
    /// angle's trigonometry once (the step loop needs both of every point several times).
    #[inline]
    pub fn frame_and_position(&self) -> (ContactFrame, V3) {
        let (s, c) = self.contact_angle.sin_cos();
        let (st, ct) = crate::angle::sin_cos(self.lead_angle);
        let position = [
            self.rolling_radius * st,
            self.lateral_position,
            -self.rolling_radius * ct,
        ];
        let rot = |v: V3| [v[0] * ct - v[2] * st, v[1], v[0] * st + v[2] * ct];
        let sigma = match self.side {
            WheelSide::Left => 1.0,
            WheelSide::Right => -1.0,
        };
        let frame = ContactFrame {
            t1: [ct, 0.0, st],
            t2: rot([0.0, c, sigma * s]),
            n: rot([0.0, -sigma * s, c]),
        };
        (frame, position)
    }

    /// Position of the contact point relative to the wheelset centre, wheelset axes (m):
    /// `(r sin t, y, -r cos t)`.
    pub fn position_in_wheelset(&self) -> V3 {
        let (st, ct) = crate::angle::sin_cos(self.lead_angle);
        [
            self.rolling_radius * st,
            self.lateral_position,
            -self.rolling_radius * ct,
        ]
    }

    /// The contact frame in the track axes (rotated by the wheelset's yaw and roll).
    pub fn frame_in_track(&self, motion: &WheelsetMotion) -> ContactFrame {
        let f = self.frame_in_wheelset();
        let r = |v: V3| rotate_to_track(motion, v);
        ContactFrame {
            t1: r(f.t1),
            t2: r(f.t2),
            n: r(f.n),
        }
    }

    /// The patch (semi-axes and load).
    pub fn patch(&self) -> ContactPatch {
        ContactPatch {
            a: self.semi_axes[0],
            b: self.semi_axes[1],
            normal_force: self.normal_force,
        }
    }
}

/// Resultant on the wheel at a contact point, in the track axes: the force
/// `N n + fx t1 + fy t2` (N) and the spin moment `mz n` (N m, about the contact point).
pub fn resultant_in_track(
    point: &ContactPointKinematics,
    motion: &WheelsetMotion,
    forces: &CreepForces,
) -> ([f64; 3], [f64; 3]) {
    let fr = point.frame_in_track(motion);
    let q = point.normal_force;
    let mut force = [0.0; 3];
    let mut moment = [0.0; 3];
    for k in 0..3 {
        force[k] = q * fr.n[k] + forces.fx * fr.t1[k] + forces.fy * fr.t2[k];
        moment[k] = forces.mz * fr.n[k];
    }
    (force, moment)
}

/// Wheelset axes → track axes: `R = Rz(ψ) Rx(roll)`.
pub(crate) fn rotate_to_track(m: &WheelsetMotion, v: V3) -> V3 {
    let (sr, cr) = crate::angle::sin_cos(m.roll);
    let (sp, cp) = crate::angle::sin_cos(m.yaw);
    let w = [v[0], cr * v[1] - sr * v[2], sr * v[1] + cr * v[2]];
    [cp * w[0] - sp * w[1], sp * w[0] + cp * w[1], w[2]]
}

/// A track-frame contact point in the wheelset's terms: from its offset `offset` (m, track
/// axes) from the wheelset centre and the rail's contact angle `contact_angle_track` (rad, from
/// the track plane) at the wheelset attitude of `m` (yaw, roll), returns the lateral position
/// on the axle (m), the lead angle (rad) and the contact angle from the axle in the point's
/// meridian plane (rad); see [`ContactPointKinematics::from_geometry`].
pub(crate) fn wheel_point_angles(
    side: WheelSide,
    m: &WheelsetMotion,
    offset: V3,
    contact_angle_track: f64,
) -> (f64, f64, f64) {
    let sigma = match side {
        WheelSide::Left => 1.0,
        WheelSide::Right => -1.0,
    };
    let rho = rotate_to_wheelset(m, offset);
    let lead = rho[0].atan2(-rho[2]);
    let (sd, cd) = contact_angle_track.sin_cos();
    let n = rotate_to_wheelset(m, [0.0, -sigma * sd, cd]);
    // back by the lead: the inverse of (x, z) -> (x cos t - z sin t, x sin t + z cos t)
    let (st, ct) = lead.sin_cos();
    let n0z = -n[0] * st + n[2] * ct;
    (rho[1], lead, (-sigma * n[1]).atan2(n0z))
}

/// Track axes → wheelset axes: `R^T`.
fn rotate_to_wheelset(m: &WheelsetMotion, v: V3) -> V3 {
    rotate_to_wheelset_trig(&AttitudeTrig::of(m), v)
}

/// `(sin, cos)` of a wheelset motion's roll and yaw ([`crate::angle::sin_cos`]), computed once
/// by the caller that has them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AttitudeTrig {
    pub roll: (f64, f64),
    pub yaw: (f64, f64),
}

impl AttitudeTrig {
    pub(crate) fn of(m: &WheelsetMotion) -> Self {
        Self {
            roll: crate::angle::sin_cos(m.roll),
            yaw: crate::angle::sin_cos(m.yaw),
        }
    }
}

#[inline]
fn rotate_to_wheelset_trig(t: &AttitudeTrig, v: V3) -> V3 {
    let ((sr, cr), (sp, cp)) = (t.roll, t.yaw);
    let w = [cp * v[0] + sp * v[1], -sp * v[0] + cp * v[1], v[2]];
    [w[0], cr * w[1] + sr * w[2], -sr * w[1] + cr * w[2]]
}

/// Reference speed for the creepages, `max(|V|, V_min)` (m/s).
#[inline]
pub fn reference_speed(motion: &WheelsetMotion, v_min: f64) -> f64 {
    motion.forward_speed.abs().max(v_min)
}

/// Creepages at a point for wheelset spin speed `spin_speed` Ω (rad/s about the axle, positive
/// when rolling forward: pure rolling at Ω = V / r). The slip is the velocity of the wheel's
/// material at the contact point (the rail is at rest), from the wheelset centre's velocity and
/// its angular velocity `ω = ψ' e_z + roll' e_x' + Ω e_axle`.
pub fn creepages(
    point: &ContactPointKinematics,
    motion: &WheelsetMotion,
    spin_speed: f64,
    v_min: f64,
) -> Creepages {
    let (base, slope) = creepage_affine(point, motion, v_min);
    Creepages {
        longitudinal: base.longitudinal + spin_speed * slope.longitudinal,
        lateral: base.lateral + spin_speed * slope.lateral,
        spin: base.spin + spin_speed * slope.spin,
    }
}

/// Creepages are affine in Ω: returns (value at Ω = 0, derivative with respect to Ω).
pub fn creepage_affine(
    point: &ContactPointKinematics,
    motion: &WheelsetMotion,
    v_min: f64,
) -> (Creepages, Creepages) {
    let m = MotionInWheelset::new(motion, v_min);
    let (frame, rho) = point.frame_and_position();
    m.creepage_affine(rho, &frame)
}

/// The wheelset motion in its own axes, shared by all its contact points: the centre's
/// velocity, ω without the spin, and the reference speed.
struct MotionInWheelset {
    v: V3,
    omega0: V3,
    v_ref: f64,
}

impl MotionInWheelset {
    fn new(motion: &WheelsetMotion, v_min: f64) -> Self {
        Self::with_trig(motion, v_min, &AttitudeTrig::of(motion))
    }

    /// [`Self::new`] with the attitude's trigonometry at hand (`trig` of `motion`).
    #[inline]
    fn with_trig(motion: &WheelsetMotion, v_min: f64, trig: &AttitudeTrig) -> Self {
        let v = rotate_to_wheelset_trig(
            trig,
            [
                motion.forward_speed,
                motion.lateral_velocity,
                motion.vertical_velocity,
            ],
        );
        let (sr, cr) = trig.roll;
        // ω in wheelset axes without the spin: roll rate about x', yaw rate about track z.
        let omega0 = [motion.roll_rate, motion.yaw_rate * sr, motion.yaw_rate * cr];
        Self {
            v,
            omega0,
            v_ref: reference_speed(motion, v_min),
        }
    }

    /// [`creepage_affine`] at a point with its contact frame `f` (wheelset axes).
    fn creepage_affine(&self, rho: V3, f: &ContactFrame) -> (Creepages, Creepages) {
        let (v, omega0, v_ref) = (self.v, self.omega0, self.v_ref);
        let wr = cross(omega0, rho);
        let slip0 = [v[0] + wr[0], v[1] + wr[1], v[2] + wr[2]];
        // d(slip)/dΩ = e_y × ρ = (ρz, 0, -ρx)
        let dslip = [rho[2], 0.0, -rho[0]];
        let base = Creepages {
            longitudinal: dot(slip0, f.t1) / v_ref,
            lateral: dot(slip0, f.t2) / v_ref,
            spin: dot(omega0, f.n) / v_ref,
        };
        let slope = Creepages {
            longitudinal: dot(dslip, f.t1) / v_ref,
            lateral: dot(dslip, f.t2) / v_ref,
            spin: f.n[1] / v_ref,
        };
        (base, slope)
    }
}

/// Result at one contact point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PointForces {
    /// Creepages.
    pub creepages: Creepages,
    /// Creep forces on the wheel.
    pub forces: CreepForces,
    /// Moment of the creep forces about the wheelset axle (+y), N m: `-r fx + mz n_y`.
    pub axle_torque: f64,
}

/// Creep forces at one point for a given spin speed.
pub fn point_forces(
    point: &ContactPointKinematics,
    motion: &WheelsetMotion,
    spin_speed: f64,
    model: &CreepModel,
) -> PointForces {
    let cr = creepages(point, motion, spin_speed, model.v_min);
    let forces = model.forces(&point.patch(), &cr);
    PointForces {
        creepages: cr,
        forces,
        axle_torque: axle_torque(point, &forces),
    }
}

#[inline]
fn axle_torque(point: &ContactPointKinematics, f: &CreepForces) -> f64 {
    let n_y = point.frame_in_wheelset().n[1];
    -point.rolling_radius * f.fx + f.mz * n_y
}

/// Refuses a contact point no contact model can produce: a non-positive rolling radius, a
/// negative or non-finite normal force, a loaded point without a contact ellipse (semi-axes not
/// positive and finite), a contact angle outside (-90°, 90°) or a non-finite lateral position.
/// An unloaded point (`normal_force == 0`) may carry any semi-axes: it is out of contact.
fn check_point(p: &ContactPointKinematics) -> Result<(), CreepError> {
    let input = |name: &'static str, value: f64, why: &'static str| {
        Err(CreepError::Input { name, value, why })
    };
    if !(p.rolling_radius.is_finite() && p.rolling_radius > 0.0) {
        return input("rolling_radius", p.rolling_radius, "must be positive");
    }
    if !(p.normal_force.is_finite() && p.normal_force >= 0.0) {
        return input(
            "normal_force",
            p.normal_force,
            "must be finite and >= 0 (0 = out of contact), in N",
        );
    }
    if p.normal_force > 0.0 {
        for (name, v) in [
            ("semi_axes a", p.semi_axes[0]),
            ("semi_axes b", p.semi_axes[1]),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return input(
                    name,
                    v,
                    "a loaded contact point needs positive finite semi-axes, in m",
                );
            }
        }
    }
    if !(p.contact_angle.is_finite() && p.contact_angle.abs() < 0.5 * PI) {
        return input(
            "contact_angle",
            p.contact_angle,
            "must lie in (-pi/2, pi/2) rad",
        );
    }
    if !(p.lead_angle.is_finite() && p.lead_angle.abs() < 0.5 * PI) {
        return input("lead_angle", p.lead_angle, "must lie in (-pi/2, pi/2) rad");
    }
    if !p.lateral_position.is_finite() {
        return input(
            "lateral_position",
            p.lateral_position,
            "must be finite, in m",
        );
    }
    Ok(())
}

/// Refuses a wheelset motion with a non-finite component (a NaN speed would otherwise be hidden
/// by `max(|V|, V_min)` and surface as a spurious "no root" of the balance).
pub(crate) fn check_motion(m: &WheelsetMotion) -> Result<(), CreepError> {
    for (name, v) in [
        ("motion.forward_speed", m.forward_speed),
        ("motion.lateral_velocity", m.lateral_velocity),
        ("motion.vertical_velocity", m.vertical_velocity),
        ("motion.yaw", m.yaw),
        ("motion.yaw_rate", m.yaw_rate),
        ("motion.roll", m.roll),
        ("motion.roll_rate", m.roll_rate),
    ] {
        if !v.is_finite() {
            return Err(CreepError::Input {
                name,
                value: v,
                why: "wheelset motion must be finite",
            });
        }
    }
    Ok(())
}

/// Outcome of [`solve_spin_speed`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinSolution {
    /// Spin speed Ω, rad/s.
    pub spin_speed: f64,
    /// Remaining torque imbalance Σ axle_torque - spin_up_torque, N m.
    pub residual: f64,
    /// Number of creep-force evaluations of the whole wheelset.
    pub evaluations: usize,
}

/// Most contact points per wheelset: two from the table on one wheel, and on the other, in the
/// flange band, its Kik-Piotrowski patches.
pub const MAX_POINTS: usize = 2 + super::kik_piotrowski::MAX_PATCHES;

/// The wheelset's spin speed from the axle-torque balance (no drive, no brake):
/// `Σ_i (-r_i fx_i + mz_i n_y,i) = spin_up_torque`, where `spin_up_torque = I_y a / r0` (N m) is
/// the torque that spins the wheelset up with the train's acceleration a (positive when
/// accelerating forward). In the words of spec/wagon.md: the longitudinal creep forces ON THE
/// RAIL times the rolling radii sum to `I_y a / r0` (plus the small spin-moment term). The
/// residual decreases monotonically with Ω; the root is bracketed around the points' pure-rolling
/// speeds and found by [`brent`] to `1e-12` relative. Writes each point's result into `out`
/// (same length as `points`, at most [`MAX_POINTS`]); no allocation. A point or motion no contact
/// model can produce (negative or NaN normal force, a loaded point without positive semi-axes, a
/// contact angle outside ±90°, non-finite values) is an [`CreepError::Input`] naming it.
pub fn solve_spin_speed(
    points: &[ContactPointKinematics],
    motion: &WheelsetMotion,
    spin_up_torque: f64,
    model: &CreepModel,
    out: &mut [PointForces],
) -> Result<SpinSolution, CreepError> {
    solve_spin_impl(points, None, motion, spin_up_torque, model, None, out)
}

/// As [`solve_spin_speed`], starting from `guess` (rad/s, e.g. the previous step's Ω): secant
/// iterations from the guess (a close guess converges in a few evaluations), falling back to a
/// bracket grown from the guess in decades of `1e-7 Ω` and Brent's method. A non-finite guess
/// falls back to [`solve_spin_speed`].
pub fn solve_spin_speed_near(
    points: &[ContactPointKinematics],
    motion: &WheelsetMotion,
    spin_up_torque: f64,
    model: &CreepModel,
    guess: f64,
    out: &mut [PointForces],
) -> Result<SpinSolution, CreepError> {
    let guess = guess.is_finite().then_some(guess);
    solve_spin_impl(points, None, motion, spin_up_torque, model, guess, out)
}

/// [`solve_spin_speed_near`] with each point's [`ContactPointKinematics::frame_and_position`]
/// already at hand (`geometry[i]` of `points[i]`; the wheelset model computes them once), and
/// the motion's attitude trigonometry (`trig` of `motion`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_spin_speed_near_with(
    points: &[ContactPointKinematics],
    geometry: &[(ContactFrame, V3)],
    trig: &AttitudeTrig,
    motion: &WheelsetMotion,
    spin_up_torque: f64,
    model: &CreepModel,
    guess: f64,
    out: &mut [PointForces],
) -> Result<SpinSolution, CreepError> {
    let guess = guess.is_finite().then_some(guess);
    solve_spin_impl(
        points,
        Some((geometry, trig)),
        motion,
        spin_up_torque,
        model,
        guess,
        out,
    )
}

fn solve_spin_impl(
    points: &[ContactPointKinematics],
    geometry: Option<(&[(ContactFrame, V3)], &AttitudeTrig)>,
    motion: &WheelsetMotion,
    spin_up_torque: f64,
    model: &CreepModel,
    guess: Option<f64>,
    out: &mut [PointForces],
) -> Result<SpinSolution, CreepError> {
    let n = points.len();
    if n == 0 || n > MAX_POINTS || out.len() != n || geometry.is_some_and(|g| g.0.len() != n) {
        return Err(CreepError::Input {
            name: "contact points",
            value: n as f64,
            why: "need 1..=4 points and an output slice (and geometry) of the same length",
        });
    }
    if !spin_up_torque.is_finite() {
        return Err(CreepError::Input {
            name: "spin_up_torque",
            value: spin_up_torque,
            why: "not finite",
        });
    }
    check_motion(motion)?;
    for p in points {
        check_point(p)?;
    }
    let mut base = [Creepages::default(); MAX_POINTS];
    let mut slope = [Creepages::default(); MAX_POINTS];
    let mut coef = [KalkerCoefficients {
        c11: 0.0,
        c22: 0.0,
        c23: 0.0,
        c33: 0.0,
    }; MAX_POINTS];
    let mut patch = [ContactPatch {
        a: 0.0,
        b: 0.0,
        normal_force: 0.0,
    }; MAX_POINTS];
    let mut n_y = [0.0; MAX_POINTS];
    let mut prepared = [PolachPoint::default(); MAX_POINTS];
    let is_polach = model.law == CreepLaw::Polach;
    let (mut w_lo, mut w_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut any_load = false;
    let motion_w = match geometry {
        Some((_, trig)) => MotionInWheelset::with_trig(motion, model.v_min, trig),
        None => MotionInWheelset::new(motion, model.v_min),
    };
    for (i, p) in points.iter().enumerate() {
        let (frame, rho) = match geometry {
            Some((g, _)) => g[i],
            None => p.frame_and_position(),
        };
        let (b0, s0) = motion_w.creepage_affine(rho, &frame);
        base[i] = b0;
        slope[i] = s0;
        patch[i] = p.patch();
        coef[i] = model.kalker.coefficients(patch[i].a, patch[i].b);
        if is_polach {
            prepared[i] =
                PolachPoint::new(&patch[i], &coef[i], model.shear_modulus, model.friction);
        }
        n_y[i] = frame.n[1];
        // Pure rolling at this point: ξx = 0.
        let w = -b0.longitudinal / s0.longitudinal;
        w_lo = w_lo.min(w);
        w_hi = w_hi.max(w);
        any_load |= patch[i].active();
    }
    let mut evaluations = 0;
    // The torque residual at Ω and, with `rate` (Polach only), its derivative dR/dΩ (the
    // creepages are affine in Ω, so dR/dΩ = -Σ r dfx/dλ along the slope; Polach has no mz).
    let mut residual_rate = |w: f64, out: &mut [PointForces], rate: bool| {
        evaluations += 1;
        let mut total = 0.0;
        let mut total_rate = 0.0;
        for i in 0..n {
            let cr = Creepages {
                longitudinal: base[i].longitudinal + w * slope[i].longitudinal,
                lateral: base[i].lateral + w * slope[i].lateral,
                spin: base[i].spin + w * slope[i].spin,
            };
            let f = if is_polach {
                if rate {
                    let (f, dfx) = prepared[i].forces_and_fx_rate(&cr, &slope[i]);
                    total_rate -= points[i].rolling_radius * dfx;
                    f
                } else {
                    prepared[i].forces(&cr)
                }
            } else {
                model.forces_with(&patch[i], &cr, &coef[i])
            };
            let t = -points[i].rolling_radius * f.fx + f.mz * n_y[i];
            out[i] = PointForces {
                creepages: cr,
                forces: f,
                axle_torque: t,
            };
            total += t;
        }
        (total - spin_up_torque, total_rate)
    };
    if !any_load {
        // No load: nothing constrains the spin; take mean rolling (a wheel in the air keeps its
        // speed in reality; the wagon model never has a whole wheelset in the air).
        let w = 0.5 * (w_lo + w_hi);
        let r = residual_rate(w, out, false).0;
        return Ok(SpinSolution {
            spin_speed: w,
            residual: r,
            evaluations,
        });
    }
    let scale = w_hi
        .abs()
        .max(w_lo.abs())
        .max(reference_speed(motion, model.v_min) / points[0].rolling_radius);
    let no_root = |lo: f64, r_lo: f64, hi: f64, r_hi: f64| {
        CreepError::Spin(format!(
            "no spin speed balances the spin-up torque {spin_up_torque} N m: \
             residual {r_lo} N m at {lo} rad/s, {r_hi} N m at {hi} rad/s \
             (the required torque exceeds adhesion)"
        ))
    };
    let tol = 1e-12 * scale;
    let (mut lo, mut hi, mut r_lo, mut r_hi);
    if let Some(g) = guess {
        // Secant iterations from the guess (the residual is smooth and decreasing in Ω, nearly
        // linear in adhesion); accepted when the step is below the tolerance with a decreasing
        // secant slope, otherwise a bracket is grown from the guess for Brent.
        // Also accepted: a torque residual below 1e-10 of the adhesion torque scale mu N r (the
        // adhesion slope dR/dOmega ~ G c^2 C11 r^2 / V makes that an Omega error of ~1e-12
        // relative; saturated, the forces hardly depend on Omega): a warm start then stops
        // after one or two secant steps.
        let torque_tol = 1e-10
            * model.friction
            * points
                .iter()
                .map(|p| p.normal_force * p.rolling_radius)
                .sum::<f64>();
        let (r_guess, rate_guess) = residual_rate(g, out, is_polach);
        if r_guess.abs() <= torque_tol {
            return Ok(SpinSolution {
                spin_speed: g,
                residual: r_guess,
                evaluations,
            });
        }
        if is_polach {
            // Newton's method with Polach's exact derivative: from a warm start it meets the
            // same acceptance (step below tol or residual below torque_tol) in one or two
            // steps where the secant needs a probe and two or three; a non-decreasing slope
            // (not expected: the residual decreases in Ω) falls back to the secant below.
            let (mut w0, mut r0, mut d0) = (g, r_guess, rate_guess);
            let mut r_before = f64::NAN;
            for _ in 0..8 {
                if !(d0 < 0.0 && d0.is_finite()) {
                    break;
                }
                let w1 = w0 - r0 / d0;
                // The slope at w1 is needed only if w1 is not accepted. Accepted for sure: a
                // step below the tolerance; most likely: a residual that Newton's quadratic
                // convergence, measured on the last step (r1 ~ r0^3 / r_before^2), puts far
                // below the torque tolerance. Then w1 is evaluated without the slope (the
                // forces are the same expressions with or without it) and, if it is not
                // accepted after all, again with it: the iterates are those of always
                // computing it.
                let small_step = (w1 - w0).abs() <= tol;
                let predicted = (r0 / r_before).powi(2) * r0.abs();
                let likely = small_step || predicted <= 1e-3 * torque_tol;
                let (r1, d1) = residual_rate(w1, out, !likely); // leaves `out` at w1
                if (small_step || r1.abs() <= torque_tol) && r1.is_finite() {
                    return Ok(SpinSolution {
                        spin_speed: w1,
                        residual: r1,
                        evaluations,
                    });
                }
                let d1 = if likely {
                    residual_rate(w1, out, true).1
                } else {
                    d1
                };
                r_before = r0;
                (w0, r0, d0) = (w1, r1, d1);
            }
        }
        let (mut w0, mut r0) = (g, r_guess);
        let mut w1 = g + if r0 > 0.0 {
            1e-7 * scale
        } else {
            -1e-7 * scale
        };
        let mut r1 = residual_rate(w1, out, false).0;
        for _ in 0..8 {
            let slope = (r1 - r0) / (w1 - w0);
            if !(slope < 0.0 && slope.is_finite()) || r1 == 0.0 {
                break;
            }
            let w2 = w1 - r1 / slope;
            (w0, r0) = (w1, r1);
            w1 = w2;
            r1 = residual_rate(w1, out, false).0; // leaves `out` at w1
            if ((w1 - w0).abs() <= tol || r1.abs() <= torque_tol) && r1.is_finite() {
                return Ok(SpinSolution {
                    spin_speed: w1,
                    residual: r1,
                    evaluations,
                });
            }
        }
        let r_g = residual_rate(g, out, false).0;
        let mut step = 1e-7 * scale;
        (lo, hi, r_lo, r_hi) = (g, g, r_g, r_g);
        let mut tries = 0;
        while !(r_lo >= 0.0 && r_hi <= 0.0) {
            tries += 1;
            if tries > 30 || !r_lo.is_finite() || !r_hi.is_finite() {
                return Err(no_root(lo, r_lo, hi, r_hi));
            }
            if r_g > 0.0 {
                hi = g + step;
                r_hi = residual_rate(hi, out, false).0;
            } else {
                lo = g - step;
                r_lo = residual_rate(lo, out, false).0;
            }
            step *= 10.0;
        }
    } else {
        let mut margin = 1e-4 * scale;
        (lo, hi) = (w_lo - margin, w_hi + margin);
        r_lo = residual_rate(lo, out, false).0;
        r_hi = residual_rate(hi, out, false).0;
        let mut tries = 0;
        while !(r_lo >= 0.0 && r_hi <= 0.0) {
            tries += 1;
            if tries > 40 || !(r_lo.is_finite() && r_hi.is_finite()) {
                return Err(no_root(lo, r_lo, hi, r_hi));
            }
            margin *= 2.0;
            if r_lo < 0.0 {
                lo = w_lo - margin;
                r_lo = residual_rate(lo, out, false).0;
            }
            if r_hi > 0.0 {
                hi = w_hi + margin;
                r_hi = residual_rate(hi, out, false).0;
            }
        }
    }
    let w = brent(
        |w| residual_rate(w, out, false).0,
        lo,
        hi,
        r_lo,
        r_hi,
        tol,
        200,
    )
    .map_err(|e| CreepError::Spin(format!("root finder failed: {e:?}")))?;
    // Leave `out` at the solution.
    let r = residual_rate(w, out, false).0;
    Ok(SpinSolution {
        spin_speed: w,
        residual: r,
        evaluations,
    })
}
