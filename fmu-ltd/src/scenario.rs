//! The scenario file (TOML): consist, vehicle types, draft gear, traction, route, control and the
//! initial state. Every physical value comes from the file (no defaults in code: a missing key is
//! an error, an unknown key is an error); [`Scenario::load`] parses and [`Scenario::validate`]
//! checks the values, and every error names the file, the key and the value.
//!
//! Units: SI throughout (m, kg, s, N, W), except the running-resistance coefficients, which are
//! given in the railway form N/kN with the speed in km/h and the axle load in t (as the sources
//! state them; converted in [`crate::resistance`]).

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;

/// An error in a scenario file: which file, which key, which value, what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    pub file: String,
    pub key: String,
    pub value: String,
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(
                f,
                "{}: key `{}` = {}: {}",
                self.file, self.key, self.value, self.message
            )
        }
    }
}

impl std::error::Error for ScenarioError {}

/// The whole scenario as the file states it.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub environment: Environment,
    /// Vehicle types by name.
    pub vehicle: BTreeMap<String, VehicleType>,
    /// Traction / dynamic-brake characteristics by name.
    pub traction: BTreeMap<String, Traction>,
    pub draft_gear: DraftGearData,
    pub consist: Consist,
    pub route: RouteData,
    pub control: Control,
    pub initial: Initial,
    pub solver: SolverData,
    /// The lumped blocks of strategy c (WagonGroup `rest_of_train = big_masses`); only that
    /// strategy needs the table, and it reports its absence naming the file and the key.
    pub big_masses: Option<BigMassesData>,
}

/// `[big_masses]`: the vehicles outside the group lumped into blocks of consecutive vehicles
/// (strategy c), and which of each block's inner gears act in series with a joint.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BigMassesData {
    /// From the tail to the head, covering every vehicle outside the group exactly once.
    pub blocks: Vec<LumpedBlockData>,
}

/// One lumped block: vehicles `first..=last` (numbers from the tail). With
/// `big_masses.inner_gears = series`, `series_rear` of its inner gears act in series with the
/// coupler behind it and `series_front` with the coupler ahead of it (the rest stay rigid),
/// the group's boundary couplers included; the train's ends, with no coupler, take none.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LumpedBlockData {
    pub first: usize,
    pub last: usize,
    pub series_rear: usize,
    pub series_front: usize,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// Gravitational acceleration, m/s^2.
    pub gravity: f64,
    /// Curving resistance w = coefficient / R in N/kN (R in m), i.e. the coefficient in N/kN m.
    pub curving_resistance_coefficient: f64,
}

/// One vehicle type. `traction` and `resistance_powered` are present for locomotives only.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VehicleType {
    /// Gross mass, kg.
    pub mass: f64,
    /// Number of axles (axle load q0 = mass / axles).
    pub axles: u32,
    /// Length over coupler faces, m.
    pub length: f64,
    /// Coupler pivots at +- this distance from the vehicle centre, m.
    pub pivot_offset: f64,
    /// Bogie centres at +- this distance from the vehicle centre, m.
    pub bogie_offset: f64,
    /// Rotating-mass allowance (inertia only, not weight), kg.
    pub rotating_mass: f64,
    /// Running resistance when not under power (idle or dynamic brake; wagons always).
    pub resistance: RunningResistanceData,
    /// Running resistance under power (locomotives).
    pub resistance_powered: Option<RunningResistanceData>,
    /// Name of the traction characteristic (locomotives).
    pub traction: Option<String>,
}

/// Specific running resistance w [N/kN] = c0 + c1 v + c2 v^2 + (d0 + d1 v + d2 v^2) / q0,
/// v in km/h, q0 the axle load in t.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunningResistanceData {
    pub coefficients: [f64; 3],
    pub per_axle_load_coefficients: [f64; 3],
}

/// Traction and dynamic brake of one locomotive.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Traction {
    /// Rail power per notch 1..n, W.
    pub notch_power: Vec<f64>,
    /// Maximum tractive effort per notch 1..n, N.
    pub notch_max_effort: Vec<f64>,
    /// Dynamic brake: maximum effort at the highest DB notch, N (scaled by notch / n).
    pub brake_max_effort: f64,
    /// Dynamic brake: power limit at the highest DB notch, W (scaled by notch / n).
    pub brake_max_power: f64,
    /// Dynamic brake effort fades linearly to zero below this speed, m/s.
    pub brake_fade_speed: f64,
}

