//! Rigid wheel-rail contact geometry of a wheelset on a straight track, from real profiles.
//!
//! # Frames and signs
//! Track frame: x forward, y to the left, z up, origin on the track centreline in the plane of
//! the rail tops. Wheelset pose: lateral shift `y` (m, toward the left rail positive), yaw `psi`
//! (rad, about z, nose to the left positive), roll `phi` (rad, about the yawed x axis, positive
//! raising the left wheel) and the height `z` of the axle centre (m). The orientation is
//! `R = Rz(psi) Rx(phi)`.
//!
//! Profiles keep SIMPACK's profile axes after reading (y lateral, z down, see
//! [`super::profile`]). For both sides the profile's lateral coordinate `s` points away from the
//! track centre (the gauge side / flange is at negative `s`), so one profile serves both sides:
//! - rail: track y = `±(Y_R + s)` (+ left, - right), height `-v(s)` where `v` is the file's z
//!   after the added inclination, measured from the highest point of the head; `Y_R` puts the
//!   gauge point (the point of the gauge side `gauge_depth` below the top) at `gauge / 2`;
//! - wheel: wheelset lateral `±(Y_W + s)` with `Y_W = flange_back_distance / 2 +
//!   flange_back_to_taping_line`; rolling radius `r(s) = r0 + v(s) - v(0)` (taping-line
//!   convention: the nominal radius `r0` is the radius at the profile's `s = 0`).
//!
//! # Method
//! For a pose, the vertical gap between each wheel circle and the rail is
//! `gap(s) = z_P(s) - h_rail(y_P(s))`, where `P(s)` is the point of the wheel circle at wheel
//! coordinate `s` that minimises the gap over the circle angle (for yaw 0 the lowest point of
//! the circle; with yaw the point moves forward or backward: `tan t = ±h' sin psi / (cos phi ±
//! h' cos psi sin phi)`, iterated with the rail slope `h'` at the moved point). The gap is sampled
//! on a uniform grid of `s` ([`SearchSettings::wheel_step`]), every local minimum of the samples
//! is refined with Brent's method and polished by secant steps on `d gap / ds = 0`; the smallest
//! is the contact point. Roll and height follow
//! from the two-wheel constraint: the roll is the root of `gap_left(phi) - gap_right(phi)`
//! (safeguarded Newton with the analytic derivative `d gap / d phi`, bisection fallback), the
//! height is then the value that closes both gaps. A second local minimum whose gap is within
//! [`SearchSettings::two_point_tolerance`] is reported as a second contact point (two-point
//! contact, e.g. tread and flange), with its gap.
//!
//! Contact angle: from the rail slope at the contact point (track frame, positive when the
//! normal force on the wheel points toward the track centre). Curvatures: from the second
//! derivative of the interpolating parametric cubic spline of each profile (see
//! [`curve`]), convex positive; the wheel's rolling-direction curvature is `cos(delta_w) / r`
//! (Meusnier, `delta_w` the profile slope angle in the wheelset frame), the straight rail's is 0.
//!
//! [`ContactTable`] tabulates the solution over `y` (and `psi`) at start-up and interpolates it in
//! the step loop without allocating.

mod curve;
mod search;
mod strips;

pub use curve::{CurveError, LocalShape, ProfileCurve};
pub use strips::{StripAtPose, StripError, StripSettings, WheelStrips};

use super::profile::{Profile, ProfileKind};

/// Track and wheelset dimensions (SI units). All are inputs: none has a default in code (as a
/// TOML table every key is required and unknown keys are refused).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackWheelset {
    /// Track gauge between the gauge points of the two rails (m), e.g. 1.435.
    pub gauge: f64,
    /// Depth of the gauge point below the top of rail (m), e.g. 0.014.
    pub gauge_depth: f64,
    /// Inclination added to the rail profile (rad), positive tilting the head toward the track
    /// centre (0 for a profile that already contains its 1:40).
    pub rail_inclination: f64,
    /// Distance between the flange backs (inner faces) of the two wheels (m), e.g. 1.360.
    pub flange_back_distance: f64,
    /// Lateral distance from the flange back to the wheel profile's s = 0 (the taping line) (m),
    /// 0.070 for S1002.
    pub flange_back_to_taping_line: f64,
    /// Rolling radius at the taping line (m), e.g. 0.46.
    pub nominal_radius: f64,
}

/// Numerical settings of the contact search (not physical data). As TOML every key is required
/// (the data file states its settings); [`Default`] is the recommended setting for code.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchSettings {
    /// Sampling step of the gap along the wheel profile before refinement (m).
    pub wheel_step: f64,
    /// A second local gap minimum within this of the contact counts as a second contact point
    /// (m), kept with its gap; choose it above the largest normal approach plus the gap's change
    /// over one table step, so that points appear and vanish unloaded.
    pub two_point_tolerance: f64,
    /// Depth scale of a merging minimum (m): a second minimum whose depth below the rise that
    /// separates it from the touching point, `d = rise - gap`, is below
    /// `min(merge_depth, rise - gap_touching)` is merging into its neighbour's slope (it
    /// vanishes when `d` reaches 0); its gap is raised toward `two_point_tolerance` by the
    /// factor `1 - d / min(..)`, so that it unloads continuously before it vanishes. About the
    /// normal approach: a rise lower than the approach is inside one elastic patch.
    pub merge_depth: f64,
    /// Depth at which each point's gap-function width is measured (m), for
    /// [`ContactPoint::width_curvature`]: about the normal approach of the loaded wheel.
    pub width_depth: f64,
}

impl Default for SearchSettings {
    /// 0.2 mm sampling (the convergence study finds results unchanged to 1e-15 for 0.8 ... 0.1 mm
    /// against 0.025 mm; gap minima on these profiles are several mm apart), 0.1 mm two-point
    /// tolerance (about the Hertz approach of a heavy-haul wheel load; the wheelset model's data
    /// use 0.5 mm), 0.05 mm merge depth.
    fn default() -> Self {
        Self {
            wheel_step: 2.0e-4,
            two_point_tolerance: 1.0e-4,
            merge_depth: 5.0e-5,
            width_depth: 1.0e-4,
        }
    }
}

/// Errors of the geometry set-up and search.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    #[error("{file}: {message}")]
    Profile { file: String, message: String },
    #[error("parameter {name} = {value}: {message}")]
    Parameter {
        name: &'static str,
        value: f64,
        message: &'static str,
    },
    #[error("no contact found for the {side} wheel at y = {y} m, yaw = {yaw} rad (the wheel is beside the rail)")]
    NoContact {
        side: &'static str,
        y: f64,
        yaw: f64,
    },
    #[error(
        "roll iteration did not converge at y = {y} m, yaw = {yaw} rad (residual {residual} m)"
    )]
    NoConvergence { y: f64, yaw: f64, residual: f64 },
}

/// Left or right wheel / rail.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    /// +1 for left, -1 for right: track y = sigma * (lateral offset from the centre).
    pub fn sigma(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// One contact point of one wheel. SI units; positions in the track frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactPoint {
    /// Vertical gap at the rigid-contact pose (m): 0 for the touching point, > 0 (up to the
    /// two-point tolerance) for a second point; a second point merging into its neighbour's
    /// slope has it raised (see [`SearchSettings::merge_depth`]).
    pub gap: f64,
    /// Longitudinal position relative to the wheelset centre (m); nonzero with yaw.
    pub x: f64,
    /// Lateral position of the contact point on the rail, track frame (m).
    pub y: f64,
    /// Height of the contact point (m), track frame.
    pub z: f64,
    /// Rail profile coordinate of the contact point (m, outward from the rail origin).
    pub s_rail: f64,
    /// Wheel profile coordinate of the contact point (m, outward from the taping line).
    pub s_wheel: f64,
    /// Contact angle (rad), track frame, positive when the normal on the wheel points toward the
    /// track centre.
    pub contact_angle: f64,
    /// Rolling radius at the contact point (m).
    pub rolling_radius: f64,
    /// Curvature of the wheel profile at the contact point, lateral (in the profile plane), 1/m,
    /// convex positive.
    pub wheel_lateral_curvature: f64,
    /// Normal curvature of the wheel in the rolling direction, `cos(delta_w) / r`, 1/m.
    pub wheel_rolling_curvature: f64,
    /// Curvature of the rail profile at the contact point, 1/m, convex positive.
    pub rail_lateral_curvature: f64,
    /// Curvature of the rail in the rolling direction, 1/m (0 on straight track).
    pub rail_rolling_curvature: f64,
    /// Relative lateral curvature of the parabola as wide as the gap function around the point
    /// (1/m, > 0): `B_w = h cos^2(delta) / w^2` with `w` the mean of the lateral distances (along
    /// the wheel profile, each side) at which the vertical gap has risen by `h / cos(delta)`
    /// (the normal separation `h` = [`SearchSettings::width_depth`]); a side whose gap stops
    /// rising first (a ridge toward a neighbouring minimum) is left out, unless both do (then
    /// the longer distance to a ridge). Where the profiles are conformal (the local relative
    /// curvature is zero or negative, as at the S1002 flange root on the UIC60 gauge corner)
    /// it gives the contact ellipse its width; on a Hertzian point it is close to the local
    /// relative curvature.
    pub width_curvature: f64,
    /// The point in the wheelset's terms at this rigid pose (for the creep forces, tabulated so
    /// that the step loop needs no trigonometry): position along the axle (m, left +), ...
    pub axle_lateral_position: f64,
    /// ... circle angle of the point ahead of the wheel's lowest point (rad, the lead), ...
    pub lead_angle: f64,
    /// ... and contact angle from the axle in the point's meridian plane (rad); see
    /// `creep::ContactPointKinematics::from_geometry`.
    pub axle_contact_angle: f64,
    /// Normal-contact shape at this point, filled by the owner of the table
    /// ([`ContactTable::set_normal_shapes`], e.g. Hertz's `[a, b, approach]` at unit load and
    /// the Hertz constant); zero from the geometry itself.
    pub normal_shape: [f64; 4],
}

/// Contact points of one wheel: `count` (1 or 2) valid entries of `points`, ordered by the wheel
/// profile coordinate from the field side (tread) to the flange.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelContact {
    pub count: usize,
    pub points: [ContactPoint; 2],
}

impl WheelContact {
    /// The valid points.
    pub fn points(&self) -> &[ContactPoint] {
        &self.points[..self.count]
    }
    /// The touching point (smallest gap).
    pub fn primary(&self) -> &ContactPoint {
        let p = self.points();
        if p.len() == 2 && p[1].gap < p[0].gap {
            &p[1]
        } else {
            &p[0]
        }
    }
    /// The point with the larger contact angle (the one the contact-table columns report).
    pub fn main(&self) -> &ContactPoint {
        let p = self.points();
        if p.len() == 2 && p[1].contact_angle > p[0].contact_angle {
            &p[1]
        } else {
            &p[0]
        }
    }
}

/// A wheelset's height and roll change from a rigid contact pose
/// ([`WheelsetContact::pose_change`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseChange {
    /// The roll axis (the yawed x axis), track frame.
    axis: [f64; 3],
    /// sin of the roll change.
    sin: f64,
    /// 1 - cos of the roll change.
    one_minus_cos: f64,
    /// Height change (m).
    dz: f64,
}

/// The rigid contact geometry of the wheelset at one lateral shift and yaw.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetContact {
    /// Lateral shift (m), toward the left rail positive.
    pub y: f64,
    /// Yaw (rad).
    pub yaw: f64,
    /// Roll (rad), positive raising the left wheel.
    pub roll: f64,
    /// Height of the axle centre above the plane of the rail tops (m).
    pub z: f64,
    pub left: WheelContact,
    pub right: WheelContact,
}

