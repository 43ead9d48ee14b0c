//! The route by chainage s (m, arc length along the track centreline, increasing in the
//! direction of travel): horizontal alignment (tangents, circular curves, clothoid transitions
//! with a linear cant ramp), the vertical profile (constant gradients whose breaks are rounded
//! by vertical curves of a given radius) and the plan position of the centreline.
//!
//! Signs: curvature positive in a left-hand curve (heading increasing, y to the left); cant
//! signed like the curvature (positive: the right rail raised, the track plane tilted toward the
//! left); gradient dz/ds positive uphill. Outside [start, end] the first and last pieces are
//! extended (the train model reports a vehicle that leaves the route as an error).
//!
//! The chainage is the arc length in space (grade = dz/ds = sin(pitch)), so the plan position
//! advances by cos(pitch) per metre. [`Route::kinematics`] gives the track-following frame
//! with its rotation and angular velocity per metre (the wagon model's frames).
//!
//! The plain methods search by bisection; the `*_hinted` methods take a per-caller index hint
//! and cost O(1) when the chainage moves little between calls (the train's step loop).

use crate::scenario::{Hand, RouteData, SegmentKind};

/// One horizontal piece: curvature and cant linear in the chainage.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HPiece {
    from: f64,
    len: f64,
    /// Curvature at the start and its rate, 1/m and 1/m^2.
    k0: f64,
    dk: f64,
    /// Signed cant at the start and its rate, m and m/m.
    d0: f64,
    dd: f64,
    /// Heading at the start, rad (0 = the +x direction at the route's start).
    theta0: f64,
    /// Integral of |curvature| from the route start to this piece's start, rad.
    a0: f64,
    /// Where the curvature crosses zero inside the piece (u), or infinity.
    uz: f64,
}

/// A stretch on which both the horizontal and the vertical piece are one (the pieces' breaks
/// merged), with nodes at an even spacing.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Stretch {
    /// Its horizontal and vertical piece.
    h: usize,
    v: usize,
    /// Its first node in `Route::nodes`, the index of its last node relative to that, and
    /// their spacing (m).
    node0: usize,
    last: usize,
    node_h: f64,
}

/// A node: centreline plan position and heading, stored at build time so that a lookup
/// integrates over at most half a node spacing with no trigonometric call (see `plan`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    /// Chainage, m.
    s: f64,
    x: f64,
    y: f64,
    /// cos and sin of the heading.
    cos: f64,
    sin: f64,
}

/// Largest heading change from a node to a lookup point, rad: keeps the power series of
/// cos and sin below (to the 10th and 11th power) exact to rounding.
const NODE_PHASE: f64 = 0.05;
/// Largest node spacing, m.
const NODE_MAX_SPACING: f64 = 10.0;

/// cos and sin of a small angle (|a| <= ~0.1) by their power series: the truncation error is
/// below a^12 / 12! = 2e-21 for a = 0.1.
#[inline]
fn small_cos_sin(a: f64) -> (f64, f64) {
    let (one_minus_cos, s) = small_one_minus_cos_sin(a);
    (1.0 - one_minus_cos, s)
}

/// `1 - cos a` (without the cancellation of `1 - cos`) and `sin a` of a small angle, by the
/// series of [`small_cos_sin`].
#[inline]
fn small_one_minus_cos_sin(a: f64) -> (f64, f64) {
    // Horner in a^2 with the reciprocals of the factorial ratios (multiplications: a division
    // costs ten times as much in this inner loop).
    const C: [f64; 5] = [1.0 / 2.0, 1.0 / 12.0, 1.0 / 30.0, 1.0 / 56.0, 1.0 / 90.0];
    const S: [f64; 5] = [1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 72.0, 1.0 / 110.0];
    let a2 = a * a;
    let one_minus_cos =
        a2 * C[0] * (1.0 - a2 * C[1] * (1.0 - a2 * C[2] * (1.0 - a2 * C[3] * (1.0 - a2 * C[4]))));
    let s = a
        * (1.0
            - a2 * S[0]
                * (1.0 - a2 * S[1] * (1.0 - a2 * S[2] * (1.0 - a2 * S[3] * (1.0 - a2 * S[4])))));
    (one_minus_cos, s)
}

