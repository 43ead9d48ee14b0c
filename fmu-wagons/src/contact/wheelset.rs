//! The wheel-rail contact of one wheelset, as the multibody model calls it in its step loop.
//!
//! [`WheelsetContactModel::new`] builds everything once from [`ContactSettings`] (the `[contact]`
//! section of the wagon data file): the profiles and the [`ContactTable`] over lateral shift and
//! yaw with Hertz's solution at unit load on every node point, the [`CreepModel`] (Kalker's table at the material's Poisson ratio,
//! G, friction, V_min, the creep law). [`WheelsetContactModel::evaluate`] then gives the rail
//! forces on the wheelset at its own pose, without allocating:
//!
//! 1. table lookup at the pose's lateral shift and yaw (the rigid contact pose: roll, height, the
//!    contact points with their gaps); outside the table, or at the flange-climb limit, an error;
//! 2. each point's normal approach at the wheelset's own height and roll
//!    ([`WheelsetContact::normal_approach`]);
//! 3. Hertz at each point with a positive approach, from the interpolated unit-load solution:
//!    normal force and ellipse (the lateral
//!    curvature bounded below by the gap function's width, [`lateral_relative_curvature`]:
//!    conformal points never fail);
//! 4. creepages at the led contact point, Polach or FASTSIM, the spin speed from the axle-torque
//!    balance warm-started from the last step ([`super::creep::solve_spin_speed_near`]);
//! 5. resultants in the track axes: the total force, its moment about the wheelset centre, and
//!    per wheel Y and Q.
//!
//! # Frames and signs
//! Track axes at the wheelset: x forward, y left, z normal to the track plane (up). The pose is
//! relative to the wheelset's track frame: lateral shift `y` (m, left +), height `z` of the
//! wheelset centre above the plane of the rail tops (m, the datum of [`WheelsetContact::z`]: at
//! the rigid contact pose the touching points have zero approach), roll (rad, about x, left
//! wheel up +), yaw (rad, nose left +). Forces are those of the rails ON the wheelset.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::creep::{
    check_motion, solve_spin_speed_near_with, AttitudeTrig, ContactFrame, ContactMaterial,
    ContactPointKinematics, CreepError, CreepForces, CreepLaw, CreepModel, Creepages, KalkerTable,
    PointForces, WheelSide, WheelsetMotion, MAX_POINTS,
};
use super::geometry::{
    ContactTable, GeometryError, LeanContact, LookupError, SearchSettings, Side, StripAtPose,
    StripError, StripSettings, TableSettings, TrackWheelset, WheelStrips, WheelsetGeometry,
};
use super::hertz::{ContactModulus, HertzError, HertzShape, RelativeCurvatures};
use super::kik_piotrowski::{KikPiotrowski, KpError, KpPatches, Strips, MAX_PATCHES};
use super::profile::{read_profile, ProfileError};

/// The creep-force law and its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(tag = "law", rename_all = "lowercase", deny_unknown_fields)]
pub enum CreepSettings {
    /// Polach's method ([`super::creep::polach`]). Its reduction factors of the adhesion and
    /// slip parts (Polach 2005) must both be 1: the reduced form is not implemented, and the
    /// keys are there so that the data file states the choice.
    Polach {
        /// kA (-), must be 1.
        reduction_ka: f64,
        /// kS (-), must be 1.
        reduction_ks: f64,
    },
    /// FASTSIM ([`super::creep::fastsim`]) on `nx` elements per strip and `ny` strips.
    Fastsim {
        /// Elements per strip (>= 1).
        nx: usize,
        /// Strips (>= 1).
        ny: usize,
    },
}

/// Every setting and physical value the wheelset contact reads: the `[contact]` section of the
/// wagon data file. Every key is required and unknown keys are refused; paths are relative to
/// the `base_dir` given to [`WheelsetContactModel::new`] (the data file's directory).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSettings {
    /// SIMPACK wheel profile (`.prw`).
    pub wheel_profile: PathBuf,
    /// SIMPACK rail profile (`.prr`).
    pub rail_profile: PathBuf,
    /// Kalker's coefficient table (TOML, see `fmu-wagons/data/kalker_coefficients.toml`).
    pub kalker_table: PathBuf,
    /// Track and wheelset dimensions.
    pub track: TrackWheelset,
    /// Elastic constants, friction, V_min.
    pub material: ContactMaterial,
    /// Creep-force law.
    pub creep: CreepSettings,
    /// Contact search along the wheel profile.
    pub search: SearchSettings,
    /// Contact table range and resolution.
    pub table: TableSettings,
    /// The flanging wheel's contact at its own pose (strips and Kik-Piotrowski).
    pub band: BandSettings,
    /// Viscous damping of each loaded contact point along its normal, N s/m: the normal force
    /// is `K_H delta^1.5 + c delta'`, never below zero. Hertz alone is elastic, and the wheelset bouncing and
    /// rolling on its contacts (about 220 Hz) would otherwise ring undamped.
    pub normal_damping: f64,
}