impl WheelsetContact {
    pub fn wheel(&self, side: Side) -> &WheelContact {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }
    /// Normal approach (m, positive into contact) of `point` of the `side` wheel when the
    /// wheelset sits at height `z` (m, axle centre, same datum as [`Self::z`]) and roll `roll`
    /// (rad) instead of this rigid pose (same `y` and yaw). The rigid pose's separation along
    /// the contact normal is the vertical gap projected on it, `gap cos(delta)`; the pose change
    /// moves the wheel's material point by `dP = (z - self.z) e_z + (Rot(u, roll - self.roll) -
    /// I) rho` (`u = (cos psi, sin psi, 0)` the roll axis, `rho` the point's offset from the
    /// wheelset centre), so the approach is `-(gap cos(delta) + dP . n)` with the rail normal
    /// `n = (0, -sigma sin(delta), cos(delta))`. A vertical shift `dz` gives `-dz cos(delta)`, a
    /// small roll `d phi` gives `-d phi (rho_y cos(delta) + sigma rho_z sin(delta))` (the
    /// lever of the normal line about the centre). First order in the pose change for the
    /// surface shape: the neglected curvature term is about `kappa d^2` for a displacement `d`
    /// (1 um for d = 0.1 mm on a flange's 100 1/m).
    pub fn normal_approach(&self, side: Side, point: &ContactPoint, z: f64, roll: f64) -> f64 {
        self.approach_after(side, point, &self.pose_change(z, roll))
    }

    /// The change from this rigid pose to height `z` and roll `roll`, for
    /// [`Self::approach_after`] (the trigonometry of the pose once for all points).
    pub fn pose_change(&self, z: f64, roll: f64) -> PoseChange {
        pose_change(self.yaw, self.roll, self.z, z, roll)
    }

    /// [`Self::normal_approach`] with the pose change computed once.
    pub fn approach_after(&self, side: Side, point: &ContactPoint, change: &PoseChange) -> f64 {
        let rho = [point.x, point.y - self.y, point.z - self.z];
        approach_after(side, point.contact_angle, point.gap, rho, change)
    }

    /// Rolling-radius difference left minus right of the touching ([`WheelContact::primary`])
    /// points (m).
    pub fn rolling_radius_difference(&self) -> f64 {
        self.left.primary().rolling_radius - self.right.primary().rolling_radius
    }
}

/// Pose of the wheelset during the search (height fixed at 0).
#[derive(Debug, Clone, Copy)]
struct Pose {
    y: f64,
    axle: [f64; 3],
    u: [f64; 3],
    w: [f64; 3],
}

impl Pose {
    fn new(y: f64, yaw: f64, roll: f64) -> Self {
        let (sp, cp) = yaw.sin_cos();
        let (sf, cf) = roll.sin_cos();
        Pose {
            y,
            axle: [-sp * cf, cp * cf, sf],
            u: [cp, sp, 0.0],
            w: [sp * sf, -cp * sf, cf],
        }
    }
}

/// The wheel circle at one wheel coordinate in a pose: centre on the axle and radius (m).
struct WheelCircle<'a> {
    pose: &'a Pose,
    centre: [f64; 3],
    radius: f64,
}

impl WheelCircle<'_> {
    /// The circle's point at circle angle `t` (rad; 0 straight below the axle), track frame.
    fn point(&self, t: f64) -> [f64; 3] {
        let (st, ct) = t.sin_cos();
        let (u, w) = (&self.pose.u, &self.pose.w);
        [
            self.centre[0] + self.radius * (st * u[0] - ct * w[0]),
            self.centre[1] + self.radius * (st * u[1] - ct * w[1]),
            self.centre[2] + self.radius * (st * u[2] - ct * w[2]),
        ]
    }
}

/// The gap evaluated at one wheel coordinate.
#[derive(Debug, Clone, Copy)]
struct GapPoint {
    gap: f64,
    s_wheel: f64,
    s_rail: f64,
    /// contact point in the track frame with the axle centre at height 0
    p: [f64; 3],
    wheel: LocalShape,
    rail: LocalShape,
    radius: f64,
    /// circle angle of the point from the lowest point (rad), nonzero with yaw
    angle: f64,
}

const MAX_MINIMA: usize = 8;

/// A sampled gap minimum more than this above the lowest sample cannot hold the smallest gap:
/// sampling at step h misses a minimum by at most kappa h^2 / 8, 6e-7 m for kappa = 130 1/m
/// (rail corner plus flange) and h = 0.2 mm; 1e-5 m leaves a wide margin up to h = 0.8 mm. (The
/// samples' circle angle is only approximate, two iterations; where that overstates a minimum
/// by more, `solve` notices a point below the rail and solves again with the wide margin.)
const SEARCH_MARGIN: f64 = 1e-5;

/// Half-range of the circle angle searched where the circle-angle iteration fails (rad): a
/// flange contact at 40 mrad of yaw leads the axle by about 0.1 rad.
const CIRCLE_T_MAX: f64 = 0.3;

/// The rail's shape as a function of its profile coordinate, for the gap evaluation: the
/// profile's spline ([`ProfileCurve`]) or a uniform table of it (`strips::RailTable`).
trait RailShape {
    /// Height v (z down), slope and second derivative at `s`; `None` beside the rail.
    fn at(&self, s: f64) -> Option<LocalShape>;
    /// The lateral range `[lo, hi]` (m).
    fn s_range(&self) -> (f64, f64);
}

impl RailShape for ProfileCurve {
    #[inline]
    fn at(&self, s: f64) -> Option<LocalShape> {
        ProfileCurve::at(self, s)
    }
    #[inline]
    fn s_range(&self) -> (f64, f64) {
        ProfileCurve::s_range(self)
    }
}

/// Contact geometry solver: the two profiles placed on the track.
#[derive(Debug, Clone)]
pub struct WheelsetGeometry {
    wheel: ProfileCurve,
    rail: ProfileCurve,
    dims: TrackWheelset,
    settings: SearchSettings,
    /// lateral position of the rail profile origin from the track centre (m)
    rail_origin: f64,
    /// lateral position of the wheel profile's s = 0 from the wheelset centre (m)
    taping_line: f64,
    /// wheel v at s = 0 (so that r(0) = r0)
    wheel_v0: f64,
    /// rail gauge point, profile coordinate (m)
    gauge_point_s: f64,
    /// sampled wheel coordinates and shapes
    samples: Vec<(f64, LocalShape)>,
}

