//! The wheel's gap along fixed strips of its profile at the wheelset's own pose: the input of a
//! distributed (non-Hertzian) normal contact.
//!
//! A strip is a fixed line of the wheel profile, a wheel coordinate `s` (uniform in arc length
//! along the profile, [`StripSettings::width`] apart). At a pose (y, yaw, z, roll) its vertical
//! gap is the gap of the wheel circle at `s` over the rail, at the circle angle where that gap is
//! least (the lead of a yawed wheel), as the contact search samples it
//! ([`WheelsetGeometry::gap_function`]): exact at the pose, no (y, yaw) table, no linearisation, so it is
//! continuous in the pose by construction.
//!
//! Why not tabulated over (y, yaw) like the contact points: a table's nodes sit at rigid poses,
//! whose roll rises by 8.5 mrad per mm of y once the flange touches (S1002 / UIC60, 6.0-6.5 mm),
//! so neighbouring nodes 0.1 mm apart see a flank strip 0.5 mm apart on the rail (the roll's
//! lever `r0 d roll`); on the gauge face (contact angle 75-80 deg) the vertical gap's curvature
//! along the rail is `kappa / cos^3(delta)`, 8.6e3 1/m, and interpolating over 0.5 mm leaves up
//! to 0.4 mm of vertical gap (measured, with the nodes' poses matched at rail level; about
//! 0.1 mm of normal overlap, as large as the overlap itself). Evaluated at the pose, a strip
//! costs one rail lookup and the circle-angle steps instead.
//!
//! [`WheelStrips::overlap_regions`] evaluates only the strips of the overlap regions around
//! given seeds (the table's contact points), each region grown from a strip inside it until
//! the gap turns positive on both sides.

use super::{GapPoint, LocalShape, Pose, RailShape, Side, WheelsetGeometry};

/// Strips along the wheel profile (numerical settings). As TOML every key is required.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StripSettings {
    /// Width of a strip along the wheel profile (arc length, m).
    pub width: f64,
    /// Circle-angle steps of a yawed wheel's lead at each strip (the search's samples take 2;
    /// each gains a factor < 0.05 on the rail head).
    pub lead_iterations: usize,
    /// Spacing of the rail table (m): the rail profile's height and slope tabulated from its
    /// spline and interpolated by cubic Hermite (O(1) instead of the spline's search).
    pub rail_step: f64,
}

/// The rail profile's height and slope at uniform steps of its coordinate, interpolated by
/// cubic Hermite: the spline's values and slopes at the nodes, `h^4 v'''' / 384` between them.
/// Measured at 10 um against the spline (tests/contact_strips.rs): height within 1.6e-11 m
/// where the rail is less steep than 79 deg, 25 um of height on the near-vertical gauge face
/// below (about 1 um along its normal), where no strip carries load before the flange climbs.
#[derive(Debug, Clone)]
pub(super) struct RailTable {
    s0: f64,
    step: f64,
    inv_step: f64,
    /// per node: v (m, z down), dv/ds
    v: Vec<f64>,
    dv: Vec<f64>,
    /// per interval: the same cubic in powers of the local coordinate `t` in [0, 1],
    /// `v = c0 + t (c1 + t (c2 + t c3))` (fewer operations than the Hermite basis for the
    /// strips' lookups, equal to it to rounding)
    cubic: Vec<[f64; 4]>,
    range: (f64, f64),
}

impl RailTable {
    fn new(rail: &super::ProfileCurve, step: f64) -> Self {
        let (lo, hi) = rail.s_range();
        let n = ((hi - lo) / step).floor() as usize;
        let mut v = Vec::with_capacity(n + 1);
        let mut dv = Vec::with_capacity(n + 1);
        for i in 0..=n {
            let s = (lo + i as f64 * step).min(hi);
            let shape = rail.at(s).expect("inside the rail's range");
            v.push(shape.v);
            dv.push(shape.dv);
        }
        let cubic = (0..n)
            .map(|i| {
                let (v0, v1) = (v[i], v[i + 1]);
                let (m0, m1) = (dv[i] * step, dv[i + 1] * step);
                [
                    v0,
                    m0,
                    3.0 * (v1 - v0) - 2.0 * m0 - m1,
                    2.0 * (v0 - v1) + m0 + m1,
                ]
            })
            .collect();
        Self {
            s0: lo,
            step,
            inv_step: 1.0 / step,
            v,
            dv,
            cubic,
            range: (lo, lo + n as f64 * step),
        }
    }