/// The flange band's normal contact at the wheelset's own pose: the `[contact.band]` section.
///
/// Once the wheelset has shifted toward a wheel's flange by more than `handover_start`, that
/// wheel's normal contact is taken from its strips' gaps at the pose
/// ([`WheelStrips::overlap_regions`]) with Kik & Piotrowski's model on them
/// ([`KikPiotrowski`]), in place of the table's Hertz points (whose linearised approach makes a
/// wall and a fall in the root-to-flank band, |y| 6.1-6.3 mm on S1002 / UIC60, and unloads the
/// tread point early in the two-point zone before it, 4.6-5.5 mm). Between
/// `handover_start` and `handover_end` the wheelset's forces are blended from the two
/// evaluations with a C1 weight, so the force field stays continuous.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BandSettings {
    /// Lateral shift |y| (m) toward the flanging wheel where the hand-over to the strips
    /// begins.
    pub handover_start: f64,
    /// |y| (m) where the flanging wheel's contact is the strips' alone (> `handover_start`).
    pub handover_end: f64,
    /// Kik-Piotrowski's virtual-penetration factor epsilon (-), in (0, 1]: 0.55 in their paper.
    pub virtual_penetration: f64,
    /// The strips along the wheel profile.
    pub strips: StripSettings,
}

/// Most strips one wheel's overlap regions may hold in the step loop (a buffer on the stack:
/// 100 mm of profile at 0.25 mm strips).
pub const MAX_BAND_STRIPS: usize = 400;

impl ContactSettings {
    /// The settings from the `[contact]` table of a parsed wagon data file (`origin` names the
    /// file in errors).
    pub fn from_table(table: &toml::Table, origin: &str) -> Result<Self, ContactError> {
        toml::Value::Table(table.clone())
            .try_into()
            .map_err(|e: toml::de::Error| ContactError::Settings {
                origin: origin.to_string(),
                message: format!("[contact]: {e}"),
            })
    }

    /// The `[contact]` table of a TOML document (e.g. the wagon data file); `origin` names the
    /// file in errors.
    pub fn from_toml_section(text: &str, origin: &str) -> Result<Self, ContactError> {
        #[derive(Deserialize)]
        struct Doc {
            contact: toml::Value,
        }
        let settings_err = |message: String| ContactError::Settings {
            origin: origin.to_string(),
            message,
        };
        let doc: Doc = toml::from_str(text).map_err(|e| settings_err(e.to_string()))?;
        doc.contact
            .try_into()
            .map_err(|e: toml::de::Error| settings_err(format!("[contact]: {e}")))
    }
}