/// A lookup hint for [`Route::kinematics_hinted`]: the stretch (horizontal and vertical piece)
/// found last. Start from `RouteHint::default()`; one hint per caller whose s moves slowly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RouteHint {
    stretch: u32,
}

/// Everything a body described in the track frame at s needs, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameKinematics {
    /// Centreline point r0(s) in global axes (plan x, plan y, elevation z), m.
    pub position: [f64; 3],
    /// Rotation global <- track (columns: the track axes x forward, y left, z up in global
    /// axes), the same frame as [`TrackFrame`] (heading, then pitch, then roll = -cant angle);
    /// row-major, `rotation[i][j]` = R_ij.
    pub rotation: [[f64; 3]; 3],
    /// Omega(s): the frame's angular velocity per unit arc length in track axes, 1/m, i.e.
    /// R^T dR/ds = [Omega]x (so the frame's angular velocity is Omega ds/dt).
    pub omega: [f64; 3],
    /// dOmega/ds in track axes, 1/m^2 (from the curvature, cant and grade rates).
    pub omega_rate: [f64; 3],
    /// Curvature, 1/m (positive in a left-hand curve).
    pub curvature: f64,
    /// Cant angle, rad, signed like [`Route::cant`] (the roll is its negative).
    pub cant_angle: f64,
    /// Gradient dz/ds (positive uphill; sin of the pitch).
    pub grade: f64,
}

/// One vertical piece: gradient linear in the chainage (constant or a vertical curve).
#[derive(Debug, Clone, Copy, PartialEq)]
struct VPiece {
    from: f64,
    g0: f64,
    dg: f64,
    z0: f64,
}

/// The track frame at a chainage: x along the tangent (forward), y to the left in the track
/// plane, z normal to it, obtained from the global axes by the rotations heading (about global
/// z), then pitch (about the new y, positive nose up: dz/ds = sin(pitch)), then roll (about the
/// new x, right-hand rule; negative in a canted left-hand curve, whose right rail is raised).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackFrame {
    /// Centreline position (plan x, plan y, elevation z), m.
    pub position: [f64; 3],
    /// rad.
    pub heading: f64,
    /// rad, positive uphill.
    pub pitch: f64,
    /// rad.
    pub roll: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    start: f64,
    end: f64,
    cant_base: f64,
    h: Vec<HPiece>,
    h_from: Vec<f64>,
    v: Vec<VPiece>,
    v_from: Vec<f64>,
    /// The stretches (both pieces fixed) by their start, and their nodes.
    m_from: Vec<f64>,
    stretches: Vec<Stretch>,
    nodes: Vec<Node>,
}

/// The index of the piece holding s: the last i with from[i] <= s (0 before the first).
#[inline]
fn locate(from: &[f64], s: f64, hint: &mut u32) -> usize {
    let n = from.len();
    let mut i = (*hint as usize).min(n - 1);
    while i > 0 && s < from[i] {
        i -= 1;
    }
    while i + 1 < n && s >= from[i + 1] {
        i += 1;
    }
    *hint = i as u32;
    i
}

fn bisect(from: &[f64], s: f64) -> usize {
    from.partition_point(|&f| f <= s).saturating_sub(1)
}

/// Where k0 + dk u crosses zero for u > 0 (infinity if it does not).
fn zero_crossing(k0: f64, dk: f64) -> f64 {
    if dk != 0.0 && -k0 / dk > 0.0 {
        -k0 / dk
    } else {
        f64::INFINITY
    }
}