    /// Height v (m, z down) and slope dv/ds at `s`, as [`RailShape::at`] gives them (to
    /// rounding) without the curvature; `None` beside the rail.
    #[inline]
    fn height_slope(&self, s: f64) -> Option<(f64, f64)> {
        if !(s >= self.range.0 && s <= self.range.1) {
            return None;
        }
        let u = (s - self.s0) * self.inv_step;
        // u >= 0 here: through i64, the conversion's range checks are fewer than to usize
        let i = ((u as i64) as usize).min(self.cubic.len() - 1);
        let t = u - i as f64;
        let [c0, c1, c2, c3] = self.cubic[i];
        let v = c0 + t * (c1 + t * (c2 + t * c3));
        let d = c1 + t * (2.0 * c2 + t * (3.0 * c3));
        Some((v, d * self.inv_step))
    }
}

impl RailShape for RailTable {
    #[inline]
    fn at(&self, s: f64) -> Option<LocalShape> {
        if !(s >= self.range.0 && s <= self.range.1) {
            return None;
        }
        let u = (s - self.s0) * self.inv_step;
        let i = (u as usize).min(self.v.len() - 2);
        let t = u - i as f64;
        let h = self.step;
        let (v0, v1) = (self.v[i], self.v[i + 1]);
        let (m0, m1) = (self.dv[i] * h, self.dv[i + 1] * h);
        let t2 = t * t;
        let t3 = t2 * t;
        let v = (2.0 * t3 - 3.0 * t2 + 1.0) * v0
            + (t3 - 2.0 * t2 + t) * m0
            + (-2.0 * t3 + 3.0 * t2) * v1
            + (t3 - t2) * m1;
        let d = (6.0 * t2 - 6.0 * t) * v0
            + (3.0 * t2 - 4.0 * t + 1.0) * m0
            + (-6.0 * t2 + 6.0 * t) * v1
            + (3.0 * t2 - 2.0 * t) * m1;
        let dd = (12.0 * t - 6.0) * v0
            + (6.0 * t - 4.0) * m0
            + (-12.0 * t + 6.0) * v1
            + (6.0 * t - 2.0) * m1;
        Some(LocalShape {
            v,
            dv: d * self.inv_step,
            ddv: dd * self.inv_step * self.inv_step,
        })
    }
    #[inline]
    fn s_range(&self) -> (f64, f64) {
        self.range
    }
}

/// A strip of one wheel at the wheelset's own pose ([`WheelStrips::overlap_regions`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StripAtPose {
    /// Strip index along the profile: neighbours differ by 1.
    pub index: usize,
    /// Arc length of the strip centre along the wheel profile from its first point (m),
    /// increasing with the wheel coordinate.
    pub arc: f64,
    /// Wheel profile coordinate of the strip centre (m, outward from the taping line).
    pub s_wheel: f64,
    /// Width of the strip along the profile (m).
    pub width: f64,
    /// Vertical gap at the pose (m; negative where the undeformed wheel is inside the rail).
    pub gap: f64,
    /// Undeformed overlap along the strip's normal (m; positive into contact): `-gap cos(delta)`,
    /// the vertical overlap projected on the rail's normal under the strip, first order in the
    /// overlap (the neglected term is about `kappa g^2 sin^2(delta) / 2`: the review measured the
    /// deepest root strip within 0.15-0.57 % of the true normal distance at the pushed poses of
    /// `contact_band_forces.rs`, flank strips overlapping by more than 10 um off by up to 16 um,
    /// 7.5 %).
    pub overlap: f64,
    /// The rail's unit normal under the strip in the track's cross-section, `(sin delta, cos
    /// delta)` of its contact angle delta ([`Self::contact_angle`]): the direction of the
    /// strip's normal force, from the rail's slope without an angle (the step loop sums forces
    /// along it strip by strip).
    pub rail_normal: [f64; 2],
    /// Rolling radius of the wheel at the strip (m).
    pub rolling_radius: f64,
    /// Relative curvature along the rolling direction, `A = cos(delta_w) / (2 r)` (1/m), the
    /// straight rail's being 0 (half of [`super::ContactPoint::wheel_rolling_curvature`]);
    /// `delta_w` is the wheel profile's slope in the wheelset frame (Meusnier), a first-order
    /// choice: for an overlap along the rail's normal the exact growth is `(w . n) / (2 r)`, `w`
    /// the wheel's radial direction (on deep flank strips up to 83 % apart, N by 0.83 % at the
    /// pushed poses, measured by the review).
    pub rolling_curvature: f64,
    /// The strip's point (where its gap is least) in the track frame, relative to the wheelset
    /// centre (m).
    pub rho: [f64; 3],
    /// Circle angle of the point ahead of the wheel's lowest point (rad, the lead).
    pub lead_angle: f64,
}

