//! The assembled four-wagon group: bodies in their track frames, the bogie elements between
//! them, wheel-rail contact at all 32 wheels, the draft gears inside the group, the running and
//! curving resistance, and the two boundary forces.
//!
//! One force evaluation ([`WagonGroup::accelerations`]), in stages:
//! 1. `frames`: every body's track frame at its own arc length (hinted route lookups) and its
//!    kinematics ([`BodyKinematics`]); gravity on every body;
//! 2. `suspension`: each element's relative motion between its two bodies, its wrench (trial
//!    hidden states kept apart), applied to both bodies;
//! 3. `contact`: per wheelset the rail forces at its own pose, spin from the torque balance;
//! 4. `couplers`: the draft gears between the wagons (pivot to pivot), the boundary forces, the
//!    running and curving resistance at rail height;
//! 5. `dynamics`: per body the equations of motion in its frame give the accelerations.

pub mod initial;
pub mod layout;
pub mod rest;

pub use initial::{QuasiStatic, SolverSettings};
pub use rest::RestOfTrain;

use std::path::Path;

use fmu_ltd::draft_gear::{DraftGear, GearState};
use fmu_ltd::resistance::{opposing, RunningResistance};
use fmu_ltd::route::{Route, RouteHint};
use fmu_ltd::Scenario;
use nalgebra::{Matrix3, Vector3};

use crate::contact::creep::WheelsetMotion;
use crate::contact::wheelset::{
    BandScratch, ContactError, ContactSettings, WheelsetContactModel, WheelsetForces,
    WheelsetLoads, WheelsetPose,
};
use crate::data::WagonData;
use crate::dynamics::body::{slot, BodyKinematics, Joint};
use crate::dynamics::integrator::Dynamics;
use crate::elements::{
    AdapterPad, BolsterGib, CentrePlate, CentrePlateState, ColumnSide, FrictionWedge,
    RelativeMotion, SideBearing, SpringNest, WedgeState, Wrench,
};
use crate::track::Frame;
use layout::{
    bogie_x, BodyKind, BodySpec, BODIES_PER_WAGON, BOLSTER, CARBODY, SIDE_FRAME, WHEELSET,
};

/// Wagons in the group.
pub const WAGONS: usize = 4;
/// Wheelsets in the group.
pub const WHEELSETS: usize = 4 * WAGONS;

/// One kind of element's share of the load on a body: its name, force (N) and moment (N m) in
/// the body's track axes (see [`WagonGroup::breakdown`]).
pub type ForceShare = (&'static str, Vector3<f64>, Vector3<f64>);

/// The kinds of bogie element, in the order they are applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SuspensionKind {
    Pads,
    Springs,
    Gibs,
    Bearings,
    Wedges,
    Plates,
}

impl SuspensionKind {
    const ALL: [SuspensionKind; 6] = [
        SuspensionKind::Pads,
        SuspensionKind::Springs,
        SuspensionKind::Gibs,
        SuspensionKind::Bearings,
        SuspensionKind::Wedges,
        SuspensionKind::Plates,
    ];

    fn name(self) -> &'static str {
        match self {
            SuspensionKind::Pads => "pads",
            SuspensionKind::Springs => "spring nests",
            SuspensionKind::Gibs => "gibs",
            SuspensionKind::Bearings => "side bearings",
            SuspensionKind::Wedges => "wedges",
            SuspensionKind::Plates => "centre plates",
        }
    }
}

/// Direction of the boundary forces (DESIGN.md `boundary.force_direction`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForceDirection {
    /// Along the track tangent at the coupler pivot.
    Tangential,
    /// Along the line from the pivot to the neighbour's pivot.
    CouplerLine,
}

/// The group's inputs from the rest of the train.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryInputs {
    /// Force in coupler 120 (front), tension positive (pulls wagon 120 forward), N.
    pub front_force: f64,
    /// Force in coupler 116 (rear), tension positive (pulls wagon 117 back), N.
    pub rear_force: f64,
    /// Arc length (m) and lateral offset (m, left +) of the front neighbour's pivot.
    pub front_neighbour: (f64, f64),
    /// The same for the rear neighbour.
    pub rear_neighbour: (f64, f64),
}

/// Why an evaluation or step failed. A derailment is a result, not a fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GroupError {
    /// A wheelset reached the flange-climb limit.
    #[error("derailment: {body} ({side} wheel) reached the flange-climb limit at y = {y:.4} m, s = {s:.2} m, t = {t:.4} s")]
    Derailment {
        /// Which wheelset (`wagon 120 axle 1`).
        body: String,
        /// `left` or `right`.
        side: &'static str,
        /// Its lateral shift, m.
        y: f64,
        /// Its arc length, m.
        s: f64,
        /// Time, s.
        t: f64,
    },
    /// Any other failure: names the body (wagon, axle) and time.
    #[error("{body} at t = {t:.6} s: {message}")]
    Fault {
        /// Which body or element.
        body: String,
        /// Time, s.
        t: f64,
        /// What went wrong.
        message: String,
    },
    /// The data could not be used.
    #[error("{0}")]
    Data(String),
}

/// An element of type `E` between body `a` (at body-fixed `ra`) and body `b` (at `rb`).
#[derive(Debug, Clone)]
struct Link<E> {
    element: E,
    a: usize,
    ra: Vector3<f64>,
    b: usize,
    rb: Vector3<f64>,
}

/// A draft gear between two carbodies of the group: `rear` wagon's front pivot to the `front`
/// wagon's rear pivot.
#[derive(Debug, Clone)]
struct Coupler {
    rear: usize,
    front: usize,
    r_rear: Vector3<f64>,
    r_front: Vector3<f64>,
}

/// Per-wheelset bookkeeping.
#[derive(Debug, Clone, Copy)]
struct WheelsetSlot {
    body: usize,
    /// Committed spin speed (the next evaluation's guess), rad/s.
    spin: f64,
    /// Spin speed of the last evaluation (committed by `commit`).
    spin_trial: f64,
    /// Longitudinal acceleration of the last accepted step (for the spin-up torque), m/s^2.
    accel: f64,
    /// The same from the last evaluation (committed by `commit`).
    accel_trial: f64,
}

/// Per-wagon resistance data (reused from the train model).
#[derive(Debug, Clone, Copy)]
struct WagonResistance {
    running: RunningResistance,
    /// Curving resistance per rad of |curvature| integral over the wagon, N.
    curving_per_rad: f64,
    half_length: f64,
}

/// The assembled group and its state.
pub struct WagonGroup {
    /// The multibody bodies, in layout order.
    pub bodies: Vec<BodySpec>,
    /// Coordinates of the multibody part (the rest of the train's follow them, see
    /// [`WagonGroup::coordinates`]).
    pub dofs: usize,
    /// Strategies b and c: the rest of the train in the same integrator (None: the boundary
    /// forces come from the inputs).
    pub rest: Option<RestOfTrain>,
    /// Number of the front wagon in the train (120).
    pub front_wagon: usize,
    route: Route,
    gravity: f64,
    /// Wheelset spin inertia about the axle, kg m^2, and rolling radius, m.
    spin_inertia: f64,
    rolling_radius: f64,
    pads: Vec<Link<AdapterPad>>,
    springs: Vec<Link<SpringNest>>,
    wedges: Vec<Link<FrictionWedge>>,
    /// The same wedges with both friction coefficients zero (for the static solve).
    wedges_free: Vec<FrictionWedge>,
    wedge_state: Vec<WedgeState>,
    wedge_trial: Vec<WedgeState>,
    gibs: Vec<Link<BolsterGib>>,
    plates: Vec<Link<CentrePlate>>,
    plate_state: Vec<CentrePlateState>,
    plate_trial: Vec<CentrePlateState>,
    bearings: Vec<Link<SideBearing>>,
    contact: WheelsetContactModel,
    wheelsets: Vec<WheelsetSlot>,
    gear: DraftGear,
    neutral_pivot_length: f64,
    couplers: Vec<Coupler>,
    gear_state: Vec<GearState>,
    gear_trial: Vec<GearState>,
    /// Front pivot of the front wagon and rear pivot of the rear wagon (carbody-fixed).
    front_pivot: Vector3<f64>,
    rear_pivot: Vector3<f64>,
    resistance: Vec<WagonResistance>,
    inv_v_reg: f64,
    /// Where the track frame's Omega jumps, and per body how many of them lie behind it.
    kinks: Vec<f64>,
    kink_index: Vec<usize>,
    /// Boundary inputs and how they are applied.
    pub inputs: BoundaryInputs,
    /// Direction of the boundary forces.
    pub force_direction: ForceDirection,
    /// Whether friction elements act (false: the static check's "friction set to zero").
    pub friction: bool,
    // Scratch of one evaluation (allocated once).
    hints: Vec<RouteHint>,
    pivot_hints: [RouteHint; 2],
    curv_hints: Vec<[u32; 2]>,
    kin: Vec<BodyKinematics>,
    /// Every body's coordinates of the evaluation (6-slot layout).
    coords: Vec<[f64; 6]>,
    force: Vec<Vector3<f64>>,
    moment: Vec<Vector3<f64>>,
    /// Per wheelset, the rail forces of the last evaluation (the points' details:
    /// [`Self::wheelset_contact_details`]).
    pub wheel_forces: Vec<WheelsetLoads>,
    /// The flange band's working memory, reused by every wheelset's contact evaluation.
    band_scratch: BandScratch,
    /// Coupler forces inside the group of the last evaluation (front to rear: 119, 118, 117), N.
    pub coupler_forces: [f64; WAGONS - 1],
}

