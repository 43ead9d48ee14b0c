//! The wagon data file (`resources/wagon.toml`): bodies, geometry and every force element's data
//! of one wagon on two three-piece bogies.
//!
//! Every physical value comes from the file: a missing key is an error, an unknown key is an
//! error, and an unphysical value (a negative mass, a non-positive stiffness, ...) is refused.
//! Every error names the file, the key and, where it is known, the line. Units are SI (kg, m, s,
//! N); angles are in degrees where the key ends in `_deg`. Axes: x forward, y left, z up; heights
//! above the top of rail.
//!
//! Not here: the route, the initial position and speed and the draft-gear characteristic, which
//! come from the train scenario (`fmu_ltd::scenario`). Two sections belong to other parts of the
//! model and are kept as raw TOML tables until those parts type them: `[contact]` and `[solver]`.

use std::fmt;
use std::path::Path;

use nalgebra::Vector3;
use serde::Deserialize;

/// An error in the wagon data file: which file, which key, which line, what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct WagonDataError {
    /// The file (or other origin) of the text.
    pub file: String,
    /// The dotted key (`bolster.mass`); empty when the error is not about one key.
    pub key: String,
    /// 1-based line of the key or of the error, 0 when unknown.
    pub line: usize,
    /// What is wrong (with the value where it matters).
    pub message: String,
}

impl fmt::Display for WagonDataError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
        }
        if !self.key.is_empty() {
            write!(f, ": key `{}`", self.key)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for WagonDataError {}

/// One wagon as the data file states it.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WagonData {
    pub carbody: CarbodyData,
    pub bolster: BodyData,
    pub side_frame: BodyData,
    pub wheelset: WheelsetData,
    pub geometry: GeometryData,
    pub adapter_pad: AdapterPadData,
    pub spring_nest: SpringNestData,
    pub friction_wedge: FrictionWedgeData,
    pub bolster_gib: BolsterGibData,
    pub centre_plate: CentrePlateData,
    pub side_bearing: SideBearingData,
    pub draft_gear: DraftGearGeometry,
    /// Wheel-rail contact settings: keys defined by the contact model (raw until typed there).
    pub contact: toml::Table,
    /// Integrator settings: keys defined by the integrator (raw until typed there).
    pub solver: toml::Table,
}

/// The loaded carbody.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CarbodyData {
    /// Mass, kg (carbody with its load).
    pub mass: f64,
    /// Box length, width and height, m (the basis of the inertia estimate).
    pub box_length: f64,
    pub box_width: f64,
    pub box_height: f64,
    /// Centre of gravity above rail, m.
    pub cg_height: f64,
    /// Principal moments of inertia about the c.g., about (x, y, z), kg m^2.
    pub inertia: [f64; 3],
}

/// A rigid body of the bogie (bolster, side frame).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BodyData {
    /// Mass, kg.
    pub mass: f64,
    /// Principal moments of inertia about the c.g., about (x, y, z), kg m^2.
    pub inertia: [f64; 3],
    /// Centre of gravity above rail, m.
    pub cg_height: f64,
}

/// The wheelset (its c.g. at the axle centre, `rolling_radius` above rail).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WheelsetData {
    /// Mass, kg.
    pub mass: f64,
    /// Principal moments of inertia about (x, y, z), kg m^2; y is the spin axis.
    pub inertia: [f64; 3],
    /// Nominal rolling radius, m.
    pub rolling_radius: f64,
}