impl StripAtPose {
    /// Contact angle of the rail under the strip, track frame (rad; positive when the normal on
    /// the wheel points toward the track centre).
    pub fn contact_angle(&self) -> f64 {
        self.rail_normal[0].atan2(self.rail_normal[1])
    }
}

/// Why [`WheelStrips::overlap_regions`] has no result.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StripError {
    #[error("{name} = {value} is not finite")]
    NotFinite { name: &'static str, value: f64 },
    #[error("{needed} or more strips in overlap, the buffer holds {len}")]
    Buffer { len: usize, needed: usize },
    #[error("strip settings: {name} = {value} {message}")]
    Setting {
        name: &'static str,
        value: f64,
        message: &'static str,
    },
    #[error("more than {max} overlap regions on one wheel")]
    TooManyRegions { max: usize },
}

/// Most overlap regions per wheel: as many as `kik_piotrowski` takes patches.
pub const MAX_REGIONS: usize = crate::contact::kik_piotrowski::MAX_PATCHES;

/// The angle (rad, >= 0) between two directions from the sine and the cosine of the angle
/// between them (a sine to rounding: the difference of the directions' products): below 0.1 its
/// arcsine's series to the 9th power (truncation 2e-12 relative), else `atan2`.
#[inline]
fn angle_between(sin: f64, cos: f64) -> f64 {
    let x = sin.abs();
    if x <= 0.1 && cos > 0.0 {
        let x2 = x * x;
        x * (1.0 + x2 * (1.0 / 6.0 + x2 * (3.0 / 40.0 + x2 * (5.0 / 112.0 + x2 * (35.0 / 1152.0)))))
    } else {
        x.atan2(cos)
    }
}

/// The circle angle `atan2(a, b)` (rad) of the lead's last step: where `|a| <= 0.1 b` (the
/// lead of a few 10 mrad, nearly always) from the series of `atan(a / b)` to the 17th power
/// (truncation below 1e-19 relative), else `atan2`.
#[inline]
fn circle_angle(a: f64, b: f64) -> f64 {
    if b > 0.0 && a.abs() <= 0.1 * b {
        let x = a / b;
        let x2 = x * x;
        // Horner in x^2 of 1 - x^2 / 3 + x^4 / 5 - ... - x^16 / 17 (alternating from the
        // highest power)
        const C: [f64; 9] = [
            1.0,
            -1.0 / 3.0,
            1.0 / 5.0,
            -1.0 / 7.0,
            1.0 / 9.0,
            -1.0 / 11.0,
            1.0 / 13.0,
            -1.0 / 15.0,
            1.0 / 17.0,
        ];
        let mut acc = C[8];
        for c in C[..8].iter().rev() {
            acc = c + x2 * acc;
        }
        x * acc
    } else {
        a.atan2(b)
    }
}

/// Strips evaluated together by [`WheelStrips::at_lanes`].
const LANES: usize = 4;

/// Writes `p` to `out[*n]` and counts it; [`StripError::Buffer`] when `out` is full.
#[inline]
fn push(out: &mut [StripAtPose], n: &mut usize, p: StripAtPose) -> Result<(), StripError> {
    if *n == out.len() {
        return Err(StripError::Buffer {
            len: out.len(),
            needed: *n + 1,
        });
    }
    out[*n] = p;
    *n += 1;
    Ok(())
}

/// How far from a seed's strip (strips) a strip over the rail is looked for.
const SEED_REACH: usize = 200;

/// One wheel profile cut into strips (both wheels share it: one profile serves both sides).
#[derive(Debug, Clone)]
pub struct WheelStrips {
    settings: StripSettings,
    rail: RailTable,
    /// per strip: wheel coordinate (m), arc length (m), the profile's shape there, rolling
    /// radius (m), `A` (1/m)
    s_wheel: Vec<f64>,
    arc: Vec<f64>,
    shape: Vec<LocalShape>,
    radius: Vec<f64>,
    rolling_curvature: Vec<f64>,
}