impl WheelsetGeometry {
    /// Places the profiles on the track. `wheel` must be a wheel profile, `rail` a rail profile,
    /// both with the flange / gauge side at negative y after the file's processing steps.
    pub fn new(
        wheel: &Profile,
        rail: &Profile,
        dims: TrackWheelset,
        settings: SearchSettings,
    ) -> Result<Self, GeometryError> {
        check_positive("gauge", dims.gauge)?;
        check_positive("gauge_depth", dims.gauge_depth)?;
        check_positive("flange_back_distance", dims.flange_back_distance)?;
        check_positive("nominal_radius", dims.nominal_radius)?;
        check_finite(
            "flange_back_to_taping_line",
            dims.flange_back_to_taping_line,
        )?;
        check_finite("rail_inclination", dims.rail_inclination)?;
        if dims.rail_inclination.abs() > 0.2 {
            return Err(GeometryError::Parameter {
                name: "rail_inclination",
                value: dims.rail_inclination,
                message: "an inclination above 0.2 rad is not a rail inclination (the unit is rad)",
            });
        }
        check_positive("wheel_step", settings.wheel_step)?;
        check_positive("two_point_tolerance", settings.two_point_tolerance)?;
        check_positive("merge_depth", settings.merge_depth)?;
        check_positive("width_depth", settings.width_depth)?;
        let perr = |p: &Profile, message: String| GeometryError::Profile {
            file: p.source.clone(),
            message,
        };
        if wheel.kind != ProfileKind::Wheel {
            return Err(perr(wheel, "expected a wheel profile (type = 1)".into()));
        }
        if rail.kind != ProfileKind::Rail {
            return Err(perr(rail, "expected a rail profile (type = 0)".into()));
        }
        let wheel_curve =
            ProfileCurve::new(&wheel.points).map_err(|e| perr(wheel, e.to_string()))?;
        // rail: add the inclination (rotation in the (s, height) plane about the profile origin,
        // positive raising the field side), then measure v from the highest point
        let (si, ci) = dims.rail_inclination.sin_cos();
        let inclined: Vec<[f64; 2]> = rail
            .points
            .iter()
            .map(|q| {
                let (s, h) = (q[0], -q[1]);
                [s * ci - h * si, -(s * si + h * ci)]
            })
            .collect();
        let rail_tmp = ProfileCurve::new(&inclined).map_err(|e| perr(rail, e.to_string()))?;
        let t_top = highest_point(&rail_tmp);
        let v_top = rail_tmp.eval_t(t_top)[1];
        let shifted: Vec<[f64; 2]> = inclined.iter().map(|q| [q[0], q[1] - v_top]).collect();
        let rail_curve = ProfileCurve::new(&shifted).map_err(|e| perr(rail, e.to_string()))?;
        let gauge_point_s = gauge_point(&rail_curve, t_top, dims.gauge_depth).ok_or_else(|| {
            perr(
                rail,
                format!(
                    "the gauge side (negative y) of the rail head does not reach {} m below its top",
                    dims.gauge_depth
                ),
            )
        })?;
        let wheel_v0 = wheel_curve
            .at(0.0)
            .ok_or_else(|| {
                perr(
                    wheel,
                    "the wheel profile does not contain y = 0 (the taping line)".into(),
                )
            })?
            .v;
        let (w0, w1) = wheel_curve.s_range();
        let n = ((w1 - w0) / settings.wheel_step).floor() as usize;
        let mut samples = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let s = (w0 + k as f64 * settings.wheel_step).min(w1);
            if let Some(sh) = wheel_curve.at(s) {
                samples.push((s, sh));
            }
        }
        Ok(Self {
            wheel: wheel_curve,
            rail: rail_curve,
            dims,
            settings,
            rail_origin: 0.5 * dims.gauge - gauge_point_s,
            taping_line: 0.5 * dims.flange_back_distance + dims.flange_back_to_taping_line,
            wheel_v0,
            gauge_point_s,
            samples,
        })
    }

    /// Lateral position of the rail profile origin from the track centre (m).
    pub fn rail_origin(&self) -> f64 {
        self.rail_origin
    }
    /// Rail profile coordinate of the gauge point (m).
    pub fn gauge_point(&self) -> f64 {
        self.gauge_point_s
    }
    /// Lateral position of the wheel's taping line from the wheelset centre (m).
    pub fn taping_line(&self) -> f64 {
        self.taping_line
    }
    pub fn dims(&self) -> &TrackWheelset {
        &self.dims
    }
    pub fn settings(&self) -> &SearchSettings {
        &self.settings
    }
    pub fn wheel_curve(&self) -> &ProfileCurve {
        &self.wheel
    }
    pub fn rail_curve(&self) -> &ProfileCurve {
        &self.rail
    }

    /// Diagnostic: the sampled vertical gap `(s_wheel, gap)` of one wheel at a pose with the axle
    /// centre at height `z` (m); wheel points beside the rail are left out. Allocates.
    pub fn gap_function(&self, side: Side, y: f64, yaw: f64, roll: f64, z: f64) -> Vec<(f64, f64)> {
        let pose = Pose::new(y, yaw, roll);
        self.samples
            .iter()
            .filter_map(|&(s, sh)| self.gap_at(side, &pose, s, sh).map(|g| (s, g.gap + z)))
            .collect()
    }

    /// Diagnostic / reference: the vertical gap of one wheel at wheel coordinate `s` (m) at a
    /// pose with the axle centre at height `z` (m), as [`Self::gap_function`] samples it; `None`
    /// beside the rail or off the wheel profile.
    pub fn gap_at_pose(
        &self,
        side: Side,
        y: f64,
        yaw: f64,
        roll: f64,
        z: f64,
        s: f64,
    ) -> Option<f64> {
        let pose = Pose::new(y, yaw, roll);
        self.gap_at_s(side, &pose, s).map(|g| g.gap + z)
    }

    /// Diagnostic / reference: every local minimum of one wheel's vertical gap at an arbitrary
    /// pose (not only a rigid contact pose), refined and polished as [`Self::solve`] refines
    /// its minima (at most 8, the lowest; the samples with the full circle-angle iteration,
    /// which the search spares), as contact points at that pose: `gap` is the
    /// vertical gap there (negative where the wheel interpenetrates the rail), positions,
    /// contact angle, curvatures and the width curvature at that pose; the wheelset-frame
    /// angles and `normal_shape` are left 0. Sorted by gap. Allocates.
    pub fn gap_minima(&self, side: Side, y: f64, yaw: f64, roll: f64, z: f64) -> Vec<ContactPoint> {
        let pose = Pose::new(y, yaw, roll);
        let mut buf = [dummy_gap(); MAX_MINIMA];
        let n = self.minima_sampled(side, &pose, f64::INFINITY, 10, &mut buf);
        buf[..n]
            .iter()
            .map(|g| self.contact_point(side, &pose, g, z))
            .collect()
    }

    /// Vertical gap of one wheel at wheel coordinate `s` (axle centre at height 0).
    fn gap_at(&self, side: Side, pose: &Pose, s: f64, wheel: LocalShape) -> Option<GapPoint> {
        self.gap_at_iter(side, pose, s, wheel, 10)
    }

    /// The circle of the `side` wheel at wheel coordinate `s` in `pose`.
    fn wheel_circle<'a>(
        &self,
        side: Side,
        pose: &'a Pose,
        s: f64,
        wheel: &LocalShape,
    ) -> WheelCircle<'a> {
        let lat = side.sigma() * (self.taping_line + s);
        WheelCircle {
            pose,
            centre: [
                pose.axle[0] * lat,
                pose.y + pose.axle[1] * lat,
                pose.axle[2] * lat,
            ],
            radius: self.dims.nominal_radius + wheel.v - self.wheel_v0,
        }
    }

    /// The gap point of `circle` at angle `t` over the rail found there (`rail` at `s_rail`).
    #[allow(clippy::too_many_arguments)]
    fn circle_gap_point(
        circle: &WheelCircle,
        s: f64,
        wheel: LocalShape,
        t: f64,
        p: [f64; 3],
        s_rail: f64,
        rail: LocalShape,
    ) -> GapPoint {
        GapPoint {
            gap: p[2] + rail.v,
            s_wheel: s,
            s_rail,
            p,
            wheel,
            rail,
            radius: circle.radius,
            angle: t,
        }
    }

    /// [`Self::gap_at`] with at most `iterations` steps of the yawed circle-angle iteration (on
    /// the rail head each gains a factor < 0.05, and the gap is stationary in the angle, so 2
    /// steps give the gap to ~1e-7 m for sampling). On the gauge corner at large yaw the
    /// iteration does not contract (S1002 / UIC60 at 35 mrad, y = 6 mm: at a flange circle it
    /// settled on t = 0.007, where the circle's lowest point over the rail is at t ~ 0.1, about
    /// 24 mm ahead of the axle, and reported 13 mm of gap for a point 0.37 mm below the rail),
    /// or its start at t = 0 lies beside the rail though the led circle reaches it: then the
    /// circle is searched ([`Self::circle_minimum`]).
    fn gap_at_iter(
        &self,
        side: Side,
        pose: &Pose,
        s: f64,
        wheel: LocalShape,
        iterations: usize,
    ) -> Option<GapPoint> {
        self.gap_at_iter_on(&self.rail, side, pose, s, wheel, iterations)
    }

    /// [`Self::gap_at_iter`] over the rail shape `rail` (the profile's spline, or a table of it).
    fn gap_at_iter_on<R: RailShape>(
        &self,
        rail_shape: &R,
        side: Side,
        pose: &Pose,
        s: f64,
        wheel: LocalShape,
        iterations: usize,
    ) -> Option<GapPoint> {
        let sigma = side.sigma();
        let circle = self.wheel_circle(side, pose, s, &wheel);
        let radius = circle.radius;
        let point = |t: f64| circle.point(t);
        let mut t = 0.0;
        let mut p = point(t);
        let mut s_rail = sigma * p[1] - self.rail_origin;
        let Some(mut rail) = rail_shape.at(s_rail) else {
            // the circle's lowest point beside the rail: a yawed flange whose contact leads
            // the axle may still reach it, if the rail lies within the circle's lateral reach
            // over the searched angles (most such samples, the field side of the tread, do not)
            let (lo, hi) = rail_shape.s_range();
            let miss = (lo - s_rail).max(s_rail - hi);
            let reach = radius * (CIRCLE_T_MAX.sin() * pose.u[1].abs() + pose.w[1].abs());
            return if pose.u[1] != 0.0 && miss < reach {
                self.circle_minimum(rail_shape, side, &circle, s, wheel)
            } else {
                None
            };
        };
        if pose.u[1] != 0.0 {
            // fixed point t = f(t), contracting by ~ r sin(psi) * rail curvature: < 0.05 on the
            // rail head, but not on the gauge corner at large yaw (0.48 m x 0.035 x 77 1/m times
            // the slope's factor), where it wanders off; then the circle is searched instead
            let mut last_step = f64::INFINITY;
            for _ in 0..iterations {
                let hp = -rail.dv; // height slope along s_rail
                let t_new = (sigma * hp * pose.u[1]).atan2(pose.w[2] - sigma * hp * pose.w[1]);
                let step = (t_new - t).abs();
                let done = step < 1e-13;
                if step > 1e-9 && step > 0.3 * last_step {
                    return self.circle_minimum(rail_shape, side, &circle, s, wheel);
                }
                last_step = step;
                t = t_new;
                p = point(t);
                s_rail = sigma * p[1] - self.rail_origin;
                let Some(r) = rail_shape.at(s_rail) else {
                    return self.circle_minimum(rail_shape, side, &circle, s, wheel);
                };
                rail = r;
                if done {
                    break;
                }
            }
        }
        Some(Self::circle_gap_point(
            &circle, s, wheel, t, p, s_rail, rail,
        ))
    }

    /// The lowest point of the wheel circle at `s` over the rail where the circle-angle
    /// iteration does not contract or leaves the rail: the smallest gap over a scan of the
    /// circle angle within +-0.3 rad (a flange contact at 40 mrad leads by about 0.1 rad),
    /// refined by Brent's method around the best sample.
    fn circle_minimum<R: RailShape>(
        &self,
        rail_shape: &R,
        side: Side,
        circle: &WheelCircle,
        s: f64,
        wheel: LocalShape,
    ) -> Option<GapPoint> {
        const FAR: f64 = 1.0e3;
        const T_MAX: f64 = CIRCLE_T_MAX;
        const SCAN: usize = 12;
        let sigma = side.sigma();
        let pose = circle.pose;
        let radius = circle.radius;
        let point = |t: f64| circle.point(t);
        let gap = |t: f64| {
            let p = point(t);
            rail_shape
                .at(sigma * p[1] - self.rail_origin)
                .map_or(FAR, |r| p[2] + r.v)
        };
        let h = 2.0 * T_MAX / SCAN as f64;
        let (mut best, mut tb) = (FAR, 0.0);
        for k in 0..=SCAN {
            let t = -T_MAX + h * k as f64;
            let g = gap(t);
            if g < best {
                (best, tb) = (g, t);
            }
        }
        if best >= FAR {
            return None;
        }
        // Newton on d gap / dt = 0 from the best sample (the gap is smooth in t there: a few
        // steps), Brent's method within the sample's neighbours if that fails
        let newton = || -> Option<f64> {
            let mut t = tb;
            for _ in 0..8 {
                let (st, ct) = t.sin_cos();
                let p = point(t);
                let r = rail_shape.at(sigma * p[1] - self.rail_origin)?;
                let d1 = [0, 1, 2].map(|i| radius * (ct * pose.u[i] + st * pose.w[i]));
                let d2 = [0, 1, 2].map(|i| radius * (-st * pose.u[i] + ct * pose.w[i]));
                let g1 = d1[2] + r.dv * sigma * d1[1];
                let g2 = d2[2] + r.ddv * d1[1] * d1[1] + r.dv * sigma * d2[1];
                // not a minimum there (or NaN): leave it to Brent
                if g2.is_nan() || g2 <= 0.0 {
                    return None;
                }
                let step = g1 / g2;
                t -= step;
                if (t - tb).abs() > h {
                    return None;
                }
                if step.abs() < 1e-13 {
                    return Some(t);
                }
            }
            None
        };
        let t =
            newton().unwrap_or_else(|| search::brent_minimize(gap, tb - h, tb + h, 1e-12, 100).0);
        let t = if gap(t) <= best { t } else { tb };
        let p = point(t);
        let s_rail = sigma * p[1] - self.rail_origin;
        let rail = rail_shape.at(s_rail)?;
        Some(Self::circle_gap_point(circle, s, wheel, t, p, s_rail, rail))
    }

    fn gap_at_s(&self, side: Side, pose: &Pose, s: f64) -> Option<GapPoint> {
        let wheel = self.wheel.at(s)?;
        self.gap_at(side, pose, s, wheel)
    }

    /// Local minima of the gap of one wheel whose sampled gap is within `margin` (m) of the
    /// smallest sample, refined, sorted by gap; returns the count.
    fn minima(
        &self,
        side: Side,
        pose: &Pose,
        margin: f64,
        out: &mut [GapPoint; MAX_MINIMA],
    ) -> usize {
        self.minima_sampled(side, pose, margin, 2, out)
    }

    /// [`Self::minima`] with `iterations` steps of the circle-angle iteration in the sampling
    /// pass (2 in the search: cheap, but on a steep flank at large yaw the samples' gap is
    /// overstated and a shallow minimum there can be missed; [`Self::gap_minima`] takes 10).
    fn minima_sampled(
        &self,
        side: Side,
        pose: &Pose,
        margin: f64,
        iterations: usize,
        out: &mut [GapPoint; MAX_MINIMA],
    ) -> usize {
        const FAR: f64 = 1.0e3;
        const MAX_CANDIDATES: usize = 64;
        let n = self.samples.len();
        let gap = |k: usize| -> f64 {
            let (s, sh) = self.samples[k];
            self.gap_at_iter(side, pose, s, sh, iterations)
                .map_or(FAR, |g| g.gap)
        };
        // pass 1: sampled local minima (the lowest MAX_CANDIDATES of them)
        let mut cand = [(0usize, FAR); MAX_CANDIDATES];
        let mut nc = 0;
        let mut prev = FAR;
        let mut cur = gap(0);
        for k in 0..n {
            let next = if k + 1 < n { gap(k + 1) } else { FAR };
            if cur < FAR && cur <= prev && cur < next {
                if nc < MAX_CANDIDATES {
                    cand[nc] = (k, cur);
                    nc += 1;
                } else if let Some(worst) = (0..nc).max_by(|&a, &b| cand[a].1.total_cmp(&cand[b].1))
                {
                    if cur < cand[worst].1 {
                        cand[worst] = (k, cur);
                    }
                }
            }
            prev = cur;
            cur = next;
        }
        let lowest = cand[..nc].iter().fold(FAR, |m, c| m.min(c.1));
        // pass 2: refine those that can be within `margin` of the minimum
        let mut count = 0;
        for &(k, g_k) in &cand[..nc] {
            if g_k > lowest + margin {
                continue;
            }
            let a = self.samples[k.saturating_sub(1)].0;
            let b = self.samples[(k + 1).min(n - 1)].0;
            let (s_min, _) = search::brent_minimize(
                |s| self.gap_at_s(side, pose, s).map_or(FAR, |g| g.gap),
                a,
                b,
                1e-10,
                100,
            );
            let sampled = self.gap_at(side, pose, self.samples[k].0, self.samples[k].1);
            let refined = self
                .gap_at_s(side, pose, s_min)
                .map(|g| self.polish(side, pose, g, a, b));
            let best = match (refined, sampled) {
                (Some(r), Some(sm)) => Some(if r.gap <= sm.gap { r } else { sm }),
                (r, sm) => r.or(sm),
            };
            if let Some(g) = best {
                insert_sorted(out, &mut count, g);
            }
        }
        count
    }

    /// d(gap)/ds along the wheel profile at a gap point (the circle angle is optimal, so its
    /// variation does not enter): `dP/ds = sigma a + r'(s) (sin t u - cos t w)`.
    fn gap_slope(&self, side: Side, pose: &Pose, g: &GapPoint) -> f64 {
        let sigma = side.sigma();
        let (st, ct) = g.angle.sin_cos();
        let dr = g.wheel.dv;
        let dpy = sigma * pose.axle[1] + dr * (st * pose.u[1] - ct * pose.w[1]);
        let dpz = sigma * pose.axle[2] + dr * (st * pose.u[2] - ct * pose.w[2]);
        dpz + g.rail.dv * sigma * dpy
    }

    /// Polishes a minimum found by Brent's method (located only to ~sqrt(eps r0 / kappa) by the
    /// gap values) with secant steps on d(gap)/ds = 0, kept inside `[a, b]`.
    fn polish(&self, side: Side, pose: &Pose, g: GapPoint, a: f64, b: f64) -> GapPoint {
        let mut best = g;
        let mut d_best = self.gap_slope(side, pose, &g);
        let mut s_prev = g.s_wheel + if g.s_wheel + 1e-7 < b { 1e-7 } else { -1e-7 };
        let Some(gp) = self.gap_at_s(side, pose, s_prev) else {
            return g;
        };
        let mut d_prev = self.gap_slope(side, pose, &gp);
        let (mut s_cur, mut d_cur) = (g.s_wheel, d_best);
        for _ in 0..8 {
            if d_cur == d_prev {
                break;
            }
            let s_new = s_cur - d_cur * (s_cur - s_prev) / (d_cur - d_prev);
            if !(s_new >= a && s_new <= b) {
                break;
            }
            let Some(gn) = self.gap_at_s(side, pose, s_new) else {
                break;
            };
            let d_new = self.gap_slope(side, pose, &gn);
            if d_new.abs() < d_best.abs() {
                best = gn;
                d_best = d_new;
            }
            if (s_new - s_cur).abs() < 1e-15 {
                break;
            }
            s_prev = s_cur;
            d_prev = d_cur;
            s_cur = s_new;
            d_cur = d_new;
        }
        // keep the polished point only if it is (to rounding) no higher
        if best.gap <= g.gap + 1e-15 {
            best
        } else {
            g
        }
    }

    /// Smallest gap of one wheel and d(gap)/d(roll) there.
    fn min_gap(&self, side: Side, pose: &Pose, margin: f64) -> Option<(f64, f64, GapPoint)> {
        let mut buf = [dummy_gap(); MAX_MINIMA];
        let n = self.minima(side, pose, margin, &mut buf);
        if n == 0 {
            return None;
        }
        let g = buf[0];
        // d gap / d roll at fixed wheel point: dP/dphi = u x (P - centre), height fixed
        let d = [g.p[0], g.p[1] - pose.y, g.p[2]];
        let dpy = -pose.u[0] * d[2];
        let dpz = pose.u[0] * d[1] - pose.u[1] * d[0];
        let hp = -g.rail.dv;
        let dgap = dpz - side.sigma() * hp * dpy;
        Some((g.gap, dgap, g))
    }

    /// Solves the two-wheel contact at lateral shift `y` (m) and yaw `yaw` (rad); `roll_guess`
    /// (rad) starts the roll iteration (the neighbouring solution when tabulating).
    pub fn solve(
        &self,
        y: f64,
        yaw: f64,
        roll_guess: f64,
    ) -> Result<WheelsetContact, GeometryError> {
        let c = self.solve_with_margin(y, yaw, roll_guess, SEARCH_MARGIN)?;
        // The roll iteration compares each wheel's smallest gap among the sampled minima within
        // SEARCH_MARGIN of the lowest sample; where the samples' approximate circle angle
        // overstates a minimum by more (a steep flank at large yaw: S1002 / UIC60 at 25-40
        // mrad near 6.05 mm, by over 0.15 mm), the roll is solved against the wrong point and
        // the assembled pose, which refines every minimum within the two-point tolerance, has
        // a point below the rail. Then solve again refining those too (slower, so only there).
        let below = [Side::Left, Side::Right]
            .into_iter()
            .any(|side| c.wheel(side).points().iter().any(|p| p.gap < -1e-9));
        if below {
            let wide = self.settings.two_point_tolerance + SEARCH_MARGIN;
            return self.solve_with_margin(y, yaw, c.roll, wide);
        }
        Ok(c)
    }

    /// [`Self::solve`] with the roll iteration refining the sampled minima within `margin` (m)
    /// of the lowest sample.
    fn solve_with_margin(
        &self,
        y: f64,
        yaw: f64,
        roll_guess: f64,
        margin: f64,
    ) -> Result<WheelsetContact, GeometryError> {
        let eval = |roll: f64| -> Result<(f64, f64, f64), GeometryError> {
            let pose = Pose::new(y, yaw, roll);
            let (gl, dl, _) =
                self.min_gap(Side::Left, &pose, margin)
                    .ok_or(GeometryError::NoContact {
                        side: "left",
                        y,
                        yaw,
                    })?;
            let (gr, dr, _) =
                self.min_gap(Side::Right, &pose, margin)
                    .ok_or(GeometryError::NoContact {
                        side: "right",
                        y,
                        yaw,
                    })?;
            Ok((gl - gr, dl - dr, gl))
        };
        const TOL: f64 = 1e-12; // m, residual of the two gaps
        let mut roll = roll_guess;
        let (mut f, mut df, _) = eval(roll)?;
        let mut lo: Option<(f64, f64)> = None; // (roll, f) with f < 0
        let mut hi: Option<(f64, f64)> = None; // f > 0
        let mut converged = f.abs() < TOL;
        for _ in 0..100 {
            if converged {
                break;
            }
            if f < 0.0 {
                lo = Some((roll, f));
            } else {
                hi = Some((roll, f));
            }
            let mut next = if df.abs() > 1e-6 {
                roll - f / df
            } else {
                roll - f / 1.5
            };
            match (lo, hi) {
                (Some((a, fa)), Some((b, fb))) => {
                    let (l, h) = if a < b { (a, b) } else { (b, a) };
                    if !(next > l && next < h) {
                        // secant inside the bracket, else bisection
                        let sec = a - fa * (b - a) / (fb - fa);
                        next = if sec > l && sec < h && (sec - l).min(h - sec) > 0.05 * (h - l) {
                            sec
                        } else {
                            0.5 * (l + h)
                        };
                    }
                    if (h - l) < 1e-15 {
                        converged = true;
                    }
                }
                _ => {
                    let step = (next - roll).clamp(-0.01, 0.01);
                    next = roll + step;
                }
            }
            roll = next;
            let r = eval(roll)?;
            f = r.0;
            df = r.1;
            if f.abs() < TOL {
                converged = true;
            }
        }
        if !converged && f.abs() > 1e-9 {
            return Err(GeometryError::NoConvergence {
                y,
                yaw,
                residual: f,
            });
        }
        Ok(self.assemble(y, yaw, roll))
    }

    fn assemble(&self, y: f64, yaw: f64, roll: f64) -> WheelsetContact {
        let pose = Pose::new(y, yaw, roll);
        let mut out = WheelsetContact {
            y,
            yaw,
            roll,
            ..Default::default()
        };
        let mut bufs = [[dummy_gap(); MAX_MINIMA]; 2];
        let margin = self.settings.two_point_tolerance + SEARCH_MARGIN;
        let nl = self.minima(Side::Left, &pose, margin, &mut bufs[0]);
        let nr = self.minima(Side::Right, &pose, margin, &mut bufs[1]);
        let gl = bufs[0][0].gap;
        let gr = bufs[1][0].gap;
        let height = -0.5 * (gl + gr);
        out.z = height;
        for (side, buf, n) in [(Side::Left, &bufs[0], nl), (Side::Right, &bufs[1], nr)] {
            let g0 = buf[0].gap;
            // points within the two-point tolerance that are separated from the contact by a
            // rise of the gap (not one wide conformal minimum)
            let mut chosen = [buf[0]; 2];
            // the gap each point reports (raised for a merging second point)
            let mut raised = [buf[0].gap; 2];
            let mut count = 1;
            for cand in buf.iter().take(n).skip(1) {
                if cand.gap - g0 > self.settings.two_point_tolerance {
                    break;
                }
                if (cand.s_wheel - buf[0].s_wheel).abs() < 1e-6 {
                    continue;
                }
                let bump = self.max_gap_between(side, &pose, buf[0].s_wheel, cand.s_wheel);
                let depth = bump - cand.gap;
                if depth > 0.01 * self.settings.two_point_tolerance {
                    // a shallow minimum is merging: raise its gap toward the tolerance
                    let tol = self.settings.two_point_tolerance;
                    let scale = self.settings.merge_depth.min(bump - g0);
                    let f = (depth / scale).clamp(0.0, 1.0);
                    let rel = cand.gap - g0;
                    chosen[1] = *cand;
                    raised[1] = g0 + rel + (tol - rel).max(0.0) * (1.0 - f);
                    count = 2;
                    break;
                }
            }
            if count == 2 && chosen[1].s_wheel > chosen[0].s_wheel {
                chosen.swap(0, 1);
                raised.swap(0, 1);
            }
            let wside = super::creep::WheelSide::from(side);
            let attitude = super::creep::WheelsetMotion {
                yaw,
                roll,
                ..Default::default()
            };
            let mut wheel = WheelContact {
                count,
                points: [
                    self.contact_point(side, &pose, &chosen[0], height),
                    if count == 2 {
                        self.contact_point(side, &pose, &chosen[1], height)
                    } else {
                        ContactPoint::default()
                    },
                ],
            };
            for (p, g) in wheel.points.iter_mut().zip(raised).take(count) {
                p.gap = g + height;
                let offset = [p.x, p.y - y, p.z - height];
                (p.axle_lateral_position, p.lead_angle, p.axle_contact_angle) =
                    super::creep::wheel_point_angles(wside, &attitude, offset, p.contact_angle);
            }
            match side {
                Side::Left => out.left = wheel,
                Side::Right => out.right = wheel,
            }
        }
        out
    }

    fn max_gap_between(&self, side: Side, pose: &Pose, a: f64, b: f64) -> f64 {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        let n = ((hi - lo) / self.settings.wheel_step).ceil().max(2.0) as usize;
        let mut max = f64::NEG_INFINITY;
        for k in 0..=n {
            let s = lo + (hi - lo) * k as f64 / n as f64;
            let g = self
                .gap_at_s(side, pose, s)
                .map_or(f64::INFINITY, |g| g.gap);
            max = max.max(g);
        }
        max
    }

    /// [`ContactPoint::width_curvature`] of a gap minimum `g`.
    fn width_curvature(&self, side: Side, pose: &Pose, g: &GapPoint) -> f64 {
        let step = 0.5 * self.settings.wheel_step;
        let (_, cd) = (-g.rail.dv).atan().sin_cos();
        let depth = self.settings.width_depth / cd;
        // 25 mm each side at most (wider than any contact patch)
        let max_steps = (0.025 / step).ceil() as usize;
        // per side: (half-width, whether the depth was reached)
        let mut sides = [(0.0, false); 2];
        for (k, dir) in [-1.0, 1.0].into_iter().enumerate() {
            let (mut prev_d, mut prev_g) = (0.0, 0.0);
            let mut side_width = (max_steps as f64 * step, true);
            for i in 1..=max_steps {
                let d = i as f64 * step;
                let Some(gp) = self.gap_at_s(side, pose, g.s_wheel + dir * d) else {
                    side_width = (prev_d, false);
                    break;
                };
                let rise = gp.gap - g.gap;
                if rise >= depth {
                    side_width = (prev_d + (depth - prev_g) / (rise - prev_g) * step, true);
                    break;
                }
                if rise < prev_g {
                    // a ridge toward another minimum (which carries that side) or the end
                    side_width = (prev_d, false);
                    break;
                }
                (prev_d, prev_g) = (d, rise);
            }
            sides[k] = (side_width.0.max(step), side_width.1);
        }
        // the sides that reach the depth; a side cut short by a ridge would make a minimum
        // about to merge look arbitrarily narrow
        let w = match (sides[0], sides[1]) {
            ((a, true), (b, true)) => 0.5 * (a + b),
            ((a, true), (_, false)) => a,
            ((_, false), (b, true)) => b,
            ((a, false), (b, false)) => a.max(b),
        };
        self.settings.width_depth * cd * cd / (w * w)
    }

    fn contact_point(&self, side: Side, pose: &Pose, g: &GapPoint, height: f64) -> ContactPoint {
        let w = g.wheel;
        let r = g.rail;
        let wheel_slope_norm = (1.0 + w.dv * w.dv).sqrt();
        ContactPoint {
            width_curvature: self.width_curvature(side, pose, g),
            gap: g.gap + height,
            x: g.p[0],
            y: g.p[1],
            z: g.p[2] + height,
            s_rail: g.s_rail,
            s_wheel: g.s_wheel,
            contact_angle: (-r.dv).atan(),
            rolling_radius: g.radius,
            wheel_lateral_curvature: -ProfileCurve::curvature(&w),
            wheel_rolling_curvature: 1.0 / (g.radius * wheel_slope_norm),
            rail_lateral_curvature: ProfileCurve::curvature(&r),
            rail_rolling_curvature: 0.0,
            // filled by `assemble` (needs the height) and by the table's owner
            ..ContactPoint::default()
        }
    }
}