impl std::fmt::Debug for WagonGroup {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WagonGroup")
            .field("bodies", &self.bodies.len())
            .field("dofs", &self.dofs)
            .finish()
    }
}

fn frame_from_route(s: f64, k: &fmu_ltd::route::FrameKinematics) -> Frame {
    let r = &k.rotation;
    Frame {
        s,
        position: Vector3::from(k.position),
        rotation: Matrix3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        ),
        omega: Vector3::from(k.omega),
        omega_rate: Vector3::from(k.omega_rate),
        curvature: k.curvature,
        cant_angle: k.cant_angle,
        grade: k.grade,
    }
}

impl WagonGroup {
    /// Assemble the group from the wagon data, its contact settings (with `base_dir` for the
    /// profile and table paths), the train scenario (route, gear, resistances) and the train's
    /// front group wagon number. Bodies start at the nominal assembly with wagon centres at
    /// `centres` (m, front wagon first), all at speed 0.
    pub fn new(
        wagon: &WagonData,
        contact: &ContactSettings,
        base_dir: &Path,
        scenario: &Scenario,
    ) -> Result<WagonGroup, GroupError> {
        let contact = WheelsetContactModel::new(contact, base_dir)
            .map_err(|e| GroupError::Data(format!("wheel-rail contact: {e}")))?;
        let route = Route::from_data(&scenario.route);
        let gravity = scenario.environment.gravity;
        let group = &scenario.consist.group;
        if group.front < group.rear || group.front - group.rear + 1 != WAGONS {
            return Err(GroupError::Data(format!(
                "scenario consist.group: the group must be {WAGONS} wagons, got {}..{}",
                group.rear, group.front
            )));
        }
        let mut bodies = Vec::new();
        let mut offset = 0;
        for w in 0..WAGONS {
            let (b, next) = layout::wagon_bodies(wagon, w, offset);
            bodies.extend(b);
            offset = next;
        }
        let dofs = offset;
        let id = |w: usize, local: usize| w * BODIES_PER_WAGON + local;
        // Body-fixed vector of a point given in wagon coordinates.
        // An element between bodies a and b at the point p of the nominal assembly (wagon
        // coordinates): each body's attachment is p from its own centre of mass.
        fn link<E>(
            bodies: &[BodySpec],
            element: E,
            a: usize,
            b: usize,
            p: Vector3<f64>,
        ) -> Link<E> {
            Link {
                element,
                a,
                ra: p - bodies[a].nominal,
                b,
                rb: p - bodies[b].nominal,
            }
        }
        // The wedges once more without friction, for the static solve.
        let mut free = wagon.clone();
        free.friction_wedge.column_friction = 0.0;
        free.friction_wedge.slope_friction = 0.0;
        let mut wedges_free = Vec::new();
        let mut pads = Vec::new();
        let mut springs = Vec::new();
        let mut wedges = Vec::new();
        let mut gibs = Vec::new();
        let mut plates = Vec::new();
        let mut bearings = Vec::new();
        let pad = AdapterPad::from_data(wagon);
        // The data's heights are those of the loaded wagon (SIMPACK's nominal-force practice):
        // each nest carries its share of the sprung weight above it at the reference position.
        let nest = SpringNest::from_data(wagon).with_preload(Vector3::new(
            0.0,
            0.0,
            (wagon.carbody.mass + 2.0 * wagon.bolster.mass) * gravity / 4.0,
        ));
        let gib = BolsterGib::from_data(wagon);
        let plate = CentrePlate::from_data(wagon);
        let bearing = SideBearing::from_data(wagon);
        for w in 0..WAGONS {
            for b in 0..2 {
                let bx = Vector3::new(bogie_x(wagon, b), 0.0, 0.0);
                let bolster = id(w, BOLSTER + b);
                let carbody = id(w, CARBODY);
                for side in 0..2 {
                    let frame = id(w, SIDE_FRAME + 2 * b + side);
                    for (axle_in_bogie, pts) in AdapterPad::points(wagon).iter().enumerate() {
                        let p = pts[side] + bx;
                        let ws = id(w, WHEELSET + 2 * b + axle_in_bogie);
                        pads.push(link(&bodies, pad, frame, ws, p));
                    }
                    let p = SpringNest::points(wagon)[side] + bx;
                    springs.push(link(&bodies, nest, frame, bolster, p));
                    for (col, column) in [ColumnSide::Ahead, ColumnSide::Behind].iter().enumerate()
                    {
                        let p = FrictionWedge::points(wagon)[side][col] + bx;
                        let wedge = FrictionWedge::from_data(wagon, *column);
                        wedges.push(link(&bodies, wedge, frame, bolster, p));
                        wedges_free.push(FrictionWedge::from_data(&free, *column));
                    }
                    let p = BolsterGib::points(wagon)[side] + bx;
                    gibs.push(link(&bodies, gib, frame, bolster, p));
                    let p = SideBearing::points(wagon)[side] + bx;
                    bearings.push(link(&bodies, bearing, bolster, carbody, p));
                }
                let p = CentrePlate::point(wagon) + bx;
                plates.push(link(&bodies, plate, bolster, carbody, p));
            }
        }
        let g = &wagon.geometry;
        let pivot_front = Vector3::new(g.coupler_pivot_offset, 0.0, g.coupler_pivot_height);
        let pivot_rear = Vector3::new(-g.coupler_pivot_offset, 0.0, g.coupler_pivot_height);
        let cb_nominal = bodies[CARBODY].nominal;
        let couplers = (0..WAGONS - 1)
            .map(|w| Coupler {
                rear: id(w + 1, CARBODY),
                front: id(w, CARBODY),
                r_rear: pivot_front - cb_nominal,
                r_front: pivot_rear - cb_nominal,
            })
            .collect();
        let wheelsets = (0..WAGONS)
            .flat_map(|w| (0..4).map(move |a| id(w, WHEELSET + a)))
            .map(|body| WheelsetSlot {
                body,
                spin: f64::NAN,
                spin_trial: f64::NAN,
                accel: 0.0,
                accel_trial: 0.0,
            })
            .collect();
        // Resistances of the group's wagons, as the train model computes them.
        let mut resistance = Vec::new();
        for w in 0..WAGONS {
            let number = group.front - w;
            let vt = vehicle_type(scenario, number).ok_or_else(|| {
                GroupError::Data(format!(
                    "scenario: no vehicle number {number} in the consist"
                ))
            })?;
            resistance.push(WagonResistance {
                running: RunningResistance::new(&vt.resistance, vt.mass, vt.axles, gravity),
                curving_per_rad: fmu_ltd::resistance::curving_coefficient(
                    scenario.environment.curving_resistance_coefficient,
                    vt.mass,
                    gravity,
                ) / vt.length,
                half_length: 0.5 * vt.length,
            });
        }
        let n_bodies = bodies.len();
        let n_wedges = wedges.len();
        let n_plates = plates.len();
        Ok(WagonGroup {
            dofs,
            front_wagon: group.front,
            gravity,
            spin_inertia: wagon.wheelset.inertia[1],
            rolling_radius: wagon.wheelset.rolling_radius,
            pads,
            springs,
            wedges,
            wedges_free,
            wedge_state: vec![WedgeState::default(); n_wedges],
            wedge_trial: vec![WedgeState::default(); n_wedges],
            gibs,
            plates,
            plate_state: vec![CentrePlateState::default(); n_plates],
            plate_trial: vec![CentrePlateState::default(); n_plates],
            bearings,
            contact,
            wheelsets,
            gear: DraftGear::from_data(&scenario.draft_gear),
            neutral_pivot_length: wagon.draft_gear.neutral_pivot_length,
            couplers,
            gear_state: vec![GearState::default(); WAGONS - 1],
            gear_trial: vec![GearState::default(); WAGONS - 1],
            front_pivot: pivot_front - cb_nominal,
            rear_pivot: pivot_rear - cb_nominal,
            resistance,
            inv_v_reg: 1.0 / scenario.solver.resistance_regularisation_speed,
            kinks: route.kinks(),
            kink_index: vec![usize::MAX; n_bodies],
            route,
            inputs: BoundaryInputs {
                front_force: 0.0,
                rear_force: 0.0,
                front_neighbour: (0.0, 0.0),
                rear_neighbour: (0.0, 0.0),
            },
            force_direction: ForceDirection::Tangential,
            friction: true,
            hints: vec![RouteHint::default(); n_bodies],
            pivot_hints: [RouteHint::default(), RouteHint::default()],
            curv_hints: vec![[0, 0]; WAGONS],
            kin: Vec::with_capacity(n_bodies),
            coords: vec![[0.0; 6]; n_bodies],
            force: vec![Vector3::zeros(); n_bodies],
            moment: vec![Vector3::zeros(); n_bodies],
            wheel_forces: vec![WheelsetLoads::default(); WHEELSETS],
            band_scratch: BandScratch::new(),
            coupler_forces: [0.0; WAGONS - 1],
            bodies,
            rest: None,
        })
    }