/// The draft-gear characteristic, the same for every connection, symmetric in tension and
/// compression. Envelopes are (|x| m, |F| N) points; both start at the free slack with F = 0.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DraftGearData {
    pub loading: Vec<[f64; 2]>,
    /// Continued with its last slope up to `travel`.
    pub unloading: Vec<[f64; 2]>,
    /// Gear travel (|x| where the solid stop begins), m; the last loading point.
    pub travel: f64,
    /// Stiffness of the locked branch between the envelopes, N/m.
    pub locked_stiffness: f64,
    /// Viscous damping inside the envelopes, N s/m.
    pub locked_damping: f64,
    /// Solid stop stiffness beyond `travel`, N/m.
    pub stop_stiffness: f64,
}

/// The consist from the tail (vehicle 1) to the head.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Consist {
    pub blocks: Vec<ConsistBlock>,
    /// The detailed group (vehicle numbers from the tail, inclusive).
    pub group: GroupData,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ConsistBlock {
    pub vehicle: String,
    pub count: usize,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GroupData {
    pub rear: usize,
    pub front: usize,
}

/// The route: horizontal alignment and vertical profile, by chainage (m).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RouteData {
    /// Chainage of the route's start, m.
    pub start: f64,
    /// Chainage of the route's end, m.
    pub end: f64,
    /// Distance between rail centres over which cant is measured, m.
    pub cant_base: f64,
    /// Elevation at the start, m.
    pub start_elevation: f64,
    /// Radius of the vertical curves that round every grade break, m.
    pub vertical_curve_radius: f64,
    pub horizontal: Vec<HorizontalSegment>,
    pub grade: Vec<GradeSegment>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum SegmentKind {
    Tangent,
    /// Clothoid: curvature and cant linear between the neighbouring segments' values.
    Transition,
    Circular,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Hand {
    Left,
    Right,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HorizontalSegment {
    pub from: f64,
    pub to: f64,
    pub kind: SegmentKind,
    /// Circular only: radius, m.
    pub radius: Option<f64>,
    /// Circular only.
    pub hand: Option<Hand>,
    /// Circular only: cant (superelevation of the outer rail), m.
    pub cant: Option<f64>,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GradeSegment {
    pub from: f64,
    pub to: f64,
    /// Slope dz/ds (rise per metre along the track), positive uphill.
    pub gradient: f64,
}

/// How the locomotives are driven: exactly one of the two.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Control {
    /// (t s, notch) breakpoints, linear between them, held after the last; negative = dynamic
    /// brake. Applied to every locomotive (distributed power, synchronous).
    pub notch_schedule: Option<Vec<[f64; 2]>>,
    /// A constant tractive effort per locomotive (N, from the tail to the head), for tests.
    pub prescribed_effort: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// The vehicle (number from the tail) whose centre is placed at `position`.
    pub vehicle: usize,
    /// Chainage of that vehicle's centre at t = 0, m.
    pub position: f64,
    /// Speed of every vehicle at t = 0, m/s.
    pub speed: f64,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SolverData {
    /// Below this speed the running and curving resistances grow linearly from zero instead of
    /// jumping at v = 0 (a numerical regularisation), m/s.
    pub resistance_regularisation_speed: f64,
}

impl Scenario {
    /// Read, parse and validate a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: file.clone(),
            key: String::new(),
            value: String::new(),
            message: format!("cannot read the scenario file: {e}"),
        })?;
        Scenario::parse(&text, &file)
    }

    /// Parse and validate scenario text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| {
            let (line, col) = e
                .span()
                .map(|sp| {
                    let before = &text[..sp.start.min(text.len())];
                    (
                        before.lines().count().max(1),
                        sp.start - before.rfind('\n').map_or(0, |p| p + 1) + 1,
                    )
                })
                .unwrap_or((0, 0));
            ScenarioError {
                file: format!("{file}:{line}:{col}"),
                key: String::new(),
                value: String::new(),
                message: e.message().to_string(),
            }
        })?;
        scenario.validate(file)?;
        Ok(scenario)
    }

    /// Check every value; the first error found is returned.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        let err = |key: &str, value: String, message: &str| ScenarioError {
            file: file.to_string(),
            key: key.to_string(),
            value,
            message: message.to_string(),
        };
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(err(key, format!("{v}"), "must be a finite number > 0"))
            }
        };
        let non_negative = |key: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(err(key, format!("{v}"), "must be a finite number >= 0"))
            }
        };
        let finite = |key: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(err(key, format!("{v}"), "must be finite"))
            }
        };

        positive("environment.gravity", self.environment.gravity)?;
        non_negative(
            "environment.curving_resistance_coefficient",
            self.environment.curving_resistance_coefficient,
        )?;

        // Vehicle types.
        for (name, vt) in &self.vehicle {
            let k = |f: &str| format!("vehicle.{name}.{f}");
            positive(&k("mass"), vt.mass)?;
            if vt.axles == 0 {
                return Err(err(&k("axles"), "0".into(), "must be >= 1"));
            }
            positive(&k("length"), vt.length)?;
            positive(&k("pivot_offset"), vt.pivot_offset)?;
            if vt.pivot_offset > vt.length / 2.0 {
                return Err(err(
                    &k("pivot_offset"),
                    format!("{}", vt.pivot_offset),
                    "the coupler pivot lies beyond the coupler face (length / 2)",
                ));
            }
            positive(&k("bogie_offset"), vt.bogie_offset)?;
            if vt.bogie_offset >= vt.pivot_offset {
                return Err(err(
                    &k("bogie_offset"),
                    format!("{}", vt.bogie_offset),
                    "the bogie centres must lie between the coupler pivots",
                ));
            }
            non_negative(&k("rotating_mass"), vt.rotating_mass)?;
            for (field, r) in std::iter::once(("resistance", Some(&vt.resistance))).chain(
                std::iter::once(("resistance_powered", vt.resistance_powered.as_ref())),
            ) {
                if let Some(r) = r {
                    for (i, c) in r
                        .coefficients
                        .iter()
                        .chain(&r.per_axle_load_coefficients)
                        .enumerate()
                    {
                        let key = if i < 3 {
                            format!("vehicle.{name}.{field}.coefficients[{i}]")
                        } else {
                            format!(
                                "vehicle.{name}.{field}.per_axle_load_coefficients[{}]",
                                i - 3
                            )
                        };
                        non_negative(&key, *c)?;
                    }
                }
            }
            match (&vt.traction, &vt.resistance_powered) {
                (Some(t), Some(_)) => {
                    if !self.traction.contains_key(t) {
                        return Err(err(
                            &k("traction"),
                            format!("{t:?}"),
                            "no such [traction.*] table",
                        ));
                    }
                }
                (Some(t), None) => {
                    return Err(err(
                        &k("traction"),
                        format!("{t:?}"),
                        "a powered vehicle needs `resistance_powered` as well",
                    ))
                }
                (None, Some(_)) => {
                    return Err(err(
                        &k("resistance_powered"),
                        "(table)".into(),
                        "only a vehicle with `traction` runs under power",
                    ))
                }
                (None, None) => {}
            }
        }

        // Traction characteristics.
        for (name, t) in &self.traction {
            let k = |f: &str| format!("traction.{name}.{f}");
            if t.notch_power.is_empty() {
                return Err(err(
                    &k("notch_power"),
                    "[]".into(),
                    "needs at least one notch",
                ));
            }
            if t.notch_power.len() != t.notch_max_effort.len() {
                return Err(err(
                    &k("notch_max_effort"),
                    format!("{} values", t.notch_max_effort.len()),
                    &format!(
                        "must have as many values as notch_power ({})",
                        t.notch_power.len()
                    ),
                ));
            }
            for (i, (p, f)) in t.notch_power.iter().zip(&t.notch_max_effort).enumerate() {
                positive(&format!("traction.{name}.notch_power[{i}]"), *p)?;
                positive(&format!("traction.{name}.notch_max_effort[{i}]"), *f)?;
            }
            positive(&k("brake_max_effort"), t.brake_max_effort)?;
            positive(&k("brake_max_power"), t.brake_max_power)?;
            positive(&k("brake_fade_speed"), t.brake_fade_speed)?;
        }

        // Draft gear.
        let g = &self.draft_gear;
        positive("draft_gear.travel", g.travel)?;
        positive("draft_gear.locked_stiffness", g.locked_stiffness)?;
        non_negative("draft_gear.locked_damping", g.locked_damping)?;
        positive("draft_gear.stop_stiffness", g.stop_stiffness)?;
        for (field, env) in [("loading", &g.loading), ("unloading", &g.unloading)] {
            let key = format!("draft_gear.{field}");
            if env.len() < 2 {
                return Err(err(
                    &key,
                    format!("{} points", env.len()),
                    "needs at least two points",
                ));
            }
            for (i, p) in env.iter().enumerate() {
                non_negative(&format!("{key}[{i}][0]"), p[0])?;
                non_negative(&format!("{key}[{i}][1]"), p[1])?;
            }
            if env[0][1] != 0.0 {
                return Err(err(
                    &format!("{key}[0][1]"),
                    format!("{}", env[0][1]),
                    "an envelope starts at the free slack with zero force",
                ));
            }
            for i in 1..env.len() {
                if env[i][0] <= env[i - 1][0] {
                    return Err(err(
                        &format!("{key}[{i}][0]"),
                        format!("{}", env[i][0]),
                        "displacements must increase strictly (non-monotonic envelope)",
                    ));
                }
                if env[i][1] < env[i - 1][1] {
                    return Err(err(
                        &format!("{key}[{i}][1]"),
                        format!("{}", env[i][1]),
                        "forces must not decrease (non-monotonic envelope)",
                    ));
                }
                let slope = (env[i][1] - env[i - 1][1]) / (env[i][0] - env[i - 1][0]);
                if slope >= g.locked_stiffness {
                    return Err(err(
                        &format!("{key}[{i}]"),
                        format!("[{}, {}]", env[i][0], env[i][1]),
                        "envelope slope must stay below draft_gear.locked_stiffness",
                    ));
                }
            }
            if env.last().unwrap()[0] > g.travel {
                return Err(err(
                    &format!("{key}[{}][0]", env.len() - 1),
                    format!("{}", env.last().unwrap()[0]),
                    "lies beyond draft_gear.travel",
                ));
            }
        }
        if g.unloading[0][0] != g.loading[0][0] {
            return Err(err(
                "draft_gear.unloading[0][0]",
                format!("{}", g.unloading[0][0]),
                "both envelopes must start at the same free slack",
            ));
        }
        if g.loading.last().unwrap()[0] != g.travel {
            return Err(err(
                "draft_gear.travel",
                format!("{}", g.travel),
                "must equal the last loading point's displacement",
            ));
        }
        // The unloading envelope must not exceed the loading one.
        let gear = crate::draft_gear::DraftGear::from_data(g);
        for (i, p) in g.unloading.iter().enumerate() {
            if p[1] > gear.loading_force(p[0]) * (1.0 + 1e-12) {
                return Err(err(
                    &format!("draft_gear.unloading[{i}][1]"),
                    format!("{}", p[1]),
                    "exceeds the loading envelope at the same displacement",
                ));
            }
        }
        if gear.unloading_force(g.travel) > gear.loading_force(g.travel) {
            return Err(err(
                "draft_gear.unloading",
                format!("{} N at travel", gear.unloading_force(g.travel)),
                "continued to draft_gear.travel it exceeds the loading envelope",
            ));
        }

        // Consist.
        if self.consist.blocks.is_empty() {
            return Err(err(
                "consist.blocks",
                "[]".into(),
                "the train needs at least one vehicle",
            ));
        }
        let mut n = 0;
        for (i, b) in self.consist.blocks.iter().enumerate() {
            if !self.vehicle.contains_key(&b.vehicle) {
                return Err(err(
                    &format!("consist.blocks[{i}].vehicle"),
                    format!("{:?}", b.vehicle),
                    "no such [vehicle.*] table",
                ));
            }
            if b.count == 0 {
                return Err(err(
                    &format!("consist.blocks[{i}].count"),
                    "0".into(),
                    "must be >= 1",
                ));
            }
            n += b.count;
        }
        if n < 2 {
            return Err(err(
                "consist.blocks",
                format!("{n} vehicle"),
                "the train needs two vehicles",
            ));
        }
        let gr = &self.consist.group;
        if gr.rear < 2 || gr.front >= n || gr.front <= gr.rear {
            return Err(err(
                "consist.group",
                format!("{{ rear = {}, front = {} }}", gr.rear, gr.front),
                &format!(
                    "need 2 <= rear < front <= {} (neighbours on both sides)",
                    n - 1
                ),
            ));
        }
        let locos = self
            .vehicle_names()
            .filter(|v| self.vehicle[*v].traction.is_some())
            .count();

        // Route.
        let r = &self.route;
        finite("route.start", r.start)?;
        finite("route.end", r.end)?;
        if r.end <= r.start {
            return Err(err(
                "route.end",
                format!("{}", r.end),
                "must exceed route.start",
            ));
        }
        positive("route.cant_base", r.cant_base)?;
        finite("route.start_elevation", r.start_elevation)?;
        positive("route.vertical_curve_radius", r.vertical_curve_radius)?;
        contiguous(
            file,
            "route.horizontal",
            r.start,
            r.end,
            r.horizontal.iter().map(|h| (h.from, h.to)),
        )?;
        let nh = r.horizontal.len();
        for (i, h) in r.horizontal.iter().enumerate() {
            let k = |f: &str| format!("route.horizontal[{i}].{f}");
            match h.kind {
                SegmentKind::Circular => {
                    let radius = h.radius.ok_or_else(|| {
                        err(
                            &k("radius"),
                            "missing".into(),
                            "a circular segment needs a radius",
                        )
                    })?;
                    positive(&k("radius"), radius)?;
                    h.hand.ok_or_else(|| {
                        err(
                            &k("hand"),
                            "missing".into(),
                            "a circular segment needs hand = \"left\" or \"right\"",
                        )
                    })?;
                    let cant = h.cant.ok_or_else(|| {
                        err(
                            &k("cant"),
                            "missing".into(),
                            "a circular segment needs a cant (m)",
                        )
                    })?;
                    non_negative(&k("cant"), cant)?;
                    if cant >= r.cant_base {
                        return Err(err(
                            &k("cant"),
                            format!("{cant}"),
                            "must be less than route.cant_base",
                        ));
                    }
                }
                SegmentKind::Tangent | SegmentKind::Transition => {
                    for (f, present) in [
                        ("radius", h.radius.is_some()),
                        ("hand", h.hand.is_some()),
                        ("cant", h.cant.is_some()),
                    ] {
                        if present {
                            return Err(err(
                                &k(f),
                                "(given)".into(),
                                "only a circular segment has this key",
                            ));
                        }
                    }
                }
            }
            if h.kind == SegmentKind::Transition {
                let bad_neighbour = |j: Option<usize>| {
                    j.is_none_or(|j| r.horizontal[j].kind == SegmentKind::Transition)
                };
                if bad_neighbour(i.checked_sub(1)) || bad_neighbour((i + 1 < nh).then_some(i + 1)) {
                    return Err(err(
                        &k("kind"),
                        "\"transition\"".into(),
                        "a transition needs a tangent or circular segment on both sides",
                    ));
                }
            }
        }
        contiguous(
            file,
            "route.grade",
            r.start,
            r.end,
            r.grade.iter().map(|g| (g.from, g.to)),
        )?;
        for (i, gs) in r.grade.iter().enumerate() {
            finite(&format!("route.grade[{i}].gradient"), gs.gradient)?;
            if gs.gradient.abs() >= 0.2 {
                return Err(err(
                    &format!("route.grade[{i}].gradient"),
                    format!("{}", gs.gradient),
                    "is not a railway gradient (|dz/ds| < 0.2)",
                ));
            }
        }
        // Vertical curves must fit inside their segments.
        for i in 0..r.grade.len() {
            let half_before = if i > 0 {
                vertical_half_length(r, i - 1)
            } else {
                0.0
            };
            let half_after = if i + 1 < r.grade.len() {
                vertical_half_length(r, i)
            } else {
                0.0
            };
            let len = r.grade[i].to - r.grade[i].from;
            if half_before + half_after > len {
                return Err(err(
                    &format!("route.grade[{i}]"),
                    format!("{} m long", len),
                    &format!(
                        "too short for its vertical curves ({} m)",
                        half_before + half_after
                    ),
                ));
            }
        }

        // Control.
        match (
            &self.control.notch_schedule,
            &self.control.prescribed_effort,
        ) {
            (Some(_), Some(_)) | (None, None) => {
                return Err(err(
                    "control",
                    "(table)".into(),
                    "give exactly one of `notch_schedule` and `prescribed_effort`",
                ))
            }
            (Some(sched), None) => {
                if sched.is_empty() {
                    return Err(err(
                        "control.notch_schedule",
                        "[]".into(),
                        "needs at least one breakpoint",
                    ));
                }
                let max_notch = self
                    .traction
                    .values()
                    .map(|t| t.notch_power.len())
                    .min()
                    .unwrap_or(0) as f64;
                for (i, p) in sched.iter().enumerate() {
                    finite(&format!("control.notch_schedule[{i}][0]"), p[0])?;
                    if i > 0 && p[0] <= sched[i - 1][0] {
                        return Err(err(
                            &format!("control.notch_schedule[{i}][0]"),
                            format!("{}", p[0]),
                            "breakpoint times must increase strictly",
                        ));
                    }
                    if !p[1].is_finite() || p[1].abs() > max_notch {
                        return Err(err(
                            &format!("control.notch_schedule[{i}][1]"),
                            format!("{}", p[1]),
                            &format!("notch must lie in [-{max_notch}, {max_notch}]"),
                        ));
                    }
                }
            }
            (None, Some(eff)) => {
                if eff.len() != locos {
                    return Err(err(
                        "control.prescribed_effort",
                        format!("{} values", eff.len()),
                        &format!("need one value per locomotive ({locos})"),
                    ));
                }
                for (i, e) in eff.iter().enumerate() {
                    non_negative(&format!("control.prescribed_effort[{i}]"), *e)?;
                }
            }
        }

        // Initial state.
        if self.initial.vehicle < 1 || self.initial.vehicle > n {
            return Err(err(
                "initial.vehicle",
                format!("{}", self.initial.vehicle),
                &format!("must be in 1..={n}"),
            ));
        }
        if !(self.initial.position > r.start && self.initial.position < r.end) {
            return Err(err(
                "initial.position",
                format!("{}", self.initial.position),
                "must lie on the route",
            ));
        }
        positive("initial.speed", self.initial.speed)?;
        positive(
            "solver.resistance_regularisation_speed",
            self.solver.resistance_regularisation_speed,
        )?;
        Ok(())
    }

    /// `[big_masses]`: the blocks tile the vehicles outside the group in order, and the series
    /// gears fit inside their blocks and face a coupler (a joint between blocks or the group's
    /// boundary coupler), not the train's ends.
    fn validate_big_masses(&self, bm: &BigMassesData, file: &str) -> Result<(), ScenarioError> {
        let err = |key: String, value: String, message: String| ScenarioError {
            file: file.to_string(),
            key,
            value,
            message,
        };
        let n = self.vehicle_count();
        let g = &self.consist.group;
        let mut next = 1;
        for (k, b) in bm.blocks.iter().enumerate() {
            let key = |f: &str| format!("big_masses.blocks[{k}].{f}");
            if next == g.rear {
                next = g.front + 1;
            }
            if b.first != next {
                return Err(err(
                    key("first"),
                    format!("{}", b.first),
                    format!("the blocks must cover every vehicle outside the group {}..{} in order from the tail: expected {next}", g.rear, g.front),
                ));
            }
            if b.last < b.first || b.last > n || (b.first < g.rear && b.last >= g.rear) {
                return Err(err(
                    key("last"),
                    format!("{}", b.last),
                    format!(
                        "must be in {}..{}",
                        b.first,
                        if b.first < g.rear { g.rear - 1 } else { n }
                    ),
                ));
            }
            let inner = b.last - b.first;
            if b.series_rear + b.series_front > inner {
                return Err(err(
                    key("series_front"),
                    format!("{}", b.series_front),
                    format!("series_rear + series_front exceed the block's {inner} inner gears"),
                ));
            }
            if b.series_rear > 0 && b.first == 1 {
                return Err(err(
                    key("series_rear"),
                    format!("{}", b.series_rear),
                    "no coupler behind this block (the train's tail): must be 0".into(),
                ));
            }
            if b.series_front > 0 && b.last == n {
                return Err(err(
                    key("series_front"),
                    format!("{}", b.series_front),
                    "no coupler ahead of this block (the train's head): must be 0".into(),
                ));
            }
            next = b.last + 1;
        }
        if next != n + 1 {
            return Err(err(
                "big_masses.blocks".into(),
                format!("{} blocks", bm.blocks.len()),
                format!("the blocks end before the head: vehicles {next}..{n} are in none"),
            ));
        }
        Ok(())
    }

    /// The `[big_masses]` table checked against the consist and the group, or an error naming
    /// the file and the key (checked here, where strategy c asks for it: another group or
    /// consist needs its own split only when it runs strategy c).
    pub fn big_masses(&self, file: &str) -> Result<&BigMassesData, ScenarioError> {
        let bm = self.big_masses.as_ref().ok_or_else(|| ScenarioError {
            file: file.to_string(),
            key: "big_masses".into(),
            value: "missing".into(),
            message: "strategy c (rest_of_train = big_masses) needs the table of lumped blocks"
                .into(),
        })?;
        self.validate_big_masses(bm, file)?;
        Ok(bm)
    }

    /// The vehicle type names from the tail to the head, one per vehicle.
    pub fn vehicle_names(&self) -> impl Iterator<Item = &str> {
        self.consist
            .blocks
            .iter()
            .flat_map(|b| std::iter::repeat_n(b.vehicle.as_str(), b.count))
    }

    /// Number of vehicles.
    pub fn vehicle_count(&self) -> usize {
        self.consist.blocks.iter().map(|b| b.count).sum()
    }
}

