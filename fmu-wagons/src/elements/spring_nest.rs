//! The load spring nest of one side: `coils` coil springs in parallel between the side frame's
//! spring seat and the bolster.
//!
//! A: side frame. B: bolster. Point: the spring seat, (0, +-journal_lateral_spacing/2,
//! spring_seat_height) from the bogie centre at rail level. Reference: the nominal assembly;
//! the nest's force there is its `preload` (zero from the data; the assembly may set the
//! static load with [`SpringNest::with_preload`] so that the nominal geometry is the loaded
//! one, as SIMPACK's nominal force does). Law: F = preload - diag(k_s, k_s, k_v) u, with
//! k_v = coils x coil_vertical_stiffness and k_s = coils x coil_shear_stiffness; no damping (the
//! wedges damp); no moment (point element: the nest's spread gives some roll and pitch
//! stiffness, neglected).

use nalgebra::Vector3;

use super::{RelativeMotion, Wrench};
use crate::data::WagonData;

/// One spring nest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringNest {
    /// Stiffness (x, y, z) of the whole nest, N/m.
    pub stiffness: Vector3<f64>,
    /// Force on the bolster at the reference position, N.
    pub preload: Vector3<f64>,
}

impl SpringNest {
    /// From the wagon data, with no preload.
    pub fn from_data(d: &WagonData) -> SpringNest {
        let n = &d.spring_nest;
        let coils = f64::from(n.coils);
        let shear = coils * n.coil_shear_stiffness;
        SpringNest {
            stiffness: Vector3::new(shear, shear, coils * n.coil_vertical_stiffness),
            preload: Vector3::zeros(),
        }
    }

    /// The same nest carrying `preload` (force on the bolster, N) at the reference position.
    pub fn with_preload(self, preload: Vector3<f64>) -> SpringNest {
        SpringNest { preload, ..self }
    }

    /// The nest points in bogie coordinates: (left, right).
    pub fn points(d: &WagonData) -> [Vector3<f64>; 2] {
        let g = &d.geometry;
        let y = g.journal_lateral_spacing / 2.0;
        [
            Vector3::new(0.0, y, g.spring_seat_height),
            Vector3::new(0.0, -y, g.spring_seat_height),
        ]
    }

    /// The force on the bolster (B) at the spring seat, in the side frame's axes.
    pub fn wrench(&self, m: &RelativeMotion) -> Wrench {
        Wrench {
            force: self.preload - self.stiffness.component_mul(&m.displacement),
            moment: Vector3::zeros(),
        }
    }
}