/// Integral of |k0 + dk u| over [0, u], given the zero crossing uz.
#[inline]
fn abs_linear_integral(k0: f64, dk: f64, uz: f64, u: f64) -> f64 {
    let signed = |t: f64| k0 * t + 0.5 * dk * t * t;
    if uz < u {
        return signed(uz).abs() + (signed(u) - signed(uz)).abs();
    }
    signed(u).abs()
}

/// Gauss-Legendre nodes and weights on [-1, 1], 8 points.
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_48),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_27),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_361_96),
    (0.183_434_642_495_649_8, 0.362_683_783_378_361_96),
    (0.525_532_409_916_329, 0.313_706_645_877_887_27),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_48),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

impl HPiece {
    fn heading(&self, u: f64) -> f64 {
        self.theta0 + self.k0 * u + 0.5 * self.dk * u * u
    }
}

impl VPiece {
    fn grade(&self, w: f64) -> f64 {
        self.g0 + self.dg * w
    }
}

/// Plan offset from chainage s0 to s1 (one stretch: pieces p, q) by Gauss-Legendre quadrature
/// of cos(pitch) (cos, sin)(heading), 8 points on sub-intervals of <= 10 m; at build time and
/// off the route only (it calls sin and cos 8 times per sub-interval).
fn integrate(p: &HPiece, q: &VPiece, s0: f64, s1: f64) -> (f64, f64) {
    let n = ((s1 - s0).abs() / 10.0).ceil().max(1.0) as usize;
    let w = (s1 - s0) / n as f64;
    let (mut dx, mut dy) = (0.0, 0.0);
    for j in 0..n {
        let c = s0 + (j as f64 + 0.5) * w;
        for (xi, wi) in GL8 {
            let s = c + 0.5 * w * xi;
            let g = q.grade(s - q.from);
            let (st, ct) = p.heading(s - p.from).sin_cos();
            let cp = (1.0 - g * g).sqrt();
            dx += wi * cp * ct;
            dy += wi * cp * st;
        }
    }
    (0.5 * w * dx, 0.5 * w * dy)
}

/// Centreline plan position and the heading's (cos, sin) at s on stretch m (pieces p, q).
/// The chainage is the arc length along the centreline in space, so the plan position moves by
/// cos(pitch) (cos, sin)(heading) per metre of s; from the nearest node the heading changes by
/// kn t + dk t^2 / 2 (|.| <= NODE_PHASE), cos and sin of which come from their power series,
/// integrated by 8-point Gauss-Legendre: no trigonometric call on the route.
///
/// With `CIRCLE`, a circular arc on a constant grade (the commonest curved track) takes the
/// closed form `∫ (cos, sin)(k tau) dtau = (sin(k t), 1 - cos(k t)) / k` from the same power
/// series instead of the 8-point rule (equal to rounding: the rule's error at a phase of 0.05
/// is below 1e-20); the wagon group's frames use it, the train's chord keeps the rule (its
/// reference outputs stay bit for bit).
#[inline]
fn plan<const CIRCLE: bool>(
    m: &Stretch,
    p: &HPiece,
    q: &VPiece,
    nodes: &[Node],
    s: f64,
) -> ([f64; 2], f64, f64) {
    let base = nodes[m.node0].s;
    let j = (((s - base) / m.node_h).round().max(0.0) as usize).min(m.last);
    let nd = &nodes[m.node0 + j];
    let t = s - nd.s;
    if t.abs() > 0.5 * m.node_h * (1.0 + 1e-9) {
        // Off the route (an extended end piece): the slow exact path.
        let (dx, dy) = integrate(p, q, nd.s, s);
        let (st, ct) = p.heading(s - p.from).sin_cos();
        return ([nd.x + dx, nd.y + dy], ct, st);
    }
    let kn = p.k0 + p.dk * (nd.s - p.from);
    let gn = q.grade(nd.s - q.from);
    let phase = |tau: f64| tau * (kn + 0.5 * p.dk * tau);
    let (ic, is) = if kn == 0.0 && p.dk == 0.0 && q.dg == 0.0 {
        // A tangent on a constant grade: straight.
        ((1.0 - gn * gn).sqrt() * t, 0.0)
    } else if CIRCLE && p.dk == 0.0 && q.dg == 0.0 {
        let cp = (1.0 - gn * gn).sqrt();
        let (one_minus_cos, sin) = small_one_minus_cos_sin(kn * t);
        let (ca, sa) = (1.0 - one_minus_cos, sin);
        let ic = cp * sin / kn;
        let is = cp * one_minus_cos / kn;
        return (
            [
                nd.x + nd.cos * ic - nd.sin * is,
                nd.y + nd.sin * ic + nd.cos * is,
            ],
            nd.cos * ca - nd.sin * sa,
            nd.sin * ca + nd.cos * sa,
        );
    } else {
        let (mut ic, mut is) = (0.0, 0.0);
        for (xi, wi) in GL8 {
            let tau = 0.5 * t * (1.0 + xi);
            let (c, s) = small_cos_sin(phase(tau));
            let w = if q.dg == 0.0 {
                wi
            } else {
                let g = gn + q.dg * tau;
                wi * (1.0 - g * g).sqrt()
            };
            ic += w * c;
            is += w * s;
        }
        let cp = if q.dg == 0.0 {
            (1.0 - gn * gn).sqrt()
        } else {
            1.0
        };
        (0.5 * t * cp * ic, 0.5 * t * cp * is)
    };
    let (ca, sa) = small_cos_sin(phase(t));
    (
        [
            nd.x + nd.cos * ic - nd.sin * is,
            nd.y + nd.sin * ic + nd.cos * is,
        ],
        nd.cos * ca - nd.sin * sa,
        nd.sin * ca + nd.cos * sa,
    )
}