fn dummy_gap() -> GapPoint {
    let z = LocalShape {
        v: 0.0,
        dv: 0.0,
        ddv: 0.0,
    };
    GapPoint {
        gap: f64::INFINITY,
        s_wheel: 0.0,
        s_rail: 0.0,
        p: [0.0; 3],
        wheel: z,
        rail: z,
        radius: 0.0,
        angle: 0.0,
    }
}

fn insert_sorted(out: &mut [GapPoint; MAX_MINIMA], count: &mut usize, g: GapPoint) {
    let mut i = *count;
    if i == MAX_MINIMA {
        if g.gap >= out[MAX_MINIMA - 1].gap {
            return;
        }
        i = MAX_MINIMA - 1;
    } else {
        *count += 1;
    }
    out[i] = g;
    while i > 0 && out[i].gap < out[i - 1].gap {
        out.swap(i, i - 1);
        i -= 1;
    }
}

fn check_positive(name: &'static str, value: f64) -> Result<(), GeometryError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(GeometryError::Parameter {
            name,
            value,
            message: "must be positive and finite",
        })
    }
}

fn check_finite(name: &'static str, value: f64) -> Result<(), GeometryError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(GeometryError::Parameter {
            name,
            value,
            message: "must be finite",
        })
    }
}

/// Parameter t of the highest point of a rail curve (smallest v, z down).
fn highest_point(c: &ProfileCurve) -> f64 {
    let n = 4000;
    let te = c.t_end();
    let mut best = (0.0, f64::INFINITY);
    for k in 0..=n {
        let t = te * k as f64 / n as f64;
        let v = c.eval_t(t)[1];
        if v < best.1 {
            best = (t, v);
        }
    }
    let h = te / n as f64;
    let (t, _) = search::brent_minimize(
        |t| c.eval_t(t)[1],
        (best.0 - h).max(0.0),
        (best.0 + h).min(te),
        1e-12,
        200,
    );
    t
}