impl WheelStrips {
    /// Cuts the whole wheel profile of `geometry` into strips.
    pub fn new(geometry: &WheelsetGeometry, settings: StripSettings) -> Result<Self, StripError> {
        if !(settings.width.is_finite() && settings.width > 0.0) {
            return Err(StripError::Setting {
                name: "strips.width",
                value: settings.width,
                message: "must be positive and finite",
            });
        }
        if !(1..=20).contains(&settings.lead_iterations) {
            return Err(StripError::Setting {
                name: "strips.lead_iterations",
                value: settings.lead_iterations as f64,
                message: "must be 1 to 20",
            });
        }
        if !(settings.rail_step.is_finite()
            && settings.rail_step > 0.0
            && settings.rail_step < 1e-3)
        {
            return Err(StripError::Setting {
                name: "strips.rail_step",
                value: settings.rail_step,
                message: "must be positive and below 1 mm",
            });
        }
        let wheel = geometry.wheel_curve();
        // uniform in the spline's chord-length parameter: the arc length to its chord error
        let count = (wheel.t_end() / settings.width).floor() as usize;
        let mut strips = Self {
            settings,
            rail: RailTable::new(geometry.rail_curve(), settings.rail_step),
            s_wheel: Vec::with_capacity(count),
            arc: Vec::with_capacity(count),
            shape: Vec::with_capacity(count),
            radius: Vec::with_capacity(count),
            rolling_curvature: Vec::with_capacity(count),
        };
        for k in 0..count {
            let t = (k as f64 + 0.5) * settings.width;
            let s = wheel.eval_t(t)[0];
            // inside the profile's range by construction: a miss would break the strips'
            // adjacency, so it is an error, not a skip
            let Some(shape) = wheel.at(s) else {
                return Err(StripError::Setting {
                    name: "strips.width",
                    value: settings.width,
                    message: "gives a strip centre off the wheel profile",
                });
            };
            let r = geometry.dims.nominal_radius + shape.v - geometry.wheel_v0;
            strips.s_wheel.push(s);
            strips.arc.push(t);
            strips.shape.push(shape);
            strips.radius.push(r);
            strips
                .rolling_curvature
                .push(0.5 / (r * (1.0 + shape.dv * shape.dv).sqrt()));
        }
        if strips.count() < 3 {
            return Err(StripError::Setting {
                name: "strips.width",
                value: settings.width,
                message: "leaves fewer than 3 strips on the wheel profile",
            });
        }
        Ok(strips)
    }

    pub fn settings(&self) -> &StripSettings {
        &self.settings
    }

    /// Number of strips along the wheel profile.
    pub fn count(&self) -> usize {
        self.s_wheel.len()
    }

    /// The rail table's height and slope at rail coordinate `s` (m), as `(v, dv/ds)`; `None`
    /// beside the rail (for its test against the spline).
    pub fn rail_at(&self, s: f64) -> Option<(f64, f64)> {
        self.rail.at(s).map(|r| (r.v, r.dv))
    }

    /// Wheel coordinate of strip `k` (m).
    pub fn s_wheel(&self, k: usize) -> f64 {
        self.s_wheel[k]
    }

    /// The strip nearest to wheel coordinate `s` (m).
    pub fn index_of(&self, s: f64) -> usize {
        match self.s_wheel.binary_search_by(|x| x.total_cmp(&s)) {
            Ok(k) => k,
            Err(0) => 0,
            Err(k) if k >= self.count() => self.count() - 1,
            Err(k) => {
                if s - self.s_wheel[k - 1] < self.s_wheel[k] - s {
                    k - 1
                } else {
                    k
                }
            }
        }
    }

