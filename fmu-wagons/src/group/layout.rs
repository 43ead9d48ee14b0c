//! The bodies of the group and where everything is attached, from the wagon data.
//!
//! Per wagon 11 bodies, in this order: carbody; bolsters (front, rear); side frames (front-left,
//! front-right, rear-left, rear-right); wheelsets (axles 1-4 from the front). Wagons are stored
//! from the front of the group (wagon 120) to its rear (wagon 117). Positions are those of the
//! nominal assembly on straight level track: x along the wagon from the carbody centre, y to the
//! left, z above the top of rail; every body's axes are then parallel to the track axes, so a
//! point's body-fixed vector is its nominal position minus the body's.

use nalgebra::Vector3;

use crate::data::{vector, WagonData};
use crate::dynamics::body::{Inertia, Joint};

/// Bodies per wagon.
pub const BODIES_PER_WAGON: usize = 11;
/// Local index of the carbody.
pub const CARBODY: usize = 0;
/// Local index of the front bolster (the rear one follows).
pub const BOLSTER: usize = 1;
/// Local index of the front-left side frame (then front-right, rear-left, rear-right).
pub const SIDE_FRAME: usize = 3;
/// Local index of axle 1 (then axles 2-4).
pub const WHEELSET: usize = 7;

/// What a body is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKind {
    /// The loaded carbody.
    Carbody,
    /// A bolster; bogie 0 = front.
    Bolster {
        /// 0 front, 1 rear.
        bogie: usize,
    },
    /// A side frame.
    SideFrame {
        /// 0 front, 1 rear.
        bogie: usize,
        /// 0 left, 1 right.
        side: usize,
    },
    /// A wheelset.
    Wheelset {
        /// 0..3, axle 1..4 from the front of the wagon.
        axle: usize,
    },
}

/// One body of the assembled group.
#[derive(Debug, Clone, PartialEq)]
pub struct BodySpec {
    /// Wagon index in the group, 0 = front (wagon 120).
    pub wagon: usize,
    /// What it is.
    pub kind: BodyKind,
    /// Its joint to its track frame.
    pub joint: Joint,
    /// Mass and principal inertias.
    pub inertia: Inertia,
    /// Nominal position (x from the carbody centre, y left, z above rail), m.
    pub nominal: Vector3<f64>,
    /// Offset of its coordinates in the group's coordinate vector.
    pub offset: usize,
}

impl BodySpec {
    /// Its name for messages, e.g. `wagon 120 axle 2` (wagons numbered as in the train).
    pub fn describe(&self, first_wagon_number: usize) -> String {
        let k = first_wagon_number - self.wagon;
        let bogie = |b: usize| if b == 0 { "front" } else { "rear" };
        match self.kind {
            BodyKind::Carbody => format!("wagon {k} carbody"),
            BodyKind::Bolster { bogie: b } => format!("wagon {k} {} bolster", bogie(b)),
            BodyKind::SideFrame { bogie: b, side } => format!(
                "wagon {k} {} {} side frame",
                bogie(b),
                if side == 0 { "left" } else { "right" }
            ),
            BodyKind::Wheelset { axle } => format!("wagon {k} axle {}", axle + 1),
        }
    }
}

/// Longitudinal position of bogie `b` (0 front) from the carbody centre, m.
pub fn bogie_x(d: &WagonData, b: usize) -> f64 {
    if b == 0 {
        d.geometry.bogie_centre_offset
    } else {
        -d.geometry.bogie_centre_offset
    }
}

/// Lateral position of side `side` (0 left), for a lateral offset `half` (m).
pub fn side_y(half: f64, side: usize) -> f64 {
    if side == 0 {
        half
    } else {
        -half
    }
}

/// The 11 bodies of one wagon (offsets counted from `offset`); returns them and the next offset.
pub fn wagon_bodies(d: &WagonData, wagon: usize, mut offset: usize) -> (Vec<BodySpec>, usize) {
    let mut out = Vec::with_capacity(BODIES_PER_WAGON);
    let mut push = |kind, joint: Joint, mass: f64, moments: [f64; 3], nominal| {
        out.push(BodySpec {
            wagon,
            kind,
            joint,
            inertia: Inertia {
                mass,
                moments: vector(moments),
            },
            nominal,
            offset,
        });
        offset += joint.dofs();
    };
    let c = &d.carbody;
    push(
        BodyKind::Carbody,
        Joint::Free,
        c.mass,
        c.inertia,
        Vector3::new(0.0, 0.0, c.cg_height),
    );
    for b in 0..2 {
        push(
            BodyKind::Bolster { bogie: b },
            Joint::Free,
            d.bolster.mass,
            d.bolster.inertia,
            Vector3::new(bogie_x(d, b), 0.0, d.bolster.cg_height),
        );
    }
    let half = d.geometry.journal_lateral_spacing / 2.0;
    for b in 0..2 {
        for side in 0..2 {
            push(
                BodyKind::SideFrame { bogie: b, side },
                Joint::Free,
                d.side_frame.mass,
                d.side_frame.inertia,
                Vector3::new(bogie_x(d, b), side_y(half, side), d.side_frame.cg_height),
            );
        }
    }
    for axle in 0..4 {
        let b = axle / 2;
        let ax = if axle % 2 == 0 {
            d.geometry.wheelbase / 2.0
        } else {
            -d.geometry.wheelbase / 2.0
        };
        push(
            BodyKind::Wheelset { axle },
            Joint::Wheelset,
            d.wheelset.mass,
            d.wheelset.inertia,
            Vector3::new(bogie_x(d, b) + ax, 0.0, d.wheelset.rolling_radius),
        );
    }
    (out, offset)
}
