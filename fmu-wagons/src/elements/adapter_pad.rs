//! The elastomer adapter pad between a wheelset's axle box and the side frame's pedestal, with
//! the pedestal stops that close after the pad's free travel.
//!
//! A: side frame. B: the wheelset (its axle box). Point: the axle centre below the side frame,
//! (+-wheelbase/2, +-journal_lateral_spacing/2, rolling_radius) from the bogie centre at rail
//! level. Reference: the nominal assembly (pad unloaded). Law, per direction i of A's axes:
//! F_i = -k_i u_i - c_i v_i, plus the pedestal stop -k_stop (|u_i| - clearance_i) sign(u_i)
//! beyond its clearance (x and y only: vertically the pad carries the load alone). No moment:
//! a pad is a point element (its tilting stiffness is neglected).

use nalgebra::Vector3;

use super::{clearance_spring, RelativeMotion, Wrench};
use crate::data::WagonData;

/// One adapter pad with its pedestal stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdapterPad {
    /// Pad stiffness (x, y, z), N/m.
    pub stiffness: Vector3<f64>,
    /// Pad damping (x, y, z), N s/m.
    pub damping: Vector3<f64>,
    /// Pad travel before the pedestal stop closes (x, y), m.
    pub stop_clearance: [f64; 2],
    /// Stiffness of a closed pedestal stop, N/m.
    pub stop_stiffness: f64,
    /// The mass whose mode the damping ratio refers to (half a wheelset), kg.
    pub modal_mass: f64,
}

impl AdapterPad {
    /// From the wagon data. The damping is `damping_ratio` of critical of the wheelset-on-pads
    /// mode in each direction: c_i = 2 zeta sqrt(k_i m) with m = half the wheelset mass, since
    /// each wheelset rides on two pads and the side frames are taken as held (the wheelset is
    /// the body the pads carry relative to the bogie frame). The side frame on its pads (315 kg
    /// per pad vertically, ~120 Hz) then sees sqrt(888.8 / 315) x 2 % = 3.4 %.
    pub fn from_data(d: &WagonData) -> AdapterPad {
        let p = &d.adapter_pad;
        let modal_mass = d.wheelset.mass / 2.0;
        let stiffness = Vector3::new(p.stiffness[0], p.stiffness[1], p.stiffness[2]);
        let damping = stiffness.map(|k| 2.0 * p.damping_ratio * (k * modal_mass).sqrt());
        AdapterPad {
            stiffness,
            damping,
            stop_clearance: p.stop_clearance,
            stop_stiffness: p.stop_stiffness,
            modal_mass,
        }
    }

    /// The pad points in bogie coordinates (x from the bogie centre, y, z above rail): axle
    /// (front, rear) x side (left, right).
    pub fn points(d: &WagonData) -> [[Vector3<f64>; 2]; 2] {
        let g = &d.geometry;
        let (x, y, z) = (
            g.wheelbase / 2.0,
            g.journal_lateral_spacing / 2.0,
            d.wheelset.rolling_radius,
        );
        [
            [Vector3::new(x, y, z), Vector3::new(x, -y, z)],
            [Vector3::new(-x, y, z), Vector3::new(-x, -y, z)],
        ]
    }

    /// The force on the wheelset (B) at the axle box, in the side frame's axes.
    pub fn wrench(&self, m: &RelativeMotion) -> Wrench {
        let u = &m.displacement;
        let mut force = -self.stiffness.component_mul(u) - self.damping.component_mul(&m.velocity);
        force.x += clearance_spring(self.stop_stiffness, self.stop_clearance[0], u.x);
        force.y += clearance_spring(self.stop_stiffness, self.stop_clearance[1], u.y);
        Wrench {
            force,
            moment: Vector3::zeros(),
        }
    }
}