/// Lateral coordinate of the gauge point: walking from the top toward the gauge side (smaller
/// t = smaller s), the first point `depth` below the top (v measured from the top).
fn gauge_point(c: &ProfileCurve, t_top: f64, depth: f64) -> Option<f64> {
    let step = 1e-5;
    let mut t_prev = t_top;
    let mut t = t_top;
    while t > 0.0 {
        t = (t - step).max(0.0);
        if c.eval_t(t)[1] >= depth {
            // bisection on [t, t_prev]
            let (mut a, mut b) = (t, t_prev);
            for _ in 0..100 {
                let m = 0.5 * (a + b);
                if c.eval_t(m)[1] >= depth {
                    a = m;
                } else {
                    b = m;
                }
            }
            return Some(c.eval_t(0.5 * (a + b))[0]);
        }
        t_prev = t;
    }
    None
}

/// `k * step` rounded to 1e-12 of the unit, so that printed node coordinates are the decimal
/// values the user gave (0.0065, not 0.006500000000000001).
fn node_coordinate(k: f64, step: f64) -> f64 {
    (k * step * 1e12).round() / 1e12
}

/// Table resolution and range (numerical settings). As TOML every key is required;
/// [`Default`] is the recommended setting for code.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSettings {
    /// Lateral shifts from -y_max to +y_max (m).
    pub y_max: f64,
    /// Lateral step (m).
    pub dy: f64,
    /// Yaw angles from -yaw_max to +yaw_max (rad); with `yaw_nodes = 1` only yaw 0 is tabulated
    /// (and looked up: another yaw is outside the table).
    pub yaw_max: f64,
    /// Number of yaw nodes (odd, >= 1).
    pub yaw_nodes: usize,
    /// A contact point moving more than this along the wheel profile between neighbouring nodes
    /// is a jump (e.g. tread to flange): no interpolation across it, the nearer node is used (m).
    pub jump: f64,
}

impl Default for TableSettings {
    /// +-12 mm at 0.1 mm (flange contact of S1002 / UIC60 starts at 6.25 mm; beyond 12 mm the
    /// flange has climbed 5 mm), yaw +-20 mrad in 5 nodes, 2 mm jump threshold. The convergence
    /// study (`tests/contact_geometry_table.rs`, `convergence_study`) gives at dy = 0.1 mm a median
    /// interpolation error of 1.1e-7 m in the rolling-radius difference and 1.2e-8 rad in roll
    /// (0.4 mm: 3.7e-6 m, 2.3e-7 rad), converging as dy^2 away from the contact jumps.
    fn default() -> Self {
        Self {
            y_max: 0.012,
            dy: 1.0e-4,
            yaw_max: 0.02,
            yaw_nodes: 5,
            jump: 2.0e-3,
        }
    }
}

/// Why a table lookup has no result. [`LookupError::FlangeClimb`] is a result of the pose (a
/// derailment), the others are inputs outside what the table covers.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LookupError {
    /// A non-finite lateral shift or yaw.
    #[error("{name} = {value} is not finite")]
    NotFinite { name: &'static str, value: f64 },
    /// A lateral shift or yaw outside the tabulated range.
    #[error("{name} = {value} is outside the contact table [{min}, {max}]")]
    OutsideTable {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    /// The shift is at or beyond the flange-climb limit of the table at this yaw.
    #[error(
        "flange climb: the {} wheel at y = {y} m (yaw {yaw} rad) is at or beyond the \
         flange-climb limit y = {limit} m",
        .side.name()
    )]
    FlangeClimb {
        side: Side,
        y: f64,
        yaw: f64,
        limit: f64,
    },
}

/// The contact geometry tabulated over lateral shift and yaw, interpolated without allocation.
///
/// Every node keeps, per wheel, the touching point and a second local gap minimum up to the
/// search's `two_point_tolerance` (`max_gap`) with its gap. [`Self::lookup`] interpolates each
/// point over the corner nodes that hold it (a point is the same point at two nodes when its
/// wheel coordinate moves by at most `jump`); at a corner where a point is absent its gap counts
/// as `max_gap`, so a point appears or vanishes with its gap at `max_gap` and the gaps (hence
/// the forces of a penetration model, for approaches below `max_gap`) are continuous in y and
/// yaw. With a flange-climb angle ([`Self::build_with_climb`]) each yaw row also has its
/// flange-climb limits, beyond which the lookup reports a climb instead of a geometry.
#[derive(Debug, Clone)]
pub struct ContactTable {
    settings: TableSettings,
    ny: usize,
    dyaw: f64,
    nodes: Vec<WheelsetContact>,
    /// per yaw row: flange-climb limits [right (<= 0), left (>= 0)] (m); +-y_max where none
    climb: Vec<[f64; 2]>,
    /// per yaw row and side [right, left]: whether the limit is a climb (not the table's end)
    climbs: Vec<[bool; 2]>,
    /// per yaw row: the computed node indices [first, last]
    computed: Vec<[usize; 2]>,
    /// gap that an absent point counts as (m): the search's two-point tolerance
    max_gap: f64,
}

/// A point of one wheel collected from the corner nodes during interpolation (`P`: the
/// fields summed, all of a [`ContactPoint`] or only the step loop's [`LeanPoint`]).
#[derive(Clone, Copy, Default)]
struct Cluster<P> {
    sum: P,
    weight: f64,
    corners: u8,
}

/// What the interpolation sums of each point: `self += w p` over the corners, then the mean.
trait PointSum: Copy + Default {
    /// `self += w p` for the fields it holds.
    fn add_weighted(&mut self, p: &ContactPoint, w: f64);
    /// `0 + f self`, field by field (the mean of a sum at `f` = 1 / weight).
    fn scaled(&self, f: f64) -> Self;
    fn gap(&self) -> f64;
    fn set_gap(&mut self, gap: f64);
    fn s_wheel(&self) -> f64;
}

impl PointSum for ContactPoint {
    #[inline]
    fn add_weighted(&mut self, p: &ContactPoint, w: f64) {
        self.accumulate(p, w);
    }
    #[inline]
    fn scaled(&self, f: f64) -> Self {
        let mut p = *self;
        p.scale(f);
        p
    }
    #[inline]
    fn gap(&self) -> f64 {
        self.gap
    }
    #[inline]
    fn set_gap(&mut self, gap: f64) {
        self.gap = gap;
    }
    #[inline]
    fn s_wheel(&self) -> f64 {
        self.s_wheel
    }
}

/// The fields of a [`ContactPoint`] that the wheelset model's step loop reads, as
/// [`ContactTable::lookup_lean`] interpolates them (the same arithmetic as
/// [`ContactTable::lookup`] on these fields, so the two agree bit for bit). See
/// [`ContactPoint`] for each field.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LeanPoint {
    pub gap: f64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub s_wheel: f64,
    pub contact_angle: f64,
    pub rolling_radius: f64,
    pub axle_lateral_position: f64,
    pub lead_angle: f64,
    pub axle_contact_angle: f64,
    pub normal_shape: [f64; 4],
}

impl From<&ContactPoint> for LeanPoint {
    fn from(p: &ContactPoint) -> Self {
        LeanPoint {
            gap: p.gap,
            x: p.x,
            y: p.y,
            z: p.z,
            s_wheel: p.s_wheel,
            contact_angle: p.contact_angle,
            rolling_radius: p.rolling_radius,
            axle_lateral_position: p.axle_lateral_position,
            lead_angle: p.lead_angle,
            axle_contact_angle: p.axle_contact_angle,
            normal_shape: p.normal_shape,
        }
    }
}

impl From<&WheelsetContact> for LeanContact {
    /// The step loop's fields of a full lookup (or a solved node).
    fn from(c: &WheelsetContact) -> Self {
        let wheel = |w: &WheelContact| LeanWheel {
            count: w.count,
            points: [(&w.points[0]).into(), (&w.points[1]).into()],
        };
        LeanContact {
            y: c.y,
            yaw: c.yaw,
            roll: c.roll,
            z: c.z,
            left: wheel(&c.left),
            right: wheel(&c.right),
        }
    }
}

impl PointSum for LeanPoint {
    #[inline]
    fn add_weighted(&mut self, p: &ContactPoint, w: f64) {
        self.gap += w * p.gap;
        self.x += w * p.x;
        self.y += w * p.y;
        self.z += w * p.z;
        self.s_wheel += w * p.s_wheel;
        self.contact_angle += w * p.contact_angle;
        self.rolling_radius += w * p.rolling_radius;
        self.axle_lateral_position += w * p.axle_lateral_position;
        self.lead_angle += w * p.lead_angle;
        self.axle_contact_angle += w * p.axle_contact_angle;
        for k in 0..4 {
            self.normal_shape[k] += w * p.normal_shape[k];
        }
    }
    #[inline]
    fn scaled(&self, f: f64) -> Self {
        // 0 + f x as ContactPoint::scale (keeps the sign of zero the same)
        let m = |x: f64| 0.0 + f * x;
        LeanPoint {
            gap: m(self.gap),
            x: m(self.x),
            y: m(self.y),
            z: m(self.z),
            s_wheel: m(self.s_wheel),
            contact_angle: m(self.contact_angle),
            rolling_radius: m(self.rolling_radius),
            axle_lateral_position: m(self.axle_lateral_position),
            lead_angle: m(self.lead_angle),
            axle_contact_angle: m(self.axle_contact_angle),
            normal_shape: self.normal_shape.map(m),
        }
    }
    #[inline]
    fn gap(&self) -> f64 {
        self.gap
    }
    #[inline]
    fn set_gap(&mut self, gap: f64) {
        self.gap = gap;
    }
    #[inline]
    fn s_wheel(&self) -> f64 {
        self.s_wheel
    }
}

/// One wheel's points of [`ContactTable::lookup_lean`]: `count` valid, ordered as
/// [`WheelContact`]'s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LeanWheel {
    pub count: usize,
    pub points: [LeanPoint; 2],
}

impl LeanWheel {
    /// The valid points.
    pub fn points(&self) -> &[LeanPoint] {
        &self.points[..self.count]
    }
}

/// [`WheelsetContact`] as [`ContactTable::lookup_lean`] gives it: the rigid pose and each
/// wheel's [`LeanPoint`]s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LeanContact {
    pub y: f64,
    pub yaw: f64,
    pub roll: f64,
    pub z: f64,
    pub left: LeanWheel,
    pub right: LeanWheel,
}