impl Route {
    /// Build the route from validated data (see [`crate::scenario::Scenario::validate`]).
    pub fn from_data(r: &RouteData) -> Route {
        // Curvature and cant at the ends of each segment.
        let ends: Vec<(f64, f64)> = r
            .horizontal
            .iter()
            .map(|seg| match seg.kind {
                SegmentKind::Circular => {
                    let sign = if seg.hand == Some(Hand::Left) {
                        1.0
                    } else {
                        -1.0
                    };
                    (
                        sign / seg.radius.unwrap_or(f64::INFINITY),
                        sign * seg.cant.unwrap_or(0.0),
                    )
                }
                _ => (0.0, 0.0),
            })
            .collect();
        let mut h = Vec::with_capacity(r.horizontal.len());
        let (mut theta, mut a) = (0.0_f64, 0.0);
        for (i, seg) in r.horizontal.iter().enumerate() {
            let len = seg.to - seg.from;
            let ((k0, d0), (k1, d1)) = if seg.kind == SegmentKind::Transition {
                (ends[i - 1], ends[i + 1])
            } else {
                (ends[i], ends[i])
            };
            let p = HPiece {
                from: seg.from,
                len,
                k0,
                dk: (k1 - k0) / len,
                d0,
                dd: (d1 - d0) / len,
                theta0: theta,
                a0: a,
                uz: zero_crossing(k0, (k1 - k0) / len),
            };
            theta = p.heading(len);
            a += abs_linear_integral(p.k0, p.dk, p.uz, len);
            h.push(p);
        }
        // Vertical pieces: constant grades with vertical curves centred on every break.
        let mut v = Vec::new();
        let ng = r.grade.len();
        let mut z = r.start_elevation;
        let mut cursor = r.start;
        for i in 0..ng {
            let g = r.grade[i].gradient;
            let const_end = if i + 1 < ng {
                r.grade[i].to - crate::scenario::vertical_half_length(r, i)
            } else {
                r.end
            };
            v.push(VPiece {
                from: cursor,
                g0: g,
                dg: 0.0,
                z0: z,
            });
            z += g * (const_end - cursor);
            cursor = const_end;
            if i + 1 < ng {
                let half = crate::scenario::vertical_half_length(r, i);
                if half > 0.0 {
                    let g1 = r.grade[i + 1].gradient;
                    let dg = (g1 - g) / (2.0 * half);
                    v.push(VPiece {
                        from: cursor,
                        g0: g,
                        dg,
                        z0: z,
                    });
                    z += g * 2.0 * half + 0.5 * dg * (2.0 * half).powi(2);
                    cursor += 2.0 * half;
                }
            }
        }
        let h_from: Vec<f64> = h.iter().map(|p| p.from).collect();
        let v_from: Vec<f64> = v.iter().map(|p| p.from).collect();
        // Stretches: the union of both piece lists' breaks; nodes so close that the heading
        // changes by at most NODE_PHASE from a node to any point within half a spacing:
        // |kn| t <= NODE_PHASE / 2 and |dk| t^2 / 2 <= NODE_PHASE / 2 for t <= spacing / 2.
        let mut breaks: Vec<f64> = h_from.iter().chain(&v_from).copied().collect();
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        let mut stretches = Vec::with_capacity(breaks.len());
        let mut nodes = Vec::new();
        let (mut x, mut y) = (0.0, 0.0);
        for (i, &from) in breaks.iter().enumerate() {
            let to = breaks.get(i + 1).copied().unwrap_or(r.end).max(from);
            let (hi, vi) = (bisect(&h_from, from), bisect(&v_from, from));
            let (p, q) = (&h[hi], &v[vi]);
            let k_max = (p.k0 + p.dk * (from - p.from))
                .abs()
                .max((p.k0 + p.dk * (to - p.from)).abs());
            let spacing = NODE_MAX_SPACING
                .min(NODE_PHASE / k_max)
                .min(2.0 * (NODE_PHASE / p.dk.abs()).sqrt());
            let last = ((to - from) / spacing).ceil().max(1.0) as usize;
            let node_h = (to - from) / last as f64;
            let node0 = nodes.len();
            for j in 0..=last {
                let s = from + j as f64 * node_h;
                if j > 0 {
                    let (dx, dy) = integrate(p, q, s - node_h, s);
                    x += dx;
                    y += dy;
                }
                let (sin, cos) = p.heading(s - p.from).sin_cos();
                nodes.push(Node { s, x, y, cos, sin });
            }
            stretches.push(Stretch {
                h: hi,
                v: vi,
                node0,
                last,
                node_h: if node_h > 0.0 { node_h } else { 1.0 },
            });
        }
        Route {
            start: r.start,
            end: r.end,
            cant_base: r.cant_base,
            h_from,
            h,
            v_from,
            v,
            m_from: breaks,
            stretches,
            nodes,
        }
    }

