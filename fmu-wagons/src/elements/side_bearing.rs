//! A roller side bearing: the carbody's side support on the bolster, which closes only after its
//! vertical gap (so the carbody rolls freely on the centre plate until then).
//!
//! A: bolster. B: carbody. Point: (0, +-side_bearing_lateral_offset, side_bearing_height) from
//! the bogie centre at rail level. Reference: the nominal assembly, gap open. Law: with the
//! carbody's downward approach -u_z, F_z = k (-u_z - gap) when -u_z > gap, else 0 (compression
//! only, upward on the carbody); rollers, so no friction and no horizontal force.

use nalgebra::Vector3;

use super::{RelativeMotion, Wrench};
use crate::data::WagonData;

/// One roller side bearing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SideBearing {
    /// Vertical clearance, m.
    pub gap: f64,
    /// Stiffness once closed, N/m.
    pub stiffness: f64,
}

impl SideBearing {
    /// From the wagon data.
    pub fn from_data(d: &WagonData) -> SideBearing {
        SideBearing {
            gap: d.side_bearing.gap,
            stiffness: d.side_bearing.stiffness,
        }
    }

    /// The side bearing points in bogie coordinates: (left, right).
    pub fn points(d: &WagonData) -> [Vector3<f64>; 2] {
        let g = &d.geometry;
        [
            Vector3::new(0.0, g.side_bearing_lateral_offset, g.side_bearing_height),
            Vector3::new(0.0, -g.side_bearing_lateral_offset, g.side_bearing_height),
        ]
    }

    /// The force on the carbody (B), in the bolster's axes.
    pub fn wrench(&self, m: &RelativeMotion) -> Wrench {
        let closure = -m.displacement.z - self.gap;
        Wrench {
            force: Vector3::new(0.0, 0.0, self.stiffness * closure.max(0.0)),
            moment: Vector3::zeros(),
        }
    }
}