impl LeanContact {
    pub fn wheel(&self, side: Side) -> &LeanWheel {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }

    /// As [`WheelsetContact::pose_change`].
    pub fn pose_change(&self, z: f64, roll: f64) -> PoseChange {
        pose_change(self.yaw, self.roll, self.z, z, roll)
    }

    /// As [`WheelsetContact::approach_after`] (the same arithmetic).
    pub fn approach_after(&self, side: Side, point: &LeanPoint, change: &PoseChange) -> f64 {
        let rho = [point.x, point.y - self.y, point.z - self.z];
        approach_after(side, point.contact_angle, point.gap, rho, change)
    }
}

/// [`WheelsetContact::pose_change`] from a rigid pose's yaw, roll and height.
#[inline]
fn pose_change(yaw: f64, rigid_roll: f64, rigid_z: f64, z: f64, roll: f64) -> PoseChange {
    let (sp, cp) = crate::angle::sin_cos(yaw);
    let (sa, ca) = crate::angle::sin_cos(roll - rigid_roll);
    PoseChange {
        axis: [cp, sp, 0.0],
        sin: sa,
        one_minus_cos: 1.0 - ca,
        dz: z - rigid_z,
    }
}

/// [`WheelsetContact::approach_after`] of a point with contact angle `contact_angle`, gap
/// `gap` and offset `rho` from the rigid pose's wheelset centre.
#[inline]
fn approach_after(
    side: Side,
    contact_angle: f64,
    gap: f64,
    rho: [f64; 3],
    change: &PoseChange,
) -> f64 {
    let sigma = side.sigma();
    let (sd, cd) = contact_angle.sin_cos();
    let n = [0.0, -sigma * sd, cd];
    let u = change.axis;
    // Rodrigues: Rot(u, a) rho - rho = sin a (u x rho) + (1 - cos a) u x (u x rho)
    let uxr = [
        u[1] * rho[2] - u[2] * rho[1],
        u[2] * rho[0] - u[0] * rho[2],
        u[0] * rho[1] - u[1] * rho[0],
    ];
    let uxuxr = [
        u[1] * uxr[2] - u[2] * uxr[1],
        u[2] * uxr[0] - u[0] * uxr[2],
        u[0] * uxr[1] - u[1] * uxr[0],
    ];
    let mut dp = [0.0; 3];
    for k in 0..3 {
        dp[k] = change.sin * uxr[k] + change.one_minus_cos * uxuxr[k];
    }
    dp[2] += change.dz;
    -(gap * cd + dp[1] * n[1] + dp[2] * n[2])
}

/// One yaw row of a [`ContactTable`] while it is built.
struct Row {
    /// the row's nodes, index 0 at -y_max
    nodes: Vec<WheelsetContact>,
    /// flange-climb limits `[right, left]` (m) and whether each is a climb
    climb: [f64; 2],
    climbs: [bool; 2],
    /// the last solved node `[toward -y, toward +y]`
    reach: [usize; 2],
}

/// What every row of a table shares while it is built.
struct RowGrid<'a> {
    geometry: &'a WheelsetGeometry,
    /// node spacing (m) and the index of y = 0
    dy: f64,
    half: usize,
    /// the table's half-width (m): a row's limits where it finds no climb
    y_max: f64,
    climb_angle: Option<f64>,
}

impl RowGrid<'_> {
    fn y_of(&self, i: usize) -> f64 {
        node_coordinate(i as f64 - self.half as f64, self.dy)
    }

    /// Solves the row at `yaw` from y = 0 outward in both directions, each node started from
    /// its neighbour's roll, up to the flange-climb limit (with a climb angle) or the table's end.
    fn solve_row(&self, yaw: f64) -> Result<Row, GeometryError> {
        let (geometry, half) = (self.geometry, self.half);
        let mut row = Row {
            nodes: vec![WheelsetContact::default(); 2 * half + 1],
            climb: [-self.y_max, self.y_max],
            climbs: [false; 2],
            reach: [half, half],
        };
        let centre = geometry.solve(0.0, yaw, 0.0)?;
        row.nodes[half] = centre;
        for (d, dir) in [(0usize, -1i64), (1, 1)] {
            let side = if dir > 0 { Side::Left } else { Side::Right };
            let mut guess = centre.roll;
            let mut on_flange = false;
            let mut prev_y = 0.0;
            for k in 1..=half {
                let i = (half as i64 + dir * k as i64) as usize;
                let y = self.y_of(i);
                let sol = match geometry.solve(y, yaw, guess) {
                    Ok(sol) => sol,
                    Err(GeometryError::NoContact { .. }) if self.climb_angle.is_some() => {
                        // the wheel has run off the rail: the row ends at the last node
                        row.climb[d] = prev_y;
                        row.climbs[d] = true;
                        break;
                    }
                    Err(e) => return Err(e),
                };
                guess = sol.roll;
                row.nodes[i] = sol;
                row.reach[d] = i;
                if let Some(angle) = self.climb_angle {
                    let delta = sol.wheel(side).primary().contact_angle;
                    if delta > 2.0 * angle {
                        on_flange = true;
                    }
                    if on_flange && delta <= angle {
                        row.climb[d] = climb_bisection(geometry, side, yaw, prev_y, y, angle);
                        row.climbs[d] = true;
                        break;
                    }
                }
                prev_y = y;
            }
        }
        Ok(row)
    }

    /// Solves further nodes of `row` until it reaches `need` nodes from y = 0 in each direction
    /// `[toward -y, toward +y]`, or the wheel finds no contact.
    fn extend_row(&self, mut row: Row, need: [usize; 2]) -> Result<Row, GeometryError> {
        let half = self.half;
        let yaw = row.nodes[half].yaw;
        for (d, dir) in [(0usize, -1i64), (1, 1)] {
            let mut last = row.reach[d];
            let mut guess = row.nodes[last].roll;
            while last.abs_diff(half) < need[d] {
                let i = (last as i64 + dir) as usize;
                match self.geometry.solve(self.y_of(i), yaw, guess) {
                    Ok(sol) => {
                        guess = sol.roll;
                        row.nodes[i] = sol;
                        last = i;
                    }
                    Err(GeometryError::NoContact { .. }) => break,
                    Err(e) => return Err(e),
                }
            }
            row.reach[d] = last;
        }
        Ok(row)
    }
}

/// `f` applied to every item, on up to as many threads as the machine has cores, the results in
/// the items' order. Items are handed out one at a time (rows differ in cost: the large-yaw rows
/// search their wheel circles). A panic in `f` is passed on to the caller.
fn map_in_parallel<I: Send, T: Send>(items: Vec<I>, f: impl Fn(I) -> T + Sync) -> Vec<T> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    map_in_parallel_on(cores, items, f)
}

/// [`map_in_parallel`] on at most `threads` threads, the calling thread one of them. A thread the
/// system refuses (a host's thread limit) is no error: the threads there are take its share.
/// After a panic in `f` no further item is started; the first panic joined is passed on.
fn map_in_parallel_on<I: Send, T: Send>(
    threads: usize,
    items: Vec<I>,
    f: impl Fn(I) -> T + Sync,
) -> Vec<T> {
    use std::sync::atomic::{AtomicBool, Ordering};
    let threads = threads.min(items.len());
    if threads <= 1 {
        return items.into_iter().map(f).collect();
    }
    let n = items.len();
    // the lock is held only to take the next item, never while `f` runs
    let queue = std::sync::Mutex::new(items.into_iter().enumerate());
    let stop = AtomicBool::new(false);
    /// Sets the stop flag when its worker unwinds from a panic.
    struct StopOnPanic<'a>(&'a AtomicBool);
    impl Drop for StopOnPanic<'_> {
        fn drop(&mut self) {
            if std::thread::panicking() {
                self.0.store(true, Ordering::Relaxed);
            }
        }
    }
    let work = || {
        let _guard = StopOnPanic(&stop);
        let mut mine = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            let next = queue.lock().ok().and_then(|mut q| q.next());
            let Some((k, item)) = next else { break };
            mine.push((k, f(item)));
        }
        mine
    };
    let mut done: Vec<(usize, T)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (1..threads)
            .filter_map(|_| std::thread::Builder::new().spawn_scoped(scope, work).ok())
            .collect();
        // the calling thread works too; a panic here still joins the workers (the scope does)
        let mut all = work();
        all.reserve(n - all.len());
        for worker in workers {
            match worker.join() {
                Ok(mine) => all.extend(mine),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        all
    });
    done.sort_unstable_by_key(|(k, _)| *k);
    done.into_iter().map(|(_, t)| t).collect()
}

impl ContactTable {
    /// Solves the geometry on every node (continuation from y = 0 outward for each yaw). No
    /// flange-climb detection: the limits are the table's range.
    pub fn build(
        geometry: &WheelsetGeometry,
        settings: TableSettings,
    ) -> Result<Self, GeometryError> {
        Self::build_impl(geometry, settings, None)
    }

    /// As [`Self::build`], also finding each yaw row's flange-climb limits: going outward, once
    /// the flanging wheel (left for y > 0) has touched with a contact angle above twice
    /// `climb_angle` (on its flange), the first shift at which its contact angle has fallen to
    /// `climb_angle` (rad): its contact point has run off the flank toward the flange tip
    /// (bisection between the nodes to 1e-7 m). With `climb_angle = atan(mu)` that is where
    /// Nadal's limit `(tan d - mu) / (1 + mu tan d)` reaches 0: the flange holds no lateral force
    /// any more. A shift where the wheel finds no contact at all ends the row the same way.
    /// Nodes are solved up to one node past the largest limit of all rows.
    pub fn build_with_climb(
        geometry: &WheelsetGeometry,
        settings: TableSettings,
        climb_angle: f64,
    ) -> Result<Self, GeometryError> {
        if !(climb_angle > 0.0 && climb_angle < 0.7) {
            return Err(GeometryError::Parameter {
                name: "flange-climb angle",
                value: climb_angle,
                message: "must lie in (0, 0.7) rad (atan of the friction coefficient)",
            });
        }
        Self::build_impl(geometry, settings, Some(climb_angle))
    }

    fn build_impl(
        geometry: &WheelsetGeometry,
        settings: TableSettings,
        climb_angle: Option<f64>,
    ) -> Result<Self, GeometryError> {
        check_positive("y_max", settings.y_max)?;
        check_positive("dy", settings.dy)?;
        check_positive("jump", settings.jump)?;
        if settings.yaw_nodes & 1 == 0 {
            return Err(GeometryError::Parameter {
                name: "yaw_nodes",
                value: settings.yaw_nodes as f64,
                message: "must be odd (symmetric about yaw 0)",
            });
        }
        if settings.yaw_nodes > 1 {
            check_positive("yaw_max", settings.yaw_max)?;
        }
        let half = (settings.y_max / settings.dy).round() as usize;
        if ((half as f64) * settings.dy - settings.y_max).abs() > 1e-9 * settings.y_max.max(1.0) {
            return Err(GeometryError::Parameter {
                name: "dy",
                value: settings.dy,
                message: "y_max must be a whole multiple of dy",
            });
        }
        let ny = 2 * half + 1;
        let nyaw = settings.yaw_nodes;
        let dyaw = if nyaw > 1 {
            2.0 * settings.yaw_max / (nyaw - 1) as f64
        } else {
            0.0
        };
        let yaw_of = |j: usize| {
            if nyaw > 1 {
                -settings.yaw_max + j as f64 * dyaw
            } else {
                0.0
            }
        };
        let grid = RowGrid {
            geometry,
            dy: settings.dy,
            half,
            y_max: settings.y_max,
            climb_angle,
        };
        // The rows are independent (continuation runs along y within a row), so they are solved
        // on the machine's cores: the table is built at every initialisation and is most of its
        // cost. Each row's arithmetic is the same whichever thread solves it.
        let rows = map_in_parallel((0..nyaw).collect(), |j| grid.solve_row(yaw_of(j)));
        let mut rows = rows.into_iter().collect::<Result<Vec<_>, _>>()?;
        if climb_angle.is_some() {
            // extend every row to one node past the largest limit of all rows (the lookup
            // interpolates the limit between yaw rows and needs both rows' nodes)
            let far = |d: usize| rows.iter().map(|r| r.climb[d].abs()).fold(0.0, f64::max);
            let need = [0, 1].map(|d| ((far(d) / settings.dy).ceil() as usize + 1).min(half));
            rows = map_in_parallel(rows, |row| grid.extend_row(row, need))
                .into_iter()
                .collect::<Result<Vec<_>, _>>()?;
        }
        let mut nodes = Vec::with_capacity(ny * nyaw);
        let mut climb = Vec::with_capacity(nyaw);
        let mut climbs = Vec::with_capacity(nyaw);
        let mut computed = Vec::with_capacity(nyaw);
        for row in rows {
            nodes.extend(row.nodes);
            climb.push(row.climb);
            climbs.push(row.climbs);
            computed.push(row.reach);
        }
        Ok(Self {
            settings,
            ny,
            dyaw,
            nodes,
            climb,
            climbs,
            computed,
            max_gap: geometry.settings().two_point_tolerance,
        })
    }