    /// Assemble the group from a wagon data file and a train scenario file; returns it with the
    /// wagon file's solver settings. Contact paths are relative to the wagon file's directory.
    pub fn load(
        wagon_file: &Path,
        scenario_file: &Path,
    ) -> Result<(WagonGroup, SolverSettings), GroupError> {
        let wagon = WagonData::load(wagon_file).map_err(|e| GroupError::Data(e.to_string()))?;
        let scenario =
            Scenario::load(scenario_file).map_err(|e| GroupError::Data(e.to_string()))?;
        let name = wagon_file.display().to_string();
        let contact = ContactSettings::from_table(&wagon.contact, &name)
            .map_err(|e| GroupError::Data(e.to_string()))?;
        let solver = SolverSettings::from_table(&wagon.solver, &name)?;
        let dir = wagon_file.parent().unwrap_or(Path::new("."));
        Ok((WagonGroup::new(&wagon, &contact, dir, &scenario)?, solver))
    }

    /// The draft-gear characteristic of the couplers inside the group.
    pub fn draft_gear(&self) -> &DraftGear {
        &self.gear
    }

    /// Neutral pivot-to-pivot length of the couplers inside the group, m.
    pub fn neutral_pivot_length(&self) -> f64 {
        self.neutral_pivot_length
    }