    /// The strip `k` of the `side` wheel at `pose` with the axle centre at height `z` (m);
    /// `None` beside the rail.
    ///
    /// The search's gap evaluation ([`WheelsetGeometry::gap_at_iter_on`]) specialised for the
    /// strips, equal to it to rounding ([`Self::at_reference`]; the tests compare them): a step
    /// of the lead's fixed point sets the circle angle's `tan t = a / b`, and the circle's point
    /// needs only `sin t = a / h`, `cos t = b / h` (`h = sqrt(a^2 + b^2)`), so the steps take no
    /// `atan2` and no `sin_cos`, the angle once at the end ([`circle_angle`]); the step test compares the
    /// angle between consecutive steps from its sine and cosine; `cos(atan m) = 1 / sqrt(1 +
    /// m^2)`; the rail's height and slope from the table's cubic in powers of its local
    /// coordinate. The fallbacks (the circle's lowest point beside the rail, a step that does
    /// not contract, a step off the rail) search the circle as the search does.
    #[inline]
    fn at(
        &self,
        geometry: &WheelsetGeometry,
        side: Side,
        pose: &Pose,
        z: f64,
        k: usize,
    ) -> Option<StripAtPose> {
        let (s, wheel) = (self.s_wheel[k], self.shape[k]);
        let sigma = side.sigma();
        let circle = geometry.wheel_circle(side, pose, s, &wheel);
        let (c, r, u, w) = (circle.centre, circle.radius, &pose.u, &pose.w);
        let origin = geometry.rail_origin;
        // the circle's lowest point, t = 0
        let mut p = [c[0] - r * w[0], c[1] - r * w[1], c[2] - r * w[2]];
        let mut s_rail = sigma * p[1] - origin;
        let circle_minimum = || {
            geometry
                .circle_minimum(&self.rail, side, &circle, s, wheel)
                .map(|g| self.strip(pose, z, k, g.gap, g.rail.dv, g.p, g.angle))
        };
        let Some((mut v, mut dv)) = self.rail.height_slope(s_rail) else {
            // as the search: a yawed flange may reach the rail ahead of the axle
            let (lo, hi) = self.rail.range;
            let miss = (lo - s_rail).max(s_rail - hi);
            let reach = r * (super::CIRCLE_T_MAX.sin() * u[1].abs() + w[1].abs());
            return if u[1] != 0.0 && miss < reach {
                circle_minimum()
            } else {
                None
            };
        };
        // tan t = a / b (t = 0 unyawed)
        let (mut a, mut b) = (0.0, 1.0);
        if u[1] != 0.0 {
            let (mut st, mut ct) = (0.0, 1.0);
            let mut last_step = f64::INFINITY;
            for _ in 0..self.settings.lead_iterations {
                let hp = -dv;
                let (a_new, b_new) = (sigma * hp * u[1], w[2] - sigma * hp * w[1]);
                let h = (a_new * a_new + b_new * b_new).sqrt();
                let (st_new, ct_new) = (a_new / h, b_new / h);
                // the angle from t to t_new, from its sine and cosine
                let step = angle_between(st_new * ct - ct_new * st, ct_new * ct + st_new * st);
                let done = step < 1e-13;
                if step > 1e-9 && step > 0.3 * last_step {
                    return circle_minimum();
                }
                last_step = step;
                (a, b, st, ct) = (a_new, b_new, st_new, ct_new);
                p = [
                    c[0] + r * (st * u[0] - ct * w[0]),
                    c[1] + r * (st * u[1] - ct * w[1]),
                    c[2] + r * (st * u[2] - ct * w[2]),
                ];
                s_rail = sigma * p[1] - origin;
                let Some(rail) = self.rail.height_slope(s_rail) else {
                    return circle_minimum();
                };
                (v, dv) = rail;
                if done {
                    break;
                }
            }
        }
        Some(self.strip(pose, z, k, p[2] + v, dv, p, circle_angle(a, b)))
    }