    pub fn settings(&self) -> &TableSettings {
        &self.settings
    }

    /// Lateral shifts of the nodes (m).
    pub fn y_nodes(&self) -> impl Iterator<Item = f64> + '_ {
        let half = (self.ny / 2) as f64;
        (0..self.ny).map(move |i| node_coordinate(i as f64 - half, self.settings.dy))
    }

    /// The node at lateral index `i` (0 = -y_max) and yaw index `j` (0 = -yaw_max). Beyond a
    /// row's flange-climb limit nodes may be unsolved (default values).
    pub fn node(&self, i: usize, j: usize) -> &WheelsetContact {
        &self.nodes[j * self.ny + i]
    }

    /// Index of the yaw-0 row.
    pub fn yaw_zero_index(&self) -> usize {
        self.settings.yaw_nodes / 2
    }

    /// Flange-climb limits of yaw row `j` (m): `[right, left]`, the shifts at which the right
    /// (y < 0) and left (y > 0) wheel climbs; each with whether it is a climb (`true`) or only the
    /// table's end (`false`, then it is `-+y_max`).
    pub fn flange_climb_limits(&self, j: usize) -> ([f64; 2], [bool; 2]) {
        (self.climb[j], self.climbs[j])
    }

    /// Fills [`ContactPoint::normal_shape`] of every solved node point with `shape(side,
    /// point)` (e.g. the Hertz solution at unit load), so that the step loop interpolates it
    /// instead of solving it; stops at the first error.
    pub fn set_normal_shapes<E>(
        &mut self,
        mut shape: impl FnMut(Side, &ContactPoint) -> Result<[f64; 4], E>,
    ) -> Result<(), E> {
        for j in 0..self.settings.yaw_nodes {
            let [first, last] = self.computed[j];
            for i in first..=last {
                let node = &mut self.nodes[j * self.ny + i];
                for side in [Side::Left, Side::Right] {
                    let wheel = match side {
                        Side::Left => &mut node.left,
                        Side::Right => &mut node.right,
                    };
                    for k in 0..wheel.count {
                        wheel.points[k].normal_shape = shape(side, &wheel.points[k])?;
                    }
                }
            }
        }
        Ok(())
    }

    /// The gap a point absent at a corner node counts as in the interpolation (m).
    pub fn max_gap(&self) -> f64 {
        self.max_gap
    }

    /// Interpolated geometry at lateral shift `y` (m) and yaw `yaw` (rad). Roll and height are
    /// bilinear; each contact point is interpolated over the corners that hold it, its gap
    /// counting `max_gap` at a corner without it (see the type's doc). Outside the table, or at
    /// or beyond the flange-climb limit (interpolated linearly between the yaw rows), an error:
    /// never a clamped value.
    pub fn lookup(&self, y: f64, yaw: f64) -> Result<WheelsetContact, LookupError> {
        let (roll, z, [left, right]) = self.lookup_impl::<ContactPoint>(y, yaw)?;
        let wheel = |(count, points)| WheelContact { count, points };
        Ok(WheelsetContact {
            y,
            yaw,
            roll,
            z,
            left: wheel(left),
            right: wheel(right),
        })
    }

    /// As [`Self::lookup`], interpolating only what the wheelset model's step loop reads of each
    /// point (`gap`, `x`, `y`, `z`, `s_wheel`, `contact_angle`, `rolling_radius`, the
    /// wheelset-frame angles and `normal_shape`); the other point fields are 0.
    pub fn lookup_lean(&self, y: f64, yaw: f64) -> Result<LeanContact, LookupError> {
        let (roll, z, [left, right]) = self.lookup_impl::<LeanPoint>(y, yaw)?;
        let wheel = |(count, points)| LeanWheel { count, points };
        Ok(LeanContact {
            y,
            yaw,
            roll,
            z,
            left: wheel(left),
            right: wheel(right),
        })
    }

    /// Roll, height and per wheel [left, right] the interpolated points (count, points).
    #[inline]
    #[allow(clippy::type_complexity)]
    fn lookup_impl<P: PointSum>(
        &self,
        y: f64,
        yaw: f64,
    ) -> Result<(f64, f64, [(usize, [P; 2]); 2]), LookupError> {
        let s = &self.settings;
        for (name, value) in [("y", y), ("yaw", yaw)] {
            if !value.is_finite() {
                return Err(LookupError::NotFinite { name, value });
            }
        }
        // a table of the yaw-0 row only covers yaw 0 (using it at another yaw would drop the
        // lead silently)
        let yaw_max = if s.yaw_nodes > 1 { s.yaw_max } else { 0.0 };
        if yaw.abs() > yaw_max * (1.0 + 1e-12) {
            return Err(LookupError::OutsideTable {
                name: "yaw",
                value: yaw,
                min: -yaw_max,
                max: yaw_max,
            });
        }
        let (j0, wyaw, nyaw) = if s.yaw_nodes > 1 {
            let fj = ((yaw + s.yaw_max) / self.dyaw).clamp(0.0, (s.yaw_nodes - 1) as f64);
            let j0 = (fj.floor() as usize).min(s.yaw_nodes - 2);
            (j0, fj - j0 as f64, 2)
        } else {
            (0, 0.0, 1)
        };
        // flange-climb limits at this yaw
        let lerp = |d: usize| {
            if nyaw == 1 {
                self.climb[j0][d]
            } else {
                (1.0 - wyaw) * self.climb[j0][d] + wyaw * self.climb[j0 + 1][d]
            }
        };
        let climbs = |d: usize| self.climbs[j0][d] || (nyaw == 2 && self.climbs[j0 + 1][d]);
        let (lim_r, lim_l) = (lerp(0), lerp(1));
        if climbs(1) && y >= lim_l {
            return Err(LookupError::FlangeClimb {
                side: Side::Left,
                y,
                yaw,
                limit: lim_l,
            });
        }
        if climbs(0) && y <= lim_r {
            return Err(LookupError::FlangeClimb {
                side: Side::Right,
                y,
                yaw,
                limit: lim_r,
            });
        }
        if y.abs() > s.y_max * (1.0 + 1e-12) {
            return Err(LookupError::OutsideTable {
                name: "y",
                value: y,
                min: -s.y_max,
                max: s.y_max,
            });
        }
        let half = (self.ny / 2) as f64;
        let fy = (y / s.dy + half).clamp(0.0, (self.ny - 1) as f64);
        let i0 = (fy.floor() as usize).min(self.ny - 2);
        let wy = fy - i0 as f64;
        for dj in 0..nyaw {
            let [first, last] = self.computed[j0 + dj];
            if i0 < first || i0 + 1 > last {
                // only reachable next to a climb limit whose neighbouring row ends earlier
                let side = if y > 0.0 { Side::Left } else { Side::Right };
                return Err(LookupError::FlangeClimb {
                    side,
                    y,
                    yaw,
                    limit: if y > 0.0 { lim_l } else { lim_r },
                });
            }
        }
        // corner nodes and weights
        let mut corners: [(&WheelsetContact, f64); 4] = [(&self.nodes[0], 0.0); 4];
        let mut nc = 0;
        for dj in 0..nyaw {
            for di in 0..2 {
                let w = (if di == 0 { 1.0 - wy } else { wy })
                    * (if nyaw == 1 {
                        1.0
                    } else if dj == 0 {
                        1.0 - wyaw
                    } else {
                        wyaw
                    });
                corners[nc] = (self.node(i0 + di, j0 + dj), w);
                nc += 1;
            }
        }
        let corners = &corners[..nc];
        let roll = corners.iter().map(|(n, w)| n.roll * w).sum();
        let z = corners.iter().map(|(n, w)| n.z * w).sum();
        Ok((
            roll,
            z,
            [
                self.interpolate_wheel::<P>(Side::Left, corners),
                self.interpolate_wheel::<P>(Side::Right, corners),
            ],
        ))
    }

    /// One wheel's points from the corner nodes (see [`Self::lookup`]).
    #[inline]
    fn interpolate_wheel<P: PointSum>(
        &self,
        side: Side,
        corners: &[(&WheelsetContact, f64)],
    ) -> (usize, [P; 2]) {
        // at most 4 corners x 2 points; clusters beyond the 4th (only where the corners' points
        // lie far apart along the wheel: two points each, no two within `jump`) are dropped, the
        // two smallest gaps of the first four are kept below
        const MAX_ENTRIES: usize = 8;
        const MAX_CLUSTERS: usize = 4;
        let jump = self.settings.jump;
        let mut clusters = [Cluster::<P>::default(); MAX_CLUSTERS];
        // The corners' touching gaps, interpolated: what the wheel's smallest gap must be.
        let mut touching = 0.0;
        // Which points are one point: sorted along the wheel, a point joins the cluster of the
        // point before it if it lies within `jump` of it and the cluster has no point of its
        // corner yet. Sorting makes this independent of the order of the corners, so a pose
        // mirrored about the track centreline gets the mirrored points (the corners come in
        // the other order there), and a point moving smoothly along the wheel across the cell
        // (more than `jump` from one corner to the farthest) stays one point.
        // (s_wheel, corner, point index)
        let mut entries = [(0.0f64, 0u8, 0u8); MAX_ENTRIES];
        let mut ne = 0;
        for (ci, (node, w)) in corners.iter().enumerate() {
            if *w == 0.0 {
                // contributes nothing (its own points would be dropped below)
                continue;
            }
            let points = node.wheel(side).points();
            touching += w * points.iter().map(|p| p.gap).fold(self.max_gap, f64::min);
            for (pi, p) in points.iter().enumerate() {
                // insertion by s_wheel; ties keep the corners' order (a fixed rule)
                let mut m = ne;
                while m > 0 && entries[m - 1].0 > p.s_wheel {
                    entries[m] = entries[m - 1];
                    m -= 1;
                }
                entries[m] = (p.s_wheel, ci as u8, pi as u8);
                ne += 1;
            }
        }
        let mut label = [[0u8; 2]; 4];
        let mut n = 0;
        let mut held = 0u8;
        for (k, &(s, ci, pi)) in entries[..ne].iter().enumerate() {
            let bit = 1u8 << ci;
            if k == 0 || s - entries[k - 1].0 > jump || held & bit != 0 {
                n += 1;
                held = 0;
            }
            held |= bit;
            label[ci as usize][pi as usize] = (n - 1) as u8;
        }
        // the sums per cluster in the corners' order (as before the sort: the same rounding)
        for (ci, (node, w)) in corners.iter().enumerate() {
            if *w == 0.0 {
                continue;
            }
            for (pi, p) in node.wheel(side).points().iter().enumerate() {
                let Some(c) = clusters.get_mut(label[ci][pi] as usize) else {
                    continue;
                };
                c.sum.add_weighted(p, *w);
                c.weight += w;
                c.corners |= 1u8 << ci;
            }
        }
        // the interpolated points: mean over the corners holding them, the gap with max_gap at
        // the others; drop those without weight (present only at zero-weight corners)
        // keep the two smallest gaps (a third point would need three minima within max_gap)
        let raw_gap = |c: &Cluster<P>| c.sum.gap() + (1.0 - c.weight).max(0.0) * self.max_gap;
        let (mut first, mut second): (Option<usize>, Option<usize>) = (None, None);
        for (k, c) in clusters[..n.min(MAX_CLUSTERS)].iter().enumerate() {
            if c.weight <= 0.0 {
                continue;
            }
            let g = raw_gap(c);
            if first.is_none_or(|f| g < raw_gap(&clusters[f])) {
                second = first;
                first = Some(k);
            } else if second.is_none_or(|f| g < raw_gap(&clusters[f])) {
                second = Some(k);
            }
        }
        // Where the touching point jumps between two nodes (each node's point is no gap minimum
        // at the other), both points carry max_gap at the corner without them and neither would
        // touch midway: a hole in the rail. The wheel's smallest gap must be the corners'
        // touching gap interpolated, so the excess comes off, but only off the part a point got
        // from the max_gap stand-in: a point held at every corner keeps its interpolated true
        // gap. (The excess is zero wherever a point touches at every corner.)
        let excess = first.map_or(0.0, |f| (raw_gap(&clusters[f]) - touching).max(0.0));
        let gap_of =
            |c: &Cluster<P>| raw_gap(c) - excess.min((1.0 - c.weight).max(0.0) * self.max_gap);
        let point = |k: usize| {
            let c = &clusters[k];
            let mut p = c.sum.scaled(1.0 / c.weight);
            p.set_gap(gap_of(c));
            p
        };
        let mut points = [P::default(); 2];
        let mut count = 0;
        if let Some(f) = first {
            points[0] = point(f);
            count = 1;
        }
        if let Some(f) = second {
            points[1] = point(f);
            count = 2;
        }
        if count == 2 && points[1].s_wheel() > points[0].s_wheel() {
            points.swap(0, 1);
        }
        (count, points)
    }
}

