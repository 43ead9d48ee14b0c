//! The bolster gibs of one side: lateral stops between the bolster end and the side frame.
//!
//! A: side frame. B: bolster. Point: (0, +-journal_lateral_spacing/2, gib_height) from the bogie
//! centre at rail level. Reference: the bolster centred between its gibs. Law: free within
//! +-clearance laterally, then F_y = -k (|u_y| - clearance) sign(u_y); nothing in x and z (the
//! nest and the wedges act there); no friction on the gib faces.

use nalgebra::Vector3;

use super::{clearance_spring, RelativeMotion, Wrench};
use crate::data::WagonData;

/// The lateral stop of one bolster end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BolsterGib {
    /// Lateral play each side, m.
    pub clearance: f64,
    /// Stiffness once engaged, N/m.
    pub stiffness: f64,
}

impl BolsterGib {
    /// From the wagon data.
    pub fn from_data(d: &WagonData) -> BolsterGib {
        BolsterGib {
            clearance: d.bolster_gib.clearance,
            stiffness: d.bolster_gib.stiffness,
        }
    }

    /// The gib points in bogie coordinates: (left, right).
    pub fn points(d: &WagonData) -> [Vector3<f64>; 2] {
        let g = &d.geometry;
        let y = g.journal_lateral_spacing / 2.0;
        [
            Vector3::new(0.0, y, g.gib_height),
            Vector3::new(0.0, -y, g.gib_height),
        ]
    }

    /// The force on the bolster (B), in the side frame's axes.
    pub fn wrench(&self, m: &RelativeMotion) -> Wrench {
        Wrench {
            force: Vector3::new(
                0.0,
                clearance_spring(self.stiffness, self.clearance, m.displacement.y),
                0.0,
            ),
            moment: Vector3::zeros(),
        }
    }
}