    /// Chainage of the route's start, m.
    pub fn start(&self) -> f64 {
        self.start
    }
    /// Chainage of the route's end, m.
    pub fn end(&self) -> f64 {
        self.end
    }
    /// The chainages inside the route where a horizontal or vertical piece begins, ascending:
    /// where the curvature rate, the cant rate or the grade rate may jump, so the track frame's
    /// angular velocity per unit length (`FrameKinematics::omega`) may jump too. A body
    /// described relative to the frame must carry its absolute velocity across such a point.
    pub fn kinks(&self) -> Vec<f64> {
        let mut k: Vec<f64> = self
            .h_from
            .iter()
            .chain(self.v_from.iter())
            .copied()
            .filter(|&s| s > self.start && s < self.end)
            .collect();
        k.sort_by(f64::total_cmp);
        k.dedup();
        k
    }
    /// Whether s lies on the route.
    pub fn contains(&self, s: f64) -> bool {
        s >= self.start && s <= self.end
    }

    fn hp(&self, s: f64) -> (&HPiece, f64) {
        let p = &self.h[bisect(&self.h_from, s)];
        (p, s - p.from)
    }
    fn vp(&self, s: f64) -> (&VPiece, f64) {
        let p = &self.v[bisect(&self.v_from, s)];
        (p, s - p.from)
    }