    /// [`Self::at`] of the strips `ks` at once, the same arithmetic lane by lane (so the same
    /// results to the bit): each strip's steps are a serial chain (square root, division, table
    /// lookup), which the processor overlaps when the lanes' steps are interleaved. A lane whose
    /// steps take a fallback is `None`, for [`Self::at`] alone if its strip is needed (the
    /// fallback's circle search costs some 20 strips' steps, and a region's last batch reaches
    /// past its edge).
    #[inline]
    fn at_lanes(
        &self,
        geometry: &WheelsetGeometry,
        side: Side,
        pose: &Pose,
        z: f64,
        ks: [usize; LANES],
    ) -> [Option<StripAtPose>; LANES] {
        let sigma = side.sigma();
        let (u, w) = (&pose.u, &pose.w);
        let origin = geometry.rail_origin;
        let mut c = [[0.0; 3]; LANES];
        let mut r = [0.0; LANES];
        let mut p = [[0.0; 3]; LANES];
        let mut v = [0.0; LANES];
        let mut dv = [0.0; LANES];
        // per lane: still stepping; evaluated alone (a fallback)
        let mut stepping = [true; LANES];
        let mut alone = [false; LANES];
        for l in 0..LANES {
            let k = ks[l];
            let circle = geometry.wheel_circle(side, pose, self.s_wheel[k], &self.shape[k]);
            (c[l], r[l]) = (circle.centre, circle.radius);
            p[l] = [
                c[l][0] - r[l] * w[0],
                c[l][1] - r[l] * w[1],
                c[l][2] - r[l] * w[2],
            ];
            match self.rail.height_slope(sigma * p[l][1] - origin) {
                Some(rail) => (v[l], dv[l]) = rail,
                None => (alone[l], stepping[l]) = (true, false),
            }
        }
        let mut a = [0.0; LANES];
        let mut b = [1.0; LANES];
        if u[1] != 0.0 {
            let mut st = [0.0; LANES];
            let mut ct = [1.0; LANES];
            let mut last_step = [f64::INFINITY; LANES];
            for _ in 0..self.settings.lead_iterations {
                for l in 0..LANES {
                    if !stepping[l] {
                        continue;
                    }
                    let hp = -dv[l];
                    let (a_new, b_new) = (sigma * hp * u[1], w[2] - sigma * hp * w[1]);
                    let h = (a_new * a_new + b_new * b_new).sqrt();
                    let (st_new, ct_new) = (a_new / h, b_new / h);
                    let step = angle_between(
                        st_new * ct[l] - ct_new * st[l],
                        ct_new * ct[l] + st_new * st[l],
                    );
                    let done = step < 1e-13;
                    if step > 1e-9 && step > 0.3 * last_step[l] {
                        (alone[l], stepping[l]) = (true, false);
                        continue;
                    }
                    last_step[l] = step;
                    (a[l], b[l], st[l], ct[l]) = (a_new, b_new, st_new, ct_new);
                    p[l] = [
                        c[l][0] + r[l] * (st[l] * u[0] - ct[l] * w[0]),
                        c[l][1] + r[l] * (st[l] * u[1] - ct[l] * w[1]),
                        c[l][2] + r[l] * (st[l] * u[2] - ct[l] * w[2]),
                    ];
                    match self.rail.height_slope(sigma * p[l][1] - origin) {
                        Some(rail) => (v[l], dv[l]) = rail,
                        None => (alone[l], stepping[l]) = (true, false),
                    }
                    if done {
                        stepping[l] = false;
                    }
                }
            }
        }
        std::array::from_fn(|l| {
            if alone[l] {
                None
            } else {
                Some(self.strip(
                    pose,
                    z,
                    ks[l],
                    p[l][2] + v[l],
                    dv[l],
                    p[l],
                    circle_angle(a[l], b[l]),
                ))
            }
        })
    }