/// Positions of the attachment points (m). Longitudinal offsets of bogie items are from the
/// bogie centre, of carbody items from the carbody centre; heights above rail.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeometryData {
    /// Bogie centres at +- this from the carbody centre.
    pub bogie_centre_offset: f64,
    /// Distance between the axles of a bogie.
    pub wheelbase: f64,
    /// Lateral distance between the side frames (journals, pads, nests, wedges, gibs at +- half).
    pub journal_lateral_spacing: f64,
    /// Height of the spring nest's seat on the side frame.
    pub spring_seat_height: f64,
    /// Wedges at +- this from the bogie centre.
    pub wedge_longitudinal_offset: f64,
    /// Height of the centre of the wedge's column face.
    pub wedge_contact_height: f64,
    /// Height of the bolster gibs.
    pub gib_height: f64,
    /// Height of the centre plate's bearing surface.
    pub centre_plate_height: f64,
    /// Side bearings at +- this laterally from the bogie centre.
    pub side_bearing_lateral_offset: f64,
    /// Height of the side bearings.
    pub side_bearing_height: f64,
    /// Coupler pivots at +- this from the carbody centre, on its centreline.
    pub coupler_pivot_offset: f64,
    /// Height of the coupler pivots.
    pub coupler_pivot_height: f64,
    /// Coupler faces at +- this from the carbody centre.
    pub coupler_face_offset: f64,
}

/// One elastomer adapter pad (per axle box) with its pedestal stops.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AdapterPadData {
    /// Stiffness (x, y, z), N/m.
    pub stiffness: [f64; 3],
    /// Fraction of critical damping of the wheelset-on-pads mode, per direction.
    pub damping_ratio: f64,
    /// Pad travel before the pedestal stop closes, (longitudinal, lateral), m.
    pub stop_clearance: [f64; 2],
    /// Stiffness of a closed pedestal stop, N/m.
    pub stop_stiffness: f64,
}

/// The load spring nest of one side.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SpringNestData {
    /// Number of load coils.
    pub coils: u32,
    /// Vertical stiffness of one coil, N/m.
    pub coil_vertical_stiffness: f64,
    /// Lateral and longitudinal (shear) stiffness of one coil, N/m.
    pub coil_shear_stiffness: f64,
}

/// One Ride Control friction wedge (massless) with its control spring.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FrictionWedgeData {
    /// Wedges per side (one in front of, one behind the nest).
    pub wedges_per_side: u32,
    /// Angle of the slope face from the vertical column face, deg.
    pub slope_angle_deg: f64,
    /// Control spring stiffness, N/m.
    pub control_spring_stiffness: f64,
    /// Control spring free length, m.
    pub control_spring_free_length: f64,
    /// Control spring installed length, m (free - installed = its preload compression).
    pub control_spring_installed_length: f64,
    /// Friction coefficient wedge - side-frame column.
    pub column_friction: f64,
    /// Friction coefficient wedge - bolster slope.
    pub slope_friction: f64,
    /// Stick stiffness of both friction faces, N/m.
    pub stick_stiffness: f64,
    /// Lumped normal stiffness of the column face, N/m.
    pub column_normal_stiffness: f64,
}

/// The bolster gibs of one side (lateral stops bolster - side frame).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BolsterGibData {
    /// Free lateral play each side, m.
    pub clearance: f64,
    /// Stiffness once engaged, N/m.
    pub stiffness: f64,
}

/// The centre plate (carbody on bolster).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CentrePlateData {
    /// Bowl diameter, m (the ring support acts at its rim).
    pub bowl_diameter: f64,
    /// Total vertical stiffness of the ring, N/m.
    pub vertical_stiffness: f64,
    /// Radial play of the plate in the bowl, m.
    pub rim_clearance: f64,
    /// Lateral / longitudinal stiffness beyond the rim clearance, N/m.
    pub rim_stiffness: f64,
    /// Friction coefficient of the plate in its bowl (yaw torque and horizontal sliding).
    pub yaw_friction: f64,
    /// Stick stiffness of the yaw friction slider, N m/rad.
    pub yaw_stick_stiffness: f64,
    /// Stick stiffness of the plate's horizontal sliding friction (same coefficient), N/m.
    pub horizontal_stick_stiffness: f64,
}

/// One roller side bearing.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SideBearingData {
    /// Vertical clearance, m.
    pub gap: f64,
    /// Stiffness once closed (compression only), N/m.
    pub stiffness: f64,
}

/// The geometry of the draft gear between adjacent wagons (its characteristic is the LTD's).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DraftGearGeometry {
    /// Distance between adjacent coupler pivots with the gear at its neutral point, m.
    pub neutral_pivot_length: f64,
}