    /// Curvature at s, 1/m (positive in a left-hand curve).
    pub fn curvature(&self, s: f64) -> f64 {
        let (p, u) = self.hp(s);
        p.k0 + p.dk * u
    }
    /// Heading of the tangent at s, rad from the +x axis (counter-clockwise).
    pub fn heading(&self, s: f64) -> f64 {
        let (p, u) = self.hp(s);
        p.heading(u)
    }
    /// Signed cant at s, m (positive: right rail raised, as in a left-hand curve).
    pub fn cant(&self, s: f64) -> f64 {
        let (p, u) = self.hp(s);
        p.d0 + p.dd * u
    }
    /// Cant angle phi = asin(D / cant_base) at s, rad, signed like [`Route::cant`]. The track
    /// plane is rotated by -phi about the forward tangent (right-hand rule, x forward, y left).
    pub fn cant_angle(&self, s: f64) -> f64 {
        (self.cant(s) / self.cant_base).asin()
    }
    /// Distance between rail centres over which cant is measured, m.
    pub fn cant_base(&self) -> f64 {
        self.cant_base
    }
    /// Gradient dz/ds at s (positive uphill).
    pub fn grade(&self, s: f64) -> f64 {
        let (p, u) = self.vp(s);
        p.g0 + p.dg * u
    }
    /// Elevation of the centreline at s, m.
    pub fn elevation(&self, s: f64) -> f64 {
        let (p, u) = self.vp(s);
        p.z0 + p.g0 * u + 0.5 * p.dg * u * u
    }
    /// Plan position (x, y) of the centreline at s, m (origin and heading 0 at the start). The
    /// chainage is the arc length in space: d(x, y)/ds = cos(pitch) (cos, sin)(heading).
    pub fn position(&self, s: f64) -> [f64; 2] {
        let m = &self.stretches[bisect(&self.m_from, s)];
        plan::<false>(m, &self.h[m.h], &self.v[m.v], &self.nodes, s).0
    }
    /// Rate of change of the curvature along the track at s, 1/m^2 (non-zero in transitions).
    pub fn curvature_rate(&self, s: f64) -> f64 {
        self.hp(s).0.dk
    }
    /// Rate of change of the signed cant along the track at s, m/m.
    pub fn cant_rate(&self, s: f64) -> f64 {
        self.hp(s).0.dd
    }
    /// Rate of change of the gradient at s, 1/m (1 / vertical-curve radius, signed).
    pub fn grade_rate(&self, s: f64) -> f64 {
        self.vp(s).0.dg
    }

    /// The track frame at s: centreline position, heading, pitch and roll (see [`TrackFrame`]).
    pub fn frame(&self, s: f64) -> TrackFrame {
        let [x, y] = self.position(s);
        TrackFrame {
            position: [x, y, self.elevation(s)],
            heading: self.heading(s),
            pitch: self.grade(s).asin(),
            roll: -self.cant_angle(s),
        }
    }

    /// The track frame's kinematics at s: centreline point, rotation, Omega and dOmega/ds
    /// (see [`FrameKinematics`]); a bisection search for the pieces.
    pub fn kinematics(&self, s: f64) -> FrameKinematics {
        self.kinematics_at(bisect(&self.m_from, s), s)
    }

    /// [`Route::kinematics`] with a lookup hint: O(1) when s moves little between calls.
    /// The result is identical (bit for bit) to the unhinted one.
    #[inline]
    pub fn kinematics_hinted(&self, s: f64, hint: &mut RouteHint) -> FrameKinematics {
        let mi = locate(&self.m_from, s, &mut hint.stretch);
        self.kinematics_at(mi, s)
    }