/// Errors of the wheelset contact. [`ContactError::FlangeClimb`] is a result (a derailment);
/// every other variant is a failure naming its input.
#[derive(Debug, thiserror::Error)]
pub enum ContactError {
    /// The wheelset's lateral shift is at or beyond the flange-climb limit of the table (the
    /// shift at which the flanging wheel's contact point has run up its flange to a contact
    /// angle of atan(mu), where Nadal's limit reaches 0; [`ContactTable::build_with_climb`]): a
    /// derailment by flange climb.
    #[error(
        "flange climb: the {wheel} wheel at y = {y} m (yaw {yaw} rad) is at or beyond the \
         flange-climb limit y = {limit} m"
    )]
    FlangeClimb {
        /// The climbing wheel.
        side: Side,
        /// Its name, "left" or "right".
        wheel: &'static str,
        /// Lateral shift of the wheelset, m.
        y: f64,
        /// Yaw, rad.
        yaw: f64,
        /// The limit at that yaw, m.
        limit: f64,
    },
    /// A pose outside the contact table.
    #[error(
        "{name} = {value} is outside the contact table [{min}, {max}] (settings [contact.table])"
    )]
    OutsideTable {
        /// The input, e.g. `pose.yaw`.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Table range.
        min: f64,
        /// Table range.
        max: f64,
    },
    /// A non-finite input.
    #[error("{name} = {value} is not finite")]
    NotFinite {
        /// The input, e.g. `pose.z`.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The creep forces or the spin balance refused their input or found no solution.
    #[error("creep forces: {0}")]
    Creep(#[from] CreepError),
    /// The normal contact failed.
    #[error("normal contact: {0}")]
    Hertz(#[from] HertzError),
    /// Bad settings (file, key).
    #[error("{origin}: {message}")]
    Settings {
        /// File (and section) of the settings.
        origin: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A profile file could not be read.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// The contact geometry could not be set up or tabulated.
    #[error("contact geometry: {0}")]
    Geometry(#[from] GeometryError),
    /// The flanging wheel's strips at the pose failed (settings [contact.band.strips]).
    #[error("flange band strips ([contact.band.strips]): {0}")]
    Strips(#[from] StripError),
    /// Kik-Piotrowski's normal contact on the strips failed.
    #[error("flange band normal contact (Kik-Piotrowski): {0}")]
    KikPiotrowski(#[from] KpError),
}

impl ContactError {
    /// Whether this is the flange-climb result (a derailment), not a failure.
    pub fn is_flange_climb(&self) -> bool {
        matches!(self, ContactError::FlangeClimb { .. })
    }
}

/// Pose of the wheelset relative to its track frame (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetPose {
    /// Lateral shift, m, left +.
    pub y: f64,
    /// Height of the wheelset centre above the plane of the rail tops, m.
    pub z: f64,
    /// Roll about x, rad, left wheel up +.
    pub roll: f64,
    /// Yaw about z, rad, nose left +.
    pub yaw: f64,
}

/// One contact point's result.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PointContact {
    /// Position relative to the wheelset centre, track axes, m (the led point at the pose).
    pub position: [f64; 3],
    /// Normal approach, m (positive: in contact).
    pub approach: f64,
    /// Vertical gap at the rigid contact pose, m (0 for the touching point).
    pub gap: f64,
    /// Contact angle of the rail normal from the track plane, rad (toward the track centre +).
    pub contact_angle: f64,
    /// Normal force, N (0 when not in contact).
    pub normal_force: f64,
    /// Contact ellipse semi-axes (a rolling, b lateral), m.
    pub semi_axes: [f64; 2],
    /// Creepages.
    pub creepages: Creepages,
    /// Creep forces on the wheel (contact frame).
    pub creep: CreepForces,
    /// Total force of the rail on the wheel at the point, track axes, N.
    pub force: [f64; 3],
    /// Spin moment about the normal, track axes, N m.
    pub spin_moment: [f64; 3],
}

/// One wheel's result.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelForces {
    /// Y: lateral force of the rail on the wheel in the track plane, perpendicular to the track,
    /// positive toward the track centre (the flanging reaction), N.
    pub lateral: f64,
    /// Q: force of the rail on the wheel normal to the track plane, N.
    pub vertical: f64,
    /// Number of loaded contact points.
    pub loaded_points: usize,
    /// The wheel's contact points (`count` valid), field side first: the table's points, or
    /// on a wheel in the flange band the Kik-Piotrowski patches (their centroids).
    pub points: [PointContact; MAX_PATCHES],
    /// Number of valid entries of `points` (loaded or not).
    pub count: usize,
}

/// The rail forces on one wheelset.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetForces {
    /// Sum of all rail-on-wheel forces, track axes (x fwd, y left, z normal to the track plane),
    /// N.
    pub force: [f64; 3],
    /// Their moment about the wheelset centre, track axes, N m (incl. spin moments).
    pub moment: [f64; 3],
    /// Per wheel, [left, right].
    pub wheels: [WheelForces; 2],
    /// Solved spin speed, rad/s (store it as the next guess).
    pub spin_speed: f64,
}

impl WheelsetForces {
    /// The step loop's share of these results (what [`WheelsetContactModel::evaluate_loads`]
    /// gives).
    pub fn loads(&self) -> WheelsetLoads {
        WheelsetLoads {
            force: self.force,
            moment: self.moment,
            wheels: self.wheels.map(|w| WheelLoads {
                lateral: w.lateral,
                vertical: w.vertical,
                loaded_points: w.loaded_points,
            }),
            spin_speed: self.spin_speed,
        }
    }
}

/// One wheel's Y and Q ([`WheelForces`] without its points).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelLoads {
    /// Y, N (as [`WheelForces::lateral`]).
    pub lateral: f64,
    /// Q, N (as [`WheelForces::vertical`]).
    pub vertical: f64,
    /// Number of loaded contact points.
    pub loaded_points: usize,
}

/// The rail forces on one wheelset as the step loop needs them: [`WheelsetForces`] without the
/// per-point details (an eighth of its size, so the step loop neither zeroes nor copies those).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetLoads {
    /// Sum of all rail-on-wheel forces, track axes, N.
    pub force: [f64; 3],
    /// Their moment about the wheelset centre, track axes, N m.
    pub moment: [f64; 3],
    /// Per wheel, [left, right].
    pub wheels: [WheelLoads; 2],
    /// Solved spin speed, rad/s (store it as the next guess).
    pub spin_speed: f64,
}

/// Everything needed to evaluate one wheelset's contact, built once at start-up from data.
#[derive(Debug, Clone)]
pub struct WheelsetContactModel {
    table: ContactTable,
    creep: CreepModel,
    nominal_radius: f64,
    normal_damping: f64,
    band: BandModel,
}

/// The flange band's contact ([`BandSettings`]): the geometry the strips are evaluated on, the
/// strips, Kik-Piotrowski's model and the hand-over range.
#[derive(Debug, Clone)]
struct BandModel {
    geometry: WheelsetGeometry,
    strips: WheelStrips,
    kp: KikPiotrowski,
    /// |y| where the hand-over begins and ends, m.
    start: f64,
    end: f64,
}

impl BandModel {
    /// The flanging wheel (left for y > 0) and its weight in the blend: 0 up to
    /// `start`, 1 from `end`, `3 t^2 - 2 t^3` between (C1: the blend adds no kink of its own;
    /// its slope adds `w' (b - a)` to the forces' stiffness, at most 1.5 / (end - start) times
    /// the two evaluations' difference).
    fn weight(&self, y: f64) -> (Side, f64) {
        let side = if y > 0.0 { Side::Left } else { Side::Right };
        (
            side,
            super::smoothstep((y.abs() - self.start) / (self.end - self.start)),
        )
    }
}