impl WagonData {
    /// The shipped data file, `fmu-wagons/resources/wagon.toml`.
    pub fn shipped_path() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/wagon.toml")
    }

    /// Read, parse and check a wagon data file.
    pub fn load(path: &Path) -> Result<WagonData, WagonDataError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| WagonDataError {
            file: file.clone(),
            key: String::new(),
            line: 0,
            message: format!("cannot read the wagon data file: {e}"),
        })?;
        WagonData::parse(&text, &file)
    }

    /// Parse and check wagon data text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<WagonData, WagonDataError> {
        let data: WagonData = toml::from_str(text).map_err(|e| toml_error(&e, text, file))?;
        data.validate(text, file)?;
        Ok(data)
    }

    /// Gross mass of the wagon: carbody + 2 bolsters + 4 side frames + 4 wheelsets, kg.
    pub fn gross_mass(&self) -> f64 {
        self.carbody.mass
            + 2.0 * self.bolster.mass
            + 4.0 * self.side_frame.mass
            + 4.0 * self.wheelset.mass
    }

    /// The wagon's rotating-mass allowance 4 I_y / r0^2 (wheelset spin inertia seen by the
    /// longitudinal motion), kg.
    pub fn rotating_mass(&self) -> f64 {
        4.0 * self.wheelset.inertia[1] / self.wheelset.rolling_radius.powi(2)
    }

    /// Check every value; the first error is returned. `text` locates the key's line.
    fn validate(&self, text: &str, file: &str) -> Result<(), WagonDataError> {
        let err = |key: &str, message: String| WagonDataError {
            file: file.to_string(),
            key: key.to_string(),
            line: key_line(text, key),
            message,
        };
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(err(key, format!("{v} must be a finite number > 0")))
            }
        };
        let non_negative = |key: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(err(key, format!("{v} must be a finite number >= 0")))
            }
        };
        let positive3 = |key: &str, v: &[f64]| {
            for (i, x) in v.iter().enumerate() {
                if !(x.is_finite() && *x > 0.0) {
                    return Err(err(
                        key,
                        format!("component {i} = {x} must be a finite number > 0"),
                    ));
                }
            }
            Ok(())
        };
        // A body's principal inertias must satisfy the triangle inequality (a real mass
        // distribution has I_a <= I_b + I_c).
        let inertia = |key: &str, i: &[f64; 3]| {
            positive3(key, i)?;
            for k in 0..3 {
                let (a, b) = (i[(k + 1) % 3], i[(k + 2) % 3]);
                if i[k] > (a + b) * (1.0 + 1e-9) {
                    return Err(err(
                        key,
                        format!(
                            "component {k} = {} exceeds the sum of the other two ({}): no rigid body has these inertias",
                            i[k],
                            a + b
                        ),
                    ));
                }
            }
            Ok(())
        };

        let c = &self.carbody;
        positive("carbody.mass", c.mass)?;
        positive("carbody.box_length", c.box_length)?;
        positive("carbody.box_width", c.box_width)?;
        positive("carbody.box_height", c.box_height)?;
        positive("carbody.cg_height", c.cg_height)?;
        inertia("carbody.inertia", &c.inertia)?;
        for (name, b) in [("bolster", &self.bolster), ("side_frame", &self.side_frame)] {
            positive(&format!("{name}.mass"), b.mass)?;
            inertia(&format!("{name}.inertia"), &b.inertia)?;
            positive(&format!("{name}.cg_height"), b.cg_height)?;
        }
        let w = &self.wheelset;
        positive("wheelset.mass", w.mass)?;
        inertia("wheelset.inertia", &w.inertia)?;
        positive("wheelset.rolling_radius", w.rolling_radius)?;

        let g = &self.geometry;
        for (key, v) in [
            ("geometry.bogie_centre_offset", g.bogie_centre_offset),
            ("geometry.wheelbase", g.wheelbase),
            (
                "geometry.journal_lateral_spacing",
                g.journal_lateral_spacing,
            ),
            ("geometry.spring_seat_height", g.spring_seat_height),
            (
                "geometry.wedge_longitudinal_offset",
                g.wedge_longitudinal_offset,
            ),
            ("geometry.wedge_contact_height", g.wedge_contact_height),
            ("geometry.gib_height", g.gib_height),
            ("geometry.centre_plate_height", g.centre_plate_height),
            (
                "geometry.side_bearing_lateral_offset",
                g.side_bearing_lateral_offset,
            ),
            ("geometry.side_bearing_height", g.side_bearing_height),
            ("geometry.coupler_pivot_offset", g.coupler_pivot_offset),
            ("geometry.coupler_pivot_height", g.coupler_pivot_height),
            ("geometry.coupler_face_offset", g.coupler_face_offset),
        ] {
            positive(key, v)?;
        }
        if g.wheelbase / 2.0 >= g.bogie_centre_offset {
            return Err(err(
                "geometry.wheelbase",
                format!(
                    "{}: the two bogies' wheelsets overlap (wheelbase / 2 >= bogie_centre_offset {})",
                    g.wheelbase, g.bogie_centre_offset
                ),
            ));
        }
        if g.bogie_centre_offset >= g.coupler_pivot_offset {
            return Err(err(
                "geometry.bogie_centre_offset",
                format!(
                    "{}: the bogie centres must lie between the coupler pivots (+-{})",
                    g.bogie_centre_offset, g.coupler_pivot_offset
                ),
            ));
        }
        if g.coupler_pivot_offset >= g.coupler_face_offset {
            return Err(err(
                "geometry.coupler_pivot_offset",
                format!(
                    "{}: the coupler pivot must lie inside the coupler face (+-{})",
                    g.coupler_pivot_offset, g.coupler_face_offset
                ),
            ));
        }
        if g.side_bearing_lateral_offset >= g.journal_lateral_spacing / 2.0 {
            return Err(err(
                "geometry.side_bearing_lateral_offset",
                format!(
                    "{}: the side bearings must lie on the bolster, inside the side frames (+-{})",
                    g.side_bearing_lateral_offset,
                    g.journal_lateral_spacing / 2.0
                ),
            ));
        }

        let p = &self.adapter_pad;
        positive3("adapter_pad.stiffness", &p.stiffness)?;
        non_negative("adapter_pad.damping_ratio", p.damping_ratio)?;
        positive3("adapter_pad.stop_clearance", &p.stop_clearance)?;
        positive("adapter_pad.stop_stiffness", p.stop_stiffness)?;

        let n = &self.spring_nest;
        if n.coils == 0 {
            return Err(err("spring_nest.coils", "0 must be >= 1".into()));
        }
        positive(
            "spring_nest.coil_vertical_stiffness",
            n.coil_vertical_stiffness,
        )?;
        positive("spring_nest.coil_shear_stiffness", n.coil_shear_stiffness)?;

        let f = &self.friction_wedge;
        if f.wedges_per_side != 2 {
            return Err(err(
                "friction_wedge.wedges_per_side",
                format!(
                    "{}: the model places one wedge ahead of and one behind each nest, so 2",
                    f.wedges_per_side
                ),
            ));
        }
        if !(f.slope_angle_deg.is_finite() && f.slope_angle_deg > 0.0 && f.slope_angle_deg < 90.0) {
            return Err(err(
                "friction_wedge.slope_angle_deg",
                format!(
                    "{} must lie strictly between 0 and 90 deg",
                    f.slope_angle_deg
                ),
            ));
        }
        positive(
            "friction_wedge.control_spring_stiffness",
            f.control_spring_stiffness,
        )?;
        positive(
            "friction_wedge.control_spring_free_length",
            f.control_spring_free_length,
        )?;
        positive(
            "friction_wedge.control_spring_installed_length",
            f.control_spring_installed_length,
        )?;
        if f.control_spring_installed_length >= f.control_spring_free_length {
            return Err(err(
                "friction_wedge.control_spring_installed_length",
                format!(
                    "{} must be shorter than the free length {} (the control spring is preloaded)",
                    f.control_spring_installed_length, f.control_spring_free_length
                ),
            ));
        }
        non_negative("friction_wedge.column_friction", f.column_friction)?;
        non_negative("friction_wedge.slope_friction", f.slope_friction)?;
        positive("friction_wedge.stick_stiffness", f.stick_stiffness)?;
        positive(
            "friction_wedge.column_normal_stiffness",
            f.column_normal_stiffness,
        )?;
        let theta = f.slope_angle_deg.to_radians();
        let phi_s = f.slope_friction.atan();
        if phi_s >= theta {
            return Err(err(
                "friction_wedge.slope_friction",
                format!(
                    "{}: its friction angle {:.2} deg reaches the slope angle {} deg, the wedge would lock in its pocket",
                    f.slope_friction,
                    phi_s.to_degrees(),
                    f.slope_angle_deg
                ),
            ));
        }
        if f.column_friction / (theta + phi_s).tan() >= 1.0 {
            return Err(err(
                "friction_wedge.column_friction",
                format!(
                    "{}: mu_c cot(slope angle + slope friction angle) >= 1, the wedge would jam on the downstroke",
                    f.column_friction
                ),
            ));
        }

        let gib = &self.bolster_gib;
        non_negative("bolster_gib.clearance", gib.clearance)?;
        positive("bolster_gib.stiffness", gib.stiffness)?;

        let cp = &self.centre_plate;
        positive("centre_plate.bowl_diameter", cp.bowl_diameter)?;
        positive("centre_plate.vertical_stiffness", cp.vertical_stiffness)?;
        non_negative("centre_plate.rim_clearance", cp.rim_clearance)?;
        positive("centre_plate.rim_stiffness", cp.rim_stiffness)?;
        non_negative("centre_plate.yaw_friction", cp.yaw_friction)?;
        positive("centre_plate.yaw_stick_stiffness", cp.yaw_stick_stiffness)?;
        positive(
            "centre_plate.horizontal_stick_stiffness",
            cp.horizontal_stick_stiffness,
        )?;

        let sb = &self.side_bearing;
        non_negative("side_bearing.gap", sb.gap)?;
        positive("side_bearing.stiffness", sb.stiffness)?;

        positive(
            "draft_gear.neutral_pivot_length",
            self.draft_gear.neutral_pivot_length,
        )?;
        Ok(())
    }
}