    /// The frame R = Rz(heading) Ry(-pitch) Rx(roll) (pitch positive nose up, so the rotation
    /// about y is by -pitch; roll = -cant angle). With the Euler rates psi', theta', phi' the
    /// angular velocity per unit s in track axes is
    /// Omega = (phi' + psi' sin theta, psi' sin phi cos theta - theta' cos phi,
    /// psi' cos phi cos theta + theta' sin phi), and Omega' is its derivative along s, with
    /// psi' = curvature, psi'' = curvature rate, theta = asin(grade), theta' = grade' / cos
    /// theta, theta'' = grade'^2 grade / cos^3 theta, phi = -asin(D / b), phi' = -(D' / b) /
    /// cos phi, phi'' = -(D' / b)^2 (D / b) / cos^3 phi (grade and cant are linear within a
    /// piece, so their second derivatives vanish there).
    #[inline]
    fn kinematics_at(&self, mi: usize, s: f64) -> FrameKinematics {
        let m = &self.stretches[mi];
        let (p, vp) = (&self.h[m.h], &self.v[m.v]);
        let u = s - p.from;
        let ([x, y], cps, sps) = plan::<true>(m, p, vp, &self.nodes, s);
        let w = s - vp.from;
        let z = vp.z0 + vp.g0 * w + 0.5 * vp.dg * w * w;
        // Pitch: sin = grade.
        let g = vp.g0 + vp.dg * w;
        let (sth, cth) = (g, (1.0 - g * g).sqrt());
        let dth = vp.dg / cth;
        let ddth = vp.dg * vp.dg * g / (cth * cth * cth);
        // Roll = -cant angle: sin = -D / b.
        let q = (p.d0 + p.dd * u) / self.cant_base;
        let dq = p.dd / self.cant_base;
        let (sph, cph) = (-q, (1.0 - q * q).sqrt());
        let dph = -dq / cph;
        let ddph = -dq * dq * q / (cph * cph * cph);
        // Heading rates.
        let kappa = p.k0 + p.dk * u;
        let (dps, ddps) = (kappa, p.dk);

        // R = Rz Ry(-theta) Rx(phi).
        let rotation = [
            [
                cps * cth,
                -cps * sth * sph - sps * cph,
                -cps * sth * cph + sps * sph,
            ],
            [
                sps * cth,
                -sps * sth * sph + cps * cph,
                -sps * sth * cph - cps * sph,
            ],
            [sth, cth * sph, cth * cph],
        ];
        let omega = [
            dph + dps * sth,
            dps * sph * cth - dth * cph,
            dps * cph * cth + dth * sph,
        ];
        // d/ds of sin theta = cos theta theta', of cos theta = -sin theta theta', and alike
        // for phi.
        let omega_rate = [
            ddph + ddps * sth + dps * cth * dth,
            ddps * sph * cth + dps * (cph * dph * cth - sph * sth * dth) - ddth * cph
                + dth * sph * dph,
            ddps * cph * cth - dps * (sph * dph * cth + cph * sth * dth)
                + ddth * sph
                + dth * cph * dph,
        ];
        FrameKinematics {
            position: [x, y, z],
            rotation,
            omega,
            omega_rate,
            curvature: kappa,
            cant_angle: q.asin(),
            grade: g,
        }
    }

    /// The centreline point r0(s) (plan x, plan y, elevation z; m) and its unit tangent
    /// dr0/ds = R e_x (heading, then pitch) with a lookup hint: the first column of
    /// [`Route::kinematics_hinted`] without the rates, for chord geometry in step loops.
    #[inline]
    pub fn point_and_tangent_hinted(&self, s: f64, hint: &mut RouteHint) -> ([f64; 3], [f64; 3]) {
        let m = &self.stretches[locate(&self.m_from, s, &mut hint.stretch)];
        let (p, q) = (&self.h[m.h], &self.v[m.v]);
        let ([x, y], c, sn) = plan::<false>(m, p, q, &self.nodes, s);
        let w = s - q.from;
        let g = q.grade(w);
        let cp = (1.0 - g * g).sqrt();
        (
            [x, y, q.z0 + q.g0 * w + 0.5 * q.dg * w * w],
            [c * cp, sn * cp, g],
        )
    }