    /// Carbody-fixed coupler pivots (front, rear), m from the carbody centre of mass.
    pub fn pivots(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.front_pivot, self.rear_pivot)
    }

    /// Running plus curving resistance of wagon `w` with its centre at `s` at speed `v`, N
    /// (magnitude, opposing the motion).
    pub fn wagon_resistance(&self, w: usize, s: f64, v: f64) -> f64 {
        self.resistance_hinted(w, s, v, &mut [0, 0])
    }

    /// [`WagonGroup::wagon_resistance`] with route hints for the wagon's two ends.
    fn resistance_hinted(&self, w: usize, s: f64, v: f64, hints: &mut [u32; 2]) -> f64 {
        let r = self.resistance[w];
        let route = &self.route;
        let a_front = route.abs_curvature_integral_hinted(s + r.half_length, &mut hints[0]);
        let a_rear = route.abs_curvature_integral_hinted(s - r.half_length, &mut hints[1]);
        r.running.magnitude(v) + r.curving_per_rad * (a_front - a_rear)
    }

    /// Vertical stiffness of one adapter pad, one spring nest and one centre plate, N/m, and
    /// the nest's preload, N (for the static solve's starting guess).
    pub fn support_stiffness(&self) -> (f64, f64, f64, f64) {
        (
            self.pads[0].element.stiffness.z,
            self.springs[0].element.stiffness.z,
            self.plates[0].element.vertical_stiffness,
            self.springs[0].element.preload.z,
        )
    }

    /// Half the bogie centre distance and half the wheelbase, m.
    pub fn support_spans(&self) -> (f64, f64) {
        let bolster = self.bodies[BOLSTER].nominal.x;
        let axle = self.bodies[WHEELSET].nominal.x - bolster;
        (bolster.abs(), axle.abs())
    }

    /// Wheelset spin inertia about its axle (kg m^2) and rolling radius (m).
    pub fn wheelset_spin(&self) -> (f64, f64) {
        (self.spin_inertia, self.rolling_radius)
    }

    /// Move every carbody's centre of mass `dy` (m, left +) from the carbody centreline (an
    /// off-centre load): the carbody's attachment points stay where they are on the body.
    pub fn offset_carbody_mass(&mut self, dy: f64) {
        let shift = Vector3::new(0.0, dy, 0.0);
        let is_carbody = |b: &BodySpec| b.kind == BodyKind::Carbody;
        for b in self.bodies.iter_mut().filter(|b| is_carbody(b)) {
            b.nominal += shift;
        }
        let bodies = &self.bodies;
        for l in self.plates.iter_mut() {
            if is_carbody(&bodies[l.b]) {
                l.rb -= shift;
            }
        }
        for l in self.bearings.iter_mut() {
            if is_carbody(&bodies[l.b]) {
                l.rb -= shift;
            }
        }
        for c in self.couplers.iter_mut() {
            c.r_rear -= shift;
            c.r_front -= shift;
        }
        self.front_pivot -= shift;
        self.rear_pivot -= shift;
    }

    /// Deflections of the adapter pads and spring nests of the last evaluation: name and the
    /// relative displacement of the upper body to the lower one in the element's axes (m; z negative when
    /// compressed). Pads: side frame relative to the wheelset's axle box, springs: bolster
    /// relative to the side frame's seat.
    pub fn deflections(&self) -> Vec<(String, Vector3<f64>)> {
        let mut out = Vec::new();
        for l in &self.pads {
            // B (wheelset) relative to A (side frame): the pad compresses when A comes down.
            out.push((
                format!(
                    "pad {} on {}",
                    self.bodies[l.b].describe(self.front_wagon),
                    self.bodies[l.a].describe(self.front_wagon)
                ),
                -self.relative(l).0.displacement,
            ));
        }
        for l in &self.springs {
            out.push((
                format!(
                    "spring nest {}",
                    self.bodies[l.a].describe(self.front_wagon)
                ),
                self.relative(l).0.displacement,
            ));
        }
        out
    }

    /// Number of bodies of the assembled model: the multibody bodies and the rest of the
    /// train's 1-DOF bodies.
    pub fn body_count(&self) -> usize {
        self.bodies.len() + self.rest.as_ref().map_or(0, |r| r.len())
    }

    /// Length of the coordinate vector (the integrator's state): the multibody coordinates
    /// and one per body of the rest of the train.
    pub fn coordinates(&self) -> usize {
        self.dofs + self.rest.as_ref().map_or(0, |r| r.len())
    }

    /// Put the rest of the train (strategies b and c) into the model: its bodies' coordinates
    /// follow the multibody ones.
    pub fn attach_rest(&mut self, train: fmu_ltd::Train, set: fmu_ltd::bodies::BodySet) {
        self.rest = Some(RestOfTrain::new(train, set, self.dofs));
    }

    /// The forces in the boundary couplers acting on the group (front: coupler 120, rear:
    /// coupler 116), tension positive, N: the inputs in external mode, the internal couplers'
    /// of the last evaluation with the rest of the train.
    pub fn boundary_forces(&self) -> (f64, f64) {
        match &self.rest {
            Some(r) => (r.boundary_force[0], r.boundary_force[1]),
            None => (self.inputs.front_force, self.inputs.rear_force),
        }
    }

    /// The route.
    pub fn route(&self) -> &Route {
        &self.route
    }

    /// The contact model.
    pub fn contact_model(&self) -> &WheelsetContactModel {
        &self.contact
    }

    /// Gravitational acceleration, m/s^2.
    pub fn gravity(&self) -> f64 {
        self.gravity
    }

    /// Index of a body.
    pub fn body_index(wagon: usize, local: usize) -> usize {
        wagon * BODIES_PER_WAGON + local
    }

    /// The coordinates of the nominal assembly with the wagon centres at `centres` (m, front
    /// wagon first), every body at speed `v` (m/s) along its frame: returns (q, u).
    pub fn nominal_state(&self, centres: &[f64; WAGONS], v: f64) -> (Vec<f64>, Vec<f64>) {
        let mut q = vec![0.0; self.dofs];
        let mut u = vec![0.0; self.dofs];
        for b in &self.bodies {
            let o = b.offset;
            q[o + slot::S] = centres[b.wagon] + b.nominal.x;
            q[o + slot::Y] = b.nominal.y;
            q[o + slot::Z] = b.nominal.z;
            u[o + slot::S] = v;
        }
        (q, u)
    }

    /// A body's coordinates and rates in the 6-slot layout.
    #[inline]
    pub fn unpack(&self, body: usize, x: &[f64]) -> [f64; 6] {
        let b = &self.bodies[body];
        let o = b.offset;
        match b.joint {
            Joint::Free => [x[o], x[o + 1], x[o + 2], x[o + 3], x[o + 4], x[o + 5]],
            Joint::Wheelset => [x[o], x[o + 1], x[o + 2], x[o + 3], 0.0, x[o + 4]],
        }
    }

    #[inline]
    fn pack(&self, body: usize, v: &[f64; 6], x: &mut [f64]) {
        let b = &self.bodies[body];
        let o = b.offset;
        match b.joint {
            Joint::Free => x[o..o + 6].copy_from_slice(v),
            Joint::Wheelset => {
                x[o..o + 4].copy_from_slice(&v[..4]);
                x[o + 4] = v[slot::YAW];
            }
        }
    }

    /// Kinematics of every body of the last evaluation.
    pub fn kinematics(&self) -> &[BodyKinematics] {
        &self.kin
    }

    /// The relative motion of link `l`'s body B to body A at its point, and B's arm to the
    /// point (global axes, m; for [`WagonGroup::apply`]).
    #[inline]
    fn relative<E>(&self, l: &Link<E>) -> (RelativeMotion, Vector3<f64>) {
        let (ka, kb) = (&self.kin[l.a], &self.kin[l.b]);
        // Each body's arm to the point once (position, velocity and the reaction's lever).
        let arm_a = ka.rotation * l.ra;
        let arm_b = kb.rotation * l.rb;
        let pa = ka.position + arm_a;
        let pb = kb.position + arm_b;
        let va = ka.velocity + ka.angular_velocity.cross(&arm_a);
        let vb = kb.velocity + kb.angular_velocity.cross(&arm_b);
        let rt = ka.rotation.transpose();
        let displacement = rt * (pb - pa);
        let omega_a = rt * ka.angular_velocity;
        let velocity = rt * (vb - va) - omega_a.cross(&displacement);
        // The small rotation vector of B relative to A: the axial vector of the skew part of
        // A^T B (exact to O(theta^3), far below the elements' resolution at the group's angles
        // of a few 10 mrad); only its off-diagonal entries are formed, column dot column.
        let (ra, rb) = (&ka.rotation, &kb.rotation);
        let entry = |i: usize, j: usize| ra.column(i).dot(&rb.column(j));
        let rotation = Vector3::new(
            0.5 * (entry(2, 1) - entry(1, 2)),
            0.5 * (entry(0, 2) - entry(2, 0)),
            0.5 * (entry(1, 0) - entry(0, 1)),
        );
        (
            RelativeMotion {
                displacement,
                velocity,
                rotation,
                angular_velocity: rt * (kb.angular_velocity - ka.angular_velocity),
            },
            arm_b,
        )
    }

    /// Apply a wrench (in A's axes) to B at its point (arm `arm_b` from B's centre of mass,
    /// global axes) and the opposite to A at the same point.
    #[inline]
    fn apply<E>(&mut self, l: &Link<E>, arm_b: &Vector3<f64>, w: &Wrench) {
        let ra = self.kin[l.a].rotation;
        let f = ra * w.force;
        let m = ra * w.moment;
        // The reaction acts at the same point as the action (B's), so the pair carries no
        // spurious couple (P_B - P_A) x f when the element is deflected.
        let arm_a = self.kin[l.b].position + arm_b - self.kin[l.a].position;
        self.force[l.b] += f;
        self.moment[l.b] += m + arm_b.cross(&f);
        self.force[l.a] -= f;
        self.moment[l.a] -= m + arm_a.cross(&f);
    }

    /// A force `f` (global) at a global point `p` on body `b`.
    #[inline]
    fn apply_point_force(&mut self, b: usize, p: &Vector3<f64>, f: &Vector3<f64>) {
        let arm = p - self.kin[b].position;
        self.force[b] += f;
        self.moment[b] += arm.cross(f);
    }

    /// Stage 1: frames and kinematics; gravity.
    fn frames(&mut self, t: f64, q: &[f64], u: &[f64]) -> Result<(), GroupError> {
        self.kin.clear();
        for i in 0..self.bodies.len() {
            let q6 = self.unpack(i, q);
            let u6 = self.unpack(i, u);
            if !self.route.contains(q6[slot::S]) {
                return Err(GroupError::Fault {
                    body: self.bodies[i].describe(self.front_wagon),
                    t,
                    message: format!(
                        "arc length {} m is outside the route [{}, {}] m",
                        q6[slot::S],
                        self.route.start(),
                        self.route.end()
                    ),
                });
            }
            let k = self
                .route
                .kinematics_hinted(q6[slot::S], &mut self.hints[i]);
            let frame = frame_from_route(q6[slot::S], &k);
            self.kin.push(BodyKinematics::new(&frame, &q6, &u6));
            self.coords[i] = q6;
            self.force[i] = Vector3::new(0.0, 0.0, -self.bodies[i].inertia.mass * self.gravity);
            self.moment[i] = Vector3::zeros();
        }
        if let Some(r) = self.rest.as_mut() {
            let (o, n) = (r.offset, r.s.len());
            r.s.copy_from_slice(&q[o..o + n]);
            r.v.copy_from_slice(&u[o..o + n]);
            for (b, &s) in r.s.iter().enumerate() {
                if !self.route.contains(s) {
                    return Err(GroupError::Fault {
                        body: format!("vehicle {} (rest of the train)", r.set.blocks[b].first + 1),
                        t,
                        message: format!(
                            "arc length {s} m is outside the route [{}, {}] m",
                            self.route.start(),
                            self.route.end()
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// The resultant force and moment (track axes of the body, N and N m) that each kind of
    /// element puts on body `body` at the state (q, u), with the committed hidden states: for
    /// diagnostics and tests. Order: gravity, pads, springs, gibs, side bearings, wedges, centre
    /// plates, contact, couplers and boundary and resistance. It overwrites the trial hidden
    /// states of the last evaluation: call it between a commit and the next evaluation.
    pub fn breakdown(
        &mut self,
        t: f64,
        q: &[f64],
        u: &[f64],
        body: usize,
    ) -> Result<Vec<ForceShare>, GroupError> {
        self.frames(t, q, u)?;
        let rt = self.kin[body].frame.rotation.transpose();
        let mut out = Vec::new();
        let mut last = (self.force[body], self.moment[body]);
        out.push(("gravity", rt * last.0, rt * last.1));
        let mut mark = |g: &Self, name: &'static str, out: &mut Vec<_>| {
            let now = (g.force[body], g.moment[body]);
            out.push((name, rt * (now.0 - last.0), rt * (now.1 - last.1)));
            last = now;
        };
        for kind in SuspensionKind::ALL {
            self.suspension_kind(kind);
            mark(self, kind.name(), &mut out);
        }
        self.contact(t)?;
        mark(self, "contact", &mut out);
        self.couplers();
        mark(self, "couplers, boundary, resistance", &mut out);
        Ok(out)
    }

    /// Stage 2: the bogie elements.
    fn suspension(&mut self) {
        for kind in SuspensionKind::ALL {
            self.suspension_kind(kind);
        }
    }

    /// One kind of bogie element, all of them.
    fn suspension_kind(&mut self, kind: SuspensionKind) {
        match kind {
            SuspensionKind::Pads => {
                let pads = std::mem::take(&mut self.pads);
                self.apply_stateless(&pads, |e, m| e.wrench(m));
                self.pads = pads;
            }
            SuspensionKind::Springs => {
                let springs = std::mem::take(&mut self.springs);
                self.apply_stateless(&springs, |e, m| e.wrench(m));
                self.springs = springs;
            }
            SuspensionKind::Gibs => {
                let gibs = std::mem::take(&mut self.gibs);
                self.apply_stateless(&gibs, |e, m| e.wrench(m));
                self.gibs = gibs;
            }
            SuspensionKind::Bearings => {
                let bearings = std::mem::take(&mut self.bearings);
                self.apply_stateless(&bearings, |e, m| e.wrench(m));
                self.bearings = bearings;
            }
            SuspensionKind::Wedges => {
                let wedges = std::mem::take(&mut self.wedges);
                for (k, l) in wedges.iter().enumerate() {
                    let (m, arm) = self.relative(l);
                    let (w, trial) = if self.friction {
                        l.element.evaluate(&self.wedge_state[k], &m)
                    } else {
                        self.wedges_free[k].evaluate(&self.wedge_state[k], &m)
                    };
                    self.wedge_trial[k] = trial;
                    self.apply(l, &arm, &w);
                }
                self.wedges = wedges;
            }
            SuspensionKind::Plates => {
                let plates = std::mem::take(&mut self.plates);
                for (k, l) in plates.iter().enumerate() {
                    let (m, arm) = self.relative(l);
                    // The plate's friction stays on in the static solve (the carbody was set
                    // down centred and friction holds it there): without it the carbody's
                    // lateral, yaw and longitudinal positions within the rim clearance would be
                    // undetermined.
                    let (w, trial) = l.element.evaluate(&self.plate_state[k], &m);
                    self.plate_trial[k] = trial;
                    self.apply(l, &arm, &w);
                }
                self.plates = plates;
            }
        }
    }

    /// Evaluate and apply stateless elements.
    fn apply_stateless<E>(
        &mut self,
        links: &[Link<E>],
        wrench: impl Fn(&E, &RelativeMotion) -> Wrench,
    ) {
        for l in links {
            let (m, arm) = self.relative(l);
            let w = wrench(&l.element, &m);
            self.apply(l, &arm, &w);
        }
    }

    /// Wheelset `k`'s contact inputs of the current evaluation: its pose, motion, spin-up
    /// torque and spin guess (what the contact stage passes to the contact model).
    fn contact_inputs(&self, k: usize) -> (WheelsetPose, WheelsetMotion, f64, f64) {
        let ws = self.wheelsets[k];
        let kin = &self.kin[ws.body];
        // The pose is the wheelset's own coordinates (offsets in its frame, R_b = Rz(yaw)
        // Rx(roll)): taken as they are, not recovered from the global pose.
        let q6 = &self.coords[ws.body];
        let p = Vector3::new(0.0, q6[slot::Y], q6[slot::Z]);
        let (roll, yaw) = (q6[slot::ROLL], q6[slot::YAW]);
        let pose = WheelsetPose {
            y: p.y,
            z: p.z,
            roll,
            yaw,
        };
        let v = kin.track_velocity();
        let w = kin.track_angular_velocity();
        // Velocities relative to the rails: the frame's roll about the centreline (the
        // cant ramp, s' Omega_x) carries the rails with it, so it changes neither the
        // approach nor the slip. The forward speed and the yaw rate stay absolute: the
        // rails do not move along or turn with the wheelset (the creepage's V kappa).
        let roll_frame = kin.s_rate * kin.frame.omega.x;
        let motion = WheelsetMotion {
            forward_speed: v.x,
            lateral_velocity: v.y + roll_frame * p.z,
            vertical_velocity: v.z - roll_frame * p.y,
            yaw,
            yaw_rate: w.z,
            roll,
            roll_rate: w.x - roll_frame,
        };
        let torque = self.spin_inertia * ws.accel / self.rolling_radius;
        (pose, motion, torque, ws.spin)
    }

    /// Every point's results (position, approach, creepages, ...) of wheelset `k` at the last
    /// evaluation's inputs: the contact model's full evaluation, with the same spin-up torque
    /// fallback as the contact stage (its forces, Y, Q and spin equal
    /// [`Self::wheel_forces`]`[k]`). Call it after [`Self::evaluate`].
    pub fn wheelset_contact_details(&self, k: usize) -> Result<WheelsetForces, ContactError> {
        let (pose, motion, torque, spin) = self.contact_inputs(k);
        match self.contact.evaluate(&pose, &motion, torque, spin) {
            Err(ContactError::Creep(crate::contact::creep::CreepError::Spin(_)))
                if torque != 0.0 =>
            {
                self.contact.evaluate(&pose, &motion, 0.0, spin)
            }
            r => r,
        }
    }

    /// Stage 3: wheel-rail contact.
    fn contact(&mut self, t: f64) -> Result<(), GroupError> {
        for k in 0..self.wheelsets.len() {
            let ws = self.wheelsets[k];
            let (pose, motion, torque, spin) = self.contact_inputs(k);
            // the lean evaluation: the step loop reads no point details
            let r = match self.contact.evaluate_loads_in(
                &pose,
                &motion,
                torque,
                spin,
                &mut self.band_scratch,
            ) {
                Ok(r) => r,
                // A lightly loaded wheelset whose adhesion cannot spin it up with the train
                // (a wheel unloading in flange contact): it slips, and the spin-up torque,
                // about 1 % of the adhesion of a loaded wheelset, is dropped for this
                // evaluation rather than failing the step.
                Err(ContactError::Creep(crate::contact::creep::CreepError::Spin(_)))
                    if torque != 0.0 =>
                {
                    let r = self.contact.evaluate_loads_in(
                        &pose,
                        &motion,
                        0.0,
                        spin,
                        &mut self.band_scratch,
                    );
                    r.map_err(|e| self.contact_error(k, t, e))?
                }
                Err(e) => return Err(self.contact_error(k, t, e)),
            };
            let rf = self.kin[ws.body].frame.rotation;
            let f = rf * Vector3::from(r.force);
            let m = rf * Vector3::from(r.moment);
            self.force[ws.body] += f;
            self.moment[ws.body] += m;
            self.wheelsets[k].spin_trial = r.spin_speed;
            self.wheel_forces[k] = r;
        }
        Ok(())
    }

    fn contact_error(&self, k: usize, t: f64, e: ContactError) -> GroupError {
        let body = &self.bodies[self.wheelsets[k].body];
        let name = body.describe(self.front_wagon);
        let kin = &self.kin[self.wheelsets[k].body];
        match e {
            ContactError::FlangeClimb { .. } => {
                let p = kin.frame.rotation.transpose() * (kin.position - kin.frame.position);
                GroupError::Derailment {
                    body: name,
                    side: if p.y > 0.0 { "left" } else { "right" },
                    y: p.y,
                    s: kin.frame.s,
                    t,
                }
            }
            other => GroupError::Fault {
                body: name,
                t,
                message: other.to_string(),
            },
        }
    }

    /// Stage 4: draft gears, boundary forces, resistances.
    fn couplers(&mut self) {
        for c in 0..self.couplers.len() {
            let cp = self.couplers[c].clone();
            let (kr, kf) = (&self.kin[cp.rear], &self.kin[cp.front]);
            let pr = kr.point(&cp.r_rear);
            let pf = kf.point(&cp.r_front);
            let d = pf - pr;
            let len = d.norm();
            let e = d / len;
            let rate = e.dot(&(kf.point_velocity(&cp.r_front) - kr.point_velocity(&cp.r_rear)));
            let x = len - self.neutral_pivot_length;
            let (f, trial) = self.gear.evaluate(&self.gear_state[c], x, rate);
            self.gear_trial[c] = trial;
            self.coupler_forces[c] = f;
            // Tension pulls the rear wagon forward (toward the front pivot) and the front back.
            self.apply_point_force(cp.rear, &pr, &(e * f));
            self.apply_point_force(cp.front, &pf, &(-e * f));
        }
        if self.rest.is_some() {
            self.boundary_couplers();
        } else {
            let inputs = self.inputs;
            for (b, p, f) in self.boundary_loads(&inputs) {
                self.apply_point_force(b, &p, &f);
            }
        }
        for w in 0..WAGONS {
            let b = Self::body_index(w, CARBODY);
            let k = self.kin[b];
            let v = k.track_velocity().x;
            let dir = opposing(v, self.inv_v_reg);
            let s = k.frame.s;
            let mut hints = self.curv_hints[w];
            let magnitude = self.resistance_hinted(w, s, v, &mut hints);
            self.curv_hints[w] = hints;
            // At rail height on a marker that follows the track below the carbody centre.
            let tangent = k.frame.rotation.column(0).into_owned();
            let marker = k.frame.position;
            self.apply_point_force(b, &marker, &(tangent * (dir * magnitude)));
        }
    }

    /// Strategies b and c: the two boundary couplers point to point between the group's
    /// carbody pivot and the neighbour's pivot (on its bogie-centre chord), their gears
    /// evaluated as trial states; the force along the line on the carbody, its generalized
    /// force F e . dP/ds on the neighbour's 1-DOF body (kept as the rest's end forces).
    fn boundary_couplers(&mut self) {
        let Some(mut rest) = self.rest.take() else {
            return;
        };
        let nj = rest.set.joints.len();
        for which in 0..2 {
            let (cb, arm) = if which == 0 {
                (Self::body_index(0, CARBODY), self.front_pivot)
            } else {
                (Self::body_index(WAGONS - 1, CARBODY), self.rear_pivot)
            };
            let pg = self.kin[cb].point(&arm);
            let vg = self.kin[cb].point_velocity(&arm);
            let bc = &mut rest.boundary[which];
            let i = bc.vehicle;
            let s_n = rest.s[bc.body] + rest.set.offset[i];
            let v_n = rest.v[bc.body];
            // The neighbour's pivot at the height of the group's own (loaded) pivot above
            // its track plane, along the track normal there (as `coupler_line` places it):
            // the train model's chord lies on the centreline, the group's pivot 0.87 m above
            // it. The normal's turn with s (cant ramps, 1e-3 rad/m at most) is left out of dP/ds.
            let fc = &self.kin[cb].frame;
            let height = (fc.rotation.transpose() * (pg - fc.position)).z;
            let route = &self.route;
            let bogie = rest.train.bogie_offset[i];
            let mut pivot_at = |s: f64| {
                let [h0, h1] = &mut bc.hints;
                let (pn, dpn) = fmu_ltd::train::chord_pivot(route, s, bogie, bc.along, h0, h1);
                let k = route.kinematics_hinted(s + bc.along, &mut bc.normal_hint);
                let normal = Vector3::new(k.rotation[0][2], k.rotation[1][2], k.rotation[2][2]);
                (Vector3::from(pn) + normal * height, Vector3::from(dpn))
            };
            // One gear: the 3-D line from the neighbour's pivot to the group's is the whole
            // coupler. Series gears (strategy c): the neighbour block's n - 1 inner gears
            // facing the group sit between its rigid members and the facing vehicle, which
            // the real chain moves toward the group by their extension (n - 1) x_g along the
            // track; the line is the n-th gear, at x_g too (equal force). Solve x_g =
            // |pg - pn(s_n + side (n-1) x_g)| - neutral by Newton with the slope
            // -(1 + (n - 1) e.dP/ds side) ~ -n, from the linear estimate; three passes reach
            // 1e-12 m (the line is within degrees of the track).
            let n = bc.gears;
            let (mut pn, mut dpn) = pivot_at(s_n);
            let mut d = pg - pn;
            let mut len = d.norm();
            let mut xg = len - bc.neutral;
            let mut slope = 1.0;
            if n > 1 {
                let side = if which == 0 { -1.0 } else { 1.0 };
                let m = (n - 1) as f64;
                xg /= n as f64;
                for _ in 0..3 {
                    (pn, dpn) = pivot_at(s_n + side * m * xg);
                    d = pg - pn;
                    len = d.norm();
                    slope = 1.0 + side * m * (d / len).dot(&dpn);
                    xg += (len - bc.neutral - xg) / slope;
                }
            }
            // e: from the neighbour's pivot to the group's; tension pulls them together.
            let e = d / len;
            // Each gear's rate from the line's: the facing vehicle follows at (n - 1) of it.
            let rate = e.dot(&(vg - dpn * v_n)) / slope;
            let (f, trial) = self.gear.evaluate(&rest.gears[nj + which], xg, rate);
            rest.boundary_trial[which] = trial;
            rest.boundary_force[which] = f;
            rest.boundary_extension[which] = n as f64 * xg;
            rest.boundary_line_extension[which] = xg;
            rest.ends[which].force = f * e.dot(&dpn);
            self.apply_point_force(cb, &pg, &(-e * f));
        }
        self.rest = Some(rest);
    }

    /// The two boundary forces that `inputs` put on the group at the evaluated kinematics:
    /// per end (front, rear) the carbody, the pivot (global) and the force (global, N).
    fn boundary_loads(
        &mut self,
        inputs: &BoundaryInputs,
    ) -> [(usize, Vector3<f64>, Vector3<f64>); 2] {
        let front = Self::body_index(0, CARBODY);
        let rear = Self::body_index(WAGONS - 1, CARBODY);
        let pf = self.kin[front].point(&self.front_pivot);
        let pr = self.kin[rear].point(&self.rear_pivot);
        let s_front = self.kin[front].frame.s + self.front_pivot.x;
        let s_rear = self.kin[rear].frame.s + self.rear_pivot.x;
        let dir_front = self.boundary_direction(0, s_front, &pf, inputs.front_neighbour);
        let dir_rear = self.boundary_direction(1, s_rear, &pr, inputs.rear_neighbour);
        [
            (front, pf, dir_front * inputs.front_force),
            (rear, pr, dir_rear * inputs.rear_force),
        ]
    }

    /// Change the boundary inputs of the last evaluation (at `t`) to `inputs` without
    /// evaluating again: the inputs enter only the two boundary forces (strategies a, d), which act on the two
    /// end carbodies, so those bodies' accelerations in `a` are recomputed from the changed
    /// loads and everything else stands; the wheelsets' spin-up accelerations are then taken
    /// from `a` as [`Dynamics::accelerations`] takes them. The
    /// result equals a fresh [`WagonGroup::evaluate`] under `inputs` up to round-off (exactly
    /// when the inputs are unchanged). This is what lets the FMU's end-of-step evaluation (for
    /// its outputs) serve as the first sub-step of the next step, whose inputs the master has
    /// changed in between: one force evaluation fewer per communication step.
    pub fn rebase_inputs(
        &mut self,
        t: f64,
        inputs: BoundaryInputs,
        a: &mut [f64],
    ) -> Result<(), GroupError> {
        // With the rest of the train inside (b, c) the inputs act on nothing.
        if self.rest.is_none() {
            let old_inputs = self.inputs;
            let old = self.boundary_loads(&old_inputs);
            let new = self.boundary_loads(&inputs);
            for ((b, p, f_old), (_, _, f_new)) in old.iter().zip(&new) {
                self.apply_point_force(*b, p, &(f_new - f_old));
                self.body_acceleration(*b, t, a)?;
            }
        }
        self.inputs = inputs;
        // Every wagon's: the end-of-step evaluation (`evaluate`) set none of them.
        for w in 0..WAGONS {
            self.wheelset_accelerations(w, a);
        }
        Ok(())
    }

    /// The spin-up accelerations (trial) of wagon `w`'s wheelsets from `a`: they follow the
    /// train's acceleration, the wagon's carbody's, not the wheelset's own longitudinal
    /// vibration on its pads.
    fn wheelset_accelerations(&mut self, w: usize, a: &[f64]) {
        let carbody = Self::body_index(w, CARBODY);
        let acc = a[self.bodies[carbody].offset + slot::S];
        for ws in &mut self.wheelsets[w * 4..w * 4 + 4] {
            ws.accel_trial = acc;
        }
    }

    /// Unit direction (global) of a boundary force at the pivot `p` (arc length `s`):
    /// outward along the track tangent (`sign` 0 = front: forward, 1 = rear: backward), or toward
    /// the neighbour's pivot at (s_n, y_n).
    fn boundary_direction(
        &mut self,
        which: usize,
        s: f64,
        p: &Vector3<f64>,
        neighbour: (f64, f64),
    ) -> Vector3<f64> {
        let sign = if which == 0 { 1.0 } else { -1.0 };
        match self.force_direction {
            ForceDirection::Tangential => {
                let k = self
                    .route
                    .kinematics_hinted(s, &mut self.pivot_hints[which]);
                Vector3::new(k.rotation[0][0], k.rotation[1][0], k.rotation[2][0]) * sign
            }
            ForceDirection::CouplerLine => {
                let k = self
                    .route
                    .kinematics_hinted(neighbour.0, &mut self.pivot_hints[which]);
                let f = frame_from_route(neighbour.0, &k);
                // The neighbour's pivot at the height of the group's own (loaded) pivot above
                // its track plane: a height difference of the unloaded data would tilt the line.
                let cb = if which == 0 {
                    Self::body_index(0, CARBODY)
                } else {
                    Self::body_index(WAGONS - 1, CARBODY)
                };
                let fc = &self.kin[cb].frame;
                let height = (fc.rotation.transpose() * (p - fc.position)).z;
                let target = f.to_global(&Vector3::new(0.0, neighbour.1, height));
                let d = target - p;
                let n = d.norm();
                if n > 1e-9 {
                    d / n
                } else {
                    f.rotation.column(0).into_owned() * sign
                }
            }
        }
    }

    /// The full force evaluation and the accelerations of every coordinate.
    pub fn evaluate(
        &mut self,
        t: f64,
        q: &[f64],
        u: &[f64],
        a: &mut [f64],
    ) -> Result<(), GroupError> {
        self.stage_frames(t, q, u)?;
        self.stage_suspension();
        self.stage_contact(t)?;
        self.stage_couplers();
        self.stage_dynamics(t, a)
    }

    /// Stage 1 of [`WagonGroup::evaluate`] (public for the benchmark's breakdown): frames,
    /// kinematics, gravity.
    pub fn stage_frames(&mut self, t: f64, q: &[f64], u: &[f64]) -> Result<(), GroupError> {
        self.frames(t, q, u)
    }

    /// Stage 2: the bogie elements (after [`WagonGroup::stage_frames`]).
    pub fn stage_suspension(&mut self) {
        self.suspension()
    }

    /// Stage 3: wheel-rail contact at the 16 wheelsets.
    pub fn stage_contact(&mut self, t: f64) -> Result<(), GroupError> {
        self.contact(t)
    }

    /// Stage 4: draft gears, boundary forces, resistances.
    pub fn stage_couplers(&mut self) {
        self.couplers()
    }

    /// Stage 5: every body's equations of motion in its frame give the accelerations `a`.
    pub fn stage_dynamics(&mut self, t: f64, a: &mut [f64]) -> Result<(), GroupError> {
        for i in 0..self.bodies.len() {
            self.body_acceleration(i, t, a)?;
        }
        if let Some(r) = self.rest.as_mut() {
            r.set
                .evaluate(&r.train, t, &r.s, &r.v, &r.gears, &r.ends, &mut r.forces);
            for (b, blk) in r.set.blocks.iter().enumerate() {
                let acc = r.forces.net[b] / blk.m_eff;
                if !acc.is_finite() {
                    return Err(GroupError::Fault {
                        body: format!("vehicle {} (rest of the train)", blk.first + 1),
                        t,
                        message: "non-finite acceleration (the state has diverged: reduce solver.max_step)".into(),
                    });
                }
                a[r.offset + b] = acc;
            }
        }
        Ok(())
    }

    /// Body `i`'s equations of motion in its frame, from the loads summed so far, into `a`.
    fn body_acceleration(&mut self, i: usize, t: f64, a: &mut [f64]) -> Result<(), GroupError> {
        let b = &self.bodies[i];
        let spin = match b.kind {
            BodyKind::Wheelset { axle } => self.wheelsets[b.wagon * 4 + axle].spin_trial,
            _ => 0.0,
        };
        let acc =
            self.kin[i].accelerations(b.joint, &b.inertia, &self.force[i], &self.moment[i], spin);
        if acc.iter().any(|x| !x.is_finite()) {
            return Err(GroupError::Fault {
                body: b.describe(self.front_wagon),
                t,
                message: "non-finite acceleration (the state has diverged: reduce solver.max_step)"
                    .into(),
            });
        }
        self.pack(i, &acc, a);
        Ok(())
    }

    /// Carry every body's absolute velocity across a kink of the track it passed: where the
    /// frame's angular velocity per unit length jumps (the start of a cant ramp, a vertical
    /// curve), the rates relative to the frame jump by the opposite amount. Without this the
    /// body would receive an angular-velocity impulse (0.04 rad/s of roll at 18.5 m/s into the
    /// 160 mm ramp), which is an artefact of the relative coordinates, not physics. O(1) per
    /// body: one comparison unless a kink was crossed.
    pub fn cross_kinks(&mut self, q: &[f64], u: &mut [f64]) {
        for i in 0..self.bodies.len() {
            let o = self.bodies[i].offset;
            let s = q[o + slot::S];
            if self.kink_index[i] == usize::MAX {
                // Not located yet (a state set from outside): locate, nothing was crossed.
                self.kink_index[i] = self.kinks.partition_point(|&k| k <= s);
                continue;
            }
            let mut k = self.kink_index[i];
            // kink_index[i] = number of kinks behind the body.
            let before = k;
            while k < self.kinks.len() && s >= self.kinks[k] {
                k += 1;
            }
            while k > 0 && s < self.kinks[k - 1] {
                k -= 1;
            }
            self.kink_index[i] = k;
            if k == before {
                continue;
            }
            // Net jump of Omega over the kinks crossed (usually one).
            let (lo, hi) = if k > before { (before, k) } else { (k, before) };
            let mut d_omega = Vector3::zeros();
            for j in lo..hi {
                let at = self.kinks[j];
                let eps = 1e-7 * at.abs().max(1.0);
                let a = Vector3::from(self.route.kinematics(at - eps).omega);
                let b = Vector3::from(self.route.kinematics(at + eps).omega);
                d_omega += b - a;
            }
            if k < before {
                d_omega = -d_omega;
            }
            let q6 = self.unpack(i, q);
            let mut u6 = self.unpack(i, u);
            let sd = u6[slot::S];
            let p = Vector3::new(0.0, q6[slot::Y], q6[slot::Z]);
            let dv = d_omega.cross(&p) * (-sd);
            u6[slot::S] += dv.x;
            u6[slot::Y] += dv.y;
            u6[slot::Z] += dv.z;
            let rb = crate::dynamics::body::relative_rotation(
                q6[slot::ROLL],
                q6[slot::PITCH],
                q6[slot::YAW],
            );
            let dw = rb.transpose() * d_omega * (-sd);
            let (sr, cr) = q6[slot::ROLL].sin_cos();
            let (sp, cp) = q6[slot::PITCH].sin_cos();
            match self.bodies[i].joint {
                Joint::Free => {
                    // omega_rel = E rates, E = [e_x, (0, cr, -sr), (-sp, sr cp, cr cp)].
                    let e = Matrix3::new(1.0, 0.0, -sp, 0.0, cr, sr * cp, 0.0, -sr, cr * cp);
                    if let Some(inv) = e.try_inverse() {
                        let dr = inv * dw;
                        u6[slot::ROLL] += dr.x;
                        u6[slot::PITCH] += dr.y;
                        u6[slot::YAW] += dr.z;
                    }
                }
                Joint::Wheelset => {
                    // Roll and yaw only; the axle component is the spin's.
                    u6[slot::ROLL] += dw.x;
                    u6[slot::YAW] += dw.z / cr;
                }
            }
            self.pack(i, &u6, u);
        }
    }

    /// Set every body's count of kinks behind it from its coordinates (after a state is set
    /// from outside: an initial state, a restored FMU state).
    pub fn locate_kinks(&mut self, q: &[f64]) {
        for i in 0..self.bodies.len() {
            let s = q[self.bodies[i].offset + slot::S];
            self.kink_index[i] = self.kinks.partition_point(|&k| k <= s);
        }
    }

    /// Resultant force (global) on body `i` of the last evaluation, N.
    pub fn body_force(&self, i: usize) -> Vector3<f64> {
        self.force[i]
    }

    /// Resultant moment (global, about the centre of mass) on body `i`, N m.
    pub fn body_moment(&self, i: usize) -> Vector3<f64> {
        self.moment[i]
    }

    /// Accept the trial hidden states of the last evaluation; with `accelerations`, also its
    /// wheelset accelerations (for the spin-up torque of the next evaluation).
    pub fn commit_with(&mut self, accelerations: bool) {
        self.wedge_state.copy_from_slice(&self.wedge_trial);
        self.plate_state.copy_from_slice(&self.plate_trial);
        self.gear_state.copy_from_slice(&self.gear_trial);
        if let Some(r) = self.rest.as_mut() {
            r.commit();
        }
        for k in 0..self.wheelsets.len() {
            let ws = &mut self.wheelsets[k];
            ws.spin = ws.spin_trial;
            if accelerations {
                ws.accel = ws.accel_trial;
            }
        }
    }

    /// Set the spin-up accelerations of every wheelset (m/s^2), e.g. the common acceleration of
    /// a quasi-static state.
    pub fn set_wheelset_acceleration(&mut self, a: f64) {
        for ws in &mut self.wheelsets {
            ws.accel = a;
        }
    }

    /// Commit the trial states of the last evaluation without friction as the sliders'
    /// states: with zero friction every slider slips fully, so its trial state is the one that
    /// is unstressed at the evaluated pose (the initial state after a static solve).
    pub fn relax_friction(&mut self) {
        self.wedge_state.copy_from_slice(&self.wedge_trial);
        self.plate_state.copy_from_slice(&self.plate_trial);
    }
}

/// The vehicle type of vehicle `number` (from the tail, 1-based) in the scenario's consist.
fn vehicle_type(sc: &Scenario, number: usize) -> Option<&fmu_ltd::scenario::VehicleType> {
    let mut first = 1;
    for b in &sc.consist.blocks {
        if number >= first && number < first + b.count {
            return sc.vehicle.get(&b.vehicle);
        }
        first += b.count;
    }
    None
}

impl Dynamics for WagonGroup {
    type Error = GroupError;
    fn accelerations(
        &mut self,
        t: f64,
        q: &[f64],
        u: &[f64],
        a: &mut [f64],
    ) -> Result<(), GroupError> {
        self.evaluate(t, q, u, a)?;
        for w in 0..WAGONS {
            self.wheelset_accelerations(w, a);
        }
        Ok(())
    }
    fn commit(&mut self) {
        self.commit_with(true);
    }
    fn after_substep(&mut self, q: &mut [f64], u: &mut [f64]) {
        self.cross_kinks(q, u);
    }
}

/// Every hidden state of the group that the next evaluation reads besides (q, u): the friction
/// sliders of the wedges and centre plates, the draft gears inside the group, the wheelsets'
/// spin speeds and spin-up accelerations, and each body's count of track kinks behind it. With
/// (q, u) it makes the continuation bit for bit (FMU states). Route look-up hints are not part
/// of it: a hinted look-up returns the same value from any hint.
#[derive(Debug, Clone, PartialEq)]
pub struct HiddenState {
    wedges: Vec<WedgeState>,
    plates: Vec<CentrePlateState>,
    gears: Vec<GearState>,
    /// Per wheelset: committed spin (rad/s), trial spin, committed and trial acceleration (m/s^2).
    wheelsets: Vec<[f64; 4]>,
    kink_index: Vec<usize>,
    /// The rest of the train's gears (joints, then the boundary couplers), if any.
    rest_gears: Vec<GearState>,
}

impl HiddenState {
    /// Every value, in a fixed order (for serialization).
    pub fn values(&self) -> Vec<f64> {
        let mut v = Vec::new();
        for w in &self.wedges {
            v.extend([
                w.column_slip,
                w.slope_slip,
                w.lateral_slip,
                f64::from(w.mode_hint),
            ]);
        }
        for p in &self.plates {
            v.extend([p.yaw_slip, p.horizontal_slip[0], p.horizontal_slip[1]]);
        }
        for g in &self.gears {
            v.extend([g.f_locked, g.x_gear]);
        }
        for w in &self.wheelsets {
            v.extend(w);
        }
        v.extend(self.kink_index.iter().map(|&k| k as f64));
        for g in &self.rest_gears {
            v.extend([g.f_locked, g.x_gear]);
        }
        v
    }

    /// Set every value from `values` (as [`HiddenState::values`] wrote them for a group of the
    /// same shape); `None` if the length does not match.
    pub fn set_values(&mut self, values: &[f64]) -> Option<()> {
        let n = 4 * self.wedges.len()
            + 3 * self.plates.len()
            + 2 * self.gears.len()
            + 4 * self.wheelsets.len()
            + self.kink_index.len()
            + 2 * self.rest_gears.len();
        if values.len() != n {
            return None;
        }
        let mut it = values.iter().copied();
        let mut next = || it.next().expect("length checked");
        for w in &mut self.wedges {
            w.column_slip = next();
            w.slope_slip = next();
            w.lateral_slip = next();
            // The stick/slip hint (0..=255) is exact in f64.
            w.mode_hint = next() as u8;
        }
        for p in &mut self.plates {
            p.yaw_slip = next();
            p.horizontal_slip = [next(), next()];
        }
        for g in &mut self.gears {
            g.f_locked = next();
            g.x_gear = next();
        }
        for w in &mut self.wheelsets {
            *w = [next(), next(), next(), next()];
        }
        for k in &mut self.kink_index {
            *k = next() as usize;
        }
        for g in &mut self.rest_gears {
            g.f_locked = next();
            g.x_gear = next();
        }
        Some(())
    }
}

impl WagonGroup {
    /// A copy of the hidden states (see [`HiddenState`]).
    pub fn hidden_state(&self) -> HiddenState {
        HiddenState {
            wedges: self.wedge_state.clone(),
            plates: self.plate_state.clone(),
            gears: self.gear_state.clone(),
            wheelsets: self
                .wheelsets
                .iter()
                .map(|w| [w.spin, w.spin_trial, w.accel, w.accel_trial])
                .collect(),
            kink_index: self.kink_index.clone(),
            rest_gears: self.rest.as_ref().map_or(Vec::new(), |r| r.gears.clone()),
        }
    }

    /// Restore hidden states taken from this group by [`WagonGroup::hidden_state`].
    pub fn set_hidden_state(&mut self, h: &HiddenState) {
        self.wedge_state.clone_from(&h.wedges);
        self.plate_state.clone_from(&h.plates);
        self.gear_state.clone_from(&h.gears);
        for (w, x) in self.wheelsets.iter_mut().zip(&h.wheelsets) {
            [w.spin, w.spin_trial, w.accel, w.accel_trial] = *x;
        }
        self.kink_index.clone_from(&h.kink_index);
        if let Some(r) = self.rest.as_mut() {
            r.gears.clone_from(&h.rest_gears);
        }
        // The trial states are the next evaluation's scratch; start them from the committed.
        self.wedge_trial.clone_from(&h.wedges);
        self.plate_trial.clone_from(&h.plates);
        self.gear_trial.clone_from(&h.gears);
    }
}