fn join(base: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

impl WheelsetContactModel {
    /// Reads the profiles and Kalker's table (paths relative to `base_dir`), checks every value
    /// and tabulates the contact geometry with Hertz's solution at each node point.
    pub fn new(settings: &ContactSettings, base_dir: &Path) -> Result<Self, ContactError> {
        let origin = "[contact]";
        let bad = |key: &str, message: String| ContactError::Settings {
            origin: origin.to_string(),
            message: format!("key `{key}`: {message}"),
        };
        let law = match settings.creep {
            CreepSettings::Polach {
                reduction_ka,
                reduction_ks,
            } => {
                for (key, v) in [
                    ("creep.reduction_ka", reduction_ka),
                    ("creep.reduction_ks", reduction_ks),
                ] {
                    if v != 1.0 {
                        return Err(bad(
                            key,
                            format!(
                                "= {v}: only 1 is implemented (Polach without reduction factors)"
                            ),
                        ));
                    }
                }
                CreepLaw::Polach
            }
            CreepSettings::Fastsim { nx, ny } => CreepLaw::Fastsim { nx, ny },
        };
        settings
            .material
            .check(&format!("{origin} material"))
            .map_err(ContactError::Creep)?;
        let wheel = read_profile(&join(base_dir, &settings.wheel_profile))?;
        let rail = read_profile(&join(base_dir, &settings.rail_profile))?;
        let geometry = WheelsetGeometry::new(&wheel, &rail, settings.track, settings.search)?;
        // the flange can hold no lateral force once its contact angle is below atan(mu)
        // (Nadal's limit reaches 0 there): the flange-climb limit of the table
        let climb_angle = settings.material.friction.atan();
        let mut table = ContactTable::build_with_climb(&geometry, settings.table, climb_angle)?;
        let modulus = ContactModulus::identical(
            settings.material.young_modulus,
            settings.material.poisson_ratio,
        )?;
        // Hertz's solution at unit load on every node point (exact root, start-up only): the
        // step loop interpolates it with the geometry
        table.set_normal_shapes(|_, p| {
            let curv = RelativeCurvatures::new(
                0.5 * (p.wheel_rolling_curvature + p.rail_rolling_curvature),
                lateral_relative_curvature(p),
            )?;
            let h = HertzShape::solve(curv, modulus)?;
            Ok::<_, HertzError>([h.a_unit, h.b_unit, h.approach_unit, h.stiffness])
        })?;
        let kalker = KalkerTable::load(&join(base_dir, &settings.kalker_table))?;
        let creep = CreepModel::new(&settings.material, &kalker, law)?;
        let b = &settings.band;
        if !(b.handover_start.is_finite() && b.handover_start > 0.0) {
            return Err(bad(
                "band.handover_start",
                format!("= {} m: must be positive and finite", b.handover_start),
            ));
        }
        if !(b.handover_end.is_finite() && b.handover_end > b.handover_start) {
            return Err(bad(
                "band.handover_end",
                format!(
                    "= {} m: must be finite and above band.handover_start = {} m",
                    b.handover_end, b.handover_start
                ),
            ));
        }
        let band = BandModel {
            strips: WheelStrips::new(&geometry, b.strips)?,
            kp: KikPiotrowski::new(modulus, b.virtual_penetration).map_err(|e| {
                bad(
                    "band.virtual_penetration",
                    format!("= {}: {e}", b.virtual_penetration),
                )
            })?,
            geometry,
            start: b.handover_start,
            end: b.handover_end,
        };
        Ok(Self {
            table,
            creep,
            nominal_radius: settings.track.nominal_radius,
            normal_damping: settings.normal_damping,
            band,
        })
    }

    /// The contact table (rigid geometry over y and yaw).
    pub fn table(&self) -> &ContactTable {
        &self.table
    }

    /// The creep model (Kalker's coefficients, G, friction, V_min, law).
    pub fn creep_model(&self) -> &CreepModel {
        &self.creep
    }

    /// The band's hand-over range in |y|, m: `(handover_start, handover_end)`.
    pub fn band_handover(&self) -> (f64, f64) {
        (self.band.start, self.band.end)
    }

    /// Rail forces on one wheelset at its own pose. In the band's hand-over
    /// ([`BandSettings`]) the totals are blended while the points are those of the evaluation
    /// with the larger weight: there the points' forces do not sum to the totals (by up to the
    /// two evaluations' difference, a few % of Q). `pose`: see [`WheelsetPose`]; `motion`: the
    /// wheelset's velocities in the track axes (yaw_rate absolute, incl. the frame's V kappa);
    /// its `yaw` and `roll` are replaced by the pose's. `spin_up_torque` = I_y a / r0 (N m);
    /// `spin_guess` (rad/s) from the last accepted step (NaN: solved cold). No allocation; O(1).
    pub fn evaluate(
        &self,
        pose: &WheelsetPose,
        motion: &WheelsetMotion,
        spin_up_torque: f64,
        spin_guess: f64,
    ) -> Result<WheelsetForces, ContactError> {
        let mut out = WheelsetForces::default();
        let loads = self.evaluate_impl(
            pose,
            motion,
            spin_up_torque,
            spin_guess,
            Some(&mut out),
            None,
        )?;
        out.force = loads.force;
        out.moment = loads.moment;
        out.spin_speed = loads.spin_speed;
        for (w, l) in out.wheels.iter_mut().zip(loads.wheels) {
            w.lateral = l.lateral;
            w.vertical = l.vertical;
            w.loaded_points = l.loaded_points;
        }
        Ok(out)
    }

    /// [`Self::evaluate`] for the step loop: the same forces, moment, Y, Q and spin speed, bit
    /// for bit (the same arithmetic in the same order), without the per-point details and from
    /// the lean table lookup ([`ContactTable::lookup_lean`]: only the fields it reads).
    pub fn evaluate_loads(
        &self,
        pose: &WheelsetPose,
        motion: &WheelsetMotion,
        spin_up_torque: f64,
        spin_guess: f64,
    ) -> Result<WheelsetLoads, ContactError> {
        self.evaluate_impl(pose, motion, spin_up_torque, spin_guess, None, None)
    }

    /// [`Self::evaluate_loads`] with the flange band's strips in `scratch` instead of buffers on
    /// the stack (about 64 kB, zeroed at every call on a wheel in the band: 16 k of its 88 k
    /// instructions, and a pass through the L1 cache). The same results bit for bit. The
    /// step loop keeps one [`BandScratch`] and passes it to every wheelset.
    pub fn evaluate_loads_in(
        &self,
        pose: &WheelsetPose,
        motion: &WheelsetMotion,
        spin_up_torque: f64,
        spin_guess: f64,
        scratch: &mut BandScratch,
    ) -> Result<WheelsetLoads, ContactError> {
        self.evaluate_impl(
            pose,
            motion,
            spin_up_torque,
            spin_guess,
            None,
            Some(scratch),
        )
    }

    /// Both evaluations: `details` receives each point's results when given (the full path);
    /// inlined into each caller, so the lean path's `None` removes the detail code.
    ///
    /// Off the flange band (|y| up to [`BandSettings::handover_start`]) every point is the
    /// table's; beyond [`BandSettings::handover_end`] the flanging wheel's are its
    /// Kik-Piotrowski patches; between, the two evaluations' forces, moments, Y, Q and spin
    /// speeds are blended by the band's weight (both satisfy the same spin balance, so the blend
    /// does too). The details there are those of the evaluation with the larger weight.
    #[inline(always)]
    fn evaluate_impl(
        &self,
        pose: &WheelsetPose,
        motion: &WheelsetMotion,
        spin_up_torque: f64,
        spin_guess: f64,
        details: Option<&mut WheelsetForces>,
        scratch: Option<&mut BandScratch>,
    ) -> Result<WheelsetLoads, ContactError> {
        let (side, w) = self.band.weight(pose.y);
        if w == 0.0 || w == 1.0 || w.is_nan() {
            // one evaluation (NaN: the pose check inside names it)
            let band = (w == 1.0).then_some(side);
            return self.evaluate_points(
                pose,
                motion,
                spin_up_torque,
                spin_guess,
                details,
                band,
                scratch,
            );
        }
        let (table_details, band_details) = if w < 0.5 {
            (details, None)
        } else {
            (None, details)
        };
        let a = self.evaluate_points(
            pose,
            motion,
            spin_up_torque,
            spin_guess,
            table_details,
            None,
            None,
        )?;
        let b = self.evaluate_points(
            pose,
            motion,
            spin_up_torque,
            spin_guess,
            band_details,
            Some(side),
            scratch,
        )?;
        let mix = |x: f64, y: f64| x + w * (y - x);
        let mut out = WheelsetLoads {
            force: std::array::from_fn(|j| mix(a.force[j], b.force[j])),
            moment: std::array::from_fn(|j| mix(a.moment[j], b.moment[j])),
            wheels: a.wheels,
            spin_speed: mix(a.spin_speed, b.spin_speed),
        };
        for (o, (wa, wb)) in out.wheels.iter_mut().zip(a.wheels.iter().zip(&b.wheels)) {
            o.lateral = mix(wa.lateral, wb.lateral);
            o.vertical = mix(wa.vertical, wb.vertical);
            o.loaded_points = if w < 0.5 {
                wa.loaded_points
            } else {
                wb.loaded_points
            };
        }
        Ok(out)
    }

    /// One evaluation: every wheel's points from the table, but the `band` wheel's (if any)
    /// from its strips at the pose with Kik-Piotrowski.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn evaluate_points(
        &self,
        pose: &WheelsetPose,
        motion: &WheelsetMotion,
        spin_up_torque: f64,
        spin_guess: f64,
        mut details: Option<&mut WheelsetForces>,
        band: Option<Side>,
        mut scratch: Option<&mut BandScratch>,
    ) -> Result<WheelsetLoads, ContactError> {
        for (name, value) in [
            ("pose.y", pose.y),
            ("pose.z", pose.z),
            ("pose.roll", pose.roll),
            ("pose.yaw", pose.yaw),
            ("spin_up_torque", spin_up_torque),
        ] {
            if !value.is_finite() {
                return Err(ContactError::NotFinite { name, value });
            }
        }
        let motion = WheelsetMotion {
            yaw: pose.yaw,
            roll: pose.roll,
            ..*motion
        };
        check_motion(&motion)?;
        let c = self.lookup(pose.y, pose.yaw, details.is_some())?;
        let mut out = WheelsetLoads::default();
        let mut kin = [ContactPointKinematics {
            side: WheelSide::Left,
            lateral_position: 0.0,
            rolling_radius: self.nominal_radius,
            contact_angle: 0.0,
            lead_angle: 0.0,
            semi_axes: [0.0; 2],
            normal_force: 0.0,
        }; MAX_POINTS];
        // each loaded point's contact frame and position in the wheelset axes (computed once)
        let mut geometry = [(
            ContactFrame {
                t1: [0.0; 3],
                t2: [0.0; 3],
                n: [0.0; 3],
            },
            [0.0; 3],
        ); MAX_POINTS];
        // (wheel index, point index) of each loaded point
        let mut owner = [(0usize, 0usize); MAX_POINTS];
        let mut n_loaded = 0;
        let change = c.pose_change(pose.z, pose.roll);
        // wheelset axes -> track axes, R = Rz(yaw) Rx(roll), its trigonometry once
        let (sp, cp) = crate::angle::sin_cos(pose.yaw);
        let (sr, cr) = crate::angle::sin_cos(pose.roll);
        let to_track = |v: [f64; 3]| {
            let w = [v[0], cr * v[1] - sr * v[2], sr * v[1] + cr * v[2]];
            [cp * w[0] - sp * w[1], sp * w[0] + cp * w[1], w[2]]
        };
        // A loaded point's contact frame and position, and its normal force: the elastic one
        // (`normal_force` of `k`) plus the normal damping from the approach rate, the velocity
        // of the wheelset's point across the rail (y, z: motion along the uniform rail changes
        // no approach), never below zero.
        let damped = |k: &ContactPointKinematics| {
            let (frame, position) = k.frame_and_position();
            let rho = to_track(position);
            let nrm = to_track(frame.n);
            let vy = motion.lateral_velocity + motion.yaw_rate * rho[0] - motion.roll_rate * rho[2];
            let vz = motion.vertical_velocity + motion.roll_rate * rho[1];
            let approach_rate = -(vy * nrm[1] + vz * nrm[2]);
            let normal = (k.normal_force + self.normal_damping * approach_rate).max(0.0);
            ((frame, position), normal)
        };
        for (w, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            let wheel = c.wheel(side);
            let wside = WheelSide::from(side);
            if band == Some(side) {
                let patches =
                    self.band_wheel(side, pose, wheel.points(), scratch.as_deref_mut())?;
                if let Some(d) = details.as_deref_mut() {
                    d.wheels[w].count = patches.len;
                }
                for (k, q) in patches.items[..patches.len].iter().enumerate() {
                    kin[n_loaded] = q.kinematics;
                    let normal;
                    (geometry[n_loaded], normal) = damped(&kin[n_loaded]);
                    kin[n_loaded].normal_force = normal;
                    owner[n_loaded] = (w, k);
                    if let Some(d) = details.as_deref_mut() {
                        let slot = &mut d.wheels[w].points[k];
                        slot.approach = q.penetration;
                        slot.gap = 0.0;
                        slot.contact_angle = q.contact_angle;
                        slot.normal_force = normal;
                        slot.semi_axes = q.kinematics.semi_axes;
                    }
                    n_loaded += 1;
                }
                continue;
            }
            if let Some(d) = details.as_deref_mut() {
                d.wheels[w].count = wheel.count;
            }
            for (k, p) in wheel.points().iter().enumerate() {
                let approach = c.approach_after(side, p, &change);
                if let Some(d) = details.as_deref_mut() {
                    let slot = &mut d.wheels[w].points[k];
                    slot.approach = approach;
                    slot.gap = p.gap;
                    slot.contact_angle = p.contact_angle;
                }
                if approach.is_nan() {
                    return Err(ContactError::NotFinite {
                        name: "normal approach",
                        value: approach,
                    });
                }
                if approach <= 0.0 {
                    continue;
                }
                let [a_unit, b_unit, approach_unit, stiffness] = p.normal_shape;
                let h = HertzShape {
                    a_unit,
                    b_unit,
                    approach_unit,
                    stiffness,
                }
                .at_penetration(approach);
                kin[n_loaded] = ContactPointKinematics {
                    side: wside,
                    lateral_position: p.axle_lateral_position,
                    rolling_radius: p.rolling_radius,
                    contact_angle: p.axle_contact_angle,
                    lead_angle: p.lead_angle,
                    semi_axes: [h.a, h.b],
                    normal_force: h.normal_force,
                };
                let normal;
                (geometry[n_loaded], normal) = damped(&kin[n_loaded]);
                kin[n_loaded].normal_force = normal;
                owner[n_loaded] = (w, k);
                if let Some(d) = details.as_deref_mut() {
                    let slot = &mut d.wheels[w].points[k];
                    slot.normal_force = normal;
                    slot.semi_axes = [h.a, h.b];
                }
                n_loaded += 1;
            }
        }
        if n_loaded == 0 {
            // The wheelset is in the air: no force, the spin keeps its speed.
            out.spin_speed = if spin_guess.is_finite() {
                spin_guess
            } else {
                motion.forward_speed / self.nominal_radius
            };
            return Ok(out);
        }
        let mut pf = [PointForces::default(); MAX_POINTS];
        // the motion's yaw and roll are the pose's: their trigonometry as computed above
        let trig = AttitudeTrig {
            roll: (sr, cr),
            yaw: (sp, cp),
        };
        let sol = solve_spin_speed_near_with(
            &kin[..n_loaded],
            &geometry[..n_loaded],
            &trig,
            &motion,
            spin_up_torque,
            &self.creep,
            spin_guess,
            &mut pf[..n_loaded],
        )?;
        out.spin_speed = sol.spin_speed;
        for i in 0..n_loaded {
            let (w, k) = owner[i];
            // N n + fx t1 + fy t2 and the spin moment mz n (as `resultant_in_track`)
            let (fr, rho) = &geometry[i];
            let (q, cf) = (kin[i].normal_force, pf[i].forces);
            let fw: [f64; 3] =
                std::array::from_fn(|j| q * fr.n[j] + cf.fx * fr.t1[j] + cf.fy * fr.t2[j]);
            let force = to_track(fw);
            let n = to_track(fr.n);
            let spin_moment = [cf.mz * n[0], cf.mz * n[1], cf.mz * n[2]];
            let position = to_track(*rho);
            let m = cross(position, force);
            for j in 0..3 {
                out.force[j] += force[j];
                out.moment[j] += m[j] + spin_moment[j];
            }
            let wheel = &mut out.wheels[w];
            wheel.loaded_points += 1;
            wheel.vertical += force[2];
            // toward the track centre: -y on the left wheel, +y on the right
            wheel.lateral += if w == 0 { -force[1] } else { force[1] };
            if let Some(d) = details.as_deref_mut() {
                let slot = &mut d.wheels[w].points[k];
                slot.position = position;
                slot.creepages = pf[i].creepages;
                slot.creep = pf[i].forces;
                slot.force = force;
                slot.spin_moment = spin_moment;
            }
        }
        Ok(out)
    }

    /// The `side` wheel's Kik-Piotrowski patches at `pose`, its strips' overlap regions seeded
    /// by the table's points `seeds` there. Each patch becomes a contact point at its
    /// force-weighted centroid (the strips' point and radius interpolated there, so it moves
    /// continuously), its normal force and contact angle the resultant of its strips' forces
    /// along their rail normals, with the patch's equivalent ellipse (`kinematics.normal_force`
    /// elastic; the caller adds the damping). No allocation: the
    /// strips live in `scratch`, or without one in buffers of [`MAX_BAND_STRIPS`] on the stack
    /// ([`Self::band_wheel_on_stack`]).
    #[inline(never)]
    fn band_wheel(
        &self,
        side: Side,
        pose: &WheelsetPose,
        seeds: &[super::geometry::LeanPoint],
        scratch: Option<&mut BandScratch>,
    ) -> Result<BandPatches, ContactError> {
        match scratch {
            Some(b) => self.band_patches(
                side,
                pose,
                seeds,
                &mut b.strips,
                [
                    &mut b.centre,
                    &mut b.width,
                    &mut b.overlap,
                    &mut b.curvature,
                    &mut b.share,
                ],
            ),
            None => self.band_wheel_on_stack(side, pose, seeds),
        }
    }

    /// [`Self::band_wheel`] in buffers on the stack (about 64 kB, zeroed per call), in its own
    /// frame so that the scratch path's frame stays small.
    #[inline(never)]
    fn band_wheel_on_stack(
        &self,
        side: Side,
        pose: &WheelsetPose,
        seeds: &[super::geometry::LeanPoint],
    ) -> Result<BandPatches, ContactError> {
        let mut strips = [StripAtPose::default(); MAX_BAND_STRIPS];
        let mut columns = [[0.0; MAX_BAND_STRIPS]; 5];
        let [c, w, o, k, f] = &mut columns;
        self.band_patches(side, pose, seeds, &mut strips, [c, w, o, k, f])
    }

    /// [`Self::band_wheel`] in the given buffers: the strips (at least as long as the regions
    /// need) and Kik-Piotrowski's columns (centre, width, overlap, rolling curvature, force
    /// share; as long as the strips). Their contents on entry do not matter.
    #[inline(always)]
    fn band_patches(
        &self,
        side: Side,
        pose: &WheelsetPose,
        seeds: &[super::geometry::LeanPoint],
        strips: &mut [StripAtPose],
        [centre, width, overlap, curvature, share]: [&mut [f64]; 5],
    ) -> Result<BandPatches, ContactError> {
        let b = &self.band;
        let mut seed = [0.0; 2];
        let n_seeds = seeds.len().min(2);
        for (s, p) in seed.iter_mut().zip(seeds) {
            *s = p.s_wheel;
        }
        let n = b.strips.overlap_regions(
            &b.geometry,
            side,
            pose.y,
            pose.yaw,
            pose.z,
            pose.roll,
            &seed[..n_seeds],
            strips,
        )?;
        let strips = &strips[..n];
        for (j, q) in strips.iter().enumerate() {
            centre[j] = q.arc;
            width[j] = q.width;
            overlap[j] = q.overlap;
            curvature[j] = q.rolling_curvature;
        }
        let patches: KpPatches = b.kp.solve(
            &Strips {
                centre: &centre[..n],
                width: &width[..n],
                overlap: &overlap[..n],
                rolling_curvature: &curvature[..n],
            },
            &mut share[..n],
        )?;
        let wside = WheelSide::from(side);
        let attitude = WheelsetMotion {
            yaw: pose.yaw,
            roll: pose.roll,
            ..Default::default()
        };
        let mut out = BandPatches::default();
        for patch in patches.as_slice() {
            if patch.normal_force <= 0.0 {
                continue;
            }
            // the two strips around the centroid (adjacent: a patch's strips are contiguous)
            let range = patch.contact_strips();
            let mut j = range.start;
            while j + 2 < range.end && centre[j + 1] < patch.centroid {
                j += 1;
            }
            let (p0, p1) = if j + 1 < range.end {
                (&strips[j], &strips[j + 1])
            } else {
                (&strips[j], &strips[j])
            };
            let t = if p1.arc > p0.arc {
                ((patch.centroid - p0.arc) / (p1.arc - p0.arc)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let lerp = |a: f64, b: f64| a + t * (b - a);
            let rho: [f64; 3] = std::array::from_fn(|i| lerp(p0.rho[i], p1.rho[i]));
            // the patch's force is the sum of its strips' forces along their own normals
            // (the rail's, in the track's cross-section): its direction and size, the point
            // staying at the centroid on the surface
            let (mut lateral, mut vertical) = (0.0, 0.0);
            for (q, f) in strips[range.clone()].iter().zip(&share[range.clone()]) {
                let [sd, cd] = q.rail_normal;
                lateral += f * sd;
                vertical += f * cd;
            }
            let contact_angle = lateral.atan2(vertical);
            let normal_force = lateral.hypot(vertical);
            let (lateral_position, lead_angle, axle_contact_angle) =
                super::creep::wheel_point_angles(wside, &attitude, rho, contact_angle);
            out.items[out.len] = BandPatch {
                kinematics: ContactPointKinematics {
                    side: wside,
                    lateral_position,
                    rolling_radius: lerp(p0.rolling_radius, p1.rolling_radius),
                    contact_angle: axle_contact_angle,
                    lead_angle,
                    semi_axes: [patch.ellipse.a, patch.ellipse.b],
                    normal_force,
                },
                contact_angle,
                penetration: patch.penetration,
            };
            out.len += 1;
        }
        Ok(out)
    }

    /// Viscous normal damping per contact point, N s/m.
    pub fn normal_damping(&self) -> f64 {
        self.normal_damping
    }

    /// The rigid contact geometry at (y, yaw): the table's errors with the pose's names. `full`:
    /// from the full lookup (every field interpolated, then the step loop's taken), else the
    /// lean one (only those fields; the same values bit for bit, which a test checks).
    #[inline(always)]
    fn lookup(&self, y: f64, yaw: f64, full: bool) -> Result<LeanContact, ContactError> {
        let name = |n: &'static str| if n == "y" { "pose.y" } else { "pose.yaw" };
        let c = if full {
            self.table.lookup(y, yaw).map(|c| LeanContact::from(&c))
        } else {
            self.table.lookup_lean(y, yaw)
        };
        c.map_err(|e| match e {
            LookupError::NotFinite { name: n, value } => ContactError::NotFinite {
                name: name(n),
                value,
            },
            LookupError::OutsideTable {
                name: n,
                value,
                min,
                max,
            } => ContactError::OutsideTable {
                name: name(n),
                value,
                min,
                max,
            },
            LookupError::FlangeClimb {
                side,
                y,
                yaw,
                limit,
            } => ContactError::FlangeClimb {
                side,
                wheel: side.name(),
                y,
                yaw,
                limit,
            },
        })
    }
}

/// Working memory of the flange band's evaluation (one wheel's strips and Kik-Piotrowski's
/// columns, [`MAX_BAND_STRIPS`] each), allocated once by [`BandScratch::new`] and reused by
/// [`WheelsetContactModel::evaluate_loads_in`]; what it holds between calls does not matter.
#[derive(Debug, Clone)]
pub struct BandScratch {
    strips: Vec<StripAtPose>,
    centre: Vec<f64>,
    width: Vec<f64>,
    overlap: Vec<f64>,
    curvature: Vec<f64>,
    share: Vec<f64>,
}

impl BandScratch {
    /// Buffers for [`MAX_BAND_STRIPS`] strips (allocates; once, at start-up).
    pub fn new() -> Self {
        let column = || vec![0.0; MAX_BAND_STRIPS];
        Self {
            strips: vec![StripAtPose::default(); MAX_BAND_STRIPS],
            centre: column(),
            width: column(),
            overlap: column(),
            curvature: column(),
            share: column(),
        }
    }
}

impl Default for BandScratch {
    fn default() -> Self {
        Self::new()
    }
}

/// One Kik-Piotrowski patch of a wheel in the flange band as a contact point.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BandPatch {
    /// At the patch's centroid, with its equivalent ellipse and elastic normal force.
    kinematics: ContactPointKinematics,
    /// Track-frame contact angle of the patch's resultant normal force, rad.
    contact_angle: f64,
    /// The patch's penetration (deepest overlap), m.
    penetration: f64,
}

/// The loaded patches of one wheel, in profile order (field side first).
#[derive(Debug, Clone, Copy, PartialEq)]
struct BandPatches {
    len: usize,
    items: [BandPatch; MAX_PATCHES],
}

impl Default for BandPatches {
    fn default() -> Self {
        let none = BandPatch {
            kinematics: ContactPointKinematics {
                side: WheelSide::Left,
                lateral_position: 0.0,
                rolling_radius: 0.0,
                contact_angle: 0.0,
                lead_angle: 0.0,
                semi_axes: [0.0; 2],
                normal_force: 0.0,
            },
            contact_angle: 0.0,
            penetration: 0.0,
        };
        Self {
            len: 0,
            items: [none; MAX_PATCHES],
        }
    }
}

/// The lateral relative curvature the Hertz ellipse of a point uses (1/m): the local one,
/// `(k_wheel + k_rail) / 2`, but at least half the point's width curvature,
/// `max(B_local, B_w / 2)` ([`super::geometry::ContactPoint::width_curvature`]). A parabola of
/// curvature `B_w / 2` gives a Hertz half-width equal to the half-width of the band where the
/// undeformed profiles overlap at the reference depth, so the ellipse is never wider than that
/// band: this bounds the nearly flat points (the tread near the taping line) and replaces a
/// zero or negative local curvature (conformal contact, e.g. the flange root on the gauge
/// corner) with the gap function's own width, continuously.
pub fn lateral_relative_curvature(p: &super::geometry::ContactPoint) -> f64 {
    (0.5 * (p.wheel_lateral_curvature + p.rail_lateral_curvature)).max(0.5 * p.width_curvature)
}

fn cross(u: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}