/// Converts a `[f64; 3]` of the file to a vector.
pub fn vector(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// A toml/serde error as a [`WagonDataError`]: the line from toml's span, and for a missing or
/// unknown field the dotted key (the table is the last header at or before that line).
fn toml_error(e: &toml::de::Error, text: &str, file: &str) -> WagonDataError {
    let line = e
        .span()
        .map(|sp| text[..sp.start.min(text.len())].matches('\n').count() + 1)
        .unwrap_or(0);
    let message = e.message().trim().to_string();
    let field = ["missing field `", "unknown field `"]
        .iter()
        .find_map(|p| message.strip_prefix(p))
        .and_then(|rest| rest.split('`').next())
        .map(str::to_string);
    let key = match field {
        Some(f) => {
            // The missing field's table: toml points at the table (its header or, for the
            // root, the whole text); an unknown field's span is the key itself.
            let table = table_at_line(text, line);
            if table.is_empty() {
                f
            } else {
                format!("{table}.{f}")
            }
        }
        None => String::new(),
    };
    WagonDataError {
        file: file.to_string(),
        key,
        line,
        message,
    }
}

/// The `[table]` header in force at a 1-based line ("" for the root).
fn table_at_line(text: &str, line: usize) -> String {
    let mut table = String::new();
    for l in text.lines().take(line) {
        let t = l.trim();
        if t.starts_with('[') && !t.starts_with("[[") {
            if let Some(end) = t.find(']') {
                table = t[1..end].trim().to_string();
            }
        }
    }
    table
}

/// The 1-based line where a dotted key `table.key` is set (0 if not found).
fn key_line(text: &str, dotted: &str) -> usize {
    let (table, key) = dotted.rsplit_once('.').unwrap_or(("", dotted));
    let mut current = String::new();
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            if let Some(end) = t.find(']') {
                current = t[1..end].trim().to_string();
            }
            continue;
        }
        if current == table {
            if let Some((k, _)) = t.split_once('=') {
                if k.trim() == key {
                    return i + 1;
                }
            }
        }
    }
    0
}