    /// Integral of |curvature| from the route start to s, rad.
    pub fn abs_curvature_integral(&self, s: f64) -> f64 {
        let (p, u) = self.hp(s);
        p.a0 + abs_linear_integral(p.k0, p.dk, p.uz, u)
    }
    /// Mean |curvature| over [s0, s1] (s1 > s0), 1/m.
    pub fn mean_abs_curvature(&self, s0: f64, s1: f64) -> f64 {
        (self.abs_curvature_integral(s1) - self.abs_curvature_integral(s0)) / (s1 - s0)
    }

    /// [`Route::abs_curvature_integral`] with an index hint.
    #[inline]
    pub fn abs_curvature_integral_hinted(&self, s: f64, hint: &mut u32) -> f64 {
        let p = &self.h[locate(&self.h_from, s, hint)];
        p.a0 + abs_linear_integral(p.k0, p.dk, p.uz, s - p.from)
    }
    /// [`Route::grade`] with an index hint.
    #[inline]
    pub fn grade_hinted(&self, s: f64, hint: &mut u32) -> f64 {
        let p = &self.v[locate(&self.v_from, s, hint)];
        p.g0 + p.dg * (s - p.from)
    }

    /// Project a plan point onto the centreline near chainage `s_guess`: returns (s, y), the
    /// chainage of the foot point and the lateral offset (m, positive to the left).
    pub fn project(&self, point: [f64; 2], s_guess: f64) -> (f64, f64) {
        let mut s = s_guess;
        for _ in 0..20 {
            let c = self.position(s);
            let th = self.heading(s);
            let (t, n) = ([th.cos(), th.sin()], [-th.sin(), th.cos()]);
            let d = [point[0] - c[0], point[1] - c[1]];
            let along = d[0] * t[0] + d[1] * t[1];
            let lateral = d[0] * n[0] + d[1] * n[1];
            // Newton on along(s) = 0: d(along)/ds = -(1 - kappa * lateral).
            let step = along / (1.0 - self.curvature(s) * lateral);
            s += step;
            if step.abs() < 1e-12 {
                break;
            }
        }
        let c = self.position(s);
        let th = self.heading(s);
        let lateral = (point[0] - c[0]) * (-th.sin()) + (point[1] - c[1]) * th.cos();
        (s, lateral)
    }

    /// The lateral offset (m, positive left) of a point on a vehicle body taken as the chord
    /// between its bogie centres on the track: vehicle centre at chainage s, bogie centres at
    /// s +- `bogie_offset`, the point at `along` (m, forward positive) from the chord's midpoint.
    pub fn chord_point_offset(&self, s: f64, bogie_offset: f64, along: f64) -> f64 {
        self.chord_point(s, bogie_offset, along).1
    }

    /// The track coordinates of a point on a vehicle body taken as the chord between its bogie
    /// centres on the track (as [`Route::chord_point_offset`]): (s, y), the chainage of the
    /// point's foot on the centreline (m) and its lateral offset from there (m, positive left).
    /// In a curve s differs from `s + along` (by along (3 b^2 - 2 along^2) / (6 R^2) in a
    /// circle of radius R, b the bogie offset: 3.5 mm toward the centre for a locomotive pivot
    /// in R = 200 m).
    pub fn chord_point(&self, s: f64, bogie_offset: f64, along: f64) -> (f64, f64) {
        let pf = self.position(s + bogie_offset);
        let pr = self.position(s - bogie_offset);
        let mid = [0.5 * (pf[0] + pr[0]), 0.5 * (pf[1] + pr[1])];
        let d = [pf[0] - pr[0], pf[1] - pr[1]];
        let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let p = [mid[0] + along * d[0] / len, mid[1] + along * d[1] / len];
        self.project(p, s + along)
    }
}