/// The shift in `(y_in, y_out]` (m) at which the `side` wheel's contact angle falls to `angle`
/// (rad), by bisection to 1e-7 m.
fn climb_bisection(
    geometry: &WheelsetGeometry,
    side: Side,
    yaw: f64,
    y_in: f64,
    y_out: f64,
    angle: f64,
) -> f64 {
    let (mut a, mut b) = (y_in, y_out);
    let mut guess = geometry.solve(a, yaw, 0.0).map_or(0.0, |c| c.roll);
    while (b - a).abs() > 1e-7 {
        let m = 0.5 * (a + b);
        match geometry.solve(m, yaw, guess) {
            Ok(c) if c.wheel(side).primary().contact_angle > angle => {
                a = m;
                guess = c.roll;
            }
            _ => b = m,
        }
    }
    b
}

impl ContactPoint {
    /// `self += w p`, field by field.
    fn accumulate(&mut self, p: &ContactPoint, w: f64) {
        *self = std::mem::take(self).add_scaled(p, w);
    }

    /// `self *= f`, field by field.
    fn scale(&mut self, f: f64) {
        *self = ContactPoint::default().add_scaled(self, f);
    }

    fn add_scaled(mut self, p: &ContactPoint, w: f64) -> Self {
        self.gap += w * p.gap;
        self.x += w * p.x;
        self.y += w * p.y;
        self.z += w * p.z;
        self.s_rail += w * p.s_rail;
        self.s_wheel += w * p.s_wheel;
        self.contact_angle += w * p.contact_angle;
        self.rolling_radius += w * p.rolling_radius;
        self.wheel_lateral_curvature += w * p.wheel_lateral_curvature;
        self.wheel_rolling_curvature += w * p.wheel_rolling_curvature;
        self.rail_lateral_curvature += w * p.rail_lateral_curvature;
        self.rail_rolling_curvature += w * p.rail_rolling_curvature;
        self.width_curvature += w * p.width_curvature;
        self.axle_lateral_position += w * p.axle_lateral_position;
        self.lead_angle += w * p.lead_angle;
        self.axle_contact_angle += w * p.axle_contact_angle;
        for k in 0..4 {
            self.normal_shape[k] += w * p.normal_shape[k];
        }
        self
    }
}

/// Equivalent conicity at amplitude `a` (m) by harmonic linearisation of the rolling-radius
/// difference of the table's yaw-0 row: `lambda_e = 1/(pi a) * int_0^{2 pi} dr(a sin th)/2 sin th
/// d th` (the first-harmonic describing function of `dr(y) / 2`; equals lambda for a cone).
/// NaN unless `0 < amplitude <= y_max` of the table (and below its flange-climb limits).
pub fn equivalent_conicity(table: &ContactTable, amplitude: f64) -> f64 {
    if !amplitude_in_table(table, amplitude) {
        return f64::NAN;
    }
    let n = 3600;
    let mut sum = 0.0;
    for k in 0..n {
        let th = (k as f64 + 0.5) * std::f64::consts::TAU / n as f64;
        let Ok(c) = table.lookup(amplitude * th.sin(), 0.0) else {
            return f64::NAN;
        };
        let dr = c.rolling_radius_difference();
        sum += 0.5 * dr * th.sin();
    }
    sum * (std::f64::consts::TAU / n as f64) / (std::f64::consts::PI * amplitude)
}

/// Whether a conicity amplitude (m) lies in `(0, y_max]` of the table (to rounding).
fn amplitude_in_table(table: &ContactTable, amplitude: f64) -> bool {
    amplitude > 0.0 && amplitude <= table.settings.y_max * (1.0 + 1e-12)
}

/// The secant conicity `dr(a) / (2 a)` (yaw 0); NaN unless `0 < amplitude <= y_max`.
pub fn secant_conicity(table: &ContactTable, amplitude: f64) -> f64 {
    if !amplitude_in_table(table, amplitude) {
        return f64::NAN;
    }
    table.lookup(amplitude, 0.0).map_or(f64::NAN, |c| {
        c.rolling_radius_difference() / (2.0 * amplitude)
    })
}

/// Smallest lateral shift `y` in `(0, y_search]` (m) at which the left wheel touches the rail with
/// a contact angle above `flange_angle` (rad), found by a scan in steps of `scan_step` and
/// bisection to `tol` (m), at yaw `yaw`. With `within_tolerance` a point within the two-point
/// tolerance counts (the flange is "about to touch"); otherwise only the touching point (gap 0).
/// `None` if the flange does not touch in the range.
pub fn flange_contact_onset(
    geometry: &WheelsetGeometry,
    yaw: f64,
    flange_angle: f64,
    y_search: f64,
    scan_step: f64,
    tol: f64,
    within_tolerance: bool,
) -> Result<Option<f64>, GeometryError> {
    let flanging = |c: &WheelsetContact| {
        if within_tolerance {
            c.left
                .points()
                .iter()
                .any(|p| p.contact_angle > flange_angle)
        } else {
            c.left.primary().contact_angle > flange_angle
        }
    };
    let mut roll = 0.0;
    let mut prev = 0.0;
    let mut y = 0.0;
    while y < y_search {
        y = (y + scan_step).min(y_search);
        let c = geometry.solve(y, yaw, roll)?;
        if flanging(&c) {
            let (mut a, mut b) = (prev, y);
            let mut ra = roll;
            while b - a > tol {
                let m = 0.5 * (a + b);
                let cm = geometry.solve(m, yaw, ra)?;
                if flanging(&cm) {
                    b = m;
                } else {
                    a = m;
                    ra = cm.roll;
                }
            }
            return Ok(Some(0.5 * (a + b)));
        }
        roll = c.roll;
        prev = y;
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::profile::read_profile;
    use crate::contact::wheelset::ContactSettings;

    fn wagon_geometry() -> WheelsetGeometry {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
        let text = std::fs::read_to_string(dir.join("wagon.toml")).unwrap();
        let s = ContactSettings::from_toml_section(&text, "wagon.toml").unwrap();
        let wheel = read_profile(&dir.join(&s.wheel_profile)).unwrap();
        let rail = read_profile(&dir.join(&s.rail_profile)).unwrap();
        WheelsetGeometry::new(&wheel, &rail, s.track, s.search).unwrap()
    }

    #[test]
    fn the_parallel_map_keeps_the_items_order_and_passes_a_panic_on() {
        // Two threads meeting at a barrier inside every item hold one item each at a time, so
        // each thread's share is every other item: results collected thread by thread come out
        // of order unless they are put back in the items' order.
        let barrier = std::sync::Barrier::new(2);
        let items: Vec<u64> = (0..40).map(|k| (k * 7919) % 23).collect();
        let square = |k: u64| {
            barrier.wait();
            k * k
        };
        let serial: Vec<u64> = items.iter().map(|&k| k * k).collect();
        assert_eq!(map_in_parallel_on(2, items.clone(), square), serial);
        // on the machine's cores, and with no items
        assert_eq!(map_in_parallel(items.clone(), |k| k * k), serial);
        assert!(map_in_parallel(Vec::<u64>::new(), |k| k * k).is_empty());
        let caught = std::panic::catch_unwind(|| {
            map_in_parallel_on(2, items, |k| {
                assert!(k != 5, "item 5 refused");
                k
            })
        });
        let message = caught.expect_err("the panic of item 5 must reach the caller");
        let text = message
            .downcast_ref::<&str>()
            .copied()
            .or_else(|| message.downcast_ref::<String>().map(String::as_str));
        assert_eq!(text, Some("item 5 refused"));
    }

    /// The lowest point of the wheel circle at wheel coordinate `s` over the rail, found
    /// independently of the solver's circle-angle iteration: a dense scan of the circle angle
    /// over +-0.3 rad (the lead of a flange contact at 40 mrad is about 0.1 rad) and a golden
    /// section around the best sample.
    fn lowest_on_circle(g: &WheelsetGeometry, side: Side, pose: &Pose, s: f64) -> Option<f64> {
        let wheel = g.wheel.at(s)?;
        let sigma = side.sigma();
        let radius = g.dims.nominal_radius + wheel.v - g.wheel_v0;
        let lat = sigma * (g.taping_line + s);
        let gap = |t: f64| -> f64 {
            let (st, ct) = t.sin_cos();
            let py = pose.y + pose.axle[1] * lat + radius * (st * pose.u[1] - ct * pose.w[1]);
            let pz = pose.axle[2] * lat + radius * (st * pose.u[2] - ct * pose.w[2]);
            g.rail
                .at(sigma * py - g.rail_origin)
                .map_or(f64::INFINITY, |r| pz + r.v)
        };
        let n = 600;
        let (mut best, mut tb) = (f64::INFINITY, 0.0);
        for k in 0..=n {
            let t = -0.3 + 0.6 * k as f64 / n as f64;
            let v = gap(t);
            if v < best {
                (best, tb) = (v, t);
            }
        }
        if !best.is_finite() {
            return None;
        }
        let (mut a, mut b) = (tb - 0.001, tb + 0.001);
        let r = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let (c, d) = (b - r * (b - a), a + r * (b - a));
            if gap(c) < gap(d) {
                b = d;
            } else {
                a = c;
            }
        }
        Some(gap(0.5 * (a + b)).min(best))
    }

    /// Every wheel circle clears the rail at the rigid pose the solver returns, checked with
    /// the independent minimisation over the circle angle above, over the flange region at
    /// 25-40 mrad of yaw (where the yawed flange's lowest point leads the axle by ~24 mm on a
    /// rail slope of 2.8: the solver's fixed-point iteration for the circle angle does not
    /// contract there and missed it, leaving the flange up to 0.8 mm below the rail at 40 mrad
    /// while it reported the wheel touching on its root). Bound 0.1 um (the roll iteration's
    /// residual is 1e-12 m, a refined minimum's location a few nanometres).
    #[test]
    fn every_wheel_circle_clears_the_rail_at_the_rigid_pose_at_large_yaw() {
        let g = wagon_geometry();
        let mut worst = (0.0f64, 0.0, 0.0, 0.0);
        for yaw in [0.025, 0.03, 0.035, 0.04, -0.035] {
            for k in 0..=15 {
                let y = 5.5e-3 + 1e-4 * k as f64;
                for y in [y, -y] {
                    let c = g.solve(y, yaw, 0.0).unwrap();
                    let pose = Pose::new(y, yaw, c.roll);
                    for side in [Side::Left, Side::Right] {
                        for i in 0..=125 {
                            let s = -0.045 + 2e-4 * i as f64;
                            if let Some(low) = lowest_on_circle(&g, side, &pose, s) {
                                let gap = low + c.z;
                                if gap < worst.0 {
                                    worst = (gap, y, yaw, s);
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(
            worst.0 > -1e-7,
            "a wheel {:.1} um below the rail at y {:.2} mm, yaw {}, s {:.1} mm",
            -worst.0 * 1e6,
            worst.1 * 1e3,
            worst.2,
            worst.3 * 1e3
        );
    }
}