    /// Strip `k` with the vertical gap `gap` (m, axle centre at height 0) over the rail of slope
    /// `dv` at the point `p` (track frame, axle centre at height 0) of circle angle `angle`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn strip(
        &self,
        pose: &Pose,
        z: f64,
        k: usize,
        gap: f64,
        dv: f64,
        p: [f64; 3],
        angle: f64,
    ) -> StripAtPose {
        let gap = gap + z;
        // cos(atan(-dv)) = 1 / h
        let h = (1.0 + dv * dv).sqrt();
        let cos = 1.0 / h;
        StripAtPose {
            index: k,
            arc: self.arc[k],
            s_wheel: self.s_wheel[k],
            width: self.settings.width,
            gap,
            overlap: -gap / h,
            rail_normal: [-dv * cos, cos],
            rolling_radius: self.radius[k],
            rolling_curvature: self.rolling_curvature[k],
            rho: [p[0], p[1] - pose.y, p[2]],
            lead_angle: angle,
        }
    }

    /// [`Self::at`] as it was first written, the reference of its tests: the search's gap
    /// evaluation ([`WheelsetGeometry::gap_at_iter_on`], the circle angle from `atan2` and the
    /// point from its `sin_cos` at each step) over the rail table's Hermite cubic, and
    /// `cos(delta)` of the contact angle.
    fn at_reference(
        &self,
        geometry: &WheelsetGeometry,
        side: Side,
        pose: &Pose,
        z: f64,
        k: usize,
    ) -> Option<StripAtPose> {
        let g: GapPoint = geometry.gap_at_iter_on(
            &self.rail,
            side,
            pose,
            self.s_wheel[k],
            self.shape[k],
            self.settings.lead_iterations,
        )?;
        let gap = g.gap + z;
        let delta = (-g.rail.dv).atan();
        Some(StripAtPose {
            index: k,
            arc: self.arc[k],
            s_wheel: self.s_wheel[k],
            width: self.settings.width,
            gap,
            overlap: -gap * delta.cos(),
            rail_normal: [delta.sin(), delta.cos()],
            rolling_radius: self.radius[k],
            rolling_curvature: self.rolling_curvature[k],
            rho: [g.p[0], g.p[1] - pose.y, g.p[2]],
            lead_angle: g.angle,
        })
    }

    /// Strip `k` of the `side` wheel at lateral shift `y` (m), yaw `yaw` (rad), axle-centre
    /// height `z` (m) and roll `roll` (rad), as [`Self::overlap_regions`] evaluates it; `None`
    /// beside the rail. Panics if `k` is not below [`Self::count`].
    #[allow(clippy::too_many_arguments)]
    pub fn strip_at_pose(
        &self,
        geometry: &WheelsetGeometry,
        side: Side,
        y: f64,
        yaw: f64,
        z: f64,
        roll: f64,
        k: usize,
    ) -> Option<StripAtPose> {
        self.at(geometry, side, &Pose::new(y, yaw, roll), z, k)
    }

    /// [`Self::strip_at_pose`] by the reference evaluation (the tests' comparison).
    #[doc(hidden)]
    #[allow(clippy::too_many_arguments)]
    pub fn strip_at_pose_reference(
        &self,
        geometry: &WheelsetGeometry,
        side: Side,
        y: f64,
        yaw: f64,
        z: f64,
        roll: f64,
        k: usize,
    ) -> Option<StripAtPose> {
        self.at_reference(geometry, side, &Pose::new(y, yaw, roll), z, k)
    }

    /// The strips of the overlap regions of the `side` wheel at lateral shift `y` (m), yaw `yaw`
    /// (rad), axle-centre height `z` (m) and roll `roll` (rad), found from `seeds` (wheel
    /// coordinates, m, e.g. the table's contact points there): from each seed's strip the gap is
    /// followed downhill to a strip in overlap (none if it reaches a minimum with a positive
    /// gap), and the region is grown both ways to the first strip with a positive gap, which is
    /// included (a region's edge). Written to `out` in profile order, regions apart by a gap in
    /// `index`; returns how many. Allocation-free; at most [`MAX_REGIONS`] regions (more is
    /// [`StripError::TooManyRegions`]).
    ///
    /// A region no seed's walk reaches is missed without an error: with the table's points as
    /// seeds, a gap minimum the table does not hold (beyond its two-point tolerance at the rigid
    /// pose, 0.5 mm, or a third minimum) that overlaps at the loaded pose. The tests scan every
    /// strip at the band's and the tread's poses and find none missed there.
    #[allow(clippy::too_many_arguments)]
    pub fn overlap_regions(
        &self,
        geometry: &WheelsetGeometry,
        side: Side,
        y: f64,
        yaw: f64,
        z: f64,
        roll: f64,
        seeds: &[f64],
        out: &mut [StripAtPose],
    ) -> Result<usize, StripError> {
        let pose = checked_pose(y, yaw, z, roll)?;
        self.regions_by(
            |k| self.at(geometry, side, &pose, z, k),
            |ks| self.at_lanes(geometry, side, &pose, z, ks),
            seeds,
            out,
        )
    }

    /// [`Self::overlap_regions`] by the reference evaluation ([`Self::strip_at_pose_reference`],
    /// the tests' comparison).
    #[doc(hidden)]
    #[allow(clippy::too_many_arguments)]
    pub fn overlap_regions_reference(
        &self,
        geometry: &WheelsetGeometry,
        side: Side,
        y: f64,
        yaw: f64,
        z: f64,
        roll: f64,
        seeds: &[f64],
        out: &mut [StripAtPose],
    ) -> Result<usize, StripError> {
        let pose = checked_pose(y, yaw, z, roll)?;
        let at = |k| self.at_reference(geometry, side, &pose, z, k);
        self.regions_by(at, |ks: [usize; LANES]| ks.map(at), seeds, out)
    }

    /// [`Self::overlap_regions`] with the strips evaluated by `at` (strip index to strip at the
    /// pose, `None` beside the rail), or [`LANES`] at once by `at_lanes` (where a region grows:
    /// those beyond its edge are discarded; a lane's `None` is left to `at`).
    #[inline]
    fn regions_by(
        &self,
        at: impl Fn(usize) -> Option<StripAtPose>,
        at_lanes: impl Fn([usize; LANES]) -> [Option<StripAtPose>; LANES],
        seeds: &[f64],
        out: &mut [StripAtPose],
    ) -> Result<usize, StripError> {
        let last = self.count() - 1;
        let mut n = 0;
        // regions found so far, as index ranges [first, last] (at most one per seed)
        let mut found = [(usize::MAX, 0usize); MAX_REGIONS];
        let mut nfound = 0;
        for &seed in seeds {
            if !seed.is_finite() {
                return Err(StripError::NotFinite {
                    name: "seed",
                    value: seed,
                });
            }
            let mut k = self.index_of(seed);
            // inside a region found already (its edge strips may lead into another one)
            if found[..nfound].iter().any(|&(a, b)| a < k && k < b) {
                continue;
            }
            // the nearest strip over the rail (a seed from the rigid pose may lie beside it
            // at a loaded one: the gauge face ends below the corner)
            let mut here = None;
            for d in 0..=SEED_REACH {
                for j in [k.wrapping_sub(d), k + d] {
                    if here.is_none() && j <= last {
                        here = at(j);
                    }
                }
                if here.is_some() {
                    break;
                }
            }
            let Some(mut here) = here else {
                continue;
            };
            k = here.index;
            // downhill to an overlap, if there is one
            while here.gap >= 0.0 {
                let mut best = None;
                for j in [k.wrapping_sub(1), k + 1] {
                    if j > last {
                        continue;
                    }
                    if let Some(p) = at(j) {
                        if p.gap < here.gap && best.is_none_or(|b: StripAtPose| p.gap < b.gap) {
                            best = Some(p);
                        }
                    }
                }
                match best {
                    Some(p) => {
                        k = p.index;
                        here = p;
                    }
                    None => break,
                }
            }
            if here.gap >= 0.0 || found[..nfound].iter().any(|&(a, b)| a <= k && k <= b) {
                continue;
            }
            // grow the region both ways to its edges, writing each strip once, in profile
            // order (the lower side reversed)
            let first = n;
            push(out, &mut n, here)?;
            let mut lo = k;
            'lower: while lo > 0 {
                // lo - 1, lo - 2, ... (repeated at the profile's end, not used)
                let ks = std::array::from_fn(|i| lo.saturating_sub(i + 1));
                for (p, k) in at_lanes(ks).into_iter().zip(ks).take(lo.min(LANES)) {
                    let Some(p) = p.or_else(|| at(k)) else {
                        break 'lower;
                    };
                    lo -= 1;
                    let inside = p.gap < 0.0;
                    push(out, &mut n, p)?;
                    if !inside {
                        break 'lower;
                    }
                }
            }
            out[first..n].reverse();
            let mut hi = k;
            'upper: while hi < last {
                let ks = std::array::from_fn(|i| (hi + i + 1).min(last));
                for (p, k) in at_lanes(ks)
                    .into_iter()
                    .zip(ks)
                    .take((last - hi).min(LANES))
                {
                    let Some(p) = p.or_else(|| at(k)) else {
                        break 'upper;
                    };
                    hi += 1;
                    let inside = p.gap < 0.0;
                    push(out, &mut n, p)?;
                    if !inside {
                        break 'upper;
                    }
                }
            }
            if nfound == found.len() {
                return Err(StripError::TooManyRegions { max: MAX_REGIONS });
            }
            found[nfound] = (lo, hi);
            nfound += 1;
        }
        // in profile order (each region is; regions found out of order are sorted); two
        // regions sharing an edge strip keep it once
        let strips = &mut out[..n];
        if !strips.is_sorted_by_key(|p| p.index) {
            strips.sort_unstable_by_key(|p| p.index);
        }
        let mut kept = 0;
        for i in 0..n {
            if kept == 0 || out[i].index != out[kept - 1].index {
                out[kept] = out[i];
                kept += 1;
            }
        }
        n = kept;
        Ok(n)
    }
}

/// The pose of [`WheelStrips::overlap_regions`] from its inputs, each checked finite (z only
/// checked: it enters the gaps, not the pose).
fn checked_pose(y: f64, yaw: f64, z: f64, roll: f64) -> Result<Pose, StripError> {
    for (name, value) in [("y", y), ("yaw", yaw), ("z", z), ("roll", roll)] {
        if !value.is_finite() {
            return Err(StripError::NotFinite { name, value });
        }
    }
    Ok(Pose::new(y, yaw, roll))
}