/// Half the length of the vertical curve at the break after grade segment `i`, m.
pub(crate) fn vertical_half_length(r: &RouteData, i: usize) -> f64 {
    0.5 * r.vertical_curve_radius * (r.grade[i + 1].gradient - r.grade[i].gradient).abs()
}

fn contiguous(
    file: &str,
    key: &str,
    start: f64,
    end: f64,
    segs: impl Iterator<Item = (f64, f64)>,
) -> Result<(), ScenarioError> {
    let err = |k: String, v: f64, m: &str| ScenarioError {
        file: file.into(),
        key: k,
        value: format!("{v}"),
        message: m.into(),
    };
    let mut expected = start;
    let mut count = 0;
    for (i, (from, to)) in segs.enumerate() {
        count += 1;
        if !from.is_finite() || !to.is_finite() {
            return Err(err(format!("{key}[{i}].from"), from, "must be finite"));
        }
        if from < expected {
            return Err(err(
                format!("{key}[{i}].from"),
                from,
                &format!("overlaps the previous segment (which ends at {expected})"),
            ));
        }
        if from > expected {
            return Err(err(
                format!("{key}[{i}].from"),
                from,
                &format!("leaves a gap after {expected}"),
            ));
        }
        if to <= from {
            return Err(err(format!("{key}[{i}].to"), to, "must exceed `from`"));
        }
        expected = to;
    }
    if count == 0 {
        return Err(err(key.to_string(), start, "needs at least one segment"));
    }
    if expected != end {
        return Err(err(
            format!("{key}[{}].to", count - 1),
            expected,
            &format!("the last segment must end at route.end = {end}"),
        ));
    }
    Ok(())
}

/// Where `scenario_file` points: "" = `<resource_dir>/train4.toml`; otherwise absolute or
/// relative to the resource directory.
pub fn resolve_scenario_path(
    scenario_file: &str,
    resource_dir: Option<&Path>,
) -> Result<PathBuf, String> {
    let p = Path::new(scenario_file);
    if !scenario_file.is_empty() && p.is_absolute() {
        return Ok(p.to_path_buf());
    }
    let Some(dir) = resource_dir else {
        return Err(format!(
            "scenario_file = {scenario_file:?} is relative to resources/, but the importer gave no resource location"
        ));
    };
    Ok(if scenario_file.is_empty() {
        dir.join("train4.toml")
    } else {
        dir.join(p)
    })
}
